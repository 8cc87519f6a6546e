"""kernel.bspline against independent references.

* geometry: input and output evaluated with ``kernel.nurbs`` (Cox-de Boor) at many parameters, points
  relative to the pole scale and first derivatives relative to the largest first derivative, bound 1e-13;
* OCC through OCP: the same operation done by ``Geom_BSplineCurve`` / ``Geom_BSplineSurface``
  (``InsertKnot``, ``IncreaseDegree``, ``SetNotPeriodic`` + ``Segment``, ``GeomConvert`` Bezier arcs) and
  the pole and weight arrays compared, bound 1e-12 relative;
* Bezier pieces evaluated by an explicit Bernstein sum written here (math.comb), not by kernel.bezier;
* merging: a B-spline is unique given its knot vector, so merging extracted pieces must give back the
  original poles.
"""

from __future__ import annotations

from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kernel import bspline as bs
from kernel.nurbs import MAX_DEGREE, NurbsCurve, NurbsSurface

import OCP.Geom as occ  # noqa: E402  (OCP is installed by `make test`: never skipped)
from OCP.GeomConvert import GeomConvert_BSplineCurveToBezierCurve  # noqa: E402
from OCP.gp import gp_Pnt  # noqa: E402
from OCP.TColgp import TColgp_Array1OfPnt, TColgp_Array2OfPnt  # noqa: E402
from OCP.TColStd import (TColStd_Array1OfInteger, TColStd_Array1OfReal,  # noqa: E402
                         TColStd_Array2OfReal)

RTOL = 1e-13      # geometry
OCC_RTOL = 1e-12  # pole arrays against OCC


# ----------------------------------------------------------------------------- random splines


def random_knots(rng, degree, spans, periodic, start=None):
    """Uneven knots (span ratios up to ~20) with random multiplicities (often 1, sometimes up to p)."""
    lengths = np.exp(rng.uniform(-1.5, 1.5, spans))
    start = rng.uniform(-3, 3) if start is None else start
    knots = start + np.concatenate([[0.0], np.cumsum(lengths)])
    choices = [1, 1, 1, 2, degree] if degree > 1 else [1]
    mults = np.array([min(degree, rng.choice(choices)) for _ in knots])
    if periodic:
        mults[-1] = mults[0]
        if mults[:-1].sum() < 2:
            mults[1:-1] = 1
            mults[0] = mults[-1] = 1
            if mults[:-1].sum() < 2:
                mults[0] = mults[-1] = min(2, degree)
    else:
        mults[0] = mults[-1] = degree + 1
    return knots, mults


def random_curve(rng, degree=None, periodic=None, rational=None, dim=3, spans=None):
    degree = int(rng.integers(1, 10)) if degree is None else degree
    periodic = bool(rng.integers(0, 2)) if periodic is None else periodic
    rational = bool(rng.integers(0, 2)) if rational is None else rational
    spans = int(rng.integers(1, 6)) if spans is None else spans
    if periodic and spans < 2:
        spans = 2
    while True:  # OCC evaluates periodic splines with fewer than degree - 1 poles differently: keep n > p
        knots, mults = random_knots(rng, degree, spans, periodic)
        n = int(mults[:-1].sum()) if periodic else int(mults.sum()) - degree - 1
        if not periodic or n > degree:
            break
        spans += 1
    poles = rng.normal(size=(n, dim)) * rng.uniform(0.5, 50)
    weights = rng.uniform(0.3, 3.0, n) if rational else None
    return NurbsCurve(degree, knots, mults, poles, weights, periodic)


def random_direction(rng, degree, spans, periodic):
    while True:
        knots, mults = random_knots(rng, degree, spans, periodic)
        n = int(mults[:-1].sum()) if periodic else int(mults.sum()) - degree - 1
        if not periodic or n > degree:
            return knots, mults, n
        spans += 1


def random_surface(rng, degree=None, periodic=(False, False), rational=None, spans=(3, 2)):
    degree = tuple(int(rng.integers(1, 7)) for _ in range(2)) if degree is None else degree
    rational = bool(rng.integers(0, 2)) if rational is None else rational
    (ku, mu, nu), (kv, mv, nv) = (random_direction(rng, degree[d], spans[d], periodic[d]) for d in (0, 1))
    poles = rng.normal(size=(nu, nv, 3)) * 10
    weights = rng.uniform(0.3, 3.0, (nu, nv)) if rational else None
    return NurbsSurface(degree, ku, mu, kv, mv, poles, weights, periodic)


# ----------------------------------------------------------------------------- comparisons


def curve_deviation(ref, new, count=301, to_new=lambda u: u, rng=None):
    """(point deviation / pole scale, first-derivative deviation / largest derivative) of new vs ref.

    ``to_new`` maps a parameter of ref to the parameter of new (affine); derivatives are compared at random
    interior parameters only (a C^0 knot has two one-sided derivatives).
    """
    rng = np.random.default_rng(0) if rng is None else rng
    a, b = ref.domain
    u_pts = np.concatenate([np.linspace(a, b, count), ref.knots, new.knots if to_new(a) == a else []])
    u_pts = u_pts[(u_pts >= a) & (u_pts <= b)]
    pts_dev = np.abs(ref.evaluate(u_pts) - new.evaluate(to_new(u_pts))).max() / np.abs(ref.poles).max()
    u_der = rng.uniform(a, b, count)
    d_ref = ref.derivatives(u_der, 1)[1]
    scale = (to_new(b) - to_new(a)) / (b - a)
    d_new = new.derivatives(to_new(u_der), 1)[1] * scale
    der_dev = np.abs(d_ref - d_new).max() / np.abs(d_ref).max()
    return float(pts_dev), float(der_dev)


