"""A bounded fuzz run of the job runner (issue 10): random, degenerate and malformed jobs.

Each case is a job file (JOBS.md format) drawn from a seeded generator: ``blend`` between random quadric
pairs in random placements and scales (1e-3 .. 1e4), radii from tiny to far too large, either ball side,
tolerances 1e-9 .. 1e-3, coincident and parallel axes, tangent and disjoint surfaces; ``canal``,
``corner``, ``nurbs_of_quadric`` and ``blend_solid`` (random edges of a box, radii up to too large, with and
without the OCC fallback) jobs; and malformed files (NaN / Infinity tokens, truncated JSON,
wrong-typed and missing fields).  Every case is run through :func:`freecad_blendspline.jobs.run_job_file`
(in process, OCP backend) under a hang guard, and classified:

* **passed**: exit 0, a STEP written that reads back with what the report says (a valid solid, or as many
  faces), the report's certificate within its tolerance;
* **clear error**: exit 2 with a documented error kind and a message (and no STEP left behind);
* **crash**: exit 1 (an internal error), an exception out of the runner, a hang, a modified job file,
  or a "passed" that breaks its own tolerance.

``python bench/fuzz_jobs.py [seconds] [seed]`` runs until the time budget is spent and prints one line:
``fuzz: N cases, P passed, E clear errors, C crashes (seed S)`` plus the crashing cases.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
import tempfile
import time
from typing import Any

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from kernel.errors import ERROR_KINDS  # noqa: E402

HANG_SECONDS = 90  # a case running longer than this counts as a hang (a crash)


def _vec(rng, scale=1.0):
    return (rng.normal(size=3) * scale).round(6).tolist()


def _dir(rng):
    v = rng.normal(size=3)
    return (v / np.linalg.norm(v)).round(6).tolist()


def _quadric(rng, kind: str, scale: float, centre=None) -> dict:
    c = centre if centre is not None else _vec(rng, scale)
    if kind == "plane":
        return {"type": "plane", "origin": c, "normal": _dir(rng)}
    if kind == "sphere":
        return {"type": "sphere", "center": c, "radius": float(rng.uniform(1, 4) * scale)}
    if kind == "cylinder":
        return {"type": "cylinder", "origin": c, "axis": _dir(rng), "radius": float(rng.uniform(0.5, 3) * scale)}
    if kind == "cone":
        return {"type": "cone", "apex": c, "axis": _dir(rng), "half_angle": float(rng.uniform(0.2, 1.2))}
    big = rng.uniform(3, 5)
    return {"type": "torus", "center": c, "axis": _dir(rng), "major_radius": float(big * scale),
            "minor_radius": float(rng.uniform(0.5, 0.9) * big * 0.5 * scale)}


KINDS = ("plane", "sphere", "cylinder", "cone", "torus")


def generate(rng) -> tuple[str, str]:
    """(description, job file text) of one random case."""
    pick = rng.random()
    scale = float(10.0 ** rng.uniform(-3, 4)) if rng.random() < 0.3 else 1.0
    if pick < 0.55:
        k0, k1 = rng.choice(KINDS, 2)
        q0 = _quadric(rng, k0, scale, [0.0, 0.0, 0.0])
        special = rng.random()
        if special < 0.15:  # coincident axes / same centre
            q1 = dict(_quadric(rng, k1, scale, [0.0, 0.0, 0.0]))
            for key in ("axis", "normal"):
                if key in q1 and ("axis" in q0 or "normal" in q0):
                    q1[key] = q0.get("axis", q0.get("normal"))
            what = "coaxial"
        elif special < 0.25:
            q1 = dict(q0)
            what = "same surface"
        else:
            q1 = _quadric(rng, k1, scale, _vec(rng, 0.8 * scale))
            what = "random"
        radius = float(10.0 ** rng.uniform(-2, 1.3) * scale)
        job = {"format": "blendspline/1", "job": "blend", "tolerance": float(10.0 ** rng.uniform(-9, -3)),
               "surfaces": [q0, q1], "radius": radius, "ball_side": [int(rng.choice([-1, 1])), int(rng.choice([-1, 1]))],
               "bounds": {"min": [-15 * scale] * 3, "max": [15 * scale] * 3}}
        desc = f"blend {k0}-{k1} {what} r={radius:.3g} scale={scale:.3g}"
    elif pick < 0.65:
        poles = (rng.normal(size=(4, 3)) * 3 * scale).round(6).tolist()
        job = {"format": "blendspline/1", "job": "canal", "tolerance": 1e-6,
               "spine": {"degree": 3, "knots": [0, 1], "mults": [4, 4], "poles": poles, "weights": None,
                         "periodic": False}, "radius": float(rng.uniform(0.05, 2) * scale)}
        desc = f"canal r={job['radius']:.3g}"
    elif pick < 0.72:
        r = [float(rng.uniform(0.3, 3)) for _ in range(3)]
        normals = [[-1, 0, 0], [0, -1, 0], [0, 0, -1]]
        if rng.random() < 0.5:
            normals = [(np.array(n) + rng.normal(size=3) * 0.2).round(6).tolist() for n in normals]
        job = {"format": "blendspline/1", "job": "corner", "tolerance": 1e-6,
               "surfaces": [{"type": "plane", "origin": [0, 0, 0], "normal": n} for n in normals],
               "ball_side": [-1, -1, -1], "radii": r, "setback": None, "near": [0, 0, 0]}
        desc = f"corner radii={np.round(r, 3).tolist()}"
    elif pick < 0.76:
        # edges of the 10 x 8 x 6 box written by fuzz() into the case folder, chosen near edge midpoints
        mids = [[5, 0, 0], [5, 8, 0], [5, 0, 6], [5, 8, 6], [0, 4, 0], [10, 4, 0], [0, 4, 6], [10, 4, 6],
                [0, 0, 3], [10, 0, 3], [0, 8, 3], [10, 8, 3]]
        chosen = rng.choice(len(mids), size=int(rng.integers(1, 5)), replace=False)
        edges = [{"near": (np.array(mids[i]) + rng.normal(size=3) * 0.1).round(4).tolist(),
                  "radius": float(rng.uniform(0.1, 4.5))} for i in chosen]
        job = {"format": "blendspline/1", "job": "blend_solid", "tolerance": 1e-6, "input": "box.step",
               "edges": edges if rng.random() < 0.8 else "all", "radius": float(rng.uniform(0.2, 3.5)),
               "fallback": str(rng.choice(["none", "occ"]))}
        desc = f"blend_solid {len(edges)} edges"
    elif pick < 0.8:
        kind = str(rng.choice(KINDS))
        job = {"format": "blendspline/1", "job": "nurbs_of_quadric", "surface": _quadric(rng, kind, scale),
               "u_range": sorted(rng.uniform(-1, 7, 2).round(4).tolist()),
               "v_range": sorted(rng.uniform(-1, 1.5, 2).round(4).tolist())}
        desc = f"nurbs_of_quadric {kind}"
    else:  # malformed
        base = {"format": "blendspline/1", "job": "blend", "tolerance": 1e-6,
                "surfaces": [_quadric(rng, "plane", 1.0), _quadric(rng, "cylinder", 1.0)], "radius": 1.0,
                "ball_side": [1, 1], "bounds": {"min": [-9] * 3, "max": [9] * 3}}
        text = json.dumps(base)
        how = rng.integers(0, 6)
        if how == 0:
            return "truncated JSON", text[: int(rng.integers(1, len(text) - 1))]
        if how == 1:
            return "NaN radius", text.replace('"radius": 1.0', '"radius": NaN')
        if how == 2:
            return "Infinity bound", text.replace("-9", "-Infinity", 1)
        if how == 3:
            base["radius"] = "one"
            return "string radius", json.dumps(base)
        if how == 4:
            del base["surfaces"]
            return "missing surfaces", json.dumps(base)
        base["surfaces"][1]["radius"] = -2.0
        return "negative cylinder radius", json.dumps(base)
    return desc, json.dumps(job)


class _Hang(Exception):
    pass


def _alarm(signum, frame):  # pragma: no cover - only on a hang
    raise _Hang()


def _step_round_trip(path: str, report: dict) -> str:
    """'' when the written STEP reads back with what the report says (a valid solid for blend_solid, as
    many faces as reported otherwise), else what is lost."""
    from freecad_blendspline.backends import get_backend

    ocp = get_backend("ocp")
    try:
        shape = ocp.read_step(path)
    except Exception as exc:  # noqa: BLE001 - any failure to read back is what is being checked
        return f"the STEP does not read back: {exc}"
    if report.get("job") == "blend_solid":
        return "" if ocp.is_valid(shape) and ocp.solid_count(shape) == 1 else "the STEP solid reads back invalid"
    faces = ocp.faces(shape)
    wanted = len(report.get("faces") or [])
    if report.get("job") != "erbs_to_nurbs" and len(faces) != wanted:
        return f"the STEP reads back with {len(faces)} faces, the report has {wanted}"
    return ""


def run_case(text: str, folder: str) -> tuple[str, str]:
    """('passed' | 'clear' | 'crash', detail) for one job file text."""
    from freecad_blendspline.jobs import run_job_file

    job_path = os.path.join(folder, "job.json")
    out = os.path.join(folder, "out.step")
    rep = os.path.join(folder, "report.json")
    for p in (out, rep):
        if os.path.exists(p):
            os.remove(p)
    with open(job_path, "w", encoding="utf-8") as fh:
        fh.write(text)
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_SECONDS)
    try:
        code = run_job_file(job_path, out, rep)
    except _Hang:
        return "crash", f"hang (> {HANG_SECONDS} s)"
    except Exception as exc:  # the runner must never raise
        return "crash", f"{type(exc).__name__} out of the runner: {exc}"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    with open(job_path, encoding="utf-8") as fh:
        if fh.read() != text:
            return "crash", "the job file was modified"
    with open(rep, encoding="utf-8") as fh:
        report = json.load(fh)
    if code == 0:
        cert = report.get("certificate")
        if not os.path.exists(out):
            return "crash", "exit 0 without a STEP"
        if cert and not (cert["measured"] <= cert["tolerance"] and cert["bound"] <= cert["tolerance"]):
            return "crash", f"exit 0 but the certificate misses its tolerance: {cert}"
        why = _step_round_trip(out, report)
        if why:
            return "crash", why
        return "passed", ""
    if code == 2:
        err = report.get("error") or {}
        if err.get("kind") not in ERROR_KINDS or err.get("kind") == "internal" or not err.get("message"):
            return "crash", f"exit 2 with an undocumented error: {err}"
        if os.path.exists(out):
            return "crash", "exit 2 but a STEP was left"
        return "clear", err["kind"]
    err = (report.get("error") or {}).get("message", "")
    return "crash", f"exit {code}: {err[:300]}"


def _write_box(path: str) -> None:
    """The 10 x 8 x 6 box the blend_solid cases read."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.gp import gp_Pnt

    from freecad_blendspline.backends import get_backend

    get_backend("ocp").write_step(BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0), 10.0, 8.0, 6.0).Shape(), path)


