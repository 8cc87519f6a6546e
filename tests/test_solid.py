"""Edge blends on BRep solids (freecad_blendspline.solid), the same cases in both backends.

References are independent of the code: volumes by formula (box: abc - (1 - pi/4) r^2 L; the boss
fillet by Pappus, its formula cross-checked by numerical integration), measured by OCC's adaptive
volume integration; validity, free edges and tolerances read by OCC; G1 by OCC's face normals.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from freecad_blendspline.backends import get_backend
from freecad_blendspline.solid import blend_edges, blend_solid
from kernel.errors import BadInputError, RadiusTooLargeError, UnsupportedError

BACKENDS = ["ocp", "freecad"]
A, B, C = 4.0, 3.0, 2.0           # the box
TOP_FRONT = {"near": [2.0, 0.0, 2.0]}   # its edge y = 0, z = 2 along x (length A)
R_BOSS, H_BOSS = 2.0, 3.0         # the boss on the 10 x 10 x 1 plate, its foot circle at z = 1


@pytest.fixture(scope="module", params=BACKENDS)
def backend(request):
    return get_backend(request.param)


def make_box(backend):
    if backend.name == "ocp":
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
        return BRepPrimAPI_MakeBox(A, B, C).Shape()
    import Part
    return Part.makeBox(A, B, C)


def make_boss(backend):
    """A 10 x 10 x 1 plate with a cylinder boss of radius 2 and height 3 standing on it."""
    if backend.name == "ocp":
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
        from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
        from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
        plate = BRepPrimAPI_MakeBox(gp_Pnt(-5, -5, 0), 10, 10, 1).Shape()
        boss = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, 0.5), gp_Dir(0, 0, 1)), R_BOSS, H_BOSS + 0.5).Shape()
        unify = ShapeUpgrade_UnifySameDomain(BRepAlgoAPI_Fuse(plate, boss).Shape(), True, True, True)
        unify.Build()
        return unify.Shape()
    import FreeCAD
    import Part
    plate = Part.makeBox(10, 10, 1, FreeCAD.Vector(-5, -5, 0))
    boss = Part.makeCylinder(R_BOSS, H_BOSS + 0.5, FreeCAD.Vector(0, 0, 0.5))
    return plate.fuse(boss).removeSplitter()


def make_hole(backend):
    """The plate with a through hole of radius 2 (its top edge is a convex circle at z = 1)."""
    if backend.name == "ocp":
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
        from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
        from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
        plate = BRepPrimAPI_MakeBox(gp_Pnt(-5, -5, 0), 10, 10, 1).Shape()
        hole = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, -1), gp_Dir(0, 0, 1)), R_BOSS, 3.0).Shape()
        unify = ShapeUpgrade_UnifySameDomain(BRepAlgoAPI_Cut(plate, hole).Shape(), True, True, True)
        unify.Build()
        return unify.Shape()
    import FreeCAD
    import Part
    plate = Part.makeBox(10, 10, 1, FreeCAD.Vector(-5, -5, 0))
    return plate.cut(Part.makeCylinder(R_BOSS, 3.0, FreeCAD.Vector(0, 0, -1))).removeSplitter()


CONE_R1, CONE_R2, CONE_H = 3.0, 1.0, 3.5   # a frustum from z = 0.5 (inside the plate) to z = 4


def make_cone_on_plate(backend):
    if backend.name == "ocp":
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone
        from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
        from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
        plate = BRepPrimAPI_MakeBox(gp_Pnt(-5, -5, 0), 10, 10, 1).Shape()
        cone = BRepPrimAPI_MakeCone(gp_Ax2(gp_Pnt(0, 0, 0.5), gp_Dir(0, 0, 1)), CONE_R1, CONE_R2, CONE_H).Shape()
        unify = ShapeUpgrade_UnifySameDomain(BRepAlgoAPI_Fuse(plate, cone).Shape(), True, True, True)
        unify.Build()
        return unify.Shape()
    import FreeCAD
    import Part
    plate = Part.makeBox(10, 10, 1, FreeCAD.Vector(-5, -5, 0))
    return plate.fuse(Part.makeCone(CONE_R1, CONE_R2, CONE_H, FreeCAD.Vector(0, 0, 0.5))).removeSplitter()


def cone_foot_fillet_volume(r: float) -> float:
    """The ring added by a fillet r at the foot (z = 1) of the frustum on the plate, by numerical
    integration of 2 pi rho h(rho) over its meridian section: the ball centre (cx, 1 + r) is at
    distance r from the plate and from the cone line, cx = R0 + r (1 - sin a) / cos a (a the
    half angle, R0 the foot radius); between the contact on the cone and cx the section runs from
    the plate or the cone line up to the ball's lower arc."""
    tan_a = (CONE_R1 - CONE_R2) / CONE_H
    a = math.atan(tan_a)
    r0 = CONE_R1 - 0.5 * tan_a
    cx = r0 + r * (1 - math.sin(a)) / math.cos(a)
    c1 = cx - r * math.cos(a)
    f = lambda rho: 2 * math.pi * rho * ((r - math.sqrt(max(0.0, r * r - (rho - cx) ** 2)))  # noqa: E731
                                         - max(0.0, (r0 - rho) / tan_a))
    left, _ = integrate.quad(f, c1, r0, epsabs=1e-14, epsrel=1e-13)
    right, _ = integrate.quad(f, r0, cx, epsabs=1e-14, epsrel=1e-13)
    return left + right


