"""The job runner of JOBS.md, run as a user runs it: ``python -m freecad_blendspline run JOB.json``."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REPORT_KEYS = {"format", "job", "ok", "error", "faces", "certificate", "max_radius", "seconds"}


def run_cli(tmp_path, job, *, name="job", raw=None, backend=None, stale_step=False):
    job_path = tmp_path / f"{name}.json"
    job_path.write_text(raw if raw is not None else json.dumps(job))
    out, report = tmp_path / f"{name}.step", tmp_path / f"{name}.report.json"
    if stale_step:
        out.write_text("old result")
    cmd = [sys.executable, "-m", "freecad_blendspline", "run", str(job_path), "--out", str(out),
           "--report", str(report)]
    if backend:
        cmd += ["--backend", backend]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    data = json.loads(report.read_text())
    assert REPORT_KEYS <= set(data), data
    assert data["format"] == "blendspline-report/1"
    return proc, data, out


QUADRIC_JOBS = [
    ({"type": "plane", "origin": [1, 2, 3], "normal": [0.2, -0.4, 1]}, [-5, 7], [-2, 3]),
    ({"type": "cylinder", "origin": [0, 0, 0], "axis": [1, 1, 0], "radius": 2.5}, [0, 2 * math.pi], [-4, 6]),
    ({"type": "cylinder", "origin": [3, 0, 1], "axis": [0, 0, -1], "radius": 0.7}, [0.3, 2.2], [0, 1]),
    ({"type": "cone", "apex": [0, 0, 0], "axis": [0, 0, 1], "half_angle": 0.5}, [0, 2 * math.pi], [1, 5]),
    ({"type": "sphere", "center": [1, -1, 2], "radius": 3}, [0, 2 * math.pi], [-math.pi / 2, math.pi / 2]),
    ({"type": "sphere", "center": [0, 0, 0], "radius": 1}, [1.0, 2.5], [-0.5, 0.7]),
    ({"type": "torus", "center": [0, 0, 0], "axis": [0, 1, 1], "major_radius": 5, "minor_radius": 1.5},
     [0, 2 * math.pi], [0, 2 * math.pi]),
    ({"type": "torus", "center": [2, 2, 2], "axis": [0, 0, 1], "major_radius": 4, "minor_radius": 1},
     [0, math.pi / 2], [0, math.pi / 2]),
]


@pytest.mark.parametrize("surface, u_range, v_range", QUADRIC_JOBS)
def test_nurbs_of_quadric_job(tmp_path, surface, u_range, v_range):
    """Exit 0, a STEP whose face lies on OCC's analytic surface, and a report that says so."""
    from freecad_blendspline.backends import get_backend
    from kernel.quadrics import quadric_from_dict

    job = {"format": "blendspline/1", "job": "nurbs_of_quadric", "surface": surface,
           "u_range": u_range, "v_range": v_range}
    proc, report, out = run_cli(tmp_path, job)
    assert proc.returncode == 0, proc.stderr + json.dumps(report)
    assert report["ok"] and report["error"] is None
    (face,) = report["faces"]
    assert face["exact"] and face["rational"] == (surface["type"] != "plane")
    cert = report["certificate"]
    assert cert["bound"] == 0.0 and cert["exact"] and cert["measured"] <= 1e-9 and cert["samples"] > 1000
    # independent check of the written file: read it back with OCC, measure against OCC's surface
    backend = get_backend("ocp")
    faces = backend.faces(backend.read_step(str(out)))
    assert len(faces) == 1 and backend.is_valid(faces[0])
    nurbs = backend.face_info(faces[0])["nurbs"]
    assert nurbs.is_rational == face["rational"] and list(nurbs.shape) == face["poles"]
    (a, b), (c, d) = nurbs.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 17), np.linspace(c, d, 17), indexing="ij")
    native = backend.quadric_to_native(quadric_from_dict(surface))
    size = max(abs(x) for x in np.ravel(nurbs.poles)) + 1.0
    assert backend.distance_to_surface(native, nurbs.evaluate(uu, vv).reshape(-1, 3)).max() <= 1e-11 * size


def test_nurbs_of_quadric_job_through_freecad(tmp_path):
    surface, u_range, v_range = QUADRIC_JOBS[6]
    job = {"job": "nurbs_of_quadric", "surface": surface, "u_range": u_range, "v_range": v_range}
    proc, report, out = run_cli(tmp_path, job, backend="freecad")
    assert proc.returncode == 0, proc.stderr
    assert report["ok"] and report["certificate"]["measured"] <= 1e-9 and out.is_file()


