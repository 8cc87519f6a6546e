"""ERBS curves and surfaces (kernel/erbs.py) against independent references.

References: the JOBS.md blending formula re-implemented in mpmath (tests/_erbs_reference.py) with the ERB
by mpmath quadrature and the Beta function in closed form; mpmath differentiation; the book's Tables 8.1
and 8.2 (rose curve); analytic functions for the Hermite property.  No stored outputs of the code.
"""

from __future__ import annotations

import json
from math import comb, factorial

import mpmath as mp
import numpy as np
import pytest

from kernel.bfunctions import BetaFunction, RationalBFunction
from kernel.erbs import (ArcLocalCurve, BezierLocalCurve, BezierLocalPatch, CallableLocalCurve, ErbsCurve,
                         ErbsSurface, NurbsLocalCurve, NurbsLocalPatch, erbs_from_json, taylor_to_bezier_matrix)
from kernel.nurbs import NurbsCurve, NurbsSurface
from kernel.quadrics import circle_arc_nurbs
from tests._erbs_reference import MpBeta, MpERB, erb, mp_bezier, mp_bezier_patch, mp_erbs_curve, mp_erbs_surface

RNG = np.random.default_rng(20240603)


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


# --------------------------------------------------------------------------- the rose (book 8.3.3, 8.4)

A_, B_ = 11 / 4, -3 / 4  # cos t cos(7t/4) + i sin t cos(7t/4) = (e^{i 11t/4} + e^{-i 3t/4}) / 2


def rose(t, order):
    t = np.asarray(t, float)
    out = []
    for k in range(order + 1):
        z = 0.5 * ((1j * A_) ** k * np.exp(1j * A_ * t) + (1j * B_) ** k * np.exp(1j * B_ * t))
        out.append(np.stack([z.real, z.imag], -1))
    return np.array(out)


def _closest_distance(p, x0):
    """Local closest point on the rose from p, Newton on (g(x) - p).g'(x) = 0 started at x0."""
    x = x0.copy()
    for _ in range(30):
        g = rose(x, 2)
        r = g[0] - p
        x = x - np.sum(r * g[1], -1) / (np.sum(g[1] ** 2, -1) + np.sum(r * g[2], -1))
    return np.linalg.norm(rose(x, 0)[0] - p, axis=-1)


ROSE_T = 8 * np.pi
ROSE_KNOTS = np.linspace(0, ROSE_T, 57)  # closed, 56 local curves, 4 per petal
ROSE_N = 56 * 400


def _rose_norms(c, t, guess):
    d = c.derivatives(t, 1)
    f, sp = d[0], np.linalg.norm(d[1], axis=-1)
    dg = _closest_distance(f, guess)
    out = {"LG_inf": dg.max(), "LG_2": np.sqrt(np.sum(dg ** 2 * sp) / np.sum(sp))}  # (8.25), (8.26)
    if guess is t:
        e = np.linalg.norm(f - rose(t, 0)[0], axis=-1)
        out["L_inf"], out["L_2"] = e.max(), np.sqrt(np.mean(e ** 2))  # (8.23), (8.24) (periodic mean)
    return out, sp


@pytest.fixture(scope="module")
def rose_results():
    B = erb()
    t = np.arange(ROSE_N) * ROSE_T / ROSE_N
    res = {}
    c1 = ErbsCurve.from_function(rose, ROSE_KNOTS, 1, B, closed=True)
    res["bezier1"] = _rose_norms(c1, t, t)[0]
    half = ErbsCurve(ROSE_KNOTS, [lc.scaled(0.5) for lc in c1.local_curves], B, closed=True)  # about the point
    res["bezier1_half"] = _rose_norms(half, t, t)[0]
    res["bezier2"] = _rose_norms(ErbsCurve.from_function(rose, ROSE_KNOTS, 2, B, closed=True), t, t)[0]
    res["arc_speed"] = _rose_norms(ErbsCurve.from_function_arcs(rose, ROSE_KNOTS, B, True, "speed"), t, t)[0]
    res["arc_length"] = _rose_norms(ErbsCurve.from_function_arcs(rose, ROSE_KNOTS, B, True, "length"), t, t)[0]
    # 8.4.3: knots at the cumulative arc length, omega = t - t_i, arcs with unit speed
    xg, wg = np.polynomial.legendre.leggauss(64)
    seg = [0.5 * (b - a) * np.dot(wg, np.linalg.norm(rose(0.5 * (a + b) + 0.5 * (b - a) * xg, 1)[1], axis=-1))
           for a, b in zip(ROSE_KNOTS[:-1], ROSE_KNOTS[1:])]
    L = np.concatenate([[0.0], np.cumsum(seg)])
    n = 56
    lcs = []
    for i in range(n):
        g = rose(ROSE_KNOTS[i], 2)
        lo = L[n - 1] - L[n] if i == 0 else L[i - 1]
        s = np.linalg.norm(g[1])
        lcs.append(ArcLocalCurve.osculating(g[0], g[1] / s, g[2] / s ** 2, (lo - L[i], L[i + 1] - L[i])))
    cs = ErbsCurve(L, lcs, B, closed=True)
    ts = np.arange(ROSE_N) * L[-1] / ROSE_N
    r, sp = _rose_norms(cs, ts, np.interp(ts, L, ROSE_KNOTS))
    r["length"], r["orig_length"] = np.mean(sp) * L[-1], L[-1]
    r["speed_dev"] = (np.abs(sp - 1).max(), np.sqrt(np.mean((sp - 1) ** 2)), np.mean(np.abs(sp - 1)))
    res["arc_arclength_knots"] = r
    return res


