"""Canal surfaces (kernel/canal.py) against independent references: the canal identities
|x - m| = r, (x - m).m' = -r r' evaluated from the spine and radius directly, kernel.quadrics'
torus and cone, the two cylinders of the equal-radius tee, a brute-force distance to the spheres'
envelope, and OCC's evaluation of the same NURBS."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kernel.bezier import bernstein_basis, bezier_curve
from kernel.canal import CanalSurface, canal_arc_surface, canal_from_touching_curve, canal_surface
from kernel.errors import BadInputError, RadiusTooLargeError, UnsupportedError
from kernel.nurbs import NurbsCurve, NurbsSurface
from kernel.quadrics import Cone, Cylinder, Torus, circle_arc_nurbs


def bezier_through(f, degree, a, b, rational=False):
    """The Bezier curve on [a, b] whose (homogeneous) values at degree + 1 points are f's: exact for
    a polynomial f of that degree."""
    s = np.linspace(0.0, 1.0, degree + 1)
    ctrl = np.linalg.solve(bernstein_basis(degree, s), np.array([f(a + x * (b - a)) for x in s], dtype=float))
    return bezier_curve(ctrl, (a, b), rational=rational)


def identities(surface, m, mp, r, rp, n=37):
    """Largest relative violation of the canal identities on a grid, with m, m', r, r' given as
    independent callables of t (u is the spine parameter)."""
    (a, b), (c, d) = surface.domain
    uu, vv = np.meshgrid(np.linspace(a, b, n), np.linspace(c, d, n), indexing="ij")
    x = surface.evaluate(uu, vv)
    dx = x - m(uu)
    rr, rrp, mm = r(uu), rp(uu), mp(uu)
    e1 = np.abs(np.linalg.norm(dx, axis=-1) - rr) / rr
    e2 = np.abs(np.sum(dx * mm, axis=-1) + rr * rrp) / (np.linalg.norm(mm, axis=-1) * rr)
    return float(max(e1.max(), e2.max())), x, uu, vv


def weight_function(surface):
    """The NURBS denominator as a scalar polynomial B-spline surface."""
    return NurbsSurface(surface.degree, surface.knots_u, surface.mults_u, surface.knots_v, surface.mults_v,
                        surface.weights[..., None])


# --------------------------------------------------------------------------- Bizzarri-Lavicka Ex. 2

A2, B2 = -3.0, 1.0


def ex2_m(t):
    t = np.asarray(t, dtype=float)
    return np.stack([t, t / 2, t * t / 4], axis=-1)


def ex2_mp(t):
    t = np.asarray(t, dtype=float)
    return np.stack([np.ones_like(t), np.full_like(t, 0.5), t / 2], axis=-1)


def ex2_data():
    spine = bezier_through(lambda t: [t, t / 2, t * t / 4], 2, A2, B2)
    radius = bezier_through(lambda t: [1 - t / 2], 1, A2, B2)
    touching = bezier_through(lambda t: [t, 1.0, t * t / 4], 2, A2, B2)
    return spine, radius, touching


def test_ex2_full_circle_is_exact_bidegree_4_2():
    spine, radius, c = ex2_data()
    s = canal_from_touching_curve(spine, radius, c)
    assert s.degree == (4, 2) and s.is_rational and np.all(s.weights > 0)
    err, x, uu, vv = identities(s, ex2_m, ex2_mp, lambda t: 1 - t / 2, lambda t: -0.5 + 0 * t)
    assert err < 1e-12
    # v = 0 and v = 1 are the touching curve; the sections go once around: rotation angles of the
    # points about m' from c cover the circle
    t = np.linspace(A2, B2, 9)
    for v in (0.0, 1.0):
        assert np.abs(s.evaluate(t, v + 0 * t) - np.stack([t, np.ones_like(t), t * t / 4], -1)).max() < 1e-13
    tt = np.full(401, -1.3)
    pts = s.evaluate(tt, np.linspace(0, 1, 401))
    e = ex2_mp(tt[0]) / np.linalg.norm(ex2_mp(tt[0]))
    d0 = np.array([0.0, 1 - tt[0] / 2, 0.0])  # c - m
    d = pts - ex2_m(tt)
    d0, d = d0 - (d0 @ e) * e, d - (d @ e)[:, None] * e
    ang = np.unwrap(np.arctan2(np.cross(d0, d) @ e, d @ d0))
    assert np.all(np.diff(ang) > 0) and ang[-1] - ang[0] == pytest.approx(2 * math.pi, abs=1e-9)


def test_ex2_denominator_is_t2_plus_4sigma2_plus_5():
    """The paper's (4,2) parametrization has denominator t^2 + 4 sig^2 + 5 (sig the rotation parameter,
    rotation angle 2 atan2(|m'|, sig)); recover sig from the geometry and check the NURBS denominator is
    proportional to it along every isoline v = const."""
    spine, radius, c = ex2_data()
    s = canal_from_touching_curve(spine, radius, c)
    w = weight_function(s)
    t = np.linspace(A2, B2, 11)
    for v in (0.1, 0.3, 0.45, 0.6, 0.9):
        x = s.evaluate(t, np.full_like(t, v))
        d, d0 = x - ex2_m(t), np.stack([np.zeros_like(t), 1 - t / 2, np.zeros_like(t)], -1)
        e = ex2_mp(t) / np.linalg.norm(ex2_mp(t), axis=-1, keepdims=True)
        d = d - np.sum(d * e, -1, keepdims=True) * e  # the rotation angle about the axis m + s m'
        d0 = d0 - np.sum(d0 * e, -1, keepdims=True) * e
        phi = np.mod(np.arctan2(np.sum(np.cross(d0, d) * e, -1), np.sum(d * d0, -1)), 2 * math.pi)
        sig = np.linalg.norm(ex2_mp(t), axis=-1) / np.tan(phi / 2)
        ratio = w.evaluate(t, np.full_like(t, v))[:, 0] / (t * t + 4 * sig * sig + 5)
        assert np.ptp(ratio) <= 1e-12 * np.abs(ratio).max()


def test_ex2_canal_surface_with_touching_is_exact():
    spine, radius, c = ex2_data()
    faces, cert = canal_surface(spine, radius, touching=c)
    assert len(faces) == 1 and cert.exact and cert.bound == 0 and cert.measured < 1e-12
    assert faces[0].degree == (4, 2)


def test_ex2_variable_radius_approximation_is_certified_by_a_brute_force_distance():
    spine, radius, _ = ex2_data()
    faces, cert = canal_surface(spine, radius, tolerance=1e-5)
    assert not cert.exact and cert.measured <= 1e-5 and cert.bound <= 1e-5
    assert "not a proof" in cert.method
    (s,) = faces
    rng = np.random.default_rng(2)
    (a, b), (c, d) = s.domain
    x = s.evaluate(rng.uniform(a, b, 150), rng.uniform(c, d, 150))
    tt = np.linspace(A2 - 0.5, B2 + 0.5, 40001)  # the envelope of the spheres; extend past the ends
    tt = tt[(tt >= A2) & (tt <= B2)]
    dist = np.linalg.norm(x[:, None, :] - ex2_m(tt)[None], axis=-1) - (1 - tt / 2)[None]
    assert np.abs(dist.min(axis=1)).max() <= 1e-5


# --------------------------------------------------------------------------- tori and cylinders


def circle_spine(centre, rc, z=(0, 0, 1)):
    arc = circle_arc_nurbs(0.0, 2 * math.pi)
    poles = np.asarray(centre, float) + rc * np.column_stack([arc.poles, np.zeros(len(arc.poles))])
    return NurbsCurve(2, arc.knots, arc.mults, poles, arc.weights)


def test_torus_from_circle_spine_matches_kernel_torus():
    centre, rc, r = np.array([1.0, -2.0, 0.5]), 3.0, 0.75
    faces, cert = canal_surface(circle_spine(centre, rc), r)
    assert cert.exact and len(faces) == 1
    (s,) = faces
    assert s.degree == (2, 2) and s.shape == (7, 7)  # the spine's own parametrisation in u
    torus = Torus(centre, (0, 0, 1), rc, r)
    (a, b), (c, d) = s.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 41), np.linspace(c, d, 41), indexing="ij")
    x = s.evaluate(uu, vv)
    _, uv = torus.closest_point(x)
    assert np.abs(torus.point(uv[..., 0], uv[..., 1]) - x).max() <= 1e-12 * (rc + r)
    # the spine parameter of the circle NURBS is the angle at its knots; the section there is the
    # torus meridian at that angle, and the section covers the whole meridian
    assert np.abs(np.unwrap(uv[:, 0, 0]) - np.linspace(a, b, 41)).max() < 0.05  # same turn direction
    merid = np.unwrap(uv[0, :, 1])
    assert abs(merid[-1] - merid[0]) == pytest.approx(2 * math.pi, abs=1e-9)
    # conversely: torus points lie on the canal (distance to the spine circle is r)
    tp = torus.point(*np.meshgrid(np.linspace(0, 6, 13), np.linspace(0, 6, 13)))
    rho = np.hypot(tp[..., 0] - centre[0], tp[..., 1] - centre[1])
    assert np.abs(np.hypot(rho - rc, tp[..., 2] - centre[2]) - r).max() < 1e-12 * rc


def test_torus_arc_of_constant_angle_is_exact():
    """A circle spine has a rational speed, so an arc (th0, th1) from the touching curve is exact and its
    isolines are at constant angle."""
    centre, rc, r = np.zeros(3), 2.0, 0.5
    faces, cert = canal_surface(circle_spine(centre, rc), r, arc=(0.25, 0.25 + 2.0))
    assert cert.exact
    (s,) = faces
    torus = Torus(centre, (0, 0, 1), rc, r)
    (a, b), _ = s.domain
    t = np.linspace(a, b, 25)
    for v in (0.0, 1.0):
        _, uv = torus.closest_point(s.evaluate(t, np.full_like(t, v)))
        # the touching curve is m + r n (n = +z, the torus top, meridian angle pi/2); angles about m'
        # (counter-clockwise spine: m' = tangent) turn the meridian angle the other way
        want = math.pi / 2 - (0.25 + 2.0 * v)
        assert np.abs(np.mod(uv[:, 1] - want + math.pi, 2 * math.pi) - math.pi).max() < 1e-11
        assert np.abs(torus.signed_distance(s.evaluate(t, np.full_like(t, v)))).max() < 1e-12


def test_cylinder_from_a_straight_spine():
    spine = NurbsCurve(1, [0.0, 2.0], [2, 2], [[1, 1, 0], [1, 1, 5]])
    faces, cert = canal_surface(spine, 0.3)
    assert cert.exact
    cyl = Cylinder((1, 1, 0), (0, 0, 1), 0.3)
    (s,) = faces
    assert s.degree == (1, 2)
    (a, b), (c, d) = s.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 9), np.linspace(c, d, 33), indexing="ij")
    x = s.evaluate(uu, vv)
    assert np.abs(cyl.signed_distance(x)).max() < 1e-13
    assert np.abs(x[..., 2] - 2.5 * uu).max() < 1e-13  # the section at u is the circle at height m(u)


# --------------------------------------------------------------------------- pipes along conics


def tee_data():
    """Cylinders y^2 + z^2 = 1 and x^2 + z^2 = 1, ball radius 1/4 outside both: the spine is
    (5/4)(cos p, cos p, sin p) (plane x = y); the touching points are the foot points on the cylinders,
    affine in m, so the same weights as the spine give exact rational curves."""
    el = circle_arc_nurbs(0.0, 2 * math.pi)
    cx, sy = el.poles[:, 0], el.poles[:, 1]

    def mk(p):
        return NurbsCurve(2, el.knots, el.mults, p, el.weights)

    spine = mk(1.25 * np.column_stack([cx, cx, sy]))
    c1 = mk(np.column_stack([1.25 * cx, cx, sy]))  # on y^2 + z^2 = 1
    c2 = mk(np.column_stack([cx, 1.25 * cx, sy]))  # on x^2 + z^2 = 1
    return spine, c1, c2


def test_tee_pipe_between_two_cylinders_is_exact_and_degree_6():
    spine, c1, c2 = tee_data()
    s = canal_arc_surface(spine, 0.25, c1, c2)
    assert s.degree == (6, 2) and np.all(s.weights > 0)

    def m(t):
        return 1.25 * np.stack([np.cos(t), np.cos(t), np.sin(t)], -1)

    def mp(t):
        return 1.25 * np.stack([-np.sin(t), -np.sin(t), np.cos(t)], -1)

    # the circle NURBS parameter is the angle only at the knots: compare there with the analytic spine,
    # elsewhere use the NURBS spine's own point and derivative (the identities are then still independent
    # of the construction)
    knots = spine.knots
    assert np.abs(spine.evaluate(knots) - m(knots)).max() < 1e-15
    err, x, uu, vv = identities(s, spine.evaluate, lambda t: spine.derivatives(t, 1)[1],
                                lambda t: 0.25 + 0 * t, lambda t: 0 * t)
    assert err < 1e-12
    # boundaries on the cylinders; the blend lies outside both (the ball side); each section is a
    # circle of radius 1/4 about m (the identities) and the arc is the shorter one, facing the axes
    cyl1, cyl2 = Cylinder((0, 0, 0), (1, 0, 0), 1.0), Cylinder((0, 0, 0), (0, 1, 0), 1.0)
    t = np.linspace(*s.domain[0], 50)
    assert np.abs(cyl1.signed_distance(s.evaluate(t, 0 * t))).max() < 1e-13
    assert np.abs(cyl2.signed_distance(s.evaluate(t, 0 * t + 1))).max() < 1e-13
    assert cyl1.signed_distance(x).min() > -1e-13 and cyl2.signed_distance(x).min() > -1e-13
    mid = s.evaluate(knots[:-1], np.full(knots.size - 1, 0.5))
    assert np.all(np.linalg.norm(mid, axis=-1) < np.linalg.norm(m(knots[:-1]), axis=-1))


def test_pipe_along_an_ellipse_with_its_rational_binormal_is_exact():
    """canal_surface on a planar (ellipse) spine and constant radius uses c = m + r n_plane."""
    spine, _, _ = tee_data()
    faces, cert = canal_surface(spine, 0.25)
    assert cert.exact and len(faces) == 1
    err, *_ = identities(faces[0], spine.evaluate, lambda t: spine.derivatives(t, 1)[1],
                         lambda t: 0.25 + 0 * t, lambda t: 0 * t)
    assert err < 1e-12


@pytest.mark.parametrize("quadratic", [0.0, 1.0 / 3.0])
def test_variable_radius_arc_between_constant_angle_curves_lies_on_the_cone(quadratic):
    """Spheres centred (0, 0, z) with radius (z + 2)/2 envelope the cone with apex (0, 0, -2) and
    half-angle 30 degrees; z(t) = t + q t^2 (a non-uniform spine parameter for q > 0, so |m'|, r' vary).
    Boundary curves at constant angle on the characteristic circles are polynomial (rho/r is constant)."""
    a, b = 0.0, 2.0

    def z(t):
        return t + quadratic * t * t

    def zp(t):
        return 1 + 2 * quadratic * t

    spine = bezier_through(lambda t: [0.0, 0.0, z(t)], 2, a, b)
    radius = bezier_through(lambda t: [(z(t) + 2) / 2], 2, a, b)

    def on_circle(theta):
        def f(t):
            r, k = (z(t) + 2) / 2, 0.5  # k = r'/|m'|
            return [r * math.sqrt(1 - k * k) * math.cos(theta), r * math.sqrt(1 - k * k) * math.sin(theta),
                    z(t) - r * k]
        return bezier_through(f, 2, a, b)

    s = canal_arc_surface(spine, radius, on_circle(0.2), on_circle(1.7))
    assert np.all(s.weights > 0) and s.degree[0] <= 12
    cone = Cone((0, 0, -2), (0, 0, 1), math.pi / 6)
    err, x, uu, vv = identities(s, lambda t: np.stack([0 * t, 0 * t, z(t)], -1),
                                lambda t: np.stack([0 * t, 0 * t, zp(t)], -1),
                                lambda t: (z(t) + 2) / 2, lambda t: zp(t) / 2)
    assert err < 1e-12
    assert np.abs(cone.signed_distance(x)).max() < 1e-12
    ang = np.arctan2(x[..., 1], x[..., 0])
    assert ang.min() > 0.2 - 1e-12 and ang.max() < 1.7 + 1e-12  # the shorter arc


# --------------------------------------------------------------------------- the value type


def test_characteristic_circle_and_normal_field():
    spine, radius, _ = ex2_data()
    canal = CanalSurface(spine, radius)
    t = np.linspace(A2, B2, 7)
    centre, rho, n = canal.characteristic_circle(t)
    r, rp = 1 - t / 2, -0.5
    mp = ex2_mp(t)
    sp2 = np.sum(mp * mp, -1)
    assert np.abs(centre - (ex2_m(t) - (r * rp / sp2)[:, None] * mp)).max() < 1e-14
    assert np.abs(rho - r * np.sqrt(sp2 - rp * rp) / np.sqrt(sp2)).max() < 1e-14
    th = np.linspace(0, 6, 5)
    x = canal.point(t[:, None], th[None, :])
    d = x - ex2_m(t)[:, None]
    assert np.abs(np.linalg.norm(d, axis=-1) - r[:, None]).max() < 1e-14
    assert np.abs(np.sum(d * mp[:, None], -1) + (r * rp)[:, None]).max() < 1e-13
    e1, e2, e3 = canal.frame(t)
    frame = np.stack([e1, e2, e3], -1)
    assert np.abs(np.einsum("tij,tik->tjk", frame, frame) - np.eye(3)).max() < 1e-13
    g, tstar = canal.distance(x + 0.1 * canal.normal(t[:, None], th[None, :]), t[:, None] + 0.05)
    assert np.abs(g - 0.1).max() < 1e-12 and np.abs(tstar - t[:, None]).max() < 1e-10


def test_rotation_minimising_frame_has_no_twist_along_a_helix_like_spine():
    sp = bezier_curve(np.array([[0, 0, 0], [1, 0, 0.5], [2, 1, 0], [3, 1, 1.0]]))
    canal = CanalSurface(sp, 0.1)
    t = np.linspace(0, 1, 2001)
    e1, e2, e3 = canal.frame(t)
    de2 = np.gradient(e2, t, axis=0, edge_order=2)
    # rotation-minimising: e2' has no component along e3
    assert np.abs(np.sum(de2 * e3, -1)).max() < 1e-5


# --------------------------------------------------------------------------- OCC cross-check


@pytest.mark.parametrize("case", ["ex2", "tee"])
def test_occ_evaluates_the_same_surface(case):
    from freecad_blendspline.backends import get_backend

    if case == "ex2":
        spine, radius, c = ex2_data()
        s = canal_from_touching_curve(spine, radius, c)
        m, r = ex2_m, (lambda t: 1 - t / 2)
    else:
        spine, c1, c2 = tee_data()
        s = canal_arc_surface(spine, 0.25, c1, c2)
        m, r = spine.evaluate, (lambda t: 0.25 + 0 * t)
    backend = get_backend("ocp")
    native = backend.surface_to_native(s)
    rng = np.random.default_rng(5)
    (a, b), (c0, d0) = s.domain
    u, v = rng.uniform(a, b, 80), rng.uniform(c0, d0, 80)
    occ = backend.evaluate_surface(native, u, v)
    assert np.abs(occ - s.evaluate(u, v)).max() < 1e-12 * max(1.0, np.abs(occ).max())
    assert np.abs(np.linalg.norm(occ - m(u), axis=-1) - r(u)).max() < 1e-12


# --------------------------------------------------------------------------- bad input


def test_zero_length_spine():
    spine = NurbsCurve(1, [0, 1], [2, 2], [[1, 2, 3], [1, 2, 3]])
    with pytest.raises(BadInputError, match="zero length"):
        CanalSurface(spine, 1.0)


def test_spine_with_a_stationary_point():
    spine = bezier_through(lambda t: [(t - 0.5) ** 3, (t - 0.5) ** 2, 0.0], 3, 0.0, 1.0)  # a cusp at 1/2
    with pytest.raises(BadInputError, match=r"\|m'\| = 0 at t = 0.5"):
        CanalSurface(spine, 0.1)


def test_radius_changing_faster_than_the_spine():
    spine = NurbsCurve(1, [0, 1], [2, 2], [[0, 0, 0], [0, 0, 1]])
    radius = NurbsCurve(1, [0, 1], [2, 2], [1.0, 3.0])  # r' = 2 > |m'| = 1
    with pytest.raises(BadInputError, match=r"\|r'\| >= \|m'\| at t = "):
        CanalSurface(spine, radius)


def test_pipe_radius_above_the_curvature_radius_names_the_limit():
    with pytest.raises(RadiusTooLargeError) as exc:
        canal_surface(circle_spine((0, 0, 0), 2.0), 2.5)
    assert exc.value.kind == "radius_too_large" and exc.value.limit == pytest.approx(2.0, rel=1e-9)
    assert "largest feasible radius" in str(exc.value)
    spine, _, _ = tee_data()  # ellipse with semi-axes 5/4 sqrt(2) and 5/4: max curvature a / b^2
    with pytest.raises(RadiusTooLargeError) as exc:
        CanalSurface(spine, 1.0)
    assert exc.value.limit == pytest.approx((1.25 ** 2) / (1.25 * math.sqrt(2)), rel=1e-9)


@pytest.mark.parametrize("radius", [float("nan"), -1.0, 0.0, float("inf"), "1"])
def test_bad_radius_values(radius):
    spine = NurbsCurve(1, [0, 1], [2, 2], [[0, 0, 0], [0, 0, 1]])
    with pytest.raises(BadInputError):
        CanalSurface(spine, radius)


def test_nan_in_the_radius_law_and_the_spine():
    spine = NurbsCurve(1, [0, 1], [2, 2], [[0, 0, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match="finite"):  # the NurbsCurve value type refuses it already
        CanalSurface(spine, NurbsCurve(1, [0, 1], [2, 2], [1.0, float("nan")]))
    with pytest.raises(ValueError, match="finite"):
        CanalSurface(NurbsCurve(1, [0, 1], [2, 2], [[0, 0, 0], [0, float("nan"), 1]]), 1.0)


def test_radius_law_on_another_domain():
    spine = NurbsCurve(1, [0, 1], [2, 2], [[0, 0, 0], [0, 0, 1]])
    with pytest.raises(BadInputError, match="domain"):
        CanalSurface(spine, NurbsCurve(1, [0, 2], [2, 2], [1.0, 1.0]))


def test_touching_curve_off_the_circles():
    spine, radius, c = ex2_data()
    off = c.with_poles(c.poles + [0.0, 0.0, 1e-3])
    with pytest.raises(BadInputError, match="not on the characteristic circles"):
        canal_from_touching_curve(spine, radius, off)


def test_half_circle_arc_is_refused_with_the_parameter():
    spine = NurbsCurve(1, [0, 1], [2, 2], [[0, 0, 0], [0, 0, 1]])
    start = NurbsCurve(1, [0, 1], [2, 2], [[1, 0, 0], [1, 0, 1]])
    end = NurbsCurve(1, [0, 1], [2, 2], [[-1, 0, 0], [-1, 0, 1]])
    with pytest.raises(BadInputError, match="180 degrees"):
        canal_arc_surface(spine, 1.0, start, end)


def test_constant_angle_arc_on_a_non_ph_spine_is_unsupported_exactly_but_approximated():
    spine, radius, c = ex2_data()  # |m'|^2 = (5 + t^2)/4 is not a square
    with pytest.raises(UnsupportedError, match="Pythagorean-hodograph"):
        canal_from_touching_curve(spine, radius, c, arc=(0.0, 1.0))
    faces, cert = canal_surface(spine, radius, tolerance=1e-5, arc=(0.0, 1.0), touching=c)
    assert not cert.exact and cert.measured <= 1e-5
    x = faces[0].evaluate(np.array([-1.0, 0.5]), np.array([0.0, 1.0]))
    # v = 0 starts at the touching curve, v = 1 is 1 radian further
    assert np.abs(x[0] - [-1.0, 1.0, 0.25]).max() < 1e-5
    e = ex2_mp(0.5) / np.linalg.norm(ex2_mp(0.5))
    d0, d1 = np.array([0, 0.75, 0]), x[1] - ex2_m(0.5)  # c(0.5) - m(0.5) and the arc end
    d0, d1 = d0 - (d0 @ e) * e, d1 - (d1 @ e) * e
    assert math.atan2(np.cross(d0, d1) @ e, d0 @ d1) == pytest.approx(1.0, abs=1e-4)


def test_bad_arc_and_tolerance():
    spine, radius, c = ex2_data()
    with pytest.raises(BadInputError):
        canal_surface(spine, radius, arc="half")
    with pytest.raises(BadInputError):
        canal_surface(spine, radius, arc=(1.0, 0.5))
    with pytest.raises(BadInputError):
        canal_surface(spine, radius, tolerance=0.0)


def test_arc_weights_satisfy_the_circle_shape_factor():
    """Digest F.2(b): weights (rho^2, |M - C|^2, |M - C|^2) give w1^2/(w0 w2) = cos^2(half angle).  At a
    u-knot of multiplicity = degree the pole row is the section's own rational quadratic."""
    spine, c1, c2 = tee_data()
    s = canal_arc_surface(spine, 0.25, c1, c2)
    du = s.degree[0]
    assert np.all(s.mults_u[1:-1] == du)
    for k, t in enumerate(s.knots_u):
        row, w = s.poles[k * du], s.weights[k * du]
        m = spine.evaluate(t)
        a, b = row[0] - m, row[2] - m
        half = 0.5 * math.atan2(np.linalg.norm(np.cross(a, b)), a @ b)
        assert w[1] ** 2 / (w[0] * w[2]) == pytest.approx(math.cos(half) ** 2, rel=1e-12)
        assert w[1] == pytest.approx(w[2], rel=1e-12)  # the asymmetric form: w1 = w2
        mid = 0.5 * (row[0] + row[2])
        # w0 / w1 = rho^2 / |M - C|^2 (C = m, rho = R for a pipe)
        assert w[0] / w[1] == pytest.approx(0.25 ** 2 / np.sum((mid - m) ** 2), rel=1e-12)
        # P1 is the intersection of the end tangents: (P1 - P0) . (P0 - C) = 0
        assert abs((row[1] - row[0]) @ a) < 1e-13


def test_torus_by_the_rotation_formula_from_a_touching_curve():
    """The same torus through formula (3) with the touching curve on the outer equator: (10, 2)."""
    centre, rc, r = np.array([0.0, 0.0, 1.0]), 2.0, 0.5
    spine = circle_spine(centre, rc)
    c = spine.with_poles(centre + (spine.poles - centre) * (1 + r / rc))
    s = canal_from_touching_curve(spine, r, c)
    assert s.degree == (10, 2) and np.all(s.weights > 0)
    torus = Torus(centre, (0, 0, 1), rc, r)
    (a, b), (c0, d0) = s.domain
    x = s.evaluate(*np.meshgrid(np.linspace(a, b, 31), np.linspace(c0, d0, 31), indexing="ij"))
    assert np.abs(torus.signed_distance(x)).max() < 1e-12


# --------------------------------------------------------------------------- Dupin cyclides


@pytest.mark.parametrize("a, c, mu, th, ps", [
    (5.0, 2.0, 3.0, (0.0, 2 * math.pi), (0.0, 2 * math.pi)),
    (4.0, 3.5, 3.7, (0.3, 2.5), (-1.0, 1.7)),
    (6.0, 0.0, 2.0, (0.0, 2 * math.pi), (0.0, math.pi)),   # c = 0: a torus
])
def test_dupin_cyclide_patch_is_exact(a, c, mu, th, ps):
    from kernel.canal import dupin_cyclide

    surf = dupin_cyclide(a, c, mu, th, ps)
    assert surf.degree == (2, 2) and surf.weights.min() > 0
    (u0, u1), (v0, v1) = surf.domain
    uu, vv = np.meshgrid(np.linspace(u0, u1, 41), np.linspace(v0, v1, 37), indexing="ij")
    x, y, z = np.moveaxis(surf.evaluate(uu, vv), -1, 0)
    b2 = a * a - c * c
    # the implicit quartic (digest F.3), relative to its size
    lhs = (x * x + y * y + z * z - mu * mu + b2) ** 2
    rhs = 4 * (a * x - c * mu) ** 2 + 4 * b2 * y * y
    assert np.max(np.abs(lhs - rhs)) <= 1e-12 * np.max(rhs)
    # at the knots the parameters are the angles: compare with the closed form
    tk, pk = np.meshgrid(surf.knots_u, surf.knots_v, indexing="ij")
    D = a - c * np.cos(tk) * np.cos(pk)
    b = math.sqrt(b2)
    ref = np.stack([(mu * (c - a * np.cos(tk) * np.cos(pk)) + b2 * np.cos(tk)) / D,
                    b * np.sin(tk) * (a - mu * np.cos(pk)) / D, b * np.sin(pk) * (c * np.cos(tk) - mu) / D], -1)
    assert np.max(np.abs(surf.evaluate(tk, pk) - ref)) <= 1e-12 * a
    # a canal surface: each theta-isoline (u fixed at a knot = theta) lies on the sphere centred at
    # (a cos theta, b sin theta, 0) with radius |mu - c cos theta|
    for theta in surf.knots_u:
        pts = surf.evaluate(np.full(50, theta), np.linspace(v0, v1, 50))
        centre = np.array([a * math.cos(theta), b * math.sin(theta), 0.0])
        assert np.max(np.abs(np.linalg.norm(pts - centre, axis=1) - abs(mu - c * math.cos(theta)))) <= 1e-12 * a


def test_dupin_cyclide_matches_occ_and_rejects_bad_parameters():
    from freecad_blendspline.backends import get_backend
    from kernel.canal import dupin_cyclide
    from kernel.quadrics import Frame

    surf = dupin_cyclide(5.0, 2.0, 3.0, frame=Frame((1, 2, 3), (0, 1, 1)))
    ocp = get_backend("ocp")
    (u0, u1), (v0, v1) = surf.domain
    u, v = np.meshgrid(np.linspace(u0, u1, 13), np.linspace(v0, v1, 11), indexing="ij")
    occ = ocp.evaluate_surface(ocp.surface_to_native(surf), u.ravel(), v.ravel())
    assert np.max(np.abs(occ - surf.evaluate(u, v).reshape(-1, 3))) <= 1e-12 * 10
    for args in ((5.0, 3.0, 2.0), (5.0, 2.0, 6.0), (float("nan"), 1.0, 2.0)):
        with pytest.raises(BadInputError):
            dupin_cyclide(*args)


# --------------------------------------------------------------------------- Dahl's (n, 2) patches

from kernel.canal import dahl_full_circle, dahl_patch  # noqa: E402


def ex2_on(a, b):
    spine = bezier_through(lambda t: [t, t / 2, t * t / 4], 2, a, b)
    radius = bezier_through(lambda t: [1 - t / 2], 1, a, b)
    c = bezier_through(lambda t: [t, 1.0, t * t / 4], 2, a, b)  # C_x+: N = (0, 1, 0)
    # the C_z+ contour of the paper (N.e_z = 0 and N.m' = -r' = 1/2): N = (4/5, -3/5, 0), through the
    # paper's points (1/5, -7/5, 1/4) at t = -1 and (4/5, -3/5, 0) at t = 0
    cz = bezier_through(lambda t: [t + 0.8 * (1 - t / 2), t / 2 - 0.6 * (1 - t / 2), t * t / 4], 2, a, b)
    return spine, radius, c, cz


def ex2_identities(s):
    return identities(s, ex2_m, ex2_mp, lambda t: 1 - t / 2, lambda t: -0.5 + 0 * t)


def ex2_angle(t, x):
    """Rotation angle of x about the spine tangent at t, measured from c(t) = (t, 1, t^2/4), in
    [0, 2 pi)."""
    e = ex2_mp(t) / np.linalg.norm(ex2_mp(t), axis=-1, keepdims=True)
    d = x - ex2_m(t)
    d0 = np.stack([np.zeros_like(t), 1 - t / 2, np.zeros_like(t)], -1)
    d = d - np.sum(d * e, -1, keepdims=True) * e
    d0 = d0 - np.sum(d0 * e, -1, keepdims=True) * e
    a = np.arctan2(np.sum(np.cross(d0, d) * e, -1), np.sum(d * d0, -1))
    return np.mod(a + 1e-9, 2 * math.pi) - 1e-9  # c itself at 0, not 2 pi


def test_dahl_ex2_between_two_contours_is_degree_4_where_the_arc_construction_is_12():
    spine, radius, c, cz = ex2_on(-3.0, -1.0)
    arc = canal_arc_surface(spine, radius, c, cz)
    s = dahl_patch(spine, radius, c, cz)
    assert arc.degree == (12, 2)
    assert s.degree == (4, 2) and s.degree[0] < arc.degree[0] and np.all(s.weights > 0)
    err, x, uu, vv = ex2_identities(s)
    assert err < 1e-12
    t = np.linspace(-3.0, -1.0, 11)
    assert np.abs(s.evaluate(t, 0 * t) - np.stack([t, np.ones_like(t), t * t / 4], -1)).max() < 1e-13
    cz_exact = np.stack([t + 0.8 * (1 - t / 2), t / 2 - 0.6 * (1 - t / 2), t * t / 4], -1)
    assert np.abs(s.evaluate(t, 0 * t + 1) - cz_exact).max() < 1e-13
    # the same (shorter) arc as canal_arc_surface: angles from c run monotonically from 0 to the end's
    ang = ex2_angle(uu, x)
    end = ex2_angle(uu[:, -1], x[:, -1])
    assert np.all(np.diff(ang, axis=1) > 0) and np.all(end < math.pi)
    ang_arc = ex2_angle(uu, arc.evaluate(uu, vv))
    assert np.abs(ang_arc[:, -1] - end).max() < 1e-12


def test_dahl_ex2_arc_through_the_antipode_is_one_patch_where_the_arc_construction_fails():
    """On the whole region t in [-3, 1] the two contours are diametrically opposite on the
    characteristic circle at t = 0: the shorter-arc construction has a zero weight there, Dahl's
    patch turning positively about m' passes through 180 degrees with positive weights."""
    spine, radius, c, cz = ex2_on(A2, B2)
    with pytest.raises(BadInputError, match="180 degrees"):
        canal_arc_surface(spine, radius, c, cz)
    s = dahl_patch(spine, radius, c, cz, orientation="positive")
    assert s.degree == (4, 2) and np.all(s.weights > 0)
    err, x, uu, vv = ex2_identities(s)
    assert err < 1e-12
    ang = np.unwrap(ex2_angle(uu, x), axis=1)
    assert np.all(np.diff(ang, axis=1) > 0)
    i0 = int(np.argmin(np.abs(uu[:, 0])))  # t = 0: the end is at exactly 180 degrees
    assert ang[i0, -1] == pytest.approx(math.pi, abs=1e-12)
    assert ang[0, -1] < math.pi < ang[-1, -1]
    neg = dahl_patch(spine, radius, c, cz, orientation="negative")
    err, x, *_ = ex2_identities(neg)
    assert err < 1e-12
    assert np.all(np.diff(np.unwrap(ex2_angle(uu, x), axis=1), axis=1) < 0)


def ex2_rotated(sig, a=A2, b=B2):
    """The touching curve c rotated by formula (3) with a constant sigma: a rational quartic on the
    characteristic circles, rotation angle 2 atan2(|m'|, sig) varying with t."""
    def hom(t):
        m, mp = np.array([t, t / 2, t * t / 4]), np.array([1, 0.5, t / 2])
        d = np.array([0.0, 1 - t / 2, 0.0])
        g = mp @ mp
        num = m * (sig * sig + g) + (sig * sig - g) * d + 2 * (d @ mp) * mp + 2 * sig * np.cross(mp, d)
        return list(num) + [sig * sig + g]
    return bezier_through(hom, 4, a, b, rational=True)


@pytest.mark.parametrize("sig", [1.0, -2.0])
def test_dahl_ex2_to_a_rational_rotated_touching_curve(sig):
    spine, radius, c, _ = ex2_on(A2, B2)
    e = ex2_rotated(sig)
    with pytest.raises(UnsupportedError, match="u-degree 72"):
        canal_arc_surface(spine, radius, c, e)
    s = dahl_patch(spine, radius, c, e)
    assert s.degree == (4, 2) and np.all(s.weights > 0)
    err, x, uu, vv = ex2_identities(s)
    assert err < 1e-12
    t = np.linspace(A2, B2, 9)
    assert np.abs(s.evaluate(t, 0 * t + 1) - e.evaluate(t)).max() < 1e-13
    # the shorter arc: |angle| = 2 atan2(|m'|, sig) or its complement, below pi
    ang = ex2_angle(uu[:, -1], x[:, -1])
    want = np.mod(2 * np.arctan2(np.linalg.norm(ex2_mp(uu[:, -1]), axis=-1), sig), 2 * math.pi)
    assert np.abs(ang - want).max() < 1e-11
    mid = ex2_angle(uu[:, 18], x[:, 18])
    assert np.all((mid < ang) if sig > 0 else (mid > ang))


def test_dahl_full_circle_of_ex2_is_two_4_2_patches():
    spine, radius, c, _ = ex2_on(A2, B2)
    first, second = dahl_full_circle(spine, radius, c)
    for s in (first, second):
        assert s.degree == (4, 2) and np.all(s.weights > 0)
        err, *_ = ex2_identities(s)
        assert err < 1e-12
    t = np.linspace(A2, B2, 9)
    c_t = np.stack([t, np.ones_like(t), t * t / 4], -1)
    m, mp = ex2_m(t), ex2_mp(t)
    centre = m + (np.sum((c_t - m) * mp, -1) / np.sum(mp * mp, -1))[:, None] * mp
    assert np.abs(first.evaluate(t, 0 * t) - c_t).max() < 1e-13
    assert np.abs(first.evaluate(t, 0 * t + 1) - (2 * centre - c_t)).max() < 1e-12
    assert np.abs(second.evaluate(t, 0 * t) - (2 * centre - c_t)).max() < 1e-12
    assert np.abs(second.evaluate(t, 0 * t + 1) - c_t).max() < 1e-13
    tt = np.full(201, -1.3)
    v = np.linspace(0, 1, 201)
    a1 = np.unwrap(ex2_angle(tt, first.evaluate(tt, v)))
    a2 = np.unwrap(ex2_angle(tt, second.evaluate(tt, v)))
    assert np.all(np.diff(a1) > 0) and a1[0] == pytest.approx(0, abs=1e-12) and a1[-1] == pytest.approx(math.pi)
    assert np.all(np.diff(a2) > 0) and a2[0] == pytest.approx(math.pi) and a2[-1] == pytest.approx(2 * math.pi)


def torus_residual(x, centre, rc, r):
    rho = np.hypot(x[..., 0] - centre[0], x[..., 1] - centre[1])
    return np.abs(np.hypot(rho - rc, x[..., 2] - centre[2]) - r)


def test_dahl_torus_arc_is_biquadratic_where_the_arc_construction_is_sextic():
    centre, rc, r = np.array([1.0, -2.0, 0.5]), 3.0, 0.75
    cs = circle_spine(centre, rc)
    top = cs.with_poles(cs.poles + r * np.array([0.0, 0.0, 1.0]))
    out = cs.with_poles(centre + (cs.poles - centre) * (1 + r / rc))
    arc = canal_arc_surface(cs, r, top, out)
    s = dahl_patch(cs, r, top, out)
    assert arc.degree == (6, 2) and s.degree == (2, 2) and np.all(s.weights > 0)
    (a, b), (c, d) = s.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 61), np.linspace(c, d, 21), indexing="ij")
    x = s.evaluate(uu, vv)
    assert torus_residual(x, centre, rc, r).max() < 1e-12 * rc
    # the quarter meridian from the top to the outer equator, at the spine's own angle
    ang = np.arctan2(x[..., 1] - centre[1], x[..., 0] - centre[0])
    ref = np.arctan2(cs.evaluate(uu[:, 0])[:, 1] - centre[1], cs.evaluate(uu[:, 0])[:, 0] - centre[0])
    assert np.abs(np.angle(np.exp(1j * (ang - ref[:, None])))).max() < 1e-12
    rho = np.hypot(x[..., 0] - centre[0], x[..., 1] - centre[1])
    assert rho.min() > rc - 1e-12 and x[..., 2].min() > centre[2] - 1e-12
    first, second = dahl_full_circle(cs, r, top)
    for f in (first, second):
        assert f.degree == (4, 2) and np.all(f.weights > 0)
        assert torus_residual(f.evaluate(uu, vv), centre, rc, r).max() < 1e-12 * rc
    # v = 1/2 of each half: the outer / inner equator
    mid1 = np.hypot(*(first.evaluate(uu[:, 0], 0 * uu[:, 0] + 0.5)[:, :2] - centre[:2]).T)
    mid2 = np.hypot(*(second.evaluate(uu[:, 0], 0 * uu[:, 0] + 0.5)[:, :2] - centre[:2]).T)
    assert mid1.min() > rc and mid2.max() < rc


