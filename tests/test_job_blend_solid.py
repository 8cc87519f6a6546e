"""Job ``blend_solid`` (JOBS.md) run as a user runs it: a STEP part in, the blended solid out, volumes
against the analytic ones (a box with all 12 edges filleted: Steiner's formula)."""

from __future__ import annotations

import json
import math

import pytest

from freecad_blendspline.backends import get_backend
from tests.test_jobs import run_cli


def _box_step(tmp_path, a=10.0, b=8.0, c=6.0):
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.gp import gp_Pnt

    ocp = get_backend("ocp")
    path = tmp_path / "box.step"
    ocp.write_step(BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0), a, b, c).Shape(), str(path))
    return path


@pytest.mark.parametrize("backend", ["ocp", "freecad"])
def test_all_edges_of_a_box(tmp_path, backend):
    a, b, c, r = 10.0, 8.0, 6.0, 1.0
    _box_step(tmp_path, a, b, c)
    job = {"format": "blendspline/1", "job": "blend_solid", "tolerance": 1e-6, "input": "box.step",
           "edges": "all", "radius": r, "fallback": "none"}
    proc, report, out = run_cli(tmp_path, job, backend=backend)
    assert proc.returncode == 0, json.dumps(report)[:2000]
    # Steiner: the box rounded by r is the inner box (a-2r)(b-2r)(c-2r) grown by r: its volume plus r times
    # its face area, plus pi r^2 / 4 times its edge length, plus the ball 4/3 pi r^3
    A, B, C = a - 2 * r, b - 2 * r, c - 2 * r
    expected = A * B * C + 2 * r * (A * B + B * C + A * C) + math.pi * r * r * (A + B + C) + 4.0 / 3.0 * math.pi * r ** 3
    assert report["valid"] and report["volume"] == pytest.approx(expected, rel=1e-9)
    assert report["max_edge_tolerance"] <= 1e-6
    assert len(report["edges"]) == 12 and all(e["kind"] == "exact cylinder" for e in report["edges"])
    assert all(e["certificate"]["exact"] and e["certificate"]["bound"] == 0.0 and not e["fallback"]
               for e in report["edges"])
    cert = report["certificate"]
    assert cert["exact"] and cert["bound"] == 0.0
    kinds = sorted(f["surface"] for f in report["faces"])
    assert kinds.count("cylinder") == 12 and kinds.count("sphere") == 8 and kinds.count("plane") == 6
    ocp = get_backend("ocp")
    back = ocp.read_step(str(out))
    assert ocp.is_valid(back) and ocp.volume(back) == pytest.approx(expected, rel=1e-9)


def test_one_edge_near_a_point_and_errors(tmp_path):
    _box_step(tmp_path)
    base = {"format": "blendspline/1", "job": "blend_solid", "input": "box.step"}
    job = dict(base, edges=[{"near": [5.0, 0.0, 0.0], "radius": 2.0}])
    proc, report, _ = run_cli(tmp_path, job)
    assert proc.returncode == 0, json.dumps(report)[:2000]
    (edge,) = report["edges"]
    assert edge["kind"] == "exact cylinder" and "line" in edge["edge"]
    assert report["volume"] == pytest.approx(10 * 8 * 6 - (1 - math.pi / 4) * 4.0 * 10.0, rel=1e-9)
    # too large a radius: exit 2 naming the edge and the limit (the box is 6 high and 8 wide at that edge)
    proc, report, _ = run_cli(tmp_path, dict(base, edges=[{"near": [5.0, 0.0, 0.0], "radius": 7.0}]), name="big")
    assert proc.returncode == 2 and report["error"]["kind"] == "radius_too_large"
    assert "edge" in report["error"]["message"] and report["error"]["limit"] is not None
    for bad, kind in ((dict(base, input="missing.step", radius=1.0), "bad_input"),
                      (dict(base, edges=[{"near": [5, 0, 0], "radius_law": [[0, 1], [1, 2]]}]), "bad_input"),   # no points
                      (dict(base, edges="all"), "bad_input")):
        proc, report, _ = run_cli(tmp_path, bad, name="bad")
        assert proc.returncode == 2 and report["error"]["kind"] == kind, report["error"]