def surface_deviation(ref, new, count=41, rng=None):
    rng = np.random.default_rng(0) if rng is None else rng
    (a, b), (c, d) = ref.domain
    uu, vv = np.meshgrid(np.linspace(a, b, count), np.linspace(c, d, count))
    pts = np.abs(ref.evaluate(uu, vv) - new.evaluate(uu, vv)).max() / np.abs(ref.poles).max()
    u, v = rng.uniform(a, b, 400), rng.uniform(c, d, 400)
    dr, dn = ref.derivatives(u, v, 1), new.derivatives(u, v, 1)
    der = max(np.abs(dr[1, 0] - dn[1, 0]).max() / np.abs(dr[1, 0]).max(),
              np.abs(dr[0, 1] - dn[0, 1]).max() / np.abs(dr[0, 1]).max())
    return float(pts), float(der)


def assert_same_curve(ref, new, bound=RTOL, **kw):
    pts, der = curve_deviation(ref, new, **kw)
    assert pts <= bound and der <= bound, (pts, der)
    return pts, der


def assert_same_surface(ref, new, bound=RTOL):
    pts, der = surface_deviation(ref, new)
    assert pts <= bound and der <= bound, (pts, der)
    return pts, der


def assert_same_arrays(ours: NurbsCurve | NurbsSurface, ref: NurbsCurve | NurbsSurface, bound=OCC_RTOL):
    """Same knots, multiplicities, periodicity, poles and weights (poles relative to their scale)."""
    if isinstance(ref, NurbsCurve):
        assert (ours.degree, ours.periodic) == (ref.degree, ref.periodic)
        pairs = [(ours.knots, ref.knots, ours.mults, ref.mults)]
    else:
        assert (ours.degree, ours.periodic) == (ref.degree, ref.periodic)
        pairs = [(ours.knots_u, ref.knots_u, ours.mults_u, ref.mults_u),
                 (ours.knots_v, ref.knots_v, ours.mults_v, ref.mults_v)]
    for k1, k2, m1, m2 in pairs:
        assert m1.tolist() == m2.tolist()
        assert np.abs(k1 - k2).max() <= 1e-14 * np.abs(k2).max()
    assert ours.poles.shape == ref.poles.shape
    dev = np.abs(ours.poles - ref.poles).max() / np.abs(ref.poles).max()
    assert dev <= bound, dev
    assert (ours.weights is None) == (ref.weights is None)
    if ref.weights is not None:
        wdev = np.abs(ours.weights - ref.weights).max() / ref.weights.max()
        assert wdev <= bound, wdev
        dev = max(dev, wdev)
    return dev


# ----------------------------------------------------------------------------- OCC through OCP


def _real_array(values):
    arr = TColStd_Array1OfReal(1, len(values))
    for i, x in enumerate(values):
        arr.SetValue(i + 1, float(x))
    return arr


def _int_array(values):
    arr = TColStd_Array1OfInteger(1, len(values))
    for i, x in enumerate(values):
        arr.SetValue(i + 1, int(x))
    return arr


def occ_curve(c: NurbsCurve):
    poles = TColgp_Array1OfPnt(1, c.n_poles)
    for i, q in enumerate(c.poles):
        poles.SetValue(i + 1, gp_Pnt(*map(float, q)))
    knots, mults = _real_array(c.knots), _int_array(c.mults)
    if c.weights is None:
        return occ.Geom_BSplineCurve(poles, knots, mults, c.degree, c.periodic)
    return occ.Geom_BSplineCurve(poles, _real_array(c.weights), knots, mults, c.degree, c.periodic)


def from_occ_curve(o) -> NurbsCurve:
    n = o.NbPoles()
    poles = np.array([[o.Pole(i).X(), o.Pole(i).Y(), o.Pole(i).Z()] for i in range(1, n + 1)])
    weights = np.array([o.Weight(i) for i in range(1, n + 1)]) if o.IsRational() else None
    knots = [o.Knot(i) for i in range(1, o.NbKnots() + 1)]
    mults = [o.Multiplicity(i) for i in range(1, o.NbKnots() + 1)]
    return NurbsCurve(o.Degree(), knots, mults, poles, weights, o.IsPeriodic())


def occ_surface(s: NurbsSurface):
    nu, nv = s.shape
    poles = TColgp_Array2OfPnt(1, nu, 1, nv)
    weights = TColStd_Array2OfReal(1, nu, 1, nv)
    for i in range(nu):
        for j in range(nv):
            poles.SetValue(i + 1, j + 1, gp_Pnt(*map(float, s.poles[i, j])))
            weights.SetValue(i + 1, j + 1, 1.0 if s.weights is None else float(s.weights[i, j]))
    return occ.Geom_BSplineSurface(poles, weights, _real_array(s.knots_u), _real_array(s.knots_v),
                                   _int_array(s.mults_u), _int_array(s.mults_v), s.degree[0], s.degree[1],
                                   s.periodic[0], s.periodic[1])


