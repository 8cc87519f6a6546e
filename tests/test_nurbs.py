"""kernel.nurbs against independent evaluators: mpmath (40 digits), OCC through OCP, OCC through FreeCAD."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.nurbs import MAX_DEGREE, NurbsCurve, NurbsSurface
from tests import _mp_reference as mpref
from tests._random_nurbs import derivative_scale, random_curve, random_surface


def _extended(curve: NurbsCurve):
    """Flat knots and the cyclically extended poles/weights that go with them."""
    flat = curve.flat_knots()
    n = len(flat) - curve.degree - 1
    idx = np.arange(n) % curve.n_poles
    w = None if curve.weights is None else curve.weights[idx]
    return flat, curve.poles[idx], w


@pytest.mark.parametrize("seed", range(12))
def test_curve_matches_mpmath(seed):
    rng = np.random.default_rng(seed)
    curve = random_curve(rng, max_degree=7)
    flat, poles, w = _extended(curve)
    a, b = curve.domain
    u = np.concatenate([rng.uniform(a, b, 5), curve.knots[:-1]])
    ours = curve.derivatives(u, 3)
    for k, uu in enumerate(u):
        ref = np.array(mpref.curve_derivatives(flat, curve.degree, poles, w, uu, 3))
        for d in range(4):
            scale = max(np.linalg.norm(ref[d]), np.abs(curve.poles).max())
            assert np.linalg.norm(ours[d, k] - ref[d]) <= 1e-13 * scale * (1 + d) ** 2, (seed, d, uu)


# ----------------------------------------------------------------------------- OCC through OCP / FreeCAD

BACKENDS = ["ocp", "freecad"]


@pytest.fixture(scope="module", params=BACKENDS)
def backend(request):
    from freecad_blendspline.backends import get_backend
    return get_backend(request.param)


def _curve_flats(curve):
    return [curve.flat_knots()]


@pytest.mark.parametrize("seed", range(40))
def test_curve_matches_occ(backend, seed):
    """Points, first and second derivatives equal OCC's D0/D1/D2 within 1e-12 relative.

    "Relative" is to the natural magnitude of each derivative (derivative_scale): OCC's own
    evaluation carries rounding errors up to ~4e-12 of |C''| at degree 9 with multiple knots
    (our evaluator is within 1e-14 of mpmath there, see test_curve_matches_mpmath).
    """
    rng = np.random.default_rng(1000 + seed)
    curve = random_curve(rng, max_degree=9)
    native = backend.curve_to_native(curve)
    a, b = curve.domain
    u = np.concatenate([rng.uniform(a, b, 25), curve.knots])
    ours = curve.derivatives(u, 3)
    worst = 0.0
    for k, uu in enumerate(u):
        ref = backend.curve_derivatives(native, uu)
        for d in range(3):
            scale = derivative_scale(curve.poles, curve.weights, _curve_flats(curve), [curve.degree], (d,))
            worst = max(worst, np.linalg.norm(ours[d, k] - ref[d]) / scale)
    assert worst <= 1e-12, worst


@pytest.mark.parametrize("seed", range(30))
def test_surface_matches_occ(backend, seed):
    """S, Su, Sv, Suu, Svv, Suv equal OCC's D2 within 1e-12 relative (see test_curve_matches_occ)."""
    rng = np.random.default_rng(2000 + seed)
    surf = random_surface(rng, max_degree=9 if seed % 3 == 0 else 5)
    native = backend.surface_to_native(surf)
    (a, b), (c, d) = surf.domain
    u = np.concatenate([rng.uniform(a, b, 12), surf.knots_u[[0, -1]]])
    v = np.concatenate([rng.uniform(c, d, 12), surf.knots_v[[0, -1]]])
    ours = surf.derivatives(u, v, 2)
    flats = [surf._du.flat, surf._dv.flat]
    orders = [(0, 0), (1, 0), (0, 1), (2, 0), (0, 2), (1, 1)]
    scales = [derivative_scale(surf.poles, surf.weights, flats, surf.degree, o) for o in orders]
    worst = 0.0
    for k in range(u.size):
        ref = backend.surface_derivatives(native, u[k], v[k])
        for (i, j), r, s in zip(orders, ref, scales):
            worst = max(worst, np.linalg.norm(ours[i, j, k] - r) / s)
    assert worst <= 1e-12, worst