def test_dahl_pipe_along_an_ellipse():
    """The equal-cylinder tee: a pipe of radius 1/4 along an ellipse, between the two cylinders'
    touching curves (same degree as canal_arc_surface here), and the full pipe from the antipodal
    touching curves m +- r n_plane (Gauss images antipodal on the sphere: Dahl's eq. (6) case)."""
    spine, c1, c2 = tee_data()
    arc = canal_arc_surface(spine, 0.25, c1, c2)
    s = dahl_patch(spine, 0.25, c1, c2)
    assert arc.degree == (6, 2) and s.degree == (6, 2) and np.all(s.weights > 0)

    # the ellipse NURBS is not parametrised by the angle: m and m' from the spine NURBS itself
    err, x, uu, vv = identities(s, spine.evaluate, lambda t: spine.derivatives(t, 1)[1], lambda t: 0.25 + 0 * t,
                                lambda t: 0 * t)
    assert err < 1e-12
    t = np.linspace(0, 2 * math.pi, 13)
    assert np.abs(s.evaluate(t, 0 * t) - c1.evaluate(t)).max() < 1e-13
    assert np.abs(s.evaluate(t, 0 * t + 1) - c2.evaluate(t)).max() < 1e-13
    cyl1, cyl2 = Cylinder((0, 0, 0), (1, 0, 0), 1.0), Cylinder((0, 0, 0), (0, 1, 0), 1.0)
    assert cyl1.signed_distance(x).min() > -1e-12 and cyl2.signed_distance(x).min() > -1e-12
    n = np.array([1.0, -1.0, 0.0]) / math.sqrt(2)
    up, down = spine.with_poles(spine.poles + 0.25 * n), spine.with_poles(spine.poles - 0.25 * n)
    for orientation in ("positive", "negative"):
        half = dahl_patch(spine, 0.25, up, down, orientation=orientation)
        assert half.degree == (4, 2) and np.all(half.weights > 0)
        err, *_ = identities(half, spine.evaluate, lambda t: spine.derivatives(t, 1)[1],
                             lambda t: 0.25 + 0 * t, lambda t: 0 * t)
        assert err < 1e-12
    with pytest.raises(BadInputError, match="orientation"):
        dahl_patch(spine, 0.25, up, down, orientation="short side")


