"""The BlendSpline workbench in FreeCAD 0.20's real GUI, started under Xvfb.

The checkout is installed as a user Mod folder of a throw-away FreeCAD user (temporary HOME; the Mod
folder is a symlink to the repository root), FreeCAD is started with a probe script, and the probe writes
what it saw to a JSON file and exits.  Asserted: the workbench is listed, activates as a Python workbench,
its command and menu exist, the About command runs, and no Python traceback or error is reported.

Notes on FreeCAD 0.20.2 from Debian (found by experiment):
- the user Mod folder is FreeCAD.getUserAppDataDir() + "Mod" = ~/.local/share/FreeCAD/Mod (XDG);
  ~/.FreeCAD/Mod is not read.  The test asks freecadcmd rather than assuming either.
- options must come AFTER the script: with Python 3.11 a leading option (`freecad -l x.py`) is parsed as a
  Python option and FreeCAD crashes (SIGSEGV in Py_EncodeLocale).
- a .py file on the command line is imported as a module once the event loop runs.
- as root, QtWebEngine needs QTWEBENGINE_CHROMIUM_FLAGS=--no-sandbox.
- a workbench whose Initialize() raises makes FreeCAD show a modal "Workbench failure" box: the probe
  records and closes every modal dialog, so failures are reported instead of hanging.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

# one FreeCAD start serves every test here: keep them on one xdist worker (`make test` uses --dist loadgroup)
pytestmark = pytest.mark.xdist_group("freecad_gui")

TIMEOUT_S = 120
CLASSNAME = "BlendSplineWorkbench"

APT_HINT = (
    "install the Debian packages freecad-python3 xvfb xauth "
    "(as root: apt-get install freecad-python3 xvfb xauth; `make test` does this)"
)

PROBE = r'''
"""Runs inside FreeCAD's GUI: look at the BlendSpline workbench, write JSON, exit."""
import json, os, sys, time, traceback

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

OUT = os.environ["BLENDSPLINE_PROBE_OUT"]
SHOT = os.environ.get("BLENDSPLINE_PROBE_SHOT")
R = {"stage": "started", "error": None, "dialogs": []}


def save():
    with open(OUT + ".tmp", "w") as f:
        json.dump(R, f, indent=1)
    os.replace(OUT + ".tmp", OUT)


T0 = time.time()


def stage(name):
    R["stage"] = name
    R.setdefault("stage_started_s", {})[name] = round(time.time() - T0, 2)   # where the probe's time goes
    save()


def close_modal_dialogs():
    """Record and close any modal dialog (e.g. FreeCAD's 'Workbench failure' box)."""
    w = QtGui.QApplication.activeModalWidget()
    if w is None:
        return
    info = {"stage": R["stage"], "title": w.windowTitle(), "class": type(w).__name__}
    if isinstance(w, QtGui.QMessageBox):
        info["text"] = w.text()
        info["detail"] = w.detailedText()
    R["dialogs"].append(info)
    save()
    w.done(0)


def watchdog():
    R["error"] = "probe watchdog: no result after 90 s in stage " + R["stage"]
    save()
    os._exit(3)


def finish(code):
    save()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


ERBS_COMMANDS = ["BlendSpline_ErbsCurve", "BlendSpline_ErbsSurface", "BlendSpline_ConvertToNurbs",
                 "BlendSpline_DeviationCheck"]


def active_states():
    """IsActive of every ERBS command, as FreeCAD sees it (the command's own IsActive)."""
    from freecad_blendspline.gui.commands import COMMANDS
    return {name: bool(COMMANDS[name].IsActive()) for name in ERBS_COMMANDS}


def select(obj=None, sub=None):
    FreeCADGui.Selection.clearSelection()
    if obj is not None:
        FreeCADGui.Selection.addSelection(obj, sub) if sub else FreeCADGui.Selection.addSelection(obj)
    QtGui.QApplication.processEvents()


