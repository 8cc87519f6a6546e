"""B-functions (kernel.bfunctions) against independent mpmath references computed here (30 digits).

References: the ERB from its definition B = S int_0^t phi (mpmath quadrature of the scaled integrand
exp(g(x) - g(t)), which stays accurate where phi ~ 1e-300), derivatives from mp.diff of phi; Beta and
rational B-functions from their defining sums/quotients in mpmath.  Sources: Lakså ch. 6, App. A;
erbs_digest.md section 1 and erbs_benchmarks_appendix.md (Tables 7.1, A.3).
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath as mp
import numpy as np
import pytest

from kernel.bfunctions import (
    DEFAULT_ERB_SCALE,
    BetaFunction,
    ERBFunction,
    RationalBFunction,
    _DEFAULT_N_EXACT,
    bfunction_from_json,
)

mp.mp.dps = 30
DEFAULT = (1.0, 0.5, 1.0, 1.0)


# ------------------------------------------------------------------------------------------------
# mpmath references
# ------------------------------------------------------------------------------------------------


def g_mp(s, P):
    gam, mu, a, b = (mp.mpf(x) for x in P)
    return -gam * abs(s - mu) ** (a + b) / (s**a * (1 - s) ** b)


def phi_mp(s, P):
    if s <= 0 or s >= 1:
        return mp.mpf(0)
    return mp.exp(g_mp(s, P))


def _scaled_integral(t, P, left=True):
    """int_0^t phi / phi(t) (left) or int_t^1 phi / phi(t) (right), graded breakpoints near t."""
    t = mp.mpf(t)
    L = t if left else 1 - t
    pts = [mp.mpf(0)] + [L * (1 - mp.mpf(2) ** -k) for k in range(1, 40) if L * mp.mpf(2) ** -k > L**2 / 64] + [L]
    pts = sorted(set(pts))
    gt = g_mp(t, P)
    if left:
        f = lambda x: mp.exp(g_mp(x, P) - gt) if x > 0 else mp.mpf(0)  # noqa: E731
        return mp.quad(f, pts)
    f = lambda u: mp.exp(g_mp(1 - u, P) - gt) if u > 0 else mp.mpf(0)  # noqa: E731
    return mp.quad(f, pts)


_S_CACHE: dict = {}


def S_mp(P):
    if P not in _S_CACHE:
        mu = mp.mpf(P[1])
        i = _scaled_integral(mu, P, True) + _scaled_integral(mu, P, False)  # phi(mu) = 1
        _S_CACHE[P] = 1 / i
    return _S_CACHE[P]


def B_mp(t, P):
    t = mp.mpf(float(t))
    if t == 0:
        return mp.mpf(0)
    if t == 1:
        return mp.mpf(1)
    S = S_mp(P)
    if t <= P[1]:
        return S * phi_mp(t, P) * _scaled_integral(t, P, True)
    return 1 - S * phi_mp(t, P) * _scaled_integral(t, P, False)


def dB_mp(t, k, P):
    """B^(k)(t), k >= 1, = S d^{k-1} phi."""
    t = mp.mpf(float(t))
    if t <= 0 or t >= 1:
        return mp.mpf(0)
    S = S_mp(P)
    if k == 1:
        return S * phi_mp(t, P)
    return S * mp.diff(lambda s: phi_mp(s, P), t, k - 1)


def rel(a, b):
    a, b = mp.mpf(float(a)), mp.mpf(b)
    return float(abs(a - b) / abs(b)) if b != 0 else float(abs(a))


# ------------------------------------------------------------------------------------------------
# default ERB: constants, test points, dense grid
# ------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def erb():
    return ERBFunction()


def test_scale_S_d(erb):
    S = S_mp(DEFAULT)
    assert mp.almosteq(S, mp.mpf("1.6571376797382103033"), 1e-18)
    assert erb.scale == float(S) == DEFAULT_ERB_SCALE == 1.6571376797382103
    # the quadrature (reference) path's own S
    assert abs(ERBFunction(method="quadrature").scale - float(S)) <= 4e-16


DIGEST_POINTS = {  # w: B, B', B'', B''' (erbs_digest.md section 1, 14 digits)
    0.05: (1.7278582980592e-4, 0.023328813069042, 2.3264190318158, 138.66860871082),
    0.1: (6.7909995294346e-3, 0.28007833333687, 6.9155144033795, 30.522177768002),
    0.25: (0.12296728327733, 1.1873910334640, 4.2218347856499, -24.392823205977),
    1 / 3: (0.23438935546731, 1.4624188695252, 2.4678318423238, -18.046020346993),
}


@pytest.mark.parametrize("w", sorted(DIGEST_POINTS))
def test_digest_test_points(erb, w):
    got = erb.derivatives(w, 3)
    for k in range(4):
        ref = B_mp(w, DEFAULT) if k == 0 else dB_mp(w, k, DEFAULT)
        assert rel(got[k], ref) < [2e-15, 1e-14, 1e-12, 1e-10][k]
        assert rel(DIGEST_POINTS[w][k], ref) < 1e-12  # the digest's numbers are right
    assert rel(erb(0.01), B_mp(0.01, DEFAULT)) < 1e-13
    # digest: "B(w) < 1e-16 for w < 0.0084"; mpmath: B(0.0084) = 1.10e-16, the crossing is below 0.00838
    assert B_mp(0.0083, DEFAULT) < 1e-16 < B_mp(0.00838, DEFAULT)
    assert erb(0.0083) < 1e-16 < erb(0.00838)


def _dense_grid():
    rng = np.random.default_rng(20240503)
    g = np.concatenate([
        np.linspace(0.0, 1.0, 81),
        rng.uniform(0.0, 1.0, 100),
        np.geomspace(3.6e-4, 0.2, 40),
        1.0 - np.geomspace(3.6e-4, 0.2, 40),
        np.arange(1, 40) / 2048.0,  # table cell boundaries
        np.nextafter(np.arange(1, 40) / 2048.0, 0.0),
    ])
    return np.unique(g)


@pytest.fixture(scope="module")
def dense_ref():
    g = _dense_grid()
    B = [B_mp(t, DEFAULT) for t in g]
    d1 = [dB_mp(t, 1, DEFAULT) for t in g]
    d2 = [dB_mp(t, 1, DEFAULT) * (1 - 2 * mp.mpf(t)) / (2 * mp.mpf(t) * (1 - mp.mpf(t))) ** 2 if 0 < t < 1 else mp.mpf(0)
          for t in g]
    return g, B, d1, d2


def test_default_dense_grid_accuracy(erb, dense_ref):
    g, B, d1, d2 = dense_ref
    got = erb.derivatives(g, 2)
    eB = max(float(abs(mp.mpf(float(x)) - r)) for x, r in zip(got[0], B))
    assert eB <= 5e-16
    e1 = max(rel(x, r) for x, r in zip(got[1], d1) if r > 1e-300)
    assert e1 <= 1e-13
    e2 = max(rel(x, r) for x, r in zip(got[2], d2) if abs(r) > 1e-300)
    assert e2 <= 1e-10
    # the closed form used for B'' is S phi f_2: check it against numerical differentiation too
    for t in (0.02, 0.2, 0.4, 0.7, 0.97):
        assert rel(erb(t, 2), dB_mp(t, 2, DEFAULT)) < 1e-12


@pytest.mark.parametrize("k", [3, 4, 5, 6, 7])
def test_default_higher_derivatives(erb, k):
    for t in (0.03, 0.1, 0.23, 0.37, 0.49, 0.61, 0.8, 0.95):
        ref = dB_mp(t, k, DEFAULT)
        assert abs(erb(t, k) - float(ref)) <= 1e-11 * abs(ref) + 1e-13 * 10.0 ** (2 * k - 2)


def test_default_f_j_numerators_match_digest():
    # f_j = N_j(W) / D^(2(j-1)) with the digest's table (book (6.38)/(7.50)): exact comparison
    F = Fraction
    table = {
        2: {1: F(1)},
        3: {4: F(3, 2), 0: F(-1, 2)},
        4: {7: F(3), 5: F(3, 2), 3: F(-5), 1: F(3, 2)},
        5: {10: F(15, 2), 8: F(45, 4), 6: F(-33), 4: F(29, 2), 2: F(3, 2), 0: F(-3, 4)},
        6: {13: F(45, 2), 11: F(135, 2), 9: F(-765, 4), 7: F(75), 5: F(66), 3: F(-85, 2), 1: F(15, 4)},
        7: {16: F(315, 4), 14: F(1575, 4), 12: F(-8505, 8), 10: F(465, 4), 8: F(9645, 8), 6: F(-3551, 4),
            4: F(1005, 8), 2: F(135, 4), 0: F(-15, 8)},
    }
    for j, coeffs in table.items():
        N = _DEFAULT_N_EXACT[j - 1]
        assert {i: c for i, c in enumerate(N) if c != 0} == coeffs


def test_derivative_extremes(erb):
    t = np.linspace(0.0, 1.0, 200001)
    assert 5.98e5 < np.max(np.abs(erb(t, 5))) < 6.0e5
    assert 8.5e7 < np.max(np.abs(erb(t, 6))) < 8.7e7


# ------------------------------------------------------------------------------------------------
# underflow, consistency, symmetries
# ------------------------------------------------------------------------------------------------


def test_underflow_point(erb):
    # phi(t) = 2^-1022 (smallest normal) solved in mpmath
    th = mp.findroot(lambda s: g_mp(s, DEFAULT) + 1022 * mp.log(2), (mp.mpf("3.5e-4"), mp.mpf("3.6e-4")),
                     solver="secant")
    assert float(th) == 3.525365489385006e-4
    assert erb.underflow_point[0] == float(th)
    below, above = np.nextafter(float(th), 0.0), np.nextafter(float(th), 1.0)
    assert erb(below, 1) == 0.0 and erb(below) == 0.0 and erb(below, 7) == 0.0
    assert erb(above, 1) >= 2.2250738585072014e-308 * DEFAULT_ERB_SCALE * 0.999
    assert erb(1.0 - 3.5e-4) == 1.0 and erb(1.0 - 3.5e-4, 2) == 0.0 and erb(1.0 - 3.53e-4, 1) > 0.0
    # the digest's value 3.525365489384924e-4 is where the book's fast form exp(-s/(0.25 - s)),
    # s = (t - 1/2)^2, becomes subnormal in float64 (cancellation in 0.25 - s), not the true point
    d = 3.525365489384924e-4
    fast = lambda t: np.exp(-((t - 0.5) ** 2) / (0.25 - (t - 0.5) ** 2))  # noqa: E731
    assert fast(np.float64(d)) >= 2.2250738585072014e-308 > fast(np.nextafter(d, 0.0))
    assert erb(d, 1) == 0.0  # truly subnormal there: phi(d) < 2^-1022
    assert phi_mp(mp.mpf(d), DEFAULT) < mp.mpf(2) ** -1022
    # D^96 at t-hat stays normal (Rem. 20): up to 49 derivatives safe
    D = 2 * th * (1 - th)
    assert D**96 > mp.mpf(2) ** -1022 > D**98


def test_ends_monotone_continuous(erb):
    assert erb(0.0) == 0.0 and erb(1.0) == 1.0 and erb(0.5) == 0.5
    for k in range(1, 8):
        assert erb(0.0, k) == 0.0 and erb(1.0, k) == 0.0
    t = np.linspace(0.0, 1.0, 400001)
    B = erb(t)
    assert np.all(np.diff(B) >= 0.0)
    # across table cells and at the switch between table kinds: left limits equal the values
    edges = np.arange(1, 1024) / 2048.0
    left = erb(np.nextafter(edges, 0.0))
    mid = erb(edges)
    step = erb(edges, 1) * (edges - np.nextafter(edges, 0.0))  # B' times the 1-ulp step in t
    # monotone up to 1 ulp at every cell edge; KNOWN GAP: at the switch between the two table kinds
    # (t = 1/16) the left limit can still exceed the value by a few ulps (4e-19 absolute)
    sw = edges == 0.0625
    assert np.all((mid - left)[~sw] >= -np.spacing(mid[~sw]))
    assert np.all((mid - left)[sw] >= -4 * np.spacing(mid[sw]))
    # near t = 0 phi itself is quantised at |g| ulp(1) ~ 1e-13 relative (its condition number), hence the last term
    assert np.all(np.abs(mid - left) <= 2 * np.spacing(mid) + 1.01 * step + 2.3e-13 * mid)


def test_default_exact_symmetry(erb):
    t = np.linspace(0.5, 1.0, 100001)  # 1 - t is exact here
    assert np.array_equal(1.0 - erb(1.0 - t), erb(t))
    assert np.array_equal(erb(1.0 - t, 1), erb(t, 1))
    assert np.array_equal(erb(1.0 - t, 2), -erb(t, 2))


@pytest.mark.parametrize("gam,a,b", [(1.0, 1.0, 3.0), (2.5, 2.0, 1.0)])
def test_digest_symmetries(gam, a, b):
    t = np.linspace(0.0, 1.0, 2001)
    # B_{g,.5,a,b}(t) + B_{g,.5,b,a}(1-t) = 1
    assert np.max(np.abs(ERBFunction(gam, 0.5, a, b)(t) + ERBFunction(gam, 0.5, b, a)(1 - t) - 1)) < 2e-15
    # B_mu(t) + B_{1-mu}(1-t) = 1 when alpha = beta
    assert np.max(np.abs(ERBFunction(gam, 0.3, a, a)(t) + ERBFunction(gam, 0.7, a, a)(1 - t) - 1)) < 2e-15
    # B_{g,mu,a,b}(t) = 1 - B_{g,1-mu,b,a}(1-t), also for the derivatives (sign (-1)^(k+1))
    E1, E2 = ERBFunction(gam, 0.35, a, b), ERBFunction(gam, 0.65, b, a)
    assert np.max(np.abs(E1(t) - 1 + E2(1 - t))) < 2e-15
    for k in (1, 2):
        x, y = E1(t, k), (-1) ** (k + 1) * E2(1 - t, k)
        assert np.max(np.abs(x - y) / (np.abs(x) + 1.0)) < 1e-11
    s = ERBFunction(gam, 0.5, a, a)
    t1 = 0.5 + t[:1000] / 4
    assert s.symmetric and np.array_equal(1 - s(1 - t1), s(t1))


NONDEFAULT = [(2.0, 0.3, 1.5, 2.5), (0.5, 0.62, 1.0, 1.0), (1.7, 0.5, 2.0, 2.0), (1.0, 0.45, 3.0, 1.0),
              (3.0, 0.5, 1.0, 1.0)]


@pytest.mark.parametrize("P", NONDEFAULT)
def test_nondefault_against_mpmath(P):
    E = ERBFunction(*P)
    rng = np.random.default_rng(7)
    ts = np.concatenate([rng.uniform(0.01, 0.99, 14), [P[1], 0.02, 0.98, 0.2, 0.8]])
    got = E.derivatives(ts, 3)
    for i, t in enumerate(ts):
        assert abs(got[0][i] - float(B_mp(t, P))) < 2e-15
        d1 = dB_mp(t, 1, P)
        if d1 < 1e-300:
            assert abs(got[1][i]) < 1e-290
            continue
        assert rel(got[1][i], d1) < 1e-12
        for k in (2, 3):
            ref = dB_mp(t, k, P)
            scale = max(1.0, float(abs(d1)))
            assert abs(got[k][i] - float(ref)) <= 1e-10 * abs(ref) + 1e-12 * scale * 10 ** k
    # each order asked for on its own (B(t, k), derivatives(t, k)) takes its own fast path: it must
    # give the values just checked against mpmath (B'' missed gamma there once)
    for k in (1, 2, 3):
        for direct in (E(ts, k), E.derivatives(ts, k)[k]):
            assert np.max(np.abs(direct - got[k]) / (np.abs(got[k]) + 1e-300)) < 1e-12, k
    assert abs(E.scale - float(S_mp(P))) <= 4e-16 * float(S_mp(P))
    assert E(0.0) == 0.0 and E(1.0) == 1.0
    assert np.all(np.diff(E(np.linspace(0, 1, 20001))) >= 0)
    # reference path agrees with the table path
    q = ERBFunction(*P, method="quadrature")
    assert np.max(np.abs(q(ts) - got[0])) < 1e-14
    assert np.max(np.abs(E.quadrature(ts, 2) - got[2]) / (np.abs(got[2]) + 1e-300)) < 1e-14


# ------------------------------------------------------------------------------------------------
# book tables
# ------------------------------------------------------------------------------------------------

TABLE_A3 = {1024: (3.3e-13, 1.4e-9, 4.5e-6), 512: (1.0e-11, 2.2e-8, 3.6e-5), 256: (3.2e-10, 3.5e-7, 2.8e-4),
            128: (8.6e-9, 4.5e-6, 1.8e-3), 64: (2.9e-7, 7.9e-5, 1.6e-2), 32: (6.4e-6, 8.8e-4, 8.9e-2)}


@pytest.mark.parametrize("m", sorted(TABLE_A3))
def test_table_A3_at_least_as_accurate(erb, dense_ref, m):
    """L-infinity errors of B, DB, D2B: ours (vs mpmath) <= the book's tabulated evaluator with m cells."""
    g, B, d1, d2 = dense_ref
    got = erb.derivatives(g, 2)
    errs = [max(float(abs(mp.mpf(float(x)) - r)) for x, r in zip(got[i], ref)) for i, ref in enumerate((B, d1, d2))]
    for e, book in zip(errs, TABLE_A3[m]):
        assert e <= book


