"""ERBS surface to NURBS: our certified conversion against OCC's fitting, on the same ERBS, in one run.

For a 10 x 10 patch ERBS surface (bicubic Hermite patches of a smooth analytic surface, default ERB)
and tolerances 1e-4 .. 1e-10:

* ours: ``kernel.erbs_to_nurbs.erbs_to_nurbs`` (poles, degree, proven bound, measured, seconds);
* OCC: ``GeomAPI_PointsToBSplineSurface`` fitted to a dense grid of ERBS samples at the same tolerance
  (DegMin 3, DegMax 8, C2: OCC's defaults), and least-squares cubic and quintic fits (DegMin = DegMax);
  their deviation is measured geometrically (distance of unsampled ERBS points to the fit, by
  ``GeomAPI_ProjectPointOnSurf``); OCC gives no bound.

Writes ``bench/RESULTS_erbs_to_nurbs.md`` and ``bench/erbs_to_nurbs_poles.png``.
Run: ``.venv/bin/python bench/bench_erbs_to_nurbs.py`` (or ``make bench BENCH_RUN=erbs_to_nurbs``; plain ``make bench`` reads its stored table).
"""

from __future__ import annotations

import math
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)  # the checkout

from OCP.GeomAbs import GeomAbs_C2  # noqa: E402
from OCP.GeomAPI import GeomAPI_PointsToBSplineSurface, GeomAPI_ProjectPointOnSurf  # noqa: E402
from OCP.gp import gp_Pnt  # noqa: E402
from OCP.TColgp import TColgp_Array2OfPnt  # noqa: E402

from kernel.erbs import ErbsSurface  # noqa: E402
from kernel.erbs_to_nurbs import erbs_to_nurbs  # noqa: E402

TOLERANCES = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]

NOTES = """Notes.
- Changes since the last table (issue 4, performance): the surrogates of the default ERB are precomputed
  and shipped (kernel/data/erb_default_surrogates.npz: 1000 surrogates answering all 2415 requests the
  converter can make with its default degree budgets, tolerances on B 2^(k/4) from 1/8 down to 1.1e-13;
  built by `python -m kernel.erb_surrogate --build-table`, ~8 min; each stored with the proven bound of
  its computation, tests/test_erb_surrogate.py recomputes sampled entries from scratch and checks them
  against mpmath), so no surrogate search and no scipy import on this path; the measured deviation is
  evaluated separably in cache-sized blocks (the same samples: 53 per NURBS span in one direction, 53
  per ERBS interval in the other; {samples} at 1e-8); the Bezier patches are built with the blend
  matrices of each distinct surrogate once (was: once per interval), the cell difference bounds are
  vectorised. Poles, degrees and proven bounds are identical to the previous table (same surrogates),
  the measured deviations agree to rounding. Every row gets its surrogates from the table; the time now
  grows with the size of the result (merging and measuring); the 1e-4 row, the process's first
  conversion, carries the one-time costs named below.
- 10 x 10 at 1e-8: {s8} s in this run (column s; the earlier tolerances ran before it in the same
  process). As the first conversion of a fresh process (subprocess; includes the one-time build of the
  ERB evaluator's own table in kernel.bfunctions, ~0.1 s, and loading the surrogate table, ~0.02 s),
  3 runs: {cold}.
  Before: 2.4 s in the last table; 2.6-2.9 s for a fresh process, 1.15-1.3 s with the surrogates
  cached (same machine, OPENBLAS_NUM_THREADS=1, 2 cores shared with other jobs).
- Where the ~0.25 s of a repeated 1e-8 conversion go (CPU, profiled): merging and verifying the Bezier
  patches (kernel.bspline.merge_bezier_patches) ~0.1 s, the measured deviation on the 3.6 M samples
  ~0.06 s, restricting the local patches to the cells (ErbsSurface.cell_pieces) ~0.05 s, building the
  Bezier patches ~0.015 s, the rest ~0.03 s.
- Where we fall short: still 10-100x more poles than OCC's fits (which miss the tolerance from 1e-5 on
  and prove nothing).
- Why ours is large: the result keeps the ERBS's parametrisation and C^2 Hermite data at all knots, every
  breakpoint of an interval's surrogate adds d + n - k poles (d = 3, surrogate degree n = 5..8, C^k at
  its breakpoints), and every row of the tensor carries all the u breakpoints. Maximally smooth (C^(n-1))
  surrogates would add only d + 1 per breakpoint, but on the ERB they need ~3.5x the pieces of C^3 septic
  Hermite pieces at the same error (measured), so they win only at loose tolerances. The remaining lever
  is the issue's alternative: a direct per-interval fit with a bound from enclosures of the ERBS's
  derivatives."""

