"""Setbacks per corner of the rolling-ball edge blend (freecad_blendspline.gui.edge_blend's Corners
properties, references.find_corner) in headless FreeCAD 0.20, on Part::Box.

The volumes are compared with tests/test_solid_corners.py's references, which come from the geometry alone
(the divergence theorem over each corner's removed region with its faces' analytic descriptions, and the
prisms of section (1 - pi/4) r^2 between the cuts), never from our result: ``three_edge_volume`` for three
edges at a corner (mirrored to the corner used here), ``box_volume`` for all twelve edges plus the one
corner's change, and :func:`two_corner_volume`, the same parts composed for five edges with two corners.  The
solid's volume is OCC's adaptive integration (``accurate_volume``: the FreeCAD shape through a BREP file
into OCP), to 1e-9 of the solid and 1e-7 of the removed material (``assert_volume``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import FreeCAD  # noqa: E402  (conftest puts FreeCAD's lib folder on sys.path)
import Part  # noqa: E402

from freecad_blendspline.backends import get_backend
from freecad_blendspline.gui import edge_blend as E
from freecad_blendspline.gui import references as R
from tests.test_solid_corners import K, assert_volume, box_volume, corner_reference, three_edge_volume

DIMS = (10.0, 8.0, 6.0)
FAR = (10.0, 8.0, 6.0)   # the box corner used for the three-edge blend (the reference's corner, mirrored)
ONES = (1.0, 1.0, 1.0)


@pytest.fixture
def doc():
    d = FreeCAD.newDocument("BlendSplineCorners")
    name = d.Name
    yield d
    if name in FreeCAD.listDocuments():
        FreeCAD.closeDocument(name)


@pytest.fixture(scope="module")
def fc():
    return get_backend("freecad")


def box(doc, dims=DIMS):
    bx = doc.addObject("Part::Box", "Box")
    bx.Length, bx.Width, bx.Height = dims
    doc.recompute()
    return bx


def edges_at(shape, point) -> list[str]:
    """The names of the three edges of the box shape through ``point``, ordered along x, y, z."""
    out = []
    for i, e in enumerate(shape.Edges):
        if any((v.Point - FreeCAD.Vector(*point)).Length < 1e-9 for v in e.Vertexes):
            d = e.Vertexes[1].Point - e.Vertexes[0].Point
            out.append((max(range(3), key=lambda k: abs(d[k])), f"Edge{i + 1}"))
    assert len(out) == 3
    return [n for _, n in sorted(out)]


def assert_ok(*objs):
    for o in objs:
        assert "Invalid" not in o.State and "Touched" not in o.State, (o.Label, o.State, getattr(o, "Error", ""))


def two_corner_volume(dims, radii, s0, s1) -> float:
    """The box [0, L] with the edge along x at y = z = 0 and the edges along y and z at both of its ends
    blended, ``radii`` = (r of the x edge, r of the y edges, r of the z edges): corners at (0, 0, 0) (setback
    s0) and (Lx, 0, 0) (s1, mirrored in x), the y and z edges capped at their far ends; the corners' removed
    regions and the prisms K r^2 (length between the cuts) (test_solid_corners)."""
    c0, v0, _ = corner_reference(radii, s0)
    c1, v1, _ = corner_reference(radii, s1)
    (lx, ly, lz), (rx, ry, rz) = dims, radii
    prisms = K * (rx * rx * (lx - c0[0] - c1[0]) + ry * ry * (2 * ly - c0[1] - c1[1])
                  + rz * rz * (2 * lz - c0[2] - c1[2]))
    return float(np.prod(dims) - v0 - v1 - prisms)


def test_two_corner_reference_is_the_three_edge_reference_without_setbacks():
    # equal radii: the composition agrees with the sphere corner's closed form r^3 (1 - pi/6) twice
    want = np.prod(DIMS) - K * (DIMS[0] - 2 + 2 * (DIMS[1] - 1) + 2 * (DIMS[2] - 1)) - 2 * (1 - math.pi / 6)
    assert two_corner_volume(DIMS, ONES, None, None) == pytest.approx(want, rel=1e-14)
    # one corner: the composition without the second corner and its two edges (the x prism to the end) is
    # three_edge_volume's
    radii, s = (1.0, 2.0, 2.0), 2.5
    c1, v1, _ = corner_reference(radii, s)
    one = two_corner_volume(DIMS, radii, s, s) + v1 + K * (-c1[0] + (DIMS[1] - c1[1]) * 4 + (DIMS[2] - c1[2]) * 4)
    assert one == pytest.approx(three_edge_volume(DIMS, radii, s), rel=1e-13)


# ------------------------------------------------------------------------------------------ three edges


def test_three_edge_corner_setback_save_reopen_and_resize(doc, fc, tmp_path):
    """Radii (1, 2, 3) on the edges along x, y, z at the box corner (10, 8, 6): the kernel's spherical corner
    with its default setback, then setback 2.5 given for that corner; saved, reopened and recomputed; the box
    grown to 12 x 9 x 7, the corner is found again at (12, 9, 7)."""
    bx = box(doc)
    names = edges_at(bx.Shape, FAR)
    blend = E.make_edge_blend(bx, names, EdgeRadii=[1.0, 2.0, 3.0])
    doc.recompute()
    assert_ok(bx, blend)
    assert list(blend.CornerPoints) == [FreeCAD.Vector(*FAR)]
    assert list(blend.CornerRadii) == [1.0, 2.0, 3.0] and list(blend.CornerMethods) == ["spherical"]
    assert list(blend.CornerExact) == [True] and blend.CornerPoles[0] >= 9
    assert list(blend.CornerReferences) == []
    assert_volume(fc, blend.Shape, np.prod(DIMS), three_edge_volume(DIMS, (1.0, 2.0, 3.0)), tmp_path)

    blend.CornerVertices = [FreeCAD.Vector(*FAR)]
    blend.CornerSetbacks = [2.5]
    doc.recompute()
    assert_ok(blend)
    assert list(blend.CornerReferences) == ["(10, 8, 6): recorded"]
    assert blend.Corners[0].endswith("setback 2.5") and list(blend.CornerMethods) == ["spherical"]
    want = three_edge_volume(DIMS, (1.0, 2.0, 3.0), 2.5)
    assert abs(want - three_edge_volume(DIMS, (1.0, 2.0, 3.0))) > 0.05   # the setback changes the part
    assert_volume(fc, blend.Shape, np.prod(DIMS), want, tmp_path)

    path = str(tmp_path / "corner.FCStd")
    name = blend.Name
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)
    d2 = FreeCAD.openDocument(path)
    try:
        b2, bx2 = d2.getObject(name), d2.getObject("Box")
        assert list(b2.CornerVertices) == [FreeCAD.Vector(*FAR)] and list(b2.CornerSetbacks) == [2.5]
        b2.touch()
        d2.recompute()
        assert_ok(b2)
        assert list(b2.CornerReferences) == ["(10, 8, 6): same"]
        assert_volume(fc, b2.Shape, np.prod(DIMS), want, tmp_path)

        grown = (12.0, 9.0, 7.0)
        bx2.Length, bx2.Width, bx2.Height = grown
        d2.recompute()
        assert_ok(bx2, b2)
        assert list(b2.CornerVertices) == [FreeCAD.Vector(*grown)]
        assert list(b2.CornerReferences) == ["(12, 9, 7): moved (was (10, 8, 6))"]
        assert list(b2.CornerPoints) == [FreeCAD.Vector(*grown)] and b2.Corners[0].endswith("setback 2.5")
        assert_volume(fc, b2.Shape, np.prod(grown), three_edge_volume(grown, (1.0, 2.0, 3.0), 2.5), tmp_path)
    finally:
        FreeCAD.closeDocument(d2.Name)


def test_a_bad_setback_is_reported_and_keeps_the_document(doc, fc, tmp_path):
    bx = box(doc)
    other = doc.addObject("Part::Cylinder", "Other")
    doc.recompute()
    blend = E.make_edge_blend(bx, edges_at(bx.Shape, FAR), EdgeRadii=[1.0, 2.0, 3.0],
                              CornerVertices=[FreeCAD.Vector(*FAR)], CornerSetbacks=[2.5])
    doc.recompute()
    assert_ok(blend)
    good = blend.Shape.Volume
    # too short for the transition from radius 1 to the vertex ball 2: the kernel's reason, the edge named
    blend.CornerSetbacks = [0.5]
    doc.recompute()
    assert "Invalid" in blend.State and not blend.Valid
    assert "meet at (10, 8, 6)" in blend.Error
    assert "the transition from radius 1 to the vertex ball 2 folds" in blend.Error
    assert "with setback 0.5; give a larger setback" in blend.Error and "Box.Edge" in blend.Error, blend.Error
    assert blend.LargestFeasibleRadius == -1.0
    assert_ok(bx, other)
    assert bx.Shape.Volume == pytest.approx(np.prod(DIMS), rel=1e-14) and other.Shape.isValid()
    assert blend.Shape.Volume == pytest.approx(good, rel=1e-14)   # the last good shape is kept
    # input errors, each named
    for props, words in (({"CornerSetbacks": [-1.0]}, "CornerSetbacks[0] is -1; a setback must be > 0"),
                         ({"CornerSetbacks": [1.0, 2.0]}, "CornerSetbacks has 2 values for 1 CornerVertices"),
                         ({"CornerSetbacks": [2.5], "Setback": -2.0}, "Setback is -2; it must be > 0"),
                         ({"Setback": 0.0, "CornerVertices": [FreeCAD.Vector(5, 5, 5)]},
                          "no corner of three blended edges of Box at (5, 5, 5) (the nearest is (10, 8, 6)")):
        for k, v in props.items():
            setattr(blend, k, v)
        doc.recompute()
        assert "Invalid" in blend.State and words in blend.Error, (words, blend.Error)
        assert_ok(bx, other)
    blend.CornerVertices = [FreeCAD.Vector(*FAR)]
    doc.recompute()
    assert_ok(blend)
    assert blend.Valid and blend.Error == ""
    assert_volume(fc, blend.Shape, np.prod(DIMS), three_edge_volume(DIMS, (1.0, 2.0, 3.0), 2.5), tmp_path)
    # an edge of the corner dropped: the recorded corner is gone, and nothing else is taken for it
    blend.Edges, blend.EdgeRadii = list(blend.Edges[:2]), [1.0, 2.0]
    doc.recompute()
    assert "Invalid" in blend.State
    assert "a setback is given for the corner at (10, 8, 6), but no three blended edges of Box meet" in blend.Error
    assert_ok(bx, other)


# ------------------------------------------------------------------------------------------ all twelve edges


def test_all_twelve_edges_one_corner_with_a_setback(doc, fc, tmp_path):
    """All twelve edges at radius 1 (eight sphere octants), setback 2 at the corner (10, 8, 6) only: the
    Steiner box (box_volume) plus that corner's change (three_edge_volume with and without the setback); the
    same after the box grows to 12 x 9 x 7 (the corner found again among eight).  Dropping one of that
    corner's edges leaves it no corner; no other corner has its faces, so the setback is not given to one of
    them."""
    bx = box(doc)
    blend = E.make_edge_blend(bx, [f"Edge{i + 1}" for i in range(12)], Radius=1.0)
    doc.recompute()
    assert_ok(blend)
    assert sorted(blend.CornerMethods) == ["sphere"] * 8 and len(blend.CornerPoints) == 8
    assert sorted((p.x, p.y, p.z) for p in blend.CornerPoints) == sorted(
        tuple(c * L for c, L in zip(k, DIMS)) for k in np.ndindex(2, 2, 2))
    assert all(blend.CornerExact) and list(blend.CornerPoles) == [9] * 8
    blend.CornerVertices, blend.CornerSetbacks = [FreeCAD.Vector(*FAR)], [2.0]
    doc.recompute()
    assert_ok(blend)
    special = [k for k, m in enumerate(blend.CornerMethods) if m == "spherical"]
    assert len(special) == 1 and blend.CornerPoints[special[0]] == FreeCAD.Vector(*FAR)
    assert blend.Corners[special[0]].endswith("setback 2")
    assert sum(c.endswith("setback default") for c in blend.Corners) == 7
    want = (box_volume(DIMS, lambda axis, corner: 1.0)
            + three_edge_volume(DIMS, ONES, 2.0) - three_edge_volume(DIMS, ONES))
    assert_volume(fc, blend.Shape, np.prod(DIMS), want, tmp_path)
    # the box grown: of the eight corners, the one with the chosen corner's three faces takes the setback
    grown = (12.0, 9.0, 7.0)
    bx.Length, bx.Width, bx.Height = grown
    doc.recompute()
    assert_ok(bx, blend)
    assert list(blend.CornerReferences) == ["(12, 9, 7): moved (was (10, 8, 6))"]
    special = [k for k, m in enumerate(blend.CornerMethods) if m == "spherical"]
    assert len(special) == 1 and blend.CornerPoints[special[0]] == FreeCAD.Vector(*grown)
    want = (box_volume(grown, lambda axis, corner: 1.0)
            + three_edge_volume(grown, ONES, 2.0) - three_edge_volume(grown, ONES))
    assert_volume(fc, blend.Shape, np.prod(grown), want, tmp_path)
    good = blend.Shape.Volume

    corner_edges = set(edges_at(bx.Shape, grown))
    blend.Edges = [n for n in blend.Edges if n != sorted(corner_edges)[0]]
    doc.recompute()
    assert "Invalid" in blend.State
    assert "the corner chosen at (12, 9, 7) is no longer a corner of three blended edges of Box, and no corner " \
           "has its adjacent faces" in blend.Error, blend.Error
    assert blend.Shape.Volume == pytest.approx(good, rel=1e-14)   # the last good shape


def test_corner_setbacks_and_the_global_setback_together(doc, fc, tmp_path):
    """Five edges with two corners (radius 1 on the edge along x at y = z = 0, 2 on the edges along y and z at
    its ends): (0, 0, 0) with its own setback 2.5 and (10, 0, 0) with the global Setback 2; then the per-corner
    one 0 (as if not listed: both 2, blend_solid given the one length Setback)."""
    bx = box(doc)
    names = sorted(set(edges_at(bx.Shape, (0, 0, 0))) | set(edges_at(bx.Shape, (10, 0, 0))))
    assert len(names) == 5
    along_x = [n for n in names if abs(bx.Shape.getElement(n).Vertexes[0].Point.x
                                       - bx.Shape.getElement(n).Vertexes[1].Point.x) > 1]
    radii = [1.0 if n in along_x else 2.0 for n in names]
    blend = E.make_edge_blend(bx, names, EdgeRadii=radii, CornerVertices=[FreeCAD.Vector(0, 0, 0)],
                              CornerSetbacks=[2.5], Setback=2.0)
    doc.recompute()
    assert_ok(blend)
    by_point = {(p.x, p.y, p.z): (m, c) for p, m, c in zip(blend.CornerPoints, blend.CornerMethods, blend.Corners)}
    assert by_point[(0, 0, 0)][0] == by_point[(10, 0, 0)][0] == "spherical"
    assert by_point[(0, 0, 0)][1].endswith("setback 2.5") and by_point[(10, 0, 0)][1].endswith("setback 2")
    assert_volume(fc, blend.Shape, np.prod(DIMS), two_corner_volume(DIMS, (1.0, 2.0, 2.0), 2.5, 2.0), tmp_path)
    blend.CornerSetbacks = [0.0]   # 0: as if not listed
    doc.recompute()
    assert_ok(blend)
    assert all(c.endswith("setback 2") for c in blend.Corners)
    assert_volume(fc, blend.Shape, np.prod(DIMS), two_corner_volume(DIMS, (1.0, 2.0, 2.0), 2.0, 2.0), tmp_path)


def test_occ_fillet_has_no_setbacks_and_warns(doc):
    bx = box(doc)
    blend = E.make_edge_blend(bx, edges_at(bx.Shape, FAR), Radius=1.0, ExactWhenPossible=False, Setback=2.0)
    doc.recompute()
    assert_ok(blend)
    assert list(blend.EdgeKinds) == ["occ fillet"] * 3 and list(blend.CornerPoints) == []
    assert list(blend.Corners) == [] and list(blend.CornerMethods) == []


def test_a_document_saved_before_the_corner_options_gets_them_on_restore(doc, tmp_path):
    bx = box(doc)
    blend = E.make_edge_blend(bx, edges_at(bx.Shape, FAR), Radius=1.0)
    added = ["CornerVertices", "CornerSetbacks", "Setback", "CornerSignature", "CornerReferences", "CornerPoints",
             "CornerRadii", "CornerMethods", "CornerExact", "CornerPoles", "Corners"]
    for p in added:
        blend.removeProperty(p)
    assert not set(added) & set(blend.PropertiesList)
    name = blend.Name
    path = str(tmp_path / "old.FCStd")
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)
    d2 = FreeCAD.openDocument(path)
    try:
        b2 = d2.getObject(name)
        assert set(added) <= set(b2.PropertiesList)
        d2.recompute()
        assert_ok(b2)
        assert list(b2.CornerMethods) == ["sphere"]
        assert b2.Shape.Volume == pytest.approx(three_edge_volume(DIMS, ONES), rel=1e-9)
    finally:
        FreeCAD.closeDocument(d2.Name)


# ------------------------------------------------------------------------------------------ vertex contexts


def test_vertex_context_tells_convex_from_concave_corners():
    """A box [0, 10]^3 with the cube [6, 10]^3 cut away: at (0, 0, 0) one of the eight directions
    sum (+-n_i) points into the material, at the notch's inner corner (6, 6, 6) seven do; the outward normals
    are -x, -y, -z at the first and +x, +y, +z at the second (the notch's faces look into the notch)."""
    solid = Part.makeBox(10, 10, 10).cut(Part.makeBox(4, 4, 4, FreeCAD.Vector(6, 6, 6)))
    outer = R.vertex_context(solid, FreeCAD.Vector(0, 0, 0))
    inner = R.vertex_context(solid, FreeCAD.Vector(6, 6, 6))
    assert outer["octants"] == 1 and inner["octants"] == 7
    assert sorted(tuple(round(c, 12) for c in f["normal"]) for f in outer["faces"]) == \
        [(-1, 0, 0), (0, -1, 0), (0, 0, -1)]
    assert sorted(tuple(round(c, 12) for c in f["normal"]) for f in inner["faces"]) == \
        [(0, 0, 1), (0, 1, 0), (1, 0, 0)]
    assert outer["anchor"] == pytest.approx([0, 0, 0], abs=1e-12) and inner["anchor"] == pytest.approx([0.6] * 3)
    assert not R.vertex_contexts_match(outer, inner)
    # the corner (0, 0, 0) of a bigger box has the same context: it is the same corner, moved
    assert R.vertex_contexts_match(outer, R.vertex_context(Part.makeBox(12, 9, 7), FreeCAD.Vector(0, 0, 0)))


def test_corner_options_icon_and_registration():
    import xml.etree.ElementTree as ET

    from freecad_blendspline import gui
    from freecad_blendspline.gui import corner_options as C

    assert C.CornerOptionsCommand.PIXMAP == C.CornerOptionsTaskPanel.ICON == "BlendSplineCornerOptions.svg"
    root = ET.parse(gui.icon(C.CornerOptionsCommand.PIXMAP)).getroot()
    svg = "{http://www.w3.org/2000/svg}"
    assert root.tag == svg + "svg" and root.get("viewBox") == "0 0 64 64"
    assert len([e for e in root.iter() if e.tag[len(svg):] in {"path", "circle", "rect"}]) >= 3
    assert "corner_options" in gui.COMMAND_MODULES and set(C.COMMANDS) == {"BlendSpline_CornerOptions"}
    assert "BlendSpline_CornerOptions" in set(gui.TOOLBAR_COMMANDS) & set(gui.MENU_COMMANDS)
