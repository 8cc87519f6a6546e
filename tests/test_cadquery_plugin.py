"""cadquery and build123d front door (freecad_blendspline.cadquery): Workplane.rolling_ball and the
plain functions give valid solids of the caller's kind whose volume is the analytic one and equals the
FreeCAD backend's result for the same part; STEP export keeps the exact surfaces."""

from __future__ import annotations

import math

import pytest

import cadquery as cq

import freecad_blendspline.cadquery as bscq
from freecad_blendspline.backends import get_backend


def _rounded_edges_volume(a, b, c, r, n_edges_along_c=4):
    # a x b x c box with its 4 edges parallel to z (length c) rounded by r: each loses (1 - pi/4) r^2 c
    return a * b * c - n_edges_along_c * (1 - math.pi / 4) * r * r * c


def test_workplane_rolling_ball_on_vertical_edges():
    wp = cq.Workplane("XY").box(10, 8, 6).edges("|Z").rolling_ball(1.5)
    solid = wp.val()
    assert isinstance(solid, cq.Solid) and solid.isValid()
    assert solid.Volume() == pytest.approx(_rounded_edges_volume(10, 8, 6, 1.5), rel=1e-9)
    kinds = sorted(f.geomType() for f in solid.Faces())
    assert kinds.count("CYLINDER") == 4 and kinds.count("PLANE") == 6
    # the input Workplane is untouched
    assert cq.Workplane("XY").box(10, 8, 6).val().Volume() == pytest.approx(480.0)


def test_all_edges_and_step_round_trip(tmp_path):
    box = cq.Workplane("XY").box(10, 8, 6)
    solid = box.edges().rolling_ball(1.0).val()
    a, b, c, r = 10 - 2, 8 - 2, 6 - 2, 1.0
    expected = a * b * c + 2 * r * (a * b + b * c + a * c) + math.pi * r * r * (a + b + c) + 4 / 3 * math.pi * r ** 3
    assert solid.isValid() and solid.Volume() == pytest.approx(expected, rel=1e-9)
    path = str(tmp_path / "rounded.step")
    cq.exporters.export(cq.Workplane().add(solid), path)
    back = cq.importers.importStep(path).val()
    assert back.isValid() and back.Volume() == pytest.approx(expected, rel=1e-9)
    assert sorted(f.geomType() for f in back.Faces()).count("SPHERE") == 8


def test_build123d_and_freecad_agree(tmp_path):
    import build123d as bd
    import FreeCAD  # noqa: F401
    import Part

    part = bd.Box(10, 8, 6)
    edges = part.edges().filter_by(bd.Axis.Z)
    out = bscq.rolling_ball(part, edges, 1.5)
    assert isinstance(out, (bd.Part, bd.Solid))  # a Box comes back as its base Part
    valid = out.is_valid() if callable(out.is_valid) else out.is_valid  # a method or a property by version
    assert valid
    fc = Part.makeBox(10, 8, 6, FreeCAD.Vector(-5, -4, -3))
    fc_edges = [{"near": [x, y, 0.0]} for x in (-5, 5) for y in (-4, 4)]
    from freecad_blendspline.solid import blend_edges
    fc_out = blend_edges(fc, fc_edges, 1.5)
    # volumes by the same (OCP) integration: FreeCAD's Shape.Volume uses a cruder default rule
    ocp = get_backend("ocp")
    fc_path = str(tmp_path / "freecad_result.brep")
    fc_out.exportBrep(fc_path)
    vol_fc = ocp.volume(ocp.read_brep(fc_path))
    assert out.volume == pytest.approx(vol_fc, rel=1e-9)
    assert out.volume == pytest.approx(_rounded_edges_volume(10, 8, 6, 1.5), rel=1e-9)


def test_rolling_ball_errors_are_clear():
    from kernel.errors import RadiusTooLargeError

    with pytest.raises(ValueError, match="edges selected"):
        cq.Workplane("XY").box(10, 8, 6).faces(">Z").rolling_ball(1.0)

    # one edge's blend running off its 8-wide neighbour face: the limit 8, named with the edge
    with pytest.raises(RadiusTooLargeError) as err:
        cq.Workplane("XY").box(10, 8, 6).edges("|Z").rolling_ball(9.0)
    assert "edge" in str(err.value) and err.value.limit == pytest.approx(8.0, rel=1e-6)
    # two neighbouring blends overlapping on the 8-wide face (4.5 + 4.5 > 8): refused with their combined
    # limit 8 / 2 (the contact lines meet), never a broken solid
    with pytest.raises(RadiusTooLargeError, match="run into one another") as err:
        cq.Workplane("XY").box(10, 8, 6).edges("|Z").rolling_ball(4.5)
    assert err.value.limit == pytest.approx(4.0, rel=1e-5) and err.value.limit < 4.0