COLD_START = """
import sys, time
sys.path.insert(0, {root!r})
from bench.bench_erbs_to_nurbs import make_erbs
from kernel.erbs_to_nurbs import erbs_to_nurbs
erbs = make_erbs()
w, c = time.perf_counter(), time.process_time()
erbs_to_nurbs(erbs, tolerance=1e-8)
print(time.perf_counter() - w, time.process_time() - c)
"""


def cold_start(repeats: int = 3) -> str:
    """The 1e-8 conversion as the first one of a fresh process (wall and CPU seconds), ``repeats`` times."""
    import subprocess

    runs = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", COLD_START.format(root=ROOT)], capture_output=True, text=True,
                             check=True, env=dict(os.environ))
        runs.append(tuple(float(x) for x in out.stdout.split()))
    return ", ".join(f"{w:.2f} s wall / {c:.2f} s CPU" for w, c in runs)


def analytic(u, v, order):
    """f(u, v) = (u, v, 0.3 sin(2u) cos(1.5v)) and its partial derivatives up to ``order``."""
    out = np.zeros((order + 1, order + 1, 3))
    out[0, 0] = u, v, 0.0
    if order >= 1:
        out[1, 0, 0] = 1.0
        out[0, 1, 1] = 1.0
    for a in range(order + 1):
        for b in range(order + 1):
            su = [math.sin, math.cos, lambda x: -math.sin(x), lambda x: -math.cos(x)][a % 4](2 * u) * 2.0 ** a
            cv = [math.cos, lambda x: -math.sin(x), lambda x: -math.cos(x), math.sin][b % 4](1.5 * v) * 1.5 ** b
            out[a, b, 2] = 0.3 * su * cv
    return out


def make_erbs(n: int = 10) -> ErbsSurface:
    inner = np.linspace(0.0, 3.0, n)
    knots = np.concatenate([[inner[0]], inner, [inner[-1]]])
    return ErbsSurface.from_function(analytic, knots, knots, degree=(3, 3))


def occ_fit(erbs: ErbsSurface, tol: float, n: int, deg_min: int, deg_max: int):
    (a, b), (c, d) = erbs.domain
    uu, vv = np.meshgrid(np.linspace(a, b, n), np.linspace(c, d, n), indexing="ij")
    pts = erbs.evaluate(uu, vv)
    arr = TColgp_Array2OfPnt(1, n, 1, n)
    for i in range(n):
        for j in range(n):
            arr.SetValue(i + 1, j + 1, gp_Pnt(*map(float, pts[i, j])))
    t0 = time.perf_counter()
    fit = GeomAPI_PointsToBSplineSurface(arr, deg_min, deg_max, GeomAbs_C2, tol)
    seconds = time.perf_counter() - t0
    if not fit.IsDone():
        return None
    return fit.Surface(), seconds


def geometric_deviation(erbs: ErbsSurface, surface, m: int = 23) -> float:
    (a, b), (c, d) = erbs.domain
    h = (b - a) / (m + 1)
    uu, vv = np.meshgrid(np.linspace(a + h / 2, b - h / 2, m), np.linspace(c + h / 2, d - h / 2, m), indexing="ij")
    pts = erbs.evaluate(uu, vv).reshape(-1, 3)
    worst = 0.0
    for p in pts:
        proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*map(float, p)), surface)
        worst = max(worst, proj.LowerDistance() if proj.NbPoints() else math.inf)
    return worst


