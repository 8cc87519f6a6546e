"""The demo's measurements of blend faces, the same for ours and for OCC's fillet (OCP only).

* **Envelope error** (JOBS.md ``blend``): on a grid of the face's (u, v) domain, at the points
  inside the face (``BRepTopAdaptor_FClass2d``), the point ``p`` and unit normal ``n`` from OCC's
  ``BRepAdaptor_Surface::D1``; the ball centre ``c = p + s r n`` must be at distance ``r`` from each
  adjacent analytic surface: error ``max_k | |d_k(c)| - r |``, ``d_k`` the exact signed distance of
  the kernel quadric.  The side ``s = +-1`` is one choice per face (the one with the smaller median),
  since a face's normal orientation is arbitrary.
* **G1 jump**: along every edge of the face that bounds two faces, at points of the edge, the angle
  between the two faces' normals (``BRepGProp_Face::Normal`` at the edge's pcurve on each face, so
  orientations count): 0 for a tangent-continuous join.  The demo counts the neighbours the blend
  should be tangent to (its adjacent surfaces, other blend faces), not an end cap it cuts.
* **Poles**: of a B-spline face its pole grid; of an analytic face (OCC's torus, cylinder, sphere)
  the pole grid of its exact rational NURBS (``Quadric.to_nurbs`` over the face's (u, v) bounds).
* **New faces** of a blend: the faces of the result that do not lie on a surface of the input's faces.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

__all__ = ["face_grid", "envelope_errors", "envelope_error", "g1_jump_deg", "face_poles", "new_faces",
           "face_kind", "occ_fillet", "sample_points", "on_surfaces"]


def face_grid(face: Any, n: int = 24) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(u, v, points, normals, inside)`` on an ``n x n`` grid of the face's (u, v) bounds: points and
    unit normals (n, n, 3), ``inside`` (n, n) true where the point is on the face and its normal defined."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepTools import BRepTools
    from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
    from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec
    from OCP.TopAbs import TopAbs_OUT

    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    # a hair inside the bounds: the corners of a trimmed domain are on the boundary
    du, dv = 1e-9 * (u1 - u0), 1e-9 * (v1 - v0)
    us, vs = np.linspace(u0 + du, u1 - du, n), np.linspace(v0 + dv, v1 - dv, n)
    adaptor = BRepAdaptor_Surface(face, True)
    classifier = BRepTopAdaptor_FClass2d(face, 1e-9)
    pts, d_u, d_v = np.zeros((n, n, 3)), np.zeros((n, n, 3)), np.zeros((n, n, 3))
    on = np.zeros((n, n), dtype=bool)
    p, d1u, d1v = gp_Pnt(), gp_Vec(), gp_Vec()
    for i, u in enumerate(us):
        for j, v in enumerate(vs):
            if classifier.Perform(gp_Pnt2d(float(u), float(v))) == TopAbs_OUT:
                continue
            adaptor.D1(float(u), float(v), p, d1u, d1v)
            pts[i, j], d_u[i, j], d_v[i, j], on[i, j] = p.Coord(), d1u.Coord(), d1v.Coord(), True
    c = np.cross(d_u, d_v)
    size = np.linalg.norm(c, axis=-1)
    # a pole of the parametrisation (a sphere's apex, a corner patch's collapsed edge) has no normal, and
    # next to it the normal from d_u x d_v carries the rounding of a vanishing derivative: points where a
    # derivative is below 1e-4 of its largest on the face are left out
    lu, lv = np.linalg.norm(d_u, axis=-1), np.linalg.norm(d_v, axis=-1)
    regular = (lu > 1e-4 * max(float(lu[on].max(initial=0.0)), 1e-300)) & (
        lv > 1e-4 * max(float(lv[on].max(initial=0.0)), 1e-300))
    inside = on & regular & (size > 1e-12 * np.maximum(lu * lv, 1e-300))
    nrm = np.where(inside[..., None], c / np.where(size > 0, size, 1.0)[..., None], 0.0)
    return us, vs, pts, nrm, inside


def envelope_errors(points: np.ndarray, normals: np.ndarray, surfaces: Sequence[Any], radius: float) -> np.ndarray:
    """Per point ``max_k | |d_k(p + s r n)| - r |`` for the side ``s`` with the smaller median (module
    docstring); ``points`` and ``normals`` (m, 3), ``surfaces`` kernel quadrics."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    normals = np.asarray(normals, dtype=float).reshape(-1, 3)
    if len(points) == 0:
        return np.zeros(0)
    best = None
    for s in (1.0, -1.0):
        c = points + s * radius * normals
        err = np.max([np.abs(np.abs(q.signed_distance(c)) - radius) for q in surfaces], axis=0)
        if best is None or float(np.median(err)) < float(np.median(best)):
            best = err
    return best


def envelope_error(face: Any, surfaces: Sequence[Any], radius: float, n: int = 24) -> tuple[float, int]:
    """(largest envelope error, number of samples) of the face against ``surfaces`` and ``radius``."""
    _, _, pts, nrm, inside = face_grid(face, n)
    err = envelope_errors(pts[inside], nrm[inside], surfaces, radius)
    return (float(err.max()) if len(err) else math.nan), int(inside.sum())


def _edge_face_map(shape: Any):
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape
    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, emap)
    return emap