# Table 7.1: sin on [0, 2 pi], n uniform knots, Taylor local functions of order j; book [recomputed]
TABLE_71 = {  # (n, j): (book, digest recomputation)
    (10, 1): (6.1e-2, 5.8e-2), (20, 1): (1.4e-2, 1.4e-2), (40, 1): (3.2e-3, 3.2e-3), (80, 1): (7.9e-4, 7.9e-4),
    (160, 1): (1.9e-4, 2.0e-4),
    (10, 3): (6.1e-4, 5.9e-4), (20, 3): (3.1e-5, 3.1e-5), (40, 3): (1.8e-6, 1.7e-6), (80, 3): (1.0e-7, 1.0e-7),
    (160, 3): (6.3e-9, 6.3e-9),
    (10, 4): (4.3e-5, 4.1e-5), (20, 4): (1.0e-6, 9.8e-7), (40, 4): (2.8e-8, 2.7e-8), (80, 4): (8.2e-10, 7.9e-10),
    (160, 4): (2.5e-11, 2.4e-11),
}


def _table71_error(erb, n, j, samples=200001):
    x = np.linspace(0.0, 2 * np.pi, n)
    t = np.linspace(0.0, 2 * np.pi, samples)
    i = np.minimum(np.searchsorted(x, t, side="right") - 1, n - 2)
    w = np.clip((t - x[i]) / (x[1] - x[0]), 0.0, 1.0)

    def taylor(c, tt):
        d = tt - c
        return sum(np.sin(c + k * np.pi / 2) * d**k / math.factorial(k) for k in range(j + 1))

    L, R = taylor(x[i], t), taylor(x[i + 1], t)
    f = L + erb(w) * (R - L)
    return np.max(np.abs(f - np.sin(t)))


