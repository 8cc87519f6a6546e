"""Job ``corner`` (JOBS.md): the three edge blends at a vertex of three quadrics and the corner faces.

The kernel (:func:`kernel.corner.corner_blend`) builds the faces and measures its boundaries with
its own evaluation; this job measures them again with OCC: the faces are converted to
``Geom_BSplineSurface`` and along every shared boundary OCC evaluates the points and normals
(``D0``/``D2``) of both sides, the gap is OCC's projection distance (``GeomAPI_ProjectPointOnSurf``)
of one side's points onto the other side's B-spline or onto OCC's analytic quadric, and the
tangent-plane jump is the orientation-free angle between the two normals.  ``g1_max_deg`` and
``gap_max`` in the report are these OCC measurements.

Fields beyond JOBS.md (optional): ``vertex_radius`` and ``length`` (see
:func:`kernel.corner.corner_blend`); ``surfaces`` may list more than three quadrics, in order around
the vertex, for an N-sided corner (``radii`` and ``ball_side`` then have one entry per surface, edge
k between surfaces k and k + 1).  Report fields added: ``method``, ``g1_max_deg``, ``gap_max``
(OCC), ``kernel_measure`` (the kernel's own gap, jump and fold measure), ``corner_poles``,
``vertex_ball``, and per face ``role`` ("edge" or "corner") and ``edge``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kernel.errors import BadInputError, ToleranceUnreachableError
from kernel.quadrics import quadric_from_dict

from .jobs import JobContext, JobResult, face_record, number_field, register_job
from .progress import track

__all__ = ["job_corner", "occ_boundary_measure"]

_NUDGE = 1e-7  # relative parameter step into the domain where OCC's normal is undefined (collapsed edge)


def _occ_normal(backend: Any, native: Any, u: float, v: float, domain: tuple) -> np.ndarray:
    (a, b), (c, d) = domain
    _, su, sv, *_ = backend.surface_derivatives(native, u, v)
    n = np.cross(su, sv)
    # a collapsed iso-curve (the triangle's pole): one derivative is rounding noise, so is n's direction
    if not np.linalg.norm(n) > 1e-10 * max(float(su @ su), float(sv @ sv), 1e-300):
        u2 = u + _NUDGE * (b - a) * np.sign(0.5 * (a + b) - u)
        v2 = v + _NUDGE * (d - c) * np.sign(0.5 * (c + d) - v)
        _, su, sv, *_ = backend.surface_derivatives(native, u2, v2)
        n = np.cross(su, sv)
    return n / np.linalg.norm(n)


def occ_boundary_measure(corner: Any, backend: Any, n: int = 21) -> tuple[float, float, int]:
    """(gap_max, g1_max_deg, samples) over all shared boundaries of a kernel CornerBlend, every
    point, normal and distance computed by OCC (module docstring); the target face's parameters
    of each sample are the kernel's projection (OCC evaluates there)."""
    from kernel.corner import boundary_samples

    faces = corner.faces
    natives = [backend.surface_to_native(f.surface) for f in faces]
    quads = [backend.quadric_to_native(q) for q in corner.quadrics]
    gap, g1, count = 0.0, 0.0, 0
    for rec in track(boundary_samples(corner, n), "measuring the corner boundaries by OCC"):
        bd = rec["boundary"]
        nat = natives[bd.face]
        dom = faces[bd.face].surface.domain
        pts = backend.evaluate_surface(nat, rec["u"], rec["v"])
        na = np.array([_occ_normal(backend, nat, u, v, dom) for u, v in zip(rec["u"], rec["v"])])
        if bd.target[0] == "quadric":
            dist = backend.distance_to_surface(quads[bd.target[1]], pts)
            nb = np.asarray(corner.quadrics[bd.target[1]].normal(pts), dtype=float)
        else:
            tgt = natives[bd.target[1]]
            tdom = faces[bd.target[1]].surface.domain
            dist = backend.distance_to_surface(tgt, pts)
            tu, tv = rec["target_uv"]
            nb = np.array([_occ_normal(backend, tgt, u, v, tdom) for u, v in zip(tu, tv)])
        cr = np.linalg.norm(np.cross(na, nb), axis=-1)
        dt = np.abs(np.sum(na * nb, axis=-1))
        ang = np.degrees(np.arctan2(cr, dt))
        gap, g1, count = max(gap, float(np.max(dist))), max(g1, float(np.max(ang))), count + len(pts)
    return gap, g1, count


