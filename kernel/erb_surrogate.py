"""Certified piecewise-polynomial surrogates of a B-function (issue 4, item 2; digest section 5).

An ERB (or any smooth, non-polynomial B-function) cannot be converted to NURBS exactly.  We replace it
by a piecewise polynomial ``p`` on [0, 1] with a *proven* bound ``sup |B - p| <= bound``; the ERBS
converter then multiplies that bound by the size of the difference of the two local patches.

API
---
``erb_surrogate(bfunction, tolerance, max_degree=9, flat_order=None) -> Surrogate`` (results are cached
per (parameters, tolerance, max_degree, flat_order)).

Construction: piecewise Hermite space, interpolated or least-squares fitted
--------------------------------------------------------------------------
Each piece on [a, b] is a polynomial of degree ``n = 2m + 1`` in Bernstein form over [a, b]
reparametrised to [0, 1], *determined by derivative data* (value and derivatives 1..m) at a and at b:
``c_j = sum_{i<=j} C(j, i) h^i D_i(a) / (n!/(n-i)!)`` for j <= m from the left data and the mirrored
formula for the last m+1 coefficients from the right data.  Adjacent pieces are built from the same
floats at their common breakpoint, so

* the surrogate is C^m at every interior breakpoint (``continuity = m``; the one-sided derivatives agree
  to rounding: ~1e-13 relative for orders <= 2, and within the float-Bernstein floor
  ``perm(n, j) 2^j eps / h^j`` for orders 3, 4 on short pieces);
* the data at 0 are all zero and at 1 are (1, 0, ..., 0), so the first m+1 Bernstein coefficients of
  the first piece are exactly 0.0 and the last m+1 of the last piece exactly 1.0 (they are *set*):
  p(0) = 0, p(1) = 1, p^(j)(0) = p^(j)(1) = 0 for 1 <= j <= m, i.e. flat to the requested S <= m, so
  the ERBS's Hermite data and C^S at its knots survive exactly;
* for symmetric parameter sets only [0, 1/2] is constructed (data at 1/2: value 1/2, even derivatives
  0, odd ones free), breakpoints are multiples of 2^-40 (so 1 - b is exact) and mirrored, the right
  pieces are ``1 - reversed(left piece)`` and evaluation for t > 1/2 is ``1 - p(1 - t)``: p(1 - t) =
  1 - p(t) holds exactly in floating point.

Two ways of choosing the interior data (``method`` says which was used):

1. ``hermite-interpolation``: the data are B, B', ..., B^(m) of the ERB (two-point Hermite
   interpolation); breakpoints equidistributed for the sampled local error (iterated density
   ``rho = err^(1/(n+1)) / h``), smallest piece count whose sampled error meets the target;
2. ``lsq-hermite-data``: the interior data are unknowns of a Lawson-reweighted least-squares fit
   (near-minimax; banded normal equations) on the same kind of equidistributed breakpoints, trying
   fewer pieces than (1) needs (typically 10-25 % fewer).

Third construction, for conversions (``local_degree`` given): ``C^(n-1) spline``, a maximally smooth spline
of degree n = max_degree on equidistributed simple knots, poles 0..S exactly 0 and the last S + 1 exactly 1,
the others fitted by Lawson-weighted least squares (tied P_(M-1-i) = 1 - P_i for symmetric sets, whose
right half is then set to the exact mirror), written as Bernstein pieces (``kernel.bspline.bezier_pieces``)
and bounded like the others.  In a conversion of local degree d each breakpoint of a C^k surrogate of
degree n costs d + n - k poles per ERBS interval (``conversion_poles``), d + 1 for the spline; but on the
ERB the spline needs ~3.5x the pieces of the C^3 septic Hermite pieces at the same error (the ERB's high
derivatives vary too fast near the ends and the middle for one smooth spline space: measured, e.g.
4e-7 with 40 uniform C^7 octic pieces against 2.4e-7 with 8 Hermite septic ones), so it only wins when
the Hermite surrogate has a few pieces (<= ``SPLINE_MAX_HERMITE_PIECES``, where it is tried); with
``local_degree`` the candidate with the fewest conversion poles is returned.

Candidates: odd degrees ``n = 2m + 1 <= max_degree`` with ``m >= S`` and m within the derivative order
the B-function provides (7 default ERB, 3 otherwise; m <= 4 for max_degree 9).  ``flat_order`` S
defaults to ``min(2, (max_degree - 1) // 2)``: C^2 at the ERBS knots (curvature continuous, the usual
class-A / G2 requirement).  For each m the bound of the better construction is *proven* (below); if it
exceeds the tolerance the sampling target is lowered and the step repeated.  The candidate with the
fewest ``pieces x degree`` wins (ties: fewer pieces).  A budget of 64 pieces applies; when no candidate
meets the tolerance, :class:`~kernel.errors.ToleranceUnreachableError` is raised with ``limit`` = the
smallest proven bound reached within the budget.  Tolerances below ``CERT_FLOOR = 1e-13`` are rejected
the same way (limit = the bound reached at 1e-13), since every bound carries ``EVAL_MARGIN``.
Results are cached per key in ``_CACHE``.

Shipped table (default ERB)
---------------------------
The converter asks for tolerances on B that are powers of 2^(1/4) (``quarter_power(k)``, exact: ldexp of
one of four constants), from ``2^-3`` down to the floor, so for the default ERB a finite table covers every
request of the default degree budgets.  ``kernel/data/erb_default_surrogates.npz`` holds, for
``quarter_power(k)``, k in ``TABLE_EXPONENTS``, and every (max_degree, local_degree) of ``_table_budgets()``
(``min(DEFAULT_MAX_DEGREE - e, SURROGATE_MAX_DEGREE)`` with local degree e = 1..8: the budgets
``kernel.erbs_to_nurbs`` passes with its default ``max_degree`` 11, polynomial local degree e or rational
e/2) and the plain (local_degree None) surrogates computed on the way, the results of ``erb_surrogate``
exactly as computed by ``build_table`` (``python -m kernel.erb_surrogate --build-table``): breakpoints,
Bernstein coefficients and the proven bound of that computation, stored as float64 (no rounding), and the
unreachable requests with their limit.  It is loaded lazily at the first request with the default
parameters; an entry found there is returned (``origin="table"``), anything else is computed on demand.
tests/test_erb_surrogate.py recomputes sampled entries from scratch and checks them against the mpmath
reference, so the table cannot silently go stale: after a change to the construction or the bound,
rebuild it (~8 min on one core; 1000 distinct surrogates for 2415 requests, 0.5 MB).  Other parameter
sets, budgets and tolerances are computed on demand (< 2 s each).

The proven bound (the same for both constructions)
--------------------------------------------------
Each piece [a, b] is cut into K subintervals I = [x0, x1] (floats, sharing their ends, so they cover
[a, b]; K adaptive, >= 64), width delta = x1 - x0, midpoint c.  e = B - p.  For every I we take the
smaller of two rigorous bounds:

(A) monotone bound (used where B is flat, always available, the only one on the subintervals touching 0
    or 1):  B is increasing, so B(I) is in [B(x0), B(x1)];  p is a polynomial, so exactly
    |p(t) - p(x0)| <= Tp := sum_{j>=1} |p^(j)(x0)| delta^j / j!.  Hence
    ``|e| <= max(|B(x0) - p(x0) - Tp|, |B(x1) - p(x0) + Tp|)``.

(B) second-order bound (0 < x0 < x1 < 1): with l the linear interpolant of e at x0, x1,
    ``|e(t)| <= max(|e(x0)|, |e(x1)|) + delta^2/8 sup_I |e''|``, and by Taylor around c
    ``sup_I |e''| <= |e''(c)| + delta/2 (sup_I |B'''| + sup_I |p'''|)``, where
    ``sup_I |p'''| <= sum_{j=3}^{n} |p^(j)(c)| (delta/2)^(j-3) / (j-3)!`` (exact Taylor expansion of the
    polynomial p) and ``sup_I |B'''|`` is an enclosure of the closed form B''' = S phi (g'' + g'^2):
    with d = |t - mu| in [dlo, dhi] on I, p_ = alpha + beta, K = gamma / (t^alpha (1-t)^beta),
    L = beta/(1-t) - alpha/t, L1 = beta/(1-t)^2 + alpha/t^2, A_k = d^k/dd^k d^p_,
    g' = -K M, g'' = -K (L M + M1), M = A1 + A0 L, M1 = A2 + A1 L + A0 L1,
    every factor is bounded by its monotone extreme on I (Khi = gamma / (x0^alpha (1-x1)^beta),
    |L| <= beta/(1-x1) + alpha/x0, ...), and sup phi = exp(sup g) with
    sup g <= -gamma dlo^p_ / (x1^alpha (1-x0)^beta).  The product is formed in log space (no spurious
    underflow to 0), S is taken as S (1 + 1e-6), and the enclosure is multiplied by 1.001 to cover the
    rounding of these few float operations.

Floating-point evaluation is accounted for explicitly: every computed |e(x)| is increased by
``EVAL_MARGIN = 2e-14`` (1e-14 for the ERB table value, whose error is <= 2e-15 by tests/test_bfunctions.py,
plus 1e-14 for the de Casteljau evaluation of p with coefficients in [0, 1] and degree <= 25, including the
rounding of the local parameter); |e''(c)| is increased by 1e-9 (|B''(c)| + 1) + 1e-12 |p''(c)|; every
computed |p^(j)| in Tp, the Taylor sums and e''(c) by the de Casteljau rounding bound
``perm(n, j) 2^j 2(n+1) eps max|c| / h^j``; Tp, the Taylor sums and delta by a relative 1e-12; the
final subtractions by a relative 4.5e-16.  The final bound is the maximum over all subintervals
(for symmetric sets over the left half only: B and p are both symmetric there).  Assumed: the
B-function's value is accurate to 1e-14 absolute and B'' to 1e-9 (|B''| + 1) (tests show 2e-15 and
~1e-12); S from the kernel's quadrature is accurate to 1e-6 relative.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from math import comb, factorial
from typing import Any

import numpy as np

from .bfunctions import BFunction, ERBFunction
from .errors import ToleranceUnreachableError

__all__ = ["Surrogate", "erb_surrogate", "conversion_poles", "quarter_power", "build_table", "MAX_PIECES",
           "EVAL_MARGIN", "CERT_FLOOR", "TABLE_FILE", "TABLE_EXPONENTS"]

#: piece budget of the surrogate on [0, 1]
MAX_PIECES = 64
#: absolute margin added to every float evaluation of |B - p| (see the module doc)
EVAL_MARGIN = 2e-14
#: tolerances below this are rejected as uncertifiable (the bound carries EVAL_MARGIN per evaluation)
CERT_FLOOR = 1e-13
METHOD = "hermite-interpolation; bound: monotone/taylor2 + B''' enclosure"
METHOD_LSQ = "lsq-hermite-data (Lawson near-minimax); bound: monotone/taylor2 + B''' enclosure"
_GRID = 2.0**-40


# --------------------------------------------------------------------------------------------------
# value type
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Surrogate:
    """Piecewise Bernstein polynomial p ~ B on [0, 1] with a proven bound sup |B - p| <= ``bound``."""

    breakpoints: np.ndarray
    pieces: list
    degree: int
    continuity: int
    flat_order: int
    bound: float
    tolerance: float
    method: str
    symmetric: bool = False
    params: tuple = field(default=())
    #: "computed" (on demand) or "table" (the shipped table of the default ERB)
    origin: str = "computed"

    @property
    def n_pieces(self) -> int:
        return len(self.pieces)

    @property
    def coefficients(self) -> np.ndarray:
        """(n_pieces, degree + 1) array of the Bernstein coefficients."""
        return np.array(self.pieces)

    def __call__(self, t: Any, nu: int = 0):
        """p^(nu)(t), t a float or array in [0, 1] (vectorised; a float in gives a float out)."""
        nu = int(nu)
        if nu < 0:
            raise ValueError(f"nu must be >= 0, got {nu}")
        scalar = np.ndim(t) == 0
        x = np.asarray(t, dtype=float)
        if x.size and not (np.all(x >= 0.0) and np.all(x <= 1.0)):
            raise ValueError("t must lie in [0, 1]")
        flat = x.ravel()
        if self.symmetric:
            right = flat > 0.5
            tt = np.where(right, 1.0 - flat, flat)
            v = _eval_pieces(self.breakpoints, self.coefficients, tt, nu)
            if nu == 0:
                v = np.where(right, 1.0 - v, v)
            elif nu % 2 == 0:
                v = np.where(right, -v, v)
        else:
            v = _eval_pieces(self.breakpoints, self.coefficients, flat, nu)
        v = v.reshape(x.shape)
        return float(v) if scalar else v

    def as_bspline(self):
        """The surrogate as a 1-D :class:`kernel.nurbs.NurbsCurve` (knots = breakpoints, interior
        multiplicity degree - continuity).  Poles by local least squares on the Bezier extraction, then
        the first/last S+1 poles set to exactly 0 / 1."""
        from .nurbs import NurbsCurve

        n, k = self.degree, self.continuity
        br = self.breakpoints
        N = len(self.pieces)
        mults = [n + 1] + [n - k] * (N - 1) + [n + 1]
        n_poles = sum(mults) - n - 1
        # sample p (n + 1 points per piece, Chebyshev) and solve collocation in the least-squares sense
        u = (1.0 - np.cos(np.pi * (np.arange(n + 1) + 0.5) / (n + 1))) / 2.0
        ts = np.concatenate([br[i] + (br[i + 1] - br[i]) * u for i in range(N)])
        vals = self(ts)
        probe = NurbsCurve(n, br, mults, np.zeros(n_poles))
        A = np.empty((ts.size, n_poles))
        eye = np.eye(n_poles)
        for j in range(n_poles):
            A[:, j] = probe.with_poles(eye[j]).evaluate(ts).ravel()
        poles, *_ = np.linalg.lstsq(A, vals, rcond=None)
        S = self.flat_order
        poles[: S + 1] = 0.0
        poles[n_poles - S - 1:] = 1.0
        return NurbsCurve(n, br, mults, poles)

    def __repr__(self) -> str:
        return (f"Surrogate(degree={self.degree}, pieces={self.n_pieces}, continuity={self.continuity}, "
                f"flat_order={self.flat_order}, bound={self.bound:.3g}, tolerance={self.tolerance:.3g})")


# --------------------------------------------------------------------------------------------------
# Bernstein helpers (vectorised over pieces / points)
# --------------------------------------------------------------------------------------------------


def _decasteljau_rows(C: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Row-wise de Casteljau: C (npts, n+1) coefficients, u (npts,) -> values (npts,)."""
    b = C.copy()
    u = u[:, None]
    v = 1.0 - u
    for r in range(C.shape[1] - 1, 0, -1):
        b = v[:, :1] * b[:, :r] + u[:, :1] * b[:, 1:r + 1]
    return b[:, 0]


