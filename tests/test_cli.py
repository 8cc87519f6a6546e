"""The command-line tool as a user runs it (``python -m freecad_blendspline ...`` in a subprocess), and
the checker behind ``blendspline check`` (:mod:`freecad_blendspline.check`) against independent
measurements: exact blends by the kernel (envelope error at rounding level) and OCC's own fillets
where OCC approximates (plane-sphere, sphere-cylinder: 1e-6 .. 1e-5), measured again here by OCC's
point projection (GeomAPI_ProjectPointOnSurf) and by analytic distances."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from freecad_blendspline.backends import get_backend

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def cli(*args, env=None, cwd=None, code=None):
    """Run ``python -m freecad_blendspline *args`` with the checkout first on PYTHONPATH; standard
    error is a pipe (not a terminal), as in CI and scripts."""
    full = dict(os.environ)
    full.pop("BLENDSPLINE_PROGRESS", None)
    full["PYTHONPATH"] = os.pathsep.join([ROOT] + [p for p in [os.environ.get("PYTHONPATH")] if p])
    full.update(env or {})
    cmd = [sys.executable] + (["-c", code] if code else ["-m", "freecad_blendspline"]) + [str(a) for a in args]
    return subprocess.run(cmd, cwd=cwd or ROOT, env=full, capture_output=True, text=True, timeout=300)


# --------------------------------------------------------------------------- shapes


def _fuse(a, b):
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
    op = BRepAlgoAPI_Fuse(a, b)
    op.Build()
    return op.Shape()


def _ax(o, d):
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    return gp_Ax2(gp_Pnt(*map(float, o)), gp_Dir(*map(float, d)))


BOX = (10.0, 8.0, 6.0)
PLATE_BOSS = {"boss_radius": 3.0, "foot": 1.0, "top": 0.5, "top_z": 7.0}


@pytest.fixture(scope="module")
def shapes(tmp_path_factory):
    """Files made once: blend_solid results (box with all edges filleted, r = 1; plate and boss with
    a torus foot r = 1 and a torus top edge r = 0.5), OCC's fillets (plane-sphere r = 1.5,
    sphere-cylinder r = 1), an open shell and a solid made of that open shell."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere
    from OCP.gp import gp_Pnt
    from OCP.TopoDS import TopoDS_Shell

    from freecad_blendspline.solid import blend_solid

    d = tmp_path_factory.mktemp("cli")
    bk = get_backend("ocp")
    out = {}
    box = BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0), *BOX).Shape()
    bk.write_step(blend_solid(box, bk.edges(box), 1.0, backend=bk).shape, str(d / "box.step"))
    out["box"] = d / "box.step"
    plate = BRepPrimAPI_MakeBox(gp_Pnt(-20, -20, -10), 40.0, 40.0, 10.0).Shape()
    boss = BRepPrimAPI_MakeCylinder(_ax((0, 0, -1), (0, 0, 1)), PLATE_BOSS["boss_radius"], 8.0).Shape()
    part = blend_solid(_fuse(plate, boss), [{"near": [-3, 0, 0]}, {"near": [-3, 0, PLATE_BOSS["top_z"]]}],
                       [PLATE_BOSS["foot"], PLATE_BOSS["top"]], backend=bk).shape
    bk.write_step(part, str(d / "boss.step"))
    out["boss"] = d / "boss.step"

    sphere_cap = _fuse(plate, BRepPrimAPI_MakeSphere(gp_Pnt(0, 0, -2), 5.0).Shape())
    rim = [e for e in bk.edges(sphere_cap) if bk.edge_info(e)["kind"] == "circle"
           and abs(bk.edge_info(e)["mid"][2]) < 1e-9]
    bk.write_brep(bk.occ_fillet(sphere_cap, rim, 1.5), str(d / "occ_plane_sphere.brep"))
    out["occ_plane_sphere"] = d / "occ_plane_sphere.brep"
    zc = math.sqrt(32.0)
    post = _fuse(BRepPrimAPI_MakeSphere(gp_Pnt(0, 0, 0), 6.0).Shape(),
                 BRepPrimAPI_MakeCylinder(_ax((0, 0, 0), (0, 0, 1)), 2.0, 12.0).Shape())
    ring = [e for e in bk.edges(post) if abs(bk.edge_info(e)["mid"][2] - zc) < 1e-6]
    bk.write_brep(bk.occ_fillet(post, ring, 1.0), str(d / "occ_sphere_cylinder.brep"))
    out["occ_sphere_cylinder"] = d / "occ_sphere_cylinder.brep"

    shell, builder = TopoDS_Shell(), BRep_Builder()
    builder.MakeShell(shell)
    for f in bk.faces(BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0), *BOX).Shape())[:5]:
        builder.Add(shell, f)
    bk.write_brep(shell, str(d / "open.brep"))
    out["open"] = d / "open.brep"
    bk.write_brep(BRepBuilderAPI_MakeSolid(shell).Solid(), str(d / "unclosed_solid.brep"))
    out["unclosed_solid"] = d / "unclosed_solid.brep"
    (d / "junk.step").write_text("not a STEP file\n")
    out["junk"] = d / "junk.step"
    out["dir"] = d
    return out


