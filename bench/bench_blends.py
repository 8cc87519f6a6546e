"""Rolling-ball blends: ours against OCC's fillet (BRepFilletAPI_MakeFillet) on the same faces, in one run.

For each named configuration of anchors.md 1.6 (and a few more) a solid is built with OCC (boxes,
cylinders, cones and spheres fused by BRepAlgoAPI_Fuse), the edge between the two quadric faces is
filleted by OCC with its defaults, and the same two quadrics are blended by
``kernel.rolling_ball.rolling_ball_blend``.  Both results are measured the same way, against the exact
analytic quadrics: the envelope error (for sampled surface points p with unit normal n, the ball
centre p + s r n must be at distance r from both quadrics; s the side that fits), plus poles, degree,
surface type and time (best of 3 runs each).  OCC's result is also checked with BRepCheck_Analyzer.

The same fillet is also made through FreeCAD 0.20's OCCT 7.6 (``makeFillet``, in a subprocess) and measured
the same way.

Writes ``bench/RESULTS_blends.md``.  Run: ``.venv/bin/python bench/bench_blends.py``.
"""

from __future__ import annotations

import math
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)  # the checkout

from OCP.BRep import BRep_Tool  # noqa: E402
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface  # noqa: E402
from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse  # noqa: E402
from OCP.BRepCheck import BRepCheck_Analyzer  # noqa: E402
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet  # noqa: E402
from OCP.BRepPrimAPI import (BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone,  # noqa: E402
                             BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere)
from OCP.BRepTools import BRepTools  # noqa: E402
from OCP.Geom import Geom_BSplineSurface  # noqa: E402
from OCP.GeomAbs import GeomAbs_BSplineSurface, GeomAbs_Torus  # noqa: E402
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d  # noqa: E402
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt, gp_Pnt2d, gp_Vec  # noqa: E402
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_OUT  # noqa: E402
from OCP.TopExp import TopExp  # noqa: E402
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape  # noqa: E402
from OCP.TopoDS import TopoDS  # noqa: E402

from freecad_blendspline.backends import get_backend  # noqa: E402
from kernel.envelope import envelope_error  # noqa: E402
from kernel.quadrics import Cone, Cylinder, Plane, Sphere  # noqa: E402
from kernel.rolling_ball import rolling_ball_blend  # noqa: E402

SAMPLES = 40  # per direction and face, for both sides
REPEAT = 3  # times are the best of REPEAT runs


def _ax(origin, direction):
    return gp_Ax2(gp_Pnt(*map(float, origin)), gp_Dir(*map(float, direction)))


def _fuse(a, b):
    op = BRepAlgoAPI_Fuse(a, b)
    op.Build()
    return op.Shape()


def _edges_near(shape, predicate):
    """Edges of the shape whose sampled points all satisfy predicate(point)."""
    out = []
    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, emap)
    for i in range(1, emap.Extent() + 1):
        edge = TopoDS.Edge_s(emap.FindKey(i))
        c = BRepAdaptor_Curve(edge)
        ts = np.linspace(c.FirstParameter(), c.LastParameter(), 7)
        pts = [np.array(c.Value(float(t)).Coord()) for t in ts]
        if all(predicate(p) for p in pts):
            out.append(edge)
    return out


def occ_fillet(shape, edges, radius):
    t0 = time.perf_counter()
    mk = BRepFilletAPI_MakeFillet(shape)
    for e in edges:
        mk.Add(float(radius), e)
    try:
        mk.Build()
    except Exception:  # OCC throws Standard_Failure for some inputs ("no suitable edges", ...)
        return None, [], time.perf_counter() - t0
    seconds = time.perf_counter() - t0
    if not mk.IsDone():
        return None, [], seconds
    faces = []
    for i in range(1, mk.NbSurfaces() + 1):
        lst = mk.NewFaces(i)
        for f in lst:
            faces.append(TopoDS.Face_s(f))
    return mk.Shape(), faces, seconds