def from_occ_surface(o, rational: bool) -> NurbsSurface:
    nu, nv = o.NbUPoles(), o.NbVPoles()
    poles = np.array([[[o.Pole(i, j).X(), o.Pole(i, j).Y(), o.Pole(i, j).Z()] for j in range(1, nv + 1)]
                      for i in range(1, nu + 1)])
    weights = np.array([[o.Weight(i, j) for j in range(1, nv + 1)] for i in range(1, nu + 1)]) if rational else None
    ku = [o.UKnot(i) for i in range(1, o.NbUKnots() + 1)]
    mu = [o.UMultiplicity(i) for i in range(1, o.NbUKnots() + 1)]
    kv = [o.VKnot(i) for i in range(1, o.NbVKnots() + 1)]
    mv = [o.VMultiplicity(i) for i in range(1, o.NbVKnots() + 1)]
    return NurbsSurface((o.UDegree(), o.VDegree()), ku, mu, kv, mv, poles, weights,
                        (o.IsUPeriodic(), o.IsVPeriodic()))


def random_insertion(rng, curve):
    """A knot value (often an existing knot) and an allowed count; three fresh values (multiplicity 0 < p)
    are always among the options, so there is always one."""
    p = curve.degree
    options = []
    for _ in range(3):
        u = float(rng.uniform(*curve.domain))
        options.append((u, 0))
    lo = 0 if curve.periodic else 1
    for k, m in zip(curve.knots[lo:len(curve.knots) - 1], curve.mults[lo:len(curve.mults) - 1]):
        options.append((float(k), int(m)))
    rng.shuffle(options)
    for u, m in options:
        if m < p:
            return u, int(rng.integers(1, p - m + 1))
    raise AssertionError("unreachable: fresh values can always be inserted")


# ----------------------------------------------------------------------------- knot insertion


@pytest.mark.parametrize("seed", range(24))
def test_insert_knot_matches_occ_and_keeps_geometry(seed):
    rng = np.random.default_rng(seed)
    curve = random_curve(rng, periodic=seed % 2 == 1)
    u, times = random_insertion(rng, curve)
    ours = bs.insert_knot(curve, u, times)
    assert ours.n_poles == curve.n_poles + times
    assert_same_curve(curve, ours)
    ref = occ_curve(curve)
    ref.InsertKnot(u, times, 0.0, True)
    assert_same_arrays(ours, from_occ_curve(ref))


@pytest.mark.parametrize("seed", range(4))
def test_insert_knot_at_periodic_seam_matches_occ(seed):
    rng = np.random.default_rng(50 + seed)
    curve = random_curve(rng, degree=int(rng.integers(3, 8)), periodic=True, rational=True)
    while curve.mults[0] == curve.degree:
        curve = random_curve(rng, degree=curve.degree, periodic=True, rational=True)
    times = curve.degree - int(curve.mults[0])
    for u in curve.domain:  # the end of the period is the same knot
        ours = bs.insert_knot(curve, u, times)
        assert ours.mults[0] == ours.mults[-1] == curve.degree
        assert_same_curve(curve, ours)
        ref = occ_curve(curve)
        ref.InsertKnot(curve.domain[0], times, 0.0, True)
        assert_same_arrays(ours, from_occ_curve(ref))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**20), where=st.floats(0.0, 1.0))
def test_insert_knot_hypothesis(seed, where):
    rng = np.random.default_rng(seed)
    curve = random_curve(rng, dim=2)
    a, b = curve.domain
    u = a + where * (b - a)
    if not curve.periodic and u in (a, b):
        return
    hit = np.flatnonzero(curve.knots == (a if curve.periodic and u == b else u))
    if hit.size and curve.mults[hit[0]] >= curve.degree:
        return
    assert_same_curve(curve, bs.insert_knots(curve, [u], 1))


def test_insert_knots_several():
    rng = np.random.default_rng(7)
    curve = random_curve(rng, degree=4, periodic=False, rational=True, spans=3)
    values = np.linspace(*curve.domain, 7)[1:-1]
    ours = bs.insert_knots(curve, values, [1, 2, 1, 3, 1])
    assert ours.n_poles == curve.n_poles + 8
    assert_same_curve(curve, ours)
    ref = occ_curve(curve)
    ref.InsertKnots(_real_array(values), _int_array([1, 2, 1, 3, 1]), 0.0, True)
    assert_same_arrays(ours, from_occ_curve(ref))


@pytest.mark.parametrize("seed", range(6))
def test_insert_knot_surface_matches_occ(seed):
    rng = np.random.default_rng(60 + seed)
    periodic = (seed % 3 == 1, seed % 3 == 2)
    surf = random_surface(rng, periodic=periodic)
    (a, b), (c, d) = surf.domain
    u, v = rng.uniform(a, b), rng.uniform(c, d)
    ours = bs.insert_knot(bs.insert_knot(surf, u, 1, "u"), v, 1, "v")
    assert_same_surface(surf, ours)
    ref = occ_surface(surf)
    ref.InsertUKnot(u, 1, 0.0, True)
    ref.InsertVKnot(v, 1, 0.0, True)
    assert_same_arrays(ours, from_occ_surface(ref, surf.is_rational))


def test_insert_knot_bad_input():
    rng = np.random.default_rng(8)
    curve = random_curve(rng, degree=3, periodic=False, spans=3)
    a, b = curve.domain
    with pytest.raises(ValueError, match="outside the domain"):
        bs.insert_knot(curve, b + 0.1)
    with pytest.raises(ValueError, match="outside the domain"):
        bs.insert_knot(curve, a - 1e-9)
    with pytest.raises(ValueError, match="end knot"):
        bs.insert_knot(curve, a)
    with pytest.raises(ValueError, match="multiplicity 4, above the degree 3"):
        bs.insert_knot(curve, 0.5 * (a + b), 4)
    k = curve.knots[1]
    with pytest.raises(ValueError, match="above the degree 3"):
        bs.insert_knot(curve, k, 4 - int(curve.mults[1]))
    with pytest.raises(ValueError, match="times must be an integer"):
        bs.insert_knot(curve, 0.5 * (a + b), -1)
    surf = random_surface(rng)
    with pytest.raises(ValueError, match="direction must be 'u' or 'v'"):
        bs.insert_knot(surf, surf.domain[0][0] + 0.1)
    with pytest.raises(ValueError, match="only for surfaces"):
        bs.insert_knot(curve, 0.5 * (a + b), 1, "u")


