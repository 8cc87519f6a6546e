"""Rolling-ball blends on a seeded set over all 15 quadric pairs: ours against OCC's fillet, in one run.

For each pair of surface types (plane, sphere, cylinder, cone, torus) and each seed, two OCC primitives
(a box for the plane, a sphere, a cylinder, a cone, a torus) are placed at random (seeded) so that they
overlap, fused (BRepAlgoAPI_Fuse), and one edge of their intersection is filleted by OCC
(BRepFilletAPI_MakeFillet, defaults).  The two faces at that edge are recognised as kernel quadrics
(the OCP backend's face_info); the ball sits in the narrower wedge of the edge (inside the solid at a
convex edge, outside at a concave one), so its side on each quadric follows from the solid's outward
normal against the quadric's own outward normal.  The same pair is
blended by ``kernel.rolling_ball.rolling_ball_blend`` (the spine component nearest the edge).  Both are
measured against the analytic quadrics (envelope error as in bench_blends.py), with poles and times.

Writes ``bench/RESULTS_blend_pairs.md``.  Run: ``.venv/bin/python bench/bench_blend_pairs.py [seeds]``.
"""

from __future__ import annotations

import itertools
import math
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface  # noqa: E402
from OCP.BRepCheck import BRepCheck_Analyzer  # noqa: E402
from OCP.BRepPrimAPI import (BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone, BRepPrimAPI_MakeCylinder,  # noqa: E402
                             BRepPrimAPI_MakeSphere, BRepPrimAPI_MakeTorus)
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt, gp_Vec  # noqa: E402
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE  # noqa: E402
from OCP.TopExp import TopExp  # noqa: E402
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape  # noqa: E402
from OCP.TopoDS import TopoDS  # noqa: E402

from bench.bench_blends import _fuse, occ_face_measures, occ_fillet  # noqa: E402
from freecad_blendspline.backends import get_backend  # noqa: E402
from kernel.envelope import envelope_error  # noqa: E402
from kernel.rolling_ball import rolling_ball_blend  # noqa: E402

TYPES = ("plane", "sphere", "cylinder", "cone", "torus")
BACKEND = get_backend("ocp")


def _unit(rng, tilt):
    v = np.array([rng.normal() * tilt, rng.normal() * tilt, 1.0])
    return v / np.linalg.norm(v)


def _ax(p, d):
    return gp_Ax2(gp_Pnt(*map(float, p)), gp_Dir(*map(float, d)))


def primitive(kind: str, rng, centre):
    """A solid whose main face is of the given kind, near centre, randomly oriented."""
    c = np.asarray(centre, float) + rng.normal(size=3) * 0.4
    d = _unit(rng, 0.6) * rng.choice([-1.0, 1.0]) if kind != "plane" else _unit(rng, 0.3)
    if kind == "plane":  # a slab below the plane through c with normal d (a rotated box)
        ax = _ax(c - 10.0 * d, d)
        return BRepPrimAPI_MakeBox(gp_Ax2(gp_Pnt(*(c - 10.0 * d + (-15) * np.array(ax.XDirection().Coord())
                                                     + (-15) * np.array(ax.YDirection().Coord()))),
                                          ax.Direction(), ax.XDirection()), 30.0, 30.0, 10.0).Shape()
    if kind == "sphere":
        return BRepPrimAPI_MakeSphere(gp_Pnt(*c), float(rng.uniform(3.0, 5.0))).Shape()
    if kind == "cylinder":
        h = 16.0
        return BRepPrimAPI_MakeCylinder(_ax(c - 0.5 * h * d, d), float(rng.uniform(1.5, 3.0)), h).Shape()
    if kind == "cone":
        h = 12.0
        return BRepPrimAPI_MakeCone(_ax(c - 0.5 * h * d, d), float(rng.uniform(3.5, 5.0)), 0.0, h).Shape()
    return BRepPrimAPI_MakeTorus(_ax(c, d), float(rng.uniform(4.0, 5.0)), float(rng.uniform(1.2, 1.8))).Shape()