def run_erbs_tools(mw):
    """The ERBS commands: registration, IsActive against the selection, the Convert task panel."""
    stage("erbs_commands")
    registered = set(FreeCADGui.listCommands())
    R["erbs_registered"] = {name: name in registered for name in ERBS_COMMANDS}
    R["erbs_pixmaps"] = {name: FreeCADGui.Command.get(name).getInfo().get("pixmap") for name in ERBS_COMMANDS}
    for bar in mw.findChildren(QtGui.QToolBar):
        if bar.windowTitle().replace("&", "") == "BlendSpline":
            R["blendspline_toolbar"] = [a.text().replace("&", "") for a in bar.actions()]

    stage("erbs_selection")
    doc = FreeCAD.newDocument("Probe")
    cyl = doc.addObject("Part::Cylinder", "Cyl")
    cyl.Radius, cyl.Height = 5.0, 10.0
    doc.recompute()
    names = lambda kind, pred: [f"{kind}{i + 1}" for i, e in
                                enumerate(cyl.Shape.Edges if kind == "Edge" else cyl.Shape.Faces) if pred(e)]
    circle = names("Edge", lambda e: e.Curve.TypeId == "Part::GeomCircle")[0]
    lateral = names("Face", lambda f: f.Surface.TypeId == "Part::GeomCylinder")[0]
    R["selection_states"] = {}
    select()
    R["selection_states"]["nothing"] = active_states()
    select(cyl, circle)
    R["selection_states"]["edge"] = active_states()
    select(cyl, lateral)
    R["selection_states"]["face"] = active_states()
    select(cyl)
    R["selection_states"]["object"] = active_states()

    stage("erbs_curve")
    select(cyl, circle)
    FreeCADGui.runCommand("BlendSpline_ErbsCurve")
    from freecad_blendspline.gui import task_erbs
    panel = task_erbs.ACTIVE
    wait_for(lambda: panel.created is not None, 5000)   # the preview follows the panel
    made = panel.created if panel else None
    ec = R["erbs_curve_panel"] = {"found": panel is not None, "open": FreeCADGui.Control.activeDialog(),
                                  "preview_on_open": None if made is None else made.State,
                                  "knots_shown": panel.spins["NumberOfKnots"].value() if panel else None}
    panel.erb["ErbMu"].setText("0")   # outside (0, 1): the kernel refuses it
    ec["bad_preview"] = panel.preview()
    ec["bad_status"] = panel.status.text()
    panel.erb["ErbMu"].setText("0.5")
    panel.spins["NumberOfKnots"].setValue(8)
    ec["good_accept"] = panel.accept()
    ec["open_after_good"] = FreeCADGui.Control.activeDialog()
    curve = doc.getObject("ErbsCurve")
    ec["knots"] = curve.NumberOfKnots if curve else None
    ec["objects"] = [o.Name for o in doc.Objects]
    R["erbs_curve"] = None if curve is None else {
        "state": curve.State, "error": curve.Error, "bound": curve.CertificateBound,
        "edges": len(curve.Shape.Edges), "valid": curve.Shape.isValid(),
        "icon": curve.ViewObject.Proxy.getIcon() if curve.ViewObject.Proxy else None}
    select(curve)
    R["selection_states"]["erbs_curve"] = active_states()

    stage("convert_panel")
    select(cyl, lateral)
    FreeCADGui.runCommand("BlendSpline_ConvertToNurbs")
    QtGui.QApplication.processEvents()
    from freecad_blendspline.gui import task_convert
    panel = task_convert.ACTIVE
    R["panel"] = {"open": FreeCADGui.Control.activeDialog(), "found": panel is not None}
    objects_before = sorted(o.Name for o in doc.Objects)
    panel.tolerance.setText("1e-16")  # below the exact conversion's measured rounding: must fail
    R["panel"]["bad_accept"] = panel.accept()
    R["panel"]["bad_status"] = panel.status.text()
    R["panel"]["open_after_bad"] = FreeCADGui.Control.activeDialog()
    R["panel"]["objects_intact"] = sorted(o.Name for o in doc.Objects) == objects_before
    R["panel"]["others_valid"] = all("Invalid" not in o.State for o in doc.Objects)
    panel.tolerance.setText("1e-7")
    panel.max_degree.setValue(11)
    R["panel"]["good_accept"] = panel.accept()
    R["panel"]["open_after_good"] = FreeCADGui.Control.activeDialog()
    conv = [o for o in doc.Objects if o.Name not in objects_before]
    R["panel"]["created"] = [o.Name for o in conv]
    if conv:
        c = conv[0]
        R["panel"]["feature"] = {"state": c.State, "tolerance": c.Tolerance, "bound": c.CertificateBound,
                                 "measured": c.CertificateMeasured, "exact": c.CertificateExact,
                                 "surface": c.Shape.Faces[0].Surface.TypeId if c.Shape.Faces else None,
                                 "valid": c.Shape.isValid(), "poles": list(c.Poles)}
    R["panel"]["cylinder_hidden"] = not cyl.ViewObject.Visibility

    stage("convert_edit")  # double-click / setEdit reopens the panel on the feature
    if conv:
        c = conv[0]
        FreeCADGui.ActiveDocument.setEdit(c.Name)
        QtGui.QApplication.processEvents()
        panel = task_convert.ACTIVE
        e = R["panel_edit"] = {"found": panel is not None and panel.feature is c,
                               "shown_tolerance": panel.tolerance.text() if panel else None}
        panel.tolerance.setText("1e-16")
        e["bad_accept"] = panel.accept()
        e["restored"] = (c.Tolerance, c.State)
        panel.tolerance.setText("1e-6")
        e["good_accept"] = panel.accept()
        e["after"] = (c.Tolerance, c.State, FreeCADGui.Control.activeDialog())

    stage("erbs_surface")
    cyl2 = doc.addObject("Part::Cylinder", "Cyl2")
    cyl2.Radius, cyl2.Height = 4.0, 8.0
    cyl2.Placement.Base = FreeCAD.Vector(14, 0, 0)
    doc.recompute()
    select(cyl2, lateral)
    FreeCADGui.runCommand("BlendSpline_ErbsSurface")
    panel = task_erbs.ACTIVE
    panel.live.setChecked(False)   # no preview with the default degrees: OK computes once
    panel.spins["LocalDegreeV"].setValue(1)  # the default ERB: a certified approximate conversion
    panel.tolerance.setText("1e-3")
    R["erbs_surface_panel"] = {"accept": panel.accept(), "open_after": FreeCADGui.Control.activeDialog()}
    surf = doc.getObject("ErbsSurface")
    R["erbs_surface_panel"]["props"] = [surf.LocalDegreeV, surf.Tolerance, surf.KnotsU]
    select(surf)
    R["selection_states"]["erbs_surface"] = active_states()
    from freecad_blendspline.gui.features import make_convert_to_nurbs
    conv2 = make_convert_to_nurbs(surf, Tolerance=1e-3)
    doc.recompute()
    cyl2.ViewObject.Visibility = False
    surf.ViewObject.Visibility = False
    select(conv2)
    R["selection_states"]["converted_erbs"] = active_states()
    FreeCADGui.runCommand("BlendSpline_DeviationCheck")
    root = conv2.ViewObject.RootNode
    R["deviation_node"] = any(root.getChild(i).getName() == "BlendSplineDeviation"
                              for i in range(root.getNumChildren()))
    R["erbs_surface"] = {"state": surf.State, "conv_state": conv2.State, "exact": conv2.CertificateExact,
                         "valid": conv2.Shape.isValid(), "bound_ok": 0 < conv2.CertificateBound <= 1e-3}
    select()
    FreeCADGui.ActiveDocument.ActiveView.viewIsometric()
    FreeCADGui.SendMsgToActiveView("ViewFit")


BLEND_COMMANDS = ["BlendSpline_RollingBall", "BlendSpline_MaxRadius"]


def blend_states():
    from freecad_blendspline.gui.blend import COMMANDS
    return {name: bool(COMMANDS[name].IsActive()) for name in BLEND_COMMANDS}


def select_many(pairs):
    FreeCADGui.Selection.clearSelection()
    for obj, sub in pairs:
        FreeCADGui.Selection.addSelection(obj, sub)
    QtGui.QApplication.processEvents()


