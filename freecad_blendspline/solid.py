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
5. checks (raised, never returned as a success): ``BRepCheck_Analyzer`` valid, one solid, no free
   edges, edge tolerances at most ``EDGE_TOLERANCE``.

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

Supported now (exact faces only; every face of the result is a plane, cylinder, cone, sphere or
torus of OCC, or an exact rational NURBS patch at corners of unequal radii):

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
    equal radii too, is a spherical corner whose blends end that far beyond the vertex ball
  (tested: convex edges, caps, mitres and corners, unequal radii at one corner in every
  arrangement and on all twelve box edges with radii by direction and mixed; concave edges with
  grown caps and concave inner corners, equal and unequal; untested: a plane and a parallel
  cylinder, concave mitres);
* closed circular edges between coaxial surfaces of revolution (plane and cylinder, plane and
  cone, sphere and cylinder, ...): exact torus fillets, convex (a hole's rim) and concave (a boss's
  foot);
* several such edges at once.

Not yet (UnsupportedError naming the edge; ``fallback="occ"`` hands the edges to OCC): a face
both cut and grown (convex and concave blends ending on it), mitres with unequal radii, a mitre on
a blend that is rational because of a spherical corner at its other end, corners of
non-perpendicular planes, corners of torus blends (curved faces), end faces not across the edge,
vertices of more than three faces, open edges with torus blends, fitted (non-exact) blends,
tangent chains, variable radius.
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

__all__ = ["blend_edges", "blend_solid", "SolidBlend", "EdgeBlend", "describe_edge", "EDGE_TOLERANCE"]

EDGE_TOLERANCE = 1e-6  # the largest edge tolerance accepted in a result (issue 7)
_SEW_TOLERANCE = 1e-6


@dataclass(frozen=True)
class EdgeBlend:
    """What was done to one edge: its index in the input solid's edge list, its description, the
    radius, ``kind`` ("exact cylinder", "exact torus", or "occ fallback"), convexity, ball sides."""

    index: int
    description: str
    radius: float
    kind: str
    convex: bool | None = None
    ball_side: tuple[int, int] | None = None


@dataclass(frozen=True)
class SolidBlend:
    """The blended solid (same kind as the input) with its checks and a record per edge."""

    shape: Any
    edges: tuple[EdgeBlend, ...]
    valid: bool
    volume: float
    max_tolerance: float
    fallback_edges: tuple[int, ...] = field(default=())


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
        a, b = c.domain
        pts = c.evaluate(np.linspace(a, b, 401))
        foot = pts[int(np.argmin(np.linalg.norm(pts - mid, axis=1)))]
        if bk.distance(f, foot) > 1e-11 * scale:
            return False
        # on the face but not on another of its edges: the far boundary is where r stops working
        if any(bk.distance(e, foot) <= 1e-11 * scale for e in bk.edges(f)):
            return False
    return True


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
    if not _feasible(bk, faces, quadrics, radius, sides, bounds, mid, scale):
        limit = _limit(bk, faces, quadrics, radius, sides, bounds, mid, scale)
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
    pts = []
    for f in cb.corner_faces:
        (a, b), (c, d) = f.surface.domain
        uu, vv = np.meshgrid(np.linspace(a, b, 17), np.linspace(c, d, 17), indexing="ij")
        pts.append(f.surface.evaluate(uu, vv).reshape(-1, 3))
    corner_pts = np.concatenate(pts)
    cuts, reach = [], []
    for p, k in zip(plans, order):
        ef = cb.edge_faces[k]
        side = next(b.side for b in cb.boundaries if b.face == k and b.target[0] == "face")
        cyl = ef.analytic
        (_, _), (v0, v1) = ef.analytic_range
        cut = cyl.frame.origin + (v0 if side == "v0" else v1) * cyl.frame.z_dir
        cuts.append(cut)
        e = p.info["mid"] - vertex
        e = e / np.linalg.norm(e)
        reach.append(max(float(np.max((corner_pts - vertex) @ e)), float((cut - vertex) @ e)))
    return _VertexCorner(list(plans), vertex, cuts, reach, blend=cb, faces=faces)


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
    for b in cb.boundaries:
        if b.face < 3 or b.target[0] != "quadric":
            continue
        pts = _side_points(cb.faces[b.face].surface, b.side)
        face = out[b.face - 3]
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


