"""The demo (``make demo``, ``python -m freecad_blendspline demo [--out DIR]``): a part that shows the
product, blended by our kernel, on an embedded default (no input files).

The part and its blends are declared in :mod:`freecad_blendspline.demo_part` (a plate with box
edges and corners of equal and unequal radii, a cylinder boss, a cone, a sphere cap and a pipe
tee).  The demo

1. builds the part with OCC and blends its groups with :func:`freecad_blendspline.solid.blend_solid`
   (one call per ``call`` of the groups; the groups in ``PENDING`` are left sharp);
2. writes ``DIR/demo.step`` and reads it back: one solid, BRepCheck-valid, no free edges;
3. blends the same edges with OCC's ``BRepFilletAPI_MakeFillet`` (one operation per call, on the
   unblended part, pending groups included) and measures both results the same way
   (:mod:`freecad_blendspline.demo_measure`: envelope error, G1 jump, poles; validity and time);
4. writes ``DIR/report.md`` (and the same numbers in ``DIR/report.json``), ``DIR/part.png`` (the
   shaded part, blend faces coloured) and ``DIR/deviation.png`` (the envelope error of a fitted,
   certified blend over its (u, v) domain, ours beside OCC's);
5. prints a summary and where the outputs are.

Blend faces are told apart from the part's own faces as the faces that lie on no surface of the
unblended part, and matched to the declared blend whose envelope they fit (a sphere corner: the
ball at distance r from its three planes); faces that fit none are corner patches of the corner
they touch (unequal radii), or errors shown in the report.
"""

from __future__ import annotations

import collections
import json
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from . import demo_part as dp
from .demo_measure import (_edge_face_map, envelope_errors, face_grid, face_kind, face_poles, g1_jump_deg,
                           new_faces, occ_fillet, on_surfaces)
from .progress import track

__all__ = ["run_demo", "Element", "elements_of", "assign_faces", "blend_part", "ball_sides"]

GRID = 40             # samples per direction of a face for the envelope error
MATCH = 0.01          # a face belongs to a blend when its envelope error is below MATCH * r


@dataclass
class Element:
    """One declared blend (an edge, or a corner of three blended edges) and its adjacent surfaces
    (kernel quadrics of the unblended part)."""

    group: dp.Group
    label: str
    expect: str
    point: np.ndarray            # the edge's near point, or the corner's vertex
    radii: tuple[float, ...]
    surfaces: list
    corner: bool = False

    @property
    def radius(self) -> float | None:
        """The ball radius when constant (an edge, a corner of equal radii), else None."""
        if max(self.radii) - min(self.radii) <= 1e-12 * max(self.radii):
            return self.radii[0]
        return None


def _nearest_edge(bk: Any, shape: Any, point: Sequence[float]) -> Any:
    edges = bk.edges(shape)
    return edges[int(np.argmin([bk.distance(e, point) for e in edges]))]


def elements_of(bk: Any, part: Any, groups: Sequence[dp.Group]) -> list[Element]:
    """The elements (edges, then corners, group by group) with their adjacent surfaces in ``part``."""
    lo, hi = bk.bounding_box(part)
    scale = float(np.linalg.norm(hi - lo))
    out: list[Element] = []
    for g in groups:
        for e in g.edges:
            faces = bk.edge_faces(part, _nearest_edge(bk, part, e.near))
            surfaces = [bk.face_info(f)["quadric"] for f in faces]
            if len(surfaces) != 2 or any(s is None for s in surfaces):
                raise RuntimeError(f"demo part: the edge near {e.near} ({e.label}) is not between two quadrics")
            out.append(Element(g, e.label, e.expect, np.asarray(e.near, float), (e.radius,), surfaces))
        for c in g.corners:
            faces = [f for f in bk.faces(part) if bk.distance(f, c.vertex) <= 1e-9 * scale]
            surfaces = [bk.face_info(f)["quadric"] for f in faces]
            if len(surfaces) != 3:
                raise RuntimeError(f"demo part: {len(surfaces)} faces at the corner {c.vertex} ({c.label}), not 3")
            radii = tuple(_radius_of(name) for name in c.edges)
            out.append(Element(g, c.label, c.expect, np.asarray(c.vertex, float), radii, surfaces, corner=True))
    return out


def _radius_of(label: str) -> float:
    """The radius of the declared edge ``label`` (a corner may name edges of other groups of its call)."""
    return next(e.radius for g in dp.GROUPS for e in g.edges if e.label == label)


@dataclass
class FaceMatch:
    face: Any
    envelope: float | None       # None for a corner patch (no constant radius)
    samples: int
    kind: str
    poles: tuple[int, int, int, int] | None


