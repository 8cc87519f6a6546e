"""cadquery and build123d front door (anchors.md section 3: a plugin adds Workplane methods).

``import freecad_blendspline.cadquery`` adds ``Workplane.rolling_ball(radius, tolerance=1e-6,
fallback="none")``: the selected edges of the Workplane's solid are blended by
:func:`freecad_blendspline.solid.blend_solid` (exact blends; ``fallback="occ"`` hands unsupported edges
to OCC's fillet) and a new Workplane holding the blended solid is returned, as cadquery's own ``fillet``
does.  For scripts without a Workplane: :func:`rolling_ball` on a ``cq.Solid`` or a build123d
``Solid``/``Part`` (the same kind comes back), and :func:`erbs_face` giving a ``cq.Face`` or build123d
``Face`` of the certified NURBS of an ERBS surface.  STEP export (cadquery's ``exporters.export`` or
build123d's ``export_step``) keeps the rational surfaces.
"""

from __future__ import annotations

from typing import Any, Sequence

import cadquery as cq

from .solid import SolidBlend, blend_solid

__all__ = ["rolling_ball", "rolling_ball_record", "erbs_face"]


def rolling_ball_record(solid: Any, edges: Sequence[Any], radius: float | Sequence[float], tolerance: float = 1e-6,
                        fallback: str = "none") -> SolidBlend:
    """The full record (:class:`~freecad_blendspline.solid.SolidBlend`) of blending ``edges`` (cadquery or
    build123d ``Edge`` objects, OCP ``TopoDS_Edge``, or ``{"near": [x, y, z]}``) of ``solid``."""
    natives = [e.wrapped if hasattr(e, "wrapped") else e for e in edges]
    return blend_solid(solid, natives, radius, tolerance=tolerance, backend="ocp", fallback=fallback)


def rolling_ball(solid: Any, edges: Sequence[Any], radius: float | Sequence[float], tolerance: float = 1e-6,
                 fallback: str = "none") -> Any:
    """``solid`` (a ``cq.Solid``/``cq.Shape``, a build123d ``Solid``/``Part``, or an OCP shape) with
    ``edges`` blended; a new object of the same kind (the input is not modified)."""
    return rolling_ball_record(solid, edges, radius, tolerance, fallback).shape


def _workplane_rolling_ball(self: cq.Workplane, radius: float, tolerance: float = 1e-6,
                            fallback: str = "none") -> cq.Workplane:
    """Blend the selected edges of the Workplane's solid (cadquery plugin method, like ``fillet``)."""
    edges = [o for o in self.objects if isinstance(o, cq.Edge)]
    if not edges:
        raise ValueError("rolling_ball needs edges selected on the Workplane (e.g. .edges('|Z'))")
    solid = self.findSolid()
    solids = solid.Solids() if hasattr(solid, "Solids") else [solid]
    if len(solids) != 1:
        raise ValueError(f"rolling_ball blends one solid, the Workplane holds {len(solids)}")
    result = rolling_ball(solids[0], edges, radius, tolerance, fallback)
    return self.newObject([result])


def erbs_face(erbs: Any, tolerance: float = 1e-8, world: str = "cadquery") -> tuple[Any, Any]:
    """(face, certificate) of the certified NURBS of an ERBS surface as a ``cq.Face`` (``world="cadquery"``)
    or a build123d ``Face`` (``world="build123d"``)."""
    from .convert import to_nurbs

    return to_nurbs(erbs, tolerance, world=world)


cq.Workplane.rolling_ball = _workplane_rolling_ball
