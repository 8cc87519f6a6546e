"""Rolling-ball blends over all 15 quadric pairs in generic and special placements, at radii up to and
beyond the feasible limit: ours against OCC's fillet (through OCP, and through FreeCAD 0.20's OCCT 7.6).

Placements.  For each pair of surface types (plane, sphere, cylinder, cone, torus) two OCC primitives (a
30 x 30 x 10 box for the plane, a sphere, a cylinder, a cone, a torus) are placed

* at random (seeded; :func:`primitive`), once fused (BRepAlgoAPI_Fuse: the edge is concave, the ball
  outside the material) and once intersected (BRepAlgoAPI_Common: convex, the ball inside), and
* in the pair's special placements (:func:`special_placements`): coaxial, parallel axes, perpendicular
  intersecting axes, an axis in or normal to a plane, a centre on an axis or in a plane, and tangent or
  nearly tangent surfaces (a 175 degree valley and ridge of two planes, a sphere cap or a lying cylinder
  barely out of a plate, a sphere barely out of another, a cylinder nearly as wide as the sphere it
  crosses).

One edge of their intersection is taken (the longest, or the one nearest the placement's point); its two
faces are recognised as kernel quadrics (the OCP backend's face_info) and the ball side on each follows
from the solid's outward normals (the ball sits in the wedge narrower than a half turn).

Radii.  For each placement the kernel's largest feasible radius ``L`` for that spine component
(``kernel.rolling_ball.max_radius`` with the same bounds, the edge midpoint as ``near``) gives the radii
0.1 L, 0.5 L, 0.95 L (ours must blend) and 1.05 L (ours must refuse with RadiusTooLargeError naming
the limit; what OCC does is recorded).  ``L`` is the limit of the infinite quadrics in the bounds
(edge midpoint +- 25), not of the finite faces: OCC may fail near it because a face is too narrow.
Where no limit exists in the bounds the radii are 0.2, 1 and 2 and there is no refusal case.

Sides and measures.  The same solid and edge are filleted by OCC 7.9 (``BRepFilletAPI_MakeFillet``,
defaults, through OCP) and by OCC 7.6 (``Part.Shape.makeFillet`` in FreeCAD 0.20, one subprocess for the
whole batch, the solids as BREP, the edge found by its midpoint); the two quadrics are blended by
``kernel.rolling_ball.rolling_ball_blend``.  All three are measured alike:

* envelope error: as in bench_blends.py (for samples p with unit normal n of each blend face, the ball
  centre p + s r n must be at distance r from both quadrics; 40 x 40 samples per face, OCC's inside the
  face; ours by ``kernel.envelope.envelope_error``, the same formula on the same grid size);
* G1 jump (:func:`g1_jump_deg`): the largest angle between a blend face's normal (``BRepGProp_Face``
  through the OCP backend's ``face_normals``) and the exact normal of the quadric it touches, at 24
  points of each of the face's contact edges (edges lying on one of the two quadrics) (OCC's: its fillet faces in the
  result; ours: each NURBS face made an OCC face with its natural bounds, whose two contact boundaries
  are such edges).  The same function for all three sides; ``check.check_shape`` is not used because
  ours is a set of faces here, not a solid (bench_solids.py measures ours and OCC's solids with it);
* poles, validity (OCC: BRepCheck_Analyzer of the filleted solid; FreeCAD: ``Shape.isValid``), time
  (one run each: ours the blend surfaces with certificate and pcurves, OCC the whole fillet).

Writes ``bench/RESULTS_blend_pairs.md`` (the table, the summary and the cases where ours looks wrong).
Run: ``.venv/bin/python bench/bench_blend_pairs.py [seeds]`` (seeds per pair and boolean for the random
placements, default 1).
"""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface  # noqa: E402
from OCP.BRepCheck import BRepCheck_Analyzer  # noqa: E402
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common  # noqa: E402
from OCP.BRepTools import BRepTools  # noqa: E402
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
from kernel.errors import RadiusTooLargeError  # noqa: E402
from kernel.rolling_ball import max_radius, rolling_ball_blend  # noqa: E402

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


