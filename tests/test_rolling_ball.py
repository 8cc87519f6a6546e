"""Rolling-ball blends in the exact configurations (kernel.rolling_ball).

Reference: for every case the spine (circle or line of ball centres) is worked out by hand from the
geometry (comments give the derivation), and every sampled point of the NURBS blend must lie at
distance R from it, the boundary curves on the two surfaces, the tangent planes equal along them.
The envelope error is measured with the kernel's analytic distances and, independently, by OCC
(GeomAPI_ProjectPointOnSurf on Geom_*Surface through the OCP backend).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from freecad_blendspline.backends import get_backend
from freecad_blendspline.job_blend import occ_envelope_error
from kernel.envelope import contact_measures, envelope_error
from kernel.errors import BadInputError, NoContactError, RadiusTooLargeError, UnsupportedError
from kernel.quadrics import Cone, Cylinder, Plane, Sphere, Torus
from kernel.rolling_ball import classify, max_radius, rolling_ball_blend

BOX = ((-50.0, -50.0, -50.0), (50.0, 50.0, 50.0))


def _grid(face, n=25):
    (a, b), (c, d) = face.surface.domain
    uu, vv = np.meshgrid(np.linspace(a, b, n), np.linspace(c, d, n), indexing="ij")
    return face.surface.evaluate(uu, vv).reshape(-1, 3)


def _distance_to_circle(p, centre, axis, rho):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    r = p - np.asarray(centre, float)
    h = r @ axis
    perp = np.linalg.norm(r - h[:, None] * axis, axis=1)
    return np.hypot(perp - rho, h)


def _distance_to_line(p, point, direction):
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    r = p - np.asarray(point, float)
    return np.linalg.norm(r - (r @ d)[:, None] * d, axis=1)


def _check_quality(blend, quadrics, radius):
    ocp = get_backend("ocp")
    for face in blend.faces:
        err, _ = envelope_error(face.surface, quadrics, radius, blend.ball_side, 40)
        assert err <= 1e-12 * max(1.0, radius)
        occ, _ = occ_envelope_error(face, quadrics, radius, ocp, 16)
        assert occ <= 1e-9
        cm = contact_measures(face.surface, quadrics, across=face.across, samples=60)
        assert cm["gap"] <= 1e-12 * 50
        assert cm["angle_deg"] <= 1e-6
    cert = blend.certificate
    assert cert.exact and cert.bound == 0.0 and cert.measured <= 1e-12 * 50 and cert.samples > 0


# (name, quadrics, radius, ball_side, expected spine circle (centre, axis, rho))
def _torus_cases():
    cases = []
    # boss on a plate: plane z = 0, cylinder R3 about z, ball outside both: centre at height 1,
    # distance 3 + 1 from the axis
    cases.append(("plane-cylinder boss", (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0)),
                  1.0, (1, 1), ((0, 0, 1), (0, 0, 1), 4.0)))
    # dome on a plate: sphere R5 centred at z = -2 (above the plane up to z = 3), ball outside both:
    # centre at height 1 and distance 6 from the sphere centre: rho = sqrt(36 - 3^2)
    cases.append(("plane-sphere", (Plane((0, 0, 0), (0, 0, 1)), Sphere((0, 0, -2), 5.0)), 1.0, (1, 1),
                  ((0, 0, 1), (0, 0, 1), math.sqrt(27.0))))
    # sphere R6 with a coaxial cylinder R2 (anchors.md 1.6: OCC approximates), ball outside both:
    # rho = 3, |centre| = 7 -> h = sqrt(49 - 9)
    cases.append(("sphere-coaxial cylinder", (Sphere((0, 0, 0), 6.0), Cylinder((0, 0, 0), (0, 0, 1), 2.0)), 1.0,
                  (1, 1), ((0, 0, math.sqrt(40.0)), (0, 0, 1), 3.0)))
    # cone (apex (0,0,10), axis -z, half angle 30 deg) with a coaxial cylinder R2, ball outside both:
    # the cone's distance at (rho, h): (rho - (10 - h) tan a) cos a = 1 with rho = 3
    a = math.radians(30.0)
    h = 10.0 - (3.0 - 1.0 / math.cos(a)) / math.tan(a)
    cases.append(("cone-coaxial cylinder", (Cone((0, 0, 10), (0, 0, -1), a), Cylinder((0, 0, 0), (0, 0, 1), 2.0)),
                  1.0, (1, 1), ((0, 0, h), (0, 0, 1), 3.0)))
    # two spheres R4 at the origin and R3 at (0, 0, 5) (they intersect), ball outside both: centre at
    # distance 5 and 4 from the two centres: h = (25 - 16 + 25) / 10, rho = sqrt(25 - h^2)
    h2 = (25.0 - 16.0 + 25.0) / 10.0
    cases.append(("sphere-sphere", (Sphere((0, 0, 0), 4.0), Sphere((0, 0, 5), 3.0)), 1.0, (1, 1),
                  ((0, 0, h2), (0, 0, 1), math.sqrt(25.0 - h2 * h2))))
    # cone boss on a plate: cone apex (0,0,6), axis -z (opening downwards), half angle 45 deg, plane
    # z = 0, ball outside both: height 1, cone distance (rho - (6 - 1)) cos 45 = 1
    cases.append(("plane-cone", (Plane((0, 0, 0), (0, 0, 1)), Cone((0, 0, 6), (0, 0, -1), math.pi / 4)), 1.0,
                  (1, 1), ((0, 0, 1), (0, 0, 1), 5.0 + math.sqrt(2.0))))
    # cup: plane z = 0 with the ball above it, inside a cylinder R3 (ball_side -1): rho = 3 - 0.5
    cases.append(("plane-cylinder cup", (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0)), 0.5,
                  (1, -1), ((0, 0, 0.5), (0, 0, 1), 2.5)))
    # a tilted axis: the boss of the first case moved and rotated
    ax = np.array([1.0, 2.0, 2.0]) / 3.0
    o = np.array([1.0, -2.0, 3.0])
    cases.append(("tilted boss", (Plane(o, ax), Cylinder(o, ax, 3.0)), 1.0, (1, 1), (o + ax, ax, 4.0)))
    return cases


@pytest.mark.parametrize("name, quadrics, radius, sides, spine", _torus_cases(), ids=[c[0] for c in _torus_cases()])
def test_exact_torus_blends_equal_the_analytic_blend(name, quadrics, radius, sides, spine):
    assert classify(*quadrics) == "revolution"
    centre, axis, rho = spine
    # near: the spine component of this centre (the sphere-cylinder pair has a second one below)
    blend = rolling_ball_blend(quadrics, radius, sides, bounds=BOX, near=centre)
    assert blend.exact and len(blend.faces) == 1
    face = blend.faces[0]
    assert face.kind == "torus" and isinstance(face.analytic, Torus)
    assert face.analytic.major_radius == pytest.approx(rho, rel=1e-12)
    assert face.analytic.minor_radius == pytest.approx(radius, rel=1e-12)
    assert np.allclose(face.analytic.center, centre, atol=1e-12 * 10)
    p = _grid(face)
    assert np.max(np.abs(_distance_to_circle(p, centre, axis, rho) - radius)) <= 1e-12 * 10
    # the NURBS is OCC's torus with the same placement: compare points with OCC's analytic surface
    ocp = get_backend("ocp")
    native = ocp.quadric_to_native(face.analytic)
    assert np.max(ocp.distance_to_surface(native, p)) <= 1e-12 * 10
    _check_quality(blend, quadrics, radius)


def test_box_edge_is_an_exact_cylinder():
    # planes x = 0 (outward -x) and y = 0 (outward -y), the solid in x, y > 0, ball inside: the spine
    # is the line x = y = r along z, clipped to the bounds
    q = (Plane((0, 0, 0), (-1, 0, 0)), Plane((0, 0, 0), (0, -1, 0)))
    blend = rolling_ball_blend(q, 2.0, (-1, -1), bounds=((-5, -5, -5), (5, 5, 5)))
    face, = blend.faces
    assert face.kind == "cylinder" and face.exact and classify(*q) == "extrusion"
    p = _grid(face)
    assert np.max(np.abs(_distance_to_line(p, (2, 2, 0), (0, 0, 1)) - 2.0)) <= 1e-13
    assert p[:, 2].min() == pytest.approx(-5.0, abs=1e-12) and p[:, 2].max() == pytest.approx(5.0, abs=1e-12)
    # the quarter arc towards the edge: every point has x, y <= 2 (the side of the edge at the origin)
    assert np.all(p[:, :2] <= 2.0 + 1e-12)
    _check_quality(blend, q, 2.0)


@pytest.mark.parametrize("case", ["plane-parallel cylinder", "parallel cylinders", "oblique planes"])
def test_extrusion_cases(case):
    if case == "plane-parallel cylinder":
        # cylinder R2 along x, axis at height 1: it cuts the plane z = 0; ball above the plane and outside
        # the cylinder: centre at height 0.5 and distance 2.5 from the axis (0, 0, 1): y = +-sqrt(2.5^2 - 0.5^2)
        q = (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 1), (1, 0, 0), 2.0))
        r, sides = 0.5, (1, 1)
        lines = [((0, s * math.sqrt(6.0), 0.5), (1, 0, 0)) for s in (1, -1)]
    elif case == "parallel cylinders":
        # R3 about z and R2 about the line x = 4: ball outside both at distance 4 and 3: x = (16-9+16)/8
        q = (Cylinder((0, 0, 0), (0, 0, 1), 3.0), Cylinder((4, 0, 0), (0, 0, 1), 2.0))
        r, sides = 1.0, (1, 1)
        x = (16.0 - 9.0 + 16.0) / 8.0
        lines = [((x, s * math.sqrt(16.0 - x * x), 0), (0, 0, 1)) for s in (1, -1)]
    else:
        # planes z = 0 (up) and the plane through the x axis at 60 degrees, ball above both (inside the
        # wedge of 120 degrees): the spine is on the bisector at distance r from both
        n1 = np.array([0.0, -math.sin(math.radians(60)), math.cos(math.radians(60))])
        q = (Plane((0, 0, 0), (0, 0, 1)), Plane((0, 0, 0), n1))
        r, sides = 1.0, (1, 1)
        # centre c with c.z = 1 and c.n1 = 1: c = (0, y, 1), -y sin60 + cos60 = 1
        y = (math.cos(math.radians(60)) - 1.0) / math.sin(math.radians(60))
        lines = [((0, y, 1), (1, 0, 0))]
    blend = rolling_ball_blend(q, r, sides, bounds=((-10, -10, -10), (10, 10, 10)))
    assert blend.exact and len(blend.faces) == len(lines)
    for face in blend.faces:
        p = _grid(face)
        d = min(np.max(np.abs(_distance_to_line(p, pt, di) - r)) for pt, di in lines)
        assert d <= 1e-12 * 10
    _check_quality(blend, q, r)


def test_sphere_through_coaxial_cylinder_has_two_blends():
    q = (Sphere((0, 0, 0), 6.0), Cylinder((0, 0, 0), (0, 0, 1), 2.0))
    blend = rolling_ball_blend(q, 1.0, (1, 1), bounds=BOX)
    heights = sorted(float(f.analytic.center[2]) for f in blend.faces)
    assert heights == pytest.approx([-math.sqrt(40.0), math.sqrt(40.0)], rel=1e-12)
    _check_quality(blend, q, 1.0)


def test_two_spine_circles_and_near():
    # torus (major 5, minor 2) about z cut by the plane z = 0; ball above the plane, outside the tube:
    # offset circle (rho - 5)^2 + h^2 = 9 meets h = 1 at rho = 5 -+ sqrt(8): an inner and an outer fillet
    q = (Plane((0, 0, 0), (0, 0, 1)), Torus((0, 0, 0), (0, 0, 1), 5.0, 2.0))
    blend = rolling_ball_blend(q, 1.0, (1, 1), bounds=BOX)
    rhos = sorted(f.analytic.major_radius for f in blend.faces)
    assert rhos == pytest.approx([5 - math.sqrt(8), 5 + math.sqrt(8)], rel=1e-12)
    _check_quality(blend, q, 1.0)
    inner = rolling_ball_blend(q, 1.0, (1, 1), bounds=BOX, near=(2.0, 0.0, 0.0))
    assert [f.analytic.major_radius for f in inner.faces] == pytest.approx([5 - math.sqrt(8)], rel=1e-12)


def test_bounds_clip_the_spine_with_characteristic_arcs():
    q = (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0))
    box = ((-10.0, -10.0, -10.0), (2.0, 10.0, 10.0))   # x <= 2 cuts the spine circle rho = 4 at x = 2
    blend = rolling_ball_blend(q, 1.0, (1, 1), bounds=box)
    face, = blend.faces
    assert not face.closed
    spine = face.spine.evaluate(np.linspace(*face.spine.domain, 200))
    assert np.all(spine[:, 0] <= 2.0 + 1e-12)
    ends = face.spine.evaluate(np.array(face.spine.domain))
    assert ends[:, 0] == pytest.approx([2.0, 2.0], abs=1e-12)
    (u0, u1), _ = face.analytic_range
    assert u1 - u0 == pytest.approx(2 * math.pi - 2 * math.acos(0.5), rel=1e-12)


def test_max_radius_of_a_cup_and_the_error_that_names_it():
    # ball inside a cylinder R3 resting on the bottom z = 0: spine rho = 3 - r, a torus needs rho > r
    q = (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0))
    assert max_radius(q, (1, -1), BOX) == pytest.approx(1.5, rel=1e-10)
    ok = rolling_ball_blend(q, 1.4, (1, -1), bounds=BOX)
    assert ok.max_radius == pytest.approx(1.5, rel=1e-10)
    with pytest.raises(RadiusTooLargeError) as err:
        rolling_ball_blend(q, 2.0, (1, -1), bounds=BOX)
    assert err.value.limit == pytest.approx(1.5, rel=1e-10)
    assert "largest feasible radius is 1.5" in str(err.value)


def test_ball_inside_a_small_sphere_is_too_large():
    # ball inside a sphere R2, above the plane z = 0 through its centre: centre at height r, distance 2 - r
    # from the sphere centre, rho = sqrt((2 - r)^2 - r^2) > r  <=>  r < 2 / (1 + sqrt 2)
    q = (Plane((0, 0, 0), (0, 0, 1)), Sphere((0, 0, 0), 2.0))
    limit = 2.0 / (1.0 + math.sqrt(2.0))
    assert max_radius(q, (1, -1), BOX) == pytest.approx(limit, rel=1e-10)
    with pytest.raises(RadiusTooLargeError) as err:
        rolling_ball_blend(q, 1.0, (1, -1), bounds=BOX)
    assert err.value.limit == pytest.approx(limit, rel=1e-10)


@pytest.mark.parametrize("args, kind", [
    (((Plane((0, 0, 0), (0, 0, 1)), Plane((0, 0, 5), (0, 0, 1))), 1.0, (1, 1)), NoContactError),
    (((Plane((0, 0, 0), (0, 0, 1)), Plane((0, 0, 0), (0, 0, 1))), 1.0, (1, 1)), BadInputError),
    (((Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0)), -1.0, (1, 1)), BadInputError),
    (((Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0)), float("nan"), (1, 1)), BadInputError),
    (((Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0)), 1.0, (1, 0)), BadInputError),
    (((Plane((0, 0, 0), (0, 0, 1)), "cylinder"), 1.0, (1, 1)), UnsupportedError),
    (((Sphere((0, 0, 0), 2.0), Sphere((0, 0, 0), 5.0)), 1.0, (1, -1)), NoContactError),
])
def test_bad_input(args, kind):
    with pytest.raises(kind) as err:
        rolling_ball_blend(*args, bounds=BOX)
    assert str(err.value)


def test_infinite_cylinder_needs_bounds():
    q = (Plane((0, 0, 0), (-1, 0, 0)), Plane((0, 0, 0), (0, -1, 0)))
    with pytest.raises(BadInputError, match="bounds"):
        rolling_ball_blend(q, 1.0, (-1, -1))


# --------------------------------------------------------------------------- pipes along conics


def _min_distance_to_curve(points, curve_fn, derivative_fn, t_grid):
    """Distance of each point to the parametric curve: dense sampling, then Newton on (p - m).m' = 0."""
    m = curve_fn(t_grid)
    d = np.linalg.norm(points[:, None, :] - m[None, :, :], axis=2)
    t = t_grid[np.argmin(d, axis=1)]
    for _ in range(30):
        m, m1, m2 = curve_fn(t), derivative_fn(t, 1), derivative_fn(t, 2)
        r = points - m
        f = np.sum(r * m1, axis=1)
        fp = np.sum(r * m2, axis=1) - np.sum(m1 * m1, axis=1)
        t = t - f / fp
    return np.linalg.norm(points - curve_fn(t), axis=1)