def test_dahl_refuses_meeting_boundary_curves_and_curves_off_the_circles():
    spine, radius, c, cz = ex2_on(A2, B2)
    with pytest.raises(UnsupportedError, match="coincide"):
        dahl_patch(spine, radius, c, c)
    off = bezier_through(lambda t: [t, 1.1, t * t / 4], 2, A2, B2)
    with pytest.raises(BadInputError, match="not on the characteristic circles"):
        dahl_patch(spine, radius, c, off)


def test_dahl_lifting_through_the_singled_out_pole_and_the_full_ellipse_pipe():
    """Gauss images through (0, 0, -1), the point the lifting (4) singles out (Dahl's Remark 3): a torus
    patch from the bottom circle to the outer equator; and the full pipe along the ellipse as two Dahl
    halves from a cylinder's touching curve."""
    centre, rc, r = np.array([0.0, 0.0, 0.0]), 2.0, 0.5
    cs = circle_spine(centre, rc)
    bottom = cs.with_poles(cs.poles - r * np.array([0.0, 0.0, 1.0]))
    out = cs.with_poles(centre + (cs.poles - centre) * (1 + r / rc))
    s = dahl_patch(cs, r, bottom, out)
    assert s.degree == (2, 2) and np.all(s.weights > 0)
    (a, b), (c, d) = s.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 61), np.linspace(c, d, 21), indexing="ij")
    x = s.evaluate(uu, vv)
    assert torus_residual(x, centre, rc, r).max() < 1e-12 * rc
    assert np.abs(s.evaluate(uu[:, 0], vv[:, 0]) - bottom.evaluate(uu[:, 0])).max() < 1e-13
    assert x[..., 2].max() < 1e-12 and np.hypot(x[..., 0], x[..., 1]).min() > rc - 1e-12
    spine, c1, _ = tee_data()
    halves = dahl_full_circle(spine, 0.25, c1)
    for h in halves:
        assert h.degree == (4, 2) and np.all(h.weights > 0)
        err, *_ = identities(h, spine.evaluate, lambda t: spine.derivatives(t, 1)[1], lambda t: 0.25 + 0 * t,
                             lambda t: 0 * t)
        assert err < 1e-11


