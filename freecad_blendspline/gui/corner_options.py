"""Corner blend options: a setback per corner of a rolling-ball edge blend (its task panel and command).

A *corner* is a vertex where three blended edges of the blend feature's base end
(:mod:`.edge_blend`; ``freecad_blendspline.solid.blend_solid`` builds it as a sphere octant, a torus corner or
a spherical corner).  The panel lists the corners of the last recompute (``CornerPoints``, ``CornerRadii``,
``CornerMethods``), and the corner points of ``CornerVertices`` that are not among them (marked "not a corner
now"), each with a setback field: empty = the feature's ``Setback`` for every corner not listed, itself empty
or 0 = the kernel's default.  The fields set ``CornerVertices``/``CornerSetbacks`` (the corners with a setback
of their own) and ``Setback``; *Live preview* recomputes the feature a moment after each change
(base.FeatureTaskPanel), OK keeps the values, Cancel restores the previous ones.  A failure (a setback too
short for the transition: the kernel's BadInputError and its reason; a corner no longer found) is shown in
the panel and the Report view, OK then keeps the panel open, and the document keeps every other object as it
was (the blend keeps its last good shape, FreeCAD's convention for a failed recompute).

Command ``BlendSpline_CornerOptions``: active when exactly one edge-blend feature with at least one corner is
selected, whole or by one vertex of its shape (the panel then puts the cursor on the corner nearest that
vertex).
"""

from __future__ import annotations

import math
from typing import Any

import FreeCAD

from .base import Command, FeatureTaskPanel, selection
from .features import feature_kind
from .references import fmt_point

__all__ = ["corner_rows", "CornerOptionsTaskPanel", "CornerOptionsCommand", "selected_blend", "COMMANDS", "ACTIVE"]

#: the corner-options panel currently shown (for scripts and tests that drive it), or None
ACTIVE: "CornerOptionsTaskPanel | None" = None


def _scale(obj) -> float:
    base = getattr(obj, "Base", None)
    shape = base.Shape if base is not None else obj.Shape
    return max(float(shape.BoundBox.DiagonalLength), 1e-9) if not shape.isNull() else 1.0


def corner_rows(obj) -> list[dict[str, Any]]:
    """The corners the panel lists for the blend ``obj``: [{"point", "radii", "method", "setback"}]; first
    the corners of its last recompute, then CornerVertices points that are none of them ("radii" None,
    "method" "not a corner now").  "setback": the point's CornerSetbacks entry, None when not listed or 0."""
    tol = 1e-9 * _scale(obj)
    radii = list(obj.CornerRadii)
    rows = []
    for k, (p, m) in enumerate(zip(obj.CornerPoints, obj.CornerMethods)):
        rows.append({"point": FreeCAD.Vector(p), "radii": tuple(radii[3 * k:3 * k + 3]), "method": m,
                     "setback": None})
    for p, s in zip(obj.CornerVertices, obj.CornerSetbacks):
        row = next((r for r in rows if (r["point"] - p).Length <= tol), None)
        if row is None:
            row = {"point": FreeCAD.Vector(p), "radii": None, "method": "not a corner now", "setback": None}
            rows.append(row)
        row["setback"] = float(s) if s > 0 else None
    return rows


def _describe(row) -> str:
    radii = "" if row["radii"] is None else "  r " + ", ".join(f"{r:g}" for r in row["radii"])
    return f"{fmt_point(row['point'])}{radii}  {row['method']}"


