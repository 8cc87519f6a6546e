"""Job ``blend`` (JOBS.md): the rolling-ball blend of constant radius between two quadrics.

The kernel (:func:`kernel.rolling_ball.rolling_ball_blend`) builds the faces and certifies them with
its own analytic distances; this job adds an independent measurement by OCC: the ball centres
``p + s R n`` of sampled NURBS points are projected on OCC's analytic surfaces of the two quadrics
(``GeomAPI_ProjectPointOnSurf`` through the backend) and must be at distance R from both.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kernel.errors import BadInputError
from kernel.quadrics import quadric_from_dict

from .jobs import JobContext, JobResult, face_record, number_field, register_job
from .progress import track

__all__ = ["job_blend", "occ_envelope_error"]


def occ_envelope_error(face: Any, quadrics: Any, radius: Any, backend: Any, n: int = 24) -> tuple[float, int]:
    """Envelope error of a blend face measured by OCC: for an n x n grid of NURBS points p with unit
    normal n (kernel evaluation of the face's poles), the ball centre c = p + s R n (s the side that
    fits better, as :func:`kernel.envelope.envelope_error`) must be at OCC-projected distance R from
    both quadrics.  ``radius``: a number, or a scalar NURBS law R(u) over the face's along-edge
    parameter u (variable-radius faces).  Returns (max | dist - R |, samples)."""
    from kernel.envelope import surface_points_normals

    surf = face.surface
    (a, b), (c, d) = surf.domain
    uu, vv = np.meshgrid(np.linspace(a, b, n), np.linspace(c, d, n), indexing="ij")
    p, nrm = surface_points_normals(surf, uu, vv)
    p, nrm = p.reshape(-1, 3), nrm.reshape(-1, 3)
    # a variable radius law r(u) over the along-edge parameter u of the face, or a constant
    r = (radius.evaluate(uu.ravel())[:, 0] if hasattr(radius, "evaluate") else np.full(len(p), float(radius)))
    natives = [backend.quadric_to_native(q) for q in quadrics]
    best = math.inf
    for s in (1.0, -1.0):
        centres = p + s * r[:, None] * nrm
        err = max(float(np.max(np.abs(backend.distance_to_surface(nat, centres) - r))) for nat in natives)
        best = min(best, err)
    return best, int(p.shape[0])


def _ball_side(job: dict) -> tuple[int, int]:
    value = job.get("ball_side", [1, 1])
    if (not isinstance(value, list) or len(value) != 2
            or any(isinstance(s, bool) or s not in (1, -1) for s in value)):
        raise BadInputError(f"'ball_side' must be two numbers, each 1 or -1, got {value!r}")
    return int(value[0]), int(value[1])


def _bounds(job: dict) -> Any:
    value = job.get("bounds")
    if value is None:
        return None
    if not isinstance(value, dict) or set(value) != {"min", "max"}:
        raise BadInputError(f"'bounds' must be {{\"min\": [x, y, z], \"max\": [x, y, z]}}, got {value!r}")
    return value["min"], value["max"]


@register_job("blend")
def job_blend(job: dict, ctx: JobContext) -> JobResult:
    """The blend face(s) trimmed to the two contact curves, exact where the configuration allows."""
    from kernel.rolling_ball import rolling_ball_blend

    surfaces = job.get("surfaces")
    if not isinstance(surfaces, list) or len(surfaces) != 2:
        raise BadInputError("the job needs 'surfaces': a list of two quadrics")
    quadrics = tuple(quadric_from_dict(s) for s in surfaces)
    law = None
    if isinstance(job.get("radius"), dict):
        from kernel.nurbs import NurbsCurve
        from kernel.variable_blend import normalised_law

        law = normalised_law(NurbsCurve.from_dict(job["radius"]))
        radius = law
    else:
        radius = number_field(job, "radius", positive=True)
    tolerance = number_field(job, "tolerance", 1e-6, positive=True)
    near = job.get("near")
    start = job.get("radius_law_start")
    blend = rolling_ball_blend(quadrics, radius, _ball_side(job), bounds=_bounds(job), near=near,
                               tolerance=tolerance, law_start=start)
    records, shapes = [], []
    occ_max, occ_samples = 0.0, 0
    for face in track(blend.faces, "measuring the blend faces by OCC"):
        err, ns = occ_envelope_error(face, quadrics, radius if law is None else law, ctx.backend)
        occ_max, occ_samples = max(occ_max, err), occ_samples + ns
        extra = {"across": face.across, "closed": face.closed, "envelope_error_occ": err,
                 "pcurve_deviation": None if face.pcurve_deviation is None else list(face.pcurve_deviation)}
        if face.analytic is not None:
            extra["analytic"] = face.analytic.to_dict()
            extra["analytic_range"] = [list(face.analytic_range[0]), list(face.analytic_range[1])]
        records.append(face_record(face.surface, kind=face.kind, exact=face.exact, **extra))
        shapes.append(ctx.backend.face_from_surface(face.surface))
    if occ_max > tolerance:
        from kernel.errors import ToleranceUnreachableError
        raise ToleranceUnreachableError(
            f"OCC measures an envelope error of {occ_max:.3g} > tolerance {tolerance:g} on the blend "
            f"({blend.certificate.method})", limit=occ_max)
    shape = shapes[0] if len(shapes) == 1 else ctx.backend.compound(shapes)
    extra = {"configuration": blend.configuration, "exact": blend.exact,
             "envelope_error_occ": {"max": occ_max, "samples": occ_samples,
                                    "method": "GeomAPI_ProjectPointOnSurf distance of the ball centres to "
                                              "OCC's analytic quadric surfaces"}}
    return JobResult(shape=shape, faces=records, certificate=blend.certificate, max_radius=blend.max_radius,
                     extra=extra)
