"""The demo as ``make demo`` runs it (once for the module): exit 0, its STEP, report and pictures.

The references are independent of the demo's own measurements: the STEP is read back and checked
by OCC (BRepCheck, solids, free edges); every blend face is sampled with OCC (``BRepLProp_SLProps``
normals, ``BRepClass_FaceClassifier``) and its envelope error measured with OCC's point projection
(``GeomAPI_ProjectPointOnSurf``) onto the adjacent faces' surfaces of the unblended part (the demo
uses the kernel's exact quadric distances); G1 by OCC's face normals at the foot of edge points.
Only the declaration (``demo_part``: the part, its edges and radii, ``PENDING``) is shared, so the
tests keep working when the lead empties ``PENDING``.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from freecad_blendspline import demo_part as dp
from freecad_blendspline.backends import get_backend

# one worker runs the whole module, so the demo (a module fixture) runs once under `-n 2 --dist loadgroup`
pytestmark = pytest.mark.xdist_group("demo")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUTPUTS = ("demo.step", "report.md", "report.json", "part.png", "deviation.png")
N = 17   # samples per direction of a face (the demo has its own grid: not the same points)


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "out"
    proc = subprocess.run([sys.executable, "-m", "freecad_blendspline", "demo", "--out", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "BLENDSPLINE_PROGRESS": "0"})
    return proc, out


@pytest.fixture(scope="module")
def ocp():
    return get_backend("ocp")


@pytest.fixture(scope="module")
def part():
    return dp.build_part()


@pytest.fixture(scope="module")
def step(demo, ocp):
    _, out = demo
    return ocp.read_step(str(out / "demo.step"))


# --------------------------------------------------------------------------- independent measurements


def _samples(face, n=N):
    """Points and unit normals inside the face, by OCC's own classifier and local properties."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepClass import BRepClass_FaceClassifier
    from OCP.BRepLProp import BRepLProp_SLProps
    from OCP.BRepTools import BRepTools
    from OCP.TopAbs import TopAbs_IN
    from OCP.gp import gp_Pnt2d

    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    surf = BRepAdaptor_Surface(face, True)
    pts, nrm = [], []
    for u in np.linspace(u0, u1, n + 2)[1:-1]:
        for v in np.linspace(v0, v1, n + 2)[1:-1]:
            if BRepClass_FaceClassifier(face, gp_Pnt2d(float(u), float(v)), 1e-9).State() != TopAbs_IN:
                continue
            props = BRepLProp_SLProps(surf, float(u), float(v), 1, 1e-12)
            if not props.IsNormalDefined():
                continue
            pts.append(props.Value().Coord())
            nrm.append(props.Normal().Coord())
    return np.array(pts).reshape(-1, 3), np.array(nrm).reshape(-1, 3)


def _envelope(ocp, pts, nrm, natives, r):
    """max_k | dist(p + s r n, S_k) - r | with OCC's projection, for the side s with the smaller median."""
    best = None
    for s in (1.0, -1.0):
        c = pts + s * r * nrm
        err = np.max([np.abs(ocp.distance_to_surface(S, c) - r) for S in natives], axis=0)
        if best is None or np.median(err) < np.median(best):
            best = err
    return float(best.max())


def _nearest_edge(ocp, shape, p):
    edges = ocp.edges(shape)
    return edges[int(np.argmin([ocp.distance(e, p) for e in edges]))]


def _natives(ocp, faces):
    from OCP.BRep import BRep_Tool
    return [BRep_Tool.Surface_s(f) for f in faces]


class _Element:
    def __init__(self, group, label, expect, point, radii, natives, corner):
        self.group, self.label, self.expect, self.point = group, label, expect, np.asarray(point, float)
        self.radii, self.natives, self.corner = radii, natives, corner

    @property
    def radius(self):
        return self.radii[0] if max(self.radii) - min(self.radii) < 1e-12 else None


