"""Task panel of Convert to NURBS: Tolerance and MaxDegree fields, OK / Cancel (FreeCAD's TemplatePyMod
TaskPanel convention: ``form``, ``accept``, ``reject``, ``getStandardButtons``).

``accept`` creates the ConvertToNurbs feature (or updates the one being edited), recomputes it and closes
the panel.  When the recompute fails the reason is shown in the panel (``status``) and in the Report view,
the panel stays open, and the document is as before: a feature created by this panel is removed again, an
edited one gets its previous Tolerance and MaxDegree back (and is recomputed with them).
"""

from __future__ import annotations

import FreeCAD

from .base import TaskPanel, recompute_failed

__all__ = ["ConvertTaskPanel", "ACTIVE"]

#: the panel currently shown (for scripts and tests that drive it), or None
ACTIVE: "ConvertTaskPanel | None" = None


class ConvertTaskPanel(TaskPanel):
    """Panel for a new feature (``source`` = (ERBS feature, None) or (object, "FaceN")) or for editing an
    existing ConvertToNurbs ``feature``."""

    TITLE = "Convert to NURBS"
    ICON = "BlendSplineConvertToNurbs.svg"
    FAILURE = "Convert to NURBS failed"

    def __init__(self, source=None, feature=None):
        from PySide import QtGui

        super().__init__()
        self.source, self.feature = source, feature
        self.created = None
        if feature is not None:
            what = feature.Source[0].Label if feature.Source else "?"
            tol, maxd = feature.Tolerance, feature.MaxDegree
        else:
            obj, sub = source
            what = obj.Label + (f".{sub}" if sub else "")
            tol = obj.Tolerance if sub is None and "Tolerance" in obj.PropertiesList else 1e-6
            maxd = 11
        self.source_label = QtGui.QLabel(what)
        self.layout.addRow("Source:", self.source_label)
        self.tolerance = self.line("Tolerance:", f"{tol:g}",
                                   "Certified tolerance: the proven bound and the measured deviation stay below it")
        self.max_degree = QtGui.QSpinBox()
        self.max_degree.setRange(1, 25)
        self.max_degree.setValue(int(maxd))
        self.layout.addRow("Max degree:", self.max_degree)
        self.add_status()

    def accept(self) -> bool:
        """Create/update and recompute; True (panel closed) on success, False (panel open) on failure."""
        values, bad = self.positive({"Tolerance": self.tolerance})
        if bad:
            return self.fail(bad)
        tol, maxd = values["Tolerance"], int(self.max_degree.value())
        if self.feature is not None:
            obj = self.feature
            old = (obj.Tolerance, obj.MaxDegree)
            obj.Tolerance, obj.MaxDegree = tol, maxd
        else:
            from .features import make_convert_to_nurbs

            src, sub = self.source
            obj = make_convert_to_nurbs(src, sub, Tolerance=tol, MaxDegree=maxd)
            self.created = obj
        reason = recompute_failed(obj)
        if reason is not None:
            doc = obj.Document
            if self.feature is not None:
                obj.Tolerance, obj.MaxDegree = old
            else:
                doc.removeObject(obj.Name)
                self.created = None
            doc.recompute()
            return self.fail(reason)
        self.show(f"bound {obj.CertificateBound:.3g}, measured {obj.CertificateMeasured:.3g}")
        self.close(self.feature)
        if self.feature is None and FreeCAD.GuiUp:
            src = self.source[0]
            if src.ViewObject is not None:
                src.ViewObject.Visibility = False
        return True
