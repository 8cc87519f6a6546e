"""Corner blends: ours (kernel.corner) against OCC's fillet of the same solid's edges at a vertex, in one run.

Cases (anchors.md 1.6): box corners with radii (2, 2, 2), (1, 1, 3), (1, 2, 3); Krasauskas's corner; the
pyramid apex with 4 edges (a wedge), 5 and 6 edges (regular pyramids, faces at 50 degrees to the axis),
r = 0.5; the 6-way pipe cross (three unit cylinders along x, y, z fused; the concave vertex
(1, 1, 1)/sqrt(2)) at r = 0.2 and 0.5.  OCC: BRepFilletAPI_MakeFillet on the edges at the vertex
(defaults).  Both are measured the same way, by OCC: along every edge shared by two faces that are new in
the result (blends, corner patches) or between a new face and one through the vertex, the tangent-plane
angle of the two faces at sampled points (G1 jump) and the edge tolerance (gap); plus the corner patch
poles and the time.  Ours: the corner job's own measure (occ_boundary_measure: OCC evaluation on both
sides of every shared boundary).  On the pipe cross the blends of the three edges run out at the edges'
far vertices (1, 1, -1)/sqrt(2) etc. into unfilleted edges, which are not G1 by design, so there OCC's
result is measured only within 0.7 of the vertex (half the distance to those vertices).

Writes ``bench/RESULTS_corners.md``.  Run: ``.venv/bin/python bench/bench_corners.py`` (about 12 s).
"""

from __future__ import annotations

import math
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from OCP.BRep import BRep_Tool  # noqa: E402
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface  # noqa: E402
from OCP.BRepCheck import BRepCheck_Analyzer  # noqa: E402
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet  # noqa: E402
from OCP.BRepLProp import BRepLProp_SLProps  # noqa: E402
from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse  # noqa: E402
from OCP.BRepBuilderAPI import (BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakePolygon,  # noqa: E402
                                BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing)
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeWedge  # noqa: E402
from OCP.GeomAbs import GeomAbs_BSplineSurface  # noqa: E402
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf  # noqa: E402
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt  # noqa: E402
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED  # noqa: E402
from OCP.TopExp import TopExp  # noqa: E402
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape  # noqa: E402
from OCP.TopoDS import TopoDS  # noqa: E402

from freecad_blendspline.backends import get_backend  # noqa: E402
from freecad_blendspline.job_corner import occ_boundary_measure  # noqa: E402
from kernel.corner import corner_blend  # noqa: E402
from kernel.quadrics import Cylinder, Plane  # noqa: E402

OCP_BACKEND = get_backend("ocp")


def _edges_at(shape, vertex, tol=1e-6):
    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, emap)
    out = []
    for i in range(1, emap.Extent() + 1):
        e = TopoDS.Edge_s(emap.FindKey(i))
        c = BRepAdaptor_Curve(e)
        ends = [np.array(c.Value(t).Coord()) for t in (c.FirstParameter(), c.LastParameter())]
        if min(np.linalg.norm(p - vertex) for p in ends) < tol:
            out.append((e, ends[0] if np.linalg.norm(ends[1] - vertex) < tol else ends[1]))
    return out


def _normal(face, point):
    surf = BRep_Tool.Surface_s(face)
    proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*map(float, point)), surf)
    u, v = proj.LowerDistanceParameters()
    props = BRepLProp_SLProps(BRepAdaptor_Surface(face, True), u, v, 1, 1e-9)
    if not props.IsNormalDefined():
        return None
    n = np.array(props.Normal().Coord())
    return -n if face.Orientation() == TopAbs_REVERSED else n


def _on_support(face, vertex) -> bool:
    """The face's surface passes through the vertex (a face the blends at the vertex are tangent to)."""
    surf = BRep_Tool.Surface_s(face)
    proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*map(float, vertex)), surf)
    return proj.NbPoints() > 0 and proj.LowerDistance() < 1e-7


