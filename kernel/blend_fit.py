"""Certified rational B-spline approximation of a general rolling-ball blend (canal_digest F.4).

Input: two quadrics ``q0, q1``, the ball radius ``R``, ``ball_side`` (the ball centre lies at signed
distance ``ball_side[k] * R`` from ``q_k``, i.e. on the offset ``o_k = q_k.offset(ball_side[k] R)``)
and one traced component of ``o0 ∩ o1`` (:class:`kernel.offset_intersection.SpineBranch`).

Construction.

1. **Exact spine, uniformising parameter.**  The spine is the integral curve of
   ``dm / dtau = grad F0 x grad F1`` (``F_k`` the implicit equations of the offsets) through the
   branch's first point, integrated by DOP853 (rtol = atol = 1e-13, dense output) up to the event
   plane through the branch's last point (a loop: back through its first point).  For two quadrics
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
   equations; at least 4 points per span and twice the pole count) with a degree-``p`` B-spline:
   periodic for a loop (the surface is periodic in ``u``, no seam; ``kernel.bspline.to_clamped``
   gives a clamped form with its seam at t = 0 if needed), clamped otherwise.  The knots
   equidistribute the density ``(max |D^4 rows|)^(1/4)`` (4th differences of the exact rows on
   256 probe points, smoothed, floored at 1/5 of the mean): high derivatives are dominated by the
   nearest complex singularities, so knots gather where those are close (pipe tee at 1e-6: 24
   spans instead of 29 with uniform knots).  The first boundary row has weight exactly 1.  The span count is searched (secant on ``log err`` against
   ``log n``, then bisection) for the smallest one whose envelope error (8 points per span x 9
   across) is at most ``0.4 tolerance``; the degree is the one of the three highest odd degrees
   up to ``max_degree`` (7, 9, 11 by default) with the fewest poles.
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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import cho_factor, cho_solve

from .certify import Certificate
from .envelope import grid_points_normals
from .errors import BadInputError, NoContactError, ToleranceUnreachableError, UnsupportedError
from .nurbs import MAX_DEGREE, NurbsCurve, NurbsSurface
from .offset_intersection import SpineBranch, project_to_intersection
from .quadrics import Cone, Quadric, Torus

__all__ = ["FittedBlend", "Section", "exact_spine", "exact_sections", "fit_rolling_ball"]

_SPLIT_ANGLE = math.radians(170.0)  # arcs above this get two spans (the single span's middle
# weight cos^2 h is then below 0.0076; single spans fitted far better than split ones up to here)
_FIT_PER_SPAN = 4  # least-squares points per span
_REFINE_PER_SPAN, _REFINE_ACROSS = 8, 9  # envelope check while choosing the span count
_CHECK_PER_SPAN, _CHECK_ACROSS = 32, 33  # the certificate's grid
_TARGET = 0.4  # the refinement aims at this fraction of the tolerance (the estimate doubles it)
_MAX_SPANS = 1000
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

    sign = 1.0
    _, n0, _, _ = o0._project(m0)
    _, n1, _, _ = o1._project(m0)
    if np.cross(n0, n1) @ t0 < 0:
        sign = -1.0

    def speed(x):
        _, n0, _, _ = o0._project(x)
        _, n1, _, _ = o1._project(x)
        return _gradient_scale(o0, x) * _gradient_scale(o1, x) * np.cross(n0, n1)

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

    def end_event(s, x):
        if s < start_check:
            return -1.0
        return float((x - target) @ tdir)

    end_event.terminal = True
    end_event.direction = 1.0
    sol = solve_ivp(rhs, (0.0, 1.2 * est + 1e-9), m0, method="DOP853", rtol=1e-13, atol=1e-13,
                    dense_output=True, events=end_event)
    if sol.status != 1 or len(sol.t_events[0]) == 0:
        raise NoContactError("the spine integration did not reach the branch end (singular spine?)")
    length = float(sol.t_events[0][0])
    return _Spine((o0, o1), length, branch.closed, sol.sol)


def _gradient_scale(q: Quadric, x: np.ndarray) -> float:
    """``|grad F|`` of the implicit equation ``F`` of ``q`` at a point x on it, up to a constant
    factor: 1 for planes, spheres and cylinders (``|grad F|`` is constant on them), the distance
    from the apex for a cone (``F = cos^2 a |y|^2 - (y.Z)^2``, ``|grad F| = 2 sin a cos a |y|``),
    and ``|grad F| / (4 R)`` for a torus (``F = (|y|^2 + R^2 - r^2)^2 - 4 R^2 rho^2``)."""
    if isinstance(q, Cone):
        return float(np.linalg.norm(x - q.apex))
    if isinstance(q, Torus):
        y = q.frame.to_local(x)
        big, small = q.major_radius, q.minor_radius
        g = 4.0 * (y @ y + big * big - small * small) * y
        g[:2] -= 8.0 * big * big * y[:2]
        return float(np.linalg.norm(g)) / (4.0 * big)
    return 1.0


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


def _basis_matrix(degree: int, knots: np.ndarray, mults: np.ndarray, periodic: bool, t: np.ndarray) -> np.ndarray:
    n = int(np.sum(mults[:-1])) if periodic else int(np.sum(mults)) - degree - 1
    probe = NurbsCurve(degree, knots, mults, np.eye(n), None, periodic)
    return probe.evaluate(t)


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
    """Least-squares B-spline fit of values (N, ...) at t on the given knots; poles (n, ...)."""
    B = _basis_matrix(degree, knots, mults, periodic, t)
    flat = values.reshape(len(t), -1)
    # normal equations (B is banded with >= 4 samples per span: well conditioned); much faster
    # than an SVD least-squares here
    poles = cho_solve(cho_factor(B.T @ B), B.T @ flat)
    return poles.reshape((B.shape[1],) + values.shape[1:])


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
    best = None
    for sgn in (1.0, -1.0):
        c = p + (sgn * radius) * n
        e = np.stack([q.signed_distance(c) - k * radius for q, k in zip(quadrics, sides)])
        mx = float(np.max(np.abs(e)))
        if best is None or mx < best[0]:
            best = (mx, e)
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

    for p in degrees:
        n_min = p + 1 if spine.closed else 1
        n = min(max_spans, max(n_min, 8 if best is None else best[2] * 3 // 4))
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
            if good is None and n >= max_spans:
                break
            # error model err ~ C n^-k, k from the last two attempts (else the degree)
            k = float(p)
            if prev is not None and prev[0] != n and 0 < err < math.inf and 0 < prev[1] < math.inf:
                k = min(max(math.log(prev[1] / err) / math.log(n / prev[0]), 2.0), 40.0)
            prev = (n, err)
            n_new = 2 * n if err == math.inf else int(math.ceil(n * (err / target) ** (1.0 / k)))
            if good is not None:
                n_new = min(n_new, good[0] - 1)
            n_new = min(max(n_new, bad + 1), max_spans, 3 * n)
            n = n_new
        if good is not None:
            n, surf, data = good
            poles = surf.shape[0] * surf.shape[1]
            if best is None or poles < best[0]:
                best = (poles, p, n, surf, data)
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
