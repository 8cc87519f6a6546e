"""The "About BlendSpline" command: a harmless first command that shows what the addon is."""

import os
import xml.etree.ElementTree as ET

import FreeCADGui

from . import MOD_DIR, icon

_NS = {"p": "https://wiki.freecad.org/Package_Metadata"}


def addon_version() -> str:
    """The version in the package.xml of the Mod folder, or "unknown"."""
    try:
        root = ET.parse(os.path.join(MOD_DIR, "package.xml")).getroot()
    except (OSError, ET.ParseError):
        return "unknown"
    return root.findtext("p:version", "unknown", _NS)


class AboutCommand:
    """Show the version and a one-paragraph description of BlendSpline."""

    def GetResources(self):
        return {
            "Pixmap": icon("BlendSplineAbout.svg"),
            "MenuText": "About BlendSpline",
            "ToolTip": "Version and short description of the BlendSpline workbench",
        }

    def IsActive(self):
        return True

    def Activated(self):
        from PySide import QtGui

        QtGui.QMessageBox.about(
            FreeCADGui.getMainWindow(),
            "About BlendSpline",
            f"<b>BlendSpline {addon_version()}</b><br><br>"
            "Rolling-ball and corner blends between planes, spheres, cylinders, cones and tori as "
            "exact or certified rational NURBS, and ERBS to NURBS conversion, on OpenCascade.<br><br>"
            "License: LGPL-2.1-or-later",
        )


FreeCADGui.addCommand("BlendSpline_About", AboutCommand())