def assign_faces(bk: Any, faces: Sequence[Any], elements: Sequence[Element]) -> tuple[list[list[FaceMatch]], list]:
    """Per element the blend faces that belong to it (module docstring), and the faces matching none."""
    out: list[list[FaceMatch]] = [[] for _ in elements]
    unmatched = []
    for face in faces:
        _, _, pts, nrm, inside = face_grid(face, GRID)
        p, n = pts[inside], nrm[inside]
        kind = face_kind(bk, face)
        try:
            poles = face_poles(bk, face)
        except ValueError:
            poles = None
        rel = []
        for k, el in enumerate(elements):
            if el.radius is None or len(p) == 0:
                rel.append(math.inf)
                continue
            rel.append(float(envelope_errors(p, n, el.surfaces, el.radius).max()) / el.radius)
        corners = [k for k, el in enumerate(elements) if el.corner and rel[k] <= MATCH]
        edges = [k for k, el in enumerate(elements) if not el.corner and rel[k] <= MATCH]
        if corners:       # a sphere corner fits its edges' envelopes too: the corner comes first
            k = min(corners, key=lambda i: rel[i])
        elif edges:
            k = min(edges, key=lambda i: rel[i])
        else:
            patches = [k for k, el in enumerate(elements) if el.corner and el.radius is None
                       and bk.distance(face, el.point) <= 2.0 * max(el.radii)]
            if patches:
                k = min(patches, key=lambda i: bk.distance(face, elements[i].point))
                out[k].append(FaceMatch(face, None, int(len(p)), kind, poles))
                continue
            finite = [i for i in range(len(elements)) if math.isfinite(rel[i])]
            if not finite:
                unmatched.append(face)
                continue
            k = min(finite, key=lambda i: rel[i])   # the nearest fit: its (large) error is reported
        out[k].append(FaceMatch(face, rel[k] * elements[k].radius, int(len(p)), kind, poles))
    return out, unmatched


def ball_sides(bk: Any, shape: Any, edge: Any, quadrics: Sequence[Any]) -> tuple[int, int]:
    """The kernel ball sides of an edge, by the rule of :mod:`freecad_blendspline.solid` (its module
    docstring, step 2): the probe ``m + eps (n0 - n1)/|n0 - n1|`` is in the material only at a
    concave edge; the sign per face compares the quadric's outward normal with the solid's."""
    faces = bk.edge_faces(shape, edge)
    mid = bk.edge_info(edge)["mid"]
    n = [bk.face_normal(f, mid) for f in faces]
    d = n[0] - n[1]
    convex = not bk.is_inside(shape, mid + 1e-3 * d / np.linalg.norm(d))
    sign = -1 if convex else 1
    return tuple(sign * (1 if float(q.normal(mid) @ nk) > 0 else -1) for q, nk in zip(quadrics, n))  # type: ignore


# --------------------------------------------------------------------------- blending


@dataclass
class CallResult:
    name: str
    groups: list
    seconds: float
    records: list = field(default_factory=list)   # EdgeBlend per edge (ours), in the call's edge order
    corners: list = field(default_factory=list)   # CornerRecord per corner built (ours)
    error: str | None = None
    valid: bool | None = None
    solids: int | None = None
    shape: Any = None


def _call_edges(groups: Sequence[dp.Group]) -> list[dp.Edge]:
    return [e for g in groups for e in g.edges]


class _Transfer:
    """The blending backend: OCP directly, or FreeCAD's Part through BREP files (the part is built
    and measured in OCP)."""

    def __init__(self, name: str, ocp: Any) -> None:
        from .backends import get_backend
        self.ocp = ocp
        self.bk = ocp if name == "ocp" else get_backend(name)
        self._dir = None if self.bk is ocp else tempfile.TemporaryDirectory(prefix="blendspline-demo-")

    def to_native(self, shape: Any) -> Any:
        if self.bk is self.ocp:
            return shape
        path = os.path.join(self._dir.name, "in.brep")
        self.ocp.write_brep(shape, path)
        return self.bk.read_brep(path)

    def from_native(self, shape: Any) -> Any:
        if self.bk is self.ocp:
            return shape
        path = os.path.join(self._dir.name, "out.brep")
        self.bk.write_brep(shape, path)
        return self.ocp.read_brep(path)

    def close(self) -> None:
        if self._dir is not None:
            self._dir.cleanup()