def _elements(ocp, part, groups):
    """The declared blends of ``groups`` with OCC's surfaces of their adjacent faces in the unblended part."""
    out = []
    radius_of = {e.label: e.radius for g in dp.GROUPS for e in g.edges}
    for g in groups:
        for e in g.edges:
            faces = ocp.edge_faces(part, _nearest_edge(ocp, part, e.near))
            assert len(faces) == 2
            out.append(_Element(g, e.label, e.expect, e.near, (e.radius,), _natives(ocp, faces), False))
        for c in g.corners:
            faces = [f for f in ocp.faces(part) if ocp.distance(f, c.vertex) < 1e-9]
            assert len(faces) == 3
            out.append(_Element(g, c.label, c.expect, c.vertex, tuple(radius_of[n] for n in c.edges),
                                _natives(ocp, faces), True))
    return out


def _blend_faces(ocp, part, shape):
    """Faces of ``shape`` whose inside points are on no surface of ``part``'s faces (OCC's projection)."""
    natives = _natives(ocp, ocp.faces(part))
    out = []
    for f in ocp.faces(shape):
        pts, _ = _samples(f, 3)
        if len(pts) == 0:
            pts, _ = _samples(f, 9)
        if not any(ocp.distance_to_surface(S, pts).max() < 1e-9 for S in natives):
            out.append(f)
    return out


@pytest.fixture(scope="module")
def measured(ocp, part, step):
    """Per active element the blend faces of the STEP that fit its envelope (error below the
    tolerance), and the faces that fit none (corner patches of unequal radii, or errors)."""
    elements = _elements(ocp, part, dp.active_groups())
    fits = {el.label: [] for el in elements}
    others = []
    for face in _blend_faces(ocp, part, step):
        pts, nrm = _samples(face)
        assert len(pts) > 0
        errors = [(_envelope(ocp, pts, nrm, el.natives, el.radius), el) for el in elements if el.radius is not None]
        # a sphere corner fits its edges' envelopes too: it belongs to the corner
        corner = [(e, el) for e, el in errors if el.corner and e <= dp.TOLERANCE]
        err, el = min(corner or errors, key=lambda t: t[0])
        if err <= dp.TOLERANCE:
            fits[el.label].append((face, err))
        else:
            others.append((face, err, el))
    return elements, fits, others


def _kind(ocp, face):
    return ocp.face_info(face)["surface"]


# --------------------------------------------------------------------------- tests


def test_demo_exits_0_and_ends_by_printing_where_the_outputs_are(demo):
    proc, out = demo
    assert proc.returncode == 0, proc.stdout + proc.stderr
    tail = proc.stdout.strip().splitlines()[-len(OUTPUTS):]
    assert tail == [f"  {os.path.abspath(out / name)}" for name in OUTPUTS]
    for name in OUTPUTS:
        assert (out / name).stat().st_size > 0
    assert "Statistics on Transfer" not in proc.stdout  # OCC's chatter stays off the demo's output
    for g in dp.pending_groups():
        assert g.name in proc.stdout


def test_step_is_one_valid_closed_solid(ocp, step):
    assert ocp.is_valid(step)
    assert ocp.solid_count(step) == 1
    assert ocp.free_edges(step) == 0
    assert ocp.max_tolerance(step) <= 1e-6


def test_step_has_the_expected_blend_faces(ocp, measured):
    """Each declared blend that is not pending has a face of its kind fitting its envelope: tori at
    the feet and rims, cylinders on the box edges, spheres at the equal corners, B-splines for fitted
    blends."""
    elements, fits, _ = measured
    expected_kind = {"exact torus": "torus", "exact cylinder": "cylinder", "sphere corner": "sphere",
                     "fitted pipe": "bspline"}
    checked, want = 0, 0
    for el in elements:
        if el.radius is None:
            continue   # an unequal-radius corner: its patches are checked by test_blends_are_tangent_to_their_faces
        faces = fits[el.label]
        assert faces, f"{el.label}: no face of demo.step fits its envelope"
        want += 1
        if el.expect in expected_kind:
            for f, _ in faces:
                kind = _kind(ocp, f)
                if kind == "bspline" and el.expect in ("exact cylinder", "sphere corner"):
                    # joined to a spherical corner, the cylinders and sphere octants are written as their
                    # exact rational NURBS (solid.py: symmetric arcs, so the edges stay at 1e-7): rational,
                    # of degree at most 2 in each direction
                    nurbs = ocp.face_info(f)["nurbs"]
                    assert nurbs is not None and nurbs.weights is not None and max(nurbs.degree) <= 2, el.label
                else:
                    assert kind == expected_kind[el.expect], (el.label, kind)
            checked += 1
    assert checked == want > 0


