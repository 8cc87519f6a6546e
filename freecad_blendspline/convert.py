"""Thin entry points: kernel objects to faces and edges of the caller's world.

``to_nurbs(erbs, tolerance)`` converts an ERBS curve or surface (kernel.erbs) into a NURBS with a
certificate (kernel.erbs_to_nurbs) and returns it as a face or edge of the requested world:
``"ocp"`` (``TopoDS_Face``/``TopoDS_Edge``), ``"freecad"`` (``Part.Face``/``Part.Edge``),
``"cadquery"`` (``cq.Face``/``cq.Edge``) or ``"build123d"`` (``Face``/``Edge``).
"""

from __future__ import annotations

from typing import Any

from kernel.certify import Certificate
from kernel.nurbs import NurbsSurface

from .backends import get_backend

__all__ = ["to_nurbs", "WORLDS"]

WORLDS = ("ocp", "freecad", "cadquery", "build123d")


def to_nurbs(erbs: Any, tolerance: float = 1e-8, *, world: str = "ocp",
             max_degree: int | None = None) -> tuple[Any, Certificate]:
    """(face or edge, certificate) of the certified NURBS of ``erbs`` in ``world``."""
    from kernel.erbs_to_nurbs import DEFAULT_MAX_DEGREE, erbs_to_nurbs

    if world not in WORLDS:
        raise ValueError(f"unknown world {world!r}; choose one of {', '.join(WORLDS)}")
    nurbs, cert = erbs_to_nurbs(erbs, tolerance=tolerance,
                                max_degree=DEFAULT_MAX_DEGREE if max_degree is None else max_degree)
    backend = get_backend("freecad" if world == "freecad" else "ocp")
    is_face = isinstance(nurbs, NurbsSurface)
    shape = backend.face_from_surface(nurbs) if is_face else backend.edge_from_curve(nurbs)
    if world == "cadquery":
        import cadquery as cq
        shape = cq.Face(shape) if is_face else cq.Edge(shape)
    elif world == "build123d":
        import build123d
        shape = build123d.Face(shape) if is_face else build123d.Edge(shape)
    return shape, cert
