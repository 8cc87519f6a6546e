"""What the commands and task panels of the workbench share: the selection, a command base, a task-panel base.

* :func:`selection` / :func:`selected_subs`: FreeCADGui's selection as (object, [sub-element names]) or
  flattened to (object, name) pairs.
* :class:`Command`: ``GetResources`` from the class attributes PIXMAP, MENU, TIP.
* :class:`TaskPanel`: FreeCAD's TaskPanel protocol (``form``, ``accept``, ``reject``,
  ``getStandardButtons``; TemplatePyMod's convention) with a form layout, a status line, number fields,
  failure reporting (the panel and the Report view) and closing.  The panel being shown is the ``ACTIVE``
  attribute of the module that defines its class (for scripts and tests that drive it).
* :class:`FeatureTaskPanel`: a TaskPanel editing properties of one feature with a live preview, OK (keep)
  and Cancel (the document as before).

Importing this module needs FreeCAD but not its GUI; FreeCADGui and PySide are imported when used.
"""

from __future__ import annotations

import sys
from typing import Any

import FreeCAD

from . import icon

__all__ = ["selection", "selected_subs", "Command", "TaskPanel", "FeatureTaskPanel", "recompute_failed"]


def selection() -> list[tuple[Any, list[str]]]:
    """The selection as [(object, [sub-element names])], in the active document."""
    import FreeCADGui
    return [(s.Object, list(s.SubElementNames)) for s in FreeCADGui.Selection.getSelectionEx()]


def selected_subs() -> list[tuple[Any, str]]:
    """The selection flattened to [(object, "EdgeN" / "FaceN" / "")] (an object selected whole: "")."""
    return [(o, n) for o, names in selection() for n in (names or [""])]


def recompute_failed(obj) -> str | None:
    """Recompute obj's document; the reason when obj ended Invalid (its Error property), else None."""
    obj.Document.recompute()
    if "Invalid" in obj.State:
        return getattr(obj, "Error", "") or "recompute failed"
    return None


class Command:
    """A command whose ``GetResources`` comes from PIXMAP (an icon of resources/icons), MENU and TIP."""

    PIXMAP = ""
    MENU = ""
    TIP = ""

    def GetResources(self):
        return {"Pixmap": icon(self.PIXMAP), "MenuText": self.MENU, "ToolTip": self.TIP}


class TaskPanel:
    """Base of the task panels: ``self.form`` with a form ``layout``; call :meth:`add_status` after the
    fields.  Subclasses implement ``accept`` (return :meth:`fail` to stay open, :meth:`close` and True to
    close) and may override ``reject``."""

    TITLE = ""
    ICON = ""
    #: start of the Report-view line of a failure, e.g. "Convert to NURBS failed"
    FAILURE = "failed"

    def __init__(self):
        from PySide import QtGui

        self.form = QtGui.QWidget()
        self.form.setWindowTitle(self.TITLE)
        if self.ICON:
            self.form.setWindowIcon(QtGui.QIcon(icon(self.ICON)))
        self.layout = QtGui.QFormLayout(self.form)
        self.status = None
        self._set_active(self)

    # -- building
    def line(self, label: str, text: str, tip: str = ""):
        """A QLineEdit row."""
        from PySide import QtGui

        w = QtGui.QLineEdit(text)
        if tip:
            w.setToolTip(tip)
        self.layout.addRow(label, w)
        return w

    def add_status(self) -> None:
        from PySide import QtGui

        self.status = QtGui.QLabel("")
        self.status.setWordWrap(True)
        self.layout.addRow(self.status)

    @staticmethod
    def positive(fields: dict[str, Any]) -> tuple[dict[str, float], str | None]:
        """({name: float}, None) when every QLineEdit in ``fields`` holds a number > 0, else ({}, reason)."""
        values = {}
        for name, w in fields.items():
            try:
                values[name] = float(w.text())
            except ValueError:
                return {}, f"{name} must be a number, got {w.text()!r}"
            if not values[name] > 0:
                return {}, f"{name} must be > 0, got {values[name]:g}"
        return values, None

    # -- TaskPanel protocol
    def getStandardButtons(self):
        from PySide import QtGui
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def reject(self) -> bool:
        self.close(getattr(self, "feature", None))
        return True

    # -- reporting and closing
    def show(self, text: str) -> None:
        if self.status is not None:
            self.status.setText(text)

    def fail(self, reason: str) -> bool:
        """Show the reason in the panel and the Report view; False (the panel stays open)."""
        self.show(f"<span style='color:#c00'>Failed: {reason}</span>")
        FreeCAD.Console.PrintError(f"{self.FAILURE}: {reason}\n")
        return False

    def close(self, edited=None) -> None:
        """Close the panel; ``edited``: the feature opened by setEdit (its edit mode is reset)."""
        import FreeCADGui

        self._set_active(None)
        FreeCADGui.Control.closeDialog()
        if edited is not None and getattr(edited, "ViewObject", None) is not None and FreeCADGui.ActiveDocument:
            FreeCADGui.ActiveDocument.resetEdit()

    def _set_active(self, panel) -> None:
        setattr(sys.modules[type(self).__module__], "ACTIVE", panel)


