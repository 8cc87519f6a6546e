"""The demo's pictures, off-screen (matplotlib's Agg backend; OCP for the mesh).

* :func:`render_part`: the solid triangulated by OCC (``BRepMesh_IncrementalMesh``), drawn in
  orthographic views: back faces culled (the triangles' outward normals, from the faces'
  orientation), the rest painted far to near (the painter's algorithm), Lambert-shaded with a
  little specular light; faces in ``colours`` (face index -> class) are coloured by class.
* :func:`plot_deviation`: envelope errors over a face's (u, v) domain, one panel per face, on a
  log scale.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

__all__ = ["mesh_faces", "render_part", "plot_deviation", "FACE_COLOURS"]

FACE_COLOURS = {
    "part": ((0.70, 0.74, 0.80), "faces of the part"),
    "exact": ((0.95, 0.55, 0.15), "blends: exact (torus, cylinder, sphere corner)"),
    "fitted": ((0.80, 0.20, 0.60), "blends: fitted and certified"),
}


def mesh_faces(shape: Any, linear: float = 0.05, angular: float = 0.2) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per face of ``shape`` (in ``TopExp_Explorer`` order) its mesh: (nodes (m, 3), triangles (k, 3)),
    the triangles oriented with the face (outward for a solid's faces)."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    BRepMesh_IncrementalMesh(shape, linear, False, angular, True)
    out = []
    exp = TopExp_Explorer(shape, TopAbs_FACE)
    while exp.More():
        face = TopoDS.Face_s(exp.Current())
        exp.Next()
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        if tri is None:
            out.append((np.zeros((0, 3)), np.zeros((0, 3), dtype=int)))
            continue
        trsf = loc.Transformation()
        nodes = np.array([tri.Node(i).Transformed(trsf).Coord() for i in range(1, tri.NbNodes() + 1)])
        tris = np.array([tri.Triangle(i).Get() for i in range(1, tri.NbTriangles() + 1)], dtype=int) - 1
        if face.Orientation() == TopAbs_REVERSED:
            tris = tris[:, [0, 2, 1]]
        out.append((nodes, tris))
    return out


def _camera(azimuth_deg: float, elevation_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(right, up, forward) of an orthographic camera looking at the part from the given azimuth
    (about z, from +x) and elevation."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    eye = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    forward = -eye
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return right, up, forward


def _draw_view(ax: Any, meshes, classes: Sequence[str], azimuth: float, elevation: float) -> None:
    from matplotlib.collections import PolyCollection

    right, up, forward = _camera(azimuth, elevation)
    light = -0.45 * forward + 0.75 * up - 0.45 * right   # towards the light: above, left, behind the viewer
    light /= np.linalg.norm(light)
    half = light - forward                                 # Blinn's half vector (the viewer is at -forward)
    half /= np.linalg.norm(half)
    polys, depth, colours = [], [], []
    for (nodes, tris), cls in zip(meshes, classes):
        if len(tris) == 0:
            continue
        p = nodes[tris]                                   # (k, 3, 3)
        n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        size = np.linalg.norm(n, axis=1)
        keep = (size > 0) & ((n @ forward) < 0)            # facing the camera
        if not keep.any():
            continue
        p, n = p[keep], n[keep] / size[keep, None]
        lambert = np.clip(n @ light, 0.0, 1.0)
        spec = np.clip(n @ half, 0.0, 1.0) ** 40
        base = np.array(FACE_COLOURS[cls][0])
        rgb = np.clip(base[None, :] * (0.38 + 0.62 * lambert[:, None]) + 0.22 * spec[:, None], 0.0, 1.0)
        polys.append(np.stack([p @ right, p @ up], axis=-1))
        depth.append((p @ forward).mean(axis=1))
        colours.append(rgb)
    polys, depth, colours = np.concatenate(polys), np.concatenate(depth), np.concatenate(colours)
    order = np.argsort(-depth)                             # far first
    coll = PolyCollection(polys[order], facecolors=colours[order], edgecolors=colours[order], linewidths=0.15,
                          antialiaseds=False)
    ax.add_collection(coll)
    lo, hi = polys.reshape(-1, 2).min(axis=0), polys.reshape(-1, 2).max(axis=0)
    pad = 0.03 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()


def render_part(shape: Any, classes: Sequence[str], path: str, title: str,
                views: Sequence[tuple[str, float, float]] = (("from the front left", -62.0, 32.0),
                                                             ("from the back right", 118.0, 32.0)),
                note: str = "") -> int:
    """Write the shaded views of ``shape`` to ``path`` (PNG); ``classes[i]`` is the colour class of
    face i (:data:`FACE_COLOURS`).  Returns the number of triangles."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.patches import Patch

    meshes = mesh_faces(shape)
    if len(meshes) != len(classes):
        raise ValueError(f"{len(classes)} face classes for {len(meshes)} faces")
    fig = Figure(figsize=(16, 7.2), dpi=100)
    FigureCanvasAgg(fig)
    for k, (name, az, el) in enumerate(views):
        ax = fig.add_subplot(1, len(views), k + 1)
        _draw_view(ax, meshes, classes, az, el)
        ax.set_title(name, fontsize=11)
    used = [c for c in FACE_COLOURS if c in set(classes)]
    fig.legend(handles=[Patch(color=FACE_COLOURS[c][0], label=FACE_COLOURS[c][1]) for c in used],
               loc="lower center", ncol=len(used), fontsize=11, frameon=False)
    fig.suptitle(title, fontsize=13)
    if note:
        fig.text(0.5, 0.06, note, ha="center", fontsize=10, color="0.3")
    fig.subplots_adjust(left=0.01, right=0.99, top=0.90, bottom=0.10, wspace=0.02)
    fig.savefig(path)
    return int(sum(len(t) for _, t in meshes))


def plot_deviation(panels: Sequence[dict], path: str, title: str) -> None:
    """Write the envelope error maps to ``path`` (PNG): each panel ``{"u", "v", "error" (nu, nv) with
    NaN off the face, "title"}``, coloured by log10 of the error."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=(6.4 * len(panels), 5.4), dpi=100)
    FigureCanvasAgg(fig)
    for k, panel in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), k + 1)
        err = np.asarray(panel["error"], dtype=float)
        shown = np.log10(np.maximum(err, 1e-17))
        mesh = ax.pcolormesh(panel["u"], panel["v"], shown.T, shading="nearest", cmap="viridis")
        cb = fig.colorbar(mesh, ax=ax)
        cb.set_label("log10 envelope error")
        along = panel.get("along")
        ax.set_xlabel({"u": "u (along the blend)", "v": "u (across the blend)"}.get(along, "u"))
        ax.set_ylabel({"u": "v (across the blend)", "v": "v (along the blend)"}.get(along, "v"))
        ax.set_title(panel["title"], fontsize=10)
    fig.suptitle(title, fontsize=12)
    fig.subplots_adjust(left=0.07, right=0.97, top=0.82, bottom=0.12, wspace=0.3)
    fig.savefig(path)
