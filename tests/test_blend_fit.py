"""Certified rolling-ball blend fitting (kernel.blend_fit), measured with kernel.envelope and OCC."""

import functools
import math

import numpy as np
import pytest

from freecad_blendspline.backends import get_backend
from kernel.blend_fit import exact_spine, fit_rolling_ball, general_feasibility, general_max_radius
from kernel.envelope import contact_measures, envelope_error, grid_points_normals
from kernel.errors import BadInputError, ToleranceUnreachableError
from kernel.offset_intersection import trace_offset_intersection
from kernel.quadrics import Cone, Cylinder, Plane, Sphere, Torus

BOX = ((-50.0, -50.0, -50.0), (50.0, 50.0, 50.0))
TEE = (Cylinder((0, 0, 0), (1, 0, 0), 5.0), Cylinder((0, 0, 0), (0, 0, 1), 3.0))
OCC_TEE_POLES = 3 * 42  # OCC 7.6.3's fillet on this tee (anchors.md 1.6), envelope error 9.6e-4


@functools.lru_cache(maxsize=None)
def _branches(quadrics, radius, sides, bounds=BOX):
    offsets = tuple(q.offset(s * radius) for q, s in zip(quadrics, sides))
    return trace_offset_intersection(*offsets, bounds)


def _occ_envelope_error(surface, quadrics, radius, sides, n=(48, 7)) -> float:
    """Envelope error with OCC's GeomAPI_ProjectPointOnSurf distances to the quadric surfaces
    (unsigned, so it checks |dist - R|), and the surface evaluated by OCC itself."""
    b = get_backend("ocp")
    (u0, u1), (v0, v1) = surface.domain
    u, v = np.linspace(u0, u1, n[0]), np.linspace(v0, v1, n[1])
    p, nrm = grid_points_normals(surface, u, v)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    p_occ = b.evaluate_surface(b.surface_to_native(surface), uu, vv)
    assert np.max(np.abs(p_occ - p)) < 1e-12
    natives = [b.quadric_to_native(q) for q in quadrics]
    # the side of the ball: the normal sign putting the first centre at distance R from quadric 0
    sgn = min((1.0, -1.0), key=lambda s: abs(quadrics[0].signed_distance(p[0, 0] + s * radius * nrm[0, 0])
                                             - sides[0] * radius))
    c = (p_occ + sgn * radius * nrm).reshape(-1, 3)
    return max(float(np.max(np.abs(b.distance_to_surface(nat, c) - radius))) for nat in natives)


def _check(fb, quadrics, radius, sides, tol):
    s = fb.surface
    cert = fb.certificate
    assert cert.measured <= cert.bound <= tol
    assert not cert.exact and "not a proof" in cert.method
    assert np.all(s.weights > 0)
    err, _ = envelope_error(s, quadrics, radius, sides, samples=(401, 17))
    assert err <= tol
    # an approximation, and the measurement sees its error (a blind measurement would give ~0)
    assert err > 1e-4 * tol
    assert _occ_envelope_error(s, quadrics, radius, sides) <= tol * 1.01 + 1e-12
    cm = contact_measures(s, quadrics, across="v", samples=300)
    assert cm["gap"] <= tol and cm["angle_deg"] <= math.degrees(10 * tol)
    # contacts are the boundary iso-curves, pcurves map onto them through the quadrics
    t = np.linspace(0.0, 1.0, 101)
    for k, q in enumerate(quadrics):
        boundary = s.evaluate(t, np.full_like(t, float(k)))
        assert np.max(np.abs(fb.contacts[k].evaluate(t) - boundary)) < 1e-12
        on_q = q.point(*np.moveaxis(fb.pcurves[k].evaluate(t), -1, 0))
        assert np.max(np.linalg.norm(on_q - boundary, axis=-1)) <= 2 * tol
    # the spine: ball centres, at distance R from both quadrics
    m = fb.spine.evaluate(t)
    for q, side in zip(quadrics, sides):
        assert np.max(np.abs(q.signed_distance(m) - side * radius)) <= tol
    return err


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_pipe_tee_beats_occ(tol):
    branches = _branches(TEE, 1.0, (1, 1))
    assert len(branches) == 2
    for br in branches:
        fb = fit_rolling_ball(TEE, 1.0, (1, 1), br, tol)
        assert fb.closed and fb.surface.periodic == (True, False)
        assert fb.surface.degree[1] == 2 and fb.surface.shape[1] == 3  # one exact arc across (90 deg)
        assert fb.max_arc_deg == pytest.approx(90.0, abs=0.01)
        n_poles = fb.surface.shape[0] * fb.surface.shape[1]
        assert n_poles < OCC_TEE_POLES  # at 1e-9 too
        _check(fb, TEE, 1.0, (1, 1), tol)