def test_equal_cylinder_tee_is_an_exact_pipe_along_ellipses():
    # cylinders y^2 + z^2 = 1 and x^2 + z^2 = 1, ball R = 1/4 outside both (canal_digest.md F.6, G.15):
    # the spine is (5/4)(cos t, +-cos t, sin t) in the bisector planes, the blend an exact (6, 2) pipe;
    # the sections shrink to points where the cylinders are tangent (top and bottom): four faces
    q = (Cylinder((0, 0, 0), (1, 0, 0), 1.0), Cylinder((0, 0, 0), (0, 1, 0), 1.0))
    assert classify(*q, 0.25, (1, 1)) == "conic"
    blend = rolling_ball_blend(q, 0.25, (1, 1), bounds=BOX)
    assert blend.exact and len(blend.faces) == 4
    assert all(f.surface.degree == (6, 2) and f.kind == "pipe" for f in blend.faces)
    tt = np.linspace(0, 2 * math.pi, 2001)
    spines = [
        (lambda t, s=s: 1.25 * np.stack([np.cos(t), s * np.cos(t), np.sin(t)], axis=-1),
         lambda t, k, s=s: 1.25 * np.stack([np.cos(t + k * math.pi / 2), s * np.cos(t + k * math.pi / 2),
                                            np.sin(t + k * math.pi / 2)], axis=-1))
        for s in (1.0, -1.0)]
    for face in blend.faces:
        p = _grid(face, 21)
        d = min(np.max(np.abs(_min_distance_to_curve(p, f, df, tt) - 0.25)) for f, df in spines)
        assert d <= 1e-12
    _check_quality_pipe(blend, q, 0.25)


