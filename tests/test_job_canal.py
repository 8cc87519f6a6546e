"""The `canal` job (JOBS.md) end to end: job file -> STEP + report, the STEP read back by OCC and
checked against the canal identities evaluated from the spine and radius of the job itself."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import freecad_blendspline.job_canal  # noqa: F401  (registers the job until jobs.py imports it)
from freecad_blendspline import jobs
from kernel.quadrics import circle_arc_nurbs


def run(tmp_path, job):
    path = tmp_path / "job.json"
    path.write_text(json.dumps(job))
    out, rep = tmp_path / "out.step", tmp_path / "report.json"
    code = jobs.run_job_file(str(path), str(out), str(rep))
    return code, json.loads(rep.read_text()), out


def circle_spine_json(rc):
    arc = circle_arc_nurbs(0.0, 2 * math.pi)
    poles = rc * np.column_stack([arc.poles, np.zeros(len(arc.poles))])
    return {"degree": 2, "knots": arc.knots.tolist(), "mults": arc.mults.tolist(), "poles": poles.tolist(),
            "weights": arc.weights.tolist(), "periodic": False}


def step_faces(out):
    from freecad_blendspline.backends import get_backend

    backend = get_backend("ocp")
    faces = backend.faces(backend.read_step(str(out)))
    assert faces and all(backend.is_valid(f) for f in faces)
    return backend, faces


def test_torus_job_writes_an_exact_face_on_the_torus(tmp_path):
    code, report, out = run(tmp_path, {"format": "blendspline/1", "job": "canal", "spine": circle_spine_json(3.0),
                                       "radius": 1.0, "tolerance": 1e-9})
    assert code == 0 and report["ok"], report["error"]
    assert report["certificate"]["exact"] and report["certificate"]["bound"] == 0.0
    assert report["certificate"]["measured"] < 1e-12 and report["per_face_measured"][0] < 1e-12
    (face,) = report["faces"]
    assert face["exact"] and face["rational"] and face["degree"][1] == 2
    backend, faces = step_faces(out)
    assert len(faces) == 1
    nurbs = backend.face_info(faces[0])["nurbs"]
    (a, b), (c, d) = nurbs.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 15), np.linspace(c, d, 15), indexing="ij")
    x = nurbs.evaluate(uu, vv)
    # torus with major radius 3 and minor radius 1 about the z axis
    assert np.abs(np.hypot(np.hypot(x[..., 0], x[..., 1]) - 3.0, x[..., 2]) - 1.0).max() < 1e-9


def test_variable_radius_law_job_is_certified(tmp_path):
    """A radius law (scalar NURBS) with no rational touching curve: an approximation whose certificate
    meets the tolerance; the read-back face stays within it of the spheres' envelope."""
    spine = {"degree": 1, "knots": [0.0, 2.0], "mults": [2, 2], "poles": [[0, 0, 0], [1, 0.5, 2]]}
    radius = {"degree": 2, "knots": [0.0, 2.0], "mults": [3, 3], "poles": [0.3, 0.6, 0.4]}
    code, report, out = run(tmp_path, {"job": "canal", "spine": spine, "radius": radius, "tolerance": 1e-5,
                                       "arc": [0.0, 2.0]})
    assert code == 0, report["error"]
    cert = report["certificate"]
    assert not cert["exact"] and cert["measured"] <= 1e-5 and "not a proof" in cert["method"]
    backend, faces = step_faces(out)
    nurbs = backend.face_info(faces[0])["nurbs"]
    (a, b), (c, d) = nurbs.domain
    x = nurbs.evaluate(*np.meshgrid(np.linspace(a, b, 13), np.linspace(c, d, 9), indexing="ij")).reshape(-1, 3)
    t = np.linspace(0.0, 2.0, 20001)
    m = np.outer(t / 2, [1, 0.5, 2])
    s = t / 2
    r = 0.3 * (1 - s) ** 2 + 2 * 0.6 * s * (1 - s) + 0.4 * s ** 2
    dist = (np.linalg.norm(x[:, None] - m[None], axis=-1) - r[None]).min(axis=1)
    assert np.abs(dist).max() <= 1e-5


@pytest.mark.parametrize("job, kind", [
    ({"job": "canal", "spine": "circle", "radius": 1.0}, "bad_input"),
    ({"job": "canal", "radius": 1.0}, "bad_input"),
    ({"job": "canal", "spine": circle_spine_json(2.0), "radius": 2.5}, "radius_too_large"),
    ({"job": "canal", "spine": circle_spine_json(2.0), "radius": 1.0, "arc": "half"}, "bad_input"),
    ({"job": "canal", "spine": {"degree": 1, "knots": [0, 1], "mults": [2, 2], "poles": [[0, 0, 0], [0, 0, 0]]},
      "radius": 1.0}, "bad_input"),
])
def test_bad_jobs(tmp_path, job, kind):
    code, report, out = run(tmp_path, job)
    assert code == 2 and report["ok"] is False and report["error"]["kind"] == kind
    assert not out.exists()
    if kind == "radius_too_large":
        assert report["error"]["limit"] == pytest.approx(2.0, rel=1e-9)
