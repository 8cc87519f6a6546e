"""Canal surfaces: the envelope of a one-parameter family of spheres (spine m(t), radius r(t)).

Toolkit (canal_digest.md F.1, Bizzarri-Lavicka and Dahl in section A/B):

* the sphere ``|x - m|^2 = r^2`` and its t-derivative, the plane ``(x - m).m' = -r r'``, meet in the
  *characteristic circle*: centre ``C = m - (r r'/|m'|^2) m'``, radius
  ``rho = r sqrt(|m'|^2 - r'^2)/|m'|``, plane normal ``m'/|m'|``; real iff ``|m'| > |r'|``;
* unit normal ``N = -(r'/|m'|) e1 + (sqrt(|m'|^2 - r'^2)/|m'|)(cos th e2 + sin th e3)`` for an orthonormal
  frame ``(e1 = m'/|m'|, e2, e3)`` and the surface point ``x = m + r N``.  The frame here is the
  rotation-minimising frame (double reflection, Wang-Juettler-Zheng-Liu 2008) started at the spine's
  start with ``e2 = default_x_direction(e1)`` (OCC's gp_Ax3 rule).

Exact rational constructions, all done on Bezier pieces by exact Bernstein algebra (no sampling):

* :func:`canal_arc_surface` (F.2(b)): the section at each t is the *shorter* circular arc from start(t)
  to end(t), a rational quadratic with ``P1 = C + (M - C) rho^2/|M - C|^2`` (M the chord midpoint) and
  weights ``(rho^2, |M - C|^2, |M - C|^2)``.  These weights are right: with the half angle a,
  ``|M - C| = rho cos a`` so ``w1^2/(w0 w2) = |M - C|^2/rho^2 = cos^2 a``, the shape factor of a circular
  arc (the weights are just not symmetric, the arc's v-parametrisation is a Moebius shift of the
  symmetric one).  ``|M - C|^2 > 0`` iff the arc is below 180 degrees.
* :func:`canal_from_touching_curve` (formula (3) of Bizzarri-Lavicka): with d = c - m,
  ``s = m + [(sig^2 - |m'|^2) d + 2 (d.m') m' + 2 sig m' x d] / (sig^2 + |m'|^2)`` rotates c about the
  spine tangent by ``2 atan2(|m'|, sig)``; sig runs over R u {inf}, written homogeneously
  ``sig = lam/mu`` with (lam, mu) linear in v.  Full circle: four v-pieces sig in [inf, b], [b, 0],
  [0, -b], [-b, -inf] (b = median |m'|), each with positive weights.  An arc (th0, th1) measured from c
  needs constant-angle isolines, ``sig = |m'| cot(th/2)``, which is rational iff ``|m'|`` is (a
  Pythagorean-hodograph spine: lines, rational circles, ...); it is detected exactly per piece.

Degrees: constant radius, spine and boundary curves over one denominator W of degree q: ``3q`` in u
(a pipe along a rational quadratic: 6).  Variable radius (Ex. 2, m quadratic polynomial, r linear):
12 (no common factors are cancelled; the digest says 6 after cancelling).  Formula (3) with a
polynomial quadratic spine: 4 (Ex. 2's exact (4, 2)); with a rational spine of degree q: 5q.

* :func:`dahl_patch` (Dahl, digest B, Alg. 1/2): the same patch by lifting the end points' Gauss
  images to CP^1 and mapping a line segment by the generalised stereographic projection; the u-degree
  is much lower than canal_arc_surface's (Ex. 2 between two contours: 4 against 12; a torus arc
  between rational quadratic boundary curves: 2 against 6).  :func:`dahl_full_circle`: the whole
  canal surface as two such patches, c to its antipode on the circle and back.

:func:`canal_surface` is the entry point: exact when a rational touching curve is given or can be
built.  Constant radius on a line or circle spine: the tensor product of the spine with a
circle_arc_nurbs section (every section point is an affine image of m), bidegree (spine degree, 2) --
a torus from a rational quadratic circle is (2, 2) in the circle's own parameter.  Constant radius on
another planar spine (conics, ...): c = m + r n_plane and formula (3).  Otherwise a
certified-by-measurement approximation: at sample t the sections are exact circle
arcs of the true canal (angle from the frame), their homogeneous control curves are fitted in t by
cubic least-squares splines (knots refined until the measured deviation is below the tolerance), as
digest F.4.2 proposes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
from numpy.polynomial import polynomial as _P

from . import bezier
from .bspline import bezier_pieces, merge_bezier_patches
from .certify import Certificate
from .errors import BadInputError, RadiusTooLargeError, ToleranceUnreachableError, UnsupportedError
from .nurbs import MAX_DEGREE, NurbsCurve, NurbsSurface
from .quadrics import default_x_direction

__all__ = [
    "CanalSurface",
    "dupin_cyclide",
    "canal_arc_surface",
    "canal_from_touching_curve",
    "dahl_patch",
    "dahl_full_circle",
    "canal_surface",
    "canal_identity_error",
]

_BIG = 10 ** 6  # intermediate Bernstein products may exceed MAX_DEGREE; the result is checked
_ON_CIRCLE_RTOL = 1e-9  # boundary/touching curves must lie on the characteristic circles to this
_MAX_SPLIT_DEPTH = 10  # u-subdivisions to make Bernstein weight coefficients positive


# --------------------------------------------------------------------------- radius laws


def _check_radius(radius: Any, spine: NurbsCurve) -> float | NurbsCurve:
    if isinstance(radius, NurbsCurve):
        if radius.dim != 1:
            raise BadInputError(f"a radius law must be a scalar NURBS (poles of one number), got dimension {radius.dim}")
        if not np.all(np.isfinite(radius.poles)):
            raise BadInputError("the radius law has non-finite poles")
        a, b = spine.domain
        c, d = radius.domain
        if abs(a - c) > 1e-12 * max(1.0, abs(b - a)) or abs(b - d) > 1e-12 * max(1.0, abs(b - a)):
            raise BadInputError(f"the radius law must live on the spine's parameter domain {spine.domain}, "
                                f"got {radius.domain}")
        return radius
    if isinstance(radius, bool) or not isinstance(radius, (int, float, np.floating, np.integer)):
        raise BadInputError(f"radius must be a positive number or a scalar NURBS law, got {radius!r}")
    r = float(radius)
    if not math.isfinite(r) or r <= 0:
        raise BadInputError(f"radius must be a positive finite number, got {radius!r}")
    return r


def _radius_derivatives(radius: float | NurbsCurve, t: np.ndarray, order: int) -> np.ndarray:
    """``(order + 1,) + t.shape``: r, r', ... at t."""
    t = np.asarray(t, dtype=float)
    if isinstance(radius, NurbsCurve):
        return radius.derivatives(t, order)[..., 0]
    out = np.zeros((order + 1,) + t.shape)
    out[0] = radius
    return out


# --------------------------------------------------------------------------- the value type