def accurate_volume(backend, shape, tmp_path) -> float:
    """OCC's adaptive volume; a FreeCAD shape through a BREP file into OCP (FreeCAD's Shape.Volume
    has only OCC's default rule)."""
    if backend.name == "ocp":
        return backend.volume(shape)
    path = str(tmp_path / "shape.brep")
    backend.write_brep(shape, path)
    ocp = get_backend("ocp")
    return ocp.volume(ocp.read_brep(path))


def assert_volume(backend, shape, before: float, change: float, tmp_path) -> None:
    """The measured volume is ``before + change`` to 1e-9 relative, and the change itself (what the
    blend added or removed) to 1e-7 relative."""
    got = accurate_volume(backend, shape, tmp_path)
    assert got == pytest.approx(before + change, rel=1e-9)
    assert got - before == pytest.approx(change, rel=1e-7)


def surface_types(backend, shape) -> list[str]:
    return sorted(backend.face_info(f)["surface"] for f in backend.faces(shape))


def assert_sound(backend, shape):
    assert backend.is_valid(shape)
    assert backend.solid_count(shape) == 1
    assert backend.free_edges(shape) == 0
    assert backend.max_tolerance(shape) <= 1e-6


def blend_edge_angles(backend, shape, kind) -> list[float]:
    """Angle between the normals of the blend face and its neighbour at the middle of each edge of
    the blend face (``kind``: its surface type) that bounds two faces."""
    blend = [f for f in backend.faces(shape) if backend.face_info(f)["surface"] == kind]
    assert len(blend) == 1
    return blend_edge_angles_of(backend, shape, blend[0])


def blend_edge_angles_of(backend, shape, face) -> list[float]:
    out = []
    for e in backend.edges(face):
        faces = backend.edge_faces(shape, e)
        if len(faces) != 2:
            continue  # the seam
        mid = backend.edge_info(e)["mid"]
        n0, n1 = (backend.face_normal(f, mid) for f in faces)
        out.append(math.atan2(float(np.linalg.norm(np.cross(n0, n1))), float(n0 @ n1)))
    return sorted(out)


def pappus_fillet_volume(big_r: float, r: float) -> float:
    """The ring added by a concave fillet r at the foot of a boss of radius big_r on a plane: the
    section is the square r x r minus the quarter disc, area (1 - pi/4) r^2, centroid at distance
    big_r + r (5/6 - pi/4) / (1 - pi/4) from the axis; volume 2 pi x centroid x area."""
    return 2 * math.pi * (big_r * r * r * (1 - math.pi / 4) + r ** 3 * (5 / 6 - math.pi / 4))


def test_pappus_formula_against_numerical_integration():
    for big_r, r in ((2.0, 0.5), (1.0, 0.9), (7.0, 0.1)):
        height = lambda rho: r - math.sqrt(r * r - (big_r + r - rho) ** 2)  # noqa: E731  (plane to arc)
        want, _ = integrate.quad(lambda rho: 2 * math.pi * rho * height(rho), big_r, big_r + r,
                                 epsabs=1e-13, epsrel=1e-12, limit=200)
        assert pappus_fillet_volume(big_r, r) == pytest.approx(want, rel=1e-12)


