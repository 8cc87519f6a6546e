"""Command-line tool: ``python -m freecad_blendspline`` (also installed as ``blendspline``).

    blendspline run JOB.json [--out RESULT.step] [--report REPORT.json] [--backend ocp|freecad]
    blendspline demo [--out DIR]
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
    if args.command == "demo":
        from .demo import run_demo
        return run_demo(args.out, backend=args.backend)
    return 2


if __name__ == "__main__":
    sys.exit(main())
