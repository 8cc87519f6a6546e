"""The demo (``make demo``): the main job on an embedded default.

For now it shows the foundation: the exact rational NURBS of the five natural quadrics, written
to STEP, read back, and compared with OCC's analytic surfaces.  Outputs in ``DIR``:
``quadrics.step`` and ``quadrics_report.json``; the deviation table is printed.
"""

from __future__ import annotations

import json
import math
import os
import time

import numpy as np

DEMO_QUADRICS = [
    ({"type": "plane", "origin": [0, 0, 0], "normal": [0, 0, 1]}, (-10.0, 10.0), (-6.0, 6.0)),
    ({"type": "cylinder", "origin": [30, 0, 0], "axis": [0, 0, 1], "radius": 5.0}, (0.0, 2 * math.pi), (0.0, 12.0)),
    ({"type": "cone", "apex": [60, 0, 0], "axis": [0, 0.3, 1], "half_angle": 0.4}, (0.0, 1.5 * math.pi), (2.0, 12.0)),
    ({"type": "sphere", "center": [0, 30, 5], "radius": 6.0}, (0.0, 2 * math.pi), (-math.pi / 2, math.pi / 2)),
    ({"type": "torus", "center": [30, 30, 0], "axis": [1, 1, 1], "major_radius": 8.0, "minor_radius": 2.0},
     (0.0, 2 * math.pi), (0.0, 2 * math.pi)),
    ({"type": "torus", "center": [60, 30, 0], "axis": [0, 0, 1], "major_radius": 6.0, "minor_radius": 3.0},
     (0.25, 2.0), (-1.0, 2.5)),
]


def _relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    scale = max(1.0, float(np.abs(a).max()))
    return float(np.abs(a - b).max()) / scale


def quadrics_round_trip(out_dir: str, backend_name: str = "ocp") -> list[dict]:
    """Build the demo quadrics' exact NURBS, write them to STEP, read back and measure."""
    from kernel.quadrics import quadric_from_dict

    from .backends import get_backend
    from .jobs import has_full_turn, measure_quadric_nurbs

    backend = get_backend(backend_name)
    os.makedirs(out_dir, exist_ok=True)
    step_path = os.path.join(out_dir, "quadrics.step")
    rows, faces, nurbs_list, quadrics = [], [], [], []
    for spec, u_range, v_range in DEMO_QUADRICS:
        q = quadric_from_dict(spec)
        t0 = time.perf_counter()
        nurbs = q.to_nurbs(u_range, v_range, periodic=has_full_turn(spec["type"], u_range, v_range))
        seconds = time.perf_counter() - t0
        quadrics.append((q, spec, u_range, v_range, seconds))
        nurbs_list.append(nurbs)
        faces.append(backend.face_from_surface(nurbs))
    backend.write_step(backend.compound(faces), step_path)
    back = backend.faces(backend.read_step(step_path))
    if len(back) != len(faces):
        raise RuntimeError(f"STEP read back {len(back)} faces, wrote {len(faces)}")
    for (q, spec, u_range, v_range, seconds), nurbs, face in zip(quadrics, nurbs_list, back):
        info = backend.face_info(face)
        read = info["nurbs"]
        same_layout = (read is not None and read.degree == nurbs.degree and read.shape == nurbs.shape
                       and np.array_equal(read.mults_u, nurbs.mults_u) and np.array_equal(read.mults_v, nurbs.mults_v))
        deviation, samples = measure_quadric_nurbs(q, read if read is not None else nurbs, u_range, v_range, backend)
        rows.append({
            "surface": spec["type"], "u_range": [round(x, 6) for x in u_range],
            "v_range": [round(x, 6) for x in v_range], "degree": list(nurbs.degree),
            "poles": list(nurbs.shape), "rational_written": nurbs.is_rational,
            "rational_read": bool(read is not None and read.is_rational),
            "layout_kept": bool(same_layout),
            "pole_change": _relative_difference(read.poles, nurbs.poles) if same_layout else None,
            "weight_change": (_relative_difference(read.weights, nurbs.weights)
                              if same_layout and nurbs.is_rational and read.is_rational else None),
            "knot_change": (max(_relative_difference(read.knots_u, nurbs.knots_u),
                                _relative_difference(read.knots_v, nurbs.knots_v)) if same_layout else None),
            "deviation_from_analytic": deviation, "samples": samples, "seconds": seconds,
        })
    return rows


def format_table(rows: list[dict]) -> str:
    head = ("surface", "degree", "poles", "rational w/r", "pole Δ rel", "weight Δ rel", "knot Δ rel",
            "max dist to OCC analytic")
    lines = [" | ".join(head), " | ".join("-" * len(h) for h in head)]
    fmt = lambda x: "-" if x is None else f"{x:.1e}"  # noqa: E731
    for r in rows:
        lines.append(" | ".join([
            r["surface"], f"{r['degree'][0]}x{r['degree'][1]}", f"{r['poles'][0]}x{r['poles'][1]}",
            f"{'yes' if r['rational_written'] else 'no'}/{'yes' if r['rational_read'] else 'no'}",
            fmt(r["pole_change"]), fmt(r["weight_change"]), fmt(r["knot_change"]),
            f"{r['deviation_from_analytic']:.2e} ({r['samples']} pts)"]))
    return "\n".join(lines)


def run_demo(out_dir: str = "out", backend: str = "ocp") -> int:
    rows = quadrics_round_trip(out_dir, backend)
    with open(os.path.join(out_dir, "quadrics_report.json"), "w", encoding="utf-8") as fh:
        json.dump({"format": "blendspline-demo/1", "backend": backend, "quadrics": rows}, fh, indent=2)
    print("Exact rational NURBS of the natural quadrics, written to STEP and read back")
    print(f"(backend {backend}; deviation = OCC's distance from the read-back NURBS to the analytic surface)\n")
    print(format_table(rows))
    worst = max(r["deviation_from_analytic"] for r in rows)
    ok = worst <= 1e-9 and all(r["rational_read"] == r["rational_written"] and r["layout_kept"] for r in rows)
    print(f"\nworst deviation {worst:.2e}; rational surfaces stayed rational: "
          f"{all(r['rational_read'] == r['rational_written'] for r in rows)}")
    print(f"outputs: {os.path.abspath(os.path.join(out_dir, 'quadrics.step'))}, "
          f"{os.path.abspath(os.path.join(out_dir, 'quadrics_report.json'))}")
    return 0 if ok else 1
