"""Blended solids: ours (``freecad_blendspline.solid.blend_solid``) against OCC's fillet
(``BRepFilletAPI_MakeFillet``) on the same solids and edges, in one run.

Cases: issue 7's list (a box edge; three edges at a box corner with radii (2, 2, 2) and (1, 2, 3); all
twelve box edges, equal, and by direction 1/2/3 on a box 12 and on a box 10; a plate with a cylinder
boss (its foot: concave torus) and with a hole (its rim: convex torus); a cone and a sphere cap on a
plate; a sphere on a coaxial cylinder; the pipe tee R5 x R3 and the equal tee R5 x R5; a box edge at
0.95 x and 1.001 x its feasible limit) and the cases of anchors.md (b) where OCC fails or breaks: two
opposite edges of a face 2 wide at r = 0.99, 1.0, 1.01 (OCCT#736, FreeCAD#14853: the two blends meet at
r = 1); near-tangent faces (a roof ridge of 175 and 174.5 degrees, which OCC refuses above 174.27
degrees (FreeCAD#32309), and 170 degrees as the control); four and five edges at a pyramid apex (each
side edge cut square near its far end, so that only the apex is a vertex of more than three edges); a
box edge ending on a cylinder face, once away from its seam and once exactly at it (FreeCAD#27456); a
cube edge ending on a sphere (FreeCAD#5665).

Each case is built with OCP (primitives, BRepAlgoAPI_Fuse/Cut, ShapeUpgrade_UnifySameDomain). Its edges
are given as points (the edge passing nearest); the edges between the same two faces as a picked edge
(a closed curve cut at seams) are added, so that every side gets the same edge list.  Four sides:

* ours, OCP backend: ``blend_solid(solid, [{"near": midpoint}, ...], radii)`` (its time includes its
  own checks: BRepCheck, free edges, tolerances, volume);
* OCC 7.9 through OCP: ``BRepFilletAPI_MakeFillet`` with ``Add(r_i, e_i)``, defaults (time: ``Build``);
* OCC 7.6 through FreeCAD 0.20 in a subprocess (the input as BREP, the edges found by their
  midpoints): ``Shape.makeFillet(r, edges)`` for one radius, a ``Part::Fillet`` feature for several;
* ours, FreeCAD backend, in the same subprocess (its result exported as BREP; validity only).

Every side runs in its own process (a fork, or the FreeCAD subprocess) with a time limit
(:data:`TIME_LIMIT` seconds); an exception, a crash, a hang or a result that is not one valid closed
solid is recorded with its kind and message, never hidden.  Every result is measured the same way, by
``freecad_blendspline.check.check_shape`` (OCP backend, 40 x 40 samples per blend face): validity
(BRepCheck_Analyzer, one solid, no free edges), the largest edge tolerance, the faces, the B-spline
poles (sum over all B-spline faces), and over its blend faces (faces tangent to two natural quadrics
that are a rolling-ball blend of them) the worst envelope error (exact distances to the quadrics) and
G1 jump (normal angle along the contact edges); plus, for ours and OCC 7.9, BRepAlgoAPI_Check's
self-interference test (faces crossing each other pass BRepCheck_Analyzer).  Corner patches are not
blend faces of two quadrics and are not measured here (bench_corners.py measures corners).

Writes ``bench/RESULTS_solids.md``: the table, summary ratios, the results of ours that look wrong,
notes per case and a sentence per complaint of anchors.md (b).  Run:
``.venv/bin/python bench/bench_solids.py`` (about 1.5 to 2 minutes on 2 cores).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: children are forked
os.environ.setdefault("BLENDSPLINE_PROGRESS", "0")

import json  # noqa: E402
import math  # noqa: E402
import multiprocessing  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from typing import Any, Callable  # noqa: E402

import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)  # the checkout

from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface  # noqa: E402
from OCP.BRepAlgoAPI import BRepAlgoAPI_Check, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse  # noqa: E402
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakePolygon  # noqa: E402
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet  # noqa: E402
from OCP.BRepPrimAPI import (BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone,  # noqa: E402
                             BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakePrism,
                             BRepPrimAPI_MakeSphere)
from OCP.GeomAbs import GeomAbs_BezierSurface, GeomAbs_BSplineSurface  # noqa: E402
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt, gp_Vec  # noqa: E402
from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain  # noqa: E402

from bench.bench_corners import _pyramid  # noqa: E402
from freecad_blendspline.backends import get_backend  # noqa: E402
from freecad_blendspline.check import NOT_A_BLEND, check_shape  # noqa: E402
from freecad_blendspline.solid import blend_solid  # noqa: E402

OCP_BACKEND = get_backend("ocp")
SAMPLES = 40                # per direction and blend face (check_shape's default)
TIME_LIMIT = 120.0          # seconds per side and case
FREECAD_LIB = os.environ.get("FREECAD_LIB", "/usr/lib/freecad-python3/lib")
ENVELOPE_GOAL, G1_GOAL = 1e-6, 0.01   # JOBS.md's default tolerance; issue 7's G1 (degrees)


# --------------------------------------------------------------------------- solids


def _ax(origin, direction, xdir=None):
    if xdir is None:
        return gp_Ax2(gp_Pnt(*map(float, origin)), gp_Dir(*map(float, direction)))
    return gp_Ax2(gp_Pnt(*map(float, origin)), gp_Dir(*map(float, direction)), gp_Dir(*map(float, xdir)))


def _unify(shape):
    unify = ShapeUpgrade_UnifySameDomain(shape, True, True, True)
    unify.Build()
    return unify.Shape()


def _fuse(*shapes):
    out = shapes[0]
    for s in shapes[1:]:
        out = BRepAlgoAPI_Fuse(out, s).Shape()
    return _unify(out)


def _cut(a, b):
    return _unify(BRepAlgoAPI_Cut(a, b).Shape())


def _box(corner, size):
    return BRepPrimAPI_MakeBox(gp_Pnt(*map(float, corner)), *map(float, size)).Shape()


def _cyl(r, base, axis, h, xdir=None):
    return BRepPrimAPI_MakeCylinder(_ax(base, axis, xdir), float(r), float(h)).Shape()


def _prism(profile, depth):
    """The polygon ``profile`` (points (x, z) in the plane y = 0) extruded along +y by ``depth``."""
    poly = BRepBuilderAPI_MakePolygon()
    for x, z in profile:
        poly.Add(gp_Pnt(float(x), 0.0, float(z)))
    poly.Close()
    face = BRepBuilderAPI_MakeFace(poly.Wire(), True).Face()
    return BRepPrimAPI_MakePrism(face, gp_Vec(0.0, float(depth), 0.0)).Shape()


def _roof(dihedral_deg, half=10.0, wall=5.0, depth=10.0):
    """A block 2 half wide whose top is two planes meeting along a ridge (x = 0, along y) at the
    interior dihedral angle ``dihedral_deg``: each roof plane slopes by (180 - angle)/2."""
    rise = half * math.tan(math.radians(0.5 * (180.0 - dihedral_deg)))
    return _prism([(-half, 0.0), (half, 0.0), (half, wall), (0.0, wall + rise), (-half, wall)], depth), wall + rise


def _box_edges(lo, hi):
    """The midpoints of the twelve edges of the box [lo, hi] with their directions (0: x, 1: y, 2: z)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    mid = 0.5 * (lo + hi)
    out = []
    for axis in range(3):
        a, b = [k for k in range(3) if k != axis]
        for pa in (lo[a], hi[a]):
            for pb in (lo[b], hi[b]):
                p = mid.copy()
                p[a], p[b] = pa, pb
                out.append((tuple(p), axis))
    return out


