"""Certified rational B-spline approximation of a general rolling-ball blend (canal_digest F.4).

Input: two quadrics ``q0, q1``, the ball radius ``R``, ``ball_side`` (the ball centre lies at signed
distance ``ball_side[k] * R`` from ``q_k``, i.e. on the offset ``o_k = q_k.offset(ball_side[k] R)``)
and one traced component of ``o0 ∩ o1`` (:class:`kernel.offset_intersection.SpineBranch`).

Construction.

1. **Exact spine, uniformising parameter.**  The spine is the integral curve of
   ``dm / dtau = grad F0 x grad F1`` (``F_k`` the implicit equations of the offsets) through the
   branch's first point, integrated by DOP853 (rtol = atol = 1e-13, dense output) up to the event
   plane through the branch's last point (a loop: back through its first point; of all the
   crossings of that plane the one at the point itself: a long loop can cross the plane elsewhere
   in the same direction).  For two quadrics
   the curve is an elliptic quartic and this ``tau`` is its uniformising parameter (``dx / V_x`` is
   the holomorphic differential of a complete intersection of two quadrics): the coordinates are
   elliptic (meromorphic) functions of ``tau``, far easier to fit than in arc length, whose
   square-root speed adds branch points near the real axis (along the pipe tee: 24 instead of 34
   spans at 1e-6).  ``|grad F|`` is constant on planes, spheres and cylinders, so the field is
   ``n0 x n1`` times the distance from the apex for each cone (a torus uses its quartic's
   gradient: a smooth, not uniformising, parameter).  Every sample ``m(tau)`` is pulled onto both
   offsets by minimal-norm Newton (a step normal to the curve).  The fit parameter is
   ``t = tau / tau_end`` in [0, 1].
2. **Exact sections.**  The contact points ``c_k = q_k.closest_point(m)`` are exact (the feet of the
   ball centre; their normals are the quadric normals).  With ``a = c0 - m``, ``b = c1 - m`` and
   half-angle ``h`` (``cos 2h = a.b / R^2``) the section is the shorter arc of the ball's great
   circle from ``c0`` to ``c1``, the rational quadratic with homogeneous rows ``(c0, 1)``,
   ``(c m + (a + b) / 2, c)``, ``(c c1, c)`` where ``c = cos^2 h = (R^2 + a.b) / (2 R^2)``: the
   middle pole is the tangents' intersection ``m + (a + b) / (2 cos^2 h)``, and
   ``w1^2 / (w0 w2) = cos^2 h``, so the arc is exact (canal_digest F.2(b)'s weights
   ``w0 = rho^2, w1 = w2 = |M - C|^2``, divided by ``R^2``: correct, and asymmetric in v).  The rows
   are polynomials in ``m, c0, c1`` (no square root), so for planes, spheres and cylinders, whose
   feet are rational in ``m``, they are elliptic functions of ``tau`` too.  If the largest arc
   exceeds 170 degrees (OCC splits above 150; but the single polynomial span fits much better:
   at 158 degrees 32 x 3 poles instead of 54 x 5 split) it is split at its midpoint
   ``m + R (a + b)/|a + b|`` into two symmetric arcs (rows ``(c0, 1)``, ``(cos g m + (a' + b') /
   (2 cos g), cos g)``, ``(c_mid, 1)``, ... with ``g`` each half's half-angle; 5 rows, knots
   [0, 1/2, 1], multiplicities [3, 2, 3]).  The across direction is ``v`` in [0, 1]: ``v = 0`` is on
   ``q0``, ``v = 1`` on ``q1``.
3. **Fit.**  Each homogeneous row (4 coordinates) is fitted along ``t`` by least squares (normal
   equations assembled from the p + 1 non-zero basis functions per sample and solved by banded
   Cholesky, the cyclic corner of a periodic spline through a p x p Schur complement; at least 4
   points per span and twice the pole count) with a degree-``p`` B-spline:
   periodic for a loop (the surface is periodic in ``u``, no seam; ``kernel.bspline.to_clamped``
   gives a clamped form with its seam at t = 0 if needed), clamped otherwise.  The knots
   equidistribute the density ``(max |D^4 rows|)^(1/4)`` (4th differences of the exact rows on
   256 probe points, smoothed, floored at 1/5 of the mean): high derivatives are dominated by the
   nearest complex singularities, so knots gather where those are close (pipe tee at 1e-6: 24
   spans instead of 29 with uniform knots).  The first boundary row has weight exactly 1.  The span count is searched (secant on ``log err`` against
   ``log n``, then bisection) for the smallest one whose envelope error (8 points per span x 9
   across) is at most ``0.4 tolerance``; the degree is the one of the three highest odd degrees
   up to ``max_degree`` (7, 9, 11 by default) with the fewest poles: the highest is searched
   first, a lower one is tried only at the largest span count that would not need more poles and
   searched further only if that count meets the target.
4. **Pcurves.**  The contacts' exact (u, v) on each quadric (``closest_point``; periodic parameters
   unwrapped) are fitted by clamped degree-``p`` B-splines, on the surface's knots first, then
   with doubled, density-adapted spans until ``q.point(pcurve)`` is within ``tolerance / 4`` of the
   exact contacts.
5. **Certificate** (an a-posteriori *estimate*, not a proof).  ``measured`` is the envelope error
   (JOBS.md ``blend``; :func:`kernel.envelope.envelope_error`'s definition) on a grid of 32 points
   per span along ``t`` (8 times the fit points) and 33 across, with the signed errors
   ``e_k = g_k(p + s R n) - ball_side[k] R``.  ``bound = 2 (max |e| + (max |D_t^2 e| +
   max |D_v^2 e|) / 8)`` with ``D^2`` the grid's second differences: the max of a smooth function
   between grid nodes exceeds the node max by at most ``h^2 max|e''| / 8 ~ max|D^2 e| / 8``, and the
   factor 2 is a safety margin.  It estimates the sup-norm error over the whole surface; it is not
   a proven bound.  The certificate is ``require()``d: a missed tolerance raises
   :class:`ToleranceUnreachableError`.
6. **Largest feasible radius** (:func:`general_max_radius`).  A radius is feasible
   (:func:`general_feasibility`) when both offsets exist, their intersection is traced in the
   bounds without a singular point, every spine point is at the radius from both quadrics (not on
   the spherical cap of a positive cone offset), ``radius * curvature < 1`` along the spine (the
   pipe does not fold) and every section arc is below 180 degrees; the spine is traced coarsely
   (0.3 rad of tangent turn per step) and the curvature and arc maxima refined between the traced
   points.  The limit is bracketed by doubling / halving and closed in by regula falsi on the
   margin ``max(radius * curvature - 1, arc / pi - 1)``, to 1e-6 relative.  The curvature
   criterion is the pipe's (conservative: only the part of the circle inside the section arc
   matters for the blend face).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Sequence

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import cho_factor, cho_solve, solveh_banded

from .certify import Certificate
from .envelope import grid_points_normals
from .errors import BadInputError, NoContactError, ToleranceUnreachableError, UnsupportedError
from .nurbs import MAX_DEGREE, NurbsCurve, NurbsSurface, _Direction
from .offset_intersection import PointField, SpineBranch, project_to_intersection
from .quadrics import Cone, Quadric, Torus

__all__ = ["FittedBlend", "Section", "exact_spine", "exact_sections", "fit_rolling_ball", "general_feasibility",
           "general_max_radius"]

_SPLIT_ANGLE = math.radians(170.0)  # arcs above this get two spans (the single span's middle
# weight cos^2 h is then below 0.0076; single spans fitted far better than split ones up to here)
_FIT_PER_SPAN = 4  # least-squares points per span
_REFINE_PER_SPAN, _REFINE_ACROSS = 8, 9  # envelope check while choosing the span count
_CHECK_PER_SPAN, _CHECK_ACROSS = 32, 33  # the certificate's grid
_TARGET = 0.4  # the refinement aims at this fraction of the tolerance (the estimate doubles it)
_MAX_SPANS = 1000
_COARSE_TURN = 0.3  # tangent turn per step when tracing for the radius limit (maxima refined after)
_PARAMETER = "elliptic"  # "elliptic": d m / d tau = grad F0 x grad F1; "arc": arc length
_DENSITY_POWER = 1.0  # knot density |D^4|^(power/4): plain equidistribution measured best (with the
# elliptic parameter and polynomial rows; with arc length and square-root weights power 2 did)


@dataclass(frozen=True)
class FittedBlend:
    """A fitted rolling-ball blend face.

    ``surface``: u = along the spine (``t`` in [0, 1], periodic for a loop), v = across in [0, 1]
    (``v = 0`` touches ``quadrics[0]``, ``v = 1`` ``quadrics[1]``).  ``spine``: the ball centres,
    3-D B-spline over the same ``t``.  ``contacts``: the boundary iso-curves ``v = 0, 1`` (3-D, the
    surface's own boundary pole rows: polynomial at ``v = 0``, rational at ``v = 1`` with weights
    ``cos^2 h`` unless the arcs are split).  ``pcurves``: the contacts in each quadric's (u, v)
    (OCC parametrisation, as ``closest_point``), clamped over [0, 1] even for loops (a periodic
    parameter is unwrapped, so a closed contact may end 2 pi away from its start).
    ``pcurve_deviation``: max 3-D distance between ``q_k.point(pcurve_k(t))`` and ``contacts[k](t)``
    on a dense sample.  ``contact_gap``: max |signed distance| of the contacts from their quadric
    (of the order of the envelope error: the boundaries are fitted like the other rows).
    ``max_arc_deg``: the largest section arc; ``closed``: the spine is a loop.
    """

    surface: NurbsSurface
    spine: NurbsCurve
    contacts: tuple[NurbsCurve, NurbsCurve]
    pcurves: tuple[NurbsCurve, NurbsCurve]
    across: str
    certificate: Certificate
    pcurve_deviation: tuple[float, float] = (0.0, 0.0)
    contact_gap: tuple[float, float] = (0.0, 0.0)
    max_arc_deg: float = 0.0
    closed: bool = False


# --------------------------------------------------------------------------- exact spine and sections


@dataclass(frozen=True)
class _Spine:
    """The exact spine ``m(t)``, ``t = tau / length`` (``length``: the end value of the ODE's
    parameter ``tau``, arc length only with ``_PARAMETER = "arc"``)."""

    offsets: tuple[Quadric, Quadric]
    length: float
    closed: bool
    sol: Any = field(repr=False)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Exact spine points at the normalised parameter t in [0, 1] (vectorised)."""
        t = np.asarray(t, dtype=float)
        s = np.clip(t, 0.0, 1.0) * self.length
        x = self.sol(s.ravel()).T
        x, ok = project_to_intersection(*self.offsets, x)
        if not np.all(ok):
            raise NoContactError("the spine could not be projected onto both offsets (near a singular point)")
        return x.reshape(t.shape + (3,))