# --------------------------------------------------------------------------- the checker on exact blends


@pytest.mark.parametrize("backend", ["ocp", "freecad"])
def test_check_box_with_exact_cylinder_fillets(shapes, backend):
    """Twelve exact cylinder fillets r = 1 between the box's planes: ball radius 1, envelope error at
    rounding level (the axis is at distance 1 from both planes: the analytic error is 0), G1."""
    from freecad_blendspline.check import check_file

    res = check_file(str(shapes["box"]), backend, samples=16)  # exact: any sampling shows it
    a, b, c = BOX
    A, B, C = a - 2, b - 2, c - 2  # Steiner: the inner box grown by r = 1
    assert res.ok and res.volume == pytest.approx(A * B * C + 2 * (A * B + B * C + A * C) + math.pi * (A + B + C)
                                                  + 4.0 / 3.0 * math.pi, rel=1e-9)
    assert res.face_kinds == {"plane": 6, "cylinder": 12, "sphere": 8}
    assert len(res.blends) == 12 and not res.other_tangent_faces
    for blend in res.blends:
        assert blend.surface == "cylinder" and blend.neighbour_surfaces == ("plane", "plane")
        assert blend.radius == pytest.approx(1.0, abs=1e-12)
        assert blend.envelope_error <= 1e-12 and blend.radius_spread <= 1e-12
        assert blend.g1_jump_deg <= 1e-9
        assert blend.ball_side == -1  # convex edges: the ball is inside the material
    assert res.worst_envelope_error <= 1e-12


@pytest.mark.parametrize("backend", ["ocp", "freecad"])
def test_check_boss_with_exact_torus_foot_and_top(shapes, backend):
    """The torus foot (concave, ball outside, r = 1) and top edge (convex, ball inside, r = 0.5):
    envelope error at rounding level; the boss cylinder between them touches two tori tangentially
    but is no rolling-ball blend of them (its axis is not at distance 3 from both)."""
    from freecad_blendspline.check import check_file

    res = check_file(str(shapes["boss"]), backend)
    assert res.ok
    by_radius = sorted(res.blends, key=lambda b: b.radius)
    assert [b.surface for b in by_radius] == ["torus", "torus"]
    top, foot = by_radius
    assert foot.radius == pytest.approx(PLATE_BOSS["foot"], abs=1e-12) and foot.ball_side == 1
    assert sorted(foot.neighbour_surfaces) == ["cylinder", "plane"]
    assert top.radius == pytest.approx(PLATE_BOSS["top"], abs=1e-12) and top.ball_side == -1
    assert sorted(top.neighbour_surfaces) == ["cylinder", "plane"]
    for blend in res.blends:
        assert blend.envelope_error <= 1e-12 and blend.g1_jump_deg <= 1e-9
    assert [b.surface for b in res.other_tangent_faces] == ["cylinder"]


# --------------------------------------------------------------------------- the checker on OCC's fillets


