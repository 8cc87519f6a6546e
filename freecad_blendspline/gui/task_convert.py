"""Task panel of Convert to NURBS: Tolerance and MaxDegree fields, OK / Cancel (FreeCAD's TemplatePyMod
TaskPanel convention: ``form``, ``accept``, ``reject``, ``getStandardButtons``).

``accept`` creates the ConvertToNurbs feature (or updates the one being edited), recomputes it and closes
the panel.  When the recompute fails the reason is shown in the panel (``status``) and in the Report view,
the panel stays open, and the document is as before: a feature created by this panel is removed again, an
edited one gets its previous Tolerance and MaxDegree back (and is recomputed with them).
"""

from __future__ import annotations

import FreeCAD
import FreeCADGui
from PySide import QtGui

from . import icon

__all__ = ["ConvertTaskPanel", "ACTIVE"]

#: the panel currently shown (for scripts and tests that drive it), or None
ACTIVE: "ConvertTaskPanel | None" = None


class ConvertTaskPanel:
    """Panel for a new feature (``source`` = (ERBS feature, None) or (object, "FaceN")) or for editing an
    existing ConvertToNurbs ``feature``."""

    def __init__(self, source=None, feature=None):
        global ACTIVE
        self.source, self.feature = source, feature
        self.created = None
        w = QtGui.QWidget()
        w.setWindowTitle("Convert to NURBS")
        w.setWindowIcon(QtGui.QIcon(icon("BlendSplineConvertToNurbs.svg")))
        layout = QtGui.QFormLayout(w)
        if feature is not None:
            what = feature.Source[0].Label if feature.Source else "?"
            tol, maxd = feature.Tolerance, feature.MaxDegree
        else:
            obj, sub = source
            what = obj.Label + (f".{sub}" if sub else "")
            tol = obj.Tolerance if sub is None and "Tolerance" in obj.PropertiesList else 1e-6
            maxd = 11
        self.source_label = QtGui.QLabel(what)
        layout.addRow("Source:", self.source_label)
        self.tolerance = QtGui.QLineEdit(f"{tol:g}")
        self.tolerance.setToolTip("Certified tolerance: the proven bound and the measured deviation stay below it")
        layout.addRow("Tolerance:", self.tolerance)
        self.max_degree = QtGui.QSpinBox()
        self.max_degree.setRange(1, 25)
        self.max_degree.setValue(int(maxd))
        layout.addRow("Max degree:", self.max_degree)
        self.status = QtGui.QLabel("")
        self.status.setWordWrap(True)
        layout.addRow(self.status)
        self.form = w
        ACTIVE = self

    # -- TaskPanel protocol
    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def accept(self) -> bool:
        """Create/update and recompute; True (panel closed) on success, False (panel open) on failure."""
        try:
            tol = float(self.tolerance.text())
        except ValueError:
            return self._fail(f"Tolerance must be a number, got {self.tolerance.text()!r}")
        if not tol > 0:
            return self._fail(f"Tolerance must be > 0, got {tol:g}")
        maxd = int(self.max_degree.value())
        if self.feature is not None:
            obj = self.feature
            old = (obj.Tolerance, obj.MaxDegree)
            obj.Tolerance, obj.MaxDegree = tol, maxd
        else:
            from .features import make_convert_to_nurbs

            src, sub = self.source
            obj = make_convert_to_nurbs(src, sub, Tolerance=tol, MaxDegree=maxd)
            self.created = obj
        doc = obj.Document
        doc.recompute()
        if "Invalid" in obj.State:
            reason = obj.Error or "recompute failed"
            if self.feature is not None:
                obj.Tolerance, obj.MaxDegree = old
                doc.recompute()
            else:
                doc.removeObject(obj.Name)
                self.created = None
                doc.recompute()
            return self._fail(reason)
        self.status.setText(f"bound {obj.CertificateBound:.3g}, measured {obj.CertificateMeasured:.3g}")
        self._close()
        if self.feature is None and FreeCAD.GuiUp:
            src = self.source[0]
            if src.ViewObject is not None:
                src.ViewObject.Visibility = False
        return True

    def reject(self) -> bool:
        self._close()
        return True

    # -- helpers
    def _fail(self, reason: str) -> bool:
        self.status.setText(f"<span style='color:#c00'>Failed: {reason}</span>")
        FreeCAD.Console.PrintError(f"Convert to NURBS failed: {reason}\n")
        return False

    def _close(self) -> None:
        global ACTIVE
        ACTIVE = None
        FreeCADGui.Control.closeDialog()
        if self.feature is not None and self.feature.ViewObject is not None:
            FreeCADGui.ActiveDocument.resetEdit()