def _capped_pyramid(n: int, length: float = 6.0, big: float = 50.0):
    """The regular n-sided pyramid of bench_corners (apex at the origin, faces at 50 degrees to the
    axis) with each side edge cut at ``length`` from the apex by a plane square to it, so that every
    side edge ends on an end cap across it and only the apex is a vertex of n edges.  Returns
    (solid, the unit side edge directions from the apex)."""
    solid, normals = _pyramid(n, height=20.0)
    dirs = []
    for k in range(n):
        d = np.cross(normals[k], normals[(k + 1) % n])
        d = d / np.linalg.norm(d)
        dirs.append(-d if d[2] > 0 else d)
    for d in dirs:
        ax = gp_Ax2(gp_Pnt(*map(float, length * d)), gp_Dir(*map(float, d)))
        x, y = np.array(ax.XDirection().Coord()), np.array(ax.YDirection().Coord())
        corner = length * d - big * (x + y)
        cutter = BRepPrimAPI_MakeBox(_ax(corner, d, x), 2 * big, 2 * big, big).Shape()
        solid = _cut(solid, cutter)
    return solid, dirs


@dataclass
class Case:
    key: str
    name: str
    build: Callable[[], Any]
    near: list          # a point on each edge to blend
    radii: list         # one per point
    complaint: int | None = None   # anchors.md (b) number
    note: str = ""