def test_pipe_tee_tight_contact_gap():
    # the contact quality: gap within 1e-9 and tangent planes within 0.001 degrees, at an
    # envelope tolerance of 1e-6, still with fewer poles than OCC
    br = _branches(TEE, 1.0, (1, 1))[0]
    fb = fit_rolling_ball(TEE, 1.0, (1, 1), br, 1e-6, gap_tolerance=1e-9)
    assert fb.surface.shape[0] * fb.surface.shape[1] < OCC_TEE_POLES
    cm = contact_measures(fb.surface, TEE, across="v", samples=1000)
    assert cm["gap"] <= 1e-9 and cm["angle_deg"] <= 1e-3
    assert max(fb.contact_gap) <= 1e-9 and max(fb.pcurve_deviation) <= 2e-9
    _check(fb, TEE, 1.0, (1, 1), 1e-6)


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_skew_cylinders(tol):
    quads = (Cylinder((0, 0, 0), (1, 0, 0), 5.0), Cylinder((0, 1.5, 0), (0.2, 0.1, 1), 3.0))
    sides = (1, -1)  # ball outside the big cylinder, inside the small one
    branches = _branches(quads, 1.0, sides)
    fb = fit_rolling_ball(quads, 1.0, sides, branches[0], tol)
    assert fb.max_arc_deg > 120.0
    _check(fb, quads, 1.0, sides, tol)


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_off_axis_sphere_cylinder(tol):
    quads = (Cylinder((0, 0, 0), (1, 0, 0), 5.0), Sphere((1, 2, 4.5), 2.0))
    sides = (-1, 1)
    (br,) = _branches(quads, 1.0, sides)
    fb = fit_rolling_ball(quads, 1.0, sides, br, tol)
    _check(fb, quads, 1.0, sides, tol)


def test_open_branch_clamped_and_ends_on_the_box():
    lo, hi = (-50.0, -2.0, 0.0), (50.0, 50.0, 50.0)
    (br,) = _branches(TEE, 1.0, (1, 1), (lo, hi))
    fb = fit_rolling_ball(TEE, 1.0, (1, 1), br, 1e-6)
    assert not fb.closed and fb.surface.periodic == (False, False)
    ends = fb.spine.evaluate(np.array([0.0, 1.0]))
    assert np.allclose(ends[:, 1], -2.0, atol=1e-9)
    _check(fb, TEE, 1.0, (1, 1), 1e-6)


@pytest.mark.parametrize("wedge_deg, spans_across", [(20.0, 1), (5.0, 2)])
def test_sharp_wedge_arcs(wedge_deg, spans_across):
    # plane z = 0 and a plane through the x axis at a small angle: section arcs of 180 - angle
    # degrees, one span up to 170 degrees, two above
    a = math.radians(wedge_deg)
    quads = (Plane((0, 0, 0), (0, 0, 1)), Plane((0, 0, 0), (0, -math.sin(a), -math.cos(a))))
    (br,) = _branches(quads, 1.0, (1, 1), ((-5, -40, -5), (5, 5, 5)))
    fb = fit_rolling_ball(quads, 1.0, (1, 1), br, 1e-9)
    assert fb.max_arc_deg == pytest.approx(180.0 - wedge_deg, abs=1e-9)
    assert fb.surface.shape[1] == 2 * spans_across + 1
    assert list(fb.surface.knots_v) == ([0.0, 1.0] if spans_across == 1 else [0.0, 0.5, 1.0])
    assert np.all(fb.surface.weights > 0)
    err, _ = envelope_error(fb.surface, quads, 1.0, (1, 1), samples=(20, 41))
    assert err < 1e-12  # a straight spine: the fit is exact up to rounding
    # the spine is the line y = -cot(a/2), z = 1
    m = fb.spine.evaluate(np.linspace(0, 1, 11))
    assert np.allclose(m[:, 1:], [-1.0 / math.tan(a / 2), 1.0], atol=1e-12)


