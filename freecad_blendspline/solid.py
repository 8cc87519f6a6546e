"""Rolling-ball edge blends on BRep solids, written once against the backend protocol.

:func:`blend_edges` takes a solid (OCP ``TopoDS_Shape``, a cadquery/build123d ``Solid``, or a
FreeCAD ``Part.Shape``) and edges whose two faces are natural quadrics, and returns a new solid of
the same kind; the input is never modified.  For each edge:

1. the two faces are read as kernel quadrics (``Backend.face_info``);
2. the ball side: at the edge midpoint ``m`` with the solid's outward normals ``n0``, ``n1``, the
   point ``m + eps (n0 - n1)/|n0 - n1|`` is in the material only at a concave edge (the ball is
   inside the solid at a convex edge, outside at a concave one); the sign per face compares the
   kernel quadric's own outward normal with the solid's;
3. the blend comes from :func:`kernel.rolling_ball.rolling_ball_blend` (bounds: the solid's box
   enlarged, near: the edge midpoint);
4. topology: the blend face is the exact analytic surface (cylinder, torus; a sphere octant at a
   corner) over the kernel's parameter range, or its exact rational NURBS where it meets a
   rational corner patch (see below); each adjacent face is split along the exact contact
   curve and the piece without the edge is kept; at the ends of an open edge the end face is split
   along the blend's end arc (convex edge: the piece without the vertex is kept) or merged with the
   fillet's end section (concave edge: arc and two segments to the vertex); the faces are sewn and
   made a solid.  The splitting edges are the blend face's own boundary edges (exact lines and
   circles, checked to lie on the adjacent quadric to 1e-12 of the model size), not edges of the
   kernel's rational contact curves with their pcurves: the two parametrisations of one circle
   (rational and by angle) made sewing raise edge tolerances to 1e-6 .. 5e-6;
4b. a blend that is no analytic cylinder or torus (an exact rational pipe, or a fitted, certified
   NURBS from :mod:`kernel.blend_fit`) runs along a closed chain of edges between the two faces (one
   closed edge, or a closed curve cut at seams into several edges, blended as one; the other edges
   of the chain need not be asked for): its face is the kernel NURBS over its whole domain (checked:
   one boundary edge on each quadric, to four times the contact's measured gap, ~1e-9 for a fitted
   blend, rounding for a pipe); each adjacent face is split along an edge of the kernel's contact
   curve that carries the kernel's pcurve on that face's own surface (``Backend.edge_on_face``:
   OCC's splitter keeps it rather than projecting; the pcurves in the result are the kernel's to
   1e-14), and the pieces with an edge on the old chain are dropped (a seam may cut them into
   several).  Where the two surfaces are tangent the kernel cuts the blend into faces whose section
   shrinks to a point (the equal tee): the faces that run along the chain with their contacts on the
   two faces are used, each its own plan, meeting end to end at those points.  The contacts must lie
   on the faces, else RadiusTooLargeError with the largest radius for which they do
   (:func:`_general_limit`);
5. checks (raised, never returned as a success): ``BRepCheck_Analyzer`` valid, one solid, no free
   edges, no faces intersecting one another (``BRepAlgoAPI_Check``'s self-interference test: blends
   that overlap can sew into a closed shell that BRepCheck passes), edge tolerances at most
   ``EDGE_TOLERANCE``.

Vertices of N = 4 .. 6 blended edges (:func:`_apex_corner`) take the same path: the N planes in
order around the vertex, :func:`kernel.corner.corner_blend`'s sphere fan, the blends cut where its
trimmed edge blends end, all rational (the fan triangles are rational patches).

Corners of unequal radii (:func:`_kernel_corner`) come from :func:`kernel.corner.corner_blend` on
the three planes: each edge blend ends where the kernel's trimmed edge blend ends; the corner
faces are added; the planes are split along the corner faces' own edges on them (the kernel's
boundaries say which side lies on which plane).  The torus corner keeps OCC cylinders and an OCC
torus.  A spherical corner's transitions are rational patches whose end sections are rational
arcs; an OCC cylinder or sphere runs the same circles by angle, no pcurve maps one onto the other
exactly, and sewing them gave edge tolerances growing with the model (3e-7 at radius 3, 3e-6 at
radius 30).  So there the blends, the vertex ball's octant and everything joined to them through
corners are exact rational NURBS (:meth:`to_nurbs`), each circle the symmetric rational arc, the
transitions reparametrised to the same arcs (:func:`_symmetric_v`): edges stay at 1e-7.  Before
building, the corners at the two ends of an edge must not reach past each other along it
(:func:`_check_reach`, RadiusTooLargeError with the largest radius that fits).

Supported now (every face of the result is a plane, cylinder, cone, sphere or torus of OCC, but for
the B-spline faces of pipes and fitted blends and the exact rational NURBS patches at corners of
unequal radii):

* straight edges between two planes: exact cylinder fillets, convex or concave; each end is
  - a planar face across the edge (an end cap: cut by the fillet's end arc at a convex edge, grown
    by the fillet's end section at a concave one), or
  - a vertex of three planes where a second such edge of equal radius ends, the two sharing a face
    perpendicular to the bisector of the other two (a mitre: both cylinders cut by that bisector
    plane, meeting in their common ellipse; the four edges around a box face), or
  - a vertex where three such edges of equal radius meet on three mutually perpendicular planes
    (the corner ball's octant, an exact sphere face; the ball centre from
    :func:`kernel.corner.corner_point`): three edges at a box corner, all twelve box edges, or
  - a vertex where three such edges of unequal radii meet on three mutually perpendicular planes
    (convex or concave): two equal radii r and a larger third r3, the exact torus corner (an OCC
    torus; a rational patch for a spindle torus, r3 < 2 r); otherwise the spherical corner (vertex
    ball of the median radius, exact rational transitions); with ``setback=`` every such corner,
    equal radii too, is a spherical corner whose blends end that far beyond the vertex ball, or
  - a vertex where N = 4, 5 or 6 such convex edges of equal radius meet on N planes with one ball
    touching all of them (a regular pyramid's apex, :func:`_apex_corner`): the ball's spherical
    N-gon from :func:`kernel.corner.corner_blend`, a fan of N exact rational triangles, the blends
    as exact rational NURBS ending at the ball's characteristic arcs (tested: 4-, 5- and 6-sided
    pyramids with capped side edges, volume against a divergence-theorem reference to 1e-11)
  (tested: convex edges, caps, mitres and corners, unequal radii at one corner in every
  arrangement and on all twelve box edges with radii by direction and mixed; concave edges with
  grown caps and concave inner corners, equal and unequal; untested: a plane and a parallel
  cylinder, concave mitres);
* closed circular edges between coaxial surfaces of revolution (plane and cylinder, plane and
  cone, sphere and cylinder, ...): exact torus fillets, convex (a hole's rim) and concave (a boss's
  foot);
* closed edges (step 4b) whose blend is an exact rational pipe (a plate with an oblique cylinder
  boss; the equal tee R5 x R5, through the two points where the cylinders are tangent) or fitted
  and certified (the pipe tee R5 x R3, an oblique or offset branch, a cylinder branch into a sphere
  or a cone off its axis, a cross hole through a cylinder), concave or convex, also where seams cut
  the edge or cross the contact curves and on moved (located) solids; edge tolerances 1e-7 (OCP),
  1e-7 .. 1.4e-7 (FreeCAD: on a located face FreeCAD 0.20 cannot put the kernel pcurve on the
  face's own surface, and OCC's splitter projects the edge instead);
* several such edges at once.

Not yet (UnsupportedError naming the edge; ``fallback="occ"`` hands the edges to OCC): a face
both cut and grown (convex and concave blends ending on it), mitres with unequal radii, a mitre on
a blend that is rational because of a spherical corner at its other end, corners of
non-perpendicular planes, corners of torus blends (curved faces), end faces not across the edge,
vertices of more than three faces other than the convex equal-radius apex of N <= 6 planes (unequal
radii, a setback, concave edges, curved faces, an unblended edge at the vertex, more than 6 edges), open edges with torus blends, open edges with pipe or fitted
blends (their ends on a face) and pipe or fitted blends meeting other blends at a vertex, pipe
blends that end inside the faces other than where the surfaces are tangent, tangent chains of
edges between different faces, variable radius other than on a straight edge between two planes
with end caps, variable radius at a vertex of other blended edges.

Variable radius (:func:`_plan_variable`): an edge spec ``{"near": [...], "radius_law": [[s, r], ...],
"radius_law_points": [[x, y, z], ...]}`` (JOBS.md ``blend_solid``; the law :func:`radius_law`, OCC's)
on a straight edge between two planes, both ends on planar faces across the edge: the kernel's
fitted, certified variable-radius blend; the planes are split along its contacts with the kernel's
pcurves (step 4b), the end caps along its end sections (in the caps: the law's end slopes are zero).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from kernel.corner import corner_blend, corner_point
from kernel.errors import (BadInputError, BlendSplineError, NoContactError, RadiusTooLargeError,
                           UnsupportedError)
from kernel.nurbs import NurbsCurve, NurbsSurface
from kernel.quadrics import Cylinder, Frame, Plane, Sphere, Torus
from kernel.rolling_ball import BlendFace, rolling_ball_blend

from .backends import get_backend
from .progress import track

__all__ = ["blend_edges", "blend_solid", "SolidBlend", "EdgeBlend", "CornerRecord", "describe_edge", "EDGE_TOLERANCE"]

EDGE_TOLERANCE = 1e-6  # the largest edge tolerance accepted in a result (issue 7)
_SEW_TOLERANCE = 1e-6


@dataclass(frozen=True)
class EdgeBlend:
    """What was done to one edge: its index in the input solid's edge list, its description, the
    radius, ``kind`` ("exact cylinder", "exact torus", "exact pipe", "fitted", or "occ fallback"),
    convexity, ball sides; ``certificate``: the kernel's (kernel.certify.Certificate) for "exact
    pipe" and "fitted" blends, else None; ``radius_law``: the (s, r) pairs of a variable radius (s
    from the end the law starts at; ``radius`` is then the law's largest value), else None."""

    index: int
    description: str
    radius: float
    kind: str
    convex: bool | None = None
    ball_side: tuple[int, int] | None = None
    certificate: Any = None
    radius_law: tuple | None = None

    @property
    def exact(self) -> bool | None:
        """True for an exact blend (analytic cylinder or torus, exact rational pipe), False for a fitted
        one, None for OCC's fallback (OCC certifies nothing)."""
        if self.kind == "occ fallback":
            return None
        return self.kind.startswith("exact")


@dataclass(frozen=True)
class CornerRecord:
    """A corner where three (or up to six, :func:`_apex_corner`) blended edges meet: the vertex, the
    input edge indices (``edges``) with their ``radii``, ``method`` ("sphere", "torus" or "spherical",
    kernel.corner), whether every corner face is an exact rational patch, the kernel's certificate
    (None for the sphere octant built here, exact by construction), and the poles of its corner faces."""

    vertex: tuple[float, float, float]
    edges: tuple[int, ...]
    radii: tuple[float, ...]
    method: str
    exact: bool
    certificate: Any = None
    poles: int = 0


@dataclass(frozen=True)
class SolidBlend:
    """The blended solid (same kind as the input) with its checks, a record per edge and per corner."""

    shape: Any
    edges: tuple[EdgeBlend, ...]
    valid: bool
    volume: float
    max_tolerance: float
    fallback_edges: tuple[int, ...] = field(default=())
    corners: tuple[CornerRecord, ...] = field(default=())


# --------------------------------------------------------------------------- input handling


def _backend_for(shape: Any, backend: Any) -> tuple[Any, Any, Any]:
    """(backend, native shape, rewrap) for the input shape."""
    if backend is not None and not isinstance(backend, str):
        bk = backend
    elif isinstance(backend, str):
        bk = get_backend(backend)
    else:
        # FreeCAD's shapes are types of its Part module; OCP's TopoDS_Shape and cadquery's or
        # build123d's wrappers (``.wrapped``) go to OCP
        bk = get_backend("freecad" if type(shape).__module__ == "Part" else "ocp")
    if bk.name == "ocp" and hasattr(shape, "wrapped"):
        return bk, shape.wrapped, lambda s: _rewrap(type(shape), s)
    return bk, shape, lambda s: s


