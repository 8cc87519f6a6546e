"""B-functions: the blending functions of ERBS (Lakså, *Blending technics*, ch. 6 and appendix A).

A B-function is a map B: [0, 1] -> [0, 1] with B(0) = 0, B(1) = 1 and B' >= 0 (Def. 6.1).  An ERBS
blends two local curves on a knot interval by ``c = L + B(w) (R - L)``, so everything the ERBS code
needs from a B-function is its value and derivatives on [0, 1]; this module gives them for

* :class:`BetaFunction` (polynomial, §6.3): ``B(t) = sum_{j=S+1}^{2S+1} C(2S+1, j) t^j (1-t)^(2S+1-j)``,
  Bernstein coefficients ``(0^{S+1}, 1^{S+1})`` in degree 2S+1, flat to order S at both ends;
* :class:`RationalBFunction` (§6.4): ``B(t) = t^(s+1) / (t^(s+1) + (1-t)^(s+1))``, flat to order s;
* :class:`ERBFunction` (expo-rational, §6.6, Thm 6.7): ``B(t) = S * int_0^t phi``,
  ``phi(s) = exp(-gamma |s - mu|^(alpha+beta) / (s^alpha (1-s)^beta))``, ``S = 1 / int_0^1 phi``,
  flat to every order at both ends.

Every B-function is called as ``B(t, nu=0)`` on a float or a numpy array (same shape out; a float in
gives a float out) with ``t`` in [0, 1]; ``B.derivatives(t, order)`` returns B, B', ..., B^(order)
stacked along a new first axis.  JSON forms follow JOBS.md "B-functions".

ERB evaluation (book appendix A, improved)
------------------------------------------
Derivatives use closed forms ``B^(j) = S phi f_j`` with ``f_1 = 1``, ``f_{j+1} = f_j' + f_j g'`` and
``g = log phi`` (§6.6.4).  For ``alpha = beta = 1`` the exponent is evaluated in the partial-fraction
form ``g = -gamma (mu^2/t + (1-mu)^2/(1-t) - 1)`` (for the default set ``g = 1 - 1/(4t) - 1/(4(1-t))``,
the book's ``exp(1 - 1/(4t(1-t)))``) with a compensated sum, because phi has condition number |g|
(up to 708) with respect to t near the ends.  For the default set f_j is ``N_j(W) / D^(2(j-1))`` with
``W = 1 - 2t``, ``D = 2t(1-t)``; the numerators N_j are generated here exactly (rational arithmetic) from
the recursion, and agree with the book's (6.38)/(7.50) (the printed f_2..f_7 are right; its g'' and g'''
have sign errors, see the digest).  For other parameter sets derivatives up to order 3 use forms that
are finite at t = mu (the analogue of the book's (A.3)/(A.4)).

The value B is tabulated (book A.4, made consistent): on each side of mu,
``B(t) = S phi(t) R(t)`` with ``R(t) = int_0^t phi / phi(t)`` (mirrored for t > mu:
``B = 1 - S phi(t) R~(1-t)``).  R is smooth up to the end points (``R ~ t^2 / (gamma mu^2)`` at 0), so
a per-cell polynomial interpolant of R gives B with *relative* accuracy even where B ~ 1e-300, and B'
comes from the closed form, not from the table.  The cells share their end values exactly (B is
continuous across cells), B(mu) is the same from both sides, and for symmetric parameter sets
(mu = 1/2, alpha = beta) the evaluation is done on min(t, 1-t) so that ``B(1-t) == 1 - B(t)`` in floating
point whenever 1-t is exact.  Underflow (book A.1, Alg. 8): where phi is subnormal, B' ... B^(k) are
exactly 0 and B is exactly 0 (t < mu) or 1 (t > mu); for the default set that is t < 3.525365489384924e-4
or t > 1 - 3.525365489384924e-4.
"""

from __future__ import annotations

import math
import sys
from abc import ABC, abstractmethod
from fractions import Fraction
from functools import lru_cache
from math import comb
from typing import Any

import numpy as np

__all__ = [
    "BFunction",
    "BetaFunction",
    "RationalBFunction",
    "ERBFunction",
    "bfunction_from_json",
    "DEFAULT_ERB_SCALE",
    "DEFAULT_ERB_UNDERFLOW",
]

#: S_d = 1 / int_0^1 exp(-(s - 1/2)^2 / (s (1 - s))) ds (Thm 6.6), correctly rounded.
DEFAULT_ERB_SCALE = 1.6571376797382103
#: Below this t (and above 1 - it) the default phi is subnormal (book A.1): B = 0 (1), B^(k) = 0.
DEFAULT_ERB_UNDERFLOW = 3.525365489384924e-4

_TINY = sys.float_info.min


# --------------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------------


def _check_order(order: Any, name: str = "order") -> int:
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)):
        if isinstance(order, (float, np.floating)) and math.isfinite(order) and float(order).is_integer():
            order = int(order)
        else:
            raise ValueError(f"{name} must be a non-negative integer, got {order!r}")
    order = int(order)
    if order < 0:
        raise ValueError(f"{name} must be a non-negative integer, got {order}")
    return order


def _check_param(value: Any, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def _as_t(t: Any) -> tuple[np.ndarray, bool]:
    """t as a float array (and whether the input was a scalar); ValueError outside [0, 1] or NaN."""
    scalar = np.ndim(t) == 0
    try:
        arr = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"t must be numbers in [0, 1], got {t!r}") from None
    if arr.size and not (np.all(arr >= 0.0) and np.all(arr <= 1.0)):
        bad = arr[~((arr >= 0.0) & (arr <= 1.0))].ravel()[0]
        raise ValueError(f"t must lie in the range [0, 1] (NaN not allowed), got {bad!r}")
    return arr, scalar