def occ_face_measures(face, quadrics, radius, sides):
    """(surface type, degree, poles, envelope error) of an OCC fillet face."""
    ad = BRepAdaptor_Surface(face, True)
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    kind = ad.GetType()
    degree, poles = "-", "-"
    if kind == GeomAbs_BSplineSurface:
        bs = ad.BSpline()
        degree = f"({bs.UDegree()},{bs.VDegree()})"
        poles = f"{bs.NbUPoles()}x{bs.NbVPoles()}"
        name = "rational BSpline" if (bs.IsURational() or bs.IsVRational()) else "BSpline"
    elif kind == GeomAbs_Torus:
        name = "Toroid"
    else:
        name = str(kind).split(".")[-1].replace("GeomAbs_", "")
    pts, nrm = [], []
    p, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    inside = BRepTopAdaptor_FClass2d(face, 1e-9)
    for u in np.linspace(u0, u1, SAMPLES):
        for v in np.linspace(v0, v1, SAMPLES):
            if inside.Perform(gp_Pnt2d(float(u), float(v))) == TopAbs_OUT:
                continue  # only points of the face itself (its surface may extend beyond its edges)
            ad.D1(float(u), float(v), p, du, dv)
            pts.append(np.array(p.Coord()))
            nrm.append(np.cross(np.array(du.Coord()), np.array(dv.Coord())))
    pts, nrm = np.array(pts), np.array(nrm)
    nn = np.linalg.norm(nrm, axis=1)
    # a collapsed section (where the faces become tangent) has no reliable normal: skip those samples,
    # as kernel.envelope does for ours (it takes the normal next to them instead)
    keep = nn > 1e-6 * nn.max()
    pts, nrm = pts[keep], nrm[keep] / nn[keep, None]
    per_sign = []
    for s in (1.0, -1.0):
        c = pts + s * radius * nrm
        per_sign.append(np.max([np.abs(q.signed_distance(c) - sd * radius) for q, sd in zip(quadrics, sides)], axis=0))
    # the ball side of the face: the sign that fits at most samples (the median), then the largest error
    side = min(per_sign, key=np.median)
    return name, degree, poles, float(np.max(side))


_FREECAD_FILLET = r"""
import json, sys, time
sys.path.append(sys.argv[1])
import FreeCAD, Part
src, mids_path, radius, out = sys.argv[2], sys.argv[3], float(sys.argv[4]), sys.argv[5]
shape = Part.read(src)
mids = json.load(open(mids_path))
def near(e):
    q = e.valueAt(0.5 * (e.FirstParameter + e.LastParameter))
    return any(abs(q.x - m[0]) + abs(q.y - m[1]) + abs(q.z - m[2]) < 1e-6 for m in mids)
edges = [e for e in shape.Edges if near(e)]
t0 = time.perf_counter()
try:
    res = shape.makeFillet(radius, edges)
    ok = True
except Exception as exc:
    ok, res = False, None
dt = time.perf_counter() - t0
if ok:
    res.exportBrep(out)
print(json.dumps({"ok": ok, "edges": len(edges), "seconds": dt, "valid": bool(ok and res.isValid())}))
"""


def freecad_fillet(shape, edges, radius, quadrics, sides):
    """The same fillet through FreeCAD 0.20's OCCT 7.6 (``Part.Shape.makeFillet``, in a subprocess: the two
    OCCTs are not mixed in one process for this), measured like OCC's: (surface kinds, envelope error of
    the fillet faces: the result's faces near the edges on neither quadric, validity, seconds)."""
    import json
    import subprocess
    import tempfile

    from OCP.BRepTools import BRepTools as _BT

    lib = "/usr/lib/freecad-python3/lib"
    with tempfile.TemporaryDirectory() as d:
        src, mids, out = os.path.join(d, "in.brep"), os.path.join(d, "mids.json"), os.path.join(d, "out.brep")
        _BT.Write_s(shape, src)
        pts = []
        for e in edges:
            c = BRepAdaptor_Curve(e)
            pts.append(list(c.Value(0.5 * (c.FirstParameter() + c.LastParameter())).Coord()))
        with open(mids, "w") as fh:
            json.dump(pts, fh)
        proc = subprocess.run([sys.executable, "-c", _FREECAD_FILLET, lib, src, mids, str(radius), out],
                              capture_output=True, text=True, timeout=600)
        try:
            info = json.loads(proc.stdout.strip().splitlines()[-1])
        except (IndexError, ValueError):
            return ("crashed", math.nan, False, math.nan)
        if not info["ok"]:
            return ("failed", math.nan, False, info["seconds"])
        result = get_backend("ocp").read_brep(out)
    near = np.array(pts)
    kinds, worst = set(), 0.0
    for f in get_backend("ocp").faces(result):
        ad = BRepAdaptor_Surface(f, True)
        u0, u1, v0, v1 = BRepTools.UVBounds_s(f)
        sample = np.array([ad.Value(float(u), float(v)).Coord() for u in np.linspace(u0, u1, 7)
                           for v in np.linspace(v0, v1, 7)])
        if any(np.max(np.abs(q.signed_distance(sample))) < 1e-6 for q in quadrics):
            continue
        if np.min(np.linalg.norm(sample[:, None, :] - near[None, :, :], axis=2)) > 3 * radius + 1e-9:
            continue
        name, _, _, err = occ_face_measures(f, quadrics, radius, sides)
        if err > 0.5 * radius:  # a face that is not a blend of these two quadrics (e.g. a cap)
            continue
        kinds.add(name)
        worst = max(worst, err)
    return (", ".join(sorted(kinds)) or "-", worst, bool(info["valid"]), float(info["seconds"]))


