# freecad-blendspline: FreeCAD GUI entry point; registers the BlendSpline workbench.
#
# Thin on purpose: nothing heavy is imported until the workbench is activated (Initialize).
#
# FreeCAD 0.20 runs this file with a bare exec() inside a function (FreeCADGuiInit.RunInitGuiPy), so
#   - `__file__` is not defined, and
#   - names defined at the top level here live in that function's locals: they are NOT visible from
#     class bodies or from functions/methods defined here.  Methods therefore import what they use,
#     and the icon path is computed at the top level and set on the class afterwards.
# FreeCAD also overrides `Icon` with the <icon> of package.xml; the lookup below is the fallback when the
# folder is used without package.xml being read (e.g. loaded through another Mod path).

import os as _bs_os
import sys as _bs_sys

_bs_icon_rel = _bs_os.path.join("resources", "icons", "BlendSplineWorkbench.svg")


def _bs_find_mod_dir():
    """Return the folder holding this InitGui.py and the freecad_blendspline package, or None."""
    import os
    import sys

    import FreeCAD

    marker = os.path.join("resources", "icons", "BlendSplineWorkbench.svg")

    def ok(d):
        return bool(d) and all(
            os.path.exists(os.path.join(d, p))
            for p in ("InitGui.py", os.path.join("freecad_blendspline", "gui"), marker)
        )

    candidates = []
    try:
        candidates.append(os.path.dirname(os.path.abspath(__file__)))  # defined in FreeCAD >= 0.21
    except NameError:
        pass
    candidates.extend(sys.path)  # FreeCAD puts every Mod folder on sys.path
    for root in (FreeCAD.getUserAppDataDir(), FreeCAD.getHomePath()):
        mod = os.path.join(root, "Mod")
        if os.path.isdir(mod):
            candidates.extend(os.path.join(mod, d) for d in sorted(os.listdir(mod)))
    for d in candidates:
        if ok(d):
            return os.path.realpath(d)
    return None


class BlendSplineWorkbench(Gui.Workbench):  # noqa: F821  (Gui is FreeCADGui, defined by FreeCAD)
    """Rolling-ball and corner blends as exact or certified rational NURBS."""

    MenuText = "BlendSpline"
    ToolTip = (
        "BlendSpline: ERBS to NURBS conversion, rolling-ball and corner blends between quadrics "
        "as exact or certified rational NURBS"
    )
    Icon = ""  # set below, once the Mod folder is known

    def Initialize(self):
        """Called once, when the workbench is first activated: load the commands lazily."""
        import freecad_blendspline.gui as gui

        gui.register_commands()
        if gui.TOOLBAR_COMMANDS:
            self.appendToolbar("BlendSpline", list(gui.TOOLBAR_COMMANDS))
        if gui.MENU_COMMANDS:
            self.appendMenu("BlendSpline", list(gui.MENU_COMMANDS))

    def Activated(self):
        return

    def Deactivated(self):
        return

    def ContextMenu(self, recipient):
        return

    def GetClassName(self):
        return "Gui::PythonWorkbench"


_bs_mod_dir = _bs_find_mod_dir()
if _bs_mod_dir is not None:
    BlendSplineWorkbench.Icon = _bs_os.path.join(_bs_mod_dir, _bs_icon_rel)
else:
    FreeCAD.Console.PrintWarning(  # noqa: F821
        "BlendSpline: could not locate its Mod folder; the workbench has no icon\n"
    )

Gui.addWorkbench(BlendSplineWorkbench())  # noqa: F821