def cases() -> list[Case]:
    out = []
    box10 = lambda: _box((0, 0, 0), (10, 10, 10))  # noqa: E731
    out.append(Case("box1", "box edge, r = 2", box10, [(5, 0, 10)], [2.0]))
    corner = [(5, 0, 0), (0, 5, 0), (0, 0, 5)]
    out.append(Case("corner222", "box corner, 3 edges (2, 2, 2)", box10, corner, [2.0] * 3, 4))
    out.append(Case("corner123", "box corner, 3 edges (1, 2, 3)", box10, corner, [1.0, 2.0, 3.0], 4))
    twelve = _box_edges((0, 0, 0), (10, 10, 10))
    out.append(Case("box12", "box, all 12 edges, r = 2", box10, [p for p, _ in twelve], [2.0] * 12, 4))
    twelve12 = _box_edges((0, 0, 0), (12, 12, 12))
    out.append(Case("box12dir", "box 12, all 12 edges, r = 1/2/3 along x/y/z", lambda: _box((0, 0, 0), (12, 12, 12)),
                    [p for p, _ in twelve12], [(1.0, 2.0, 3.0)[a] for _, a in twelve12], 4))
    out.append(Case("box12dir10", "box 10, all 12 edges, r = 1/2/3 along x/y/z", box10, [p for p, _ in twelve],
                    [(1.0, 2.0, 3.0)[a] for _, a in twelve], 4, "ours' (1, 2, 3) corners reach 5 along each edge"))
    plate = lambda: _box((-20, -20, -10), (40, 40, 10))  # noqa: E731
    out.append(Case("boss", "plate + cylinder boss R3, foot r = 2 (concave)",
                    lambda: _fuse(plate(), _cyl(3.0, (0, 0, -1), (0, 0, 1), 8.0)), [(3, 0, 0)], [2.0]))
    out.append(Case("hole", "plate with a hole R3, rim r = 1 (convex)",
                    lambda: _cut(plate(), _cyl(3.0, (0, 0, -11), (0, 0, 1), 12.0)), [(3, 0, 0)], [1.0]))
    out.append(Case("cone", "plate + cone boss (45 deg), foot r = 1",
                    lambda: _fuse(plate(), BRepPrimAPI_MakeCone(_ax((0, 0, -1), (0, 0, 1)), 6.0, 0.0, 6.0).Shape()),
                    [(5, 0, 0)], [1.0]))
    out.append(Case("cap", "plate + sphere cap R5, foot r = 1.5",
                    lambda: _fuse(plate(), BRepPrimAPI_MakeSphere(gp_Pnt(0, 0, -2), 5.0).Shape()),
                    [(math.sqrt(21.0), 0, 0)], [1.5], 3, "anchors 1.6: OCC approximates, an exact torus exists"))
    out.append(Case("sphcyl", "sphere R6 + coaxial cylinder R2, r = 1",
                    lambda: _fuse(BRepPrimAPI_MakeSphere(gp_Pnt(0, 0, 0), 6.0).Shape(),
                                  _cyl(2.0, (0, 0, 0), (0, 0, 1), 12.0)),
                    [(2, 0, math.sqrt(32.0))], [1.0], 3))
    tee = lambda rb: _fuse(_cyl(5.0, (-15, 0, 0), (1, 0, 0), 30.0), _cyl(rb, (0, 0, 0), (0, 0, 1), 15.0))  # noqa: E731
    out.append(Case("tee", "pipe tee R5 x R3, r = 1", lambda: tee(3.0), [(0, 3, 4)], [1.0], 3,
                    "the edge is cut by the main's seam"))
    out.append(Case("eqtee", "equal tee R5 x R5, r = 1", lambda: tee(5.0), [(4, 3, 4)], [1.0]))
    small = lambda: _box((0, 0, 0), (4, 3, 2))  # noqa: E731  (its top front edge's limit: the front face, 2 high)
    out.append(Case("lim095", "box edge at 0.95 x its limit (r = 1.9, limit 2)", small, [(2, 0, 2)], [1.9], 2))
    out.append(Case("lim1001", "box edge at 1.001 x its limit (r = 2.002, limit 2)", small, [(2, 0, 2)], [2.002], 2))
    slab = lambda: _box((0, 0, 0), (10, 2, 4))  # noqa: E731  (top face 2 wide: two blends meet at r = 1)
    for r in (0.99, 1.0, 1.01):
        out.append(Case(f"opp{r}", f"two opposite edges of a face 2 wide, r = {r}", slab, [(5, 0, 4), (5, 2, 4)],
                        [r, r], 2, "OCCT#736 / FreeCAD#14853: the two blends' contacts on the top face meet at "
                        "r = 1 (its width 2); above 1 they cross, and the right answer is an error with limit 1"))
    for angle in (175.0, 174.5, 170.0):
        out.append(Case(f"roof{angle:g}", f"near-tangent faces: ridge of {angle:g} deg, r = 10",
                        lambda angle=angle: _roof(angle)[0], [(0, 5, _roof(angle)[1])], [10.0], 9,
                        "FreeCAD#32309: OCC refuses above 174.27 deg"))
    for n in (4, 5):
        _, dirs = _capped_pyramid(n)
        out.append(Case(f"apex{n}", f"pyramid apex, {n} edges, r = 0.5", lambda n=n: _capped_pyramid(n)[0],
                        [tuple(3.0 * d) for d in dirs], [0.5] * n, 4,
                        "OCCT's doc excludes vertices of 4 or more edges; OCC's corner patch meets two of its "
                        "cylinder fillets tangentially, so check_shape takes it for their blend: OCC's envelope "
                        "error here is that patch's distance from a ball rolling between those cylinders, its G1 "
                        "jump the patch's real tangent-plane jump"))
    # a block x in [-10, 0], |y| <= 3, z in [0, 4] into a vertical cylinder R5 (z in [-2, 8]): its top edge
    # y = 3, z = 4 ends on the cylinder at (-4, 3, 4); the second cylinder has its seam through that point
    block = lambda: _box((-10, -3, 0), (10, 6, 4))  # noqa: E731
    out.append(Case("endcyl", "box edge ending on a cylinder face, r = 1",
                    lambda: _fuse(block(), _cyl(5.0, (0, 0, -2), (0, 0, 1), 10.0)), [(-7, 3, 4)], [1.0], 3,
                    "FreeCAD#27456"))
    out.append(Case("endseam", "box edge ending on a cylinder seam, r = 1",
                    lambda: _fuse(block(), _cyl(5.0, (0, 0, -2), (0, 0, 1), 10.0, xdir=(-0.8, 0.6, 0))),
                    [(-7, 3, 4)], [1.0], 3, "the cylinder's seam passes through the edge's end"))
    out.append(Case("endsphere", "cube edge ending on a sphere, r = 1",
                    lambda: _fuse(box10(), BRepPrimAPI_MakeSphere(gp_Pnt(10, 10, 10), 4.0).Shape()),
                    [(3, 10, 10)], [1.0], 3, "FreeCAD#5665 (cube fused with a sphere)"))
    return out


# --------------------------------------------------------------------------- edges


def _edge_mid(edge) -> np.ndarray:
    c = BRepAdaptor_Curve(edge)
    return np.array(c.Value(0.5 * (c.FirstParameter() + c.LastParameter())).Coord())


def resolve_edges(solid, case: Case) -> list[tuple[Any, float]]:
    """(edge, radius) for every edge to blend: the edge nearest each point, and the edges between the
    same two faces as it (the other pieces of a closed curve cut at seams), in order, without repeats."""
    bk = OCP_BACKEND
    edges = bk.edges(solid)
    out: list = []

    def add(e, r):
        if not any(bk.is_same(e, o) for o, _ in out):
            out.append((e, r))

    for p, r in zip(case.near, case.radii):
        e0 = min(edges, key=lambda e: bk.distance(e, p))
        add(e0, r)
        f0 = bk.edge_faces(solid, e0)
        for e in edges:
            fe = bk.edge_faces(solid, e)
            if len(fe) == len(f0) == 2 and all(any(bk.is_same(a, b) for b in fe) for a in f0):
                add(e, r)
    return out


# --------------------------------------------------------------------------- measuring