def test_box_edge_exact_cylinder_fillet(backend, tmp_path):
    box = make_box(backend)
    r = 0.5
    result = blend_solid(box, TOP_FRONT, r)
    solid = result.shape
    assert_sound(backend, solid)
    assert_volume(backend, solid, A * B * C, -(1 - math.pi / 4) * r * r * A, tmp_path)
    assert surface_types(backend, solid) == ["cylinder"] + ["plane"] * 6
    assert [e.kind for e in result.edges] == ["exact cylinder"]
    assert result.edges[0].convex is True
    # G1 along the two contact lines, square with the two end caps
    angles = blend_edge_angles(backend, solid, "cylinder")
    assert len(angles) == 4
    assert max(angles[:2]) <= 1e-9
    assert angles[2:] == pytest.approx([math.pi / 2] * 2, abs=1e-9)
    # the input is not modified
    assert backend.solid_count(box) == 1 and len(backend.faces(box)) == 6
    assert accurate_volume(backend, box, tmp_path) == pytest.approx(A * B * C, rel=1e-12)


def test_boss_foot_exact_torus_fillet(backend, tmp_path):
    solid0 = make_boss(backend)
    v0 = 100.0 + math.pi * R_BOSS ** 2 * H_BOSS
    assert accurate_volume(backend, solid0, tmp_path) == pytest.approx(v0, rel=1e-12)
    r = 0.5
    result = blend_solid(solid0, {"near": [R_BOSS, 0.0, 1.0]}, r)
    solid = result.shape
    assert_sound(backend, solid)
    assert_volume(backend, solid, v0, pappus_fillet_volume(R_BOSS, r), tmp_path)
    assert surface_types(backend, solid) == ["cylinder"] + ["plane"] * 7 + ["torus"]
    assert [e.kind for e in result.edges] == ["exact torus"] and result.edges[0].convex is False
    angles = blend_edge_angles(backend, solid, "torus")
    assert len(angles) == 2 and max(angles) <= 1e-9  # G1 along both contact circles


CORNER_EDGES = [{"near": [2.0, 0.0, 0.0]}, {"near": [0.0, 1.5, 0.0]}, {"near": [0.0, 0.0, 1.0]}]


def test_three_edges_at_a_box_corner_with_a_sphere_corner(backend, tmp_path):
    r = 0.5
    result = blend_solid(make_box(backend), CORNER_EDGES, r)
    assert_sound(backend, result.shape)
    # three prisms of section (1 - pi/4) r^2 beyond the corner cube, and the cube minus the ball's octant
    removed = (1 - math.pi / 4) * r * r * (A + B + C - 3 * r) + r ** 3 * (1 - math.pi / 6)
    assert_volume(backend, result.shape, A * B * C, -removed, tmp_path)
    assert surface_types(backend, result.shape) == ["cylinder"] * 3 + ["plane"] * 6 + ["sphere"]
    angles = blend_edge_angles(backend, result.shape, "sphere")   # the octant meets the three cylinders G1
    assert len(angles) == 3 and max(angles) <= 1e-9


def test_all_twelve_box_edges(backend, tmp_path):
    box = make_box(backend)
    r = 0.5
    edges = [{"near": backend.edge_info(e)["mid"].tolist()} for e in backend.edges(box)]
    result = blend_solid(box, edges, r)
    assert_sound(backend, result.shape)
    # the inner box grown by the ball r (Steiner): V + 2r (faces) + pi r^2 (edge lengths) + 4/3 pi r^3
    a, b, c = A - 2 * r, B - 2 * r, C - 2 * r
    want = a * b * c + 2 * r * (a * b + b * c + c * a) + math.pi * r * r * (a + b + c) + 4 / 3 * math.pi * r ** 3
    assert_volume(backend, result.shape, A * B * C, want - A * B * C, tmp_path)
    assert surface_types(backend, result.shape) == ["cylinder"] * 12 + ["plane"] * 6 + ["sphere"] * 8
    path = str(tmp_path / "rounded.step")
    backend.write_step(result.shape, path)
    back = backend.read_step(path)
    assert backend.is_valid(back) and surface_types(backend, back) == surface_types(backend, result.shape)