@pytest.mark.parametrize("job, kind, words", [
    ({"job": "nurbs_of_quadric", "surface": {"type": "cylinder", "origin": [0, 0, 0], "axis": [0, 0, 0],
                                              "radius": 1}, "u_range": [0, 1], "v_range": [0, 1]}, "bad_input", "axis"),
    ({"job": "nurbs_of_quadric", "surface": {"type": "sphere", "center": [0, 0, 0], "radius": -1},
      "u_range": [0, 1], "v_range": [0, 1]}, "bad_input", "radius"),
    ({"job": "nurbs_of_quadric", "surface": {"type": "plane", "origin": [0, 0, 0], "normal": [0, 0, 1]},
      "u_range": [1, 0], "v_range": [0, 1]}, "bad_input", "u_range"),
    ({"job": "nurbs_of_quadric", "surface": {"type": "plane", "origin": [0, 0, 0], "normal": [0, 0, 1]},
      "v_range": [0, 1]}, "bad_input", "u_range"),
    ({"job": "nurbs_of_quadric", "surface": {"type": "blob"}, "u_range": [0, 1], "v_range": [0, 1]},
     "bad_input", "blob"),
    ({"job": "nurbs_of_quadric"}, "bad_input", "surface"),
    ({"job": "fillet_everything"}, "unsupported", "fillet_everything"),
    ({"format": "blendspline/9", "job": "nurbs_of_quadric"}, "unsupported", "format"),
    ({"format": "blendspline/1"}, "bad_input", "job"),
    ([1, 2, 3], "bad_input", "object"),
])
def test_bad_jobs_exit_2_and_remove_the_old_step(tmp_path, job, kind, words):
    proc, report, out = run_cli(tmp_path, job, stale_step=True)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert report["ok"] is False
    assert report["error"]["kind"] == kind
    assert words in report["error"]["message"]
    assert not out.exists()
    assert kind in proc.stderr


@pytest.mark.parametrize("raw", ['{"job": "nurbs_of_quadric", "surface": {', "", "\x00\x01", '{"job": NaN}'])
def test_truncated_or_broken_json_is_bad_input(tmp_path, raw):
    proc, report, out = run_cli(tmp_path, None, raw=raw, stale_step=True)
    assert proc.returncode == 2
    assert report["error"]["kind"] == "bad_input"
    assert not out.exists()


def test_nan_in_job_is_bad_input(tmp_path):
    raw = ('{"job": "nurbs_of_quadric", "surface": {"type": "sphere", "center": [0, NaN, 0], "radius": 1},'
           ' "u_range": [0, 1], "v_range": [0, 1]}')
    proc, report, _ = run_cli(tmp_path, None, raw=raw)
    assert proc.returncode == 2 and report["error"]["kind"] == "bad_input"


def test_job_file_is_not_modified(tmp_path):
    job = {"job": "nurbs_of_quadric", "surface": {"type": "sphere", "center": [0, 0, 0], "radius": 2},
           "u_range": [0, 1], "v_range": [0, 1]}
    text = json.dumps(job, indent=1)
    proc, _, _ = run_cli(tmp_path, None, raw=text)
    assert proc.returncode == 0
    assert (tmp_path / "job.json").read_text() == text


