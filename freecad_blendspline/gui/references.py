"""Sub-element references by geometry: re-find a chosen edge or face after an upstream recompute.

FreeCAD 0.20 names sub-elements by index ("Edge7"); an upstream change can renumber them, and a feature
that trusts the name then silently uses a different element.  The features of this workbench therefore
store a *geometry signature* of every chosen element next to its name and check it on each recompute.

Two signatures, two resolvers (shared by every feature; none keeps state of its own):

* :func:`signature` (type, element count of the shape, length or area, 5 points along an edge / a 3 x 3
  grid of a face's parameter range) and :func:`find_element`, the rule of the ERBS, Convert and two-face
  blend features: the named element if it still matches; else the one element that matches (renumbered);
  else, if the shape kept its element count and the named element its type, the named one (edited in place,
  e.g. a new radius); else an error naming what was chosen.  :func:`resolve_reference` applies it to a
  LinkSub property and its ``<prop>Signature``.
* :func:`solid_edge_signature` adds the edge's *context* on its solid, which does not change when the part
  is resized or moved (in the base object's own coordinates, i.e. without its Placement): the curve type, the
  line direction or circle axis, the two adjacent faces' surface types and outward normals at the edge
  (for a circle as components along the axis and the radius, so a rotation about the axis does not matter),
  convexity, and the edge's anchor (midpoint; a circle's centre) relative to the shape's bounding box.
  :func:`find_solid_edge` (used by the rolling-ball edge blend) takes

  1. the named edge if its points and length still match;
  2. else the one edge whose points and length match (renumbered, geometry unchanged);
  3. else the edges whose context matches (the same edge, moved or resized): the one whose relative anchor
     is nearest the stored one, if it is at most half as far as the next and within MOVE_LIMIT (a third of
     the part's size per axis: a far edge that merely looks alike is not taken for the chosen one);
  4. else it fails, naming the edge that was chosen, instead of blending another one.

  A box has one edge per pair of outward face normals, so its edges are found again through any resize and
  renumbering; a cylinder's two rim circles differ by convexity on a boss (the foot is concave).
* Corners (vertices where three blended edges end; :func:`corner_points`, the grouping of
  ``freecad_blendspline.solid``) are stored as a point with a *vertex context* (:func:`vertex_context`: the
  adjacent faces' surface types and outward normals at the vertex, the number of the eight probe directions
  ``sum_i (+-n_i)`` that point into the material, which tells a convex box corner (1) from a concave one (7)
  with the same normals, and the point relative to the bounding box).  :func:`find_corner` takes

  1. a corner at the stored point (to 1e-9 of the part's size) when the point was recorded;
  2. when recording (no context yet): the corner nearest the point, within CORNER_SNAP of the part's size;
  3. else the corners whose context matches: the one whose relative anchor is nearest, if at most half as
     far as the next and within MOVE_LIMIT (a box corner is found again through any resize: each of the
     eight has its own three normals);
  4. else it fails, naming the point, instead of giving the setback to another corner.
"""

from __future__ import annotations

import itertools
import json
import math
from typing import Any

import FreeCAD

__all__ = ["SIGNATURE_RTOL", "CONTEXT_ATOL", "MOVE_LIMIT", "signature", "signatures_match", "describe", "find_element",
           "resolve_reference", "local_shape", "solid_edge_signature", "contexts_match", "find_solid_edge",
           "CORNER_SNAP", "corner_points", "vertex_context", "vertex_contexts_match", "find_corner", "fmt_point"]

#: a signature matches when every sample point is this close (relative to the element's size + 1)
SIGNATURE_RTOL = 1e-7
#: unit vectors of two contexts (directions, normals) agree to this (absolute, on components)
CONTEXT_ATOL = 1e-6
#: a moved edge is taken only this near its old place (anchors relative to the bounding box, per axis)
MOVE_LIMIT = 1.0 / 3.0
#: a new corner point is taken for the corner nearest it within this fraction of the part's diagonal
CORNER_SNAP = 1e-3


def _elements(shape, kind: str) -> list:
    return list(shape.Edges if kind == "Edge" else shape.Faces)