def _check_quality_pipe(blend, quadrics, radius, angle_deg=1e-3):
    ocp = get_backend("ocp")
    for face in blend.faces:
        err, _ = envelope_error(face.surface, quadrics, radius, blend.ball_side, 40)
        assert err <= 1e-12
        occ, _ = occ_envelope_error(face, quadrics, radius, ocp, 16)
        assert occ <= 1e-9
        cm = contact_measures(face.surface, quadrics, across=face.across, samples=60)
        assert cm["gap"] <= 1e-12 and cm["angle_deg"] <= angle_deg
        assert face.surface.weights.min() > 0
    assert blend.certificate.exact and blend.certificate.measured <= 1e-12


@pytest.mark.parametrize("beta_deg", [30.0, 45.0, 70.0])
def test_oblique_plane_cylinder_pipe_and_its_radius_limit(beta_deg):
    # plane z = 0, cylinder of radius 1 whose axis makes the angle beta with the plane normal; ball above
    # the plane, outside the cylinder: the spine is the ellipse with semi-axes 1 + r and (1 + r)/cos beta
    # in z = r, of largest curvature 1 / ((1 + r) cos beta): the pipe exists for r < cos b / (1 - cos b)
    b = math.radians(beta_deg)
    q = (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, math.sin(b), math.cos(b)), 1.0))
    r = 0.3
    blend = rolling_ball_blend(q, r, (1, 1), bounds=BOX)
    face, = blend.faces
    # Dahl's (n, 2) construction gives (4, 2) here, below the F.2(b) arcs' (6, 2): the fewer poles win
    assert face.closed and face.surface.degree == (4, 2)
    # analytic spine: in z = r, the points at distance 1 + r from the axis (0, sin b, cos b) t
    rho = 1.0 + r
    # the spine's ball centres: at distance 1 + r from the axis and at height r
    spine = face.spine.evaluate(np.linspace(*face.spine.domain, 300))
    axis = np.array([0.0, math.sin(b), math.cos(b)])
    dist_axis = np.linalg.norm(spine - (spine @ axis)[:, None] * axis, axis=1)
    assert np.max(np.abs(dist_axis - rho)) <= 1e-12 and np.max(np.abs(spine[:, 2] - r)) <= 1e-12
    _check_quality_pipe(blend, q, r)
    limit = math.cos(b) / (1.0 - math.cos(b))
    assert blend.max_radius == pytest.approx(limit, rel=1e-9)
    with pytest.raises(RadiusTooLargeError) as err:
        rolling_ball_blend(q, 1.1 * limit, (1, 1), bounds=((-1e3,) * 3, (1e3,) * 3))
    assert err.value.limit == pytest.approx(limit, rel=1e-9)


