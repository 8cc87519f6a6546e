"""FreeCAD document safety (issue 10): a blend feature whose recompute fails leaves every other object and
the saved file intact, and undo after adding a blend restores the document.  Headless FreeCAD 0.20."""

from __future__ import annotations

import hashlib

import FreeCAD  # noqa: E402  (conftest puts FreeCAD's lib folder on sys.path)

from freecad_blendspline.gui import blend as B
from tests.test_gui_blend import doc, plate_with_boss  # noqa: F401  (doc: the fresh-document fixture)


def _state(doc):
    """Names, types, validity, volumes/areas and touched flags of every object."""
    out = {}
    for o in doc.Objects:
        shape = getattr(o, "Shape", None)
        geo = None
        if shape is not None and not shape.isNull():
            geo = (round(shape.Volume, 9), round(shape.Area, 9), len(shape.Faces), shape.isValid())
        out[o.Name] = (o.TypeId, geo, "Invalid" in o.State)
    return out


def test_failing_blend_recompute_leaves_the_document_and_the_saved_file_intact(doc, tmp_path):
    fuse, faces = plate_with_boss(doc)
    feature = B.make_rolling_ball(faces, doc=doc, Radius=1.0)
    doc.recompute()
    assert "Invalid" not in feature.State
    path = str(tmp_path / "part.FCStd")
    doc.saveAs(path)
    digest = hashlib.sha256(open(path, "rb").read()).hexdigest()
    others_before = {k: v for k, v in _state(doc).items() if k != feature.Name}
    shape_before = feature.Shape.copy()
    # make the blend fail: a tolerance below what even the exact torus is measured at (rounding, ~1e-15)
    feature.Tolerance = 1e-30
    doc.recompute()
    assert "Invalid" in feature.State and "tolerance" in feature.Error
    assert "largest feasible radius" not in feature.Error  # a tolerance failure, not a radius one
    others_after = {k: v for k, v in _state(doc).items() if k != feature.Name}
    assert others_after == others_before
    # the feature keeps its previous shape (FreeCAD's convention for a failed recompute)
    assert feature.Shape.isSame(shape_before) or abs(feature.Shape.Area - shape_before.Area) < 1e-12
    # nothing was written: the saved file is byte for byte the same, and it reopens valid
    assert hashlib.sha256(open(path, "rb").read()).hexdigest() == digest
    FreeCAD.closeDocument(doc.Name)  # (openDocument would return the open, modified document)
    other = FreeCAD.openDocument(path)
    try:
        other.recompute()
        assert all("Invalid" not in o.State for o in other.Objects), [(o.Name, o.State, getattr(o, "Error", "")) for o in other.Objects]
    finally:
        FreeCAD.closeDocument(other.Name)


def test_undo_after_a_blend_restores_the_document(doc):
    doc.UndoMode = 1
    fuse, faces = plate_with_boss(doc)
    before = _state(doc)
    doc.openTransaction("Rolling-ball blend")
    feature = B.make_rolling_ball(faces, doc=doc, Radius=1.0)
    doc.recompute()
    doc.commitTransaction()
    assert feature.Name in _state(doc) and feature.Shape.Faces
    doc.undo()
    doc.recompute()
    assert _state(doc) == before
    doc.redo()
    doc.recompute()
    names = set(_state(doc)) - set(before)
    assert len(names) == 1
    redone = doc.getObject(names.pop())
    assert redone.Shape.Faces and "Invalid" not in redone.State