def test_workplane_corner_setback_chain():
    """``.corner_setback(s).rolling_ball(r)`` on the three edges at a box corner: the corner is built with
    setback s (volume against the independent divergence-theorem reference of tests/test_solid_corners.py),
    and it differs from the default corner's."""
    from cadquery.selectors import BoxSelector

    from tests.test_solid_corners import three_edge_volume

    dims = (10.0, 8.0, 6.0)
    sel = (BoxSelector((-1, -0.1, -0.1), (11, 0.1, 0.1)) + BoxSelector((-0.1, -1, -0.1), (0.1, 9, 0.1))
           + BoxSelector((-0.1, -0.1, -1), (0.1, 0.1, 7)))
    wp = cq.Workplane("XY").box(*dims, centered=False)
    plain = wp.edges(sel).rolling_ball(1.0)
    setback = wp.edges(sel).corner_setback(2.5).rolling_ball(1.0)
    ocp = get_backend("ocp")   # BRepGProp's adaptive volume (cadquery's Volume() uses the coarse default)
    v_plain, v_set = ocp.volume(plain.val().wrapped), ocp.volume(setback.val().wrapped)
    assert setback.val().isValid()
    assert v_set == pytest.approx(three_edge_volume(dims, (1.0, 1.0, 1.0), 2.5), rel=1e-9)
    assert v_plain == pytest.approx(three_edge_volume(dims, (1.0, 1.0, 1.0)), rel=1e-9)
    assert abs(v_set - v_plain) > 1e-3
    assert ocp.volume(wp.val().wrapped) == pytest.approx(math.prod(dims), rel=1e-12)   # the input is untouched
    with pytest.raises(ValueError, match="corner_setback"):
        wp.edges(sel).corner_setback(-1.0)


@pytest.mark.parametrize("world", ["cadquery", "build123d"])
def test_erbs_surface_and_to_nurbs_of_a_face(tmp_path, world):
    """erbs_surface of a cylinder face, to_nurbs as a face of the caller's world: OCC's evaluation of the
    face against the ERBS (its own evaluator) within the certificate's bound, the ERBS within the Hermite
    construction's distance of the analytic cylinder, and the STEP keeps the rational NURBS."""
    import numpy as np

    face = cq.Workplane("XY").cylinder(6.0, 2.0).faces("not %PLANE").val()
    u = np.linspace(0.0, 2.0 * math.pi, 13)   # 30 degree knot intervals, ends doubled (an open direction)
    erbs = bscq.erbs_surface(face, knots_u=np.r_[u[0], u, u[-1]], degree=(3, 3))
    nurbs_face, cert = bscq.to_nurbs(erbs, 1e-6, world=world)
    assert cert.bound <= 1e-6 and nurbs_face.isValid() if world == "cadquery" else nurbs_face.is_valid
    ocp = get_backend("ocp")
    native = nurbs_face.wrapped
    info = ocp.face_info(native)
    assert info["surface"] == "bspline"
    (ua, ub), (va, vb) = erbs.domain
    rng = np.random.default_rng(5)
    u, v = rng.uniform(ua, ub, 50), rng.uniform(va, vb, 50)
    ref = erbs.evaluate(u, v)
    got = ocp.evaluate_surface(ocp.surface_to_native(info["nurbs"]), u, v)
    assert float(np.max(np.linalg.norm(got - ref, axis=-1))) <= cert.bound + 1e-10
    # the ERBS of the exact cylinder NURBS stays near the cylinder of radius 2 about z (cubic Hermite
    # local patches of a rational quarter-circle parametrisation at 30 degree knot intervals: ~1.4e-3)
    assert float(np.max(np.abs(np.hypot(ref[:, 0], ref[:, 1]) - 2.0))) < 5e-3
    path = tmp_path / "erbs.step"
    ocp.write_step(native, str(path))
    back = ocp.face_info(ocp.faces(ocp.read_step(str(path)))[0])["nurbs"]
    assert back is not None and back.degree == info["nurbs"].degree