def make(kind: str, centre, axis=(0, 0, 1), size=(), xdir=None):
    """A primitive with an explicit placement: plane: a 30 x 30 x 10 slab below the plane through centre
    with normal axis; sphere (R); cylinder (R, h) and cone (R at the base, apex, h) centred on centre
    along axis; torus (R, r) centred on centre with axis axis."""
    c, d = np.asarray(centre, float), np.asarray(axis, float) / np.linalg.norm(axis)
    if kind == "plane":
        base = c - 10.0 * d
        ax = _ax(base, d) if xdir is None else gp_Ax2(gp_Pnt(*base), gp_Dir(*map(float, d)), gp_Dir(*map(float, xdir)))
        x, y = np.array(ax.XDirection().Coord()), np.array(ax.YDirection().Coord())
        return BRepPrimAPI_MakeBox(gp_Ax2(gp_Pnt(*(base - 15.0 * x - 15.0 * y)), ax.Direction(), ax.XDirection()),
                                   30.0, 30.0, 10.0).Shape()
    if kind == "sphere":
        return BRepPrimAPI_MakeSphere(gp_Pnt(*c), float(size[0])).Shape()
    if kind == "cylinder":
        r, h = size
        return BRepPrimAPI_MakeCylinder(_ax(c - 0.5 * h * d, d), float(r), float(h)).Shape()
    if kind == "cone":
        r, h = size
        return BRepPrimAPI_MakeCone(_ax(c - 0.5 * h * d, d), float(r), 0.0, float(h)).Shape()
    return BRepPrimAPI_MakeTorus(_ax(c, d), float(size[0]), float(size[1])).Shape()


def _common(a, b):
    op = BRepAlgoAPI_Common(a, b)
    op.Build()
    return op.Shape()


def _box(lo, size):
    return BRepPrimAPI_MakeBox(gp_Pnt(*map(float, lo)), *map(float, size)).Shape()


