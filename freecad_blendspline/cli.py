"""Command-line tool: ``python -m freecad_blendspline`` (also installed as ``blendspline``).

    blendspline run JOB.json [--out RESULT.step] [--report REPORT.json] [--backend ocp|freecad]
    blendspline demo [--out DIR]
    blendspline check FILE.step|FILE.brep [--backend ocp|freecad]
"""

from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="blendspline",
        description="Exact and certified NURBS for blends and quadrics, on OpenCascade.",
        epilog="Job files are described in the README (format blendspline/1).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser("run", help="run a job file (JSON) and write its STEP result and report",
                         description="Run a job file. Exit code 0: done; 2: the job cannot be done as "
                                     "asked (the report says why); 1: internal error.")
    run.add_argument("job", help="the job file (JSON, format blendspline/1)")
    run.add_argument("--out", help="the STEP file to write (default: next to the job, JOB.step)")
    run.add_argument("--report", help="the JSON report to write (default: JOB.report.json)")
    run.add_argument("--backend", choices=("ocp", "freecad"), default="ocp",
                     help="which OCC binding to use (default: ocp)")

    check = sub.add_parser("check", help="check a STEP or BREP file: validity, solids, free edges, face types",
                           description="Read a STEP or BREP file and print its BRepCheck validity, number of "
                                       "solids, free edges, the largest edge tolerance and the face types. Exit "
                                       "code 0 when it is one valid closed solid, 2 otherwise.")
    check.add_argument("file", help="the STEP (.step/.stp) or BREP (.brep) file")
    check.add_argument("--backend", choices=("ocp", "freecad"), default="ocp")

    demo = sub.add_parser("demo", help="run the demo on its embedded default and print its table")
    demo.add_argument("--out", default="out", help="folder for the demo's outputs (default: out/)")
    demo.add_argument("--backend", choices=("ocp", "freecad"), default="ocp")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "run":
        from .jobs import run_job_file
        code = run_job_file(args.job, args.out, args.report, backend=args.backend)
        if code != 0:
            import json
            import os
            report = args.report or os.path.splitext(args.job)[0] + ".report.json"
            try:
                with open(report, encoding="utf-8") as fh:
                    err = json.load(fh).get("error") or {}
                print(f"blendspline: {err.get('kind')}: {err.get('message')}", file=sys.stderr)
            except (OSError, ValueError):
                pass
        return code
    if args.command == "check":
        return check_file(args.file, args.backend)
    if args.command == "demo":
        from .demo import run_demo
        return run_demo(args.out, backend=args.backend)
    return 2


def check_file(path: str, backend: str = "ocp") -> int:
    """Print the checks of a STEP/BREP file; 0 for one valid closed solid, 2 otherwise."""
    import collections
    import os

    from kernel.errors import BlendSplineError

    from .backends import get_backend

    bk = get_backend(backend)
    try:
        ext = os.path.splitext(path)[1].lower()
        shape = bk.read_brep(path) if ext in (".brep", ".brp") else bk.read_step(path)
    except (BlendSplineError, OSError) as exc:
        print(f"blendspline: cannot read {path}: {exc}", file=sys.stderr)
        return 2
    valid = bk.is_valid(shape)
    solids = bk.solid_count(shape)
    free = bk.free_edges(shape)
    kinds = collections.Counter(bk.face_info(f)["surface"] for f in bk.faces(shape))
    print(f"{path}: {'valid' if valid else 'INVALID'} (BRepCheck), {solids} solid(s), {free} free edge(s), "
          f"largest edge tolerance {bk.max_tolerance(shape):.3g}")
    print("faces: " + ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())))
    if solids == 1:
        print(f"volume: {bk.volume(shape):.12g}")
    return 0 if valid and solids == 1 and free == 0 else 2


if __name__ == "__main__":
    sys.exit(main())