def main() -> None:
    erbs = make_erbs()
    rows = []
    for tol in TOLERANCES:
        t0 = time.perf_counter()
        cert = None
        try:
            nurbs, cert = erbs_to_nurbs(erbs, tolerance=tol)
            ours = dict(poles=nurbs.shape[0] * nurbs.shape[1], degree=nurbs.degree, bound=cert.bound,
                        measured=cert.measured, seconds=time.perf_counter() - t0)
        except ValueError as exc:
            ours = dict(poles=None, degree=None, bound=None, measured=None, seconds=None, error=str(exc))
        occ = {}
        for name, (dmin, dmax) in {"occ_default": (3, 8), "lsq_cubic": (3, 3), "lsq_quintic": (5, 5)}.items():
            res = occ_fit(erbs, tol, 60, dmin, dmax)
            if res is None:
                occ[name] = None
                continue
            surf, secs = res
            occ[name] = dict(poles=surf.NbUPoles() * surf.NbVPoles(), degree=(surf.UDegree(), surf.VDegree()),
                             deviation=geometric_deviation(erbs, surf), seconds=secs)
        if cert is not None and tol == 1e-8:
            ours["samples"] = cert.samples
        rows.append((tol, ours, occ))
        print(f"tol {tol:.0e}: ours {ours.get('poles')} poles deg {ours.get('degree')} bound "
              f"{ours.get('bound')}; OCC {occ['occ_default'] and occ['occ_default']['poles']} poles, "
              f"dev {occ['occ_default'] and occ['occ_default']['deviation']:.2e}", flush=True)
    write_results(rows, cold_start())


def _fmt(x, spec=".1e"):
    return "-" if x is None else format(x, spec)


def write_results(rows, cold: str) -> None:
    lines = ["# ERBS to NURBS against OCC's fitting (bench/bench_erbs_to_nurbs.py)", "",
             "10 x 10 bicubic Hermite patches of (u, v, 0.3 sin 2u cos 1.5v), default ERB. OCC fits 60 x 60 "
             "ERBS samples; its deviation is the largest distance of 529 unsampled ERBS points to the fit; OCC "
             "proves no bound.", "",
             "| tolerance | ours: poles | degree | proven bound | measured | s | OCC fit (3..8, C2): poles | "
             "deviation | LSQ cubic: poles | deviation | LSQ quintic: poles | deviation | poles ratio OCC/ours |",
             "|" + "---|" * 13]
    for tol, ours, occ in rows:
        o, c3, c5 = occ["occ_default"], occ["lsq_cubic"], occ["lsq_quintic"]
        ratio = (o["poles"] / ours["poles"]) if (o and ours.get("poles")) else None
        lines.append("| " + " | ".join([
            f"{tol:.0e}", str(ours.get("poles")), str(ours.get("degree")), _fmt(ours.get("bound")),
            _fmt(ours.get("measured")), _fmt(ours.get("seconds"), ".3f"),
            str(o and o["poles"]), _fmt(o and o["deviation"]), str(c3 and c3["poles"]), _fmt(c3 and c3["deviation"]),
            str(c5 and c5["poles"]), _fmt(c5 and c5["deviation"]), _fmt(ratio, ".2f")]) + " |")
    at8 = next((ours for tol, ours, _ in rows if tol == 1e-8), {})
    lines += ["", NOTES.format(s8=_fmt(at8.get("seconds"), ".2f"), samples=f"{at8.get('samples', 0):,} samples",
                               cold=cold)]
    path = os.path.join(ROOT, "bench", "RESULTS_erbs_to_nurbs.md")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    tols = [r[0] for r in rows]
    ax.loglog(tols, [r[1].get("poles") or np.nan for r in rows], "o-", label="ours (proven bound)")
    for name, label in (("occ_default", "OCC PointsToBSplineSurface"), ("lsq_cubic", "LSQ cubic"),
                        ("lsq_quintic", "LSQ quintic")):
        ax.loglog(tols, [(r[2][name] or {}).get("poles", np.nan) for r in rows], "s--", label=label)
    ax.set_xlabel("tolerance")
    ax.set_ylabel("poles")
    ax.invert_xaxis()
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(ROOT, "bench", "erbs_to_nurbs_poles.png"), dpi=110)


if __name__ == "__main__":
    main()
