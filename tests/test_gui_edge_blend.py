"""The rolling-ball blend of edges of a solid (freecad_blendspline.gui.edge_blend) in headless FreeCAD 0.20.

Parts are FreeCAD's own primitives (Part::Box, Part::Cylinder, Part::MultiFuse); the references are the
analytic volumes of the blended parts, written down here from the dimensions (not from the code):

* a box a x b x c with one convex edge of length L blended with radius r loses the material between the
  edge and the quarter cylinder: V = abc - (1 - pi/4) r^2 L;
* a concave circular edge of radius R (a boss of radius R on a plate) blended with radius r gains the
  spandrel of area A = (1 - pi/4) r^2 revolved about the boss axis; the spandrel's centroid lies
  xbar = r (10 - 3 pi) / (12 - 3 pi) from the edge along either face (square minus quarter disc), so by
  Pappus dV = 2 pi (R + xbar) A; a convex circular rim loses 2 pi (R - xbar) A.

OCC's own measurement (``Shape.Volume``, BRepGProp) of the result is compared with these.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess

import pytest

import FreeCAD  # noqa: E402  (conftest puts FreeCAD's lib folder on sys.path)
import Part  # noqa: E402

from freecad_blendspline.gui import edge_blend as E
from freecad_blendspline.gui import references as R

A, B, C = 10.0, 8.0, 6.0                   # box: x, y, z
PL, PW, PH = 40.0, 40.0, 5.0               # plate
RB, BOSS_Z0, BOSS_H = 6.0, 1.0, 15.0        # boss: radius, bottom, height (top at 16)
CX = CY = 20.0


def spandrel(r: float) -> tuple[float, float]:
    """(area, centroid offset from the edge) of the square r x r minus the quarter disc of radius r."""
    return (1 - math.pi / 4) * r * r, r * (10 - 3 * math.pi) / (12 - 3 * math.pi)


def box_edge_volume(a, b, c, r, length):
    return a * b * c - (1 - math.pi / 4) * r * r * length


@pytest.fixture
def doc():
    d = FreeCAD.newDocument("BlendSplineEdgeBlend")
    name = d.Name
    yield d
    if name in FreeCAD.listDocuments():
        FreeCAD.closeDocument(name)


def edge_name(shape, pred) -> str:
    hits = [f"Edge{i + 1}" for i, e in enumerate(shape.Edges) if pred(e)]
    assert len(hits) == 1, hits
    return hits[0]


def is_vertical_line_at(x, y):
    return lambda e: type(e.Curve).__name__ == "Line" and all(
        abs(v.X - x) < 1e-9 and abs(v.Y - y) < 1e-9 for v in e.Vertexes)


def is_circle_at(z, radius=RB):
    return lambda e: type(e.Curve).__name__ == "Circle" and abs(e.Curve.Radius - radius) < 1e-9 and \
        abs(e.Curve.Center.z - z) < 1e-9


def box(doc, a=A, b=B, c=C):
    bx = doc.addObject("Part::Box", "Box")
    bx.Length, bx.Width, bx.Height = a, b, c
    doc.recompute()
    return bx


def plate_with_boss(doc):
    plate = doc.addObject("Part::Box", "Plate")
    plate.Length, plate.Width, plate.Height = PL, PW, PH
    boss = doc.addObject("Part::Cylinder", "Boss")
    boss.Radius, boss.Height = RB, BOSS_H
    boss.Placement.Base = FreeCAD.Vector(CX, CY, BOSS_Z0)
    fuse = doc.addObject("Part::MultiFuse", "Fusion")
    fuse.Shapes = [plate, boss]
    doc.recompute()
    return fuse, plate, boss


def fused_volume(pl=PL, boss_top=BOSS_Z0 + BOSS_H):
    return pl * PW * PH + math.pi * RB * RB * (boss_top - PH)


def assert_ok(*objs):
    for o in objs:
        assert "Invalid" not in o.State and "Touched" not in o.State, (o.Label, o.State, getattr(o, "Error", ""))


def blend_cylinders(shape):
    return [f.Surface for f in shape.Faces if type(f.Surface).__name__ == "Cylinder"]


# ------------------------------------------------------------------------------------------ box


def test_box_edge_radius_change_save_reopen(doc, tmp_path):
    bx = box(doc)
    edge = edge_name(bx.Shape, is_vertical_line_at(0, 0))   # between the faces x = 0 and y = 0, length C
    blend = E.make_edge_blend(bx, [edge], Radius=2.0)
    doc.recompute()
    assert_ok(bx, blend)
    assert E.EdgeBlendFeature.TYPE == blend.Proxy.Type
    assert blend.Valid and blend.Error == "" and list(blend.EdgeKinds) == ["exact cylinder"]
    assert list(blend.FallbackEdges) == [] and blend.LargestFeasibleRadius == -1.0
    assert list(blend.EdgeReferences) == [f"{edge}: recorded"]
    for r in (2.0, 3.5):
        if r != 2.0:
            blend.Radius = r
            doc.recompute()
            assert_ok(blend)
        ref = box_edge_volume(A, B, C, r, C)
        assert blend.Shape.isValid() and len(blend.Shape.Solids) == 1
        assert blend.Shape.Volume == pytest.approx(ref, rel=1e-12)
        assert blend.Volume == pytest.approx(ref, rel=1e-12)
        (cyl,) = blend_cylinders(blend.Shape)    # the fillet: axis x = y = r along z
        assert cyl.Radius == pytest.approx(r, rel=1e-14)
        assert abs(cyl.Center.x - r) < 1e-12 and abs(cyl.Center.y - r) < 1e-12
        assert abs(abs(cyl.Axis.z) - 1) < 1e-14
        assert blend.MaxTolerance <= 1e-6
    assert bx.Shape.Volume == pytest.approx(A * B * C, rel=1e-14)  # the base is not touched

    volume, area, nfaces, name = blend.Shape.Volume, blend.Shape.Area, len(blend.Shape.Faces), blend.Name
    path = str(tmp_path / "edge_blend.FCStd")
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)
    d2 = FreeCAD.openDocument(path)
    try:
        b2 = d2.getObject(name)
        assert b2.Proxy.Type == "BlendSpline::EdgeBlend" and b2.Base.Name == "Box"
        assert b2.Shape.Volume == pytest.approx(volume, rel=1e-12)
        b2.touch()
        d2.recompute()
        assert_ok(b2)
        assert list(b2.EdgeReferences) == [f"{edge}: same"]
        assert b2.Shape.Volume == pytest.approx(volume, rel=1e-12) and b2.Shape.Area == pytest.approx(area, rel=1e-12)
        assert len(b2.Shape.Faces) == nfaces and b2.Shape.isValid()
        b2.Radius = 1.0   # still parametric after reopening
        d2.recompute()
        assert b2.Shape.Volume == pytest.approx(box_edge_volume(A, B, C, 1.0, C), rel=1e-12)
    finally:
        FreeCAD.closeDocument(d2.Name)


def test_base_moved_and_resized(doc):
    """A new Placement moves the blend with the base; a new Length moves the edge at x = Length (same name:
    Part::Box keeps its numbering) and the blend follows it."""
    bx = box(doc)
    edge = edge_name(bx.Shape, is_vertical_line_at(A, 0))
    blend = E.make_edge_blend(bx, [edge], Radius=1.5)
    doc.recompute()
    bx.Placement = FreeCAD.Placement(FreeCAD.Vector(5, -3, 2), FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), 30))
    bx.Length = 14.0
    doc.recompute()
    assert_ok(blend)
    assert list(blend.Edges) == [edge] and list(blend.EdgeReferences) == [f"{edge}: moved"]
    assert blend.Shape.Volume == pytest.approx(box_edge_volume(14.0, B, C, 1.5, C), rel=1e-12)
    (face,) = [f for f in blend.Shape.Faces if type(f.Surface).__name__ == "Cylinder"]
    u0, u1, v0, v1 = face.ParameterRange
    for u in (u0, 0.5 * (u0 + u1), u1):   # in the box's frame, on the circle about x = 14 - r, y = r
        p = bx.Placement.inverse().multVec(face.valueAt(u, 0.5 * (v0 + v1)))
        assert math.hypot(p.x - (14.0 - 1.5), p.y - 1.5) == pytest.approx(1.5, abs=1e-9)
        assert 14.0 - 1.5 - 1e-9 <= p.x and p.y <= 1.5 + 1e-9
    assert blend.Placement.Base == bx.Placement.Base


def test_too_large_radius_reports_the_limit_and_keeps_the_document(doc):
    bx = box(doc)
    other = doc.addObject("Part::Cylinder", "Other")
    doc.recompute()
    edge = edge_name(bx.Shape, is_vertical_line_at(0, 0))
    blend = E.make_edge_blend(bx, [edge], Radius=2.0)
    doc.recompute()
    good = blend.Shape.copy()
    blend.Radius = 9.0   # the contacts run off the faces beyond r = B = 8 (the narrower face, y in [0, 8])
    doc.recompute()
    assert "Invalid" in blend.State and not blend.Valid
    assert blend.LargestFeasibleRadius == pytest.approx(B, rel=1e-6)
    m = re.search(r"largest feasible radius is ([0-9.eE+-]+)", blend.Error)
    assert m and float(m.group(1)) == pytest.approx(B, rel=1e-6), blend.Error
    assert f"Box.{edge}," in blend.Error and "radius 9" in blend.Error
    # every other object is up to date and unchanged; the blend keeps its last good shape
    assert_ok(bx, other)
    assert bx.Shape.Volume == pytest.approx(A * B * C, rel=1e-14) and other.Shape.isValid()
    assert blend.Shape.isSame(good) or abs(blend.Shape.Volume - good.Volume) < 1e-12
    blend.Radius = 7.5
    doc.recompute()
    assert_ok(blend)
    assert blend.Valid and blend.LargestFeasibleRadius == -1.0 and blend.Error == ""
    assert blend.Shape.Volume == pytest.approx(box_edge_volume(A, B, C, 7.5, C), rel=1e-12)


def test_exact_off_gives_occs_fillet_and_the_fallback(doc):
    bx = box(doc)
    z_edge = edge_name(bx.Shape, is_vertical_line_at(0, 0))
    top_edge = edge_name(bx.Shape, lambda e: type(e.Curve).__name__ == "Line" and
                         all(abs(v.X) < 1e-9 and abs(v.Z - C) < 1e-9 for v in e.Vertexes))  # along y at x=0, z=C
    blend = E.make_edge_blend(bx, [z_edge], Radius=2.0, ExactWhenPossible=False)
    doc.recompute()
    assert_ok(blend)
    assert list(blend.EdgeKinds) == ["occ fillet"] and list(blend.FallbackEdges) == [z_edge]
    assert blend.Shape.Volume == pytest.approx(box_edge_volume(A, B, C, 2.0, C), rel=1e-7)
    # two edges meeting at (0, 0, C) with unequal radii: not built exactly (yet); Fallback none says so
    blend.ExactWhenPossible = True
    blend.Edges = [z_edge, top_edge]
    blend.EdgeRadii = [1.0, 2.0]
    doc.recompute()
    assert "Invalid" in blend.State
    assert "unequal radii" in blend.Error and "Fallback to occ" in blend.Error
    assert f"Box.{z_edge}," in blend.Error and f"Box.{top_edge}," in blend.Error
    blend.Fallback = "occ"
    doc.recompute()
    assert_ok(blend)
    assert list(blend.EdgeKinds) == ["occ fallback"] * 2 and list(blend.FallbackEdges) == [z_edge, top_edge]
    assert blend.Valid and blend.Shape.isValid()
    # the two fillets each remove (1 - pi/4) r^2 L; where they meet near the vertex the difference is
    # within a cube of the larger radius
    approx = A * B * C - (1 - math.pi / 4) * (1.0 * C + 4.0 * B)
    assert abs(blend.Shape.Volume - approx) < 2.0 ** 3
    assert blend.Shape.Volume == pytest.approx(blend.Volume, rel=1e-12)


# ------------------------------------------------------------------------------------------ plate + boss


def test_plate_boss_torus_and_per_edge_radii(doc):
    fuse, plate, boss = plate_with_boss(doc)
    s = fuse.Shape
    foot = edge_name(s, is_circle_at(PH))
    corner = edge_name(s, is_vertical_line_at(PL, 0))
    blend = E.make_edge_blend(fuse, [foot, corner], Radius=2.0, EdgeRadii=[0.0, 3.0])  # 0: Radius
    doc.recompute()
    assert_ok(blend)
    assert list(blend.EdgeKinds) == ["exact torus", "exact cylinder"]
    area, xbar = spandrel(2.0)
    ref = fused_volume() + 2 * math.pi * (RB + xbar) * area - (1 - math.pi / 4) * 9.0 * PH
    assert blend.Shape.Volume == pytest.approx(ref, rel=1e-12)
    tori = [f.Surface for f in blend.Shape.Faces if type(f.Surface).__name__ == "Toroid"]
    assert len(tori) == 1 and tori[0].MajorRadius == pytest.approx(RB + 2.0, rel=1e-14)
    assert tori[0].MinorRadius == pytest.approx(2.0, rel=1e-14)
    assert abs(tori[0].Center.z - (PH + 2.0)) < 1e-12

    # the fused shape renumbers its edges when its inputs swap; the plate grows, so the corner also moves
    fuse.Shapes = [boss, plate]
    plate.Length = 50.0
    doc.recompute()
    assert_ok(fuse, blend)
    s = fuse.Shape
    now_foot, now_corner = edge_name(s, is_circle_at(PH)), edge_name(s, is_vertical_line_at(50.0, 0))
    assert (now_foot, now_corner) != (foot, corner)
    assert list(blend.Edges) == [now_foot, now_corner]
    how = list(blend.EdgeReferences)
    assert how[0].startswith(f"{now_foot}: renumbered") and how[1].startswith(f"{now_corner}: moved")
    ref = fused_volume(pl=50.0) + 2 * math.pi * (RB + xbar) * area - (1 - math.pi / 4) * 9.0 * PH
    assert blend.Shape.Volume == pytest.approx(ref, rel=1e-12)


def test_convexity_tells_the_rims_apart_and_a_lost_edge_is_reported(doc):
    """The boss's top rim and foot are both circles of radius 6 about z between a plane (normal +z) and the
    cylinder: when the boss grows, the top rim (convex) is found again and not the foot (concave).  When the
    boss sinks into the plate the rim is gone: the recompute fails naming it, and recovers when it is back."""
    fuse, plate, boss = plate_with_boss(doc)
    rim = edge_name(fuse.Shape, is_circle_at(BOSS_Z0 + BOSS_H))
    blend = E.make_edge_blend(fuse, [rim], Radius=1.0)
    doc.recompute()
    area, xbar = spandrel(1.0)
    assert blend.Shape.Volume == pytest.approx(fused_volume() - 2 * math.pi * (RB - xbar) * area, rel=1e-12)
    # without convexity the two rims would be alike
    s = R.local_shape(fuse)
    sig_rim = R.solid_edge_signature(s, int(rim[4:]) - 1)
    sig_foot = R.solid_edge_signature(s, int(edge_name(s, is_circle_at(PH))[4:]) - 1)
    assert R.contexts_match(sig_rim["context"], sig_foot["context"], check_convexity=False)
    assert sig_rim["context"]["convex"] is True and sig_foot["context"]["convex"] is False
    boss.Height = 20.0   # top rim from z = 16 to z = 21
    doc.recompute()
    assert_ok(blend)
    assert list(blend.EdgeKinds) == ["exact torus"] and list(blend.EdgeReferences) == [f"{rim}: moved"]
    assert fuse.Shape.getElement(blend.Edges[0]).Curve.Center.z == pytest.approx(21.0, abs=1e-12)
    assert blend.Shape.Volume == pytest.approx(fused_volume(boss_top=21.0) - 2 * math.pi * (RB - xbar) * area,
                                               rel=1e-12)
    boss.Height = 3.0    # the boss ends inside the plate: no rim any more
    doc.recompute()
    assert "Invalid" in blend.State and not blend.Valid
    assert "cannot be found" in blend.Error and "select the edge again" in blend.Error
    assert_ok(fuse, plate, boss)
    assert fuse.Shape.isValid() and fuse.Shape.Volume == pytest.approx(PL * PW * PH, rel=1e-12)
    boss.Height = 20.0
    doc.recompute()
    assert_ok(blend)
    assert fuse.Shape.getElement(blend.Edges[0]).Curve.Center.z == pytest.approx(21.0, abs=1e-12)


def test_two_like_edges_nearest_place_or_ambiguous(doc):
    """Two bosses have rims alike in every respect but place: the one nearer the chosen rim's old place (in
    the plate's bounding box) is taken when the rims move; a rim midway between two is not guessed."""
    fuse, plate, boss = plate_with_boss(doc)
    rim = edge_name(fuse.Shape, is_circle_at(BOSS_Z0 + BOSS_H))   # the one boss, at x = 20
    blend = E.make_edge_blend(fuse, [rim], Radius=1.0)
    doc.recompute()
    assert_ok(blend)
    boss.Placement.Base = FreeCAD.Vector(10, CY, BOSS_Z0)
    boss2 = doc.addObject("Part::Cylinder", "Boss2")
    boss2.Radius, boss2.Height = RB, 18.0
    boss2.Placement.Base = FreeCAD.Vector(30, CY, BOSS_Z0)
    boss.Height = 18.0
    fuse.Shapes = [plate, boss, boss2]
    doc.recompute()
    assert "Invalid" in blend.State and "cannot be told apart: 2 edges of Fusion" in blend.Error, blend.Error
    assert_ok(fuse)
    # choosing again, even under the old name, records the edge anew
    again = edge_name(fuse.Shape, lambda e: is_circle_at(19.0)(e) and abs(e.Curve.Center.x - 10) < 1e-9)
    blend.Edges = [again]
    doc.recompute()
    assert list(blend.EdgeReferences) == [f"{again}: recorded"]
    assert_ok(blend)
    boss.Height = boss2.Height = 20.0   # both rims move up; the chosen one (x = 10) is the nearer by far
    doc.recompute()
    assert_ok(blend)
    e = fuse.Shape.getElement(blend.Edges[0])
    assert (e.Curve.Center.x, e.Curve.Center.z) == pytest.approx((10.0, 21.0), abs=1e-12)
    assert list(blend.EdgeReferences)[0].split(":")[1].split()[0] == "moved"
    # the chosen boss gone and the other grown: the one rim alike is half the plate away, not taken for it
    fuse.Shapes = [plate, boss2]
    boss2.Height = 22.0
    doc.recompute()
    assert "Invalid" in blend.State and "cannot be found: the nearest edge of Fusion" in blend.Error, blend.Error
    assert "0.5 of the part's size away" in blend.Error


