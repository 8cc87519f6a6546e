"""Commands of the ERBS and Convert-to-NURBS tools: ERBS curve, ERBS surface, Convert to NURBS, Deviation check.

Each command's ``IsActive`` follows the selection (:func:`selection`):

* ``BlendSpline_ErbsCurve``: exactly one edge selected;
* ``BlendSpline_ErbsSurface``: exactly one face selected;
* ``BlendSpline_ConvertToNurbs``: one ERBS feature, or exactly one face;
* ``BlendSpline_DeviationCheck``: one Convert-to-NURBS feature made from an ERBS feature.

The ERBS commands open their task panel (:mod:`.task_erbs`: knots, local degree, B-function, tolerance,
live preview; explicit knot lists in the property view); Convert to NURBS opens its own (:mod:`.task_convert`).
"""

from __future__ import annotations

import FreeCAD
import FreeCADGui

from .base import Command as _Command, selection

__all__ = ["selection", "COMMANDS"]


def _one_sub(kind: str):
    """(object, "EdgeN"/"FaceN") when exactly one sub-element of that kind is selected, else None."""
    sel = selection()
    subs = [(o, n) for o, names in sel for n in names if n.startswith(kind)]
    others = [n for _, names in sel for n in names if not n.startswith(kind)]
    if len(subs) != 1 or others or len(sel) != 1:
        return None
    return subs[0]


def _one_erbs_feature():
    from .features import is_erbs_feature

    sel = selection()
    if len(sel) == 1 and is_erbs_feature(sel[0][0]):
        return sel[0][0]
    return None


def _open_erbs_panel(kind: str, source) -> None:
    """The ERBS task panel for a new feature of ``source``; its preview follows once the panel is shown."""
    from .task_erbs import ErbsTaskPanel

    panel = ErbsTaskPanel(kind=kind, source=source)
    FreeCADGui.Control.showDialog(panel)
    panel.schedule_preview()


class ErbsCurveCommand(_Command):
    PIXMAP = "BlendSplineErbsCurve.svg"
    MENU = "ERBS curve"
    TIP = "ERBS curve from the selected edge (Hermite data at the knots), shown as its certified NURBS"

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and _one_sub("Edge") is not None

    def Activated(self):
        _open_erbs_panel("ErbsCurve", _one_sub("Edge"))


class ErbsSurfaceCommand(_Command):
    PIXMAP = "BlendSplineErbsSurface.svg"
    MENU = "ERBS surface"
    TIP = "ERBS surface from the selected face (Hermite data at the knots), shown as its certified NURBS"

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and _one_sub("Face") is not None

    def Activated(self):
        _open_erbs_panel("ErbsSurface", _one_sub("Face"))


class ConvertToNurbsCommand(_Command):
    PIXMAP = "BlendSplineConvertToNurbs.svg"
    MENU = "Convert to NURBS"
    TIP = ("Convert the selected ERBS feature or face to a NURBS face with a certified tolerance "
           "(bound, measured deviation and method as properties)")

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and (
            _one_erbs_feature() is not None or _one_sub("Face") is not None)

    def Activated(self):
        from .task_convert import ConvertTaskPanel

        erbs = _one_erbs_feature()
        source = (erbs, None) if erbs is not None else _one_sub("Face")
        FreeCADGui.Control.showDialog(ConvertTaskPanel(source=source))


class DeviationCheckCommand(_Command):
    PIXMAP = "BlendSplineDeviationCheck.svg"
    MENU = "Deviation check"
    TIP = ("Colour the selected converted NURBS face by its deviation from its ERBS (per-vertex colours) "
           "and report the largest deviation")

    def IsActive(self):
        from .features import feature_kind, is_erbs_feature

        sel = selection()
        if len(sel) != 1 or feature_kind(sel[0][0]) != "ConvertToNurbs":
            return False
        src = sel[0][0].Source
        return src is not None and is_erbs_feature(src[0]) and src[0].ErbsJson != ""

    def Activated(self):
        from .deviation import show_deviation

        show_deviation(selection()[0][0])


COMMANDS = {
    "BlendSpline_ErbsCurve": ErbsCurveCommand(),
    "BlendSpline_ErbsSurface": ErbsSurfaceCommand(),
    "BlendSpline_ConvertToNurbs": ConvertToNurbsCommand(),
    "BlendSpline_DeviationCheck": DeviationCheckCommand(),
}

for _name, _cmd in COMMANDS.items():
    FreeCADGui.addCommand(_name, _cmd)