def exact_spine(offsets: tuple[Quadric, Quadric], branch: SpineBranch) -> _Spine:
    """The spine through ``branch`` as an exact curve of the parameter of module step 1
    (``_PARAMETER = "arc"`` selects arc length instead, for comparison)."""
    o0, o1 = offsets
    pts, tans = branch.points, branch.tangents
    m0, t0 = pts[0], tans[0]

    f0, f1 = PointField(o0), PointField(o1)
    g0, g1 = _gradient_scale_fn(o0), _gradient_scale_fn(o1)

    def speed(x):
        n0, n1 = f0(x)[1], f1(x)[1]
        k = g0(x) * g1(x)
        return np.array([k * (n0[1] * n1[2] - n0[2] * n1[1]), k * (n0[2] * n1[0] - n0[0] * n1[2]),
                         k * (n0[0] * n1[1] - n0[1] * n1[0])])

    sign = 1.0 if speed(m0) @ t0 >= 0 else -1.0

    if _PARAMETER == "arc":
        def rhs(s, x):
            t = speed(x)
            return sign * t / max(np.linalg.norm(t), 1e-300)
        est = branch.length
    else:
        def rhs(s, x):
            return sign * speed(x)
        seg = np.diff(np.vstack([pts, pts[:1]]) if branch.closed else pts, axis=0)
        mid = 0.5 * (np.vstack([pts, pts[:1]])[1:] + pts) if branch.closed else 0.5 * (pts[1:] + pts[:-1])
        est = float(sum(np.linalg.norm(d) / max(np.linalg.norm(speed(x)), 1e-300) for d, x in zip(seg, mid)))
    if branch.closed:
        target, tdir = m0, t0
        start_check = 0.75 * est
    else:
        target, tdir = pts[-1], tans[-1]
        start_check = 0.5 * est
    # The end is the crossing of the plane through `target` normal to `tdir` *at* `target`: a long
    # loop or arc may cross that (infinite) plane elsewhere in the same direction, so every
    # crossing is recorded and the one nearest the target kept (a terminal event stopped the
    # cylinder-cone loop there, 5 units short of its start: the fit then chased a jump).
    near_tol = 1e-6 * max(1.0, float(np.max(np.abs(pts))))

    def end_event(s, x):
        if s < start_check:
            return -1.0
        return float((x - target) @ tdir)

    end_event.terminal = False
    end_event.direction = 1.0
    s0 = 0.0
    y0 = m0
    segments = []
    length = None
    for stop in (1.05, 1.5, 2.5):  # est is the polyline's estimate: accurate to ~1e-4 relative
        sol = solve_ivp(rhs, (s0, stop * est + 1e-9), y0, method="DOP853", rtol=1e-13, atol=1e-13,
                        dense_output=True, events=end_event)
        if sol.status < 0:
            break
        segments.append((s0, sol.sol))
        te, ye = sol.t_events[0], sol.y_events[0]
        if len(te):
            dist = np.linalg.norm(ye - target, axis=1)
            i = int(np.argmin(dist))
            if dist[i] <= near_tol:
                length = float(te[i])
                break
        s0, y0 = float(sol.t[-1]), sol.y[:, -1]
    if length is None:
        raise NoContactError("the spine integration did not reach the branch end (singular spine?)")
    return _Spine((o0, o1), length, branch.closed, _Pieces(segments))