# ------------------------------------------------------------------------------------------ input and undo


def test_bad_input_is_named(doc):
    bx = box(doc)
    edge = edge_name(bx.Shape, is_vertical_line_at(0, 0))
    blend = E.make_edge_blend(bx, [edge, "Edge99"], Radius=1.0)
    doc.recompute()
    assert "Invalid" in blend.State and "Box has no Edge99 (it has 12 edges)" in blend.Error
    blend.Edges = [edge]
    blend.EdgeRadii = [1.0, 2.0]
    doc.recompute()
    assert "EdgeRadii has 2 values for 1 edges" in blend.Error
    blend.EdgeRadii = [-1.0]
    doc.recompute()
    assert "EdgeRadii[0] is -1" in blend.Error
    blend.EdgeRadii = []
    blend.Tolerance = 0.0
    doc.recompute()
    assert "Tolerance must be > 0" in blend.Error
    blend.Tolerance = 1e-6
    two = doc.addObject("Part::Feature", "TwoBoxes")
    two.Shape = Part.makeCompound([Part.makeBox(1, 1, 1), Part.makeBox(1, 1, 1, FreeCAD.Vector(3, 0, 0))])
    blend.Base = two
    blend.Edges = ["Edge1"]
    doc.recompute()
    assert "TwoBoxes must be one solid, it has 2" in blend.Error
    assert_ok(bx)


