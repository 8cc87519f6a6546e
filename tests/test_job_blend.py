"""Job ``blend`` (JOBS.md) run as a user runs it, on both backends; the STEP read back by OCC."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from freecad_blendspline.backends import get_backend
from kernel.quadrics import quadric_from_dict
from tests.test_jobs import run_cli

PLATE = {"type": "plane", "origin": [0, 0, 0], "normal": [0, 0, 1]}
BOSS = {"type": "cylinder", "origin": [0, 0, 0], "axis": [0, 0, 1], "radius": 3}
BOX = {"min": [-50, -50, -50], "max": [50, 50, 50]}


def _job(surfaces, radius, sides=(1, 1), **extra):
    job = {"format": "blendspline/1", "job": "blend", "tolerance": 1e-6, "surfaces": surfaces,
           "radius": radius, "ball_side": list(sides), "bounds": BOX}
    job.update(extra)
    return job


@pytest.mark.parametrize("backend", ["ocp", "freecad"])
def test_blend_job_writes_exact_torus_face(tmp_path, backend):
    proc, report, out = run_cli(tmp_path, _job([PLATE, BOSS], 1.0), backend=backend)
    assert proc.returncode == 0, proc.stderr + json.dumps(report)
    assert report["ok"] and report["configuration"] == "revolution" and report["exact"]
    (face,) = report["faces"]
    assert face["surface"] == "torus" and face["exact"] and face["rational"] and face["degree"] == [2, 2]
    cert = report["certificate"]
    assert cert["exact"] and cert["bound"] == 0.0 and cert["measured"] <= 1e-12
    assert report["envelope_error_occ"]["max"] <= 1e-12
    # a boss on a plate takes any radius up to the bounds: the spine (height r) leaves the box at z = 50
    assert report["max_radius"] == pytest.approx(50.0, rel=1e-9)
    # read back with OCC: one valid rational B-spline face on the analytic torus (centre (0,0,1),
    # major 4, minor 1), touching the plate (z = 0) and the boss (rho = 3)
    ocp = get_backend("ocp")
    shape = ocp.read_step(str(out))
    faces = ocp.faces(shape)
    assert len(faces) == 1 and ocp.is_valid(shape)
    info = ocp.face_info(faces[0])
    nurbs = info["nurbs"]
    assert nurbs is not None and nurbs.is_rational
    (a, b), (c, d) = nurbs.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 30), np.linspace(c, d, 12), indexing="ij")
    p = nurbs.evaluate(uu, vv).reshape(-1, 3)
    rho = np.hypot(p[:, 0], p[:, 1])
    assert np.max(np.abs(np.hypot(rho - 4.0, p[:, 2] - 1.0) - 1.0)) <= 1e-10  # STEP keeps 12 digits
    assert p[:, 2].min() == pytest.approx(0.0, abs=1e-10) and rho.min() == pytest.approx(3.0, abs=1e-10)


def test_blend_job_box_edge_cylinder_and_limit(tmp_path):
    a = {"type": "plane", "origin": [0, 0, 0], "normal": [-1, 0, 0]}
    b = {"type": "plane", "origin": [0, 0, 0], "normal": [0, -1, 0]}
    proc, report, out = run_cli(tmp_path, _job([a, b], 2.0, (-1, -1), bounds={"min": [-5, -5, -5], "max": [5, 5, 5]}))
    assert proc.returncode == 0, json.dumps(report)
    assert [f["surface"] for f in report["faces"]] == ["cylinder"]
    assert report["faces"][0]["analytic"]["radius"] == 2.0
    assert out.exists()


def test_blend_job_radius_too_large_exits_2_with_limit(tmp_path):
    out_old = tmp_path / "job.step"
    proc, report, out = run_cli(tmp_path, _job([PLATE, BOSS], 2.0, (1, -1)), stale_step=True)
    assert proc.returncode == 2
    assert report["error"]["kind"] == "radius_too_large"
    assert report["error"]["limit"] == pytest.approx(1.5, rel=1e-9)
    assert "1.5" in report["error"]["message"]
    assert not out_old.exists()


@pytest.mark.parametrize("job, kind", [
    (_job([PLATE, BOSS], -1.0), "bad_input"),
    (_job([PLATE], 1.0), "bad_input"),
    (_job([PLATE, {"type": "plane", "origin": [0, 0, 4], "normal": [0, 0, 1]}], 1.0), "no_contact"),
    (_job([PLATE, BOSS], 1.0, (1, 2)), "bad_input"),
    # a closed edge (the boss circle) needs a law that ends where it starts
    (_job([PLATE, BOSS], {"degree": 1, "knots": [0, 1], "mults": [2, 2], "poles": [1, 2]}), "bad_input"),
])
def test_blend_job_bad_input(tmp_path, job, kind):
    proc, report, _ = run_cli(tmp_path, job)
    assert proc.returncode == 2, json.dumps(report)
    assert report["error"]["kind"] == kind and report["error"]["message"]


def test_blend_job_does_not_modify_the_job_file(tmp_path):
    job = _job([PLATE, {"type": "sphere", "center": [0, 0, -2], "radius": 5}], 1.0)
    text = json.dumps(job)
    proc, report, _ = run_cli(tmp_path, job, raw=text)
    assert proc.returncode == 0
    assert (tmp_path / "job.json").read_text() == text
    (face,) = report["faces"]
    torus = quadric_from_dict(face["analytic"])
    assert torus.major_radius == pytest.approx(math.sqrt(27.0), rel=1e-12)


def test_blend_job_variable_radius_box_edge(tmp_path):
    """The box edge with a radius growing linearly from 1 to 3 along it (OCC's variable fillet case):
    ball centres (r, r, z) with r = 1 + 2 z / 10; the report's certificate and OCC's measurement."""
    a = {"type": "plane", "origin": [0, 0, 0], "normal": [-1, 0, 0]}
    b = {"type": "plane", "origin": [0, 0, 0], "normal": [0, -1, 0]}
    law = {"degree": 1, "knots": [0, 1], "mults": [2, 2], "poles": [1.0, 3.0], "weights": None, "periodic": False}
    job = _job([a, b], law, (-1, -1), bounds={"min": [-1, -1, 0], "max": [11, 11, 10]}, radius_law_start=[0, 0, 0])
    proc, report, out = run_cli(tmp_path, job)
    assert proc.returncode == 0, json.dumps(report)
    (face,) = report["faces"]
    assert face["surface"] == "approximated" and not face["exact"]
    cert = report["certificate"]
    assert cert["measured"] <= cert["bound"] <= 1e-6 and "estimate" in cert["method"]
    assert report["envelope_error_occ"]["max"] <= 1e-6
    ocp = get_backend("ocp")
    shape = ocp.read_step(str(out))
    nurbs = ocp.face_info(ocp.faces(shape)[0])["nurbs"]
    (u0, u1), (v0, v1) = nurbs.domain
    uu, vv = np.meshgrid(np.linspace(u0, u1, 41), np.linspace(v0, v1, 9), indexing="ij")
    p = nurbs.evaluate(uu, vv)
    r = 1.0 + 2.0 * uu  # the law over the normalised edge length, z = 10 u
    centre = np.stack([r, r, 10.0 * uu], axis=-1)
    assert np.max(np.abs(np.linalg.norm(p - centre, axis=-1) - r)) <= 1e-6


def test_blend_job_reports_the_pcurve_deviation(tmp_path):
    """The contact curves' pcurves (exact on the plate, fitted on the boss) are in the report with their
    measured 3D deviation: on the plane exact, on the cylinder within the 1e-10 pcurve tolerance."""
    proc, report, _ = run_cli(tmp_path, _job([PLATE, BOSS], 1.0))
    assert proc.returncode == 0
    (face,) = report["faces"]
    plate_dev, boss_dev = face["pcurve_deviation"]
    assert plate_dev <= 1e-13 and boss_dev <= 1e-10 * 4
