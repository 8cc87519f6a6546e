"""Intersection curves of two quadrics (the spine of a rolling-ball blend: the offsets' intersection).

The curve is ``{x : g0(x) = g1(x) = 0}`` with ``g_k = q_k.signed_distance`` (exact Euclidean signed
distances, gradients the unit normals ``n_k = q_k.normal``), traced inside an axis-aligned box.

Seeds.  Each quadric is sampled on a grid of its (u, v) parametrisation covering the box (planes:
the box corners projected on X, Y; cylinders and cones: u a full turn, v the corners' range along
the axis / distance from the apex; spheres and tori: their natural ranges), about 250 x 250
points with the counts per direction proportional to the 3-D extents.  Every grid edge with both
ends in the box along which the *other* quadric's signed distance changes sign gives a seed (linear
interpolation of the edge), pulled onto both surfaces by minimal-norm Newton
``x <- x - J^T (J J^T)^-1 g`` with ``J = [n0; n1]``.  Both quadrics are sampled, so a component is
found when it crosses a grid edge of either (components smaller than a grid cell can be missed).

Tracing (predictor-corrector continuation).  Predictor ``x + h t`` with ``t = n0 x n1 / |n0 x n1|``;
corrector Newton on ``g0 = g1 = 0, t.(x - x_pred) = 0`` (the 3 x 3 Keller system), converged to
~1e-15 relative.  The step ``h`` is accepted when the tangent turns by at most 0.05 rad (``max_turn``) and the
chord's sagitta estimate ``angle * h / 8`` is at most the chord tolerance, halved otherwise and
grown from the same estimate after success; it never exceeds ``step`` (default: box diagonal / 64)
nor ``0.5 sigma / K`` where ``sigma = |n0 x n1|`` and ``K`` bounds the two surfaces' normal
curvatures near the point (cones and tori: from its distance rho to the axis, ``cos a / (rho / 2)``
and ``max(1 / r, 1 / max(rho / 2, R - r))``): ``|d sigma / ds| <= K``, so no step can jump over a
singular point (where the offsets are tangent, ``sigma = 0``).  A branch ends

* ``"closed"``: the chord of a step passes within twice the chord tolerance of the branch's first
  point, with the tangent there in the marching direction (the first point is not repeated);
* ``"bounds"``: the step leaves the box; the end point is the exact crossing with the box face
  (Newton on ``g0 = g1 = 0, x_j = b``);
* ``"singular"``: ``sigma < 1e-6`` (the offsets are tangent there: a node of the curve, as for
  equal-radius cylinders).  The branch stops at that point, within ~``1e-6 / K`` of the node, and
  is reported, not passed through: the blend is singular there anyway (ball touching both offsets
  at one point), so the caller must split the blend at it (see :attr:`SpineBranch.ends`).

Components are deduplicated: a seed within half a step of an already traced point is skipped.
Instead of the grid, the caller may give seeds (a branch traced for a nearby radius: continuation).

The marching evaluates one point at a time, so it uses :class:`PointField` (the quadrics' signed
distance and normal in plain float arithmetic, the formulas of ``Quadric._project``) and a 3 x 3
Cramer solve: ~20x cheaper per point than the vectorised numpy calls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .errors import BadInputError, NoContactError
from .quadrics import Cone, Cylinder, Plane, Quadric, Sphere, Torus, TWO_PI

__all__ = ["PointField", "SpineBranch", "trace_offset_intersection", "project_to_intersection"]

_GRID_POINTS = 62500  # samples per quadric for the seeds
_MAX_TURN = 0.05  # radians of tangent turn per accepted step
_SING_TOL = 1e-6  # |n0 x n1| below which a branch stops at a singular point
_MAX_POINTS = 200000


@dataclass(frozen=True)
class SpineBranch:
    """One traced component of an intersection curve.

    ``points`` (N, 3) lie on both surfaces (Newton-converged), ``tangents`` (N, 3) are the unit
    tangents ``+-n0 x n1`` oriented along the point order.  ``closed``: a loop (the first point is
    not repeated at the end).  ``ends``: how each end was reached, ``"closed"``, ``"bounds"`` (on a
    box face) or ``"singular"`` (at a point where the surfaces are tangent).
    """

    points: np.ndarray
    tangents: np.ndarray
    closed: bool
    ends: tuple[str, str] = ("", "")

    def __post_init__(self) -> None:
        p = np.array(self.points, dtype=float)
        t = np.array(self.tangents, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2:
            raise ValueError(f"points must have shape (N, 3) with N >= 2, got {p.shape}")
        if t.shape != p.shape:
            raise ValueError(f"tangents must have the shape of points {p.shape}, got {t.shape}")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(t))):
            raise ValueError("points and tangents must be finite")
        p.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "tangents", t)
        object.__setattr__(self, "closed", bool(self.closed))
        object.__setattr__(self, "ends", tuple(self.ends))

    @property
    def length(self) -> float:
        """Polyline length (including the closing segment of a loop)."""
        p = np.vstack([self.points, self.points[:1]]) if self.closed else self.points
        return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


# --------------------------------------------------------------------------- local geometry


def _eval(q0: Quadric, q1: Quadric, x: np.ndarray):
    """Signed distances and unit normals of both quadrics at x (..., 3)."""
    s0, n0, _, _ = q0._project(x)
    s1, n1, _, _ = q1._project(x)
    return s0, s1, n0, n1


class PointField:
    """Signed distance and outward unit normal of one quadric at single points, in plain float
    arithmetic: the same formulas as ``q._project`` (kernel.quadrics: local frame coordinates,
    ``rho = hypot(x, y)``, the meridian projection of each type), ~20x cheaper per point than the
    vectorised call, which the marching and the spine ODE make one point at a time."""

    __slots__ = ("kind", "o", "m", "a", "b", "c")

    def __init__(self, q: Quadric):
        f = q.frame
        self.o = tuple(float(v) for v in f.origin)
        self.m = tuple(tuple(float(v) for v in row) for row in (f.x_dir, f.y_dir, f.z_dir))
        self.a = self.b = self.c = 0.0
        if isinstance(q, Plane):
            self.kind = 0
        elif isinstance(q, Cylinder):
            self.kind, self.a = 1, float(q.radius)
        elif isinstance(q, Cone):
            self.kind, self.a, self.b = 2, float(q._sin), float(q._cos)
        elif isinstance(q, Sphere):
            self.kind, self.a = 3, float(q.radius)
        elif isinstance(q, Torus):
            self.kind, self.a, self.b = 4, float(q.major_radius), float(q.minor_radius)
        else:
            raise BadInputError(f"unsupported surface type {type(q).__name__}")

    def __call__(self, p) -> tuple[float, tuple[float, float, float]]:
        """``(signed distance, (nx, ny, nz))`` at the point p (3 floats)."""
        (X, Y, Z), (ox, oy, oz) = self.m, self.o
        dx, dy, dz = float(p[0]) - ox, float(p[1]) - oy, float(p[2]) - oz
        h = dx * Z[0] + dy * Z[1] + dz * Z[2]
        k = self.kind
        if k == 0:
            return h, Z
        x = dx * X[0] + dy * X[1] + dz * X[2]
        y = dx * Y[0] + dy * Y[1] + dz * Y[2]
        rho = math.hypot(x, y)
        if rho == 0.0:
            cx, cy = 1.0, 0.0
        else:
            cx, cy = x / rho, y / rho
        if k == 1:
            sd, nr, nh = rho - self.a, 1.0, 0.0
        elif k == 2:
            sa, ca = self.a, self.b
            if rho * sa + h * ca >= 0.0:
                sd, nr, nh = rho * ca - h * sa, ca, -sa
            else:
                sd = math.hypot(rho, h)
                nr, nh = rho / sd, h / sd
        elif k == 3:
            sd = math.hypot(rho, h)
            nr, nh = (1.0, 0.0) if sd == 0.0 else (rho / sd, h / sd)
            sd -= self.a
        else:
            dr = rho - self.a
            d = math.hypot(dr, h)
            nr, nh = (1.0, 0.0) if d == 0.0 else (dr / d, h / d)
            sd = d - self.b
        rx, ry = nr * cx, nr * cy
        return sd, (rx * X[0] + ry * Y[0] + nh * Z[0], rx * X[1] + ry * Y[1] + nh * Z[1],
                    rx * X[2] + ry * Y[2] + nh * Z[2])


def _curvature_bound(q: Quadric, x: np.ndarray) -> float:
    """An upper bound of the normal curvatures of q near the foot of x (0 for a plane)."""
    if isinstance(q, Plane):
        return 0.0
    if isinstance(q, (Sphere, Cylinder)):
        return 1.0 / q.radius
    if isinstance(q, Torus):
        # meridian 1 / r; parallel |cos v| / rho <= 1 / rho, rho >= R - r the distance from the
        # axis (with margin, as for the cone: near the inner equator of a nearly horn torus the
        # global bound 1 / (R - r) would stall the marching far from it)
        loc = q.frame.to_local(x)
        rho = math.hypot(loc[0], loc[1])
        return max(1.0 / q.minor_radius, 1.0 / max(0.5 * rho, q.major_radius - q.minor_radius))
    if isinstance(q, Cone):
        loc = q.frame.to_local(x)
        rho = math.hypot(loc[0], loc[1])
        return q._cos / max(0.5 * rho, 1e-300)  # curvature cos(a)/rho of the parallel, with margin
    return 1e300


def _curvature_bound_fn(q: Quadric, field: "PointField"):
    """``x -> _curvature_bound(q, x)`` in plain float arithmetic (the marching calls it per step)."""
    if isinstance(q, (Cone, Torus)):
        c, (X, Y, _), o = q._cos if isinstance(q, Cone) else 0.0, field.m, field.o

        def rho(x):
            dx, dy, dz = x[0] - o[0], x[1] - o[1], x[2] - o[2]
            return math.hypot(dx * X[0] + dy * X[1] + dz * X[2], dx * Y[0] + dy * Y[1] + dz * Y[2])

        if isinstance(q, Cone):
            return lambda x: c / max(0.5 * rho(x), 1e-300)
        big, small = q.major_radius, q.minor_radius
        return lambda x: max(1.0 / small, 1.0 / max(0.5 * rho(x), big - small))
    k = _curvature_bound(q, np.zeros(3))
    return lambda x: k


def project_to_intersection(q0: Quadric, q1: Quadric, x: Any, *, tol: float = 0.0,
                            max_iter: int = 60) -> tuple[np.ndarray, bool]:
    """Minimal-norm Newton ``x <- x - J^T (J J^T)^-1 g`` onto ``g0 = g1 = 0`` (vectorised over
    (..., 3)).  Returns the points and whether each converged (``|g| <= tol``, default
    ``1e-14 * max(1, |x|)``).  Near-tangent surfaces (``det J J^T`` tiny) are damped."""
    x = np.array(x, dtype=float)
    shape = x.shape
    x = x.reshape(-1, 3)
    ok = np.zeros(len(x), dtype=bool)
    for _ in range(max_iter):
        s0, s1, n0, n1 = _eval(q0, q1, x)
        scale = np.maximum(1.0, np.linalg.norm(x, axis=1))
        lim = tol if tol > 0 else 1e-14
        res = np.maximum(np.abs(s0), np.abs(s1))
        ok = res <= lim * (scale if tol <= 0 else 1.0)
        if np.all(ok):
            break
        c = np.sum(n0 * n1, axis=1)
        det = 1.0 - c * c
        det = np.maximum(det, 1e-12)
        a0 = (s0 - c * s1) / det
        a1 = (s1 - c * s0) / det
        step = a0[:, None] * n0 + a1[:, None] * n1
        # damp huge steps (far seeds, near-tangency) to a tenth of the point's scale
        sn = np.linalg.norm(step, axis=1)
        cap = 0.1 * scale + np.abs(s0) + np.abs(s1)
        fac = np.where(sn > cap, cap / np.maximum(sn, 1e-300), 1.0)
        x = x - (fac * (~ok))[:, None] * step
    return x.reshape(shape), ok.reshape(shape[:-1])


# --------------------------------------------------------------------------- seeds


def _param_grid(q: Quadric, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(u, v) sample vectors of q covering the box, counts proportional to the 3-D extents."""
    corners = np.array([[lo[0] if i & 1 == 0 else hi[0], lo[1] if i & 2 == 0 else hi[1],
                         lo[2] if i & 4 == 0 else hi[2]] for i in range(8)])
    loc = q.frame.to_local(corners)
    if isinstance(q, Plane):
        ur = (loc[:, 0].min(), loc[:, 0].max())
        vr = (loc[:, 1].min(), loc[:, 1].max())
        lu, lv = ur[1] - ur[0], vr[1] - vr[0]
    elif isinstance(q, Cylinder):
        ur = (0.0, TWO_PI)
        vr = (loc[:, 2].min(), loc[:, 2].max())
        lu, lv = TWO_PI * q.radius, vr[1] - vr[0]
    elif isinstance(q, Cone):
        vmax = float(np.max(np.linalg.norm(loc, axis=1)))
        ur, vr = (0.0, TWO_PI), (0.0, vmax)
        lu, lv = TWO_PI * vmax * q._sin, vmax
    elif isinstance(q, Sphere):
        ur, vr = (0.0, TWO_PI), (-0.5 * math.pi, 0.5 * math.pi)
        lu, lv = TWO_PI * q.radius, math.pi * q.radius
    elif isinstance(q, Torus):
        ur, vr = (0.0, TWO_PI), (0.0, TWO_PI)
        lu, lv = TWO_PI * (q.major_radius + q.minor_radius), TWO_PI * q.minor_radius
    else:
        raise BadInputError(f"unsupported surface type {type(q).__name__}")
    if not (lu > 0 and lv > 0):
        return None
    nu = int(np.clip(math.sqrt(_GRID_POINTS * lu / lv), 16, _GRID_POINTS // 16))
    nv = int(np.clip(_GRID_POINTS // nu, 16, _GRID_POINTS // 16))
    return np.linspace(*ur, nu), np.linspace(*vr, nv)


def _seeds_on(qa: Quadric, qb: Quadric, lo: np.ndarray, hi: np.ndarray, margin: float):
    """Seeds from sign changes of qb's signed distance along qa's grid edges; also the grid
    points of smallest |g_b| (used to diagnose tangential contact)."""
    grid = _param_grid(qa, lo, hi)
    if grid is None:
        return np.empty((0, 3)), None
    u, v = grid
    uu, vv = np.meshgrid(u, v, indexing="ij")
    pts = qa.point(uu, vv)
    inside = np.all((pts >= lo - margin) & (pts <= hi + margin), axis=-1)
    g = qb.signed_distance(pts)
    seeds = []
    for axis in (0, 1):
        ga = np.moveaxis(g, axis, 0)
        pa = np.moveaxis(pts, axis, 0)
        ia = np.moveaxis(inside, axis, 0)
        a, b = ga[:-1], ga[1:]
        mask = (np.sign(a) != np.sign(b)) & ia[:-1] & ia[1:]
        if np.any(mask):
            ta = a[mask] / (a[mask] - b[mask])
            seeds.append(pa[:-1][mask] + ta[:, None] * (pa[1:][mask] - pa[:-1][mask]))
    best = None
    if np.any(inside):
        gi = np.where(inside, np.abs(g), np.inf)
        k = np.unravel_index(np.argmin(gi), gi.shape)
        best = pts[k]
    return (np.vstack(seeds) if seeds else np.empty((0, 3))), best


# --------------------------------------------------------------------------- marching


def _cross(a, b) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _solve3(r0, r1, r2, rhs) -> tuple[float, float, float] | None:
    """The solution of the 3 x 3 system with rows r0, r1, r2 (Cramer's rule via cross products)."""
    c12, c20, c01 = _cross(r1, r2), _cross(r2, r0), _cross(r0, r1)
    det = r0[0] * c12[0] + r0[1] * c12[1] + r0[2] * c12[2]
    if det == 0.0 or not math.isfinite(det):
        return None
    a, b, c = rhs
    return tuple((a * c12[i] + b * c20[i] + c * c01[i]) / det for i in range(3))


class _Tracer:
    def __init__(self, q0: Quadric, q1: Quadric, lo: np.ndarray, hi: np.ndarray, step: float,
                 max_turn: float = _MAX_TURN):
        self.q0, self.q1 = q0, q1
        self.max_turn = max_turn
        self.f0, self.f1 = PointField(q0), PointField(q1)
        self.lo, self.hi = lo, hi
        self.lo_t, self.hi_t = tuple(float(v) for v in lo), tuple(float(v) for v in hi)
        self.k0, self.k1 = _curvature_bound_fn(q0, self.f0), _curvature_bound_fn(q1, self.f1)
        self.hmax = step
        self.chord = 1e-3 * step * (max_turn / _MAX_TURN) ** 2  # the sagitta grows as turn^2
        self.hmin = 1e-9 * step
        self.scale = max(1.0, float(np.max(np.abs(np.concatenate([lo, hi])))))

    def tangent(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        t = _cross(self.f0(x)[1], self.f1(x)[1])
        s = math.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
        t = np.array(t)
        return (t / s if s > 0 else t), s

    def curvature(self, x: np.ndarray) -> float:
        return self.k0(x) + self.k1(x)

    def inside(self, x: np.ndarray, slack: float = 0.0) -> bool:
        lo, hi = self.lo_t, self.hi_t
        return all(lo[i] - slack <= x[i] <= hi[i] + slack for i in range(3))

    def correct(self, xp: np.ndarray, t: np.ndarray, face: tuple[int, float] | None = None):
        """Newton on g0 = g1 = 0 plus t.(x - xp) = 0 (or x_j = b on a box face)."""
        xp = [float(v) for v in xp]
        x = list(xp)
        tol = 4e-16 * max(1.0, max(abs(v) for v in xp))
        if face is None:
            row = tuple(float(v) for v in t)
        else:
            j, b = face
            row = tuple(1.0 if i == j else 0.0 for i in range(3))
        for it in range(12):
            s0, n0 = self.f0(x)
            s1, n1 = self.f1(x)
            if face is None:
                c = row[0] * (x[0] - xp[0]) + row[1] * (x[1] - xp[1]) + row[2] * (x[2] - xp[2])
            else:
                c = x[j] - b
            if max(abs(s0), abs(s1), abs(c)) <= tol and it > 0:
                return np.array(x), True
            dx = _solve3(n0, n1, row, (-s0, -s1, -c))
            if dx is None:
                return np.array(x), False
            x = [x[i] + dx[i] for i in range(3)]
            if not all(math.isfinite(v) for v in x):
                return np.array(x), False
            if math.sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]) <= 1e-16 * self.scale:
                break
        s0, s1 = self.f0(x)[0], self.f1(x)[0]
        return np.array(x), max(abs(s0), abs(s1)) <= 1e3 * tol

    def clip(self, x: np.ndarray, xn: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The crossing of the curve with the box face that the chord x -> xn crosses first."""
        d = xn - x
        taus = []
        for j in range(3):
            if xn[j] > self.hi[j] and d[j] > 0:
                taus.append(((self.hi[j] - x[j]) / d[j], j, self.hi[j]))
            if xn[j] < self.lo[j] and d[j] < 0:
                taus.append(((self.lo[j] - x[j]) / d[j], j, self.lo[j]))
        tau, j, b = min(taus)
        xp = x + max(tau, 0.0) * d
        xc, ok = self.correct(xp, t, face=(j, b))
        if not ok or not self.inside(xc, 1e-9 * self.scale):
            # fall back to bisection on the traced arc (corner of the box, or Newton failure)
            a, c = 0.0, 1.0
            for _ in range(60):
                m = 0.5 * (a + c)
                xm, okm = self.correct(x + m * d, d / np.linalg.norm(d))
                if okm and self.inside(xm):
                    a = m
                else:
                    c = m
            xc, _ = self.correct(x + a * d, d / np.linalg.norm(d))
        return xc

    def march(self, x0: np.ndarray, direction: float, close_to: np.ndarray | None):
        """March from x0; returns (points, tangents, end kind). ``close_to``: loop start."""
        x = x0
        t, sig = self.tangent(x)
        t = direction * t
        pts, tans = [x], [t]
        h = self.hmax * 0.25
        travelled = 0.0
        while len(pts) < _MAX_POINTS:
            if sig < _SING_TOL:
                return pts, tans, "singular"
            k = self.curvature(x)
            hlim = self.hmax if k == 0 else min(self.hmax, 0.5 * sig / k)
            h = min(h, hlim)
            if h < self.hmin:
                if sig < 1e-3:
                    return pts, tans, "singular"
                raise NoContactError(f"the intersection tracing stalled at {x.tolist()} (step {h:.3g})")
            xc, ok = self.correct(x + h * t, t)
            if not ok:
                h *= 0.5
                continue
            tn, sn = self.tangent(xc)
            if tn @ t < 0:
                tn = -tn
            cr = _cross(t, tn)
            turn = math.atan2(math.sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]), float(t @ tn))
            sag = turn * h / 8.0
            chord = math.dist(xc, x)
            if turn > self.max_turn or sag > self.chord or chord > 1.5 * h:
                h *= 0.5
                continue
            if not self.inside(xc):
                xe = self.clip(x, xc, t)
                te, _ = self.tangent(xe)
                if te @ t < 0:
                    te = -te
                if np.linalg.norm(xe - x) > 1e-12 * self.scale:
                    pts.append(xe)
                    tans.append(te)
                else:
                    pts[-1], tans[-1] = xe, te
                return pts, tans, "bounds"
            if close_to is not None and travelled > 2.0 * h and len(pts) >= 3:
                d = xc - x
                dd = float(d @ d)
                tau = float((close_to - x) @ d) / dd
                if 0.0 <= tau <= 1.0 + 1e-9:
                    dist = np.linalg.norm(close_to - (x + tau * d))
                    if dist <= 2.0 * self.chord + 1e-12 * self.scale:
                        if np.linalg.norm(close_to - x) < 0.1 * h and len(pts) > 3:
                            pts.pop()
                            tans.pop()
                        return pts, tans, "closed"
            travelled += chord
            pts.append(xc)
            tans.append(tn)
            x, t, sig = xc, tn, sn
            grow = 2.0 if turn == 0 else min(2.0, math.sqrt(self.chord / max(sag, 1e-300)), self.max_turn / turn)
            h = min(self.hmax, h * max(1.0, 0.9 * grow))
        raise NoContactError(f"the intersection tracing did not end after {_MAX_POINTS} points")


def _check_bounds(bounds: Any) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(bounds, dict):
        try:
            bounds = (bounds["min"], bounds["max"])
        except KeyError:
            raise BadInputError(f"bounds must have 'min' and 'max', got {sorted(bounds)}") from None
    try:
        lo, hi = (np.array(b, dtype=float) for b in bounds)
    except (TypeError, ValueError):
        raise BadInputError(f"bounds must be a pair (min, max) of 3-vectors, got {bounds!r}") from None
    if lo.shape != (3,) or hi.shape != (3,) or not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise BadInputError(f"bounds must be a pair (min, max) of finite 3-vectors, got {bounds!r}")
    if not np.all(lo < hi):
        raise BadInputError(f"bounds must have min < max in every coordinate, got min {lo.tolist()}, "
                            f"max {hi.tolist()}")
    return lo, hi


def trace_offset_intersection(q0: Quadric, q1: Quadric, bounds: Any, *, step: float | None = None,
                              near: Sequence[float] | None = None, seeds: Any = None,
                              max_turn: float = _MAX_TURN) -> list[SpineBranch]:
    """Every component of ``q0 ∩ q1`` inside the box ``bounds = (min, max)`` (or the one nearest
    ``near``), traced as :class:`SpineBranch` polylines (see the module docstring for the method).

    ``q0``, ``q1`` are the quadrics to intersect (for a blend: the offsets).  ``step`` is the
    largest marching step (default: box diagonal / 64; the steps adapt to curvature below it).
    ``seeds`` (M, 3): points near the curve to start from instead of the parameter-grid seeds
    (e.g. a branch traced for a nearby radius: only the components they lead to are traced).
    ``max_turn``: the largest tangent turn per step (radians, default 0.05; the chord tolerance
    scales with its square), larger for a coarse, cheap trace.
    Raises :class:`NoContactError` when the surfaces do not meet in the box, or only touch
    tangentially at isolated points (with ``seeds``: when none of them reaches the curve).
    """
    for q in (q0, q1):
        if not isinstance(q, Quadric):
            raise BadInputError(f"q0 and q1 must be Quadric instances, got {type(q).__name__}")
    lo, hi = _check_bounds(bounds)
    diag = float(np.linalg.norm(hi - lo))
    if step is None:
        step = diag / 64.0
    step = float(step)
    if not (math.isfinite(step) and step > 0):
        raise BadInputError(f"step must be a positive number, got {step!r}")
    if not (isinstance(max_turn, (int, float)) and 0 < max_turn <= 1.0):
        raise BadInputError(f"max_turn must be in (0, 1] radians, got {max_turn!r}")
    if near is not None:
        near = np.array(near, dtype=float)
        if near.shape != (3,) or not np.all(np.isfinite(near)):
            raise BadInputError(f"near must be a finite 3-vector, got {near!r}")
    names = f"{q0.kind} and {q1.kind}"
    margin = 1e-9 * diag
    raw, bests = [], []
    if seeds is not None:
        raw = np.array(seeds, dtype=float).reshape(-1, 3)
        if not np.all(np.isfinite(raw)):
            raise BadInputError("seeds must be finite points")
    else:
        for qa, qb in ((q0, q1), (q1, q0)):
            s, best = _seeds_on(qa, qb, lo, hi, margin)
            raw.append(s)
            if best is not None:
                bests.append(best)
        raw = np.vstack(raw)
    seeds = np.empty((0, 3))
    if len(raw):
        proj, ok = project_to_intersection(q0, q1, raw)
        inside = np.all((proj > lo) & (proj < hi), axis=1)
        seeds = proj[ok & inside]
    if len(seeds) == 0:
        _diagnose_tangency(q0, q1, bests, lo, hi, names)
        raise NoContactError(f"the surfaces {names} do not meet inside the bounds "
                             f"[{lo.tolist()}, {hi.tolist()}]")
    tracer = _Tracer(q0, q1, lo, hi, step, float(max_turn))
    branches: list[SpineBranch] = []
    traced = np.empty((0, 3))
    touching = None
    for s in seeds:
        if len(traced) and np.min(np.linalg.norm(traced - s, axis=1)) <= 0.6 * step:
            continue
        _, sig = tracer.tangent(s)
        if sig < _SING_TOL:
            touching = s
            continue
        fp, ft, fend = tracer.march(s, 1.0, s)
        if fend == "closed":
            branch = SpineBranch(np.array(fp), np.array(ft), True, ("closed", "closed"))
        else:
            bp, bt, bend = tracer.march(s, -1.0, None)
            pts = np.vstack([np.array(bp[:0:-1]), np.array(fp)]) if len(bp) > 1 else np.array(fp)
            tans = np.vstack([-np.array(bt[:0:-1]), np.array(ft)]) if len(bt) > 1 else np.array(ft)
            if len(pts) < 2:
                continue
            branch = SpineBranch(pts, tans, False, (bend, fend))
        branches.append(branch)
        traced = np.vstack([traced, _densify(branch, 0.5 * step)])
    if not branches:
        where = "" if touching is None else f" near {np.round(touching, 9).tolist()}"
        raise NoContactError(f"the surfaces {names} only touch tangentially{where} (normals parallel): "
                             f"no intersection curve inside the bounds")
    if near is not None:  # the component passing closest to `near` (distance to its polyline)
        dist = [float(np.min(np.linalg.norm(_densify(b, 0.05 * step) - near, axis=1))) for b in branches]
        branches = [branches[int(np.argmin(dist))]]
    return branches


def _densify(branch: SpineBranch, spacing: float) -> np.ndarray:
    """Polyline points with extra points so that consecutive ones are at most ``spacing`` apart."""
    p = np.vstack([branch.points, branch.points[:1]]) if branch.closed else branch.points
    out = [p[:1]]
    for a, b in zip(p[:-1], p[1:]):
        n = max(1, int(math.ceil(np.linalg.norm(b - a) / spacing)))
        out.append(a + np.linspace(0, 1, n + 1)[1:, None] * (b - a))
    return np.vstack(out)


def _diagnose_tangency(q0: Quadric, q1: Quadric, bests: list, lo: np.ndarray, hi: np.ndarray,
                       names: str) -> None:
    """Raise NoContactError naming the point if the surfaces touch tangentially inside the box."""
    diag = float(np.linalg.norm(hi - lo))
    for b in bests:
        x, _ = project_to_intersection(q0, q1, b, max_iter=200)
        s0, s1, n0, n1 = _eval(q0, q1, x)
        res = max(abs(float(s0)), abs(float(s1)))
        if res <= 1e-7 * max(1.0, diag) and np.all(x >= lo) and np.all(x <= hi):
            sig = float(np.linalg.norm(np.cross(n0, n1)))
            raise NoContactError(
                f"the surfaces {names} only touch tangentially near {np.round(x, 9).tolist()} "
                f"(normals parallel to {sig:.1e}): no intersection curve inside the bounds")
