"""Rolling-ball blend of selected edges of a solid: the parametric feature, its view provider and task panel.

**EdgeBlend** (:func:`make_edge_blend`) is a ``Part::FeaturePython`` whose shape is
``freecad_blendspline.solid.blend_solid(Base's shape, edges, radii, Tolerance, backend="freecad",
fallback=Fallback)``: the base solid with the chosen edges replaced by rolling-ball blends (exact
cylinders, tori and corner spheres of OCC where ``solid.py`` builds them; whatever it learns to build is
passed through unchanged).  Like Part's Fillet, the result replaces the base in the tree: the view provider
claims the base as its child and hides it (deleting the blend shows it again).

Properties (group *Blend*): ``Base`` (the solid), ``Edges`` (names of its edges, "Edge3", ...), ``Radius``,
``EdgeRadii`` (optional, one per edge in the order of Edges; empty or 0 = Radius), ``Tolerance`` (of a
fitted blend; exact blends have bound 0), ``Fallback``, ``ExactWhenPossible``:

* ExactWhenPossible = True (default): every edge ``solid.py`` supports gets the exact construction; the
  others follow ``Fallback``: "none" (default) makes the recompute fail with the reason, naming the edge
  (nothing inexact slips in unnoticed), "occ" gives them to OCC's ``BRepFilletAPI_MakeFillet`` and lists
  them in ``FallbackEdges``.
* ExactWhenPossible = False: every edge goes to OCC's fillet (Fallback is not used), e.g. to compare with the
  exact result on the same feature.  Edges of equal radius are filleted together (OCC then joins them at
  shared vertices); groups of different radii one after the other, each edge found again in the
  intermediate solid as the edge nearest its original midpoint.

Results (group *Result*, read-only): ``Valid`` (False when the last recompute failed; the shape is then the
previous one, FreeCAD's convention), ``Volume``, ``MaxTolerance`` (largest edge tolerance of the result),
``EdgeKinds`` (per edge: "exact cylinder", "exact torus", "occ fallback", "occ fillet", ...),
``FallbackEdges``, ``LargestFeasibleRadius`` (after a "radius too large" failure: the limit the blend code
reports for the edge named in ``Error``; -1 otherwise), ``EdgeReferences`` (how each edge was found on the
last recompute) and ``Error``.

**Edges by geometry** (:mod:`.references`, :func:`~.references.find_solid_edge`): each chosen edge's
signature and context on the solid is stored in ``EdgesSignature`` (with the base's name; set anew when
the user changes Base or Edges), and on every recompute the edge is found again: unchanged, renumbered (same geometry under another
name) or moved (same type, direction, adjacent faces and convexity, e.g. after a resize).  ``Edges`` is then
re-targeted and the Report view says so; an edge that cannot be found fails the recompute with a message
naming it, instead of blending another edge.

**Corner setbacks** (group *Corners*; set them with the *Corner blend options* command,
:mod:`.corner_options`): at a corner (a vertex where three blended edges end) ``blend_solid``'s ``setback``
says how far beyond the vertex ball each edge blend ends before its transition begins, and makes the corner a
spherical corner (:func:`kernel.corner.corner_blend`).  ``CornerVertices`` (points in Base's own coordinates,
without its Placement) with ``CornerSetbacks`` (one length per point; 0: as if not listed) give setbacks per
corner; ``Setback`` (0: the kernel's default) is the setback of every corner not listed.  Each point is
stored with its vertex context in ``CornerSignature`` and found again on every recompute
(:func:`~.references.find_corner`: the same point, else the corner with the same adjacent faces nearest its
old place in the bounding box, e.g. after a resize; ``CornerVertices`` is re-targeted and
``CornerReferences`` says how each was found); a point that is no longer a corner of three blended edges fails
the recompute naming it, instead of giving its setback to another corner.  Blend_solid is given one
``{"near": vertex, "setback": s}`` per corner with a setback (the corner's exact vertex, so "nearest" cannot
pick another), or the one length ``Setback`` when no corner is listed.  A setback the corner cannot take (too
short for a transition) fails with the kernel's reason.  OCC's fillet (ExactWhenPossible off, or a corner
whose edges went to the fallback) knows no setbacks: with setbacks given the first warns in the Report view,
the second fails naming the corner.

Corner results (group *Result*, read-only, one entry per corner built, in ``blend_solid``'s order):
``CornerPoints`` (vertices, Base's own coordinates), ``CornerRadii`` (three per corner, in the order of the
corner's edges), ``CornerMethods`` ("sphere", "torus", "spherical"), ``CornerExact``, ``CornerPoles``
(poles of the corner faces), ``Corners`` (one readable line each: vertex, edges, radii, method, exactness,
poles, setback).

The shape is computed in the base's own coordinates and placed with the base's Placement: the feature's
Placement follows its base (as Part's Fillet does) and is overwritten on each recompute.  A failing recompute raises from ``execute``: FreeCAD marks the feature Invalid and
leaves the document and every other object as they were; the reason (with the largest feasible radius when
it is known) is in ``Error`` and the Report view.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

import FreeCAD

from .base import FeatureTaskPanel
from .features import _HIDDEN, _OUTPUT, _RO, _add, _Proxy, ViewProviderBlendSpline, feature_kind
from .references import _resolving, corner_points, find_corner, find_solid_edge, fmt_point, local_shape

__all__ = ["FALLBACKS", "make_edge_blend", "edge_radii", "EdgeBlendFeature", "ViewProviderEdgeBlend",
           "EdgeBlendTaskPanel", "ACTIVE", "add_corner_properties"]

FALLBACKS = ["none", "occ"]

#: the edge-blend panel currently shown (for scripts and tests that drive it), or None
ACTIVE: "EdgeBlendTaskPanel | None" = None


def edge_radii(radius: float, per_edge, n: int, label: str = "EdgeBlend") -> list[float]:
    """The radius of each of ``n`` edges: ``per_edge`` (empty: ``radius`` for all; an entry 0: ``radius``)."""
    from kernel.errors import BadInputError

    values = list(per_edge or [])
    if not values:
        return [float(radius)] * n
    if len(values) != n:
        raise BadInputError(f"{label}: EdgeRadii has {len(values)} values for {n} edges (leave it empty to use "
                            "Radius for every edge)")
    out = []
    for k, r in enumerate(values):
        if r < 0:
            raise BadInputError(f"{label}: EdgeRadii[{k}] is {r:g}; a radius must be > 0 (0: use Radius)")
        out.append(float(r) if r > 0 else float(radius))
    return out


def _stored(obj) -> dict:
    """{edge name: signature} of EdgesSignature, for the current Base only."""
    if not obj.EdgesSignature:
        return {}
    data = json.loads(obj.EdgesSignature)
    base = obj.Base
    if not isinstance(data, dict) or base is None or data.get("base") != base.Name:
        return {}
    return dict(data.get("edges", {}))


def _edge_label(base, message: str) -> str:
    """solid.py names edges "edge k, the ..." (0-based index into Shape.Edges): say Base.Edge{k+1}."""
    return re.sub(r"\bedge (\d+),", lambda m: f"{base.Label}.Edge{int(m.group(1)) + 1},", message)


class EdgeBlendFeature(_Proxy):
    """Proxy of a rolling-ball blend of edges of a solid (see the module docstring)."""

    TYPE = "BlendSpline::EdgeBlend"

    def __init__(self, obj):
        super().__init__(obj)
        g = "Blend"
        _add(obj, "App::PropertyLink", "Base", g, "The solid whose edges are blended")
        _add(obj, "App::PropertyStringList", "Edges", g, "Edges of Base to blend (Edge1, Edge5, ...); re-found by "
             "their geometry when Base renumbers them")
        _add(obj, "App::PropertyString", "EdgesSignature", g, "Geometry of the chosen edges, to re-find them",
             "", _HIDDEN | _OUTPUT)
        _add(obj, "App::PropertyFloat", "Radius", g, "Ball radius (> 0)", 1.0)
        _add(obj, "App::PropertyFloatList", "EdgeRadii", g,
             "Radius per edge, in the order of Edges (empty: Radius for all; 0: Radius)")
        _add(obj, "App::PropertyFloat", "Tolerance", g, "Certified tolerance of a fitted blend (> 0; exact "
             "blends have bound 0)", 1e-6)
        _add(obj, "App::PropertyBool", "ExactWhenPossible", g,
             "True: BlendSpline's exact blend for every edge it supports, the others as Fallback says; "
             "False: OCC's fillet for every edge", True)
        if "Fallback" not in obj.PropertiesList:
            obj.addProperty("App::PropertyEnumeration", "Fallback", g,
                            "Edges the exact construction does not support: none = fail and say why, occ = OCC's "
                            "fillet (listed in FallbackEdges)")
            obj.Fallback = FALLBACKS
            obj.Fallback = "none"
        r = "Result"
        _add(obj, "App::PropertyBool", "Valid", r, "The last recompute gave a valid solid", False, _RO | _OUTPUT)
        _add(obj, "App::PropertyFloat", "Volume", r, "Volume of the result", 0.0, _RO | _OUTPUT)
        _add(obj, "App::PropertyFloat", "MaxTolerance", r, "Largest edge tolerance of the result", 0.0,
             _RO | _OUTPUT)
        _add(obj, "App::PropertyStringList", "EdgeKinds", r, "How each edge was blended", [], _RO | _OUTPUT)
        _add(obj, "App::PropertyStringList", "FallbackEdges", r, "Edges blended by OCC's fillet", [],
             _RO | _OUTPUT)
        _add(obj, "App::PropertyFloat", "LargestFeasibleRadius", r, "After a 'radius too large' failure: the "
             "largest feasible radius of the edge named in Error (-1: none or not known)", -1.0, _RO | _OUTPUT)
        _add(obj, "App::PropertyStringList", "EdgeReferences", r, "How each edge was found on the last "
             "recompute (recorded, same, renumbered, moved)", [], _RO | _OUTPUT)
        _add(obj, "App::PropertyString", "Error", "Base", "Why the last recompute failed (empty when it worked)",
             "", _RO | _OUTPUT)
        add_corner_properties(obj)

    def onDocumentRestored(self, obj):
        super().onDocumentRestored(obj)
        add_corner_properties(obj)   # a document saved before the corner options existed

    def onChanged(self, obj, prop):
        # a new choice by the user: its edges / corners are recorded as they are at the next recompute
        # CornerVertices (a vector list) is read from its own file after the XML: the document's Restoring flag,
        # not the object's Restore state, tells that apart from a user's change
        if getattr(self, "_resolving", False) or "Restore" in obj.State or getattr(obj.Document, "Restoring",
                                                                                   False):
            return
        if prop in ("Base", "Edges") and "EdgesSignature" in obj.PropertiesList and obj.EdgesSignature:
            obj.EdgesSignature = ""
        if prop in ("Base", "CornerVertices") and "CornerSignature" in obj.PropertiesList and obj.CornerSignature:
            obj.CornerSignature = ""

    def execute(self, obj):
        try:
            super().execute(obj)
        except Exception:
            obj.Valid = False
            raise

    def build(self, obj):
        from kernel.errors import BadInputError, BlendSplineError, RadiusTooLargeError

        obj.LargestFeasibleRadius = -1.0
        if not obj.Radius > 0:
            raise BadInputError(f"{obj.Label}: Radius must be > 0, got {obj.Radius}")
        if not obj.Tolerance > 0:
            raise BadInputError(f"{obj.Label}: Tolerance must be > 0, got {obj.Tolerance}")
        base = obj.Base
        if base is None:
            raise BadInputError(f"{obj.Label}: no Base solid")
        if not obj.Edges:
            raise BadInputError(f"{obj.Label}: no edges of {base.Label} selected (Edges is empty)")
        shape = local_shape(base)
        if len(shape.Solids) != 1:
            raise BadInputError(f"{obj.Label}: {base.Label} must be one solid, it has {len(shape.Solids)}")
        edges, names = self._resolve(obj, base, shape)
        radii = edge_radii(obj.Radius, obj.EdgeRadii, len(edges), obj.Label)
        setback, chosen = self._corner_setbacks(obj, base, shape, edges)
        corners = ()
        try:
            if obj.ExactWhenPossible:
                from ..solid import blend_solid

                res = blend_solid(shape, edges, radii, float(obj.Tolerance), backend="freecad",
                                  fallback=obj.Fallback, setback=setback)
                result, kinds = res.shape, [e.kind for e in res.edges]
                fallback = [f"Edge{i + 1}" for i in res.fallback_edges]  # indices into shape.Edges
                valid, volume, tol = bool(res.valid), float(res.volume), float(res.max_tolerance)
                corners = res.corners
            else:
                if setback is not None:
                    FreeCAD.Console.PrintWarning(f"{obj.Label}: ExactWhenPossible is off: OCC's fillet has no "
                                                 "corner setbacks; Setback and CornerSetbacks are not used\n")
                result = _occ_blend(shape, edges, radii)
                kinds, fallback = ["occ fillet"] * len(edges), list(names)
                valid, volume, tol = bool(result.isValid()), float(result.Volume), float(_max_tolerance(result))
        except BlendSplineError as exc:
            lim = exc.limit if isinstance(exc, RadiusTooLargeError) else None
            obj.LargestFeasibleRadius = -1.0 if lim is None else float(lim)
            msg = _edge_label(base, str(exc))
            if not base.Placement.isIdentity() and re.search(r"\(-?[0-9.]+, -?[0-9.]+, -?[0-9.]+\)", msg):
                msg += f" (points in {base.Label}'s own coordinates, without its Placement)"
            if type(exc).__name__ == "UnsupportedError" and obj.ExactWhenPossible and obj.Fallback == "none":
                msg += " (set Fallback to occ to give such edges to OCC's fillet)"
            raise type(exc)(f"{obj.Label}: {msg}", limit=exc.limit) from None
        if obj.ExactWhenPossible:
            _check_corners_built(obj, base, chosen, corners, fallback, _scale(shape))
        # during a recompute FreeCAD gives the shape the feature's Placement: take the base's first
        obj.Placement = base.Placement
        result.Placement = base.Placement
        obj.EdgeKinds = kinds
        obj.FallbackEdges = fallback
        obj.Volume = volume
        obj.MaxTolerance = tol
        _write_corner_results(obj, corners, chosen, float(obj.Setback), _scale(shape))
        obj.Valid = valid and result.isValid()
        obj.Shape = result

    def _corner_setbacks(self, obj, base, shape, edges) -> tuple[Any, list]:
        """(blend_solid's ``setback``, [(vertex now, setback)] of every corner given one in a list: the listed
        corners, and with Setback > 0 all the others; [] when ``setback`` is None or the one length Setback):
        CornerVertices found again (references.find_corner) among the corners of ``edges``; CornerVertices,
        CornerSignature and CornerReferences updated (module docstring)."""
        from kernel.errors import BadInputError

        points, values = list(obj.CornerVertices), [float(x) for x in obj.CornerSetbacks]
        default = float(obj.Setback)
        if not math.isfinite(default) or default < 0:
            raise BadInputError(f"{obj.Label}: Setback is {default:g}; it must be > 0 (0: the kernel's default)")
        if len(values) != len(points):
            raise BadInputError(f"{obj.Label}: CornerSetbacks has {len(values)} values for {len(points)} "
                                "CornerVertices (one setback per corner point)")
        for k, s in enumerate(values):
            if not math.isfinite(s) or s < 0:
                raise BadInputError(f"{obj.Label}: CornerSetbacks[{k}] is {s:g}; a setback must be > 0 "
                                    "(0: as if the corner were not listed)")
        scale = _scale(shape)
        corners = [p for p, _ in corner_points(edges, scale)]
        stored = _stored_corners(obj, len(points))
        found, sigs, hows = [], [], []
        for k, (p, s) in enumerate(zip(points, values)):
            i, ctx, how = find_corner(shape, corners, p, stored[k], f"{obj.Label} (CornerVertices[{k}])",
                                      base.Label)
            if any(j == i for j, _ in found):
                raise BadInputError(f"{obj.Label}: CornerVertices[{k}] {fmt_point(p)} and CornerVertices"
                                    f"[{[n for n, (j, _) in enumerate(found) if j == i][0]}] are the same corner "
                                    f"{fmt_point(corners[i])} now; give each corner once")
            found.append((i, s))
            sigs.append(ctx)
            moved = (corners[i] - p).Length > 1e-9 * scale
            hows.append(f"{fmt_point(corners[i])}: {how}" + (f" (was {fmt_point(p)})" if moved else ""))
            if moved and how == "moved":
                FreeCAD.Console.PrintMessage(f"{obj.Label}: {base.Label} changed; the corner chosen at "
                                             f"{fmt_point(p)} is now at {fmt_point(corners[i])}\n")
            elif moved:
                FreeCAD.Console.PrintMessage(f"{obj.Label}: CornerVertices[{k}] {fmt_point(p)} is taken for the "
                                             f"corner at {fmt_point(corners[i])}\n")
        with _resolving(obj):
            now = [FreeCAD.Vector(corners[i]) for i, _ in found]
            if now != points:
                obj.CornerVertices = now
            obj.CornerSignature = json.dumps({"base": base.Name, "corners": sigs}) if points else ""
            obj.CornerReferences = hows
        chosen = [(corners[i], s) for i, s in found if s > 0]
        if not chosen:
            return (default if default > 0 else None), []
        listed = {i for i, s in found if s > 0}
        if default > 0:   # every other corner gets Setback: blend_solid takes one form, so list them all
            chosen += [(c, default) for j, c in enumerate(corners) if j not in listed]
        return [{"near": [c.x, c.y, c.z], "setback": s} for c, s in chosen], chosen

    def _resolve(self, obj, base, shape) -> tuple[list, list[str]]:
        """The edges Edges means (references.find_solid_edge); Edges and EdgesSignature updated."""
        from kernel.errors import BadInputError

        stored = _stored(obj)
        edges, names, sigs, hows, notes = [], [], {}, [], []
        for name in obj.Edges:
            label = f"{obj.Label} ({base.Label}.{name})"
            edge, new, sig, how = find_solid_edge(shape, name, stored.get(name), label, base.Label)
            if new in names:
                raise BadInputError(f"{obj.Label}: {base.Label}.{name} and {base.Label}.{names[names.index(new)]} "
                                    f"are the same edge ({new}) now; select the edges again")
            edges.append(edge)
            names.append(new)
            sigs[new] = sig
            hows.append(f"{new}: {how}" + (f" (was {name})" if new != name else ""))
            if new != name:
                notes.append(f"{obj.Label}: {base.Label} was {'renumbered' if how == 'renumbered' else 'changed'}; "
                             f"the chosen edge {name} is now {new}")
        with _resolving(obj):
            if names != list(obj.Edges):
                obj.Edges = names
            obj.EdgesSignature = json.dumps({"base": base.Name, "edges": sigs})
            obj.EdgeReferences = hows
        for note in notes:
            FreeCAD.Console.PrintMessage(note + "\n")
        return edges, names


def add_corner_properties(obj) -> None:
    """The corner-setback inputs and the per-corner results (module docstring), where missing."""
    g = "Corners"
    _add(obj, "App::PropertyVectorList", "CornerVertices", g, "Corners (vertices where three blended edges "
         "end, in Base's own coordinates) with a setback of their own; re-found when Base changes")
    _add(obj, "App::PropertyFloatList", "CornerSetbacks", g, "Setback of each point of CornerVertices (> 0; 0: "
         "as if not listed)")
    _add(obj, "App::PropertyFloat", "Setback", g, "Setback of every corner not in CornerVertices: how far "
         "beyond the vertex ball the edge blends end (0: the kernel's default)", 0.0)
    _add(obj, "App::PropertyString", "CornerSignature", g, "Contexts of the corner points, to re-find them",
         "", _HIDDEN | _OUTPUT)
    r = "Result"
    _add(obj, "App::PropertyStringList", "CornerReferences", r, "How each point of CornerVertices was found on "
         "the last recompute (recorded, same, moved)", [], _RO | _OUTPUT)
    _add(obj, "App::PropertyVectorList", "CornerPoints", r, "Vertex of every corner built (Base's own "
         "coordinates)", [], _RO | _OUTPUT)
    _add(obj, "App::PropertyFloatList", "CornerRadii", r, "Radii of the three edges of each corner (three per "
         "corner)", [], _RO | _OUTPUT)
    _add(obj, "App::PropertyStringList", "CornerMethods", r, "Construction of each corner: sphere, torus or "
         "spherical", [], _RO | _OUTPUT)
    _add(obj, "App::PropertyBoolList", "CornerExact", r, "Every face of the corner is an exact rational patch",
         [], _RO | _OUTPUT)
    _add(obj, "App::PropertyIntegerList", "CornerPoles", r, "Poles of each corner's faces", [], _RO | _OUTPUT)
    _add(obj, "App::PropertyStringList", "Corners", r, "Each corner built: vertex, edges, radii, method, "
         "exactness, poles, setback", [], _RO | _OUTPUT)


def _scale(shape) -> float:
    return max(float(shape.BoundBox.DiagonalLength), 1e-9)


def _stored_corners(obj, n: int) -> list:
    """The stored context of each of the ``n`` corner points (None: record it), for the current Base only."""
    if not obj.CornerSignature:
        return [None] * n
    data = json.loads(obj.CornerSignature)
    base = obj.Base
    if not isinstance(data, dict) or base is None or data.get("base") != base.Name or len(data.get("corners", [])) != n:
        return [None] * n
    return list(data["corners"])


def _setback_at(chosen, vertex, scale: float) -> float | None:
    for c, s in chosen:
        if (c - vertex).Length <= 1e-9 * scale:
            return s
    return None


def _check_corners_built(obj, base, chosen, corners, fallback, scale: float) -> None:
    """Every corner given a setback was built by blend_solid (not handed to OCC's fillet, which has none)."""
    from kernel.errors import UnsupportedError

    built = [FreeCAD.Vector(*c.vertex) for c in corners]
    for c, s in chosen:
        if not any((c - v).Length <= 1e-9 * scale for v in built):
            raise UnsupportedError(
                f"{obj.Label}: the corner at {fmt_point(c)} with setback {s:g} was not built by BlendSpline (OCC's "
                f"fillet took {', '.join(f'{base.Label}.{n}' for n in fallback) or 'its edges'}, and it has no "
                "setbacks); remove its setback, or set Fallback to none to see why it is not supported")


def _write_corner_results(obj, corners, chosen, default: float, scale: float) -> None:
    lines = []
    for c in corners:
        v = FreeCAD.Vector(*c.vertex)
        s = _setback_at(chosen, v, scale)
        if s is None and default > 0:
            s = default
        lines.append(f"{fmt_point(c.vertex)}: {', '.join(f'Edge{i + 1}' for i in c.edges)}, radii "
                     f"{', '.join(f'{r:g}' for r in c.radii)}; {c.method}, {'exact' if c.exact else 'not exact'}, "
                     f"{c.poles} poles, setback {'default' if s is None else f'{s:g}'}")
    obj.CornerPoints = [FreeCAD.Vector(*c.vertex) for c in corners]
    obj.CornerRadii = [float(r) for c in corners for r in c.radii]
    obj.CornerMethods = [c.method for c in corners]
    obj.CornerExact = [bool(c.exact) for c in corners]
    obj.CornerPoles = [int(c.poles) for c in corners]
    obj.Corners = lines


def _max_tolerance(shape) -> float:
    from ..backends import get_backend
    return get_backend("freecad").max_tolerance(shape)


def _occ_blend(shape, edges, radii):
    """OCC's fillet of every edge (ExactWhenPossible = False; module docstring): one BRepFilletAPI_MakeFillet
    per radius, in the order the radii first appear."""
    import numpy as np
    from kernel.errors import UnsupportedError

    from ..backends import get_backend

    bk = get_backend("freecad")
    mids = [bk.edge_info(e)["mid"] for e in edges]
    groups: dict[float, list[int]] = {}
    for k, r in enumerate(radii):
        groups.setdefault(r, []).append(k)
    current = shape
    for n, (r, ks) in enumerate(groups.items()):
        if n == 0:
            targets = [edges[k] for k in ks]
        else:
            now = bk.edges(current)
            targets = [now[int(np.argmin([bk.distance(e, mids[k]) for e in now]))] for k in ks]
        current = bk.occ_fillet(current, targets, r)
    if not bk.is_valid(current) or bk.solid_count(current) != 1:
        raise UnsupportedError("OCC's fillet gave an invalid solid")
    return current


# ----------------------------------------------------------------------------------- view provider


class ViewProviderEdgeBlend(ViewProviderBlendSpline):
    """The blend replaces its base in the tree (claims and hides it, shows it again when deleted);
    double-click opens the task panel."""

    ICONS = dict(ViewProviderBlendSpline.ICONS, EdgeBlend="BlendSplineEdgeBlend.svg")

    def claimChildren(self):
        base = getattr(getattr(self, "Object", None), "Base", None)
        return [base] if base is not None else []

    def setEdit(self, vobj, mode=0):
        if mode != 0 or feature_kind(vobj.Object) != "EdgeBlend":
            return False
        import FreeCADGui
        FreeCADGui.Control.showDialog(EdgeBlendTaskPanel(feature=vobj.Object))
        return True

    def onDelete(self, vobj, subelements):
        base = getattr(vobj.Object, "Base", None)
        if base is not None and getattr(base, "ViewObject", None) is not None:
            base.ViewObject.Visibility = True
        return True


def make_edge_blend(base, edges, *, doc=None, **props):
    """A rolling-ball blend of ``edges`` ("EdgeN" names) of the solid ``base``; ``props`` set further
    properties (Radius, EdgeRadii, Tolerance, Fallback, ExactWhenPossible).  In the GUI the base is hidden.
    Not recomputed."""
    doc = doc or base.Document
    obj = doc.addObject("Part::FeaturePython", "EdgeBlend")
    EdgeBlendFeature(obj)
    if FreeCAD.GuiUp and getattr(obj, "ViewObject", None) is not None:
        ViewProviderEdgeBlend(obj.ViewObject)
    obj.Base = base
    obj.Edges = [edges] if isinstance(edges, str) else list(edges)
    for k, v in props.items():
        setattr(obj, k, v)
    if FreeCAD.GuiUp and getattr(base, "ViewObject", None) is not None:
        base.ViewObject.Visibility = False
    return obj


# ----------------------------------------------------------------------------------- task panel


class EdgeBlendTaskPanel(FeatureTaskPanel):
    """Panel for a new blend (``base`` and ``edges``) or for editing ``feature``: Radius, per-edge radii,
    Tolerance, Exact when possible, Fallback, Live preview; OK / Cancel (base.FeatureTaskPanel: the preview,
    failures with the largest feasible radius in the panel and the Report view, Cancel restores).  While a
    new blend fails, its base is shown instead of it."""

    TITLE = "Rolling-ball blend of edges"
    ICON = "BlendSplineEdgeBlend.svg"
    FAILURE = "Rolling-ball blend failed"
    PROPS = ("Radius", "EdgeRadii", "Tolerance", "ExactWhenPossible", "Fallback")

    def __init__(self, base=None, edges=None, feature=None):
        from PySide import QtGui

        super().__init__(feature)
        if feature is not None:
            self.base, self.edges = feature.Base, list(feature.Edges)
            radius, radii, tol = feature.Radius, list(feature.EdgeRadii), feature.Tolerance
            exact, fallback = bool(feature.ExactWhenPossible), feature.Fallback
        else:
            self.base, self.edges = base, list(edges)
            radius, radii, tol, exact, fallback = 1.0, [], 1e-6, True, "none"
        self.edges_label = QtGui.QLabel(f"{self.base.Label}: {', '.join(self.edges)}")
        self.edges_label.setWordWrap(True)
        self.layout.addRow("Edges:", self.edges_label)
        self.radius = self.line("Radius:", f"{radius:g}")
        self.radii = self.line("Per-edge radii:", ", ".join(f"{r:g}" for r in radii),
                               "Optional: one radius per edge, in the order above, separated by commas "
                               "(empty: Radius for every edge; 0: Radius)")
        self.tolerance = self.line("Tolerance:", f"{tol:g}", "Certified tolerance of a fitted blend (exact "
                                   "blends: bound 0)")
        self.exact = QtGui.QCheckBox("Exact when possible")
        self.exact.setChecked(exact)
        self.exact.setToolTip("Off: OCC's fillet for every edge")
        self.layout.addRow(self.exact)
        self.fallback = QtGui.QComboBox()
        self.fallback.addItems(FALLBACKS)
        self.fallback.setCurrentIndex(FALLBACKS.index(fallback))
        self.fallback.setToolTip("Edges the exact construction does not support: none = fail and say why, "
                                 "occ = OCC's fillet")
        self.layout.addRow("Fallback:", self.fallback)
        self.add_preview([self.radius, self.radii, self.tolerance, self.exact, self.fallback])

    def values(self) -> tuple[dict[str, Any], str | None]:
        """The properties the fields ask for, or ({}, reason)."""
        nums, bad = self.positive({"Radius": self.radius, "Tolerance": self.tolerance})
        if bad:
            return {}, bad
        text = self.radii.text().strip()
        try:
            radii = [float(t) for t in re.split(r"[,;\s]+", text) if t] if text else []
        except ValueError:
            return {}, f"Per-edge radii must be numbers separated by commas, got {text!r}"
        try:
            edge_radii(nums["Radius"], radii, len(self.edges), "Per-edge radii")
        except ValueError as exc:
            return {}, str(exc)
        return {"Radius": nums["Radius"], "EdgeRadii": radii, "Tolerance": nums["Tolerance"],
                "ExactWhenPossible": self.exact.isChecked(), "Fallback": FALLBACKS[self.fallback.currentIndex()]}, None

    def make(self, props):
        return make_edge_blend(self.base, self.edges, **props)

    def _doc(self):
        return self.base.Document

    def summary(self, obj) -> str:
        kinds = ", ".join(f"{n}: {k}" for n, k in zip(obj.Edges, obj.EdgeKinds))
        return f"{kinds}; volume {obj.Volume:.6g}" + ("" if obj.Valid else "; <b>not a valid solid</b>")

    def describe_failure(self, obj, reason: str) -> str:
        lim = obj.LargestFeasibleRadius
        if lim > 0 and "largest feasible radius" not in reason:
            reason += f"; the largest feasible radius is {lim:.12g}"
        return reason

    def after_recompute(self, obj, ok: bool) -> None:
        """A new blend that has not worked shows its base instead."""
        if self.created is None or not FreeCAD.GuiUp or getattr(self.base, "ViewObject", None) is None:
            return
        self.base.ViewObject.Visibility = not ok
        if obj.ViewObject is not None:
            obj.ViewObject.Visibility = ok

    def removing(self, obj) -> None:
        if FreeCAD.GuiUp and getattr(self.base, "ViewObject", None) is not None:
            self.base.ViewObject.Visibility = True
