"""The demo as ``make demo`` runs it: exit 0, the deviation table, and a STEP that OCC reads back valid."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_demo_writes_step_and_prints_the_deviation_table(tmp_path):
    from freecad_blendspline.backends import get_backend
    from freecad_blendspline.demo import DEMO_QUADRICS
    from kernel.quadrics import quadric_from_dict

    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "freecad_blendspline", "demo", "--out", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    table = [line for line in proc.stdout.splitlines() if " | " in line]
    assert len(table) == 2 + len(DEMO_QUADRICS)  # header, rule, one row per quadric
    for kind in ("plane", "cylinder", "cone", "sphere", "torus"):
        assert any(line.startswith(kind) for line in table)
    assert "Statistics on Transfer" not in proc.stdout  # OCC's chatter stays off the demo's output
    report = json.loads((out / "quadrics_report.json").read_text())
    assert [r["surface"] for r in report["quadrics"]] == [q[0]["type"] for q in DEMO_QUADRICS]

    # independent check of the STEP file: each face lies on OCC's analytic surface of its quadric
    backend = get_backend("ocp")
    faces = backend.faces(backend.read_step(str(out / "quadrics.step")))
    assert len(faces) == len(DEMO_QUADRICS)
    for face, (spec, _, _) in zip(faces, DEMO_QUADRICS):
        assert backend.is_valid(face)
        nurbs = backend.face_info(face)["nurbs"]
        assert nurbs.is_rational == (spec["type"] != "plane")
        (a, b), (c, d) = nurbs.domain
        uu, vv = np.meshgrid(np.linspace(a, b, 13), np.linspace(c, d, 13), indexing="ij")
        native = backend.quadric_to_native(quadric_from_dict(spec))
        dist = backend.distance_to_surface(native, nurbs.evaluate(uu, vv).reshape(-1, 3))
        assert dist.max() <= 1e-10