def run_blend_tools(doc):
    """The rolling-ball commands: registration, IsActive against the selection, the task panel."""
    stage("blend_commands")
    registered = set(FreeCADGui.listCommands())
    R["blend_registered"] = {name: name in registered for name in BLEND_COMMANDS}
    R["blend_pixmaps"] = {name: FreeCADGui.Command.get(name).getInfo().get("pixmap") for name in BLEND_COMMANDS}
    outer = doc.addObject("Part::Cylinder", "CupOuter")
    outer.Radius, outer.Height = 12.0, 12.0
    inner = doc.addObject("Part::Cylinder", "CupCavity")
    inner.Radius, inner.Height = 10.0, 12.0
    inner.Placement.Base = FreeCAD.Vector(0, 0, 2)
    cup = doc.addObject("Part::Cut", "Cup")
    cup.Base, cup.Tool = outer, inner
    cup.Placement.Base = FreeCAD.Vector(0, -30, 0)
    doc.recompute()
    faces = cup.Shape.Faces
    bottom = [f"Face{i + 1}" for i, f in enumerate(faces) if f.Surface.TypeId == "Part::GeomPlane"
              and abs(f.CenterOfMass.z - 2) < 1e-9][0]
    wall = [f"Face{i + 1}" for i, f in enumerate(faces) if f.Surface.TypeId == "Part::GeomCylinder"
            and abs(f.Surface.Radius - 10) < 1e-9][0]
    rim = [f"Edge{i + 1}" for i, e in enumerate(cup.Shape.Edges) if e.Curve.TypeId == "Part::GeomCircle"
           and abs(e.Curve.Radius - 10) < 1e-9 and abs(e.Curve.Center.z - 2) < 1e-9][0]
    curve = doc.getObject("ErbsCurve")
    st = R["blend_states"] = {}
    select()
    st["nothing"] = blend_states()
    select(cup)
    st["object"] = blend_states()
    select(cup, bottom)
    st["one_face"] = blend_states()
    select_many([(cup, bottom), (cup, wall)])
    st["two_faces"] = blend_states()
    select(cup, rim)
    st["quadric_edge"] = blend_states()
    select(curve, "Edge1")  # an edge that bounds no face
    st["free_edge"] = blend_states()

    stage("blend_panel")
    select_many([(cup, bottom), (cup, wall)])
    FreeCADGui.runCommand("BlendSpline_RollingBall")
    QtGui.QApplication.processEvents()
    from freecad_blendspline.gui import blend
    panel = blend.ACTIVE
    p = R["blend_panel"] = {"open": FreeCADGui.Control.activeDialog(), "found": panel is not None}
    before = sorted(o.Name for o in doc.Objects)
    panel.radius.setText("6")  # the cup's limit is its cavity radius / 2 = 5: must fail
    p["bad_accept"] = panel.accept()
    p["bad_status"] = panel.status.text()
    p["open_after_bad"] = FreeCADGui.Control.activeDialog()
    p["objects_intact"] = sorted(o.Name for o in doc.Objects) == before
    p["others_valid"] = all("Invalid" not in o.State for o in doc.Objects)
    panel.radius.setText("2")
    p["good_accept"] = panel.accept()
    p["open_after_good"] = FreeCADGui.Control.activeDialog()
    made = [o for o in doc.Objects if o.Name not in before]
    p["created"] = [o.Name for o in made]
    if made:
        b = made[0]
        p["feature"] = {"state": b.State, "radius": b.Radius, "exact": b.Exact, "kinds": list(b.FaceKinds),
                        "max_radius": b.MaxRadius, "valid": b.Shape.isValid(),
                        "icon": b.ViewObject.Proxy.getIcon() if b.ViewObject.Proxy else None}
    from freecad_blendspline.gui.blend import max_feasible_radius
    p["max_radius"] = max_feasible_radius([(cup, rim)])[0]
    select()
    FreeCADGui.SendMsgToActiveView("ViewFit")
    return cup, rim


def wait_for(cond, ms):
    """Run the event loop (timers fire) until cond() holds, at most ms milliseconds; cond()'s last value."""
    end = time.time() + ms / 1000.0
    while not cond() and time.time() < end:
        QtGui.QApplication.processEvents()
        time.sleep(0.01)
    return cond()


def run_edge_blend(doc, cup, rim):
    """The rolling-ball blend of box edges: IsActive for edge selections, the task panel's live preview (a too
    large radius, then a good one), OK, the base hidden under the blend, edit and Cancel."""
    stage("edge_blend_selection")
    from freecad_blendspline.gui import edge_blend
    bx = doc.addObject("Part::Box", "EBox")
    bx.Length, bx.Width, bx.Height = 10.0, 8.0, 6.0
    bx.Placement.Base = FreeCAD.Vector(0, 40, 0)
    doc.recompute()
    local = [[(v.X, v.Y - 40, v.Z) for v in e.Vertexes] for e in bx.Shape.Edges]
    z_edge = [f"Edge{i + 1}" for i, vs in enumerate(local) if all(abs(x - 10) + abs(y) < 1e-9 for x, y, _ in vs)][0]
    y_edge = [f"Edge{i + 1}" for i, vs in enumerate(local) if all(abs(x) + abs(z - 6) < 1e-9 for x, _, z in vs)][0]
    st = R["edge_states"] = {}
    select_many([(bx, z_edge)])
    st["one_edge"] = blend_states()
    select_many([(bx, z_edge), (bx, y_edge)])
    st["two_edges"] = blend_states()
    select_many([(bx, z_edge), (cup, rim)])
    st["edges_of_two_solids"] = blend_states()
    select_many([(bx, z_edge), (bx, "Face1")])
    st["edge_and_face"] = blend_states()

    stage("edge_blend_panel")
    select_many([(bx, z_edge)])
    FreeCADGui.runCommand("BlendSpline_RollingBall")
    panel = edge_blend.ACTIVE
    wait_for(lambda: panel.created is not None, 5000)   # the preview follows the panel
    p = R["edge_panel"] = {"found": panel is not None, "open": FreeCADGui.Control.activeDialog()}
    made = panel.created
    p["preview_on_open"] = None if made is None else {
        "radius": made.Radius, "kinds": list(made.EdgeKinds), "volume": made.Shape.Volume,
        "base_hidden": not bx.ViewObject.Visibility}
    others = [o.Name for o in doc.Objects if o is not made]
    panel.radius.setText("9")   # the box edge's limit is the narrower face's width, 8
    wait_for(lambda: made.Radius == 9.0, 5000)   # the live preview's pause, then its recompute
    p["bad_preview"] = {"radius": made.Radius, "state": made.State, "limit": made.LargestFeasibleRadius,
                        "status": panel.status.text(), "base_shown": bx.ViewObject.Visibility}
    p["bad_accept"] = panel.accept()
    p["open_after_bad"] = FreeCADGui.Control.activeDialog()
    p["others_valid"] = all("Invalid" not in doc.getObject(n).State for n in others)
    panel.radius.setText("2")
    p["good_accept"] = panel.accept()
    p["open_after_good"] = FreeCADGui.Control.activeDialog()
    p["created"] = [o.Name for o in doc.Objects if o.Name not in others]
    p["feature"] = {"state": made.State, "radius": made.Radius, "kinds": list(made.EdgeKinds),
                    "volume": made.Shape.Volume, "valid": made.Valid and made.Shape.isValid(),
                    "base_hidden": not bx.ViewObject.Visibility, "visible": made.ViewObject.Visibility,
                    "children": [o.Name for o in made.ViewObject.Proxy.claimChildren()],
                    "icon": made.ViewObject.Proxy.getIcon(), "base": bx.Name}

    stage("edge_blend_edit")
    FreeCADGui.ActiveDocument.setEdit(made.Name)
    QtGui.QApplication.processEvents()
    panel = edge_blend.ACTIVE
    e = R["edge_edit"] = {"found": panel is not None and panel.feature is made,
                          "shown_radius": panel.radius.text() if panel else None}
    panel.radius.setText("1.5")
    e["preview"] = panel.preview()
    e["preview_volume"] = made.Shape.Volume
    e["reject"] = panel.reject()
    e["after"] = {"radius": made.Radius, "volume": made.Shape.Volume, "open": FreeCADGui.Control.activeDialog(),
                  "state": made.State}
    select_many([(made, "Edge1")])
    st["edge_of_the_blend"] = blend_states()
    select()
    FreeCADGui.SendMsgToActiveView("ViewFit")
    return made


