"""Command-line tool: ``python -m freecad_blendspline`` (also installed as ``blendspline``).

    blendspline run JOB.json [--out RESULT.step] [--report REPORT.json] [--backend ocp|freecad]
    blendspline check FILE.step|FILE.brep [--backend ocp|freecad] [--samples N]
    blendspline demo [--out DIR] [--backend ocp|freecad]

Exit codes: 0 done (``check``: the file is one valid closed solid); 2 the request cannot be done as
asked (bad input, a radius too large, an unknown job kind, an unreadable file; ``check``: not one
valid closed solid), with a one-line message on standard error; 1 an internal error.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import textwrap

__all__ = ["build_parser", "main", "run_file", "check_file", "job_kinds"]

RUN_EXIT_CODES = """\
exit codes:
  0  done: the STEP result and the report are written
  1  an internal error (a bug): the report holds the traceback
  2  the job cannot be done as asked: malformed JSON, a bad or missing field,
     a radius too large (the message gives the largest feasible radius), an
     unknown job kind, a missing input file, a tolerance that cannot be met;
     no STEP is written, and a one-line message on standard error and the
     report's "error" say why"""

CHECK_EXIT_CODES = """\
exit codes:
  0  the file is one valid closed solid (whatever its envelope errors)
  1  an internal error
  2  not one valid closed solid (BRepCheck invalid, no solid or several, free
     edges), or the file cannot be read"""

BACKEND_HELP = "the OCC binding: ocp (cadquery's OCP, the default) or freecad (FreeCAD's Part)"
_WIDTH = 79


def job_kinds() -> list[tuple[str, str]]:
    """(name, one-line summary) of every job kind in the registry :data:`freecad_blendspline.jobs.JOBS`.

    The summary is the handler module's ``Job ``name`` (...): summary`` docstring line where the
    module holds that one job, else the first sentence of the handler's docstring."""
    from .jobs import JOBS

    out = []
    for name, handler in sorted(JOBS.items()):
        module_doc = sys.modules[handler.__module__].__doc__ or ""
        match = re.match(rf"\s*Job ``{re.escape(name)}``[^:]*:\s*(.+?\.)(\s|$)", module_doc, re.S)
        text = match.group(1) if match else (handler.__doc__ or "").strip().split(". ")[0].split(": ")[0]
        text = re.sub(r"\s+", " ", text.replace("``", "")).strip().rstrip(".")
        out.append((name, text[:1].lower() + text[1:]))
    return out


def _job_kinds_text() -> str:
    kinds = job_kinds()
    width = max(len(n) for n, _ in kinds)
    lines = ["job kinds (the job file's \"job\"; format blendspline/1, see README, JOBS.md):"]
    for name, text in kinds:
        lines += textwrap.wrap(text, width=_WIDTH, initial_indent=f"  {name:<{width}}  ",
                               subsequent_indent=" " * (width + 4))
    return "\n".join(lines)


def _para(text: str) -> str:
    return textwrap.fill(" ".join(text.split()), width=_WIDTH)