def test_every_blend_meets_the_tolerance(ocp, measured):
    """Every blend face fits the envelope of a declared blend within the tolerance, except corner
    patches of unequal radii (no constant radius; they must touch such a corner)."""
    elements, fits, others = measured
    for el in elements:
        for _, err in fits[el.label]:
            assert err <= dp.TOLERANCE
    unequal = [el for el in elements if el.corner and el.radius is None]
    for face, err, el in others:
        assert any(ocp.distance(face, c.point) <= 2 * max(c.radii) for c in unequal), \
            f"a blend face fits no declared blend (nearest: {el.label}, envelope error {err:.3g})"


def _g1_deg(ocp, shape, face, tangent):
    worst = 0.0
    for e in ocp.edges(face):
        faces = ocp.edge_faces(shape, e)
        other = [f for f in faces if not f.IsSame(face)]
        if len(faces) != 2 or len(other) != 1 or not tangent(other[0]):
            continue
        from OCP.BRepAdaptor import BRepAdaptor_Curve
        c = BRepAdaptor_Curve(e)
        for t in np.linspace(c.FirstParameter(), c.LastParameter(), 7)[1:-1]:
            p = np.array(c.Value(float(t)).Coord())
            n0, n1 = ocp.face_normal(face, p), ocp.face_normal(other[0], p)
            worst = max(worst, math.degrees(math.atan2(np.linalg.norm(np.cross(n0, n1)), float(n0 @ n1))))
    return worst


ANALYTIC = ("plane", "cylinder", "cone", "sphere", "torus")


def _g1_limit_deg(ocp, face, r):
    """1e-6 degrees for an exact (analytic) face; a fitted face meets its neighbours to its position
    tolerance, so its normals to about tolerance / r radians: 10 times that."""
    return 1e-6 if ocp.face_info(face)["surface"] in ANALYTIC else math.degrees(10 * dp.TOLERANCE / r)


def test_blends_are_tangent_to_their_faces(ocp, part, step, measured):
    """G1: along the edges between a blend face and the faces it should be tangent to (its adjacent
    surfaces, other blend faces), the normals agree (OCC's normals at the foot of edge points); corner
    patches of unequal radii (none while those corners are pending) with their neighbouring blend
    faces."""
    elements, fits, others = measured
    blend = [f for el in elements for f, _ in fits[el.label]] + [f for f, _, _ in others]
    for el in elements:
        if el.radius is None:
            continue

        def tangent(f, el=el):
            pts, _ = _samples(f, 3)
            return any(b.IsSame(f) for b in blend) or any(
                len(pts) and ocp.distance_to_surface(S, pts).max() < 1e-9 for S in el.natives)
        for face, _ in fits[el.label]:
            assert _g1_deg(ocp, step, face, tangent) <= _g1_limit_deg(ocp, face, el.radius), el.label
    unequal = [el for el in elements if el.corner and el.radius is None]
    for face, _, _ in others:
        r = min(min(c.radii) for c in unequal) if unequal else 1.0
        assert _g1_deg(ocp, step, face, lambda f: any(b.IsSame(f) for b in blend)) <= _g1_limit_deg(ocp, face, r)