def test_unreachable_tolerance_and_bad_input():
    br = _branches(TEE, 1.0, (1, 1))[0]
    with pytest.raises(ToleranceUnreachableError, match="could not be fitted"):
        fit_rolling_ball(TEE, 1.0, (1, 1), br, 1e-9, degree=3, max_spans=12)
    with pytest.raises(BadInputError, match="radius"):
        fit_rolling_ball(TEE, -1.0, (1, 1), br)
    with pytest.raises(BadInputError, match="ball_side"):
        fit_rolling_ball(TEE, 1.0, (1, 2), br)
    with pytest.raises(BadInputError, match="tolerance"):
        fit_rolling_ball(TEE, 1.0, (1, 1), br, tolerance=float("nan"))
    with pytest.raises(BadInputError, match="gap_tolerance"):
        fit_rolling_ball(TEE, 1.0, (1, 1), br, gap_tolerance=0.0)
    with pytest.raises(BadInputError, match="SpineBranch"):
        fit_rolling_ball(TEE, 1.0, (1, 1), br.points)


def test_cone_cylinder():
    # the cone's |grad F| (distance from the apex) enters the spine parameter
    quads = (Cone((0, 0, -8), (0, 0, 1), 0.5), Cylinder((0, 0, 0), (1, 0.2, 0), 2.0))
    branches = _branches(quads, 0.5, (1, 1), ((-20, -20, -20), (20, 20, 20)))
    assert len(branches) == 2
    fb = fit_rolling_ball(quads, 0.5, (1, 1), branches[0], 1e-6)
    _check(fb, quads, 0.5, (1, 1), 1e-6)


def test_long_loop_spine_closes():
    # a 52-unit loop whose start plane (through the first point, normal to the tangent) the loop
    # crosses again elsewhere in the same direction: the spine ODE must run to the start point
    # itself, not stop at that crossing (it did, 5 units short, and no fit converged)
    quads = (Cylinder((0, 0, 0), (1, 0, 0), 4.0), Cone((0.3, 0.2, 9), (0.05, 0.1, -1), 0.35))
    box = ((-12.0,) * 3, (12.0,) * 3)
    offsets = tuple(q.offset(0.6) for q in quads)
    (br,) = trace_offset_intersection(*offsets, box)
    assert br.closed and br.length > 50.0
    spine = exact_spine(offsets, br)
    m = spine(np.linspace(0.0, 1.0, 8001))
    assert np.linalg.norm(m[-1] - m[0]) < 1e-9
    # the exact spine passes through every traced point (the whole loop, once)
    seg = np.linalg.norm(np.diff(m, axis=0), axis=1).max()
    gaps = np.min(np.linalg.norm(br.points[:, None, :] - m[None, ::2, :], axis=2), axis=1)
    assert gaps.max() < 2 * seg
    fb = fit_rolling_ball(quads, 0.6, (1, 1), br, 1e-6)
    _check(fb, quads, 0.6, (1, 1), 1e-6)


def _tee_radius_limit() -> float:
    """The tee's spine x = a cos f, y = a sin f, z = sqrt(b^2 - a^2 sin^2 f) (a = 3 + r, b = 5 + r)
    is most curved at f = pi/2, where kappa^2 = 1 / (b^2 - a^2) + 1 / a^2: the radius with
    r kappa = 1 there."""
    from scipy.optimize import brentq

    return brentq(lambda r: r * r * (1.0 / (16.0 + 4.0 * r) + 1.0 / (3.0 + r) ** 2) - 1.0, 1.0, 10.0, xtol=1e-15)


def _tee_max_curvature(r: float) -> float:
    """max over f of the curvature |x' x x''| / |x'|^3 of the parametrisation above (dense scan)."""
    a, b = 3.0 + r, 5.0 + r
    f = np.linspace(0.0, 2.0 * np.pi, 20001)
    s, c = np.sin(f), np.cos(f)
    z = np.sqrt(b * b - a * a * s * s)
    zp = -a * a * s * c / z
    zpp = -(a * a * (c * c - s * s) * z - a * a * s * c * zp) / z ** 2
    d1 = np.stack([-a * s, a * c, zp], axis=-1)
    d2 = np.stack([-a * c, -a * s, zpp], axis=-1)
    return float(np.max(np.linalg.norm(np.cross(d1, d2), axis=-1) / np.linalg.norm(d1, axis=-1) ** 3))