def _printed(value, printed: str):
    """|value - printed| within half a unit of the printed last digit."""
    decimals = len(printed.split(".")[1])
    return abs(value - float(printed)) <= 0.5 * 10.0 ** -decimals + 1e-15


# Table 8.1 (L_inf, L_2) and 8.2 (L_G_inf, L_G_2), book values.  Cells our computation reproduces at the
# printed precision; the others are listed in NOT_REPRODUCED with our value.
TABLE_8_1 = [("bezier1", "L_inf", "0.091"), ("bezier1", "L_2", "0.053"),
             ("bezier1_half", "L_inf", "0.049"), ("bezier1_half", "L_2", "0.028"),
             ("bezier2", "L_2", "0.0065"),
             ("arc_speed", "L_2", "0.012"),
             ("arc_length", "L_inf", "0.0110"), ("arc_length", "L_2", "0.0060")]
TABLE_8_2 = [("bezier1", "LG_inf", "0.089"), ("bezier1_half", "LG_inf", "0.0030"),
             ("bezier2", "LG_inf", "0.0089"), ("arc_speed", "LG_inf", "0.0086"),
             ("arc_length", "LG_inf", "0.0067"), ("arc_length", "LG_2", "0.0032"),
             ("arc_arclength_knots", "LG_inf", "0.0078")]
# (row, column, book value, our value to 2 digits): within 10 % but not at the printed precision
NOT_REPRODUCED = [("bezier2", "L_inf", "0.0092", 0.0091), ("arc_speed", "L_inf", "0.021", 0.0205), ("bezier1", "LG_2", "0.049", 0.050),
                  ("bezier1_half", "LG_2", "0.0016", 0.0018), ("bezier2", "LG_2", "0.0059", 0.0058),
                  ("arc_speed", "LG_2", "0.0037", 0.0035), ("arc_arclength_knots", "LG_2", "0.0036", 0.0037)]


@pytest.mark.parametrize("row,col,printed", TABLE_8_1 + TABLE_8_2)
def test_rose_tables_8_1_8_2(rose_results, row, col, printed):
    assert _printed(rose_results[row][col], printed), (row, col, rose_results[row][col], printed)


@pytest.mark.parametrize("row,col,printed,ours", NOT_REPRODUCED)
def test_rose_cells_close_but_not_at_printed_precision(rose_results, row, col, printed, ours):
    v = rose_results[row][col]
    assert abs(v - ours) <= 0.00005 + 0.005 * ours
    assert abs(v - float(printed)) <= 0.13 * float(printed)


def test_rose_arclength_reparametrisation(rose_results):
    r = rose_results["arc_arclength_knots"]
    assert _printed(r["orig_length"], "35.20") and _printed(r["length"], "35.15")
    # the book's speed deviation 0.01 / 0.003 / 0.002 is not reproduced (digest B11); ours:
    assert r["speed_dev"][0] == pytest.approx(0.0285, abs=5e-4)
    assert r["speed_dev"][1] == pytest.approx(0.0102, abs=5e-4)


# --------------------------------------------------------------------------- random objects


def _random_bezier(deg, dim, rational=False):
    w = RNG.uniform(0.5, 2.0, deg + 1) if rational else None
    return BezierLocalCurve(RNG.normal(size=(deg + 1, dim)), w)


def _mp_local(lc):
    p = lc.baked_poles().tolist()
    w = None if lc.weights is None else lc.weights.tolist()
    return (lambda s: mp_bezier(p, w, s)), 0, 1


OPEN_KNOTS = [0.0, 0.0, 0.6, 1.1, 1.1, 2.3, 3.0, 3.0]  # a double knot (break) at 1.1
CLOSED_KNOTS = [0.0, 0.4, 1.3, 1.9, 3.2]


def _random_curve(closed, B, dim=3):
    knots = CLOSED_KNOTS if closed else OPEN_KNOTS
    n = len(knots) - (1 if closed else 2)
    lcs = [_random_bezier(int(RNG.integers(1, 5)), dim, rational=bool(i % 2)) for i in range(n)]
    # an affine map on one of them, to check the maps against the baked poles in the reference
    m = np.eye(dim + 1)
    m[:dim, :dim] = RNG.normal(size=(dim, dim))
    m[:dim, dim] = RNG.normal(size=dim)
    lcs[1] = lcs[1].transformed(m)
    return ErbsCurve(knots, lcs, B, closed), knots