def test_oblique_plane_cone_pipe_clipped_by_bounds():
    # a cone whose axis is tilted so that the plane z = 0 cuts the offset cone in an ellipse, and a
    # steeper tilt where the spine is a hyperbola, clipped by the box (its ends on the box faces)
    q = (Plane((0, 0, 0), (0, 0, 1)), Cone((0, 0, 3), (0.2, 0, -1), 0.5))
    blend = rolling_ball_blend(q, 0.3, (1, 1), bounds=BOX)
    assert len(blend.faces) == 1 and blend.faces[0].closed
    _check_quality_pipe(blend, q, 0.3)
    steep = (Plane((0, 0, 0), (0, 0, 1)), Cone((0, 0, 3), (1.0, 0, -0.3), 0.5))
    box = ((-8.0, -8.0, -8.0), (8.0, 8.0, 8.0))
    blend = rolling_ball_blend(steep, 0.3, (1, 1), bounds=box)
    assert blend.faces and not any(f.closed for f in blend.faces)
    for face in blend.faces:
        ends = face.spine.evaluate(np.array(face.spine.domain))
        assert np.all(np.isclose(np.abs(ends[:, :2]), 8.0, atol=1e-9).any(axis=1))
    _check_quality_pipe(blend, steep, 0.3)
    with pytest.raises(BadInputError, match="unbounded"):
        rolling_ball_blend(steep, 0.3, (1, 1))