@pytest.mark.parametrize("n,j", sorted(TABLE_71))
def test_table_7_1(erb, n, j):
    book, ours = TABLE_71[(n, j)]
    e = _table71_error(erb, n, j)
    assert abs(e - ours) <= 0.05 * ours + 1e-12
    assert abs(e - book) <= 0.06 * book


# ------------------------------------------------------------------------------------------------
# Beta and rational B-functions
# ------------------------------------------------------------------------------------------------


def beta_mp(t, S):
    n = 2 * S + 1
    return sum(mp.binomial(n, j) * t**j * (1 - t) ** (n - j) for j in range(S + 1, n + 1))


def rational_mp(t, s):
    return t ** (s + 1) / (t ** (s + 1) + (1 - t) ** (s + 1))


PTS = [0.0, 0.013, 0.1, 0.25, 0.4, 0.5, 0.61, 0.9, 0.999, 1.0]


@pytest.mark.parametrize("S", range(0, 6))
def test_beta_against_mpmath(S):
    B = BetaFunction(S)
    K = 2 * S + 3
    got = B.derivatives(PTS, K)
    for i, t in enumerate(PTS):
        tm = mp.mpf(t)
        for k in range(K + 1):
            ref = mp.diff(lambda s: beta_mp(s, S), tm, k) if k else beta_mp(tm, S)
            assert abs(got[k][i] - float(ref)) <= 1e-13 * (abs(ref) + math.factorial(2 * S + 1) * 4.0**k / 100)
        assert abs(got[0][i] - float(beta_mp(tm, S))) <= 2.3e-16 * (1 + 0) and (t > 0.1 or rel(got[0][i], beta_mp(tm, S)) < 1e-14 or t == 0)
    assert B(0.0) == 0.0 and B(1.0) == 1.0 and B.flat_order == S and B.symmetric and B.is_polynomial
    for k in range(1, S + 1):
        assert B(0.0, k) == 0.0 and B(1.0, k) == 0.0
    assert B(0.0, S + 1) != 0.0 and B(1.0, S + 1) != 0.0
    c = B.bernstein_coefficients()
    assert list(c) == [0.0] * (S + 1) + [1.0] * (S + 1)
    n = 2 * S + 1
    for t in (0.2, 0.7):
        tm = mp.mpf(t)
        assert abs(sum(c[i] * mp.binomial(n, i) * tm**i * (1 - tm) ** (n - i) for i in range(n + 1)) - beta_mp(tm, S)) < 1e-25