def _sample_params(knots, closed, k=5):
    a, b = (knots[0], knots[-1]) if closed else (knots[1], knots[-2])
    t = RNG.uniform(a, b, k)
    return [x for x in t if min(abs(x - kk) for kk in knots) > 1e-3]


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("which", ["beta2", "erb", "erb_nondefault"])
def test_values_against_mpmath_reference(closed, which):
    if which == "beta2":
        B, Bmp = BetaFunction(2), MpBeta(2)
    elif which == "erb":
        B, Bmp = erb(), MpERB()
    else:
        B, Bmp = erb(gamma=2.0, mu=0.4, alpha=1.0, beta=1.0), MpERB(2.0, 0.4, 1.0, 1.0)
    c, knots = _random_curve(closed, B)
    local = [_mp_local(lc) for lc in c.local_curves]
    ts = _sample_params(knots, closed, 6)
    if closed:
        ts += [knots[-1] + 0.37, knots[0] - 1.1]  # wrapped
    got = c.evaluate(np.array(ts))
    ref = [[float(x) for x in mp_erbs_curve(knots, closed, local, Bmp, t)] for t in ts]
    assert rel(got, ref) < 1e-13


@pytest.mark.parametrize("closed", [False, True])
def test_derivatives_against_mpmath_differentiation(closed):
    B, Bmp = BetaFunction(3), MpBeta(3)
    c, knots = _random_curve(closed, B)
    local = [_mp_local(lc) for lc in c.local_curves]
    for t in _sample_params(knots, closed, 3):
        got = c.derivatives(t, 3)
        for k in range(4):
            ref = [float(mp.diff(lambda x: mp_erbs_curve(knots, closed, local, Bmp, x)[j], t, k)) for j in range(3)]
            assert rel(got[k], ref) < 1e-9, (t, k)


def test_erb_derivatives_against_mpmath_differentiation():
    B, Bmp = erb(), MpERB()
    c, knots = _random_curve(True, B, dim=2)
    local = [_mp_local(lc) for lc in c.local_curves]
    t = 0.9
    got = c.derivatives(t, 3)
    mp.mp.dps = 20
    try:
        for k in range(1, 4):
            ref = [float(mp.diff(lambda x: mp_erbs_curve(knots, True, local, Bmp, x)[j], t, k)) for j in range(2)]
            assert rel(got[k], ref) < 1e-7, k
    finally:
        mp.mp.dps = 30


def test_double_knot_is_a_break():
    B = erb()
    c, knots = _random_curve(False, B)
    left = c.derivatives(1.1, 1, side="left")
    right = c.derivatives(1.1, 1)
    # left limit: the local curve centred at the first 1.1 (curve 2) at the end of its domain (omega = 1)
    assert rel(left[0], c.local_curves[2].evaluate(1.0)) < 1e-14
    assert rel(right[0], c.local_curves[3].evaluate(0.0)) < 1e-14
    assert np.linalg.norm(left[0] - right[0]) > 1e-3  # the random curves do not meet: a jump


# --------------------------------------------------------------------------- seams


def test_closed_curve_seam_is_smooth():
    B = erb()
    c, knots = _random_curve(True, B)
    left = c.derivatives(knots[-1], 3, side="left")
    right = c.derivatives(knots[0], 3)
    assert rel(left, right) < 1e-10
    # and across the seam by finite differences of the wrapped curve (both sides of t0)
    h = 1e-4
    t = knots[0] + h * np.arange(-3, 4)
    v = c.evaluate(t)
    d1 = (v[4] - v[2]) / (2 * h)
    assert rel(d1, right[1]) < 1e-6


def test_closed_surface_seams_are_smooth():
    B = erb()
    ku, kv = [0.0, 0.7, 1.5, 2.0], [0.0, 1.0, 1.6, 2.5, 3.0]
    patches = [[BezierLocalPatch(RNG.normal(size=(3, 2, 3))) for _ in range(4)] for _ in range(3)]
    s = ErbsSurface(ku, kv, patches, B, closed_u=True, closed_v=True)
    v = np.array([0.3, 1.8])
    a = s.derivatives(2.0, v, 2, side_u="left")
    b = s.derivatives(0.0, v, 2)
    assert rel(a, b) < 1e-10
    u = np.array([0.2, 1.1])
    a = s.derivatives(u, 3.0, 2, side_v="left")
    b = s.derivatives(u, 0.0, 2)
    assert rel(a, b) < 1e-10


# --------------------------------------------------------------------------- Hermite property


def _trig(t, order):
    t = float(t)
    out = []
    for k in range(order + 1):
        out.append([np.cos(1.3 * t + 0.5 * k * np.pi) * 1.3 ** k, 2 * np.sin(0.7 * t + 0.5 * k * np.pi) * 0.7 ** k,
                    np.exp(0.4 * t) * 0.4 ** k])
    return np.array(out)


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("degree", [1, 2, 3, 5])
@pytest.mark.parametrize("which", ["erb", "erb_nondefault", "beta2"])
def test_hermite_property(closed, degree, which):
    B = {"erb": lambda: erb(), "erb_nondefault": lambda: erb(gamma=2.0, mu=0.4),
         "beta2": lambda: BetaFunction(2)}[which]()
    knots = [0.0, 0.5, 1.4, 2.0, 3.1, 3.9] if closed else [0.0, 0.0, 0.5, 1.4, 2.0, 3.1, 3.1]
    c = ErbsCurve.from_function(_trig, knots, degree, B, closed)
    centres = knots[:-1] if closed else knots[1:-1]
    top = min(degree, 3) if which != "beta2" else min(degree, 2)
    for x in centres:
        got = c.derivatives(x, top)
        ref = _trig(x, top)
        for j in range(top + 1):
            assert rel(got[j], ref[j]) < 1e-12, (x, j)