def make_moved_box(backend):
    """The box turned by 0.7 rad about (0.3, -0.5, 0.8) and moved by (10, -3, 7): nothing axis-aligned."""
    if backend.name == "ocp":
        from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
        from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
        turn, move = gp_Trsf(), gp_Trsf()
        turn.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0.3, -0.5, 0.8)), 0.7)
        move.SetTranslation(gp_Vec(10, -3, 7))
        return BRepBuilderAPI_Transform(make_box(backend), move.Multiplied(turn), True).Shape()
    import FreeCAD
    box = make_box(backend)
    box.rotate(FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(0.3, -0.5, 0.8), math.degrees(0.7))
    box.translate(FreeCAD.Vector(10, -3, 7))
    return box


def test_all_twelve_edges_of_a_moved_box(backend, tmp_path):
    box = make_moved_box(backend)
    r = 0.4
    edges = [{"near": backend.edge_info(e)["mid"].tolist()} for e in backend.edges(box)]
    result = blend_solid(box, edges, r)
    assert_sound(backend, result.shape)
    a, b, c = A - 2 * r, B - 2 * r, C - 2 * r
    want = a * b * c + 2 * r * (a * b + b * c + c * a) + math.pi * r * r * (a + b + c) + 4 / 3 * math.pi * r ** 3
    assert_volume(backend, result.shape, A * B * C, want - A * B * C, tmp_path)
    assert all(e.convex for e in result.edges) and len(backend.faces(result.shape)) == 26


def make_notched_cube(backend):
    """The cube [0, 4]^3 without the cube [2, 4]^3: an inner corner at (2, 2, 2) of three concave edges."""
    if backend.name == "ocp":
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
        from OCP.gp import gp_Pnt
        from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
        cut = BRepAlgoAPI_Cut(BRepPrimAPI_MakeBox(4, 4, 4).Shape(),
                              BRepPrimAPI_MakeBox(gp_Pnt(2, 2, 2), 3, 3, 3).Shape()).Shape()
        unify = ShapeUpgrade_UnifySameDomain(cut, True, True, True)
        unify.Build()
        return unify.Shape()
    import FreeCAD
    import Part
    return Part.makeBox(4, 4, 4).cut(Part.makeBox(3, 3, 3, FreeCAD.Vector(2, 2, 2))).removeSplitter()


def test_concave_inner_corner(backend, tmp_path):
    r = 0.5
    result = blend_solid(make_notched_cube(backend), [{"near": [3, 2, 2]}, {"near": [2, 3, 2]}, {"near": [2, 2, 3]}], r)
    assert_sound(backend, result.shape)
    assert all(e.convex is False for e in result.edges)
    # material added: three prisms (1 - pi/4) r^2 beyond the corner cube, and the cube minus the ball's octant
    added = 3 * (1 - math.pi / 4) * r * r * (2 - r) + r ** 3 * (1 - math.pi / 6)
    assert_volume(backend, result.shape, 56.0, added, tmp_path)
    assert surface_types(backend, result.shape) == ["cylinder"] * 3 + ["plane"] * 9 + ["sphere"]


def test_hole_top_edge_convex_torus_fillet(backend, tmp_path):
    solid0 = make_hole(backend)
    v0 = 100.0 - math.pi * R_BOSS ** 2
    r = 0.3
    result = blend_solid(solid0, {"near": [R_BOSS, 0.0, 1.0]}, r)
    assert_sound(backend, result.shape)
    # the removed ring's section is the boss fillet's, mirrored: the same Pappus volume
    assert_volume(backend, result.shape, v0, -pappus_fillet_volume(R_BOSS, r), tmp_path)
    assert result.edges[0].kind == "exact torus" and result.edges[0].convex is True
    angles = blend_edge_angles(backend, result.shape, "torus")
    assert len(angles) == 2 and max(angles) <= 1e-9


def test_hole_rim_radius_limit_is_the_plate_thickness(backend, tmp_path):
    solid0 = make_hole(backend)
    r = 0.999
    result = blend_solid(solid0, {"near": [R_BOSS, 0.0, 1.0]}, r)
    assert_sound(backend, result.shape)
    assert_volume(backend, result.shape, 100.0 - math.pi * R_BOSS ** 2, -pappus_fillet_volume(R_BOSS, r), tmp_path)
    with pytest.raises(RadiusTooLargeError, match=r"edge \d+, the circle of radius 2 centred at \(0, 0, 1\)") as info:
        blend_edges(solid0, {"near": [R_BOSS, 0.0, 1.0]}, 1.2)
    assert info.value.limit == pytest.approx(1.0, abs=2e-7) and info.value.limit < 1.0


