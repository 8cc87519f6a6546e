"""cadquery and build123d front door (anchors.md section 3: a plugin adds Workplane methods).

``import freecad_blendspline.cadquery`` adds ``Workplane.rolling_ball(radius, tolerance=1e-6,
fallback="none", setback=None)`` and ``Workplane.corner_setback(setback)`` (a setback for the corners of
the ``rolling_ball`` calls that follow it in the chain): the selected edges of the Workplane's solid are
blended by
:func:`freecad_blendspline.solid.blend_solid` (exact blends; ``fallback="occ"`` hands unsupported edges
to OCC's fillet) and a new Workplane holding the blended solid is returned, as cadquery's own ``fillet``
does.  For scripts without a Workplane: :func:`rolling_ball` on a ``cq.Solid`` or a build123d
``Solid``/``Part`` (the same kind comes back); ERBS helpers :func:`erbs_surface` (an ERBS of a face) and
:func:`to_nurbs` / :func:`erbs_face` giving a ``cq.Face`` or build123d ``Face`` of the certified NURBS of
an ERBS surface.  STEP export (cadquery's ``exporters.export`` or
build123d's ``export_step``) keeps the rational surfaces.
"""

from __future__ import annotations

from typing import Any, Sequence

import cadquery as cq

from .solid import SolidBlend, blend_solid

__all__ = ["rolling_ball", "rolling_ball_record", "erbs_face", "erbs_surface", "to_nurbs"]


def rolling_ball_record(solid: Any, edges: Sequence[Any], radius: float | Sequence[float], tolerance: float = 1e-6,
                        fallback: str = "none", setback: float | None = None) -> SolidBlend:
    """The full record (:class:`~freecad_blendspline.solid.SolidBlend`) of blending ``edges`` (cadquery or
    build123d ``Edge`` objects, OCP ``TopoDS_Edge``, or ``{"near": [x, y, z]}``) of ``solid``; ``setback``:
    how far the edge blends end before the corners where three of them meet (None: the kernel's default)."""
    natives = [e.wrapped if hasattr(e, "wrapped") else e for e in edges]
    return blend_solid(solid, natives, radius, tolerance=tolerance, backend="ocp", fallback=fallback,
                       setback=setback)


def rolling_ball(solid: Any, edges: Sequence[Any], radius: float | Sequence[float], tolerance: float = 1e-6,
                 fallback: str = "none", setback: float | None = None) -> Any:
    """``solid`` (a ``cq.Solid``/``cq.Shape``, a build123d ``Solid``/``Part``, or an OCP shape) with
    ``edges`` blended; a new object of the same kind (the input is not modified)."""
    return rolling_ball_record(solid, edges, radius, tolerance, fallback, setback).shape


_SETBACK_ATTR = "_blendspline_corner_setback"


def _workplane_corner_setback(self: cq.Workplane, setback: float) -> cq.Workplane:
    """A new Workplane with the same objects whose following ``rolling_ball`` calls use ``setback`` at
    their corners (``wp.edges(...).corner_setback(2.0).rolling_ball(1.0)``)."""
    if isinstance(setback, bool) or not isinstance(setback, (int, float)) or not setback > 0 or setback == float("inf"):
        raise ValueError(f"corner_setback needs a positive finite length, got {setback!r}")
    out = self.newObject(self.objects)
    setattr(out, _SETBACK_ATTR, float(setback))
    return out


def _chain_setback(wp: Any) -> float | None:
    while wp is not None:
        if hasattr(wp, _SETBACK_ATTR):
            return getattr(wp, _SETBACK_ATTR)
        wp = getattr(wp, "parent", None)
    return None


def _workplane_rolling_ball(self: cq.Workplane, radius: float, tolerance: float = 1e-6,
                            fallback: str = "none", setback: float | None = None) -> cq.Workplane:
    """Blend the selected edges of the Workplane's solid (cadquery plugin method, like ``fillet``);
    ``setback`` defaults to the chain's ``corner_setback``."""
    edges = [o for o in self.objects if isinstance(o, cq.Edge)]
    if not edges:
        raise ValueError("rolling_ball needs edges selected on the Workplane (e.g. .edges('|Z'))")
    solid = self.findSolid()
    solids = solid.Solids() if hasattr(solid, "Solids") else [solid]
    if len(solids) != 1:
        raise ValueError(f"rolling_ball blends one solid, the Workplane holds {len(solids)}")
    result = rolling_ball(solids[0], edges, radius, tolerance, fallback,
                          _chain_setback(self) if setback is None else setback)
    return self.newObject([result])


def erbs_surface(face: Any, knots_u: Any = None, knots_v: Any = None, degree: Any = (3, 3),
                 bfunction: Any = None) -> Any:
    """An ERBS surface (:class:`kernel.erbs.ErbsSurface`) of a ``cq.Face`` or build123d ``Face`` (or an OCP
    ``TopoDS_Face``): the Hermite construction ``ErbsSurface.from_nurbs`` on the NURBS of the face's
    surface (a B-spline face's own; a natural quadric's exact rational NURBS over the face's (u, v)
    bounds, in OCC's parametrisation), local Bezier patches of ``degree``, knots by default the
    NURBS's own."""
    from kernel.erbs import ErbsSurface

    from .backends import get_backend

    from OCP.BRepTools import BRepTools

    native = face.wrapped if hasattr(face, "wrapped") else face
    info = get_backend("ocp").face_info(native)
    nurbs = info["nurbs"]
    if nurbs is None and info["quadric"] is not None:   # the quadric's exact NURBS in OCC's parametrisation
        u0, u1, v0, v1 = BRepTools.UVBounds_s(native)
        nurbs = info["quadric"].to_nurbs((u0, u1), (v0, v1))
    if nurbs is None:
        raise ValueError(f"erbs_surface needs a B-spline or natural-quadric face, got a {info['surface']} face")
    return ErbsSurface.from_nurbs(nurbs, knots_u, knots_v, degree, bfunction)


def to_nurbs(erbs: Any, tolerance: float = 1e-8, world: str = "cadquery") -> tuple[Any, Any]:
    """(``cq.Face`` or build123d ``Face`` (``world="build123d"``), certificate) of the certified NURBS of
    an ERBS surface, or (edge, certificate) of an ERBS curve (:func:`freecad_blendspline.convert.to_nurbs`)."""
    from .convert import to_nurbs as _to_nurbs

    return _to_nurbs(erbs, tolerance, world=world)


def erbs_face(erbs: Any, tolerance: float = 1e-8, world: str = "cadquery") -> tuple[Any, Any]:
    """(face, certificate) of the certified NURBS of an ERBS surface as a ``cq.Face`` (``world="cadquery"``)
    or a build123d ``Face`` (``world="build123d"``)."""
    from .convert import to_nurbs

    return to_nurbs(erbs, tolerance, world=world)


cq.Workplane.rolling_ball = _workplane_rolling_ball
cq.Workplane.corner_setback = _workplane_corner_setback
