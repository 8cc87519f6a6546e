"""Job ``blend_solid`` (JOBS.md): blend chosen edges of the solid in a STEP or BREP file.

``{"job": "blend_solid", "tolerance": 1e-6, "input": "part.step", "edges": "all" | [{"near": [x, y, z],
"radius": 2.0}, ...], "radius": 1.0, "fallback": "none" | "occ"}``; a relative ``input`` is relative to
the job file's folder.  The blending is :func:`freecad_blendspline.solid.blend_solid` (exact and fitted
blends; edges it does not support raise ``unsupported`` unless ``fallback`` is ``"occ"``).  The report adds
``valid`` (BRepCheck), ``volume``, ``max_edge_tolerance`` and per edge its description, kind (exact
cylinder, exact torus, exact pipe, fitted, occ fallback), radius, certificate (a fitted blend's is the
kernel's) and whether the fallback was used.  A variable radius: ``{"near": [...], "radius_law": [[s0, r0],
[s1, r1], ...], "radius_law_points": [[x, y, z], ...]}`` (s the relative arc length from the end where the
points say it starts; between the pairs OCC's interpolating law, :func:`freecad_blendspline.solid.radius_law`);
supported on straight edges between two planes ending on planar faces across the edge, reported as
``fitted`` with the kernel's certificate and the edge's ``radius_law``.
"""

from __future__ import annotations

import math
import os
from typing import Any

from kernel.certify import Certificate
from kernel.errors import BadInputError

from .jobs import JobContext, JobResult, number_field, register_job

__all__ = ["job_blend_solid"]


def _read(ctx: JobContext, job: dict) -> Any:
    name = job.get("input")
    if not isinstance(name, str) or not name:
        raise BadInputError("the job needs 'input': the path of a STEP or BREP file")
    path = name if os.path.isabs(name) else os.path.join(ctx.base_dir, name)
    if not os.path.isfile(path):
        raise BadInputError(f"no such input file: {path}")
    ext = os.path.splitext(path)[1].lower()
    if ext in (".step", ".stp"):
        return ctx.backend.read_step(path)
    if ext in (".brep", ".brp"):
        return ctx.backend.read_brep(path)
    raise BadInputError(f"the input must be a .step/.stp or .brep file, got {name!r}")


def _edges(job: dict, default_radius: float | None) -> tuple[Any, Any]:
    spec = job.get("edges", "all")
    if spec == "all":
        if default_radius is None:
            raise BadInputError("'edges': \"all\" needs a 'radius'")
        return "all", default_radius
    if not isinstance(spec, list) or not spec:
        raise BadInputError(f"'edges' must be \"all\" or a non-empty list of {{\"near\": [x, y, z], \"radius\": r}}, "
                            f"got {spec!r}")
    edges, radii = [], []
    for k, item in enumerate(spec):
        if not isinstance(item, dict) or "near" not in item:
            raise BadInputError(f"edges[{k}] must be an object with 'near' (a point the edge passes nearest)")
        near = item["near"]
        if (not isinstance(near, list) or len(near) != 3
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in near)):
            raise BadInputError(f"edges[{k}].near must be three finite numbers, got {near!r}")
        if "radius_law" in item or "radius_law_points" in item:
            # checked by blend_solid (pairs, points on the edge, direction), which names the edge
            edges.append({"near": [float(x) for x in near], "radius_law": item.get("radius_law"),
                          "radius_law_points": item.get("radius_law_points")})
            if "radius_law" not in item:
                raise BadInputError(f"edges[{k}]: radius_law_points without a radius_law")
            radii.append(None)
            continue
        r = item.get("radius", default_radius)
        if r is None or isinstance(r, bool) or not isinstance(r, (int, float)) or not math.isfinite(r) or r <= 0:
            raise BadInputError(f"edges[{k}] needs a positive 'radius' (or the job's 'radius'), got {r!r}")
        edges.append({"near": [float(x) for x in near]})
        radii.append(float(r))
    return edges, radii


@register_job("blend_solid")
def job_blend_solid(job: dict, ctx: JobContext) -> JobResult:
    """The blended solid (JOBS.md ``blend_solid``)."""
    from .solid import blend_solid

    tolerance = number_field(job, "tolerance", 1e-6, positive=True)
    radius = number_field(job, "radius", positive=True) if "radius" in job else None
    fallback = job.get("fallback", "none")
    if fallback not in ("none", "occ"):
        raise BadInputError(f"'fallback' must be \"none\" or \"occ\", got {fallback!r}")
    shape = _read(ctx, job)
    edges, radii = _edges(job, radius)
    if edges == "all":
        edges = ctx.backend.edges(shape)
        radii = [radii] * len(edges)
    result = blend_solid(shape, edges, radii, tolerance=tolerance, backend=ctx.backend, fallback=fallback)
    faces = []
    for face in ctx.backend.faces(result.shape):
        info = ctx.backend.face_info(face)
        # every face is an analytic surface (the blends are exact; OCC's fallback faces are B-splines)
        faces.append({"surface": info["surface"], "exact": info["surface"] != "bspline"})
    def edge_certificate(e: Any) -> dict | None:
        if e.kind == "occ fallback":
            return None  # OCC's fillet proves nothing; its faces are measured by `blendspline check` only
        if e.certificate is not None:   # an exact pipe or a fitted blend: the kernel's own certificate
            return e.certificate.to_dict()
        return Certificate(tolerance, 0.0, float(result.max_tolerance), 1,
                           f"{e.kind}: an exact analytic face; measured: the solid's largest edge tolerance",
                           exact=True).to_dict()

    per_edge = [{"index": e.index, "edge": e.description, "kind": e.kind, "radius": e.radius,
                 "fallback": e.kind == "occ fallback", "convex": e.convex, "certificate": edge_certificate(e)}
                | ({} if e.radius_law is None else {"radius_law": [list(pr) for pr in e.radius_law]})
                for e in result.edges]
    cert = None
    fitted = [e.certificate for e in result.edges if e.certificate is not None]
    if fitted and not result.fallback_edges:
        # pipes and fitted blends among them: their kernel certificates (bound, envelope error), the
        # analytic faces' bound 0 and the solid's largest edge tolerance
        cert = Certificate(tolerance, max(c.bound for c in fitted),
                           max([c.measured for c in fitted] + [float(result.max_tolerance)]), len(faces),
                           "exact analytic faces (bound 0) and the kernel's certificates of the exact pipes and "
                           "fitted blends (their bound; measured: their envelope error), with the largest edge "
                           "tolerance of the sewn, BRepCheck-valid solid", exact=all(c.exact for c in fitted)).require()
    elif not result.fallback_edges:
        # every blend face is an exact analytic surface (cylinder, torus, sphere): proven bound 0; measured:
        # the largest edge tolerance of the sewn solid (how far its edges are from their faces)
        cert = Certificate(tolerance, 0.0, float(result.max_tolerance), len(faces),
                           "exact analytic blend faces (cylinders, tori, sphere corners); measured: the largest "
                           "edge tolerance of the sewn, BRepCheck-valid solid", exact=True).require()
    extra = {"valid": bool(result.valid), "volume": float(result.volume),
             "max_edge_tolerance": float(result.max_tolerance), "edges": per_edge,
             "fallback_edges": list(result.fallback_edges)}
    return JobResult(shape=result.shape, faces=faces, certificate=cert, extra=extra)
