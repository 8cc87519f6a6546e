"""Job ``canal`` (JOBS.md): the canal surface (envelope of spheres) of a NURBS spine and a radius.

``{"job": "canal", "spine": {NURBS curve}, "radius": number | {scalar NURBS}, "tolerance": 1e-6,
"arc": "full" | [theta0, theta1], "touching": {NURBS curve} (optional)}``.  The kernel
(:func:`kernel.canal.canal_surface`) builds the faces, exact where a rational touching curve is given
or can be built, else certified by measurement; the report has one record per face and the kernel's
certificate, plus ``per_face_measured``: the deviation measured again on the NURBS that OCC holds
(the faces read back from the backend), so the written geometry itself is checked: the canal
identities for exact faces, the canal distance oracle for approximations.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kernel.errors import BadInputError
from kernel.nurbs import NurbsCurve

from .jobs import JobContext, JobResult, face_record, number_field, register_job
from .progress import track


def _curve_field(job: dict, name: str) -> NurbsCurve:
    value = job.get(name)
    if not isinstance(value, dict):
        raise BadInputError(f"'{name}' must be a NURBS curve object, got {type(value).__name__}")
    return NurbsCurve.from_dict(value)


def _radius_field(job: dict) -> float | NurbsCurve:
    if "radius" not in job:
        raise BadInputError("the job needs the field 'radius' (a number or a scalar NURBS law)")
    if isinstance(job["radius"], dict):
        law = _curve_field(job, "radius")
        if law.dim != 1:
            raise BadInputError(f"a radius law has poles of single numbers, got dimension {law.dim}")
        return law
    return number_field(job, "radius", positive=True)


def _arc_field(job: dict) -> Any:
    arc = job.get("arc", "full")
    if arc == "full":
        return "full"
    if (not isinstance(arc, (list, tuple)) or len(arc) != 2
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in arc)):
        raise BadInputError(f"'arc' must be \"full\" or [theta0, theta1] (radians), got {arc!r}")
    return (float(arc[0]), float(arc[1]))


@register_job("canal")
def job_canal(job: dict, ctx: JobContext) -> JobResult:
    """Canal surface faces with the kernel's certificate (exact or measured)."""
    from kernel.canal import CanalSurface, canal_identity_error, canal_surface

    if "spine" not in job:
        raise BadInputError("the job needs the field 'spine' (a NURBS curve)")
    spine = _curve_field(job, "spine")
    radius = _radius_field(job)
    tolerance = number_field(job, "tolerance", 1e-6, positive=True)
    arc = _arc_field(job)
    touching = _curve_field(job, "touching") if job.get("touching") is not None else None
    surfaces, cert = canal_surface(spine, radius, tolerance=tolerance, arc=arc, touching=touching)
    canal = CanalSurface(spine, radius)
    faces, records, again = [], [], []
    for s in track(surfaces, "measuring the canal faces"):
        face = ctx.backend.face_from_surface(s)
        faces.append(face)
        held = ctx.backend.face_info(face)["nurbs"]
        again.append(canal_identity_error(canal, held, n=21)[0] if cert.exact else _oracle(canal, held))
        records.append(face_record(s, kind="canal", exact=cert.exact))
    shape = faces[0] if len(faces) == 1 else ctx.backend.compound(faces)
    extra = {"per_face_measured": [float(m) for m in again]}
    return JobResult(shape=shape, faces=records, certificate=cert, extra=extra)


def _oracle(canal: Any, surface: Any, n: int = 21) -> float:
    (a, b), (c, d) = surface.domain
    uu, vv = np.meshgrid(np.linspace(a, b, n), np.linspace(c, d, n), indexing="ij")
    g, _ = canal.distance(surface.evaluate(uu, vv), uu)
    return float(np.max(np.abs(g)))
