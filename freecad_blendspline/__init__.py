"""freecad-blendspline: exact and certified blends, ERBS to NURBS, for FreeCAD and OpenCascade.

The pure-math kernel lives in the top-level package :mod:`kernel`; this package holds everything
that touches OCC: :mod:`.backends` (OCP and FreeCAD), :mod:`.jobs` (the job-file interface),
:mod:`.cli`, and the FreeCAD workbench in :mod:`.gui`.
"""

__version__ = "0.1.0"