def signature(element, kind: str, count: int) -> dict:
    """Geometry signature of an edge or face: type, the element count of its shape, a size and a few
    points (edges: 5 points at parameter fractions 0, 1/4, ..., 1; faces: a 3 x 3 grid of the parameter
    range), in the coordinates of the shape given."""
    if kind == "Edge":
        a, b = element.ParameterRange
        pts = [element.valueAt(a + (b - a) * s) for s in (0.0, 0.25, 0.5, 0.75, 1.0)]
        typ, size = type(element.Curve).__name__, element.Length
    else:
        u0, u1, v0, v1 = element.ParameterRange
        pts = [element.valueAt(u0 + (u1 - u0) * s, v0 + (v1 - v0) * t)
               for s in (0.0, 0.5, 1.0) for t in (0.0, 0.5, 1.0)]
        typ, size = type(element.Surface).__name__, element.Area
    return {"kind": kind, "type": typ, "count": int(count), "size": float(size),
            "points": [[float(p.x), float(p.y), float(p.z)] for p in pts]}


def signatures_match(a: dict, b: dict) -> bool:
    """Same kind and type, same size, and the two point sets coincide (each point of one is near a point
    of the other, so a reversed parametrisation still matches), within SIGNATURE_RTOL x (size + 1)."""
    if a["kind"] != b["kind"] or a["type"] != b["type"]:
        return False
    scale = 1.0 + max(abs(a["size"]), abs(b["size"]))
    if a["kind"] == "Edge":
        scale += math.dist(a["points"][0], a["points"][2])
    tol = SIGNATURE_RTOL * scale
    if abs(a["size"] - b["size"]) > tol * max(1.0, abs(a["size"])):
        return False

    def covered(p, q):
        return all(min(math.dist(x, y) for y in q) <= tol for x in p)
    return covered(a["points"], b["points"]) and covered(b["points"], a["points"])


def describe(sig: dict) -> str:
    """"a Line edge of length 6 through (0, 0, 0)" and the like."""
    p = sig["points"][0]
    size = "length" if sig["kind"] == "Edge" else "area"
    return f"a {sig['type']} {sig['kind'].lower()} of {size} {sig['size']:.6g} through ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g})"


def find_element(shape, kind: str, name: str, stored: dict | None, label: str, base_label: str):
    """(element, its name now, its signature now, note or "") for the element ``name`` of ``shape`` chosen
    with signature ``stored`` (None: record it now), by the first rule of the module docstring.  ``note``
    says when the name changed.  Raises BadInputError when the element cannot be found."""
    from kernel.errors import BadInputError

    elements = _elements(shape, kind)
    if not name.startswith(kind) or not name[len(kind):].isdigit():
        raise BadInputError(f"{label}: must name a {kind.lower()} of {base_label}, got {name!r}")
    index = int(name[len(kind):]) - 1
    named = elements[index] if 0 <= index < len(elements) else None
    if stored is None:
        if named is None:
            raise BadInputError(f"{label}: {base_label} has no {name} (it has {len(elements)} {kind.lower()}s)")
        return named, name, signature(named, kind, len(elements)), ""
    if named is not None:
        now = signature(named, kind, len(elements))
        if signatures_match(stored, now):
            return named, name, now, ""
    found = [i for i, e in enumerate(elements) if signatures_match(stored, signature(e, kind, len(elements)))]
    if len(found) == 1:
        new = f"{kind}{found[0] + 1}"
        note = (f"{label}: {base_label} was renumbered; the chosen {kind.lower()} ({describe(stored)}) is now "
                f"{new} (was {name})")
        return elements[found[0]], new, signature(elements[found[0]], kind, len(elements)), note
    if len(found) > 1:
        raise BadInputError(f"{label}: the chosen {kind.lower()} ({describe(stored)}) is no longer {name} "
                            f"of {base_label}, and {len(found)} of its {kind.lower()}s match it; select it again")
    if named is not None and len(elements) == stored["count"]:
        now = signature(named, kind, len(elements))
        if now["type"] == stored["type"]:  # same topology, element edited in place (e.g. a new radius)
            return named, name, now, ""
    raise BadInputError(
        f"{label}: the chosen {kind.lower()} ({describe(stored)}, {name} of {base_label}) cannot be "
        f"found: {base_label} now has {len(elements)} {kind.lower()}s (had {stored['count']}) and none matches; "
        f"select the {kind.lower()} again")