def occ_measure(shape, fillet_faces, vertex, within=None):
    """(G1 jump in degrees, largest edge tolerance, poles of the fillet's B-spline faces) over the edges
    between two fillet faces, or between a fillet face and a face through the vertex (the support faces
    the blends must be tangent to); sharp edges where a blend runs out into other faces are not G1 edges.
    ``within``: only sample points at most that far from the vertex, and only edges with such points."""
    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, emap)
    g1, gap, poles, seen = 0.0, 0.0, 0, set()
    for i in range(1, emap.Extent() + 1):
        faces = [TopoDS.Face_s(f) for f in emap.FindFromIndex(i)]
        if len(faces) != 2:
            continue
        new = [any(f.IsSame(o) for o in fillet_faces) for f in faces]
        if not any(new) or not all(n or _on_support(f, vertex) for f, n in zip(faces, new)):
            continue
        e = TopoDS.Edge_s(emap.FindKey(i))
        c = BRepAdaptor_Curve(e)
        ts = np.linspace(c.FirstParameter(), c.LastParameter(), 23)[1:-1]
        pts = [np.array(c.Value(float(t)).Coord()) for t in ts]
        if within is not None:
            pts = [p for p in pts if np.linalg.norm(p - vertex) <= within]
            if not pts:
                continue
        gap = max(gap, BRep_Tool.Tolerance_s(e))
        for p in pts:
            n0, n1 = _normal(faces[0], p), _normal(faces[1], p)
            if n0 is None or n1 is None:
                continue
            g1 = max(g1, math.degrees(math.acos(min(1.0, abs(float(n0 @ n1))))))
        for f, is_new in zip(faces, new):
            key = f.__hash__()
            ad = BRepAdaptor_Surface(f, True)
            if is_new and key not in seen and ad.GetType() == GeomAbs_BSplineSurface:
                seen.add(key)
                poles += ad.BSpline().NbUPoles() * ad.BSpline().NbVPoles()
    return g1, gap, poles


def _faces(shape):
    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_FACE, TopAbs_EDGE, emap)
    return [TopoDS.Face_s(emap.FindKey(i)) for i in range(1, emap.Extent() + 1)]