def test_undo_removes_the_blend(doc):
    doc.UndoMode = 1
    bx = box(doc)
    names = sorted(o.Name for o in doc.Objects)
    doc.openTransaction("Rolling-ball blend")
    blend = E.make_edge_blend(bx, [edge_name(bx.Shape, is_vertical_line_at(0, 0))], Radius=1.0)
    doc.recompute()
    doc.commitTransaction()
    assert blend.Valid
    doc.undo()
    doc.recompute()
    assert sorted(o.Name for o in doc.Objects) == names
    assert_ok(bx)


def test_edge_blend_icon_is_real_svg():
    import xml.etree.ElementTree as ET

    from freecad_blendspline import gui

    name = E.ViewProviderEdgeBlend.ICONS["EdgeBlend"]
    root = ET.parse(gui.icon(name)).getroot()
    svg = "{http://www.w3.org/2000/svg}"
    assert name == "BlendSplineEdgeBlend.svg"
    assert root.tag == svg + "svg" and root.get("viewBox") == "0 0 64 64"
    assert len([e for e in root.iter() if e.tag[len(svg):] in {"path", "circle", "rect"}]) >= 3


# ------------------------------------------------------------------------------------------ a fresh FreeCAD

REOPEN = r'''
import json, sys
import FreeCAD
doc = FreeCAD.openDocument(sys.argv[-2])
b = doc.getObject("EdgeBlend")
out = {"proxy": getattr(b.Proxy, "Type", None), "kept": b.Shape.Volume}
b.touch()
doc.recompute()
out.update(state=b.State, volume=b.Shape.Volume, valid=b.Shape.isValid(), refs=list(b.EdgeReferences))
open(sys.argv[-1], "w").write(json.dumps(out))
'''