def build_parser() -> argparse.ArgumentParser:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(
        prog="blendspline", formatter_class=raw,
        description=_para("Rolling-ball and corner blends between planes, spheres, cylinders, cones and tori, "
                          "and ERBS to NURBS conversion, as exact or certified rational NURBS on OpenCascade, "
                          "written as STEP."),
        epilog="exit codes: 0 done; 1 an internal error; 2 cannot be done as asked (a one-line\n"
               "message on standard error says why); see COMMAND --help for each command's.\n\n"
               "examples:\n"
               "  blendspline run job.json              # writes job.step, job.report.json\n"
               "  blendspline run job.json --out part.step --report part.json\n"
               "  blendspline check part.step           # validity, blend envelope errors\n"
               "  blendspline demo --out out/\n"
               "  blendspline COMMAND --help            # the options of one command\n\n"
               + _job_kinds_text())
    from . import __version__
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", title="commands")

    run = sub.add_parser(
        "run", formatter_class=raw, help="run a job file (JSON) and write its STEP result and JSON report",
        description=_para("Run a job file (JSON, format blendspline/1) and write its result as STEP and a "
                          "JSON report (format blendspline-report/1: per face its surface kind, whether it is "
                          "exact, degree and poles, and the error certificate)."),
        epilog=RUN_EXIT_CODES + "\n\nexamples:\n"
               "  blendspline run blend.json\n"
               "  blendspline run blend.json --out blend.step --report blend.report.json\n"
               "  blendspline run part_job.json --backend freecad\n\n"
               + _job_kinds_text())
    run.add_argument("job", metavar="JOB.json", help="the job file")
    run.add_argument("--out", metavar="RESULT.step", help="the STEP file to write (default: JOB.step beside the job)")
    run.add_argument("--report", metavar="REPORT.json", help="the report to write (default: JOB.report.json)")
    run.add_argument("--backend", choices=("ocp", "freecad"), default="ocp", help=BACKEND_HELP)

    check = sub.add_parser(
        "check", formatter_class=raw,
        help="check a STEP or BREP file: validity, free edges, face types, blend envelope errors",
        description=_para("Read a STEP or BREP file and print its BRepCheck validity, solids, free edges, "
                          "largest edge tolerance, face types and volume; then a line per rolling-ball blend "
                          "face (a torus, cylinder or B-spline face tangent to faces of two natural quadrics): "
                          "its ball radius, envelope error (how far the ball centres p + s r n are from "
                          "distance r to both quadrics), radius spread and largest tangent-plane jump along "
                          "its contact edges; and the worst of them."),
        epilog=CHECK_EXIT_CODES + "\n\nexamples:\n"
               "  blendspline check part.step\n"
               "  blendspline check part.brep --backend freecad --samples 60")
    check.add_argument("file", metavar="FILE", help="the STEP (.step, .stp) or BREP (.brep, .brp) file")
    check.add_argument("--backend", choices=("ocp", "freecad"), default="ocp", help=BACKEND_HELP)
    check.add_argument("--samples", type=_samples, default=40, metavar="N",
                       help="samples per parameter direction of each blend face (default: 40)")

    demo = sub.add_parser(
        "demo", formatter_class=raw, help="run the demo on its embedded default and write its outputs",
        description=_para("Run the demo on its embedded default, write its outputs into DIR and print where "
                          "they are."),
        epilog="exit codes: 0 done; otherwise the demo's results missed their goals or an\n"
               "error stopped it (the output says which)\n\n"
               "examples:\n  blendspline demo\n  blendspline demo --out /tmp/demo")
    demo.add_argument("--out", default="out", metavar="DIR", help="folder for the demo's outputs (default: out/)")
    demo.add_argument("--backend", choices=("ocp", "freecad"), default="ocp", help=BACKEND_HELP)
    return parser


def _samples(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if not 2 <= n <= 1000:
        raise argparse.ArgumentTypeError(f"must be from 2 to 1000, got {n}")
    return n


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "run":
        return run_file(args.job, args.out, args.report, args.backend)
    if args.command == "check":
        return check_file(args.file, args.backend, args.samples)
    if args.command == "demo":
        from .demo import run_demo
        return run_demo(args.out, backend=args.backend)
    return 2


def run_file(job: str, out: str | None, report: str | None, backend: str = "ocp") -> int:
    """``blendspline run``: the job's exit code; on failure one line on standard error."""
    from .jobs import run_job_file

    report = report or os.path.splitext(job)[0] + ".report.json"
    try:
        code = run_job_file(job, out, report, backend=backend)
    except OSError as exc:  # the report itself cannot be written
        print(f"blendspline: cannot write the report {report}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    if code != 0:
        try:
            with open(report, encoding="utf-8") as fh:
                err = json.load(fh).get("error") or {}
        except (OSError, ValueError):
            err = {}
        kind, message = err.get("kind", "error"), str(err.get("message") or "")
        if kind == "internal":  # the traceback stays in the report
            message = message.splitlines()[0] if message else "internal error"
            message += f" (an internal error: the traceback is in {report})"
        message = _one_line(message)
        limit = err.get("limit")
        if isinstance(limit, (int, float)) and f"{limit:g}" not in message and repr(limit) not in message:
            message += f" (limit: {limit:.9g})"
        print(f"blendspline: {kind}: {message}", file=sys.stderr)
    return code


def check_file(path: str, backend: str = "ocp", samples: int = 40) -> int:
    """``blendspline check``: print the checks of a STEP/BREP file (:mod:`freecad_blendspline.check`);
    0 for one valid closed solid, 2 otherwise or when the file cannot be read."""
    from kernel.errors import BlendSplineError

    from .backends import get_backend
    from .check import check_shape, read_shape

    if not os.path.isfile(path):
        print(f"blendspline: cannot read {path}: no such file", file=sys.stderr)
        return 2
    bk = get_backend(backend)
    try:
        shape = read_shape(path, bk)
    except (BlendSplineError, OSError) as exc:
        print(f"blendspline: cannot read {path}: {_one_line(exc)}", file=sys.stderr)
        return 2
    result = check_shape(shape, bk, samples=samples, path=path)
    print("\n".join(result.lines()))
    return 0 if result.ok else 2


if __name__ == "__main__":
    sys.exit(main())