class _Pieces:
    """The dense outputs of consecutive integration segments ``[(start, OdeSolution), ...]`` as
    one vectorised callable.  DOP853's dense output is a polynomial of degree 7 on each step, so
    each step is resampled once at 8 Chebyshev points and evaluated by Horner's rule on all
    parameters at once (OdeSolution loops over the steps in Python: ~100 calls per evaluation).
    The resampling is checked at a ninth point of every step; if it does not reproduce the dense
    output (another interpolant), the OdeSolutions are called directly."""

    _DEG = 7
    _NODES = np.cos(np.pi * (np.arange(_DEG + 1) + 0.5) / (_DEG + 1))  # in (-1, 1)
    _VINV = np.linalg.inv(np.vander(_NODES, _DEG + 1, increasing=True))

    def __init__(self, segments):
        self.starts = np.array([s for s, _ in segments])
        self.sols = [f for _, f in segments]
        self.coef = None
        try:
            ts = [np.asarray(f.ts, dtype=float) for f in self.sols]
            items = [(t0, t1, it) for f, t in zip(self.sols, ts) for t0, t1, it in zip(t[:-1], t[1:], f.interpolants)]
        except AttributeError:
            return
        lo = np.array([min(t0, t1) for t0, t1, _ in items])
        hi = np.array([max(t0, t1) for t0, t1, _ in items])
        coef = np.empty((len(items), self._DEG + 1, 3))
        worst, size = 0.0, 1.0
        check = np.array([0.3])
        for k, (a, b, it) in enumerate(items):
            mid, half = 0.5 * (a + b), 0.5 * (b - a)
            y = np.asarray(it(mid + half * np.append(self._NODES, check))).T  # (9, 3)
            coef[k] = self._VINV @ y[:-1]
            got = np.polynomial.polynomial.polyval(check[0], coef[k])
            worst = max(worst, float(np.max(np.abs(got - y[-1]))))
            size = max(size, float(np.max(np.abs(y))))
        if worst <= 1e-13 * size:
            self.lo, self.hi, self.coef = lo, hi, coef

    def __call__(self, s: np.ndarray) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if self.coef is not None:
            k = np.clip(np.searchsorted(self.lo, s, side="right") - 1, 0, len(self.lo) - 1)
            x = (s - 0.5 * (self.lo[k] + self.hi[k])) / (0.5 * (self.hi[k] - self.lo[k]))
            c = self.coef[k]
            y = c[:, -1]
            for j in range(self._DEG - 1, -1, -1):
                y = y * x[:, None] + c[:, j]
            return y.T
        if len(self.sols) == 1:
            return self.sols[0](s)
        k = np.clip(np.searchsorted(self.starts, s, side="right") - 1, 0, len(self.sols) - 1)
        out = np.empty((3, len(s)))
        for j in np.unique(k):
            out[:, k == j] = self.sols[j](s[k == j])
        return out


def _gradient_scale_fn(q: Quadric):
    """``x -> |grad F|`` of the implicit equation ``F`` of ``q`` at a point x on it, up to a constant
    factor: 1 for planes, spheres and cylinders (``|grad F|`` is constant on them), the distance
    from the apex for a cone (``F = cos^2 a |y|^2 - (y.Z)^2``, ``|grad F| = 2 sin a cos a |y|``),
    and ``|grad F| / (4 R)`` for a torus (``F = (|y|^2 + R^2 - r^2)^2 - 4 R^2 rho^2``).  Plain float
    arithmetic: it is called once per ODE right-hand side."""
    if isinstance(q, Cone):
        ax, ay, az = (float(v) for v in q.apex)
        return lambda x: math.sqrt((x[0] - ax) ** 2 + (x[1] - ay) ** 2 + (x[2] - az) ** 2)
    if isinstance(q, Torus):
        (ox, oy, oz), Z = (float(v) for v in q.frame.origin), tuple(float(v) for v in q.frame.z_dir)
        big, small = q.major_radius, q.minor_radius

        def torus(x):
            dx, dy, dz = x[0] - ox, x[1] - oy, x[2] - oz
            h = dx * Z[0] + dy * Z[1] + dz * Z[2]
            yy = dx * dx + dy * dy + dz * dz
            a = 4.0 * (yy + big * big - small * small)
            b = 8.0 * big * big
            # g = a y - b (y - h Z): |g|^2 = (a - b)^2 |y|^2 + (2 (a - b) b + b^2) h^2
            g2 = (a - b) ** 2 * yy + (2.0 * (a - b) * b + b * b) * h * h
            return math.sqrt(max(g2, 0.0)) / (4.0 * big)

        return torus
    return lambda x: 1.0


@dataclass(frozen=True)
class Section:
    """Exact sections at sample parameters: spine points ``m``, contacts ``c0, c1``, their quadric
    parameters ``uv0, uv1`` and the arc angles ``angle`` (radians)."""

    m: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    uv0: np.ndarray
    uv1: np.ndarray
    angle: np.ndarray


def exact_sections(quadrics: tuple[Quadric, Quadric], m: np.ndarray) -> Section:
    """Contact points (the feet of the ball centres ``m`` on each quadric, exact) and arc angles."""
    c0, uv0 = quadrics[0].closest_point(m)
    c1, uv1 = quadrics[1].closest_point(m)
    a, b = c0 - m, c1 - m
    ang = np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))
    return Section(m, c0, c1, uv0, uv1, ang)


def _rows(sec: Section, radius: float, split: bool) -> np.ndarray:
    """Homogeneous section rows (n, k, 4): k = 3 (one arc) or 5 (two arcs)."""
    m, c0, c1 = sec.m, sec.c0, sec.c1
    a, b = c0 - m, c1 - m
    s = a + b
    ns = np.linalg.norm(s, axis=-1)
    if np.any(ns <= 1e-9 * radius):
        raise UnsupportedError("a section arc reaches 180 degrees (the contacts are antipodal on the ball): "
                               "the blend is not defined there")
    one = np.ones(m.shape[:-1] + (1,))

    def mid(p, q, ch):
        # tangent intersection of the arc p -> q (on the ball) and its weight cos(h)
        e = (p - m) + (q - m)
        return np.concatenate([ch[..., None] * m + e / (2.0 * ch[..., None]), ch[..., None]], axis=-1)

    if not split:
        # w0 = 1, w1 = w2 = cos^2 h = (R^2 + a.b) / (2 R^2): polynomial in m, c0, c1 (no square
        # root), the digest's F.2(b) weights divided by R^2
        c2 = (radius * radius + np.sum(a * b, axis=-1)) / (2.0 * radius * radius)
        return np.stack([np.concatenate([c0, one], -1),
                         np.concatenate([c2[..., None] * m + 0.5 * s, c2[..., None]], -1),
                         np.concatenate([c2[..., None] * c1, c2[..., None]], -1)], axis=-2)
    cm = m + radius * s / ns[..., None]
    ch0 = np.linalg.norm((c0 - m) + (cm - m), axis=-1) / (2.0 * radius)
    ch1 = np.linalg.norm((cm - m) + (c1 - m), axis=-1) / (2.0 * radius)
    return np.stack([np.concatenate([c0, one], -1), mid(c0, cm, ch0), np.concatenate([cm, one], -1),
                     mid(cm, c1, ch1), np.concatenate([c1, one], -1)], axis=-2)