def test_beta_closed_forms():
    t = np.linspace(0, 1, 11)
    assert np.allclose(BetaFunction(1)(t), 3 * t**2 - 2 * t**3, atol=4e-15, rtol=0)
    assert np.allclose(BetaFunction(2)(t), 10 * t**3 - 15 * t**4 + 6 * t**5, atol=4e-15, rtol=0)
    assert np.allclose(BetaFunction(0)(t), t, atol=4e-15, rtol=0)


@pytest.mark.parametrize("s", range(0, 5))
def test_rational_against_mpmath(s):
    R = RationalBFunction(s)
    K = s + 4
    got = R.derivatives(PTS, K)
    for i, t in enumerate(PTS):
        tm = mp.mpf(t)
        for k in range(K + 1):
            ref = mp.diff(lambda x: rational_mp(x, s), tm, k) if k else rational_mp(tm, s)
            assert abs(got[k][i] - float(ref)) <= 1e-12 * (abs(ref) + 10.0 ** k)
    assert R(0.0) == 0.0 and R(1.0) == 1.0 and R.flat_order == s and R.is_rational and not R.is_polynomial
    for k in range(1, s + 1):
        assert abs(R(0.0, k)) == 0.0 and abs(R(1.0, k)) == 0.0
    assert R(0.0, s + 1) != 0.0
    t = np.linspace(0.5, 1.0, 1001)
    assert np.array_equal(1 - R(1 - t), R(t))
    for deg in (None, 2 * s + 1, 2 * s + 3):
        num, den = R.numerator_denominator_bernstein(deg)
        m = len(num) - 1
        for tt in (0.15, 0.5, 0.8):
            tm = mp.mpf(tt)
            b = [mp.binomial(m, i) * tm**i * (1 - tm) ** (m - i) for i in range(m + 1)]
            N = sum(float(num[i]) * b[i] for i in range(m + 1))
            D = sum(float(den[i]) * b[i] for i in range(m + 1))
            assert abs(N / D - rational_mp(tm, s)) < 1e-15
        if deg is not None and s > 0:
            assert np.all(den > 0)