def test_cone_on_plate_foot_fillet(backend, tmp_path):
    solid0 = make_cone_on_plate(backend)
    r = 0.4
    result = blend_solid(solid0, {"near": [0.0, 2.7, 1.0]}, r)
    assert_sound(backend, result.shape)
    assert_volume(backend, result.shape, accurate_volume(backend, solid0, tmp_path), cone_foot_fillet_volume(r),
                  tmp_path)
    assert result.edges[0].kind == "exact torus" and result.edges[0].convex is False
    angles = blend_edge_angles(backend, result.shape, "torus")
    assert len(angles) >= 2 and max(angles) <= 1e-9  # the cone's contact circle may be cut at its seam


def make_sphere_on_cylinder(backend):
    """A cylinder of radius 2 (z in [0, 3]) with a ball of radius 2.5 centred on its top: they meet
    in the concave circle rho = 2, z = 1.5."""
    if backend.name == "ocp":
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere
        from OCP.gp import gp_Pnt
        from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
        fused = BRepAlgoAPI_Fuse(BRepPrimAPI_MakeCylinder(2.0, 3.0).Shape(),
                                 BRepPrimAPI_MakeSphere(gp_Pnt(0, 0, 3), 2.5).Shape()).Shape()
        unify = ShapeUpgrade_UnifySameDomain(fused, True, True, True)
        unify.Build()
        return unify.Shape()
    import FreeCAD
    import Part
    return Part.makeCylinder(2.0, 3.0).fuse(Part.makeSphere(2.5, FreeCAD.Vector(0, 0, 3))).removeSplitter()


def sphere_cylinder_fillet_volume(r: float, rc: float = 2.0, zs: float = 3.0, rs: float = 2.5,
                                  z_edge: float = 1.5) -> float:
    """The ring a fillet r adds at the circle where the ball (centre (0, zs), radius rs) meets the
    cylinder rho = rc: 2 pi times the integral of rho over its meridian section, by Green's theorem
    the closed integral of rho^2/2 dz along its boundary (the cylinder line from the contact c0 to the
    edge, the sphere's arc to the contact c1, the rolling ball's arc back to c0), each piece by quad.
    The ball centre m is at distance r from the cylinder and rs + r from the sphere's centre."""
    zm = zs - math.sqrt((rs + r) ** 2 - (rc + r) ** 2)
    m, centre = np.array([rc + r, zm]), np.array([0.0, zs])
    c0, e = np.array([rc, zm]), np.array([rc, z_edge])
    c1 = centre + rs * (m - centre) / np.linalg.norm(m - centre)

    def arc(o, rad, p, q):
        a0 = math.atan2(p[1] - o[1], p[0] - o[0])
        d = math.remainder(math.atan2(q[1] - o[1], q[0] - o[0]) - a0, 2 * math.pi)   # the shorter arc
        f = lambda t: 0.5 * (o[0] + rad * math.cos(a0 + t * d)) ** 2 * rad * math.cos(a0 + t * d) * d  # noqa: E731
        return integrate.quad(f, 0.0, 1.0, epsabs=1e-14, epsrel=1e-12)[0]

    line = 0.5 * rc * rc * (e[1] - c0[1])
    return 2 * math.pi * abs(line + arc(centre, rs, e, c1) + arc(m, r, c1, c0))


def test_sphere_on_cylinder_concave_torus_fillet(backend, tmp_path):
    solid0 = make_sphere_on_cylinder(backend)
    r = 0.3
    result = blend_solid(solid0, {"near": [2.0, 0.0, 1.5]}, r)
    assert_sound(backend, result.shape)
    assert_volume(backend, result.shape, accurate_volume(backend, solid0, tmp_path),
                  sphere_cylinder_fillet_volume(r), tmp_path)
    assert result.edges[0].kind == "exact torus" and result.edges[0].convex is False
    angles = blend_edge_angles(backend, result.shape, "torus")
    assert len(angles) >= 2 and max(angles) <= 1e-9