# ----------------------------------------------------------------------------- clamping


@pytest.mark.parametrize("seed", range(12))
def test_to_clamped_matches_occ(seed):
    rng = np.random.default_rng(100 + seed)
    curve = random_curve(rng, periodic=True)
    ours = bs.to_clamped(curve)
    assert not ours.periodic and ours.mults[0] == ours.mults[-1] == curve.degree + 1
    assert ours.domain == curve.domain
    assert_same_curve(curve, ours)
    ref = occ_curve(curve)
    ref.SetNotPeriodic()
    ref.Segment(*curve.domain)
    assert_same_arrays(ours, from_occ_curve(ref))


@pytest.mark.parametrize("seed", range(4))
def test_to_clamped_of_occs_unclamped_curve(seed):
    """OCC's SetNotPeriodic leaves end multiplicities below p + 1 and knots outside the domain."""
    rng = np.random.default_rng(120 + seed)
    curve = random_curve(rng, degree=int(rng.integers(2, 8)), periodic=True)
    ref = occ_curve(curve)
    ref.SetNotPeriodic()
    unclamped = from_occ_curve(ref)
    ours = bs.to_clamped(unclamped)
    ref.Segment(ref.FirstParameter(), ref.LastParameter())
    assert_same_arrays(ours, from_occ_curve(ref))
    assert_same_curve(curve, ours)
    refined = bs.insert_knot(unclamped, float(np.mean(curve.domain)))  # clamps first: same domain as OCC's
    assert refined.domain == curve.domain
    assert_same_curve(curve, refined)


def test_to_clamped_surface_matches_occ():
    rng = np.random.default_rng(130)
    surf = random_surface(rng, degree=(3, 4), periodic=(True, True), rational=True, spans=(3, 3))
    ours = bs.to_clamped(surf)
    assert ours.periodic == (False, False)
    assert_same_surface(surf, ours)
    ref = occ_surface(surf)
    ref.SetUNotPeriodic()
    ref.SetVNotPeriodic()
    ref.Segment(*surf.domain[0], *surf.domain[1])
    assert_same_arrays(ours, from_occ_surface(ref, True))


def test_to_clamped_of_clamped_is_a_copy():
    rng = np.random.default_rng(131)
    curve = random_curve(rng, periodic=False)
    ours = bs.to_clamped(curve)
    assert ours is not curve
    assert_same_arrays(ours, curve, bound=0.0)


# ----------------------------------------------------------------------------- degree elevation


@pytest.mark.parametrize("seed", range(16))
def test_elevate_degree_matches_occ(seed):
    rng = np.random.default_rng(200 + seed)
    curve = random_curve(rng, periodic=seed % 2 == 1)
    r = int(rng.integers(1, 5))
    ours = bs.elevate_degree(curve, r)
    assert ours.degree == curve.degree + r
    assert ours.mults[1:-1].tolist() == (curve.mults[1:-1] + r).tolist()
    assert_same_curve(curve, ours)
    ref = occ_curve(curve)
    if curve.periodic:
        # OCC 7.9's IncreaseDegree changes the geometry of some periodic curves (see the next test);
        # compare with OCC on the clamped curve instead.
        ref.SetNotPeriodic()
        ref.Segment(*curve.domain)
        ref.IncreaseDegree(curve.degree + r)
        assert_same_arrays(bs.to_clamped(ours), from_occ_curve(ref))
        return
    ref.IncreaseDegree(curve.degree + r)
    assert_same_arrays(ours, from_occ_curve(ref))


def test_occ_increase_degree_bug_on_periodic_c0_curves_is_real():
    """Documents why the test above avoids OCC's periodic IncreaseDegree (wrong for mults [1, 3, 1, 1],
    [2, 1, 2, 2], [2, 2, 1, 2] at degree 3, right for [1, 1, 1, 1], [3, 1, 1, 3], ...)."""
    rng = np.random.default_rng(3)
    curve = NurbsCurve(3, [0.0, 1.0, 2.5, 4.0], [1, 3, 1, 1], rng.normal(size=(5, 3)), periodic=True)
    ref = occ_curve(curve)
    ref.IncreaseDegree(4)
    u = np.linspace(0, 4, 33)
    occ_points = np.array([[ref.Value(x).X(), ref.Value(x).Y(), ref.Value(x).Z()] for x in u])
    ours = bs.elevate_degree(curve, 1)
    assert np.abs(ours.evaluate(u) - curve.evaluate(u)).max() <= RTOL * np.abs(curve.poles).max()
    # OCC 7.9.3 moves the curve (by ~1.5 here); if this fails, OCC is fixed and the test above may
    # compare with OCC's periodic IncreaseDegree directly again
    assert np.abs(occ_points - curve.evaluate(u)).max() > 1e-3