def test_report_lists_every_blend_and_the_pending_groups(demo):
    _, out = demo
    md = (out / "report.md").read_text()
    report = json.loads((out / "report.json").read_text())
    declared = [(g.name, e.label) for g in dp.GROUPS for e in g.edges] + \
               [(g.name, c.label) for g in dp.GROUPS for c in g.corners]
    assert sorted((r["group"], r["blend"]) for r in report["blends"]) == sorted(declared)
    pending = set(dp.PENDING)
    for r in report["blends"]:
        if r["group"] in pending:
            assert r["ours"]["status"] == "not blended (pending)"
            assert f"| {r['group']} | {r['blend']} |" in md and "not blended (pending)" in md
        else:
            o = r["ours"]
            assert o["status"] == "blended" and o["faces"], r["blend"]
            if o["envelope_error"] is not None:
                assert o["envelope_error"] <= dp.TOLERANCE
                assert o["certificate"]["bound"] is not None and o["certificate"]["bound"] <= dp.TOLERANCE
        assert r["occ"]["status"] in ("blended",) or r["occ"]["status"].startswith("failed")
    for g in dp.pending_groups():
        assert f"**{g.name}**" in md
    assert report["summary"]["step"]["ok"] is True


def test_report_measures_occs_fillet_as_the_test_does(ocp, part, demo):
    """The report's OCC envelope error of the sphere cap foot (a B-spline fillet, not exact) against
    this test's own OCC fillet of the same edge, measured here."""
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet

    _, out = demo
    report = json.loads((out / "report.json").read_text())
    row = next(r for r in report["blends"] if r["blend"] == "sphere cap foot")
    el = next(x for x in _elements(ocp, part, [g for g in dp.GROUPS if g.name == "sphere cap foot"]))
    maker = BRepFilletAPI_MakeFillet(part)
    maker.Add(el.radius, _nearest_edge(ocp, part, el.point))
    maker.Build()
    assert maker.IsDone()
    faces = _blend_faces(ocp, part, maker.Shape())
    assert faces
    here = max(_envelope(ocp, *_samples(f, 80), el.natives, el.radius) for f in faces)
    assert here > 1e-8   # OCC's fillet here is an approximation (a B-spline)
    # the demo samples 40 x 40 points, here 80 x 80 others: its largest error is a little below or at ours
    assert 0.7 * here <= row["occ"]["envelope_error"] <= 1.05 * here


def _colour_count(img):
    rgb = (img * 255).astype(np.uint32)
    return len(np.unique((rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]))


def _png(path):
    import matplotlib.image as mpimg
    img = mpimg.imread(str(path))
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    return img[..., :3]


def test_pictures_are_non_trivial(demo):
    _, out = demo
    part_img = _png(out / "part.png")
    assert part_img.shape[0] >= 500 and part_img.shape[1] >= 1000
    assert _colour_count(part_img) > 200   # shaded, not flat
    r, g, b = part_img[..., 0], part_img[..., 1], part_img[..., 2]
    orange = (r > g + 0.15) & (g > b + 0.1)   # the blend faces' colour, shaded
    assert orange.sum() > 2000
    grey = (np.abs(r - g) < 0.05) & (np.abs(g - b) < 0.12) & (r < 0.9)
    assert grey.sum() > 50000  # the part's own faces
    dev = _png(out / "deviation.png")
    assert dev.shape[0] >= 400
    assert _colour_count(dev) > 100


def test_freecad_backend_blends_the_same_part(ocp, part, step):
    """The demo's blends through FreeCAD's Part (``--backend freecad``) give the same solid: valid,
    and the volume of demo.step (OCC's adaptive volume of both)."""
    from freecad_blendspline.demo import blend_part

    shape, calls = blend_part(part, dp.active_groups(), backend="freecad")
    assert ocp.is_valid(shape) and ocp.solid_count(shape) == 1 and ocp.free_edges(shape) == 0
    assert ocp.volume(shape) == pytest.approx(ocp.volume(step), rel=1e-9)
    assert len(calls) == len(dp.calls(dp.active_groups()))