def test_cadquery_solid_in_cadquery_solid_out(tmp_path):
    import cadquery as cq
    box = cq.Solid.makeBox(A, B, C)
    out = blend_edges(box, TOP_FRONT, 0.5)
    assert isinstance(out, cq.Solid) and out.isValid()
    assert out.Volume() == pytest.approx(A * B * C - (1 - math.pi / 4) * 0.25 * A, rel=1e-9)
    assert box.Volume() == pytest.approx(A * B * C, rel=1e-12)


def test_step_round_trip_keeps_validity_and_faces(backend, tmp_path):
    for shape, spec, r in ((make_box(backend), TOP_FRONT, 0.7), (make_boss(backend), {"near": [R_BOSS, 0, 1]}, 0.4)):
        solid = blend_edges(shape, spec, r)
        path = str(tmp_path / "blend.step")
        backend.write_step(solid, path)
        back = backend.read_step(path)
        assert backend.is_valid(back)
        assert surface_types(backend, back) == surface_types(backend, solid)
        assert accurate_volume(backend, back, tmp_path) == pytest.approx(
            accurate_volume(backend, solid, tmp_path), rel=1e-9)


def test_radius_just_below_and_just_above_the_limit(backend, tmp_path):
    box = make_box(backend)
    # the front face is C = 2 high: the contact line reaches its bottom edge at r = 2
    r = 1.999
    solid = blend_edges(box, TOP_FRONT, r)
    assert_sound(backend, solid)
    assert_volume(backend, solid, A * B * C, -(1 - math.pi / 4) * r * r * A, tmp_path)
    with pytest.raises(RadiusTooLargeError, match=r"edge \d+, the line from \(0, 0, 2\) to \(4, 0, 2\).*largest") as info:
        blend_edges(box, TOP_FRONT, 2.001)
    assert info.value.limit == pytest.approx(2.0, abs=2e-7)
    assert info.value.limit < 2.0


def test_two_disjoint_edges_and_an_edge_object(backend, tmp_path):
    box = make_box(backend)
    far = [e for e in backend.edges(box) if np.allclose(backend.edge_info(e)["mid"], [2.0, 3.0, 0.0])]
    assert len(far) == 1
    r0, r1 = 0.5, 0.8
    result = blend_solid(box, [TOP_FRONT, far[0]], [r0, r1])
    assert_sound(backend, result.shape)
    assert_volume(backend, result.shape, A * B * C, -(1 - math.pi / 4) * (r0 * r0 + r1 * r1) * A, tmp_path)
    assert len(backend.faces(result.shape)) == 8


TOP_EDGES = [{"near": [2.0, 0.0, 2.0]}, {"near": [4.0, 1.5, 2.0]}, {"near": [2.0, 3.0, 2.0]}, {"near": [0.0, 1.5, 2.0]}]


def mitre_removed(r: float, lengths: float, mitres: int) -> float:
    """Volume cut from the box by fillets r along edges of total length ``lengths`` meeting in
    ``mitres`` right-angle mitres: each mitred prism of section (1 - pi/4) r^2 has the volume of the
    section times the length of its centroid line, which each mitre shortens by the centroid's
    distance from the faces, d = r (5/6 - pi/4)/(1 - pi/4), on both edges."""
    d = r * (5 / 6 - math.pi / 4) / (1 - math.pi / 4)
    return (1 - math.pi / 4) * r * r * (lengths - 2 * d * mitres)


def test_two_edges_meeting_in_a_mitre(backend, tmp_path):
    r = 0.5
    result = blend_solid(make_box(backend), TOP_EDGES[:2], r)
    assert_sound(backend, result.shape)
    assert_volume(backend, result.shape, A * B * C, -mitre_removed(r, A + B, 1), tmp_path)
    assert surface_types(backend, result.shape) == ["cylinder"] * 2 + ["plane"] * 6


def test_the_four_edges_around_a_face(backend, tmp_path):
    r = 0.5
    result = blend_solid(make_box(backend), TOP_EDGES, r)
    assert_sound(backend, result.shape)
    assert_volume(backend, result.shape, A * B * C, -mitre_removed(r, 2 * (A + B), 4), tmp_path)
    assert surface_types(backend, result.shape) == ["cylinder"] * 4 + ["plane"] * 6
    for f in backend.faces(result.shape):   # G1 across every contact line
        if backend.face_info(f)["surface"] == "cylinder":
            angles = blend_edge_angles_of(backend, result.shape, f)
            assert sum(a <= 1e-9 for a in angles) == 2