def _independent_samples(face, n):
    """Points and outward normals of an OCC face on an n x n grid of its UV bounds, kept where
    BRepTopAdaptor_FClass2d says in or on; normals by BRepLProp_SLProps (the face's orientation
    applied here), not the backend's BRepGProp_Face."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepLProp import BRepLProp_SLProps
    from OCP.BRepTools import BRepTools
    from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
    from OCP.gp import gp_Pnt2d
    from OCP.TopAbs import TopAbs_OUT, TopAbs_REVERSED

    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    inside = BRepTopAdaptor_FClass2d(face, 1e-9)
    props = BRepLProp_SLProps(BRepAdaptor_Surface(face, True), 1, 1e-9)
    flip = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
    pts, nrm = [], []
    for u in np.linspace(u0, u1, n):
        for v in np.linspace(v0, v1, n):
            if inside.Perform(gp_Pnt2d(float(u), float(v))) == TopAbs_OUT:
                continue
            props.SetParameters(float(u), float(v))
            if props.IsNormalDefined():
                pts.append(props.Value().Coord())
                nrm.append(flip * np.array(props.Normal().Coord()))
    return np.array(pts), np.array(nrm)


def _projected_distance(surface, points):
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.gp import gp_Pnt
    return np.array([GeomAPI_ProjectPointOnSurf(gp_Pnt(*map(float, p)), surface).LowerDistance() for p in points])


def _edge_normal_jump(face, neighbours, n=200):
    """Largest angle (degrees) between the face's outward normal (BRepLProp_SLProps at the projection
    of the edge point) and a neighbour's analytic outward normal, over n points of each edge of the
    face that lies on that neighbour (``neighbours``: (signed distance, outward normal) functions)."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
    from OCP.BRepLProp import BRepLProp_SLProps
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.gp import gp_Pnt
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    surf = BRep_Tool.Surface_s(face)
    props = BRepLProp_SLProps(BRepAdaptor_Surface(face, True), 1, 1e-9)
    flip = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
    worst, used = 0.0, 0
    exp = TopExp_Explorer(face, TopAbs_EDGE)
    while exp.More():
        curve = BRepAdaptor_Curve(TopoDS.Edge_s(exp.Current()))
        exp.Next()
        pts = [np.array(curve.Value(float(t)).Coord())
               for t in np.linspace(curve.FirstParameter(), curve.LastParameter(), n)]
        for dist, normal in neighbours:
            if max(abs(dist(p)) for p in pts) > 1e-4:
                continue  # not a contact edge with this neighbour (OCC's are within ~1e-5 of it)
            for p in pts:
                u, v = GeomAPI_ProjectPointOnSurf(gp_Pnt(*p), surf).LowerDistanceParameters()
                props.SetParameters(u, v)
                a, b = flip * np.array(props.Normal().Coord()), normal(p)
                worst = max(worst, math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), a @ b)))
                used += 1
    assert used >= 2 * n  # both contact edges were found
    return worst


def _occ_cases():
    from OCP.Geom import Geom_CylindricalSurface, Geom_Plane, Geom_SphericalSurface
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt

    up = gp_Dir(0, 0, 1)
    unit = lambda v: v / np.linalg.norm(v)  # noqa: E731
    return {
        # plate top z = 0 and the sphere |p - (0, 0, -2)| = 5, ball r = 1.5 outside both (concave rim)
        "occ_plane_sphere": (1.5, ("plane", "sphere"),
                             [Geom_Plane(gp_Ax3(gp_Pnt(0, 0, 0), up)),
                              Geom_SphericalSurface(gp_Ax3(gp_Pnt(0, 0, -2), up), 5.0)],
                             [(lambda p: p[2], lambda p: np.array([0.0, 0.0, 1.0])),
                              (lambda p: np.linalg.norm(p - [0, 0, -2]) - 5.0, lambda p: unit(p - [0, 0, -2]))]),
        # the sphere |p| = 6 and the coaxial cylinder rho = 2, ball r = 1 outside both
        "occ_sphere_cylinder": (1.0, ("cylinder", "sphere"),
                                [Geom_SphericalSurface(gp_Ax3(gp_Pnt(0, 0, 0), up), 6.0),
                                 Geom_CylindricalSurface(gp_Ax3(gp_Pnt(0, 0, 0), up), 2.0)],
                                [(lambda p: np.linalg.norm(p) - 6.0, unit),
                                 (lambda p: math.hypot(p[0], p[1]) - 2.0,
                                  lambda p: unit(np.array([p[0], p[1], 0.0])))]),
    }