@pytest.mark.parametrize("seed", range(4))
def test_elevate_degree_surface_matches_occ(seed):
    rng = np.random.default_rng(220 + seed)
    surf = random_surface(rng, periodic=(seed == 1, seed == 2))
    ru, rv = int(rng.integers(0, 3)), int(rng.integers(1, 3))
    ours = bs.elevate_degree(surf, ru, rv)
    assert ours.degree == (surf.degree[0] + ru, surf.degree[1] + rv)
    assert_same_surface(surf, ours)
    ref = occ_surface(surf)
    if any(surf.periodic):
        ref.SetUNotPeriodic()  # OCC's periodic IncreaseDegree is unreliable (see the curve test)
        ref.SetVNotPeriodic()
        ref.Segment(*surf.domain[0], *surf.domain[1])
        ours = bs.to_clamped(ours)
    ref.IncreaseDegree(surf.degree[0] + ru, surf.degree[1] + rv)
    assert_same_arrays(ours, from_occ_surface(ref, surf.is_rational))


def test_elevate_degree_to_the_limit_and_past_it():
    rng = np.random.default_rng(230)
    curve = random_curve(rng, degree=20, periodic=False, rational=True, spans=2)
    top = bs.elevate_degree(curve, MAX_DEGREE - 20)
    assert top.degree == MAX_DEGREE
    assert_same_curve(curve, top, bound=1e-12)
    with pytest.raises(ValueError, match="above the maximum degree 25"):
        bs.elevate_degree(curve, 6)
    with pytest.raises(ValueError, match="above the maximum degree 25"):
        bs.elevate_degree(top, 1)
    surf = random_surface(rng, degree=(24, 2), spans=(1, 1))
    with pytest.raises(ValueError, match="above the maximum degree 25"):
        bs.elevate_degree(surf, 2, 0)
    with pytest.raises(ValueError, match="needs both"):
        bs.elevate_degree(surf, 1)


# ----------------------------------------------------------------------------- Bezier extraction


def bernstein_sum(ctrl, t):
    """Explicit Bernstein sum, independent of kernel.bezier: ctrl (n+1, ...) at t (m,) -> (m, ...)."""
    n = ctrl.shape[0] - 1
    t = np.asarray(t, dtype=float)[:, None]
    basis = np.hstack([comb(n, i) * (1 - t) ** (n - i) * t ** i for i in range(n + 1)])
    return np.tensordot(basis, ctrl, axes=(1, 0))


@pytest.mark.parametrize("seed", range(12))
def test_bezier_pieces_reproduce_the_curve_and_occ_arcs(seed):
    rng = np.random.default_rng(300 + seed)
    curve = random_curve(rng, periodic=seed % 3 == 2)
    pieces = bs.bezier_pieces(curve)
    assert [pc[0][0] for pc in pieces] + [pieces[-1][0][1]] == curve.knots.tolist()
    s = np.linspace(0, 1, 41)
    scale = np.abs(curve.poles).max()
    worst = 0.0
    for (a, b), ctrl in pieces:
        assert ctrl.shape == (curve.degree + 1, 4 if curve.is_rational else 3)
        vals = bernstein_sum(ctrl, s)
        pts = vals[:, :-1] / vals[:, -1:] if curve.is_rational else vals
        worst = max(worst, np.abs(pts - curve.evaluate(a + (b - a) * s)).max() / scale)
    assert worst <= RTOL, worst
    if not curve.periodic:
        conv = GeomConvert_BSplineCurveToBezierCurve(occ_curve(curve))
        assert conv.NbArcs() == len(pieces)
        for i, (_, ctrl) in enumerate(pieces, start=1):
            arc = conv.Arc(i)
            poles = np.array([[arc.Pole(j).X(), arc.Pole(j).Y(), arc.Pole(j).Z()] for j in range(1, arc.NbPoles() + 1)])
            if curve.is_rational:
                w = np.array([arc.Weight(j) for j in range(1, arc.NbPoles() + 1)])
                ours_w = ctrl[:, -1]
                # OCC normalises each arc's weights; compare the projective points and weight ratios
                assert np.abs(ctrl[:, :-1] / ours_w[:, None] - poles).max() <= OCC_RTOL * scale
                assert np.abs(ours_w / ours_w[0] - w / w[0]).max() <= OCC_RTOL * (w / w[0]).max()
            else:
                assert np.abs(ctrl - poles).max() <= OCC_RTOL * scale


@pytest.mark.parametrize("seed", range(4))
def test_bezier_patches_reproduce_the_surface(seed):
    rng = np.random.default_rng(320 + seed)
    surf = random_surface(rng, periodic=(seed == 1, seed == 2))
    patches = bs.bezier_patches(surf)
    assert len(patches) == len(surf.knots_u) - 1 and len(patches[0]) == len(surf.knots_v) - 1
    s = np.linspace(0, 1, 9)
    scale = np.abs(surf.poles).max()
    for row in patches:
        for (a, b), (c, d), ctrl in row:
            vals = bernstein_sum(np.moveaxis(bernstein_sum(ctrl, s), 1, 0), s)  # [v, u, comp]
            pts = vals[..., :-1] / vals[..., -1:] if surf.is_rational else vals
            uu, vv = np.meshgrid(a + (b - a) * s, c + (d - c) * s)
            assert np.abs(pts - surf.evaluate(uu, vv)).max() <= RTOL * scale


# ----------------------------------------------------------------------------- merging