def _rewrap(cls: type, native: Any) -> Any:
    """The native result wrapped in the caller's class, or in the nearest base class that wraps a bare
    shape (build123d's ``Box`` etc. take dimensions; their base ``Part`` is a compound, so the solid is
    put in one; cadquery's ``Solid`` takes the shape itself)."""
    for klass in cls.__mro__:
        if klass is object:
            break
        for arg in (None, native):  # a compound class first as a compound of the solid, then bare
            try:
                if arg is None:  # a compound class (build123d Part / Compound): the solid in a list
                    solid_cls = getattr(__import__(klass.__module__.split(".")[0]), "Solid", None)
                    if solid_cls is None:
                        continue
                    out = klass([solid_cls(native)])
                else:
                    out = klass(arg)
            except Exception:  # this class does not wrap a bare shape: try its base
                continue
            wrapped = getattr(out, "wrapped", None)
            if wrapped is native:
                return out
            try:
                vol = float(out.volume if not callable(getattr(out, "volume", None)) else out.volume())
            except Exception:
                continue
            if wrapped is not None and vol > 0.0:
                return out
    return native


def _fmt(p: Any) -> str:
    return "(" + ", ".join(f"{float(x):.6g}" for x in p) + ")"


def describe_edge(backend: Any, edge: Any, index: int) -> str:
    """"edge 7, the circle of radius 3 centred at (0, 0, 10) with axis (0, 0, 1)" and the like."""
    info = backend.edge_info(edge)
    if info["kind"] == "line":
        geo = f"the line from {_fmt(info['first'])} to {_fmt(info['last'])}"
    elif info["kind"] == "circle":
        geo = (f"the circle{'' if info['closed'] else ' arc'} of radius {info['radius']:.6g} centred at "
               f"{_fmt(info['center'])} with axis {_fmt(info['axis'])}")
    else:
        geo = f"the curve from {_fmt(info['first'])} to {_fmt(info['last'])} through {_fmt(info['mid'])}"
    return f"edge {index}, {geo}"


def _resolve_edges(bk: Any, shape: Any, edges: Any) -> list[tuple[int, np.ndarray]]:
    """(index in the input's edge list, midpoint) of each requested edge."""
    all_edges = bk.edges(shape)
    if isinstance(edges, dict) or not isinstance(edges, (list, tuple)):
        edges = [edges]
    out: list[tuple[int, np.ndarray]] = []
    for k, spec in enumerate(edges):
        if isinstance(spec, dict):
            if "near" not in spec:
                raise BadInputError(f"edge spec {k}: a dict must have 'near': [x, y, z], got {spec!r}")
            p = np.asarray(spec["near"], dtype=float).reshape(-1)
            if p.shape != (3,) or not np.all(np.isfinite(p)):
                raise BadInputError(f"edge spec {k}: 'near' must be three finite numbers, got {spec['near']!r}")
            idx = int(np.argmin([bk.distance(e, p) for e in all_edges]))
        else:
            matches = [i for i, e in enumerate(all_edges) if _same(bk, e, spec)]
            if not matches:
                raise BadInputError(f"edge spec {k} is not an edge of the solid")
            idx = matches[0]
        if any(idx == i for i, _ in out):
            raise BadInputError(f"edge {idx} is given twice")
        out.append((idx, bk.edge_info(all_edges[idx])["mid"]))
    return out


def _same(bk: Any, a: Any, b: Any) -> bool:
    try:
        return bk.is_same(a, b)
    except Exception:  # not a shape of this backend
        return False


def _radii(radius: Any, n: int) -> list[float]:
    values = list(radius) if isinstance(radius, (list, tuple, np.ndarray)) else [radius] * n
    if len(values) != n:
        raise BadInputError(f"{len(values)} radii for {n} edges")
    out = []
    for r in values:
        if isinstance(r, bool) or not isinstance(r, (int, float, np.floating)) or not math.isfinite(r) or r <= 0:
            raise BadInputError(f"a radius must be a positive finite number, got {r!r}")
        out.append(float(r))
    return out


def _radii_for(radius: Any, specs: Sequence, laws: dict) -> list:
    """:func:`_radii` with the edges carrying a radius law (``laws``) taking None: for them ``radius``
    (one for all, or their entry in a list, which may be None) is not used; ``radius`` may be None
    when every edge has a law."""
    n = len(specs)
    if radius is None or isinstance(radius, (list, tuple, np.ndarray)):
        values = [None] * n if radius is None else list(radius)
        if len(values) != n:
            raise BadInputError(f"{len(values)} radii for {n} edges")
    else:
        values = [radius] * n
    out = []
    for (idx, _), r in zip(specs, values):
        if idx in laws:
            out.append(None)
        elif r is None:
            raise BadInputError(f"edge {idx} has neither a radius nor a radius_law")
        else:
            out.append(_radii([r], 1)[0])
    return out


# --------------------------------------------------------------------------- one edge


def _edge_at(bk: Any, shape: Any, point: np.ndarray) -> Any:
    edges = bk.edges(shape)
    return edges[int(np.argmin([bk.distance(e, point) for e in edges]))]


def _scale_of(bk: Any, shape: Any) -> float:
    lo, hi = bk.bounding_box(shape)
    return max(float(np.linalg.norm(hi - lo)), 1e-9)


def _face_quadrics(bk: Any, faces: Sequence[Any], name: str) -> list:
    out = []
    for f in faces:
        info = bk.face_info(f)
        if info["quadric"] is None:
            raise UnsupportedError(f"{name}: its face is a {info['surface']} surface, not a natural quadric "
                                   "(plane, sphere, cylinder, cone, torus); use fallback='occ' for OCC's fillet")
        out.append(info["quadric"])
    return out


def _sides(bk: Any, shape: Any, faces: Sequence[Any], quadrics: Sequence[Any], mid: np.ndarray,
           scale: float, name: str) -> tuple[bool, tuple[int, int]]:
    """(convex, kernel ball_side) at the edge midpoint (module docstring, step 2)."""
    n = [bk.face_normal(f, mid) for f in faces]
    d = n[0] - n[1]
    if float(np.linalg.norm(d)) < 1e-9:
        raise BadInputError(f"{name}: its faces are tangent there (a smooth edge): there is nothing to blend")
    probe = mid + 1e-3 * min(1.0, scale) * d / np.linalg.norm(d)
    convex = not bk.is_inside(shape, probe)
    sign = -1 if convex else 1
    sides = tuple(sign * (1 if float(q.normal(mid) @ nk) > 0 else -1) for q, nk in zip(quadrics, n))
    return convex, sides  # type: ignore[return-value]


def _pick_face(blend: Any, mid: np.ndarray) -> BlendFace:
    faces = list(blend.faces)
    if len(faces) == 1:
        return faces[0]

    def dist(f: BlendFace) -> float:
        a, b = f.spine.domain
        pts = f.spine.evaluate(np.linspace(a, b, 64))
        return float(np.min(np.linalg.norm(pts - mid, axis=1)))
    return min(faces, key=dist)


def _feasible(bk: Any, faces: Sequence[Any], quadrics: Sequence[Any], r: float, sides: Any, bounds: Any,
              mid: np.ndarray, scale: float) -> bool:
    """The blend of radius r exists and its contacts at the edge midpoint lie inside both faces,
    off their other edges (to OCC's distance precision, 1e-7)."""
    try:
        blend = rolling_ball_blend(quadrics, r, sides, bounds=bounds, near=mid, with_max_radius=False)
    except BlendSplineError:
        return False
    bf = _pick_face(blend, mid)
    for f, c in zip(faces, bf.contacts):
        foot = _nearest_on_curve(c, mid)
        if bk.distance(f, foot) > 1e-11 * scale:
            return False
        # on the face but not on another of its edges: the far boundary is where r stops working
        if any(bk.distance(e, foot) <= 1e-11 * scale for e in bk.edges(f)):
            return False
    return True


def _nearest_on_curve(curve: NurbsCurve, point: np.ndarray, samples: int = 201, passes: int = 8) -> np.ndarray:
    """The point of ``curve`` nearest ``point``: samples over the domain, then zoomed around the best
    (each pass narrows the interval to two sample spacings: resolution ~ (2 / samples)^passes of the
    domain, far below the face of a 1e-6 short edge on a part 1 long)."""
    a, b = curve.domain
    best = None
    for _ in range(passes):
        t = np.linspace(a, b, samples)
        pts = curve.evaluate(t)
        k = int(np.argmin(np.linalg.norm(pts - point, axis=1)))
        best = pts[k]
        h = (b - a) / (samples - 1)
        a, b = max(curve.domain[0], t[k] - h), min(curve.domain[1], t[k] + h)
    return best


def _limit(bk, faces, quadrics, radius, sides, bounds, mid, scale) -> float:
    """The largest feasible radius below ``radius``, by bisection on :func:`_feasible`."""
    lo, hi = 0.0, radius
    for _ in range(60):
        m = 0.5 * (lo + hi)
        if _feasible(bk, faces, quadrics, m, sides, bounds, mid, scale):
            lo = m
        else:
            hi = m
        if hi - lo <= 1e-12 * hi:
            break
    return lo


@dataclass
class _Plan:
    """One edge ready to build: its faces, kernel quadrics, ball sides and exact blend face."""

    index: int
    name: str
    radius: float
    info: dict
    faces: list
    quadrics: list
    convex: bool
    sides: tuple
    bf: BlendFace
    kind: str
    v_range: list = field(default_factory=lambda: [None, None])
    blend_face: Any = None
    chain: tuple = ()                                   # a closed chain the blend replaces (indices)
    chain_edges: list = field(default_factory=list)     # its edges
    certificate: Any = None                             # the kernel's, for pipes and fitted blends
    siblings: list = field(default_factory=list)        # more faces of the same blend (their own plans)
    part_of: Any = None                                 # a sibling's first plan
    law: Any = None                                     # a variable radius: the NurbsCurve law r(s)


def _plan_edge(bk: Any, shape: Any, edge: Any, index: int, name: str, radius: float, tolerance: float,
               scale: float) -> _Plan:
    """The kernel side of one edge: quadrics, ball sides, the exact blend, the radius limit."""
    info = bk.edge_info(edge)
    faces = bk.edge_faces(shape, edge)
    if len(faces) != 2:
        raise UnsupportedError(f"{name}: it bounds {len(faces)} face(s), not two (a seam or free edge)")
    quadrics = _face_quadrics(bk, faces, name)
    mid = info["mid"]
    convex, sides = _sides(bk, shape, faces, quadrics, mid, scale, name)
    lo, hi = bk.bounding_box(shape)
    pad = 0.25 * scale + 2.0 * radius
    bounds = (lo - pad, hi + pad)
    try:
        blend = rolling_ball_blend(quadrics, radius, sides, bounds=bounds, near=mid, tolerance=tolerance,
                                   with_max_radius=False)
    except RadiusTooLargeError as exc:
        raise RadiusTooLargeError(f"{name}: {exc}", limit=exc.limit) from None
    except NoContactError as exc:
        raise NoContactError(f"{name}: {exc}") from None
    bf = _pick_face(blend, mid)
    if bf.analytic is None:
        return _plan_general(bk, shape, index, name, radius, info, faces, quadrics, convex, sides, blend, bf,
                             bounds, tolerance, scale)
    if not _feasible(bk, faces, quadrics, radius, sides, bounds, mid, scale):
        limit = _limit(bk, faces, quadrics, radius, sides, bounds, mid, scale)
        if not limit > 0:
            raise RadiusTooLargeError(
                f"{name}: radius {radius:g} is too large (the blend's contact runs off a face next to the edge), "
                f"and no smaller radius passed the test either (OCC's distances are good to 1e-7, "
                f"Precision::Confusion: a feature this small is below them)", limit=None)
        raise RadiusTooLargeError(
            f"{name}: radius {radius:g} is too large (the blend's contact runs off a face next to the edge); "
            f"the largest feasible radius is {limit:.10g}", limit=limit)
    if bf.analytic is None or not bf.exact:
        raise UnsupportedError(f"{name}: the blend of its faces is not an exact cylinder or torus "
                               f"({bf.kind}); only exact blends are put into solids so far")
    if isinstance(bf.analytic, Cylinder):
        if info["closed"]:
            raise UnsupportedError(f"{name}: a closed edge with a cylinder blend")
        kind = "exact cylinder"
    elif isinstance(bf.analytic, Torus):
        if not bf.closed:
            raise UnsupportedError(f"{name}: an open edge with a torus blend (its end caps are not handled yet)")
        kind = "exact torus"
    else:
        raise UnsupportedError(f"{name}: blend surface {type(bf.analytic).__name__}")
    return _Plan(index, name, radius, info, faces, quadrics, convex, sides, bf, kind)