@pytest.mark.parametrize("name", ["occ_plane_sphere", "occ_sphere_cylinder"])
def test_check_measures_occ_fillet_like_an_independent_measurement(shapes, name):
    """OCC's BRepFilletAPI_MakeFillet approximates these rolling-ball blends by a B-spline.  The
    checker's radius, envelope error and G1 jump agree with the same quantities measured here
    independently: the ball centres p + s r n of a denser grid (101 x 101, normals by
    BRepLProp_SLProps) projected by GeomAPI_ProjectPointOnSurf on OCC's analytic surfaces of the two
    quadrics, at the requested radius; the normal jump against the analytic normals at 200 points
    per contact edge.  The grids differ, so the maxima agree to sampling (the error oscillates
    between knots): within 30% here."""
    from freecad_blendspline.check import check_file

    radius, kinds, surfaces, normals = _occ_cases()[name]
    bk = get_backend("ocp")
    res = check_file(str(shapes[name]), bk)
    assert res.ok and len(res.blends) == 1 and not res.other_tangent_faces
    (blend,) = res.blends
    assert blend.surface == "bspline" and tuple(sorted(blend.neighbour_surfaces)) == kinds
    assert blend.ball_side == 1  # a concave edge: the ball is outside the material
    assert blend.radius == pytest.approx(radius, abs=1e-4 * radius)
    assert blend.radius_spread <= 1e-3 * radius

    face = bk.faces(bk.read_brep(str(shapes[name])))[blend.face]
    pts, nrm = _independent_samples(face, 101)
    centres = pts + radius * nrm
    independent = max(float(np.max(np.abs(_projected_distance(s, centres) - radius))) for s in surfaces)
    assert independent > 1e-7  # OCC approximates: the error is real, not rounding
    assert 0.7 * independent <= blend.envelope_error <= 1.3 * independent, (blend.envelope_error, independent)

    jump = _edge_normal_jump(face, normals)
    assert jump > 1e-6
    assert 0.6 * jump <= blend.g1_jump_deg <= 1.3 * jump, (blend.g1_jump_deg, jump)

    # FreeCAD's backend (its own OCCT) reads the same file and measures the same numbers
    fc = check_file(str(shapes[name]), "freecad")
    (same,) = fc.blends
    assert same.face == blend.face and same.radius == pytest.approx(blend.radius, rel=1e-9)
    assert same.envelope_error == pytest.approx(blend.envelope_error, rel=1e-3)
    assert same.g1_jump_deg == pytest.approx(blend.g1_jump_deg, rel=1e-2)


@pytest.mark.parametrize("backend", ["ocp", "freecad"])
def test_unreadable_files_are_bad_input(shapes, backend):
    """Both backends say which file they cannot read (FreeCAD's readers raised a bare RuntimeError or
    returned a null shape)."""
    from freecad_blendspline.check import read_shape
    from kernel.errors import BadInputError

    junk_brep = shapes["dir"] / "junk.brep"
    junk_brep.write_text("not a BREP file\n")
    for path in (shapes["junk"], junk_brep, shapes["dir"] / "missing.brep"):
        with pytest.raises(BadInputError, match=path.name):
            read_shape(str(path), backend)


