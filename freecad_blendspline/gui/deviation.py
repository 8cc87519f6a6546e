"""Deviation check: per-vertex deviation of a converted NURBS face from its ERBS, as colours on the face.

The NURBS of a ConvertToNurbs feature made from an ERBS feature has the ERBS's own parametrisation
(kernel.erbs_to_nurbs), so at a tessellation vertex p with NURBS parameters (u, v) (OCC's projection of p
onto the NURBS surface) the deviation is |ERBS(u, v) - NURBS(u, v)| with the ERBS by its kernel evaluator and
the NURBS by OCC.  :func:`deviation_samples` computes it (headless); :func:`show_deviation` draws the
tessellation with per-vertex colours (blue 0 ... red max) over the face in the 3D view (a coin node added
to the view provider's root) and prints the largest deviation to the Report view.
"""

from __future__ import annotations

import json

import FreeCAD

__all__ = ["deviation_samples", "deviation_colours", "show_deviation", "hide_deviation"]

_NODE_NAME = "BlendSplineDeviation"


def deviation_samples(feature, linear_deflection: float | None = None):
    """(points (n, 3), triangles (m, 3), deviation (n,)) of the feature's face against its source ERBS."""
    import numpy as np
    from kernel.erbs import erbs_from_json
    from kernel.errors import BadInputError

    src = feature.Source[0] if feature.Source else None
    if src is None or "ErbsJson" not in src.PropertiesList or not src.ErbsJson:
        raise BadInputError(f"{feature.Label}: the deviation check needs a conversion of an ERBS feature")
    erbs = erbs_from_json(json.loads(src.ErbsJson))
    if not feature.Shape.Faces:
        raise BadInputError(f"{feature.Label}: no face to check (it is a curve, or not recomputed)")
    face = feature.Shape.Faces[0]
    if linear_deflection is None:
        linear_deflection = face.BoundBox.DiagonalLength / 200.0
    verts, tris = face.tessellate(linear_deflection)
    surf = face.Surface
    uv = np.array([surf.parameter(v) for v in verts], dtype=float)
    (u0, u1), (v0, v1) = erbs.domain
    uv[:, 0] = np.clip(uv[:, 0], u0, u1 - 1e-12 * max(1.0, abs(u1)) if erbs.closed_u else u1)
    uv[:, 1] = np.clip(uv[:, 1], v0, v1 - 1e-12 * max(1.0, abs(v1)) if erbs.closed_v else v1)
    nurbs_pts = np.array([tuple(surf.value(float(u), float(v))) for u, v in uv])
    erbs_pts = erbs.evaluate(uv[:, 0], uv[:, 1])
    dev = np.linalg.norm(erbs_pts - nurbs_pts, axis=1)
    return np.array([tuple(v) for v in verts], dtype=float), np.array(tris, dtype=int), dev


def deviation_colours(dev, vmax: float | None = None):
    """RGB per value: blue (0) -> green -> red (vmax, default the largest value)."""
    import numpy as np

    dev = np.asarray(dev, dtype=float)
    top = float(dev.max()) if vmax is None else float(vmax)
    s = np.clip(dev / top, 0.0, 1.0) if top > 0 else np.zeros_like(dev)
    r = np.clip(2.0 * s - 1.0, 0.0, 1.0)
    b = np.clip(1.0 - 2.0 * s, 0.0, 1.0)
    g = 1.0 - r - b
    return np.stack([r, g, b], axis=1)


def hide_deviation(feature) -> None:
    vobj = feature.ViewObject
    if vobj is None:
        return
    root = vobj.RootNode
    for i in reversed(range(root.getNumChildren())):
        if root.getChild(i).getName() == _NODE_NAME:
            root.removeChild(i)


def show_deviation(feature) -> float:
    """Draw the per-vertex deviation colours over the feature's face; returns the largest deviation."""
    from pivy import coin

    pts, tris, dev = deviation_samples(feature)
    cols = deviation_colours(dev)
    hide_deviation(feature)
    sep = coin.SoSeparator()
    sep.setName(_NODE_NAME)
    offset = coin.SoPolygonOffset()
    offset.factor = -1.0
    offset.units = -1.0
    mat = coin.SoMaterial()
    mat.diffuseColor.setValues(0, len(cols), [tuple(map(float, c)) for c in cols])
    binding = coin.SoMaterialBinding()
    binding.value = coin.SoMaterialBinding.PER_VERTEX_INDEXED
    coords = coin.SoCoordinate3()
    coords.point.setValues(0, len(pts), [tuple(map(float, p)) for p in pts])
    faces = coin.SoIndexedFaceSet()
    idx = []
    for t in tris:
        idx.extend([int(t[0]), int(t[1]), int(t[2]), -1])
    faces.coordIndex.setValues(0, len(idx), idx)
    faces.materialIndex.setValues(0, len(idx), idx)
    light = coin.SoLightModel()
    light.model = coin.SoLightModel.BASE_COLOR  # the colours as they are, on both sides, unshaded
    for node in (light, offset, mat, binding, coords, faces):
        sep.addChild(node)
    feature.ViewObject.RootNode.addChild(sep)
    top = float(dev.max())
    FreeCAD.Console.PrintMessage(
        f"{feature.Label}: largest deviation from the ERBS at {len(pts)} vertices {top:.3g} (certified bound "
        f"{feature.CertificateBound:.3g}); colours blue 0 ... red {top:.3g}\n")
    return top