def fuzz(seed: int = 0, cases: int | None = None, seconds: float | None = None) -> dict:
    """Run cases (a count, or until ``seconds`` are spent); returns the tallies and the crashes."""
    rng = np.random.default_rng(seed)
    tally = {"cases": 0, "passed": 0, "clear": 0, "crash": 0, "crashes": [], "seed": seed}
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        _write_box(os.path.join(folder, "box.step"))
        while True:
            if cases is not None and tally["cases"] >= cases:
                break
            if seconds is not None and time.perf_counter() - start >= seconds:
                break
            desc, text = generate(rng)
            outcome, detail = run_case(text, folder)
            tally["cases"] += 1
            tally[outcome] += 1
            if outcome == "crash":
                tally["crashes"].append((desc, detail, text))
    return tally


def summary(t: dict) -> str:
    return (f"fuzz: {t['cases']} cases, {t['passed']} passed, {t['clear']} clear errors, {t['crash']} crashes "
            f"(seed {t['seed']})")


if __name__ == "__main__":
    budget = float(sys.argv[1]) if len(sys.argv) > 1 else 120.0
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    t = fuzz(seed, seconds=budget)
    print(summary(t))
    for desc, detail, text in t["crashes"]:
        print(f"  crash: {desc}: {detail}\n    {text[:400]}")