def blend_part(part: Any, groups: Sequence[dp.Group], backend: str = "ocp",
               progress: str = "blending") -> tuple[Any, list[CallResult]]:
    """Blend ``groups`` of ``part`` (an OCP solid) call by call with ``blend_solid``; (result, calls).
    A call that raises stops the demo (RuntimeError naming the call and the error)."""
    from .backends import get_backend
    from .solid import blend_solid

    import scipy.interpolate  # noqa: F401  (imported lazily by the kernel: not to be timed in the first blend)

    ocp = get_backend("ocp")
    transfer = _Transfer(backend, ocp)
    try:
        current = transfer.to_native(part)
        results = []
        for name, members in track(dp.calls(list(groups)), progress):
            edges = _call_edges(members)
            t0 = time.perf_counter()
            try:
                res = blend_solid(current, [{"near": list(e.near)} for e in edges], [e.radius for e in edges],
                                  tolerance=dp.TOLERANCE, backend=transfer.bk)
            except Exception as exc:
                raise RuntimeError(f"the demo's blend {name!r} ({', '.join(e.label for e in edges)}) failed: "
                                   f"{type(exc).__name__}: {exc}") from exc
            seconds = time.perf_counter() - t0
            current = res.shape
            results.append(CallResult(name, members, seconds, list(res.edges), list(getattr(res, "corners", ())),
                                      valid=bool(res.valid), solids=1))
        return transfer.from_native(current), results
    finally:
        transfer.close()


def occ_calls(bk: Any, part: Any, groups: Sequence[dp.Group]) -> list[CallResult]:
    """OCC's fillet of each call's edges on the unblended part (its validity by BRepCheck)."""
    results = []
    for name, members in track(dp.calls(list(groups)), "OCC's fillet"):
        edges = _call_edges(members)
        pairs = [(_nearest_edge(bk, part, e.near), e.radius) for e in edges]
        t0 = time.perf_counter()
        shape, error = occ_fillet(part, pairs)
        seconds = time.perf_counter() - t0
        valid = solids = None
        if shape is not None:
            valid, solids = bool(bk.is_valid(shape)), int(bk.solid_count(shape))
        results.append(CallResult(name, members, seconds, error=error, valid=valid, solids=solids, shape=shape))
    return results


# --------------------------------------------------------------------------- measuring


def _fmt_e(x: float | None) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.1e}"


def _kinds_text(matches: Sequence[FaceMatch]) -> str:
    counts = collections.Counter(m.kind for m in matches)
    return ", ".join(f"{n} {k}" if n > 1 else k for k, n in counts.items()) if counts else "-"


def _side(bk: Any, shape: Any, matches: Sequence[FaceMatch], emap: Any, el: Element, blend_faces: Sequence[Any],
          scale: float) -> dict:
    """One side's (ours or OCC's) numbers for one element; G1 across the edges to the element's
    surfaces and to other blend faces (an end cap is cut at a sharp edge by design)."""
    def tangent(f: Any) -> bool:
        return any(f.IsSame(b) for b in blend_faces) or on_surfaces(f, el.surfaces, scale)

    env = [m.envelope for m in matches if m.envelope is not None]
    return {
        "faces": [m.kind for m in matches],
        "poles": [None if m.poles is None else list(m.poles) for m in matches],
        "envelope_error": max(env) if env else None,
        "samples": int(sum(m.samples for m in matches if m.envelope is not None)),
        "g1_jump_deg": max((g1_jump_deg(shape, m.face, emap=emap, neighbour=tangent) for m in matches),
                           default=None),
    }


def _certificate(record: Any, exact: bool, kind: str, measured: float | None, samples: int) -> dict:
    """The certificate of one of our blends: solid.py's own when its record carries one, else for an
    exact face bound 0 and the envelope error measured here."""
    cert = getattr(record, "certificate", None) if record is not None else None
    if cert is not None:
        data = cert.to_dict() if hasattr(cert, "to_dict") else dict(cert)
        return {"bound": data.get("bound"), "measured": data.get("measured"), "method": data.get("method"),
                "source": "blend_solid"}
    if exact:
        return {"bound": 0.0, "measured": measured,
                "method": f"exact: the analytic envelope (bound 0); measured: envelope error at {samples} points",
                "source": "demo"}
    return {"bound": None, "measured": measured,
            "method": "blend_solid reports no certificate for this blend; measured here: envelope error",
            "source": "demo"}


def _corner_record(call: CallResult, el: Element) -> Any:
    """blend_solid's record of the corner at the element's vertex, if it reports corners."""
    near = [c for c in call.corners if np.linalg.norm(np.asarray(c.vertex) - el.point) <= 1e-6]
    return near[0] if near else None


def _our_kind(el: Element, record: Any, matches: Sequence[FaceMatch]) -> tuple[str, bool]:
    analytic = all(m.kind in ("plane", "cylinder", "cone", "sphere", "torus") for m in matches)
    if el.corner and record is not None:   # blend_solid's CornerRecord
        return f"{record.method} corner ({_kinds_text(matches)})", bool(record.exact)
    if el.corner:
        if matches and all(m.kind == "sphere" for m in matches):
            return "sphere corner", True
        return f"corner ({_kinds_text(matches)})", bool(matches) and analytic
    if record is None:
        return _kinds_text(matches), bool(matches) and analytic
    kind = str(record.kind)
    exact = getattr(record, "exact", None)
    return kind, exact if isinstance(exact, bool) else kind.startswith("exact")


