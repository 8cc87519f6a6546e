"""One combined ``bench/RESULTS.md``: a summary table with ratios against OCC over the per-script tables
(``bench/RESULTS_*.md``), followed by those tables.

By default nothing is rerun: the stored ``RESULTS_*.md`` are read.  ``--run NAME ...`` reruns the named
benchmarks first (``fast``: blends, blend_pairs, corners, solids, bfunctions, a few minutes together;
``all``: also the slow erbs_to_nurbs (about 12 minutes) and the long fuzz run (about 8 minutes)), each
with the arguments its stored table records (e.g. ``bench_blend_pairs.py 1``), else its defaults.

Summary columns, per benchmark and measure: the cases, how many meet the goal (ours / OCC), the median
over cases of the ratio OCC / ours of that measure (above 1: ours is smaller, i.e. better), the median
ratio of poles OCC / ours where both are B-splines, the geometric mean of the time ratio ours / OCC.
Goals: envelope error <= 1e-6 (the job's default tolerance) for blends, and where measured G1 jump <= 0.01
degrees and, beyond the kernel's radius limit, a refusal naming it; for corners the issue's gap
<= 1e-7 and tangent-plane jump <= 0.01 degrees; for blended solids a valid closed solid whose faces do
not cross each other, and on it the blend faces' envelope error <= 1e-6 and G1 jump <= 0.01 degrees
(ratios and times over the cases where both results are such solids); for ERBS to NURBS the requested
tolerance (ours: the proven bound; OCC: its measured deviation, it proves none).

Run: ``.venv/bin/python bench/summary.py [--run fast|all|NAME ...]`` (``make bench`` = ``--run fast``).
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import re
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Callable

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


# --------------------------------------------------------------------------- reading the tables


def read_table(text: str) -> tuple[list[str], list[list[str]]]:
    """The first markdown table of ``text``: (header cells, rows of cells)."""
    lines = text.splitlines()
    for i in range(len(lines) - 1):
        if lines[i].startswith("|") and re.match(r"^\|(\s*:?-+:?\s*\|)+\s*$", lines[i + 1]):
            cells = lambda line: [c.strip() for c in line.strip().strip("|").split("|")]  # noqa: E731
            header = cells(lines[i])
            rows = []
            for line in lines[i + 2:]:
                if not line.startswith("|"):
                    break
                rows.append(cells(line))
            return header, rows
    return [], []


def num(cell: str) -> float:
    try:
        return float(cell)
    except (TypeError, ValueError):
        return math.nan


def poles(cell: str) -> float:
    """"7x38" -> 266, "529" -> 529, "-" (an analytic face, no poles) -> nan."""
    m = re.fullmatch(r"(\d+)\s*x\s*(\d+)", cell.strip())
    if m:
        return float(int(m.group(1)) * int(m.group(2)))
    v = num(cell)
    return v if v > 0 else math.nan


def col(header: list[str], name: str, nth: int = 0) -> int:
    hits = [i for i, h in enumerate(header) if h == name]
    if len(hits) <= nth:
        raise KeyError(f"no column {name!r} (#{nth}) in {header}")
    return hits[nth]


def median(xs: list[float]) -> float:
    xs = sorted(x for x in xs if math.isfinite(x) and x > 0)
    if not xs:
        return math.nan
    m = len(xs) // 2
    return xs[m] if len(xs) % 2 else math.sqrt(xs[m - 1] * xs[m])


def geomean(xs: list[float]) -> float:
    xs = [x for x in xs if math.isfinite(x) and x > 0]
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else math.nan


def ratio(a: float, b: float, floor: float = 1e-16) -> float:
    """a / b with b floored (measures at rounding level count as ``floor``)."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.nan
    return max(a, floor) / max(b, floor)


# --------------------------------------------------------------------------- per-benchmark summaries


@dataclass
class Row:
    measure: str
    goal: str
    cases: int
    ours_ok: int
    occ_ok: int
    accuracy: float          # median ratio OCC / ours of the measure
    poles: float             # median ratio OCC / ours
    time: float              # geometric mean ratio ours / OCC