def test_vectorised_shapes_and_normals():
    rng = np.random.default_rng(7)
    surf = random_surface(rng, max_degree=4, periodic=(False, False))
    (a, b), (c, d) = surf.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 7), np.linspace(c, d, 5), indexing="ij")
    pts = surf.evaluate(uu, vv)
    assert pts.shape == (7, 5, 3)
    der = surf.derivatives(uu, vv, 2)
    assert der.shape == (3, 3, 7, 5, 3)
    n = surf.normal(uu, vv)
    ok = np.isfinite(n).all(axis=-1)
    assert np.allclose(np.linalg.norm(n[ok], axis=-1), 1.0, atol=1e-14)
    assert np.allclose(np.einsum("...k,...k", n[ok], der[1, 0][ok]), 0.0,
                       atol=1e-12 * np.abs(der[1, 0]).max())
    for i in range(7):
        for j in range(5):
            assert np.allclose(surf.evaluate(uu[i, j], vv[i, j]), pts[i, j], rtol=0, atol=1e-14 * np.abs(pts).max())


def test_periodic_curve_wraps_parameters():
    rng = np.random.default_rng(3)
    curve = random_curve(rng, degree=3, periodic=True)
    a, b = curve.domain
    u = rng.uniform(a, b, 20)
    assert np.allclose(curve.evaluate(u + (b - a)), curve.evaluate(u), atol=1e-12)
    assert np.allclose(curve.evaluate(u - 3 * (b - a)), curve.evaluate(u), atol=1e-12)


def test_dict_round_trip():
    rng = np.random.default_rng(4)
    c = random_curve(rng, rational=True)
    c2 = NurbsCurve.from_dict(c.to_dict())
    assert np.array_equal(c2.poles, c.poles) and np.array_equal(c2.weights, c.weights)
    s = random_surface(rng, rational=True)
    s2 = NurbsSurface.from_dict(s.to_dict())
    assert np.array_equal(s2.poles, s.poles) and s2.periodic == s.periodic


def test_inputs_are_not_modified():
    """The value types copy what they freeze: the caller's arrays stay writeable and unchanged."""
    poles, knots, weights = np.arange(12.0).reshape(4, 3), np.array([0.0, 1.0, 2.0]), np.full(4, 2.0)
    before = poles.copy(), knots.copy(), weights.copy()
    NurbsCurve(2, knots, [3, 1, 3], poles, weights)
    spoles = np.zeros((2, 2, 3))
    NurbsSurface((1, 1), knots[:2], [2, 2], knots[:2], [2, 2], spoles, np.ones((2, 2)))
    for arr, old in zip((poles, knots, weights), before):
        assert arr.flags.writeable and np.array_equal(arr, old)
    assert spoles.flags.writeable


def test_values_are_immutable():
    c = NurbsCurve(1, [0, 1], [2, 2], [[0, 0, 0], [1, 0, 0]])
    with pytest.raises(ValueError):
        c.poles[0, 0] = 5.0


# ----------------------------------------------------------------------------- bad input

GOOD = dict(degree=2, knots=[0.0, 1.0, 2.0], mults=[3, 1, 3], poles=np.zeros((4, 3)))


@pytest.mark.parametrize("change, words", [
    (dict(knots=[0.0, 2.0, 1.0]), "increasing"),
    (dict(knots=[0.0, 1.0, 1.0]), "increasing"),
    (dict(poles=np.zeros((5, 3))), "pole count"),
    (dict(weights=[1.0, 0.0, 1.0, 1.0]), "positive"),
    (dict(weights=[1.0, -2.0, 1.0, 1.0]), "positive"),
    (dict(weights=[1.0, 1.0, 1.0]), "weights"),
    (dict(degree=26, mults=[27, 27], knots=[0.0, 1.0], poles=np.zeros((27, 3))), "25"),
    (dict(degree=0), "between 1 and 25"),
    (dict(degree=2.5), "integer"),
    (dict(poles=np.array([[0, 0, 0], [np.nan, 0, 0], [0, 0, 0], [0, 0, 0]])), "finite"),
    (dict(knots=[0.0, np.inf, 2.0]), "finite"),
    (dict(mults=[3, 3, 3], poles=np.zeros((6, 3))), "interior"),
    (dict(mults=[4, 1, 3], poles=np.zeros((5, 3))), "ends"),
    (dict(mults=[3, 0, 3]), "at least 1"),
    (dict(mults=[3, 3]), "one entry per knot"),
])
def test_curve_bad_input(change, words):
    args = {**GOOD, **change}
    with pytest.raises(ValueError, match=words):
        NurbsCurve(**args)