@pytest.mark.parametrize("seed", range(16))
def test_merge_bezier_pieces_gives_back_the_spline(seed):
    rng = np.random.default_rng(400 + seed)
    curve = random_curve(rng, periodic=seed % 4 == 3)
    p = curve.degree
    pieces = bs.bezier_pieces(curve)
    breaks = [pc[0][0] for pc in pieces] + [pieces[-1][0][1]]
    if curve.periodic:
        cont = [p - int(m) for m in curve.mults[1:-1]] + [p - int(curve.mults[0])]
    else:
        cont = [p - int(m) for m in curve.mults[1:-1]]
    merged = bs.merge_bezier_pieces([pc[1] for pc in pieces], breaks, cont, rational=curve.is_rational,
                                    periodic=curve.periodic)
    assert_same_arrays(merged, curve)
    assert_same_curve(curve, merged)


def test_many_poles_use_the_local_solver_and_match_occ():
    """Above bs.GLOBAL_SOLVE_POLES poles the merge solves per pole; same answers as OCC."""
    rng = np.random.default_rng(425)
    p, spans = 4, 120
    knots = np.concatenate([[0.0], np.cumsum(np.exp(rng.uniform(-1, 1, spans)))])
    mults = np.array([p + 1] + [int(rng.choice([1, 1, 2, 3])) for _ in range(spans - 1)] + [p + 1])
    n = int(mults.sum()) - p - 1
    curve = NurbsCurve(p, knots, mults, rng.normal(size=(n, 3)), rng.uniform(0.5, 2, n))
    ours = bs.elevate_degree(curve, 2)
    assert ours.n_poles > bs.GLOBAL_SOLVE_POLES
    assert_same_curve(curve, ours)
    ref = occ_curve(curve)
    ref.IncreaseDegree(p + 2)
    assert_same_arrays(ours, from_occ_curve(ref))
    pieces = bs.bezier_pieces(ours)
    merged = bs.merge_bezier_pieces([c for _, c in pieces], ours.knots, [p + 2 - int(m) for m in ours.mults[1:-1]],
                                    rational=True)
    assert_same_arrays(merged, ours)


def test_merge_scalar_function_pieces():
    rng = np.random.default_rng(426)
    f = NurbsCurve(3, [0.0, 0.4, 1.0], [4, 1, 4], rng.normal(size=5))
    pieces = [c for _, c in bs.bezier_pieces(f)]
    assert pieces[0].shape == (4, 1)
    merged = bs.merge_bezier_pieces([c[:, 0] for c in pieces], f.knots, 2)
    assert_same_arrays(merged, f)


def test_merge_bezier_pieces_of_mixed_degree():
    rng = np.random.default_rng(420)
    curve = random_curve(rng, degree=3, periodic=False, rational=False, spans=4)
    pieces = bs.bezier_pieces(curve)
    from kernel.bezier import elevate
    ctrls = [elevate(c, 2) if i % 2 else c for i, (_, c) in enumerate(pieces)]
    breaks = curve.knots
    cont = [3 - int(m) for m in curve.mults[1:-1]]
    merged = bs.merge_bezier_pieces(ctrls, breaks, cont)
    assert merged.degree == 5
    assert_same_curve(curve, merged)
    ref = occ_curve(curve)
    ref.IncreaseDegree(5)
    assert_same_arrays(merged, from_occ_curve(ref))


def scale_of_pieces(pieces):
    return float(np.abs(np.stack(pieces)).max())


def test_merge_bezier_pieces_rejects_pieces_that_do_not_join():
    rng = np.random.default_rng(430)
    curve = random_curve(rng, degree=4, periodic=False, rational=False, spans=3)
    curve = NurbsCurve(4, curve.knots, [5, 1, 1, 5], rng.normal(size=(7, 3)))  # C^3 everywhere
    pieces = [c for _, c in bs.bezier_pieces(curve)]
    breaks = curve.knots
    assert_same_curve(curve, bs.merge_bezier_pieces(pieces, breaks, 3))
    # a gap: not even C^0
    gap = [pieces[0], pieces[1] + np.array([0.0, 1e-6, 0.0]), pieces[2]]
    with pytest.raises(ValueError, match=r"pieces 0 and 1 do not join C\^0 .* order 0 is 1e-06"):
        bs.merge_bezier_pieces(gap, breaks, 0)
    # a kink: C^0 but asked for C^1
    kink = [pc.copy() for pc in pieces]
    kink[1][1] += [0.0, 0.0, 1e-3]
    with pytest.raises(ValueError, match=r"pieces 0 and 1 do not join C\^1 .* derivative order 1"):
        bs.merge_bezier_pieces(kink, breaks, 1)
    kinked = bs.merge_bezier_pieces(kink, breaks, [0, 2])  # the moved point is not seen by order <= 2 at joint 1
    assert kinked.mults.tolist() == [5, 4, 2, 5]
    again = np.stack([c for _, c in bs.bezier_pieces(kinked)])
    assert np.abs(again - np.stack(kink)).max() <= RTOL * scale_of_pieces(kink)
    # a rounding-size perturbation passes, one above the tolerance does not
    scale = scale_of_pieces(pieces)
    tiny = [pieces[0], pieces[1] * (1 + 1e-15), pieces[2]]
    bs.merge_bezier_pieces(tiny, breaks, 3)
    small = [pieces[0], pieces[1] + np.array([1e-10 * scale, 0, 0]), pieces[2]]
    with pytest.raises(ValueError, match="do not join"):
        bs.merge_bezier_pieces(small, breaks, 0)
    with pytest.raises(ValueError, match="from 0 to degree - 1 = 3"):
        bs.merge_bezier_pieces(pieces, breaks, 4)
    with pytest.raises(ValueError, match="3 pieces need 4 breakpoints"):
        bs.merge_bezier_pieces(pieces, breaks[:-1], 0)
    with pytest.raises(ValueError, match="one per joint"):
        bs.merge_bezier_pieces(pieces, breaks, [0, 0, 0])