def poles(shape) -> int:
    n = 0
    for f in OCP_BACKEND.faces(shape):
        ad = BRepAdaptor_Surface(f, True)
        if ad.GetType() == GeomAbs_BSplineSurface:
            n += ad.BSpline().NbUPoles() * ad.BSpline().NbVPoles()
        elif ad.GetType() == GeomAbs_BezierSurface:
            n += ad.Bezier().NbUPoles() * ad.Bezier().NbVPoles()
    return n


def measure(shape, bop: bool = True) -> dict:
    """check_shape's numbers of a result (OCP shape), and with ``bop`` OCC's BRepAlgoAPI_Check with the
    self-interference test (``bopcheck``: faces crossing each other, which BRepCheck_Analyzer does not see).
    A face check_shape lists as tangent to two quadrics but not a blend only because its per-sample radius
    is undetermined everywhere (radius spread inf: between nearly tangent faces |g'(r)| < 0.1) while its
    envelope error at its own radius (a cylinder's, a torus's) is below NOT_A_BLEND x radius is measured
    too, and counted in ``undetermined``."""
    c = check_shape(shape, OCP_BACKEND, samples=SAMPLES)
    problems = []
    if not c.valid:
        problems.append("BRepCheck invalid")
    if c.solids != 1:
        problems.append(f"{c.solids} solids")
    if c.free_edges:
        problems.append(f"{c.free_edges} free edges")
    flat = [b for b in c.other_tangent_faces
            if not math.isfinite(b.radius_spread) and b.envelope_error <= NOT_A_BLEND * b.radius]
    blends = list(c.blends) + flat
    self_ok = bool(BRepAlgoAPI_Check(shape, True, True).IsValid()) if bop else None
    return {"ok": c.ok, "bop": self_ok, "problems": ", ".join(problems), "faces": sum(c.face_kinds.values()),
            "kinds": c.face_kinds, "poles": poles(shape), "tol": c.max_tolerance,
            "env": max((b.envelope_error for b in blends), default=None),
            "g1": max((b.g1_jump_deg for b in blends), default=None), "blend_faces": len(blends),
            "undetermined": len(flat), "not_blends": len(c.other_tangent_faces) - len(flat), "volume": c.volume}


def validity(shape) -> dict:
    """The cheap part of :func:`measure` (for ours through FreeCAD: the same geometry as through OCP)."""
    bk = OCP_BACKEND
    valid, solids, free = bk.is_valid(shape), bk.solid_count(shape), bk.free_edges(shape)
    problems = [p for p, bad in (("BRepCheck invalid", not valid), (f"{solids} solids", solids != 1),
                                 (f"{free} free edges", free != 0)) if bad]
    return {"ok": not problems, "problems": ", ".join(problems), "faces": len(bk.faces(shape)),
            "tol": bk.max_tolerance(shape), "volume": bk.volume(shape) if not problems else None}


def _error(exc: BaseException) -> dict:
    msg = " ".join(str(exc).split())
    out = {"error": type(exc).__name__, "message": msg}
    if getattr(exc, "limit", None) is not None:
        out["limit"] = float(exc.limit)
    return out


def side_ours(case: Case) -> dict:
    solid = case.build()
    edges = resolve_edges(solid, case)
    specs = [{"near": _edge_mid(e).tolist()} for e, _ in edges]
    t0 = time.perf_counter()
    try:
        res = blend_solid(solid, specs, [r for _, r in edges], backend=OCP_BACKEND)
    except Exception as exc:  # recorded: the kind and message are the result
        return {**_error(exc), "seconds": time.perf_counter() - t0}
    seconds = time.perf_counter() - t0
    kinds = sorted({e.kind for e in res.edges})
    corners = sorted({c.method for c in res.corners})
    return {**measure(res.shape), "seconds": seconds, "what": ", ".join(kinds + [f"{m} corner" for m in corners]),
            "fallback": list(res.fallback_edges)}


def side_occ(case: Case) -> dict:
    solid = case.build()
    edges = resolve_edges(solid, case)
    t0 = time.perf_counter()
    try:
        mk = BRepFilletAPI_MakeFillet(solid)
        for e, r in edges:
            mk.Add(float(r), e)
        mk.Build()
        seconds = time.perf_counter() - t0
        if not mk.IsDone():
            return {"error": "NotDone", "message": f"IsDone() false, {mk.NbFaultyContours()} faulty contour(s), "
                    f"{mk.NbFaultyVertices()} faulty vertex(es)", "seconds": seconds}
        shape = mk.Shape()
    except Exception as exc:  # OCC's Standard_Failure ("There are no suitable edges ...", ...)
        return {**_error(exc), "seconds": time.perf_counter() - t0}
    return {**measure(shape), "seconds": seconds}


_FREECAD_SIDE = r"""
import json, sys, time
lib, root, src, spec_path, out_occ, out_ours = sys.argv[1:7]
sys.path.append(lib)
sys.path.insert(0, root)
import FreeCAD, Part
shape = Part.read(src)
spec = json.load(open(spec_path))
def find(m):
    mid = lambda e: e.valueAt(0.5 * (e.FirstParameter + e.LastParameter))
    return min(shape.Edges, key=lambda e: (mid(e) - FreeCAD.Vector(*m)).Length)
picked = [(find(m), r) for m, r in spec]
res = {}
t0 = time.perf_counter()
try:
    radii = {r for _, r in picked}
    if len(radii) == 1:
        out = shape.makeFillet(picked[0][1], [e for e, _ in picked])
    else:
        doc = FreeCAD.newDocument("bench")
        base = doc.addObject("Part::Feature", "Base")
        base.Shape = shape
        fil = doc.addObject("Part::Fillet", "Fillet")
        fil.Base = base
        fil.Edges = [(next(i + 1 for i, g in enumerate(shape.Edges) if g.isSame(e)), r, r) for e, r in picked]
        doc.recompute()
        if "Invalid" in fil.State or "Error" in fil.State:
            raise RuntimeError("Part::Fillet recompute failed: " + " ".join(fil.State))
        out = fil.Shape
    res["occ"] = {"seconds": time.perf_counter() - t0}
    out.exportBrep(out_occ)
except Exception as exc:
    res["occ"] = {"error": type(exc).__name__, "message": " ".join(str(exc).split()),
                  "seconds": time.perf_counter() - t0}
print(json.dumps(res), flush=True)
from freecad_blendspline.solid import blend_solid
t0 = time.perf_counter()
try:
    sb = blend_solid(shape, [{"near": list(m)} for m, _ in spec], [r for _, r in spec])
    res["ours"] = {"seconds": time.perf_counter() - t0}
    sb.shape.exportBrep(out_ours)
except Exception as exc:
    res["ours"] = {"error": type(exc).__name__, "message": " ".join(str(exc).split()),
                   "seconds": time.perf_counter() - t0}
    if getattr(exc, "limit", None) is not None:
        res["ours"]["limit"] = float(exc.limit)
print(json.dumps(res), flush=True)
"""