class CornerOptionsTaskPanel(FeatureTaskPanel):
    """Panel of the setbacks of ``feature``'s corners (module docstring); ``focus``: the index of the row
    whose field gets the cursor."""

    TITLE = "Corner blend options"
    ICON = "BlendSplineCornerOptions.svg"
    FAILURE = "Corner blend options failed"
    PROPS = ("CornerVertices", "CornerSetbacks", "Setback")

    def __init__(self, feature, focus: int | None = None):
        from PySide import QtGui

        super().__init__(feature)
        self.rows = corner_rows(feature)
        base = feature.Base
        where = "" if base is None or base.Placement.isIdentity() else f" (vertices in {base.Label}'s own coordinates)"
        head = QtGui.QLabel(f"{feature.Label}: {len(self.rows)} corner(s) of {base.Label if base else '?'}{where}. "
                            "Setback: how far beyond the vertex ball the edge blends end (empty: the value for "
                            "the other corners).")
        head.setWordWrap(True)
        self.layout.addRow(head)
        self.labels, self.fields = [], []
        for row in self.rows:
            label = QtGui.QLabel(_describe(row))
            field = QtGui.QLineEdit("" if row["setback"] is None else f"{row['setback']:g}")
            field.setPlaceholderText("default")
            field.setToolTip(f"Setback at the corner {fmt_point(row['point'])} (> 0; empty: the value for the "
                             "other corners)")
            self.layout.addRow(label, field)
            self.labels.append(label)
            self.fields.append(field)
        setback = float(feature.Setback)
        self.default = self.line("Other corners:", f"{setback:g}" if setback > 0 else "",
                                 "Setback of every corner without one of its own (> 0; empty or 0: the kernel's "
                                 "default, e.g. a sphere octant where three equal radii meet)")
        self.default.setPlaceholderText("kernel default")
        self.add_preview(self.fields + [self.default])
        if focus is not None and 0 <= focus < len(self.fields):
            self.fields[focus].setFocus()
            self.focus = focus
        else:
            self.focus = None

    def values(self) -> tuple[dict[str, Any], str | None]:
        """The properties the fields ask for, or ({}, reason)."""
        verts, setbacks = [], []
        for row, field in zip(self.rows, self.fields):
            text = field.text().strip()
            if not text:
                continue
            what = f"The setback at the corner {fmt_point(row['point'])}"
            try:
                s = float(text)
            except ValueError:
                return {}, f"{what} must be a number (empty: the default), got {text!r}"
            if not (math.isfinite(s) and s > 0):
                return {}, f"{what} must be > 0 (empty: the default), got {s:g}"
            verts.append(FreeCAD.Vector(row["point"]))
            setbacks.append(s)
        text = self.default.text().strip()
        try:
            default = float(text) if text else 0.0
        except ValueError:
            return {}, f"The setback of the other corners must be a number (empty: the kernel's default), got {text!r}"
        if not (math.isfinite(default) and default >= 0):
            return {}, f"The setback of the other corners must be > 0 (empty: the kernel's default), got {default:g}"
        return {"CornerVertices": verts, "CornerSetbacks": setbacks, "Setback": default}, None

    def _doc(self):
        return self.feature.Document

    def after_recompute(self, obj, ok: bool) -> None:
        """After a recompute that worked: the corners' methods as they are now."""
        if not ok:
            return
        now = {i: r for i, r in enumerate(corner_rows(obj))}
        tol = 1e-9 * _scale(obj)
        for row, label in zip(self.rows, self.labels):
            new = next((r for r in now.values() if (r["point"] - row["point"]).Length <= tol), None)
            if new is not None:
                row.update(radii=new["radii"], method=new["method"])
                label.setText(_describe(row))

    def summary(self, obj) -> str:
        counts: dict[str, int] = {}
        for m in obj.CornerMethods:
            counts[m] = counts.get(m, 0) + 1
        kinds = ", ".join(f"{n} {m}" for m, n in counts.items()) or "no corners"
        return f"{kinds}; volume {obj.Volume:.6g}" + ("" if obj.Valid else "; <b>not a valid solid</b>")


# ----------------------------------------------------------------------------------- command


def selected_blend() -> tuple[Any, str | None] | None:
    """(edge-blend feature, "VertexN" or None) when exactly one edge blend with at least one corner is
    selected, whole or by one vertex of its shape; else None."""
    sel = selection()
    if len(sel) != 1:
        return None
    obj, subs = sel[0]
    if feature_kind(obj) != "EdgeBlend" or not list(getattr(obj, "CornerPoints", [])):
        return None
    if not subs:
        return obj, None
    if len(subs) == 1 and subs[0].startswith("Vertex"):
        return obj, subs[0]
    return None


def nearest_corner(obj, vertex_name: str) -> int | None:
    """Index of the corner of ``obj`` (CornerPoints) nearest its shape's vertex ``vertex_name``."""
    try:
        p = obj.Shape.getElement(vertex_name).Point   # with the feature's Placement
    except Exception:  # noqa: BLE001 - a stale selection: no focus
        return None
    local = obj.Placement.inverse().multVec(p)
    pts = list(obj.CornerPoints)
    return min(range(len(pts)), key=lambda i: (pts[i] - local).Length) if pts else None


class CornerOptionsCommand(Command):
    PIXMAP = "BlendSplineCornerOptions.svg"
    MENU = "Corner blend options"
    TIP = ("Setback per corner of the selected rolling-ball edge blend (where three blended edges meet): how far "
           "beyond the vertex ball each edge blend ends; a setback makes the corner a spherical corner")

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and selected_blend() is not None

    def Activated(self):
        import FreeCADGui

        found = selected_blend()
        if found is None:
            return
        obj, vertex = found
        focus = nearest_corner(obj, vertex) if vertex else None
        FreeCADGui.Control.showDialog(CornerOptionsTaskPanel(obj, focus=focus))


COMMANDS = {"BlendSpline_CornerOptions": CornerOptionsCommand()}

if FreeCAD.GuiUp:
    import FreeCADGui as _Gui

    for _name, _cmd in COMMANDS.items():
        if _name not in _Gui.listCommands():
            _Gui.addCommand(_name, _cmd)