def special_placements():
    """(pair, placement, solid, point near the edge or None) of the special placements of each pair."""
    z, x = (0, 0, 1), (1, 0, 0)
    t = math.radians(2.5)
    left, right = (math.sin(t), 0, math.cos(t)), (-math.sin(t), 0, math.cos(t))
    S = []
    add = lambda pair, name, solid, near=None: S.append((pair, name, solid, near))  # noqa: E731
    add("plane-plane", "perpendicular (box on a slab)", _fuse(make("plane", (0, 0, 0)), _box((-3, -3, -1), (6, 6, 7))),
        (3, 0, 0))
    add("plane-plane", "nearly tangent: 175 deg valley", _fuse(make("plane", (0, 0, 0), left),
                                                               make("plane", (0, 0, 0), right)), (0, 0, 0))
    add("plane-plane", "nearly tangent: 175 deg ridge", _common(make("plane", (0, 0, 0), left),
                                                                make("plane", (0, 0, 0), right)), (0, 0, 0))
    add("plane-sphere", "centre in the plane", _fuse(make("plane", (0, 0, 0)), make("sphere", (0, 0, 0), size=(4,))))
    add("plane-sphere", "nearly tangent cap (13 deg)", _fuse(make("plane", (0, 0, 0)),
                                                             make("sphere", (0, 0, -3.9), size=(4,))))
    add("plane-cylinder", "axis normal to the plane", _fuse(make("plane", (0, 0, 0)), make("cylinder", (0, 0, 0), z, (2, 16))))
    add("plane-cylinder", "axis normal, hole (convex)", _cut(make("plane", (0, 0, 0)), make("cylinder", (0, 0, 0), z, (2, 30))))
    add("plane-cylinder", "axis in the plane", _fuse(make("plane", (0, 0, 0)), make("cylinder", (0, 0, 0), x, (2, 16))),
        (0, 2, 0))
    add("plane-cylinder", "axis parallel, nearly tangent (26 deg)",
        _fuse(make("plane", (0, 0, 0)), make("cylinder", (0, 0, -1.8), x, (2, 16))), (0, 0.87, 0))
    add("plane-cone", "axis normal to the plane", _fuse(make("plane", (0, 0, 0)), make("cone", (0, 0, 0), z, (5, 12))))
    add("plane-cone", "axis parallel to the plane", _fuse(make("plane", (0, 0, 0)), make("cone", (0, 0, -0.5), x, (4, 12))))
    add("plane-torus", "axis normal, plane through the centre", _fuse(make("plane", (0, 0, 0)),
                                                                       make("torus", (0, 0, 0), z, (4, 1.5))), (5.5, 0, 0))
    add("plane-torus", "axis in the plane", _fuse(make("plane", (0, 0, 0)), make("torus", (0, 0, 0), x, (4, 1.5))),
        (0, 5.5, 0))
    add("sphere-sphere", "equal radii", _fuse(make("sphere", (0, 0, 0), size=(4,)), make("sphere", (4, 0, 0), size=(4,))))
    add("sphere-sphere", "nearly tangent (13 deg)", _fuse(make("sphere", (0, 0, 0), size=(4,)),
                                                          make("sphere", (2.1, 0, 0), size=(2,))))
    add("sphere-cylinder", "centre on the axis", _fuse(make("sphere", (0, 0, 0), size=(4,)),
                                                       make("cylinder", (0, 0, 0), z, (2, 16))), (0, 0, 3.46))
    add("sphere-cylinder", "centre on the axis, nearly tangent (18 deg)",
        _fuse(make("sphere", (0, 0, 0), size=(4,)), make("cylinder", (0, 0, 0), z, (3.8, 16))), (0, 0, 1.25))
    add("sphere-cone", "centre on the axis", _fuse(make("sphere", (0, 0, 2), size=(3,)), make("cone", (0, 0, 0), z, (5, 12))))
    add("sphere-torus", "centre on the axis", _fuse(make("sphere", (0, 0, 0), size=(3,)), make("torus", (0, 0, 0), z, (4, 1.5))))
    add("cylinder-cylinder", "parallel axes", _fuse(make("cylinder", (0, 0, 0), z, (2, 16)),
                                                    make("cylinder", (3, 0, 0), z, (2.5, 16))))
    add("cylinder-cylinder", "perpendicular intersecting axes", _fuse(make("cylinder", (0, 0, 0), x, (3, 16)),
                                                                      make("cylinder", (0, 0, 0), z, (2, 16))), (0, 0, 2.2))
    add("cylinder-cone", "coaxial", _fuse(make("cylinder", (0, 0, 0), z, (2, 16)), make("cone", (0, 0, 0), z, (5, 12))))
    add("cylinder-cone", "perpendicular intersecting axes", _fuse(make("cone", (0, 0, 0), z, (5, 12)),
                                                                  make("cylinder", (0, 0, 0), x, (1.5, 16))))
    add("cylinder-torus", "coaxial", _fuse(make("cylinder", (0, 0, 0), z, (3, 16)), make("torus", (0, 0, 0), z, (4, 1.5))))
    add("cone-cone", "coaxial, opposite", _fuse(make("cone", (0, 0, 0), z, (5, 12)), make("cone", (0, 0, 0), (0, 0, -1), (5, 12))))
    add("cone-cone", "perpendicular intersecting axes", _fuse(make("cone", (0, 0, 0), z, (5, 12)),
                                                              make("cone", (0, 0, 1), x, (3, 14))))
    add("cone-torus", "coaxial", _fuse(make("cone", (0, 0, 0), z, (5, 12)), make("torus", (0, 0, -1), z, (4, 1.5))))
    add("torus-torus", "coaxial", _fuse(make("torus", (0, 0, 0), z, (4, 1.5)), make("torus", (0, 0, 0), z, (6, 1.5))))
    return S


def _cut(a, b):
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    op = BRepAlgoAPI_Cut(a, b)
    op.Build()
    return op.Shape()


def random_placements(seeds: int):
    """(pair, placement, solid, None): the random placements, fused (concave) and intersected (convex)."""
    out = []
    for k0, k1 in itertools.combinations_with_replacement(TYPES, 2):
        for seed in range(seeds):
            for op, name in ((_fuse, "fuse"), (_common, "common")):
                rng = np.random.default_rng(1000 * TYPES.index(k0) + 100 * TYPES.index(k1) + seed)
                a = primitive(k0, rng, (0, 0, 0))
                b = primitive(k1, rng, (0, 0, 3.0) if k0 == "plane" else (1.5, 0.5, 2.0))
                out.append((f"{k0}-{k1}", f"random seed {seed} ({name})", op(a, b), None))
    return out


def _mid(edge) -> np.ndarray:
    c = BRepAdaptor_Curve(edge)
    return np.array(c.Value(0.5 * (c.FirstParameter() + c.LastParameter())).Coord())


def pick_edge(solid, kinds, near):
    edges = _intersection_edges(solid, kinds)
    if not edges:
        return None
    if near is not None:
        return min(edges, key=lambda e: float(np.linalg.norm(_mid(e[0]) - np.asarray(near, float))))
    return max(edges, key=lambda e: BRepAdaptor_Curve(e[0]).LastParameter() - BRepAdaptor_Curve(e[0]).FirstParameter())


