"""The job-file interface (format ``blendspline/1``), as specified in JOBS.md.

``python -m freecad_blendspline run JOB.json --out RESULT.step --report REPORT.json``

Exit codes: 0 done (STEP and report written); 2 the job cannot be done as asked (no STEP is
written, an old one at that path is removed, the report says why); 1 an internal error (the
report is still written with ``ok: false``).  Error kinds: ``bad_input``, ``radius_too_large``,
``no_contact``, ``tolerance_unreachable``, ``unsupported``, ``internal``.

Each job is a function ``handler(job, context) -> JobResult`` registered in :data:`JOBS`;
later capabilities add theirs.
"""

from __future__ import annotations

import json
import math
import os
import time
import traceback
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from kernel.certify import Certificate
from kernel.errors import BadInputError, BlendSplineError, UnsupportedError
from kernel.nurbs import NurbsSurface

JOB_FORMAT = "blendspline/1"
REPORT_FORMAT = "blendspline-report/1"

__all__ = ["JOB_FORMAT", "REPORT_FORMAT", "JobContext", "JobResult", "JOBS", "run_job_file", "run_job",
           "face_record", "measure_quadric_nurbs", "has_full_turn"]


@dataclass
class JobContext:
    """What a job handler may use: the backend and the folder relative paths are resolved in."""

    backend: Any
    base_dir: str = "."


@dataclass
class JobResult:
    """A handler's output: the shape to write, per-face records, the certificate, extra fields."""

    shape: Any
    faces: list[dict]
    certificate: Certificate | None
    max_radius: float | None = None
    extra: dict = field(default_factory=dict)


JobHandler = Callable[[dict, JobContext], JobResult]
JOBS: dict[str, JobHandler] = {}


def register_job(name: str) -> Callable[[JobHandler], JobHandler]:
    def deco(fn: JobHandler) -> JobHandler:
        JOBS[name] = fn
        return fn
    return deco


# --------------------------------------------------------------------------- field readers


def number_field(job: dict, name: str, default: float | None = None, *, positive: bool = False) -> float:
    """A finite number from the job; ``default`` when absent (None means required)."""
    if name not in job or job[name] is None:
        if default is None:
            raise BadInputError(f"the job needs the field '{name}'")
        return float(default)
    value = job[name]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadInputError(f"'{name}' must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise BadInputError(f"'{name}' must be finite, got {value!r}")
    if positive and value <= 0:
        raise BadInputError(f"'{name}' must be positive, got {value!r}")
    return value


def range_field(job: dict, name: str, default: tuple[float, float] | None = None) -> tuple[float, float]:
    """A parameter range ``[a, b]`` with finite a < b."""
    value = job.get(name)
    if value is None:
        if default is None:
            raise BadInputError(f"the job needs the field '{name}' ([start, end])")
        return default
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in value)):
        raise BadInputError(f"'{name}' must be two numbers [start, end], got {value!r}")
    a, b = float(value[0]), float(value[1])
    if not (math.isfinite(a) and math.isfinite(b)):
        raise BadInputError(f"'{name}' must be finite, got {value!r}")
    if not a < b:
        raise BadInputError(f"'{name}' must increase (start < end), got {value!r}")
    return a, b


# --------------------------------------------------------------------------- shared measurement


def face_record(surface: NurbsSurface, *, kind: str, exact: bool, **extra: Any) -> dict:
    """The report entry of one NURBS face."""
    rec = {"surface": kind, "exact": bool(exact), "rational": surface.is_rational,
           "degree": list(surface.degree), "poles": list(surface.shape),
           "knots": [int(surface.knots_u.size), int(surface.knots_v.size)],
           "periodic": list(surface.periodic)}
    rec.update(extra)
    return rec


def measure_quadric_nurbs(quadric: Any, nurbs: NurbsSurface, u_range: tuple[float, float],
                          v_range: tuple[float, float], backend: Any, n: int = 41) -> tuple[float, int]:
    """Largest deviation of an exact quadric NURBS from OCC's analytic surface of the quadric.

    Two independent checks, both by OCC: the distance of an ``n x n`` grid of NURBS points to
    OCC's ``Geom_*Surface`` (``GeomAPI_ProjectPointOnSurf``), and the distance of the NURBS
    boundary corners to OCC's analytic points at the corners of the requested parameter range.
    Returns (deviation, number of samples).
    """
    (a, b), (c, d) = nurbs.domain
    uu, vv = np.meshgrid(np.linspace(a, b, n), np.linspace(c, d, n), indexing="ij")
    pts = nurbs.evaluate(uu, vv).reshape(-1, 3)
    native = backend.quadric_to_native(quadric)
    dist = backend.distance_to_surface(native, pts)
    corners_nurbs = nurbs.evaluate(np.array([a, a, b, b]), np.array([c, d, c, d]))
    (u0, u1), (v0, v1) = u_range, v_range
    corners_occ = backend.evaluate_surface(native, np.array([u0, u0, u1, u1]), np.array([v0, v1, v0, v1]))
    corner_err = np.linalg.norm(corners_nurbs - corners_occ, axis=1)
    return float(max(dist.max(), corner_err.max())), int(pts.shape[0] + 4)