@pytest.mark.parametrize("case", ["ex2", "tee"])
def test_occ_evaluates_the_same_dahl_patch(case):
    from freecad_blendspline.backends import get_backend

    if case == "ex2":
        spine, radius, c, cz = ex2_on(A2, B2)
        s = dahl_patch(spine, radius, c, cz, orientation="positive")
        m, r = ex2_m, (lambda t: 1 - t / 2)
    else:
        spine, c1, c2 = tee_data()
        s = dahl_patch(spine, 0.25, c1, c2)
        m, r = spine.evaluate, (lambda t: 0.25 + 0 * t)
    backend = get_backend("ocp")
    native = backend.surface_to_native(s)
    rng = np.random.default_rng(7)
    (a, b), (c0, d0) = s.domain
    u, v = rng.uniform(a, b, 80), rng.uniform(c0, d0, 80)
    occ = backend.evaluate_surface(native, u, v)
    assert np.abs(occ - s.evaluate(u, v)).max() < 1e-12 * max(1.0, np.abs(occ).max())
    assert np.abs(np.linalg.norm(occ - m(u), axis=-1) - r(u)).max() < 1e-12


def test_dahl_shorter_arc_through_180_degrees_is_refused_with_the_parameter():
    spine, radius, c, cz = ex2_on(A2, B2)
    with pytest.raises(BadInputError, match=r"180 degrees near t = .*orientation='positive'") as info:
        dahl_patch(spine, radius, c, cz)
    t_named = float(str(info.value).split("near t = ")[1].split(",")[0])
    assert abs(t_named) < 0.02  # the contours are opposite exactly at t = 0


