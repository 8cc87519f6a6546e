"""kernel.bezier against an independent mpmath reference (Bernstein sums at 40 digits).

The reference evaluates ``sum_i C(n, i) (1 - t)^(n - i) t^i b_i`` directly (no de Casteljau), derivatives
by ``mpmath.diff`` of that polynomial, and blossoms from the subset formula
``B_i[x_1..x_n] = sum_{|S| = i} prod_{k in S} x_k prod_{k not in S} (1 - x_k)``.  Every test asserts a
numeric deviation bound relative to the control-point scale.
"""

from __future__ import annotations

from itertools import combinations
from math import comb

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kernel import bezier as bz
from kernel.nurbs import MAX_DEGREE

mp.mp.dps = 40
RTOL = 1e-13


# ----------------------------------------------------------------------------- mpmath reference


def mp_bezier(ctrl, t):
    """Bezier curve value at one t (mpf), any trailing shape flattened: list of mpf."""
    ctrl = np.asarray(ctrl, dtype=float)
    n = ctrl.shape[0] - 1
    flat = ctrl.reshape(n + 1, -1)
    t = mp.mpf(t) if not isinstance(t, mp.mpf) else t
    basis = [comb(n, i) * (1 - t) ** (n - i) * t ** i for i in range(n + 1)]
    return [mp.fsum(basis[i] * mp.mpf(float(flat[i, c])) for i in range(n + 1)) for c in range(flat.shape[1])]


def mp_curve_values(ctrl, ts):
    """Reference points as float array (len(ts), ncomp)."""
    return np.array([[float(x) for x in mp_bezier(ctrl, mp.mpf(float(t)))] for t in ts])


def mp_patch(ctrl, u, v):
    ctrl = np.asarray(ctrl, dtype=float)
    m, n = ctrl.shape[0] - 1, ctrl.shape[1] - 1
    flat = ctrl.reshape(m + 1, n + 1, -1)
    u = u if isinstance(u, mp.mpf) else mp.mpf(float(u))
    v = v if isinstance(v, mp.mpf) else mp.mpf(float(v))
    bu = [comb(m, i) * (1 - u) ** (m - i) * u ** i for i in range(m + 1)]
    bv = [comb(n, j) * (1 - v) ** (n - j) * v ** j for j in range(n + 1)]
    return [mp.fsum(bu[i] * bv[j] * mp.mpf(float(flat[i, j, c])) for i in range(m + 1) for j in range(n + 1))
            for c in range(flat.shape[2])]


def mp_patch_values(ctrl, us, vs):
    return np.array([[float(x) for x in mp_patch(ctrl, u, v)] for u, v in zip(us, vs)])


def mp_blossom(ctrl, args):
    ctrl = np.asarray(ctrl, dtype=float)
    n = ctrl.shape[0] - 1
    x = [mp.mpf(float(a)) for a in args]
    out = [mp.mpf(0)] * ctrl.shape[1]
    for i in range(n + 1):
        weight = mp.mpf(0)
        for subset in combinations(range(n), i):
            term = mp.mpf(1)
            for k in range(n):
                term *= x[k] if k in subset else 1 - x[k]
            weight += term
        out = [o + weight * mp.mpf(float(ctrl[i, c])) for c, o in enumerate(out)]
    return np.array([float(o) for o in out])


def scale_of(*arrays):
    return max(float(np.abs(np.asarray(a)).max()) for a in arrays)


def rel_dev(ours, ref, scale):
    return float(np.abs(np.asarray(ours) - np.asarray(ref)).max()) / scale


def random_ctrl(rng, n, dim=3):
    return rng.normal(size=(n + 1, dim)) * rng.uniform(0.5, 20)


def random_hom(rng, n, dim=3):
    return bz.to_homogeneous(rng.normal(size=(n + 1, dim)), rng.uniform(0.3, 3.0, n + 1))


# ----------------------------------------------------------------------------- evaluation


@pytest.mark.parametrize("n", range(0, 10))
def test_de_casteljau_matches_bernstein_sum(n):
    rng = np.random.default_rng(100 + n)
    ctrl = random_ctrl(rng, n)
    t = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 15), rng.uniform(-0.3, 1.3, 4)])
    ours = bz.de_casteljau(ctrl, t)
    assert ours.shape == (t.size, 3)
    assert rel_dev(ours, mp_curve_values(ctrl, t), scale_of(ctrl)) <= 4 * RTOL / 10  # 4e-14