def test_periodic_bad_input():
    with pytest.raises(ValueError, match="equal at both ends"):
        NurbsCurve(2, [0, 1, 2], [1, 1, 2], np.zeros((2, 3)), periodic=True)
    with pytest.raises(ValueError, match="at most the degree"):
        NurbsCurve(2, [0, 1, 2], [3, 1, 3], np.zeros((4, 3)), periodic=True)


def test_surface_bad_input():
    good = dict(degree=(1, 1), knots_u=[0, 1], mults_u=[2, 2], knots_v=[0, 1], mults_v=[2, 2],
                poles=np.zeros((2, 2, 3)))
    NurbsSurface(**good)
    with pytest.raises(ValueError, match="v knots"):
        NurbsSurface(**{**good, "knots_v": [1, 0]})
    with pytest.raises(ValueError, match="2 x 2 poles"):
        NurbsSurface(**{**good, "poles": np.zeros((3, 2, 3))})
    with pytest.raises(ValueError, match="degree_u must be between 1 and 25"):
        NurbsSurface(**{**good, "degree": (MAX_DEGREE + 1, 1)})
    with pytest.raises(ValueError, match="positive"):
        NurbsSurface(**{**good, "weights": [[1, 1], [1, 0]]})
    with pytest.raises(ValueError, match="degree must be a pair"):
        NurbsSurface(**{**good, "degree": 3})


@pytest.mark.parametrize("seed", range(15))
def test_unclamped_curve_matches_occ(backend, seed):
    """End multiplicities below degree + 1 (what OCC's SetNotPeriodic gives): OCC's domain
    [flat[p], flat[n]] and OCC's values there."""
    rng = np.random.default_rng(3000 + seed)
    p = int(rng.integers(2, 7))
    knots = np.cumsum(rng.uniform(0.3, 2.0, int(rng.integers(2 * p + 2, 2 * p + 5))))
    mults = rng.integers(1, p + 1, knots.size)
    mults[0], mults[-1] = rng.integers(1, p + 2, 2)
    n = int(mults.sum()) - p - 1
    curve = NurbsCurve(p, knots, mults, rng.normal(size=(n, 3)), rng.uniform(0.5, 2, n) if seed % 2 else None)
    native = backend.curve_to_native(curve)
    occ_domain = (native.FirstParameter(), native.LastParameter()) if backend.name == "ocp" else \
        (native.FirstParameter, native.LastParameter)
    assert curve.domain == pytest.approx(occ_domain, abs=0)
    a, b = curve.domain
    # OCC 7.6 (FreeCAD 0.20) evaluates derivatives at the very end of an unclamped domain on the
    # span beyond it; OCC 7.9 and the kernel use the last span of the domain
    ends = [a, b] if backend.name == "ocp" else [a]
    u = np.concatenate([rng.uniform(a, b, 15), ends])
    ours = curve.derivatives(u, 2)
    scale = derivative_scale(curve.poles, curve.weights, [curve.flat_knots()], [p], (2,))
    for k, uu in enumerate(u):
        ref = backend.curve_derivatives(native, uu)
        for d in range(3):
            assert np.linalg.norm(ours[d, k] - ref[d]) <= 1e-12 * scale


def test_periodic_spline_needs_degree_plus_one_poles():
    with pytest.raises(ValueError, match="at least 5 poles"):
        NurbsCurve(4, [0, 1, 2], [1, 1, 1], np.zeros((2, 3)), periodic=True)