def _blend_rows(header, rows) -> list[Row]:
    """Envelope error (and G1 jump where the table has it) over the cases where a blend is expected; with
    an ``expect`` column (bench_blend_pairs: radii beyond the kernel's limit) also the refusals there:
    ours must refuse naming the limit, OCC counts when it returns no fillet."""
    refuse = []
    if "expect" in header:
        ex = col(header, "expect")
        refuse = [r for r in rows if r[ex] == "refuse"]
        rows = [r for r in rows if r[ex] == "blend"]
    oe, ue = col(header, "OCC envelope error"), col(header, "ours envelope error")
    op = col(header, "OCC poles (first face)") if "OCC poles (first face)" in header else col(header, "OCC poles")
    up, ot, ut = col(header, "ours poles"), col(header, "OCC s"), col(header, "ours s")
    ov = col(header, "OCC valid")
    occ_ok = sum(1 for r in rows if r[ov] == "True" and num(r[oe]) <= 1e-6)
    ours_ok = sum(1 for r in rows if num(r[ue]) <= 1e-6)
    pole_ratio = median([ratio(poles(r[op]), poles(r[up]), 1.0) for r in rows])
    time_ratio = geomean([ratio(num(r[ut]), num(r[ot]), 1e-4) for r in rows if math.isfinite(num(r[ue]))])
    out = [Row("envelope error", "<= 1e-6", len(rows), ours_ok, occ_ok,
               median([ratio(num(r[oe]), num(r[ue])) for r in rows]), pole_ratio, time_ratio)]
    if "ours G1 (deg)" in header and "OCC G1 (deg)" in header:
        ug, og = col(header, "ours G1 (deg)"), col(header, "OCC G1 (deg)")
        out.append(Row("G1 jump (deg)", "<= 0.01", len(rows), sum(1 for r in rows if num(r[ug]) <= 0.01),
                       sum(1 for r in rows if r[ov] == "True" and num(r[og]) <= 0.01),
                       median([ratio(num(r[og]), num(r[ug]), 1e-12) for r in rows]), pole_ratio, time_ratio))
    if refuse:
        uo, oo = col(header, "ours"), col(header, "OCC surface")
        out.append(Row("refusal at 1.05 x the limit", "ours: refused naming the limit; OCC: no fillet", len(refuse),
                       sum(1 for r in refuse if r[uo].startswith("refused") and "(limit " in r[uo]),
                       sum(1 for r in refuse if r[oo] == "failed"), math.nan, math.nan, math.nan))
    return out


def _corner_rows(header, rows) -> list[Row]:
    og, ogap, op, ov, ot = (col(header, h) for h in ("OCC G1 (deg)", "OCC gap", "OCC poles", "OCC valid", "OCC s"))
    ug, ugap, up, ut = (col(header, h) for h in ("ours G1 (deg)", "ours gap", "ours corner poles", "ours s"))
    pole_ratio = median([ratio(poles(r[op]), poles(r[up]), 1.0) for r in rows])
    time_ratio = geomean([ratio(num(r[ut]), num(r[ot]), 1e-4) for r in rows if math.isfinite(num(r[ug]))])
    valid = [r for r in rows if r[ov] == "True"]
    return [Row("G1 jump (deg)", "<= 0.01", len(rows), sum(1 for r in rows if num(r[ug]) <= 0.01),
                sum(1 for r in valid if num(r[og]) <= 0.01),
                median([ratio(num(r[og]), num(r[ug]), 1e-12) for r in rows]), pole_ratio, time_ratio),
            Row("gap", "<= 1e-7", len(rows), sum(1 for r in rows if num(r[ugap]) <= 1e-7),
                sum(1 for r in valid if num(r[ogap]) <= 1e-7),
                median([ratio(num(r[ogap]), num(r[ugap])) for r in rows]), pole_ratio, time_ratio)]