def test_de_casteljau_shapes_and_scalar_functions():
    rng = np.random.default_rng(1)
    ctrl = rng.normal(size=(5,))
    t = rng.uniform(0, 1, (3, 4))
    ours = bz.de_casteljau(ctrl, t)
    assert ours.shape == (3, 4)
    ref = mp_curve_values(ctrl, t.ravel()).reshape(3, 4)
    assert rel_dev(ours, ref, scale_of(ctrl)) <= RTOL
    assert bz.de_casteljau(random_ctrl(rng, 3, 2), 0.5).shape == (2,)


@pytest.mark.parametrize("n", [0, 1, 2, 5, 9])
def test_bernstein_basis_matches_definition(n):
    t = np.linspace(0, 1, 13)
    ours = bz.bernstein_basis(n, t)
    ref = np.array([[float(comb(n, i) * (1 - mp.mpf(x)) ** (n - i) * mp.mpf(x) ** i) for i in range(n + 1)]
                    for x in t])
    assert np.abs(ours - ref).max() <= 1e-15
    assert np.abs(ours.sum(axis=-1) - 1).max() <= 1e-15


@pytest.mark.parametrize("n", [1, 2, 3, 6, 9])
def test_bezier_derivatives_match_mpmath_diff(n):
    rng = np.random.default_rng(200 + n)
    ctrl = random_ctrl(rng, n)
    t = rng.uniform(0, 1, 6)
    order = 3
    ours = bz.bezier_derivatives(ctrl, t, order)
    assert ours.shape == (order + 1, t.size, 3)
    for d in range(order + 1):
        ref = np.array([[float(mp.diff(lambda s, c=c: mp_bezier(ctrl, s)[c], mp.mpf(float(x)), d))
                         for c in range(3)] for x in t])
        scale = scale_of(ctrl) * max(1, n ** d)
        assert rel_dev(ours[d], ref, scale) <= RTOL, d


@pytest.mark.parametrize("n", [1, 2, 4, 7])
def test_rational_bezier_derivatives_match_mpmath(n):
    rng = np.random.default_rng(300 + n)
    hom = random_hom(rng, n)
    t = rng.uniform(0, 1, 5)
    ours = bz.rational_bezier_derivatives(hom, t, 2)

    def comp(s, c):
        v = mp_bezier(hom, s)
        return v[c] / v[-1]

    poles, _ = bz.from_homogeneous(hom)
    for d in range(3):
        ref = np.array([[float(mp.diff(lambda s, c=c: comp(s, c), mp.mpf(float(x)), d)) for c in range(3)]
                        for x in t])
        scale = max(scale_of(poles), np.abs(ref).max())
        assert rel_dev(ours[d], ref, scale) <= 10 * RTOL, d


def test_blossom_matches_subset_formula_and_diagonal():
    rng = np.random.default_rng(4)
    for n in (1, 2, 3, 5):
        ctrl = random_ctrl(rng, n)
        args = rng.uniform(-0.5, 1.5, (6, n))
        ours = bz.blossom(ctrl, args)
        ref = np.array([mp_blossom(ctrl, a) for a in args])
        assert rel_dev(ours, ref, scale_of(ctrl)) <= RTOL
        t = rng.uniform(0, 1)
        assert rel_dev(bz.blossom(ctrl, np.full(n, t)), bz.de_casteljau(ctrl, t), scale_of(ctrl)) <= RTOL


# ----------------------------------------------------------------------------- subdivision, restriction


@pytest.mark.parametrize("n", [1, 2, 3, 5, 9])
def test_subdivide_halves_reproduce_the_curve(n):
    rng = np.random.default_rng(400 + n)
    ctrl = random_ctrl(rng, n)
    c = rng.uniform(0.1, 0.9)
    left, right = bz.subdivide(ctrl, c)
    s = rng.uniform(0, 1, 12)
    scale = scale_of(ctrl)
    assert rel_dev(mp_curve_values(left, s), mp_curve_values(ctrl, c * s), scale) <= RTOL
    assert rel_dev(mp_curve_values(right, s), mp_curve_values(ctrl, c + (1 - c) * s), scale) <= RTOL


@pytest.mark.parametrize("n,a,b", [(1, 0.2, 0.7), (3, 0.0, 0.3), (4, 0.6, 1.0), (6, 0.9, 0.1),
                                   (7, -0.4, 0.5), (9, 0.3, 1.6), (5, 0.45, 0.46)])