def g1_jump_deg(face, quadrics, radius, n: int = 24) -> float:
    """The largest angle (degrees, orientation ignored) between the face's normal and the exact normal of
    the quadric it touches, at ``n`` points of each contact edge of the face: an edge all of whose points
    lie on one of the quadrics (within max(1e-5 max(1, r), twice the edge's tolerance); an end section
    does not, except at its ends).  NaN when the face has no contact edge."""
    from OCP.BRep import BRep_Tool

    worst = math.nan
    for edge in BACKEND.edges(face):
        pts = BACKEND.edge_points(edge, n)
        d = np.max(np.abs(np.array([q.signed_distance(pts) for q in quadrics])), axis=1)
        k = int(np.argmin(d))
        if d[k] > max(1e-5 * max(1.0, radius), 2.0 * BRep_Tool.Tolerance_s(edge)):
            continue
        nf = BACKEND.face_normals(face, pts)
        nq = quadrics[k].normal(pts).reshape(-1, 3)
        nq = nq / np.linalg.norm(nq, axis=1)[:, None]
        ang = np.degrees(np.arctan2(np.linalg.norm(np.cross(nf, nq), axis=1), np.sum(nf * nq, axis=1)))
        ang = np.minimum(ang, 180.0 - ang)
        ang = ang[np.isfinite(ang)]
        if len(ang):
            worst = float(ang.max()) if not math.isfinite(worst) else max(worst, float(ang.max()))
    return worst


def fillet_faces_of(result, quadrics, radius, sides, mid):
    """The faces of a filleted solid that are its fillet: near the edge, on neither quadric, with an
    envelope error below half the radius (not a cap)."""
    out = []
    for f in BACKEND.faces(result):
        ad = BRepAdaptor_Surface(f, True)
        u0, u1, v0, v1 = BRepTools.UVBounds_s(f)
        sample = np.array([ad.Value(float(u), float(v)).Coord() for u in np.linspace(u0, u1, 7)
                           for v in np.linspace(v0, v1, 7)])
        if any(np.max(np.abs(q.signed_distance(sample))) < 1e-6 for q in quadrics):
            continue
        if np.min(np.linalg.norm(sample - mid, axis=1)) > 3 * radius + 1e-9:
            continue
        m = occ_face_measures(f, quadrics, radius, sides)
        if m[3] > 0.5 * radius:
            continue
        out.append((f, m))
    return out


_FREECAD_BATCH = r"""
import json, sys, time
sys.path.append(sys.argv[1])
import FreeCAD, Part
jobs = json.load(open(sys.argv[2]))
for job in jobs:
    shape = Part.read(job["src"])
    m = job["mid"]
    def near(e):
        q = e.valueAt(0.5 * (e.FirstParameter + e.LastParameter))
        return abs(q.x - m[0]) + abs(q.y - m[1]) + abs(q.z - m[2]) < 1e-6
    edges = [e for e in shape.Edges if near(e)]
    t0 = time.perf_counter()
    try:
        res = shape.makeFillet(job["radius"], edges)
        ok = not res.isNull()
    except Exception as exc:
        ok, res = False, None
    dt = time.perf_counter() - t0
    if ok:
        res.exportBrep(job["out"])
    print(json.dumps({"ok": ok, "edges": len(edges), "seconds": dt, "valid": bool(ok and res.isValid())}), flush=True)
"""


def freecad_batch(jobs, workdir):
    """All fillets through FreeCAD 0.20 (OCCT 7.6) in one subprocess: per job (solid, edge, radius) a dict
    ok / valid / seconds / out (the result's BREP path) or {"ok": None} when the subprocess died first."""
    paths = []
    for i, (solid, edge, radius) in enumerate(jobs):
        src, out = os.path.join(workdir, f"in{i}.brep"), os.path.join(workdir, f"out{i}.brep")
        BRepTools.Write_s(solid, src)
        paths.append({"src": src, "mid": list(map(float, _mid(edge))), "radius": float(radius), "out": out})
    spec = os.path.join(workdir, "jobs.json")
    with open(spec, "w") as fh:
        json.dump(paths, fh)
    proc = subprocess.run([sys.executable, "-c", _FREECAD_BATCH, "/usr/lib/freecad-python3/lib", spec],
                          capture_output=True, text=True, timeout=1200)
    got = []
    for line in proc.stdout.splitlines():
        try:
            got.append(json.loads(line))
        except ValueError:
            pass
    return [dict(g, out=p["out"]) for g, p in zip(got, paths)] + [{"ok": None}] * (len(jobs) - len(got))