def side_freecad(case: Case) -> dict:
    """OCC 7.6 and ours through FreeCAD 0.20, in a subprocess with a time limit: {"occ": ..., "ours": ...}."""
    from OCP.BRepTools import BRepTools

    solid = case.build()
    edges = resolve_edges(solid, case)
    with tempfile.TemporaryDirectory() as d:
        src, spec = os.path.join(d, "in.brep"), os.path.join(d, "spec.json")
        out_occ, out_ours = os.path.join(d, "occ.brep"), os.path.join(d, "ours.brep")
        BRepTools.Write_s(solid, src)
        with open(spec, "w") as fh:
            json.dump([[_edge_mid(e).tolist(), r] for e, r in edges], fh)
        env = dict(os.environ, BLENDSPLINE_PROGRESS="0")
        try:
            proc = subprocess.run([sys.executable, "-c", _FREECAD_SIDE, FREECAD_LIB, ROOT, src, spec, out_occ,
                                   out_ours], capture_output=True, text=True, timeout=TIME_LIMIT, env=env)
            lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
            res = json.loads(lines[-1]) if lines else {}
            crash = None if proc.returncode == 0 else f"exit code {proc.returncode}: {proc.stderr.strip()[-200:]}"
        except subprocess.TimeoutExpired as exc:
            out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
            lines = [ln for ln in out.splitlines() if ln.startswith("{")]
            res = json.loads(lines[-1]) if lines else {}
            crash = f"time limit {TIME_LIMIT:.0f} s"
        for who, path in (("occ", out_occ), ("ours", out_ours)):
            if who not in res:
                res[who] = {"error": "Timeout" if crash and crash.startswith("time") else "Crashed",
                            "message": crash or "no output"}
            elif "error" not in res[who]:
                shape = OCP_BACKEND.read_brep(path)
                res[who].update(measure(shape, bop=False) if who == "occ" else validity(shape))
    return res


def run_side(fn: Callable[[Case], dict], case: Case, limit: float = TIME_LIMIT) -> dict:
    """``fn(case)`` in a forked process with a time limit; a crash or a timeout is a result too."""
    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)

    def child():
        try:
            send.send(fn(case))
        except BaseException as exc:  # noqa: BLE001  (anything escaping the side's own handling)
            send.send({**_error(exc), "traceback": traceback.format_exc()[-600:]})

    proc = ctx.Process(target=child)
    t0 = time.perf_counter()
    proc.start()
    send.close()
    out = None
    if recv.poll(limit):
        try:
            out = recv.recv()
        except EOFError:
            out = None
    proc.join(5.0)
    if out is None:
        if proc.is_alive():
            proc.kill()
            proc.join()
            return {"error": "Timeout", "message": f"no result within {limit:.0f} s",
                    "seconds": time.perf_counter() - t0}
        return {"error": "Crashed", "message": f"process ended with code {proc.exitcode}",
                "seconds": time.perf_counter() - t0}
    return out


# --------------------------------------------------------------------------- the table


def _g(x, spec=".2g") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def _shorten(msg: str, n: int) -> str:
    """The message's head and tail (the reason and the limit are often at the end of a long edge list)."""
    if len(msg) <= n:
        return msg
    head = n // 3
    return msg[:head] + " ... " + msg[len(msg) - (n - head - 5):]


def outcome(r: dict) -> str:
    """'ok', 'INVALID: ...' or 'error Kind: message' (shortened), for the table."""
    if "error" in r:
        msg = _shorten(r.get("message", ""), 200)
        lim = f" [limit {r['limit']:.9g}]" if "limit" in r else ""
        return f"{r['error']}: {msg}{lim}".replace("|", "/")
    return "ok" if r["ok"] else f"INVALID: {r['problems']}"


def _valid(r: dict) -> str:
    return "-" if "error" in r else str(bool(r["ok"]))


def _bop(r: dict) -> str:
    return "-" if "error" in r or r.get("bop") is None else ("ok" if r["bop"] else "SELF-INTERSECTING")


def _vol_diff(a: dict, b: dict) -> float:
    va, vb = a.get("volume"), b.get("volume")
    return abs(va / vb - 1.0) if va and vb else math.nan