def g1_jump_deg(shape: Any, face: Any, samples: int = 9, emap: Any = None, neighbour: Any = None) -> float:
    """The largest angle (degrees) between the normals of ``face`` and of its neighbour across each
    of its edges that bounds two faces of ``shape`` (module docstring), counting only the neighbours
    for which ``neighbour(face)`` is true (default all); 0 when there are none."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d
    from OCP.BRepGProp import BRepGProp_Face
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS
    from OCP.gp import gp_Pnt, gp_Vec

    emap = _edge_face_map(shape) if emap is None else emap
    worst = 0.0
    exp = TopExp_Explorer(face, TopAbs_EDGE)
    seen = []
    while exp.More():
        edge = TopoDS.Edge_s(exp.Current())
        exp.Next()
        if any(edge.IsSame(e) for e in seen):
            continue   # a seam appears twice in the face
        seen.append(edge)
        if not emap.Contains(edge):
            continue
        others = [TopoDS.Face_s(f) for f in emap.FindFromKey(edge)]
        others = [f for f in others if not f.IsSame(face)]
        if len(others) != 1:
            continue   # a seam, or a free edge
        if neighbour is not None and not neighbour(others[0]):
            continue
        pair = (face, others[0])
        curves = [BRepAdaptor_Curve2d(edge, f) for f in pair]
        t0, t1 = curves[0].FirstParameter(), curves[0].LastParameter()
        for t in np.linspace(t0, t1, samples + 2)[1:-1]:
            normals = []
            for f, c in zip(pair, curves):
                uv = c.Value(float(t))
                p, nv = gp_Pnt(), gp_Vec()
                BRepGProp_Face(f).Normal(uv.X(), uv.Y(), p, nv)
                normals.append(np.array(nv.Coord()) / max(nv.Magnitude(), 1e-300))
            cos = float(np.clip(normals[0] @ normals[1], -1.0, 1.0))
            sin = float(np.linalg.norm(np.cross(normals[0], normals[1])))
            worst = max(worst, math.degrees(math.atan2(sin, cos)))
    return worst


def face_kind(backend: Any, face: Any) -> str:
    """OCC's surface type of the face: plane, cylinder, cone, sphere, torus, bspline (rational or not)."""
    info = backend.face_info(face)
    if info["surface"] == "bspline" and info["nurbs"] is not None and info["nurbs"].is_rational:
        return "rational bspline"
    return info["surface"]


def face_poles(backend: Any, face: Any) -> tuple[int, int, int, int]:
    """(poles u, poles v, degree u, degree v) of the face's NURBS (module docstring)."""
    info = backend.face_info(face)
    if info["nurbs"] is not None:
        s = info["nurbs"]
    elif info["quadric"] is not None:
        from OCP.BRepTools import BRepTools
        u0, u1, v0, v1 = BRepTools.UVBounds_s(face)   # the face's own, not its surface's natural bounds
        (nu0, nu1), (nv0, nv1) = info["quadric"].natural_bounds
        # OCC's bounds may pass a finite natural bound (a sphere's latitude pi/2) by rounding
        u0, u1 = _snap(u0, nu0), _snap(u1, nu1)
        v0, v1 = _snap(v0, nv0), _snap(v1, nv1)
        s = info["quadric"].to_nurbs((u0, u1), (v0, v1))
    else:
        raise ValueError(f"a face of kind {info['surface']} has no NURBS form here")
    return int(s.shape[0]), int(s.shape[1]), int(s.degree[0]), int(s.degree[1])


def _snap(x: float, bound: float) -> float:
    return bound if math.isfinite(bound) and abs(x - bound) <= 1e-9 * max(1.0, abs(bound)) else x


def sample_points(face: Any, n: int = 5) -> np.ndarray:
    """Points inside the face (of an n x n grid of its (u, v) bounds, a finer one if none)."""
    _, _, pts, _, inside = face_grid(face, n)
    if not inside.any():
        _, _, pts, _, inside = face_grid(face, 4 * n)
    return pts[inside]


def on_surfaces(face: Any, surfaces: Sequence[Any], scale: float) -> bool:
    """Whether the face lies on one of ``surfaces`` (its sampled inside points within 1e-9 of the
    model size ``scale``)."""
    pts = sample_points(face)
    return len(pts) > 0 and any(float(np.max(np.abs(q.signed_distance(pts)))) <= 1e-9 * scale for q in surfaces)


def new_faces(backend: Any, before: Any, after: Any, scale: float) -> list:
    """The faces of ``after`` that do not lie on the surface of a face of ``before`` (sampled inside
    points off every such surface by more than 1e-9 of the model size)."""
    surfaces = []
    for f in backend.faces(before):
        q = backend.face_info(f)["quadric"]
        if q is not None and not any(q == s for s in surfaces):
            surfaces.append(q)
    return [f for f in backend.faces(after) if len(sample_points(f)) and not on_surfaces(f, surfaces, scale)]


def occ_fillet(shape: Any, edges_radii: Sequence[tuple[Any, float]]) -> tuple[Any, str | None]:
    """OCC's ``BRepFilletAPI_MakeFillet`` of ``shape`` on each (edge, radius): (result, None) or
    (None, why it failed)."""
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
    maker = BRepFilletAPI_MakeFillet(shape)
    for edge, r in edges_radii:
        maker.Add(float(r), edge)
    try:
        maker.Build()
    except Exception as exc:  # OCC raises Standard_Failure subclasses
        return None, f"BRepFilletAPI_MakeFillet raised {type(exc).__name__}: {exc}"
    if not maker.IsDone():
        return None, "BRepFilletAPI_MakeFillet failed (IsDone false)"
    return maker.Shape(), None