def measure(bk: Any, part: Any, ours: Any, our_calls: Sequence[CallResult], occ: Sequence[CallResult],
            groups_active: Sequence[dp.Group]) -> tuple[list[dict], dict]:
    """Per element (every declared blend) its row: ours (when blended) and OCC's, measured alike."""
    lo, hi = bk.bounding_box(part)
    scale = float(np.linalg.norm(hi - lo))
    elements = elements_of(bk, part, dp.GROUPS)
    active = {g.name for g in groups_active}
    # ours: the blend faces of the final solid, matched to the active elements
    act = [el for el in elements if el.group.name in active]
    our_faces = new_faces(bk, part, ours, scale)
    our_match, our_unmatched = assign_faces(bk, our_faces, act)
    our_emap = _edge_face_map(ours)
    by_call = {c.name: c for c in our_calls}
    rows = []
    ours_by_label = {el.label: m for el, m in zip(act, our_match)}
    occ_by_label: dict[str, list[FaceMatch]] = {}
    for call_name, members in track(dp.calls(list(dp.GROUPS)), "measuring"):
        occ_call = next(c for c in occ if c.name == call_name)
        call_elements = [el for el in elements if el.group in members]
        occ_side_matches: list[list[FaceMatch]] = [[] for _ in call_elements]
        occ_faces: list = []
        if occ_call.shape is not None:
            occ_faces = new_faces(bk, part, occ_call.shape, scale)
            occ_side_matches, _ = assign_faces(bk, occ_faces, call_elements)
            occ_emap = _edge_face_map(occ_call.shape)
        for el, occ_m in zip(call_elements, occ_side_matches):
            occ_by_label[el.label] = occ_m
            row = {"group": el.group.name, "blend": el.label, "radii": list(el.radii), "expect": el.expect,
                   "corner": el.corner}
            if el.group.name in active:
                call = by_call[el.group.call_name]
                matches = ours_by_label[el.label]
                record = _corner_record(call, el) if el.corner else None
                if not el.corner:
                    edges = _call_edges(call.groups)
                    record = call.records[[e.label for e in edges].index(el.label)]
                kind, exact = _our_kind(el, record, matches)
                side = _side(bk, ours, matches, our_emap, el, our_faces, scale)
                side.update(status="blended", kind=kind, exact=exact, seconds=call.seconds,
                            call=call.name, call_edges=len(_call_edges(call.groups)),
                            certificate=_certificate(record, exact, kind, side["envelope_error"], side["samples"]))
                row["ours"] = side
            else:
                row["ours"] = {"status": "not blended (pending)"}
            if occ_call.shape is None:
                row["occ"] = {"status": f"failed: {occ_call.error}", "seconds": occ_call.seconds}
            else:
                side = _side(bk, occ_call.shape, occ_m, occ_emap, el, occ_faces, scale)
                side.update(status="blended", valid=bool(occ_call.valid and occ_call.solids == 1),
                            seconds=occ_call.seconds, call=occ_call.name,
                            call_edges=len(_call_edges(occ_call.groups)))
                row["occ"] = side
            rows.append(row)
    extra = {"unmatched_faces": len(our_unmatched), "our_faces": our_faces, "ours": ours_by_label,
             "occ": occ_by_label}
    return rows, extra


# --------------------------------------------------------------------------- the deviation plot