def test_restrict_is_the_blossom_restriction(n, a, b):
    rng = np.random.default_rng(500 + n)
    ctrl = random_ctrl(rng, n)
    ours = bz.restrict(ctrl, a, b)
    s = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 10)])
    # geometry: the restricted curve at s is the original at a + (b - a) s (both evaluated in mpmath)
    ref_scale = scale_of(ctrl) * max(1.0, abs(a), abs(b), abs(1 - a), abs(1 - b)) ** n
    assert rel_dev(mp_curve_values(ours, s), mp_curve_values(ctrl, a + (b - a) * s), ref_scale) <= RTOL
    # control points: c_i = b[a^(n-i) b^i] in the independent subset formula
    ref = np.array([mp_blossom(ctrl, [a] * (n - i) + [b] * i) for i in range(n + 1)])
    assert rel_dev(ours, ref, ref_scale) <= RTOL


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 9), a=st.floats(-0.5, 1.5), length=st.floats(0.05, 1.0), seed=st.integers(0, 2**16))
def test_restrict_hypothesis(n, a, length, seed):
    rng = np.random.default_rng(seed)
    ctrl = random_ctrl(rng, n)
    b = a + length
    ours = bz.restrict(ctrl, a, b)
    s = rng.uniform(0, 1, 5)
    ref_scale = scale_of(ctrl) * max(1.0, abs(a), abs(b), abs(1 - a), abs(1 - b)) ** n
    assert rel_dev(mp_curve_values(ours, s), mp_curve_values(ctrl, a + (b - a) * s), ref_scale) <= RTOL


def test_restrict_homogeneous_is_the_rational_restriction():
    rng = np.random.default_rng(6)
    hom = random_hom(rng, 5)
    ours = bz.restrict(hom, 0.25, 0.8)
    s = rng.uniform(0, 1, 8)
    pts = bz.project(mp_curve_values(ours, s))
    ref = bz.project(mp_curve_values(hom, 0.25 + 0.55 * s))
    assert rel_dev(pts, ref, scale_of(bz.from_homogeneous(hom)[0])) <= RTOL


# ----------------------------------------------------------------------------- degree elevation


@pytest.mark.parametrize("n,r", [(0, 1), (0, 4), (1, 1), (2, 3), (3, 1), (5, 5), (9, 2), (9, 16)])
def test_elevate_keeps_the_curve(n, r):
    rng = np.random.default_rng(600 + 10 * n + r)
    ctrl = random_ctrl(rng, n)
    ours = bz.elevate(ctrl, r)
    assert ours.shape == (n + r + 1, 3)
    s = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 10)])
    assert rel_dev(mp_curve_values(ours, s), mp_curve_values(ctrl, s), scale_of(ctrl)) <= RTOL
    # r steps at once equal r single steps (PBP 3.11 iterated)
    step = ctrl
    for _ in range(r):
        step = bz.elevate(step, 1)
    assert rel_dev(ours, step, scale_of(ctrl)) <= RTOL


def test_elevation_matrix_is_exact_convex():
    for n, r in [(3, 2), (7, 5), (12, 13)]:
        mat = bz.elevation_matrix(n, r)
        assert np.abs(mat.sum(axis=1) - 1).max() <= 1e-15
        assert (mat >= 0).all()
        i, j = n + r - 1, n - 1
        assert mat[i, j] == comb(n, j) * comb(r, i - j) / comb(n + r, i)


def test_elevate_past_max_degree_raises():
    ctrl = np.zeros((20, 3))
    with pytest.raises(ValueError, match=r"25"):
        bz.elevate(ctrl, 7)
    assert bz.elevate(ctrl, 6).shape[0] == MAX_DEGREE + 1
    with pytest.raises(ValueError, match=r"maximum degree"):
        bz.elevate_patch(np.zeros((3, 26, 3)), 1, 1)
    with pytest.raises(ValueError, match=r"non-negative"):
        bz.elevate(ctrl, -1)


# ----------------------------------------------------------------------------- products