def test_dahl_ex1_cubic_spine_between_its_contours():
    """Bizzarri-Lavicka Ex. 1 (m = (t^3, t, t), r = t, contours (t^3, 0, t) and (t^3, t, 0)) on
    t in [1/2, 2]: Dahl's patch is (5, 2) where the arc construction is (21, 2)."""
    a, b = 0.5, 2.0
    sp = bezier_through(lambda t: [t ** 3, t, t], 3, a, b)
    rad = bezier_through(lambda t: [t], 1, a, b)
    c1 = bezier_through(lambda t: [t ** 3, 0.0, t], 3, a, b)
    c2 = bezier_through(lambda t: [t ** 3, t, 0.0], 3, a, b)
    assert canal_arc_surface(sp, rad, c1, c2).degree == (21, 2)
    s = dahl_patch(sp, rad, c1, c2)
    assert s.degree == (5, 2) and np.all(s.weights > 0)

    def m(t):
        return np.stack([t ** 3, t, t], -1)

    def mp(t):
        return np.stack([3 * t * t, 1 + 0 * t, 1 + 0 * t], -1)

    err, *_ = identities(s, m, mp, lambda t: t, lambda t: 1 + 0 * t)
    assert err < 1e-12
    t = np.linspace(a, b, 7)
    assert np.abs(s.evaluate(t, 0 * t + 1) - np.stack([t ** 3, t, 0 * t], -1)).max() < 1e-12
    for half in dahl_full_circle(sp, rad, c1):
        assert half.degree == (7, 2) and np.all(half.weights > 0)
        err, *_ = identities(half, m, mp, lambda t: t, lambda t: 1 + 0 * t)
        assert err < 1e-12