def test_help_reads_well():
    proc = subprocess.run([sys.executable, "-m", "freecad_blendspline", "--help"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0
    assert "run" in proc.stdout and "demo" in proc.stdout


def test_internal_error_exits_1_with_a_report(tmp_path, monkeypatch):
    """A bug in a handler: exit 1, kind internal, the report still written, no STEP left behind."""
    from freecad_blendspline import jobs

    def broken(job, ctx):
        raise RuntimeError("deliberate bug")

    monkeypatch.setitem(jobs.JOBS, "broken_for_test", broken)
    job_path = tmp_path / "j.json"
    job_path.write_text(json.dumps({"job": "broken_for_test"}))
    out, report_path = tmp_path / "j.step", tmp_path / "j.report.json"
    out.write_text("old")
    code = jobs.run_job_file(str(job_path), str(out), str(report_path))
    report = json.loads(report_path.read_text())
    assert code == 1 and report["ok"] is False
    assert report["error"]["kind"] == "internal" and "deliberate bug" in report["error"]["message"]
    assert not out.exists()


def test_tolerance_unreachable_is_exit_2_with_the_limit(tmp_path, monkeypatch):
    """A certificate that misses its tolerance is an error, never a silent success."""
    from freecad_blendspline import jobs
    from kernel.certify import Certificate

    def sloppy(job, ctx):
        Certificate(tolerance=1e-9, bound=2e-6, measured=1e-7, samples=10, method="test").require()

    monkeypatch.setitem(jobs.JOBS, "sloppy_for_test", sloppy)
    job_path = tmp_path / "j.json"
    job_path.write_text(json.dumps({"job": "sloppy_for_test"}))
    code = jobs.run_job_file(str(job_path), str(tmp_path / "j.step"), str(tmp_path / "r.json"))
    report = json.loads((tmp_path / "r.json").read_text())
    assert code == 2 and report["error"]["kind"] == "tolerance_unreachable"
    assert report["error"]["limit"] == pytest.approx(2e-6)
    assert "1e-09 not met" in report["error"]["message"]


def _erbs_job(bfunction, tolerance=1e-8, **extra):
    patch = lambda dz: {"kind": "bezier", "poles": [[[0, 0, dz], [0, 1, 0]], [[1, 0, 0], [1, 1, 1]]]}  # noqa: E731
    shift = lambda p, dx: {"kind": "bezier", "poles": [[[x + dx, y, z] for x, y, z in row] for row in p["poles"]]}  # noqa: E731
    return {"format": "blendspline/1", "job": "erbs_to_nurbs", "tolerance": tolerance, **extra,
            "erbs": {"kind": "surface", "bfunction": bfunction,
                     "knots_u": [0, 0, 1, 2, 2], "closed_u": False, "knots_v": [0, 0, 1, 1], "closed_v": False,
                     "local_patches": [[shift(patch(0.0), k), shift(patch(0.3 * k), k)] for k in range(3)]}}


@pytest.mark.parametrize("bfunction, exact", [({"kind": "beta", "order": 2}, True),
                                              ({"kind": "rational", "order": 1}, True),
                                              ({"kind": "erb"}, False)])
def test_erbs_to_nurbs_job(tmp_path, bfunction, exact):
    """The STEP face equals the ERBS within the certificate's bound, measured here independently:
    the face read back and evaluated by OCC, the ERBS by its own evaluator (the ERB by quadrature)."""
    from freecad_blendspline.backends import get_backend
    from kernel.bfunctions import ERBFunction
    from kernel.erbs import ErbsSurface

    job = _erbs_job(bfunction)
    proc, report, out = run_cli(tmp_path, job)
    assert proc.returncode == 0, proc.stderr + json.dumps(report)
    cert = report["certificate"]
    assert report["faces"][0]["exact"] is exact and cert["exact"] is exact
    assert cert["measured"] <= cert["bound"] + 1e-14 if not exact else cert["bound"] == 0.0
    assert cert["bound"] <= 1e-8
    erbs = ErbsSurface.from_json(job["erbs"])
    if not exact:  # the reference ERB: scipy quadrature per point, not the table the converter used
        erbs = ErbsSurface(erbs.knots_u, erbs.knots_v, erbs.local_patches, ERBFunction(method="quadrature"),
                           erbs.closed_u, erbs.closed_v)
    backend = get_backend("ocp")
    (face,) = backend.faces(backend.read_step(str(out)))
    assert backend.is_valid(face)
    native = backend.face_surface(face)
    rng = np.random.default_rng(0)
    (a, b), (c, d) = erbs.domain
    u, v = rng.uniform(a, b, 60), rng.uniform(c, d, 60)
    dev = np.linalg.norm(backend.evaluate_surface(native, u, v) - erbs.evaluate(u, v), axis=-1).max()
    assert dev <= max(cert["bound"], 1e-12) + 1e-11  # + STEP's 12 significant digits


@pytest.mark.parametrize("change, kind, words", [
    ({"tolerance": 0}, "bad_input", "tolerance"),
    ({"max_degree": 30}, "bad_input", "max_degree"),
    ({"tolerance": 1e-15, "max_degree": 4}, "tolerance_unreachable", "1e-15"),
])
def test_erbs_to_nurbs_job_bad_input(tmp_path, change, kind, words):
    job = {**_erbs_job({"kind": "erb"}), **change}
    proc, report, out = run_cli(tmp_path, job, stale_step=True)
    assert proc.returncode == 2, proc.stderr
    assert report["error"]["kind"] == kind and words in report["error"]["message"]
    assert not out.exists()


def test_cli_check_reports_a_valid_blended_solid_and_refuses_garbage(tmp_path):
    """`blendspline check`: a rounded box written by the blend_solid path is one valid closed solid with
    its face types listed (exit 0); a file that is not STEP exits 2 with a readable message."""
    from freecad_blendspline.backends import get_backend
    from freecad_blendspline.solid import blend_edges
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.gp import gp_Pnt

    ocp = get_backend("ocp")
    solid = blend_edges(BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0), 10.0, 8.0, 6.0).Shape(), [{"near": [5, 0, 0]}], 1.0)
    path = tmp_path / "part.step"
    ocp.write_step(solid, str(path))
    proc = subprocess.run([sys.executable, "-m", "freecad_blendspline", "check", str(path)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "valid (BRepCheck), 1 solid(s), 0 free edge(s)" in proc.stdout
    assert "1 cylinder" in proc.stdout and "6 plane" in proc.stdout
    bad = tmp_path / "bad.step"
    bad.write_text("not a step file")
    proc = subprocess.run([sys.executable, "-m", "freecad_blendspline", "check", str(bad)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and "cannot read" in proc.stderr