def _erbs_rows(header, rows) -> list[Row]:
    tol, bound, measured = col(header, "tolerance"), col(header, "proven bound"), col(header, "measured")
    up, op, od = col(header, "ours: poles"), col(header, "OCC fit (3..8, C2): poles"), col(header, "deviation", 0)
    return [Row("deviation (ours: proven bound)", "<= tolerance", len(rows),
                sum(1 for r in rows if num(r[bound]) <= num(r[tol])),
                sum(1 for r in rows if num(r[od]) <= num(r[tol])),
                median([ratio(num(r[od]), num(r[measured])) for r in rows]),
                median([ratio(poles(r[op]), poles(r[up]), 1.0) for r in rows]), math.nan)]


def _solid_rows(header, rows) -> list[Row]:
    """bench_solids: a valid closed solid whose faces do not cross each other, then envelope error and G1
    jump of its blend faces (a side that raised or returned such a bad solid meets no goal)."""
    uv, ov, ub, ob = (col(header, h) for h in ("ours valid", "OCC valid", "ours bopcheck", "OCC bopcheck"))
    up, op, ut, ot = (col(header, h) for h in ("ours poles", "OCC poles", "ours s", "OCC s"))
    ours_ok = [r[uv] == "True" and r[ub] != "SELF-INTERSECTING" for r in rows]
    occ_ok = [r[ov] == "True" and r[ob] != "SELF-INTERSECTING" for r in rows]
    both = [r for r, a, b in zip(rows, ours_ok, occ_ok) if a and b]
    pole_ratio = median([ratio(poles(r[op]), poles(r[up]), 1.0) for r in both])
    time_ratio = geomean([ratio(num(r[ut]), num(r[ot]), 1e-4) for r in both])
    out = [Row("valid closed solid", "valid, 1 solid, 0 free edges, no self-interference", len(rows), sum(ours_ok),
               sum(occ_ok), math.nan, pole_ratio, time_ratio)]
    for measure, goal, floor, name in (("envelope error", 1e-6, 1e-16, "envelope error"),
                                       ("G1 jump (deg)", 0.01, 1e-12, "G1 (deg)")):
        uc, oc = col(header, f"ours {name}"), col(header, f"OCC {name}")
        out.append(Row(measure, f"<= {goal:g}", len(rows),
                       sum(1 for r, a in zip(rows, ours_ok) if a and num(r[uc]) <= goal),
                       sum(1 for r, b in zip(rows, occ_ok) if b and num(r[oc]) <= goal),
                       median([ratio(num(r[oc]), num(r[uc]), floor) for r in both]), pole_ratio, time_ratio))
    return out


def _fuzz_line(text: str) -> str:
    m = re.search(r"^fuzz: .*$", text, re.M)
    return m.group(0) if m else "no fuzz summary line found"


def _bfunctions_line(text: str) -> str:
    found = re.findall(r"^(table vs quad per point: .*|table / degree-7 polynomial time: .*)$", text, re.M)
    return "; ".join(found) if found else "no throughput lines found"


@dataclass
class Bench:
    name: str
    script: str
    results: str
    slow: bool
    title: str
    rows: Callable | None = None      # (header, rows) -> [Row]
    line: Callable | None = None      # text -> one summary line
    default_args: tuple[str, ...] = ()
    writes_results: bool = True       # else its standard output is stored as the results file


BENCHES = [
    Bench("blends", "bench_blends.py", "RESULTS_blends.md", False, "Rolling-ball blends, named cases", _blend_rows),
    Bench("blend_pairs", "bench_blend_pairs.py", "RESULTS_blend_pairs.md", False,
          "Rolling-ball blends over the 15 quadric pairs, generic and special placements, radii to the limit",
          _blend_rows, default_args=("1",)),
    Bench("corners", "bench_corners.py", "RESULTS_corners.md", False, "Corner blends (3 to 6 edges)", _corner_rows),
    Bench("solids", "bench_solids.py", "RESULTS_solids.md", False, "Blended solids against OCC's fillet",
          _solid_rows),
    Bench("erbs_to_nurbs", "bench_erbs_to_nurbs.py", "RESULTS_erbs_to_nurbs.md", True,
          "ERBS to NURBS against OCC's fitting", _erbs_rows),
    Bench("bfunctions", "bench_bfunctions.py", "RESULTS_bfunctions.md", False, "ERB evaluation throughput",
          line=_bfunctions_line, writes_results=False),
    Bench("fuzz", "fuzz_jobs.py", "RESULTS_fuzz.md", True, "Fuzz run of the job runner", line=_fuzz_line,
          default_args=("480", "1"), writes_results=False),
]