def cases():
    r"""(name, OCC solid, edge predicate, radius, quadrics, ball_side, bounds, near)."""
    out = []
    big = ((-60.0, -60.0, -60.0), (60.0, 60.0, 60.0))
    plate = BRepPrimAPI_MakeBox(gp_Pnt(-20, -20, -10), 40.0, 40.0, 10.0).Shape()
    boss = BRepPrimAPI_MakeCylinder(_ax((0, 0, -1), (0, 0, 1)), 3.0, 8.0).Shape()
    out.append(("plate + cylinder boss, r = 2", _fuse(plate, boss),
                lambda p: abs(p[2]) < 1e-6 and abs(math.hypot(p[0], p[1]) - 3.0) < 1e-6, 2.0,
                (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0)), (1, 1), big, None))
    cone = BRepPrimAPI_MakeCone(_ax((0, 0, -1), (0, 0, 1)), 6.0, 0.0, 6.0).Shape()
    out.append(("plate + cone boss (45 deg), r = 1", _fuse(plate, cone),
                lambda p: abs(p[2]) < 1e-6 and abs(math.hypot(p[0], p[1]) - 5.0) < 1e-6, 1.0,
                (Plane((0, 0, 0), (0, 0, 1)), Cone((0, 0, 5), (0, 0, -1), math.pi / 4)), (1, 1), big, None))
    cap = BRepPrimAPI_MakeSphere(gp_Pnt(0, 0, -2), 5.0).Shape()
    out.append(("plate + sphere cap, r = 1.5", _fuse(plate, cap),
                lambda p: abs(p[2]) < 1e-6 and abs(math.hypot(p[0], p[1]) - math.sqrt(21.0)) < 1e-6, 1.5,
                (Plane((0, 0, 0), (0, 0, 1)), Sphere((0, 0, -2), 5.0)), (1, 1), big, None))
    sph = BRepPrimAPI_MakeSphere(gp_Pnt(0, 0, 0), 6.0).Shape()
    post = BRepPrimAPI_MakeCylinder(_ax((0, 0, 0), (0, 0, 1)), 2.0, 12.0).Shape()
    zc = math.sqrt(32.0)
    out.append(("sphere R6 + coaxial cylinder R2, r = 1", _fuse(sph, post),
                lambda p: abs(p[2] - zc) < 1e-6, 1.0,
                (Sphere((0, 0, 0), 6.0), Cylinder((0, 0, 0), (0, 0, 1), 2.0)), (1, 1), big, (0, 0, zc)))
    cone2 = BRepPrimAPI_MakeCone(_ax((0, 0, 0), (0, 0, 1)), 5.0, 0.0, 5.0).Shape()
    post2 = BRepPrimAPI_MakeCylinder(_ax((0, 0, -1), (0, 0, 1)), 2.0, 11.0).Shape()
    out.append(("cone + coaxial cylinder R2, r = 1", _fuse(cone2, post2),
                lambda p: abs(p[2] - 3.0) < 1e-6, 1.0,
                (Cone((0, 0, 5), (0, 0, -1), math.pi / 4), Cylinder((0, 0, 0), (0, 0, 1), 2.0)), (1, 1), big,
                (0, 0, 3)))
    main = BRepPrimAPI_MakeCylinder(_ax((-15, 0, 0), (1, 0, 0)), 5.0, 30.0).Shape()
    branch = BRepPrimAPI_MakeCylinder(_ax((0, 0, 0), (0, 0, 1)), 3.0, 15.0).Shape()
    out.append(("pipe tee R5 x R3, r = 1", _fuse(main, branch),
                lambda p: p[2] > 1.0 and abs(math.hypot(p[1], p[2]) - 5.0) < 1e-6 and abs(math.hypot(p[0], p[1]) - 3.0) < 1e-6,
                1.0, (Cylinder((0, 0, 0), (1, 0, 0), 5.0), Cylinder((0, 0, 0), (0, 0, 1), 3.0)), (1, 1),
                ((-20.0, -20.0, 0.0), (20.0, 20.0, 20.0)), (0, 0, 6)))
    main4 = BRepPrimAPI_MakeCylinder(_ax((-15, 0, 0), (1, 0, 0)), 4.0, 30.0).Shape()
    branch4 = BRepPrimAPI_MakeCylinder(_ax((0, 0, 0), (0, 1, 0)), 4.0, 15.0).Shape()
    out.append(("equal tee R4 x R4, r = 1", _fuse(main4, branch4),
                lambda p: p[1] > -1e-6 and abs(math.hypot(p[1], p[2]) - 4.0) < 1e-6 and abs(math.hypot(p[0], p[2]) - 4.0) < 1e-6,
                1.0, (Cylinder((0, 0, 0), (1, 0, 0), 4.0), Cylinder((0, 0, 0), (0, 1, 0), 4.0)), (1, 1),
                ((-20.0, 0.0, -20.0), (20.0, 20.0, 20.0)), None))
    box = BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0), 10.0, 10.0, 10.0).Shape()
    out.append(("box edge, r = 2", box, lambda p: abs(p[0]) < 1e-9 and abs(p[1]) < 1e-9, 2.0,
                (Plane((0, 0, 0), (-1, 0, 0)), Plane((0, 0, 0), (0, -1, 0))), (-1, -1),
                ((-1.0, -1.0, 0.0), (11.0, 11.0, 10.0)), None))
    a = math.radians(45.0)
    tilt = BRepPrimAPI_MakeCylinder(_ax((0, -4 * math.sin(a), -4 * math.cos(a)), (0, math.sin(a), math.cos(a))),
                                    2.0, 14.0).Shape()
    axis = np.array([0, math.sin(a), math.cos(a)])
    out.append(("plate + cylinder at 45 deg, r = 0.5", _fuse(plate, tilt),
                lambda p: abs(p[2]) < 1e-6 and abs(np.linalg.norm(p - (p @ axis) * axis) - 2.0) < 1e-6, 0.5,
                (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), tuple(axis), 2.0)), (1, 1), big, None))
    return out