def _deviation_panels(bk: Any, part: Any, rows: Sequence[dict], matched: dict,
                      active: Sequence[dp.Group]) -> tuple[list[dict], str, dict]:
    """The panels of the deviation plot: a fitted blend of the part (ours, in the part when it is
    blended, else the kernel's blend of the same two surfaces) and OCC's fillet of the same edge
    (``matched``: the faces per blend label, ``measure``'s extra)."""
    from kernel.rolling_ball import rolling_ball_blend

    elements = elements_of(bk, part, dp.GROUPS)
    active_names = {g.name for g in active}
    fitted = [el for el in elements if not el.corner and el.expect.startswith("fitted")]
    if not fitted:
        raise RuntimeError("the demo part declares no fitted blend to plot")
    el = next((e for e in fitted if e.group.name in active_names), fitted[0])
    info: dict = {"blend": el.label, "radius": el.radii[0]}
    if el.group.name in active_names:
        mine = matched["ours"][el.label]
        if not mine:
            raise RuntimeError(f"{el.label}: no blend face in the part")
        face = max(mine, key=lambda m: m.envelope or 0.0).face
        source = "ours, in the part"
        cert = next(r for r in rows if r["blend"] == el.label)["ours"]["certificate"]
        info.update(source=source, bound=cert["bound"], measured=cert["measured"], method=cert["method"])
        along = None
    else:
        lo, hi = bk.bounding_box(part)
        edge = _nearest_edge(bk, part, el.point)
        sides = ball_sides(bk, part, edge, el.surfaces)
        pad = 2.0 * el.radii[0]
        t0 = time.perf_counter()
        blend = rolling_ball_blend(el.surfaces, el.radii[0], sides, bounds=(lo - pad, hi + pad),
                                   near=bk.edge_info(edge)["mid"], tolerance=dp.TOLERANCE, with_max_radius=False)
        seconds = time.perf_counter() - t0
        bf = max(blend.faces, key=lambda f: f.surface.shape[0] * f.surface.shape[1])
        face = bk.face_from_surface(bf.surface)
        source = "ours: the kernel's blend of the two surfaces (not yet in the part: pending)"
        c = blend.certificate
        info.update(source=source, bound=c.bound, measured=c.measured, method=c.method, seconds=seconds,
                    kind=bf.kind, exact=bf.exact, poles=list(bf.surface.shape), degree=list(bf.surface.degree))
        along = "v" if bf.across == "u" else "u"
    panels = [_panel(face, el, f"{source}\n{face_kind(bk, face)}, poles {_pole_str(bk, face)}", along)]
    theirs = matched["occ"].get(el.label) or []
    if theirs:
        worst = max(theirs, key=lambda m: m.envelope or 0.0)
        panels.append(_panel(worst.face, el, f"OCC's fillet (BRepFilletAPI_MakeFillet), its worst face of "
                                              f"{len(theirs)}\n{worst.kind}, poles {_pole_str(bk, worst.face)}", None))
        info["occ_envelope_error"] = worst.envelope
    return panels, el.label, info


def _pole_str(bk: Any, face: Any) -> str:
    try:
        nu, nv, du, dv = face_poles(bk, face)
    except ValueError:
        return "-"
    return f"{nu}x{nv}, degree ({du}, {dv})"


def _panel(face: Any, el: Element, title: str, along: str | None) -> dict:
    us, vs, pts, nrm, inside = face_grid(face, 64)
    err = np.full(inside.shape, np.nan)
    err[inside] = envelope_errors(pts[inside], nrm[inside], el.surfaces, el.radii[0])
    worst = float(np.nanmax(err))
    return {"u": us, "v": vs, "error": err, "title": f"{title}\nlargest envelope error {worst:.2e}",
            "along": along, "max": worst}


# --------------------------------------------------------------------------- report


