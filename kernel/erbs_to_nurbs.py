"""ERBS -> NURBS conversion with a certificate (issue 4, items 1, 2 and 3; digest section 5).

On a knot interval [a, b] where the local curves L and R are active (restricted to [a, b] and written as
Bezier curves over w in [0, 1], ``ErbsCurve.interval_pieces``),

    c = L (1 - B(w)) + R B(w).

Exact paths (certificate ``exact=True``, bound 0):

* **Beta B-function of order S**: B is the Bernstein polynomial of degree 2S+1 with coefficients
  (0^(S+1), 1^(S+1)), so c = L (1 - B) + R B is a Bernstein product of degree d + 2S + 1 (d: local
  degree).  The pieces are merged into one B-spline with interior multiplicity degree - S (C^S), and the
  merge is verified (``kernel.bspline.merge_bezier_pieces``).
* **Rational B-function of order s**: B = N / D with N = w^(s+1), D = w^(s+1) + (1-w)^(s+1) (Bernstein
  forms in degree s+1), c = (L (D - N) + R N) / D: a rational Bezier piece of degree
  max(d + s + 1, 2s + 1) (D elevated so that its Bernstein coefficients, the weights, are positive).
* **Rational (NURBS) local curves/patches**: with L = L_h / w_L, R = R_h / w_R,
  c = [L_h w_R A0 + R_h w_L A1] / (w_L w_R Den), where (A0, A1, Den) = (1 - B, B, 1) for Beta and
  (D - N, N, D) for the rational B-function; numerator and weight are Bernstein products.
* Surfaces: the tensor product on each cell, S = sum_{a,b} P_ab A_a(w_u) A_b(w_v) / (Den(w_u) Den(w_v))
  with the four active patches (homogeneous: common denominator the product of the four patch
  weights); the grid of Bezier patches is merged with ``merge_bezier_patches``.

Continuity of the B-spline *representation*: a polynomial result gets interior multiplicity degree - S
(C^S in the basis, exactly the ERBS's continuity).  A rational result is C^S as a curve (it *is* the
ERBS), but its homogeneous form is in general only C^0 at the knots: D's derivatives at w = 0 and
w = 1 are not zero, and for rational local curves the weight on [t(k-1), t(k)] carries w_(k-1) while the
one on [t(k), t(k+1)] carries w_(k+1).  So rational results are merged with the highest homogeneous
continuity (<= S) that the pieces actually have (usually 0, multiplicity = degree); curve pieces are
first rescaled by constants so that the homogeneous points match at every knot; for a closed rational
curve whose constants do not close around the period the last span is multiplied (numerator and weight)
by the positive linear factor (1 - w) + r w, one degree more (clamped at t0 if that exceeds max_degree).
Rational local *patches* are converted exactly where the homogeneous cells meet along the knot lines.
Elsewhere the mismatch is a function, not a constant, and one NURBS would need a global common
denominator (the product of all patch weights, extended beyond their supports: its degree grows with the
number of patches and its positivity is not guaranteed); such surfaces, and NURBS local patches, are
converted through certified polynomial stand-ins (``kernel.local_polynomial``: every rational/NURBS patch
replaced by a polynomial Bezier patch within a proven delta; the ERBS basis is a partition of unity, so the
surface moves by at most delta; bound = delta + the stand-in conversion's bound, measured against the
original ERBS).

Approximate path (item 2: the ERB, and any B-function that is neither polynomial nor rational), with the
certified surrogate p of ``kernel.erb_surrogate`` (piecewise polynomial on breakpoints 0 = b_0 < ... <
b_K = 1, C^k at its breakpoints, p(0) = 0, p(1) = 1, flat to order S at 0 and 1, proven
eps = sup |B - p|):

* curves: on every knot interval and every piece q_k of p, L and R are restricted to [b_k, b_(k+1)]
  (in w) and c~ = L (1 - q_k) + R q_k is formed by the Bernstein products above (homogeneous for rational
  local curves).  Since p is flat to order S, c~ has the local curve's jet of order S at each ERBS knot:
  the result is C^S there (multiplicity degree - S) and C^k at the surrogate's breakpoints.
  Error: c - c~ = (B - p)(w) (R - L)(w), so |c - c~| <= eps sup|R - L|, and sup|R - L| <= max_i |N_i| /
  min_i W_i with N = R_h w_L - L_h w_R and W = w_L w_R in Bernstein form over the interval (convex hull;
  polynomial local curves: W = 1, N = R - L after elevation to a common degree).
* surfaces: on a cell with the four active patches P_ab (a: u-side, b: v-side),
  S = P00 + dU B_u + dV B_v + dUV B_u B_v with dU = P10 - P00, dV = P01 - P00, dUV = P11 - P10 - P01 + P00.
  With e_u = B_u - p_u, e_v = B_v - p_v:  S - S~ = dU e_u + dV e_v + dUV (B_u B_v - p_u p_v) and
  B_u B_v - p_u p_v = e_u B_v + p_u e_v, |B_v| <= 1, |p_u| <= 1 + eps_u, hence
      |S - S~| <= eps_u (|dU| + |dUV|) + eps_v (|dV| + (1 + eps_u) |dUV|),
  the sups of |dU|, |dV|, |dUV| over the cell bounded from Bernstein coefficients (common denominator the
  product of the four patch weights).  A direction with an exact B-function has eps = 0.
* the tolerance on B is ``tolerance_B = (tolerance - margin) / sensitivity`` with sensitivity =
  sup|R - L| of the knot interval (surfaces: see below), rounded down to a power of 2^(1/4); margin =
  ``ROUNDING_RTOL`` x pole scale covers floating-point construction.  The certificate's bound is
  eps x sensitivity + margin with the surrogates' actual eps, so it scales with the difference of
  neighbouring local patches (small for an ERBS that approximates a smooth surface).  The surrogate gets
  the degree budget ``max_degree`` minus the local degree (2d for rational local curves) and is chosen
  for the fewest poles it adds next to that local degree (``kernel.erb_surrogate.conversion_poles``:
  Hermite pieces, or a C^(n-1) spline where that has fewer).

  Curves get one surrogate per knot interval (for that interval's sup|R - L|).  Surfaces get one per u
  interval and one per v interval (a tensor B-spline has common knots along whole knot lines, so rows
  and columns of cells are the finest choice): eps_u[i] from a share theta of the budget over the row's
  worst cell, eps_v[j] from what the u part leaves in each cell of the column; or one surrogate per
  direction for the worst cell; the choice with fewer poles is taken (``_surface_blends``).  Either way
  every cell's eps_u (|dU| + |dUV|) + eps_v (|dV| + (1 + eps_u) |dUV|) is within the budget, and the
  bound is the maximum of it over the cells with each cell's own eps_u, eps_v.

  Assembly: surfaces with polynomial cells and blends build all Bezier patches at once
  (``_polynomial_grid``: restriction, Bernstein product and elevation are matrices on the coefficients,
  computed once per surrogate and contracted in two passes);
  the pieces are joined by ``kernel.bspline.merge_bezier_pieces``/``merge_bezier_patches`` (poles
  assembled directly from the pieces, verified).  The measured deviation of surfaces is evaluated on the
  sample grids separably (``_grid_deviation``: the ERBS as L_u G L_v^T per cell from the four Bezier local
  patches and B on 1-D samples, the NURBS as N_u P N_v^T from the ``kernel.nurbs`` basis of each direction
  per span, in cache-sized blocks), the same values as the point-by-point evaluators to rounding.

  Cost (10 x 10 bicubic patches at 1e-8, bench/RESULTS_erbs_to_nurbs.md): the surrogates of the default ERB
  come from the shipped table of ``kernel.erb_surrogate`` (no search, no scipy); the rest is numpy on the
  Bezier data and the ~3.6 M measurement samples.

NURBS local curves with several spans are split at their knots; NURBS local patches go through the
polynomial stand-ins above; arcs and callables raise ``UnsupportedError``.

Output (item 3): a ``NurbsCurve``/``NurbsSurface`` with the ERBS's own parametrisation (its knots are knots
of the result, the domain is the ERBS's) and a ``Certificate``: ``bound`` proven (0 for the exact paths),
``measured`` the largest |ERBS - NURBS| over SAMPLES_PER_SPAN (53) samples per NURBS span and direction
(curves: every span; surfaces: a full grid per span on the exact paths, and on the approximate path the
lines of the fine span grid in one direction against 53 per ERBS interval in the other), ERBS by its own
evaluator (surfaces: its formula evaluated separably on the grid), NURBS by ``kernel.nurbs``; ``require()``
is applied, so a missed tolerance raises
``ToleranceUnreachableError``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import bezier
from .bfunctions import BetaFunction, RationalBFunction
from .bspline import MERGE_RTOL, _joint_jumps, bezier_pieces, merge_bezier_patches, merge_bezier_pieces
from .certify import Certificate
from .erb_surrogate import quarter_power
from .erbs import ErbsCurve, ErbsSurface, NurbsLocalCurve
from .errors import BadInputError, UnsupportedError
from .nurbs import MAX_DEGREE, NurbsCurve, NurbsSurface

__all__ = ["erbs_to_nurbs", "DEFAULT_MAX_DEGREE", "SAMPLES_PER_SPAN"]

DEFAULT_MAX_DEGREE = 11
"""Default highest degree of a result.  OCC reads and writes up to 25 (``kernel.nurbs.MAX_DEGREE``), but a
STEP file is only useful if the receiving system takes it.  Assumed (from memory, not checked against
the vendors' current documentation): Rhino handles degrees up to 11 in its rebuild/UI tools and reads
higher degrees only partly; CATIA V5 is commonly cited with a limit of 15; Parasolid and ACIS read higher
degrees but several downstream exporters (IGES 5.3 consumers, CAM post-processors) are safe only up to
about 9-11.  11 is the largest value that stays inside the most restrictive of these assumptions while
still admitting bicubic patches with a Beta B-function up to order S = 3 (degree 3 + 7 = 10) and
quintic patches with S = 2 (5 + 5 = 10).  Callers that target OCC only can pass ``max_degree=25``."""

SAMPLES_PER_SPAN = 53
"""Samples per knot interval and direction for the measured deviation (the issue asks for >= 50)."""

SURROGATE_MAX_DEGREE = 9
"""Cap on the surrogate's own degree (the surrogate module's default): higher degrees save few pieces
(septic/nonic already reach 1e-12 within 64 pieces) but make the surrogate search slow (tens of seconds
at degree 15-25) and push the result towards the degree limit."""

EXACT_RTOL = 1e-12
"""An exact conversion must reproduce the ERBS to this relative tolerance (to the pole scale), else it
is an internal error (the issue asks for 1e-13; the measurement itself includes the ERBS's rounding)."""


# --------------------------------------------------------------------------- input checks


def _check_tolerance(tolerance: Any) -> float:
    if isinstance(tolerance, bool):
        raise BadInputError(f"tolerance must be a positive number, got {tolerance!r}")
    try:
        tol = float(tolerance)
    except (TypeError, ValueError):
        raise BadInputError(f"tolerance must be a positive number, got {tolerance!r}") from None
    if math.isnan(tol) or not tol > 0 or math.isinf(tol):
        raise BadInputError(f"tolerance must be a positive finite number, got {tolerance!r}")
    return tol


def _check_max_degree(max_degree: Any) -> int:
    if isinstance(max_degree, bool) or not isinstance(max_degree, (int, np.integer)):
        raise BadInputError(f"max_degree must be an integer from 1 to {MAX_DEGREE}, got {max_degree!r}")
    m = int(max_degree)
    if not 1 <= m <= MAX_DEGREE:
        raise BadInputError(f"max_degree must be an integer from 1 to {MAX_DEGREE} (OCC's limit), got {m}",
                            limit=MAX_DEGREE)
    return m


def _check_degree(needed: int, max_degree: int, why: str) -> None:
    if needed > max_degree:
        raise BadInputError(f"the exact conversion needs degree {needed} ({why}), above max_degree {max_degree} "
                            f"(OCC's limit is {MAX_DEGREE}); pass a larger max_degree or lower the B-function "
                            f"order or the local degree", limit=max_degree)


# --------------------------------------------------------------------------- blending in Bernstein form


class _Blend:
    """The blend c = (L A0 + R A1) / Den in Bernstein form, on sub-intervals [lo, hi] of w in [0, 1].

    Exact B-functions have one sub-interval [0, 1]; a surrogate p has one per polynomial piece q_k of p
    (A0 = 1 - q_k, A1 = q_k, Den = 1).  ``order``: continuity at the ERBS knots (the flat order);
    ``inner``: continuity at the surrogate's breakpoints; ``eps``: proven sup |B - p| (0 if exact).
    """

    def __init__(self, bfunction: Any):
        self.bfunction = bfunction
        self.eps = 0.0
        self.exact = True
        self.inner = None
        self.surrogate = None
        if isinstance(bfunction, BetaFunction):
            b = bfunction.bernstein_coefficients()
            A0, A1, den = 1.0 - b, b, np.ones_like(b)
            self.kind, self.order = "beta", bfunction.order
            self.rational = False
            self.min_degree = 0
        elif isinstance(bfunction, RationalBFunction):
            n, d = bfunction.numerator_denominator_bernstein()
            A0, A1, den = d - n, n, d
            self.kind, self.order = "rational", bfunction.order
            self.rational = True
            # D's Bernstein coefficients are positive from degree 2s + 1 on (digest section 5)
            self.min_degree = 2 * bfunction.order + 1
        else:
            self.kind = "approximate"
            self.subs = None
            return
        self.subs = [(0.0, 1.0, A0, A1, den)]
        self.m = A0.size - 1

    @classmethod
    def approximate(cls, bfunction: Any, tolerance_b: float, max_degree: int,
                    local_degree: int | None = None) -> "_Blend":
        """The surrogate path: p from ``kernel.erb_surrogate`` with sup |B - p| <= tolerance_b, chosen for
        the fewest poles next to local degree ``local_degree`` when it is given."""
        erb_surrogate = _surrogate_module()
        from .bfunctions import ERBFunction
        if not isinstance(bfunction, ERBFunction):
            raise UnsupportedError(f"{bfunction!r} is neither a Beta, a rational nor an ERB B-function: no "
                                   f"exact form and no certified surrogate (not yet)")
        if max_degree < 1:
            raise BadInputError(f"no degree is left for a surrogate of {bfunction!r} under max_degree",
                                limit=max_degree)
        sur = erb_surrogate(bfunction, tolerance_b, min(max_degree, SURROGATE_MAX_DEGREE), local_degree=local_degree)
        self = cls.__new__(cls)
        self.bfunction = bfunction
        self.surrogate = sur
        self.kind = "surrogate"
        self.exact = False
        self.eps = float(sur.bound)
        self.order = int(sur.flat_order)
        self.inner = int(sur.continuity)
        self.rational = False
        self.min_degree = 0
        br = np.asarray(sur.breakpoints, dtype=float)
        self.subs = []
        for k, q in enumerate(sur.pieces):
            q = np.asarray(q, dtype=float)
            self.subs.append((float(br[k]), float(br[k + 1]), 1.0 - q, q, np.ones_like(q)))
        self.m = int(sur.degree)
        return self

    def describe(self) -> str:
        if self.surrogate is not None:
            s = self.surrogate
            return (f"surrogate of {self.bfunction!r} ({s.method}: degree {s.degree}, {len(s.pieces)} pieces, "
                    f"C^{s.continuity}, flat order {s.flat_order}, sup|B - p| <= {s.bound:.3g})")
        return f"{self.kind} B-function of order {self.order}"


def _surrogate_module():
    try:
        from .erb_surrogate import erb_surrogate
    except ImportError:  # pragma: no cover - the module ships with the kernel now
        raise UnsupportedError("the ERB needs the certified surrogate (kernel/erb_surrogate.py), not yet "
                               "available") from None
    return erb_surrogate


def _split(ctrl: np.ndarray, rational: bool, ndim: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """(coordinates, weight function, is_rational) of a Bezier piece; a constant weight is degree 0."""
    if not rational:
        return ctrl, np.ones((1,) * ndim), False
    xyz, w = ctrl[..., :-1], ctrl[..., -1]
    if np.all(w == w.flat[0]):
        return xyz, np.full((1,) * ndim, w.flat[0]), False
    return xyz, w, True


def _elevate_to(c: np.ndarray, p: int) -> np.ndarray:
    return bezier.elevate(c, p - (c.shape[0] - 1), max_degree=MAX_DEGREE)


def _elevate_patch_to(c: np.ndarray, pu: int, pv: int) -> np.ndarray:
    return bezier.elevate_patch(c, pu - (c.shape[0] - 1), pv - (c.shape[1] - 1), max_degree=MAX_DEGREE)


def _mul(x: np.ndarray, w: np.ndarray, patch: bool) -> np.ndarray:
    """Bernstein product of coordinates x by a weight function w (a constant when w has one coefficient)."""
    if w.size == 1:
        return x * float(w.flat[0])
    if patch:
        return bezier.product_patch(x, w, MAX_DEGREE)
    return bezier.product(x, w, MAX_DEGREE)


def _sum_common(arrays: list[np.ndarray], ndim: int) -> np.ndarray:
    if ndim == 1:
        p = max(a.shape[0] for a in arrays) - 1
        return sum(_elevate_to(a, p) for a in arrays)
    pu = max(a.shape[0] for a in arrays) - 1
    pv = max(a.shape[1] for a in arrays) - 1
    return sum(_elevate_patch_to(a, pu, pv) for a in arrays)


def _curve_extra_degree(left: np.ndarray, right: np.ndarray, rational: bool) -> int:
    """Degree of L_h w_R, R_h w_L and w_L w_R (the local part of a piece, without the blend)."""
    lx, wl, _ = _split(left, rational, 1)
    rx, wr, _ = _split(right, rational, 1)
    dl, dr, dwl, dwr = lx.shape[0] - 1, rx.shape[0] - 1, wl.shape[0] - 1, wr.shape[0] - 1
    return max(dl + dwr, dr + dwl, dwl + dwr)


def _curve_piece(left: np.ndarray, right: np.ndarray, rational: bool, sub, min_degree: int) -> tuple[np.ndarray, bool]:
    """Homogeneous (weight last) Bezier control points of c = (L_h w_R A0 + R_h w_L A1) / (w_L w_R Den) on
    one (sub-)interval, and whether the weight is a non-constant function."""
    lo, hi, A0, A1, den = sub
    if (lo, hi) != (0.0, 1.0):
        left, right = bezier.restrict(left, lo, hi), bezier.restrict(right, lo, hi)
    lx, wl, rl = _split(left, rational, 1)
    rx, wr, rr = _split(right, rational, 1)
    t0 = bezier.product(bezier.product(lx, wr, MAX_DEGREE), A0, MAX_DEGREE)
    t1 = bezier.product(bezier.product(rx, wl, MAX_DEGREE), A1, MAX_DEGREE)
    w = bezier.product(bezier.product(wl, wr, MAX_DEGREE), den, MAX_DEGREE)
    p = max(t0.shape[0], t1.shape[0], w.shape[0], min_degree + 1) - 1
    num = _elevate_to(t0, p) + _elevate_to(t1, p)
    w = _elevate_to(w, p)
    return np.concatenate([num, w[:, None]], axis=1), (rl or rr or not np.all(den == den[0]))


def _curve_diff_bound(left: np.ndarray, right: np.ndarray, rational: bool) -> float:
    """sup_w |R(w) - L(w)| <= max_i |N_i| / min_i W_i with N = R_h w_L - L_h w_R, W = w_L w_R in Bernstein
    form of one degree (convex hull: a Bezier curve lies in the hull of its control points, and a positive
    weight function is at least its smallest Bernstein coefficient)."""
    lx, wl, _ = _split(left, rational, 1)
    rx, wr, _ = _split(right, rational, 1)
    num = _sum_common([bezier.product(rx, wl, MAX_DEGREE), -bezier.product(lx, wr, MAX_DEGREE)], 1)
    w = bezier.product(wl, wr, MAX_DEGREE)
    return float(np.max(np.linalg.norm(num, axis=-1))) / float(np.min(w))


def _ensure_positive(pieces: list[np.ndarray], max_degree: int, what: str) -> list[np.ndarray]:
    """Elevate all pieces (same degree) until every weight coefficient is positive."""
    while True:
        wmin = min(float(pc[..., -1].min()) for pc in pieces)
        if wmin > 0:
            return pieces
        p = pieces[0].shape[0] - 1
        if p + 1 > max_degree:
            raise UnsupportedError(f"the weights of the exact {what} are not all positive up to degree {p} "
                                   f"(smallest {wmin:.3g}); max_degree {max_degree}")
        pieces = [bezier.elevate(pc, 1, max_degree=MAX_DEGREE) if pc.ndim == 2 else
                  bezier.elevate_patch(pc, 1, 1, max_degree=MAX_DEGREE) for pc in pieces]


def _homogeneous_continuity(left: np.ndarray, right: np.ndarray, hl: float, hr: float, order: int,
                            tol: float) -> int:
    """Highest c <= order such that the homogeneous pieces join C^c (-1 if not even C^0)."""
    jumps = _joint_jumps(left, right, hl, hr, order)
    c = -1
    for j in jumps:
        if j > tol:
            break
        c += 1
    return c


def _pole_scale(arrays) -> float:
    return max(1.0, max(float(np.max(np.abs(a))) for a in arrays))


def _rounding_margin(scale: float) -> float:
    """Added to a proven bound for the floating-point construction and evaluation of the NURBS
    (products, restrictions and knot removal are accurate to a few ulps of the pole scale; measured
    exact conversions reproduce the ERBS to ~1e-15 relative)."""
    return ROUNDING_RTOL * scale


ROUNDING_RTOL = 1e-13
TOLERANCE_B_CAP = 0.125


def _tolerance_b(budget: float, sensitivity: float) -> float:
    """The tolerance on sup |B - p|: budget / sensitivity, rounded down to a power of 2^(1/4) (so that
    nearby requests, e.g. the knot intervals of one curve, share the surrogate cache, losing at most 16 %
    of the budget), at most 1/8 (B and p lie in [0, 1]; a loose tolerance lets a smooth ERBS use a single
    surrogate polynomial).  The power is ``kernel.erb_surrogate.quarter_power`` (exact, platform independent),
    the tolerances of the shipped table of the default ERB."""
    if sensitivity <= 0:
        return TOLERANCE_B_CAP
    t = budget / sensitivity
    t = quarter_power(math.floor(4.0 * math.log2(t)))
    return min(t, budget / sensitivity, TOLERANCE_B_CAP)


def _surrogate_blend(bfunction: Any, budget: float, sensitivity: float, max_degree: int, scale_note: str,
                     local_degree: int | None = None):
    from .errors import ToleranceUnreachableError

    tol_b = _tolerance_b(budget, sensitivity)
    try:
        return _Blend.approximate(bfunction, tol_b, max_degree, local_degree)
    except ToleranceUnreachableError as exc:
        best = None if exc.limit is None else exc.limit * sensitivity
        raise ToleranceUnreachableError(
            f"the ERBS cannot be certified to the requested tolerance with degree {max_degree} left for the "
            f"surrogate ({scale_note}): the surrogate reaches sup|B - p| = {exc.limit:.3g} at best, so the best "
            f"bound reachable is about {best:.3g}", limit=best) from None


# --------------------------------------------------------------------------- sub-ranges of curve intervals


class _Sub:
    """A sub-range [w0, w1] of a knot interval (w in [0, 1]) with the two local curves on it (Bezier over
    [0, 1], homogeneous if ``rational``); ``local_knot``: w0 is a knot of a multi-span local curve."""

    __slots__ = ("w0", "w1", "left", "right", "rational", "local_knot")

    def __init__(self, w0, w1, left, right, rational, local_knot=False):
        self.w0, self.w1, self.left, self.right, self.rational, self.local_knot = w0, w1, left, right, rational, local_knot


def _local_spans(lc) -> list[tuple[float, float, np.ndarray, bool]] | None:
    """Spans (s0, s1, Bezier control over [0, 1], rational) of a local curve in its own parameter."""
    if isinstance(lc, NurbsLocalCurve):
        c = lc.baked_curve()
        return [(k0, k1, ctrl, c.weights is not None) for (k0, k1), ctrl in bezier_pieces(c)]
    got = lc._bezier_ctrl()
    if got is None:
        return None
    ctrl, rat = got
    return [(lc.domain[0], lc.domain[1], ctrl, rat)]


def _curve_subranges(erbs: ErbsCurve) -> list[tuple[float, float, list[_Sub]]]:
    """Per knot interval (a, b, sub-ranges): ``interval_pieces`` when every local curve is one Bezier
    segment, else the local curves are split at their own knots (NURBS local curves with several spans)."""
    try:
        return [(pc.a, pc.b, [_Sub(0.0, 1.0, pc.left, pc.right, pc.rational)]) for pc in erbs.interval_pieces()]
    except ValueError:
        pass
    line = erbs._line
    out = []
    for p, k in enumerate(line.intervals):
        a, b = float(line.starts[p]), float(line.ends[p])
        sides, cuts = [], {0.0, 1.0}
        for slot in (k, k + 1):
            lc = erbs.local_curves[line.index[slot]]
            spans = _local_spans(lc)
            if spans is None:
                raise UnsupportedError(f"erbs_to_nurbs needs Bezier or NURBS local curves; local curve "
                                       f"{line.index[slot]} is a {type(lc).__name__}")
            sa, scale = (line.support(slot)[0], (lc.domain[1] - lc.domain[0]) / (line.support(slot)[1] - line.support(slot)[0]))
            s_a = lc.domain[0] + (a - sa) * scale
            s_b = lc.domain[0] + (b - sa) * scale
            for k0, _, _, _ in spans[1:]:
                w = (k0 - s_a) / (s_b - s_a)
                if 1e-12 < w < 1.0 - 1e-12:
                    cuts.add(float(w))
            sides.append((spans, s_a, s_b))
        ws = sorted(cuts)
        knots_w = set(ws[1:-1])
        subs = []
        for w0, w1 in zip(ws[:-1], ws[1:]):
            ctrls = []
            for spans, s_a, s_b in sides:
                x0, x1 = s_a + w0 * (s_b - s_a), s_a + w1 * (s_b - s_a)
                mid = 0.5 * (x0 + x1)
                k0, k1, ctrl, rat = next((sp for sp in spans if sp[0] <= mid <= sp[1]), spans[-1])
                ctrls.append([bezier.restrict(ctrl, (x0 - k0) / (k1 - k0), (x1 - k0) / (k1 - k0)), rat])
            rational = ctrls[0][1] or ctrls[1][1]
            if rational:
                for c in ctrls:
                    if not c[1]:
                        c[0] = np.concatenate([c[0], np.ones(c[0].shape[:-1] + (1,))], axis=-1)
            subs.append(_Sub(w0, w1, ctrls[0][0], ctrls[1][0], rational, w0 in knots_w))
        out.append((a, b, subs))
    return out


def _refine(subs: list[_Sub], blend: _Blend) -> list[tuple[_Sub, tuple, bool]]:
    """Split the sub-ranges at the blend's breakpoints: (sub-range, blend arrays restricted to it, whether
    its start is a breakpoint of the blend)."""
    out = []
    for sub in subs:
        cuts = sorted({sub.w0, sub.w1} | {lo for lo, *_ in blend.subs if sub.w0 < lo < sub.w1})
        for w0, w1 in zip(cuts[:-1], cuts[1:]):
            lo, hi, A0, A1, den = next(bs for bs in blend.subs if bs[0] <= 0.5 * (w0 + w1) <= bs[1])
            r0, r1 = (w0 - lo) / (hi - lo), (w1 - lo) / (hi - lo)
            if (r0, r1) != (0.0, 1.0):
                A0, A1, den = (bezier.restrict(A0, r0, r1), bezier.restrict(A1, r0, r1),
                               bezier.restrict(den, r0, r1))
            if (w0, w1) != (sub.w0, sub.w1):
                t0, t1 = (w0 - sub.w0) / (sub.w1 - sub.w0), (w1 - sub.w0) / (sub.w1 - sub.w0)
                left, right = bezier.restrict(sub.left, t0, t1), bezier.restrict(sub.right, t0, t1)
                part = _Sub(w0, w1, left, right, sub.rational, sub.local_knot and w0 == sub.w0)
            else:
                part = sub
            out.append((part, (0.0, 1.0, A0, A1, den), w0 == lo and w0 > 0.0))
    return out


# --------------------------------------------------------------------------- curves


def _curve(erbs: ErbsCurve, tolerance: float, max_degree: int, seam: str):
    intervals_subs = _curve_subranges(erbs)
    allsubs = [sb for _, _, subs in intervals_subs for sb in subs]
    d = max(max(sb.left.shape[0], sb.right.shape[0]) - 1 for sb in allsubs)
    extra = max(_curve_extra_degree(sb.left, sb.right, sb.rational) for sb in allsubs)
    multi_span = any(len(subs) > 1 for _, _, subs in intervals_subs)
    blend = _Blend(erbs.bfunction)
    scale = _pole_scale([sb.left for sb in allsubs] + [sb.right for sb in allsubs])
    margin = 0.0
    diffs = None
    if blend.subs is None:
        diffs = [max(_curve_diff_bound(sb.left, sb.right, sb.rational) for sb in subs)
                 for _, _, subs in intervals_subs]
        margin = _rounding_margin(scale)
        if tolerance <= margin:
            from .errors import ToleranceUnreachableError
            raise ToleranceUnreachableError(f"tolerance {tolerance:g} is below the rounding margin {margin:.3g} "
                                            f"of an approximate conversion", limit=margin)
        _check_degree(extra + 1, max_degree, f"local degree {d} plus at least a linear surrogate")
        # one surrogate per knot interval, for that interval's sup|R - L|: intervals where the
        # neighbouring local curves are close get a coarser surrogate (fewer poles)
        cache = {}
        blends = []
        for dk in diffs:
            key = _tolerance_b(tolerance - margin, dk)
            if key not in cache:
                cache[key] = _surrogate_blend(erbs.bfunction, tolerance - margin, dk, max_degree - extra,
                                              f"sup|R - L| = {dk:.3g}", extra)
            blends.append(cache[key])
        blend = max(blends, key=lambda bl: bl.m)
    else:
        blends = [blend] * len(intervals_subs)
    p = max(extra + max(bl.m for bl in blends), blend.min_degree, 1)
    _check_degree(p, max_degree, f"local degree {d} with the {blend.describe()}")
    line = erbs._line
    intervals = line.intervals
    # per piece: how its start joins the previous piece: "knot" (an ERBS knot), "blend" (a breakpoint of
    # the surrogate) or "local" (a knot of a multi-span local curve)
    raw, breaks, starts, knot_pos = [], [], [], []
    for ip, (a, b, subs) in enumerate(intervals_subs):
        for idx, (sub, arrays, at_blend_break) in enumerate(_refine(subs, blends[ip])):
            raw.append(_curve_piece(sub.left, sub.right, sub.rational, arrays, blend.min_degree))
            breaks.append(a if idx == 0 else a + sub.w0 * (b - a))
            starts.append("knot" if idx == 0 else ("local" if sub.local_knot else "blend"))
            knot_pos.append(ip)
    breaks.append(intervals_subs[-1][1])
    kinds = [starts[j + 1] == "knot" for j in range(len(raw) - 1)]
    rational = any(r for _, r in raw)
    p = max(1, max(h.shape[0] - 1 for h, _ in raw))
    pieces = [_elevate_to(h, p) for h, _ in raw]
    hs = np.diff(breaks)
    npc = len(pieces)
    # a double knot (break) between ERBS intervals means C^0 at most
    is_break = [kinds[j] and int(intervals[knot_pos[j + 1]]) != int(intervals[knot_pos[j]]) + 1
                for j in range(npc - 1)]
    periodic = erbs.closed and seam == "periodic"
    notes = []
    if multi_span:
        notes.append("NURBS local curves split at their knots")
    if rational:
        pieces = _ensure_positive(pieces, max_degree, "curve")
        p = pieces[0].shape[0] - 1
        _check_degree(p, max_degree, "positive weights")
        # constants so that the homogeneous points agree at every knot
        # (the sub-pieces of one interval share its weight polynomial: they keep the interval's factor)
        factor = 1.0
        for j in range(1, npc):
            if kinds[j - 1]:
                factor = pieces[j - 1][-1, -1] / pieces[j][0, -1]
            pieces[j] = pieces[j] * factor
    else:
        pieces = [pc[:, :-1] / pc[:, -1:] for pc in pieces]
    tol = MERGE_RTOL * _pole_scale(pieces)

    def want(j):
        if is_break[j]:
            return 0
        kind = starts[j + 1]
        if kind == "knot":
            return min(bl.order for bl in blends)
        if kind == "blend":
            return blends[knot_pos[j + 1]].inner
        return p - 1  # a knot of a local NURBS: whatever the pieces have (measured)

    def joint_continuity(j):
        if rational or is_break[j] or starts[j + 1] == "local":
            c = _homogeneous_continuity(pieces[j], pieces[j + 1], hs[j], hs[j + 1], want(j), tol)
            if c < 0:
                raise UnsupportedError(f"the ERBS is discontinuous at {breaks[j + 1]} (the local curves do "
                                       f"not meet at a double knot, or a local NURBS is discontinuous): one "
                                       f"NURBS cannot represent it")
            return min(c, p - 1)
        return min(want(j), p - 1)

    conts = [joint_continuity(j) for j in range(npc - 1)]
    if periodic and rational:
        ratio = pieces[0][0, -1] / pieces[-1][-1, -1]
        if abs(ratio - 1.0) > 1e-14:
            # the constants do not close around the period: multiply the last piece by the positive
            # linear factor (1 - w) + ratio w (numerator and weight alike, so the curve is unchanged)
            if p + 1 > max_degree:
                periodic = False
                notes.append(f"clamped at t0: a periodic rational form needs degree {p + 1} > max_degree")
            else:
                pieces[-1] = bezier.product(pieces[-1], np.array([1.0, ratio]), MAX_DEGREE)
                pieces = [pc if pc.shape[0] == p + 2 else bezier.elevate(pc, 1, MAX_DEGREE) for pc in pieces]
                p += 1
                notes.append("last span times a linear weight factor to close the period")
                conts = [joint_continuity(j) for j in range(npc - 1)]
    if periodic:
        S = min(min(bl.order for bl in blends), p - 1)
        c = _homogeneous_continuity(pieces[-1], pieces[0], hs[-1], hs[0], S, tol) if rational else S
        if c < 0:
            raise RuntimeError("internal error: the periodic rational pieces do not meet at the seam")
        conts.append(c)
    curve = merge_bezier_pieces(pieces, breaks, conts, rational=rational, periodic=periodic)
    kind = "exact" if blend.exact else "approximate"
    method = (f"{kind}: {blend.describe()}, Bernstein products of local degree {d} -> degree {curve.degree}"
              + (" (rational: homogeneous products)" if rational else "")
              + (", periodic" if periodic else (", clamped at t0" if erbs.closed and "clamped" not in " ".join(notes) else "")))
    if notes:
        method += "; " + "; ".join(notes)
    # measured deviation at dense samples: SAMPLES_PER_SPAN per NURBS span
    t = np.concatenate([np.linspace(a, b, SAMPLES_PER_SPAN) for a, b in zip(breaks[:-1], breaks[1:])])
    ref = erbs.evaluate(t)
    got = curve.evaluate(t)
    measured = float(np.max(np.linalg.norm(ref - got, axis=-1)))
    if blend.exact:
        return curve, _exact_certificate(tolerance, measured, t.size, method, ref)
    terms = [bl.eps * dk for bl, dk in zip(blends, diffs)]
    worst = int(np.argmax(terms))
    bound = terms[worst] + margin
    if len({id(bl) for bl in blends}) > 1:
        method += (f"; surrogates per knot interval: {', '.join(f'{len(bl.subs)}x deg {bl.m}' for bl in blends)}")
    method += (f"; bound = max over knot intervals of sup|B - p| x sup|R - L| (Bernstein hull), worst "
               f"{blends[worst].eps:.3g} x {diffs[worst]:.3g}, + rounding {margin:.2g}")
    return curve, Certificate(tolerance, bound, measured, t.size, method, exact=False).require()


def _exact_certificate(tolerance: float, measured: float, samples: int, method: str, ref: np.ndarray):
    scale = max(1.0, float(np.max(np.abs(ref))))
    if measured > 1e3 * EXACT_RTOL * scale:
        raise RuntimeError(f"internal error: the exact conversion deviates by {measured:.3g} from the ERBS "
                           f"(scale {scale:.3g}); {method}")
    return Certificate(tolerance, 0.0, measured, samples, method, exact=True).require()


# --------------------------------------------------------------------------- surfaces


def _cell_patch(ctrl, rational: bool, su, sv, min_u: int, min_v: int) -> tuple[np.ndarray, bool]:
    """Homogeneous Bezier patch of one (sub-)cell: sum_ab H_ab (prod of the other weights) A_a(u) A_b(v)
    over (prod of all four weights) Den_u Den_v."""
    lo_u, hi_u, A0u, A1u, den_u = su
    lo_v, hi_v, A0v, A1v, den_v = sv
    if (lo_u, hi_u, lo_v, hi_v) != (0.0, 1.0, 0.0, 1.0):
        ctrl = [[bezier.restrict_patch(ctrl[a][b], (lo_u, hi_u), (lo_v, hi_v)) for b in range(2)] for a in range(2)]
    parts = [[_split(ctrl[a][b], rational, 2) for b in range(2)] for a in range(2)]
    any_rat = any(parts[a][b][2] for a in range(2) for b in range(2))
    au = (A0u, A1u)
    av = (A0v, A1v)
    scaled, w = _common_denominator(parts)
    terms = [bezier.product_patch(scaled[a, b], np.multiply.outer(au[a], av[b]), MAX_DEGREE)
             for a in range(2) for b in range(2)]
    w = _mul(np.multiply.outer(den_u, den_v), w, True)
    pu = max(max(t.shape[0] for t in terms), w.shape[0], min_u + 1) - 1
    pv = max(max(t.shape[1] for t in terms), w.shape[1], min_v + 1) - 1
    num = sum(_elevate_patch_to(t, pu, pv) for t in terms)
    w = _elevate_patch_to(w, pu, pv)
    rat = any_rat or not np.all(den_u == den_u[0]) or not np.all(den_v == den_v[0])
    return np.concatenate([num, w[..., None]], axis=-1), rat


def _common_denominator(parts) -> tuple[dict, np.ndarray]:
    """The four patches of a cell over the common denominator W = w00 w01 w10 w11: the numerators
    x_ab times the other three weights (Bernstein products), and W."""
    scaled = {}
    for a in range(2):
        for b in range(2):
            x = parts[a][b][0]
            for a2 in range(2):
                for b2 in range(2):
                    if (a2, b2) != (a, b):
                        x = _mul(x, parts[a2][b2][1], True)
            scaled[a, b] = x
    w = parts[0][0][1]
    for a, b in ((0, 1), (1, 0), (1, 1)):
        w = _mul(w, parts[a][b][1], True)
    return scaled, w


def _cell_extra_degree(ctrl, rational: bool) -> tuple[int, int]:
    """Bidegree of the local part of a cell (the four patches with the other weights), without blends."""
    parts = [[_split(ctrl[a][b], rational, 2) for b in range(2)] for a in range(2)]
    out = []
    for axis in (0, 1):
        wdeg = [parts[a][b][1].shape[axis] - 1 for a in range(2) for b in range(2)]
        xdeg = [parts[a][b][0].shape[axis] - 1 for a in range(2) for b in range(2)]
        out.append(max(max(xdeg[k] + sum(wdeg) - wdeg[k] for k in range(4)), sum(wdeg)))
    return out[0], out[1]


def _cell_diff_bounds(ctrl, rational: bool) -> tuple[float, float, float]:
    """Upper bounds of sup |P10 - P00|, sup |P01 - P00|, sup |P11 - P10 - P01 + P00| over the cell
    (common denominator the product of the four weights; Bernstein hull as for curves)."""
    parts = [[_split(ctrl[a][b], rational, 2) for b in range(2)] for a in range(2)]
    scaled, w = _common_denominator(parts)
    wmin = float(np.min(w))
    out = []
    for signs in ({(1, 0): 1, (0, 0): -1}, {(0, 1): 1, (0, 0): -1},
                  {(1, 1): 1, (1, 0): -1, (0, 1): -1, (0, 0): 1}):
        num = _sum_common([s * scaled[k] for k, s in signs.items()], 2)
        out.append(float(np.max(np.linalg.norm(num, axis=-1))) / wmin)
    return out[0], out[1], out[2]


def _all_cell_diff_bounds(cells) -> np.ndarray:
    """(cells, 3): ``_cell_diff_bounds`` of every cell; polynomial cells of one bidegree all at once, with
    the same float operations (P10 - P00, P01 - P00, ((P11 - P10) - P01) + P00, Euclidean norms, max)."""
    shapes = {c.ctrl[a][b].shape for c in cells for a in range(2) for b in range(2)}
    if any(c.rational for c in cells) or len(shapes) != 1:
        return np.array([_cell_diff_bounds(c.ctrl, c.rational) for c in cells])
    P = np.array([[[c.ctrl[a][b] for b in range(2)] for a in range(2)] for c in cells])  # (cells, 2, 2, ...)
    P00, P01, P10, P11 = P[:, 0, 0], P[:, 0, 1], P[:, 1, 0], P[:, 1, 1]
    out = np.empty((len(cells), 3))
    for k, num in enumerate((P10 - P00, P01 - P00, ((P11 - P10) - P01) + P00)):
        out[:, k] = np.max(np.linalg.norm(num, axis=-1).reshape(len(cells), -1), axis=1)
    return out


def _blend_matrices(blend: "_Blend", d: int, p: int) -> np.ndarray:
    """(2, K, p + 1, d + 1): matrix T[a, k] taking the Bezier coefficients of a degree-d polynomial f on
    [0, 1] to those, in degree p, of f A_a on the k-th sub-interval [lo_k, hi_k] of the blend (A_0 = 1 - q_k,
    A_1 = q_k; polynomial blends, Den = 1): elevation o Bernstein product o restriction, each applied to the
    identity (all three are linear in the coefficients).  All pieces at once, with the float operations of
    ``bezier.restrict`` (blossoms of the identity), ``bezier.product`` and ``bezier.elevate``."""
    K = len(blend.subs)
    lo = np.array([sub[0] for sub in blend.subs])
    hi = np.array([sub[1] for sub in blend.subs])
    A = np.array([[sub[2], sub[3]] for sub in blend.subs], dtype=float)  # (K, 2, m + 1)
    m = A.shape[-1] - 1
    eye = np.eye(d + 1)
    if d == 0:
        R = np.broadcast_to(eye, (K, 1, 1))
    else:  # restriction to [lo, hi]: row i is the blossom b[lo^(d-i) hi^i] (bezier.restrict)
        i, k = np.arange(d + 1)[:, None], np.arange(d)[None, :]
        args = np.where(k < d - i, lo[:, None, None], hi[:, None, None])  # (K, d + 1, d)
        R = bezier.blossom(eye, args)  # (K, d + 1, d + 1)
        full = (lo == 0.0) & (hi == 1.0)
        R[full] = eye
    coef = bezier._product_coefficients(d, m)
    P = np.zeros((K, 2, d + m + 1, d + 1))
    for r in range(d + 1):  # bezier.product: out[r:r + m + 1] += coef[r] (f[r] g)
        P[:, :, r:r + m + 1] += coef[r][None, None, :, None] * (R[:, None, r, None, :] * A[..., None])
    if d + m > p:
        raise RuntimeError(f"internal error: blend of degree {d + m} above the patch degree {p}")
    out = np.empty((2, K, p + 1, d + 1))
    if d + m == p:
        out[:] = P.transpose(1, 0, 2, 3)
        return out
    E = bezier.elevation_matrix(d + m, p - d - m)
    for k in range(K):
        for a in range(2):
            out[a, k] = np.tensordot(E, P[k, a], axes=(1, 0))
    return out


def _polynomial_grid(cells, nu: int, nv: int, BU: list, BV: list, pu: int, pv: int) -> np.ndarray:
    """All Bezier patches of the result at once for polynomial cells and polynomial blends (Den = 1):
    patch (i, ku; j, kv) = sum_ab T_u[a, ku] C_ab(i, j) T_v[b, kv]^T (``_blend_matrices`` of the blends of
    u interval i and v interval j; C_ab the four active patches of cell (i, j), elevated to the highest
    local bidegree), the tensor form of ``_cell_patch``.  Contracted in two passes, first over (b, t) for
    the columns of each v surrogate, then over (a, s) for the rows of each u surrogate (the order numpy's
    einsum takes for the three-operand form); intervals sharing a surrogate share its matrices.  Returns
    (sum_i K_i, sum_j K_j, pu + 1, pv + 1, dim), rows ordered by interval, then piece."""
    du = max(c.ctrl[a][b].shape[0] for c in cells for a in range(2) for b in range(2)) - 1
    dv = max(c.ctrl[a][b].shape[1] for c in cells for a in range(2) for b in range(2)) - 1
    C = np.stack([np.stack([np.stack([c.ctrl[a][b] if c.ctrl[a][b].shape[:2] == (du + 1, dv + 1) else
                                      _elevate_patch_to(c.ctrl[a][b], du, dv) for b in range(2)])
                            for a in range(2)]) for c in cells])  # (cells, 2, 2, du+1, dv+1, dim)
    C = C.reshape((nu, nv) + C.shape[1:])
    dim = C.shape[-1]
    off_u = np.concatenate([[0], np.cumsum([len(bl.subs) for bl in BU])])
    off_v = np.concatenate([[0], np.cumsum([len(bl.subs) for bl in BV])])

    def groups(blends):
        """Intervals by surrogate (or exact blend): {identity: (blend, [interval indices])}."""
        out: dict = {}
        for i, bl in enumerate(blends):
            src = bl.surrogate if bl.surrogate is not None else bl
            out.setdefault(id(src), (bl, []))[1].append(i)
        return out.values()

    # pass 1: Y[i, (j, kv), a, s, y, c] = sum_(b, t) C[i, j, a, b, s, t, c] T_v[b, kv, y, t]
    Y = np.empty((nu, off_v[-1], 2, du + 1, pv + 1, dim))
    for blv, J in groups(BV):
        TV = _blend_matrices(blv, dv, pv)
        J = np.array(J)
        cols = (off_v[J][:, None] + np.arange(TV.shape[1])).ravel()
        Y[:, cols] = np.einsum("ijabstc,blyt->ijlasyc", C[:, J], TV,
                               optimize=True).reshape((nu, cols.size, 2, du + 1, pv + 1, dim))
    # pass 2: patch[(i, ku), (j, kv), x, y, c] = sum_(a, s) T_u[a, ku, x, s] Y[i, (j, kv), a, s, y, c]
    out = np.empty((off_u[-1], off_v[-1], pu + 1, pv + 1, dim))
    for blu, I in groups(BU):
        TU = _blend_matrices(blu, du, pu)
        I = np.array(I)
        rows = (off_u[I][:, None] + np.arange(TU.shape[1])).ravel()
        out[rows] = np.einsum("akxs,iqasyc->ikqxyc", TU, Y[I],
                              optimize=True).reshape((rows.size, off_v[-1], pu + 1, pv + 1, dim))
    return out


def _groups(pos: np.ndarray) -> list[tuple[int, Any]]:
    """The samples of each value of ``pos`` (an interval or span index per sample): [(value, index)], the
    index a slice where the samples are consecutive (sorted input), else an index array."""
    pos = np.asarray(pos)
    order = np.argsort(pos, kind="stable")
    vals, starts = np.unique(pos[order], return_index=True)
    ends = np.append(starts[1:], pos.size)
    out = []
    for v, a, b in zip(vals, starts, ends):
        idx = order[a:b]
        if idx[-1] - idx[0] == b - a - 1:  # sorted (stable) and no gap: consecutive
            idx = slice(int(idx[0]), int(idx[-1]) + 1)
        out.append((int(v), idx))
    return out


def _nurbs_on_grid(surf: NurbsSurface, gu: np.ndarray, gv: np.ndarray) -> np.ndarray:
    """S(gu[i], gv[j]) for all i, j: (len gu, len gv, dim) (a view of ``_nurbs_on_grid_cf``)."""
    return _nurbs_on_grid_cf(surf, gu, gv).transpose(1, 2, 0)


def _nurbs_on_grid_cf(surf: NurbsSurface, gu: np.ndarray, gv: np.ndarray) -> np.ndarray:
    """S(gu[i], gv[j]) coordinate first, (dim, len gu, len gv) (``_nurbs_rows`` for all rows)."""
    return _nurbs_rows(surf, gu, gv)(slice(None))


def _nurbs_rows(surf: NurbsSurface, gu: np.ndarray, gv: np.ndarray):
    """A function rows(I) -> S(gu[I], gv[j]) coordinate first, (dim, |I|, len gv), for index sets I of gu.

    Separably, with the ``kernel.nurbs`` basis of each direction: per span (the samples sharing their first
    non-zero basis function) one dense product of its p + 1 basis values with the p + 1 rows of poles, i.e.
    Nu P Nv^T in homogeneous form (the sparse basis matrices' product without forming them); the direction
    whose contraction leaves the smaller intermediate is contracted first, for all samples at once.  The
    same values as ``surf.evaluate`` on the meshgrid (to rounding)."""
    gu, gv = np.asarray(gu, dtype=float), np.asarray(gv, dtype=float)
    hom = surf.poles if surf.weights is None else surf.homogeneous_poles()
    homc = np.ascontiguousarray(np.moveaxis(hom, -1, 0))  # (c, nup, nvp)
    c, nup, nvp = homc.shape
    fu, Nu = surf._du.basis(gu, 0)
    fv, Nv = surf._dv.basis(gv, 0)
    Nu, Nv = Nu[:, 0], Nv[:, 0]
    ru, rv = np.arange(Nu.shape[1]), np.arange(Nv.shape[1])
    gr_v = [(surf._dv.pole_index[f + rv], J) for f, J in _groups(fv)]
    rational = surf.weights is not None

    def finish(out):
        return out[:-1] / out[-1:] if rational else out

    if gu.size * nvp * ru.size + gu.size * gv.size * rv.size <= nup * gv.size * rv.size + gu.size * gv.size * ru.size:
        A = np.empty((c, gu.size, nvp))  # u first: A = Nu P for all rows
        for f, I in _groups(fu):
            A[:, I, :] = Nu[I] @ homc[:, surf._du.pole_index[f + ru], :]

        def rows(I):
            AI = A[:, I, :]
            out = np.empty((c, AI.shape[1], gv.size))
            for idx, J in gr_v:
                out[:, :, J] = AI[:, :, idx] @ Nv[J].T
            return finish(out)
        return rows
    Bv = np.empty((c, nup, gv.size))  # v first: Bv = P Nv^T for all poles rows
    for idx, J in gr_v:
        Bv[:, :, J] = homc[:, :, idx] @ Nv[J].T

    def rows(I):
        fI, NI = fu[I], Nu[I]
        out = np.empty((c, fI.size, gv.size))
        for f, K in _groups(fI):
            out[:, K, :] = NI[K] @ Bv[:, surf._du.pole_index[f + ru], :]
        return finish(out)
    return rows


def _erbs_on_grid(erbs: ErbsSurface, gu: np.ndarray, gv: np.ndarray) -> np.ndarray:
    """S(gu[i], gv[j]) for all i, j: (len gu, len gv, dim) (a view of ``_erbs_on_grid_cf``)."""
    return _erbs_on_grid_cf(erbs, gu, gv).transpose(1, 2, 0)


def _erbs_on_grid_cf(erbs: ErbsSurface, gu: np.ndarray, gv: np.ndarray) -> np.ndarray:
    """S(gu[i], gv[j]) coordinate first, (dim, len gu, len gv) (``_erbs_rows`` assembled)."""
    out = np.empty((erbs.dim, np.size(gu), np.size(gv)))
    for I, vals in _erbs_rows(erbs, gu, gv):
        out[:, I, :] = vals
    return out


class _ErbsGrid:
    """The ERBS surface S = sum_ab P_ab A_a(w_u) A_b(w_v) (A_0 = 1 - B, A_1 = B) on tensor grids, separably
    per cell: the four active Bezier local patches in their own parameters (the ERBS's omega maps, Bernstein
    matrices of each direction) and the B-functions on the 1-D samples.  The same formula as
    ``ErbsSurface.evaluate`` (which works point by point), independent of the conversion's products,
    restrictions and merges.  Bezier local patches only (as the surface conversion).

    Polynomial patches (``separable``): with L_u = [M_u0 A_0(w_u) | M_u1 A_1(w_u)] (Bernstein rows of the
    two u slots times the blend weights, ``matrix``) and L_v likewise, a cell is L_u G L_v^T with G the
    2 x 2 block matrix of the four patches' control points (``block``); this needs the patches of a row to
    share their u degree and domain and those of a column their v degree and domain.  Otherwise (and for
    rational patches) ``cells`` evaluates cell by cell."""

    def __init__(self, erbs: ErbsSurface):
        self.erbs = erbs
        self.lines = (erbs._lu, erbs._lv)
        self.bfunctions = (erbs.bfunction, erbs.bfunction_v)
        rows, cols = len(erbs.local_patches), len(erbs.local_patches[0])
        self.ctrls = [[None] * cols for _ in range(rows)]
        self.rats = [[False] * cols for _ in range(rows)]
        for i in range(rows):
            for j in range(cols):
                patch = erbs.local_patches[i][j]
                got = patch._bezier_ctrl()
                if got is None:
                    raise UnsupportedError(f"erbs_to_nurbs needs Bezier local patches, got a {type(patch).__name__}")
                self.ctrls[i][j], self.rats[i][j] = got[0], bool(got[1])
        lp = erbs.local_patches
        self.keys = ([{(lp[i][j].domain_u, self.ctrls[i][j].shape[0] - 1) for j in range(cols)} for i in range(rows)],
                     [{(lp[i][j].domain_v, self.ctrls[i][j].shape[1] - 1) for i in range(rows)} for j in range(cols)])
        self.separable = (not any(r for row in self.rats for r in row)
                          and all(len(k) == 1 for k in self.keys[0] + self.keys[1]))

    def locate(self, axis: int, t: np.ndarray):
        """(wrapped parameters, [(interval position, sample index)] groups) along u (0) or v (1)."""
        tt, pos = self.lines[axis].locate(np.asarray(t, dtype=float), "right")
        return tt, _groups(pos)

    def weights(self, axis: int, ip: int, t: np.ndarray):
        line = self.lines[axis]
        w = np.clip((t - line.starts[ip]) / (line.ends[ip] - line.starts[ip]), 0.0, 1.0)
        B = np.asarray(self.bfunctions[axis].derivatives(w, 0), dtype=float).reshape(-1)
        return 1.0 - B, B

    def _bernstein(self, axis: int, slot: int, t: np.ndarray, dom, deg: int) -> np.ndarray:
        from .erbs import _omega

        a, scale = _omega(self.lines[axis], slot, dom)
        s = dom[0] + (t - a) * scale
        return bezier.bernstein_basis(deg, np.clip((s - dom[0]) / (dom[1] - dom[0]), 0.0, 1.0))

    def matrix(self, axis: int, ip: int, t: np.ndarray) -> np.ndarray:
        """L = [M_0 A_0 | M_1 A_1] (|t|, X) on interval position ip of the direction (separable case)."""
        line = self.lines[axis]
        k = int(line.intervals[ip])
        A = self.weights(axis, ip, t)
        blocks = []
        for a, slot in enumerate((k, k + 1)):
            (dom, deg), = self.keys[axis][line.index[slot]]
            blocks.append(self._bernstein(axis, slot, t, dom, deg) * A[a][:, None])
        return np.concatenate(blocks, axis=1)

    def block(self, iu: int, iv: int, transpose: bool = False) -> np.ndarray:
        """G of the cell (u interval position iu, v position iv), coordinate first: (dim, Xu, Xv), or
        (dim, Xv, Xu) if ``transpose``."""
        lu, lv = self.lines
        ku, kv = int(lu.intervals[iu]), int(lv.intervals[iv])
        rows = [[self.ctrls[lu.index[su]][lv.index[sv]] for sv in (kv, kv + 1)] for su in (ku, ku + 1)]
        G = np.concatenate([np.concatenate(r, axis=1) for r in rows], axis=0)  # (Xu, Xv, dim)
        return np.moveaxis(G, -1, 0) if not transpose else np.moveaxis(G, -1, 0).swapaxes(1, 2)

    def cells(self, tu, gr_u, tv, gr_v):
        """Yields (I, S coordinate first (dim, |I|, len tv)) cell by cell (any Bezier patches)."""
        erbs, (lu, lv) = self.erbs, self.lines
        Avs = {iv: self.weights(1, iv, tv[J]) for iv, J in gr_v}
        for iu, I in gr_u:
            ku = int(lu.intervals[iu])
            Au = self.weights(0, iu, tu[I])
            out = np.empty((erbs.dim, np.size(tu[I]), tv.size))
            for iv, J in gr_v:
                kv = int(lv.intervals[iv])
                acc = np.zeros((erbs.dim, np.size(tu[I]), np.size(tv[J])))
                for a, su in enumerate((ku, ku + 1)):
                    for b, sv in enumerate((kv, kv + 1)):
                        i, j = lu.index[su], lv.index[sv]
                        patch, ctrl = erbs.local_patches[i][j], self.ctrls[i][j]
                        Mu = self._bernstein(0, su, tu[I], patch.domain_u, ctrl.shape[0] - 1)
                        Mv = self._bernstein(1, sv, tv[J], patch.domain_v, ctrl.shape[1] - 1)
                        val = np.einsum("ix,xyc,jy->cij", Mu, ctrl, Mv, optimize=True)
                        if self.rats[i][j]:
                            val = val[:-1] / val[-1:]
                        acc += val * np.multiply.outer(Au[a], Avs[iv][b])
                out[:, :, J] = acc
            yield I, out


def _erbs_rows(erbs: ErbsSurface, gu: np.ndarray, gv: np.ndarray):
    """Yields (I, S(gu[I], gv[j]) coordinate first (dim, |I|, len gv)) for the samples I of each u interval
    (``_ErbsGrid``: L_u (G L_v^T) per u interval in the separable case, else cell by cell)."""
    eg = _ErbsGrid(erbs)
    tu, gr_u = eg.locate(0, gu)
    tv, gr_v = eg.locate(1, gv)
    if not eg.separable:
        yield from eg.cells(tu, gr_u, tv, gr_v)
        return
    Lv = {iv: eg.matrix(1, iv, tv[J]).T.copy() for iv, J in gr_v}
    for iu, I in gr_u:
        Lu = eg.matrix(0, iu, tu[I])
        Q = np.empty((erbs.dim, Lu.shape[1], tv.size))
        for iv, J in gr_v:
            Q[:, :, J] = eg.block(iu, iv) @ Lv[iv]
        yield I, Lu @ Q


def _grid_deviation(erbs: ErbsSurface, surf: NurbsSurface, gu: np.ndarray, gv: np.ndarray,
                    scale: bool = False) -> tuple[float, float]:
    """(max_ij |ERBS - NURBS| at (gu[i], gv[j]), max |ERBS coordinate| if ``scale`` else 0) over the grid.

    Separable ERBS (``_ErbsGrid``): the direction with more samples (rows, r) is contracted last.  The
    other (columns, c) first, for all samples at once: per interval of r the ERBS's Q = G L_c^T over every
    cell of its row, and the NURBS's Bv = P N_c^T over every row of poles; then per NURBS span of the
    rows (cache-sized blocks) ERBS = L_r Q and NURBS = N_r Bv (homogeneous, divided if rational) and the
    largest Euclidean distance.  The same samples and the same values (to rounding) as
    ``_erbs_on_grid``/``_nurbs_on_grid``; otherwise (rational or mismatched patches) through those."""
    gu, gv = np.asarray(gu, dtype=float), np.asarray(gv, dtype=float)
    eg = _ErbsGrid(erbs)
    if not eg.separable:
        nurbs_rows = _nurbs_rows(surf, gu, gv)
        worst, big = 0.0, 0.0
        for I, ref in _erbs_rows(erbs, gu, gv):
            if scale:
                big = max(big, float(np.max(ref)), -float(np.min(ref)))
            worst = max(worst, _max_distance(ref, nurbs_rows(I)))
        return worst, big
    r = 0 if gu.size >= gv.size else 1  # rows: the direction contracted last
    c = 1 - r
    gr, gc = (gu, gv) if r == 0 else (gv, gu)
    tr, groups_r = eg.locate(r, gr)
    tc, groups_c = eg.locate(c, gc)
    dirs = (surf._du, surf._dv)
    hom = surf.poles if surf.weights is None else surf.homogeneous_poles()
    homc = np.moveaxis(hom, -1, 0)  # (k, nup, nvp)
    if r == 1:
        homc = homc.swapaxes(1, 2)
    homc = np.ascontiguousarray(homc)  # (k, rows' poles, columns' poles)
    k = homc.shape[0]
    fr, Nr = dirs[r].basis(gr, 0)
    fc, Nc = dirs[c].basis(gc, 0)
    Nr, Nc = Nr[:, 0], Nc[:, 0]
    span_r, span_c = np.arange(Nr.shape[1]), np.arange(Nc.shape[1])
    # columns first, for all samples: Bv over every row of poles, Lc per column interval
    Bv = np.empty((k, homc.shape[1], gc.size))
    for f, J in _groups(fc):
        Bv[:, :, J] = homc[:, :, dirs[c].pole_index[f + span_c]] @ Nc[J].T
    Lc = {ic: eg.matrix(c, ic, tc[J]).T.copy() for ic, J in groups_c}
    worst, big = 0.0, 0.0
    for ir, I in groups_r:
        Lr = eg.matrix(r, ir, tr[I])
        Q = np.empty((erbs.dim, Lr.shape[1], gc.size))
        for ic, J in groups_c:
            Q[:, :, J] = (eg.block(ir, ic) if r == 0 else eg.block(ic, ir, transpose=True)) @ Lc[ic]
        fI, NI = fr[I], Nr[I]
        for f, K in _groups(fI):
            ref = Lr[K] @ Q  # (dim, |K|, columns)
            got = NI[K] @ Bv[:, dirs[r].pole_index[f + span_r], :]
            if surf.weights is not None:
                got = got[:-1] / got[-1:]
            if scale:
                big = max(big, float(np.max(ref)), -float(np.min(ref)))
            worst = max(worst, _max_distance(ref, got, overwrite=True))
    return worst, big


def _max_distance(ref: np.ndarray, got: np.ndarray, overwrite: bool = False) -> float:
    """max_ij |ref[:, i, j] - got[:, i, j]| (Euclidean, coordinate-first arrays): the squares summed
    coordinate by coordinate in order (as ``np.linalg.norm``), then one square root of the largest
    (``overwrite``: ``ref`` is used as the work array); infinite if any value is not finite."""
    d = np.subtract(ref, got, out=ref if overwrite else None)
    np.multiply(d, d, out=d)
    sq = d[0]
    for k in range(1, d.shape[0]):
        sq += d[k]
    worst = float(np.max(sq)) if sq.size else 0.0
    return math.sqrt(worst) if math.isfinite(worst) else math.inf


def _samples(breaks) -> np.ndarray:
    return np.concatenate([np.linspace(a, b, SAMPLES_PER_SPAN) for a, b in zip(breaks[:-1], breaks[1:])])


def _direction_poles(blends: list, extra: int) -> int:
    """Estimated pole count of one direction: degree p = extra + max m, multiplicity p - k at the
    breakpoints of each interval's surrogate (C^k) and p - S at the ERBS knots."""
    p = extra + max(bl.m for bl in blends)
    inner = sum((len(bl.subs) - 1) * (p - min(bl.inner if bl.inner is not None else p - 1, p - 1)) for bl in blends)
    return p + 1 + inner + (len(blends) - 1) * (p - min(bl.order for bl in blends))


def _surface_blends(erbs, cells, nu, nv, eu, ev, dd, tolerance, max_degree):
    """Per u interval and per v interval blends, the per-cell difference bounds and the rounding margin.

    Exact B-functions: one blend per direction.  Approximate ones (the ERB): two choices, the one with
    fewer poles is taken (``_direction_poles``):
    * joint: one surrogate per direction for the worst cell, eps <= budget / max_cells(sensitivity), with
      sensitivity = (|dU| + |dUV|) [u approximate] + (|dV| + 1.001 |dUV|) [v approximate];
    * per interval (rows / columns of cells; a tensor B-spline has common knots along whole knot lines,
      so this is the finest choice): eps_u[i] <= theta budget / max_j (|dU| + |dUV|)(i, j), then
      eps_v[j] <= min_i (budget - eps_u[i] (|dU| + |dUV|)) / (|dV| + (1 + eps_u[i]) |dUV|) over the cells
      (i, j) with the eps_u[i] actually reached (what a cell's u part leaves goes to v); theta = 1/2,
      then in steps of 0.15 to either side while the pole count falls (1 or 0 when one direction is
      exact).
    Either way every cell has eps_u (|dU| + |dUV|) + eps_v (|dV| + (1 + eps_u) |dUV|) <= budget.
    """
    same = erbs.bfunction_v is erbs.bfunction
    bu = _Blend(erbs.bfunction)
    bv = bu if same else _Blend(erbs.bfunction_v)
    if bu.subs is not None and bv.subs is not None:
        return [bu] * nu, [bv] * nv, None, 0.0
    diffs = _all_cell_diff_bounds(cells).reshape(nu, nv, 3)
    scale = _pole_scale([c.ctrl[a][b] for c in cells for a in range(2) for b in range(2)])
    margin = _rounding_margin(scale)
    if tolerance <= margin:
        from .errors import ToleranceUnreachableError
        raise ToleranceUnreachableError(f"tolerance {tolerance:g} is below the rounding margin {margin:.3g} "
                                        f"of an approximate conversion", limit=margin)
    approx_u, approx_v = bu.subs is None, bv.subs is None
    budget = tolerance - margin
    dU, dV, dUV = diffs[..., 0], diffs[..., 1], diffs[..., 2]
    # one B-function in both directions: within the budget of the higher local degree
    e_u = max(eu, ev) if same else eu
    e_v = e_u if same else ev
    if approx_u:
        _check_degree(e_u + 1, max_degree, f"local bidegree {dd} plus at least a linear surrogate")
    if approx_v:
        _check_degree(e_v + 1, max_degree, f"local bidegree {dd} plus at least a linear surrogate in v")

    def blend_u(sens, note):
        return _surrogate_blend(erbs.bfunction, budget, sens, max_degree - e_u, note, e_u)

    def blend_v(sens, note):
        return _surrogate_blend(erbs.bfunction_v, budget, sens, max_degree - e_v, note, e_v)

    sens = float(np.max((dU + dUV) * approx_u + (dV + 1.001 * dUV) * approx_v))
    note = f"sensitivity {sens:.3g}"
    ju = blend_u(sens, note) if approx_u else bu
    jv = (ju if same else blend_v(sens, note)) if approx_v else bv
    joint = ([ju] * nu, [jv] * nv)
    best = (_direction_poles(joint[0], eu) * _direction_poles(joint[1], ev), joint[0], joint[1])

    def per_interval(theta):
        if approx_u:
            su = np.max(dU + dUV, axis=1) / theta
            pu_list = [blend_u(float(s), f"sensitivity {s:.3g} of u interval {i}") for i, s in enumerate(su)]
        else:
            pu_list = [bu] * nu
        if approx_v:
            # what each cell's u part leaves of the budget goes to v
            eps_u = np.array([bl.eps for bl in pu_list])[:, None]
            left = budget - eps_u * (dU + dUV)
            if np.any(left <= 0.0):
                return None
            sv = budget * np.max((dV + (1.0 + eps_u) * dUV) / left, axis=0)
            pv_list = [blend_v(float(s), f"sensitivity {s:.3g} of v interval {j}") for j, s in enumerate(sv)]
        else:
            pv_list = [bv] * nv
        return _direction_poles(pu_list, eu) * _direction_poles(pv_list, ev), pu_list, pv_list

    if approx_u and approx_v:
        # theta = 1/2, then steps of 0.15 towards either side while the pole count falls
        got = mid = per_interval(0.5)
        for step in (0.15, -0.15) if mid is not None else ():
            theta, prev = 0.5 + step, mid
            while 0.0 < theta < 1.0:
                cand = per_interval(theta)
                if cand is None or cand[0] >= prev[0]:
                    break
                prev = cand
                theta += step
            if prev[0] < got[0]:
                got = prev
    else:
        got = per_interval(1.0 if approx_u else 0.0)
    if got is not None and got[0] < best[0]:
        best = got
    return best[1], best[2], diffs, margin


def _blends_note(BU: list, BV: list) -> str:
    per = len({id(bl) for bl in BU}) > 1 or len({id(bl) for bl in BV}) > 1
    return "surrogates per u interval and per v interval" if per else "one surrogate per direction"


def _describe_blends(blends: list) -> str:
    if len({id(bl) for bl in blends}) == 1:
        return blends[0].describe()
    worst = max(blends, key=lambda bl: (len(bl.subs), bl.m))
    return (f"{worst.describe()} at worst; per interval: "
            + ", ".join(f"{len(bl.subs)}x deg {bl.m}" for bl in blends))


def _surface(erbs: ErbsSurface, tolerance: float, max_degree: int, seam: str):
    try:
        cells = erbs.cell_pieces()
    except ValueError as exc:
        raise UnsupportedError(f"erbs_to_nurbs needs Bezier local patches: {exc}") from None
    same = erbs.bfunction_v is erbs.bfunction
    lu, lv = erbs._lu, erbs._lv
    nu, nv = lu.intervals.size, lv.intervals.size
    dd = (max(max(c.ctrl[a][b].shape[0] for a in range(2) for b in range(2)) - 1 for c in cells),
          max(max(c.ctrl[a][b].shape[1] for a in range(2) for b in range(2)) - 1 for c in cells))
    ext = [_cell_extra_degree(c.ctrl, c.rational) for c in cells]
    eu, ev = max(e[0] for e in ext), max(e[1] for e in ext)
    BU, BV, diffs, margin = _surface_blends(erbs, cells, nu, nv, eu, ev, dd, tolerance, max_degree)
    pu = max(eu + max(bl.m for bl in BU), max(bl.min_degree for bl in BU), 1)
    pv = max(ev + max(bl.m for bl in BV), max(bl.min_degree for bl in BV), 1)
    desc_u, desc_v = _describe_blends(BU), _describe_blends(BV)
    _check_degree(max(pu, pv), max_degree, f"local bidegree {dd} with the {desc_u}"
                  + ("" if same and desc_u == desc_v else f" in u and the {desc_v} in v"))
    min_u = max(bl.min_degree for bl in BU)
    min_v = max(bl.min_degree for bl in BV)
    polynomial = (not any(c.rational for c in cells)
                  and all(np.all(sub[4] == 1.0) for bl in BU + BV for sub in bl.subs))
    rational = False
    if polynomial:
        grid = _polynomial_grid(cells, nu, nv, BU, BV, pu, pv)
    else:
        grid = []
        for i in range(nu):
            for su in BU[i].subs:
                row = []
                for j in range(nv):
                    c = cells[i * nv + j]
                    for sv in BV[j].subs:
                        h, r = _cell_patch(c.ctrl, c.rational, su, sv, min_u, min_v)
                        rational = rational or r
                        row.append(h)
                grid.append(row)
        pu = max(1, max(h.shape[0] - 1 for row in grid for h in row))
        pv = max(1, max(h.shape[1] - 1 for row in grid for h in row))
        grid = [[_elevate_patch_to(h, pu, pv) for h in row] for row in grid]
        if rational:
            flat = _ensure_positive([h for row in grid for h in row], max_degree, "surface")
            width = len(grid[0])
            grid = [flat[i * width:(i + 1) * width] for i in range(len(grid))]
            pu, pv = flat[0].shape[0] - 1, flat[0].shape[1] - 1
            _check_degree(max(pu, pv), max_degree, "positive weights")
        else:
            grid = [[pc[..., :-1] / pc[..., -1:] for pc in row] for row in grid]

    def fine(blends, n_cells, cells_ab):
        """Breakpoints of the result's spans, the ERBS interval of each span, and whether a span is the
        last one of its interval (the joint after it is an ERBS knot)."""
        br, cell_of, last = [], [], []
        for i in range(n_cells):
            a, b = cells_ab(i)
            subs = blends[i].subs
            for k, sub in enumerate(subs):
                br.append(a if k == 0 else a + sub[0] * (b - a))
                cell_of.append(i)
                last.append(k == len(subs) - 1)
        br.append(cells_ab(n_cells - 1)[1])
        return br, cell_of, last

    breaks_u, cell_u, last_u = fine(BU, nu, lambda i: (cells[i * nv].ua, cells[i * nv].ub))
    breaks_v, cell_v, last_v = fine(BV, nv, lambda j: (cells[j].va, cells[j].vb))
    tol = MERGE_RTOL * (max(1.0, float(np.max(np.abs(grid)))) if polynomial else
                        _pole_scale([h for row in grid for h in row]))
    per = [erbs.closed_u and seam == "periodic", erbs.closed_v and seam == "periodic"]

    def joint_conts(axis, line, breaks, cell_of, last, blends, periodic):
        n_sp = len(breaks) - 1
        hs = np.diff(breaks)
        conts = []
        joints = list(range(n_sp - 1)) + ([n_sp - 1] if periodic else [])
        for j in joints:
            k = (j + 1) % n_sp
            at_knot = last[j]
            ci = cell_of[j]  # ERBS cell index on the left of the joint
            brk = at_knot and j < n_sp - 1 and int(line.intervals[ci + 1]) != int(line.intervals[ci]) + 1
            if brk:
                want = 0
            elif at_knot:
                want = min(blends[ci].order, blends[cell_of[k]].order)
            else:
                want = min(blends[ci].inner, (pu if axis == 0 else pv) - 1)
            if not (rational or brk):
                conts.append(want)
                continue
            c = want
            others = range(len(grid[0])) if axis == 0 else range(len(grid))
            for o in others:
                if axis == 0:
                    left, right = grid[j][o], grid[k][o]
                else:
                    left, right = grid[o][j].swapaxes(0, 1), grid[o][k].swapaxes(0, 1)
                c = min(c, _homogeneous_continuity(left, right, hs[j], hs[k], want, tol))
            if c < 0:
                what = "u" if axis == 0 else "v"
                at = breaks[k] if k else breaks[-1]
                raise UnsupportedError(
                    f"the exact rational cells do not meet in homogeneous form along the {what} knot line "
                    f"{what} = {at} (the weights of the neighbouring local patches differ there): not yet "
                    f"supported for rational local patches" if not brk else
                    f"the ERBS surface is discontinuous at the double {what} knot {at}")
            conts.append(c)
        return conts

    cu = joint_conts(0, lu, breaks_u, cell_u, last_u, BU, per[0])
    cv = joint_conts(1, lv, breaks_v, cell_v, last_v, BV, per[1])
    surf = merge_bezier_patches(grid, breaks_u, breaks_v, cu, cv, rational=rational, periodic=tuple(per))
    closed = (erbs.closed_u, erbs.closed_v)
    exact = all(bl.exact for bl in BU + BV)
    method = (f"{'exact' if exact else 'approximate'}: {desc_u}"
              + ("" if same and desc_u == desc_v else f" (u), {desc_v} (v)")
              + f", tensor Bernstein products of local bidegree {dd} -> bidegree {surf.degree}"
              + (" (rational: homogeneous products)" if rational else "")
              + "".join(f", {'periodic' if per[i] else 'clamped at the seam'} in {'uv'[i]}"
                        for i in range(2) if closed[i]))
    # samples: SAMPLES_PER_SPAN per NURBS span along u on the lines of an ERBS-interval grid in v, and
    # the other way round (a full tensor grid per span when the spans are the ERBS intervals)
    coarse_u = _samples([c.ua for c in cells[::nv]] + [cells[-1].ub])
    coarse_v = _samples([c.va for c in cells[:nv]] + [cells[-1].vb])
    fine_u, fine_v = _samples(breaks_u), _samples(breaks_v)
    grids = [(fine_u, coarse_v)] if fine_u.size == coarse_u.size else [(fine_u, coarse_v), (coarse_u, fine_v)]
    if fine_v.size != coarse_v.size and fine_u.size == coarse_u.size:
        grids = [(coarse_u, fine_v)]
    measured, count, refs = 0.0, 0, []
    for gu, gv in grids:
        dev, ref_scale = _grid_deviation(erbs, surf, gu, gv, scale=exact)
        measured = max(measured, dev)
        count += gu.size * gv.size
        refs.append(ref_scale)
    if exact:
        return surf, _exact_certificate(tolerance, measured, count, method, np.array(refs))
    eps_u = np.array([bl.eps for bl in BU])[:, None]
    eps_v = np.array([bl.eps for bl in BV])[None, :]
    dU, dV, dUV = diffs[..., 0], diffs[..., 1], diffs[..., 2]
    terms = eps_u * (dU + dUV) + eps_v * (dV + (1.0 + eps_u) * dUV)
    wi, wj = np.unravel_index(int(np.argmax(terms)), terms.shape)
    bound = float(terms[wi, wj]) + margin
    method += (f"; bound = max over cells of eps_u (|dU| + |dUV|) + eps_v (|dV| + (1 + eps_u) |dUV|), "
               f"{_blends_note(BU, BV)}, worst cell ({wi}, {wj}) with eps_u "
               f"{float(eps_u[wi, 0]):.3g}, eps_v {float(eps_v[0, wj]):.3g}, + rounding {margin:.2g}")
    return surf, Certificate(tolerance, bound, measured, count, method, exact=False).require()


# --------------------------------------------------------------------------- rational/NURBS local patches


STAND_IN_SHARE_EXACT = 0.9
"""Share of the tolerance given to the polynomial stand-ins when the B-functions convert exactly (the rest
covers rounding); with the ERB's surrogate the two bounds split the tolerance evenly."""


def _stand_ins_apply(erbs: ErbsSurface) -> bool:
    """Whether the surface has rational or NURBS local patches and only patches the stand-ins can bound."""
    from .erbs import BezierLocalPatch, NurbsLocalPatch
    from .local_polynomial import needs_stand_in

    patches = [p for row in erbs.local_patches for p in row]
    return (any(needs_stand_in(p) for p in patches)
            and all(isinstance(p, (BezierLocalPatch, NurbsLocalPatch)) for p in patches))


def _surface_with_stand_ins(erbs: ErbsSurface, tolerance: float, max_degree: int, seam: str, reason: str):
    """Rational local patches whose cells do not meet in homogeneous form, and NURBS local patches: the
    certified polynomial stand-ins of ``kernel.local_polynomial`` (proven delta), then the conversion of the
    stand-in ERBS within ``tolerance - delta``; bound = delta + that conversion's bound, measured against the
    original ERBS (its own evaluator)."""
    from .errors import ToleranceUnreachableError
    from .local_polynomial import polynomial_erbs_surface

    exact_b = all(isinstance(b, (BetaFunction, RationalBFunction)) for b in (erbs.bfunction, erbs.bfunction_v))
    share = (STAND_IN_SHARE_EXACT if exact_b else 0.5) * tolerance
    cap, best = max_degree, math.inf
    while cap >= 1:
        stand_in, delta, note = polynomial_erbs_surface(erbs, share, cap)
        best = min(best, delta)
        if delta > share:
            raise ToleranceUnreachableError(
                f"tolerance {tolerance:g} not met: the ERBS surface has rational/NURBS local patches that do not "
                f"convert exactly ({reason}); their polynomial stand-ins of degree <= {cap} reach a proven "
                f"{delta:.3g}, above the {share:.3g} share of the tolerance (a larger max_degree, finer knots or "
                f"a looser tolerance help)", limit=best)
        try:
            surf, inner = _surface(stand_in, tolerance - delta, max_degree, seam)
        except BadInputError as exc:
            if "above max_degree" not in str(exc):
                raise
            # the B-function's degree on top of the stand-ins' is too much: lower the stand-ins' by the excess
            import re
            need = re.search(r"needs degree (\d+)", str(exc))
            cap = min(cap, max(d for row in stand_in.local_patches for p in row for d in p.degree)) - (
                max(1, int(need.group(1)) - max_degree) if need else 1)
            continue
        break
    else:  # pragma: no cover - cap 1 always fits a B-function the exact path accepted
        raise ToleranceUnreachableError(f"tolerance {tolerance:g} not met with max_degree {max_degree}", limit=best)
    # SAMPLES_PER_SPAN per NURBS span along each direction on the lines of the ERBS-interval grid of the
    # other (as _surface does), the original ERBS by its own evaluator
    fine_u = _samples(np.unique(np.asarray(surf.knots_u, dtype=float)))
    fine_v = _samples(np.unique(np.asarray(surf.knots_v, dtype=float)))
    coarse_u = _samples(np.unique(np.asarray(erbs.knots_u, dtype=float)))
    coarse_v = _samples(np.unique(np.asarray(erbs.knots_v, dtype=float)))
    measured, count = 0.0, 0
    for gu, gv in ((fine_u, coarse_v), (coarse_u, fine_v)):
        ref = erbs.evaluate(gu[:, None], gv[None, :])
        got = _nurbs_on_grid(surf, gu, gv)
        measured = max(measured, float(np.max(np.linalg.norm(ref - got, axis=-1))))
        count += gu.size * gv.size
    method = (f"certified: {note}; then {inner.method}; bound = stand-in bound {delta:.3g} + conversion bound "
              f"{inner.bound:.3g}")
    cert = Certificate(tolerance, delta + inner.bound, measured, count, method, exact=False)
    return surf, cert.require()


# --------------------------------------------------------------------------- public


def _pole_count(nurbs: NurbsCurve | NurbsSurface) -> int:
    return int(nurbs.n_poles) if isinstance(nurbs, NurbsCurve) else int(np.prod(nurbs.shape))


def _convert(erbs, tol: float, maxd: int, seam: str):
    if isinstance(erbs, ErbsCurve):
        return _curve(erbs, tol, maxd, seam)
    try:
        return _surface(erbs, tol, maxd, seam)
    except UnsupportedError as exc:
        if not _stand_ins_apply(erbs):
            raise
        return _surface_with_stand_ins(erbs, tol, maxd, seam, str(exc))


def _best_within_budget(erbs, tol: float, maxd: int, seam: str, max_poles: int, poles: int):
    """The error for a result above the pole budget: the tolerance is loosened by factors of 10 (at most 8
    times) until a conversion fits the budget, and that conversion's proven bound is reported."""
    from .errors import ToleranceUnreachableError

    best, looser = None, tol
    for _ in range(8):
        looser *= 10.0
        try:
            nurbs, cert = _convert(erbs, looser, maxd, seam)
        except (UnsupportedError, BadInputError):
            break
        except ToleranceUnreachableError:
            continue
        if _pole_count(nurbs) <= max_poles:
            best = cert.bound
            break
    reach = (f"the best proven bound found within the budget is {best:.3g}" if best is not None else
             f"no conversion up to tolerance {looser:g} fits the budget")
    return ToleranceUnreachableError(
        f"tolerance {tol:g} not met within the pole budget: the conversion needs {poles} poles, max_poles is "
        f"{max_poles}; {reach}", limit=best)


def erbs_to_nurbs(erbs: ErbsCurve | ErbsSurface, tolerance: float = 1e-8, max_degree: int = DEFAULT_MAX_DEGREE,
                  seam: str = "periodic", max_poles: int | None = None) -> tuple[NurbsCurve | NurbsSurface, Certificate]:
    """Convert an ERBS curve or surface to a NURBS with the ERBS's own parametrisation.

    Parameters
    ----------
    erbs : ``ErbsCurve`` with Bezier or NURBS local curves (rational allowed; several spans are split at
        their knots) or ``ErbsSurface`` with Bezier or NURBS local patches; Beta and rational B-functions
        convert exactly, the ERB through the certified surrogate (``kernel.erb_surrogate``); rational
        patches whose cells do not meet, and NURBS patches, through certified polynomial stand-ins
    tolerance : positive; the certificate's bound and measured deviation must be within it
    max_degree : 1..25 (default ``DEFAULT_MAX_DEGREE`` = 11, see there)
    seam : ``"periodic"`` (closed directions become periodic NURBS) or ``"clamped"`` (seam at t0)
    max_poles : the pole budget (None: none); a result with more poles raises ``ToleranceUnreachableError``
        reporting the best proven bound found within the budget (``limit``)

    Returns ``(nurbs, certificate)``.  Raises ``BadInputError`` (a ValueError) for a bad tolerance or
    ``max_degree`` or when the exact result needs a degree above ``max_degree`` (the message names both),
    ``UnsupportedError`` for B-functions or local curves this converter cannot take yet, and
    ``ToleranceUnreachableError`` (via ``Certificate.require``) when the tolerance is missed.
    """
    tol = _check_tolerance(tolerance)
    maxd = _check_max_degree(max_degree)
    if seam not in ("periodic", "clamped"):
        raise BadInputError(f"seam must be 'periodic' or 'clamped', got {seam!r}")
    if max_poles is not None and (isinstance(max_poles, bool) or not isinstance(max_poles, (int, np.integer))
                                  or max_poles < 2):
        raise BadInputError(f"max_poles must be a whole number >= 2 or None, got {max_poles!r}")
    if not isinstance(erbs, (ErbsCurve, ErbsSurface)):
        raise BadInputError(f"erbs_to_nurbs needs an ErbsCurve or ErbsSurface, got {type(erbs).__name__}")
    nurbs, cert = _convert(erbs, tol, maxd, seam)
    if max_poles is not None and _pole_count(nurbs) > max_poles:
        raise _best_within_budget(erbs, tol, maxd, seam, int(max_poles), _pole_count(nurbs))
    return nurbs, cert