def test_pipe_surface_matches_occ_evaluation():
    q = (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 1, 1), 1.0))
    face = rolling_ball_blend(q, 0.3, (1, 1), bounds=BOX).faces[0]
    ocp = get_backend("ocp")
    native = ocp.surface_to_native(face.surface)
    (a, b), (c, d) = face.surface.domain
    u, v = np.meshgrid(np.linspace(a, b, 17), np.linspace(c, d, 5), indexing="ij")
    ours = face.surface.evaluate(u, v).reshape(-1, 3)
    occ = ocp.evaluate_surface(native, u.ravel(), v.ravel())
    assert np.max(np.abs(ours - occ)) <= 1e-13 * 10


@pytest.mark.parametrize("case", ["boss", "tee", "box edge", "plane-cone"])
def test_pcurves_map_onto_the_contact_curves(case):
    """Each face's pcurves, evaluated by OCC's analytic surface of the quadric, give the contact curves
    (the boundary curves of the blend NURBS) to 1e-10; on planes exactly (to rounding)."""
    q, r, sides, box = {
        "boss": ((Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0)), 1.0, (1, 1), BOX),
        "tee": ((Cylinder((0, 0, 0), (1, 0, 0), 1.0), Cylinder((0, 0, 0), (0, 1, 0), 1.0)), 0.25, (1, 1), BOX),
        "box edge": ((Plane((0, 0, 0), (-1, 0, 0)), Plane((0, 0, 0), (0, -1, 0))), 2.0, (-1, -1),
                     ((-5, -5, -5), (5, 5, 5))),
        "plane-cone": ((Plane((0, 0, 0), (0, 0, 1)), Cone((0, 0, 3), (0.2, 0, -1), 0.5)), 0.3, (1, 1), BOX),
    }[case]
    ocp = get_backend("ocp")
    for face in rolling_ball_blend(q, r, sides, bounds=box).faces:
        for k in (0, 1):
            pc, contact = face.pcurves[k], face.contacts[k]
            t = np.linspace(*contact.domain, 301)
            uv = pc.evaluate(t)
            on_surface = ocp.evaluate_surface(ocp.quadric_to_native(q[k]), uv[:, 0], uv[:, 1])
            dev = np.max(np.linalg.norm(on_surface - contact.evaluate(t), axis=1))
            assert dev <= (1e-13 * 10 if isinstance(q[k], Plane) else 1e-10 * 5)
            assert face.pcurve_deviation[k] <= 1e-10 * 5