def _fmt_s(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def _fmt_deg(x: float | None) -> str:
    return "-" if x is None else f"{x:.1e}"


def _radii_text(radii: Sequence[float]) -> str:
    return " / ".join(f"{r:g}" for r in radii)


def _poles_of(side: dict) -> str:
    poles = side.get("poles") or []
    return " + ".join("-" if p is None else f"{p[0]}x{p[1]}" for p in poles) or "-"


def write_report_md(path: str, summary: dict, rows: Sequence[dict], deviation: dict) -> None:
    L, W, T = dp.PLATE
    lines = [
        "# freecad-blendspline demo: a blended part",
        "",
        f"The part: a plate {L:g} x {W:g} x {T:g} with a cylinder boss, a cone frustum, a sphere cap and a pipe tee "
        "(an R 5 post with an R 3 branch), its top and vertical box edges and corners blended with equal radii "
        "(front: sphere corners) and unequal radii (back: a (1, 2, 3) and a (1, 1, 3) corner). Blended by "
        "`freecad_blendspline.solid.blend_solid` (the groups in `freecad_blendspline/demo_part.py`), side by side "
        "with OCC's fillet (`BRepFilletAPI_MakeFillet` through OCP) on the same edges of the same unblended part.",
        "",
        f"- **demo.step**: {summary['step']['text']}",
        f"- blends: {summary['blended']} of {summary['declared']} declared blends in {summary['calls']} "
        f"`blend_solid` calls, {summary['blend_seconds']:.2f} s (backend {summary['backend']}); tolerance "
        f"{dp.TOLERANCE:g}; worst envelope error of our blends {_fmt_e(summary['worst_envelope'])}, worst G1 jump "
        f"{_fmt_deg(summary['worst_g1_deg'])} deg",
        f"- OCC's fillet of the same {summary['occ_all']['edges']} edges in one operation: "
        f"{summary['occ_all']['text']}",
        f"- pending (built into the part, not blended yet): "
        f"{', '.join(summary['pending']) if summary['pending'] else 'none'}",
        f"- whole demo: {summary['total_seconds']:.1f} s ("
        + ", ".join(f"{k} {v:.1f} s" for k, v in summary["phases"].items()) + ")",
        "",
        "## Our blends",
        "",
        "| group | blend | r | kind | exact / certified | certificate bound | measured | method | faces | poles "
        "| time (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        o = r["ours"]
        if o["status"] != "blended":
            lines.append(f"| {r['group']} | {r['blend']} | {_radii_text(r['radii'])} | {o['status']} "
                         f"| - | - | - | - | - | - | - |")
            continue
        c = o["certificate"]
        t = _fmt_s(o["seconds"]) + (f" (one call, {o['call_edges']} edges)" if o["call_edges"] > 1 else "")
        lines.append(f"| {r['group']} | {r['blend']} | {_radii_text(r['radii'])} | {o['kind']} "
                     f"| {'exact' if o['exact'] else 'certified'} | {_fmt_e(c['bound'])} | {_fmt_e(c['measured'])} "
                     f"| {c['method']} | {', '.join(o['faces']) or '-'} | {_poles_of(o)} | {t} |")
    lines += [
        "",
        "## Side by side: ours and OCC's fillet on the same edges",
        "",
        "Both measured the same way (below). OCC: one `BRepFilletAPI_MakeFillet` per call on the unblended "
        "part, pending groups included; its validity is BRepCheck's of that result (one solid).",
        "",
        "| blend | r | ours: envelope error | OCC: envelope error | ours: G1 jump (deg) | OCC: G1 jump (deg) "
        "| ours: valid | OCC: valid | ours: faces, poles | OCC: faces, poles | ours: s | OCC: s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        o, c = r["ours"], r["occ"]
        ob = o["status"] == "blended"
        cb = c["status"] == "blended"
        lines.append(
            f"| {r['blend']} | {_radii_text(r['radii'])} "
            f"| {_fmt_e(o['envelope_error']) if ob else o['status']} "
            f"| {_fmt_e(c['envelope_error']) if cb else c['status']} "
            f"| {_fmt_deg(o['g1_jump_deg']) if ob else '-'} | {_fmt_deg(c['g1_jump_deg']) if cb else '-'} "
            f"| {'yes' if ob and summary['step']['ok'] else '-'} | {('yes' if c['valid'] else 'NO') if cb else 'no'} "
            f"| {(', '.join(o['faces']) + ': ' + _poles_of(o)) if ob else '-'} "
            f"| {(', '.join(c['faces']) + ': ' + _poles_of(c)) if cb and c['faces'] else '-'} "
            f"| {_fmt_s(o['seconds']) if ob else '-'} | {_fmt_s(c['seconds'])} |")
    lines += ["", "## Pending", ""]
    if summary["pending"]:
        for g in dp.pending_groups(tuple(summary["pending"])):
            lines.append(f"- **{g.name}** ({g.feature}): not blended (pending): "
                         + ", ".join(f"{e.label} r {e.radius:g}" for e in g.edges)
                         + (("; corners " + ", ".join(c.label for c in g.corners)) if g.corners else "")
                         + ". The edges are sharp in demo.step; OCC's fillet of them is in the table above.")
    else:
        lines.append("None: every declared blend is in demo.step.")
    lines += [
        "",
        "## Deviation plot (deviation.png)",
        "",
        f"{deviation['blend']} (r {deviation['radius']:g}): {deviation['source']}; certificate bound "
        f"{_fmt_e(deviation.get('bound'))}, measured {_fmt_e(deviation.get('measured'))} ({deviation.get('method')})"
        + (f"; {deviation['kind']}, poles {deviation['poles'][0]}x{deviation['poles'][1]}, "
           f"{deviation['seconds']:.3f} s" if "kind" in deviation else "")
        + (f"; OCC's fillet: envelope error {_fmt_e(deviation['occ_envelope_error'])}"
           if deviation.get("occ_envelope_error") is not None else "") + ".",
        "",
        "## How it is measured",
        "",
        f"- Envelope error: on a {GRID} x {GRID} grid of each blend face's (u, v) domain, at the points inside the "
        "face, the point p and unit normal n by OCC (`BRepAdaptor_Surface::D1`); the ball centre p + s r n must be "
        "at distance r from each adjacent analytic surface of the unblended part (two for an edge, three for a "
        "sphere corner): error max | distance - r |, by the exact distances of the kernel's quadrics; s = +-1 "
        "chosen per face. A blend's error is the largest over its faces. Corner patches of unequal radii have no "
        "constant r: G1 only.",
        "- G1 jump: along each edge of a blend face between two faces, at 9 points, the angle between the two "
        "faces' normals (`BRepGProp_Face::Normal` at the edge's pcurves).",
        "- Poles: of a B-spline face its pole grid; of an analytic face the pole grid of its exact rational NURBS "
        "(`Quadric.to_nurbs` over the face's (u, v) bounds).",
        "- Blend faces are the faces on no surface of the unblended part, matched to the declared blend whose "
        f"envelope they fit (error below {MATCH:g} r).",
        "- Times: ours, each `blend_solid` call (the blend, the face splitting and sewing, its validity checks); "
        "OCC, `BRepFilletAPI_MakeFillet.Build` on the call's edges.",
        "",
        "## Files",
        "",
    ]
    lines += [f"- {name}: {text}" for name, text in summary["files"]]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")


def _face_classes(bk: Any, shape: Any, blend: Sequence[Any], exact_faces: Sequence[Any] = ()) -> list[str]:
    """Per face of ``shape``: "exact" for a blend face of an exact blend (``exact_faces``, from the
    records; an analytic face otherwise), "fitted" for the other blend faces, else "part"."""
    out = []
    for f in bk.faces(shape):
        if any(f.IsSame(b) for b in blend):
            exact = any(f.IsSame(e) for e in exact_faces) or bk.face_info(f)["surface"] != "bspline"
            out.append("exact" if exact else "fitted")
        else:
            out.append("part")
    return out


def run_demo(out_dir: str = "out", backend: str = "ocp", pending: tuple[str, ...] | None = None) -> int:
    """Run the demo (module docstring); 0 when the blended part is one valid closed solid and every
    blend meets the tolerance, else 1."""
    from .backends import get_backend
    from .demo_render import plot_deviation, render_part

    t_start = time.perf_counter()
    pending = dp.PENDING if pending is None else tuple(pending)
    active, waiting = dp.active_groups(pending), dp.pending_groups(pending)
    bk = get_backend("ocp")
    os.makedirs(out_dir, exist_ok=True)
    paths = {k: os.path.join(out_dir, k) for k in ("demo.step", "report.md", "report.json", "part.png",
                                                   "deviation.png")}
    phases: dict[str, float] = {}
    mark = [time.perf_counter()]

    def phase(name: str) -> None:
        now = time.perf_counter()
        phases[name] = now - mark[0]
        mark[0] = now

    part = dp.build_part()
    phase("part")
    try:
        blended, our_calls = blend_part(part, active, backend)
    except RuntimeError as exc:
        print(f"blendspline demo: {exc}", file=sys.stderr)
        return 1
    phase("our blends")
    occ = occ_calls(bk, part, dp.GROUPS)
    occ_all_edges = _call_edges(active)
    t0 = time.perf_counter()
    occ_all, occ_all_error = occ_fillet(part, [(_nearest_edge(bk, part, e.near), e.radius) for e in occ_all_edges])
    occ_all_seconds = time.perf_counter() - t0
    phase("OCC's fillets")

    bk.write_step(blended, paths["demo.step"])
    back = bk.read_step(paths["demo.step"])
    step = {"valid": bool(bk.is_valid(back)), "solids": int(bk.solid_count(back)),
            "free_edges": int(bk.free_edges(back)), "max_tolerance": float(bk.max_tolerance(back)),
            "faces": dict(sorted(collections.Counter(bk.face_info(f)["surface"] for f in bk.faces(back)).items()))}
    step["ok"] = step["valid"] and step["solids"] == 1 and step["free_edges"] == 0
    step["volume"] = float(bk.volume(back)) if step["solids"] == 1 else None
    step["text"] = (f"read back {'valid' if step['valid'] else 'INVALID'} (BRepCheck), {step['solids']} solid(s), "
                    f"{step['free_edges']} free edges ({'closed' if step['free_edges'] == 0 else 'open'}), "
                    f"volume {step['volume']:.6g}, largest edge tolerance {step['max_tolerance']:.2g}; faces: "
                    + ", ".join(f"{n} {k}" for k, n in step["faces"].items()))
    phase("STEP")

    rows, extra = measure(bk, part, back, our_calls, occ, active)
    phase("measuring")
    ours_rows = [r["ours"] for r in rows if r["ours"]["status"] == "blended"]
    env = [o["envelope_error"] for o in ours_rows if o["envelope_error"] is not None]
    g1 = [o["g1_jump_deg"] for o in ours_rows if o["g1_jump_deg"] is not None]
    worst_env = max(env) if env else None
    missing = [r["blend"] for r in rows if r["ours"]["status"] == "blended" and not r["ours"]["faces"]]

    for picture in track(("part.png", "deviation.png"), "pictures"):
        if picture == "part.png":
            exact_faces = [m.face for row in rows if row.get("ours", {}).get("exact")
                           for m in extra["ours"].get(row["blend"], [])]
            n_tri = render_part(back, _face_classes(bk, back, extra["our_faces"], exact_faces), paths["part.png"],
                                "freecad-blendspline demo: plate, boss, cone, sphere cap, pipe tee and box corners",
                                note=("pending, not blended yet: " + ", ".join(g.name for g in waiting))
                                if waiting else "")
        else:
            panels, label, deviation = _deviation_panels(bk, part, rows, extra, active)
            plot_deviation(panels, paths["deviation.png"],
                           f"{label} (r {deviation['radius']:g}): envelope error over the blend's (u, v) domain")

    occ_all_text = (f"failed ({occ_all_error})" if occ_all is None else
                    f"{'valid' if bk.is_valid(occ_all) else 'INVALID'} (BRepCheck), "
                    f"{bk.solid_count(occ_all)} solid(s), {bk.free_edges(occ_all)} free edges, {occ_all_seconds:.3f} s")
    summary = {
        "backend": backend, "step": step, "declared": len(rows), "blended": len(ours_rows),
        "calls": len(our_calls), "blend_seconds": sum(c.seconds for c in our_calls),
        "worst_envelope": worst_env, "worst_g1_deg": max(g1) if g1 else None,
        "pending": [g.name for g in waiting], "unmatched_faces": extra["unmatched_faces"],
        "occ_all": {"edges": len(occ_all_edges), "text": occ_all_text,
                    "valid": None if occ_all is None else bool(bk.is_valid(occ_all)), "seconds": occ_all_seconds},
        "files": [("demo.step", "the blended part (STEP, one solid)"),
                  ("report.md", "this report"), ("report.json", "the same numbers, machine-readable"),
                  ("part.png", f"the part, shaded ({n_tri} triangles by BRepMesh_IncrementalMesh; blend faces "
                               "coloured)"),
                  ("deviation.png", f"envelope error of {label} over its (u, v) domain, ours and OCC's")],
    }
    phase("pictures")
    summary["phases"] = phases
    summary["total_seconds"] = time.perf_counter() - t_start
    write_report_md(paths["report.md"], summary, rows, deviation)
    with open(paths["report.json"], "w", encoding="utf-8") as fh:
        json.dump({"format": "blendspline-demo/2", "summary": summary, "blends": rows, "deviation": {
            k: v for k, v in deviation.items()}}, fh, indent=2, default=_json_default)

    ok = (step["ok"] and not missing and extra["unmatched_faces"] == 0
          and all(e <= dp.TOLERANCE for e in env))
    _print_summary(rows, summary, paths, missing, ok)
    return 0 if ok else 1


def _json_default(x: Any) -> Any:
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON: {type(x).__name__}")


def _print_summary(rows: Sequence[dict], summary: dict, paths: dict, missing: list, ok: bool) -> None:
    print("freecad-blendspline demo: a plate with a cylinder boss, a cone, a sphere cap, a pipe tee and box corners")
    print(f"blended by our kernel (blend_solid, {summary['calls']} calls, {summary['blend_seconds']:.2f} s), "
          f"beside OCC's fillet on the same edges\n")
    head = ("blend", "r", "ours", "envelope ours", "envelope OCC", "G1 deg ours", "G1 deg OCC")
    table = [head]
    for r in rows:
        o, c = r["ours"], r["occ"]
        ob, cb = o["status"] == "blended", c["status"] == "blended"
        table.append((r["blend"], _radii_text(r["radii"]),
                      (o["kind"] + (" (exact)" if o["exact"] else " (certified)")) if ob else "pending",
                      _fmt_e(o["envelope_error"]) if ob else "-", _fmt_e(c["envelope_error"]) if cb else "failed",
                      _fmt_deg(o["g1_jump_deg"]) if ob else "-", _fmt_deg(c["g1_jump_deg"]) if cb else "-"))
    widths = [max(len(str(row[i])) for row in table) for i in range(len(head))]
    for k, row in enumerate(table):
        print("  ".join(str(x).ljust(w) for x, w in zip(row, widths)).rstrip())
        if k == 0:
            print("  ".join("-" * w for w in widths))
    print(f"\ndemo.step: {summary['step']['text']}")
    if summary["pending"]:
        print("pending (built, not blended yet): " + ", ".join(summary["pending"]))
    if missing:
        print("ERROR: no blend face found for " + ", ".join(missing))
    if summary["unmatched_faces"]:
        print(f"ERROR: {summary['unmatched_faces']} new faces match no declared blend")
    print(f"{'all blends within' if ok else 'NOT all blends within'} tolerance {dp.TOLERANCE:g}; "
          f"demo took {summary['total_seconds']:.1f} s\n")
    print("outputs:")
    for name in ("demo.step", "report.md", "report.json", "part.png", "deviation.png"):
        print(f"  {os.path.abspath(paths[name])}")