def has_full_turn(kind: str, u_range: tuple[float, float], v_range: tuple[float, float]) -> bool:
    """True when a circular direction of the patch is a whole turn (u for surfaces of
    revolution, also v for a torus)."""
    full = lambda r: abs((r[1] - r[0]) - 2.0 * math.pi) <= 1e-12 * 2.0 * math.pi  # noqa: E731
    if kind == "plane":
        return False
    return full(u_range) or (kind == "torus" and full(v_range))


# --------------------------------------------------------------------------- jobs


@register_job("nurbs_of_quadric")
def job_nurbs_of_quadric(job: dict, ctx: JobContext) -> JobResult:
    """The exact rational NURBS of a quadric patch in OCC's parametrisation of its type."""
    from kernel.quadrics import quadric_from_dict

    if "surface" not in job:
        raise BadInputError("the job needs the field 'surface' (a quadric)")
    quadric = quadric_from_dict(job["surface"])
    kind = job["surface"]["type"]
    default_u = None if kind == "plane" else (0.0, 2.0 * math.pi)
    default_v = {"sphere": (-math.pi / 2, math.pi / 2), "torus": (0.0, 2.0 * math.pi)}.get(kind)
    u_range = range_field(job, "u_range", default_u)
    v_range = range_field(job, "v_range", default_v)
    tolerance = number_field(job, "tolerance", 1e-9, positive=True)
    # a full turn is written in the periodic form: OCC's STEP reader turns a closed clamped
    # direction into a periodic one anyway, so this is the form that survives the round trip
    nurbs = quadric.to_nurbs(u_range, v_range, periodic=has_full_turn(kind, u_range, v_range))
    measured, samples = measure_quadric_nurbs(quadric, nurbs, u_range, v_range, ctx.backend)
    cert = Certificate(
        tolerance=tolerance, bound=0.0, measured=measured, samples=samples, exact=True,
        method=("exact rational conversion (rational quadratic arcs with knots at the OCC parameters); "
                "measured: OCC's distance (GeomAPI_ProjectPointOnSurf) of sampled NURBS points to the "
                f"analytic Geom surface, and the patch corners against OCC's points at the range corners"))
    cert.require()
    face = ctx.backend.face_from_surface(nurbs)
    return JobResult(shape=face, faces=[face_record(nurbs, kind=kind, exact=True,
                                                     u_range=list(u_range), v_range=list(v_range))],
                     certificate=cert)


@register_job("erbs_to_nurbs")
def job_erbs_to_nurbs(job: dict, ctx: JobContext) -> JobResult:
    """An ERBS curve or surface as one NURBS edge or face with the ERBS's own parametrisation and a
    certificate: |ERBS(u, v) - NURBS(u, v)| <= bound <= tolerance over the whole domain."""
    from kernel.erbs import erbs_from_json
    from kernel.erbs_to_nurbs import DEFAULT_MAX_DEGREE, erbs_to_nurbs
    from kernel.nurbs import MAX_DEGREE

    if "erbs" not in job:
        raise BadInputError("the job needs the field 'erbs' (an ERBS curve or surface)")
    erbs = erbs_from_json(job["erbs"])
    tolerance = number_field(job, "tolerance", 1e-8, positive=True)
    max_degree = job.get("max_degree", DEFAULT_MAX_DEGREE)
    if isinstance(max_degree, bool) or not isinstance(max_degree, int) or not 1 <= max_degree <= MAX_DEGREE:
        raise BadInputError(f"'max_degree' must be a whole number from 1 to {MAX_DEGREE} (OCC's limit), "
                            f"got {max_degree!r}")
    nurbs, cert = erbs_to_nurbs(erbs, tolerance=tolerance, max_degree=max_degree)
    if isinstance(nurbs, NurbsSurface):
        shape = ctx.backend.face_from_surface(nurbs)
        record = face_record(nurbs, kind="bspline", exact=cert.exact)
    else:
        shape = ctx.backend.edge_from_curve(nurbs)
        record = {"curve": "bspline", "exact": cert.exact, "rational": nurbs.is_rational,
                  "degree": nurbs.degree, "poles": nurbs.n_poles, "knots": int(nurbs.knots.size),
                  "periodic": nurbs.periodic}
    return JobResult(shape=shape, faces=[record], certificate=cert)


# --------------------------------------------------------------------------- runner