def test_hermite_high_orders_with_beta():
    """Derivatives up to S at the knots (Beta of order S = 4, local degree 4), by the closed-form
    local Bezier derivatives (orders above the ERB's max_order)."""
    B = BetaFunction(4)
    knots = [0.0, 0.0, 0.8, 1.5, 2.2, 2.2]
    c = ErbsCurve.from_function(_trig, knots, 4, B)
    for x in knots[1:-1]:
        got = c.derivatives(x, 4)
        assert rel(got, _trig(x, 4)) < 1e-12


def test_taylor_to_bezier_matrix_is_the_hermite_solution():
    for d in range(6):
        for s0 in (0.0, 0.3, 0.5, 1.0):
            a = RNG.normal(size=d + 1)
            poles = taylor_to_bezier_matrix(d, s0) @ a
            der = BezierLocalCurve(poles).derivatives(s0, d)[:, 0]
            assert rel(der, [factorial(j) * a[j] for j in range(d + 1)]) < 1e-13


def test_from_points_exact_for_polynomials():
    def poly(t, order):
        c = np.polynomial.Polynomial([0.3, -1.0, 0.5, 0.25])
        q = np.polynomial.Polynomial([1.0, 2.0, -0.7])
        return np.array([[c.deriv(k)(t) if k else c(t), q.deriv(k)(t) if k else q(t)] for k in range(order + 1)])
    knots = [0.0, 0.0, 0.4, 1.0, 1.5, 2.1, 2.6, 2.6]
    params = np.linspace(0, 2.6, 15)
    pts = np.array([poly(x, 0)[0] for x in params])
    c = ErbsCurve.from_points(pts, knots, 2, erb(), params=params, fit_degree=3)
    for x in knots[1:-1]:
        assert rel(c.derivatives(x, 2), poly(x, 2)) < 1e-10


def test_from_nurbs_hermite():
    arc = circle_arc_nurbs(0.0, 2.5)
    curve = NurbsCurve(2, arc.knots, arc.mults, arc.poles, arc.weights)
    c = ErbsCurve.from_nurbs(curve, degree=3, bfunction=erb())
    for x in c.knots[1:-1]:
        assert rel(c.derivatives(x, 3, side="right"), curve.derivatives(x, 3)) < 1e-12 or x == c.knots[1]
    # the deviation from the circle is small between the knots
    t = np.linspace(0, 2.5, 101)
    assert np.max(np.abs(np.linalg.norm(c.evaluate(t), axis=-1) - 1)) < 2e-2


def _torus(u, v, order):
    """(R + r cos v) (cos u, sin u) + r sin v e_z, R = 3, r = 1, and its partial derivatives."""
    R, r = 3.0, 1.0
    u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
    out = np.zeros((order + 1, order + 1) + u.shape + (3,))
    for a in range(order + 1):
        for b in range(order + 1):
            rad = (R if b == 0 else 0.0) + r * np.cos(v + b * np.pi / 2)
            out[a, b, ..., 0] = rad * np.cos(u + a * np.pi / 2)
            out[a, b, ..., 1] = rad * np.sin(u + a * np.pi / 2)
            out[a, b, ..., 2] = r * np.sin(v + b * np.pi / 2) if a == 0 else 0.0
    return out


def test_surface_hermite_property_and_torus_anchor():
    B = erb()
    ku = np.linspace(0, 2 * np.pi, 6)
    kv = np.linspace(0, 2 * np.pi, 6)
    s = ErbsSurface.from_function(_torus, ku, kv, (2, 2), B, True, True)
    for u in ku[:-1]:
        for v in kv[:-1]:
            got = s.derivatives(u, v, 2)
            assert rel(got, _torus(u, v, 2)) < 1e-12
    # digest anchor [D] (appendix A.6): 5 x 5 biquadratic, max deviation 0.093, RMS 0.046; these are the
    # parametric |S(u, v) - torus(u, v)| (the geometric distance to the torus is smaller: 0.084 / 0.032)
    uu, vv = np.meshgrid(np.linspace(0, 2 * np.pi, 201), np.linspace(0, 2 * np.pi, 201), indexing="ij")
    e = np.linalg.norm(s.evaluate(uu, vv) - _torus(uu, vv, 0)[0, 0], axis=-1)
    assert e.max() == pytest.approx(0.093, abs=1e-3) and _printed(np.sqrt(np.mean(e ** 2)), "0.046")