def test_general_max_radius_tee_is_the_analytic_curvature_limit():
    ref = _tee_radius_limit()
    assert ref * _tee_max_curvature(ref) == pytest.approx(1.0, abs=1e-9)  # f = pi/2 is the maximum
    limit = general_max_radius(TEE, (1, 1), BOX, start=1.0)
    assert limit == pytest.approx(ref, rel=1e-6)
    assert general_max_radius(TEE, (1, 1), BOX, start=8.0) == pytest.approx(ref, rel=1e-6)  # from above


def test_tee_limit_brute_force():
    limit = general_max_radius(TEE, (1, 1), BOX, start=1.0)
    assert general_feasibility(TEE, 1.01 * limit, (1, 1), BOX).reason == "curvature"
    ok = general_feasibility(TEE, 0.99 * limit, (1, 1), BOX)
    assert ok.reason == "" and -0.02 < ok.margin < 0.0 and len(ok.branches) == 2
    r = 0.99 * limit
    for br in _branches(TEE, r, (1, 1)):
        fb = fit_rolling_ball(TEE, r, (1, 1), br, 1e-6)
        _check(fb, TEE, r, (1, 1), 1e-6)


def test_general_max_radius_torus_offset_limit():
    # ball outside a torus (R 5, r 1.5) and a tilted cone: the offset torus stays a ring torus
    # only up to radius R - r = 3.5, before any curvature or arc limit
    quads = (Cone((0.3, 0.2, 9), (0.05, 0.05, -1), 0.45), Torus((0, 0, 0), (0, 0, 1), 5.0, 1.5))
    box = ((-12.0,) * 3, (12.0,) * 3)
    assert general_max_radius(quads, (1, 1), box, start=0.4) == pytest.approx(3.5, rel=1e-6)
    assert general_feasibility(quads, 3.5 * (1 + 1e-5), (1, 1), box).reason == "offset"


def test_general_feasibility_reasons_and_bad_input():
    quads = (Sphere((0, 0, 0), 2.0), Cylinder((0, 0, 0), (0, 0.3, 1), 1.0))
    assert general_feasibility(quads, 2.5, (-1, 1), BOX).reason == "offset"  # ball inside the sphere
    far = (Sphere((0, 0, 0), 1.0), Sphere((20, 0, 0), 1.0))
    assert general_feasibility(far, 1.0, (1, 1), BOX).reason == "no contact"
    with pytest.raises(BadInputError, match="start"):
        general_max_radius(TEE, (1, 1), BOX, start=-1.0)
    with pytest.raises(BadInputError, match="ball_side"):
        general_max_radius(TEE, (1, 0), BOX)
    with pytest.raises(BadInputError, match="radius"):
        general_feasibility(TEE, float("nan"), (1, 1), BOX)
    with pytest.raises(BadInputError, match="Quadric"):
        general_feasibility((TEE[0], "plane"), 1.0, (1, 1), BOX)
    with pytest.raises(BadInputError, match="bounds"):
        general_max_radius(TEE, (1, 1), ((0, 0, 0), (1, -1, 1)))


def test_general_max_radius_curvature_limit_on_tilted_tori():
    # no closed form here: at 0.99 of the limit the blend fits, and the curvature the predicate
    # binds on is that of the fitted spine B-spline (its own derivatives, not the predicate's
    # finite differences of the offsets' normals)
    quads = (Torus((0, 0, 0), (0, 0, 1), 5.0, 1.5), Torus((1.0, 0.5, 0.3), (1, 0.2, 0.1), 4.0, 1.2))
    box = ((-12.0,) * 3, (12.0,) * 3)
    limit = general_max_radius(quads, (1, 1), box, start=0.4)
    assert general_feasibility(quads, 1.01 * limit, (1, 1), box).reason == "curvature"
    r = 0.99 * limit
    res = general_feasibility(quads, r, (1, 1), box)
    assert res.reason == "" and len(res.branches) == 2
    t = np.linspace(0.0, 1.0, 20001)
    worst = 0.0
    for br in res.branches:
        fb = fit_rolling_ball(quads, r, (1, 1), br, 1e-6)
        d = fb.spine.derivatives(t, 2)
        kappa = np.linalg.norm(np.cross(d[1], d[2]), axis=-1) / np.linalg.norm(d[1], axis=-1) ** 3
        worst = max(worst, r * float(kappa.max()))
    assert 0.98 < worst < 1.0
    assert worst == pytest.approx(1.0 + res.margin, abs=1e-5)