# --------------------------------------------------------------------------- fitting


def _density(spine: "_Spine", quadrics, radius: float, split: bool, n_probe: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """Knot density along t: ``(max |D^4 rows|^(1/4))^_DENSITY_POWER`` on a probe grid (4th
    differences of the exact homogeneous rows), smoothed and floored at 1/5 of its mean.  High
    derivatives of the rows grow like ``k! / d(t)^(k+1)`` with ``d`` the distance to the nearest
    complex singularity of the spine, so ``|f^(k)|^(1/k) ~ 1/d`` has the same shape for every k:
    equidistributing it (power 1) balances the spans' errors for any degree."""
    periodic = spine.closed
    t = np.linspace(0.0, 1.0, n_probe, endpoint=not periodic)
    f = _rows(exact_sections(quadrics, spine(t)), radius, split).reshape(n_probe, -1)
    return t, _density_of(f, periodic)


def _density_of(f: np.ndarray, periodic: bool) -> np.ndarray:
    """The density of :func:`_density` for samples f (n_probe, k) on a uniform grid."""
    if periodic:
        d4 = sum(c * np.roll(f, k - 2, axis=0) for k, c in enumerate((1.0, -4.0, 6.0, -4.0, 1.0)))
    else:
        d4 = np.diff(f, 4, axis=0)
        d4 = np.vstack([d4[:1], d4[:1], d4, d4[-1:], d4[-1:]])
    dens = np.max(np.abs(d4), axis=1) ** (0.25 * _DENSITY_POWER)
    kernel = np.ones(5) / 5.0
    if periodic:
        dens = np.convolve(np.concatenate([dens[-2:], dens, dens[:2]]), kernel, mode="valid")
    else:
        dens = np.convolve(np.concatenate([dens[:1], dens[:1], dens, dens[-1:], dens[-1:]]), kernel, mode="valid")
    return np.maximum(dens, 0.2 * np.mean(dens) + 1e-300)


def _adapted_knots(probe: tuple[np.ndarray, np.ndarray] | None, n_spans: int, degree: int,
                   periodic: bool) -> tuple[np.ndarray, np.ndarray]:
    """Distinct knots on [0, 1] equidistributing the density (uniform without one) and OCC mults."""
    if probe is None:
        knots = np.linspace(0.0, 1.0, n_spans + 1)
    else:
        t, dens = probe
        if periodic:
            t = np.append(t, 1.0)
            dens = np.append(dens, dens[0])
        cdf = np.concatenate([[0.0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(t))])
        cdf /= cdf[-1]
        knots = np.interp(np.linspace(0.0, 1.0, n_spans + 1), cdf, t)
        knots[0], knots[-1] = 0.0, 1.0
    mults = np.ones(n_spans + 1, dtype=int)
    if not periodic:
        mults[0] = mults[-1] = degree + 1
    return knots, mults


def _basis_band(degree: int, knots: np.ndarray, mults: np.ndarray, periodic: bool,
                t: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """The non-zero basis functions at t: pole indices (N, p + 1), values (N, p + 1), pole count."""
    d = _Direction(degree, np.asarray(knots, dtype=float), np.asarray(mults, dtype=int), periodic)
    first, ders = d.basis(np.asarray(t, dtype=float), 0)
    return d.pole_index[first[:, None] + np.arange(degree + 1)], ders[:, 0, :], d.n_poles


def _fit_count(n_spans: int, degree: int) -> int:
    """Least-squares points per span: at least _FIT_PER_SPAN and twice the poles overall."""
    return max(_FIT_PER_SPAN, -(-2 * (n_spans + degree) // n_spans))


def _per_span(knots: np.ndarray, count: int, periodic: bool) -> np.ndarray:
    """``count`` uniform parameters per span (span starts included; the end too unless periodic)."""
    f = np.arange(count) / count
    t = (knots[:-1, None] + f[None, :] * np.diff(knots)[:, None]).ravel()
    return t if periodic else np.append(t, knots[-1])


def _fit(values: np.ndarray, t: np.ndarray, degree: int, knots: np.ndarray, mults: np.ndarray,
         periodic: bool) -> np.ndarray:
    """Least-squares B-spline fit of values (N, ...) at t on the given knots; poles (n, ...).

    Normal equations assembled from the p + 1 non-zero basis functions per sample (the
    collocation matrix is banded, with >= 4 samples per span: well conditioned), then a dense
    Cholesky of the small n x n system: no product of dense N x n matrices."""
    idx, nb, n = _basis_band(degree, knots, mults, periodic, t)
    flat = values.reshape(len(t), -1)
    lin = (idx[:, :, None] * n + idx[:, None, :]).ravel()
    gram = np.bincount(lin, (nb[:, :, None] * nb[:, None, :]).ravel(), minlength=n * n).reshape(n, n)
    rhs = np.empty((n, flat.shape[1]))
    w = nb.ravel()
    ii = idx.ravel()
    for c in range(flat.shape[1]):
        rhs[:, c] = np.bincount(ii, w * np.repeat(flat[:, c], degree + 1), minlength=n)
    poles = _spd_band_solve(gram, rhs, degree, periodic)
    return poles.reshape((n,) + values.shape[1:])


def _band_lower(a: np.ndarray, p: int) -> np.ndarray:
    """The lower band storage of :func:`scipy.linalg.solveh_banded` of a symmetric matrix."""
    n = len(a)
    ab = np.zeros((p + 1, n))
    for k in range(p + 1):
        ab[k, : n - k] = np.diagonal(a, -k)
    return ab


def _spd_band_solve(gram: np.ndarray, rhs: np.ndarray, p: int, periodic: bool) -> np.ndarray:
    """Solve ``gram x = rhs`` for a symmetric positive definite matrix of (cyclic, if periodic)
    bandwidth p: banded Cholesky (LAPACK pbsv, level-2 work) instead of a dense one, whose
    multithreaded BLAS calls cost 100x more than the arithmetic on a loaded machine (0.15 ms
    against ~30 ms for n = 96 on 2 busy cores).  Cyclic: the last p unknowns are eliminated
    through their p x p Schur complement ``S = C - B^T A^-1 B`` (A the banded leading block)."""
    n = len(gram)
    if not periodic:
        return solveh_banded(_band_lower(gram, p), rhs, lower=True)
    if n < 2 * p + 2:
        return cho_solve(cho_factor(gram), rhs)
    m = n - p
    a, b, c = gram[:m, :m], gram[:m, m:], gram[m:, m:]
    sol = solveh_banded(_band_lower(a, p), np.hstack([b, rhs[:m]]), lower=True)
    ainv_b, ainv_f = sol[:, :p], sol[:, p:]
    x2 = np.linalg.solve(c - b.T @ ainv_b, rhs[m:] - b.T @ ainv_f)
    return np.vstack([ainv_f - ainv_b @ x2, x2])


def _surface(rows_poles: np.ndarray, degree: int, knots, mults, periodic: bool) -> NurbsSurface:
    """NurbsSurface from homogeneous poles (n_u, k, 4)."""
    k = rows_poles.shape[1]
    w = rows_poles[..., 3].copy()
    w[:, slice(0, None, 2) if k == 5 else 0] = 1.0  # rows of exact weight 1 (fitted constants)
    if not np.all(w > 0):
        raise ToleranceUnreachableError("the fitted weights are not all positive", limit=float(np.min(w)))
    poles = rows_poles[..., :3] / rows_poles[..., 3:4]
    if k == 3:
        kv, mv = [0.0, 1.0], [3, 3]
    else:
        kv, mv = [0.0, 0.5, 1.0], [3, 2, 3]
    return NurbsSurface((degree, 2), knots, mults, kv, mv, poles, w, (periodic, False))


def _build(spine: "_Spine", quadrics, radius, degree, n_spans, split, probe):
    periodic = spine.closed
    knots, mults = _adapted_knots(probe, n_spans, degree, periodic)
    t = _per_span(knots, _fit_count(n_spans, degree), periodic)
    m = spine(t)
    sec = exact_sections(quadrics, m)
    rows = _rows(sec, radius, split)
    hp = _fit(rows, t, degree, knots, mults, periodic)
    return _surface(hp, degree, knots, mults, periodic), (t, m, sec, knots, mults)


def _check_grid(surface: NurbsSurface, per_span: int, across: int) -> tuple[np.ndarray, np.ndarray]:
    u = _per_span(surface.knots_u, per_span, False)
    (v0, v1) = surface.domain[1]
    return u, np.linspace(v0, v1, across)


def _envelope_on(surface: NurbsSurface, quadrics, radius: float, sides, u: np.ndarray, v: np.ndarray):
    """Max envelope error, signed envelope errors e_k (2, nu, nv) on the grid u x v (for the better
    normal sign) and the contact gap (max |distance| of the rows v = v0 / v1 from q0 / q1)."""
    p, n = grid_points_normals(surface, u, v)

    def errors(sgn, pp, nn):
        c = pp + (sgn * radius) * nn
        return np.stack([q.signed_distance(c) - k * radius for q, k in zip(quadrics, sides)])

    # the normal sign from the first row (a wrong sign is ~2 R off everywhere), then the whole
    # grid with that sign only: never below the smaller of the two signs' maxima
    sgn = min((1.0, -1.0), key=lambda g: float(np.max(np.abs(errors(g, p[:1], n[:1])))))
    e = errors(sgn, p, n)
    best = (float(np.max(np.abs(e))), e)
    gap = max(float(np.max(np.abs(quadrics[0].signed_distance(p[:, 0])))),
              float(np.max(np.abs(quadrics[1].signed_distance(p[:, -1])))))
    return best[0], best[1], gap


def fit_rolling_ball(quadrics: Sequence[Quadric], radius: float, ball_side: Sequence[int], branch: SpineBranch,
                     tolerance: float = 1e-6, max_degree: int = 11, *, degree: int | None = None,
                     max_spans: int = _MAX_SPANS, gap_tolerance: float | None = None) -> FittedBlend:
    """Fit the rolling-ball blend along ``branch`` to ``tolerance`` (envelope error); see the module
    docstring.  ``degree`` forces the along-spine degree; otherwise the three highest odd degrees
    up to ``max_degree`` are tried and the one with the fewest poles kept.  ``max_spans`` caps the
    spans along the spine.  ``gap_tolerance`` (default: ``tolerance``) also bounds the contact gap,
    the distance of the boundaries v = 0, 1 from their quadrics (e.g. 1e-9 with an envelope
    tolerance of 1e-6, for tight BRep edges; it costs poles: the boundary rows are fitted like the
    others).  Raises :class:`ToleranceUnreachableError`
    (through :meth:`Certificate.require`) when the tolerance is not met."""
    try:
        q0, q1 = quadrics
    except (TypeError, ValueError):
        raise BadInputError(f"quadrics must be a pair, got {quadrics!r}") from None
    quadrics = (q0, q1)
    r = float(radius)
    if not (math.isfinite(r) and r > 0):
        raise BadInputError(f"radius must be a positive number, got {radius!r}")
    sides = tuple(int(s) for s in ball_side)
    if len(sides) != 2 or any(s not in (-1, 1) for s in sides):
        raise BadInputError(f"ball_side must be a pair of +1 / -1, got {ball_side!r}")
    tol = float(tolerance)
    if not (math.isfinite(tol) and tol > 0):
        raise BadInputError(f"tolerance must be a positive number, got {tolerance!r}")
    if not isinstance(branch, SpineBranch):
        raise BadInputError(f"branch must be a SpineBranch, got {type(branch).__name__}")
    max_degree = int(max_degree)
    if not 3 <= max_degree <= MAX_DEGREE:
        raise BadInputError(f"max_degree must be in [3, {MAX_DEGREE}], got {max_degree}")
    if degree is not None and not 2 <= int(degree) <= MAX_DEGREE:
        raise BadInputError(f"degree must be in [2, {MAX_DEGREE}], got {degree}")
    gap_tol = tol if gap_tolerance is None else float(gap_tolerance)
    if not (math.isfinite(gap_tol) and gap_tol > 0):
        raise BadInputError(f"gap_tolerance must be a positive number, got {gap_tolerance!r}")
    max_spans = int(max_spans)
    if max_spans < 1:
        raise BadInputError(f"max_spans must be a positive integer, got {max_spans}")
    offsets = (q0.offset(sides[0] * r), q1.offset(sides[1] * r))
    spine = exact_spine(offsets, branch)
    angles = exact_sections(quadrics, spine(np.linspace(0.0, 1.0, 257))).angle
    max_arc = float(np.max(angles))
    split = max_arc > _SPLIT_ANGLE
    probe = _density(spine, quadrics, r, split)
    target = _TARGET * tol
    if degree is not None:
        degrees = [int(degree)]
    else:  # the three highest odd degrees up to max_degree (lower ones never gave fewer poles)
        top = max_degree if max_degree % 2 else max_degree - 1
        degrees = [d for d in (top - 4, top - 2, top) if d >= 3] or [max_degree]
    best = None
    last_err = math.inf

    def attempt(p, n):
        try:
            surf, data = _build(spine, quadrics, r, p, n, split, probe)
        except ToleranceUnreachableError:  # a too coarse fit with a non-positive weight
            return math.inf, None, None
        u, v = _check_grid(surf, _REFINE_PER_SPAN, _REFINE_ACROSS)
        env, _, gap = _envelope_on(surf, quadrics, r, sides, u, v)
        # in units of the tolerance: the envelope error and, if asked for, the contact gap
        return max(env, gap * tol / gap_tol), surf, data

    # Highest degree first (it nearly always needs the fewest poles); a lower degree is then only
    # tried at the largest span count that would not need more poles than the best so far, and
    # searched further only if that count meets the target (ties go to the lower degree).
    for p in sorted(degrees, reverse=True):
        n_min = p + 1 if spine.closed else 1
        extra = 0 if spine.closed else p  # poles along = spans + extra
        if best is None:
            n = min(max_spans, max(n_min, 8))
            n_max = max_spans
        else:
            n_max = min(max_spans, best[0] - extra)
            n = n_max
        if n < n_min:
            continue
        good, bad = None, n_min - 1
        prev = None
        for _ in range(24):
            err, surf, data = attempt(p, n)
            last_err = err
            if err <= target:
                good = (n, surf, data)
            else:
                bad = n
            if good is not None and good[0] - bad <= 1:
                break
            if good is None and n >= n_max:
                break
            # error model err ~ C n^-k, k from the last two attempts (else the degree)
            k = float(p)
            if prev is not None and prev[0] != n and 0 < err < math.inf and 0 < prev[1] < math.inf:
                k = min(max(math.log(prev[1] / err) / math.log(n / prev[0]), 2.0), 40.0)
            prev = (n, err)
            n_new = 2 * n if err == math.inf else int(math.ceil(n * (err / target) ** (1.0 / k)))
            if good is not None:
                n_new = min(n_new, good[0] - 1)
            n_new = min(max(n_new, bad + 1), n_max, 3 * n)
            n = n_new
        if good is not None:
            n, surf, data = good
            if best is None or n + extra <= best[0]:
                best = (n + extra, p, n, surf, data)
    if best is None:
        raise ToleranceUnreachableError(f"the blend could not be fitted to {tol:g} with degree <= {max_degree} "
                                        f"and {max_spans} spans (last envelope error {last_err:.3g})",
                                        limit=last_err)
    _, p, n, surf, (t, m, sec, knots, mults) = best
    return _finish(surf, quadrics, r, sides, tol, gap_tol, p, n, spine, t, m, sec, knots, mults, max_arc)


def _finish(surf, quadrics, r, sides, tol, gap_tol, p, n, spine, t, m, sec, knots, mults, max_arc) -> FittedBlend:
    periodic = spine.closed
    u, v = _check_grid(surf, _CHECK_PER_SPAN, _CHECK_ACROSS)
    measured, e, gap = _envelope_on(surf, quadrics, r, sides, u, v)
    if gap > gap_tol:
        raise ToleranceUnreachableError(f"the contact gap {gap:.3g} exceeds gap_tolerance {gap_tol:g}", limit=gap)
    d2t = float(np.max(np.abs(np.diff(e, 2, axis=1))))
    d2v = float(np.max(np.abs(np.diff(e, 2, axis=2))))
    bound = 2.0 * (measured + (d2t + d2v) / 8.0)
    method = (f"a-posteriori estimate, not a proof: envelope error (ball centre p + R n at distance R from "
              f"both quadrics, exact quadric distances) measured on a {len(u)} x {len(v)} grid "
              f"({_CHECK_PER_SPAN} per span along; the fit used {len(t)} spine samples); "
              f"bound = 2 (max + (max second difference along + across) / 8). "
              f"Degree ({p}, 2), {n} spans along the spine ({'periodic' if periodic else 'clamped'}, "
              f"knots equidistributing |4th difference|^(1/4)), "
              f"{'two arcs' if surf.shape[1] == 5 else 'one arc'} across")
    cert = Certificate(tol, float(bound), float(measured), int(e[0].size), method).require()
    spine_curve = NurbsCurve(p, knots, mults, _fit(m, t, p, knots, mults, periodic), None, periodic)
    k_last = surf.shape[1] - 1
    contacts = tuple(NurbsCurve(p, surf.knots_u, surf.mults_u, surf.poles[:, j, :],
                                None if np.all(surf.weights[:, j] == 1.0) else surf.weights[:, j], periodic)
                     for j in (0, k_last))
    pcurves, devs, gaps = [], [], []
    for k, q in enumerate(quadrics):
        pc, dev, gap = _fit_pcurve(q, k, spine, quadrics, contacts[k], p, knots, min(tol, gap_tol))
        pcurves.append(pc)
        devs.append(dev)
        gaps.append(gap)
    return FittedBlend(surf, spine_curve, contacts, tuple(pcurves), "v", cert, tuple(devs), tuple(gaps),
                       math.degrees(max_arc), periodic)


def _uv_on(q: Quadric, k: int, spine: "_Spine", quadrics, t: np.ndarray) -> np.ndarray:
    """Exact contact parameters on quadric k at t, periodic parameters unwrapped."""
    uv = exact_sections(quadrics, spine(t))
    uv = (uv.uv0 if k == 0 else uv.uv1).copy()
    for j, (lo, hi) in enumerate(q.natural_bounds):
        if math.isclose(hi - lo, 2.0 * math.pi):
            uv[:, j] = np.unwrap(uv[:, j])
    return uv


def _fit_pcurve(q: Quadric, k: int, spine: "_Spine", quadrics, contact: NurbsCurve, p: int,
                knots: np.ndarray, tol: float) -> tuple[NurbsCurve, float, float]:
    """The contact curve in q's (u, v): clamped degree-p B-spline, first on the surface's knots,
    refined (knots equidistributing the (u, v) data's 4th differences, spans doubled) until
    ``q.point(pcurve)`` is within ``tol / 4`` of the exact contact points.  Returns the curve, its
    max 3-D distance from ``contact`` (the surface boundary) and the contact's max gap to q."""
    tp = np.linspace(0.0, 1.0, 257)
    probe = (tp, _density_of(_uv_on(q, k, spine, quadrics, tp), False))
    n = len(knots) - 1
    kn = knots
    for attempt in range(6):
        cm = np.ones(len(kn), dtype=int)
        cm[0] = cm[-1] = p + 1
        tc = _per_span(kn, 2 * _fit_count(len(kn) - 1, p), False)
        # unwrap on a grid fine enough that consecutive samples never jump by pi
        uv = _uv_on(q, k, spine, quadrics, tc)
        pc = NurbsCurve(p, kn, cm, _fit(uv, tc, p, kn, cm, False), None, False)
        tt = _per_span(kn, 4 * _FIT_PER_SPAN, False)
        exact = (exact_sections(quadrics, spine(tt)).c0 if k == 0 else exact_sections(quadrics, spine(tt)).c1)
        on_q = q.point(*np.moveaxis(pc.evaluate(tt), -1, 0))
        err = float(np.max(np.linalg.norm(on_q - exact, axis=-1)))
        if err <= 0.25 * tol:
            break
        n *= 2
        kn, _ = _adapted_knots(probe, n, p, False)
    ck = contact.evaluate(tt)
    dev = float(np.max(np.linalg.norm(on_q - ck, axis=-1)))
    gap = float(np.max(np.abs(q.signed_distance(ck))))
    return pc, dev, gap


# --------------------------------------------------------------------------- largest feasible radius


def _spine_curvature(offsets: tuple[Quadric, Quadric], x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Curvature of the intersection curve of the two offsets at its points x (N, 3) with unit
    tangents t.  The curvature vector k is normal to t, so in the span of the unit normals n0, n1,
    and a curve on a level set of a distance function g has ``n . k = -t . (D_t n)`` (differentiate
    ``n(c(s)) . c'(s) = 0``): ``k = alpha n0 + beta n1`` with ``[[1, c], [c, 1]] (alpha, beta) =
    (kn0, kn1)``, ``c = n0 . n1``, ``kn_i = -t . D_t n_i``.  ``D_t n_i`` is the central difference of
    the exact normal field with step 1e-4 / (curvature bound of the surfaces): relative error
    ~1e-8, far below what the bisection on the radius resolves."""
    kb = max(max(_curvature_scale(q, x) for q in offsets), 1e-12)
    h = 1e-4 / kb
    kn = []
    for q in offsets:
        dn = (q.normal(x + h * t) - q.normal(x - h * t)) / (2.0 * h)
        kn.append(-np.sum(t * dn, axis=-1))
    n0, n1 = offsets[0].normal(x), offsets[1].normal(x)
    c = np.sum(n0 * n1, axis=-1)
    det = np.maximum(1.0 - c * c, 1e-300)
    alpha = (kn[0] - c * kn[1]) / det
    beta = (kn[1] - c * kn[0]) / det
    return np.sqrt(np.maximum(alpha * alpha + beta * beta + 2.0 * alpha * beta * c, 0.0))


def _curvature_scale(q: Quadric, x: np.ndarray) -> float:
    """The largest principal curvature of q at the points x (a bound; 0 for a plane)."""
    from .quadrics import Cylinder, Plane, Sphere

    if isinstance(q, Plane):
        return 0.0
    if isinstance(q, (Sphere, Cylinder)):
        return 1.0 / q.radius
    loc = q.frame.to_local(x)
    rho = float(np.min(np.hypot(loc[:, 0], loc[:, 1])))
    if isinstance(q, Torus):  # meridian 1 / r, parallels |cos v| / rho (rho >= R - r)
        return max(1.0 / q.minor_radius, 1.0 / max(rho, q.major_radius - q.minor_radius))
    if isinstance(q, Cone):
        return q._cos / max(rho, 1e-12)
    return 1.0


def _check_pair(quadrics: Any, ball_side: Any) -> tuple[Quadric, Quadric, tuple[int, int]]:
    try:
        q0, q1 = quadrics
    except (TypeError, ValueError):
        raise BadInputError(f"quadrics must be a pair, got {quadrics!r}") from None
    if not (isinstance(q0, Quadric) and isinstance(q1, Quadric)):
        raise BadInputError(f"quadrics must be Quadric instances, got {type(q0).__name__}, {type(q1).__name__}")
    try:
        sides = tuple(int(s) for s in ball_side)
    except (TypeError, ValueError):
        raise BadInputError(f"ball_side must be a pair of +1 / -1, got {ball_side!r}") from None
    if len(sides) != 2 or any(s not in (-1, 1) for s in sides):
        raise BadInputError(f"ball_side must be a pair of +1 / -1, got {ball_side!r}")
    return q0, q1, sides


class Feasibility(NamedTuple):
    """The answer of :func:`general_feasibility`."""

    reason: str
    branches: list
    margin: float = math.nan


def general_feasibility(quadrics: Sequence[Quadric], radius: float, ball_side: Sequence[int], bounds: Any,
                        near: Any = None, *, seeds: Any = None, step: float | None = None,
                        max_turn: float = 0.05) -> "Feasibility":
    """Whether the general rolling-ball blend of ``radius`` exists in ``bounds``: returns a
    :class:`Feasibility` ``(reason, branches, margin)`` with ``reason == ""`` when it does, else one of

    * ``"offset"``: an offset does not exist (``q.offset`` refuses: a radius at least that of a
      sphere, cylinder or torus tube the ball is inside of, or a torus offset that is no ring);
    * ``"no contact"``: the offsets do not meet in the bounds (with ``seeds``: not near them);
    * ``"singular"``: the offsets are tangent somewhere on the spine (a branch ends at a node);
    * ``"off the surface"``: a spine point is not at distance ``radius`` from its quadric (the
      spherical cap of a positive cone offset about the apex, see ``Cone.offset``);
    * ``"curvature"``: ``radius * max curvature of the spine >= 1`` (the pipe around the spine
      folds over: the blend self-intersects);
    * ``"arc"``: a section arc reaches 180 degrees (antipodal contacts: the blend is not defined).

    The spine is traced (``seeds``, ``step``, ``max_turn`` as :func:`trace_offset_intersection`; ``near``
    keeps the component nearest it) and every condition is checked at the traced points, with the
    curvature of :func:`_spine_curvature` and the exact sections, their maxima refined between the
    traced points (:func:`_curve_max`).  ``branches``: the traced spine components (also when a
    condition fails, except for "offset" and "no contact"); ``margin``: ``max(radius * max
    curvature - 1, max arc / pi - 1)`` (negative when both hold; NaN when not reached)."""
    from .offset_intersection import trace_offset_intersection

    q0, q1, sides = _check_pair(quadrics, ball_side)
    try:
        r = float(radius)
    except (TypeError, ValueError):
        raise BadInputError(f"radius must be a positive number, got {radius!r}") from None
    if not (math.isfinite(r) and r > 0):
        raise BadInputError(f"radius must be a positive number, got {radius!r}")
    try:
        offsets = (q0.offset(sides[0] * r), q1.offset(sides[1] * r))
    except ValueError:
        return Feasibility("offset", [])
    try:
        branches = trace_offset_intersection(*offsets, bounds, near=near, seeds=seeds, step=step,
                                             max_turn=max_turn)
    except NoContactError:
        return Feasibility("no contact", [])
    scale = max(1.0, r, float(max(np.max(np.abs(b.points)) for b in branches)))
    for b in branches:
        if "singular" in b.ends:
            return Feasibility("singular", branches)
    def curvature(x, t):
        return _spine_curvature(offsets, x, t)

    def arc(x, t):
        return exact_sections((q0, q1), x).angle

    margin = -math.inf
    for b in branches:
        x = b.points
        for q, k in zip((q0, q1), sides):
            if np.max(np.abs(q.signed_distance(x) - k * r)) > 1e-9 * scale:
                return Feasibility("off the surface", branches)
        margin = max(margin, r * _curve_max(offsets, b, curvature) - 1.0)
        margin = max(margin, _curve_max(offsets, b, arc) / (math.pi - 1e-9) - 1.0)
    if margin >= 0.0:
        kappa = max(r * _curve_max(offsets, b, curvature) for b in branches) - 1.0
        return Feasibility("curvature" if kappa >= 0.0 else "arc", branches, margin)
    return Feasibility("", branches, margin)


def _curve_max(offsets: tuple[Quadric, Quadric], branch: SpineBranch, f, rounds: int = 2) -> float:
    """The maximum of ``f(points, tangents)`` along the exact curve through ``branch``: the traced
    points' values, then around each peak within 10% of the top, twice, 33 points on the chords to
    the neighbours pulled onto the curve (each round shrinks the bracket 16-fold: the error of a
    smooth maximum by ~256)."""
    x = branch.points
    v = f(x, branch.tangents)
    top = float(np.max(v))
    n = len(x)
    nb_prev = np.roll(np.arange(n), 1) if branch.closed else np.maximum(np.arange(n) - 1, 0)
    nb_next = np.roll(np.arange(n), -1) if branch.closed else np.minimum(np.arange(n) + 1, n - 1)
    peaks = np.nonzero((v >= v[nb_prev]) & (v >= v[nb_next]) & (v >= top - 0.1 * abs(top)))[0]
    s = np.linspace(-1.0, 1.0, 33)
    for i in peaks[:16]:
        a, c, b = x[nb_prev[i]], x[i], x[nb_next[i]]
        for _ in range(rounds):
            pts = np.where(s[:, None] < 0, c + (-s[:, None]) * (a - c), c + s[:, None] * (b - c))
            pts, ok = project_to_intersection(*offsets, pts)
            if not np.any(ok):
                break
            pts = pts[ok]
            _, n0, _, _ = offsets[0]._project(pts)
            _, n1, _, _ = offsets[1]._project(pts)
            tt = np.cross(n0, n1)
            tt /= np.maximum(np.linalg.norm(tt, axis=-1, keepdims=True), 1e-300)
            vals = f(pts, tt)
            j = int(np.argmax(vals))
            top = max(top, float(vals[j]))
            c = pts[j]
            a, b = pts[max(j - 1, 0)], pts[min(j + 1, len(pts) - 1)]
    return top


def general_max_radius(quadrics: Sequence[Quadric], ball_side: Sequence[int], bounds: Any, near: Any = None,
                       start: float | None = None, rel_tol: float = 1e-6,
                       start_feasible: bool = False) -> float | None:
    """The largest radius for which :func:`general_feasibility` holds (the spine exists in the
    bounds, meets the offsets' tangency nowhere, stays at the radius from both quadrics, has
    ``radius * curvature < 1`` and section arcs below 180 degrees), to ``rel_tol`` relative (the
    returned radius is feasible, ``(1 + rel_tol)`` times it is not).  From ``start`` (default: 1e-3
    of the box diagonal) the radius is doubled while feasible, halved while not, then the bracket
    is closed in by regula falsi on the feasibility margin (bisection where it has no slope); None
    when it stays feasible up to twice the box diagonal, 0.0 when no radius down to 1e-9 of it is.  Each radius after the first is traced from the points of
    the last feasible spine (continuation: the same components, no parameter-grid seeding), with
    a full seeding only when those points do not reach the curve.  ``start_feasible``: ``start`` is
    known to work (a blend was just built there), so the result is never below it."""
    from .offset_intersection import _check_bounds

    lo_b, hi_b = _check_bounds(bounds)
    diag = float(np.linalg.norm(hi_b - lo_b))
    try:
        r = 1e-3 * diag if start is None else float(start)
    except (TypeError, ValueError):
        raise BadInputError(f"start must be a positive number, got {start!r}") from None
    if not (math.isfinite(r) and r > 0):
        raise BadInputError(f"start must be a positive number, got {start!r}")
    _check_pair(quadrics, ball_side)
    last: list[np.ndarray] = []  # points of the last feasible spine

    def margin(rad: float) -> float:
        """Negative iff feasible: the curvature / arc margin, +1 for the other reasons."""
        seeds = None
        if last:
            pts = np.vstack(last)
            seeds = pts[:: max(1, len(pts) // 64)]
        res = general_feasibility(quadrics, rad, ball_side, bounds, near, seeds=seeds, max_turn=_COARSE_TURN)
        if res.reason == "no contact" and seeds is not None:
            res = general_feasibility(quadrics, rad, ball_side, bounds, near, max_turn=_COARSE_TURN)
        if not res.reason:
            last[:] = [b.points for b in res.branches]
            return min(res.margin, -1e-300)
        return res.margin if res.reason in ("curvature", "arc") else 1.0

    g = margin(r)
    if g >= 0 and start_feasible:
        # the caller built the blend at ``start``: the coarse screen (``_COARSE_TURN``) may still refuse it
        # (surfaces tangent at a point: the spine's turn there); search upward from it, never below
        g = -1e-300
    if g < 0:
        lo, glo, hi = r, g, 2.0 * r
        while (ghi := margin(hi)) < 0:
            lo, glo, hi = hi, ghi, 2.0 * hi
            if lo > 2.0 * diag:
                return None
    else:
        hi, ghi, lo = r, g, 0.5 * r
        while (glo := margin(lo)) >= 0:
            hi, ghi, lo = lo, glo, 0.5 * lo
            if lo < 1e-9 * diag:
                return 0.0
    # Illinois regula falsi on the margin (continuous where curvature or arc bind), kept off the
    # bracket ends by a quarter of the tolerance so that both ends close in; a bisection step when
    # the margin gives no slope (the other reasons) or the bracket did not halve in two steps.
    side, widths = 0, [hi - lo]
    while hi - lo > rel_tol * hi:
        delta = 0.25 * rel_tol * hi
        slow = len(widths) >= 3 and widths[-1] > 0.5 * widths[-3]
        if 0 < ghi < 1.0 and glo < 0 and not slow:
            x = hi - ghi * (hi - lo) / (ghi - glo)
        else:
            x = 0.5 * (lo + hi)
        x = min(max(x, lo + delta), hi - delta)
        gx = margin(x)
        if gx < 0:
            lo, glo = x, gx
            if side == -1:
                ghi *= 0.5
            side = -1
        else:
            hi, ghi = x, gx
            if side == 1:
                glo *= 0.5
            side = 1
        widths.append(hi - lo)
    return lo
