# freecad-blendspline: FreeCAD application (non-GUI) entry point.
#
# FreeCAD runs this file at start-up, also in FreeCADCmd, for every Mod folder. Keep it thin: no
# imports of numpy, scipy, OCC or the kernel here, so FreeCAD starts as fast as without this addon.
# FreeCAD 0.20 exec()s this file inside a function: `__file__` is not defined and names defined here
# are not visible from functions defined here.  The package itself (`freecad_blendspline`) is
# importable because FreeCAD puts this Mod folder on sys.path.