def _edges_on(bk: Any, face: Any, quadric: Any, scale: float) -> list:
    """The edges of ``face`` whose ends and middle lie on ``quadric`` (to 1e-12 of the model size)."""
    return [e for e in bk.edges(face) if all(
        abs(float(quadric.signed_distance(bk.edge_info(e)[p]))) <= 1e-12 * scale for p in ("first", "mid", "last"))]


def _in(bk: Any, face: Any, faces: Sequence[Any]) -> bool:
    return any(bk.is_same(face, g) for g in faces)


def _corner_planes(bk: Any, plans: Sequence[_Plan], vertex: np.ndarray) -> tuple[list, list, list]:
    """The three input faces at a vertex of three cylinder blends, their planes and ball sides, in
    the order met (the first plan's two faces, then the third)."""
    names = ", ".join(p.name for p in plans)
    planes, sides, faces = [], [], []
    for p in plans:
        if p.kind != "exact cylinder":
            raise UnsupportedError(f"{names} meet at {_fmt(vertex)}: corners of torus blends are not handled yet")
        for f, q, sd in zip(p.faces, p.quadrics, p.sides):
            if not _in(bk, f, faces):
                faces.append(f)
                planes.append(q)
                sides.append(sd)
    if len(faces) != 3 or not all(isinstance(q, Plane) for q in planes):
        raise UnsupportedError(f"{names} meet at {_fmt(vertex)}: the corner is not one of three planes")
    return faces, planes, sides


def _octant(c: np.ndarray, r: float, feet: Sequence[np.ndarray]) -> Sphere | None:
    """The sphere (centre c, radius r) framed so that u, v in [0, pi/2] is the octant whose corners
    are the three contact points ``feet``, or None when their directions are not orthogonal."""
    x, y, z = ((np.asarray(f, dtype=float) - c) / r for f in feet)
    if max(abs(float(x @ y)), abs(float(y @ z)), abs(float(x @ z))) > 1e-12:
        return None
    if float(np.cross(x, y) @ z) < 0:
        x, y = y, x
    return Sphere.from_frame(Frame.from_axes(c, x, y, z), r)


def _corner(bk: Any, plans: Sequence[_Plan], vertex: np.ndarray, scale: float) -> tuple:
    """The sphere corner where three cylinder blends of equal radius meet at a vertex of three
    mutually perpendicular planes: (ball centre, radius, the octant's Sphere, the three planes)."""
    names = ", ".join(p.name for p in plans)
    _, planes, sides = _corner_planes(bk, plans, vertex)
    r = plans[0].radius
    c = corner_point(planes, sides, r)
    sphere = _octant(c, r, [np.asarray(q.closest_point(c)[0], dtype=float) for q in planes])
    if sphere is None:
        raise UnsupportedError(f"{names} meet at {_fmt(vertex)}: only corners of mutually perpendicular "
                               "planes are handled so far")
    return c, r, sphere, planes


@dataclass
class _VertexCorner:
    """A corner at a vertex of three blended edges (``plans``, the group's order): per edge a point
    of its spine where its blend ends (``cuts``) and how far the corner reaches along the edge from
    the vertex (``reach``); ``sphere`` the octant of an equal-radius corner, or ``blend`` the kernel's
    CornerBlend on the three input faces ``faces`` (its quadric order)."""

    plans: list
    vertex: np.ndarray
    cuts: list
    reach: list
    sphere: Any = None
    blend: Any = None
    faces: list = field(default_factory=list)

    @property
    def rational(self) -> bool:
        """A corner with a face that is only a rational patch (the transitions of a spherical corner,
        the torus corner of a spindle torus, major radius r3 - r < r): it and its edges' blends are
        built as rational NURBS (see :func:`_rational_plans`)."""
        return self.blend is not None and (self.blend.method == "spherical" or any(
            f.analytic is None for f in self.blend.corner_faces))


def _vertex_corner(bk: Any, plans: Sequence[_Plan], vertex: np.ndarray, scale: float,
                   setback: float | None) -> _VertexCorner:
    """The corner where three cylinder blends meet at a vertex of three planes: the exact sphere
    octant of :func:`_corner` for equal radii (no setback), else :func:`_kernel_corner`."""
    radii = [p.radius for p in plans]
    if setback is None and max(radii) - min(radii) <= 1e-12 * max(radii):
        c, r, sphere, _ = _corner(bk, plans, vertex, scale)
        return _VertexCorner(list(plans), vertex, [c] * 3, [r] * 3, sphere=sphere)
    return _kernel_corner(bk, plans, vertex, scale, setback)


def _kernel_corner(bk: Any, plans: Sequence[_Plan], vertex: np.ndarray, scale: float,
                   setback: float | None) -> _VertexCorner:
    """A corner of three cylinder blends with unequal radii (or a setback) at a vertex of three
    planes, from :func:`kernel.corner.corner_blend`: the torus corner for two equal radii on edges
    whose shared face is perpendicular to the other two, else the spherical corner (vertex ball and
    transitions).  Each plan's blend ends where the kernel's trimmed edge blend ends (the end section
    of an exact cylinder on its cut side).  ``reach``: the largest distance along each edge from the
    vertex of the corner faces' points and of the cut."""
    names = ", ".join(p.name for p in plans)
    faces, planes, sides = _corner_planes(bk, plans, vertex)
    normals = [q.frame.z_dir for q in planes]
    if max(abs(float(normals[i] @ normals[j])) for i, j in ((0, 1), (1, 2), (0, 2))) > 1e-12:
        what = "a setback" if setback is not None else "unequal radii"
        raise UnsupportedError(f"{names} meet at {_fmt(vertex)} with {what}: only corners of mutually "
                               "perpendicular planes are handled so far")
    # kernel edge k lies between planes k and k + 1 (mod 3)
    order = []
    for p in plans:
        i, j = sorted(next(m for m, f in enumerate(faces) if bk.is_same(f, g)) for g in p.faces)
        order.append({(0, 1): 0, (1, 2): 1, (0, 2): 2}[(i, j)])
    radii = [0.0] * 3
    for p, k in zip(plans, order):
        radii[k] = p.radius
    try:
        cb = corner_blend(planes, radii, sides, setback=setback)
    except BlendSplineError as exc:
        # the kernel numbers the corner's edges 0, 1, 2: name them as the solid does
        local = {k: p.name for p, k in zip(plans, order)}
        why = re.sub(r"\bedge ([0-2])\b", lambda m: local[int(m.group(1))], str(exc))
        raise type(exc)(f"{names} meet at {_fmt(vertex)}: {why}", limit=exc.limit) from None
    cuts, reach = _cuts_and_reach(cb, [(p, k) for p, k in zip(plans, order)], vertex)
    return _VertexCorner(list(plans), vertex, cuts, reach, blend=cb, faces=faces)


_APEX_MAX = 6   # the most blended edges at one vertex handled (the kernel's N-sided corners are tested to 6)


def _apex_faces(bk: Any, shape: Any, plans: Sequence[_Plan], vertex: np.ndarray, scale: float) -> tuple[list, list]:
    """(faces, plans) at a vertex of N > 3 blended edges in order around it: face k and face k + 1
    (mod N) are the two faces of plan k.  The faces are the cycle the N edges make (each face the
    face of exactly two of them) and must be every face of the solid at the vertex."""
    names = ", ".join(p.name for p in plans)
    faces: list = []
    for p in plans:
        for f in p.faces:
            if not _in(bk, f, faces):
                faces.append(f)
    at_vertex = [f for f in bk.faces(shape) if bk.distance(f, vertex) <= 1e-9 * scale]
    uses = [sum(_in(bk, f, p.faces) for p in plans) for f in faces]
    if len(faces) != len(plans) or len(at_vertex) != len(plans) or any(u != 2 for u in uses):
        raise UnsupportedError(f"{names} meet at {_fmt(vertex)}: a vertex of {len(plans)} blended edges is handled "
                               f"only where they bound {len(plans)} faces in a cycle around it, and no other face "
                               f"meets it ({len(faces)} faces of the edges, {len(at_vertex)} at the vertex)")
    order_f, order_p = [plans[0].faces[0]], []
    left = list(plans)
    while left:
        cur = order_f[-1]
        p = next((q for q in left if _in(bk, cur, q.faces)), None)
        if p is None:
            raise UnsupportedError(f"{names} meet at {_fmt(vertex)}: their faces do not go round the vertex in one "
                                   "cycle")
        left.remove(p)
        order_p.append(p)
        order_f.append(p.faces[1] if bk.is_same(p.faces[0], cur) else p.faces[0])
    if not bk.is_same(order_f[-1], order_f[0]):
        raise UnsupportedError(f"{names} meet at {_fmt(vertex)}: their faces do not close a cycle around the vertex")
    return order_f[:-1], order_p


def _apex_corner(bk: Any, shape: Any, plans: Sequence[_Plan], vertex: np.ndarray, scale: float,
                 setback: float | None) -> _VertexCorner:
    """The corner where N = 4 .. 6 convex cylinder blends of equal radius meet at a vertex of N planes
    (a pyramid's apex), from :func:`kernel.corner.corner_blend` on the planes in order around the
    vertex (:func:`_apex_faces`; kernel edge k between planes k and k + 1): where one ball of the
    radius touches all N planes, the corner is its spherical N-gon, a fan of N exact rational
    triangles about the ball's point in the mean contact direction (each with its edge there
    collapsed); each blend ends at the ball's characteristic arc (the kernel's trimmed cylinder).
    The triangles meet the planes only at the contact points, so the planes are split along the
    blends' contact lines alone; the triangles are rational patches, so the blends are built as
    exact rational NURBS (:func:`_rational_plans`).  UnsupportedError (naming the edges) for unequal
    radii, a setback, concave or mixed edges, faces other than planes, and where no single ball
    touches all N planes (the kernel's)."""
    names = ", ".join(p.name for p in plans)
    where = f"{names} meet at {_fmt(vertex)}"
    if any(p.kind != "exact cylinder" for p in plans):
        raise UnsupportedError(f"{where}: corners of {len(plans)} blends other than cylinders (curved faces) are "
                               "not handled yet")
    radii = [p.radius for p in plans]
    if max(radii) - min(radii) > 1e-12 * max(radii):
        raise UnsupportedError(f"{where} with unequal radii ({', '.join(f'{r:g}' for r in radii)}): at a vertex of "
                               f"{len(plans)} blended edges only equal radii (one ball touching every face) are "
                               "handled so far")
    if setback is not None:
        raise UnsupportedError(f"{where}: a setback at a vertex of {len(plans)} blended edges is not handled yet")
    if not all(p.convex for p in plans):
        raise UnsupportedError(f"{where}: at a vertex of {len(plans)} blended edges only convex edges are handled "
                               "so far")
    faces, order = _apex_faces(bk, shape, plans, vertex, scale)
    planes, sides = [], []
    for f in faces:
        p = next(q for q in order if _in(bk, f, q.faces))
        i = 0 if bk.is_same(p.faces[0], f) else 1
        planes.append(p.quadrics[i])
        sides.append(p.sides[i])
    if not all(isinstance(q, Plane) for q in planes):
        raise UnsupportedError(f"{where}: the corner is not one of {len(plans)} planes (curved faces are not "
                               "handled yet)")
    try:
        cb = corner_blend(planes, radii, sides)
    except BlendSplineError as exc:
        local = {k: p.name for k, p in enumerate(order)}
        why = re.sub(r"\bedge ([0-9])\b", lambda m: local.get(int(m.group(1)), m.group(0)), str(exc))
        raise type(exc)(f"{where}: {why}", limit=exc.limit) from None
    if cb.method != "sphere":
        raise UnsupportedError(f"{where}: the kernel built a {cb.method} corner, only the sphere corner is handled "
                               f"at a vertex of {len(plans)} blended edges")
    cuts, reach = _cuts_and_reach(cb, [(p, k) for k, p in enumerate(order)], vertex)
    return _VertexCorner(list(order), vertex, cuts, reach, blend=cb, faces=faces)


def _cuts_and_reach(cb: Any, plan_edges: Sequence[tuple], vertex: np.ndarray) -> tuple[list, list]:
    """Per (plan, kernel edge index): the point of its spine where the kernel's trimmed edge blend ends (the
    cut), and how far the corner reaches along the edge from the vertex (the farther of the cut and the
    corner faces' points, sampled 17 x 17)."""
    corner_pts = np.concatenate([f.surface.evaluate(*np.meshgrid(np.linspace(*f.surface.domain[0], 17),
                                                                 np.linspace(*f.surface.domain[1], 17),
                                                                 indexing="ij")).reshape(-1, 3)
                                 for f in cb.corner_faces])
    cuts, reach = [], []
    for p, k in plan_edges:
        ef = cb.edge_faces[k]
        side = next(b.side for b in cb.boundaries if b.face == k and b.target[0] == "face")
        cyl = ef.analytic
        (_, _), (v0, v1) = ef.analytic_range
        cut = cyl.frame.origin + (v0 if side == "v0" else v1) * cyl.frame.z_dir
        cuts.append(cut)
        e = p.info["mid"] - vertex
        e = e / np.linalg.norm(e)
        reach.append(max(float(np.max((corner_pts - vertex) @ e)), float((cut - vertex) @ e)))
    return cuts, reach