def test_general_blend_reports_its_radius_limit_and_names_it_when_exceeded():
    # the pipe tee R5 x R3 (ball outside both): the limit is where r * (largest spine curvature) = 1; the
    # blend helper derived it as the root of r^2 (1 / (16 + 4 r) + 1 / (3 + r)^2) = 1 (curvature largest at
    # theta = pi / 2); here it is checked against that equation, solved independently by bisection
    def g(r):
        return r * r * (1.0 / (16.0 + 4.0 * r) + 1.0 / (3.0 + r) ** 2) - 1.0
    lo, hi = 1.0, 10.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(mid) < 0 else (lo, mid)
    q = (Cylinder((0, 0, 0), (1, 0, 0), 5.0), Cylinder((0, 0, 0), (0, 0, 1), 3.0))
    box = ((-20, -20, 0), (20, 20, 20))
    blend = rolling_ball_blend(q, 1.0, (1, 1), bounds=box)
    assert blend.configuration == "general"
    assert blend.max_radius == pytest.approx(lo, rel=1e-5)
    with pytest.raises(RadiusTooLargeError) as err:
        rolling_ball_blend(q, 1.05 * lo, (1, 1), bounds=box)
    assert err.value.limit == pytest.approx(lo, rel=1e-5)
    assert "largest feasible radius" in str(err.value)