def table(rows) -> list[str]:
    head = ["case", "edges", "ours", "ours valid", "ours bopcheck", "ours faces", "ours poles", "ours envelope error",
            "ours G1 (deg)", "ours tol", "ours s", "OCC", "OCC valid", "OCC bopcheck", "OCC faces", "OCC poles",
            "OCC envelope error", "OCC G1 (deg)", "OCC tol", "OCC s", "volume ours/OCC - 1",
            "FreeCAD OCC 7.6", "FreeCAD valid", "FreeCAD envelope error", "FreeCAD G1 (deg)", "FreeCAD s",
            "ours (FreeCAD backend)", "ours FreeCAD valid", "ours FreeCAD s"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for case, n, ours, occ, fc in rows:
        fo, fu = fc["occ"], fc["ours"]
        what = f" ({ours['what']})" if "what" in ours else ""
        cells = [case.name, str(n), outcome(ours) + what, _valid(ours), _bop(ours), _g(ours.get("faces"), "d"),
                 _g(ours.get("poles"), "d"), _g(ours.get("env")), _g(ours.get("g1")), _g(ours.get("tol")),
                 _g(ours.get("seconds"), ".3f"),
                 outcome(occ), _valid(occ), _bop(occ), _g(occ.get("faces"), "d"), _g(occ.get("poles"), "d"),
                 _g(occ.get("env")), _g(occ.get("g1")), _g(occ.get("tol")), _g(occ.get("seconds"), ".3f"),
                 _g(_vol_diff(ours, occ)),
                 outcome(fo), _valid(fo), _g(fo.get("env")), _g(fo.get("g1")), _g(fo.get("seconds"), ".3f"),
                 outcome(fu), _valid(fu), _g(fu.get("seconds"), ".3f")]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def notes(rows) -> list[str]:
    """Per case: its note, and what the measurement could not see."""
    out = []
    for case, _, ours, occ, fc in rows:
        parts = [case.note] if case.note else []
        for who, r in (("ours", ours), ("OCC 7.9", occ), ("FreeCAD's OCC", fc["occ"])):
            if "error" in r:
                continue
            if r.get("undetermined"):
                parts.append(f"{who}: {r['undetermined']} blend face(s) whose per-sample radius check_shape cannot "
                             "determine (nearly tangent faces), measured at the face's own radius")
            if r.get("not_blends"):
                parts.append(f"{who}: {r['not_blends']} face(s) tangent to two quadrics but no rolling-ball blend "
                             "of them (corner patches, transitions), not measured")
            if not r.get("blend_faces"):
                parts.append(f"{who}: no blend face found by check_shape")
        if parts:
            out.append(f"- {case.name}: " + "; ".join(parts) + ".")
    return out


def suspects(rows) -> list[str]:
    """Cases where ours returned a solid that is not one valid closed solid, has no measurable blend
    face, or misses the goals: a wrong result returned as a success would be a bug."""
    out = []
    for case, _, ours, _, fc in rows:
        for who, r in (("OCP backend", ours), ("FreeCAD backend", fc["ours"])):
            if "error" in r:
                continue
            why = []
            if not r["ok"]:
                why.append(f"not a valid closed solid ({r['problems']})")
            if r.get("bop") is False:
                why.append("its faces cross each other (BRepAlgoAPI_Check's self-interference test fails)")
            if who == "OCP backend":
                if not r.get("blend_faces"):
                    why.append("check_shape finds no rolling-ball blend face in it")
                if r.get("env") is not None and r["env"] > ENVELOPE_GOAL:
                    why.append(f"envelope error {r['env']:.2g}")
                if r.get("g1") is not None and r["g1"] > G1_GOAL:
                    why.append(f"G1 jump {r['g1']:.2g} deg")
            if why:
                out.append(f"- **{case.name}** (ours, {who}): " + "; ".join(why) + ".")
    return out


def _good(r: dict) -> bool:
    return "error" not in r and bool(r["ok"])


def _meets(r: dict, key: str, goal: float) -> bool:
    return _good(r) and r.get(key) is not None and r[key] <= goal


def _median(xs):
    xs = sorted(x for x in xs if math.isfinite(x) and x > 0)
    if not xs:
        return math.nan
    m = len(xs) // 2
    return xs[m] if len(xs) % 2 else math.sqrt(xs[m - 1] * xs[m])


def _geomean(xs):
    xs = [x for x in xs if math.isfinite(x) and x > 0]
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else math.nan


def summary(rows) -> list[str]:
    n = len(rows)
    sides = {"ours": [r[2] for r in rows], "OCC 7.9": [r[3] for r in rows],
             "FreeCAD's OCC 7.6": [r[4]["occ"] for r in rows], "ours (FreeCAD backend)": [r[4]["ours"] for r in rows]}
    out = []
    for who, rs in sides.items():
        good = sum(_good(r) for r in rs)
        crossed = sum(_good(r) and r.get("bop") is False for r in rs)
        invalid = sum("error" not in r and not r["ok"] for r in rs)
        errs = sum("error" in r for r in rs)
        env = sum(_meets(r, "env", ENVELOPE_GOAL) and r.get("bop") is not False for r in rs)
        g1 = sum(_meets(r, "g1", G1_GOAL) and r.get("bop") is not False for r in rs)
        measured = "" if who == "ours (FreeCAD backend)" else (
            f"; envelope error <= {ENVELOPE_GOAL:g} on {env}, G1 jump <= {G1_GOAL:g} deg on {g1}")
        crossing = "" if who in ("ours (FreeCAD backend)", "FreeCAD's OCC 7.6") else (
            f" ({crossed} of them self-interfering by BRepAlgoAPI_Check)")
        out.append(f"- {who}: {good} of {n} valid closed solids{crossing}, {invalid} returned but not valid, "
                   f"{errs} errors (no result){measured}.")
    both = [(o, c) for _, _, o, c, _ in rows if _good(o) and _good(c) and o.get("bop") is not False
            and c.get("bop") is not False]
    env_ratio = _median([max(c["env"] or 0.0, 1e-16) / max(o["env"] or 0.0, 1e-16) for o, c in both
                         if o["env"] is not None and c["env"] is not None])
    g1_ratio = _median([max(c["g1"], 1e-12) / max(o["g1"], 1e-12) for o, c in both
                        if o["g1"] is not None and c["g1"] is not None])
    pole_ratio = _median([c["poles"] / o["poles"] for o, c in both if o["poles"] and c["poles"]])
    time_ratio = _geomean([o["seconds"] / max(c["seconds"], 1e-4) for o, c in both])
    out.append(f"- where both ours and OCC 7.9 give a valid solid without self-interference ({len(both)} cases): "
               f"median envelope error OCC/ours {_g(env_ratio)}, median G1 jump OCC/ours {_g(g1_ratio)}, "
               f"median poles OCC/ours {_g(pole_ratio)} (where both have B-spline faces), time ours/OCC geometric "
               f"mean {_g(time_ratio)}.")
    return out


# --------------------------------------------------------------------------- the complaints


def _say(r: dict) -> str:
    if "error" in r:
        lim = f" (limit {r['limit']:.9g})" if "limit" in r else ""
        return f"{r['error']}{lim}: \"{_shorten(r.get('message', ''), 320)}\""
    if not r["ok"]:
        return f"a result that is NOT a valid solid ({r['problems']})"
    if r.get("bop") is False:
        return "a solid BRepCheck accepts but whose faces cross each other (BRepAlgoAPI_Check; wrong, see above)"
    if not r.get("blend_faces"):
        return "a solid BRepCheck accepts but with no rolling-ball blend face in it (wrong, see above)"
    return f"a valid solid (envelope error {_g(r['env'])}, G1 jump {_g(r['g1'])} deg)"


def complaints(res: dict) -> list[str]:
    """One sentence per complaint of anchors.md (b), from this run's results (``res[key] = (ours, occ, fc)``)."""
    def ours(k):
        return _say(res[k][0])

    def occ(k):
        return _say(res[k][1])

    def fco(k):
        return _say(res[k][2]["occ"])

    clear = [k for k, (o, _, _, _) in res.items() if "error" in o]
    named = [k for k in clear if "edge " in res[k][0].get("message", "")]
    occ_err = [k for k, (_, c, _, _) in res.items() if "error" in c]
    occ_msgs = sorted({res[k][1]["error"] + ": " + res[k][1].get("message", "")[:60] for k in occ_err})
    lines = [
        f"1. Cryptic failures: ours raised {len(clear)} errors in this run, {len(named)} of them naming the edge "
        f"(index and geometry) and the reason; OCC 7.9 failed on {len(occ_err)} cases with "
        f"{'; '.join(occ_msgs) or 'nothing'} (no edge named, no limit).",
        f"2. Radius near the limit: box edge at 0.95 x: ours {ours('lim095')}, OCC {occ('lim095')}; at 1.001 x: "
        f"ours {ours('lim1001')}, OCC {occ('lim1001')}, FreeCAD's OCC {fco('lim1001')}.  Two opposite edges of a "
        f"face 2 wide: at r = 0.99 ours {ours('opp0.99')}, OCC {occ('opp0.99')}; at r = 1.0 (the blends meet) ours "
        f"{ours('opp1.0')}, OCC {occ('opp1.0')}, FreeCAD's OCC {fco('opp1.0')}; at r = 1.01 ours {ours('opp1.01')}, "
        f"OCC {occ('opp1.01')}.",
        f"3. Blends on or ending at curved faces and seams: sphere cap: ours {ours('cap')}, OCC {occ('cap')}; "
        f"sphere on a cylinder: ours {ours('sphcyl')}, OCC {occ('sphcyl')}; pipe tee (its edge cut by the main's "
        f"seam): ours {ours('tee')}, OCC {occ('tee')}; a box edge ending on a cylinder face: ours {ours('endcyl')}, "
        f"OCC {occ('endcyl')}; ending exactly on the cylinder's seam: ours {ours('endseam')}, OCC {occ('endseam')}; "
        f"a cube edge ending on a sphere: ours {ours('endsphere')}, OCC {occ('endsphere')}.",
        f"4. Corners: three edges (2, 2, 2): ours {ours('corner222')}, OCC {occ('corner222')}; (1, 2, 3): ours "
        f"{ours('corner123')}, OCC {occ('corner123')}; all twelve edges of a box 12 by direction: ours "
        f"{ours('box12dir')}, OCC {occ('box12dir')}; the same on a box 10: ours {ours('box12dir10')}, OCC "
        f"{occ('box12dir10')}; "
        f"four edges at a pyramid apex: ours {ours('apex4')}, OCC {occ('apex4')}; five: ours {ours('apex5')}, "
        f"OCC {occ('apex5')}.",
    ]
    bad_ours = [res[k][0] for k in res if "error" not in res[k][0] and not res[k][0]["ok"]]
    wrong_ours = [k for k in res if _good(res[k][0]) and (not res[k][0].get("blend_faces")
                                                          or res[k][0].get("bop") is False)]
    crossed_occ = [k for k in res if _good(res[k][1]) and res[k][1].get("bop") is False]
    bad_occ = [k for k in res if "error" not in res[k][1] and not res[k][1]["ok"]]
    lines.append(f"5. \"Success\" that is invalid: ours returned {len(bad_ours)} results that are not one valid "
                 f"closed solid (blend_solid checks its result and raises instead), but {len(wrong_ours)} that "
                 "BRepCheck accepts and that are wrong (self-interfering, or no rolling-ball blend in them: "
                 f"{', '.join(res[k][3] for k in wrong_ours) or 'none'}); "
                 f"OCC 7.9 returned {len(bad_occ)} invalid ({', '.join(res[k][3] for k in bad_occ) or 'none'}) "
                 f"and {len(crossed_occ)} self-interfering ({', '.join(res[k][3] for k in crossed_occ) or 'none'}).")
    worst_o = max((r[0]["env"] for r in res.values() if _good(r[0]) and r[0].get("env") is not None), default=math.nan)
    worst_c = max((r[1]["env"] for r in res.values() if _good(r[1]) and r[1].get("env") is not None), default=math.nan)
    tol_o = max((r[0]["tol"] for r in res.values() if _good(r[0])), default=math.nan)
    tol_c = max((r[1]["tol"] for r in res.values() if _good(r[1])), default=math.nan)
    lines.append(f"6. Artefacts and gaps: the worst envelope error over the valid results is {_g(worst_o)} for ours "
                 f"and {_g(worst_c)} for OCC 7.9; the largest edge tolerance {_g(tol_o)} for ours, {_g(tol_c)} "
                 f"for OCC.")
    lines.append("7. Toponaming: not measured here (ours takes edges by a point on them, JOBS.md `near`, "
                 "which survives renumbering; OCC takes edge objects).")
    lines.append("8. Advanced blend types (variable radius, setbacks): not measured here.")
    lines.append(f"9. Near-tangent faces: ridge of 175 deg: ours {ours('roof175')}, OCC {occ('roof175')}, FreeCAD's "
                 f"OCC {fco('roof175')}; 174.5 deg: ours {ours('roof174.5')}, OCC {occ('roof174.5')}; 170 deg: ours "
                 f"{ours('roof170')}, OCC {occ('roof170')}.")
    hang = [k for k in res for r in (res[k][0], res[k][1], res[k][2]["occ"], res[k][2]["ours"])
            if r.get("error") in ("Timeout", "Crashed")]
    slow = max(res, key=lambda k: res[k][0].get("seconds", 0.0))
    lines.append(f"10. Hangs and crashes: {len(hang)} sides timed out or crashed "
                 f"({', '.join(sorted(set(hang))) or 'none'}; time limit {TIME_LIMIT:.0f} s per side); ours is "
                 f"slower than OCC (geometric mean above), slowest on \"{res[slow][3]}\" "
                 f"({res[slow][0].get('seconds', math.nan):.2f} s).")
    return lines


def run_all() -> list:
    """(case, edges, ours, OCC 7.9, FreeCAD {"occ", "ours"}) per case."""
    # warm up in the parent (imports, caches) so that the forked children time only the work
    blend_solid(_box((0, 0, 0), (1, 1, 1)), {"near": [0.5, 0, 0]}, 0.1, backend=OCP_BACKEND)
    rows = []
    for case in cases():
        n = len(resolve_edges(case.build(), case))
        ours = run_side(side_ours, case)
        occ = run_side(side_occ, case)
        fc = run_side(side_freecad, case, TIME_LIMIT + 30.0)
        if "occ" not in fc:  # the side itself failed (not the subprocess)
            fc = {"occ": dict(fc), "ours": dict(fc)}
        rows.append((case, n, ours, occ, fc))
        print(f"{case.name}: ours {outcome(ours)[:70]} {ours.get('seconds', math.nan):.2f}s env {_g(ours.get('env'))} "
              f"| OCC {outcome(occ)[:70]} {occ.get('seconds', math.nan):.3f}s env {_g(occ.get('env'))} "
              f"| FreeCAD OCC {outcome(fc['occ'])[:40]} | ours FreeCAD {outcome(fc['ours'])[:40]}", flush=True)
    return rows


def write(rows, seconds: float) -> None:
    res = {case.key: (ours, occ, fc, case.name) for case, _, ours, occ, fc in rows}
    lines = ["# Blended solids: ours against OCC's fillet (BRepFilletAPI_MakeFillet) on the same solids and edges", "",
             f"Generated by `bench/bench_solids.py` (OCC = cadquery-ocp {_occ_version()}; FreeCAD 0.20 "
             "with OCCT 7.6 in a subprocess, the same BREP and edges). Every result is measured by "
             f"`freecad_blendspline.check.check_shape` ({SAMPLES} x {SAMPLES} samples per blend face): valid = "
             "BRepCheck_Analyzer valid, one solid, no free edges; bopcheck: BRepAlgoAPI_Check with its "
             "self-interference test (faces crossing each other, which BRepCheck does not look for; ours and OCC 7.9 "
             "only); envelope error and G1 jump: the worst over the faces that are rolling-ball blends of two "
             "natural quadrics (exact distances to the quadrics; normal angle along the contact edges; corner "
             "patches are not measured here, see RESULTS_corners.md); "
             "poles: all B-spline faces of the result; tol: the largest edge tolerance; volume: |V_ours / V_OCC - 1|. "
             "Time: ours = `blend_solid` including its own checks, OCC = `Build()`. An error is the side's exception "
             "(kind: message) or IsDone() false; each side runs in its own process with a "
             f"{TIME_LIMIT:.0f} s limit. Ours through FreeCAD: validity only (the same construction).", "",
             *table(rows), "", "## Summary", "", *summary(rows), "",
             "## Results of ours that look wrong (returned as a success)", "",
             *(suspects(rows) or ["- none"]), "", "## Notes per case", "", *notes(rows), "",
             "## anchors.md (b): the user complaints, case by case", "", *complaints(res), "",
             f"Whole run: {seconds:.0f} s (`bench/bench_solids.py`, 2 cores).", ""]
    with open(os.path.join(ROOT, "bench", "RESULTS_solids.md"), "w") as fh:
        fh.write("\n".join(lines))
    print("\n".join(summary(rows)))
    print(f"wrote bench/RESULTS_solids.md ({seconds:.0f} s)")


def main() -> None:
    t_run = time.perf_counter()
    rows = run_all()
    write(rows, time.perf_counter() - t_run)


def _occ_version() -> str:
    try:
        from OCP.Standard import Standard_Version  # type: ignore
        return str(Standard_Version.String_s())
    except ImportError:
        import importlib.metadata as md
        return md.version("cadquery-ocp")


if __name__ == "__main__":
    main()