def _rational_plans(corners: Sequence[_VertexCorner]) -> set:
    """Indices of the plans whose blends are built as exact rational NURBS, not as OCC cylinders.

    A transition's sides on its edge blend and on the vertex ball are rational quadratic arcs; an
    OCC cylinder or sphere runs its circles by angle, and no pcurve maps one parametrisation onto the
    other exactly, so sewing them left edge tolerances growing with the model (3e-7 at radius 3,
    3e-6 at radius 30).  Rational faces on both sides, every circle the symmetric rational arc of
    :func:`kernel.quadrics.circle_arc_nurbs`, share parametrisations (up to a linear change), and the
    edges stay at the faces' tolerance.  So the blends at a spherical corner (or a spindle torus)
    are rational, and so is everything joined to them through corners (a corner's faces are rational
    when one of its blends is)."""
    rational: set = set()
    for vc in corners:
        if vc.rational:
            rational.update(p.index for p in vc.plans)
    grown = True
    while grown:
        grown = False
        for vc in corners:
            ids = {p.index for p in vc.plans}
            if ids & rational and not ids <= rational:
                rational |= ids
                grown = True
    return rational


def _rational_blend_face(bk: Any, p: _Plan, u_range: tuple, v_range: tuple, mitres: Sequence) -> Any:
    """The blend of ``p`` as the exact rational NURBS of its analytic surface over the ranges
    (:func:`_rational_plans`); a mitre would cut it along an intersection curve OCC approximates."""
    if any(q is p for q, _ in mitres):
        raise UnsupportedError(f"{p.name}: a mitre on a blend that also ends at a spherical corner is not "
                               "handled yet")
    return bk.face_from_surface(p.bf.analytic.to_nurbs(u_range, v_range))


def _symmetric_v(surface: NurbsSurface) -> NurbsSurface:
    """A transition reparametrised in v (Moebius, weights of pole column j times rho^j) so that its
    end sections u = u0, u1 are the symmetric rational arcs (end weights equal), as on the cylinder
    and sphere it meets; unchanged when the two ends need different rho (faces not orthogonal)."""
    w = surface.weights
    if surface.degree[1] != 2 or w is None or w.shape[1] != 3:
        return surface
    q0, q1 = w[0, 0] / w[0, 2], w[-1, 0] / w[-1, 2]
    if abs(q0 - q1) > 1e-12 * q0:
        return surface
    rho = math.sqrt(q0)
    return NurbsSurface(surface.degree, surface.knots_u, surface.mults_u, surface.knots_v, surface.mults_v,
                        surface.poles, w * np.array([1.0, rho, rho * rho]))


def _side_points(surface: Any, side: str) -> np.ndarray:
    """Start, middle and end of a side ("u0", "u1", "v0", "v1") of a kernel NURBS patch."""
    (a, b), (c, d) = surface.domain
    t = np.array([0.0, 0.5, 1.0])
    if side[0] == "u":
        return surface.evaluate(np.full(3, a if side == "u0" else b), c + (d - c) * t)
    return surface.evaluate(a + (b - a) * t, np.full(3, c if side == "v0" else d))


def _corner_faces(bk: Any, vc: _VertexCorner, rational: bool, scale: float) -> tuple[list, list]:
    """(native corner faces, tools) of a corner; tools are (input face, edge of a corner face lying
    on it): the input face is split along the corner faces' own edges.  Analytic faces (OCC sphere,
    torus) unless ``rational``; then the sphere octant and torus as exact rational NURBS
    (:meth:`to_nurbs`), the transitions symmetric in v (:func:`_symmetric_v`), and a sphere triangle
    that is no octant as the kernel's patch."""
    def native(surface: Any) -> Any:
        return bk.face_from_surface(surface)

    if vc.blend is None:
        s = vc.sphere
        half = (0.0, 0.5 * math.pi)
        if rational:
            return [native(s.to_nurbs(half, half))], []
        return [bk.face_on_range(bk.quadric_to_native(s), 0.0, 0.5 * math.pi, 0.0, 0.5 * math.pi)], []
    cb = vc.blend
    out = []
    for cf in cb.corner_faces:
        if cf.analytic is not None and cf.analytic_range is not None:
            (u0, u1), (v0, v1) = cf.analytic_range
            out.append(native(cf.analytic.to_nurbs((u0, u1), (v0, v1))) if rational else
                       bk.face_on_range(bk.quadric_to_native(cf.analytic), u0, u1, v0, v1))
        elif cf.kind == "sphere":
            c, r = cb.vertex_ball
            s = cf.surface
            (a, b), (cc, d) = s.domain
            octant = _octant(c, r, s.evaluate(np.array([a, b, a]), np.array([cc, cc, d])))
            out.append(native(s) if octant is None else
                       native(octant.to_nurbs((0.0, 0.5 * math.pi), (0.0, 0.5 * math.pi))) if rational else
                       bk.face_on_range(bk.quadric_to_native(octant), 0.0, 0.5 * math.pi, 0.0, 0.5 * math.pi))
        elif cf.kind == "transition":
            out.append(native(_symmetric_v(cf.surface)))
        else:
            out.append(native(cf.surface))
    names = ", ".join(p.name for p in vc.plans)
    tools = []
    n_edges = len(cb.edge_faces)
    for b in cb.boundaries:
        if b.face < n_edges or b.target[0] != "quadric":
            continue
        pts = _side_points(cb.faces[b.face].surface, b.side)
        face = out[b.face - n_edges]
        on = [e for e in bk.edges(face) if all(bk.distance(e, x) <= 1e-9 * scale for x in pts)]
        if len(on) != 1:
            raise UnsupportedError(f"{names} meet at {_fmt(vc.vertex)}: the {cb.faces[b.face].kind} corner face's "
                                   f"side on a plane was not found ({len(on)} edges)")
        tools.append((vc.faces[b.target[1]], on[0]))
    return out, tools


def _check_reach(plans: Sequence[_Plan], reach: dict) -> None:
    """RadiusTooLargeError when the corners at the two ends of an edge reach further along it than
    its length (their blends and transitions would cross).  A corner of planes scales with its
    radii about its vertex (every length of its construction is a radius or a multiple of one), so
    all radii times ``length / (reach_first + reach_last)`` fit exactly; the limit is that factor
    (less 1e-6: the blends must not meet in a point) times the edge's radius."""
    bad = []
    for p in plans:
        ends = [reach.get((p.index, k), 0.0) for k in (0, 1)]
        length = float(p.info["length"])
        if sum(ends) >= length * (1.0 - 1e-9):
            bad.append((length / sum(ends) * (1.0 - 1e-6), p, ends, length))
    if bad:
        bad.sort(key=lambda x: x[0])
        msg = "; ".join(f"{p.name}: the corners at its ends reach {ends[0]:.6g} and {ends[1]:.6g} along it, "
                        f"together more than its length {length:.6g}; the largest radius that fits is "
                        f"{factor * p.radius:.10g} (all radii scaled by {factor:.6g})"
                        for factor, p, ends, length in bad)
        raise RadiusTooLargeError(msg, limit=bad[0][0] * bad[0][1].radius)


def _mitre(bk: Any, shape: Any, plans: Sequence[_Plan], vertex: np.ndarray, scale: float) -> Plane:
    """The plane where two cylinder blends of equal radius meet at a vertex of three planes, the
    two edges sharing face F: the bisector ``s1 d1 = s2 d2`` of the other two faces P1, P2 (d the
    signed distances, s the ball sides), through the vertex and the ball centre at distance r from
    all three.  Reflection in it swaps P1 and P2 and, when F is perpendicular to it, keeps F, so it
    swaps the two cylinders: their intersection is the ellipse they share in this plane."""
    names = ", ".join(p.name for p in plans)
    a, b = plans
    if a.kind != "exact cylinder" or b.kind != "exact cylinder":
        raise UnsupportedError(f"{names} meet at {_fmt(vertex)}: only two cylinder blends meet in a mitre so far")
    if abs(a.radius - b.radius) > 1e-12 * max(a.radius, b.radius):
        raise UnsupportedError(f"{names} meet at {_fmt(vertex)} with unequal radii: only equal radii meet in a "
                               "mitre so far")
    shared = [(i, j) for i in range(2) for j in range(2) if bk.is_same(a.faces[i], b.faces[j])]
    at_vertex = [f for f in bk.faces(shape) if bk.distance(f, vertex) <= 1e-9 * scale]
    if len(shared) != 1 or len(at_vertex) != 3:
        raise UnsupportedError(f"{names} meet at {_fmt(vertex)}: a mitre needs a vertex of three faces, the two "
                               "edges sharing one")
    i, j = shared[0]
    f_q = a.quadrics[i]
    p1, s1 = a.quadrics[1 - i], a.sides[1 - i]
    p2, s2 = b.quadrics[1 - j], b.sides[1 - j]
    if not all(isinstance(q, Plane) for q in (f_q, p1, p2)):
        raise UnsupportedError(f"{names} meet at {_fmt(vertex)}: a mitre needs three planes there")
    n = s1 * p1.frame.z_dir - s2 * p2.frame.z_dir
    if float(np.linalg.norm(n)) < 1e-9 or abs(float(f_q.frame.z_dir @ n)) > 1e-12 * float(np.linalg.norm(n)):
        raise UnsupportedError(f"{names} meet at {_fmt(vertex)}: their shared face is not perpendicular to the "
                               "bisector of the other two (the cylinders do not meet in a plane curve)")
    return Plane(vertex, n / np.linalg.norm(n))


def _plane_face(bk: Any, plane: Plane, half: float) -> Any:
    """A square face of the plane, of side 2 ``half``, centred on its origin."""
    return bk.face_on_range(bk.quadric_to_native(plane), -half, half, -half, half)


def _end_section(bk: Any, arc: Any, vertex: np.ndarray, name: str) -> Any:
    """The planar face between a concave fillet's end arc and the edge's vertex: the arc and the
    two segments from its ends to the vertex (along the edges of the end face)."""
    info = bk.edge_info(arc)
    a, b = info["first"], info["last"]
    segs = [bk.edge_from_curve(NurbsCurve(1, [0.0, 1.0], [2, 2], [p, q], None)) for p, q in ((b, vertex), (vertex, a))]
    try:
        return bk.planar_face_from_edges([arc] + segs)
    except BadInputError as exc:
        raise UnsupportedError(f"{name}: the fillet's end section at {_fmt(vertex)}: {exc}") from None


def _check_setback(setback: Any) -> Any:
    """``setback``: None, one positive length for every corner, or a list of ``{"near": [x, y, z],
    "setback": s}`` (the corner nearest each point gets its s, the others the kernel's default)."""
    def length(x: Any, what: str) -> float:
        if isinstance(x, bool) or not isinstance(x, (int, float, np.floating)) or not math.isfinite(x) or x <= 0:
            raise BadInputError(f"{what} must be a positive finite length, got {x!r}")
        return float(x)

    if setback is None:
        return None
    if isinstance(setback, (list, tuple)):
        specs = []
        for k, spec in enumerate(setback):
            if not isinstance(spec, dict) or set(spec) != {"near", "setback"}:
                raise BadInputError(f"setback spec {k} must be {{'near': [x, y, z], 'setback': s}}, got {spec!r}")
            p = np.asarray(spec["near"], dtype=float).reshape(-1)
            if p.shape != (3,) or not np.all(np.isfinite(p)):
                raise BadInputError(f"setback spec {k}: 'near' must be three finite numbers, got {spec['near']!r}")
            specs.append((p, length(spec["setback"], f"setback spec {k}: 'setback'")))
        return specs
    return length(setback, "setback (None, a length, or a list of {'near', 'setback'})")


SETBACK_NEAR = 0.05
"""A per-corner setback's point must lie within this fraction of the model size of its corner."""