# --------------------------------------------------------------------------- rerunning


def recorded_args(bench: Bench) -> list[str]:
    """The arguments the stored table says it was made with (``bench/<script> ARGS`` in backquotes)."""
    path = os.path.join(HERE, bench.results)
    if os.path.exists(path):
        with open(path, encoding="utf-8") as fh:
            m = re.search(r"`(?:\S*python\S* )?bench/" + re.escape(bench.script) + r"((?: [^`]*)?)`", fh.read())
        if m:
            return shlex.split(m.group(1))
    return list(bench.default_args)


def run(bench: Bench) -> float:
    args = recorded_args(bench)
    cmd = [sys.executable, os.path.join(HERE, bench.script), *args]
    print(f"== {' '.join(['bench/' + bench.script, *args])}", flush=True)
    env = dict(os.environ, OPENBLAS_NUM_THREADS=os.environ.get("OPENBLAS_NUM_THREADS", "1"))
    t0 = time.perf_counter()
    out = subprocess.run(cmd, cwd=ROOT, env=env, check=True, stdout=subprocess.PIPE, text=True).stdout
    seconds = time.perf_counter() - t0
    sys.stdout.write(out)
    if not bench.writes_results:
        _store_output(bench, args, out, seconds)
    return seconds


def _store_output(bench: Bench, args: list[str], out: str, seconds: float) -> None:
    """Scripts that only print: their output in a fenced block; a note below the block is kept."""
    path = os.path.join(HERE, bench.results)
    tail = ""
    if os.path.exists(path):
        with open(path, encoding="utf-8") as fh:
            old = fh.read()
        parts = old.split("```")
        tail = parts[2].strip() if len(parts) >= 3 else ""
    if bench.name == "fuzz":
        out = _fuzz_line(out) + "\n"
    cmd = " ".join(["python bench/" + bench.script, *args])
    took = f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} minutes"
    text = (f"# {bench.title} (bench/{bench.script})\n\n`{cmd}` ({took}) on this machine, "
            f"{datetime.date.today().isoformat()}:\n\n```\n{out.rstrip()}\n```\n")
    if tail:
        text += "\n" + tail + "\n"
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)


# --------------------------------------------------------------------------- the combined file


def _fmt(x: float, spec: str = ".2g") -> str:
    return "-" if not math.isfinite(x) else format(x, spec)


def _demote(text: str) -> str:
    return re.sub(r"^(#+) ", lambda m: "#" + m.group(1) + " ", text, flags=re.M)


PLOT = "RESULTS_envelope.png"


def _envelope_points() -> list[tuple[str, list[float], list[float]]]:
    """(benchmark title, ours, OCC) envelope errors of the cases where both sides have one."""
    out = []
    for b in BENCHES:
        path = os.path.join(HERE, b.results)
        if not os.path.exists(path) or b.rows is None:
            continue
        with open(path, encoding="utf-8") as fh:
            header, rows = read_table(fh.read())
        if "ours envelope error" not in header or "OCC envelope error" not in header:
            continue
        uc, oc = col(header, "ours envelope error"), col(header, "OCC envelope error")
        pairs = [(num(r[uc]), num(r[oc])) for r in rows]
        pairs = [(max(u, 1e-16), max(o, 1e-16)) for u, o in pairs if math.isfinite(u) and math.isfinite(o)]
        if pairs:
            out.append((b.title, [u for u, _ in pairs], [o for _, o in pairs]))
    return out