def _hodo(C: np.ndarray, nu: int) -> tuple[np.ndarray, float]:
    """Coefficients of d^nu/du^nu (last axis) and the factor n!/(n-nu)!."""
    n = C.shape[-1] - 1
    if nu > n:
        return np.zeros(C.shape[:-1] + (1,)), 0.0
    D = np.diff(C, n=nu, axis=-1) if nu else C
    return D, float(math.perm(n, nu))


def _eval_pieces(br: np.ndarray, coef: np.ndarray, t: np.ndarray, nu: int) -> np.ndarray:
    """p^(nu) at t for pieces over the breakpoints br (t inside [br[0], br[-1]])."""
    j = np.clip(np.searchsorted(br, t, side="right") - 1, 0, len(br) - 2)
    a, b = br[j], br[j + 1]
    h = b - a
    u = np.clip((t - a) / h, 0.0, 1.0)
    D, f = _hodo(coef, nu)
    if f == 0.0:
        return np.zeros_like(t)
    return _decasteljau_rows(D[j], u) * (f / h**nu)


def _all_derivs_vec(c: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """(n+1, K): p^(j)(t) for j = 0..n of ONE piece with coefficients c at local parameters u.

    One de Casteljau pass; p^(j)(u) = n!/(n-j)! Delta^j of the level-(n-j) points (stable, O(n^2 K)).
    """
    n = c.size - 1
    out = np.empty((n + 1, u.size))
    b = np.tile(np.asarray(c, dtype=float), (u.size, 1))
    uu = u[:, None]
    vv = 1.0 - uu
    levels = {0: b}
    for r in range(1, n + 1):
        b = vv * b[:, :-1] + uu * b[:, 1:]
        levels[r] = b
    for j in range(n + 1):
        lev = levels[n - j]  # j + 1 points
        d = np.diff(lev, n=j, axis=1)[:, 0] if j else lev[:, 0]
        out[j] = d * (math.perm(n, j) / h**j)
    return out


def _derivatives(B: ERBFunction, t: np.ndarray, order: int) -> np.ndarray:
    """B, B', ..., B^(order) at t, always through the general closed forms.

    Work-around: ``ERBFunction._fast_derivs`` (symmetric alpha = beta = 1 sets asked for order <= 2)
    uses the default set's g' = W / D^2 without the factor gamma, so B'' is wrong by the factor gamma for
    gamma != 1 (kernel.bfunctions, reported upstream).  Asking for order >= 3 takes the correct path.
    """
    t = np.asarray(t, dtype=float)
    if not B.is_default and order < 3:
        try:
            return B.derivatives(t, 3)[: order + 1]
        except ValueError:
            pass
    return B.derivatives(t, order)


def _hermite_coefficients(Da: np.ndarray, Db: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Bernstein coefficients (npieces, 2m+2) of the two-point Hermite interpolant.

    Da, Db: (m+1, npieces) values B^(j) at the left / right ends, h the piece widths.
    """
    m = Da.shape[0] - 1
    n = 2 * m + 1
    P = Da.shape[1]
    C = np.empty((P, n + 1))
    for side, D in ((0, Da), (1, Db)):
        sign = 1.0 if side == 0 else -1.0
        fd = np.empty((m + 1, P))  # forward differences Delta^j c_0 of the (reflected) piece
        for j in range(m + 1):
            fd[j] = (sign**j) * D[j] * h**j / math.perm(n, j)
        for j in range(m + 1):
            c = np.zeros(P)
            for i in range(j + 1):
                c = c + comb(j, i) * fd[i]
            if side == 0:
                C[:, j] = c
            else:
                C[:, n - j] = c
    return C


# --------------------------------------------------------------------------------------------------
# the enclosure of |B'''| on subintervals
# --------------------------------------------------------------------------------------------------


def _log_b3_enclosure(B: ERBFunction, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
    """log of an upper bound of sup_[x0, x1] |B'''| (0 < x0 < x1 < 1), see the module doc."""
    gam, mu, a, b = B.params
    p = a + b
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        inside = (x0 <= mu) & (mu <= x1)
        dlo = np.where(inside, 0.0, np.minimum(np.abs(x0 - mu), np.abs(x1 - mu)))
        dhi = np.maximum(np.abs(x0 - mu), np.abs(x1 - mu))
        Khi = gam / (x0**a * (1.0 - x1) ** b)
        Lhi = b / (1.0 - x1) + a / x0
        L1hi = b / (1.0 - x1) ** 2 + a / x0**2

        def apow(k):
            c = 1.0
            for i in range(k):
                c *= p - i
            c = abs(c)
            if c == 0.0:
                return np.zeros_like(x0)
            e = p - k
            if e == 0:
                return np.full_like(x0, c)
            return c * (dhi**e if e > 0 else dlo**e)

        A0, A1, A2 = apow(0), apow(1), apow(2)
        M = A1 + A0 * Lhi
        M1 = A2 + A1 * Lhi + A0 * L1hi
        g1 = Khi * M
        g2 = Khi * (Lhi * M + M1)
        supg = -gam * dlo**p / (x1**a * (1.0 - x0) ** b)
        S = B.scale * (1.0 + 1e-6)
        val = math.log(S) + supg + np.log(g2 + g1 * g1) + math.log(1.001)
    val = np.where(np.isnan(val), np.inf, val)
    return val


def _b3_enclosure(B: ERBFunction, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
    lv = _log_b3_enclosure(B, x0, x1)
    with np.errstate(over="ignore", under="ignore"):
        return np.exp(lv) + 1e-300


# --------------------------------------------------------------------------------------------------
# the proven bound of one piece
# --------------------------------------------------------------------------------------------------


def _piece_bound(B: ERBFunction, a: float, b: float, C: np.ndarray, K: int) -> tuple[float, float]:
    """(bound of sup_[a,b] |B - p|, part of it due to the remainder terms) for one piece."""
    n = C.size - 1
    h = b - a
    uk = np.arange(K + 1) / K
    x = a + h * uk
    x[0], x[-1] = a, b
    x = np.maximum.accumulate(x)
    x0, x1 = x[:-1], x[1:]
    keep = x1 > x0
    x0, x1 = x0[keep], x1[keep]
    delta = (x1 - x0) * (1.0 + 1e-12)
    c = 0.5 * (x0 + x1)
    # B and derivatives
    Bx0, Bx1 = B(x0), B(x1)
    Bc2 = _derivatives(B, c, 2)[2]
    u0 = np.clip((x0 - a) / h, 0.0, 1.0)
    u1 = np.clip((x1 - a) / h, 0.0, 1.0)
    uc = np.clip((c - a) / h, 0.0, 1.0)
    d0 = _all_derivs_vec(C, u0, h)  # p^(j)(x0)
    p1 = _decasteljau_rows(np.tile(C, (u1.size, 1)), u1)
    dc = _all_derivs_vec(C, uc, h) if n >= 2 else None
    M = EVAL_MARGIN
    # absolute rounding error of a float de Casteljau evaluation of p^(j) (|c| <= cmax): the j-th
    # differences of the level-(n-j) points carry <= 2^j * 2 n eps cmax, times n!/(n-j)! / h^j
    cmax = float(np.max(np.abs(C)))
    rnd = np.array([math.perm(n, j) * 2.0**j * 2 * (n + 1) * 1.12e-16 * cmax / h**j for j in range(n + 1)])
    # (A) monotone bound
    Tp = np.zeros_like(x0)
    for j in range(1, n + 1):
        Tp += (np.abs(d0[j]) + rnd[j]) * delta**j / factorial(j)
    Tp *= 1.0 + 1e-12
    bndA = np.maximum(np.abs(Bx0 - d0[0] - Tp), np.abs(Bx1 - d0[0] + Tp)) * (1.0 + 4.5e-16) + M
    # (B) second order bound
    e0 = np.abs(Bx0 - d0[0])
    e1 = np.abs(Bx1 - p1)
    base = np.maximum(e0, e1) * (1.0 + 4.5e-16) + M
    if n >= 2:
        pc2 = dc[2]
        P3 = np.zeros_like(x0)
        for j in range(3, n + 1):
            P3 += (np.abs(dc[j]) + rnd[j]) * (delta / 2.0) ** (j - 3) / factorial(j - 3)
        P3 *= 1.0 + 1e-12
    else:
        pc2 = np.zeros_like(x0)
        P3 = np.zeros_like(x0)
    e2c = np.abs(Bc2 - pc2) + 1e-9 * (np.abs(Bc2) + 1.0) + 1e-12 * np.abs(pc2) + (rnd[2] if n >= 2 else 0.0)
    interior = (x0 > 0.0) & (x1 < 1.0)
    B3 = np.full_like(x0, np.inf)
    if np.any(interior):
        B3[interior] = _b3_enclosure(B, x0[interior], x1[interior])
    rem = delta**2 / 8.0 * (e2c + delta / 2.0 * (B3 + P3))
    bndB = np.where(interior, base + rem, np.inf)
    bnd = np.minimum(bndA, bndB)
    i = int(np.argmax(bnd))
    slack = float(bnd[i] - (np.maximum(e0, e1)[i]))
    return float(bnd[i]), slack


def _proven_bound(B, br, coef, tol, K0=64) -> float:
    """max over pieces of the proven bound; K grows 4x while the remainder part is not small
    (relative to the piece's bound and to the tolerance)."""
    worst = 0.0
    for i in range(len(coef)):
        a, b = float(br[i]), float(br[i + 1])
        K = K0
        while True:
            bnd, slack = _piece_bound(B, a, b, coef[i], K)
            if slack <= 0.01 * bnd or slack <= 0.002 * tol or K >= 4096:
                break
            K *= 4
        worst = max(worst, bnd)
    return worst


# --------------------------------------------------------------------------------------------------
# partition for one degree
# --------------------------------------------------------------------------------------------------

_NS = 33
_US = (1.0 - np.cos(np.pi * np.arange(1, _NS + 1) / (_NS + 1))) / 2.0  # interior sample points


def _build(B, br: np.ndarray, m: int):
    """Hermite pieces on breakpoints br: (coefficients, sampled max error per piece)."""
    D = _derivatives(B, br, m)
    if D.ndim == 1:
        D = D[None]
    h = np.diff(br)
    C = _hermite_coefficients(D[:, :-1], D[:, 1:], h)
    if br[0] == 0.0:
        C[0, : m + 1] = 0.0
    if br[-1] == 1.0:
        C[-1, -(m + 1):] = 1.0
    ts = br[:-1, None] + h[:, None] * _US[None, :]
    n = 2 * m + 1
    from .bezier import bernstein_basis

    Bs = np.asarray(bernstein_basis(n, _US))  # (NS, n+1)
    if Bs.shape != (_NS, n + 1):
        Bs = Bs.T
    pv = C @ Bs.T
    err = np.max(np.abs(B(ts.ravel()).reshape(ts.shape) - pv), axis=1)
    return C, err


def _round_breaks(br: np.ndarray, end: float) -> np.ndarray:
    r = np.round(br / _GRID) * _GRID
    r[0], r[-1] = 0.0, end
    out = [r[0]]
    for v in r[1:]:
        if v > out[-1]:
            out.append(v)
    out[-1] = end
    return np.array(out)


def _equidistribute(br: np.ndarray, err: np.ndarray, n: int, N: int, end: float) -> np.ndarray:
    h = np.diff(br)
    rho = np.maximum(err, 1e-300) ** (1.0 / (n + 1)) / h
    rho = np.maximum(rho, 1e-6 * rho.max())  # keep the map invertible
    cum = np.concatenate([[0.0], np.cumsum(rho * h)])
    targets = np.linspace(0.0, cum[-1], N + 1)
    nb = np.interp(targets, cum, br)
    nb[0], nb[-1] = 0.0, end
    return _round_breaks(nb, end)


def _partition(B, m: int, target: float, end: float, budget: int):
    """Breakpoints on [0, end] with the fewest pieces whose sampled error is <= target (or None)."""
    n = 2 * m + 1
    br = np.linspace(0.0, end, 9)
    br = _round_breaks(br, end)
    C, err = _build(B, br, m)
    N = None
    for _ in range(6):
        h = np.diff(br)
        rho = np.maximum(err, 1e-300) ** (1.0 / (n + 1)) / h
        R = float(np.sum(rho * h))
        N = max(1, int(math.ceil(R / target ** (1.0 / (n + 1)))))
        N = min(N, budget)
        nbr = _equidistribute(br, err, n, N, end)
        if len(nbr) == len(br) and np.array_equal(nbr, br):
            break
        br = nbr
        C, err = _build(B, br, m)
    best = (br, C, err) if err.max() <= target else None
    # go up until the target is met
    tries = 0
    while best is None and tries < 40:
        N = len(br)  # one more piece
        if N > budget:
            return None, (br, C, err)
        nbr = _equidistribute(br, err, n, N, end)
        br = nbr
        C, err = _build(B, br, m)
        if err.max() <= target:
            best = (br, C, err)
        tries += 1
    if best is None:
        return None, (br, C, err)
    # try fewer pieces
    while len(best[0]) - 1 > 1:
        N = len(best[0]) - 2
        nbr = _equidistribute(best[0], best[2], n, N, end)
        C2, err2 = _build(B, nbr, m)
        if err2.max() <= target:
            best = (nbr, C2, err2)
        else:
            break
    return best, best


# --------------------------------------------------------------------------------------------------
# maximally smooth splines (C^(n-1), one knot per breakpoint)
# --------------------------------------------------------------------------------------------------

SPLINE_MAX_HERMITE_PIECES = 4
"""``local_degree`` searches C^(n-1) splines only when the Hermite surrogate has at most this many pieces,
and with at most this many (half-)pieces: beyond, a spline cannot add fewer poles than the Hermite pieces
(each spline breakpoint costs d + 1 poles, and it needs more pieces than 4 Hermite ones)."""
METHOD_SPLINE = ("C^(n-1) spline (Lawson near-minimax least squares on the B-spline poles); bound: "
                 "monotone/taylor2 + B''' enclosure")
_SF = 2  # fit samples per piece and degree


def _spline_fit(B, br: np.ndarray, n: int, S: int, symmetric: bool, iters: int = 12):
    """Degree-n spline on the breakpoints br (simple interior knots: C^(n-1)), poles 0..S exactly 0 and the
    last S + 1 exactly 1 (p(0) = 0, p(1) = 1, flat to order S), the others fitted to B by Lawson-weighted
    least squares; for symmetric B (br symmetric) the poles are tied, P_(M-1-i) = 1 - P_i.  Returns the
    Bezier coefficients (N, n + 1) (``kernel.bspline.bezier_pieces``; end coefficients set exactly, and for
    symmetric B the right half set to the exact mirror 1 - reversed(left)) and the sampled error per piece.
    """
    from scipy.interpolate import BSpline

    from .bezier import bernstein_basis
    from .bspline import bezier_pieces
    from .nurbs import NurbsCurve

    N = len(br) - 1
    M = N + n
    t = np.concatenate([np.zeros(n + 1), br[1:-1], np.ones(n + 1)])
    h = np.diff(br)
    k = _SF * (n + 1)
    u = (1.0 - np.cos(np.pi * np.arange(k + 1) / k)) / 2.0
    x = np.clip((br[:-1, None] + h[:, None] * u[None, :]).ravel(), 0.0, 1.0)
    A = BSpline.design_matrix(x, t, n).toarray()
    y = B(x)
    P = np.zeros(M)
    P[M - S - 1:] = 1.0
    fixed = np.zeros(M, dtype=bool)
    fixed[:S + 1] = True
    fixed[M - S - 1:] = True
    if symmetric:
        if M % 2 == 1 and not fixed[(M - 1) // 2]:
            P[(M - 1) // 2] = 0.5
            fixed[(M - 1) // 2] = True
        free = [i for i in range(M) if not fixed[i] and i < M - 1 - i]
        mirror = [M - 1 - i for i in free]
        cols = A[:, free] - A[:, mirror]
        rhs = y - A @ P - A[:, mirror].sum(axis=1)
    else:
        free = [i for i in range(M) if not fixed[i]]
        mirror = []
        cols = A[:, free]
        rhs = y - A @ P
    if free:
        w = np.ones(x.size)
        for _ in range(iters):
            sw = np.sqrt(w)
            sol = _lstsq(cols * sw[:, None], rhs * sw)
            r = np.abs(cols @ sol - rhs)
            w = w * np.maximum(r, 1e-3 * r.max() + 1e-300)
            w /= w.sum()
        P[free] = sol
        if symmetric:
            P[mirror] = 1.0 - sol
    pieces = bezier_pieces(NurbsCurve(n, br, [n + 1] + [1] * (N - 1) + [n + 1], P[:, None]))
    C = np.array([c[:, 0] for _, c in pieces])
    C[0, : S + 1] = 0.0
    C[-1, -(S + 1):] = 1.0
    if symmetric:
        C[N - N // 2:] = 1.0 - C[: N // 2][::-1, ::-1]
    Bc = np.asarray(bernstein_basis(n, _UC))
    tc = br[:-1, None] + h[:, None] * _UC[None, :]
    err = np.max(np.abs(B(tc.ravel()).reshape(tc.shape) - C @ Bc.T), axis=1)
    return C, err


def _spline_partition(B, n: int, S: int, target: float, symmetric: bool, budget: int):
    """Fewest pieces (equidistributed breakpoints, as ``_partition``) whose C^(n-1) spline fit has sampled
    error <= target: (breakpoints on [0, 1], coefficients, error per piece) or None.  For symmetric B the
    breakpoints of [0, 1/2] are chosen and mirrored (1/2 is a breakpoint)."""
    end = 0.5 if symmetric else 1.0

    def make(half):
        br = np.concatenate([half, (1.0 - half[::-1])[1:]]) if symmetric else half
        C, err = _spline_fit(B, br, n, S, symmetric)
        return half, br, C, err

    def left_err(got):
        return got[3][: len(got[0]) - 1]

    got = make(_round_breaks(np.linspace(0.0, end, 5), end))
    for _ in range(6):
        half, err = got[0], left_err(got)
        R = float(np.sum(np.maximum(err, 1e-300) ** (1.0 / (n + 1))))
        N = min(budget, max(1, int(math.ceil(R / target ** (1.0 / (n + 1))))))
        nb = _equidistribute(half, err, n, N, end)
        if len(nb) == len(half) and np.array_equal(nb, half):
            break
        got = make(nb)
    tries = 0
    while got[3].max() > target:
        N = len(got[0])  # one more piece
        if N > budget or tries >= 30:
            return None
        got = make(_equidistribute(got[0], left_err(got), n, N, end))
        tries += 1
    while len(got[0]) - 1 > 1:
        N = len(got[0]) - 2
        cand = make(_equidistribute(got[0], left_err(got), n, N, end))
        if cand[3].max() > target:
            break
        got = cand
    return got[1], got[2], got[3]


def _spline_candidate(B, n: int, S: int, tol: float, symmetric: bool, budget: int):
    """A proven C^(n-1) spline surrogate of degree n (or None within the budget): the sampled target is
    lowered until the proven bound meets the tolerance, as for the Hermite pieces."""
    target = 0.97 * tol
    for _ in range(5):
        got = _spline_partition(B, n, S, target, symmetric, budget)
        if got is None:
            return None
        br, C, _err = got
        N = len(br) - 1
        if symmetric:
            bnd = _proven_bound(B, br[: N // 2 + 1], C[: N // 2], tol)
        else:
            bnd = _proven_bound(B, br, C, tol)
        if bnd <= tol:
            pieces = [np.array(c) for c in C]
            for pc in pieces:
                pc.setflags(write=False)
            br = np.array(br)
            br.setflags(write=False)
            return Surrogate(breakpoints=br, pieces=pieces, degree=n, continuity=n - 1, flat_order=S,
                             bound=float(bnd), tolerance=float(tol), method=METHOD_SPLINE,
                             symmetric=symmetric, params=tuple(B.params))
        target = target * min(0.7, 0.9 * tol / bnd)
    return None


def conversion_poles(s: "Surrogate", local_degree: int) -> int:
    """Poles the surrogate adds per ERBS knot interval to a conversion with local degree d: degree
    d + n, multiplicity d + n - k at each of its N - 1 breakpoints (C^k) and d + n - S at the ERBS knot."""
    d, n = int(local_degree), s.degree
    k = min(s.continuity, n)
    return (s.n_pieces - 1) * (d + n - k) + (d + n - s.flat_order)


# --------------------------------------------------------------------------------------------------
# public entry point
# --------------------------------------------------------------------------------------------------

_CACHE: dict = {}
#: requests answered by a computation (neither cached nor in the shipped table) and by the table
STATS = {"computed": 0, "table": 0}


# --------------------------------------------------------------------------------------------------
# the shipped table of the default ERB
# --------------------------------------------------------------------------------------------------

_QUARTER = (float.fromhex("0x1.0000000000000p+0"), float.fromhex("0x1.306fe0a31b715p+0"),
            float.fromhex("0x1.6a09e667f3bcdp+0"), float.fromhex("0x1.ae89f995ad3adp+0"))


def quarter_power(k: int) -> float:
    """2^(k/4) as ldexp(2^((k mod 4)/4), k div 4) with the four constants correctly rounded: exact powers of
    2 times one of four floats, the same on every platform (a library ``pow`` may differ by an ulp)."""
    k = int(k)
    return math.ldexp(_QUARTER[k % 4], k // 4)


TABLE_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "erb_default_surrogates.npz")
TABLE_PARAMS = (1.0, 0.5, 1.0, 1.0)
#: tolerances quarter_power(k) of the table: 2^-3 (the converter's cap on tolerance_B) down to the last
#: one above CERT_FLOOR (2^-43 = 1.14e-13)
TABLE_EXPONENTS = range(-172, -11)
_TABLE_FORMAT = 1
_TABLE: dict | None = None
_TABLE_ENABLED = True


def _table_budgets() -> tuple:
    """(max_degree, local_degree) pairs the converter asks for with its default max_degree: the surrogate
    gets min(DEFAULT_MAX_DEGREE - e, SURROGATE_MAX_DEGREE) next to the local degree e (1..8)."""
    from .erbs_to_nurbs import DEFAULT_MAX_DEGREE, SURROGATE_MAX_DEGREE

    return tuple((min(DEFAULT_MAX_DEGREE - e, SURROGATE_MAX_DEGREE), e) for e in range(1, 9))


def _key_row(key) -> tuple:
    _params, tol, md, S, ld = key
    return (float(tol), int(md), int(S), -1 if ld is None else int(ld))


def _load_table() -> dict:
    """{(tol, max_degree, S, local_degree or -1): entry index or ("unreachable", limit)} with the arrays."""
    global _TABLE
    if _TABLE is not None:
        return _TABLE
    _TABLE = {}
    try:
        with np.load(TABLE_FILE, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except OSError:  # not shipped (a partial install): everything is computed on demand
        import warnings

        warnings.warn(f"the precomputed ERB surrogates {TABLE_FILE} are missing: computing them on demand",
                      RuntimeWarning, stacklevel=3)
        return _TABLE
    if int(arrays["format"]) != _TABLE_FORMAT or tuple(arrays["params"]) != TABLE_PARAMS:
        return _TABLE
    for (tol, md, S, ld), entry, limit in zip(arrays["keys"].tolist(), arrays["entry"].tolist(),
                                            arrays["limit"].tolist()):
        _TABLE[(tol, int(md), int(S), int(ld))] = entry if entry >= 0 else ("unreachable", limit)
    _TABLE["_arrays"] = arrays
    _TABLE["_objects"] = {}
    return _TABLE


def _from_table(key, B) -> "Surrogate | None":
    """The stored surrogate of ``key`` (None if not stored); a stored unreachable request raises as the
    computation did."""
    table = _load_table()
    got = table.get(_key_row(key))
    if got is None:
        return None
    if isinstance(got, tuple):
        tol, md = key[1], key[2]
        raise ToleranceUnreachableError(
            f"tolerance {tol:g} is not reachable for {B!r} with max_degree {md} and {MAX_PIECES} pieces; best "
            f"proven bound {got[1]:.3g}", limit=got[1])
    objs = table["_objects"]
    if got not in objs:
        a = table["_arrays"]
        b0, b1 = int(a["br_off"][got]), int(a["br_off"][got + 1])
        c0, c1 = int(a["coef_off"][got]), int(a["coef_off"][got + 1])
        n = int(a["degree"][got])
        br = np.array(a["breakpoints"][b0:b1])
        coef = np.array(a["coefs"][c0:c1]).reshape(b1 - b0 - 1, n + 1)
        br.setflags(write=False)
        coef.setflags(write=False)
        objs[got] = Surrogate(breakpoints=br, pieces=list(coef), degree=n, continuity=int(a["continuity"][got]),
                              flat_order=int(a["flat_order"][got]), bound=float(a["bound"][got]),
                              tolerance=float(a["tolerance"][got]), method=str(a["methods"][a["method"][got]]),
                              symmetric=bool(a["symmetric"][got]), params=TABLE_PARAMS, origin="table")
    return objs[got]


def build_table(path: str = TABLE_FILE, exponents=TABLE_EXPONENTS, budgets=None, progress: bool = True) -> dict:
    """Compute every surrogate of the table from scratch (the shipped table off) and write ``path`` (npz,
    float64): for each tolerance quarter_power(k), k in ``exponents``, and (max_degree, local_degree) in
    ``budgets`` (default ``_table_budgets()``) the result of ``erb_surrogate`` with the default flat order,
    plus the plain surrogates computed on the way; unreachable requests with their limit.  Returns a
    summary.  Deterministic: the same code and inputs give the same floats."""
    global _TABLE_ENABLED
    import time

    budgets = _table_budgets() if budgets is None else tuple(budgets)
    B = ERBFunction(*TABLE_PARAMS)
    was = _TABLE_ENABLED
    _TABLE_ENABLED = False
    _CACHE.clear()
    failures: dict = {}
    t0 = time.perf_counter()
    try:
        for md, ld in budgets:
            S = min(2, (md - 1) // 2)
            for k in exponents:
                tol = quarter_power(k)
                try:
                    erb_surrogate(B, tol, md, local_degree=ld)
                except ToleranceUnreachableError as exc:
                    for key in ((TABLE_PARAMS, tol, md, S, ld), (TABLE_PARAMS, tol, md, S, None)):
                        failures[_key_row(key)] = float(exc.limit)
            if progress:
                print(f"budget (max_degree {md}, local degree {ld}) done, {time.perf_counter() - t0:.0f} s",
                      flush=True)
    finally:
        _TABLE_ENABLED = was
    objs, rows, entry = [], [], []
    index: dict = {}
    for key, sur in _CACHE.items():
        if key[0] != TABLE_PARAMS:
            continue
        if id(sur) not in index:
            index[id(sur)] = len(objs)
            objs.append(sur)
        rows.append(_key_row(key))
        entry.append(index[id(sur)])
    limits = [math.nan] * len(rows)
    for row, lim in failures.items():
        rows.append(row)
        entry.append(-1)
        limits.append(lim)
    methods = sorted({s.method for s in objs})
    br_off = np.concatenate([[0], np.cumsum([len(s.breakpoints) for s in objs])]).astype(np.int64)
    arrays = dict(
        format=np.array(_TABLE_FORMAT), params=np.array(TABLE_PARAMS),
        exponents=np.array(list(exponents)), budgets=np.array(budgets, dtype=np.int64),
        keys=np.array(rows, dtype=float).reshape(-1, 4), entry=np.array(entry, dtype=np.int64),
        limit=np.array(limits, dtype=float),
        degree=np.array([s.degree for s in objs], dtype=np.int64),
        continuity=np.array([s.continuity for s in objs], dtype=np.int64),
        flat_order=np.array([s.flat_order for s in objs], dtype=np.int64),
        bound=np.array([s.bound for s in objs], dtype=float),
        tolerance=np.array([s.tolerance for s in objs], dtype=float),
        symmetric=np.array([s.symmetric for s in objs], dtype=bool),
        methods=np.array(methods), method=np.array([methods.index(s.method) for s in objs], dtype=np.int64),
        br_off=br_off,
        coef_off=np.concatenate([[0], np.cumsum([s.coefficients.size for s in objs])]).astype(np.int64),
        breakpoints=np.concatenate([np.asarray(s.breakpoints, dtype=float) for s in objs]),
        coefs=np.concatenate([np.asarray(s.coefficients, dtype=float).ravel() for s in objs]),
    )
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    np.savez_compressed(path, **arrays)
    global _TABLE
    _TABLE = None
    return dict(path=path, surrogates=len(objs), keys=len(rows), unreachable=len(failures),
                seconds=time.perf_counter() - t0)


def _usable_order(B: BFunction, m: int) -> bool:
    try:
        _derivatives(B, np.array([0.5]), max(m, 2))
        return True
    except ValueError:
        return False


def _assemble(B, symmetric, br, C, m, S, bound, tol, method):
    if symmetric:
        left_br = br
        right_br = (1.0 - left_br[::-1])[1:]
        full_br = np.concatenate([left_br, right_br])
        right = [1.0 - c[::-1] for c in C[::-1]]
        pieces = [np.array(c) for c in C] + right
    else:
        full_br = br
        pieces = [np.array(c) for c in C]
    for pc in pieces:
        pc.setflags(write=False)
    full_br.setflags(write=False)
    return Surrogate(breakpoints=full_br, pieces=pieces, degree=2 * m + 1, continuity=m, flat_order=S,
                     bound=float(bound), tolerance=float(tol), method=method, symmetric=symmetric,
                     params=tuple(B.params))


METHOD_SINGLE = "single polynomial (Lawson near-minimax); bound: monotone/taylor2 + B''' enclosure"


def _single_piece(B, n: int, S: int, symmetric: bool, iters: int = 20) -> np.ndarray:
    """Bernstein coefficients of one polynomial of degree n on [0, 1] near-minimax to B, with the first
    and last S + 1 coefficients exactly 0 and 1 (flat to order S, p(0) = 0, p(1) = 1) and, for symmetric
    B, c_i + c_(n-i) = 1 (p(1 - t) = 1 - p(t)).  Lawson's iteratively reweighted least squares on
    Chebyshev samples.  With n = 2S + 1 this is the Beta B-function of order S."""
    from .bezier import bernstein_basis

    K = 12 * (n + 1)
    t = (1.0 - np.cos(np.pi * (np.arange(K) + 0.5) / K)) / 2.0
    A = bernstein_basis(n, t)
    fixed = np.zeros(n + 1)
    fixed[n - S:] = 1.0
    if symmetric:
        free = list(range(S + 1, (n + 1) // 2))
        cols = np.stack([A[:, i] - A[:, n - i] for i in free], axis=1) if free else np.zeros((K, 0))
        rhs = B(t) - A @ fixed - sum((A[:, n - i] for i in free), np.zeros(K))
    else:
        free = list(range(S + 1, n - S))
        cols = A[:, free]
        rhs = B(t) - A @ fixed
    coef = fixed.copy()
    if free:
        w = np.ones(K)
        for _ in range(iters):
            sw = np.sqrt(w)
            x, *_ = np.linalg.lstsq(cols * sw[:, None], rhs * sw, rcond=None)
            r = np.abs(cols @ x - rhs)
            w = w * (r + 1e-300)
            w /= w.sum()
        coef[free] = x
        if symmetric:
            coef[[n - i for i in free]] = 1.0 - x
    return coef


def erb_surrogate(bfunction: BFunction, tolerance: float, max_degree: int = 9,
                  flat_order: int | None = None, local_degree: int | None = None) -> Surrogate:
    """A piecewise polynomial p with a proven ``sup_[0,1] |B - p| <= bound <= tolerance`` (module doc).

    ``local_degree`` d (the conversion's local degree): also try maximally smooth C^(n-1) splines of the
    highest degrees and return the candidate with the fewest poles per ERBS knot interval in the
    conversion (``conversion_poles``); without it, the fewest pieces x degree (Hermite pieces only).

    Raises ``ValueError`` for a non-positive / NaN tolerance or impossible degree / flat order, and
    :class:`ToleranceUnreachableError` (``limit`` = best proven bound) when ``max_degree`` and the budget
    of :data:`MAX_PIECES` pieces cannot meet the tolerance.
    """
    try:
        tol = float(tolerance)
    except (TypeError, ValueError):
        raise ValueError(f"tolerance must be a positive number, got {tolerance!r}") from None
    if not (tol > 0.0) or not math.isfinite(tol):
        raise ValueError(f"tolerance must be a positive finite number, got {tolerance!r}")
    if isinstance(max_degree, bool) or int(max_degree) != max_degree or max_degree < 1:
        raise ValueError(f"max_degree must be a positive integer, got {max_degree!r}")
    max_degree = int(max_degree)
    if max_degree > 25:
        raise ValueError(f"max_degree must be <= 25 (OCC's limit), got {max_degree}")
    if not isinstance(bfunction, ERBFunction):
        raise ValueError(f"erb_surrogate needs an ERBFunction, got {bfunction!r}")
    if flat_order is None:
        S = min(2, (max_degree - 1) // 2)
    else:
        if isinstance(flat_order, bool) or int(flat_order) != flat_order or flat_order < 0:
            raise ValueError(f"flat_order must be a non-negative integer, got {flat_order!r}")
        S = int(flat_order)
    if 2 * S + 1 > max_degree:
        raise ValueError(f"flat order {S} needs degree {2 * S + 1} > max_degree {max_degree}")
    B = bfunction
    if B.method != "table":
        B = ERBFunction(*B.params)
    if local_degree is not None:
        if isinstance(local_degree, bool) or int(local_degree) != local_degree or local_degree < 0:
            raise ValueError(f"local_degree must be a non-negative integer, got {local_degree!r}")
        local_degree = int(local_degree)
    key = (tuple(B.params), tol, max_degree, S, local_degree)
    if key in _CACHE:
        return _CACHE[key]
    if _TABLE_ENABLED and key[0] == TABLE_PARAMS:
        got = _from_table(key, B)
        if got is not None:
            STATS["table"] += 1
            _CACHE[key] = got
            return got
    STATS["computed"] += 1
    if local_degree is not None:
        base = erb_surrogate(B, tol, max_degree, S)
        best = base
        if 1 < base.n_pieces <= SPLINE_MAX_HERMITE_PIECES and max_degree >= 2 * S + 1:
            # C^(n-1) splines need ~3.5x the pieces of C^3 septic Hermite pieces on the ERB (its high
            # derivatives vary too fast for one polynomial space across many pieces): they win only
            # where the Hermite surrogate has a few pieces, with the highest degree
            symmetric = bool(B.symmetric)
            budget = MAX_PIECES // 2 if symmetric else MAX_PIECES
            for n in (max_degree,):
                cand = _spline_candidate(B, n, S, tol, symmetric, min(budget, SPLINE_MAX_HERMITE_PIECES))
                if cand is not None and ((conversion_poles(cand, local_degree), cand.n_pieces)
                                         < (conversion_poles(best, local_degree), best.n_pieces)):
                    best = cand
        _CACHE[key] = best
        return best

    if tol < CERT_FLOOR:
        # below the rounding floor of the certificate (bounds carry EVAL_MARGIN = 2e-14): report the
        # bound reached at the floor as the limit
        try:
            lim = erb_surrogate(B, CERT_FLOOR, max_degree, S).bound
        except ToleranceUnreachableError as exc:
            lim = exc.limit
        raise ToleranceUnreachableError(
            f"tolerance {tol:g} is below what can be certified for {B!r} with max_degree {max_degree} "
            f"(floor {CERT_FLOOR:g}); best proven bound {lim:.3g}", limit=lim)
    symmetric = bool(B.symmetric)
    end = 0.5 if symmetric else 1.0
    budget = MAX_PIECES // 2 if symmetric else MAX_PIECES
    cands = [m for m in range(S, (max_degree - 1) // 2 + 1) if _usable_order(B, m)]
    if not cands:
        raise ValueError(f"no usable degree for {B!r} with flat order {S} and max_degree {max_degree}")
    best = None
    best_limit = math.inf
    # one polynomial on [0, 1] (no interior breakpoints) where it is enough: the cheapest surrogate by far
    # when the conversion leaves B a loose tolerance (a smooth ERBS has small neighbour differences)
    for m in sorted(cands):
        n = 2 * m + 1
        coef = _single_piece(B, n, S, symmetric)
        bnd = _proven_bound(B, np.array([0.0, 1.0]), [coef], tol)
        if bnd <= tol:
            coef.setflags(write=False)
            brs = np.array([0.0, 1.0])
            brs.setflags(write=False)
            best = ((n, 1), Surrogate(breakpoints=brs, pieces=[coef], degree=n, continuity=n, flat_order=S,
                                      bound=float(bnd), tolerance=tol, method=METHOD_SINGLE,
                                      symmetric=False, params=tuple(B.params)))
            break
        best_limit = min(best_limit, bnd)
    for m in sorted(cands, reverse=True):  # high degrees first: fewer pieces, then prune the others
        if best is not None and best[0][1] == 1:
            break  # a single piece beats any partition
        n = 2 * m + 1
        target = 0.97 * tol
        for _ in range(5):
            got, last = _partition(B, m, target, end, budget)
            got_method = METHOD
            if got is not None and best is not None:
                # the least-squares fit saves at most ~25 % of the Hermite pieces: skip hopeless degrees
                if math.floor(0.6 * (len(got[0]) - 1)) * (2 if symmetric else 1) * n > best[0][0]:
                    break
            if got is None:
                br, C, _err = last
                bnd = _proven_bound(B, br, C, tol)
                best_limit = min(best_limit, bnd)
                # the least-squares fit on the full budget may still reach the tolerance
                brl = _equidistribute(br, _err, n, budget, end)
                Cl, el = _lsq_fit(B, brl, m, symmetric)
                if el.max() > target:
                    best_limit = min(best_limit, _proven_bound(B, brl, Cl, tol))
                    break
                got, got_method = (brl, Cl, el), METHOD_LSQ
            br, C, err = got
            # Hermite interpolation meets the target; try fewer pieces with the least-squares fit
            options = []
            lsq = None
            N = len(br) - 1
            dens = (br, err)
            Cl, el = _lsq_fit(B, br, m, symmetric)  # same breakpoints: gives a least-squares error density
            if el.max() <= target:
                lsq = (br, Cl, el)
            while N > 1:
                found = None
                # N - 1 pieces, else N - 2 (the sampled error is not monotone in the piece count)
                for NN in (N - 1, N - 2):
                    if NN < 1:
                        break
                    for src in ((dens[0], dens[1]),) + (((lsq[0], lsq[2]),) if lsq is not None else ()):
                        nb = _equidistribute(src[0], src[1], n, NN, end)
                        Cl, el = _lsq_fit(B, nb, m, symmetric)
                        if el.max() <= target:
                            found = (nb, Cl, el)
                            break
                    if found is not None:
                        break
                if found is None:
                    break
                lsq = found
                N = len(found[0]) - 1
            if lsq is not None:
                options.append((lsq[0], lsq[1], METHOD_LSQ))
            options.append((br, C, got_method))
            done = False
            for obr, oC, meth in options:
                bnd = _proven_bound(B, obr, oC, tol)
                if bnd <= tol:
                    npieces = (len(obr) - 1) * (2 if symmetric else 1)
                    cost = (npieces * n, npieces)
                    if best is None or cost < best[0]:
                        best = (cost, _assemble(B, symmetric, obr, oC, m, S, bnd, tol, meth))
                    done = True
                    break
                best_limit = min(best_limit, bnd)
            if done:
                break
            target = target * min(0.7, 0.9 * tol / bnd)
    if best is None:
        raise ToleranceUnreachableError(
            f"tolerance {tol:g} is not reachable for {B!r} with max_degree {max_degree} and "
            f"{MAX_PIECES} pieces; best proven bound {best_limit:.3g}", limit=best_limit)
    _CACHE[key] = best[1]
    return best[1]


# --------------------------------------------------------------------------------------------------
# least-squares (near-minimax) fit in the Hermite-data space
# --------------------------------------------------------------------------------------------------

_KF = 16
_UF = (1.0 - np.cos(np.pi * np.arange(_KF + 1) / _KF)) / 2.0  # fit samples per piece (ends included)
_KC = 64
_UC = np.linspace(0.0, 1.0, _KC + 1)[1:-1]  # check samples per piece


def _hermite_maps(m: int, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P, n+1, m+1) matrices mapping the left / right derivative data to Bernstein coefficients."""
    n = 2 * m + 1
    P = h.size
    La = np.zeros((P, n + 1, m + 1))
    Ra = np.zeros((P, n + 1, m + 1))
    for jp in range(m + 1):
        for i in range(jp + 1):
            f = comb(jp, i) * h**i / math.perm(n, i)
            La[:, jp, i] = f
            Ra[:, n - jp, i] = f * (-1.0) ** i
    return La, Ra


def _lstsq(A: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least squares by Householder QR (much faster than numpy's SVD-based lstsq here)."""
    from scipy.linalg import qr, solve_triangular

    Q, R = qr(A, mode="economic", check_finite=False)
    d = np.abs(np.diag(R))
    ok = d > 1e-14 * d.max()
    if not np.all(ok):
        from scipy.linalg import lstsq

        return lstsq(A, y, lapack_driver="gelsy", check_finite=False)[0]
    return solve_triangular(R, Q.T @ y, check_finite=False)


def _lsq_fit(B, br: np.ndarray, m: int, symmetric: bool, iters: int = 10):
    """C^m piecewise polynomial of degree 2m+1 on br with free derivative data at the interior
    breakpoints, fitted to B by Lawson-weighted least squares (approximately minimax).

    End data are fixed: zeros at 0 (value and m derivatives); at the right end 1 (value 1, derivatives
    0) or, on the left half of a symmetric set, value 1/2 and zero even derivatives at 1/2 (odd ones
    free), so that the mirrored surrogate is C^m at 1/2.  Returns (coefficients, sampled max error).
    """
    from scipy.linalg import solveh_banded

    from .bezier import bernstein_basis

    n = 2 * m + 1
    N = len(br) - 1
    q = m + 1
    h = np.diff(br)
    La, Ra = _hermite_maps(m, h)
    Bu = np.asarray(bernstein_basis(n, _UF))
    ts = br[:-1, None] + h[:, None] * _UF[None, :]
    ts[:, 0], ts[:, -1] = br[:-1], br[1:]
    y = B(ts.ravel()).reshape(ts.shape)  # (N, KF+1)
    Ak = np.einsum("si,pij->psj", Bu, np.concatenate([La, Ra], axis=2))  # (N, KF+1, 2q)
    # global data vector: breakpoint k, order j -> k*q + j; fixed entries at 0 and at the right end
    nv = (N + 1) * q
    fixed = np.zeros(nv, dtype=bool)
    xv = np.zeros(nv)
    fixed[:q] = True
    fixed[N * q] = True
    xv[N * q] = 0.5 if symmetric else 1.0
    for j in range(1, q):
        if not symmetric or j % 2 == 0:
            fixed[N * q + j] = True
    free = ~fixed
    w = np.ones_like(y)
    for _ in range(iters):
        G = np.zeros((nv, nv))
        r = np.zeros(nv)
        Gk = np.einsum("psi,ps,psj->pij", Ak, w, Ak)
        rk = np.einsum("psi,ps,ps->pi", Ak, w, y)
        for k in range(N):
            sl = slice(k * q, k * q + 2 * q)
            G[sl, sl] += Gk[k]
            r[sl] += rk[k]
        Gff = G[np.ix_(free, free)]
        bf = r[free] - G[np.ix_(free, fixed)] @ xv[fixed]
        if Gff.size:
            dsc = 1.0 / np.sqrt(np.maximum(np.diag(Gff), 1e-300))
            M = Gff * dsc[:, None] * dsc[None, :]
            try:
                u = 2 * q - 1
                nf = M.shape[0]
                ab = np.zeros((u + 1, nf))
                for dgl in range(u + 1):  # upper banded storage: ab[u - d, j] = M[j - d, j]
                    ab[u - dgl, dgl:] = np.diagonal(M, dgl)
                sol = solveh_banded(ab, bf * dsc, check_finite=False) * dsc
            except np.linalg.LinAlgError:
                sol = np.linalg.lstsq(M, bf * dsc, rcond=None)[0] * dsc
            xv[free] = sol
        X = np.stack([xv[k * q: k * q + 2 * q] for k in range(N)])  # (N, 2q)
        res = np.abs(np.einsum("psj,pj->ps", Ak, X) - y)
        w = w * np.maximum(res, 1e-3 * res.max() + 1e-300)
        w /= w.sum()
    D = xv.reshape(N + 1, q)
    C = np.einsum("pij,pj->pi", La, D[:-1]) + np.einsum("pij,pj->pi", Ra, D[1:])
    C[0, : m + 1] = 0.0
    if not symmetric:
        C[-1, -(m + 1):] = 1.0
    else:
        C[-1, -1] = 0.5
    Bc = np.asarray(bernstein_basis(n, _UC))
    tc = br[:-1, None] + h[:, None] * _UC[None, :]
    err = np.max(np.abs(B(tc.ravel()).reshape(tc.shape) - C @ Bc.T), axis=1)
    return C, err


if __name__ == "__main__":  # python -m kernel.erb_surrogate --build-table [PATH]
    import sys

    if len(sys.argv) < 2 or sys.argv[1] != "--build-table":
        sys.exit("usage: python -m kernel.erb_surrogate --build-table [PATH]")
    from kernel.erb_surrogate import TABLE_FILE as _default_path, build_table as _build_table

    print(_build_table(sys.argv[2] if len(sys.argv) > 2 else _default_path))