def _setbacks_at(vertices: Sequence[np.ndarray], setback: Any, scale: float):
    """``vertex -> setback or None`` for the corners at ``vertices`` (:func:`_check_setback`'s forms)."""
    if not isinstance(setback, list):
        return lambda vertex: setback
    if setback and not vertices:
        raise BadInputError("setbacks were given per corner, but no three blended edges meet at a vertex")
    chosen: dict[int, float] = {}
    for k, (p, s) in enumerate(setback):
        dist = [float(np.linalg.norm(v - p)) for v in vertices]
        j = int(np.argmin(dist))
        if dist[j] > SETBACK_NEAR * scale:
            raise BadInputError(f"setback spec {k}: no corner of three blended edges near {_fmt(p)} (the nearest is "
                                f"{_fmt(vertices[j])}, {dist[j]:.6g} away; corners: "
                                f"{', '.join(_fmt(v) for v in vertices)})")
        if j in chosen:
            raise BadInputError(f"setback specs name the corner at {_fmt(vertices[j])} twice")
        chosen[j] = s

    def at(vertex: np.ndarray) -> float | None:
        for j, s in chosen.items():
            if np.linalg.norm(vertices[j] - vertex) <= 1e-9 * scale:
                return s
        return None
    return at


def _keep_gap(plans: Sequence[_Plan], scale: float) -> float:
    """How far a piece of a split face must stay from the cut-away points (edge midpoints, vertices) to
    be kept: 1e-3 r, but at most a quarter of how deep a blend between two planes cuts at the vertex,
    r (1 / cos a - 1) with 2a the angle between the planes' normals (near-tangent planes: a cylinder
    blend of 175 degree faces cuts only 1e-3 r deep), and at least 1e-9 of the model size."""
    gaps = []
    for p in plans:
        g = 1e-3 * p.radius
        if len(p.quadrics) == 2 and all(isinstance(q, Plane) for q in p.quadrics):
            c = min(1.0, abs(float(p.quadrics[0].frame.z_dir @ p.quadrics[1].frame.z_dir)))
            a = 0.5 * math.acos(c)
            g = min(g, 0.25 * p.radius * (1.0 / math.cos(a) - 1.0))
        gaps.append(g)
    return max(min(gaps), 1e-9 * scale)


def _build(bk: Any, shape: Any, plans: Sequence[_Plan], scale: float, setback: Any = None,
           corners_out: list | None = None) -> Any:
    """The new solid: blend faces, corner faces, the split adjacent faces and end caps, sewn; the
    corners built are appended to ``corners_out``."""
    tol_pt = 1e-9 * scale
    # the ends of the open edges, grouped by vertex
    ends: list[tuple[np.ndarray, list]] = []
    for p in plans:
        if p.info["closed"]:
            continue
        for k, end in enumerate(("first", "last")):
            pt = p.info[end]
            for vertex, group in ends:
                if np.linalg.norm(vertex - pt) <= tol_pt:
                    group.append((p, k))
                    break
            else:
                ends.append((pt, [(p, k)]))
    setback_of = _setbacks_at([v for v, g in ends if len(g) >= 3], setback, scale)
    caps: list[tuple[Any, _Plan, Any, np.ndarray]] = []   # (cap face, plan, cap plane, vertex)
    corners: list[Any] = []
    mitres: list[tuple[_Plan, Plane]] = []
    vertex_corners: list[_VertexCorner] = []
    reach: dict = {}                                  # (plan index, end) -> how far a corner reaches along it
    markers: list[np.ndarray] = [p.info["mid"] for p in plans]   # points of the material cut away
    for vertex, group in ends:
        markers.append(vertex)
        varying = [p.name for p, _ in group if p.law is not None]
        if varying and len(group) > 1:
            raise UnsupportedError(f"{varying[0]}: its variable radius meets other blended edges at {_fmt(vertex)} "
                                   f"({', '.join(p.name for p, _ in group if p.name != varying[0])}); corners of "
                                   "variable-radius blends are not handled yet")
        if len(group) == 1:
            p, k = group[0]
            cyl = p.bf.analytic
            axis = cyl.frame.z_dir if p.law is None else (p.info["last"] - p.info["first"]) / p.info["length"]
            cap = [f for f in bk.faces(shape) if not _in(bk, f, p.faces) and bk.distance(f, vertex) <= tol_pt]
            if len(cap) != 1:
                raise UnsupportedError(f"{p.name}: {len(cap)} faces meet it at its end {_fmt(vertex)} (one expected)")
            cq = bk.face_info(cap[0])["quadric"]
            if not isinstance(cq, Plane) or abs(abs(float(cq.frame.z_dir @ axis)) - 1.0) > 1e-12:
                raise UnsupportedError(f"{p.name}: the face at its end {_fmt(vertex)} is not a plane across the "
                                       "edge; only such end caps are handled so far")
            if p.law is None:
                p.v_range[k] = float((cq.frame.origin - cyl.frame.origin) @ cq.frame.z_dir) / float(
                    cyl.frame.z_dir @ cq.frame.z_dir)
            caps.append((cap[0], p, cq, vertex))
        elif 3 <= len(group) <= _APEX_MAX:
            members = [p for p, _ in group]
            vc = (_vertex_corner(bk, members, vertex, scale, setback_of(vertex)) if len(group) == 3 else
                  _apex_corner(bk, shape, members, vertex, scale, setback_of(vertex)))
            if corners_out is not None:
                corners_out.append(vc)
            for p, c, far in zip(vc.plans, vc.cuts, vc.reach):
                k = next(kk for q, kk in group if q is p)
                cyl = p.bf.analytic
                rel = c - cyl.frame.origin
                t = float(rel @ cyl.frame.z_dir)
                if float(np.linalg.norm(rel - t * cyl.frame.z_dir)) > tol_pt:
                    raise UnsupportedError(f"{p.name}: the corner ball at {_fmt(vertex)} is not on its spine")
                p.v_range[k] = t
                reach[(p.index, k)] = far
            vertex_corners.append(vc)
        elif len(group) == 2:
            plane = _mitre(bk, shape, [p for p, _ in group], vertex, scale)
            for p, k in group:
                cyl = p.bf.analytic
                z, n = cyl.frame.z_dir, plane.frame.z_dir
                t = float((plane.frame.origin - cyl.frame.origin) @ n) / float(z @ n)   # the spine meets the mitre
                toward = 1.0 if float((vertex - p.info["mid"]) @ z) > 0 else -1.0
                # run past the mitre plane across the whole section, then cut there
                p.v_range[k] = t + toward * 4.0 * p.radius / abs(float(z @ n))
                mitres.append((p, plane))
        else:
            raise UnsupportedError(f"{', '.join(p.name for p, _ in group)} meet at {_fmt(vertex)}: "
                                   f"{len(group)} blended edges at a vertex (at most {_APEX_MAX} are handled so far)")
    _check_reach(plans, reach)
    rational = _rational_plans(vertex_corners)
    corner_tools: list[tuple[Any, Any]] = []          # (input face, corner face edge on it)
    for vc in vertex_corners:
        vc_faces, vc_tools = _corner_faces(bk, vc, bool(rational & {p.index for p in vc.plans}), scale)
        corners += vc_faces
        corner_tools += vc_tools
    for p in plans:
        if p.bf.analytic is None:
            p.blend_face = _general_blend_face(bk, p, scale)
            continue
        (u0, u1), (v0, v1) = p.bf.analytic_range
        if p.kind == "exact cylinder":
            v0, v1 = sorted(p.v_range)
        p.blend_face = bk.face_on_range(bk.quadric_to_native(p.bf.analytic), u0, u1, v0, v1)
        if p.index in rational:
            p.blend_face = _rational_blend_face(bk, p, (u0, u1), (v0, v1), mitres)
        cuts = [plane for q, plane in mitres if q is p]
        if cuts:
            tools = [_plane_face(bk, plane, p.radius * 8.0 + 1e-3 * scale) for plane in cuts]
            pieces = bk.split_face(p.blend_face, tools)
            if len(pieces) != len(cuts) + 1:
                raise UnsupportedError(f"{p.name}: cutting its blend at the mitre gave {len(pieces)} pieces")
            p.blend_face = min(pieces, key=lambda f: bk.distance(f, p.info["mid"]))
    gap = _keep_gap(plans, scale)
    out = []
    for face in bk.faces(shape):
        # split along the blend faces' own boundary edges (module docstring, step 4)
        tools, users = [], []
        for p in plans:
            for f, q in zip(p.faces, p.quadrics):
                if bk.is_same(face, f):
                    users.append(p.name)
                    on = _contact_edges(bk, p, face, q, scale)
                    if len(on) != 1:
                        raise UnsupportedError(f"{p.name}: the blend's contact on its {q.kind} face was not found")
                    tools += on
        for f, e in corner_tools:
            if bk.is_same(face, f):
                tools.append(e)
        grow = []
        for cap, p, cq, vertex in caps:
            if bk.is_same(face, cap):
                users.append(p.name)
                on = _edges_on(bk, p.blend_face, cq, scale)
                if len(on) != 1:
                    raise UnsupportedError(f"{p.name}: the blend's end arc at {_fmt(vertex)} was not found")
                if p.convex:
                    tools += on
                else:   # a concave end: the cap grows by the fillet's end section (arc, then back to the vertex)
                    grow.append(_end_section(bk, on[0], vertex, p.name))
        if grow:
            if tools:
                raise UnsupportedError(f"{', '.join(users)}: a face both cut and grown by blends is not handled yet")
            merged = bk.merge_faces([face] + grow)
            if len(merged) != 1:
                raise UnsupportedError(f"{', '.join(users)}: the end face and the fillet's end section did not merge "
                                       f"into one face ({len(merged)} faces)")
            out += merged
            continue
        if not tools:
            out.append(face)
            continue
        pieces = bk.split_face(face, tools)
        keep = [f for f in pieces if all(bk.distance(f, m) > gap for m in markers)
                and not _on_chain(bk, f, plans, scale)]
        if len(pieces) < 2 or not keep:
            raise UnsupportedError(f"{', '.join(users)}: splitting a face along the blend boundaries gave "
                                   f"{len(pieces)} pieces, {len(keep)} away from the blended edges")
        out += keep
    faces = out + [p.blend_face for p in plans] + corners
    try:
        return bk.sew(faces, _SEW_TOLERANCE)
    except BadInputError as exc:
        raise UnsupportedError(f"{', '.join(p.name for p in plans)}: the blended faces do not make a closed "
                               f"solid ({exc})") from None


def _check(bk: Any, solid: Any, what: str) -> tuple[float, float]:
    """Raise unless the result is one valid closed solid with small edge tolerances; (volume, tolerance)."""
    if not bk.is_valid(solid):
        raise UnsupportedError(f"{what}: the result is not a valid solid (BRepCheck_Analyzer); not returned")
    if bk.solid_count(solid) != 1:
        raise UnsupportedError(f"{what}: the result has {bk.solid_count(solid)} solids, not one")
    free = bk.free_edges(solid)
    if free:
        raise UnsupportedError(f"{what}: the result's shell is open ({free} free edges)")
    if bk.self_intersects(solid):
        raise UnsupportedError(f"{what}: faces of the result intersect one another (OCC's self-interference "
                               "check); not returned")
    tol = bk.max_tolerance(solid)
    if tol > EDGE_TOLERANCE:
        raise UnsupportedError(f"{what}: an edge tolerance of the result is {tol:.3g} > {EDGE_TOLERANCE:g}")
    vol = bk.volume(solid)
    if not vol > 0:
        raise UnsupportedError(f"{what}: the result has volume {vol:.6g}")
    return vol, tol


# --------------------------------------------------------------------------- exact pipes and fitted blends


_PCURVE_LIMIT = 0.25 * EDGE_TOLERANCE   # a kernel pcurve further than this from its contact is refused


def _closed_chain(bk: Any, shape: Any, index: int, faces: Sequence[Any], scale: float) -> list[int] | None:
    """The indices (in ``bk.edges(shape)``) of the connected chain of edges shared by ``faces``
    through edge ``index`` (their ends matched to 1e-9 of the model size), when it is closed (every
    end met twice: one closed edge, or a closed curve cut at seams into several edges); else None."""
    all_edges = bk.edges(shape)
    own = [bk.edges(f) for f in faces]
    shared = [i for i, e in enumerate(all_edges) if all(any(bk.is_same(e, g) for g in es) for es in own)]
    ends = {i: (bk.edge_info(all_edges[i])["first"], bk.edge_info(all_edges[i])["last"]) for i in shared}
    tol = 1e-9 * scale
    chain, todo = [index], [index]
    while todo:
        i = todo.pop()
        for j in shared:
            if j not in chain and any(np.linalg.norm(a - b) <= tol for a in ends[i] for b in ends[j]):
                chain.append(j)
                todo.append(j)
    points = [p for i in chain for p in ends[i]]
    for p in points:
        if sum(float(np.linalg.norm(p - q)) <= tol for q in points) % 2:
            return None
    return sorted(chain)