def test_unequal_radii_in_a_mitre_are_not_handled_yet(backend):
    with pytest.raises(UnsupportedError, match=r"meet at \(4, 0, 2\) with unequal radii"):
        blend_edges(make_box(backend), TOP_EDGES[:2], [0.5, 0.6])


def make_l_block(backend):
    """An L-shaped block: 4 x 3 x 1 with a 4 x 1 x 2.5 rib from z = 0.5; its concave straight edge
    runs along x at y = 1, z = 1."""
    if backend.name == "ocp":
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
        from OCP.gp import gp_Pnt
        from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
        fused = BRepAlgoAPI_Fuse(BRepPrimAPI_MakeBox(4, 3, 1).Shape(),
                                 BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0.5), 4, 1, 2.5).Shape()).Shape()
        unify = ShapeUpgrade_UnifySameDomain(fused, True, True, True)
        unify.Build()
        return unify.Shape()
    import FreeCAD
    import Part
    return Part.makeBox(4, 3, 1).fuse(Part.makeBox(4, 1, 2.5, FreeCAD.Vector(0, 0, 0.5))).removeSplitter()


def test_concave_straight_edge_grows_its_end_faces(backend, tmp_path):
    block = make_l_block(backend)
    r = 0.3
    result = blend_solid(block, {"near": [2, 1, 1]}, r)
    assert_sound(backend, result.shape)
    assert [e.kind for e in result.edges] == ["exact cylinder"] and result.edges[0].convex is False
    assert_volume(backend, result.shape, 20.0, (1 - math.pi / 4) * r * r * 4, tmp_path)
    # the two L-shaped end faces now include the fillet's end sections: still 8 + 1 faces
    assert surface_types(backend, result.shape) == ["cylinder"] + ["plane"] * 8
    angles = blend_edge_angles(backend, result.shape, "cylinder")
    assert len(angles) == 4 and max(angles[:2]) <= 1e-9
    assert angles[2:] == pytest.approx([math.pi / 2] * 2, abs=1e-9)


def test_non_quadric_faces_raise_unless_the_occ_fallback(backend, tmp_path):
    box = make_box(backend)
    if backend.name == "ocp":
        from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert
        nurbs_box = BRepBuilderAPI_NurbsConvert(box, True).Shape()
    else:
        nurbs_box = box.toNurbs()
    with pytest.raises(UnsupportedError, match=r"edge \d+, the curve from \(0, 0, 2\) to \(4, 0, 2\).*bspline"):
        blend_edges(nurbs_box, TOP_FRONT, 0.5)
    result = blend_solid(nurbs_box, TOP_FRONT, 0.5, fallback="occ")
    assert result.fallback_edges == (result.edges[0].index,)
    assert result.edges[0].kind == "occ fallback"
    assert backend.is_valid(result.shape)
    want = A * B * C - (1 - math.pi / 4) * 0.25 * A
    assert accurate_volume(backend, result.shape, tmp_path) == pytest.approx(want, rel=1e-6)


def test_bad_input(backend):
    box = make_box(backend)
    with pytest.raises(BadInputError, match="positive"):
        blend_edges(box, TOP_FRONT, -1.0)
    with pytest.raises(BadInputError, match="near"):
        blend_edges(box, {"point": [0, 0, 0]}, 1.0)
    with pytest.raises(BadInputError, match="fallback"):
        blend_edges(box, TOP_FRONT, 1.0, fallback="maybe")


def test_overlapping_blends_report_their_combined_limit(backend, tmp_path):
    """The four vertical edges of the A x B x C box: each fillet fits alone up to the full face, but two
    fillets on a face of width B meet at r = B / 2 (their contact lines coincide): RadiusTooLargeError
    naming the edges, with that limit; just below it the solid builds with the analytic volume."""
    box = make_box(backend)
    vertical = [{"near": [x, y, 0.5 * C]} for x in (0.0, A) for y in (0.0, B)]
    limit = 0.5 * min(A, B)
    with pytest.raises(RadiusTooLargeError, match=r"run into one another.*largest feasible radius") as info:
        blend_solid(box, vertical, 1.125 * limit)
    assert info.value.limit == pytest.approx(limit, rel=1e-5) and info.value.limit < limit
    assert all(f"edge {i}," in str(info.value) for i in range(0, 8, 2)) or str(info.value).count("edge ") >= 4
    r = 0.999 * limit
    result = blend_solid(box, vertical, r)
    assert_sound(backend, result.shape)
    assert_volume(backend, result.shape, A * B * C, -4 * (1 - math.pi / 4) * r * r * C, tmp_path)


