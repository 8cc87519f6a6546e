"""The parametric BlendSpline features (freecad_blendspline.gui.features) in headless FreeCAD 0.20.

Each test builds a part with FreeCAD's own primitives (Part::Cylinder, Part::Box, Part::Compound), adds the
features, recomputes, and compares the result with an independent reference: the primitive's own geometry
evaluated by OCC (the Hermite data of an ERBS are the edge's/face's derivatives at the knots, so the NURBS
must reproduce them there within its certificate), OCC's evaluation of the result shape, and the ERBS
evaluated by the kernel from the JSON the feature stored.  Then a property is changed (the shape must change
the expected way), the document is saved, closed, reopened and recomputed (the shapes must be the same).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import FreeCAD  # noqa: E402  (conftest puts FreeCAD's lib folder on sys.path)
import Part  # noqa: E402

from freecad_blendspline.gui import features as F

R, H = 5.0, 10.0


@pytest.fixture
def doc():
    d = FreeCAD.newDocument("BlendSplineFeatures")
    name = d.Name
    yield d
    if name in FreeCAD.listDocuments():  # a test may close it (save / reopen)
        FreeCAD.closeDocument(name)


def cylinder(doc, name="Cyl", radius=R, height=H):
    c = doc.addObject("Part::Cylinder", name)
    c.Radius, c.Height = radius, height
    doc.recompute()
    return c


def element_name(shape, kind, pred) -> str:
    els = shape.Edges if kind == "Edge" else shape.Faces
    hits = [i for i, e in enumerate(els) if pred(e)]
    assert len(hits) == 1, hits
    return f"{kind}{hits[0] + 1}"


def bottom_circle(shape) -> str:
    return element_name(shape, "Edge", lambda e: isinstance(e.Curve, Part.Circle) and abs(e.Curve.Center.z) < 1e-9)


def lateral_face(shape) -> str:
    return element_name(shape, "Face", lambda f: isinstance(f.Surface, Part.Cylinder))


def edge_points(edge, n=200) -> np.ndarray:
    a, b = edge.ParameterRange
    return np.array([tuple(edge.valueAt(t)) for t in np.linspace(a, b, n)])


def face_points(face, n=15) -> np.ndarray:
    u0, u1, v0, v1 = face.ParameterRange
    return np.array([tuple(face.valueAt(u, v)) for u in np.linspace(u0, u1, n) for v in np.linspace(v0, v1, n)])


def circle_deviation(pts: np.ndarray, radius=R, z=0.0) -> float:
    """Largest distance of points from the circle of the cylinder (axis z, centre at the origin)."""
    rho = np.hypot(pts[:, 0], pts[:, 1])
    return float(np.max(np.hypot(rho - radius, pts[:, 2] - z)))


def assert_ok(*objs):
    for o in objs:
        assert o.State == ["Up-to-date"] or o.State == [], (o.Label, o.State, getattr(o, "Error", ""))


# ------------------------------------------------------------------------------------------ ERBS curve


def test_erbs_curve_of_a_circle_edge(doc):
    cyl = cylinder(doc)
    circle = bottom_circle(cyl.Shape)
    c = F.make_erbs_curve((cyl, circle), NumberOfKnots=8, LocalDegree=3, Tolerance=1e-6)
    doc.recompute()
    assert_ok(c)
    assert F.feature_kind(c) == "ErbsCurve"
    (edge,) = c.Shape.Edges
    assert c.Shape.isValid() and isinstance(edge.Curve, Part.BSplineCurve) and edge.isClosed()
    assert c.CertificateBound <= 1e-6 and c.CertificateMeasured <= 1e-6 and not c.CertificateExact
    assert c.Poles == [edge.Curve.NbPoles] and c.Degree == [edge.Curve.Degree]

    # the ERBS has the circle's Hermite data at its knots, and the NURBS is the ERBS within the bound
    ref = cyl.Shape.getElement(circle)
    for t in np.linspace(0.0, 2 * math.pi, 9)[:-1]:
        assert (edge.valueAt(t) - ref.valueAt(t)).Length <= c.CertificateBound + 1e-9
        assert (edge.derivative1At(t) - ref.derivative1At(t)).Length <= 1e-6 * R
    coarse = circle_deviation(edge_points(edge))
    assert 1e-5 < coarse < 0.01 * R  # an approximation of the circle, not the circle itself

    # more knots: closer to the circle (Hermite interpolation error ~ h^(degree+1))
    c.NumberOfKnots = 16
    doc.recompute()
    assert_ok(c)
    fine = circle_deviation(edge_points(c.Shape.Edges[0]))
    assert fine < coarse / 4

    # ERB parameters: another slope is still certified; an invalid balance fails with the kernel's reason
    c.ErbGamma = 2.0
    doc.recompute()
    assert_ok(c)
    assert json.loads(c.ErbsJson)["bfunction"] == {"kind": "erb", "gamma": 2.0, "mu": 0.5, "alpha": 1.0, "beta": 1.0}
    assert c.CertificateBound <= 1e-6
    c.ErbMu = 0.0
    doc.recompute()
    assert "Invalid" in c.State and "mu must lie in the open interval (0, 1)" in c.Error
    c.ErbMu = 0.5

    # Convert to NURBS of a curve feature: an edge at the converter's tolerance
    conv = F.make_convert_to_nurbs(c, Tolerance=1e-4)
    doc.recompute()
    assert_ok(c, conv)
    assert conv.Shape.ShapeType == "Edge" and conv.CertificateBound <= 1e-4 and conv.Poles[0] < c.Poles[0]

    # the Beta B-function converts exactly
    c.BFunction, c.BOrder = "Beta", 2
    doc.recompute()
    assert_ok(c)
    assert c.CertificateExact and c.CertificateBound == 0.0
    assert json.loads(c.ErbsJson)["bfunction"] == {"kind": "beta", "order": 2}


def test_erbs_curve_from_points(doc):
    theta = np.linspace(0.0, math.pi, 13)
    pts = np.stack([R * np.cos(theta), R * np.sin(theta), 0.3 * theta], axis=1)  # a helix arc
    c = F.make_erbs_curve(points=[tuple(p) for p in pts], doc=doc, LocalDegree=3, Tolerance=1e-6)
    doc.recompute()
    assert_ok(c)
    edge = c.Shape.Edges[0]
    assert c.Shape.isValid() and not edge.isClosed()
    verts = [Part.Vertex(FreeCAD.Vector(*p)) for p in pts]
    dist = [edge.distToShape(v)[0] for v in verts]
    assert max(dist) < 1e-3 * R, dist  # the Hermite data come from local fits through the points
    assert (edge.valueAt(edge.FirstParameter) - FreeCAD.Vector(*pts[0])).Length < 1e-3 * R
    length = edge.Length
    helix = math.pi * math.hypot(R, 0.3)
    assert abs(length - helix) < 1e-3 * helix


# ------------------------------------------------------------------------------------------ ERBS surface


def test_erbs_surface_of_a_cylinder_face(doc):
    cyl = cylinder(doc)
    lateral = lateral_face(cyl.Shape)
    s = F.make_erbs_surface((cyl, lateral), KnotsU=4, KnotsV=2, LocalDegreeU=3, LocalDegreeV=1, Tolerance=1e-3)
    doc.recompute()
    assert_ok(s)
    (face,) = s.Shape.Faces
    assert s.Shape.isValid() and isinstance(face.Surface, Part.BSplineSurface)
    assert s.CertificateBound <= 1e-3 and s.CertificateMeasured <= 1e-3
    assert s.Poles == [face.Surface.NbUPoles, face.Surface.NbVPoles]
    assert s.Degree == [face.Surface.UDegree, face.Surface.VDegree]
    ref = cyl.Shape.getElement(lateral)
    u0, u1, v0, v1 = ref.ParameterRange
    for u in np.linspace(u0, u1, 5)[:-1]:
        for v in (v0, v1):
            assert (face.Surface.value(u, v) - ref.Surface.value(u, v)).Length <= s.CertificateBound + 1e-9
    pts = face_points(face)
    coarse = float(np.max(np.abs(np.hypot(pts[:, 0], pts[:, 1]) - R)))
    assert 1e-4 < coarse < 0.02 * R
    assert np.all((pts[:, 2] > -1e-6) & (pts[:, 2] < H + 1e-6))

    # the NURBS is the ERBS (kernel evaluation of the stored JSON) within the certificate
    from kernel.erbs import erbs_from_json
    erbs = erbs_from_json(json.loads(s.ErbsJson))
    rng = np.random.default_rng(8)
    uv = rng.uniform([u0, v0], [u1, v1], size=(40, 2))
    nurbs = np.array([tuple(face.Surface.value(u, v)) for u, v in uv])
    assert np.max(np.linalg.norm(erbs.evaluate(uv[:, 0], uv[:, 1]) - nurbs, axis=1)) <= s.CertificateBound + 1e-9

    # more knots in u, exact Beta blending: closer to the cylinder, exact certificate
    s.KnotsU, s.BFunction, s.BOrder = 8, "Beta", 1
    doc.recompute()
    assert_ok(s)
    assert s.CertificateExact
    pts = face_points(s.Shape.Faces[0])
    assert float(np.max(np.abs(np.hypot(pts[:, 0], pts[:, 1]) - R))) < coarse / 4


def test_erbs_surface_from_a_point_grid(doc):
    xs, ys = np.linspace(0, 4, 5), np.linspace(0, 2, 4)
    grid = [(x, y, 0.1 * x * x + 0.2 * y) for x in xs for y in ys]
    s = F.make_erbs_surface(points=grid, columns=len(ys), doc=doc, KnotsU=3, KnotsV=2, LocalDegreeU=3,
                            LocalDegreeV=2, BFunction="Beta", BOrder=1)
    doc.recompute()
    assert_ok(s)
    face = s.Shape.Faces[0]
    assert s.Shape.isValid() and s.CertificateExact
    dist = [face.distToShape(Part.Vertex(FreeCAD.Vector(*p)))[0] for p in grid]
    assert max(dist) < 0.02, dist
    s.GridColumns = 3  # 20 points are no grid of rows of 3: a clear failure
    doc.recompute()
    assert "Invalid" in s.State and "grid" in s.Error


# ------------------------------------------------------------------------------------------ Convert


def test_convert_faces_of_primitives(doc):
    cyl = cylinder(doc)
    box = doc.addObject("Part::Box", "Box")
    box.Placement.Base = FreeCAD.Vector(20, 0, 0)
    doc.recompute()
    lateral = lateral_face(cyl.Shape)
    top = element_name(cyl.Shape, "Face", lambda f: isinstance(f.Surface, Part.Plane) and f.CenterOfMass.z > 1)
    convs = [F.make_convert_to_nurbs(cyl, lateral, Tolerance=1e-9), F.make_convert_to_nurbs(cyl, top),
             F.make_convert_to_nurbs(box, "Face1")]
    doc.recompute()
    assert_ok(*convs)
    for conv, (obj, sub) in zip(convs, [(cyl, lateral), (cyl, top), (box, "Face1")]):
        src = obj.Shape.getElement(sub)
        (face,) = conv.Shape.Faces
        assert conv.Shape.isValid() and isinstance(face.Surface, Part.BSplineSurface)
        assert conv.CertificateExact and conv.CertificateBound == 0.0
        assert conv.CertificateMeasured <= conv.Tolerance and conv.CertificateSamples > 0
        # every point of the NURBS face lies on the source face's analytic surface (OCC's projection)
        pts = face_points(face, 9)
        d = [src.Surface.projectPoint(FreeCAD.Vector(*p), "LowerDistance") for p in pts]
        assert max(d) < 1e-9
        assert abs(face.Area - src.Area) < 5e-3 * src.Area  # FreeCAD's Area rule is coarse on rational faces
        u0, u1, v0, v1 = face.ParameterRange
        p = face.valueAt(0.5 * (u0 + u1), 0.5 * (v0 + v1))
        (uv,) = [src.Surface.parameter(p)]
        assert face.normalAt(0.5 * (u0 + u1), 0.5 * (v0 + v1)).dot(src.normalAt(*uv)) > 0.99  # same side out
    assert abs(convs[1].Shape.Area - math.pi * R * R) < 1e-5 * R * R  # the disc keeps its circular boundary
    assert abs(convs[2].Shape.Area - 100.0) < 1e-9


def test_convert_an_erbs_feature_and_a_tolerance_that_cannot_be_met(doc):
    cyl = cylinder(doc)
    s = F.make_erbs_surface((cyl, lateral_face(cyl.Shape)), KnotsU=4, KnotsV=2, LocalDegreeU=2, LocalDegreeV=1,
                            Tolerance=1e-2)
    conv = F.make_convert_to_nurbs(s, Tolerance=1e-3)
    doc.recompute()
    assert_ok(cyl, s, conv)
    face = conv.Shape.Faces[0]
    assert conv.CertificateBound <= 1e-3 and conv.CertificateMeasured <= 1e-3
    assert "surrogate" in conv.CertificateMethod
    assert conv.Poles == [face.Surface.NbUPoles, face.Surface.NbVPoles]
    from kernel.erbs import erbs_from_json
    erbs = erbs_from_json(json.loads(s.ErbsJson))
    (u0, u1), (v0, v1) = erbs.domain
    uv = np.random.default_rng(3).uniform([u0, v0], [u1, v1], size=(40, 2))
    nurbs = np.array([tuple(face.Surface.value(u, v)) for u, v in uv])
    assert np.max(np.linalg.norm(erbs.evaluate(uv[:, 0], uv[:, 1]) - nurbs, axis=1)) <= conv.CertificateBound + 1e-9
    good_area, good_bound = conv.Shape.Area, conv.CertificateBound

    # below the rounding margin of an approximate conversion: the recompute fails, says why, keeps the shape
    conv.Tolerance = 1e-15
    doc.recompute()
    assert "Invalid" in conv.State
    assert "tolerance" in conv.Error.lower() and conv.Error.startswith(conv.Label)
    assert conv.Shape.Area == good_area and conv.CertificateBound == good_bound
    assert_ok(cyl, s)
    assert cyl.Shape.isValid() and s.Shape.isValid()
    # a degree limit the exact path cannot meet: a clear error as well
    conv.Tolerance, s.BFunction, s.BOrder, conv.MaxDegree = 1e-3, "Beta", 3, 4
    doc.recompute()
    assert "Invalid" in conv.State and "degree" in conv.Error
    conv.Tolerance = -1.0
    doc.recompute()
    assert "Invalid" in conv.State and "Tolerance must be > 0" in conv.Error
    # back to a reachable tolerance: the document recomputes cleanly
    conv.Tolerance, conv.MaxDegree = 1e-3, 11
    doc.recompute()
    assert_ok(cyl, s, conv)
    assert conv.Error == "" and conv.CertificateExact


def test_deviation_samples_of_a_converted_erbs(doc):
    from freecad_blendspline.gui.deviation import deviation_colours, deviation_samples

    cyl = cylinder(doc)
    s = F.make_erbs_surface((cyl, lateral_face(cyl.Shape)), KnotsU=4, KnotsV=2, LocalDegreeU=2, LocalDegreeV=1,
                            Tolerance=1e-2)
    conv = F.make_convert_to_nurbs(s, Tolerance=1e-3)
    doc.recompute()
    assert_ok(s, conv)
    pts, tris, dev = deviation_samples(conv, linear_deflection=0.5)
    assert pts.shape[1] == 3 and tris.shape[1] == 3 and dev.shape == (len(pts),) and len(pts) > 50
    assert tris.min() >= 0 and tris.max() < len(pts)
    assert 0 < dev.max() <= conv.CertificateBound + 1e-9  # the certificate holds at every vertex
    cols = deviation_colours(dev)
    assert cols.shape == (len(pts), 3) and np.all((cols >= 0) & (cols <= 1))
    assert np.allclose(cols[np.argmax(dev)], [1, 0, 0]) and np.allclose(deviation_colours([0.0, 1.0])[0], [0, 0, 1])
    face_conv = F.make_convert_to_nurbs(cyl, lateral_face(cyl.Shape))
    doc.recompute()
    with pytest.raises(ValueError, match="needs a conversion of an ERBS feature"):
        deviation_samples(face_conv)


# ------------------------------------------------------------------------------------------ references


def test_edge_reference_survives_renumbering_and_fails_clearly(doc):
    cyl = cylinder(doc)
    box = doc.addObject("Part::Box", "Box")
    box.Placement.Base = FreeCAD.Vector(20, 0, 0)
    comp = doc.addObject("Part::Compound", "Comp")
    comp.Links = [cyl]
    doc.recompute()
    circle = bottom_circle(comp.Shape)
    c = F.make_erbs_curve((comp, circle), NumberOfKnots=6, Tolerance=1e-6)
    doc.recompute()
    assert_ok(c)
    before = edge_points(c.Shape.Edges[0])

    comp.Links = [box, cyl]  # the box's 12 edges now come first: the circle is renumbered
    doc.recompute()
    assert_ok(c)
    renamed = c.Edge[1][0]
    assert renamed != circle and renamed == bottom_circle(comp.Shape)
    assert np.max(np.abs(edge_points(c.Shape.Edges[0]) - before)) < 1e-12

    cyl.Radius = 6.0  # same topology, the chosen edge edited in place: followed
    doc.recompute()
    assert_ok(c)
    assert abs(circle_deviation(edge_points(c.Shape.Edges[0]), radius=6.0)) < 0.01 * 6.0
    kept = c.Shape.copy()

    comp.Links = [box]  # the circle is gone: fail, naming what was chosen, and keep the last shape
    doc.recompute()
    assert "Invalid" in c.State
    assert "cannot be found" in c.Error and "Circle" in c.Error and "select the edge again" in c.Error
    assert c.Shape.isSame(kept) or abs(c.Shape.Length - kept.Length) < 1e-12
    assert_ok(cyl, box, comp)

    c.Edge = (comp, ["Edge1"])  # a new selection is taken as the new reference
    doc.recompute()
    assert_ok(c)
    assert json.loads(c.EdgeSignature)["type"] == "Line"


# ------------------------------------------------------------------------------------------ save / reopen


def shape_record(shape) -> dict:
    pts = np.vstack([edge_points(e, 20) for e in shape.Edges]) if not shape.Faces else \
        np.vstack([face_points(f, 7) for f in shape.Faces])
    return {"faces": len(shape.Faces), "edges": len(shape.Edges), "valid": shape.isValid(),
            "area": shape.Area, "length": shape.Length, "points": pts}


def test_save_reopen_recompute(doc, tmp_path):
    cyl = cylinder(doc)
    c = F.make_erbs_curve((cyl, bottom_circle(cyl.Shape)), NumberOfKnots=6)
    s = F.make_erbs_surface((cyl, lateral_face(cyl.Shape)), KnotsU=4, KnotsV=2, LocalDegreeU=2, LocalDegreeV=1,
                            BFunction="Rational", BOrder=1)
    conv_s = F.make_convert_to_nurbs(s, Tolerance=1e-6)
    conv_f = F.make_convert_to_nurbs(cyl, lateral_face(cyl.Shape))
    doc.recompute()
    feats = {o.Name: o for o in (c, s, conv_s, conv_f)}
    kinds = {n: F.feature_kind(o) for n, o in feats.items()}
    surface_name, conv_s_name = s.Name, conv_s.Name
    assert_ok(*feats.values())
    before = {n: shape_record(o.Shape) for n, o in feats.items()}
    props = {n: (o.ErbsJson if "ErbsJson" in o.PropertiesList else None, o.CertificateMethod, list(o.Poles))
             for n, o in feats.items()}
    path = str(tmp_path / "features.FCStd")
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)

    doc2 = FreeCAD.openDocument(path)
    try:
        for name, rec in before.items():
            o = doc2.getObject(name)
            assert F.feature_kind(o) == kinds[name]
            assert (o.ErbsJson if "ErbsJson" in o.PropertiesList else None, o.CertificateMethod,
                    list(o.Poles)) == props[name]
            o.touch()
        doc2.getObject("Cyl").touch()
        doc2.recompute()
        for name, rec in before.items():
            o = doc2.getObject(name)
            assert_ok(o)
            after = shape_record(o.Shape)
            assert {k: after[k] for k in ("faces", "edges", "valid")} == {k: rec[k] for k in ("faces", "edges", "valid")}
            assert after["valid"] is True
            assert abs(after["area"] - rec["area"]) <= 1e-9 * max(1.0, rec["area"])
            assert abs(after["length"] - rec["length"]) <= 1e-9 * max(1.0, rec["length"])
            assert np.max(np.abs(after["points"] - rec["points"])) < 1e-9
        # still parametric after reopening: a property change recomputes
        s2 = doc2.getObject(surface_name)
        s2.KnotsU = 6
        doc2.recompute()
        assert_ok(s2, doc2.getObject(conv_s_name))
        assert doc2.getObject(conv_s_name).Poles != props[conv_s_name][2]
    finally:
        FreeCAD.closeDocument(doc2.Name)


@pytest.mark.parametrize("name", ["BlendSplineErbsCurve.svg", "BlendSplineErbsSurface.svg",
                                  "BlendSplineConvertToNurbs.svg", "BlendSplineDeviationCheck.svg"])
def test_command_icons_are_real_svg(repo_root, name):
    import xml.etree.ElementTree as ET

    from freecad_blendspline.gui import icon
    root = ET.parse(icon(name)).getroot()
    svg = "{http://www.w3.org/2000/svg}"
    assert root.tag == svg + "svg" and root.get("viewBox") == "0 0 64 64"
    shapes = [e for e in root.iter() if e.tag[len(svg):] in {"path", "circle", "rect", "polyline", "line"}]
    assert len(shapes) >= 3
    assert F.ViewProviderBlendSpline.ICONS.keys() <= {"ErbsCurve", "ErbsSurface", "ConvertToNurbs"}
