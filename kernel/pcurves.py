"""Parameter-space curves (pcurves) of 3D curves that lie on a quadric.

A BRep edge on a face needs its curve in the face surface's (u, v) parameters, with the same
parameter as the 3D curve (OCC's SameParameter).  :func:`pcurve_on_quadric` gives it:

* on a **plane** exactly: the plane's (u, v) are affine in the point, so the pcurve has the 3D
  curve's knots and weights and poles ``((P - O).X, (P - O).Y)``;
* on the other quadrics (angles in the parametrisation) by interpolation: the exact parameters of
  curve points (``Quadric.closest_point``, periodic parameters unwrapped so the pcurve is continuous
  across the seam) are fitted by a quintic B-spline (least squares, 12 points per span) on the curve's own knot spans, each span
  halved until ``|S(pcurve(t)) - C(t)|`` is within ``tolerance`` (relative to the curve's size, and
  never below four times the curve's own distance from the surface, which bounds what any pcurve can
  reach) at 16 points per span (a measured deviation, returned, not a proof).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import BadInputError
from .nurbs import NurbsCurve
from .quadrics import Plane, Quadric

__all__ = ["pcurve_on_quadric", "PCURVE_TOLERANCE"]

PCURVE_TOLERANCE = 1e-10
_DEGREE = 5
_MAX_REFINEMENTS = 7


def _interpolating_spline(t: np.ndarray, values: np.ndarray, knots: np.ndarray, breaks: np.ndarray) -> NurbsCurve:
    """The least-squares quintic B-spline of ``values`` (n, 2) at ``t`` with interior ``knots``: of
    multiplicity 5 (C0) at the 3D curve's own ``breaks`` (where the curve may be only C0 in its
    parameter), simple elsewhere."""
    from scipy.interpolate import make_lsq_spline

    p = _DEGREE
    interior = knots[1:-1]
    mults = [p + 1] + [p if np.any(np.isclose(k, breaks, rtol=0, atol=1e-14 * max(1.0, abs(k)))) else 1
                       for k in interior] + [p + 1]
    flat = np.repeat(knots, mults)
    spl = make_lsq_spline(t, values, flat, k=p)
    return NurbsCurve(p, knots, mults, spl.c, None)


def pcurve_on_quadric(curve: NurbsCurve, quadric: Quadric, tolerance: float = PCURVE_TOLERANCE
                      ) -> tuple[NurbsCurve, float]:
    """The pcurve of ``curve`` (3D, on ``quadric``) and its measured 3D deviation (module docstring).

    Raises BadInputError when the curve is not on the quadric (by more than 1e-7 relative).  When the
    interpolation does not reach ``tolerance`` (a curve through a parametric singularity, such as a
    sphere's pole) the best pcurve found is returned with its deviation: the caller reports it.
    """
    if curve.dim != 3:
        raise BadInputError(f"a pcurve needs a 3D curve, got dimension {curve.dim}")
    a, b = curve.domain
    breaks = np.unique(curve.knots)
    t_check = np.concatenate([np.linspace(breaks[i], breaks[i + 1], 17)[:-1] for i in range(len(breaks) - 1)] + [[b]])
    pts = curve.evaluate(t_check)
    scale = max(1.0, float(np.max(np.abs(pts))))
    off = float(np.max(np.abs(quadric.signed_distance(pts))))
    if off > 1e-7 * scale:
        raise BadInputError(f"the curve is not on the {quadric.kind}: it is up to {off:.3g} away from it")
    if isinstance(quadric, Plane):
        f = quadric.frame
        loc = (curve.poles - f.origin) @ np.stack([f.x_dir, f.y_dir]).T
        pc = NurbsCurve(curve.degree, curve.knots, curve.mults, loc, curve.weights, curve.periodic)
        dev = float(np.max(np.linalg.norm(quadric.point(*pc.evaluate(t_check).T) - pts, axis=1)))
        return pc, dev
    periodic_dirs = [j for j, (lo, hi) in enumerate(quadric.natural_bounds) if math.isclose(hi - lo, 2 * math.pi)]
    knots = breaks.astype(float)
    dev = math.inf
    best: tuple[NurbsCurve | None, float] = (None, math.inf)
    for _ in range(_MAX_REFINEMENTS):
        n_spans = len(knots) - 1
        t_fit = np.concatenate([np.linspace(knots[i], knots[i + 1], 13)[:-1] for i in range(n_spans)] + [[b]])
        _, uv = quadric.closest_point(curve.evaluate(t_fit))
        uv = np.asarray(uv, dtype=float)
        for j in periodic_dirs:
            uv[:, j] = np.unwrap(uv[:, j])
        pc = _interpolating_spline(t_fit, uv, knots, breaks)
        dev = float(np.max(np.linalg.norm(quadric.point(*pc.evaluate(t_check).T) - pts, axis=1)))
        # a fitted 3D curve lies only within `off` of the surface, so S(pcurve) cannot come closer to it
        if dev <= max(tolerance * scale, 4.0 * off):
            return pc, dev
        if dev < best[1]:
            best = (pc, dev)
        knots = np.sort(np.concatenate([knots, 0.5 * (knots[1:] + knots[:-1])]))
        t_check = np.concatenate([np.linspace(knots[i], knots[i + 1], 17)[:-1] for i in range(len(knots) - 1)] + [[b]])
        pts = curve.evaluate(t_check)
    # near a parametric singularity (a sphere's pole) the angles are not smooth along the curve: the best
    # fit is returned with its measured deviation, which the caller reports (a BRep edge then needs at
    # least that tolerance)
    return best[0], best[1]