def radii_for(limit):
    """(radius, fraction of the limit or None, expected outcome)."""
    if limit is None or not math.isfinite(limit) or limit <= 0:
        return [(r, None, "blend") for r in (0.2, 1.0, 2.0)]
    return [(f * limit, f, "refuse" if f > 1 else "blend") for f in (0.1, 0.5, 0.95, 1.05)]


def run_ours(quadrics, radius, sides, box, mid, expect):
    t0 = time.perf_counter()
    try:
        blend = rolling_ball_blend(quadrics, radius, sides, bounds=box, near=mid, with_max_radius=False)
    except RadiusTooLargeError as exc:
        return {"what": f"refused: radius too large (limit {exc.limit:.6g})" if exc.limit is not None
                else "refused: radius too large (no limit given)", "err": math.nan, "g1": math.nan, "poles": "-",
                "s": time.perf_counter() - t0, "config": "-", "refused": True, "limit": exc.limit}
    except Exception as exc:  # reported, not hidden
        return {"what": f"error: {type(exc).__name__}: {str(exc)[:60]}", "err": math.nan, "g1": math.nan,
                "poles": "-", "s": time.perf_counter() - t0, "config": "-", "refused": False, "limit": None}
    seconds = time.perf_counter() - t0
    err = max(envelope_error(f.surface, quadrics, radius, sides, 40)[0] for f in blend.faces)
    g1 = max(g1_jump_deg(BACKEND.face_from_surface(f.surface), quadrics, radius) for f in blend.faces)
    f0 = blend.faces[0]
    return {"what": f"{f0.kind} ({'exact' if blend.exact else 'certified'})", "err": err, "g1": g1,
            "poles": "x".join(map(str, f0.surface.shape)), "s": seconds, "config": blend.configuration,
            "refused": False, "limit": None}


def run_occ(solid, edge, quadrics, radius, sides, mid):
    shape, ffaces, t = occ_fillet(solid, [edge], radius)
    if shape is None or not ffaces:
        return {"what": "failed", "poles": "-", "err": math.nan, "g1": math.nan, "s": t, "valid": False}
    meas = [occ_face_measures(f, quadrics, radius, sides) for f in ffaces]
    return {"what": meas[0][0], "poles": meas[0][2], "err": max(m[3] for m in meas),
            "g1": max(g1_jump_deg(f, quadrics, radius) for f in ffaces), "s": t,
            "valid": BRepCheck_Analyzer(shape).IsValid()}


def measure_freecad(info, quadrics, radius, sides, mid):
    if info.get("ok") is None:
        return {"what": "crashed", "err": math.nan, "g1": math.nan, "valid": False, "s": math.nan}
    if not info["ok"]:
        return {"what": "failed", "err": math.nan, "g1": math.nan, "valid": False, "s": info["seconds"]}
    result = BACKEND.read_brep(info["out"])
    faces = fillet_faces_of(result, quadrics, radius, sides, mid)
    if not faces:
        return {"what": "no fillet face", "err": math.nan, "g1": math.nan, "valid": info["valid"], "s": info["seconds"]}
    return {"what": ", ".join(sorted({m[0] for _, m in faces})), "err": max(m[3] for _, m in faces),
            "g1": max(g1_jump_deg(f, quadrics, radius) for f, _ in faces), "valid": info["valid"], "s": info["seconds"]}


def _g(x, spec=".2g"):
    return "nan" if x is None or not math.isfinite(x) else format(x, spec)