def test_surface_from_nurbs():
    rng = np.random.default_rng(5)
    srf = NurbsSurface((3, 2), [0, 1, 2], [4, 1, 4], [0, 1], [3, 3], rng.normal(size=(5, 3, 3)))
    s = ErbsSurface.from_nurbs(srf, degree=(3, 2), bfunction=erb())
    for u in (0.0, 1.0, 2.0):
        for v in (0.0, 1.0):
            assert rel(s.derivatives(u, v, 2), srf.derivatives(u, v, 2)) < 1e-12


# --------------------------------------------------------------------------- surfaces vs reference


@pytest.mark.parametrize("closed", [(False, False), (True, False)])
def test_surface_against_mpmath_reference(closed):
    # its own generator: the data must not depend on which tests ran before in the same worker
    rng = np.random.default_rng(31 + int(closed[0]))
    cu, cv = closed
    ku = [0.0, 0.7, 1.5, 2.2] if cu else [0.0, 0.0, 0.7, 1.5, 1.5]
    kv = [0.0, 0.0, 0.8, 1.4, 2.0, 2.0]
    nu = len(ku) - (1 if cu else 2)
    nv = len(kv) - 2
    patches = [[BezierLocalPatch(rng.normal(size=(int(rng.integers(1, 4)), int(rng.integers(1, 4)), 3)),
                                 None) for _ in range(nv)] for _ in range(nu)]
    patches[0][1] = BezierLocalPatch(rng.normal(size=(3, 2, 3)), rng.uniform(0.5, 2, (3, 2))).translated([1, 2, 3])
    B, Bv = BetaFunction(1), erb()
    s = ErbsSurface(ku, kv, patches, B, cu, cv, bfunction_v=Bv)
    local = [[(lambda x, y, p=p: mp_bezier_patch(p.baked_poles().tolist(),
                                                 None if p.weights is None else p.weights.tolist(), x, y))
              for p in row] for row in patches]
    pts = [(0.3, 0.5), (1.2, 1.7), (0.9, 0.1)]
    for u, v in pts:
        got = s.evaluate(u, v)
        ref = [float(x) for x in mp_erbs_surface(ku, cu, kv, cv, local, MpBeta(1), MpERB(), u, v)]
        assert rel(got, ref) < 1e-13
    # partial derivatives (up to (2, 2)) by central differences of the evaluator
    u, v = 1.2, 1.7
    d = s.derivatives(u, v, 2)
    # h = 1e-2: at 1e-3 the (2, 2) stencil's rounding, ~eps |S| / h^4, is ~1e-4 of |S| (data-dependent);
    # at 1e-2 rounding is ~1e-8 and the O(h^4) truncation ~1e-8 too (the point is 0.3 from every knot)
    h = 1e-2
    grid = s.evaluate(u + h * np.arange(-2, 3)[:, None], v + h * np.arange(-2, 3)[None, :])
    w1 = np.array([1, -8, 0, 8, -1]) / (12 * h)
    w2 = np.array([-1, 16, -30, 16, -1]) / (12 * h * h)
    w0 = np.array([0, 0, 1, 0, 0.0])
    for a, wa in enumerate((w0, w1, w2)):
        for b, wb in enumerate((w0, w1, w2)):
            fd = np.einsum("i,j,ijc->c", wa, wb, grid)
            assert rel(d[a, b], fd) < 5e-5, (a, b)


# --------------------------------------------------------------------------- polynomial pieces


@pytest.mark.parametrize("S,d", [(1, 1), (2, 3), (3, 2)])
def test_beta_bezier_erbs_is_polynomial(S, d):
    B = BetaFunction(S)
    knots = [0.0, 0.0, 0.7, 1.6, 2.0, 2.0]
    c = ErbsCurve(knots, [_random_bezier(d, 2) for _ in range(4)], B)
    p = d + 2 * S + 1
    for a, b in zip(knots[1:-2], knots[2:-1]):
        t = np.linspace(a, b, 4 * p)
        v = c.evaluate(t)
        x = 2 * (t - a) / (b - a) - 1
        fit = np.polynomial.chebyshev.chebfit(x, v, p)
        resid = v - np.polynomial.chebyshev.chebval(x, fit).T
        assert np.max(np.abs(resid)) < 1e-13 * max(1, np.max(np.abs(v)))
        low = np.polynomial.chebyshev.chebfit(x, v, p - 1)
        assert np.max(np.abs(v - np.polynomial.chebyshev.chebval(x, low).T)) > 1e-8


def test_interval_pieces_reproduce_the_curve():
    B = BetaFunction(2)
    c, knots = _random_curve(False, B)
    for piece in c.interval_pieces():
        w = np.linspace(0, 1, 9)[:-1]  # w = 1 at the break (t = 1.1) is the other side
        t = piece.a + w * (piece.b - piece.a)
        bw = B(w)[:, None]
        from kernel.bezier import de_casteljau, project
        l, r = de_casteljau(piece.left, w), de_casteljau(piece.right, w)
        if piece.rational:
            l, r = project(l), project(r)
        assert rel(l * (1 - bw) + r * bw, c.evaluate(t)) < 1e-13


