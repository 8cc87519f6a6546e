"""Rolling-ball blends of variable radius between two quadrics (canal_digest.md F.1, F.4).

The radius is a law ``r(tau)`` (a scalar NURBS, its domain mapped to [0, 1]) over the normalised
length ``tau`` of the *edge*, the intersection curve of the two surfaces, as OCC's variable fillets
(``BRepFilletAPI_MakeFillet::Add(UandR, E)``) and JOBS.md ``blend_solid`` use it: the ball for
``tau`` lies in the plane normal to the edge at ``e(tau)``, at signed distance ``ball_side[k] r(tau)``
from surface k.

Construction, per sample tau:

1. the edge ``e(tau)``: traced (:func:`kernel.offset_intersection.trace_offset_intersection` of the
   two surfaces themselves), parametrised by normalised chord length and interpolated by a quintic
   spline (so ``e``, ``e'``, ``e''`` are smooth);
2. the ball centre ``m`` in the normal plane: Newton on ``sd_k(m) = s_k r`` (exact signed distances),
   and its exact derivative from ``[n0; n1; T] m' = [s0 r', s1 r', T.e' - T'.(m - e)]`` (the two
   distance conditions and the plane condition differentiated, ``T = e'/|e'|``);
3. the contact points ``c_k``: the feet of m on the surfaces (exact); they lie on the characteristic
   circle of the canal surface of (m, r): centre ``C = m - (r r' / |m'|^2) m'``, radius
   ``rho = r sqrt(|m'|^2 - r'^2) / |m'|`` (real iff |m'| > |r'|);
4. the section: the exact rational arc from c0 to c1 on that circle (F.2(b)): homogeneous rows
   ``rho^2 (c0, 1)``, ``(|M - C|^2 C + rho^2 (M - C), |M - C|^2)``, ``|M - C|^2 (c1, 1)``, M the chord
   midpoint (w1^2 / (w0 w2) = cos^2 of the half angle).

The rows are fitted along tau by quintic least-squares B-splines, the spans doubled until the
envelope error (ball centre ``p + s r(u) n`` at distance r(u) from both surfaces, u the surface's
along-edge parameter = tau) and the contact gap are met on a grid four times denser than the fit.
The certificate's bound is an a-posteriori estimate (twice the grid maximum plus the second-difference
term h^2/8 max|delta^2 e|), not a proof, and says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .certify import Certificate
from .errors import BadInputError, NoContactError, ToleranceUnreachableError
from .nurbs import NurbsCurve, NurbsSurface
from .quadrics import Quadric

__all__ = ["variable_rolling_ball_blend", "variable_envelope_error", "normalised_law"]

_DEGREE = 5
_FIT_PER_SPAN = 8
_CHECK_PER_SPAN = 4 * _FIT_PER_SPAN
_MAX_SPANS = 512


def normalised_law(law: Any) -> NurbsCurve:
    """The radius law as a scalar NurbsCurve on [0, 1] (its domain mapped linearly), checked positive."""
    from .bspline import reparametrize

    if not isinstance(law, NurbsCurve):
        raise BadInputError(f"a radius law must be a scalar NURBS curve, got {type(law).__name__}")
    if law.dim != 1:
        raise BadInputError(f"a radius law has poles of single numbers, got dimension {law.dim}")
    if law.periodic:
        raise BadInputError("a radius law must be a clamped (non-periodic) NURBS over the edge")
    a, b = law.domain
    if (a, b) != (0.0, 1.0):
        law = reparametrize(law, 0.0, 1.0)
    t = np.linspace(0.0, 1.0, 2001)
    r = law.evaluate(t)[:, 0]
    if not np.all(np.isfinite(r)) or float(np.min(r)) <= 0.0:
        raise BadInputError(f"the radius law must be positive on [0, 1]; its smallest value is {float(np.min(r)):.6g}")
    return law


def _law(law: NurbsCurve, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = law.derivatives(t, 1)
    return d[0, ..., 0], d[1, ..., 0]


def _error_grid(surface: NurbsSurface, quadrics: Sequence[Quadric], law: NurbsCurve, ball_side: Sequence[int],
                samples: tuple[int, int]) -> np.ndarray:
    """Per-sample envelope errors (nu, nv) with the better global sign (see variable_envelope_error)."""
    from .envelope import grid_points_normals

    (a, b), (c, d) = surface.domain
    u = np.linspace(a, b, samples[0])
    v = np.linspace(c, d, samples[1])
    p, n = grid_points_normals(surface, u, v)
    r = law.evaluate(u)[:, 0][:, None]
    best, best_max = None, math.inf
    for s in (1.0, -1.0):
        centre = p + s * r[..., None] * n
        err = np.max([np.abs(q.signed_distance(centre) - sd * r) for q, sd in zip(quadrics, ball_side)], axis=0)
        if float(np.max(err)) < best_max:
            best, best_max = err, float(np.max(err))
    return best


def variable_envelope_error(surface: NurbsSurface, quadrics: Sequence[Quadric], law: NurbsCurve,
                            ball_side: Sequence[int], samples: tuple[int, int] = (64, 17)) -> tuple[float, int]:
    """Envelope error of a variable-radius blend whose u parameter is tau: for a grid of points p with
    unit normal n, ``max_k |sd_k(p + s r(u) n) - ball_side[k] r(u)|`` with one global sign s (the one
    with the smaller maximum, as :func:`kernel.envelope.envelope_error`)."""
    err = _error_grid(surface, quadrics, law, ball_side, samples)
    return float(np.max(err)), int(err.size)


@dataclass(frozen=True)
class _Guide:
    """The edge e(tau), tau in [0, 1] (normalised chord length), as a quintic spline."""
    spline: Any
    closed: bool

    def derivs(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.spline(t), self.spline(t, 1), self.spline(t, 2)


def _guide(quadrics: Sequence[Quadric], points: np.ndarray, closed: bool, law_start: np.ndarray | None) -> _Guide:
    """The edge through the traced points (densified to at least 24 by projected midpoints), started
    for a closed edge at the projection of ``law_start`` on it, or oriented for an open edge so that
    it starts at the end nearer to ``law_start``."""
    from scipy.interpolate import make_interp_spline

    from .offset_intersection import project_to_intersection

    pts = np.asarray(points, dtype=float)
    while len(pts) < 24:
        mids = project_to_intersection(quadrics[0], quadrics[1], 0.5 * (pts[1:] + pts[:-1]))[0]
        both = np.empty((2 * len(pts) - 1, 3))
        both[0::2], both[1::2] = pts, mids
        pts = both
    if law_start is not None:
        if closed:
            k = int(np.argmin(np.linalg.norm(pts - law_start, axis=1)))
            pts = np.roll(pts, -k, axis=0)
            # start exactly at the edge point nearest law_start: it lies on a segment next to pts[0];
            # golden-section search of the distance along each (points projected onto the edge)
            g = (math.sqrt(5.0) - 1.0) / 2.0

            def dist(a: np.ndarray, b: np.ndarray, x: float) -> tuple[float, np.ndarray]:
                p = project_to_intersection(quadrics[0], quadrics[1], (1 - x) * a + x * b)[0]
                return float(np.linalg.norm(p - law_start)), p

            best_d, best = float(np.linalg.norm(pts[0] - law_start)), pts[0]
            for a, b in ((pts[-1], pts[0]), (pts[0], pts[1])):
                lo, hi = 0.0, 1.0
                for _ in range(80):
                    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
                    if dist(a, b, x1)[0] < dist(a, b, x2)[0]:
                        hi = x2
                    else:
                        lo = x1
                d, p = dist(a, b, 0.5 * (lo + hi))
                if d < best_d:
                    best_d, best = d, p
            spacing = float(np.min(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
            pts = pts.copy()
            pts[0] = best
            drop = [i for i in (1, len(pts) - 1) if np.linalg.norm(pts[i] - best) < 1e-3 * spacing]
            pts = np.delete(pts, drop, axis=0)
        elif np.linalg.norm(pts[-1] - law_start) < np.linalg.norm(pts[0] - law_start):
            pts = pts[::-1]
    if closed:
        pts = np.vstack([pts, pts[:1]])
    chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    keep = np.concatenate([[True], np.diff(chord) > 1e-12 * chord[-1]])
    pts, chord = pts[keep], chord[keep]
    t = chord / chord[-1]
    bc = "periodic" if closed else None
    spl = make_interp_spline(t, pts, k=_DEGREE, bc_type=bc)
    # chord length differs from arc length by ~ kappa^2 h^2 / 24 per step, and the traced steps vary:
    # re-parametrise by the interpolant's arc length (Gauss-Legendre per segment), twice, so that tau is
    # smooth in the edge's arc length and the normal planes turn smoothly
    xg, wg = np.polynomial.legendre.leggauss(8)
    for _ in range(2):
        a, b = t[:-1, None], t[1:, None]
        tq = 0.5 * (a + b) + 0.5 * (b - a) * xg[None, :]
        seg = 0.5 * (b - a)[:, 0] * np.sum(wg[None, :] * np.linalg.norm(spl(tq, 1), axis=-1), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        t = s / s[-1]
        spl = make_interp_spline(t, pts, k=_DEGREE, bc_type=bc)
    return _Guide(spl, closed)


def _centres(quadrics, sides, guide: _Guide, law: NurbsCurve, t: np.ndarray) -> dict:
    """Exact ball centres, their tau-derivatives, contacts and characteristic circles at t."""
    e, e1, e2 = guide.derivs(t)
    speed = np.linalg.norm(e1, axis=1)
    tan = e1 / speed[:, None]
    tan1 = (e2 - np.sum(e2 * tan, axis=1)[:, None] * tan) / speed[:, None]
    r, r1 = _law(law, t)
    # an orthonormal basis (U, V) of each normal plane
    helper = np.where(np.abs(tan[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    uu = np.cross(tan, helper)
    uu /= np.linalg.norm(uu, axis=1)[:, None]
    vv = np.cross(tan, uu)
    m = e.copy()
    target = np.stack([sides[0] * r, sides[1] * r], axis=1)
    for _ in range(60):
        g = np.stack([quadrics[0].signed_distance(m), quadrics[1].signed_distance(m)], axis=1) - target
        if float(np.max(np.abs(g))) <= 1e-14 * max(1.0, float(np.max(np.abs(m)))):
            break
        n0, n1 = quadrics[0].normal(m), quadrics[1].normal(m)
        jac = np.stack([np.stack([np.sum(n0 * uu, 1), np.sum(n0 * vv, 1)], 1),
                        np.stack([np.sum(n1 * uu, 1), np.sum(n1 * vv, 1)], 1)], 1)
        det = jac[:, 0, 0] * jac[:, 1, 1] - jac[:, 0, 1] * jac[:, 1, 0]
        if np.any(np.abs(det) < 1e-12):
            k = int(np.argmin(np.abs(det)))
            raise BadInputError(f"the surfaces are tangent along the edge near {e[k].round(9).tolist()} "
                                "(tau = {:.6g}): the ball centre is not defined there".format(float(t[k])))
        da = (jac[:, 1, 1] * g[:, 0] - jac[:, 0, 1] * g[:, 1]) / det
        db = (-jac[:, 1, 0] * g[:, 0] + jac[:, 0, 0] * g[:, 1]) / det
        m = m - da[:, None] * uu - db[:, None] * vv
    g = np.stack([quadrics[0].signed_distance(m), quadrics[1].signed_distance(m)], axis=1) - target
    scale = max(1.0, float(np.max(np.abs(m))))
    if not np.all(np.isfinite(m)) or float(np.max(np.abs(g))) > 1e-11 * scale:
        k = int(np.nanargmax(np.abs(g).max(axis=1)))
        raise NoContactError(f"no ball of radius {r[k]:.6g} touches both surfaces in the normal plane of the edge at "
                             f"{e[k].round(9).tolist()} (tau = {t[k]:.6g})")
    n0, n1 = quadrics[0].normal(m), quadrics[1].normal(m)
    rhs = np.stack([sides[0] * r1, sides[1] * r1, np.sum(tan * e1, 1) - np.sum(tan1 * (m - e), 1)], 1)
    m1 = np.linalg.solve(np.stack([n0, n1, tan], 1), rhs[..., None])[..., 0]
    c0, _ = quadrics[0].closest_point(m)
    c1, _ = quadrics[1].closest_point(m)
    sp2 = np.sum(m1 * m1, 1)
    if np.any(sp2 <= r1 * r1):
        k = int(np.argmin(sp2 - r1 * r1))
        raise BadInputError(f"the radius changes faster than the ball centre moves at tau = {t[k]:.6g} "
                            "(|m'| <= |r'|): the canal surface has no real characteristic circle there")
    centre = m - (r * r1 / sp2)[:, None] * m1
    rho = r * np.sqrt(sp2 - r1 * r1) / np.sqrt(sp2)
    return {"m": m, "m1": m1, "c0": np.asarray(c0), "c1": np.asarray(c1), "C": centre, "rho": rho, "r": r, "e": e}


def _rows(sec: dict) -> np.ndarray:
    """Homogeneous section rows (N, 3, 4) of F.2(b)."""
    c0, c1, C, rho = sec["c0"], sec["c1"], sec["C"], sec["rho"]
    mid = 0.5 * (c0 + c1)
    k = np.sum((mid - C) ** 2, 1)
    if np.any(k <= 1e-24 * rho ** 2):
        raise BadInputError("a section arc reaches a half turn (the ball touches the surfaces at opposite points)")
    rho2 = rho * rho
    h0 = np.concatenate([rho2[:, None] * c0, rho2[:, None]], 1)
    h1 = np.concatenate([k[:, None] * C + rho2[:, None] * (mid - C), k[:, None]], 1)
    h2 = np.concatenate([k[:, None] * c1, k[:, None]], 1)
    return np.stack([h0, h1, h2], 1)


def _fit_knots(n_spans: int, law: NurbsCurve) -> tuple[np.ndarray, np.ndarray]:
    """Distinct knots (uniform, plus the law's interior knots) and multiplicities: the law's knots
    get multiplicity 5 (C0), since the rows use r' and the law may be only C1 there."""
    uniform = np.linspace(0.0, 1.0, n_spans + 1)
    law_knots = [float(k) for k in law.knots[1:-1]]
    knots = np.unique(np.concatenate([uniform, law_knots]))
    knots = knots[np.concatenate([[True], np.diff(knots) > 1e-9])]
    mults = np.ones(len(knots), dtype=int)
    for k in law_knots:
        mults[int(np.argmin(np.abs(knots - k)))] = _DEGREE
    mults[0] = mults[-1] = _DEGREE + 1
    return knots, mults


def _fit_rows(t: np.ndarray, rows: np.ndarray, knots: np.ndarray, mults: np.ndarray) -> NurbsSurface:
    from scipy.interpolate import make_lsq_spline

    flat = np.repeat(knots, mults)
    spl = make_lsq_spline(t, rows.reshape(len(t), -1), flat, k=_DEGREE)
    coef = spl.c.reshape(-1, 3, 4)
    w = coef[..., 3]
    if not np.all(w > 0.0):
        raise ToleranceUnreachableError("the fitted weights of the variable-radius blend are not all positive",
                                        limit=float(np.min(w)))
    return NurbsSurface((_DEGREE, 2), knots, mults, [0.0, 1.0], [3, 3], coef[..., :3] / w[..., None], w)


def _per_span(knots: np.ndarray, count: int) -> np.ndarray:
    return np.concatenate([np.linspace(knots[i], knots[i + 1], count + 1)[:-1] for i in range(len(knots) - 1)]
                          + [[knots[-1]]])


def variable_rolling_ball_blend(quadrics: Sequence[Quadric], law: Any, ball_side: Sequence[int], *, bounds: Any,
                                near: Any = None, law_start: Any = None, tolerance: float = 1e-6) -> list:
    """Variable-radius blend faces (module docstring) as ``(BlendFace, Certificate)`` pairs, one per
    component of the edge inside ``bounds`` (or the one nearest ``near``).  ``law_start``: a point
    near which tau = 0 (the end of an open edge nearest to it; on a closed edge the nearest point);
    without it the edge runs as traced.  A closed edge needs r(0) = r(1) and r'(0) = r'(1)."""
    from .offset_intersection import trace_offset_intersection
    from .pcurves import pcurve_on_quadric
    from .rolling_ball import BlendFace, iso_curve

    law = normalised_law(law)
    start = None if law_start is None else np.asarray(law_start, dtype=float).reshape(3)
    q0, q1 = quadrics
    try:
        branches = trace_offset_intersection(q0, q1, bounds, near=near)
    except NoContactError as exc:
        raise NoContactError(f"a variable radius runs along the edge where the two surfaces meet: {exc}") from None
    out = []
    for br in branches:
        if br.closed:
            d = law.derivatives(np.array([0.0, 1.0]), 1)[..., 0]
            (r0, r1), (dr0, dr1) = d[0], d[1]
            if abs(r0 - r1) > 1e-12 * max(r0, r1) or abs(dr0 - dr1) > 1e-9 * max(1.0, abs(dr0), abs(dr1)):
                raise BadInputError(f"the edge is closed, so the radius law must end where it starts, with the same "
                                    f"slope (else the blend has a crease there): r(0) = {r0:.12g}, r(1) = {r1:.12g}, "
                                    f"r'(0) = {dr0:.12g}, r'(1) = {dr1:.12g}")
        guide = _guide(quadrics, br.points, br.closed, start)
        n_spans = 4
        while True:
            knots, mults = _fit_knots(n_spans, law)
            t_fit = _per_span(knots, _FIT_PER_SPAN)
            try:
                surf = _fit_rows(t_fit, _rows(_centres(quadrics, ball_side, guide, law, t_fit)), knots, mults)
            except ToleranceUnreachableError:  # a fit too coarse to keep the weights positive: refine
                if n_spans >= _MAX_SPANS:
                    raise
                n_spans *= 2
                continue
            t_chk = _per_span(knots, _CHECK_PER_SPAN)
            err, ns = variable_envelope_error(surf, quadrics, law, ball_side, (len(t_chk), 33))
            gap = max(float(np.max(np.abs(q.signed_distance(iso_curve(surf, "v", end).evaluate(t_chk)))))
                      for q, end in ((q0, False), (q1, True)))
            if (err <= 0.25 * tolerance and gap <= min(tolerance, 1e-9)) or n_spans >= _MAX_SPANS:
                break
            n_spans *= 2
        # a-posteriori bound: twice (the grid maximum + 1/8 of the largest second differences along and
        # across: the interpolation remainder h^2/8 max|e''| of the error between grid points)
        grid = _error_grid(surf, quadrics, law, ball_side, (len(t_chk), 33))
        d2u = float(np.max(np.abs(np.diff(grid, 2, axis=0)))) if grid.shape[0] > 2 else 0.0
        d2v = float(np.max(np.abs(np.diff(grid, 2, axis=1)))) if grid.shape[1] > 2 else 0.0
        bound = 2.0 * (err + (d2u + d2v) / 8.0)
        method = (f"variable-radius rolling-ball blend: exact sections (F.2(b) arcs on the characteristic circles "
                  f"of exact ball centres) at {len(t_fit)} parameters, rows fitted by quintic least squares on "
                  f"{len(knots) - 1} spans; measured: envelope error with r(u) on a {len(t_chk)} x 33 grid; "
                  f"bound: an a-posteriori estimate (2 x (grid maximum + second-difference term)), not a proof")
        cert = Certificate(tolerance, float(max(bound, err)), float(err), int(ns), method)
        if gap > min(tolerance, 1e-9) or not cert.met:
            raise ToleranceUnreachableError(f"the variable-radius blend did not reach tolerance {tolerance:g} "
                                            f"(envelope error {err:.3g}, contact gap {gap:.3g}) with {n_spans} spans",
                                            limit=max(err, gap))
        sec = _centres(quadrics, ball_side, guide, law, t_fit)
        from scipy.interpolate import make_lsq_spline
        spine_spl = make_lsq_spline(t_fit, sec["m"], np.repeat(knots, mults), k=_DEGREE)
        spine = NurbsCurve(_DEGREE, knots, mults, spine_spl.c, None)
        contacts = (iso_curve(surf, "v", False), iso_curve(surf, "v", True))
        pcs = [pcurve_on_quadric(c, q) for c, q in zip(contacts, quadrics)]
        face = BlendFace(surf, "approximated", False, "v", spine, contacts, None, None, bool(br.closed),
                         (pcs[0][0], pcs[1][0]), (pcs[0][1], pcs[1][1]))
        out.append((face, cert))
    return out