def _contact_gap(curve: NurbsCurve, quadric: Any, samples: int = 257) -> float:
    """The largest distance of ``curve`` from ``quadric`` at ``samples`` parameters (the analytic
    signed distance of the kernel quadric)."""
    a, b = curve.domain
    return float(np.max(np.abs(quadric.signed_distance(curve.evaluate(np.linspace(a, b, samples))))))


def _contacts_on_faces(bk: Any, faces: Sequence[Any], quadrics: Sequence[Any], contacts: Sequence[Any],
                       scale: float, samples: int = 48) -> bool:
    """Whether the contact curves lie on their BRep faces (not beyond a boundary of the trimmed face) at
    ``samples`` points, to four times their measured gap from the quadrics (at least 1e-9 of the model
    size)."""
    for face, q, c in zip(faces, quadrics, contacts):
        tol = max(1e-9 * scale, 4.0 * _contact_gap(c, q))
        if any(bk.distance(face, p) > tol for p in c.evaluate(np.linspace(*c.domain, samples, endpoint=False))):
            return False
    return True


def _general_limit(bk: Any, shape: Any, faces: Sequence[Any], quadrics: Sequence[Any], radius: float,
                   sides: Any, bounds: Any, near: np.ndarray, chain_edges: Sequence[Any], scale: float) -> float:
    """The largest radius below ``radius`` whose contacts stay on the faces: the root of the margin
    g(r) = min over the contact points of (their distance to the face's other boundary edges when on
    the face, minus their distance to the face when off it), continuous in r and zero where a contact
    first reaches a boundary; by Brent's method (scipy.optimize.brentq, to 1e-10 relative; the root is
    as accurate as OCC's distances near an edge, ~1e-7: 2 - 7e-8 where the exact limit is 2).  Each r is
    traced by the kernel (:func:`kernel.offset_intersection.trace_offset_intersection` of the offsets,
    near the edge), the contacts are the feet of the ball centres on the quadrics, and the smallest
    margin is refined between its traced neighbours (three rounds of 16 centres projected onto the
    offsets' intersection), so it is not limited by the trace's spacing.  0 when no smaller radius
    has a positive margin, or when the traced contacts at ``radius`` are on the faces (no bracket)."""
    from scipy.optimize import brentq

    from kernel.offset_intersection import project_to_intersection, trace_offset_intersection

    def boundary(face: Any) -> Any:
        # the face's other edges, seams (one face) and the chain excluded; None when there are none
        edges = [e for e in bk.edges(face) if not _in(bk, e, chain_edges) and len(bk.edge_faces(shape, e)) == 2]
        return bk.compound(edges) if edges else None

    rims = [boundary(f) for f in faces]
    tol = 1e-12 * scale   # a foot is on the quadric to rounding: off the face when further than this
    seeds: list = [None]

    def margin_of(m: np.ndarray) -> np.ndarray:
        out = np.full(len(m), math.inf)
        for face, rim, q in zip(faces, rims, quadrics):
            for i, foot in enumerate(np.asarray(q.closest_point(m)[0], dtype=float).reshape(-1, 3)):
                d = bk.distance(face, foot)
                g = -d if d > tol else (math.inf if rim is None else bk.distance(rim, foot))
                out[i] = min(out[i], g)
        return out

    def g(r: float) -> float:
        try:
            offsets = [q.offset(sd * r) for q, sd in zip(quadrics, sides)]
            branches = trace_offset_intersection(offsets[0], offsets[1], bounds, near=near, seeds=seeds[0],
                                                 max_turn=0.2)   # coarse: the refinement below does the rest
        except (BlendSplineError, ValueError):
            return -math.inf
        branch = branches[0]
        m = branch.points
        seeds[0] = m
        values = margin_of(m)
        j = int(np.argmin(values))
        best = float(values[j])
        a = m[j - 1] if j > 0 or branch.closed else m[j]
        b = m[(j + 1) % len(m)] if j + 1 < len(m) or branch.closed else m[j]
        for _ in range(3):   # refine between the neighbours of the smallest margin
            t = np.linspace(0.0, 1.0, 17)[:, None]
            pts = np.where(t <= 0.5, a + 2 * t * (m[j] - a), m[j] + (2 * t - 1) * (b - m[j]))
            pts, ok = project_to_intersection(offsets[0], offsets[1], pts)
            pts = pts[ok]
            if not len(pts):
                break
            vals = margin_of(pts)
            k = int(np.argmin(vals))
            best = min(best, float(vals[k]))
            a, b, m, j = pts[max(k - 1, 0)], pts[min(k + 1, len(pts) - 1)], pts, k
        return best

    lo = 0.5 * radius
    while g(lo) <= 0.0:
        lo *= 0.5
        if lo < 1e-6 * radius:
            return 0.0
    hi = radius
    if g(hi) > 0.0:   # the fitted contacts are off, the traced ones not: no bracket
        return 0.0
    return float(brentq(g, lo, hi, xtol=1e-10 * radius, rtol=1e-10))


def _reach(bk: Any, faces: Sequence[Any], radius: float, pt: np.ndarray) -> float:
    """How far from a point of the edge the ball touching both faces near it can be: r / sin(psi / 2)
    in a wedge of opening psi (from the faces' normals there), doubled for the faces' curvature."""
    n0, n1 = (bk.face_normal(f, pt) for f in faces)
    psi = math.pi - math.atan2(float(np.linalg.norm(np.cross(n0, n1))), float(n0 @ n1))
    return 2.0 * radius / max(math.sin(0.5 * psi), 1e-6)


def _spine_distance(bf: BlendFace, pt: np.ndarray, samples: int = 512) -> float:
    """Distance of ``pt`` from the blend face's spine sampled at ``samples`` parameters, minus the
    samples' spacing (a lower bound of the true distance)."""
    a, b = bf.spine.domain
    spine = bf.spine.evaluate(np.linspace(a, b, samples))
    spacing = float(np.max(np.linalg.norm(np.diff(spine, axis=0), axis=1)))
    return float(np.min(np.linalg.norm(spine - pt, axis=1))) - spacing


def _same_spine(f: BlendFace, g: BlendFace, scale: float) -> bool:
    """Whether two blend faces (from different kernel calls) have the same spine: its ends and middle
    equal to 1e-9 of the model size."""
    pts = [h.spine.evaluate(np.linspace(*h.spine.domain, 3)) for h in (f, g)]
    return float(np.max(np.linalg.norm(pts[0] - pts[1], axis=1))) <= 1e-9 * scale


def _pinched_pieces(bk: Any, faces: list, quadrics: list, radius: float, sides: tuple, bounds: Any,
                    tolerance: float, chain_edges: list, blend: Any, name: str, kind: str, scale: float) -> list:
    """The blend faces along a closed chain where the kernel's blend is cut into faces at points
    where the two surfaces are tangent (the section shrinks to a point there: the equal tee): the
    kernel's faces near each chain edge (one more kernel call for each chain edge no face found so
    far runs along), kept when their contacts lie on the two BRep faces; they must cover the chain
    and meet end to end at such points (both contacts there at one point)."""
    candidates = list(blend.faces)

    def along(f: BlendFace, pt: np.ndarray) -> bool:
        return _spine_distance(f, pt) <= _reach(bk, faces, radius, pt)

    kept: list = []
    for e in chain_edges:
        m = bk.edge_info(e)["mid"]
        if any(along(f, m) for f in kept):
            continue
        if not any(along(f, m) for f in candidates):
            try:
                more = rolling_ball_blend(quadrics, radius, sides, bounds=bounds, near=m, tolerance=tolerance,
                                          with_max_radius=False)
            except BlendSplineError as exc:
                raise UnsupportedError(f"{name}: the blend near {_fmt(m)}: {exc}") from None
            candidates += list(more.faces)
        kept += [f for f in candidates if along(f, m) and not any(_same_spine(f, g, scale) for g in kept)
                 and _contacts_on_faces(bk, faces, quadrics, f.contacts, scale)]
        if not any(along(f, m) for f in kept):
            raise UnsupportedError(f"{name}: no face of the {kind} blend with its contacts on the two faces runs "
                                   f"along the edge at {_fmt(m)}")
    ends = []
    for f in kept:
        for c0, c1 in zip(*(c.evaluate(np.array(c.domain)) for c in f.contacts)):
            if np.linalg.norm(c0 - c1) > 1e-6 * scale:
                raise UnsupportedError(f"{name}: the {kind} blend ends at {_fmt(c0)} inside the faces (not at a "
                                       "point where they are tangent): such ends are not handled yet")
            ends.append(c0)
    for pt in ends:
        if sum(float(np.linalg.norm(pt - q)) <= 1e-6 * scale for q in ends) != 2:
            raise UnsupportedError(f"{name}: the faces of the {kind} blend do not meet end to end at {_fmt(pt)}")
    return kept


def _plan_general(bk: Any, shape: Any, index: int, name: str, radius: float, info: dict, faces: list,
                  quadrics: list, convex: bool, sides: tuple, blend: Any, bf: BlendFace, bounds: Any,
                  tolerance: float, scale: float) -> _Plan:
    """A blend that is no analytic cylinder or torus (module docstring, step 4b): an exact rational
    pipe (``bf.exact``) or a fitted, certified NURBS.  Only along closed chains so far: the edge
    must be one closed chain of edges between the two faces (a closed edge, or one cut at seams),
    the blend one closed face, or faces meeting end to end where the two surfaces are tangent
    (:func:`_pinched_pieces`; one plan for each, the others in ``siblings``), its kernel pcurves
    within ``_PCURVE_LIMIT`` of its contacts, and the contacts on the two faces (else
    RadiusTooLargeError with the largest radius for which they are)."""
    kind = "exact pipe" if bf.exact else "fitted"
    chain = _closed_chain(bk, shape, index, faces, scale)
    if chain is None:
        raise UnsupportedError(f"{name}: an open edge with {'an' if bf.exact else 'a'} {kind} blend (blend ends "
                               "on a face are not handled yet for such blends)")
    all_edges = bk.edges(shape)
    chain_edges = [all_edges[i] for i in chain]
    if bf.closed:
        for e in chain_edges:   # the closed blend found near the edge runs along the whole chain
            for pt in (bk.edge_info(e)["first"], bk.edge_info(e)["mid"]):
                if _spine_distance(bf, pt) > _reach(bk, faces, radius, pt):
                    raise UnsupportedError(f"{name}: the {kind} blend the kernel found near it does not run "
                                           f"along it at {_fmt(pt)}")
        if not _contacts_on_faces(bk, faces, quadrics, bf.contacts, scale):
            limit = _general_limit(bk, shape, faces, quadrics, radius, sides, bounds, info["mid"], chain_edges,
                                   scale)
            if not limit > 0.0:
                raise UnsupportedError(f"{name}: the {kind} blend's contacts run off the faces next to the edge "
                                       "(the largest radius for which they do not was not found)")
            raise RadiusTooLargeError(
                f"{name}: radius {radius:g} is too large (the blend's contact runs off a face next to the edge); "
                f"the largest feasible radius is {limit:.7g}", limit=limit)
        pieces = [bf]
    else:
        pieces = _pinched_pieces(bk, faces, quadrics, radius, sides, bounds, tolerance, chain_edges, blend, name,
                                 kind, scale)
    for f in pieces:
        if f.pcurves is None or max(f.pcurve_deviation) > _PCURVE_LIMIT:
            raise UnsupportedError(f"{name}: the kernel's pcurves of the {kind} blend's contacts are "
                                   f"{max(f.pcurve_deviation or (math.inf,)):.3g} from the contacts, more than "
                                   f"the {_PCURVE_LIMIT:g} an edge tolerance of {EDGE_TOLERANCE:g} allows")
    plans = [_Plan(index, name, radius, dict(info, closed=True), faces, quadrics, convex, sides, f, kind)
             for f in pieces]
    for p in plans:
        p.chain, p.certificate = tuple(chain), blend.certificate
    plans[0].chain_edges, plans[0].siblings = chain_edges, plans[1:]
    for p in plans[1:]:
        p.part_of = plans[0]
    return plans[0]