# ------------------------------------------------------------------------------------------------
# interface: shapes, JSON, bad input
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("B", [BetaFunction(2), RationalBFunction(1), ERBFunction(), ERBFunction(2.0, 0.3, 1.5, 2.5)])
def test_shapes_and_json(B):
    assert isinstance(B(0.3), float) and isinstance(B(0.3, 1), float)
    a = np.linspace(0, 1, 12).reshape(3, 4)
    assert B(a).shape == (3, 4) and B(a, 2).shape == (3, 4)
    assert B.derivatives(a, 3).shape == (4, 3, 4)
    assert np.array_equal(B.derivatives(a, 2)[1], B(a, 1))
    assert bfunction_from_json(B.to_json()) == B
    assert np.array_equal(bfunction_from_json(B.to_json())(a), B(a))


def test_json_forms():
    assert ERBFunction().to_json() == {"kind": "erb", "gamma": 1.0, "mu": 0.5, "alpha": 1.0, "beta": 1.0}
    assert bfunction_from_json({"kind": "erb"}) == ERBFunction()
    assert BetaFunction(3).to_json() == {"kind": "beta", "order": 3}
    assert RationalBFunction(2).to_json() == {"kind": "rational", "order": 2}
    assert ERBFunction().max_order == 7 and ERBFunction(2.0).max_order == 3
    assert ERBFunction().flat_order == math.inf and BetaFunction(4).max_order is None