def cases():
    box = BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0), 10.0, 10.0, 10.0).Shape()
    planes = (Plane((0, 0, 0), (-1, 0, 0)), Plane((0, 0, 0), (0, -1, 0)), Plane((0, 0, 0), (0, 0, -1)))
    # edge k joins faces k and k+1: (x=0, y=0) is the z-edge, (y=0, z=0) the x-edge, (z=0, x=0) the y-edge
    axes = {0: np.array([0, 0, 1.0]), 1: np.array([1.0, 0, 0]), 2: np.array([0, 1.0, 0])}
    out = []
    for radii in ((2.0, 2.0, 2.0), (1.0, 1.0, 3.0), (1.0, 2.0, 3.0)):
        out.append((f"box corner {radii}", box, np.zeros(3), planes, radii, (-1, -1, -1),
                    lambda e_dir, radii=radii: next(radii[k] for k, a in axes.items()
                                                    if abs(abs(e_dir @ a) - 1) < 1e-9), None))
    # Krasauskas's corner (canal_digest C): planes x = 3/2, y = 3/2, z = 1, radii 3/2 (the z-edge), 1 (the
    # x-edge) and 11/20 (the y-edge), the solid on the negative side of each
    kbox = BRepPrimAPI_MakeBox(gp_Pnt(-5.0, -5.0, -5.0), gp_Pnt(1.5, 1.5, 1.0)).Shape()
    kplanes = (Plane((1.5, 0, 0), (1, 0, 0)), Plane((0, 1.5, 0), (0, 1, 0)), Plane((0, 0, 1.0), (0, 0, 1)))
    kr = {0: 1.5, 1: 1.0, 2: 0.55}
    out.append(("Krasauskas corner (3/2, 1, 11/20)", kbox, np.array([1.5, 1.5, 1.0]), kplanes, (1.5, 1.0, 0.55),
                (-1, -1, -1), lambda e_dir: next(kr[k] for k, a in axes.items() if abs(abs(e_dir @ a) - 1) < 1e-9),
                None))
    wedge = BRepPrimAPI_MakeWedge(10.0, 10.0, 10.0, 5.0, 5.0, 5.0, 5.0).Shape()  # apex (5, 10, 5)
    apex = np.array([5.0, 10.0, 5.0])
    side = []
    for f in _faces(wedge):
        info = OCP_BACKEND.face_info(f)
        q = info["quadric"]
        if isinstance(q, Plane) and abs(q.signed_distance(apex)) < 1e-9:
            n = q.frame.z_dir * (-1.0 if info["reversed"] else 1.0)  # the solid's outward normal
            side.append(Plane(apex, n))
    ang = [math.atan2(p.frame.z_dir[2], p.frame.z_dir[0]) for p in side]
    side = [side[k] for k in np.argsort(ang)]
    out.append(("pyramid apex, 4 edges, r = 0.5", wedge, apex, tuple(side), (0.5,) * 4, (-1,) * 4, lambda e_dir: 0.5,
                None))
    for n in (5, 6):
        solid, normals = _pyramid(n)
        out.append((f"pyramid apex, {n} edges, r = 0.5", solid, np.zeros(3),
                    tuple(Plane((0, 0, 0), m) for m in normals), (0.5,) * n, (-1,) * n, lambda e_dir: 0.5, None))
    cross = _pipe_cross()
    vertex = np.full(3, 1.0 / math.sqrt(2.0))
    cyls = tuple(Cylinder((0, 0, 0), a, 1.0) for a in np.eye(3))
    for r in (0.2, 0.5):
        out.append((f"6-way pipe cross, r = {r}", cross, vertex, cyls, (r,) * 3, (1, 1, 1),
                    lambda e_dir, r=r: r, 0.7))
    return out


def _pyramid(n, beta=math.radians(50.0), height=10.0):
    """The regular n-sided pyramid with its apex at the origin, faces ``m_k . x = 0`` with outward
    normals m_k = (cos a_k sin beta, sin a_k sin beta, cos beta), a_k = 2 pi k / n, and base z = -height
    (sewn from planar faces).  Returns (solid, the m_k in order around the apex)."""
    normals = [np.array([math.cos(2 * math.pi * k / n) * math.sin(beta), math.sin(2 * math.pi * k / n) * math.sin(beta),
                         math.cos(beta)]) for k in range(n)]
    base = []
    for k in range(n):
        d = np.cross(normals[k], normals[(k + 1) % n])
        base.append(d * (-height / d[2]))             # edge k (faces k, k+1) meets the base here

    def face(pts):
        poly = BRepBuilderAPI_MakePolygon()
        for p in pts:
            poly.Add(gp_Pnt(*map(float, p)))
        poly.Close()
        return BRepBuilderAPI_MakeFace(poly.Wire(), True).Face()

    sew = BRepBuilderAPI_Sewing(1e-7)
    for k in range(n):
        sew.Add(face([np.zeros(3), base[(k - 1) % n], base[k]]))
    sew.Add(face(base[::-1]))
    sew.Perform()
    return BRepBuilderAPI_MakeSolid(TopoDS.Shell_s(sew.SewedShape())).Solid(), normals


def _pipe_cross(half_length=4.0):
    """Three unit cylinders along x, y and z through the origin, 2 half_length long, fused."""
    cyls = [BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(*map(float, -half_length * a)), gp_Dir(*map(float, a))), 1.0,
                                     2.0 * half_length).Shape() for a in np.eye(3)]
    return BRepAlgoAPI_Fuse(BRepAlgoAPI_Fuse(cyls[0], cyls[1]).Shape(), cyls[2]).Shape()