def main() -> None:
    rows = []
    for name, solid, pred, r, quadrics, sides, bounds, near in cases():
        edges = _edges_near(solid, pred)
        t_occ = math.inf
        for _ in range(REPEAT):
            shape, faces, t = occ_fillet(solid, edges, r)
            t_occ = min(t_occ, t)
        if shape is None:
            occ = ("failed", "-", "-", math.nan, t_occ, False, 0)
        else:
            meas = [occ_face_measures(f, quadrics, r, sides) for f in faces]
            kinds = sorted({m[0] for m in meas})
            occ = (", ".join(kinds), meas[0][1], meas[0][2], max(m[3] for m in meas), t_occ,
                   BRepCheck_Analyzer(shape).IsValid(), len(faces))
        t0 = time.perf_counter()
        try:
            t_ours = math.inf
            for _ in range(REPEAT):  # best of REPEAT (the first run also imports and warms caches)
                t0 = time.perf_counter()
                blend = rolling_ball_blend(quadrics, r, sides, bounds=bounds, near=near, with_max_radius=False)
                t_ours = min(t_ours, time.perf_counter() - t0)
            err = max(envelope_error(f.surface, quadrics, r, sides, SAMPLES)[0] for f in blend.faces)
            f0 = blend.faces[0]
            ours = (f"{f0.kind} ({'exact' if blend.exact else 'certified'})",
                    f"({f0.surface.degree[0]},{f0.surface.degree[1]})",
                    "x".join(map(str, f0.surface.shape)), err, t_ours, len(blend.faces))
        except Exception as exc:  # a case we cannot do yet is reported, not hidden
            ours = (f"error: {type(exc).__name__}: {str(exc)[:60]}", "-", "-", math.nan,
                    time.perf_counter() - t0, 0)
        fcad = freecad_fillet(solid, edges, r, quadrics, sides)
        rows.append((name, len(edges), occ, ours, fcad))
        print(f"{name}: OCC {occ[0]} {occ[2]} err {occ[3]:.2g} {occ[4]:.3f}s | ours {ours[0]} {ours[2]} "
              f"err {ours[3]:.2g} {ours[4]:.3f}s", flush=True)
    lines = ["# Rolling-ball blends: ours against OCC's fillet (BRepFilletAPI_MakeFillet, defaults)", "",
             "Generated by `bench/bench_blends.py` (same faces, same run; OCC = cadquery-ocp "
             f"{_occ_version()}). Envelope error: max over {SAMPLES}x{SAMPLES} samples per face (OCC: those inside the face) of "
             "|dist(p + s r n, quadric) - r| against the exact analytic quadrics; time: the blend surfaces "
             "(ours, with the certificate's envelope measurement and the pcurves, without the largest-radius "
             "search, which OCC does not do) against the whole fillet operation (OCC, which also builds the "
             "topology).", "",
             "| case | OCC surface | OCC poles (first face) | OCC faces | OCC envelope error | OCC valid | OCC s "
             "| ours | ours poles | ours faces | ours envelope error | ours s | error ratio OCC/ours "
             "| time ratio ours/OCC | FreeCAD 0.20 (OCCT 7.6) surface | FreeCAD envelope error | FreeCAD valid |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    n_exact = sum(1 for row in rows if "exact" in row[3][0])
    n_occ_exact = sum(1 for row in rows if row[2][0] in ("Toroid", "Cylinder", "Sphere"))
    for name, _, occ, ours, fcad in rows:
        ratio = occ[3] / max(ours[3], 1e-16) if math.isfinite(occ[3]) and math.isfinite(ours[3]) else math.nan
        lines.append(f"| {name} | {occ[0]} {occ[1]} | {occ[2]} | {occ[6]} | {occ[3]:.2g} | {occ[5]} | {occ[4]:.3f} "
                     f"| {ours[0]} {ours[1]} | {ours[2]} | {ours[5]} | {ours[3]:.2g} | {ours[4]:.3f} | {ratio:.2g} "
                     f"| {ours[4] / max(occ[4], 1e-9):.2g} | {fcad[0]} | {fcad[1]:.2g} | {fcad[2]} |")
    times = [row[3][4] / max(row[2][4], 1e-9) for row in rows if math.isfinite(row[3][3])]
    lines += ["", f"Summary: exact blends: ours {n_exact} of {len(rows)}, OCC {n_occ_exact} of {len(rows)}; "
              f"time ratio ours/OCC: geometric mean {math.exp(np.mean(np.log(times))):.2g}, "
              f"largest {max(times):.2g}.", "", "Ratios above 1e3 mean OCC's error is at its approximation tolerance (1e-4 by default) where "
              "ours is exact to rounding (~1e-15): the ratio then only says how far OCC is from exact.", ""]
    with open(os.path.join(ROOT, "bench", "RESULTS_blends.md"), "w") as fh:
        fh.write("\n".join(lines))
    print("\n".join(lines[-4:-2]))
    print("wrote bench/RESULTS_blends.md")


def _occ_version() -> str:
    try:
        from OCP.Standard import Standard_Version  # type: ignore
        return str(Standard_Version.String_s())
    except Exception:  # pragma: no cover
        import importlib.metadata as md
        return md.version("cadquery-ocp")


if __name__ == "__main__":
    main()