@pytest.mark.parametrize("backend", ["ocp", "freecad"])
def test_backend_sampling_used_by_the_checker(backend):
    """``edge_points``, ``face_samples`` and ``face_normals`` on a cylinder patch r = 2 (angle 0..pi/2,
    height 0..3): points on the cylinder inside the patch, outward normals radial; edge points on the
    edge; and on a box sewn from six planar faces (forward and reversed), normals outward."""
    from kernel.quadrics import Cylinder

    bk = get_backend(backend)
    cyl = Cylinder((0, 0, 0), (0, 0, 1), 2.0)
    face = bk.face_on_range(bk.quadric_to_native(cyl), 0.0, math.pi / 2, 0.0, 3.0)
    pts, nrm = bk.face_samples(face, 9)
    assert pts.shape == (81, 3) and nrm.shape == (81, 3)
    rho = np.hypot(pts[:, 0], pts[:, 1])
    assert np.max(np.abs(rho - 2.0)) <= 1e-12
    assert pts[:, 0].min() >= -1e-12 and pts[:, 1].min() >= -1e-12 and 0 - 1e-12 <= pts[:, 2].min()
    assert pts[:, 2].max() <= 3 + 1e-12
    radial = np.column_stack([pts[:, 0], pts[:, 1], np.zeros(len(pts))]) / rho[:, None]
    assert np.max(np.abs(nrm - radial)) <= 1e-12
    assert np.max(np.abs(bk.face_normals(face, pts + 0.5 * radial) - radial)) <= 1e-12  # feet on the face
    for edge in bk.edges(face):
        e = bk.edge_points(edge, 7)
        assert e.shape == (7, 3) and np.max(np.abs(cyl.signed_distance(e))) <= 1e-12
        assert bk.distance(edge, e[3]) <= 1e-12
    # the faces of a box, forward and reversed: outward normals point away from its centre
    box = bk.sew([bk.planar_face_from_edges([bk.edge_from_curve(_segment(a, b)) for a, b in loop])
                  for loop in _box_loops(10.0, 8.0, 6.0)])
    centre = np.array([5.0, 4.0, 3.0])
    for f in bk.faces(box):
        p, n = bk.face_samples(f, 4)
        outward = np.sum((p - centre) * n, axis=1)
        assert len(p) == 16 and np.all(outward > 0.0) and np.allclose(np.linalg.norm(n, axis=1), 1.0)
        assert np.max(np.abs(bk.face_normals(f, p) - n)) <= 1e-12


def _segment(a, b):
    from kernel.nurbs import NurbsCurve
    return NurbsCurve(1, [0.0, 1.0], [2, 2], [a, b], None)


def _box_loops(a, b, c):
    """The six faces of the box [0, a] x [0, b] x [0, c] as loops of corner pairs."""
    corners = {(i, j, k): (i * a, j * b, k * c) for i in (0, 1) for j in (0, 1) for k in (0, 1)}
    quads = [[(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)],
             [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)], [(0, 1, 0), (1, 1, 0), (1, 1, 1), (0, 1, 1)],
             [(0, 0, 0), (0, 1, 0), (0, 1, 1), (0, 0, 1)], [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)]]
    return [[(corners[q[i]], corners[q[(i + 1) % 4]]) for i in range(4)] for q in quads]


# --------------------------------------------------------------------------- the command line


def _one_line_error(proc):
    """The command's standard error: exactly one line, 'blendspline: ...', no traceback."""
    err = proc.stderr.strip()
    assert err.count("\n") == 0 and err.startswith("blendspline: ") and "Traceback" not in err, proc.stderr
    return err


def test_help_lists_commands_exit_codes_and_job_kinds():
    from freecad_blendspline.jobs import JOBS

    proc = cli("--help")
    assert proc.returncode == 0 and proc.stderr == ""
    out = proc.stdout
    for word in ("run", "check", "demo", "exit codes", "examples"):
        assert word in out
    assert all(name in out for name in JOBS) and len(JOBS) >= 6
    for command, words in (("run", ("JOB.json", "--out", "--report", "--backend", "exit codes", "radius too large")),
                           ("check", ("FILE", "--samples", "envelope error", "exit codes")),
                           ("demo", ("--out", "DIR"))):
        proc = cli(command, "--help")
        assert proc.returncode == 0 and all(w in proc.stdout for w in words), proc.stdout
    proc = cli()
    assert proc.returncode == 2 and "COMMAND" in proc.stderr  # no command: argparse's usage error


