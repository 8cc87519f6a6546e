"""Certified ERB surrogates (kernel.erb_surrogate) against an independent mpmath reference (30 digits).

Reference: B(t) = S int_0^t phi with phi = exp(-gamma |s - mu|^(alpha+beta) / (s^alpha (1-s)^beta)),
integrated here cell by cell over a uniform grid of 20000 cells with 6-point Gauss-Legendre at 30 digits
(cumulative sum in mpmath, S = 1 / total), plus one extra Gauss-Legendre step from the grid point below
each breakpoint.  The true error max |B - p| is measured on the 20001 grid points plus the breakpoints
and must satisfy error <= bound <= tolerance.  Run with -s for the table of degrees and pieces.
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

from kernel.bfunctions import ERBFunction
from kernel.erb_surrogate import Surrogate, erb_surrogate
from kernel.errors import ToleranceUnreachableError

mp.mp.dps = 30

DEFAULT = (1.0, 0.5, 1.0, 1.0)
PARAMS = [DEFAULT, (2.0, 0.5, 1.0, 1.0), (1.0, 0.4, 1.0, 1.0)]
TOLS = [1e-3, 1e-5, 1e-7, 1e-9, 1e-10]
NGRID = 20000

# ------------------------------------------------------------------------------------------------
# mpmath reference
# ------------------------------------------------------------------------------------------------

_GL = None


def _gl_nodes():
    global _GL
    if _GL is None:
        from mpmath.calculus.quadrature import GaussLegendre

        nodes = GaussLegendre(mp.mp).calc_nodes(2, mp.mp.prec)  # 6 points on [-1, 1]
        _GL = ([x for x, _ in nodes], [w for _, w in nodes])
    return _GL


def _phi(s, P):
    gam, mu, a, b = P
    if s <= 0 or s >= 1:
        return mp.mpf(0)
    return mp.exp(-gam * abs(s - mu) ** (a + b) / (s**a * (1 - s) ** b))


def _cell(lo, hi, P):
    xs, ws = _gl_nodes()
    half = (hi - lo) / 2
    mid = (hi + lo) / 2
    return half * mp.fsum(w * _phi(mid + half * x, P) for x, w in zip(xs, ws))


_REF: dict = {}


def reference(P):
    """(grid floats, cumulative integrals int_0^t phi as mpf, S) for parameter set P."""
    if P not in _REF:
        Pm = tuple(mp.mpf(x) for x in P)
        grid = np.linspace(0.0, 1.0, NGRID + 1)
        cum = [mp.mpf(0)]
        for i in range(NGRID):
            cum.append(cum[-1] + _cell(mp.mpf(float(grid[i])), mp.mpf(float(grid[i + 1])), Pm))
        _REF[P] = (grid, cum, 1 / cum[-1], Pm)
        # sanity of the reference itself: the kernel's B (accurate to ~2e-15) agrees with it
        ref = [float(_REF[P][2] * c) for c in cum[::97]]
        assert np.max(np.abs(np.array(ref) - ERBFunction(*P)(grid[::97]))) < 1e-14
    return _REF[P]


def true_error(P, s: Surrogate) -> float:
    grid, cum, S, Pm = reference(P)
    pv = s(grid)
    err = max(abs(float(S * c - mp.mpf(float(v)))) for c, v in zip(cum, pv))
    for b in s.breakpoints:
        i = min(int(np.searchsorted(grid, b, side="right")) - 1, NGRID - 1)
        val = S * (cum[i] + _cell(mp.mpf(float(grid[i])), mp.mpf(float(b)), Pm))
        err = max(err, abs(float(val - mp.mpf(float(s(float(b)))))))
    return err


def _close(x, y, rel=1e-10):
    return abs(x - y) <= rel * max(abs(x), abs(y), 1.0)


# ------------------------------------------------------------------------------------------------
# accuracy: error <= bound <= tolerance
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("P", PARAMS, ids=["default", "gamma2", "mu0.4"])
def test_error_le_bound_le_tolerance(P):
    B = ERBFunction(*P)
    rows = []
    for tol in TOLS:
        s = erb_surrogate(B, tol)
        err = true_error(P, s)
        rows.append((tol, s.degree, s.n_pieces, s.continuity, s.bound, err))
        assert err <= s.bound <= tol, (P, tol, err, s.bound)
        assert s.method and s.tolerance == tol
    print(f"\nERB {P}:  tol -> degree, pieces, C^k, bound, true error (mpmath)")
    for r in rows:
        print("  %7.0e  deg %d  pieces %2d  C^%d  bound %.3e  error %.3e" % r)


# ------------------------------------------------------------------------------------------------
# structure: endpoints, flatness, continuity, symmetry, monotonicity
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("P", PARAMS, ids=["default", "gamma2", "mu0.4"])
@pytest.mark.parametrize("tol", [1e-5, 1e-10])
def test_structure(P, tol):
    B = ERBFunction(*P)
    s = erb_surrogate(B, tol)
    S = s.flat_order
    br = s.breakpoints
    assert br[0] == 0.0 and br[-1] == 1.0 and np.all(np.diff(br) > 0)
    assert len(s.pieces) == len(br) - 1
    assert all(len(c) == s.degree + 1 for c in s.pieces)
    assert s.degree <= 9 and s.continuity >= S
    # exact end conditions
    assert s(0.0) == 0.0 and s(1.0) == 1.0
    assert np.all(s.pieces[0][: S + 1] == 0.0)
    assert np.all(s.pieces[-1][-(S + 1):] == 1.0)
    for j in range(1, S + 1):
        assert s(0.0, j) == 0.0 and s(1.0, j) == 0.0
    # C^k at interior breakpoints from both sides (Bezier end derivatives of the two pieces)
    n = s.degree
    for i in range(1, len(br) - 1):
        L, R = np.asarray(s.pieces[i - 1]), np.asarray(s.pieces[i])
        hL, hR = br[i] - br[i - 1], br[i + 1] - br[i]
        for j in range(s.continuity + 1):
            dl = math.perm(n, j) * np.diff(L, j)[-1] / hL**j
            dr = math.perm(n, j) * np.diff(R, j)[0] / hR**j
            # 1e-10 relative, plus (orders >= 3 on short pieces) the floor of any float Bernstein form:
            # rounding the coefficients (|c| <= 1) by eps moves p^(j) at an end by <= perm(n, j) 2^j eps / h^j
            floor = 8 * math.perm(n, j) * 2**j * 2.2e-16 / min(hL, hR) ** j
            assert abs(dl - dr) <= 1e-10 * max(abs(dl), abs(dr), 1.0) + floor, (i, j, dl, dr)
            if j <= 2:
                assert _close(dl, dr), (i, j, dl, dr)
    # near-monotone (Hermite interpolation does not preserve monotonicity exactly): p lies within bound
    # of the increasing B, so p(t2) - p(t1) >= -2 bound; and p' >= 0 away from tiny dips
    t = np.linspace(0, 1, 4001)
    dips = np.diff(s(t))
    assert np.all(dips >= -2 * s.bound)
    print(f"\n{P} tol {tol:g}: worst monotonicity dip {min(0.0, dips.min()):.2e}")
    # vectorised evaluation agrees with scalar evaluation, derivative shapes
    assert s(t[:7]).shape == (7,) and isinstance(s(0.3), float)
    assert np.allclose([s(float(x)) for x in t[::500]], s(t[::500]), rtol=0, atol=0)
    if B.symmetric:
        x = np.arange(2049) / 4096.0  # 1 - x exact
        assert np.array_equal(s(1.0 - x), 1.0 - s(x))
        for k, c in enumerate(s.pieces[: s.n_pieces // 2]):
            assert np.array_equal(np.asarray(s.pieces[-1 - k]), 1.0 - np.asarray(c)[::-1])
        assert np.array_equal(br, 1.0 - br[::-1])


def test_derivatives_match_erb():
    B = ERBFunction()
    s = erb_surrogate(B, 1e-9)
    t = np.linspace(0, 1, 1001)
    assert np.max(np.abs(s(t, 1) - B(t, 1))) < 1e-6
    # Hermite data at the ERBS knots (t = 0, 1) reproduced exactly; at interior breakpoints only for
    # the Hermite-interpolation construction (the least-squares one leaves them free)
    for j in range(s.continuity + 1):
        assert s(0.0, j) == B(0.0, j) and s(1.0, j) == B(1.0, j)
    if s.method.startswith("hermite"):
        for j in range(s.continuity + 1):
            assert np.allclose(s(s.breakpoints, j), B(s.breakpoints, j), rtol=1e-10, atol=1e-12)


def test_flat_order_and_max_degree_options():
    B = ERBFunction()
    s3 = erb_surrogate(B, 1e-7, flat_order=3)
    assert s3.flat_order == 3 and s3.continuity >= 3 and s3.degree >= 7
    assert np.all(s3.pieces[0][:4] == 0.0) and np.all(s3.pieces[-1][-4:] == 1.0)
    s7 = erb_surrogate(B, 1e-7, max_degree=7)
    assert s7.degree <= 7 and s7.bound <= 1e-7
    c3 = erb_surrogate(B, 1e-4, max_degree=3)
    assert c3.degree == 3 and c3.flat_order == 1 and c3.bound <= 1e-4
    assert true_error(DEFAULT, c3) <= c3.bound
    # cache
    assert erb_surrogate(B, 1e-7, max_degree=7) is s7
    with pytest.raises(ValueError):
        erb_surrogate(B, 1e-7, max_degree=5, flat_order=3)


def test_as_bspline():
    B = ERBFunction()
    s = erb_surrogate(B, 1e-7)
    c = s.as_bspline()
    assert c.degree == s.degree and c.dim == 1
    assert np.array_equal(c.knots, s.breakpoints)
    assert list(c.mults) == [s.degree + 1] + [s.degree - s.continuity] * (s.n_pieces - 1) + [s.degree + 1]
    t = np.linspace(0, 1, 3001)
    assert np.max(np.abs(c.evaluate(t).ravel() - s(t))) < 1e-12
    S = s.flat_order
    assert np.all(c.poles[: S + 1] == 0.0) and np.all(c.poles[-(S + 1):] == 1.0)


# ------------------------------------------------------------------------------------------------
# errors
# ------------------------------------------------------------------------------------------------


def test_unreachable_tolerance():
    B = ERBFunction()
    with pytest.raises(ToleranceUnreachableError) as ei:
        erb_surrogate(B, 1e-15, max_degree=3)
    lim = ei.value.limit
    assert lim is not None and math.isfinite(lim) and lim > 1e-15
    with pytest.raises(ToleranceUnreachableError) as ei:
        erb_surrogate(ERBFunction(2.0, 0.5, 1.0, 1.0), 1e-14)
    assert math.isfinite(ei.value.limit)


@pytest.mark.parametrize("bad", [0.0, -1e-3, float("nan"), float("inf"), "x"])
def test_bad_tolerance(bad):
    with pytest.raises(ValueError):
        erb_surrogate(ERBFunction(), bad)


def test_bad_arguments():
    with pytest.raises(ValueError):
        erb_surrogate(ERBFunction(), 1e-3, max_degree=0)
    with pytest.raises(ValueError):
        erb_surrogate(ERBFunction(), 1e-3, max_degree=26)
    with pytest.raises(ValueError):
        erb_surrogate(ERBFunction(), 1e-3, flat_order=-1)


@pytest.mark.parametrize("P", PARAMS[1:], ids=["gamma2", "mu0.4"])
def test_second_derivative_used_by_the_certificate(P):
    """B'' entering the Hermite data and the bound agrees with mpmath (S phi' by mp.diff).

    Guards the work-around for kernel.bfunctions' fast path, which drops the factor gamma in B'' for
    symmetric alpha = beta = 1 sets asked for order <= 2.
    """
    from kernel.erb_surrogate import _derivatives

    B = ERBFunction(*P)
    _, _, S, Pm = reference(P)
    for t in (0.05, 0.2, 0.37, 0.61, 0.9):
        ref = S * mp.diff(lambda x: _phi(x, Pm), mp.mpf(t), 1)
        got = _derivatives(B, np.array([t]), 2)[2][0]
        assert abs(got - float(ref)) <= 1e-9 * abs(float(ref)) + 1e-12
    s = erb_surrogate(B, 1e-9)
    t = np.linspace(0.02, 0.98, 49)
    ref2 = np.array([float(S * mp.diff(lambda x: _phi(x, Pm), mp.mpf(float(x)), 1)) for x in t])
    assert np.max(np.abs(s(t, 2) - ref2)) < 1e-3 * np.max(np.abs(ref2))


@pytest.mark.parametrize("P", [(2.0, 0.3, 1.5, 2.5), (1.7, 0.5, 2.0, 2.0)])
def test_general_alpha_beta(P):
    """alpha, beta != 1 (the general closed forms and enclosure): bound <= tolerance and the error on a
    dense grid, against the kernel's B (accurate to ~2e-15), stays below the bound."""
    B = ERBFunction(*P)
    s = erb_surrogate(B, 1e-8)
    t = np.linspace(0.0, 1.0, 100001)
    err = np.max(np.abs(B(t) - s(t)))
    assert err <= s.bound + 1e-14 and s.bound <= 1e-8
    assert s(0.0) == 0.0 and s(1.0) == 1.0
    print(f"\nERB {P} tol 1e-8: degree {s.degree}, pieces {s.n_pieces}, bound {s.bound:.3e}, error {err:.3e}")


# ------------------------------------------------------------------------------------------------
# choice for a conversion (local_degree): fewest poles, C^(n-1) splines where they pay
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("P, tol", [(DEFAULT, 2.0**-8), ((1.0, 0.4, 1.0, 1.0), 2.0**-8), (DEFAULT, 1e-7)],
                         ids=["default-loose", "mu0.4-loose", "default-1e-7"])
def test_conversion_choice_fewest_poles_and_proven(P, tol):
    """With the conversion's local degree the surrogate is chosen for the fewest poles per ERBS interval
    (conversion_poles), among Hermite pieces and maximally smooth C^(n-1) splines of the top degree; the
    result is never worse than the Hermite choice, and error (mpmath) <= bound <= tolerance; a spline has
    exact end conditions, C^(n-1) joins and, for the symmetric ERB, exact mirror symmetry."""
    from kernel.erb_surrogate import conversion_poles

    B = ERBFunction(*P)
    s = erb_surrogate(B, tol, 8, local_degree=3)
    h = erb_surrogate(B, tol, 8)
    assert conversion_poles(s, 3) <= conversion_poles(h, 3)
    assert true_error(P, s) <= s.bound <= tol
    S = s.flat_order
    assert s(0.0) == 0.0 and s(1.0) == 1.0
    assert np.all(s.pieces[0][: S + 1] == 0.0) and np.all(s.pieces[-1][-(S + 1):] == 1.0)
    if tol > 1e-3:  # loose: the spline wins (13 vs 15 poles default, 9 vs 18 for mu = 0.4)
        assert "spline" in s.method and s.degree == 8 and s.continuity == 7
        assert conversion_poles(s, 3) < conversion_poles(h, 3)
    else:  # tight: C^7 splines need ~3.5x the pieces, the Hermite septic stays
        assert s is h
    n, br = s.degree, s.breakpoints
    for i in range(1, len(br) - 1):
        L, R = np.asarray(s.pieces[i - 1]), np.asarray(s.pieces[i])
        hL, hR = br[i] - br[i - 1], br[i + 1] - br[i]
        for j in range(min(s.continuity, n) + 1):
            dl = math.perm(n, j) * np.diff(L, j)[-1] / hL**j
            dr = math.perm(n, j) * np.diff(R, j)[0] / hR**j
            floor = 8 * math.perm(n, j) * 2**j * 2.2e-16 / min(hL, hR) ** j
            assert abs(dl - dr) <= 1e-10 * max(abs(dl), abs(dr), 1.0) + floor, (i, j, dl, dr)
    if B.symmetric:
        x = np.arange(2049) / 4096.0
        assert np.array_equal(s(1.0 - x), 1.0 - s(x))
    with pytest.raises(ValueError, match="local_degree"):
        erb_surrogate(B, tol, 8, local_degree=-1)


# ------------------------------------------------------------------------------------------------
# the shipped table of the default ERB (kernel/data/erb_default_surrogates.npz)
# ------------------------------------------------------------------------------------------------

# (max_degree, local_degree, k) with tolerance 2^(k/4): one of each construction in the table (least
# squares, C^(n-1) spline, single polynomial, Hermite interpolation), other budgets, an unreachable one
RECOMPUTE = [(8, 3, -80), (8, 3, -40), (8, 3, -20), (8, 3, -166), (6, 5, -60), (9, 2, -100), (7, 4, -130),
             (4, 7, -110)]


@pytest.fixture
def fresh_cache(monkeypatch):
    """An empty surrogate cache (restored empty afterwards); the table loaded anew."""
    import kernel.erb_surrogate as es

    es._CACHE.clear()
    monkeypatch.setattr(es, "_TABLE", None)
    yield es
    es._CACHE.clear()


def _stored(es, md, ld, k):
    """The table's answer for (default ERB, 2^(k/4), md, ld): a Surrogate or the unreachable limit."""
    try:
        return es.erb_surrogate(ERBFunction(), es.quarter_power(k), md, local_degree=ld)
    except ToleranceUnreachableError as exc:
        return exc.limit


def test_table_covers_the_converter_budgets(fresh_cache):
    """Every tolerance the converter can ask for (powers of 2^(1/4) from its 1/8 cap down to the
    certification floor) with every default budget is stored, and the stored budgets are the converter's."""
    import kernel.erbs_to_nurbs as e2n

    es = fresh_cache
    with np.load(es.TABLE_FILE) as z:
        assert [tuple(b) for b in z["budgets"]] == list(es._table_budgets())
        assert list(z["exponents"]) == list(es.TABLE_EXPONENTS)
    assert es.quarter_power(es.TABLE_EXPONENTS[-1]) == e2n.TOLERANCE_B_CAP
    assert es.quarter_power(es.TABLE_EXPONENTS[0]) >= es.CERT_FLOOR > es.quarter_power(es.TABLE_EXPONENTS[0] - 1)
    table = es._load_table()
    for md, ld in es._table_budgets():
        S = min(2, (md - 1) // 2)
        for k in es.TABLE_EXPONENTS:
            tol = es.quarter_power(k)
            assert tol == 2.0 ** (k / 4.0)
            assert (tol, md, S, ld) in table and (tol, md, S, -1) in table, (md, ld, k)
    # the converter's rounding of tolerance_B lands on the table's tolerances
    rng = np.random.default_rng(7)
    for budget, sens in zip(10.0 ** rng.uniform(-12, -3, 50), 10.0 ** rng.uniform(-4, 1, 50)):
        t = e2n._tolerance_b(budget, sens)
        assert t <= budget / sens and (t == e2n.TOLERANCE_B_CAP or
                                       t in {es.quarter_power(k) for k in es.TABLE_EXPONENTS} or t < es.CERT_FLOOR)


def test_table_entries_recomputed_from_scratch(fresh_cache):
    """Stored entries equal a computation from scratch (the table switched off): same construction,
    breakpoints and coefficients, and the same proven bound, so the table cannot silently go stale; the
    unreachable ones report the same limit."""
    es = fresh_cache
    stored = {key: _stored(es, *key) for key in RECOMPUTE}
    assert all(isinstance(s, float) or s.origin == "table" for s in stored.values())
    es._CACHE.clear()
    es._TABLE_ENABLED = False
    try:
        for key in RECOMPUTE:
            s, fresh = stored[key], _stored(es, *key)
            if isinstance(s, float):
                assert isinstance(fresh, float) and math.isclose(s, fresh, rel_tol=1e-9), key
                continue
            assert fresh.origin == "computed"
            assert (s.method, s.degree, s.continuity, s.flat_order, s.symmetric, s.n_pieces, s.tolerance) == (
                fresh.method, fresh.degree, fresh.continuity, fresh.flat_order, fresh.symmetric, fresh.n_pieces,
                fresh.tolerance), key
            assert np.allclose(s.breakpoints, fresh.breakpoints, rtol=0, atol=1e-15), key
            assert np.allclose(s.coefficients, fresh.coefficients, rtol=0, atol=1e-12), key
            assert math.isclose(s.bound, fresh.bound, rel_tol=1e-9), key
            assert s.bound <= s.tolerance
    finally:
        es._TABLE_ENABLED = True
    assert {type(s).__name__ for s in stored.values()} == {"Surrogate", "float"}
    assert {s.method.split(" ")[0] for s in stored.values() if not isinstance(s, float)} == {
        "lsq-hermite-data", "C^(n-1)", "single", "hermite-interpolation;"}


@pytest.mark.parametrize("key", [(8, 3, -80), (8, 3, -40), (9, 2, -100)])
def test_table_entries_against_mpmath(fresh_cache, key):
    """Stored surrogates against the mpmath reference: error <= stored bound <= tolerance."""
    s = _stored(fresh_cache, *key)
    assert s.origin == "table"
    assert true_error(DEFAULT, s) <= s.bound <= s.tolerance


def test_default_erb_conversion_uses_the_table(fresh_cache):
    """A default-ERB conversion (surface and curve) computes no surrogate: every one comes from the table;
    the conversion with the table switched off (all surrogates computed) gives the same NURBS and bound."""
    from kernel.erbs import BezierLocalCurve, ErbsCurve, ErbsSurface
    from kernel.erbs_to_nurbs import erbs_to_nurbs

    es = fresh_cache

    def f(u, v, order):
        out = np.zeros((order + 1, order + 1, 3))
        out[0, 0] = u, v, 0.0
        out[1, 0, 0] = out[0, 1, 1] = 1.0
        for a in range(order + 1):
            for b in range(order + 1):
                out[a, b, 2] += 0.3 * (2.0 ** a) * math.sin(2 * u + a * math.pi / 2) * (1.5 ** b) * math.cos(
                    1.5 * v + b * math.pi / 2)
        return out

    knots = np.array([0.0, 0.0, 1.0, 2.0, 3.0, 3.0])
    surface = ErbsSurface.from_function(f, knots, knots, degree=(3, 3))
    rng = np.random.default_rng(11)
    base = rng.normal(size=(4, 3))
    curve = ErbsCurve(knots, [BezierLocalCurve(base + 1e-3 * rng.normal(size=(4, 3))) for _ in range(4)],
                      ERBFunction())
    before = dict(es.STATS)
    got = [erbs_to_nurbs(surface, 1e-7), erbs_to_nurbs(curve, 1e-9)]
    assert es.STATS["computed"] == before["computed"]
    assert es.STATS["table"] > before["table"]
    assert all(s.origin == "table" for s in es._CACHE.values())
    es._CACHE.clear()
    es._TABLE_ENABLED = False
    try:
        ref = [erbs_to_nurbs(surface, 1e-7), erbs_to_nurbs(curve, 1e-9)]
    finally:
        es._TABLE_ENABLED = True
    assert es.STATS["computed"] > before["computed"]
    for (n1, c1), (n2, c2) in zip(got, ref):
        assert np.array_equal(n1.poles, n2.poles) and c1.bound == c2.bound and c1.method == c2.method