def resolve_reference(obj, link_prop: str, kind: str):
    """The edge/face that obj's LinkSub ``link_prop`` means, checked against its stored signature
    ``<link_prop>Signature`` (:func:`find_element`); a renumbered element re-targets the link (said in the
    Report view).  Returns the element; raises BadInputError when it cannot be found."""
    from kernel.errors import BadInputError

    link = getattr(obj, link_prop)
    if link is None or link[0] is None:
        raise BadInputError(f"{obj.Label}: no {kind.lower()} selected ({link_prop} is empty)")
    base, subs = link[0], [s for s in link[1] if s]
    if not subs:
        count = len(_elements(base.Shape, kind))
        if count != 1:
            raise BadInputError(f"{obj.Label}: {link_prop} names {base.Label} but not which of its "
                                f"{count} {kind.lower()}s")
        subs = [f"{kind}1"]
    sig_prop = link_prop + "Signature"
    stored = json.loads(getattr(obj, sig_prop)) if getattr(obj, sig_prop) else None
    element, new, sig, note = find_element(base.Shape, kind, subs[0], stored, obj.Label, base.Label)
    with _resolving(obj):
        if new != subs[0]:
            setattr(obj, link_prop, (base, [new]))
        setattr(obj, sig_prop, json.dumps(sig))
    if note:
        FreeCAD.Console.PrintMessage(note + "\n")
    return element


class _resolving:
    """Marks the proxy while a resolver writes the link and signature properties, so that its onChanged
    does not take the write for a new selection by the user."""

    def __init__(self, obj):
        self.proxy = getattr(obj, "Proxy", None)

    def __enter__(self):
        if self.proxy is not None:
            self.proxy._resolving = True

    def __exit__(self, *exc):
        if self.proxy is not None:
            self.proxy._resolving = False


# ----------------------------------------------------------------------------------- edges of a solid


def local_shape(obj):
    """obj.Shape without obj's Placement (the object's own coordinates; same element order)."""
    shape = obj.Shape.copy()
    shape.Placement = FreeCAD.Placement()
    return shape


def _unit(v) -> list[float]:
    n = math.sqrt(sum(float(c) ** 2 for c in v))
    return [float(c) / n for c in v] if n > 0 else [0.0, 0.0, 0.0]


def _canonical(v: list[float]) -> list[float]:
    """v or -v, whichever has its first component of size > 1e-9 positive (a line or axis direction)."""
    for c in v:
        if abs(c) > 1e-9:
            return v if c > 0 else [-x for x in v]
    return v


def _adjacent_faces(shape, edge) -> list:
    import Part

    out = []
    for f in shape.ancestorsOfType(edge, Part.Face):
        if not any(f.isSame(g) for g in out):
            out.append(f)
    return out