def test_run_bad_input_exits_2_with_one_line_naming_the_problem(tmp_path):
    plane = {"type": "plane", "origin": [0, 0, 0], "normal": [0, 0, 1]}
    cylinder = {"type": "cylinder", "origin": [0, 0, 0], "axis": [0, 0, 1], "radius": 3}
    jobs = {
        "malformed": ('{"format": "blendspline/1", "job": "blend", ', ["cannot read the job file", "malformed.json",
                                                                       "line 1"]),
        # the ball inside the cylinder R = 3 on the plane: its spine circle has radius 3 - r and the
        # blend torus stays a ring torus only for r < 3 - r, i.e. r < 1.5 (the limit)
        "too_large": (json.dumps({"format": "blendspline/1", "job": "blend", "surfaces": [plane, cylinder],
                                  "radius": 2.0, "ball_side": [1, -1]}), ["radius_too_large", "1.5"]),
        "unknown": (json.dumps({"format": "blendspline/1", "job": "frobnicate"}), ["unknown job", "frobnicate",
                                                                                   "blend_solid"]),
        "missing_input": (json.dumps({"format": "blendspline/1", "job": "blend_solid", "input": "nothere.step",
                                      "edges": "all", "radius": 1.0}), ["no such input file", "nothere.step"]),
    }
    for name, (text, words) in jobs.items():
        (tmp_path / f"{name}.json").write_text(text)
        (tmp_path / f"{name}.step").write_text("an old result")
        proc = cli("run", tmp_path / f"{name}.json")
        assert proc.returncode == 2, (name, proc.stderr)
        err = _one_line_error(proc)
        assert all(w in err for w in words), (name, err)
        assert not (tmp_path / f"{name}.step").exists()  # no result, and the old one is gone
        report = json.loads((tmp_path / f"{name}.report.json").read_text())
        assert report["ok"] is False and report["error"]["message"].split()[0] in err
    too_large = json.loads((tmp_path / "too_large.report.json").read_text())
    assert too_large["error"]["limit"] == pytest.approx(1.5, rel=1e-6)
    proc = cli("run", tmp_path / "no_such_job.json")
    assert proc.returncode == 2 and "no_such_job.json" in _one_line_error(proc)
    good = {"format": "blendspline/1", "job": "nurbs_of_quadric", "surface": plane, "u_range": [0, 1],
            "v_range": [0, 1]}
    (tmp_path / "good.json").write_text(json.dumps(good))
    proc = cli("run", tmp_path / "good.json", "--out", tmp_path / "no_such_folder" / "x.step")
    assert proc.returncode == 2, proc.stderr
    assert "no_such_folder" in _one_line_error(proc) and "does not exist" in _one_line_error(proc)


def test_check_command_output_and_exit_codes(shapes):
    proc = cli("check", shapes["box"], "--samples", "12")
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    lines = proc.stdout.splitlines()
    assert "valid (BRepCheck), 1 solid(s), 0 free edge(s)" in lines[0]
    assert "blend faces: 12" in lines and lines[-1].startswith("worst: envelope error")
    assert sum(1 for line in lines if "cylinder r = 1:" in line and "envelope error" in line) == 12

    # a solid made of an open shell: BRepCheck finds it invalid, the missing face leaves 4 free edges
    proc = cli("check", shapes["unclosed_solid"])
    assert proc.returncode == 2 and proc.stdout.splitlines()[0].endswith(
        "INVALID (BRepCheck), 1 solid(s), 4 free edge(s), largest edge tolerance 1e-07"), proc.stdout
    assert "volume" not in proc.stdout and "blend faces: 0" in proc.stdout
    for path, words in ((shapes["dir"] / "missing.step", ["cannot read", "no such file"]),
                        (shapes["junk"], ["cannot read", "junk.step"])):
        proc = cli("check", path)
        assert proc.returncode == 2 and all(w in _one_line_error(proc) for w in words)
    proc = cli("check", shapes["box"], "--samples", "1")
    assert proc.returncode == 2 and "--samples" in proc.stderr


_NO_DELAY = ("import sys, freecad_blendspline.progress as p; p.SHOW_AFTER_SECONDS = 0.0; "
             "from freecad_blendspline.cli import main; sys.exit(main(sys.argv[1:]))")


def test_progress_bars_quiet_off_a_terminal_and_drawn_when_asked(shapes):
    """Standard error is a pipe here: nothing is drawn by default (even with tqdm's two-second delay
    set to 0 in the child, so that a short run would show a bar); with BLENDSPLINE_PROGRESS=1 the bar
    over the blend faces is drawn, on standard error only."""
    quiet = cli("check", shapes["boss"], "--samples", "8", code=_NO_DELAY)
    assert quiet.returncode == 0 and quiet.stderr == ""
    on = cli("check", shapes["boss"], "--samples", "8", code=_NO_DELAY, env={"BLENDSPLINE_PROGRESS": "1"})
    assert on.returncode == 0 and "checking blend faces" in on.stderr and "/3 [" in on.stderr, on.stderr
    assert on.stdout == quiet.stdout and "blend faces: 2" in on.stdout
