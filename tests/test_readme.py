"""The README's examples are run as written."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _readme() -> str:
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as fh:
        return fh.read()


def test_readme_has_exactly_the_two_set_up_commands():
    setup = _readme().split("## Set-up", 1)[1].split("##", 1)[0]
    block = re.search(r"```\n(.*?)```", setup, re.S).group(1).split()
    assert block == ["make", "demo", "make", "test"]


def test_readme_job_examples_run(tmp_path):
    blocks = re.findall(r"```json\n(.*?)```", _readme(), re.S)
    assert blocks, "the README shows at least one job file"
    for k, text in enumerate(blocks):
        job = json.loads(text)
        path = tmp_path / f"readme_{k}.json"
        path.write_text(text)
        proc = subprocess.run([sys.executable, "-m", "freecad_blendspline", "run", str(path),
                               "--out", str(tmp_path / f"r{k}.step"), "--report", str(tmp_path / f"r{k}.json")],
                              cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, (job, proc.stderr)
        report = json.loads((tmp_path / f"r{k}.json").read_text())
        assert report["ok"] and report["job"] == job["job"]
        assert (tmp_path / f"r{k}.step").stat().st_size > 0


def test_readme_python_examples_run(tmp_path):
    blocks = re.findall(r"```python\n(.*?)```", _readme(), re.S)
    assert blocks, "the README shows at least one Python example"
    for k, text in enumerate(blocks):
        path = tmp_path / f"readme_{k}.py"
        path.write_text(text)
        # FreeCAD's lib folder too (tests/conftest.py found it and exported FREECAD_LIB), as for a FreeCAD user
        path_dirs = [ROOT] + [os.environ["FREECAD_LIB"]] * ("import FreeCAD" in text)
        proc = subprocess.run([sys.executable, str(path)], cwd=tmp_path, capture_output=True, text=True,
                              timeout=300, env={**os.environ, "PYTHONPATH": os.pathsep.join(path_dirs)})
        assert proc.returncode == 0, (text, proc.stderr)
    assert any("import FreeCAD" in b for b in blocks) and any("build123d" in b for b in blocks)


def test_readme_check_command_runs(tmp_path):
    """The README's ``check`` command, on a blended box written by blend_solid (one valid closed solid
    whose four cylinder faces are rolling-ball blends of its planes)."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox

    from freecad_blendspline.backends import get_backend
    from freecad_blendspline.solid import blend_edges

    line = re.search(r"```\n(python -m freecad_blendspline check \S+)\n```", _readme()).group(1)
    bk = get_backend("ocp")
    box = BRepPrimAPI_MakeBox(10.0, 8.0, 6.0).Shape()
    edges = [{"near": p} for p in ([5, 0, 6], [5, 8, 6], [0, 4, 6], [10, 4, 6])]
    bk.write_step(blend_edges(box, edges, 1.0), str(tmp_path / "part.step"))
    args = line.split()[1:]
    proc = subprocess.run([sys.executable] + args, cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")])))
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "valid" in out and "envelope" in out
    # four blend faces, each within rounding of the exact envelope
    errors = [float(x) for x in re.findall(r"envelope error ([0-9.eE+-]+)", out)]
    assert len(errors) >= 4 and max(errors) < 1e-9, out