def main() -> None:
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    t_start = time.perf_counter()
    placements = []
    for pair, name, solid, near in random_placements(seeds) + special_placements():
        kinds = tuple(pair.split("-"))
        got = pick_edge(solid, kinds, near)
        if got is None:
            print(f"{pair} {name}: no intersection edge", flush=True)
            placements.append((pair, name, None))
            continue
        edge, faces, infos = got
        quadrics = (infos[0]["quadric"], infos[1]["quadric"])
        mid = _mid(edge)
        sides = _sides(solid, faces, infos, mid)
        box = (mid - 25.0, mid + 25.0)
        t0 = time.perf_counter()
        try:
            limit = max_radius(quadrics, sides, bounds=box, near=mid, start=0.2)
            why = ""
        except Exception as exc:  # reported in the table
            limit, why = None, f"{type(exc).__name__}: {str(exc)[:50]}"
        t_limit = time.perf_counter() - t0
        placements.append((pair, name, dict(solid=solid, edge=edge, quadrics=quadrics, mid=mid, sides=sides, box=box,
                                            limit=limit, why=why, t_limit=t_limit)))
    rows = []
    for pair, name, p in placements:
        if p is None:
            rows.append((pair, name, None, None, None, None, None))
            continue
        for radius, frac, expect in radii_for(p["limit"]):
            ours = run_ours(p["quadrics"], radius, p["sides"], p["box"], p["mid"], expect)
            occ = run_occ(p["solid"], p["edge"], p["quadrics"], radius, p["sides"], p["mid"])
            rows.append((pair, name, p, (radius, frac, expect), ours, occ, None))
            print(f"{pair} {name} r {radius:.4g} ({frac}): ours {ours['what']} err {_g(ours['err'])} g1 {_g(ours['g1'])}"
                  f" | OCC {occ['what']} err {_g(occ['err'])} g1 {_g(occ['g1'])}", flush=True)
    jobs = [(r[2]["solid"], r[2]["edge"], r[3][0]) for r in rows if r[2] is not None]
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        infos = iter(freecad_batch(jobs, d))
        t_fc = time.perf_counter() - t0
        rows = [r if r[2] is None else r[:6] + (measure_freecad(next(infos), r[2]["quadrics"], r[3][0], r[2]["sides"],
                                                                r[2]["mid"]),) for r in rows]
    write(rows, seeds, time.perf_counter() - t_start, t_fc)


def _wrong(ours, radius, expect):
    """Why ours' outcome is wrong (a bug), or ''."""
    if expect == "refuse":
        if math.isfinite(ours["err"]):
            return "returned a blend beyond the limit"
        if not ours["refused"]:
            return "did not refuse with RadiusTooLargeError"
        if ours["limit"] is None:
            return "refused without the limit"
        return ""
    if math.isfinite(ours["err"]) and ours["err"] > 1e-6:
        return f"envelope error {ours['err']:.2g} above the tolerance 1e-6"
    if math.isfinite(ours["g1"]) and ours["g1"] > 0.01:
        return f"G1 jump {ours['g1']:.2g} deg"
    return ""