def run_corner_options(doc, plain):
    """Corner blend options: registration, IsActive against the selection (a blend with a corner, whole or by a
    vertex; not a face of it, a blend without corners or the box), the panel's live preview (a setback too
    short, then a good one), OK, and Cancel restoring the setback."""
    stage("corner_selection")
    from freecad_blendspline.gui import corner_options, edge_blend
    name = "BlendSpline_CornerOptions"
    R["corner_registered"] = name in FreeCADGui.listCommands()
    R["corner_pixmap"] = FreeCADGui.Command.get(name).getInfo().get("pixmap")
    off = FreeCAD.Vector(0, 70, 0)
    cb = doc.addObject("Part::Box", "CBox")
    cb.Length, cb.Width, cb.Height = 10.0, 8.0, 6.0
    cb.Placement.Base = off
    doc.recompute()
    far = FreeCAD.Vector(10, 8, 6) + off
    edges = [f"Edge{i + 1}" for i, e in enumerate(cb.Shape.Edges)
             if any((v.Point - far).Length < 1e-9 for v in e.Vertexes)]
    blend = edge_blend.make_edge_blend(cb, edges, Radius=1.0)
    doc.recompute()
    vs = blend.Shape.Vertexes
    vertex = "Vertex%d" % (1 + min(range(len(vs)), key=lambda i: (vs[i].Point - far).Length))
    active = lambda: bool(corner_options.COMMANDS[name].IsActive())
    st = R["corner_states"] = {}
    select()
    st["nothing"] = active()
    select(blend)
    st["blend"] = active()
    select(blend, vertex)
    st["vertex"] = active()
    select(blend, "Face1")
    st["face"] = active()
    select(plain)
    st["no_corners"] = active()
    select(cb)
    st["box"] = active()

    stage("corner_panel")
    select(blend, vertex)
    FreeCADGui.runCommand(name)
    QtGui.QApplication.processEvents()
    panel = corner_options.ACTIVE
    p = R["corner_panel"] = {"found": panel is not None, "open": FreeCADGui.Control.activeDialog(),
                             "rows": [w.text() for w in panel.labels], "focus": panel.focus,
                             "before": {"methods": list(blend.CornerMethods), "volume": blend.Shape.Volume}}
    others = [o.Name for o in doc.Objects if o is not blend]
    panel.fields[0].setText("0.5")   # too short for the transition from radius 1 to the vertex ball 1.5
    wait_for(lambda: list(blend.CornerSetbacks) == [0.5], 5000)   # the live preview's pause, then its recompute
    p["bad_preview"] = {"setbacks": list(blend.CornerSetbacks), "state": blend.State, "status": panel.status.text(),
                        "volume": blend.Shape.Volume}
    p["bad_accept"] = panel.accept()
    p["open_after_bad"] = FreeCADGui.Control.activeDialog()
    p["others_valid"] = all("Invalid" not in doc.getObject(n).State for n in others)
    panel.fields[0].setText("2")
    p["good_preview"] = panel.preview()
    p["row_after_preview"] = panel.labels[0].text()   # the method as it is now
    p["good_accept"] = panel.accept()
    p["open_after_good"] = FreeCADGui.Control.activeDialog()
    p["feature"] = {"state": blend.State, "setbacks": list(blend.CornerSetbacks),
                    "vertices": [tuple(v) for v in blend.CornerVertices], "methods": list(blend.CornerMethods),
                    "corners": list(blend.Corners), "volume": blend.Shape.Volume,
                    "valid": blend.Valid and blend.Shape.isValid()}

    stage("corner_cancel")
    select(blend)
    FreeCADGui.runCommand(name)
    QtGui.QApplication.processEvents()
    panel = corner_options.ACTIVE
    c = R["corner_cancel"] = {"shown": panel.fields[0].text(), "focus": panel.focus}
    panel.fields[0].setText("")
    panel.default.setText("2.5")
    c["preview"] = panel.preview()
    c["preview_setback"] = blend.Setback
    c["preview_vertices"] = len(blend.CornerVertices)
    c["reject"] = panel.reject()
    c["after"] = {"setbacks": list(blend.CornerSetbacks), "setback": blend.Setback, "volume": blend.Shape.Volume,
                  "state": blend.State, "open": FreeCADGui.Control.activeDialog()}
    select()
    FreeCADGui.SendMsgToActiveView("ViewFit")


def screenshot(mw, path):
    """The main window (QWidget.grab), with the 3D view drawn in: grab() does not read the OpenGL
    framebuffer under Xvfb, so the view is rendered offscreen (View3DInventor.saveImage) and painted in."""
    shot = mw.grab()
    mdi = mw.findChild(QtGui.QMdiArea)
    sub = mdi.activeSubWindow() if mdi is not None else None
    view = FreeCADGui.ActiveDocument.ActiveView if FreeCADGui.ActiveDocument else None
    if sub is not None and view is not None:
        w = sub.widget()
        rect = QtCore.QRect(w.mapTo(mw, QtCore.QPoint(0, 0)), w.size())
        tmp = path + ".view.png"
        view.saveImage(tmp, rect.width(), rect.height(), "White")
        painter = QtGui.QPainter(shot)
        painter.drawImage(rect, QtGui.QImage(tmp))
        painter.end()
        R["view_rendered"] = os.path.getsize(tmp) > 0
    return shot.save(path)


