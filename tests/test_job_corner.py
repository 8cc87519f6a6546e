"""Job ``corner`` (JOBS.md) run through the job runner with the OCP backend; the report's
``g1_max_deg`` and ``gap_max`` are OCC's measurements; the STEP is read back by OCC."""

from __future__ import annotations

import math

import numpy as np
import pytest

import freecad_blendspline.job_corner  # noqa: F401  (registers the job until jobs.py imports it)
from freecad_blendspline.backends import get_backend
from freecad_blendspline.jobs import JobContext, run_job

OCP = get_backend("ocp")


def _plane(o, n):
    return {"type": "plane", "origin": list(o), "normal": list(n)}


BOX = [_plane((0, 0, 0), (1, 0, 0)), _plane((0, 0, 0), (0, 1, 0)), _plane((0, 0, 0), (0, 0, 1))]


def _job(radii, surfaces=BOX, **extra):
    job = {"format": "blendspline/1", "job": "corner", "tolerance": 1e-6, "surfaces": surfaces,
           "ball_side": [-1, -1, -1], "radii": radii, "setback": None, "near": None}
    job.update(extra)
    return job


def _run(tmp_path, job):
    out = tmp_path / "corner.step"
    code, report = run_job(job, JobContext(OCP, str(tmp_path)), str(out))
    return code, report, out


def _read_faces(out):
    shape = OCP.read_step(str(out))
    assert OCP.is_valid(shape)
    return [OCP.face_info(f)["nurbs"] for f in OCP.faces(shape)]


def test_corner_job_box_sphere(tmp_path):
    code, report, out = _run(tmp_path, _job([2, 2, 2]))
    assert code == 0, report["error"]
    assert report["ok"] and report["method"] == "sphere"
    assert report["gap_max"] <= 1e-12 and report["g1_max_deg"] <= 1e-4
    assert [f["surface"] for f in report["faces"]] == ["cylinder"] * 3 + ["sphere"]
    assert all(f["exact"] and f["rational"] for f in report["faces"])
    assert report["faces"][3]["degree"] == [2, 2] and report["faces"][3]["poles"] == [3, 3]
    assert report["certificate"]["exact"] and report["certificate"]["measured"] <= 1e-12
    faces = _read_faces(out)
    assert len(faces) == 4
    # the corner face read back from STEP (12 significant digits) on the ball of radius 2 at (-2, -2, -2)
    sphere = faces[3]
    (a, b), (c, d) = sphere.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 25), np.linspace(c, d, 25), indexing="ij")
    p = sphere.evaluate(uu, vv).reshape(-1, 3)
    assert np.max(np.abs(np.linalg.norm(p + 2.0, axis=1) - 2.0)) <= 1e-10


def test_corner_job_box_torus(tmp_path):
    code, report, out = _run(tmp_path, _job([1, 1, 3]))
    assert code == 0, report["error"]
    assert report["method"] == "torus" and report["faces"][3]["surface"] == "torus"
    assert report["gap_max"] <= 1e-12 and report["g1_max_deg"] <= 1e-6
    torus = _read_faces(out)[3]
    (a, b), (c, d) = torus.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 25), np.linspace(c, d, 25), indexing="ij")
    p = torus.evaluate(uu, vv).reshape(-1, 3)
    rho = np.hypot(p[:, 0] + 3.0, p[:, 2] + 3.0)   # about the axis x = z = -3, centre plane y = -1
    assert np.max(np.abs(np.hypot(rho - 2.0, p[:, 1] + 1.0) - 1.0)) <= 1e-10


def test_corner_job_box_three_radii(tmp_path):
    code, report, out = _run(tmp_path, _job([1, 2, 3], setback=5.0))
    assert code == 0, report["error"]
    assert report["method"] == "spherical"
    assert report["gap_max"] <= 1e-7 and report["g1_max_deg"] <= 0.01     # the goals, measured by OCC
    assert report["kernel_measure"]["fold_min"] > 0
    kinds = [f["surface"] for f in report["faces"]]
    assert kinds == ["cylinder"] * 3 + ["transition"] * 2 + ["sphere"]
    for f in report["faces"][3:]:
        assert f["poles"][0] * f["poles"][1] < 27     # OCC's corner patch: 3 x 9 poles
    assert report["vertex_ball"]["radius"] == 2.0
    assert len(_read_faces(out)) == 6