def _out(arr: np.ndarray, scalar: bool):
    return float(arr) if scalar else arr


# --------------------------------------------------------------------------------------------------
# base class
# --------------------------------------------------------------------------------------------------


class BFunction(ABC):
    """Abstract B-function B: [0, 1] -> [0, 1], B(0) = 0, B(1) = 1, B' >= 0 (Lakså Def. 6.1).

    Attributes
    ----------
    max_order : int or None
        Largest derivative order ``nu`` supported (None: any).
    flat_order : int or float
        S such that B^(k)(0) = B^(k)(1) = 0 for 1 <= k <= S (``math.inf`` for the ERB), Def. 6.2.
    is_polynomial, is_rational : bool
        Whether B is a polynomial / a rational function (exact NURBS conversion is possible).
    symmetric : bool
        Whether B(1 - t) = 1 - B(t).
    """

    max_order: int | None = None
    flat_order: float = 0
    is_polynomial: bool = False
    is_rational: bool = False
    symmetric: bool = True

    def __call__(self, t, nu: int = 0):
        """B^(nu)(t) for t (float or array) in [0, 1]; same shape as t, a float for a float."""
        nu = _check_order(nu, "nu")
        self._check_nu(nu)
        arr, scalar = _as_t(t)
        return _out(self._derivs(arr, nu)[nu], scalar)

    def derivatives(self, t, order: int) -> np.ndarray:
        """Array of shape ``(order + 1,) + shape(t)``: B(t), B'(t), ..., B^(order)(t)."""
        order = _check_order(order, "order")
        self._check_nu(order)
        arr, _ = _as_t(t)
        return np.stack(self._derivs(arr, order))

    def _check_nu(self, nu: int) -> None:
        if self.max_order is not None and nu > self.max_order:
            raise ValueError(f"derivative order {nu} exceeds max_order {self.max_order} of {self!r}")

    @abstractmethod
    def _derivs(self, t: np.ndarray, order: int) -> list[np.ndarray]:
        """[B, B', ..., B^(order)] at the validated array t."""

    @abstractmethod
    def to_json(self) -> dict:
        """The JOBS.md "B-functions" dict."""

    def __eq__(self, other):
        return type(other) is type(self) and other.to_json() == self.to_json()

    def __hash__(self):
        return hash(tuple(sorted(self.to_json().items())))


# --------------------------------------------------------------------------------------------------
# polynomial: Beta B-functions
# --------------------------------------------------------------------------------------------------


def _pow_derivs(x: np.ndarray, n: int, order: int, sign: float) -> list[np.ndarray]:
    """d^k/dt^k of x^n for k = 0..order where x = t (sign +1) or x = 1 - t (sign -1)."""
    out = []
    for k in range(order + 1):
        if k > n:
            out.append(np.zeros_like(x))
        else:
            c = math.perm(n, k) * (sign**k)
            out.append(c * x ** (n - k))
    return out


class _OrderedBFunction(BFunction):
    """A polynomial or rational B-function of an integer order S, flat to order S at both ends."""

    __slots__ = ("order",)

    def __init__(self, order: int):
        self.order = _check_order(order, "order")

    @property
    def flat_order(self) -> int:  # type: ignore[override]
        return self.order


class BetaFunction(_OrderedBFunction):
    """Polynomial (Beta) B-function of order S (Lakså §6.3, JOBS.md kind ``beta``).

    .. math:: B_S(t) = \\sum_{j=S+1}^{2S+1} \\binom{2S+1}{j} t^j (1-t)^{2S+1-j},
              \\qquad B_S'(t) = K\\, t^S (1-t)^S,\\quad K = \\frac{(2S+1)!}{S!^2}.

    Degree 2S+1, Bernstein coefficients (0^{S+1}, 1^{S+1}), flat to order S at both ends, symmetric.
    B_1 = 3t^2 - 2t^3, B_2 = 10t^3 - 15t^4 + 6t^5.  Any derivative order (zero above degree 2S+1).
    Derivatives of order k >= 1 are ``K d^{k-1}[t^S (1-t)^S]`` by Leibniz's rule; the value is the
    Bernstein sum over the smaller tail (B(t) for t <= 1/2, 1 - B(1 - t) above), which keeps
    relative accuracy near 0 and absolute accuracy near 1.
    """

    __slots__ = ()
    max_order = None
    is_polynomial = True
    is_rational = True
    symmetric = True


    @property
    def degree(self) -> int:
        return 2 * self.order + 1

    def bernstein_coefficients(self) -> np.ndarray:
        """Bernstein coefficients of B in degree 2S+1: S+1 zeros then S+1 ones."""
        S = self.order
        return np.concatenate([np.zeros(S + 1), np.ones(S + 1)])

    def _tail(self, t: np.ndarray) -> np.ndarray:
        # sum_{j=S+1}^{n} C(n, j) t^j (1-t)^(n-j), n = 2S+1, for t <= 1/2 (all terms positive)
        S, n = self.order, self.degree
        u = 1.0 - t
        acc = np.zeros_like(t)
        for j in range(S + 1, n + 1):
            acc = acc + comb(n, j) * t**j * u ** (n - j)
        return acc

    def _derivs(self, t, order):
        S, n = self.order, self.degree
        lower = t <= 0.5
        tt = np.where(lower, t, 1.0 - t)
        tail = self._tail(tt)
        out = [np.where(lower, tail, 1.0 - tail)]
        if order >= 1:
            K = math.factorial(n) / math.factorial(S) ** 2
            a = _pow_derivs(t, S, order - 1, 1.0)
            b = _pow_derivs(1.0 - t, S, order - 1, -1.0)
            for k in range(order):  # derivative k of t^S (1-t)^S -> B^(k+1)
                acc = np.zeros_like(t)
                for i in range(k + 1):
                    acc = acc + comb(k, i) * a[i] * b[k - i]
                out.append(K * acc)
        return out

    def to_json(self) -> dict:
        return {"kind": "beta", "order": self.order}

    def __repr__(self):
        return f"BetaFunction({self.order})"