def run():
    try:
        stage("list")
        wbs = FreeCADGui.listWorkbenches()
        R["workbenches"] = sorted(wbs)
        wb = wbs.get("BlendSplineWorkbench")
        if wb is not None:
            R["menu_text"] = wb.MenuText
            R["tooltip"] = wb.ToolTip
            R["icon"] = wb.Icon
        R["active_before"] = FreeCADGui.activeWorkbench().name()

        stage("activate")
        R["activate_returned"] = FreeCADGui.activateWorkbench("BlendSplineWorkbench")
        active = FreeCADGui.activeWorkbench()
        R["active_name"] = active.name()
        R["active_class"] = type(active).__name__
        R["active_cpp_class"] = active.GetClassName()

        stage("commands")
        R["about_registered"] = "BlendSpline_About" in FreeCADGui.listCommands()
        import freecad_blendspline.gui as gui
        R["gui_package"] = os.path.realpath(gui.__file__)
        R["about_pixmap"] = FreeCADGui.Command.get("BlendSpline_About").getInfo().get("pixmap")
        R["workbench_menus"] = active.listMenus()
        R["workbench_toolbars"] = active.listToolbars()
        mw = FreeCADGui.getMainWindow()
        R["menus"] = sorted(a.text().replace("&", "") for a in mw.menuBar().actions())
        R["blendspline_menu"] = None
        for menu in mw.menuBar().findChildren(QtGui.QMenu):
            if menu.title().replace("&", "") == "BlendSpline":
                R["blendspline_menu"] = [a.text().replace("&", "") for a in menu.actions()]

        stage("run_about")  # shows a modal QMessageBox, which close_modal_dialogs records and closes
        FreeCADGui.runCommand("BlendSpline_About")

        run_erbs_tools(mw)
        cup, rim = run_blend_tools(FreeCAD.ActiveDocument)
        plain = run_edge_blend(FreeCAD.ActiveDocument, cup, rim)
        run_corner_options(FreeCAD.ActiveDocument, plain)

        stage("screenshot")
        if SHOT:
            for _ in range(5):
                QtGui.QApplication.processEvents()
            R["screenshot"] = bool(screenshot(mw, SHOT))
        stage("done")
    except Exception:
        R["error"] = traceback.format_exc()
    finish(0)


_timers = []
for _ms, _fn, _repeat in ((100, close_modal_dialogs, True), (90000, watchdog, False)):
    _t = QtCore.QTimer()
    _t.setSingleShot(not _repeat)
    _t.timeout.connect(_fn)
    _t.start(_ms)
    _timers.append(_t)
