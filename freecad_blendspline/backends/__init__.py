"""The backend protocol: the small surface through which everything touches OpenCascade.

Two implementations share it:

* :mod:`freecad_blendspline.backends.ocp`: OCP (cadquery-ocp, the OCCT of cadquery and build123d);
* :mod:`freecad_blendspline.backends.freecad`: FreeCAD's ``Part`` module (the OCCT FreeCAD ships).

Topology and job code are written once against :class:`Backend` and never check which one they
have.  Native objects (``Geom_BSplineSurface`` or ``Part.BSplineSurface``, ``TopoDS_Shape`` or
``Part.Shape``) are opaque to the caller.
"""

from __future__ import annotations

from typing import Any, Protocol, Sequence, runtime_checkable

import numpy as np

from kernel.nurbs import NurbsCurve, NurbsSurface

__all__ = ["Backend", "get_backend", "BACKEND_NAMES", "FaceInfo"]

BACKEND_NAMES = ("ocp", "freecad")


class FaceInfo(dict):
    """What a backend reads off a face: ``surface`` (type name), ``quadric`` (kernel quadric or
    None), ``nurbs`` (kernel NurbsSurface when the face is a B-spline, else None), ``reversed``
    (face orientation opposite to the surface normal), ``bounds`` ((u0, u1, v0, v1))."""


@runtime_checkable
class Backend(Protocol):
    """Operations the product needs from an OCC binding."""

    name: str

    # geometry conversion: kernel value types <-> native geometry, exactly (poles, weights, knots)
    def curve_to_native(self, curve: NurbsCurve) -> Any: ...
    def curve_from_native(self, native: Any) -> NurbsCurve: ...
    def surface_to_native(self, surface: NurbsSurface) -> Any: ...
    def surface_from_native(self, native: Any) -> NurbsSurface: ...
    def quadric_to_native(self, quadric: Any) -> Any: ...

    # evaluation by OCC itself (independent reference for measurements)
    def evaluate_surface(self, native: Any, u: np.ndarray, v: np.ndarray) -> np.ndarray: ...
    def distance_to_surface(self, native: Any, points: np.ndarray) -> np.ndarray: ...

    # topology
    def face_from_surface(self, surface: Any, tolerance: float = 1e-7) -> Any: ...
    def edge_from_curve(self, curve: Any) -> Any: ...
    def compound(self, shapes: Sequence[Any]) -> Any: ...
    def faces(self, shape: Any) -> list: ...
    def face_info(self, face: Any) -> FaceInfo: ...
    def is_valid(self, shape: Any) -> bool: ...

    # exchange
    def write_step(self, shape: Any, path: str) -> None: ...
    def read_step(self, path: str) -> Any: ...


def get_backend(name: str = "ocp") -> Backend:
    """Return the backend called ``name`` (``"ocp"`` or ``"freecad"``), importing it lazily."""
    if name == "ocp":
        from .ocp import OcpBackend
        return OcpBackend()
    if name == "freecad":
        from .freecad import FreeCADBackend
        return FreeCADBackend()
    raise ValueError(f"unknown backend {name!r}; choose one of {', '.join(BACKEND_NAMES)}")