@pytest.mark.parametrize("seed", range(4))
def test_merge_bezier_patches_gives_back_the_surface(seed):
    rng = np.random.default_rng(440 + seed)
    surf = random_surface(rng, periodic=(seed == 1, seed == 2))
    patches = bs.bezier_patches(surf)
    grid = [[pc[2] for pc in row] for row in patches]
    du, dv = surf.degree

    def cont(knots, mults, p, periodic):
        inner = [p - int(m) for m in mults[1:-1]]
        return inner + [p - int(mults[0])] if periodic else inner

    merged = bs.merge_bezier_patches(grid, surf.knots_u, surf.knots_v,
                                     cont(surf.knots_u, surf.mults_u, du, surf.periodic[0]),
                                     cont(surf.knots_v, surf.mults_v, dv, surf.periodic[1]),
                                     rational=surf.is_rational, periodic=surf.periodic)
    assert_same_arrays(merged, surf)
    assert_same_surface(surf, merged)


def occ_bezier_arcs(curve: NurbsCurve) -> list[np.ndarray]:
    """Bezier control points of a polynomial curve by OCC's GeomConvert_BSplineCurveToBezierCurve."""
    conv = GeomConvert_BSplineCurveToBezierCurve(occ_curve(curve))
    out = []
    for i in range(1, conv.NbArcs() + 1):
        arc = conv.Arc(i)
        out.append(np.array([[arc.Pole(j).X(), arc.Pole(j).Y(), arc.Pole(j).Z()]
                             for j in range(1, arc.NbPoles() + 1)]))
    return out


@pytest.mark.parametrize("degree, cont", [(8, [2, 2, 4, 2, 4, 4, 2]), (10, [2, 3, 3, 2, 7, 3, 2]),
                                          (5, [4, 4, 4, 4, 4, 4, 4]), (3, [0, 1, 2, 0, 1, 2, 2]),
                                          (20, [19, 19, 19, 19, 19, 19, 19])])
def test_merge_assembles_the_poles_of_occs_pieces(degree, cont):
    """The pole-assembly merge (most poles are Bezier points, the others blossoms of one piece) gives back
    the spline whose pieces OCC extracted: same poles to rounding, with the multiplicities degree - c of
    the conversion (C^2 at knots, C^3..C^(n-1) at surrogate breakpoints) and uneven spans.  Degree 20 with
    C^19 joints (windows far from every piece: the blossoms lose ~7 digits) takes the least-squares form."""
    rng = np.random.default_rng(460 + degree)
    knots = np.concatenate([[0.0], np.cumsum(np.exp(rng.uniform(-1.2, 1.2, len(cont) + 1)))])
    mults = np.array([degree + 1] + [degree - c for c in cont] + [degree + 1])
    n = int(mults.sum()) - degree - 1
    curve = NurbsCurve(degree, knots, mults, rng.normal(size=(n, 3)) * 7.0)
    merged = bs.merge_bezier_pieces(occ_bezier_arcs(curve), knots, cont)
    assert merged.mults.tolist() == mults.tolist()
    if degree <= 10:  # at degree 20, C^19 poles are ill-conditioned in the pieces (OCC rounding x 1e4)
        assert np.abs(merged.poles - curve.poles).max() <= 1e-14 * np.abs(curve.poles).max() * degree
    assert_same_curve(curve, merged)


def test_merge_rejects_pieces_that_are_not_ck_instead_of_smoothing():
    """Pieces that are C^1 but not C^2 at a joint are refused when C^2 is asked (no silent smoothing), and
    accepted as they are when C^1 is asked; a change of an inner Bezier point that no derivative of order
    <= c at either end sees is kept exactly."""
    rng = np.random.default_rng(470)
    p = 8
    knots = np.array([0.0, 0.7, 1.5, 2.1])
    curve = NurbsCurve(p, knots, [p + 1, p - 2, p - 2, p + 1], rng.normal(size=(p + 1 + 2 * (p - 2), 3)))
    pieces = occ_bezier_arcs(curve)
    bent = [pc.copy() for pc in pieces]
    bent[1][2] += [0.0, 0.0, 1e-4]  # second derivative at the start of piece 1 changes: C^1 at joint 0
    with pytest.raises(ValueError, match=r"pieces 0 and 1 do not join C\^2 .* derivative order 2"):
        bs.merge_bezier_pieces(bent, knots, 2)
    kinked = bs.merge_bezier_pieces(bent, knots, [1, 2])
    again = np.stack([c for _, c in bs.bezier_pieces(kinked)])
    assert np.abs(again - np.stack(bent)).max() <= RTOL * scale_of_pieces(bent)
    inner = [pc.copy() for pc in pieces]
    inner[1][4] += [1e-3, 0.0, 0.0]  # seen only by derivatives of order >= 4 at both ends of piece 1
    merged = bs.merge_bezier_pieces(inner, knots, 2)
    again = np.stack([c for _, c in bs.bezier_pieces(merged)])
    assert np.abs(again - np.stack(inner)).max() <= RTOL * scale_of_pieces(inner)
    assert np.abs(again[1][4] - pieces[1][4] - [1e-3, 0.0, 0.0]).max() <= RTOL * scale_of_pieces(inner)