@dataclass(frozen=True)
class CanalSurface:
    """Spine (3D NurbsCurve, rational allowed) and radius (positive float or scalar NurbsCurve law on
    the spine's domain; ``NurbsCurve`` accepts poles of shape (n,) or (n, 1)).

    Validated at construction by :meth:`check` with ``samples`` points per Bezier span.
    """

    spine: NurbsCurve
    radius: float | NurbsCurve
    samples: int = 64
    _rmf: tuple = field(init=False, repr=False, compare=False, default=())

    def __post_init__(self) -> None:
        if not isinstance(self.spine, NurbsCurve):
            raise BadInputError(f"the spine must be a NurbsCurve, got {type(self.spine).__name__}")
        if self.spine.dim != 3:
            raise BadInputError(f"the spine must be a 3D curve, got dimension {self.spine.dim}")
        if not np.all(np.isfinite(self.spine.poles)):
            raise BadInputError("the spine has non-finite poles")
        object.__setattr__(self, "radius", _check_radius(self.radius, self.spine))
        self.check(self.samples)

    # -- sampling
    @property
    def domain(self) -> tuple[float, float]:
        return self.spine.domain

    def breakpoints(self) -> np.ndarray:
        """Union of the spine's and the radius law's knots inside the domain."""
        a, b = self.domain
        ks = [self.spine.knots]
        if isinstance(self.radius, NurbsCurve):
            ks.append(self.radius.knots)
        return _union_breaks(ks, a, b)

    def sample_parameters(self, per_span: int) -> np.ndarray:
        br = self.breakpoints()
        parts = [np.linspace(br[i], br[i + 1], per_span + 1)[:-1] for i in range(br.size - 1)]
        return np.concatenate(parts + [br[-1:]])

    # -- differential quantities
    def spine_derivatives(self, t: Any, order: int = 1) -> np.ndarray:
        return self.spine.derivatives(np.asarray(t, dtype=float), order)

    def radius_derivatives(self, t: Any, order: int = 1) -> np.ndarray:
        return _radius_derivatives(self.radius, np.asarray(t, dtype=float), order)

    def characteristic_circle(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(C, rho, n)``: centre ``m - (r r'/|m'|^2) m'``, radius ``r sqrt(|m'|^2 - r'^2)/|m'|`` and unit
        plane normal ``m'/|m'|``, vectorised over t."""
        t = np.asarray(t, dtype=float)
        m = self.spine_derivatives(t, 1)
        r = self.radius_derivatives(t, 1)
        sp2 = np.sum(m[1] ** 2, axis=-1)
        centre = m[0] - (r[0] * r[1] / sp2)[..., None] * m[1]
        rho = r[0] * np.sqrt(np.maximum(sp2 - r[1] ** 2, 0.0) / sp2)
        return centre, rho, m[1] / np.sqrt(sp2)[..., None]

    def frame(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A rotation-minimising orthonormal frame ``(e1 = m'/|m'|, e2, e3 = e1 x e2)`` at t."""
        t = np.asarray(t, dtype=float)
        grid, pts, tans, refs = self._rmf_table()
        k = np.clip(np.searchsorted(grid, t, side="right") - 1, 0, grid.size - 1)
        m = self.spine_derivatives(t, 1)
        tan = m[1] / np.linalg.norm(m[1], axis=-1, keepdims=True)
        ref = _double_reflection(pts[k], tans[k], refs[k], m[0], tan)
        e2 = ref - np.sum(ref * tan, axis=-1, keepdims=True) * tan
        e2 /= np.linalg.norm(e2, axis=-1, keepdims=True)
        return tan, e2, np.cross(tan, e2)

    def _rmf_table(self) -> tuple:
        if not self._rmf:
            grid = self.sample_parameters(256)
            m = self.spine_derivatives(grid, 1)
            tans = m[1] / np.linalg.norm(m[1], axis=-1, keepdims=True)
            refs = np.empty_like(tans)
            refs[0] = default_x_direction(tans[0])
            for i in range(grid.size - 1):
                refs[i + 1] = _double_reflection(m[0][i], tans[i], refs[i], m[0][i + 1], tans[i + 1])
            object.__setattr__(self, "_rmf", (grid, m[0], tans, refs))
        return self._rmf

    def normal(self, t: Any, theta: Any, frame: Callable | None = None) -> np.ndarray:
        """Unit normal ``N(t, theta)``, vectorised (t and theta broadcast); ``frame(t) -> (e1, e2, e3)``
        defaults to :meth:`frame`."""
        t, theta = np.broadcast_arrays(np.asarray(t, dtype=float), np.asarray(theta, dtype=float))
        e1, e2, e3 = (frame or self.frame)(t)
        m = self.spine_derivatives(t, 1)
        r = self.radius_derivatives(t, 1)
        sp = np.linalg.norm(m[1], axis=-1)
        a = -r[1] / sp
        b = np.sqrt(np.maximum(sp ** 2 - r[1] ** 2, 0.0)) / sp
        return (a[..., None] * e1 + b[..., None] * (np.cos(theta)[..., None] * e2 + np.sin(theta)[..., None] * e3))

    def point(self, t: Any, theta: Any, frame: Callable | None = None) -> np.ndarray:
        """``m(t) + r(t) N(t, theta)``."""
        t, theta = np.broadcast_arrays(np.asarray(t, dtype=float), np.asarray(theta, dtype=float))
        return self.spine.evaluate(t) + self.radius_derivatives(t, 0)[0][..., None] * self.normal(t, theta, frame)

    # -- checks
    def check(self, samples: int = 64) -> None:
        """Regularity at ``samples`` points per span: |m'| > 0 (else BadInputError), |m'| > |r'| (else
        BadInputError naming t), r > 0, and for a constant radius r < 1/max curvature (else
        RadiusTooLargeError naming t, ``limit`` = 1/max curvature).  A sampled check, refined at the
        worst sample for the curvature limit."""
        t = self.sample_parameters(max(4, int(samples)))
        m = self.spine_derivatives(t, 2)
        r = self.radius_derivatives(t, 1)
        sp = np.linalg.norm(m[1], axis=-1)
        scale = max(float(np.max(np.abs(self.spine.poles))), 1e-300)
        chord = float(np.max(np.linalg.norm(m[0] - m[0][0], axis=-1)))
        length_scale = max(chord, 1e-300) / max(self.domain[1] - self.domain[0], 1e-300)
        if chord <= 1e-14 * scale or not np.all(np.isfinite(sp)):
            raise BadInputError("the spine is degenerate: it has zero length")
        bad = sp <= 1e-12 * length_scale
        if np.any(bad):
            raise BadInputError(f"the spine is degenerate: |m'| = 0 at t = {t[np.argmax(bad)]:.12g}")
        if np.any(r[0] <= 0) or not np.all(np.isfinite(r)):
            i = int(np.argmax((r[0] <= 0) | ~np.isfinite(r[0])))
            raise BadInputError(f"the radius must be positive and finite; r({t[i]:.12g}) = {r[0][i]!r}")
        ratio = np.abs(r[1]) / sp
        if np.any(ratio >= 1.0):
            i = int(np.argmax(ratio))
            raise BadInputError(
                f"no real characteristic circle: |r'| >= |m'| at t = {t[i]:.12g} (|r'| = {abs(r[1][i]):.6g}, "
                f"|m'| = {sp[i]:.6g}); the spheres are nested there")
        if not isinstance(self.radius, NurbsCurve):
            kappa = np.linalg.norm(np.cross(m[1], m[2]), axis=-1) / sp ** 3
            i = int(np.argmax(kappa))
            t_max, k_max = self._refine_curvature(t, i, float(kappa[i]))
            if k_max > 0 and self.radius * k_max >= 1.0:
                raise RadiusTooLargeError(
                    f"pipe radius {self.radius:g} is not below 1/curvature of the spine at t = {t_max:.12g} "
                    f"(curvature {k_max:.6g}): the pipe self-intersects; the largest feasible radius is "
                    f"{1.0 / k_max:.12g}", limit=1.0 / k_max)

    def _refine_curvature(self, t: np.ndarray, i: int, k: float) -> tuple[float, float]:
        from scipy.optimize import minimize_scalar

        lo, hi = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
        if hi <= lo:
            return float(t[i]), k

        def neg(x: float) -> float:
            d = self.spine_derivatives(np.array([x]), 2)[:, 0]
            return -float(np.linalg.norm(np.cross(d[1], d[2])) / np.linalg.norm(d[1]) ** 3)

        res = minimize_scalar(neg, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * max(1, hi - lo)})
        if -res.fun > k:
            return float(res.x), float(-res.fun)
        return float(t[i]), k

    # -- distances
    def distance(self, points: Any, t0: Any) -> tuple[np.ndarray, np.ndarray]:
        """Canal distance oracle (digest F.1): ``g(p) = |p - m(t*)| - r(t*)`` with t* the stationary
        point of ``|p - m(t)| - r(t)`` near ``t0`` (Newton on ``(p - m).m' + r'|p - m| = 0``, clamped to
        the domain).  Returns (g, t*).  Exact outside the swept solid and near the envelope."""
        p = np.asarray(points, dtype=float)
        t = np.array(np.broadcast_to(np.asarray(t0, dtype=float), p.shape[:-1]), dtype=float)
        a, b = self.domain
        for _ in range(8):
            m = self.spine_derivatives(t, 2)
            r = self.radius_derivatives(t, 2)
            d = p - m[0]
            dn = np.linalg.norm(d, axis=-1)
            dm = np.sum(d * m[1], axis=-1)
            f = dm + r[1] * dn
            fp = (-np.sum(m[1] ** 2, axis=-1) + np.sum(d * m[2], axis=-1) + r[2] * dn
                  - r[1] * dm / np.where(dn > 0, dn, 1.0))
            step = np.where(fp != 0, f / np.where(fp != 0, fp, 1.0), 0.0)
            t = np.clip(t - step, a, b)
        m0 = self.spine.evaluate(t)
        return np.linalg.norm(p - m0, axis=-1) - self.radius_derivatives(t, 0)[0], t


def _double_reflection(x0, t0, r0, x1, t1):
    """One double-reflection step of the rotation-minimising frame (vectorised over leading axes)."""
    v1 = x1 - x0
    c1 = np.sum(v1 * v1, axis=-1, keepdims=True)
    safe1 = np.where(c1 > 0, c1, 1.0)
    rl = np.where(c1 > 0, r0 - (2.0 / safe1) * np.sum(v1 * r0, axis=-1, keepdims=True) * v1, r0)
    tl = np.where(c1 > 0, t0 - (2.0 / safe1) * np.sum(v1 * t0, axis=-1, keepdims=True) * v1, t0)
    v2 = t1 - tl
    c2 = np.sum(v2 * v2, axis=-1, keepdims=True)
    safe2 = np.where(c2 > 0, c2, 1.0)
    return np.where(c2 > 0, rl - (2.0 / safe2) * np.sum(v2 * rl, axis=-1, keepdims=True) * v2, rl)


def canal_identity_error(canal: CanalSurface, surface: NurbsSurface, n: int = 41) -> tuple[float, int]:
    """Largest violation of the canal identities on an ``n x n`` grid of a surface whose u is the spine
    parameter: ``| |x - m(u)| - r(u) |`` and ``|(x - m).m' + r r'| / |m'|`` (both lengths)."""
    (a, b), (c, d) = surface.domain
    uu, vv = np.meshgrid(np.linspace(a, b, n), np.linspace(c, d, n), indexing="ij")
    x = surface.evaluate(uu, vv)
    m = canal.spine_derivatives(uu, 1)
    r = canal.radius_derivatives(uu, 1)
    dx = x - m[0]
    e1 = np.abs(np.linalg.norm(dx, axis=-1) - r[0])
    e2 = np.abs(np.sum(dx * m[1], axis=-1) + r[0] * r[1]) / np.linalg.norm(m[1], axis=-1)
    return float(max(e1.max(), e2.max())), int(uu.size)


# --------------------------------------------------------------------------- Bernstein algebra


def _union_breaks(knot_lists: Sequence[np.ndarray], a: float, b: float) -> np.ndarray:
    vals = np.concatenate([np.asarray(k, dtype=float) for k in knot_lists] + [np.array([a, b])])
    vals = np.sort(vals[(vals >= a) & (vals <= b)])
    tol = 1e-13 * max(1.0, b - a)
    out = [vals[0]]
    for x in vals[1:]:
        if x - out[-1] > tol:
            out.append(x)
    out[0], out[-1] = a, b
    return np.array(out)