@pytest.mark.parametrize("case", ["cylinder-cone", "cone-cone"])
def test_cylinder_and_cone_tangent_to_a_common_sphere_give_exact_conic_pipes(case):
    # canal_digest F.3: a cylinder R2 along x and a cone along z, both tangent to the sphere of radius 2
    # about the origin (the cone's apex at distance 2 / sin(phi) from it); outward offsets by r touch the
    # sphere of radius 2 + r, so the offsets meet in two plane conics and the blend is an exact pipe (for two
    # cones the F.2(b) arcs would have degree 30 > 25, OCC's limit; Dahl's construction stays low)
    phi = 0.5
    cone_z = Cone((0, 0, 2.0 / math.sin(phi)), (0, 0, -1), phi)
    other = (Cylinder((0, 0, 0), (1, 0, 0), 2.0) if case == "cylinder-cone"
             else Cone((-2.0 / math.sin(0.4), 0, 0), (1, 0, 0), 0.4))
    q = (other, cone_z)
    r = 0.5
    assert classify(*q, r, (1, 1)) == "conic"
    blend = rolling_ball_blend(q, r, (1, 1), bounds=((-12, -12, -12), (12, 12, 12)))
    assert blend.faces and blend.exact
    assert all(f.surface.degree[0] <= 25 for f in blend.faces)
    if blend.exact:
        _check_quality_pipe(blend, q, r)
    else:
        assert blend.certificate.measured <= blend.certificate.bound <= 1e-6
    # each ball centre is on both offsets, and the spine lies in one of two planes through the origin
    tol = 1e-12 if blend.exact else 1e-6
    for face in blend.faces:
        m = face.spine.evaluate(np.linspace(*face.spine.domain, 200))
        assert np.max(np.abs(q[0].signed_distance(m) - r)) <= tol and np.max(np.abs(q[1].signed_distance(m) - r)) <= tol
        centred = m - m.mean(axis=0)
        assert np.linalg.svd(centred, compute_uv=False)[-1] <= max(tol, 1e-10) * np.linalg.norm(centred)


def test_offsets_tangent_at_one_point_give_the_exact_nodal_quartic_pipe():
    # a cylinder R3 about z and a cylinder R1 about the line (t, 2, 0): with r = 1 their offsets (radii 4
    # and 2, axes 2 apart) touch at (0, 4, 0); the spine is the rational quartic with a node there (F.3),
    # in two lobes, each an exact pipe
    q = (Cylinder((0, 0, 0), (0, 0, 1), 3.0), Cylinder((0, 2, 0), (1, 0, 0), 1.0))
    assert classify(*q, 1.0, (1, 1)) == "nodal"
    blend = rolling_ball_blend(q, 1.0, (1, 1), bounds=BOX)
    assert blend.exact and blend.configuration == "nodal" and len(blend.faces) == 2
    ocp = get_backend("ocp")
    for face in blend.faces:
        assert face.spine.degree == 4  # a rational quartic
        m = face.spine.evaluate(np.linspace(*face.spine.domain, 400))
        # ball centres: x^2 + y^2 = 16 and (y - 2)^2 + z^2 = 4, both ends at the node
        assert np.max(np.abs(np.hypot(m[:, 0], m[:, 1]) - 4.0)) <= 1e-12
        assert np.max(np.abs(np.hypot(m[:, 1] - 2.0, m[:, 2]) - 2.0)) <= 1e-12
        assert np.allclose(m[[0, -1]], [[0, 4, 0], [0, 4, 0]], atol=1e-12)
        err, _ = envelope_error(face.surface, q, 1.0, (1, 1), 60)
        assert err <= 1e-11
        occ, _ = occ_envelope_error(face, q, 1.0, ocp, 16)
        assert occ <= 1e-9
        cm = contact_measures(face.surface, q, across="v", samples=200)
        assert cm["gap"] <= 1e-12 and cm["angle_deg"] <= 1e-3
        assert face.surface.weights.min() > 0