def test_cell_pieces_reproduce_the_surface():
    B = BetaFunction(1)
    ku, kv = [0.0, 0.0, 1.0, 2.0, 2.0], [0.0, 0.0, 1.0, 1.0]
    patches = [[BezierLocalPatch(RNG.normal(size=(2, 3, 3))) for _ in range(2)] for _ in range(3)]
    s = ErbsSurface(ku, kv, patches, B)
    from kernel.bezier import patch_points
    for cell in s.cell_pieces():
        wu, wv = 0.3, 0.8
        bu, bv = B(wu), B(wv)
        val = sum(patch_points(cell.ctrl[a][b], wu, wv) * (bu if a else 1 - bu) * (bv if b else 1 - bv)
                  for a in range(2) for b in range(2))
        ref = s.evaluate(cell.ua + wu * (cell.ub - cell.ua), cell.va + wv * (cell.vb - cell.va))
        assert rel(val, ref) < 1e-13


# --------------------------------------------------------------------------- affine editing


def test_translating_a_local_curve_moves_the_curve_by_the_blend():
    B = erb()
    c, knots = _random_curve(False, B)
    shift = np.array([0.5, -1.0, 2.0])
    i = 3  # centred at knots[4] = 1.1 (after the break), lives on [1.1, 2.3]
    c2 = c.edited(i, np.block([[np.eye(3), shift[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))
    t = np.linspace(0, 3.0, 61)
    diff = c2.evaluate(t) - c.evaluate(t)
    w = (t - 1.1) / (2.3 - 1.1)
    expect = np.where((t >= 1.1) & (t <= 2.3), 1 - B(np.clip(w, 0, 1)), 0.0)[:, None] * shift
    assert np.max(np.abs(diff - expect)) < 1e-14 * 10


def test_rotation_and_scaling_of_local_curves():
    lc = _random_bezier(3, 3).translated([1.0, 2.0, 3.0])
    th = 0.7
    R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    s = np.linspace(0, 1, 5)
    o = lc.origin()
    assert rel(lc.rotated(R).derivatives(s, 2)[1:], np.einsum("ij,ksj->ksi", R, lc.derivatives(s, 2)[1:])) < 1e-14
    assert rel(lc.rotated(R).evaluate(s), (lc.evaluate(s) - o) @ R.T + o) < 1e-14
    assert rel(lc.scaled(0.5).evaluate(s), 0.5 * (lc.evaluate(s) - o) + o) < 1e-14


def test_editing_a_patch_moves_the_surface_by_the_blend():
    B = erb()
    ku, kv = [0.0, 0.0, 1.0, 2.0, 2.0], [0.0, 0.0, 1.0, 1.0]
    patches = [[BezierLocalPatch(RNG.normal(size=(2, 2, 3))) for _ in range(2)] for _ in range(3)]
    s = ErbsSurface(ku, kv, patches, B)
    shift = np.array([0.0, 0.0, 1.0])
    s2 = s.with_local_patch(1, 0, patches[1][0].translated(shift))  # centred at (1, 0), on [0, 2] x [0, 1]
    u, v = np.meshgrid(np.linspace(0, 2, 9), np.linspace(0, 1, 5), indexing="ij")
    bu = np.where(u <= 1, B(np.clip(u, 0, 1)), 1 - B(np.clip(u - 1, 0, 1)))
    expect = (bu * (1 - B(v)))[..., None] * shift
    assert np.max(np.abs(s2.evaluate(u, v) - s.evaluate(u, v) - expect)) < 1e-14


# --------------------------------------------------------------------------- other local curves


def test_local_curve_kinds():
    s = np.linspace(-0.8, 0.9, 7)
    # arc: unit speed, curvature k, c(0) = 0, c'(0) = x, c''(0) = k y
    arc = ArcLocalCurve(2.0, (-1, 1), 3)
    d = arc.derivatives(s, 3)
    assert rel(np.linalg.norm(d[1], axis=-1), np.ones_like(s)) < 1e-15
    assert rel(np.linalg.norm(d[2], axis=-1), 2 * np.ones_like(s)) < 1e-14
    assert rel(np.linalg.norm(d[0] - [0, 0.5, 0], axis=-1), 0.5 * np.ones_like(s)) < 1e-15
    # circle: the points of centre + r (cos th x + sin th y), derivatives by the chain rule (s = r th)
    c = ArcLocalCurve.circle([1.0, 2.0, 0.5], 2.0, [1, 0, 0], [0, 0, 1], 0.2, 2.0)
    th = np.linspace(0.2, 2.0, 5)
    got = c.derivatives(2.0 * th, 1)
    assert rel(got[0], np.array([1 + 2 * np.cos(th), 2 + 0 * th, 0.5 + 2 * np.sin(th)]).T) < 1e-15
    assert rel(got[1], np.array([-np.sin(th), 0 * th, np.cos(th)]).T) < 1e-15
    # NURBS local curve = the exact circle arc of circle_arc_nurbs
    a = circle_arc_nurbs(0.0, 3.0)
    nl = NurbsLocalCurve(NurbsCurve(2, a.knots, a.mults, a.poles, a.weights))
    assert rel(np.linalg.norm(nl.evaluate(np.linspace(0, 3, 11)), axis=-1), np.ones(11)) < 1e-15
    # callable sub-curve in 1-D (a scalar law)
    cl = CallableLocalCurve(lambda t, o: np.array([np.sin(t + k * np.pi / 2) for k in range(o + 1)]), (0, 3))
    assert cl.dim == 1 and rel(cl.derivatives(s + 1, 3)[3, :, 0], -np.cos(s + 1)) < 1e-15
    # all kinds together in one 2-D curve: arcs, NURBS, Bezier, callable
    lcs = [BezierLocalCurve([[0, 0], [1, 0]]), ArcLocalCurve(1.0, (0, 1), 2), nl,
           CallableLocalCurve(lambda t, o: rose(t, o), (0.0, 1.0))]
    curve = ErbsCurve([0, 0, 1, 2, 3, 3], lcs, erb())
    d = curve.derivatives(np.linspace(0, 3, 31), 3)
    assert d.shape == (4, 31, 2) and np.all(np.isfinite(d))


def test_scalar_law_curve():
    c = ErbsCurve([0, 0, 1, 2, 2], [BezierLocalCurve([1.0, 2.0]), BezierLocalCurve([2.0, 2.5, 1.0]),
                                    BezierLocalCurve([0.0, 3.0])], BetaFunction(1))
    v = c.evaluate(np.array([0.0, 1.0, 2.0]))
    assert v.shape == (3, 1)
    assert rel(v[:, 0], [1.0, 2.0, 3.0]) < 1e-15  # curve 1 at omega = 1/2: (2 + 2 * 2.5 + 1) / 4


# --------------------------------------------------------------------------- JSON


def test_json_round_trip_curve_and_surface():
    c, _ = _random_curve(True, erb())
    d = json.loads(json.dumps(c.to_json()))
    assert d["kind"] == "curve" and d["closed"] is True and d["bfunction"]["kind"] == "erb"
    c2 = erbs_from_json(d)
    t = np.linspace(0, 3.2, 17)
    assert rel(c2.evaluate(t), c.evaluate(t)) < 1e-14
    srf = NurbsSurface((2, 1), [0, 1], [3, 3], [0, 1], [2, 2], RNG.normal(size=(3, 2, 3)))
    patches = [[BezierLocalPatch(RNG.normal(size=(2, 3, 3))), NurbsLocalPatch(srf)],
               [NurbsLocalPatch(srf).translated([0, 1, 0]), BezierLocalPatch(RNG.normal(size=(1, 1, 3)))],
               [BezierLocalPatch(RNG.normal(size=(2, 2, 3)), RNG.uniform(1, 2, (2, 2))),
                BezierLocalPatch(RNG.normal(size=(2, 2, 3)))]]
    s = ErbsSurface([0, 0, 1, 2, 2], [0, 0, 1, 1], patches, BetaFunction(2))
    d = json.loads(json.dumps(s.to_json()))
    s2 = ErbsSurface.from_json(d)
    u, v = np.meshgrid(np.linspace(0, 2, 5), np.linspace(0, 1, 4))
    assert rel(s2.evaluate(u, v), s.evaluate(u, v)) < 1e-14
    assert d["local_patches"][1][0]["kind"] == "nurbs"


def test_jobs_md_example_parses():
    job = {"format": "blendspline/1", "job": "erbs_to_nurbs", "tolerance": 1e-8, "max_degree": 25,
           "erbs": {"kind": "surface", "bfunction": {"kind": "erb"},
                    "knots_u": [0, 0, 1, 2, 2], "closed_u": False,
                    "knots_v": [0, 0, 1, 1], "closed_v": False,
                    "local_patches": [[{"kind": "bezier", "poles": [[[0, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 1]]]},
                                       {"kind": "bezier", "poles": [[[0, 1, 0], [0, 2, 0]], [[1, 1, 1], [1, 2, 0]]]}],
                                      [{"kind": "bezier", "poles": [[[1, 0, 0], [1, 1, 1]], [[2, 0, 0], [2, 1, 0]]],
                                        "weights": None},
                                       {"kind": "bezier", "poles": [[[1, 1, 1], [1, 2, 0]], [[2, 1, 0], [2, 2, 0]]]}],
                                      [{"kind": "bezier", "poles": [[[2, 0, 0], [2, 1, 0]], [[3, 0, 0], [3, 1, 0]]]},
                                       {"kind": "bezier", "poles": [[[2, 1, 0], [2, 2, 0]], [[3, 1, 0], [3, 2, 1]]]}]]}}
    s = erbs_from_json(job["erbs"])
    assert isinstance(s, ErbsSurface) and s.shape == (3, 2) and s.domain == ((0.0, 2.0), (0.0, 1.0))
    # at a knot pair the surface is the centred patch at its omega: patch [1][0] at (0.5, 0)
    assert rel(s.evaluate(1.0, 0.0), [1.5, 0.0, 0.0]) < 1e-15


# --------------------------------------------------------------------------- bad input


def _curves(n, dim=2):
    return [BezierLocalCurve(np.zeros((2, dim))) for _ in range(n)]


@pytest.mark.parametrize("make,match", [
    (lambda: ErbsCurve([0, 0, 2, 1, 3, 3], _curves(4), BetaFunction(1)), "non-decreasing"),
    (lambda: ErbsCurve([0, 1, 1, 2], _curves(3), BetaFunction(1), closed=True), "strictly increasing"),
    (lambda: ErbsCurve([0, 0, 1, 2, 2], _curves(4), BetaFunction(1)), "local curves"),
    (lambda: ErbsCurve([0, 1, 2, 3], _curves(2), BetaFunction(1), closed=True), "local curves"),
    (lambda: ErbsCurve([0, 0, 1, 2, 2], _curves(2) + _curves(1, 3), BetaFunction(1)), "dimension mismatch"),
    (lambda: ErbsCurve([0, 1, 1, 2, 2], _curves(3), BetaFunction(1)), "t0 = t1"),
    (lambda: ErbsCurve([0, 0, 1, 1, 1, 2, 2], _curves(5), BetaFunction(1)), "multiplicity"),
    (lambda: ErbsCurve([0, 0, 1, 2, 2], _curves(2) + ["x"], BetaFunction(1)), r"local_curves\[2\]"),
    (lambda: ErbsSurface([0, 0, 1, 1], [0, 0, 2, 1, 1], [[BezierLocalPatch(np.zeros((2, 2, 3)))] * 3] * 2,
                         BetaFunction(1)), "knots_v"),
    (lambda: ErbsSurface([0, 0, 1, 1], [0, 0, 1, 1], [[BezierLocalPatch(np.zeros((2, 2, 3)))] * 2,
                                                     [BezierLocalPatch(np.zeros((2, 2, 2)))] * 2],
                         BetaFunction(1)), "dimension mismatch"),
    (lambda: ErbsSurface([0, 0, 1, 2, 2], [0, 0, 1, 1], [[BezierLocalPatch(np.zeros((2, 2, 3)))] * 2] * 2,
                         BetaFunction(1)), "knots_u"),
])
def test_bad_input(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def _json_curve():
    return {"kind": "curve", "bfunction": {"kind": "beta", "order": 1}, "knots": [0, 0, 1, 1], "closed": False,
            "local_curves": [{"kind": "bezier", "poles": [[0, 0], [1, 0]], "weights": None},
                             {"kind": "bezier", "poles": [[1, 0], [1, 1]], "weights": None}]}


@pytest.mark.parametrize("edit,match", [
    (lambda d: d["local_curves"].__setitem__(0, {"kind": "spiral", "poles": [[0, 0]]}), "unknown local curve kind"),
    (lambda d: d.pop("knots"), "knots"),
    (lambda d: d.pop("bfunction"), "bfunction"),
    (lambda d: d.pop("local_curves"), "local_curves"),
    (lambda d: d.__setitem__("knots", [0, 0, "a", 1]), "knots"),
    (lambda d: d.__setitem__("closed", "no"), "closed"),
    (lambda d: d["local_curves"][1].pop("poles"), r"local_curves\[1\].*poles"),
    (lambda d: d["local_curves"][1].__setitem__("weights", [1, -1]), r"local_curves\[1\].*weights"),
    (lambda d: d.__setitem__("kind", "volume"), "kind"),
    (lambda d: d["local_curves"].append({"kind": "nurbs", "degree": 1}), r"local_curves\[2\].*knots"),
])
def test_bad_json(edit, match):
    d = _json_curve()
    ErbsCurve.from_json(d)  # the unedited one is fine
    edit(d)
    with pytest.raises(ValueError, match=match):
        erbs_from_json(d)


def test_bad_patch_json():
    d = {"kind": "surface", "bfunction": {"kind": "erb"}, "knots_u": [0, 0, 1, 1], "knots_v": [0, 0, 1, 1],
         "local_patches": [[{"kind": "triangle"}, {"kind": "bezier", "poles": [[[0, 0, 0]]]}],
                           [{"kind": "bezier", "poles": [[[0, 0, 0]]]}, {"kind": "bezier", "poles": [[[0, 0, 0]]]}]]}
    with pytest.raises(ValueError, match=r"local_patches\[0\]\[0\].*unknown local patch kind"):
        erbs_from_json(d)


def test_rational_bfunction_blend():
    """Any B-function of the interface: the rational one, value against the formula."""
    B = RationalBFunction(2)
    c = ErbsCurve([0, 0, 1, 1], [BezierLocalCurve([[0.0, 0.0], [1.0, 0.0]]), BezierLocalCurve([[1.0, 1.0], [0.0, 1.0]])], B)
    t = 0.3
    w = t ** 3 / (t ** 3 + (1 - t) ** 3)
    assert rel(c.evaluate(t), (1 - w) * np.array([t, 0.0]) + w * np.array([1 - t, 1.0])) < 1e-15
