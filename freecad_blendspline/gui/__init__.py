"""FreeCAD GUI of BlendSpline: commands, FeaturePython features, view providers, task panels.

Importing this package is cheap and needs neither FreeCAD nor OCC: it only names the commands.
`register_commands()` (called by the workbench's `Initialize()` in InitGui.py) imports the command
modules, one module per tool, each registering its command with `FreeCADGui.addCommand` at import.
Geometry never lives here: a feature's `execute` calls the kernel and a backend, nothing else.

Modules: `features` (ERBS curve/surface, Convert to NURBS), `blend` (rolling ball between two faces, Max
radius, and the Rolling-ball command for either selection), `edge_blend` (rolling-ball blend of edges of a
solid), `corner_options` (setbacks per corner of an edge blend: panel and command), `task_convert` (Convert
panel), `deviation`, `about`; shared by them: `references` (sub-elements and corners found again by geometry)
and `base` (selection, command and task-panel bases).
"""

import os

#: modules under freecad_blendspline.gui that register commands when imported
COMMAND_MODULES = ("about", "commands", "blend", "corner_options")

#: the ERBS / conversion tools (freecad_blendspline.gui.commands)
ERBS_COMMANDS: list[str] = ["BlendSpline_ErbsCurve", "BlendSpline_ErbsSurface", "BlendSpline_ConvertToNurbs",
                            "BlendSpline_DeviationCheck"]

#: the rolling-ball tools (freecad_blendspline.gui.blend)
BLEND_COMMANDS: list[str] = ["BlendSpline_RollingBall", "BlendSpline_MaxRadius"]

#: the corner options of an edge blend (freecad_blendspline.gui.corner_options)
CORNER_COMMANDS: list[str] = ["BlendSpline_CornerOptions"]

#: command names shown in the workbench's toolbar and menu, in order ("Separator" draws a line)
TOOLBAR_COMMANDS: list[str] = ERBS_COMMANDS + ["Separator"] + BLEND_COMMANDS + CORNER_COMMANDS
MENU_COMMANDS: list[str] = (ERBS_COMMANDS + ["Separator"] + BLEND_COMMANDS + CORNER_COMMANDS
                            + ["Separator", "BlendSpline_About"])

#: the Mod folder, i.e. the repository root holding InitGui.py, package.xml and resources/
MOD_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
#: folder of the SVG icons
ICON_DIR = os.path.join(MOD_DIR, "resources", "icons")


def icon(name: str) -> str:
    """Absolute path of the icon `name` (e.g. "BlendSplineAbout.svg")."""
    return os.path.join(ICON_DIR, name)


def register_commands() -> None:
    """Import every command module, which registers its commands with FreeCADGui."""
    import importlib

    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}")