def _sides(job: dict, n: int) -> tuple[int, ...]:
    value = job.get("ball_side", [1] * n)
    if (not isinstance(value, list) or len(value) != n
            or any(isinstance(s, bool) or s not in (1, -1) for s in value)):
        raise BadInputError(f"'ball_side' must be {n} numbers (one per surface), each 1 or -1, got {value!r}")
    return tuple(int(s) for s in value)


def _radii(job: dict, n: int) -> tuple[float, ...]:
    value = job.get("radii")
    if not isinstance(value, list) or len(value) != n:
        what = "[r01, r12, r20]" if n == 3 else "(one per edge k between surfaces k and k + 1)"
        raise BadInputError(f"the job needs 'radii': {n} positive numbers {what}, got {value!r}")
    out = []
    for k, r in enumerate(value):
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not math.isfinite(r) or r <= 0:
            raise BadInputError(f"'radii[{k}]' must be a positive number, got {r!r}")
        out.append(float(r))
    return tuple(out)


@register_job("corner")
def job_corner(job: dict, ctx: JobContext) -> JobResult:
    """Edge-blend faces and corner faces of a vertex of three quadrics, measured by OCC."""
    from kernel.corner import corner_blend

    surfaces = job.get("surfaces")
    if not isinstance(surfaces, list) or len(surfaces) < 3:
        raise BadInputError("the job needs 'surfaces': a list of three quadrics (or more, in order around the "
                            "vertex, for an N-sided corner)")
    quadrics = tuple(quadric_from_dict(s) for s in surfaces)
    tolerance = number_field(job, "tolerance", 1e-6, positive=True)
    setback = None if job.get("setback") is None else number_field(job, "setback", positive=True)
    vertex_radius = None if job.get("vertex_radius") is None else number_field(job, "vertex_radius", positive=True)
    length = None if job.get("length") is None else number_field(job, "length", positive=True)
    n = len(quadrics)
    corner = corner_blend(quadrics, _radii(job, n), _sides(job, n), setback, job.get("near"),
                          tolerance, vertex_radius=vertex_radius, length=length)
    gap, g1, samples = occ_boundary_measure(corner, ctx.backend)
    if gap > tolerance or g1 > 0.01:
        raise ToleranceUnreachableError(
            f"OCC measures a gap of {gap:.3g} and a tangent-plane jump of {g1:.3g} degrees on the {corner.method} "
            f"corner (goals: gap <= {tolerance:g}, jump <= 0.01 degrees)", limit=gap)
    records, shapes = [], []
    for f in corner.faces:
        extra = {"role": f.role, "edge": f.edge}
        if f.analytic is not None:
            extra["analytic"] = f.analytic.to_dict()
            extra["analytic_range"] = [list(f.analytic_range[0]), list(f.analytic_range[1])]
        records.append(face_record(f.surface, kind=f.kind, exact=f.exact, **extra))
        shapes.append(ctx.backend.face_from_surface(f.surface))
    centre, radius = corner.vertex_ball
    extra = {"method": corner.method, "g1_max_deg": g1, "gap_max": gap,
             "measured_by": "OCC: D0/D2 of the Geom_BSplineSurface faces and GeomAPI_ProjectPointOnSurf "
                            f"distances at {samples} boundary samples",
             "kernel_measure": {"g1_max_deg": corner.g1_max_deg, "gap_max": corner.gap_max,
                                "fold_min": corner.fold_min},
             "corner_poles": corner.corner_poles,
             "vertex_ball": {"center": centre.tolist(), "radius": radius}}
    return JobResult(shape=ctx.backend.compound(shapes), faces=records, certificate=corner.certificate,
                     extra=extra)