@pytest.mark.parametrize("m,n", [(0, 3), (1, 1), (2, 5), (4, 4), (7, 9), (9, 9)])
def test_product_scalar_times_curve(m, n):
    rng = np.random.default_rng(700 + 10 * m + n)
    f = rng.normal(size=m + 1) * 3
    g = random_ctrl(rng, n)
    s = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 10)])
    ref = mp_curve_values(f, s) * mp_curve_values(g, s)
    for ff in (f, f[:, None]):
        ours = bz.product(ff, g)
        assert ours.shape == (m + n + 1, 3)
        assert rel_dev(mp_curve_values(ours, s), ref, scale_of(f) * scale_of(g)) <= RTOL


@pytest.mark.parametrize("m,n", [(1, 2), (3, 3), (6, 8)])
def test_product_componentwise_and_symmetric(m, n):
    rng = np.random.default_rng(800 + m)
    f, g = random_ctrl(rng, m), random_ctrl(rng, n)
    s = rng.uniform(0, 1, 10)
    fg, gf = bz.product(f, g), bz.product(g, f)
    scale = scale_of(f) * scale_of(g)
    assert rel_dev(mp_curve_values(fg, s), mp_curve_values(f, s) * mp_curve_values(g, s), scale) <= RTOL
    assert rel_dev(fg, gf, scale) <= RTOL
    fs, gs = f[:, 0], g[:, 0]  # scalar * scalar stays 1-D
    assert bz.product(fs, gs).shape == (m + n + 1,)