def test_reopen_in_a_fresh_freecad_with_the_addon_installed(doc, tmp_path, repo_root):
    """A new FreeCAD process (freecadcmd) with this checkout as a user Mod folder opens the saved blend,
    restores its proxy (FreeCAD imports proxy modules on restore only from Mod folders) and recomputes it."""
    freecadcmd = shutil.which("freecadcmd") or "/usr/lib/freecad/bin/freecadcmd-python3"
    assert os.path.exists(freecadcmd), "freecadcmd not found (Debian package freecad-python3)"
    fuse, plate, boss = plate_with_boss(doc)
    foot = edge_name(fuse.Shape, is_circle_at(PH))
    E.make_edge_blend(fuse, [foot], Radius=2.5)
    doc.recompute()
    path = tmp_path / "boss.FCStd"
    doc.saveAs(str(path))
    home = tmp_path / "home"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "XDG_"))}
    env.update(HOME=str(home), XDG_DATA_HOME=str(home / ".local/share"), XDG_CONFIG_HOME=str(home / ".config"))
    mod = home / ".local/share/FreeCAD/Mod"
    mod.mkdir(parents=True)
    (mod / "freecad-blendspline").symlink_to(repo_root, target_is_directory=True)
    script, result = tmp_path / "reopen.py", tmp_path / "reopen.json"
    script.write_text(REOPEN)
    run = subprocess.run([freecadcmd, str(script), str(path), str(result)], env=env, cwd=str(tmp_path),
                         capture_output=True, text=True, timeout=120)
    assert result.exists(), (run.returncode, run.stdout[-3000:], run.stderr[-3000:])
    out = json.loads(result.read_text())
    area, xbar = spandrel(2.5)
    ref = fused_volume() + 2 * math.pi * (RB + xbar) * area
    assert out["proxy"] == "BlendSpline::EdgeBlend", (out, run.stdout[-3000:])
    assert out["state"] == ["Up-to-date"] and out["valid"] and out["refs"] == [f"{foot}: same"]
    assert out["kept"] == pytest.approx(ref, rel=1e-12) and out["volume"] == pytest.approx(ref, rel=1e-12)