@pytest.mark.parametrize("kwargs,word", [
    ({"gamma": 0.0}, "gamma"), ({"gamma": -1.0}, "gamma"), ({"gamma": float("nan")}, "gamma"),
    ({"mu": 0.0}, "mu"), ({"mu": 1.0}, "mu"), ({"mu": 1.5}, "mu"), ({"mu": float("nan")}, "mu"),
    ({"alpha": 0.0}, "alpha"), ({"alpha": -2.0}, "alpha"), ({"beta": 0.0}, "beta"),
    ({"beta": float("nan")}, "beta"), ({"alpha": float("inf")}, "alpha"),
    ({"alpha": 0.5, "beta": 0.5, "smoothness": 2}, "alpha + beta"),
    ({"alpha": 1.5, "beta": 1.0, "smoothness": math.inf}, "alpha + beta"),
    ({"alpha": 1.0, "beta": 0.75, "smoothness": 3}, "alpha + beta"),
])
def test_erb_bad_parameters(kwargs, word):
    with pytest.raises(ValueError, match=word.replace("+", r"\+")):
        ERBFunction(**kwargs)


def test_bad_t_and_orders():
    for B in (ERBFunction(), BetaFunction(1), RationalBFunction(1)):
        for bad in (-0.1, 1.0000001, float("nan"), [0.2, 1.5]):
            with pytest.raises(ValueError, match=r"\[0, 1\]"):
                B(bad)
        with pytest.raises(ValueError, match="nu"):
            B(0.3, -1)
        with pytest.raises(ValueError, match="nu"):
            B(0.3, 1.5)
        with pytest.raises(ValueError, match="order"):
            B.derivatives(0.3, -2)
    for bad in (-1, 1.5, "2", None, True):
        with pytest.raises(ValueError, match="order"):
            BetaFunction(bad)
        with pytest.raises(ValueError, match="order"):
            RationalBFunction(bad)
    with pytest.raises(ValueError, match="max_order"):
        ERBFunction()(0.3, 8)
    with pytest.raises(ValueError, match="max_order"):
        ERBFunction(gamma=2.0)(0.3, 4)
    with pytest.raises(ValueError, match=r"alpha \+ beta"):  # p = 1.5: B''' unbounded at mu
        ERBFunction(alpha=0.5, beta=1.0)(0.3, 3)
    ERBFunction(alpha=0.5, beta=1.0)(0.3, 2)  # p > 1: B'' continuous, allowed
    with pytest.raises(ValueError):
        bfunction_from_json({"kind": "nurbs"})
    with pytest.raises(ValueError, match="order"):
        bfunction_from_json({"kind": "beta"})