def test_product_mismatched_dimensions_and_degree_raise():
    with pytest.raises(ValueError, match="same dimension"):
        bz.product(np.zeros((3, 2)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="degree 13 \\+ 13 = 26"):
        bz.product(np.zeros(14), np.zeros((14, 3)))


@pytest.mark.parametrize("m,n", [(1, 2), (2, 2), (4, 5)])
def test_rational_product_is_the_product_of_the_rationals(m, n):
    rng = np.random.default_rng(900 + m)
    f = bz.to_homogeneous(rng.normal(size=(m + 1, 1)), rng.uniform(0.3, 3, m + 1))  # scalar rational
    g = random_hom(rng, n)
    ours = bz.rational_product(f, g)
    assert ours.shape == (m + n + 1, 4)
    s = rng.uniform(0, 1, 10)
    ref = bz.project(mp_curve_values(f, s)) * bz.project(mp_curve_values(g, s))
    got = bz.project(mp_curve_values(ours, s))
    assert rel_dev(got, ref, max(1.0, np.abs(ref).max())) <= RTOL
    assert (ours[:, -1] > 0).all()


# ----------------------------------------------------------------------------- patches


def test_patch_points_and_derivatives_match_mpmath():
    rng = np.random.default_rng(10)
    ctrl = rng.normal(size=(4, 6, 3))
    u, v = rng.uniform(0, 1, 6), rng.uniform(0, 1, 6)
    ours = bz.patch_derivatives(ctrl, u, v, 2)
    assert ours.shape == (3, 3, 6, 3)
    assert rel_dev(bz.patch_points(ctrl, u, v), mp_patch_values(ctrl, u, v), scale_of(ctrl)) <= RTOL
    for k, l in [(1, 0), (0, 1), (1, 1), (2, 0), (0, 2), (2, 1)]:
        ref = np.array([[float(mp.diff(lambda a, b, c=c: mp_patch(ctrl, a, b)[c], (mp.mpf(x), mp.mpf(y)), (k, l)))
                         for c in range(3)] for x, y in zip(u, v)])
        assert rel_dev(ours[k, l], ref, scale_of(ctrl) * 6 ** (k + l)) <= RTOL, (k, l)


def test_rational_patch_derivatives_match_mpmath():
    rng = np.random.default_rng(11)
    hom = bz.to_homogeneous(rng.normal(size=(3, 4, 3)), rng.uniform(0.4, 2.5, (3, 4)))
    u, v = rng.uniform(0, 1, 4), rng.uniform(0, 1, 4)
    ours = bz.rational_patch_derivatives(hom, u, v, 1)

    def comp(a, b, c):
        w = mp_patch(hom, a, b)
        return w[c] / w[-1]

    for k, l in [(0, 0), (1, 0), (0, 1), (1, 1)]:
        ref = np.array([[float(mp.diff(lambda a, b, c=c: comp(a, b, c), (mp.mpf(x), mp.mpf(y)), (k, l)))
                         for c in range(3)] for x, y in zip(u, v)])
        assert rel_dev(ours[k, l], ref, max(1.0, np.abs(ref).max())) <= 10 * RTOL, (k, l)


def test_restrict_patch_matches_mpmath():
    rng = np.random.default_rng(12)
    ctrl = rng.normal(size=(5, 4, 3))
    (a, b), (c, d) = (0.2, 0.9), (0.7, 0.1)
    ours = bz.restrict_patch(ctrl, (a, b), (c, d))
    s, t = rng.uniform(0, 1, 10), rng.uniform(0, 1, 10)
    ref = mp_patch_values(ctrl, a + (b - a) * s, c + (d - c) * t)
    assert rel_dev(mp_patch_values(ours, s, t), ref, scale_of(ctrl)) <= RTOL


def test_elevate_patch_matches_mpmath():
    rng = np.random.default_rng(13)
    ctrl = rng.normal(size=(3, 5, 2))
    ours = bz.elevate_patch(ctrl, 3, 1)
    assert ours.shape == (6, 6, 2)
    s, t = rng.uniform(0, 1, 10), rng.uniform(0, 1, 10)
    assert rel_dev(mp_patch_values(ours, s, t), mp_patch_values(ctrl, s, t), scale_of(ctrl)) <= RTOL


def test_product_patch_scalar_and_rational():
    rng = np.random.default_rng(14)
    f = rng.normal(size=(3, 2))
    g = rng.normal(size=(4, 5, 3))
    s, t = rng.uniform(0, 1, 10), rng.uniform(0, 1, 10)
    ours = bz.product_patch(f, g)
    assert ours.shape == (6, 6, 3)
    ref = mp_patch_values(f, s, t) * mp_patch_values(g, s, t)
    assert rel_dev(mp_patch_values(ours, s, t), ref, scale_of(f) * scale_of(g)) <= RTOL
    fh = bz.to_homogeneous(rng.normal(size=(2, 3, 1)), rng.uniform(0.5, 2, (2, 3)))
    gh = bz.to_homogeneous(rng.normal(size=(3, 2, 3)), rng.uniform(0.5, 2, (3, 2)))
    rp = bz.rational_product_patch(fh, gh)
    ref = bz.project(mp_patch_values(fh, s, t)) * bz.project(mp_patch_values(gh, s, t))
    assert rel_dev(bz.project(mp_patch_values(rp, s, t)), ref, max(1.0, np.abs(ref).max())) <= RTOL


# ----------------------------------------------------------------------------- conversions, bad input


def test_homogeneous_roundtrip_and_nurbs_wrappers():
    rng = np.random.default_rng(15)
    poles, w = rng.normal(size=(5, 3)), rng.uniform(0.5, 2, 5)
    hom = bz.to_homogeneous(poles, w)
    p2, w2 = bz.from_homogeneous(hom)
    assert np.abs(p2 - poles).max() <= 1e-15 * 4 and np.abs(w2 - w).max() == 0
    curve = bz.bezier_curve(hom, (2.0, 5.0), rational=True)
    s = rng.uniform(0, 1, 9)
    assert rel_dev(curve.evaluate(2 + 3 * s), bz.project(mp_curve_values(hom, s)), scale_of(poles)) <= RTOL
    const = bz.bezier_curve(np.array([[1.0, 2.0]]))
    assert const.degree == 1 and np.abs(const.evaluate(s) - [1, 2]).max() == 0
    ctrl = rng.normal(size=(3, 4, 3))
    patch = bz.bezier_patch(ctrl, (0, 2), (1, 3))
    assert rel_dev(patch.evaluate(2 * s, 1 + 2 * s), mp_patch_values(ctrl, s, s), scale_of(ctrl)) <= RTOL


def test_bad_input_raises_value_error_naming_the_problem():
    with pytest.raises(ValueError, match="weights must be strictly positive"):
        bz.to_homogeneous(np.zeros((3, 2)), [1, 0, 1])
    with pytest.raises(ValueError, match="weights must be strictly positive"):
        bz.from_homogeneous(np.array([[1.0, 1.0], [1.0, -1.0]]))
    with pytest.raises(ValueError, match="a != b"):
        bz.restrict(np.zeros((3, 2)), 0.5, 0.5)
    with pytest.raises(ValueError, match="finite"):
        bz.de_casteljau([[0.0], [np.nan]], 0.5)
    with pytest.raises(ValueError, match="takes 2 arguments"):
        bz.blossom(np.zeros((3, 2)), [0.5])
    with pytest.raises(ValueError, match="at least one control point"):
        bz.de_casteljau(np.zeros((0, 3)), 0.5)