def _context(shape, edge, with_convexity: bool = True) -> dict:
    """The edge's context on its shape (module docstring); ``convex`` is None without the convexity."""
    a, b = edge.ParameterRange
    mid = edge.valueAt(0.5 * (a + b))
    curve = edge.Curve
    typ = type(curve).__name__
    ctx: dict[str, Any] = {"type": typ, "closed": bool(edge.isClosed()), "direction": None, "faces": [],
                           "convex": None}
    axis = centre = None
    if typ == "Line":
        ctx["direction"] = _canonical(_unit(edge.tangentAt(0.5 * (a + b))))
        anchor = mid
    elif typ == "Circle":
        axis = _canonical(_unit(curve.Axis))
        centre = curve.Center
        ctx["direction"] = axis
        anchor = centre
    else:
        anchor = mid
    faces = _adjacent_faces(shape, edge)
    normals = []
    for f in faces:
        u, v = f.Surface.parameter(mid)
        n = _unit(f.normalAt(u, v))
        normals.append(n)
        if axis is not None:
            radial = _unit(mid - centre)
            n = [sum(x * y for x, y in zip(n, axis)), sum(x * y for x, y in zip(n, radial))]
        ctx["faces"].append({"surface": type(f.Surface).__name__, "normal": n})
    bb = shape.BoundBox
    lo, size = (bb.XMin, bb.YMin, bb.ZMin), (bb.XLength, bb.YLength, bb.ZLength)
    floor = 1e-9 * max(bb.DiagonalLength, 1e-12)
    ctx["anchor"] = [(float(p) - l) / max(s, floor) for p, l, s in zip(anchor, lo, size)]
    if with_convexity and len(faces) == 2 and shape.Solids:
        d = [x - y for x, y in zip(normals[0], normals[1])]
        nd = math.sqrt(sum(x * x for x in d))
        if nd > 1e-9:
            step = 1e-3 * min(1.0, max(edge.Length, 1e-6))
            probe = mid + FreeCAD.Vector(*[step * x / nd for x in d])
            # the probe is in the material only at a concave edge (freecad_blendspline.solid, step 2)
            ctx["convex"] = not bool(shape.isInside(probe, 1e-9, False))
    return ctx


def solid_edge_signature(shape, index: int) -> dict:
    """:func:`signature` of ``shape.Edges[index]`` with its ``context`` (module docstring); ``shape`` in the
    base object's own coordinates (:func:`local_shape`)."""
    edges = shape.Edges
    sig = signature(edges[index], "Edge", len(edges))
    sig["context"] = _context(shape, edges[index])
    return sig


def contexts_match(a: dict, b: dict, check_convexity: bool = True) -> bool:
    """Same curve type, closedness, direction (line) or axis (circle), adjacent face types with their
    normals (CONTEXT_ATOL), and convexity; the anchor is not compared (it ranks candidates)."""
    if a["type"] != b["type"] or a["closed"] != b["closed"] or len(a["faces"]) != len(b["faces"]):
        return False
    if (a["direction"] is None) != (b["direction"] is None):
        return False
    if a["direction"] is not None and max(abs(x - y) for x, y in zip(a["direction"], b["direction"])) > CONTEXT_ATOL:
        return False
    def same(fa, fb):
        return (fa["surface"] == fb["surface"] and len(fa["normal"]) == len(fb["normal"])
                and max(abs(x - y) for x, y in zip(fa["normal"], fb["normal"])) <= CONTEXT_ATOL)

    # the faces in either order (an edge's two faces have no order of their own)
    if not any(all(same(fa, fb) for fa, fb in zip(a["faces"], perm))
               for perm in itertools.permutations(b["faces"])):
        return False
    return not check_convexity or a["convex"] == b["convex"]