def _error(kind: str, message: str, limit: float | None = None) -> dict:
    if limit is not None and not math.isfinite(limit):
        limit = None  # JSON has no infinity; "no finite limit" is reported as null
    return {"kind": kind, "message": message, "limit": limit}


def run_job(job: Any, ctx: JobContext, out_path: str | None) -> tuple[int, dict]:
    """Run one parsed job; returns (exit code, report dict).  Writes the STEP on success only."""
    start = time.perf_counter()
    name = job.get("job") if isinstance(job, dict) else None
    name = name if isinstance(name, str) else None
    report: dict[str, Any] = {"format": REPORT_FORMAT, "job": name, "ok": False, "error": None,
                              "faces": [], "certificate": None, "max_radius": None, "seconds": 0.0}
    code = 0
    try:
        if not isinstance(job, dict):
            raise BadInputError(f"a job must be a JSON object, got {type(job).__name__}")
        fmt = job.get("format", JOB_FORMAT)
        if fmt != JOB_FORMAT:
            raise UnsupportedError(f"job format {fmt!r} is not supported; this runner reads {JOB_FORMAT!r}")
        if not isinstance(name, str):
            raise BadInputError(f"the job needs a 'job' field naming one of: {', '.join(sorted(JOBS))}")
        if name not in JOBS:
            raise UnsupportedError(f"unknown job {name!r}; known jobs: {', '.join(sorted(JOBS))}")
        result = JOBS[name](job, ctx)
        if out_path:
            folder = os.path.dirname(os.path.abspath(out_path))
            if not os.path.isdir(folder):
                raise BadInputError(f"cannot write {out_path}: the folder {folder} does not exist")
            try:
                ctx.backend.write_step(result.shape, out_path)
            except OSError as exc:
                raise BadInputError(f"cannot write {out_path}: {exc}") from None
        report.update(ok=True, faces=result.faces, max_radius=result.max_radius,
                      certificate=None if result.certificate is None else result.certificate.to_dict())
        report.update(result.extra)
    except BlendSplineError as exc:
        code = 2
        report["error"] = _error(exc.kind, str(exc), exc.limit)
    except (ValueError, KeyError, TypeError, OverflowError) as exc:
        # validation errors of the kernel's value types are bad input by contract (they name the field);
        # OverflowError: an integer literal too large for a float (JSON reads 1000...0 as an int)
        code = 2
        msg = str(exc) if not isinstance(exc, KeyError) else f"missing field {exc}"
        report["error"] = _error("bad_input", msg)
    except Exception as exc:  # a bug: say so, with the traceback, and exit 1
        code = 1
        report["error"] = _error("internal", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}")
    if code != 0 and out_path and os.path.exists(out_path):
        os.remove(out_path)
    report["seconds"] = round(time.perf_counter() - start, 6)
    return code, report


def run_job_file(job_path: str, out_path: str | None = None, report_path: str | None = None,
                 backend: str = "ocp") -> int:
    """Read ``job_path``, run it, write the STEP and the report; return the exit code."""
    stem = os.path.splitext(job_path)[0]
    out_path = out_path or stem + ".step"
    report_path = report_path or stem + ".report.json"
    code: int
    try:
        with open(job_path, encoding="utf-8") as fh:
            job = json.load(fh, parse_constant=_reject_constant)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, ValueError) as exc:
        code = 2
        report = {"format": REPORT_FORMAT, "job": None, "ok": False,
                  "error": _error("bad_input", f"cannot read the job file {job_path}: {exc}"),
                  "faces": [], "certificate": None, "max_radius": None, "seconds": 0.0}
        if os.path.exists(out_path):
            os.remove(out_path)
    else:
        try:
            from .backends import get_backend
            ctx = JobContext(backend=get_backend(backend), base_dir=os.path.dirname(os.path.abspath(job_path)))
        except Exception as exc:  # the backend itself could not be loaded
            name = job.get("job") if isinstance(job, dict) else None
            code, report = 1, {"format": REPORT_FORMAT, "job": name if isinstance(name, str) else None,
                               "ok": False, "error": _error("internal", f"backend {backend!r}: {exc}"),
                               "faces": [], "certificate": None, "max_radius": None, "seconds": 0.0}
        else:
            code, report = run_job(job, ctx, out_path)
    with open(report_path, "w", encoding="utf-8") as fh:
        json.dump(report, fh, indent=2, allow_nan=False, default=_json_default)
        fh.write("\n")
    return code


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number (JSON has no NaN or infinity)")


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


# jobs defined in their own modules register themselves on import (they import this module's helpers)
from . import job_blend  # noqa: E402,F401
from . import job_canal  # noqa: E402,F401
from . import job_corner  # noqa: E402,F401
from . import job_blend_solid  # noqa: E402,F401