def _general_blend_face(bk: Any, p: _Plan, scale: float) -> Any:
    """The face of a pipe or fitted blend: the kernel NURBS over its whole domain.  Checked: one of its
    boundary edges lies on each quadric, to four times the contact's measured gap (a fitted contact is
    within ~1e-9 of its quadric, an exact one to rounding; a pinched end's degenerate edges skipped)."""
    face = bk.face_from_surface(p.bf.surface)
    for q, c in zip(p.quadrics, p.bf.contacts):
        tol = max(1e-12 * scale, 4.0 * _contact_gap(c, q))
        found = 0
        for e in bk.edges(face):
            try:
                info = bk.edge_info(e)
            except NotImplementedError:   # FreeCAD's tangentAt on a degenerate edge
                continue
            if info["length"] > 1e-9 * scale and all(
                    abs(float(q.signed_distance(info[k]))) <= tol for k in ("first", "mid", "last")):
                found += 1
        if found != 1:
            raise UnsupportedError(f"{p.name}: the {p.kind} blend face has {found} boundary edges on its {q.kind} "
                                   f"face (to {tol:.3g}), not one")
    return face


def _contact_edges(bk: Any, p: _Plan, face: Any, q: Any, scale: float) -> list:
    """The edges along which ``face`` (one of ``p``'s two faces, quadric ``q``) is split: the blend
    face's own boundary edge on it for an analytic blend (module docstring, step 4); for a pipe or a
    fitted blend the kernel's contact curve as an edge on the face with the kernel's pcurve (not
    re-projected: OCC's splitter keeps a pcurve the edge already has on the face's surface)."""
    if p.bf.analytic is not None:
        return _edges_on(bk, p.blend_face, q, scale)
    k = next(i for i, f in enumerate(p.faces) if bk.is_same(face, f))
    try:
        return [bk.edge_on_face(face, p.bf.pcurves[k], p.bf.contacts[k])]
    except BadInputError as exc:
        raise UnsupportedError(f"{p.name}: the blend's contact on its {q.kind} face: {exc}") from None


def _in_chain(plans: Sequence[_Plan], index: int, radius: float, name: str) -> bool:
    """Whether edge ``index`` is in the chain of a blend planned already (blended with it as one);
    BadInputError when it asks for another radius."""
    for p in plans:
        if index in p.chain:
            if abs(radius - p.radius) > 1e-12 * p.radius:
                raise BadInputError(f"{name} and {p.name} are one closed chain, blended as one: they need one "
                                    f"radius, got {radius:g} and {p.radius:g}")
            return True
    return False


def _members(p: _Plan, names: dict) -> list[int]:
    """The requested edges (keys of ``names``) a plan blends: its edge and the rest of its chain."""
    return [] if p.part_of is not None else [i for i in (p.chain or (p.index,)) if i in names]


def _on_chain(bk: Any, piece: Any, plans: Sequence[_Plan], scale: float) -> bool:
    """Whether a piece of a split face has an edge on a chain that a pipe or fitted blend replaces
    (the pieces between the contact curve and the old edge; a seam may cut them into several)."""
    chain = [e for p in plans for e in p.chain_edges]
    if not chain:
        return False
    for e in bk.edges(piece):
        try:
            m = bk.edge_info(e)["mid"]
        except NotImplementedError:   # FreeCAD's tangentAt on a degenerate edge (a sphere's pole)
            continue
        if min(bk.distance(c, m) for c in chain) <= 1e-9 * scale:
            return True
    return False


# --------------------------------------------------------------------------- variable radius


_LAW_POINT_TOL = 1e-6   # relative to the edge length: a radius_law_points entry off the edge, or off its s


def radius_law(pairs: Any, what: str = "radius_law") -> NurbsCurve:
    """The radius law of ``(s, r)`` pairs on one edge as OCC builds it for
    ``BRepFilletAPI_MakeFillet::Add(UandR, E)`` on an edge with no constant-radius neighbour
    (``ChFiDS_FilSpine``'s ``mklaw``: ``Law_Interpol::Set(pairs, 0., 0.)``): the C2 cubic spline through
    the pairs (knots at the interior s) with zero slope at the first and the last pair, constant before
    the first s and after the last (``Law_Constant``): a scalar NurbsCurve on [0, 1].  So [[0, 1], [1, 2]]
    is the smooth step 1 + 3 s^2 - 2 s^3, not a straight ramp; the zero end slopes also put a blend's end
    sections in the planes normal to the edge at its ends.  BadInputError for fewer than two pairs, s
    outside [0, 1] or not increasing, r not positive, or a law going to zero or below between pairs."""
    from scipy.interpolate import make_interp_spline

    from kernel.variable_blend import normalised_law

    if not isinstance(pairs, (list, tuple, np.ndarray)) or len(pairs) < 2:
        raise BadInputError(f"{what} must be a list of at least two [s, r] pairs, got {pairs!r}")
    s, r = [], []
    for k, pr in enumerate(pairs):
        ok = isinstance(pr, (list, tuple, np.ndarray)) and len(pr) == 2 and all(
            not isinstance(x, bool) and isinstance(x, (int, float, np.floating)) and math.isfinite(x) for x in pr)
        if not ok:
            raise BadInputError(f"{what}[{k}] must be [s, r], two finite numbers, got {pr!r}")
        if not 0.0 <= pr[0] <= 1.0:
            raise BadInputError(f"{what}[{k}]: s must be a relative arc length in [0, 1], got {pr[0]!r}")
        if pr[1] <= 0.0:
            raise BadInputError(f"{what}[{k}]: the radius must be positive, got {pr[1]!r}")
        s.append(float(pr[0]))
        r.append(float(pr[1]))
    if any(b - a <= 1e-9 for a, b in zip(s, s[1:])):
        raise BadInputError(f"{what}: the s values must increase (by more than 1e-9), got {s}")
    spl = make_interp_spline(s, r, k=3, bc_type=([(1, 0.0)], [(1, 0.0)]))
    knots, poles = list(spl.t), list(spl.c)
    if s[0] > 0.0:   # a constant piece joined at s0 (both sides have slope 0 there: C1)
        knots, poles = [0.0] * 4 + knots[1:], [r[0]] * 3 + poles
    if s[-1] < 1.0:
        knots, poles = knots[:-1] + [1.0] * 4, poles + [r[-1]] * 3
    distinct, mults = np.unique(np.asarray(knots), return_counts=True)
    law = NurbsCurve(3, distinct, mults, np.asarray(poles, dtype=float)[:, None], None)
    try:
        return normalised_law(law)
    except BadInputError as exc:
        raise BadInputError(f"{what}: {exc} (the interpolating spline overshoots between the pairs)") from None


def _edge_law(bk: Any, edge: Any, spec: dict, name: str) -> tuple[NurbsCurve, np.ndarray, tuple]:
    """(law, the vertex where s = 0, the pairs) of an edge spec with ``radius_law`` and
    ``radius_law_points`` (JOBS.md ``blend_solid``): each point must lie on the edge (to
    ``_LAW_POINT_TOL`` of its length) at relative arc length s from one of its ends, the same end
    for every point: that end is s = 0."""
    pairs = spec["radius_law"]
    law = radius_law(pairs, f"{name}: radius_law")
    points = spec.get("radius_law_points")
    if points is None:
        raise BadInputError(f"{name}: a radius_law needs radius_law_points (the point of the edge where each "
                            "radius applies), so that the direction along the edge is unambiguous")
    pts = np.asarray(points, dtype=float) if isinstance(points, (list, tuple)) else np.empty((0,))
    if pts.ndim != 2 or pts.shape != (len(pairs), 3) or not np.all(np.isfinite(pts)):
        raise BadInputError(f"{name}: radius_law_points must be {len(pairs)} points [x, y, z], one per "
                            f"radius_law pair, got {points!r}")
    info = bk.edge_info(edge)
    if info["kind"] != "line":
        raise UnsupportedError(f"{name}: a variable radius is handled on straight edges only so far")
    a, b = info["first"], info["last"]
    length = float(np.linalg.norm(b - a))
    d = (b - a) / length
    tol = _LAW_POINT_TOL * length
    s_of = []
    for j, p in enumerate(pts):
        t = float((p - a) @ d)
        off = float(np.linalg.norm(p - a - t * d))
        if off > tol or t < -tol or t > length + tol:
            raise BadInputError(f"{name}: radius_law_points[{j}] {_fmt(p)} is not on the edge (its distance "
                                f"{bk.distance(edge, p):.6g} > {tol:.3g})")
        s_of.append(t / length)
    s = np.array([float(pr[0]) for pr in pairs])
    s_of = np.array(s_of)
    for start, rel in ((a, s_of), (b, 1.0 - s_of)):
        if float(np.max(np.abs(rel - s))) <= _LAW_POINT_TOL:
            return law, start, tuple((float(x), float(y)) for x, y in pairs)
    raise BadInputError(f"{name}: radius_law_points are at relative arc lengths {np.round(s_of, 9).tolist()} from "
                        f"its end {_fmt(a)}, which matches the law's s {s.tolist()} from neither end")


def _laws_of(bk: Any, shape: Any, edges: Any, specs: Sequence, names: dict) -> dict:
    """``index -> (law, start vertex, pairs)`` for the edge specs carrying a ``radius_law``."""
    raw = [edges] if isinstance(edges, dict) or not isinstance(edges, (list, tuple)) else list(edges)
    all_edges = bk.edges(shape)
    out = {}
    for spec, (idx, _) in zip(raw, specs):
        if isinstance(spec, dict) and "radius_law" in spec:
            out[idx] = _edge_law(bk, all_edges[idx], spec, names[idx])
        elif isinstance(spec, dict) and "radius_law_points" in spec:
            raise BadInputError(f"{names[idx]}: radius_law_points without a radius_law")
    return out


def _law_max(law: NurbsCurve) -> float:
    return float(np.max(law.evaluate(np.linspace(0.0, 1.0, 2001))[:, 0]))


def _scaled_law(law: NurbsCurve, t: float) -> NurbsCurve:
    return NurbsCurve(law.degree, law.knots, law.mults, np.asarray(law.poles) * t, law.weights)


def _snap_ends(bf: BlendFace, quadrics: Sequence[Any], ends: Sequence[np.ndarray], d: np.ndarray,
               limit: float, name: str) -> tuple[BlendFace, float]:
    """The blend face with its end sections (first and last pole rows across the edge) moved along the
    edge direction ``d`` onto the planes normal to it through the edge's ends, nearer end first (the
    least-squares fit leaves them off by its error: 4e-8 at tolerance 1e-6); the contacts and
    pcurves anew from the moved surface.  The planes contain ``d``, so the contacts stay on them.  A
    rational surface moves by at most the largest pole move (a convex combination of its poles);
    that move is returned.  UnsupportedError when it exceeds ``limit``."""
    from kernel.pcurves import pcurve_on_quadric
    from kernel.rolling_ball import iso_curve

    surf = bf.surface
    poles = np.array(surf.poles, dtype=float)
    moved = 0.0
    for row in (0, -1):
        centre = poles[row].reshape(-1, 3).mean(axis=0)
        end = min(ends, key=lambda e: float(np.linalg.norm(centre - e)))
        off = (poles[row] - end) @ d
        moved = max(moved, float(np.max(np.abs(off))))
        poles[row] = poles[row] - off[..., None] * d
    if moved > limit:
        raise UnsupportedError(f"{name}: the variable blend's end sections are {moved:.3g} from the planes normal to "
                               f"the edge at its ends (more than {limit:.3g})")
    surf = NurbsSurface(surf.degree, surf.knots_u, surf.mults_u, surf.knots_v, surf.mults_v, poles, surf.weights)
    contacts = (iso_curve(surf, bf.across, False), iso_curve(surf, bf.across, True))
    pcs = [pcurve_on_quadric(c, q) for c, q in zip(contacts, quadrics)]
    return BlendFace(surf, bf.kind, False, bf.across, bf.spine, contacts, None, None, False,
                     (pcs[0][0], pcs[1][0]), (pcs[0][1], pcs[1][1])), moved