def test_merge_bezier_patches_accepts_one_array():
    """The surface merge takes the grid as one (n_u, n_v, du + 1, dv + 1, dim) array (all rows at once)."""
    rng = np.random.default_rng(455)
    surf = random_surface(rng, degree=(4, 3), rational=False)
    patches = bs.bezier_patches(surf)
    grid = np.array([[pc[2] for pc in row] for row in patches])
    c_u = [4 - int(m) for m in surf.mults_u[1:-1]]
    c_v = [3 - int(m) for m in surf.mults_v[1:-1]]
    merged = bs.merge_bezier_patches(grid, surf.knots_u, surf.knots_v, c_u, c_v)
    assert_same_arrays(merged, surf)
    assert_same_surface(surf, merged)


def test_merge_bezier_patches_rejects_a_crack():
    rng = np.random.default_rng(450)
    surf = random_surface(rng, degree=(3, 3), rational=False)
    grid = [[pc[2].copy() for pc in row] for row in bs.bezier_patches(surf)]
    grid[1][0][0, :, :] += 1e-5  # the first row of patch (1, 0) leaves the edge it shares with (0, 0)
    c_u = [3 - int(m) for m in surf.mults_u[1:-1]]
    c_v = [3 - int(m) for m in surf.mults_v[1:-1]]
    with pytest.raises(ValueError, match=r"do not join C\^0"):
        bs.merge_bezier_patches(grid, surf.knots_u, surf.knots_v, c_u, c_v)


# ----------------------------------------------------------------------------- common degree and knots


@pytest.mark.parametrize("seed", range(10))
def test_common_degree_and_knots(seed):
    rng = np.random.default_rng(500 + seed)
    curves = [random_curve(rng, degree=int(rng.integers(1, 8)), periodic=bool(rng.integers(0, 2)),
                           dim=2) for _ in range(int(rng.integers(2, 5)))]
    out = bs.common_degree_and_knots(curves)
    first = out[0]
    for c, o in zip(curves, out):
        assert o.degree == max(c.degree for c in curves)
        assert o.knots.tolist() == first.knots.tolist() and o.mults.tolist() == first.mults.tolist()
        assert o.domain == curves[0].domain and o.is_rational == c.is_rational
        (a, b), (A, B) = c.domain, o.domain
        assert_same_curve(c, o, to_new=lambda u, a=a, b=b, A=A, B=B: A + (u - a) * ((B - A) / (b - a)),
                          bound=2 * RTOL)
        for k, m in zip(c.knots[1:-1], c.mults[1:-1]):  # every knot kept, with the elevated multiplicity
            x = A + (k - a) * ((B - A) / (b - a))
            hit = np.flatnonzero(np.abs(o.knots - x) <= 1e-12 * (B - A))
            assert hit.size == 1 and o.mults[hit[0]] >= m + o.degree - c.degree


def test_common_degree_and_knots_periodic_and_domain():
    rng = np.random.default_rng(520)
    curves = [random_curve(rng, degree=d, periodic=True, rational=True) for d in (2, 4, 3)]
    out = bs.common_degree_and_knots(curves, domain=(0.0, 1.0))
    assert all(o.periodic and o.domain == (0.0, 1.0) for o in out)
    for c, o in zip(curves, out):
        a, b = c.domain
        assert_same_curve(c, o, to_new=lambda u, a=a, b=b: (u - a) / (b - a), bound=2 * RTOL)
        assert o.mults.tolist() == out[0].mults.tolist()


def test_common_degree_and_knots_surfaces():
    rng = np.random.default_rng(530)
    surfs = [random_surface(rng, degree=(2, 3)), random_surface(rng, degree=(4, 1))]
    surfs[1] = bs.reparametrize(surfs[1], surfs[0].domain[0], surfs[0].domain[1])
    out = bs.common_degree_and_knots_surfaces(surfs)
    for s, o in zip(surfs, out):
        assert o.degree == (4, 3)
        assert o.knots_u.tolist() == out[0].knots_u.tolist() and o.mults_v.tolist() == out[0].mults_v.tolist()
        assert_same_surface(s, o)


def test_reparametrize_curve_and_surface():
    rng = np.random.default_rng(540)
    curve = random_curve(rng, rational=True)
    out = bs.reparametrize(curve, 10.0, 13.0)
    a, b = curve.domain
    assert out.domain == (10.0, 13.0)
    assert_same_curve(curve, out, to_new=lambda u: 10.0 + (u - a) * (3.0 / (b - a)))
    with pytest.raises(ValueError, match="increasing"):
        bs.reparametrize(curve, 1.0, 1.0)
    surf = random_surface(rng)
    s2 = bs.reparametrize(surf, (0.0, 1.0), None)
    assert s2.domain == ((0.0, 1.0), surf.domain[1])
    (a, b), _ = surf.domain
    v = np.linspace(*surf.domain[1], 7)
    u = np.linspace(a, b, 7)
    assert np.abs(s2.evaluate((u - a) / (b - a), v) - surf.evaluate(u, v)).max() <= RTOL * np.abs(surf.poles).max()


def test_inputs_are_not_modified():
    rng = np.random.default_rng(550)
    curve = random_curve(rng, degree=3, periodic=True, rational=True)
    before = (curve.knots.copy(), curve.mults.copy(), curve.poles.copy(), curve.weights.copy())
    bs.insert_knot(curve, float(np.mean(curve.domain)))
    bs.elevate_degree(curve, 2)
    bs.to_clamped(curve)
    bs.bezier_pieces(curve)
    bs.common_degree_and_knots([curve, random_curve(rng)])
    after = (curve.knots, curve.mults, curve.poles, curve.weights)
    assert all(np.array_equal(x, y) for x, y in zip(before, after))