def make_roof(backend, dihedral_deg, half=10.0, wall=5.0, depth=10.0):
    """A block 2 half wide, extruded along y by ``depth``, whose top is two planes meeting along a ridge
    (x = 0) at the interior dihedral angle ``dihedral_deg``; (solid, ridge height, profile area)."""
    rise = half * math.tan(math.radians(0.5 * (180.0 - dihedral_deg)))
    profile = [(-half, 0.0), (half, 0.0), (half, wall), (0.0, wall + rise), (-half, wall)]
    area = 2 * half * wall + half * rise
    if backend.name == "ocp":
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakePolygon
        from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
        from OCP.gp import gp_Pnt, gp_Vec
        poly = BRepBuilderAPI_MakePolygon()
        for x, z in profile:
            poly.Add(gp_Pnt(x, 0.0, z))
        poly.Close()
        face = BRepBuilderAPI_MakeFace(poly.Wire(), True).Face()
        return BRepPrimAPI_MakePrism(face, gp_Vec(0.0, depth, 0.0)).Shape(), wall + rise, area
    import FreeCAD
    import Part
    wire = Part.makePolygon([FreeCAD.Vector(x, 0.0, z) for x, z in profile + profile[:1]])
    return Part.Face(wire).extrude(FreeCAD.Vector(0.0, depth, 0.0)), wall + rise, area


@pytest.mark.parametrize("dihedral", [175.0, 179.5])
def test_near_tangent_ridge(backend, tmp_path, dihedral):
    """A ridge of nearly tangent planes (OCC refuses above 174.27 degrees, anchors.md complaint 9): the
    exact cylinder fillet, r = 10; removed area per unit length r^2 (tan a - a), a half the turn."""
    solid0, top, area = make_roof(backend, dihedral)
    r, depth = 10.0, 10.0
    result = blend_solid(solid0, [{"near": [0.0, 0.5 * depth, top]}], r)
    assert_sound(backend, result.shape)
    a = math.radians(0.5 * (180.0 - dihedral))
    assert_volume(backend, result.shape, area * depth, -r * r * (math.tan(a) - a) * depth, tmp_path)
    assert [e.kind for e in result.edges] == ["exact cylinder"]


def make_sphere_or_cylinder(backend, kind):
    if backend.name == "ocp":
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere
        return BRepPrimAPI_MakeSphere(5.0).Shape() if kind == "sphere" else BRepPrimAPI_MakeCylinder(2.0, 5.0).Shape()
    import Part
    return Part.makeSphere(5.0) if kind == "sphere" else Part.makeCylinder(2.0, 5.0)


@pytest.mark.parametrize("kind, near, error, words", [
    ("sphere", [0.0, 0.0, 5.0], UnsupportedError, "not two"),      # the pole: a degenerate, zero-length edge
    ("sphere", [5.0, 0.0, 0.0], UnsupportedError, "not two"),      # the seam
    ("cylinder", [2.0, 0.0, 2.5], UnsupportedError, "not two"),    # the seam line
])
def test_degenerate_and_seam_edges_are_refused_clearly(backend, kind, near, error, words):
    shape = make_sphere_or_cylinder(backend, kind)
    with pytest.raises(error, match=words) as info:
        blend_solid(shape, [{"near": near}], 0.5)
    assert str(info.value).startswith("edge ")
    assert backend.solid_count(shape) == 1   # the input is untouched


def test_very_short_edge_is_refused_clearly(backend):
    """A box 1e-6 thick: its 1e-6 short edges' faces are 1e-6 wide, at OCC's precision (Precision::Confusion
    1e-7: its point-face distance there is off by the width): a clear refusal, never a solid."""
    if backend.name == "ocp":
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
        box = BRepPrimAPI_MakeBox(1e-6, 1.0, 1.0).Shape()
    else:
        import Part
        box = Part.makeBox(1e-6, 1.0, 1.0)
    with pytest.raises(RadiusTooLargeError, match="edge .*Precision::Confusion"):
        blend_solid(box, [{"near": [0.5e-6, 0.0, 0.0]}], 0.5)