def find_solid_edge(shape, name: str, stored: dict | None, label: str, base_label: str):
    """(edge, its name now, its signature now, how) for the edge ``name`` of ``shape`` (the base object's
    own coordinates) chosen with ``stored`` (:func:`solid_edge_signature`; None: record it now).  ``how``:
    "recorded", "same", "renumbered" or "moved" (rules 1-3 of the module docstring); raises BadInputError
    (rule 4)."""
    from kernel.errors import BadInputError

    edges = shape.Edges
    if not name.startswith("Edge") or not name[4:].isdigit():
        raise BadInputError(f"{label}: must name an edge of {base_label}, got {name!r}")
    index = int(name[4:]) - 1
    named = index if 0 <= index < len(edges) else None
    if stored is None:
        if named is None:
            raise BadInputError(f"{label}: {base_label} has no {name} (it has {len(edges)} edges)")
        return edges[named], name, solid_edge_signature(shape, named), "recorded"
    plain = {k: v for k, v in stored.items() if k != "context"}
    if named is not None and signatures_match(plain, signature(edges[named], "Edge", len(edges))):
        return edges[named], name, solid_edge_signature(shape, named), "same"
    found = [i for i, e in enumerate(edges) if signatures_match(plain, signature(e, "Edge", len(edges)))]
    if len(found) == 1:
        return edges[found[0]], f"Edge{found[0] + 1}", solid_edge_signature(shape, found[0]), "renumbered"
    what = f"{label}: the chosen edge ({describe(stored)}, {name} of {base_label})"
    if len(found) > 1:
        raise BadInputError(f"{what} matches {len(found)} edges of {base_label} now; select it again")
    ctx = stored.get("context")
    if ctx is None:
        raise BadInputError(f"{what} cannot be found and has no context recorded; select it again")
    cheap = [i for i, e in enumerate(edges) if contexts_match(ctx, _context(shape, e, False), False)]
    cands = [(i, c) for i, c in ((i, _context(shape, edges[i])) for i in cheap) if contexts_match(ctx, c)]
    if not cands:
        raise BadInputError(
            f"{what} cannot be found: no edge of {base_label} (it has {len(edges)} edges, had {stored['count']}) "
            f"has its geometry, nor its type, direction and adjacent faces; select the edge again")
    dist = sorted((math.dist(ctx["anchor"], c["anchor"]), i) for i, c in cands)
    if len(dist) > 1 and not dist[0][0] <= 0.5 * dist[1][0]:
        raise BadInputError(
            f"{what} cannot be told apart: {len(cands)} edges of {base_label} have its type, direction and "
            f"adjacent faces, none clearly nearest its place; select the edge again")
    if dist[0][0] > MOVE_LIMIT:
        raise BadInputError(
            f"{what} cannot be found: the nearest edge of {base_label} with its type, direction and adjacent faces "
            f"({'Edge%d' % (dist[0][1] + 1)}) is {dist[0][0]:.2g} of the part's size away from its place (more than "
            f"{MOVE_LIMIT:.2g}); select the edge again")
    i = dist[0][1]
    return edges[i], f"Edge{i + 1}", solid_edge_signature(shape, i), "moved"


# ----------------------------------------------------------------------------------- corners of a solid


def fmt_point(p) -> str:
    """"(x, y, z)" with 6 significant digits (freecad_blendspline.solid's format)."""
    return "(" + ", ".join(f"{float(c):.6g}" for c in p) + ")"


def _scale(shape) -> float:
    return max(float(shape.BoundBox.DiagonalLength), 1e-9)


def corner_points(edges, scale: float) -> list[tuple[Any, list[int]]]:
    """[(vertex point, [positions in ``edges``])] for every vertex where exactly three of the open ``edges``
    end, in the order first met (points within 1e-9 x ``scale`` are one vertex; ``solid._build``'s rule)."""
    groups: list[tuple[Any, list[int]]] = []
    tol = 1e-9 * scale
    for k, e in enumerate(edges):
        if e.isClosed():
            continue
        for v in e.Vertexes:
            for point, members in groups:
                if (point - v.Point).Length <= tol:
                    members.append(k)
                    break
            else:
                groups.append((v.Point, [k]))
    return [(p, m) for p, m in groups if len(m) == 3]


def vertex_context(shape, point) -> dict:
    """The context of the vertex of ``shape`` at ``point`` (module docstring): ``faces`` (surface type and
    unit outward normal at the vertex of each adjacent face), ``octants`` (probe directions into the
    material; None unless three faces meet there) and ``anchor`` (relative to the bounding box)."""
    import Part

    tol = 1e-9 * _scale(shape)
    vertex = next((v for v in shape.Vertexes if (v.Point - point).Length <= tol), None)
    faces, normals = [], []
    if vertex is not None:
        for f in shape.ancestorsOfType(vertex, Part.Face):
            if any(f.isSame(g) for g in faces):
                continue
            faces.append(f)
            u, v = f.Surface.parameter(point)
            normals.append(_unit(f.normalAt(u, v)))
    ctx: dict[str, Any] = {"faces": [{"surface": type(f.Surface).__name__, "normal": n}
                                     for f, n in zip(faces, normals)], "octants": None}
    if len(faces) == 3 and shape.Solids:
        edges = shape.ancestorsOfType(vertex, Part.Edge)
        step = 1e-3 * min(1.0, min(max(e.Length, 1e-6) for e in edges))
        inside = 0
        for signs in itertools.product((1.0, -1.0), repeat=3):
            d = _unit([sum(s * n[i] for s, n in zip(signs, normals)) for i in range(3)])
            probe = point + FreeCAD.Vector(*[step * x for x in d])
            inside += bool(shape.isInside(probe, 1e-9, False))
        ctx["octants"] = inside
    bb = shape.BoundBox
    lo, size = (bb.XMin, bb.YMin, bb.ZMin), (bb.XLength, bb.YLength, bb.ZLength)
    floor = 1e-9 * max(bb.DiagonalLength, 1e-12)
    ctx["anchor"] = [(float(p) - l) / max(s, floor) for p, l, s in zip(point, lo, size)]
    return ctx