def write(rows, seeds, seconds, t_fc) -> None:
    lines = ["# Rolling-ball blends over the 15 quadric pairs, generic and special placements, radii up to the "
             "limit: ours against OCC's fillet", "",
             f"Generated by `bench/bench_blend_pairs.py {seeds}` ({seconds:.0f} s on this machine, of which "
             f"{t_fc:.0f} s the FreeCAD subprocess). Placements: random ones (seeded, fused: concave edge, and "
             "intersected: convex edge) and the special placements of each pair; radii 0.1, 0.5, 0.95 and 1.05 of "
             "the kernel's largest feasible radius for the placement (`limit`: of the infinite quadrics inside the "
             "edge midpoint +- 25, found by `kernel.rolling_ball.max_radius`); at 1.05 ours must refuse. OCC = OCCT "
             "7.9 through OCP, FreeCAD = FreeCAD 0.20's OCCT 7.6 (`Shape.makeFillet`), both on the same solid and "
             "edge, defaults. Envelope error: max over 40x40 samples per blend face against the exact quadrics; "
             "G1: largest angle between the blend face's normal and the touched quadric's exact normal at 24 "
             "points per contact edge, the same function for all three (see the script's docstring); times: one "
             "run (ours: the blend surfaces with certificate and pcurves; OCC: the whole fillet).", "",
             "| pair | placement | ball side | limit | r / limit | radius | expect | OCC surface | OCC poles "
             "| OCC envelope error | OCC G1 (deg) | OCC valid | OCC s | ours | configuration | ours poles "
             "| ours envelope error | ours G1 (deg) | ours s | FreeCAD surface | FreeCAD envelope error "
             "| FreeCAD G1 (deg) | FreeCAD valid | FreeCAD s | error ratio OCC/ours |",
             "|" + "---|" * 25]
    n = dict(cases=0, blend=0, refuse=0, ours_ok=0, occ_ok=0, fc_ok=0, refused=0, occ_beyond=0, fc_beyond=0,
             ours_g1=0, occ_g1=0, fc_g1=0, ours_fail=0)
    wrong, ratios, failures = [], [], []
    for pair, name, p, rad, ours, occ, fc in rows:
        if p is None:
            lines.append(f"| {pair} | {name} | - | no intersection edge |" + " |" * 21)
            continue
        radius, frac, expect = rad
        n["cases"] += 1
        n[expect] += 1
        if expect == "blend":
            n["ours_ok"] += int(ours["err"] <= 1e-6)
            n["occ_ok"] += int(occ["valid"] and occ["err"] <= 1e-6)
            n["fc_ok"] += int(fc["valid"] and fc["err"] <= 1e-6)
            n["ours_g1"] += int(ours["g1"] <= 0.01)
            n["occ_g1"] += int(occ["valid"] and occ["g1"] <= 0.01)
            n["fc_g1"] += int(fc["valid"] and fc["g1"] <= 0.01)
            if not math.isfinite(ours["err"]):
                n["ours_fail"] += 1
                failures.append(f"- {pair}, {name}, r = {radius:.6g} ({_g(frac, '.3g')} of the limit): {ours['what']}")
        else:
            n["refused"] += int(ours["refused"] and ours["limit"] is not None)
            n["occ_beyond"] += int(occ["what"] != "failed")
            n["fc_beyond"] += int(fc["what"] not in ("failed", "crashed"))
        why = _wrong(ours, radius, expect)
        if why:
            wrong.append(f"- **{pair}, {name}, r = {radius!r}** ({_g(frac, '.3g')} of the limit {p['limit']!r}, ball side "
                         f"{list(p['sides'])}): {why}. Quadrics: {p['quadrics'][0]!r}, {p['quadrics'][1]!r}; "
                         f"near {list(map(float, p['mid']))}, bounds midpoint +- 25.")
        ratio = occ["err"] / max(ours["err"], 1e-16) if math.isfinite(occ["err"]) and math.isfinite(ours["err"]) else math.nan
        if math.isfinite(ratio):
            ratios.append(ratio)
        limit = _g(p["limit"], ".4g") if p["limit"] is not None else ("none in the bounds" if not p["why"] else p["why"])
        lines.append(f"| {pair} | {name} | {list(p['sides'])} | {limit} | {_g(frac, '.3g')} | {radius:.4g} | {expect} "
                     f"| {occ['what']} | {occ['poles']} | {_g(occ['err'])} | {_g(occ['g1'])} | {occ['valid']} | {occ['s']:.3f} "
                     f"| {ours['what']} | {ours['config']} | {ours['poles']} | {_g(ours['err'])} | {_g(ours['g1'])} "
                     f"| {ours['s']:.3f} | {fc['what']} | {_g(fc['err'])} | {_g(fc['g1'])} | {fc['valid']} "
                     f"| {_g(fc['s'], '.3f')} | {_g(ratio)} |")
    med = float(np.median(ratios)) if ratios else math.nan
    lines += ["", f"Summary: {n['cases']} cases over {len({(r[0], r[1]) for r in rows if r[2] is not None})} placements "
              f"({n['blend']} at or below 0.95 of the limit, {n['refuse']} at 1.05). At or below 0.95: envelope error "
              f"<= 1e-6: ours {n['ours_ok']}, OCC {n['occ_ok']} (valid), FreeCAD {n['fc_ok']} (valid); G1 jump <= "
              f"0.01 deg: ours {n['ours_g1']}, OCC {n['occ_g1']}, FreeCAD {n['fc_g1']}; ours raised in "
              f"{n['ours_fail']}. At 1.05: ours refused naming the limit in {n['refused']} of {n['refuse']}; OCC "
              f"returned a fillet in {n['occ_beyond']}, FreeCAD in {n['fc_beyond']}. Median envelope error ratio "
              f"OCC/ours {med:.2g}.", "",
              "## Where ours looks wrong", "",
              *(wrong or ["None: every blend ours returned met 1e-6 and G1 0.01 deg, every case at 1.05 was refused "
                          "with the limit."]), "",
              "## Where ours raised at or below 0.95 of the limit", "",
              *(failures or ["None."]), ""]
    with open(os.path.join(ROOT, "bench", "RESULTS_blend_pairs.md"), "w") as fh:
        fh.write("\n".join(lines))
    print("\n".join(lines[-(8 + len(wrong) + len(failures)):]))
    print("wrote bench/RESULTS_blend_pairs.md")


if __name__ == "__main__":
    main()