# --------------------------------------------------------------------------------------------------
# rational B-functions
# --------------------------------------------------------------------------------------------------


class RationalBFunction(_OrderedBFunction):
    """Rational B-function of order s (Lakså §6.4 with a = b = s, JOBS.md kind ``rational``).

    .. math:: B_s(t) = \\frac{t^{s+1}}{t^{s+1} + (1-t)^{s+1}},\\qquad
              B_s'(t) = \\frac{(s+1)\\, t^s (1-t)^s}{(t^{s+1} + (1-t)^{s+1})^2}.

    Flat to order s at both ends, symmetric.  Derivatives of any order by the quotient rule
    ``B^(k) = (N^(k) - sum_{i=1}^{k} C(k, i) D^(i) B^(k-i)) / D`` with N = t^(s+1), D = t^(s+1) + (1-t)^(s+1)
    (D >= 2^-s, so the recursion is well conditioned for moderate k).
    """

    __slots__ = ()
    max_order = None
    is_polynomial = False
    is_rational = True
    symmetric = True


    def numerator_denominator_bernstein(self, degree: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Bernstein coefficients (numerator, denominator) of N = t^(s+1), D = t^(s+1) + (1-t)^(s+1).

        In the native degree s+1 they are (0, ..., 0, 1) and (1, 0, ..., 0, 1).  With ``degree``
        (>= s+1) both are degree-elevated exactly: t^n = sum_i C(i, n)/C(m, n) b_i^m and
        (1-t)^n = sum_i C(m-i, n)/C(m, n) b_i^m.  The denominator's coefficients are all positive only
        for degree >= 2s+1 (digest §5), which is what a NURBS weight vector needs.
        """
        n = self.order + 1
        m = n if degree is None else _check_order(degree, "degree")
        if m < n:
            raise ValueError(f"degree must be at least s+1 = {n}, got {m}")
        num = np.array([comb(i, n) / comb(m, n) for i in range(m + 1)])
        den = num + np.array([comb(m - i, n) / comb(m, n) for i in range(m + 1)])
        return num, den

    def _derivs(self, t, order):
        n = self.order + 1
        N = _pow_derivs(t, n, order, 1.0)
        M = _pow_derivs(1.0 - t, n, order, -1.0)
        D = [a + b for a, b in zip(N, M)]
        out = []
        for k in range(order + 1):
            acc = N[k].copy()
            for i in range(1, k + 1):
                acc = acc - comb(k, i) * D[i] * out[k - i]
            out.append(acc / D[0])
        # value: evaluate on the smaller side so that B(1 - t) = 1 - B(t) and B near 1 is accurate
        lower = t <= 0.5
        tt = np.where(lower, t, 1.0 - t)
        a, b = tt**n, (1.0 - tt) ** n
        v = a / (a + b)
        out[0] = np.where(lower, v, 1.0 - v)
        return out

    def to_json(self) -> dict:
        return {"kind": "rational", "order": self.order}

    def __repr__(self):
        return f"RationalBFunction({self.order})"


# --------------------------------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------------------------------


def bfunction_from_json(d: dict) -> BFunction:
    """The B-function of a JOBS.md dict (``{"kind": "erb", ...}``, ``beta``, ``rational``)."""
    if not isinstance(d, dict) or "kind" not in d:
        raise ValueError(f"bfunction must be a dict with a 'kind', got {d!r}")
    kind = d["kind"]
    extra = set(d) - {"kind", "gamma", "mu", "alpha", "beta", "order"}
    if extra:
        raise ValueError(f"bfunction has unknown fields {sorted(extra)}")
    if kind == "erb":
        if "order" in d:
            raise ValueError("bfunction of kind 'erb' takes no 'order'")
        return ERBFunction(
            gamma=d.get("gamma", 1.0), mu=d.get("mu", 0.5), alpha=d.get("alpha", 1.0), beta=d.get("beta", 1.0)
        )
    if kind in ("beta", "rational"):
        if set(d) - {"kind", "order"}:
            raise ValueError(f"bfunction of kind {kind!r} takes only 'order'")
        if "order" not in d:
            raise ValueError(f"bfunction of kind {kind!r} needs an 'order'")
        return (BetaFunction if kind == "beta" else RationalBFunction)(d["order"])
    raise ValueError(f"unknown bfunction kind {kind!r} (expected 'erb', 'beta' or 'rational')")


# --------------------------------------------------------------------------------------------------
# expo-rational B-function
# --------------------------------------------------------------------------------------------------


def _default_numerators(jmax: int) -> list[np.ndarray]:
    """N_j(W) (power coefficients in W, index = power) with f_j = N_j(W) / D^(2(j-1)), default ERB.

    W = 1 - 2t, D = 2t(1-t) = (1 - W^2)/2, dW/dt = -2, dD/dt = 2W, g' = W / D^2.  From
    f_{j+1} = f_j' + f_j g' (Lakså 6.36):  N_{j+1} = -2 N_j'(W) D^2 - 2 k W N_j D + W N_j, k = 2(j-1).
    Computed in exact rational arithmetic.
    """
    P = np.polynomial.polynomial
    half = Fraction(1, 2)
    Dp = np.array([half, Fraction(0), -half], dtype=object)  # (1 - W^2)/2
    D2 = P.polymul(Dp, Dp)
    W = np.array([Fraction(0), Fraction(1)], dtype=object)
    out = [np.array([Fraction(1)], dtype=object)]  # N_1 = 1
    for j in range(1, jmax):
        N = out[-1]
        k = 2 * (j - 1)
        dN = P.polyder(N) if len(N) > 1 else np.array([Fraction(0)], dtype=object)
        a = P.polymul(-2 * dN, D2)
        b = P.polymul(P.polymul(-2 * k * W, N), Dp)
        c = P.polymul(W, N)
        nxt = P.polyadd(P.polyadd(a, b), c)
        while len(nxt) > 1 and nxt[-1] == 0:
            nxt = nxt[:-1]
        out.append(nxt)
    return out


_DEFAULT_MAX_ORDER = 7
_DEFAULT_N_EXACT = _default_numerators(_DEFAULT_MAX_ORDER)
#: float coefficients of N_j as a polynomial in W^2 (even j carry an extra factor W), lowest first
_DEFAULT_N = []
for _j, _N in enumerate(_DEFAULT_N_EXACT, start=1):
    _par = 1 if _j % 2 == 0 else 0
    assert all(_N[i] == 0 for i in range(len(_N)) if i % 2 != _par)
    _DEFAULT_N.append(np.array([float(_N[i]) for i in range(_par, len(_N), 2)]))
del _j, _N, _par


def _horner(c, x):
    r = np.full_like(x, c[-1])
    for ck in c[-2::-1]:
        r = r * x + ck
    return r


@lru_cache(maxsize=8)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1], correctly rounded (Newton in 40-digit decimal).

    numpy's ``leggauss`` is only good to ~1e-15, which biases the tabulated integrals of the ERB.
    """
    from decimal import Decimal, getcontext

    getcontext().prec = 40
    xs, ws = [], []
    for i in range(n):
        x = Decimal(math.cos(math.pi * (i + 0.75) / (n + 0.5)))
        for _ in range(100):
            p0, p1 = Decimal(1), x
            for k in range(2, n + 1):
                p0, p1 = p1, ((2 * k - 1) * x * p1 - (k - 1) * p0) / k
            dp = n * (x * p1 - p0) / (x * x - 1)
            dx = p1 / dp
            x -= dx
            if abs(dx) < Decimal(10) ** -36:
                break
        p0, p1 = Decimal(1), x
        for k in range(2, n + 1):
            p0, p1 = p1, ((2 * k - 1) * x * p1 - (k - 1) * p0) / k
        dp = n * (x * p1 - p0) / (x * x - 1)
        xs.append(float(x))
        ws.append(float(2 / ((1 - x * x) * dp * dp)))
    order = np.argsort(xs)
    return np.array(xs)[order], np.array(ws)[order]


def _two_sum(a, b):
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


class _ERBTable:
    """Per-cell polynomial tables for B on each side of mu (see the module doc).

    Side 0 is t in [0, mu]; side 1 (asymmetric sets only) is sigma = 1 - t in [0, 1 - mu] with the
    mirrored parameters (gamma, 1 - mu, beta, alpha), and there B = 1 - (table value).  Each side has
    ``cells`` uniform cells with a polynomial of degree ``degree`` in y in [-1, 1] interpolating at
    Chebyshev-Lobatto points:

    * the first ``cells // 8`` cells (B small, relative accuracy wanted) tabulate
      ``R(tau) = int_0^tau phi / phi(tau)`` and B = S phi(tau) R(tau);
    * the other cells tabulate ``Q_j(y) = lo_j + S int_{t_j}^{tau} phi`` and B = hi_j + Q_j(y), where
      hi_j + lo_j = B(t_j) as a double-double from an exact (rational) prefix sum of the cell integrals.

    Node values come from Gauss-Legendre quadrature (R: panels graded geometrically towards both ends
    of [0, tau]; cell integrals: 20 points on [t_j, tau]).  After fitting, the polynomials are nudged
    by a few ulps (corrections (1 -+ y)/2 that move one end only) so that adjacent cells give the same
    float at their common end, B(mu) agrees from both sides (is 0.5 for symmetric sets).
    """

    def __init__(self, erb: "ERBFunction", cells: int, degree: int):
        self.cells, self.degree = cells, degree
        self.jc = max(1, cells // 8)
        self.erb = erb
        sides = [(erb.mu, erb.alpha, erb.beta)]
        if not erb.symmetric:
            sides.append((1.0 - erb.mu, erb.beta, erb.alpha))
        raw = [self._side_raw(erb.gamma, *s) for s in sides]
        total = sum(r["integral"] for r in raw) * (2 if erb.symmetric else 1)
        S_exact = 1 / total
        self.scale = float(S_exact)
        self.inv_h, self.coef, self.hi, self.A_end = [], [], [], []
        for r in raw:
            coef, hi, A_end = self._side_fit(r, S_exact)
            self.inv_h.append(r["inv_h"])
            self.coef.append(coef)
            self.hi.append(hi)
            self.A_end.append(A_end)
        self._fix_mu()
        self.coefT = [np.ascontiguousarray(c.T) for c in self.coef]

    # -- node values ----------------------------------------------------------------------------------
    @staticmethod
    def _delta_g(gamma, mu, a, b, x, tau):
        """g(x) - g(tau) (<= 0 for x <= tau <= mu), accurately for alpha = beta = 1."""
        u = tau - x
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if a == 1.0 and b == 1.0:
                return -gamma * u * (mu * mu / (x * tau) - (1.0 - mu) ** 2 / ((1.0 - x) * (1.0 - tau)))
            p = a + b

            def g(s):
                return -gamma * np.abs(s - mu) ** p / (s**a * (1.0 - s) ** b)

            return g(x) - g(tau)

    @classmethod
    def _R(cls, gamma, mu, a, b, tau):
        """R(tau) = int_0^tau exp(g(x) - g(tau)) dx for an array of tau in (0, mu]."""
        K, n = 26, 20
        gx, gw = _gauss_legendre(n)
        brk = [0.0] + [2.0**-k for k in range(K, 1, -1)] + [0.5] + [1.0 - 2.0**-k for k in range(2, K + 1)] + [1.0]
        brk = np.array(brk)
        lo, hi = brk[:-1], brk[1:]
        r = ((hi - lo)[:, None] * (gx[None, :] + 1.0) / 2.0 + lo[:, None]).ravel()
        w = ((hi - lo)[:, None] * gw[None, :] / 2.0).ravel()
        out = np.empty_like(tau)
        for s in range(0, tau.size, 256):
            tt = tau[s : s + 256, None]
            x = tt * r[None, :]
            with np.errstate(under="ignore", over="ignore", invalid="ignore"):
                e = np.exp(cls._delta_g(gamma, mu, a, b, x, tt))
            e = np.where(np.isfinite(e), e, 0.0)
            out[s : s + 256] = tau[s : s + 256] * (e @ w)
        return out

    def _phi_side(self, gamma, mu, a, b, x):
        return ERBFunction(gamma, mu, a, b, method="quadrature")._phi(x)

    def _side_raw(self, gamma, mu, a, b):
        cells, degree, jc = self.cells, self.degree, self.jc
        xk = (1.0 - np.cos(np.pi * np.arange(degree + 1) / degree)) / 2.0  # Lobatto points on [0, 1]
        xk[0], xk[-1] = 0.0, 1.0
        h = mu / cells
        starts = np.arange(cells) * h
        tau = starts[:, None] + xk[None, :] * h
        tau[:, -1] = np.append(starts[1:], mu)
        # multiplicative cells: R at the nodes
        R = np.zeros((jc, degree + 1))
        tr = tau[:jc]
        pos = tr > 0
        R[pos] = self._R(gamma, mu, a, b, tr[pos])
        R[1:, 0] = R[:-1, -1]
        # additive cells: int_{t_j}^{tau_k} phi at the nodes, by 20-point Gauss-Legendre
        gx, gw = _gauss_legendre(20)
        ta = tau[jc:]
        t0 = ta[:, :1]
        half = (ta - t0) / 2.0
        xs = t0[:, :, None] + half[:, :, None] * (gx[None, None, :] + 1.0)
        ph = self._phi_side(gamma, mu, a, b, xs.ravel()).reshape(xs.shape)
        Iq = (ph * gw[None, None, :]).sum(axis=2) * half
        # exact prefix: int_0^{t_jc} phi = phi(t_jc) R(t_jc), then the cell integrals
        phc = float(self._phi_side(gamma, mu, a, b, np.array([tau[jc, 0]]))[0])
        acc = Fraction(phc) * Fraction(float(R[-1, -1]))
        pref = []
        for j in range(cells - jc):
            pref.append(acc)
            acc += Fraction(float(Iq[j, -1]))
        return {"inv_h": cells / mu, "R": R, "Iq": Iq, "pref": pref, "integral": acc, "phc": phc}

    def _side_fit(self, r, S_exact):
        cells, degree, jc = self.cells, self.degree, self.jc
        C = np.polynomial.chebyshev
        yk = -np.cos(np.pi * np.arange(degree + 1) / degree)
        yk[0], yk[-1] = -1.0, 1.0
        coef = np.empty((cells, degree + 1))
        hi = np.zeros(cells)
        eye = np.eye(degree + 1)
        T = np.array([C.cheb2poly(C.chebfit(yk, eye[k], degree)) for k in range(degree + 1)])  # vals -> coef
        coef[:jc] = r["R"] @ T
        S = float(S_exact)
        for i, j in enumerate(range(jc, cells)):
            A = r["pref"][i] * S_exact
            hi[j] = float(A)
            lo = float(A - Fraction(hi[j]))
            vals = lo + S * r["Iq"][i]
            vals[0] = lo
            coef[j] = vals @ T
        A_end = r["integral"] * S_exact
        # --- consistency fix-ups ---
        one, mone = np.array([1.0]), np.array([-1.0])

        def val(j, y):
            v = _horner(coef[j], y)[0]
            return v if j < jc else hi[j] + v

        def nudge(j, y, target, scale=1.0):
            # move the y-end (y = +-1) of cell j until scale * value == target (few ulps)
            for _ in range(40):
                v = scale * val(j, y) if j < jc else val(j, y)
                if v == target:
                    return
                d = (target - v) / scale if j < jc else target - v
                if d == 0.0 or abs(d) < 1e-300:
                    d = math.ulp(abs(target)) / (scale if j < jc else 1.0)
                    d = d if target > v else -d
                sgn = 1.0 if y[0] > 0 else -1.0
                coef[j, 0] += 0.5 * d
                coef[j, 1] += 0.5 * sgn * d

        coef[0, 0] -= _horner(coef[0], mone)[0]  # R(0) = 0
        for j in range(jc, cells):  # additive cells: value at the left end is hi_j exactly
            nudge(j, mone, hi[j])
        for j in range(jc, cells - 1):  # right end equals the next cell's left end
            nudge(j, one, hi[j + 1])
        # switch cell: S phi(t_jc) R_{jc-1}(1) == hi_jc
        self._switch = (r["phc"], hi[jc] if jc < cells else None)
        for j in range(jc - 1):
            nudge(j + 1, mone, val(j, one))
        if jc < cells:  # right end of the last R cell meets the first additive cell
            nudge(jc - 1, one, hi[jc], scale=S * r["phc"])
        return coef, hi, A_end

    def _fix_mu(self):
        """Switch points continuous; B(mu) equal from both sides (0.5 for symmetric sets)."""
        S = self.scale
        erb = self.erb
        # (switch continuity is checked by the tests; here only the end value)
        c = self.coef[0]
        m = self.cells
        if erb.symmetric:
            target = 0.5
        else:
            target = 1.0 - (self.hi[1][m - 1] + _horner(self.coef[1][m - 1], np.array([1.0]))[0])
        for _ in range(40):
            v = self.hi[0][m - 1] + _horner(c[m - 1], np.array([1.0]))[0]
            if v == target:
                break
            d = target - v
            c[m - 1, 0] += 0.5 * d
            c[m - 1, 1] += 0.5 * d
        del S

    def B(self, tau, side, Bp):
        """Table value at tau (array) on side 0 / 1, given Bp = S phi(tau) (for the R cells)."""
        m, jc = self.cells, self.jc
        z = tau * self.inv_h[side]
        j = np.minimum(z.astype(np.intp), m - 1)
        y = (z - j) * 2.0 - 1.0
        cT = self.coefT[side]
        r = cT[-1].take(j)
        for k in range(self.degree - 1, -1, -1):
            r *= y
            r += cT[k].take(j)
        mult = np.where(j < jc, Bp, 1.0)
        r *= mult
        r += self.hi[side].take(j)
        return r


@lru_cache(maxsize=32)
def _table_for(key, cells, degree):
    return _ERBTable(ERBFunction(*key, method="quadrature"), cells, degree)


class ERBFunction(BFunction):
    """Expo-rational B-function (Lakså §6.6, Thm 6.6/6.7; JOBS.md kind ``erb``).

    .. math:: B(t) = S \\int_0^t \\varphi(s)\\,ds,\\quad
              \\varphi(s) = \\exp\\Big(-\\gamma \\frac{|s-\\mu|^{\\alpha+\\beta}}{s^\\alpha (1-s)^\\beta}\\Big),
              \\quad S = 1 \\Big/ \\int_0^1 \\varphi.

    Parameters: slope ``gamma > 0``, balance ``mu`` in (0, 1), tightening ``alpha > 0``, ``beta > 0``;
    defaults give the book's default ERB, phi = exp(-(s-1/2)^2/(s(1-s))) = exp(1 - 1/(4s(1-s))),
    S = S_d = 1.6571376797382103.  Flat to every order at 0 and 1 (Hermite order infinite).

    Derivatives ``B^(j) = S phi f_j`` (§6.6.4): up to order 7 for the default set (closed forms f_j of
    (6.38)/(7.50)), up to order 3 otherwise (forms finite at t = mu).  B^(j) is continuous at mu only if
    ``alpha + beta > j - 1`` or ``alpha + beta`` is an even integer (Thm 7.1/7.2, digest errata: C^inf needs
    alpha + beta even); asking for a higher order raises ``ValueError``.  ``smoothness`` (an int or
    ``math.inf``) checks this at construction.

    ``method="table"`` (default) evaluates B from the consistent tabulated evaluator (module doc);
    ``method="quadrature"`` is the reference path: B by adaptive quadrature (scipy.integrate.quad) per
    point and S by quadrature.  ``quadrature(t, nu)`` runs that path on any instance.
    """

    flat_order = math.inf
    is_polynomial = False
    is_rational = False

    def __init__(self, gamma: float = 1.0, mu: float = 0.5, alpha: float = 1.0, beta: float = 1.0, *,
                 method: str = "table", smoothness: float | None = None, cells: int = 1024, degree: int = 5):
        self.gamma = _check_param(gamma, "gamma")
        self.mu = _check_param(mu, "mu")
        self.alpha = _check_param(alpha, "alpha")
        self.beta = _check_param(beta, "beta")
        if self.gamma <= 0:
            raise ValueError(f"gamma must be > 0, got {self.gamma}")
        if not 0.0 < self.mu < 1.0:
            raise ValueError(f"mu must lie in the open interval (0, 1), got {self.mu}")
        if self.alpha <= 0:
            raise ValueError(f"alpha must be > 0, got {self.alpha}")
        if self.beta <= 0:
            raise ValueError(f"beta must be > 0, got {self.beta}")
        if method not in ("table", "quadrature"):
            raise ValueError(f"method must be 'table' or 'quadrature', got {method!r}")
        self.method = method
        self.cells = _check_order(cells, "cells")
        self.degree = _check_order(degree, "degree")
        if self.cells < 1 or self.degree < 2:
            raise ValueError("cells must be >= 1 and degree >= 2")
        self.is_default = (self.gamma, self.mu, self.alpha, self.beta) == (1.0, 0.5, 1.0, 1.0)
        self.symmetric = self.mu == 0.5 and self.alpha == self.beta
        self.max_order = _DEFAULT_MAX_ORDER if self.is_default else 3
        p = self.alpha + self.beta
        self._p = p
        self._p_even = p.is_integer() and int(p) % 2 == 0
        if smoothness is not None:
            if smoothness == math.inf:
                if not self._p_even:
                    raise ValueError(f"alpha + beta = {p} must be an even integer for a C-infinity ERB")
            else:
                k = _check_order(smoothness, "smoothness")
                self._check_smooth(k)
        self._scale_q = None

    # ---- parameters --------------------------------------------------------------------------------
    @property
    def params(self) -> tuple[float, float, float, float]:
        return (self.gamma, self.mu, self.alpha, self.beta)

    def _check_smooth(self, nu: int) -> None:
        if nu >= 2 and not (self._p > nu - 1 or self._p_even):
            raise ValueError(
                f"alpha + beta = {self._p} is not allowed for derivative order {nu}: B^({nu}) is discontinuous "
                f"or unbounded at mu unless alpha + beta > {nu - 1} or alpha + beta is an even integer"
            )

    def _check_nu(self, nu: int) -> None:
        super()._check_nu(nu)
        self._check_smooth(nu)

    @property
    def table(self) -> _ERBTable:
        return _table_for(self.params, self.cells, self.degree)

    @property
    def scale(self) -> float:
        """S = 1 / int_0^1 phi (from the table's quadrature; by scipy quad for method='quadrature')."""
        if self.method == "quadrature":
            return self._quad_scale()
        return self.table.scale

    @property
    def underflow_point(self) -> tuple[float, float]:
        """(t0, t1): phi(t) is subnormal (B^(k) = 0 exactly) for t < t0 and t > t1 (bisection on floats)."""
        def first_normal(lo, hi, left):
            # smallest (left) / largest (right) float with phi normal, by bisection on the float grid
            a, b = (lo, hi)
            for _ in range(200):
                m = 0.5 * (a + b)
                if m in (a, b):
                    break
                ok = self._phi(np.array([m]))[0] > 0
                if left:
                    a, b = (a, m) if ok else (m, b)
                else:
                    a, b = (m, b) if ok else (a, m)
            return b if left else a
        return first_normal(0.0, self.mu, True), first_normal(self.mu, 1.0, False)

    # ---- phi and g ---------------------------------------------------------------------------------
    def _phi(self, t: np.ndarray) -> np.ndarray:
        """phi(t) with exact zeros where it is subnormal (book Alg. 8)."""
        gam, mu, a, b = self.params
        with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
            if a == 1.0 and b == 1.0:
                # g = gamma - gamma mu^2/t - gamma (1-mu)^2/(1-t), summed with error compensation
                if self.symmetric:
                    tau = np.minimum(t, 1.0 - t)
                    big = (0.25 * gam) / tau
                    small = (0.25 * gam) / (1.0 - tau)
                else:
                    big0 = (gam * mu * mu) / t
                    big1 = (gam * (1.0 - mu) ** 2) / (1.0 - t)
                    big, small = np.maximum(big0, big1), np.minimum(big0, big1)
                s, e1 = _two_sum(gam, -small)
                g, e2 = _two_sum(s, -big)
                e = e1 + e2
                ph = np.exp(g)
                ph += ph * e
            else:
                tt = np.minimum(t, 1.0 - t) if self.symmetric else t
                g = -gam * np.abs(tt - mu) ** (a + b) / (tt**a * (1.0 - tt) ** b)
                ph = np.exp(g)
        ph[~(ph >= _TINY)] = 0.0
        return ph

    def _g_derivs(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """g', g'', g''' (finite at t = mu), non-default parameter sets."""
        gam, mu, a, b = self.params
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if a == 1.0 and b == 1.0:
                c0, c1 = gam * mu * mu, gam * (1.0 - mu) ** 2
                u, v = t, 1.0 - t
                g1 = c0 / u**2 - c1 / v**2
                g2 = -2.0 * (c0 / u**3 + c1 / v**3)
                g3 = 6.0 * (c0 / u**4 - c1 / v**4)
                return g1, g2, g3
            p = a + b
            d = t - mu
            A = np.abs(d)
            sg = np.sign(d)
            K = gam / (t**a * (1.0 - t) ** b)
            L = b / (1.0 - t) - a / t
            L1 = b / (1.0 - t) ** 2 + a / t**2
            L2 = 2.0 * b / (1.0 - t) ** 3 - 2.0 * a / t**3

            def dpow(k):  # d^k/dt^k |t - mu|^p
                c = 1.0
                for i in range(k):
                    c *= p - i
                if c == 0.0:
                    return np.zeros_like(t)
                return c * (sg**k if k % 2 else 1.0) * A ** (p - k)

            A0, A1, A2, A3 = dpow(0), dpow(1), dpow(2), dpow(3)
            M = A1 + A0 * L
            M1 = A2 + A1 * L + A0 * L1
            M2 = A3 + A2 * L + 2.0 * A1 * L1 + A0 * L2
            g1 = -K * M
            g2 = -K * (L * M + M1)
            g3 = -K * (L * L * M + 2.0 * L * M1 + L1 * M + M2)
            return g1, g2, g3

    def _f(self, t: np.ndarray, order: int) -> list[np.ndarray]:
        """[f_1, ..., f_order] with B^(j) = S phi f_j."""
        out = [np.ones_like(t)]
        if order < 2:
            return out
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if self.is_default:
                W = 1.0 - 2.0 * t
                D = 2.0 * t * (1.0 - t)
                W2 = W * W
                iD2 = 1.0 / (D * D)
                den = iD2
                for j in range(2, order + 1):
                    fj = _horner(_DEFAULT_N[j - 1], W2) * den
                    if j % 2 == 0:
                        fj = fj * W
                    out.append(fj)
                    den = den * iD2
                return out
            g1, g2, g3 = self._g_derivs(t)
            out.append(g1)
            if order >= 3:
                out.append(g2 + g1 * g1)
            if order >= 4:
                out.append(g3 + 3.0 * g1 * g2 + g1**3)
        return out

    # ---- evaluation --------------------------------------------------------------------------------
    def _derivs(self, t, order):
        if self.method == "quadrature":
            return self._quad_derivs(t, order)
        return self._table_derivs(t, order)

    _CHUNK = 16384

    def _fast_derivs(self, t, order):
        """Symmetric alpha = beta = 1 sets (default included): chunked, in-place evaluation of B..B^(order).

        Same formulas as the general path (compensated exponent, table value, closed-form f_j); the
        chunks keep the temporaries in cache, which is what makes it fast in numpy.
        """
        tab = self.table
        S, gam = tab.scale, self.gamma
        c4 = 0.25 * gam
        inv_h, m, jc = tab.inv_h[0], tab.cells, tab.jc
        cT, hi = tab.coefT[0], tab.hi[0]
        dgr = tab.degree
        shape = t.shape
        t = t.ravel()
        n = t.size
        out = np.empty((order + 1, n))
        CH = self._CHUNK
        with np.errstate(divide="ignore", invalid="ignore", under="ignore"):
            for a in range(0, n, CH):
                tt = t[a : a + CH]
                tau = np.subtract(1.0, tt)
                side = tau < tt
                np.minimum(tt, tau, out=tau)
                omt = 1.0 - tau  # 1 - tau
                big = c4 / tau
                small = c4 / omt
                sm = gam - small  # exact-error Fast2Sum (gam >= small, big >= sm)
                e = gam - sm
                e -= small
                g = sm - big
                sm -= g
                sm -= big
                e += sm
                ph = np.exp(g)
                e *= ph
                ph += e
                ph[~(ph >= _TINY)] = 0.0
                ph *= S  # ph is now B' = S phi
                # table value
                z = tau * inv_h
                j = z.astype(np.intp)
                np.minimum(j, m - 1, out=j)
                z -= j
                z *= 2.0
                z -= 1.0
                r = cT[dgr].take(j)
                for k in range(dgr - 1, -1, -1):
                    r *= z
                    r += cT[k].take(j)
                r *= np.where(j < jc, ph, 1.0)
                r += hi.take(j)
                # mirror: B = 1 - X for t > 1/2
                B = out[0, a : a + CH]
                np.copyto(B, r)
                np.subtract(1.0, r, out=B, where=side)
                if order >= 1:
                    out[1, a : a + CH] = ph
                if order >= 2:
                    D = tau * omt
                    D *= 2.0
                    np.maximum(D, 1e-20, out=D)
                    W = np.multiply(tt, -2.0)
                    W += 1.0
                    iD2 = D * D
                    np.divide(1.0, iD2, out=iD2)
                    f = W * iD2
                    f *= ph
                    f *= gam  # g' = gamma W / D^2 for alpha = beta = 1 (gamma is 1 only for the default)
                    out[2, a : a + CH] = f
                    if order >= 3:
                        W2 = W * W
                        den = iD2 * iD2
                        for jj in range(3, order + 1):
                            fj = _horner(_DEFAULT_N[jj - 1], W2)
                            fj *= den
                            if jj % 2 == 0:
                                fj *= W
                            fj *= ph
                            out[jj, a : a + CH] = fj
                            den = den * iD2
        return [o.reshape(shape) for o in out]

    def _table_derivs(self, t, order):
        if self.symmetric and self.alpha == 1.0 and (self.is_default or order <= 2):
            return self._fast_derivs(t, order)
        tab = self.table
        S = tab.scale
        t = np.asarray(t, dtype=float)
        shape = t.shape
        t = t.ravel()
        ph = self._phi(t)
        Bp = S * ph
        if self.symmetric:
            side = t > 0.5
            tau = np.minimum(t, 1.0 - t)
            X = tab.B(tau, 0, Bp)
            B = np.where(side, 1.0 - X, X)
        else:
            side = t > self.mu
            B = np.empty_like(t)
            ls, rs = ~side, side
            B[ls] = tab.B(t[ls], 0, Bp[ls])
            B[rs] = 1.0 - tab.B(1.0 - t[rs], 1, Bp[rs])
        z = ph == 0.0
        B[z] = np.where(side[z], 1.0, 0.0)
        out = [B.reshape(shape)]
        if order >= 1:
            fs = self._f(t, order)
            for f in fs:
                with np.errstate(invalid="ignore"):  # 0 * inf where phi underflows: set to 0 below
                    d = Bp * f
                d[z] = 0.0
                out.append(d.reshape(shape))
        return out

    def _quad_scale(self) -> float:
        if self._scale_q is None:
            from scipy.integrate import quad

            f = lambda s: float(self._phi(np.array([s]))[0])  # noqa: E731
            i0 = quad(f, 0.0, self.mu, epsabs=0.0, epsrel=2e-14, limit=500)[0]
            i1 = quad(f, self.mu, 1.0, epsabs=0.0, epsrel=2e-14, limit=500)[0]
            self._scale_q = 1.0 / (i0 + i1)
        return self._scale_q

    def _quad_derivs(self, t, order):
        from scipy.integrate import quad

        S = self._quad_scale()
        f = lambda s: float(self._phi(np.array([s]))[0])  # noqa: E731
        t = np.asarray(t, dtype=float)
        shape = t.shape
        t = t.ravel()
        ph = self._phi(t)
        B = np.empty_like(t)
        for i, ti in enumerate(t):
            if ph[i] == 0.0:
                B[i] = 0.0 if ti < self.mu else 1.0
            elif ti <= self.mu:
                B[i] = S * quad(f, 0.0, ti, epsabs=0.0, epsrel=2e-14, limit=500)[0]
            else:
                B[i] = 1.0 - S * quad(f, ti, 1.0, epsabs=0.0, epsrel=2e-14, limit=500)[0]
        out = [B.reshape(shape)]
        if order >= 1:
            z = ph == 0.0
            for fj in self._f(t, order):
                d = S * ph * fj
                d[z] = 0.0
                out.append(d.reshape(shape))
        return out

    def quadrature(self, t, nu: int = 0):
        """B^(nu)(t) by the reference path (B by scipy quad per point, derivatives by closed forms)."""
        nu = _check_order(nu, "nu")
        self._check_nu(nu)
        arr, scalar = _as_t(t)
        return _out(self._quad_derivs(arr, nu)[nu], scalar)

    def to_json(self) -> dict:
        return {"kind": "erb", "gamma": self.gamma, "mu": self.mu, "alpha": self.alpha, "beta": self.beta}

    def __repr__(self):
        if self.is_default:
            return "ERBFunction()"
        return f"ERBFunction(gamma={self.gamma!r}, mu={self.mu!r}, alpha={self.alpha!r}, beta={self.beta!r})"