save()
QtCore.QTimer.singleShot(200, run)
'''


def tool(env_var: str, names: tuple[str, ...]) -> str:
    """The path of a program: $env_var, else the first of names on PATH or as an absolute path."""
    if os.environ.get(env_var):
        path = shutil.which(os.environ[env_var])
        if not path:
            pytest.fail(f"{env_var}={os.environ[env_var]!r} is not an executable: {APT_HINT}", pytrace=False)
        return path
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    pytest.fail(f"none of {names} found: {APT_HINT}", pytrace=False)


def freecad_env(home: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "XDG_", "QT_"))}
    runtime = home / "run"
    runtime.mkdir(mode=0o700, parents=True, exist_ok=True)
    env.update(
        HOME=str(home),
        XDG_DATA_HOME=str(home / ".local" / "share"),
        XDG_CONFIG_HOME=str(home / ".config"),
        XDG_CACHE_HOME=str(home / ".cache"),
        XDG_RUNTIME_DIR=str(runtime),
        QTWEBENGINE_CHROMIUM_FLAGS="--no-sandbox",
        LANG="C.UTF-8",
    )
    env.pop("DISPLAY", None)
    return env


def run_group(
    cmd: list[str], env: dict[str, str], cwd: Path, timeout: float
) -> tuple[int | None, str, str]:
    """Run cmd in its own process group; on timeout kill the whole group (Xvfb, FreeCAD).

    Returns (exit code, or None on timeout; stdout; stderr)."""
    p = subprocess.Popen(cmd, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         stdin=subprocess.DEVNULL, text=True, errors="replace", start_new_session=True)
    try:
        out, err = p.communicate(timeout=timeout)
        return p.returncode, out, err
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, err = p.communicate()
        return None, out, err


def user_mod_dir(freecadcmd: str, env: dict[str, str], cwd: Path) -> Path:
    """Ask FreeCAD where this user's Mod folder is (0.20 from Debian: ~/.local/share/FreeCAD/Mod)."""
    rc, out, err = run_group(
        [freecadcmd, "-c", "import FreeCAD; print('USERAPPDATA=' + FreeCAD.getUserAppDataDir())"],
        env, cwd, 60,
    )
    lines = [line for line in out.splitlines() if line.startswith("USERAPPDATA=")]
    assert rc == 0 and lines, f"freecadcmd failed (rc={rc}):\n{out[-2000:]}\n{err[-2000:]}"
    return Path(lines[-1].split("=", 1)[1]) / "Mod"


@pytest.fixture(scope="module")
def gui_run(repo_root: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    xvfb_run = tool("XVFB_RUN", ("xvfb-run",))
    freecad = tool("FREECAD_GUI", ("freecad", "/usr/lib/freecad/bin/freecad-python3"))
    freecadcmd = tool("FREECAD_CMD", ("freecadcmd", "/usr/lib/freecad/bin/freecadcmd-python3"))
    if not shutil.which("xauth"):
        pytest.fail(f"xauth not found (xvfb-run needs it): {APT_HINT}", pytrace=False)

    work = tmp_path_factory.mktemp("freecad_gui")
    env = freecad_env(work / "home")
    mod_dir = user_mod_dir(freecadcmd, env, work)
    mod_dir.mkdir(parents=True, exist_ok=True)
    link = mod_dir / "freecad-blendspline"
    link.symlink_to(repo_root, target_is_directory=True)

    script = work / "blendspline_gui_probe.py"  # imported by FreeCAD as a module: a valid module name
    script.write_text(PROBE, encoding="utf-8")
    result_file, log_file, shot = work / "result.json", work / "freecad.log", work / "screenshot.png"
    env.update(BLENDSPLINE_PROBE_OUT=str(result_file), BLENDSPLINE_PROBE_SHOT=str(shot))

    cmd = [xvfb_run, "-a", "-s", "-screen 0 1280x1024x24",
           freecad, str(script), "--log-file", str(log_file)]  # options after the script, see above
    rc, out, err = run_group(cmd, env, work, TIMEOUT_S)
    log = log_file.read_text(errors="replace") if log_file.exists() else ""
    result = json.loads(result_file.read_text()) if result_file.exists() else None
    context = (
        f"\ncommand: {' '.join(cmd)}\nexit code: {rc if rc is not None else f'timeout {TIMEOUT_S} s'}"
        f"\nresult: {json.dumps(result, indent=1)}\nscreenshot: {shot}"
        f"\n--- stdout (tail)\n{out[-3000:]}\n--- stderr (tail)\n{err[-3000:]}\n--- log (tail)\n{log[-4000:]}"
    )
    return {"rc": rc, "result": result, "stdout": out, "stderr": err, "log": log, "context": context,
            "mod_link": link, "screenshot": shot}


def test_freecad_ran_the_probe(gui_run: dict) -> None:
    r = gui_run["result"]
    assert gui_run["rc"] == 0 and r is not None, gui_run["context"]
    assert r["error"] is None and r["stage"] == "done", gui_run["context"]


def test_workbench_is_listed(gui_run: dict, repo_root: Path) -> None:
    r = gui_run["result"] or {}
    assert CLASSNAME in r.get("workbenches", []), gui_run["context"]
    assert r["menu_text"] == "BlendSpline"
    assert r["tooltip"]
    icon = Path(r["icon"])
    assert icon.name == "BlendSplineWorkbench.svg" and icon.is_file(), r["icon"]
    assert icon.resolve().is_relative_to(repo_root), "the icon must come from this checkout"
    # our InitGui.py was run from the Mod folder that links to this checkout
    assert f"Initializing {gui_run['mod_link']}" in gui_run["log"], gui_run["context"]


def test_workbench_activates(gui_run: dict, repo_root: Path) -> None:
    r = gui_run["result"] or {}
    assert r.get("activate_returned") is True, gui_run["context"]
    assert r["active_name"] == CLASSNAME
    assert r["active_class"] == CLASSNAME
    assert r["active_cpp_class"] == "Gui::PythonWorkbench"
    assert Path(r["gui_package"]).is_relative_to(repo_root), r["gui_package"]


def test_about_command_and_menu(gui_run: dict) -> None:
    r = gui_run["result"] or {}
    assert r.get("about_registered") is True, gui_run["context"]
    assert Path(r["about_pixmap"]).name == "BlendSplineAbout.svg" and Path(r["about_pixmap"]).is_file()
    assert "BlendSpline" in r["menus"], r["menus"]
    assert "BlendSpline" in r["workbench_menus"], r["workbench_menus"]
    assert r["blendspline_menu"] == ["ERBS curve", "ERBS surface", "Convert to NURBS", "Deviation check", "",
                                     "Rolling-ball blend", "Max radius", "Corner blend options", "",
                                     "About BlendSpline"]
    # exactly one modal dialog: the About box, opened by the command; none from a failure anywhere else
    dialogs = r["dialogs"]
    assert [(d["stage"], d["title"]) for d in dialogs] == [("run_about", "About BlendSpline")], dialogs
    assert "BlendSpline 0.1.0" in dialogs[0]["text"]


EXPECTED_EXCEPTION = "kernel.errors.ToleranceUnreachableError'>: requested tolerance 1e-16 not met"
#: the probe's deliberately too large rolling-ball radius (6 in a cup whose limit is 5)
EXPECTED_BLEND_EXCEPTION = "kernel.errors.RadiusTooLargeError'>: "
#: ... and the edge blend's radius 9 on a box edge whose narrower face is 8 wide
EXPECTED_EDGE_FAILURE = "radius 9 is too large"
#: ... and the ERBS curve panel's balance mu = 0
EXPECTED_ERBS_FAILURE = "mu must lie in the open interval (0, 1)"
#: ... and the corner options' setback 0.5, too short for the transition from radius 1 to the vertex ball 1.5
EXPECTED_CORNER_FAILURE = "folds (its balls are larger than the bend of its spine) with setback 0.5"


def traceback_blocks(text: str) -> list[list[str]]:
    """Each Python traceback in text: its lines from "Traceback (most recent call last)" to the exception
    line (the first line after it that is not indented)."""
    lines = text.splitlines()
    blocks = []
    for i, line in enumerate(lines):
        if "Traceback (most recent call last)" in line:
            block = [line]
            for nxt in lines[i + 1:]:
                block.append(nxt)
                if nxt and not nxt.startswith(" "):
                    break
            blocks.append(block)
    return blocks


def unexpected_tracebacks(text: str) -> list[list[str]]:
    """Tracebacks other than FreeCAD's report of the probe's deliberately failing Convert feature."""
    return [b for b in traceback_blocks(text)
            if EXPECTED_EXCEPTION not in b[-1] and not (EXPECTED_BLEND_EXCEPTION in b[-1] and (
                "radius 6" in b[-1] or EXPECTED_EDGE_FAILURE in b[-1]))
            and not ("<class 'ValueError'>: " in b[-1] and EXPECTED_ERBS_FAILURE in b[-1])
            and not ("kernel.errors.BadInputError'>: " in b[-1] and EXPECTED_CORNER_FAILURE in b[-1])]


def test_no_python_errors_reported(gui_run: dict) -> None:
    """No traceback anywhere, no warning that names BlendSpline, and in FreeCAD's report only the errors of
    the failures the probe provokes on purpose (the Convert panel's unreachable tolerance 1e-16, the
    rolling-ball panel's radius 6 above the cup's limit 5, the edge blend's radius 9 on a box edge of limit 8,
    the ERBS curve's mu = 0, the corner options' setback 0.5)."""
    streams = {"stdout": gui_run["stdout"], "stderr": gui_run["stderr"], "log": gui_run["log"]}
    # FreeCAD 0.20 reports a failing Python feature's exception with its traceback: only that one is expected
    tracebacks = [name for name, s in streams.items() if unexpected_tracebacks(s)]
    assert not tracebacks, f"Python traceback in {tracebacks}" + gui_run["context"]
    log_lines = gui_run["log"].splitlines()
    errors = [line for line in log_lines if line.startswith("Err:")]
    in_traceback = {line for block in traceback_blocks(gui_run["log"]) for line in block}
    expected = {"Err: Recompute failed! Please check report view."}  # FreeCAD's own note on that failure
    unexpected = [line for line in errors if "1e-16" not in line and "largest feasible radius is 5" not in line
                  and EXPECTED_EDGE_FAILURE not in line and EXPECTED_ERBS_FAILURE not in line
                  and EXPECTED_CORNER_FAILURE not in line
                  and line not in in_traceback | expected]
    assert not unexpected, "\n".join(unexpected) + gui_run["context"]
    # the provoked failure is in the Report view, from the feature and from the panel
    assert any("Convert to NURBS failed" in line and "1e-16" in line for line in errors), errors
    assert any("Rolling-ball blend failed" in line and "largest feasible radius is 5" in line
               for line in errors), errors
    assert any("ERBS curve failed" in line and EXPECTED_ERBS_FAILURE in line for line in errors), errors
    assert any("Rolling-ball blend failed" in line and EXPECTED_EDGE_FAILURE in line
               and "largest feasible radius is 7.99999" in line for line in errors), errors
    assert any("Corner blend options failed" in line and EXPECTED_CORNER_FAILURE in line for line in errors), errors
    warnings = [line for line in log_lines if line.startswith("Wrn:") and "blendspline" in line.lower()]
    assert not warnings, "\n".join(warnings)


# ------------------------------------------------------------------------------------- ERBS tools

ERBS_COMMANDS = ["BlendSpline_ErbsCurve", "BlendSpline_ErbsSurface", "BlendSpline_ConvertToNurbs",
                 "BlendSpline_DeviationCheck"]


def test_erbs_commands_registered_with_icons(gui_run: dict, repo_root: Path) -> None:
    r = gui_run["result"] or {}
    assert r.get("erbs_registered") == {name: True for name in ERBS_COMMANDS}, gui_run["context"]
    for name, pixmap in r["erbs_pixmaps"].items():
        path = Path(pixmap)
        assert path.is_file() and path.suffix == ".svg" and path.resolve().is_relative_to(repo_root), (name, pixmap)
    assert len(set(r["erbs_pixmaps"].values())) == len(ERBS_COMMANDS)  # one icon per command
    assert r["blendspline_toolbar"] == ["ERBS curve", "ERBS surface", "Convert to NURBS", "Deviation check", "",
                                        "Rolling-ball blend", "Max radius", "Corner blend options"]


def test_is_active_follows_the_selection(gui_run: dict) -> None:
    states = (gui_run["result"] or {}).get("selection_states")
    assert states is not None, gui_run["context"]
    curve, surface, convert, deviation = ERBS_COMMANDS
    assert not any(states["nothing"].values()), states
    assert not any(states["object"].values()), states  # a whole solid is neither an edge nor a face
    assert states["edge"] == {curve: True, surface: False, convert: False, deviation: False}
    assert states["face"] == {curve: False, surface: True, convert: True, deviation: False}
    assert states["erbs_curve"][convert] is True and states["erbs_curve"][curve] is False
    assert states["erbs_surface"][convert] is True and states["erbs_surface"][deviation] is False
    assert states["converted_erbs"][deviation] is True and states["converted_erbs"][convert] is False


def test_erbs_panels(gui_run: dict) -> None:
    """The ERBS curve command opens its panel with a preview (the feature exists at once); mu = 0 fails with
    the kernel's reason in the panel, which stays open; 8 knots and mu = 0.5 are accepted.  The surface panel
    takes its degree and tolerance."""
    r = gui_run["result"] or {}
    ec = r.get("erbs_curve_panel")
    assert ec is not None, gui_run["context"]
    assert ec["found"] and ec["open"] and ec["preview_on_open"] == ["Up-to-date"] and ec["knots_shown"] == 6
    assert ec["bad_preview"] is False and "Failed" in ec["bad_status"] and EXPECTED_ERBS_FAILURE in ec["bad_status"]
    assert ec["good_accept"] is True and not ec["open_after_good"] and ec["knots"] == 8
    assert ec["objects"].count("ErbsCurve") == 1 and len([n for n in ec["objects"] if n.startswith("ErbsCurve")]) == 1
    es = r["erbs_surface_panel"]
    assert es["accept"] is True and not es["open_after"] and es["props"] == [1, 1e-3, 4]


def test_erbs_curve_command(gui_run: dict) -> None:
    c = (gui_run["result"] or {}).get("erbs_curve")
    assert c is not None, gui_run["context"]
    assert c["state"] == ["Up-to-date"] and c["error"] == "" and c["edges"] == 1 and c["valid"], c
    assert 0 < c["bound"] <= 1e-6  # the default tolerance, certified
    assert Path(c["icon"]).name == "BlendSplineErbsCurve.svg"


def test_convert_task_panel(gui_run: dict) -> None:
    p = (gui_run["result"] or {}).get("panel")
    assert p is not None, gui_run["context"]
    assert p["open"] and p["found"]
    # an unreachable tolerance: the panel stays open, says why, and the document is as before
    assert p["bad_accept"] is False and p["open_after_bad"]
    assert "Failed" in p["bad_status"] and "1e-16" in p["bad_status"], p["bad_status"]
    assert p["objects_intact"] and p["others_valid"]
    # a reachable one: the feature is made, certified, and the panel closes
    assert p["good_accept"] is True and not p["open_after_good"]
    assert len(p["created"]) == 1
    f = p["feature"]
    assert f["state"] == ["Up-to-date"] and f["tolerance"] == 1e-7 and f["valid"]
    assert f["exact"] and f["bound"] == 0.0 and f["measured"] <= 1e-7
    assert f["surface"] == "Part::GeomBSplineSurface" and len(f["poles"]) == 2
    assert p["cylinder_hidden"]
    # editing the feature: a failure restores its tolerance, a success updates it
    e = (gui_run["result"] or {})["panel_edit"]
    assert e["found"] and e["shown_tolerance"] == "1e-07"
    assert e["bad_accept"] is False and e["restored"] == [1e-7, ["Up-to-date"]]
    assert e["good_accept"] is True and e["after"] == [1e-6, ["Up-to-date"], False]


def test_erbs_surface_and_deviation_check(gui_run: dict) -> None:
    r = gui_run["result"] or {}
    s = r.get("erbs_surface")
    assert s is not None, gui_run["context"]
    assert s == {"state": ["Up-to-date"], "conv_state": ["Up-to-date"], "exact": False, "valid": True,
                 "bound_ok": True}
    assert r["deviation_node"] is True


def test_screenshot_written(gui_run: dict) -> None:
    r = gui_run["result"] or {}
    assert r.get("screenshot") is True, gui_run["context"]
    shot = gui_run["screenshot"]
    assert shot.is_file() and shot.stat().st_size > 10_000


# ------------------------------------------------------------------------------------- rolling-ball tools

BLEND_COMMANDS = ["BlendSpline_RollingBall", "BlendSpline_MaxRadius"]


def test_blend_commands_registered_and_active(gui_run: dict, repo_root: Path) -> None:
    r = gui_run["result"] or {}
    assert r.get("blend_registered") == {name: True for name in BLEND_COMMANDS}, gui_run["context"]
    names = {Path(p).name for p in r["blend_pixmaps"].values()}
    assert names == {"BlendSplineRollingBall.svg", "BlendSplineMaxRadius.svg"}
    assert all(Path(p).is_file() and Path(p).resolve().is_relative_to(repo_root) for p in r["blend_pixmaps"].values())
    st = r["blend_states"]
    ball, limit = BLEND_COMMANDS
    assert st["nothing"] == st["object"] == st["one_face"] == st["free_edge"] == {ball: False, limit: False}, st
    assert st["two_faces"] == {ball: True, limit: True}, st
    assert st["quadric_edge"] == {ball: True, limit: True}, st   # an edge of one solid: the edge blend


def test_rolling_ball_task_panel(gui_run: dict) -> None:
    p = (gui_run["result"] or {}).get("blend_panel")
    assert p is not None, gui_run["context"]
    assert p["open"] and p["found"]
    # radius 6 in the cup (limit 5): the panel stays open, gives the reason and the limit, the document is intact
    assert p["bad_accept"] is False and p["open_after_bad"]
    assert "Failed" in p["bad_status"] and "largest feasible radius is 5" in p["bad_status"], p["bad_status"]
    assert p["objects_intact"] and p["others_valid"]
    assert p["good_accept"] is True and not p["open_after_good"] and len(p["created"]) == 1
    f = p["feature"]
    assert f["state"] == ["Up-to-date"] and f["radius"] == 2.0 and f["exact"] and f["kinds"] == ["torus"]
    assert abs(f["max_radius"] - 5.0) < 1e-9 and f["valid"]
    assert Path(f["icon"]).name == "BlendSplineRollingBall.svg"
    assert abs(p["max_radius"] - 5.0) < 1e-9


# ------------------------------------------------------------------------------------- rolling-ball edge blend


def test_rolling_ball_command_follows_edge_selections(gui_run: dict) -> None:
    st = (gui_run["result"] or {}).get("edge_states")
    assert st is not None, gui_run["context"]
    ball, limit = BLEND_COMMANDS
    assert st["one_edge"] == {ball: True, limit: True}, st        # a box edge: two planes
    assert st["two_edges"] == {ball: True, limit: False}, st      # edges of one solid; Max radius takes one
    assert st["edges_of_two_solids"] == {ball: False, limit: False}, st
    assert st["edge_and_face"] == {ball: False, limit: False}, st
    assert st["edge_of_the_blend"][ball] is True, st               # the blended box is a solid again


def test_edge_blend_task_panel(gui_run: dict) -> None:
    """The live preview makes the blend when the panel opens (radius 1) and again after a pause when the radius
    changes; radius 9 fails with the limit 8 (the box edge's narrower face) in the panel, the base is shown
    instead of the failed blend, OK stays open; radius 2 closes it.  V = abc - (1 - pi/4) r^2 c."""
    import math

    p = (gui_run["result"] or {}).get("edge_panel")
    assert p is not None, gui_run["context"]
    assert p["found"] and p["open"]
    first = p["preview_on_open"]
    assert first is not None and first["radius"] == 1.0 and first["kinds"] == ["exact cylinder"]
    assert abs(first["volume"] - (480 - (1 - math.pi / 4) * 6)) < 1e-9 and first["base_hidden"]
    bad = p["bad_preview"]
    assert bad["radius"] == 9.0 and "Invalid" in bad["state"], bad       # the timer ran the preview
    assert abs(bad["limit"] - 8.0) < 1e-6 and bad["base_shown"]
    assert "Failed" in bad["status"] and "largest feasible radius is 7.99999" in bad["status"], bad["status"]
    assert p["bad_accept"] is False and p["open_after_bad"] and p["others_valid"]
    assert p["good_accept"] is True and not p["open_after_good"] and len(p["created"]) == 1
    f = p["feature"]
    assert f["state"] == ["Up-to-date"] and f["radius"] == 2.0 and f["kinds"] == ["exact cylinder"] and f["valid"]
    assert abs(f["volume"] - (480 - (1 - math.pi / 4) * 4 * 6)) < 1e-9
    assert f["base_hidden"] and f["visible"] and f["children"] == [f["base"]]
    assert Path(f["icon"]).name == "BlendSplineEdgeBlend.svg"
    e = (gui_run["result"] or {})["edge_edit"]
    assert e["found"] and e["shown_radius"] == "2" and e["preview"] is True
    assert abs(e["preview_volume"] - (480 - (1 - math.pi / 4) * 2.25 * 6)) < 1e-9
    assert e["reject"] is True and e["after"]["radius"] == 2.0 and not e["after"]["open"]
    assert abs(e["after"]["volume"] - f["volume"]) < 1e-9 and e["after"]["state"] == ["Up-to-date"]


# ------------------------------------------------------------------------------------- corner blend options


def test_corner_options_command_follows_the_selection(gui_run: dict, repo_root: Path) -> None:
    r = gui_run["result"] or {}
    assert r.get("corner_registered") is True, gui_run["context"]
    pixmap = Path(r["corner_pixmap"])
    assert pixmap.name == "BlendSplineCornerOptions.svg" and pixmap.is_file()
    assert pixmap.resolve().is_relative_to(repo_root)
    assert r["corner_states"] == {"nothing": False, "blend": True, "vertex": True, "face": False,
                                  "no_corners": False, "box": False}, r["corner_states"]


def test_corner_options_task_panel(gui_run: dict) -> None:
    """The three edges at the corner (10, 8, 6) of a 10 x 8 x 6 box at radius 1: a sphere octant, listed in
    the panel (opened from a vertex of the blend: the cursor on that corner).  Setback 0.5 fails in the live
    preview with the kernel's reason (the panel stays open, every other object valid); setback 2 is
    accepted: a spherical corner, the volume test_solid_corners' reference three_edge_volume (OCC's default
    volume rule in the GUI: 1e-7).  Cancel after a preview with a global setback restores the corner's own."""
    from tests.test_solid_corners import three_edge_volume

    r = gui_run["result"] or {}
    p = r.get("corner_panel")
    assert p is not None, gui_run["context"]
    dims, ones = (10.0, 8.0, 6.0), (1.0, 1.0, 1.0)
    assert p["found"] and p["open"] and p["focus"] == 0
    assert p["rows"] == ["(10, 8, 6)  r 1, 1, 1  sphere"], p["rows"]
    assert p["before"]["methods"] == ["sphere"]
    assert abs(p["before"]["volume"] - three_edge_volume(dims, ones)) < 1e-7 * 480
    bad = p["bad_preview"]
    assert bad["setbacks"] == [0.5] and "Invalid" in bad["state"], bad
    assert "Failed" in bad["status"] and EXPECTED_CORNER_FAILURE in bad["status"], bad["status"]
    assert bad["volume"] == p["before"]["volume"]   # the last good shape
    assert p["bad_accept"] is False and p["open_after_bad"] and p["others_valid"]
    assert p["good_accept"] is True and not p["open_after_good"]
    f = p["feature"]
    assert f["state"] == ["Up-to-date"] and f["valid"] and f["setbacks"] == [2.0]
    assert f["vertices"] == [[10.0, 8.0, 6.0]] and f["methods"] == ["spherical"]
    assert "spherical, exact" in f["corners"][0] and f["corners"][0].endswith("setback 2"), f["corners"]
    assert p["good_preview"] is True and p["row_after_preview"] == "(10, 8, 6)  r 1, 1, 1  spherical"
    want = three_edge_volume(dims, ones, 2.0)
    assert abs(want - three_edge_volume(dims, ones)) > 0.01
    assert abs(f["volume"] - want) < 1e-7 * 480
    c = r["corner_cancel"]
    assert c["shown"] == "2" and c["focus"] is None
    assert c["preview"] is True and c["preview_setback"] == 2.5 and c["preview_vertices"] == 0
    assert c["reject"] is True and not c["after"]["open"] and c["after"]["state"] == ["Up-to-date"]
    assert c["after"]["setbacks"] == [2.0] and c["after"]["setback"] == 0.0
    assert abs(c["after"]["volume"] - f["volume"]) < 1e-9
