"""Corner (vertex) blends: sphere, torus and spherical-corner constructions, measured against
independent references (the analytic sphere/torus through hand-computed centres, Girard's area of a
spherical triangle, the canal identities, the envelope condition of balls touching both planes,
OCC evaluation), plus the error kinds of bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kernel.corner import (CornerBlend, corner_blend, fold_measure, measure_corner, sphere_triangle,
                           transition_surface)
from kernel.errors import BadInputError, RadiusTooLargeError
from kernel.quadrics import Cylinder, Plane, Sphere
from kernel.envelope import surface_points_normals

BOX = (Plane((0, 0, 0), (1, 0, 0)), Plane((0, 0, 0), (0, 1, 0)), Plane((0, 0, 0), (0, 0, 1)))
INSIDE = (-1, -1, -1)
OCC_CORNER_POLES = 3 * 9  # anchors.md 1.6: OCC's corner of the (1, 2, 3) box corner


def _grid(surface, n=41):
    (a, b), (c, d) = surface.domain
    uu, vv = np.meshgrid(np.linspace(a, b, n), np.linspace(c, d, n), indexing="ij")
    return uu, vv, surface.evaluate(uu, vv).reshape(-1, 3)


def _area(surface, n=24):
    """Gauss-Legendre area of a NURBS patch (per Bezier span, n x n nodes)."""
    xg, wg = np.polynomial.legendre.leggauss(n)
    total = 0.0
    ku = np.unique(np.asarray(surface.knots_u))
    kv = np.unique(np.asarray(surface.knots_v))
    for u0, u1 in zip(ku[:-1], ku[1:]):
        for v0, v1 in zip(kv[:-1], kv[1:]):
            uu = 0.5 * (u0 + u1) + 0.5 * (u1 - u0) * xg
            vv = 0.5 * (v0 + v1) + 0.5 * (v1 - v0) * xg
            U, V = np.meshgrid(uu, vv, indexing="ij")
            dd = surface.derivatives(U, V, 1)
            jac = np.linalg.norm(np.cross(dd[1, 0], dd[0, 1]), axis=-1)
            total += 0.25 * (u1 - u0) * (v1 - v0) * float(np.einsum("i,j,ij->", wg, wg, jac))
    return total


def _all_points(cb: CornerBlend):
    return np.concatenate([_grid(f.surface, 21)[2] for f in cb.faces])


def _check_goals(cb: CornerBlend, exact: bool = True):
    assert cb.gap_max <= 1e-7 and cb.g1_max_deg <= 0.01 and cb.fold_min > 0
    for f in cb.corner_faces:
        assert fold_measure(f.surface, 81) > 0  # denser than the construction's own check
    assert cb.certificate.exact == exact and cb.certificate.met


# --------------------------------------------------------------------------- sphere corners


@pytest.mark.parametrize("r", [2.0, 0.7])
def test_box_corner_equal_radii_is_the_exact_sphere_octant(r):
    cb = corner_blend(BOX, (r, r, r), INSIDE)
    assert cb.method == "sphere"
    (tri,) = cb.corner_faces
    s = tri.surface
    assert s.is_rational and s.degree == (2, 2) and s.shape == (3, 3)
    centre = np.array([-r, -r, -r])
    _, _, p = _grid(s, 61)
    assert np.max(np.abs(np.linalg.norm(p - centre, axis=1) - r)) <= 1e-12 * r
    assert np.all(p - centre >= -1e-12 * r)  # the octant facing the vertex
    # the patch corners are the three contact points, the triangle is the whole octant (area pi r^2 / 2)
    (a, b), (c, d) = s.domain
    corners = s.evaluate(np.array([a, b, a]), np.array([c, c, d]))
    assert np.allclose(corners, [[0, -r, -r], [-r, 0, -r], [-r, -r, 0]], atol=1e-13 * r)
    assert _area(s) == pytest.approx(math.pi * r * r / 2, rel=1e-12)
    # edge blends: quarter cylinders of radius r about the lines through the centre, kept away from the vertex
    for f in cb.edge_faces:
        assert f.kind == "cylinder" and f.exact
        q = _grid(f.surface, 21)[2]
        axis = np.cross(*[BOX[i].frame.z_dir for i in (f.edge, (f.edge + 1) % 3)])
        rel = q - centre
        radial = rel - np.outer(rel @ axis, axis)
        assert np.max(np.abs(np.linalg.norm(radial, axis=1) - r)) <= 1e-12 * r
        assert np.all(q <= 1e-12) and np.all(q[:, (f.edge + 2) % 3] <= -r + 1e-12)
    assert cb.gap_max <= 1e-12 * r and cb.g1_max_deg <= 1e-4
    _check_goals(cb)


def test_sphere_triangle_general_triangle_against_girard():
    rng = np.random.default_rng(7)
    c, R = np.array([0.3, -1.2, 2.0]), 1.7
    for _ in range(5):
        dirs = rng.normal(size=(3, 3))
        dirs /= np.linalg.norm(dirs, axis=1)[:, None]
        if min(dirs[0] @ dirs[1], dirs[1] @ dirs[2], dirs[0] @ dirs[2]) < 0.0:
            dirs[1:] = 0.3 * dirs[1:] + dirs[0]   # keep the sides below 90 degrees
            dirs /= np.linalg.norm(dirs, axis=1)[:, None]
        t = c + R * dirs
        s = sphere_triangle(c, R, *t)
        _, _, p = _grid(s, 41)
        assert np.max(np.abs(np.linalg.norm(p - c, axis=1) - R)) <= 1e-12 * R
        # each side lies on the great circle through its two vertices
        (a, b), (cc, d) = s.domain
        tt = np.linspace(0, 1, 31)
        for side, (i, j) in (((a + (b - a) * tt, np.full(31, cc)), (0, 1)),
                             ((np.full(31, a), cc + (d - cc) * tt), (0, 2)),
                             ((np.full(31, b), cc + (d - cc) * tt), (1, 2))):
            q = s.evaluate(*side) - c
            normal = np.cross(dirs[i], dirs[j])
            assert np.max(np.abs(q @ normal)) / np.linalg.norm(normal) <= 1e-12 * R
        # Girard / Eriksson: tan(E/2) = |a.(b x c)| / (1 + a.b + b.c + c.a)
        x, y, z = dirs
        excess = 2 * math.atan2(abs(x @ np.cross(y, z)), 1 + x @ y + y @ z + z @ x)
        assert _area(s) == pytest.approx(excess * R * R, rel=1e-11)
        assert fold_measure(s) > 0


def test_sphere_patch_evaluated_by_occ_lies_on_occs_sphere():
    from freecad_blendspline.backends import get_backend

    ocp = get_backend("ocp")
    cb = corner_blend(BOX, (1.5, 1.5, 1.5), INSIDE)
    s = cb.corner_faces[0].surface
    uu, vv, p = _grid(s, 15)
    occ_p = ocp.evaluate_surface(ocp.surface_to_native(s), uu, vv).reshape(-1, 3)
    assert np.max(np.linalg.norm(occ_p - p, axis=1)) <= 1e-13
    sphere = ocp.quadric_to_native(Sphere((-1.5, -1.5, -1.5), 1.5))
    assert np.max(ocp.distance_to_surface(sphere, occ_p)) <= 1e-12


def test_corner_of_a_plane_and_two_cylinders_equal_radii():
    # a lens-shaped prism (inside two cylinders of radius 5, axes x = -3 and x = 3) under the plane z = 0
    faces = (Plane((0, 0, 0), (0, 0, 1)), Cylinder((-3, 0, 0), (0, 0, 1), 5), Cylinder((3, 0, 0), (0, 0, 1), 5))
    cb = corner_blend(faces, (1, 1, 1), INSIDE, near=(0, 4, 0))
    assert cb.method == "sphere"
    assert [f.kind for f in cb.edge_faces] == ["torus", "cylinder", "torus"]
    # the ball: z = -1, distance 4 from both axes -> (0, sqrt(7), -1)
    centre = np.array([0.0, math.sqrt(7.0), -1.0])
    assert np.allclose(cb.vertex_ball[0], centre, atol=1e-12)
    _, _, p = _grid(cb.corner_faces[0].surface, 41)
    assert np.max(np.abs(np.linalg.norm(p - centre, axis=1) - 1.0)) <= 1e-12
    # the torus edge blends: major radius 4 about the cylinders' axes, minor 1, centre plane z = -1
    for f in (cb.edge_faces[0], cb.edge_faces[2]):
        q = _grid(f.surface, 21)[2]
        ax = -3.0 if f.edge == 0 else 3.0
        rho = np.hypot(q[:, 0] - ax, q[:, 1])
        assert np.max(np.abs(np.hypot(rho - 4.0, q[:, 2] + 1.0) - 1.0)) <= 1e-12
    _check_goals(cb)
    with pytest.raises(RadiusTooLargeError) as err:
        corner_blend(faces, (3, 3, 3), INSIDE, near=(0, 4, 0))
    assert err.value.limit == pytest.approx(2.0, rel=1e-9)  # the offsets 5 - r about x = +-3 stop meeting


def test_six_way_pipe_cross_corner_is_a_sphere():
    # three unit cylinders along x, y, z (their union): at (1, 1, 1)/sqrt(2) three concave edges meet,
    # the edge blends are exact pipes along the ellipses of the offsets (anchors.md 1.6: OCC's sphere at r = 0.2)
    from kernel.envelope import envelope_error

    axes = np.eye(3)
    cyls = tuple(Cylinder((0, 0, 0), a, 1.0) for a in axes)
    r = 0.2
    centre = np.full(3, (1.0 + r) / math.sqrt(2.0))    # distance 1 + r from all three axes
    cb = corner_blend(cyls, (r, r, r), (1, 1, 1), near=centre)
    assert cb.method == "sphere" and [f.kind for f in cb.edge_faces] == ["pipe"] * 3
    assert np.allclose(cb.vertex_ball[0], centre, atol=1e-12)
    _, _, p = _grid(cb.corner_faces[0].surface, 41)
    assert np.max(np.abs(np.linalg.norm(p - centre, axis=1) - r)) <= 1e-12
    for f in cb.edge_faces:
        k = f.edge
        err, _ = envelope_error(f.surface, (cyls[k], cyls[(k + 1) % 3]), r, (1, 1), 21)
        assert err <= 1e-10
        # kept on the far side of the corner ball: away from the third cylinder
        q = _grid(f.surface, 11)[2]
        third = axes[(k + 2) % 3]
        rho = np.linalg.norm(q - np.outer(q @ third, third), axis=1)
        assert np.min(rho) >= 1.0 - 1e-12
    _check_goals(cb)


def _apex(n, beta=math.radians(50)):
    return tuple(Plane((0, 0, 0), (math.cos(2 * math.pi * k / n) * math.sin(beta),
                                   math.sin(2 * math.pi * k / n) * math.sin(beta), math.cos(beta))) for k in range(n))


@pytest.mark.parametrize("n", [4, 6])
def test_pyramid_and_hexagonal_apex_equal_radii(n):
    faces = _apex(n)
    r = 0.5
    cb = corner_blend(faces, [r] * n, [-1] * n)
    assert cb.method == "sphere" and len(cb.corner_faces) == n
    # the ball on the axis at distance r from every face: z = -r / sin(50 deg) (the faces are n.x = 0)
    centre = np.array([0.0, 0.0, -r / math.cos(math.radians(50))])
    assert np.allclose(cb.vertex_ball[0], centre, atol=1e-12)
    for f in cb.corner_faces:
        _, _, p = _grid(f.surface, 31)
        assert np.max(np.abs(np.linalg.norm(p - centre, axis=1) - r)) <= 1e-12
    # the fan covers the spherical n-gon of the contact points: its area by Girard's theorem
    feet = [centre - float(q.signed_distance(centre)) * q.frame.z_dir for q in faces]
    dirs = [(x - centre) / r for x in feet]
    top = np.array([0.0, 0.0, 1.0])
    excess = sum(2 * math.atan2(abs(a @ np.cross(b, top)), 1 + a @ b + b @ top + top @ a)
                 for a, b in zip(dirs, dirs[1:] + dirs[:1]))
    assert sum(_area(f.surface) for f in cb.corner_faces) == pytest.approx(excess * r * r, rel=1e-11)
    assert cb.corner_poles == 9 * n < 23 * 23            # OCC's GeomPlate patch: 23 x 23 poles, 0.33 degrees
    assert cb.g1_max_deg <= 1e-4
    _check_goals(cb)
    if n == 4:
        cb = corner_blend(faces, [0.5, 1.0, 0.5, 1.0], [-1] * n)   # unequal radii: transitions to a ball
        assert cb.method == "spherical" and len(cb.corner_faces) == 8
        _check_goals(cb)
    with pytest.raises(Exception) as err:                  # a skew apex: no ball touches all four faces
        corner_blend(faces[:3] + (Plane((0, 0, 0), (0.1, -0.7, 0.7)),), [r] * 4, [-1] * 4)
    assert type(err.value).__name__ == "UnsupportedError"


def test_plane_and_two_cylinders_three_radii_fitted_transitions():
    faces = (Plane((0, 0, 0), (0, 0, 1)), Cylinder((-3, 0, 0), (0, 0, 1), 5), Cylinder((3, 0, 0), (0, 0, 1), 5))
    radii = (0.5, 1.0, 1.5)
    cb = corner_blend(faces, radii, INSIDE, near=(0, 4, 0))
    assert cb.method == "spherical" and not cb.certificate.exact
    assert cb.certificate.bound <= 1e-7
    _check_goals(cb, exact=False)
    R = 1.0                                     # the median: a ball of radius 1 touching all three faces
    centre = cb.vertex_ball[0]
    assert [float(q.signed_distance(centre)) for q in faces] == pytest.approx([-R] * 3, abs=1e-12)
    _, _, p = _grid(cb.corner_faces[-1].surface, 31)
    assert np.max(np.abs(np.linalg.norm(p - centre, axis=1) - R)) <= 1e-12
    trans = [f for f in cb.corner_faces if f.kind == "transition"]
    assert sorted(f.edge for f in trans) == [0, 2]
    for f in trans:
        k = f.edge
        rr = (min(radii[k], R), max(radii[k], R))
        assert _envelope_error(f.surface, (faces[k], faces[(k + 1) % 3]), (-1, -1), rr) <= 1e-7


# --------------------------------------------------------------------------- torus corners


@pytest.mark.parametrize("radii", [(1, 1, 3), (3, 1, 1)])
def test_box_corner_two_equal_radii_is_the_exact_torus(radii):
    cb = corner_blend(BOX, radii, INSIDE)
    assert cb.method == "torus"
    big = int(np.argmax(radii))              # edge (big, big + 1) has radius 3
    f_shared = (big + 2) % 3                  # the face both radius-1 edges lie on
    axis = np.zeros(3)
    axis[f_shared] = 1.0
    centre = np.full(3, -3.0)
    centre[f_shared] = -1.0                   # torus: minor 1, major 3 - 1 = 2, axis along that face's normal
    (tor,) = cb.corner_faces
    assert tor.surface.shape == (3, 3) and tor.surface.is_rational
    _, _, p = _grid(tor.surface, 41)
    rel = p - centre
    h = rel @ axis
    rho = np.linalg.norm(rel - np.outer(h, axis), axis=1)
    assert np.max(np.abs(np.hypot(rho - 2.0, h) - 1.0)) <= 1e-12
    assert np.all(p <= 1e-12) and np.min(h) >= -1e-12 and np.max(h) <= 1.0 + 1e-12  # centre plane to the face
    # the big edge blend stops at the torus' plane, the small ones at the torus' ends (3 from the vertex)
    for f in cb.edge_faces:
        q = _grid(f.surface, 21)[2]
        along = (f.edge + 2) % 3              # coordinate along the edge = the third face's normal
        limit = -1.0 if f.edge == big else -3.0
        assert np.max(q[:, along]) == pytest.approx(limit, abs=1e-12)
    assert cb.gap_max <= 1e-12 and cb.g1_max_deg <= 1e-9
    _check_goals(cb)


def test_krasauskas_corner_before_the_shift_is_his_torus():
    planes = (Plane((1.5, 0, 0), (1, 0, 0)), Plane((0, 1.5, 0), (0, 1, 0)), Plane((0, 0, 1), (0, 0, 1)))
    cb = corner_blend(planes, (1.5, 1.0, 1.0), INSIDE)
    assert cb.method == "torus"
    _, _, p = _grid(cb.corner_faces[0].surface, 41)
    # digest C: the torus of minor radius 1 and major radius 1/2 centred at the origin with axis z
    assert np.max(np.abs(np.hypot(np.hypot(p[:, 0], p[:, 1]) - 0.5, p[:, 2]) - 1.0)) <= 1e-12
    _check_goals(cb)


# --------------------------------------------------------------------------- spherical corners


def _envelope_error(surface, quadrics, sides, r_range):
    """Largest violation of: the point p with unit normal n is the contact of a ball of some radius r
    in r_range that touches both quadrics, its centre p - r m (m = +-n) at ball-side distance r from
    each.  r solves ``s sd(p - r m) = r`` for one quadric by Newton (from the middle of r_range);
    the other quadric's residual is the error, the better of the two choices is kept (on a contact
    curve one equation holds for every r, or has the spurious root r = 0)."""
    uu, vv, _ = _grid(surface, 41)
    p, n = surface_points_normals(surface, uu, vv)
    p, n = p.reshape(-1, 3), n.reshape(-1, 3)
    best = np.full(len(p), np.inf)
    for sgn in (1.0, -1.0):
        m = sgn * n
        sols = []
        for q, s in zip(quadrics, sides):
            r = np.full(len(p), 0.5 * (r_range[0] + r_range[1]))
            for _ in range(30):
                c = p - r[:, None] * m
                phi = s * np.asarray(q.signed_distance(c)) - r
                dphi = -s * np.sum(np.asarray(q.normal(c)) * m, axis=1) - 1.0
                r = r - phi / np.where(np.abs(dphi) > 1e-300, dphi, 1.0)
            sols.append(r)
        for r in sols:          # either quadric's root will do if both equations hold there
            c = p - r[:, None] * m
            err = np.maximum(*[np.abs(s * np.asarray(q.signed_distance(c)) - r) for q, s in zip(quadrics, sides)])
            ok = (r >= r_range[0] * (1 - 1e-6)) & (r <= r_range[1] * (1 + 1e-6))
            best = np.minimum(best, np.where(ok, err, np.inf))
    return float(np.max(best))


@pytest.mark.parametrize("radii", [(1, 2, 3), (2, 3, 1)])
def test_box_corner_three_radii_spherical_corner(radii):
    cb = corner_blend(BOX, radii, INSIDE)
    assert cb.method == "spherical"
    _check_goals(cb)
    assert np.all(_all_points(cb) <= 1e-12)   # everything stays inside the box
    R = 2.0                                   # the median radius: the vertex ball
    tri = cb.corner_faces[-1]
    assert tri.kind == "sphere"
    _, _, p = _grid(tri.surface, 41)
    assert np.max(np.abs(np.linalg.norm(p + R, axis=1) - R)) <= 1e-12
    trans = [f for f in cb.corner_faces if f.kind == "transition"]
    assert len(trans) == 2
    for f in trans:
        k = f.edge
        planes = (BOX[k], BOX[(k + 1) % 3])
        assert _envelope_error(f.surface, planes, (-1, -1),
                                             (min(radii[k], R), max(radii[k], R))) <= 1e-12
        assert f.surface.shape[0] * f.surface.shape[1] < OCC_CORNER_POLES
    assert tri.surface.shape[0] * tri.surface.shape[1] < OCC_CORNER_POLES


def test_krasauskas_corner_three_radii():
    planes = (Plane((1.5, 0, 0), (1, 0, 0)), Plane((0, 1.5, 0), (0, 1, 0)), Plane((0, 0, 1), (0, 0, 1)))
    cb = corner_blend(planes, (1.5, 1.0, 0.55), INSIDE)
    assert cb.method == "spherical"
    _check_goals(cb)
    pts = _all_points(cb)
    assert np.all(pts[:, 0] <= 1.5 + 1e-12) and np.all(pts[:, 1] <= 1.5 + 1e-12) and np.all(pts[:, 2] <= 1 + 1e-12)
    # edge x = y = 3/2 with radius 3/2: the cylinder about the z axis
    q = _grid(cb.edge_faces[0].surface, 21)[2]
    assert np.max(np.abs(np.hypot(q[:, 0], q[:, 1]) - 1.5)) <= 1e-12
    radii, R = (1.5, 1.0, 0.55), 1.0       # the vertex ball has the median radius
    trans = [f for f in cb.corner_faces if f.kind == "transition"]
    assert sorted(f.edge for f in trans) == [0, 2]
    for f in trans:
        k = f.edge
        rr = (min(radii[k], R), max(radii[k], R))
        assert _envelope_error(f.surface, (planes[k], planes[(k + 1) % 3]), (-1, -1), rr) <= 1e-12


def test_oblique_planes_sphere_and_spherical_corners():
    n2 = np.array([0.3, 0.2, 1.0])
    planes = (Plane((0, 0, 0), (1, 0, 0)), Plane((0, 0, 0), (0, 1, 0)), Plane((0, 0, 0), n2))
    cb = corner_blend(planes, (2, 2, 2), INSIDE)
    assert cb.method == "sphere"
    c = cb.vertex_ball[0]
    assert [float(q.signed_distance(c)) for q in planes] == pytest.approx([-2, -2, -2], abs=1e-12)
    _check_goals(cb)
    for radii in ((1, 2, 3), (1, 1, 3)):     # (1, 1, 3) is no torus here: the faces are not orthogonal
        cb = corner_blend(planes, radii, INSIDE)
        assert cb.method == "spherical"
        _check_goals(cb)


def test_transition_surface_canal_identities():
    # spine and radius of an arbitrary transition between the planes x = 0 and y = 0 (balls inside)
    spine = np.array([[-1.0, -1.0, -5.0], [-1.0, -1.0, -3.5], [-2.0, -2.0, -3.5], [-2.0, -2.0, -2.0]])
    radius = -spine[:, 0]
    s = transition_surface(spine, radius, (1, 0, 0), (0, 1, 0))
    assert s.degree == (7, 2)
    from kernel.bezier import bezier_derivatives

    uu, vv, _ = _grid(s, 41)
    x = s.evaluate(uu, vv)
    m = bezier_derivatives(spine, uu, 1)
    r = bezier_derivatives(radius, uu, 1)
    assert np.max(np.abs(np.linalg.norm(x - m[0], axis=-1) - r[0])) <= 1e-13
    char = np.sum((x - m[0]) * m[1], axis=-1) + r[0] * r[1]
    assert np.max(np.abs(char) / np.linalg.norm(m[1], axis=-1)) <= 1e-13
    assert np.max(np.abs(s.evaluate(uu[:, 0], vv[:, 0])[:, 0])) <= 1e-13        # v = 0 on x = 0
    assert np.max(np.abs(s.evaluate(uu[:, -1], vv[:, -1])[:, 1])) <= 1e-13      # v = 1 on y = 0
    assert np.all(x <= 1e-13)                                                    # the short arc


# --------------------------------------------------------------------------- setbacks


def test_setback_moves_the_edge_blend_ends():
    cb = corner_blend(BOX, (1, 2, 3), INSIDE, setback=6.0)
    _check_goals(cb)
    # edge 0 (radius 1, along z) ends 6 beyond the vertex ball's level z = -2
    q = _grid(cb.edge_faces[0].surface, 21)[2]
    assert np.max(q[:, 2]) == pytest.approx(-8.0, abs=1e-12)
    # edge 1 has the vertex ball's radius: it runs into the ball directly (to x = -2)
    q = _grid(cb.edge_faces[1].surface, 21)[2]
    assert np.max(q[:, 0]) == pytest.approx(-2.0, abs=1e-12)
    eq = corner_blend(BOX, (1, 1, 1), INSIDE, setback=2.0, vertex_radius=1.4)
    assert eq.method == "spherical" and len(eq.corner_faces) == 4
    _check_goals(eq)
    with pytest.raises(BadInputError, match="setback"):
        corner_blend(BOX, (1, 2, 3), INSIDE, setback=0.5)   # the 3 -> 2 transition would cut a face


# --------------------------------------------------------------------------- the measurement can fail


def test_measurement_sees_a_wrong_corner_patch():
    from dataclasses import replace

    cb = corner_blend(BOX, (1, 1, 1), INSIDE)
    tri = cb.corner_faces[0]
    c = np.array([-1.0, -1.0, -1.0])
    # the right triangle on a ball 1 % too big, and one rotated off its boundary arcs
    bad1 = replace(tri, surface=sphere_triangle(c, 1.01, (0.01, -1, -1), (-1, 0.01, -1), (-1, -1, 0.01)))
    gap, g1, _ = measure_corner(replace(cb, corner_faces=(bad1,)), 15)
    assert gap == pytest.approx(0.01, rel=0.05)
    off = c + np.array([0.1, 0.1, 1]) / math.sqrt(1.02)       # the third vertex moved off (-1, -1, 0)
    bad2 = replace(tri, surface=sphere_triangle(c, 1.0, (0, -1, -1), (-1, 0, -1), off))
    gap, g1, _ = measure_corner(replace(cb, corner_faces=(bad2,)), 15)
    assert g1 > 1.0 and gap > 1e-3


# --------------------------------------------------------------------------- bad input


def test_bad_input_kinds():
    with pytest.raises(BadInputError, match="do not meet"):
        corner_blend((Plane((0, 0, 0), (1, 0, 0)), Plane((0, 0, 0), (0, 1, 0)), Plane((1, 0, 0), (1, 0, 0))),
                     (1, 1, 1), INSIDE)
    with pytest.raises(BadInputError, match="do not meet"):
        corner_blend((Plane((0, 0, 0), (1, 0, 0)), Plane((0, 0, 0), (0, 1, 0)), Plane((0, 0, 0), (1, 1, 0))),
                     (1, 1, 1), INSIDE)
    with pytest.raises(BadInputError, match="finite"):
        corner_blend(BOX, (1, float("nan"), 1), INSIDE)
    with pytest.raises(BadInputError, match="positive"):
        corner_blend(BOX, (1, -2, 1), INSIDE)
    with pytest.raises(BadInputError, match="3 positive numbers"):
        corner_blend(BOX, (1, 2), INSIDE)
    with pytest.raises(BadInputError, match="ball_side"):
        corner_blend(BOX, (1, 1, 1), (-1, 0, -1))
    with pytest.raises(BadInputError, match="same surface"):
        corner_blend((BOX[0], BOX[0], BOX[2]), (1, 1, 1), INSIDE)
    with pytest.raises(BadInputError, match="near"):
        corner_blend(BOX, (1, 1, 1), INSIDE, near=(0, float("inf"), 0))
    with pytest.raises(BadInputError, match="three or more"):
        corner_blend(BOX[:2], (1, 1, 1), INSIDE)