def test_corner_job_krasauskas(tmp_path):
    planes = [_plane((1.5, 0, 0), (1, 0, 0)), _plane((0, 1.5, 0), (0, 1, 0)), _plane((0, 0, 1), (0, 0, 1))]
    code, report, _ = _run(tmp_path, _job([1.5, 1, 0.55], planes))
    assert code == 0, report["error"]
    assert report["gap_max"] <= 1e-7 and report["g1_max_deg"] <= 0.01


def test_corner_job_plane_and_two_cylinders(tmp_path):
    surfaces = [_plane((0, 0, 0), (0, 0, 1)),
                {"type": "cylinder", "origin": [-3, 0, 0], "axis": [0, 0, 1], "radius": 5},
                {"type": "cylinder", "origin": [3, 0, 0], "axis": [0, 0, 1], "radius": 5}]
    code, report, _ = _run(tmp_path, _job([1, 1, 1], surfaces, near=[0, 4, 0]))
    assert code == 0, report["error"]
    assert [f["surface"] for f in report["faces"]] == ["torus", "cylinder", "torus", "sphere"]
    assert report["gap_max"] <= 1e-9 and report["g1_max_deg"] <= 1e-3
    assert report["vertex_ball"]["center"] == pytest.approx([0, math.sqrt(7), -1], abs=1e-12)
    code, report, out = _run(tmp_path, _job([3, 3, 3], surfaces, near=[0, 4, 0]))
    assert code == 2 and report["error"]["kind"] == "radius_too_large"
    assert report["error"]["limit"] == pytest.approx(2.0, rel=1e-9) and not out.exists()


def test_corner_job_bad_input(tmp_path):
    stale = tmp_path / "corner.step"
    stale.write_text("old")
    code, report, out = _run(tmp_path, _job([1, 1]))
    assert code == 2 and report["error"]["kind"] == "bad_input" and not out.exists()
    code, report, _ = _run(tmp_path, _job([1, float("nan"), 1]))
    assert code == 2 and report["error"]["kind"] == "bad_input"
    parallel = [_plane((0, 0, 0), (1, 0, 0)), _plane((0, 0, 0), (0, 1, 0)), _plane((2, 0, 0), (1, 0, 0))]
    code, report, _ = _run(tmp_path, _job([1, 1, 1], parallel))
    assert code == 2 and report["error"]["kind"] == "bad_input" and "do not meet" in report["error"]["message"]
    code, report, _ = _run(tmp_path, _job([1, 1, 1], BOX[:2]))
    assert code == 2 and report["error"]["kind"] == "bad_input"
    code, report, _ = _run(tmp_path, _job([1, 1, 1], ball_side=[1, 0, 1]))
    assert code == 2 and report["error"]["kind"] == "bad_input"


def test_corner_job_on_the_freecad_backend(tmp_path):
    """The same job through ``run_job_file`` with FreeCAD's OCC (in a subprocess, as FreeCAD is never
    imported into the test process)."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    job_path, out, rep = tmp_path / "c.json", tmp_path / "c.step", tmp_path / "c.report.json"
    job_path.write_text(json.dumps(_job([1, 2, 3])))
    code = ("import sys; import freecad_blendspline.job_corner; from freecad_blendspline.jobs import run_job_file; "
            "sys.exit(run_job_file(sys.argv[1], sys.argv[2], sys.argv[3], backend='freecad'))")
    proc = subprocess.run([sys.executable, "-c", code, str(job_path), str(out), str(rep)],
                          cwd=Path(__file__).resolve().parents[1], capture_output=True, text=True, timeout=300)
    report = json.loads(rep.read_text())
    assert proc.returncode == 0, proc.stderr + json.dumps(report)
    assert report["ok"] and report["method"] == "spherical"
    assert report["gap_max"] <= 1e-7 and report["g1_max_deg"] <= 0.01
    assert len(_read_faces(out)) == 6


def test_corner_job_four_sided_apex(tmp_path):
    beta = math.radians(50)
    faces = [_plane((0, 0, 0), (math.cos(k * math.pi / 2) * math.sin(beta), math.sin(k * math.pi / 2) * math.sin(beta),
                                math.cos(beta))) for k in range(4)]
    code, report, out = _run(tmp_path, _job([0.5] * 4, faces, ball_side=[-1] * 4))
    assert code == 0, report["error"]
    assert report["method"] == "sphere" and report["corner_poles"] == 36          # OCC: 23 x 23, 0.33 degrees
    assert report["g1_max_deg"] <= 1e-3 and report["gap_max"] <= 1e-9
    assert len(_read_faces(out)) == 8