def _plan_variable(bk: Any, shape: Any, edge: Any, index: int, name: str, law: NurbsCurve, start: np.ndarray,
                   tolerance: float, scale: float) -> _Plan:
    """A straight edge between two planes with a radius law (s = 0 at ``start``): the kernel's fitted,
    certified variable-radius blend (:func:`kernel.variable_blend.variable_rolling_ball_blend`), its
    edge traced inside the solid's box clipped, along the edge's main axis, exactly at the edge's ends
    (so the law's s is the edge's relative arc length); its end sections snapped onto the planes
    normal to the edge at its ends (:func:`_snap_ends`); its contacts on the two faces, else
    RadiusTooLargeError with the largest law maximum for which they are (the law scaled by t: on two
    planes the contacts move along fixed directions from the edge in proportion to r)."""
    info = bk.edge_info(edge)
    faces = bk.edge_faces(shape, edge)
    if len(faces) != 2:
        raise UnsupportedError(f"{name}: it bounds {len(faces)} face(s), not two (a seam or free edge)")
    quadrics = _face_quadrics(bk, faces, name)
    if info["kind"] != "line" or not all(isinstance(q, Plane) for q in quadrics):
        raise UnsupportedError(f"{name}: a variable radius is handled on straight edges between two planes only "
                               "so far")
    mid = info["mid"]
    convex, sides = _sides(bk, shape, faces, quadrics, mid, scale, name)
    a, b = info["first"], info["last"]
    d = (b - a) / np.linalg.norm(b - a)
    rmax = _law_max(law)
    lo, hi = bk.bounding_box(shape)
    pad = 0.25 * scale + 2.0 * rmax
    lo, hi = np.array(lo - pad, dtype=float), np.array(hi + pad, dtype=float)
    j = int(np.argmax(np.abs(d)))
    lo[j], hi[j] = min(a[j], b[j]), max(a[j], b[j])
    try:
        blend = rolling_ball_blend(quadrics, law, sides, bounds=(lo, hi), near=mid, tolerance=tolerance,
                                   law_start=start)
    except BlendSplineError as exc:
        raise type(exc)(f"{name}: {exc}", limit=getattr(exc, "limit", None)) from None
    bf = _pick_face(blend, mid)
    end = b if np.linalg.norm(start - a) <= np.linalg.norm(start - b) else a
    spine_ends = bf.spine.evaluate(np.array(bf.spine.domain))
    if float(np.linalg.norm((spine_ends[0] - start) @ d)) > 1e-6 * scale or \
            float(np.linalg.norm((spine_ends[1] - end) @ d)) > 1e-6 * scale:
        raise UnsupportedError(f"{name}: the kernel's variable blend does not run from end to end of the edge")
    bf, moved = _snap_ends(bf, quadrics, (a, b), d, max(tolerance, 1e-9 * scale), name)
    cert = blend.certificate
    if max(bf.pcurve_deviation) > _PCURVE_LIMIT:
        raise UnsupportedError(f"{name}: the kernel's pcurves of the variable blend's contacts are "
                               f"{max(bf.pcurve_deviation):.3g} from the contacts (limit {_PCURVE_LIMIT:g})")
    # the contacts on the two faces at samples and where the law is largest
    grid = np.linspace(0.0, 1.0, 2001)
    u = np.unique(np.concatenate([np.linspace(0.0, 1.0, 101), [grid[int(np.argmax(law.evaluate(grid)[:, 0]))]]]))
    feet, offs = [], []
    for c in bf.contacts:
        pts = c.evaluate(c.domain[0] + (c.domain[1] - c.domain[0]) * u)
        e = a + np.outer((pts - a) @ d, d)
        feet.append(e)
        offs.append(pts - e)
    tol_on = 1e-9 * scale

    def on_faces(t: float) -> bool:
        return all(bk.distance(f, p) <= tol_on for f, e, o in zip(faces, feet, offs) for p in e + t * o)

    if not on_faces(1.0):
        lo_t, hi_t = 0.0, 1.0
        while hi_t - lo_t > 1e-10:
            m = 0.5 * (lo_t + hi_t)
            lo_t, hi_t = (m, hi_t) if on_faces(m) else (lo_t, m)
        raise RadiusTooLargeError(
            f"{name}: the radius law (largest radius {rmax:g}) is too large (the blend's contact runs off a face "
            f"next to the edge); the largest feasible law is this one scaled by {lo_t:.8g} (largest radius "
            f"{lo_t * rmax:.8g})", limit=lo_t * rmax)
    from kernel.certify import Certificate
    from kernel.variable_blend import variable_envelope_error
    err, ns = variable_envelope_error(bf.surface, quadrics, law, sides, (513, 33))
    cert = Certificate(tolerance, cert.bound + moved + 2.0 * max(0.0, err - cert.measured), max(cert.measured, err),
                       cert.samples + ns, cert.method + f"; end sections moved onto the planes normal to the edge at "
                       f"its ends by at most {moved:.3g} (added to the bound), re-measured {err:.3g} on 513 x 33")
    plan = _Plan(index, name, rmax, dict(info), faces, quadrics, convex, sides, bf, "fitted")
    plan.certificate, plan.law = cert.require(), law
    return plan


def _plan_one(bk: Any, shape: Any, edge: Any, index: int, name: str, radius: Any, law: Any, tolerance: float,
              scale: float) -> _Plan:
    """:func:`_plan_variable` for an edge with a radius law (``law``: (law, start, pairs)), else
    :func:`_plan_edge`."""
    if law is not None:
        return _plan_variable(bk, shape, edge, index, name, law[0], law[1], tolerance, scale)
    return _plan_edge(bk, shape, edge, index, name, radius, tolerance, scale)


# --------------------------------------------------------------------------- entry points


def blend_solid(shape: Any, edges: Any, radius: Any, tolerance: float = 1e-6, backend: Any = None,
                fallback: str = "none", setback: Any = None) -> SolidBlend:
    """Blend ``edges`` of ``shape`` with ``radius`` (one, or one per edge); the full record.

    ``edges``: backend edge objects of ``shape``, or ``{"near": [x, y, z]}`` (the edge passing
    nearest the point), or a list of them; a closed chain of edges between the same two faces whose
    blend is a pipe or fitted (a closed curve cut at seams) is blended as one, whichever of its
    edges are asked for, with one radius.  ``fallback="occ"``: edges the construction does not
    support (UnsupportedError) go to OCC's ``BRepFilletAPI_MakeFillet`` and are listed in
    ``fallback_edges``.  ``setback`` (None: the kernel's default): at vertices of three blended
    edges, how far beyond the vertex ball each edge blend ends before its transition begins
    (:func:`kernel.corner.corner_blend`); giving it makes such a corner a spherical corner; one
    length for every corner, or per corner a list of ``{"near": [x, y, z], "setback": s}`` (the
    corner nearest each point).
    Errors: :class:`UnsupportedError` (naming the edge, its index and geometry),
    :class:`RadiusTooLargeError` (with ``limit``), :class:`BadInputError`.
    """
    if fallback not in ("none", "occ"):
        raise BadInputError(f"fallback must be 'none' or 'occ', got {fallback!r}")
    setback = _check_setback(setback)
    bk, native, rewrap = _backend_for(shape, backend)
    if bk.solid_count(native) != 1:
        raise BadInputError(f"the input must be one solid, it has {bk.solid_count(native)}")
    specs = _resolve_edges(bk, native, edges)
    all_edges = bk.edges(native)
    names = {i: describe_edge(bk, all_edges[i], i) for i, _ in specs}
    laws = _laws_of(bk, native, edges, specs, names)
    radii = _radii_for(radius, specs, laws)
    scale = _scale_of(bk, native)
    plans, fallbacks, records = [], [], {}
    for (idx, _), r in track(list(zip(specs, radii)), "blending edges"):
        if _in_chain(plans, idx, r if r is not None else _law_max(laws[idx][0]), names[idx]):
            continue
        try:
            plan = _plan_one(bk, native, all_edges[idx], idx, names[idx], r, laws.get(idx), tolerance, scale)
            plans += [plan] + plan.siblings
        except UnsupportedError:
            if fallback != "occ":
                raise
            fallbacks.append((idx, r))
    current = native
    built_corners: list = []
    if plans:
        try:
            current = _build(bk, native, plans, scale, setback, built_corners)
            _check(bk, current, ", ".join(p.name for p in plans))
        except UnsupportedError as exc:
            if fallback != "occ":
                if not fallbacks:   # each edge alone is feasible: do the blends get in each other's way?
                    _raise_if_overlapping(bk, native, specs, radii, all_edges, names, tolerance, scale, setback, exc,
                                          laws)
                raise
            fallbacks = sorted(fallbacks + [(i, p.radius) for p in plans for i in _members(p, names)])
            plans, current, built_corners = [], native, []
    for p in plans:
        for i in _members(p, names):
            records[i] = EdgeBlend(i, names[i], p.radius, p.kind, p.convex, p.sides, p.certificate,
                                   laws[i][2] if i in laws else None)
    corners = tuple(_corner_record(vc) for vc in built_corners)
    mids = dict(specs)
    for idx, r in fallbacks:   # OCC's fillet on the edges we do not build, found again by their midpoints
        if idx in laws:
            raise UnsupportedError(f"{names[idx]}: the OCC fallback takes constant radii only; its radius law "
                                   "is not handed to OCC")
        current = bk.occ_fillet(current, [_edge_at(bk, current, mids[idx])], r)
        records[idx] = EdgeBlend(idx, names[idx], r, "occ fallback")
    if fallbacks:
        if not bk.is_valid(current) or bk.solid_count(current) != 1:
            raise UnsupportedError(f"OCC's fillet on {', '.join(names[i] for i, _ in fallbacks)} gave an invalid solid")
        vol, tol = bk.volume(current), bk.max_tolerance(current)
    else:
        vol, tol = _check(bk, current, "the blended solid")
    return SolidBlend(rewrap(current), tuple(records[i] for i, _ in specs), True, vol, tol,
                      tuple(i for i, _ in fallbacks), corners)


OVERLAP_PROBE = 0.1
"""The smallest common scale of the radii tried when blends that are feasible one by one fail together:
if that fails too the failure is not one of overlapping blends (the original error is raised)."""
OVERLAP_RTOL = 1e-6


def _raise_if_overlapping(bk, native, specs, radii, all_edges, names, tolerance, scale, setback, exc,
                          laws=None) -> None:
    """Blends that are each feasible but fail together (their contacts run into each other on a shared
    face, their corners collide): the largest common scale t of the radii for which the whole set builds
    and checks (bisection on t in [OVERLAP_PROBE, 1], assuming smaller radii are feasible when larger
    ones are), raised as RadiusTooLargeError naming the edges with ``limit`` = t max(radii).  Returns
    when even the probe scale fails (then the failure is not about the radii)."""
    def works(t: float) -> bool:
        plans: list = []
        try:
            for (idx, _), r in zip(specs, radii):
                law = (laws or {}).get(idx)
                if law is not None:   # a variable radius: its law scaled
                    r, law = _law_max(law[0]), (_scaled_law(law[0], t), law[1], law[2])
                if _in_chain(plans, idx, r * t, names[idx]):
                    continue
                plan = _plan_one(bk, native, all_edges[idx], idx, names[idx], r * t, law, tolerance, scale)
                plans += [plan] + plan.siblings
            _check(bk, _build(bk, native, plans, scale, setback), "probe")
        except BlendSplineError:
            return False
        return True

    if not works(OVERLAP_PROBE):
        return
    lo, hi = OVERLAP_PROBE, 1.0
    for _ in track(range(40), "largest feasible radii"):
        if hi - lo <= OVERLAP_RTOL * hi:
            break
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if works(mid) else (lo, mid)
    which = ", ".join(names[i] for i, _ in specs)
    radii = [_law_max(laws[i][0]) if laws and i in laws else r for (i, _), r in zip(specs, radii)]
    big = max(radii)
    fitting = ", ".join(f"{r * lo:.7g}" for r in radii)
    raise RadiusTooLargeError(
        f"{which}: each blend fits alone, but at these radii they run into one another ({exc}); the largest "
        f"radii that fit together, in the same proportions, are {fitting}"
        + ("" if len(set(radii)) > 1 else f" (the largest feasible radius {big * lo:.7g})"),
        limit=big * lo) from None


def _corner_record(vc: "_VertexCorner") -> CornerRecord:
    vertex = tuple(float(x) for x in vc.vertex)
    edges = tuple(p.index for p in vc.plans)
    radii = tuple(float(p.radius) for p in vc.plans)
    if vc.blend is None:   # the equal-radius sphere octant: exact by construction, 3 x 3 poles
        return CornerRecord(vertex, edges, radii, "sphere", True, None, 9)
    cb = vc.blend
    return CornerRecord(vertex, edges, radii, cb.method, all(f.exact for f in cb.corner_faces), cb.certificate,
                        cb.corner_poles)


def blend_edges(shape: Any, edges: Any, radius: Any, tolerance: float = 1e-6, backend: Any = None,
                fallback: str = "none", setback: Any = None) -> Any:
    """The new solid with ``edges`` blended (see :func:`blend_solid` for the arguments and errors)."""
    return blend_solid(shape, edges, radius, tolerance, backend, fallback, setback).shape