def plot(path: str) -> bool:
    """Log-log scatter of OCC's envelope error against ours, case by case, with the 1e-6 goal; False when
    matplotlib is missing or no table has both."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    data = _envelope_points()
    if not data:
        return False
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    for (title, ours, occ), marker in zip(data, "os^Dv"):
        ax.scatter(ours, occ, marker=marker, label=f"{title} ({len(ours)})", alpha=0.75)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.plot([1e-17, 1], [1e-17, 1], color="0.6", lw=0.8)
    ax.axhline(1e-6, color="tab:red", lw=0.8, ls="--")
    ax.axvline(1e-6, color="tab:red", lw=0.8, ls="--")
    ax.set_xlabel("ours: envelope error (rounding level shown as 1e-16)")
    ax.set_ylabel("OCC's fillet: envelope error")
    ax.set_title("Envelope error per case (above the diagonal: ours is closer); goal 1e-6 dashed", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def write(ran: dict[str, float]) -> str:
    table = ["| benchmark | measure | goal | cases | ours meet goal | OCC meets goal | median ratio OCC/ours "
             "| median poles OCC/ours | time ours/OCC (geo-mean) | source |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    lines_other, sections = [], []
    for b in BENCHES:
        path = os.path.join(HERE, b.results)
        source = f"rerun now ({ran[b.name]:.0f} s)" if b.name in ran else f"stored `{b.results}`"
        if not os.path.exists(path):
            lines_other.append(f"- {b.title}: no `{b.results}` (run `bench/summary.py --run {b.name}`)")
            continue
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        sections.append(f"\n---\n\n{_demote(text.strip())}\n")
        if b.rows is not None:
            header, rows = read_table(text)
            for r in b.rows(header, rows):
                table.append(f"| [{b.title}]({b.results}) | {r.measure} | {r.goal} | {r.cases} | {r.ours_ok} | "
                             f"{r.occ_ok} | {_fmt(r.accuracy)} | {_fmt(r.poles)} | {_fmt(r.time)} | {source} |")
        if b.line is not None:
            lines_other.append(f"- [{b.title}]({b.results}): {b.line(text)} ({source})")
    doc = ["# Benchmarks against OpenCascade: summary", "",
           f"Generated by `bench/summary.py` on {datetime.date.today().isoformat()} "
           "(`make bench`: the fast benchmarks are rerun first; the slow ones, ERBS to NURBS and the long fuzz "
           "run, only with `bench/summary.py --run all` or `make bench BENCH_RUN=all`). The per-script tables "
           "follow the summary.", "",
           "Ratios: the median over cases of OCC's measure divided by ours (above 1: ours is smaller; values "
           "at rounding level count as 1e-16, G1 jumps as 1e-12 degrees, so a ratio between two exact results "
           "is about 1 and one against an approximation says how far OCC is from exact); poles where both are "
           "B-splines (OCC's analytic faces have none); time ours / OCC, geometric mean (OCC's time is its "
           "whole fillet including topology, ours the surfaces with their certificate).", "", *table, "",
           *([f"![envelope error per case, ours against OCC]({PLOT})", ""] if plot(os.path.join(HERE, PLOT)) else []),
           *lines_other, "", *sections]
    out = "\n".join(doc).rstrip() + "\n"
    with open(os.path.join(HERE, "RESULTS.md"), "w", encoding="utf-8") as fh:
        fh.write(out)
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", nargs="*", default=[], metavar="NAME",
                    help="rerun these first: fast, all, or names " + ", ".join(b.name for b in BENCHES))
    ns = ap.parse_args(argv)
    names = set()
    for n in ns.run:
        if n == "fast":
            names |= {b.name for b in BENCHES if not b.slow}
        elif n == "all":
            names |= {b.name for b in BENCHES}
        elif n in {b.name for b in BENCHES}:
            names.add(n)
        else:
            ap.error(f"unknown benchmark {n!r}")
    ran = {b.name: run(b) for b in BENCHES if b.name in names}
    out = write(ran)
    print("\n".join(out.splitlines()[:4 + len(BENCHES) + 8]))
    print("wrote bench/RESULTS.md")


if __name__ == "__main__":
    main()