def main() -> None:
    t_run = time.perf_counter()
    rows = []
    for name, solid, vertex, quadrics, radii, sides, radius_of, within in cases():
        edges = _edges_at(solid, vertex)
        t0 = time.perf_counter()
        mk = BRepFilletAPI_MakeFillet(solid)
        for e, _ in edges:
            c = BRepAdaptor_Curve(e)
            d = np.array(c.DN(c.FirstParameter(), 1).Coord())
            mk.Add(float(radius_of(d / np.linalg.norm(d))), e)
        try:
            mk.Build()
            shape = mk.Shape() if mk.IsDone() else None
        except Exception:
            shape = None
        t_occ = time.perf_counter() - t0
        if shape is None:
            occ = ("failed", math.nan, math.nan, 0, False)
        else:
            fillet = [TopoDS.Face_s(f) for i in range(1, mk.NbSurfaces() + 1) for f in mk.NewFaces(i)]
            fillet += [f for f in _faces(shape) if not any(f.IsSame(g) for g in fillet)
                       and BRepAdaptor_Surface(f, True).GetType() == GeomAbs_BSplineSurface]  # corner patches
            g1, gap, poles = occ_measure(shape, fillet, vertex, within)
            occ = ("ok", g1, gap, poles, BRepCheck_Analyzer(shape).IsValid())
        t0 = time.perf_counter()
        try:
            corner = corner_blend(quadrics, radii, sides, near=vertex)
            t_ours = time.perf_counter() - t0
            gap_o, g1_o, _ = occ_boundary_measure(corner, OCP_BACKEND)
            ours = (corner.method, g1_o, gap_o, int(corner.corner_poles), t_ours)
        except Exception as exc:
            ours = (f"error: {type(exc).__name__}: {str(exc)[:60]}", math.nan, math.nan, 0, time.perf_counter() - t0)
        rows.append((name, occ, t_occ, ours))
        print(f"{name}: OCC G1 {occ[1]:.3g} deg gap {occ[2]:.2g} poles {occ[3]} {t_occ:.3f}s | ours {ours[0]} G1 "
              f"{ours[1]:.3g} deg gap {ours[2]:.2g} poles {ours[3]} {ours[4]:.3f}s", flush=True)
    lines = ["# Corner blends: ours against OCC's fillet of the same edges", "",
             "Generated by `bench/bench_corners.py`. G1 jump: largest tangent-plane angle across the shared edges "
             "of new faces (OCC: BRepLProp normals at 21 points per edge of its result; ours: OCC evaluation on "
             "both sides of every shared boundary of the kernel's corner). Gap: OCC's largest edge tolerance / "
             "our largest boundary distance measured by OCC. Poles: B-spline corner/blend poles (OCC: all new "
             "B-spline faces; ours: the corner patches). Time: OCC's whole fillet / our corner construction. "
             "Pipe cross: OCC's result measured only within 0.7 of the vertex (its blends run out at the edges' "
             "far vertices into unfilleted edges, which are not G1 by design).", "",
             "| case | OCC G1 (deg) | OCC gap | OCC poles | OCC valid | OCC s | ours | ours G1 (deg) | ours gap "
             "| ours corner poles | ours s |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, occ, t_occ, ours in rows:
        lines.append(f"| {name} | {occ[1]:.3g} | {occ[2]:.2g} | {occ[3]} | {occ[4]} | {t_occ:.3f} | {ours[0]} | "
                     f"{ours[1]:.3g} | {ours[2]:.2g} | {ours[3]} | {ours[4]:.3f} |")
    lines += ["", f"Whole run: {time.perf_counter() - t_run:.1f} s (`bench/bench_corners.py`, one process).", ""]
    with open(os.path.join(ROOT, "bench", "RESULTS_corners.md"), "w") as fh:
        fh.write("\n".join(lines))
    print("wrote bench/RESULTS_corners.md")


if __name__ == "__main__":
    main()