def vertex_contexts_match(a: dict, b: dict) -> bool:
    """Same adjacent face types with the same outward normals (CONTEXT_ATOL, in any order) and the same
    octant count; the anchor is not compared (it ranks candidates)."""
    if len(a["faces"]) != len(b["faces"]) or a["octants"] != b["octants"]:
        return False

    def same(fa, fb):
        return fa["surface"] == fb["surface"] and max(abs(x - y) for x, y in zip(fa["normal"], fb["normal"])) \
            <= CONTEXT_ATOL
    return any(all(same(fa, fb) for fa, fb in zip(a["faces"], perm)) for perm in itertools.permutations(b["faces"]))


def find_corner(shape, corners: list, point, stored: dict | None, label: str, base_label: str):
    """(index into ``corners``, its context now, how) for the corner chosen at ``point`` with context
    ``stored`` (None: record it now); ``corners`` are the current corner points (:func:`corner_points`) of
    ``shape`` (the base object's own coordinates).  ``how``: "recorded", "same" or "moved" (rules 1-3 of the
    module docstring); raises BadInputError (rule 4)."""
    from kernel.errors import BadInputError

    scale = _scale(shape)
    where = fmt_point(point)
    listing = ", ".join(fmt_point(c) for c in corners) or "none"
    if not corners:
        raise BadInputError(f"{label}: a setback is given for the corner at {where}, but no three blended edges "
                            f"of {base_label} meet at a vertex (corners: none)")
    dist = sorted(((c - point).Length, i) for i, c in enumerate(corners))
    if stored is None:
        if dist[0][0] > CORNER_SNAP * scale:
            raise BadInputError(
                f"{label}: no corner of three blended edges of {base_label} at {where} (the nearest is "
                f"{fmt_point(corners[dist[0][1]])}, {dist[0][0]:.3g} away; the corners: {listing})")
        i = dist[0][1]
        return i, vertex_context(shape, corners[i]), "recorded"
    if dist[0][0] <= 1e-9 * scale:
        i = dist[0][1]
        return i, vertex_context(shape, corners[i]), "same"
    what = f"{label}: the corner chosen at {where} is no longer a corner of three blended edges of {base_label}"
    cands = [(i, c) for i, c in ((i, vertex_context(shape, p)) for i, p in enumerate(corners))
             if vertex_contexts_match(stored, c)]
    if not cands:
        raise BadInputError(f"{what}, and no corner has its adjacent faces (the corners: {listing}); choose the "
                            f"corner again")
    ranked = sorted((math.dist(stored["anchor"], c["anchor"]), i, c) for i, c in cands)
    if len(ranked) > 1 and not ranked[0][0] <= 0.5 * ranked[1][0]:
        raise BadInputError(f"{what}: {len(ranked)} corners have its adjacent faces, none clearly nearest its "
                            f"place; choose the corner again")
    if ranked[0][0] > MOVE_LIMIT:
        raise BadInputError(f"{what}: the nearest corner with its adjacent faces ({fmt_point(corners[ranked[0][1]])}) "
                            f"is {ranked[0][0]:.2g} of the part's size away from its place (more than "
                            f"{MOVE_LIMIT:.2g}); choose the corner again")
    return ranked[0][1], ranked[0][2], "moved"