def _same(q0, q1) -> bool:
    """Two recognised quadrics that are one surface (points of one on the other, same type)."""
    if q0.kind != q1.kind:
        return False
    pts = q0.point(np.array([0.1, 1.3, 2.9, 4.4]), np.array([0.2, 0.7, 0.4, 1.1]))  # v > 0: on a cone's nappe
    return bool(np.max(np.abs(q1.signed_distance(pts))) <= 1e-9 * max(1.0, float(np.max(np.abs(pts)))))


def _intersection_edges(shape, kinds):
    """Edges of the fused solid between a face of kind kinds[0] and one of kinds[1] (not caps: a plane
    only counts for the 'plane' primitive), with their two faces."""
    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, emap)
    out = []
    for i in range(1, emap.Extent() + 1):
        faces = [TopoDS.Face_s(f) for f in emap.FindFromIndex(i)]
        if len(faces) != 2:
            continue
        infos = [BACKEND.face_info(f) for f in faces]
        got = [inf["surface"] for inf in infos]
        if sorted(got) != sorted(kinds) or any(inf["quadric"] is None for inf in infos):
            continue
        if got != list(kinds):
            faces, infos = faces[::-1], infos[::-1]
        q0, q1 = infos[0]["quadric"], infos[1]["quadric"]
        if _same(q0, q1):
            continue  # two faces of one surface (split by the fuse)
        out.append((TopoDS.Edge_s(emap.FindKey(i)), faces, infos))
    return out


def _outward(face, info, point) -> np.ndarray:
    """The solid's outward unit normal of the face at (near) point."""
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.BRep import BRep_Tool

    surf = BRep_Tool.Surface_s(face)
    proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*map(float, point)), surf)
    u, v = proj.LowerDistanceParameters()
    p, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    surf.D1(u, v, p, du, dv)
    n = np.cross(du.Coord(), dv.Coord())
    n /= np.linalg.norm(n)
    return -n if info["reversed"] else n


def _sides(solid, faces, infos, point) -> tuple[int, int]:
    """The ball's side on each quadric: the ball sits in the wedge of the edge narrower than a half
    turn, inside the solid at a convex edge (a fillet removes material), outside at a concave one."""
    from OCP.BRepClass3d import BRepClass3d_SolidClassifier
    from OCP.TopAbs import TopAbs_IN

    n = [_outward(f, inf, point) for f, inf in zip(faces, infos)]
    # a point outside face 0's tangent plane and inside face 1's: in the material only at a concave
    # edge (material = union of the two sides), in the air at a convex one (material = intersection)
    d = n[0] - n[1]
    probe = point + 1e-3 * d / np.linalg.norm(d)
    convex = BRepClass3d_SolidClassifier(solid, gp_Pnt(*map(float, probe)), 1e-9).State() != TopAbs_IN
    out = []
    for nk, inf in zip(n, infos):
        along = 1 if float(nk @ inf["quadric"].normal(point)) > 0 else -1
        out.append(-along if convex else along)
    return out[0], out[1]


def run_case(k0, k1, seed, radius):
    rng = np.random.default_rng(seed)
    a = primitive(k0, rng, (0, 0, 0))
    b = primitive(k1, rng, (0, 0, 3.0) if k0 == "plane" else (1.5, 0.5, 2.0))
    solid = _fuse(a, b)
    edges = _intersection_edges(solid, (k0, k1))
    if not edges:
        return None
    edge, faces, infos = max(edges, key=lambda e: BRepAdaptor_Curve(e[0]).LastParameter()
                             - BRepAdaptor_Curve(e[0]).FirstParameter())
    quadrics = (infos[0]["quadric"], infos[1]["quadric"])
    c = BRepAdaptor_Curve(edge)
    mid = np.array(c.Value(0.5 * (c.FirstParameter() + c.LastParameter())).Coord())
    sides = _sides(solid, faces, infos, mid)
    t_occ = math.inf
    for _ in range(2):
        shape, ffaces, t = occ_fillet(solid, [edge], radius)
        t_occ = min(t_occ, t)
    if shape is None or not ffaces:
        occ = ("failed", "-", math.nan, t_occ, False)
    else:
        meas = [occ_face_measures(f, quadrics, radius, sides) for f in ffaces]
        occ = (meas[0][0], meas[0][2], max(m[3] for m in meas), t_occ, BRepCheck_Analyzer(shape).IsValid())
    box = (mid - 25.0, mid + 25.0)
    try:
        t_ours = math.inf
        for _ in range(2):
            t0 = time.perf_counter()
            blend = rolling_ball_blend(quadrics, radius, sides, bounds=box, near=mid, with_max_radius=False)
            t_ours = min(t_ours, time.perf_counter() - t0)
        err = max(envelope_error(f.surface, quadrics, radius, sides, 40)[0] for f in blend.faces)
        f0 = blend.faces[0]
        ours = (f"{f0.kind} ({'exact' if blend.exact else 'certified'})", "x".join(map(str, f0.surface.shape)),
                err, t_ours, blend.configuration)
    except Exception as exc:  # reported, not hidden
        ours = (f"error: {type(exc).__name__}: {str(exc)[:50]}", "-", math.nan, math.nan, "-")
    return occ, ours, sides


