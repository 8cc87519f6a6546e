"""The rolling-ball blend feature and the max-radius query (freecad_blendspline.gui.blend) in headless FreeCAD.

Parts are built from FreeCAD's own primitives (Part::Box, Part::Cylinder, fused or cut); the references are
the analytic blends of those primitives, written down from their dimensions here (not from the kernel):

* plate (box, top at z = H) fused with a boss (cylinder of radius Rb, axis (cx, cy)): the concave edge
  between the plate top and the boss side is blended by the ball outside the material, centre at height
  H + r and distance Rb + r from the axis: the torus of centre (cx, cy, H + r), major radius Rb + r, minor
  radius r; the face is the quarter facing the edge (rho in [Rb, Rb + r], z in [H, H + r]).
* cup (cylinder of radius Ro minus a coaxial cylinder of radius Rc from z = B): the concave inner bottom edge
  is blended by a ball in the cavity, centre at height B + r and distance Rc - r from the axis.  The torus
  about the axis is a ring torus only while its major radius Rc - r exceeds its minor radius r, so the
  largest feasible radius is Rc / 2.
* a box edge (two planes, convex): the ball inside the box, its centre line at distance r from both faces;
  the ball can be as large as one likes (no limit without bounds).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import FreeCAD  # noqa: E402  (conftest puts FreeCAD's lib folder on sys.path)
import Part  # noqa: E402

from freecad_blendspline.gui import blend as B
from kernel.errors import BadInputError, UnsupportedError

H, CX, CY, RB = 5.0, 20.0, 20.0, 6.0     # plate top, boss axis, boss radius
RO, RC, BOTTOM = 12.0, 10.0, 2.0         # cup: outer radius, cavity radius, cavity bottom


@pytest.fixture
def doc():
    d = FreeCAD.newDocument("BlendSplineBlend")
    name = d.Name
    yield d
    if name in FreeCAD.listDocuments():
        FreeCAD.closeDocument(name)


def face_name(shape, pred) -> str:
    hits = [i for i, f in enumerate(shape.Faces) if pred(f)]
    assert len(hits) == 1, hits
    return f"Face{hits[0] + 1}"


def is_plane_at(z):
    return lambda f: type(f.Surface).__name__ == "Plane" and abs(f.CenterOfMass.z - z) < 1e-9 and \
        abs(abs(f.normalAt(0, 0).z) - 1) < 1e-12


def is_cylinder(radius):
    return lambda f: type(f.Surface).__name__ == "Cylinder" and abs(f.Surface.Radius - radius) < 1e-12


def plate_with_boss(doc):
    box = doc.addObject("Part::Box", "Plate")
    box.Length, box.Width, box.Height = 40.0, 40.0, H
    cyl = doc.addObject("Part::Cylinder", "Boss")
    cyl.Radius, cyl.Height = RB, 15.0
    cyl.Placement.Base = FreeCAD.Vector(CX, CY, 1.0)
    fuse = doc.addObject("Part::MultiFuse", "Fusion")
    fuse.Shapes = [box, cyl]
    doc.recompute()
    s = fuse.Shape
    return fuse, [(fuse, face_name(s, is_plane_at(H))), (fuse, face_name(s, is_cylinder(RB)))]


def cup(doc):
    outer = doc.addObject("Part::Cylinder", "Outer")
    outer.Radius, outer.Height = RO, 12.0
    inner = doc.addObject("Part::Cylinder", "Cavity")
    inner.Radius, inner.Height = RC, 12.0
    inner.Placement.Base = FreeCAD.Vector(0, 0, BOTTOM)
    cut = doc.addObject("Part::Cut", "Cup")
    cut.Base, cut.Tool = outer, inner
    doc.recompute()
    s = cut.Shape
    return cut, [(cut, face_name(s, is_plane_at(BOTTOM))), (cut, face_name(s, is_cylinder(RC)))]


def face_points(shape, n=9) -> np.ndarray:
    pts = []
    for f in shape.Faces:
        u0, u1, v0, v1 = f.ParameterRange
        pts += [tuple(f.valueAt(u, v)) for u in np.linspace(u0, u1, n) for v in np.linspace(v0, v1, n)]
    return np.array(pts)


def torus_check(shape, centre, major, minor) -> tuple[float, np.ndarray, np.ndarray]:
    """(largest distance of the shape's sampled points from the torus about the z axis through centre,
    rho, z relative to the centre)."""
    p = face_points(shape) - np.asarray(centre)
    rho = np.hypot(p[:, 0], p[:, 1])
    return float(np.max(np.abs(np.hypot(rho - major, p[:, 2]) - minor))), rho, p[:, 2]


def assert_up_to_date(*objs):
    for o in objs:
        assert "Invalid" not in o.State and "Touched" not in o.State, (o.Label, o.State, getattr(o, "Error", ""))


# ------------------------------------------------------------------------------------------ plate + boss


def test_plate_boss_torus_and_radius_change(doc):
    fuse, links = plate_with_boss(doc)
    rb = B.make_rolling_ball(links, Radius=2.0)
    doc.recompute()
    assert_up_to_date(fuse, rb)
    assert rb.Error == "" and rb.Configuration == "revolution" and rb.Exact and rb.ExactWhenPossible
    assert list(rb.FaceKinds) == ["torus"] and list(rb.BallSides) == [1, 1]
    assert rb.CertificateBound == 0.0 and rb.CertificateMeasured < 1e-10 and "exact torus" in rb.CertificateMethod
    assert rb.MaxRadius == -1.0 and rb.MaxRadiusInfo == "unlimited"  # the ball outside the boss: any radius
    assert len(rb.Poles) == 2 and rb.Shape.isValid() and len(rb.Shape.Faces) == 1
    for r in (2.0, 1.5):
        if r != 2.0:
            rb.Radius = r
            assert "Touched" in rb.State
            doc.recompute()
            assert_up_to_date(rb)
        err, rho, z = torus_check(rb.Shape, (CX, CY, H + r), RB + r, r)
        assert err < 1e-9, (r, err)
        # the quarter facing the edge: from the plate (z = H, rho = Rb + r) to the boss (rho = Rb, z = H + r)
        assert rho.min() == pytest.approx(RB, abs=1e-9) and rho.max() == pytest.approx(RB + r, abs=1e-9)
        assert z.min() == pytest.approx(-r, abs=1e-9) and z.max() == pytest.approx(0.0, abs=1e-9)
        # a full turn about the boss, its boundary circles are the contacts with the plate and the boss
        on_plate = on_boss = 0
        for e in rb.Shape.Edges:
            q = np.array([tuple(e.valueAt(t)) for t in np.linspace(*e.ParameterRange, 9)]) - (CX, CY, 0)
            rho_e = np.hypot(q[:, 0], q[:, 1])
            on_plate += bool(np.allclose(q[:, 2], H, atol=1e-9) and np.allclose(rho_e, RB + r, atol=1e-9))
            on_boss += bool(np.allclose(rho_e, RB, atol=1e-9) and np.allclose(q[:, 2], H + r, atol=1e-9))
        assert on_plate == 1 and on_boss == 1


def test_renumbered_faces_are_found_again(doc):
    fuse, links = plate_with_boss(doc)
    rb = B.make_rolling_ball(links, Radius=2.0)
    doc.recompute()
    before = B.face_links(rb)
    fuse.Shapes = [fuse.Shapes[1], fuse.Shapes[0]]  # the fused shape numbers its faces differently
    doc.recompute()
    after = B.face_links(rb)
    assert [s for _, s in after] != [s for _, s in before]
    assert_up_to_date(rb)
    s = fuse.Shape
    assert [s for _, s in after] == [face_name(s, is_plane_at(H)), face_name(s, is_cylinder(RB))]
    assert torus_check(rb.Shape, (CX, CY, H + 2.0), RB + 2.0, 2.0)[0] < 1e-9


def test_save_reopen_recompute(doc, tmp_path):
    fuse, links = plate_with_boss(doc)
    rb = B.make_rolling_ball(links, Radius=1.25)
    doc.recompute()
    area, pts, name = rb.Shape.Area, face_points(rb.Shape), rb.Name
    path = str(tmp_path / "blend.FCStd")
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)
    d2 = FreeCAD.openDocument(path)
    try:
        rb2 = d2.getObject(name)
        assert rb2.Proxy.Type == "BlendSpline::RollingBall"
        assert rb2.Shape.Area == pytest.approx(area, rel=1e-12)
        rb2.touch()
        d2.recompute()
        assert_up_to_date(rb2)
        assert rb2.Radius == 1.25 and rb2.Exact and rb2.Configuration == "revolution"
        assert rb2.Shape.Area == pytest.approx(area, rel=1e-12)
        assert np.max(np.abs(face_points(rb2.Shape) - pts)) < 1e-12
        rb2.Radius = 2.5  # still parametric after reopening
        d2.recompute()
        assert torus_check(rb2.Shape, (CX, CY, H + 2.5), RB + 2.5, 2.5)[0] < 1e-9
    finally:
        FreeCAD.closeDocument(d2.Name)


# ------------------------------------------------------------------------------------------ cup


def test_cup_radius_too_large_then_feasible(doc):
    part, links = cup(doc)
    rb = B.make_rolling_ball(links, Radius=6.0)
    doc.recompute()
    assert "Invalid" in rb.State
    m = re.search(r"largest feasible radius is ([0-9.eE+-]+)", rb.Error)
    assert m, rb.Error
    assert float(m.group(1)) == pytest.approx(RC / 2, rel=1e-9)
    assert rb.MaxRadius == pytest.approx(RC / 2, rel=1e-9)
    assert "Cup.Face" in rb.Error and "6" in rb.Error
    # the document and every other object stay valid
    assert_up_to_date(part, *[o for o in doc.Objects if o is not rb])
    assert part.Shape.isValid() and part.Shape.Volume == pytest.approx(
        math.pi * (RO ** 2 * 12 - RC ** 2 * 10), rel=1e-9)
    rb.Radius = 3.0
    doc.recompute()
    assert_up_to_date(rb)
    assert list(rb.BallSides) == [1, -1]  # in the cavity: inside the kernel cylinder, above the plane
    err, rho, z = torus_check(rb.Shape, (0, 0, BOTTOM + 3.0), RC - 3.0, 3.0)
    assert err < 1e-9
    assert rho.min() == pytest.approx(RC - 3.0, abs=1e-9) and rho.max() == pytest.approx(RC, abs=1e-9)
    assert z.min() == pytest.approx(-3.0, abs=1e-9) and z.max() == pytest.approx(0.0, abs=1e-9)
    assert rb.MaxRadius == pytest.approx(RC / 2, rel=1e-9) and rb.MaxRadiusInfo == "limit"
    assert rb.CertificateBound == 0.0 and rb.Exact
    # an explicit side: outside the kernel cylinder (in the cup's wall), above the plane
    rb.BallSide = "+1 +1"
    doc.recompute()
    assert_up_to_date(rb)
    assert list(rb.BallSides) == [1, 1]
    assert torus_check(rb.Shape, (0, 0, BOTTOM + 3.0), RC + 3.0, 3.0)[0] < 1e-9


def test_max_radius_of_cup_edge_and_faces(doc):
    part, links = cup(doc)
    lim, text = B.max_feasible_radius(links)
    assert lim == pytest.approx(RC / 2, rel=1e-9) and "largest feasible radius 5" in text
    edge = [f"Edge{i + 1}" for i, e in enumerate(part.Shape.Edges)
            if type(e.Curve).__name__ == "Circle" and abs(e.Curve.Radius - RC) < 1e-12
            and abs(e.Curve.Center.z - BOTTOM) < 1e-12]
    assert len(edge) == 1
    lim_e, text_e = B.max_feasible_radius([(part, edge[0])])
    assert lim_e == pytest.approx(RC / 2, rel=1e-9) and "concave" in text_e


# ------------------------------------------------------------------------------------------ box edge


def test_box_edge_unlimited_and_cylinder_blend(doc):
    box = doc.addObject("Part::Box", "Box")
    box.Length, box.Width, box.Height = 10.0, 8.0, 6.0
    doc.recompute()
    s = box.Shape
    # the edge along z through the origin, between the faces x = 0 and y = 0
    edge = [f"Edge{i + 1}" for i, e in enumerate(s.Edges)
            if max(abs(v.X) + abs(v.Y) for v in e.Vertexes) < 1e-12]
    assert len(edge) == 1
    lim, text = B.max_feasible_radius([(box, edge[0])])
    assert lim is None and "no radius limit" in text and "convex" in text
    faces = [f"Face{i + 1}" for i, f in enumerate(s.Faces)
             if type(f.Surface).__name__ == "Plane"
             and (abs(f.CenterOfMass.x) < 1e-12 or abs(f.CenterOfMass.y) < 1e-12)]
    assert len(faces) == 2
    r = 1.5
    rb = B.make_rolling_ball([(box, n) for n in faces], Radius=r)
    doc.recompute()
    assert_up_to_date(rb)
    assert rb.Configuration == "extrusion" and list(rb.FaceKinds) == ["cylinder"] and rb.Exact
    p = face_points(rb.Shape)
    # inside the box (a fillet of a convex edge): the axis is the line x = y = r, the face faces the edge
    assert np.max(np.abs(np.hypot(p[:, 0] - r, p[:, 1] - r) - r)) < 1e-9
    assert np.all(p[:, 0] <= r + 1e-9) and np.all(p[:, 1] <= r + 1e-9)
    assert np.all(p[:, :2] >= -1e-9)
    assert rb.MaxRadiusInfo == "unlimited"


# ------------------------------------------------------------------------------------------ bad input


def test_non_quadric_face_and_wrong_selection(doc):
    fuse, links = plate_with_boss(doc)
    spline = doc.addObject("Part::Feature", "Spline")
    spline.Shape = fuse.Shape.getElement(links[1][1]).toNurbs()
    doc.recompute()
    rb = B.make_rolling_ball([links[0], (spline, "Face1")], Radius=1.0)
    doc.recompute()
    assert "Invalid" in rb.State and "natural quadrics" in rb.Error and "BSplineSurface" in rb.Error
    assert_up_to_date(fuse)
    one = B.make_rolling_ball([links[0]], Radius=1.0)
    doc.recompute()
    assert "Invalid" in one.State and "exactly two faces" in one.Error
    with pytest.raises(UnsupportedError, match="natural quadrics"):
        B.max_feasible_radius([links[0], (spline, "Face1")])
    with pytest.raises(BadInputError, match="one edge between two faces, or two faces"):
        B.max_feasible_radius([links[0]])


def test_faces_of_two_objects_auto_is_outward(doc):
    """No shared edge (a plate and a separate cylinder crossing it): Auto puts the ball on the outward
    side of both faces, here above the plate and outside the cylinder: the same torus as the fused boss."""
    box = doc.addObject("Part::Box", "Plate")
    box.Length, box.Width, box.Height = 40.0, 40.0, H
    cyl = doc.addObject("Part::Cylinder", "Post")
    cyl.Radius, cyl.Height = RB, 15.0
    cyl.Placement.Base = FreeCAD.Vector(CX, CY, 1.0)
    doc.recompute()
    links = [(box, face_name(box.Shape, is_plane_at(H))), (cyl, face_name(cyl.Shape, is_cylinder(RB)))]
    rb = B.make_rolling_ball(links, Radius=2.5)
    doc.recompute()
    assert_up_to_date(rb)
    assert rb.Configuration == "revolution" and rb.Exact
    err, rho, z = torus_check(rb.Shape, (CX, CY, H + 2.5), RB + 2.5, 2.5)
    assert err < 1e-9 and rho.min() == pytest.approx(RB, abs=1e-9) and z.max() == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("name", ["BlendSplineRollingBall.svg", "BlendSplineMaxRadius.svg"])
def test_blend_icons_are_real_svg(name):
    import xml.etree.ElementTree as ET

    from freecad_blendspline import gui

    root = ET.parse(gui.icon(name)).getroot()
    svg = "{http://www.w3.org/2000/svg}"
    assert root.tag == svg + "svg" and root.get("viewBox") == "0 0 64 64"
    assert len([e for e in root.iter() if e.tag[len(svg):] in {"path", "circle", "rect", "polyline", "line"}]) >= 3
    assert {"BlendSpline_RollingBall", "BlendSpline_MaxRadius"} <= set(gui.TOOLBAR_COMMANDS) & set(gui.MENU_COMMANDS)
    assert "blend" in gui.COMMAND_MODULES
    assert B.ViewProviderRollingBall.ICONS["RollingBall"] == "BlendSplineRollingBall.svg"