class FeatureTaskPanel(TaskPanel):
    """A panel that edits the properties PROPS of one feature, with a live preview.

    For a new feature the feature is made on the first :meth:`apply` (:meth:`make`); for ``feature`` (opened
    by double-click / setEdit) its values are kept for Cancel.  With *Live preview* on, every change applies
    the fields after PREVIEW_DELAY_MS (:meth:`preview` applies at once).  A failed recompute shows its reason
    (:meth:`describe_failure`) in the panel and the Report view; OK then keeps the panel open.  Cancel leaves
    the document as it was: a feature made by the panel is removed, an edited one gets its values back.
    Making the feature opens a transaction that OK commits (one undo step) and Cancel aborts.

    Subclasses set PROPS and implement :meth:`values` ({property: value} or a reason), :meth:`make` and
    :meth:`summary`; they build their fields, then call :meth:`add_preview` with the widgets to watch.
    """

    PROPS: tuple[str, ...] = ()
    PREVIEW_DELAY_MS = 400

    def __init__(self, feature=None):
        super().__init__()
        self.feature, self.created = feature, None
        self.old = {k: _copy(getattr(feature, k)) for k in self.PROPS} if feature is not None else None

    # -- subclass hooks
    def values(self) -> tuple[dict[str, Any], str | None]:  # pragma: no cover - overridden
        raise NotImplementedError

    def make(self, props: dict[str, Any]):  # pragma: no cover - overridden
        raise NotImplementedError

    def summary(self, obj) -> str:
        return "done"

    def describe_failure(self, obj, reason: str) -> str:
        return reason

    def after_recompute(self, obj, ok: bool) -> None:
        return

    # -- building
    def add_preview(self, widgets) -> None:
        """The Live preview check box, the status line, and the preview timer watching ``widgets``."""
        from PySide import QtCore, QtGui

        self.live = QtGui.QCheckBox("Live preview")
        self.live.setChecked(True)
        self.layout.addRow(self.live)
        self.add_status()
        self.timer = QtCore.QTimer()
        self.timer.setSingleShot(True)
        self.timer.timeout.connect(self._on_timer)
        for w in list(widgets) + [self.live]:
            for signal in ("textChanged", "valueChanged", "currentIndexChanged", "stateChanged"):
                if hasattr(w, signal):
                    getattr(w, signal).connect(self._changed)
                    break

    # -- preview and apply
    def _changed(self, *args) -> None:
        if self.live.isChecked():
            self.timer.start(self.PREVIEW_DELAY_MS)
        else:
            self.timer.stop()

    def _on_timer(self) -> None:
        if self.live.isChecked() and not getattr(self, "_applying", False):
            self.apply()

    def schedule_preview(self) -> None:
        """Apply the fields after the preview pause, with Live preview on (the panel is drawn first)."""
        self._changed()

    def preview(self) -> bool:
        """Apply the fields now (what the live preview does after its pause)."""
        self.timer.stop()
        return self.apply()

    def apply(self) -> bool:
        """Set the fields on the feature (made on first use) and recompute; True when it worked."""
        # a pending preview must not fire while FreeCAD's recompute runs the event loop (recursive recompute)
        self.timer.stop()
        if getattr(self, "_applying", False):
            return False
        self._applying = True
        try:
            return self._apply()
        finally:
            self._applying = False

    def _apply(self) -> bool:
        props, bad = self.values()
        if bad:
            return self.fail(bad)
        obj = self.feature or self.created
        if obj is None:
            self._doc().openTransaction(self.TITLE)   # committed by OK: one undo step
            obj = self.created = self.make(props)
        else:
            for k, v in props.items():
                if getattr(obj, k) != v:
                    setattr(obj, k, v)
        reason = recompute_failed(obj)
        self.after_recompute(obj, reason is None)
        if reason is not None:
            return self.fail(self.describe_failure(obj, reason))
        self.show(self.summary(obj))
        return True

    # -- TaskPanel protocol
    def accept(self) -> bool:
        """Apply; True (closed) when the feature worked, else False (open, reason shown)."""
        if not self.apply():
            return False
        self.timer.stop()
        if self.created is not None:
            self.created.Document.commitTransaction()
        self.close(self.feature)
        return True

    def reject(self) -> bool:
        """Undo what the panel did, then close."""
        self.timer.stop()
        if self.created is not None:
            doc, name = self.created.Document, self.created.Name
            self.removing(self.created)
            doc.abortTransaction()
            if doc.getObject(name) is not None:   # undo off: the transaction kept nothing
                doc.removeObject(name)
            self.created = None
            doc.recompute()
        elif self.feature is not None and self.old is not None:
            changed = [k for k, v in self.old.items() if getattr(self.feature, k) != v]
            for k in changed:
                setattr(self.feature, k, self.old[k])
            if changed:
                self.feature.Document.recompute()
        self.close(self.feature)
        return True

    def removing(self, obj) -> None:
        """Called before Cancel removes the feature the panel made."""
        return

    def _doc(self):
        """The document the panel works in (subclasses with another source override)."""
        return FreeCAD.ActiveDocument


def _copy(value):
    return list(value) if isinstance(value, (list, tuple)) else value