def _build(bk: Any, shape: Any, plans: Sequence[_Plan], scale: float, setback: float | None = None) -> Any:
    """The new solid: blend faces, corner faces, the split adjacent faces and end caps, sewn."""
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
    caps: list[tuple[Any, _Plan, Any, np.ndarray]] = []   # (cap face, plan, cap plane, vertex)
    corners: list[Any] = []
    mitres: list[tuple[_Plan, Plane]] = []
    vertex_corners: list[_VertexCorner] = []
    reach: dict = {}                                  # (plan index, end) -> how far a corner reaches along it
    markers: list[np.ndarray] = [p.info["mid"] for p in plans]   # points of the material cut away
    for vertex, group in ends:
        markers.append(vertex)
        if len(group) == 1:
            p, k = group[0]
            cyl = p.bf.analytic
            cap = [f for f in bk.faces(shape) if not _in(bk, f, p.faces) and bk.distance(f, vertex) <= tol_pt]
            if len(cap) != 1:
                raise UnsupportedError(f"{p.name}: {len(cap)} faces meet it at its end {_fmt(vertex)} (one expected)")
            cq = bk.face_info(cap[0])["quadric"]
            if not isinstance(cq, Plane) or abs(abs(float(cq.frame.z_dir @ cyl.frame.z_dir)) - 1.0) > 1e-12:
                raise UnsupportedError(f"{p.name}: the face at its end {_fmt(vertex)} is not a plane across the "
                                       "edge; only such end caps are handled so far")
            p.v_range[k] = float((cq.frame.origin - cyl.frame.origin) @ cq.frame.z_dir) / float(
                cyl.frame.z_dir @ cq.frame.z_dir)
            caps.append((cap[0], p, cq, vertex))
        elif len(group) == 3:
            vc = _vertex_corner(bk, [p for p, _ in group], vertex, scale, setback)
            for (p, k), c, far in zip(group, vc.cuts, vc.reach):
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
                                   f"{len(group)} blended edges at a vertex (only 1, 2 or 3 are handled so far)")
    _check_reach(plans, reach)
    rational = _rational_plans(vertex_corners)
    corner_tools: list[tuple[Any, Any]] = []          # (input face, corner face edge on it)
    for vc in vertex_corners:
        vc_faces, vc_tools = _corner_faces(bk, vc, bool(rational & {p.index for p in vc.plans}), scale)
        corners += vc_faces
        corner_tools += vc_tools
    for p in plans:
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
    gap = 1e-3 * min(p.radius for p in plans)
    out = []
    for face in bk.faces(shape):
        # split along the blend faces' own boundary edges (module docstring, step 4)
        tools, users = [], []
        for p in plans:
            for f, q in zip(p.faces, p.quadrics):
                if bk.is_same(face, f):
                    users.append(p.name)
                    on = _edges_on(bk, p.blend_face, q, scale)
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
        keep = [f for f in pieces if all(bk.distance(f, m) > gap for m in markers)]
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
    tol = bk.max_tolerance(solid)
    if tol > EDGE_TOLERANCE:
        raise UnsupportedError(f"{what}: an edge tolerance of the result is {tol:.3g} > {EDGE_TOLERANCE:g}")
    vol = bk.volume(solid)
    if not vol > 0:
        raise UnsupportedError(f"{what}: the result has volume {vol:.6g}")
    return vol, tol


# --------------------------------------------------------------------------- entry points


def blend_solid(shape: Any, edges: Any, radius: Any, tolerance: float = 1e-6, backend: Any = None,
                fallback: str = "none", setback: float | None = None) -> SolidBlend:
    """Blend ``edges`` of ``shape`` with ``radius`` (one, or one per edge); the full record.

    ``edges``: backend edge objects of ``shape``, or ``{"near": [x, y, z]}`` (the edge passing
    nearest the point), or a list of them.  ``fallback="occ"``: edges the exact construction does
    not support (UnsupportedError) go to OCC's ``BRepFilletAPI_MakeFillet`` and are listed in
    ``fallback_edges``.  ``setback`` (None: the kernel's default): at vertices of three blended
    edges, how far beyond the vertex ball each edge blend ends before its transition begins
    (:func:`kernel.corner.corner_blend`); giving it makes every such corner a spherical corner.
    Errors: :class:`UnsupportedError` (naming the edge, its index and geometry),
    :class:`RadiusTooLargeError` (with ``limit``), :class:`BadInputError`.
    """
    if fallback not in ("none", "occ"):
        raise BadInputError(f"fallback must be 'none' or 'occ', got {fallback!r}")
    if setback is not None and (isinstance(setback, bool) or not isinstance(setback, (int, float, np.floating))
                                or not math.isfinite(setback) or setback <= 0):
        raise BadInputError(f"setback must be None or a positive finite length, got {setback!r}")
    bk, native, rewrap = _backend_for(shape, backend)
    if bk.solid_count(native) != 1:
        raise BadInputError(f"the input must be one solid, it has {bk.solid_count(native)}")
    specs = _resolve_edges(bk, native, edges)
    radii = _radii(radius, len(specs))
    all_edges = bk.edges(native)
    names = {i: describe_edge(bk, all_edges[i], i) for i, _ in specs}
    scale = _scale_of(bk, native)
    plans, fallbacks, records = [], [], {}
    for (idx, _), r in zip(specs, radii):
        try:
            plans.append(_plan_edge(bk, native, all_edges[idx], idx, names[idx], r, tolerance, scale))
        except UnsupportedError:
            if fallback != "occ":
                raise
            fallbacks.append((idx, r))
    current = native
    if plans:
        try:
            current = _build(bk, native, plans, scale, setback)
            _check(bk, current, ", ".join(p.name for p in plans))
        except UnsupportedError:
            if fallback != "occ":
                raise
            fallbacks = sorted(fallbacks + [(p.index, p.radius) for p in plans])
            plans, current = [], native
    for p in plans:
        records[p.index] = EdgeBlend(p.index, p.name, p.radius, p.kind, p.convex, p.sides)
    mids = dict(specs)
    for idx, r in fallbacks:   # OCC's fillet on the edges we do not build, found again by their midpoints
        current = bk.occ_fillet(current, [_edge_at(bk, current, mids[idx])], r)
        records[idx] = EdgeBlend(idx, names[idx], r, "occ fallback")
    if fallbacks:
        if not bk.is_valid(current) or bk.solid_count(current) != 1:
            raise UnsupportedError(f"OCC's fillet on {', '.join(names[i] for i, _ in fallbacks)} gave an invalid solid")
        vol, tol = bk.volume(current), bk.max_tolerance(current)
    else:
        vol, tol = _check(bk, current, "the blended solid")
    return SolidBlend(rewrap(current), tuple(records[i] for i, _ in specs), True, vol, tol,
                      tuple(i for i, _ in fallbacks))


def blend_edges(shape: Any, edges: Any, radius: Any, tolerance: float = 1e-6, backend: Any = None,
                fallback: str = "none", setback: float | None = None) -> Any:
    """The new solid with ``edges`` blended (see :func:`blend_solid` for the arguments and errors)."""
    return blend_solid(shape, edges, radius, tolerance, backend, fallback, setback).shape