def main() -> None:
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    radius = 0.5
    rows = []
    for k0, k1 in itertools.combinations_with_replacement(TYPES, 2):
        for seed in range(seeds):
            got = run_case(k0, k1, 1000 * TYPES.index(k0) + 100 * TYPES.index(k1) + seed, radius)
            if got is None:
                rows.append((f"{k0}-{k1}", seed, None, None, None))
                print(f"{k0}-{k1} seed {seed}: no intersection edge", flush=True)
                continue
            occ, ours, sides = got
            rows.append((f"{k0}-{k1}", seed, occ, ours, sides))
            print(f"{k0}-{k1} seed {seed} sides {sides}: OCC {occ[0]} {occ[1]} err {occ[2]:.2g} | ours {ours[0]} "
                  f"{ours[1]} err {ours[2]:.2g}", flush=True)
    lines = ["# Rolling-ball blends on a seeded set over the 15 quadric pairs: ours against OCC's fillet", "",
             f"Generated by `bench/bench_blend_pairs.py {seeds}` (radius {radius}; primitives placed at random with "
             "fixed seeds, fused, one intersection edge filleted by OCC with its defaults; the same two faces "
             "blended by ours). Envelope error against the analytic quadrics, max over 40x40 samples per face; "
             "times are the best of 2 runs (ours: the blend surfaces with their certificate and pcurves; OCC: the "
             "whole fillet).", "",
             "| pair | seed | ball side | OCC surface | OCC poles | OCC envelope error | OCC valid | OCC s | ours "
             "| configuration | ours poles | ours envelope error | ours s | error ratio OCC/ours |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    ratios, done, ours_ok, occ_ok = [], 0, 0, 0
    for name, seed, occ, ours, sides in rows:
        if occ is None:
            lines.append(f"| {name} | {seed} | - | no intersection edge | | | | | | | | | | |")
            continue
        done += 1
        ours_ok += int(math.isfinite(ours[2]) and ours[2] <= 1e-6)
        occ_ok += int(math.isfinite(occ[2]) and occ[2] <= 1e-6)
        ratio = occ[2] / max(ours[2], 1e-16) if math.isfinite(occ[2]) and math.isfinite(ours[2]) else math.nan
        if math.isfinite(ratio):
            ratios.append(ratio)
        lines.append(f"| {name} | {seed} | {list(sides)} | {occ[0]} | {occ[1]} | {occ[2]:.2g} | {occ[4]} | {occ[3]:.3f} "
                     f"| {ours[0]} | {ours[4]} | {ours[1]} | {ours[2]:.2g} | {ours[3]:.3f} | {ratio:.2g} |")
    med = float(np.median(ratios)) if ratios else math.nan
    lines += ["", f"Summary: {done} cases; envelope error <= 1e-6: ours {ours_ok}, OCC {occ_ok}; median error ratio "
              f"OCC/ours {med:.2g}.", ""]
    with open(os.path.join(ROOT, "bench", "RESULTS_blend_pairs.md"), "w") as fh:
        fh.write("\n".join(lines))
    print(lines[-2])
    print("wrote bench/RESULTS_blend_pairs.md")


if __name__ == "__main__":
    main()