def _pieces_on(curve: NurbsCurve, breaks: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(numerator (p+1, dim), denominator (p+1,) or [1.]) of ``curve`` on each [breaks[i], breaks[i+1]]."""
    pieces = bezier_pieces(curve)
    starts = np.array([ab[0] for ab, _ in pieces])
    out = []
    for s0, s1 in zip(breaks[:-1], breaks[1:]):
        mid = 0.5 * (s0 + s1)
        k = int(np.clip(np.searchsorted(starts, mid, side="right") - 1, 0, len(pieces) - 1))
        (a, b), ctrl = pieces[k]
        sub = bezier.restrict(ctrl, (s0 - a) / (b - a), (s1 - a) / (b - a))
        if curve.is_rational:
            out.append((sub[:, :-1], sub[:, -1]))
        else:
            out.append((sub, np.ones(1)))
    return out


def _elev(f: np.ndarray, deg: int) -> np.ndarray:
    n = f.shape[0] - 1
    return f if n == deg else bezier.elevate(f, deg - n, max_degree=_BIG)


def _mul(*fs: np.ndarray) -> np.ndarray:
    out = fs[0]
    for g in fs[1:]:
        out = bezier.product(out, g, max_degree=_BIG)
    return out


def _add(*fs: np.ndarray) -> np.ndarray:
    deg = max(f.shape[0] - 1 for f in fs)
    shape = np.broadcast_shapes(*(f.shape[1:] for f in fs))
    out = np.zeros((deg + 1,) + shape)
    for f in fs:
        out = out + _elev(f, deg)
    return out


def _dot(f: np.ndarray, g: np.ndarray) -> np.ndarray:
    return sum(_mul(f[:, k], g[:, k]) for k in range(f.shape[1]))


def _cross(f: np.ndarray, g: np.ndarray) -> np.ndarray:
    comps = [_add(_mul(f[:, 1], g[:, 2]), -_mul(f[:, 2], g[:, 1])),
             _add(_mul(f[:, 2], g[:, 0]), -_mul(f[:, 0], g[:, 2])),
             _add(_mul(f[:, 0], g[:, 1]), -_mul(f[:, 1], g[:, 0]))]
    return np.stack(comps, axis=1)


def _vmul(s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Scalar polynomial times vector polynomial."""
    return bezier.product(s, v, max_degree=_BIG)


def _deriv(f: np.ndarray, h: float) -> np.ndarray:
    return bezier.hodograph(f) / h


def _quotient_numerator(f: np.ndarray, w: np.ndarray, h: float) -> np.ndarray:
    """Numerator ``f' w - f w'`` of ``(f/w)' = (f' w - f w')/w^2`` (t-derivatives on a piece of length h);
    a constant w gives ``w f'`` without the formal degree of the vanishing term."""
    if w.shape[0] == 1:
        return w[0] * _deriv(f, h)
    return _add(_vmul(w, _deriv(f, h)) if f.ndim > 1 else _mul(w, _deriv(f, h)),
                -(_vmul(_deriv(w, h), f) if f.ndim > 1 else _mul(_deriv(w, h), f)))


def _proportional(f: np.ndarray, g: np.ndarray) -> float | None:
    """k with g = k f (same polynomial up to a constant), else None."""
    deg = max(f.shape[0], g.shape[0]) - 1
    f, g = _elev(f, deg), _elev(g, deg)
    k = float(np.dot(f, g) / np.dot(f, f))
    if np.max(np.abs(g - k * f)) <= 1e-13 * np.max(np.abs(g)):
        return k
    return None


def _common_denominator(pairs: list[tuple[np.ndarray, np.ndarray]]) -> tuple[list[np.ndarray], np.ndarray]:
    """Write rational functions num_i/den_i over one denominator W: returns ([num_i'], W)."""
    nums = [pairs[0][0]]
    den = pairs[0][1]
    for num, d in pairs[1:]:
        k = _proportional(den, d)
        if k is not None:
            nums.append(num / k)
            continue
        nums = [_vmul(d, n) for n in nums]
        nums.append(_vmul(den, num))
        den = _mul(den, d)
    deg = max(n.shape[0] - 1 for n in nums)
    return [_elev(n, deg) for n in nums], den


def _poly_sqrt(g: np.ndarray) -> np.ndarray | None:
    """h with h^2 = g (h > 0) if g is the square of a polynomial, else None (checked to 1e-11)."""
    n = g.shape[0] - 1
    if n % 2:
        return None
    k = n // 2
    x = 0.5 - 0.5 * np.cos(np.pi * (np.arange(k + 1) + 0.5) / (k + 1))
    vals = bezier.de_casteljau(g, x)
    if np.any(vals <= 0):
        return None
    basis = bezier.bernstein_basis(k, x)
    h = np.linalg.solve(basis, np.sqrt(vals))
    if np.max(np.abs(_mul(h, h) - g)) <= 1e-11 * np.max(np.abs(g)):
        return h
    return None


# --------------------------------------------------------------------------- assembly


def _positive_split(patch: np.ndarray, a: float, b: float, depth: int = 0) -> list[tuple[float, float, np.ndarray]]:
    """Subdivide a homogeneous patch (u axis 0, weight last) in u until all weights are positive."""
    if np.all(patch[..., -1] > 0):
        return [(a, b, patch)]
    s = np.linspace(0, 1, 65)
    sampled = bezier.de_casteljau(patch[..., -1], s)
    if depth >= _MAX_SPLIT_DEPTH or sampled.min() <= 1e-14 * np.abs(patch[..., -1]).max():
        # the weight function itself is (close to) non-positive here: say where
        i = int(np.argmin(sampled.reshape(sampled.shape[0], -1).min(axis=1)))
        raise BadInputError(
            f"the rational section has a non-positive weight near t = {a + s[i] * (b - a):.12g} (min "
            f"{sampled.min():.3g}): the arc reaches 180 degrees or a boundary curve leaves the circle there")
    left, right = bezier.subdivide(patch, 0.5)
    mid = 0.5 * (a + b)
    return _positive_split(left, a, mid, depth + 1) + _positive_split(right, mid, b, depth + 1)


def _assemble(rows: list[tuple[float, float, list[np.ndarray]]], vbreaks: Sequence[float]) -> list[NurbsSurface]:
    """Merge u-pieces (each a list of v-patches, homogeneous (du+1, 3, 4)) into surfaces: C0 in u and v.

    Consecutive pieces that do not join as homogeneous patches (inputs only C0 there) start a new
    surface."""
    deg = max(p.shape[0] for _, _, ps in rows for p in ps) - 1
    if deg > MAX_DEGREE:
        raise UnsupportedError(f"the exact canal surface has u-degree {deg}, above OCC's limit {MAX_DEGREE}")
    split: list[tuple[float, float, list[np.ndarray]]] = []
    for a, b, patches in rows:
        deg = max(p.shape[0] for p in patches) - 1
        stack = np.stack([_elev(p, deg) for p in patches], axis=1)  # (du+1, nvp, 3, 4)
        for a2, b2, s in _positive_split(stack, a, b):
            split.append((a2, b2, [s[:, j] for j in range(s.shape[1])]))
    split = [(a, b, [_elev(p, deg) for p in ps]) for a, b, ps in split]
    groups: list[list] = [[split[0]]]
    for prev, cur in zip(split[:-1], split[1:]):
        left = np.stack([p[-1] for p in prev[2]])
        right = np.stack([p[0] for p in cur[2]])
        scale = max(np.max(np.abs(left)), np.max(np.abs(right)))
        if np.max(np.abs(left - right)) <= 1e-11 * scale:
            groups[-1].append(cur)
        else:
            groups.append([cur])
    out = []
    for grp in groups:
        breaks = [grp[0][0]] + [g[1] for g in grp]
        patches = []
        for a, b, ps in grp:
            patches.append(ps)
        # make the shared columns bitwise equal so the C0 check sees no rounding
        for i in range(1, len(patches)):
            patches[i] = [p.copy() for p in patches[i]]
            for j, p in enumerate(patches[i]):
                p[0] = patches[i - 1][j][-1]
        for row in patches:
            for j in range(1, len(row)):
                row[j] = row[j].copy()
                row[j][:, 0] = row[j - 1][:, -1]
        out.append(merge_bezier_patches(patches, breaks, list(vbreaks), 0, 0, rational=True, rtol=1e-9))
    return out


def _one(surfaces: list[NurbsSurface], what: str) -> NurbsSurface:
    if len(surfaces) != 1:
        starts = [s.domain[0][0] for s in surfaces[1:]]
        raise BadInputError(
            f"{what}: the inputs join only C0 (as homogeneous curves) at t = "
            f"{', '.join(f'{x:.12g}' for x in starts)}, so the sections do not join there; split the spine "
            f"at these parameters (canal_surface does)")
    return surfaces[0]


def _check_on_circles(canal: CanalSurface, curve: NurbsCurve, name: str) -> None:
    if not isinstance(curve, NurbsCurve) or curve.dim != 3:
        raise BadInputError(f"the {name} curve must be a 3D NurbsCurve")
    a, b = canal.domain
    c, d = curve.domain
    if abs(a - c) > 1e-12 * max(1.0, b - a) or abs(b - d) > 1e-12 * max(1.0, b - a):
        raise BadInputError(f"the {name} curve must have the spine's domain {canal.domain}, got {curve.domain}")
    t = canal.sample_parameters(16)
    centre, rho, n = canal.characteristic_circle(t)
    p = curve.evaluate(t)
    dev = np.hypot(np.linalg.norm(p - centre, axis=-1) - rho, np.sum((p - centre) * n, axis=-1))
    scale = max(1.0, float(np.max(np.abs(centre))), float(np.max(rho)))
    i = int(np.argmax(dev))
    if dev[i] > _ON_CIRCLE_RTOL * scale:
        raise BadInputError(f"the {name} curve is not on the characteristic circles: it is {dev[i]:.3g} off "
                            f"at t = {t[i]:.12g}")


# --------------------------------------------------------------------------- F.2(b): arcs


def _arc_rows(canal: CanalSurface, start: NurbsCurve, end: NurbsCurve) -> list:
    a, b = canal.domain
    ks = [canal.spine.knots, start.knots, end.knots]
    law = canal.radius if isinstance(canal.radius, NurbsCurve) else None
    if law is not None:
        ks.append(law.knots)
    breaks = _union_breaks(ks, a, b)
    sp, s0, s2 = (_pieces_on(c, breaks) for c in (canal.spine, start, end))
    lp = _pieces_on(law, breaks) if law is not None else None
    rows = []
    for i in range(breaks.size - 1):
        h = breaks[i + 1] - breaks[i]
        (A, B0, B2), W = _common_denominator([sp[i], s0[i], s2[i]])
        if law is None:
            R2 = canal.radius ** 2
            D = _add(B0, B2, -2.0 * A)
            D2 = _dot(D, D)
            W2 = _mul(W, W)
            h0 = (_vmul(4 * R2 * W2, B0), 4 * R2 * _mul(W2, W))
            h1 = (_add(_vmul(D2, A), _vmul(2 * R2 * W2, D)), _mul(D2, W))
            h2 = (_vmul(D2, B2), _mul(D2, W))
        else:
            aa, bb = lp[i][0][:, 0], lp[i][1]
            E = _quotient_numerator(A, W, h)
            G = _dot(E, E)
            e = _quotient_numerator(aa, bb, h)
            b3 = _mul(bb, bb, bb)
            W2 = _mul(W, W)
            W3 = _mul(W2, W)
            Cn = _add(_vmul(_mul(b3, G), A), -_vmul(_mul(aa, e, W3), E))
            K = _mul(W, b3, G)
            Rn = _mul(aa, aa, _add(_mul(b3, bb, G), -_mul(e, e, W2, W2)))
            Vn = _add(_vmul(_mul(b3, G), _add(B0, B2)), -2.0 * Cn)
            V2 = _dot(Vn, Vn)
            G2 = _mul(G, G)
            h0 = (_vmul(4.0 * _mul(W2, b3, G2, Rn), B0), 4.0 * _mul(W3, b3, G2, Rn))
            h1 = (_add(_vmul(V2, Cn), _vmul(2.0 * _mul(W2, G, Rn), Vn)), _mul(K, V2))
            h2 = (_vmul(_mul(b3, G, V2), B2), _mul(K, V2))
        cols = []
        for x, w in (h0, h1, h2):
            dx = max(x.shape[0], w.shape[0]) - 1
            cols.append(np.concatenate([_elev(x, dx), _elev(w, dx)[:, None]], axis=1))
        deg = max(c.shape[0] for c in cols) - 1
        patch = np.stack([_elev(c, deg) for c in cols], axis=1)  # (deg+1, 3, 4)
        rows.append((breaks[i], breaks[i + 1], [patch]))
    return rows


def canal_arc_surface(spine: NurbsCurve, radius: float | NurbsCurve, start: NurbsCurve,
                      end: NurbsCurve) -> NurbsSurface:
    """Exact rational canal patch between two rational curves on the characteristic circles (F.2(b)).

    u is the spine parameter (knots at the union of all input knots, C0 multiplicity), v in [0, 1]
    runs over the *shorter* arc from start(u) (v = 0) to end(u) (v = 1), degree 2, weights
    ``(rho^2, |M - C|^2, |M - C|^2)`` times a common factor.  Raises BadInputError if a curve is off
    the circles (relative 1e-9) or if the arc reaches 180 degrees somewhere (named t), UnsupportedError
    if the u-degree exceeds 25.
    """
    canal = spine if isinstance(spine, CanalSurface) else CanalSurface(spine, radius)
    _check_on_circles(canal, start, "start")
    _check_on_circles(canal, end, "end")
    return _one(_assemble(_arc_rows(canal, start, end), [0.0, 1.0]), "canal_arc_surface")


# --------------------------------------------------------------------------- formula (3)


def _arc_argument(arc: Any) -> tuple[float, float] | None:
    if isinstance(arc, str):
        if arc != "full":
            raise BadInputError(f"arc must be 'full' or a pair (theta0, theta1), got {arc!r}")
        return None
    try:
        th0, th1 = (float(x) for x in arc)
    except (TypeError, ValueError):
        raise BadInputError(f"arc must be 'full' or a pair (theta0, theta1), got {arc!r}") from None
    if not (math.isfinite(th0) and math.isfinite(th1)) or not 0 < th1 - th0 <= 2 * math.pi * (1 + 1e-12):
        raise BadInputError(f"arc (theta0, theta1) needs 0 < theta1 - theta0 <= 2 pi, got {arc!r}")
    return th0, th1


def _arc_pieces(th0: float, th1: float) -> list[tuple[float, float]]:
    k = max(1, int(math.ceil((th1 - th0) / (2 * math.pi / 3) - 1e-9)))
    ang = np.linspace(th0, th1, k + 1)
    return list(zip(ang[:-1], ang[1:]))


def _rotation_rows(canal: CanalSurface, c: NurbsCurve, arc: tuple[float, float] | None) -> tuple[list, list]:
    a, b = canal.domain
    breaks = _union_breaks([canal.spine.knots, c.knots], a, b)
    sp, cp = _pieces_on(canal.spine, breaks), _pieces_on(c, breaks)
    pieces = []
    for i in range(breaks.size - 1):
        h = breaks[i + 1] - breaks[i]
        (A, B), W = _common_denominator([sp[i], cp[i]])
        E = _quotient_numerator(A, W, h)
        G = _dot(E, E)
        pieces.append((A, B, W, E, G))
    if arc is None:
        t = canal.sample_parameters(16)
        beta = float(np.median(np.linalg.norm(canal.spine_derivatives(t, 1)[1], axis=-1)))
        # (lam, mu) at the ends of each v-piece: sigma = +inf, beta, 0, -beta, -inf
        vpieces = [((1.0, beta), (0.0, 1.0)), ((beta, 0.0), (1.0, 1.0)), ((0.0, -beta), (1.0, 1.0)),
                   ((-beta, -1.0), (1.0, 0.0))]
        Ls = [_mul(W, W) for (_, _, W, _, _) in pieces]
    else:
        vpieces = [((math.cos(p / 2), math.cos(q / 2)), (math.sin(p / 2), math.sin(q / 2)))
                   for p, q in _arc_pieces(*arc)]
        Ls = []
        for i, (_, _, _, _, G) in enumerate(pieces):
            hsq = _poly_sqrt(G)
            if hsq is None:
                raise UnsupportedError(
                    f"an arc of constant angle is rational only when the spine speed |m'| is (a "
                    f"Pythagorean-hodograph spine); it is not on t in [{breaks[i]:.12g}, {breaks[i + 1]:.12g}]. "
                    f"Use arc='full', canal_arc_surface with two boundary curves, or canal_surface "
                    f"for a certified approximation")
            Ls.append(hsq)
    rows = []
    for i, (A, B, W, E, G) in enumerate(pieces):
        L = Ls[i]
        L2 = _mul(L, L)
        Dn = _add(B, -A)
        DE = _dot(Dn, E)
        DEE = _vmul(DE, E)
        ExD = _cross(E, Dn)
        patches = []
        for (l0, l1), (n0, n1) in vpieces:
            ll = (l0 * l0, l0 * l1, l1 * l1)
            ln = (l0 * n0, 0.5 * (l0 * n1 + l1 * n0), l1 * n1)
            nn = (n0 * n0, n0 * n1, n1 * n1)
            cols = []
            for j in range(3):
                Q = _add(ll[j] * L2, nn[j] * G)
                X = _add(_vmul(Q, A), _vmul(_add(ll[j] * L2, -nn[j] * G), Dn), 2.0 * nn[j] * DEE,
                         _vmul(2.0 * ln[j] * L, ExD))
                w = _mul(W, Q)
                deg = max(X.shape[0], w.shape[0]) - 1
                cols.append(np.concatenate([_elev(X, deg), _elev(w, deg)[:, None]], axis=1))
            deg = max(cc.shape[0] for cc in cols) - 1
            patches.append(np.stack([_elev(cc, deg) for cc in cols], axis=1))
        rows.append((breaks[i], breaks[i + 1], patches))
    k = len(vpieces)
    return rows, list(np.linspace(0.0, 1.0, k + 1))


def canal_from_touching_curve(spine: NurbsCurve, radius: float | NurbsCurve, c: NurbsCurve,
                              arc: Any = "full") -> NurbsSurface:
    """Exact rational canal surface from one rational curve c on the characteristic circles, by the
    rotation formula (3) of Bizzarri-Lavicka (see the module docstring).

    ``arc="full"``: v in [0, 1] goes once around, starting and ending at c, four v-pieces (knots at
    sig = beta, 0, -beta with beta the median spine speed; angles there are ``2 atan(|m'|/beta)``, pi,
    ...).  ``arc=(th0, th1)``: the arc from angle th0 to th1 (radians, measured from c positively about
    m'), v-pieces of at most 120 degrees with constant-angle isolines; needs a Pythagorean-hodograph
    spine (else UnsupportedError).
    """
    canal = spine if isinstance(spine, CanalSurface) else CanalSurface(spine, radius)
    _check_on_circles(canal, c, "touching")
    rows, vbreaks = _rotation_rows(canal, c, _arc_argument(arc))
    return _one(_assemble(rows, vbreaks), "canal_from_touching_curve")


# --------------------------------------------------------------------------- Dahl's (n, 2) construction


def _bern_to_power(b: np.ndarray) -> np.ndarray:
    """Power coefficients (lowest first) in s of a Bernstein polynomial on [0, 1] (axis 0)."""
    n = b.shape[0] - 1
    out = np.zeros_like(b, dtype=float)
    for k in range(n + 1):
        for j in range(k, n + 1):
            out[j] = out[j] + b[k] * (math.comb(n, k) * math.comb(n - k, j - k) * (-1) ** (j - k))
    return out


def _power_to_bern(p: np.ndarray, n: int) -> np.ndarray:
    """Bernstein coefficients of degree n (>= deg p) on [0, 1] of a power-basis polynomial (axis 0)."""
    p = np.asarray(p)
    out = np.zeros((n + 1,) + p.shape[1:], dtype=p.dtype)
    for k in range(n + 1):
        for j in range(min(k, p.shape[0] - 1) + 1):
            out[k] = out[k] + p[j] * (math.comb(k, j) / math.comb(n, j))
    return out


def _trim(p: np.ndarray, rtol: float = 1e-11) -> np.ndarray:
    p = np.atleast_1d(np.asarray(p))
    scale = np.max(np.abs(p)) if p.size else 0.0
    k = p.size
    while k > 1 and abs(p[k - 1]) <= rtol * scale:
        k -= 1
    return p[:k]


def _pmul(*ps: np.ndarray) -> np.ndarray:
    out = np.atleast_1d(ps[0])
    for p in ps[1:]:
        out = np.convolve(out, np.atleast_1d(p))
    return out


def _padd(*ps: np.ndarray) -> np.ndarray:
    n = max(np.atleast_1d(p).size for p in ps)
    dtype = np.result_type(*ps)
    out = np.zeros(n, dtype=dtype)
    for p in ps:
        p = np.atleast_1d(p)
        out[:p.size] += p
    return out


def _pder(p: np.ndarray) -> np.ndarray:
    return _P.polyder(p) if np.atleast_1d(p).size > 1 else np.zeros(1)


def _pconj(p: np.ndarray) -> np.ndarray:
    return np.conj(p)


def _divide_exact(p: np.ndarray, d: np.ndarray, rtol: float = 1e-12) -> np.ndarray | None:
    """q with q d = p (least squares on the convolution matrix) if the residual is small, else None."""
    p, d = np.atleast_1d(p), np.atleast_1d(d)
    nq = p.size - d.size + 1
    if nq < 1:
        return None
    a = np.zeros((p.size, nq), dtype=np.result_type(p, d))
    for j in range(nq):
        a[j:j + d.size, j] = d
    q = np.linalg.lstsq(a, p, rcond=None)[0]
    if np.max(np.abs(a @ q - p)) <= rtol * max(np.max(np.abs(p)), 1e-300):
        return q
    return None


def _roots(p: np.ndarray) -> np.ndarray:
    """Roots, each polished by Newton steps (kept only where they improve the residual)."""
    p = _trim(p)
    if p.size <= 1:
        return np.zeros(0, dtype=complex)
    z = _P.polyroots(p).astype(complex)
    dp = _P.polyder(p)
    for _ in range(3):
        f, g = _P.polyval(z, p), _P.polyval(z, dp)
        step = np.where(g != 0, f / np.where(g != 0, g, 1.0), 0.0)
        better = np.abs(_P.polyval(z - step, p)) < np.abs(f)
        z = np.where(better, z - step, z)
    return z


def _conv_matrix(p: np.ndarray, n: int) -> np.ndarray:
    """Matrix of q -> p q for q of degree n (power coefficients)."""
    p = np.atleast_1d(p)
    a = np.zeros((p.size + n, n + 1), dtype=p.dtype)
    for j in range(n + 1):
        a[j:j + p.size, j] = p
    return a


def _stack_rows(blocks: list[list[np.ndarray | None]], widths: list[int]) -> np.ndarray:
    rows = []
    for row in blocks:
        h = max(b.shape[0] for b in row if b is not None)
        parts = []
        for b, w in zip(row, widths):
            blk = np.zeros((h, w), dtype=complex)
            if b is not None:
                blk[:b.shape[0], :b.shape[1]] = b
            parts.append(blk)
        rows.append(np.concatenate(parts, axis=1))
    return np.concatenate(rows, axis=0)


def _real_quotients(polys: list[np.ndarray]) -> list[np.ndarray]:
    """``p_i / g`` for the common real factor g of largest degree of real polynomials ``polys``,
    found without roots: the quotients q_i (degrees deg p_i - D) span the null space of
    ``q_i p_0 - q_0 p_i = 0`` (SVD), tried from the largest D down; accepted only if
    ``g = p_0 / q_0`` reproduces every ``p_i = g q_i`` to 1e-12 relative."""
    polys = [_trim(np.real(p)) for p in polys]
    big = max(float(np.max(np.abs(p))) for p in polys)
    live = [i for i, p in enumerate(polys) if np.max(np.abs(p)) > 1e-13 * big]
    if not live:
        return polys
    ps = [polys[i] for i in live]
    order = sorted(range(len(ps)), key=lambda i: ps[i].size)
    p0 = ps[order[0]]
    for D in range(p0.size - 1, 0, -1):
        degs = [p.size - 1 - D for p in ps]
        widths = [d + 1 for d in degs]
        blocks = []
        for i in order[1:]:
            row: list = [None] * len(ps)
            row[i] = _conv_matrix(p0, degs[i]).astype(complex)
            row[order[0]] = -_conv_matrix(ps[i], degs[order[0]]).astype(complex)
            blocks.append(row)
        if blocks:
            a = np.real(_stack_rows(blocks, widths))
            _, sv, vt = np.linalg.svd(a)
            if sv.size == vt.shape[0] and sv[-1] > 1e-10 * sv[0]:
                continue
            vec = vt[-1]
        else:
            vec = None
        if vec is None:  # a single polynomial: nothing to compare with, leave it
            return polys
        offs = np.concatenate([[0], np.cumsum(widths)])
        qs = [vec[offs[i]:offs[i + 1]] for i in range(len(ps))]
        g = _divide_exact(p0, qs[order[0]])
        if g is None:
            continue
        if all(np.max(np.abs(_padd(_pmul(g, q), -p))) <= 1e-12 * np.max(np.abs(p)) for q, p in zip(qs, ps)):
            out = [np.zeros(1) for _ in polys]
            for i, q in zip(live, qs):
                out[i] = _trim(q * g[-1])  # monic g: the quotients carry the constants
            return out
    return polys


def _cancel_real(polys: list[np.ndarray]) -> list[np.ndarray]:
    """Divide real or complex polynomials (in the real variable s) by their largest common real
    factor (complex ones through their real and imaginary parts)."""
    parts = []
    for p in polys:
        p = np.atleast_1d(p)
        parts.append(np.real(p))
        if np.iscomplexobj(p):
            parts.append(np.imag(p))
    qs = _real_quotients(parts)
    out, k = [], 0
    for p in polys:
        if np.iscomplexobj(np.atleast_1d(p)):
            out.append(_trim(_padd(qs[k].astype(complex), 1j * qs[k + 1])))
            k += 2
        else:
            out.append(qs[k])
            k += 1
    return out


def _lift(x: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(U0, U1) complex polynomials of least degree with P_S(U0, U1) proportional to x (Dahl eq. (4):
    U1/U0 = (x0 - x3)/(x1 + i x2) = (x1 - i x2)/(x0 + x3), U0 = gcd(x0 + x3, x1 + i x2)), found as the
    null vector (SVD) of the linear system ``U1 (x0 + x3) = U0 (x1 - i x2)``,
    ``U1 (x1 + i x2) = U0 (x0 - x3)`` for the smallest degree with one."""
    x0, x1, x2, x3 = (np.atleast_1d(p).astype(complex) for p in x)
    e = [_padd(x0, x3), _padd(x1, -1j * x2), _padd(x1, 1j * x2), _padd(x0, -x3)]
    n = max(p.size for p in e) - 1
    for k in range(0, n + 1):
        blocks = [[-_conv_matrix(e[1], k), _conv_matrix(e[0], k)], [-_conv_matrix(e[3], k), _conv_matrix(e[2], k)]]
        a = _stack_rows(blocks, [k + 1, k + 1])
        _, sv, vt = np.linalg.svd(a)
        if sv[-1] <= 1e-11 * sv[0]:
            v = np.conj(vt[-1])
            return _trim(v[:k + 1]), _trim(v[k + 1:])
    raise UnsupportedError("Dahl lifting failed: no polynomial lift of a Gauss image was found")


def _ps(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> list[np.ndarray]:
    """Polarised generalised stereographic projection P_S(a, b) (real polynomials), P_S(a, a) = P_S(a):
    (Re(a0 b0* + a1 b1*), Re(a0 b1* + b0 a1*), Im(a0 b1* + b0 a1*), Re(a0 b0* - a1 b1*))."""
    a0, a1 = a
    b0, b1 = b
    s00 = _pmul(a0, _pconj(b0))
    s11 = _pmul(a1, _pconj(b1))
    s01 = _padd(_pmul(a0, _pconj(b1)), _pmul(b0, _pconj(a1)))
    return [np.real(_padd(s00, s11)), np.real(s01), np.imag(s01), np.real(_padd(s00, -s11))]


def _signed_axes() -> list[np.ndarray]:
    """Signed permutation matrices Q (det +1) sending each of +-e1, +-e2, +-e3 to e3."""
    out = []
    for k in range(3):
        for sgn in (1.0, -1.0):
            i, j = [x for x in range(3) if x != k]
            q = np.zeros((3, 3))
            q[2, k] = sgn
            q[0, i] = 1.0
            q[1, j] = sgn
            if np.linalg.det(q) < 0:
                q[0] = -q[0]
            out.append(q)
    return out


def _dahl_piece(num: dict, h: float, orientation: str, t0: float, t1: float) -> list[list[np.ndarray]]:
    """The three homogeneous v-control columns (lists of 4 real power polynomials in s) of one piece.

    ``num``: power polynomials in s on the piece: A (3), W, ar, br (spine A/W, radius ar/br), P, Wp
    (start), Q, Wq (end)."""
    A, W, ar, br = num["A"], num["W"], num["ar"], num["br"]

    def gauss(Pc, Wc):
        # N = (c - m)/r = (P W - A Wc) br / (Wc W ar): homogeneous (x0; x)
        vec = [_pmul(_padd(_pmul(Pc[k], W), -_pmul(A[k], Wc)), br) for k in range(3)]
        x0 = _pmul(Wc, W, ar)
        xs = _cancel_real([_trim(p) for p in [x0] + vec])
        s = np.sign(_P.polyval(0.5, xs[0]))
        return [s * p for p in xs]

    alpha = gauss(num["P"], num["Wp"])
    beta = gauss(num["Q"], num["Wq"])
    # B = delta (r', m'): the circle of Gauss images is B0 x0 + B.x = 0
    Wd = _pder(W) / h
    brd = _pder(br) / h
    rp = _padd(_pmul(_pder(ar) / h, br), -_pmul(ar, brd))
    B0 = _pmul(rp, W, W)
    Bv = [_pmul(_padd(_pmul(_pder(A[k]) / h, W), -_pmul(A[k], Wd)), br, br) for k in range(3)]
    Bs = _cancel_real([_trim(p) for p in [B0] + Bv])
    # choose the pole to single out: keep both end point curves away from -e3 after rotation
    ss = np.linspace(0.0, 1.0, 33)
    na = np.stack([_P.polyval(ss, p) for p in alpha[1:]], -1) / _P.polyval(ss, alpha[0])[:, None]
    nb = np.stack([_P.polyval(ss, p) for p in beta[1:]], -1) / _P.polyval(ss, beta[0])[:, None]
    gap = np.linalg.norm(na - nb, axis=-1)
    if gap.max() <= 1e-9:
        raise UnsupportedError(f"dahl_patch: the start and end curves coincide on t in [{t0:.12g}, {t1:.12g}]; "
                               f"there is no arc between them")
    best = max(_signed_axes(), key=lambda q: min((na @ q[2]).min(), (nb @ q[2]).min()))
    if min((na @ best[2]).min(), (nb @ best[2]).min()) <= -0.9:
        raise UnsupportedError(f"Dahl lifting: no coordinate pole avoids the arc end points on "
                               f"t in [{t0:.12g}, {t1:.12g}]")

    def rot(x):
        return [x[0]] + [_padd(*[best[i, k] * x[1 + k] for k in range(3)]) for i in range(3)]

    ra, rb, rB = rot(alpha), rot(beta), rot(Bs)
    X = _lift(ra)
    Y = _lift(rb)
    M00, M11 = _padd(rB[0], rB[3]), _padd(rB[0], -rB[3])
    M01, M10 = _padd(rB[1], 1j * rB[2]), _padd(rB[1], -1j * rB[2])
    MY0 = _padd(_pmul(M00, Y[0]), _pmul(M01, Y[1]))
    MY1 = _padd(_pmul(M10, Y[0]), _pmul(M11, Y[1]))
    qxy = _trim(_padd(_pmul(_pconj(X[0]), MY0), _pmul(_pconj(X[1]), MY1)))
    # Re(lam0* lam1 X^H M Y) = 0 keeps the line's image in the plane B.x = 0: mu = lam0* lam1 = i conj(q)
    mu = 1j * _pconj(qxy)
    if np.max(np.abs(mu)) == 0:
        raise UnsupportedError(f"Dahl lifting coefficient vanishes identically on t in [{t0:.12g}, {t1:.12g}] "
                               f"(end points coincide or the lifting degenerates)")
    mu = _cancel_real([mu])[0]
    roots = _roots(mu)
    near = roots[(np.abs(roots.imag) <= 1e-7 * max(1.0, float(np.max(np.abs(roots), initial=1.0))))
                 & (roots.real >= -1e-9) & (roots.real <= 1 + 1e-9)]
    if near.size:
        raise UnsupportedError(f"Dahl lifting coefficient vanishes at t = {t0 + near[0].real * h:.12g}: the "
                               f"arc end points meet there")
    k = roots.size
    dX, dY = X[0].size - 1, Y[0].size - 1
    dX = max(dX, X[1].size - 1)
    dY = max(dY, Y[1].size - 1)
    k0 = int(np.clip(round((k + dY - dX) / 2), 0, k))
    # lam1 gets k - k0 roots; lam0* = mu / lam1 by exact division, so that lam0* lam1 = mu even where
    # roots are clustered (their errors cancel in the quotient)
    l1 = np.ones(1, dtype=complex)
    for z in roots[np.argsort(np.abs(roots))][k0:]:
        l1 = _pmul(l1, np.array([-z, 1.0]))
    l0c = _divide_exact(mu, l1, 1e-11) if l1.size > 1 else mu
    if l0c is None:
        raise UnsupportedError(f"Dahl lifting coefficient could not be split on t in [{t0:.12g}, {t1:.12g}]")
    lam0 = _pconj(l0c)
    a = (_pmul(lam0, X[0]), _pmul(lam0, X[1]))
    b = (_pmul(l1, Y[0]), _pmul(l1, Y[1]))
    cols = [_ps(a, a), _ps(a, b), _ps(b, b)]
    # which arc: the direction of the tangent at v = 0 about m' decides (homogeneous derivative
    # x0(0) X'(0) - X(0) x0'(0) is 2 (c0_0 c1 - c1_0 c0) for the Bernstein columns c0, c1)
    sm = 0.5
    c0 = np.array([_P.polyval(sm, p) for p in cols[0]])
    c1 = np.array([_P.polyval(sm, p) for p in cols[1]])
    tan = c0[0] * c1[1:] - c1[0] * c0[1:]
    n_a = np.array([_P.polyval(sm, p) for p in ra[1:]]) / _P.polyval(sm, ra[0])
    n_b = np.array([_P.polyval(sm, p) for p in rb[1:]]) / _P.polyval(sm, rb[0])
    axis = best @ np.array([_P.polyval(sm, _padd(_pmul(_pder(A[k]) / h, W), -_pmul(A[k], Wd))) for k in range(3)])
    positive = np.dot(np.cross(n_a, tan), axis) > 0
    if orientation == "short":
        want = np.dot(np.cross(n_a, n_b), axis) > 0
        # the shorter arc must keep its turning sense over the whole piece (it flips at 180 degrees)
        mps = np.stack([_P.polyval(ss, _padd(_pmul(_pder(A[k]) / h, W), -_pmul(A[k], Wd))) for k in range(3)], -1)
        e = mps / np.linalg.norm(mps, axis=-1, keepdims=True)
        turn = np.sum(np.cross(na, nb) * e, -1)
        # angle on the circle about its centre (N.e) e: a sense change is fine through 0 degrees (the
        # curves meet), not through 180
        ca = na - np.sum(na * e, -1, keepdims=True) * e
        cb = nb - np.sum(nb * e, -1, keepdims=True) * e
        flip = np.flatnonzero((np.sign(turn[:-1]) != np.sign(turn[1:])) | (turn[:-1] == 0))
        bad = [j for j in flip if np.sum(ca[j] * cb[j]) + np.sum(ca[j + 1] * cb[j + 1]) < 0]
        if bad:
            i = bad[0]
            d = turn[i] - turn[i + 1]
            s_star = ss[i] + (ss[i + 1] - ss[i]) * (turn[i] / d if d != 0 else 0.0)
            raise BadInputError(f"dahl_patch: the arc between start and end reaches 180 degrees near t = "
                                f"{t0 + s_star * h:.6g}, so the shorter arc is not defined there; use "
                                f"orientation='positive' or 'negative'")
    else:
        want = orientation == "positive"
    if want != positive:
        b = (-b[0], -b[1])
        cols = [_ps(a, a), _ps(a, b), _ps(b, b)]
    # undo the rotation on the vector part; F = m + r N homogeneous: (A br x0 + ar W x ; W br x0)
    out = []
    for c in cols:
        xv = [_padd(*[best[i, k] * c[1 + i] for i in range(3)]) for k in range(3)]
        hom = [_padd(_pmul(A[k], br, c[0]), _pmul(ar, W, xv[k])) for k in range(3)] + [_pmul(W, br, c[0])]
        out.append(hom)
    flat = _cancel_real([p for c in out for p in c])
    out = [flat[4 * j:4 * j + 4] for j in range(3)]
    if _P.polyval(0.5, out[0][3]) < 0:  # a cancelled real factor may be negative on the piece
        out = [[-p for p in c] for c in out]
    return out


def _match_joins(rows: list) -> list:
    """Scale the v-columns of each piece by ``sig rho^j`` (sig, rho > 0: a homogeneous factor and a
    Moebius reparametrisation in v) so that it continues the previous piece as a homogeneous patch."""
    out = [rows[0]]
    for a, b, (p,) in rows[1:]:
        left = out[-1][2][0][-1]  # (3, 4) homogeneous columns at the join
        right = p[0]
        sig = left[0, 3] / right[0, 3]
        rho2 = left[2, 3] / (right[2, 3] * sig)
        if not (sig > 0 and rho2 > 0):
            out.append((a, b, [p]))
            continue
        scale = sig * math.sqrt(rho2) ** np.arange(3)
        out.append((a, b, [p * scale[None, :, None]]))
    return out


def _dahl_rows(canal: CanalSurface, start: NurbsCurve, end: NurbsCurve, orientation: str) -> list:
    a, b = canal.domain
    law = canal.radius if isinstance(canal.radius, NurbsCurve) else None
    ks = [canal.spine.knots, start.knots, end.knots] + ([law.knots] if law is not None else [])
    breaks = _union_breaks(ks, a, b)
    sp, s0, s2 = (_pieces_on(c, breaks) for c in (canal.spine, start, end))
    lp = _pieces_on(law, breaks) if law is not None else None
    rows = []
    for i in range(breaks.size - 1):
        h = breaks[i + 1] - breaks[i]
        num = {"A": [_bern_to_power(sp[i][0][:, k]) for k in range(3)], "W": _bern_to_power(sp[i][1]),
               "P": [_bern_to_power(s0[i][0][:, k]) for k in range(3)], "Wp": _bern_to_power(s0[i][1]),
               "Q": [_bern_to_power(s2[i][0][:, k]) for k in range(3)], "Wq": _bern_to_power(s2[i][1])}
        if law is None:
            num["ar"], num["br"] = np.array([float(canal.radius)]), np.ones(1)
        else:
            num["ar"], num["br"] = _bern_to_power(lp[i][0][:, 0]), _bern_to_power(lp[i][1])
        cols = _dahl_piece(num, h, orientation, breaks[i], breaks[i + 1])
        deg = max(p.size for c in cols for p in c) - 1
        patch = np.stack([np.stack([_power_to_bern(p, deg) for p in c], axis=-1) for c in cols], axis=1)
        rows.append((breaks[i], breaks[i + 1], [patch]))
    return _match_joins(rows)


def _split_v(rows: list, k: int) -> tuple[list, list[float]]:
    """Split every row's single v-patch (quadratic in v) into k equal v-pieces (homogeneous)."""
    vb = list(np.linspace(0.0, 1.0, k + 1))
    out = []
    for a, b, (patch,) in rows:
        pieces = [np.swapaxes(bezier.restrict(np.swapaxes(patch, 0, 1), vb[j], vb[j + 1]), 0, 1)
                  for j in range(k)]
        out.append((a, b, pieces))
    return out, vb


def _check_dahl(canal: CanalSurface, surf: NurbsSurface, start: NurbsCurve, end: NurbsCurve) -> None:
    err, _ = canal_identity_error(canal, surf, 33)
    t = canal.sample_parameters(8)
    gap = max(float(np.max(np.abs(surf.evaluate(t, np.zeros_like(t)) - start.evaluate(t)))),
              float(np.max(np.abs(surf.evaluate(t, np.ones_like(t)) - end.evaluate(t)))))
    scale = max(1.0, float(np.max(np.abs(canal.spine.poles))))
    if max(err, gap) > 1e-9 * scale:
        raise UnsupportedError(f"Dahl's construction lost accuracy here (canal identity violation {err:.3g}, "
                               f"boundary gap {gap:.3g}); use canal_arc_surface")


def dahl_patch(spine: NurbsCurve, radius: float | NurbsCurve, start: NurbsCurve, end: NurbsCurve,
               orientation: str = "short") -> NurbsSurface:
    """Dahl's minimal-bidegree rational canal patch between two rational curves on the characteristic
    circles (Dahl, MMCS 2012, Alg. 1 and 2; digest section B).

    Per Bezier piece (power basis in the piece parameter s in [0, 1]): the Gauss images
    ``alpha = (c0 - m)/r``, ``beta = (c1 - m)/r`` as homogeneous real polynomials (common real factors
    cancelled) are lifted to ``X, Y`` in CP^1 by eq. (4) ``L(x) = (U0, U0 (x0 - x3)/(x1 + i x2))``,
    ``U0 = gcd(x0 + x3, x1 + i x2)``, computed without roots as the least-degree null vector of the
    linear conditions ``U1/U0 = (x1 - i x2)/(x0 + x3) = (x0 - x3)/(x1 + i x2)`` (SVD); the coordinates
    are first turned by a signed permutation so that no end point comes near the singled-out pole
    (0, 0, -1), Dahl's Remark 3.  Common real factors are likewise found as null vectors of
    ``q_i p_0 = q_0 p_i`` and accepted only by exact division.  The line ``V = (1 - v) lam0 X + v lam1 Y`` is mapped by
    ``P_S(U0, U1) = (|U0|^2 + |U1|^2, 2 Re U0 U1*, 2 Im U0 U1*, |U0|^2 - |U1|^2)``; with
    ``M`` the Hermitian form of the circle's plane ``B0 x0 + B.x = 0``, ``B = delta (r', m')``,
    ``P_S(V)`` stays in that plane iff ``Re(lam0* lam1 X^H M Y) = 0``: ``lam0* lam1 = i conj(X^H M Y)``
    up to a real factor (the content of Dahl's eq. (5)/(6), here derived directly so that antipodal
    end points need no special case); real factors are removed and the roots split evenly between
    lam0 and lam1 (Alg. 1 step 2); the sign picks the arc.  ``F = m + r N``.  Common real factors of the
    homogeneous patch are cancelled; each piece's v-columns are scaled by ``sig rho^j`` (a constant
    factor and Moebius shift) to continue the previous piece, and one global Moebius shift balances
    the end weights.

    ``orientation``: ``"short"`` (the shorter arc, as canal_arc_surface; must stay below 180 degrees),
    ``"positive"`` / ``"negative"`` (turning positively / negatively about m' from start to end; any
    angle below 360 degrees).  u = spine parameter, v in [0, 1] (v-pieces added where a middle weight
    is not positive), C0 knots at the input knots.  The result is checked by the canal identities and
    the boundary curves (UnsupportedError if the numerics fail, with the reason); UnsupportedError also
    where the lifting degenerates (end points meeting, u-degree above 25).
    """
    canal = spine if isinstance(spine, CanalSurface) else CanalSurface(spine, radius)
    if orientation not in ("short", "positive", "negative"):
        raise BadInputError(f"orientation must be 'short', 'positive' or 'negative', got {orientation!r}")
    _check_on_circles(canal, start, "start")
    _check_on_circles(canal, end, "end")
    rows = _dahl_rows(canal, start, end, orientation)
    # balance the end weights by one Moebius reparametrisation in v (column j times rho^j, the same rho
    # on every piece so that the pieces still join)
    s9 = np.linspace(0.0, 1.0, 9)
    ratios = np.concatenate([bezier.de_casteljau(p[:, 0, -1], s9) / bezier.de_casteljau(p[:, 2, -1], s9)
                             for _, _, (p,) in rows])
    if np.all(ratios > 0):
        rho = math.sqrt(float(np.exp(np.mean(np.log(ratios)))))
        rows = [(a, b, [p * (rho ** np.arange(3))[None, :, None]]) for a, b, (p,) in rows]
    for k in (1, 2, 4, 8):
        split, vb = _split_v(rows, k)
        # a middle weight function that is not clearly positive (a half circle has w1 = 0) needs v-pieces
        s65 = np.linspace(0.0, 1.0, 65)
        if k < 8 and any(np.min(bezier.de_casteljau(p[:, 1, -1], s65)) <= 1e-9 * np.max(np.abs(p[..., -1]))
                         for _, _, ps in split for p in ps):
            continue
        try:
            surfaces = _assemble(split, vb)
            break
        except BadInputError as exc:
            if k == 8:
                raise UnsupportedError(f"dahl_patch: no positive-weight form with {k} v-pieces ({exc})") from None
    surf = _one(surfaces, "dahl_patch")
    _check_dahl(canal, surf, start, end)
    return surf


def _antipode_curve(canal: CanalSurface, c: NurbsCurve) -> NurbsCurve:
    """The point opposite c on each characteristic circle, ``2 C - c`` with
    ``C = m + ((c - m).m'/|m'|^2) m'`` (formula (3) with sig = 0; ``2 m - c`` for a constant radius),
    exact per Bezier piece."""
    a, b = canal.domain
    breaks = _union_breaks([canal.spine.knots, c.knots], a, b)
    sp, cp = _pieces_on(canal.spine, breaks), _pieces_on(c, breaks)
    ctrls = []
    for i in range(breaks.size - 1):
        h = breaks[i + 1] - breaks[i]
        (A, B), W = _common_denominator([sp[i], cp[i]])
        if not isinstance(canal.radius, NurbsCurve):  # r' = 0: C = m
            num, den = _add(2.0 * A, -B), W
        else:
            E = _quotient_numerator(A, W, h)
            G = _dot(E, E)
            Dn = _add(B, -A)
            # 2C - c = (2 A G + 2 (Dn.E) E - B G) / (W G)
            num = _add(_vmul(G, 2.0 * A), _vmul(2.0 * _dot(Dn, E), E), -_vmul(G, B))
            den = _mul(W, G)
        deg = max(num.shape[0], den.shape[0]) - 1
        ctrls.append(np.concatenate([_elev(num, deg), _elev(den, deg)[:, None]], axis=1))
    deg = max(x.shape[0] for x in ctrls) - 1
    ctrls = [_elev(x, deg) for x in ctrls]
    poles = np.concatenate([ctrls[0]] + [x[1:] for x in ctrls[1:]])
    mults = [deg + 1] + [deg] * (len(ctrls) - 1) + [deg + 1]
    w = poles[:, -1]
    if np.any(w <= 0):
        raise UnsupportedError("the antipodal curve has a non-positive weight")
    return NurbsCurve(deg, breaks, mults, poles[:, :-1] / w[:, None], w)


def dahl_full_circle(spine: NurbsCurve, radius: float | NurbsCurve, touching: NurbsCurve
                     ) -> tuple[NurbsSurface, NurbsSurface]:
    """The whole canal surface as two Dahl patches (:func:`dahl_patch`, orientation "positive"):
    from the touching curve c to its antipode ``2 C - c`` on each characteristic circle and back,
    each half turning positively about m' (v = 0 on c for the first, on the antipode for the second).
    UnsupportedError where the construction does not apply (see dahl_patch)."""
    canal = spine if isinstance(spine, CanalSurface) else CanalSurface(spine, radius)
    _check_on_circles(canal, touching, "touching")
    anti = _antipode_curve(canal, touching)
    return (dahl_patch(canal, None, touching, anti, "positive"),
            dahl_patch(canal, None, anti, touching, "positive"))


# --------------------------------------------------------------------------- approximation (item 4)


def _touching_frame(canal: CanalSurface, c: NurbsCurve) -> Callable:
    def frame(t: np.ndarray):
        centre, _, e1 = canal.characteristic_circle(t)
        d = c.evaluate(t) - centre
        e2 = d - np.sum(d * e1, axis=-1, keepdims=True) * e1
        e2 = e2 / np.linalg.norm(e2, axis=-1, keepdims=True)
        return e1, e2, np.cross(e1, e2)
    return frame


def _approximate(canal: CanalSurface, arc: tuple[float, float] | None, tolerance: float,
                 frame: Callable | None) -> tuple[NurbsSurface, Certificate]:
    from scipy.interpolate import make_lsq_spline

    th0, th1 = (0.0, 2 * math.pi) if arc is None else arc
    arcs = _arc_pieces(th0, th1)
    angles = np.array([arcs[0][0]] + [q for _, q in arcs])
    half = 0.5 * (angles[1] - angles[0])
    breaks = canal.breakpoints()
    nspan = breaks.size - 1
    sub = 2
    last = math.inf
    while True:
        inner = [np.linspace(breaks[i], breaks[i + 1], sub + 1) for i in range(nspan)]
        flat = [breaks[0]] * 4
        for i in range(nspan):
            flat += list(inner[i][1:-1])
            flat += [breaks[i + 1]] * (3 if i < nspan - 1 else 4)
        flat = np.array(flat)
        # 4 Gauss-like samples per knot interval satisfy Schoenberg-Whitney
        cells = np.concatenate([np.stack([s[:-1], s[1:]], axis=1) for s in inner])
        g = np.array([0.0694318442, 0.3300094782, 0.6699905218, 0.9305681558])
        x = (cells[:, :1] + g[None, :] * (cells[:, 1:] - cells[:, :1])).ravel()
        x = np.concatenate([[breaks[0]], x, [breaks[-1]]])
        pts = canal.point(x[:, None], angles[None, :], frame)  # (nx, K+1, 3)
        centre, _, _ = canal.characteristic_circle(x)
        mids = centre[:, None] + (0.5 * (pts[:, :-1] + pts[:, 1:]) - centre[:, None]) / math.cos(half) ** 2
        ctrl = np.empty((x.size, 2 * len(arcs) + 1, 3))
        ctrl[:, 0::2] = pts
        ctrl[:, 1::2] = mids
        spl = make_lsq_spline(x, ctrl.reshape(x.size, -1), flat, k=3)
        poles = spl.c.reshape(-1, ctrl.shape[1], 3)
        knots, mults = np.unique(flat, return_counts=True)
        nv = ctrl.shape[1]
        wrow = np.ones(nv)
        wrow[1::2] = math.cos(half)
        surf = NurbsSurface((3, 2), knots, mults, np.linspace(0, 1, len(arcs) + 1),
                            [3] + [2] * (len(arcs) - 1) + [3], poles, np.tile(wrow, (poles.shape[0], 1)))
        measured, samples, bound = _measure_distance(canal, surf, len(arcs))
        if bound <= tolerance:
            method = ("approximation: exact circular sections at the fitting samples, homogeneous control "
                      "curves fitted in t by cubic least squares; measured = max |canal distance oracle| "
                      f"(Newton on the spheres' envelope) over a {samples}-point grid; bound = measured + "
                      "a second-difference (Delta^2/8) grid-interpolation estimate: an a-posteriori "
                      "estimate, not a proof")
            return surf, Certificate(tolerance, float(bound), float(measured), samples, method).require()
        if sub >= 512 or bound >= last * 0.9 and sub > 16:
            raise ToleranceUnreachableError(
                f"the canal approximation reaches only {bound:.3g} (tolerance {tolerance:g}) with "
                f"{sub} cubic spans per spine span", limit=bound)
        last = bound
        sub *= 2


def _measure_distance(canal: CanalSurface, surf: NurbsSurface, narcs: int) -> tuple[float, int, float]:
    ku = surf.knots_u
    u = np.concatenate([np.linspace(ku[i], ku[i + 1], 7)[:-1] for i in range(ku.size - 1)] + [ku[-1:]])
    v = np.linspace(0.0, 1.0, 8 * narcs + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    x = surf.evaluate(uu, vv)
    g, _ = canal.distance(x, uu)
    ag = np.abs(g)
    measured = float(ag.max())
    # Delta^2/8 rule on the sampled deviation, using second differences as |g''| h^2 estimates
    d2u = np.abs(g[2:] - 2 * g[1:-1] + g[:-2]).max() if g.shape[0] > 2 else 0.0
    d2v = np.abs(g[:, 2:] - 2 * g[:, 1:-1] + g[:, :-2]).max() if g.shape[1] > 2 else 0.0
    return measured, int(g.size), measured + (d2u + d2v) / 8.0


# --------------------------------------------------------------------------- entry point


def _plane_normal(spine: NurbsCurve) -> np.ndarray | None:
    """Unit normal of the spine's plane if its poles are coplanar (any normal for a line), else None."""
    p = spine.poles
    q = p - p.mean(axis=0)
    scale = max(float(np.max(np.abs(q))), 1e-300)
    _, s, vt = np.linalg.svd(q)
    if s.size < 3 or s[-1] <= 1e-12 * scale * math.sqrt(p.shape[0]):
        if s.size < 2 or s[1] <= 1e-12 * scale * math.sqrt(p.shape[0]):  # a line
            return default_x_direction(vt[0])
        return vt[-1] if s.size >= 3 else np.cross(vt[0], vt[1])
    return None


def _line_or_circle(spine: NurbsCurve) -> tuple[str, np.ndarray, float, np.ndarray] | None:
    """("line", point, 0, unit direction) or ("circle", centre, radius, unit axis with the spine running
    counter-clockwise about it) when the spine is exactly that (checked on the Bernstein coefficients
    of every piece: ``|A - O W|^2 - R^2 W^2 = 0`` for circles), else None."""
    n = _plane_normal(spine)
    if n is None:
        return None
    p = spine.poles
    q = p - p.mean(axis=0)
    scale = max(float(np.max(np.abs(p))), 1e-300)
    _, sv, vt = np.linalg.svd(q)
    if sv.size < 2 or sv[1] <= 1e-12 * max(float(np.max(np.abs(q))), 1e-300) * math.sqrt(p.shape[0]):
        a, b = spine.domain
        d = spine.evaluate(b) - spine.evaluate(a)
        if np.linalg.norm(d) == 0:
            return None
        return "line", spine.evaluate(a), 0.0, d / np.linalg.norm(d)
    a, b = spine.domain
    x = spine.evaluate(np.linspace(a, b, 4)[:3] if np.allclose(spine.evaluate(a), spine.evaluate(b))
                       else np.array([a, 0.5 * (a + b), b]))
    u, v = x[1] - x[0], x[2] - x[0]
    w = np.cross(u, v)
    if np.linalg.norm(w) <= 1e-12 * scale ** 2:
        return None
    centre = x[0] + np.cross(np.dot(u, u) * v - np.dot(v, v) * u, w) / (2 * np.dot(w, w))
    rc = float(np.linalg.norm(x[0] - centre))
    for _, ctrl in bezier_pieces(spine):
        num, den = (ctrl[:, :-1], ctrl[:, -1]) if spine.is_rational else (ctrl, np.ones(1))
        rel = _add(num, -_vmul(den, centre[None, :]))
        res = _add(_dot(rel, rel), -rc * rc * _mul(den, den))
        if np.max(np.abs(res)) > 1e-12 * rc * rc * np.max(np.abs(_mul(den, den))):
            return None
    d = spine.derivatives(np.array([0.5 * (a + b)]), 1)
    axis = w / np.linalg.norm(w)
    if np.dot(np.cross(d[0][0] - centre, d[1][0]), axis) < 0:
        axis = -axis
    return "circle", centre, rc, axis


def _tensor_canal(spine: NurbsCurve, r: float, kind: tuple, arc: tuple[float, float] | None) -> NurbsSurface:
    """Exact tensor-product canal surface of a line or circle spine with constant radius: the section
    ``x = m + r (cos th n + sin th (e1 x n))`` is affine in m for each th (n the plane normal: for a line
    ``default_x_direction`` of its direction; for a circle its axis, e1 x n the outward radial unit
    ``(m - O)/R``), so the poles are ``affine_j(S_i)`` and the weights ``w_i w_j``: bidegree
    (spine degree, 2), u the spine parameter, v in [0, 1] over circle_arc_nurbs(th0, th1)."""
    from .quadrics import circle_arc_nurbs

    th0, th1 = (0.0, 2 * math.pi) if arc is None else arc
    ca = circle_arc_nurbs(th0, th1)
    cth, sth = ca.poles[:, 0], ca.poles[:, 1]
    name, origin, rc, vec = kind
    S = spine.poles[:, None, :]
    if name == "line":
        n = default_x_direction(vec)
        out = np.cross(vec, n)
        poles = S + r * (cth[None, :, None] * n + sth[None, :, None] * out)
    else:
        # m + r (cos th axis + sin th (m - O)/R) = O + (m - O)(1 + r sin th / R) + r cos th axis
        poles = origin + (S - origin) * (1 + r * sth[None, :, None] / rc) + r * cth[None, :, None] * vec
    wu = spine.weights if spine.is_rational else np.ones(spine.n_poles)
    kv = (ca.knots - ca.knots[0]) / (ca.knots[-1] - ca.knots[0])
    kv[0], kv[-1] = 0.0, 1.0
    weights = wu[:, None] * ca.weights[None, :]
    return NurbsSurface((spine.degree, 2), spine.knots, spine.mults, kv, ca.mults, poles,
                        None if not spine.is_rational and np.all(ca.weights == 1) else weights,
                        (spine.periodic, False))


def canal_surface(spine: NurbsCurve, radius: float | NurbsCurve, tolerance: float = 1e-6,
                  arc: Any = "full", touching: NurbsCurve | None = None
                  ) -> tuple[list[NurbsSurface], Certificate]:
    """The canal surface of (spine, radius) as NURBS faces with a certificate.

    Exact (Certificate(exact=True, bound=0, measured = largest canal-identity violation at samples)):
    a given rational ``touching`` curve (formula (3)); a constant radius on a line or circle spine
    (tensor product, see :func:`_tensor_canal`; theta from n = default_x_direction(line direction) or
    from the circle's axis, oriented so the spine turns counter-clockwise); a constant radius on any
    other planar spine, where ``c = m + r n_plane`` is a rational touching curve (conics: pipes; n
    oriented so that the spine turns counter-clockwise about it on the whole).
    ``arc=(th0, th1)`` is measured from the touching curve about m'; exact only for a
    Pythagorean-hodograph spine (lines, circles), otherwise approximated.  Everything else: the
    approximation of the module docstring, angles measured from ``touching`` if given, else from the
    rotation-minimising frame, certified by an a-posteriori measurement (stated in ``method``).
    Several faces are returned where the inputs join only C0.
    """
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not tolerance > 0 \
            or not math.isfinite(tolerance):
        raise BadInputError(f"tolerance must be a positive number, got {tolerance!r}")
    canal = CanalSurface(spine, radius)
    arc_t = _arc_argument(arc)
    how = "given touching curve"
    if touching is None and not isinstance(canal.radius, NurbsCurve):
        kind = _line_or_circle(canal.spine)
        if kind is not None:
            surf = _tensor_canal(canal.spine, canal.radius, kind, arc_t)
            measured, samples = canal_identity_error(canal, surf)
            method = (f"exact tensor product: the spine is a {kind[0]} and every section point is an affine "
                      f"image of the spine point (poles affine_j(S_i), weights w_i w_j); measured: canal "
                      f"identities |x - m| = r and (x - m).m' = -r r' at samples")
            return [surf], Certificate(float(tolerance), 0.0, measured, samples, method, exact=True).require()
        n = _plane_normal(canal.spine)
        if n is not None:
            d = canal.spine_derivatives(canal.sample_parameters(8), 2)
            if np.sum(np.cross(d[1], d[2]) @ n) < 0:  # orient n so the spine turns counter-clockwise
                n = -n
            touching = canal.spine.with_poles(canal.spine.poles + canal.radius * n)
            how = "touching curve m + r n on the planar spine's side"
    if touching is not None:
        _check_on_circles(canal, touching, "touching")
        try:
            rows, vbreaks = _rotation_rows(canal, touching, arc_t)
            surfaces = _assemble(rows, vbreaks)
        except UnsupportedError:
            surfaces = None
        if surfaces is not None:
            measured, samples = 0.0, 0
            for s in surfaces:
                m_s, n_s = canal_identity_error(canal, s)
                measured, samples = max(measured, m_s), samples + n_s
            method = (f"exact rational canal surface by the rotation formula (3) of Bizzarri-Lavicka from a "
                      f"{how}; measured: canal identities |x - m| = r and (x - m).m' = -r r' at samples")
            return surfaces, Certificate(float(tolerance), 0.0, measured, samples, method, exact=True).require()
    frame = _touching_frame(canal, touching) if touching is not None else None
    surf, cert = _approximate(canal, arc_t, float(tolerance), frame)
    return [surf], cert


# --------------------------------------------------------------------------- Dupin cyclides


def dupin_cyclide(a: float, c: float, mu: float, theta_range: Sequence[float] = (0.0, 2 * math.pi),
                  psi_range: Sequence[float] = (0.0, 2 * math.pi), frame: Any = None,
                  max_arc: float = math.pi / 3) -> NurbsSurface:
    """An exact rational biquadratic patch of the Dupin ring cyclide (canal_digest.md F.3):

    with ``c < mu < a``, ``b^2 = a^2 - c^2`` and ``D = a - c cos(theta) cos(psi)``,
    ``x = (mu (c - a cos theta cos psi) + b^2 cos theta) / D``, ``y = b sin theta (a - mu cos psi) / D``,
    ``z = b sin psi (c cos theta - mu) / D``; it satisfies
    ``(x^2 + y^2 + z^2 - mu^2 + b^2)^2 = 4 (a x - c mu)^2 + 4 b^2 y^2`` and is a canal surface in two
    ways (the theta-spheres are centred at ``(a cos theta, b sin theta, 0)`` with radius
    ``|mu - c cos theta|``).

    Every homogeneous coordinate (numerators and D) is a bilinear form in ``(1, cos theta, sin theta)``
    and ``(1, cos psi, sin psi)``, so substituting the exact rational quadratic circle arcs
    (:func:`kernel.quadrics.circle_arc_nurbs`, arcs of at most ``max_arc``) in both directions gives
    the patch exactly, degree (2, 2), u = theta and v = psi at the knots (the rational parameters of
    the arcs between them).  The arcs are subdivided until every weight is positive.  ``frame``: a
    :class:`kernel.quadrics.Frame` placing the cyclide (default: the world axes).
    """
    from .quadrics import Frame, circle_arc_nurbs

    for name, value in (("a", a), ("c", c), ("mu", mu)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise BadInputError(f"{name} must be a finite number, got {value!r}")
    if not 0.0 <= c < mu < a:
        raise BadInputError(f"a ring cyclide needs 0 <= c < mu < a, got a = {a}, c = {c}, mu = {mu}")
    frame = Frame() if frame is None else frame
    b2 = a * a - c * c
    b = math.sqrt(b2)
    # coefficient tensor T[k, i, j]: coordinate k (x, y, z, D) of the bilinear form in
    # (1, cos t, sin t)_i (1, cos p, sin p)_j
    t = np.zeros((4, 3, 3))
    t[0, 0, 0] = mu * c
    t[0, 1, 1] = -mu * a
    t[0, 1, 0] = b2
    t[1, 2, 0] = b * a
    t[1, 2, 1] = -b * mu
    t[2, 1, 2] = b * c
    t[2, 0, 2] = -b * mu
    t[3, 0, 0] = a
    t[3, 1, 1] = -c
    arc = max_arc
    for _ in range(12):
        ath = circle_arc_nurbs(float(theta_range[0]), float(theta_range[1]), arc)
        aps = circle_arc_nurbs(float(psi_range[0]), float(psi_range[1]), arc)
        ht = np.column_stack([ath.weights, ath.poles * ath.weights[:, None]])  # (w, w cos, w sin)
        hp = np.column_stack([aps.weights, aps.poles * aps.weights[:, None]])
        hom = np.einsum("kij,ui,vj->uvk", t, ht, hp)
        if np.all(hom[..., 3] > 0.0):
            break
        arc *= 0.5
    else:  # pragma: no cover - D > 0 on the torus of parameters makes fine arcs positive
        raise UnsupportedError("no positive-weight rational form of this cyclide patch was found")
    w = hom[..., 3]
    local = hom[..., :3] / w[..., None]
    poles = frame.to_world(local)
    return NurbsSurface((2, 2), ath.knots, ath.mults, aps.knots, aps.mults, poles, w, (False, False))