def test_max_radius_follows_the_spine_near_the_given_point():
    # plane z = 0 and the torus (5, 2) about z, ball above the plane and outside the tube: the inner spine
    # circle has rho = 5 - sqrt((2 + r)^2 - r^2) = 5 - 2 sqrt(1 + r), a torus only while rho > r, i.e.
    # r < 7 - sqrt(28); the outer circle has no such limit (only the bounds)
    q = (Plane((0, 0, 0), (0, 0, 1)), Torus((0, 0, 0), (0, 0, 1), 5.0, 2.0))
    inner = max_radius(q, (1, 1), BOX, near=(2.0, 0.0, 0.0), start=1.0)
    assert inner == pytest.approx(7.0 - math.sqrt(28.0), rel=1e-9)
    outer = max_radius(q, (1, 1), BOX, near=(8.0, 0.0, 0.0), start=1.0)
    assert outer is None or outer > 2.0 * inner


def test_surfaces_tangent_at_a_point():
    # plane z = 0 and the sphere R2 about (0, 0, 2), tangent at the origin: a ball outside both rolls in the
    # crevice around the contact (centre at height r, distance 2 + r from the sphere's centre: rho^2 =
    # (2 + r)^2 - (2 - r)^2 = 8 r); a ball inside the sphere and above the plane touches the plane only at the
    # tangent point: no blend, a clear no_contact error
    q = (Plane((0, 0, 0), (0, 0, 1)), Sphere((0, 0, 2), 2.0))
    blend = rolling_ball_blend(q, 0.5, (1, 1), bounds=BOX)
    (face,) = blend.faces
    assert face.analytic.major_radius == pytest.approx(math.sqrt(8 * 0.5), rel=1e-12)
    _check_quality(blend, q, 0.5)
    with pytest.raises(NoContactError, match="do not meet"):
        rolling_ball_blend(q, 0.5, (1, -1), bounds=BOX)


def test_near_selects_the_component_even_when_it_is_infeasible():
    """A plate through a torus's centre (R 4, tube 1.5), the ball on the inner circle's edge: its spine circle
    has radius rho = 4 - sqrt((1.5 + r)^2 - r^2) = 4 - sqrt(2.25 + 3 r), and the pipe condition rho > r fails
    above the root of r^2 - 11 r + 13.75 = 0, (11 - sqrt 66) / 2 = 1.43798.  At r = 1.51 the blend near the
    inner edge must be refused with that limit, not replaced by the outer circle's blend (another edge)."""
    q = (Plane((-15.0, -15.0, 0.0), (0.0, 0.0, 1.0)), Torus((0, 0, 0), (0, 0, 1), 4.0, 1.5))
    near = np.array([-2.5, 0.0, 0.0])
    box = (near - 25, near + 25)
    limit = (11.0 - math.sqrt(66.0)) / 2.0
    with pytest.raises(RadiusTooLargeError) as info:
        rolling_ball_blend(q, 1.51, (1, 1), bounds=box, near=near, with_max_radius=False)
    assert info.value.limit == pytest.approx(limit, rel=1e-6)
    inner = rolling_ball_blend(q, 0.99 * limit, (1, 1), bounds=box, near=near, with_max_radius=False)
    assert inner.faces[0].analytic.major_radius < 4.0   # the inner circle's torus
    outer = rolling_ball_blend(q, 1.51, (1, 1), bounds=box, near=np.array([-5.5, 0.0, 0.0]), with_max_radius=False)
    assert outer.faces[0].analytic.major_radius > 4.0
