"""Rolling-ball blend between two faces: the parametric feature, the Max-radius query, their commands
and the task panel.

* **RollingBall** (:func:`make_rolling_ball`): ``Faces`` is a LinkSubList naming two faces (of one solid or
  of two objects).  Each face must be a natural quadric (FreeCAD backend ``face_info``); the blend is
  ``kernel.rolling_ball.rolling_ball_blend`` of the two quadrics with ``Radius`` and ``Tolerance`` and the
  ball side from ``BallSide``.  The shape is a compound of the blend faces (exact tori/cylinders/pipes where
  the configuration allows, else certified fitted B-splines) on their natural bounds; trimming and sewing
  into the solid is not done here.  Read-only outputs: Configuration, Exact, CertificateBound/Measured/
  Method, MaxRadius (-1: no limit, or not known), MaxRadiusInfo, Poles (n_u, n_v per face), BallSides.
* **Ball side** ("Auto", or the kernel's side per quadric as "+1 -1" etc.).  Auto: if the faces share an
  edge of one solid the ball sits in the wedge narrower than a half turn, i.e. inside the material at a
  convex edge and outside at a concave one.  At the shared edge's midpoint ``m`` with the solid's outward
  normals n0, n1 (``Face.normalAt``, which follows the face orientation) the probe
  ``m + h (n0 - n1) / |n0 - n1|`` lies outside face 0's tangent half-space and inside face 1's, so it is
  in the material (``Shape.isInside``) only at a concave edge (material = union of the two sides there).
  The solid-side choice c (+1 outside, -1 inside) becomes the kernel side ``c * sign(n_k . q_k.normal(m))``
  on each quadric (whose own outward normal may be the opposite of the solid's).  Without a shared edge
  Auto takes c = +1 (outward) on both faces.
* **Bounds** passed to the kernel: the bounding box of the two faces grown by the radius (ball centres
  of contacts on the faces lie in it); ``near`` is the shared edge's midpoint, when there is one, so the
  spine component at that edge is chosen.  An extrusion blend (e.g. two planes) therefore runs over the
  box, up to a radius beyond the faces' ends.
* **MaxRadius** is the kernel's ``max_radius`` without bounds for the exact revolution / extrusion
  configurations (a property of the two surfaces and the side; None = no limit), with the blend's bounds
  for the conic one, and not known for the general (fitted) case.

The faces are re-found by geometry signature (``references.find_element``, one per face), so an
upstream renumbering re-targets the links.  A failing recompute raises from ``execute`` (FreeCAD marks the
feature Invalid, keeps the document and every other object); the reason is in ``Error`` and the Report
view and names the largest feasible radius when the kernel knows it.

Commands (registered only when the GUI is up): ``BlendSpline_RollingBall`` (exactly two faces selected:
opens :class:`RollingBallTaskPanel`; or edges of one solid: opens the edge blend's panel,
:class:`.edge_blend.EdgeBlendTaskPanel`) and ``BlendSpline_MaxRadius`` (one edge between two quadric faces of
a solid, or two faces; prints :func:`max_feasible_radius` to the Report view and shows it in a box).
"""

from __future__ import annotations

import json
from typing import Any

import FreeCAD

from .features import _Proxy, _add, _RO, _HIDDEN, _OUTPUT, ViewProviderBlendSpline, feature_kind
from .base import Command, TaskPanel, recompute_failed, selected_subs, selection
from .references import _resolving, find_element

__all__ = ["BALL_SIDES", "make_rolling_ball", "face_links", "blend_inputs", "max_feasible_radius",
           "edge_faces", "RollingBallFeature", "ViewProviderRollingBall", "RollingBallTaskPanel",
           "RollingBallCommand", "MaxRadiusCommand", "COMMANDS"]

BALL_SIDES = ["Auto", "+1 +1", "+1 -1", "-1 +1", "-1 -1"]
_QUADRIC_SURFACES = ("Plane", "Cylinder", "Cone", "Sphere", "Toroid")


# ----------------------------------------------------------------------------------- references


def face_links(obj) -> list[tuple[Any, str]]:
    """obj.Faces flattened to [(object, "FaceN")] in order (FreeCAD groups the subs of one object)."""
    out = []
    for base, subs in obj.Faces or []:
        for s in ([subs] if isinstance(subs, str) else list(subs)) or [""]:
            out.append((base, s))
    return out


def _resolve_faces(obj) -> list:
    """The faces obj.Faces means, each checked against its entry of FacesSignature (a JSON list) by
    references.find_element; renumbered faces re-target the links (said in the Report view)."""
    links = face_links(obj)
    stored = json.loads(obj.FacesSignature) if obj.FacesSignature else []
    stored += [None] * (len(links) - len(stored))
    faces, names, sigs, notes = [], [], [], []
    for (base, sub), sig in zip(links, stored):
        if base is None:
            from kernel.errors import BadInputError
            raise BadInputError(f"{obj.Label}: a face link is empty")
        face, new, now, note = find_element(base.Shape, "Face", sub or "Face1", sig, obj.Label, base.Label)
        faces.append(face)
        names.append(new)
        sigs.append(now)
        if note:
            notes.append(note)
    with _resolving(obj):
        if names != [s for _, s in links]:
            obj.Faces = [(b, n) for (b, _), n in zip(links, names)]
        obj.FacesSignature = json.dumps(sigs)
    for note in notes:
        FreeCAD.Console.PrintMessage(note + "\n")
    return faces


# ----------------------------------------------------------------------------------- set-up


def _vec(p) -> Any:
    import numpy as np
    return np.array([float(p.x), float(p.y), float(p.z)])


def _shared_edge(shape, f0, f1):
    """The longest non-degenerate edge of both faces (same shape), or None."""
    common = [e for e in f0.Edges if not e.Degenerated and any(e.isSame(g) for g in f1.Edges)]
    return max(common, key=lambda e: e.Length) if common else None


def _solid_of(shape, face):
    for s in shape.Solids:
        if any(face.isSame(f) for f in s.Faces):
            return s
    return None


def _outward(face, point):
    """The solid's outward unit normal of face at (the projection of) point (Face.normalAt follows the
    face orientation)."""
    u, v = face.Surface.parameter(FreeCAD.Vector(*point))
    n = _vec(face.normalAt(u, v))
    return n / float((n @ n) ** 0.5)


def blend_inputs(faces, bases, radius: float, ball_side: str = "Auto", labels=None) -> dict:
    """The kernel inputs of a rolling-ball blend of two faces: quadrics, sides, bounds, near (see the module
    docstring).  ``bases`` are the objects the faces belong to (the same object twice for one solid)."""
    import numpy as np
    from kernel.errors import BadInputError, UnsupportedError

    from ..backends import get_backend

    backend = get_backend("freecad")
    labels = labels or ["face 1", "face 2"]
    quadrics = []
    for face, label in zip(faces, labels):
        info = backend.face_info(face)
        if info["quadric"] is None:
            raise UnsupportedError(f"{label} is a {type(face.Surface).__name__} face: rolling-ball blends are made "
                                   "between natural quadrics (plane, sphere, cylinder, cone, torus)")
        quadrics.append(info["quadric"])
    if faces[0].isSame(faces[1]):
        raise BadInputError(f"{labels[0]} and {labels[1]} are the same face: select two different faces")
    edge = _shared_edge(bases[0].Shape, faces[0], faces[1]) if bases[0] is bases[1] else None
    mid, how = None, "outward on both faces (no shared edge)"
    if edge is not None:
        a, b = edge.ParameterRange
        mid = _vec(edge.valueAt(0.5 * (a + b)))
    if ball_side == "Auto":
        choice = 1
        if edge is not None:
            solid = _solid_of(bases[0].Shape, faces[0])
            if solid is not None:
                n0, n1 = _outward(faces[0], mid), _outward(faces[1], mid)
                d = n0 - n1
                if float(np.linalg.norm(d)) < 1e-9:
                    raise BadInputError(f"{labels[0]} and {labels[1]} are tangent along their common edge: "
                                        "there is no edge to blend")
                step = 1e-3 * min(1.0, edge.Length)
                probe = mid + step * d / float(np.linalg.norm(d))
                concave = bool(solid.isInside(FreeCAD.Vector(*probe), 1e-9, True))
                choice = 1 if concave else -1
                how = ("outside the material (concave edge)" if concave else "inside the material (convex edge)")
        sides = []
        for face, q in zip(faces, quadrics):
            p = mid if mid is not None else _vec(face.valueAt(*_mid_params(face)))
            n = _outward(face, p)
            sides.append(choice * (1 if float(n @ np.asarray(q.normal(p)).reshape(3)) > 0 else -1))
    else:
        if ball_side not in BALL_SIDES:
            raise BadInputError(f"BallSide must be one of {BALL_SIDES}, got {ball_side!r}")
        sides = [int(s) for s in ball_side.split()]
        how = "as given"
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for f in faces:
        bb = f.BoundBox
        lo = np.minimum(lo, [bb.XMin, bb.YMin, bb.ZMin])
        hi = np.maximum(hi, [bb.XMax, bb.YMax, bb.ZMax])
    grow = radius * (1.0 + 1e-9) + 1e-9 * (1.0 + float(np.linalg.norm(hi - lo)))
    return {"quadrics": tuple(quadrics), "sides": (int(sides[0]), int(sides[1])), "bounds": (lo - grow, hi + grow),
            "near": mid, "edge": edge, "side_rule": how}


def _mid_params(face):
    u0, u1, v0, v1 = face.ParameterRange
    return 0.5 * (u0 + u1), 0.5 * (v0 + v1)


def _limit(quadrics, sides, bounds, near, start: float) -> tuple[float | None, str]:
    """(largest feasible radius or None, "limit" / "unlimited" / "unknown: ...") for the module docstring's
    rule."""
    from kernel.errors import UnsupportedError
    from kernel.rolling_ball import classify, max_radius

    config = classify(quadrics[0], quadrics[1], start, sides)
    try:
        lim = max_radius(quadrics, sides, bounds if config == "conic" else None, near, start=start)
    except UnsupportedError:
        return None, "unknown: the general (fitted) configuration has no computed limit"
    return (lim, "limit") if lim is not None else (None, "unlimited")


def edge_faces(shape, edge) -> list:
    """The distinct faces of shape bounded by edge."""
    import Part

    out = []
    for f in shape.ancestorsOfType(edge, Part.Face):
        if not any(f.isSame(g) for g in out):
            out.append(f)
    return out


def max_feasible_radius(links, ball_side: str = "Auto") -> tuple[float | None, str]:
    """The largest feasible rolling-ball radius for ``links`` = [(object, "EdgeN")] (the two faces of that
    edge) or [(object, "FaceN"), (object2, "FaceM")]: (limit or None when there is none, a one-line report)."""
    from kernel.errors import BadInputError

    if len(links) == 1 and links[0][1].startswith("Edge"):
        obj, sub = links[0]
        edge = obj.Shape.getElement(sub)
        faces = edge_faces(obj.Shape, edge)
        if len(faces) != 2:
            raise BadInputError(f"{obj.Label}.{sub} bounds {len(faces)} distinct face(s), not two")
        bases, labels = [obj, obj], [f"{obj.Label}.{sub} face {k + 1}" for k in range(2)]
        what = f"{obj.Label}.{sub}"
    elif len(links) == 2 and all(s.startswith("Face") for _, s in links):
        faces = [o.Shape.getElement(s) for o, s in links]
        bases, labels = [o for o, _ in links], [f"{o.Label}.{s}" for o, s in links]
        what = f"{labels[0]} and {labels[1]}"
    else:
        raise BadInputError("select one edge between two faces, or two faces")
    inp = blend_inputs(faces, bases, 1.0, ball_side, labels)
    kinds = [q.kind for q in inp["quadrics"]]
    lim, info = _limit(inp["quadrics"], inp["sides"], inp["bounds"], inp["near"], start=1e-3 * _size(faces))
    head = (f"Rolling-ball blend of {what} ({kinds[0]} / {kinds[1]}, ball {inp['side_rule']}, kernel sides "
            f"{list(inp['sides'])}): ")
    if lim is not None:
        return lim, head + f"largest feasible radius {lim:.12g}"
    return None, head + ("no radius limit" if info == "unlimited" else info)


def _size(faces) -> float:
    return max(max(f.BoundBox.DiagonalLength for f in faces), 1e-9)


# ----------------------------------------------------------------------------------- feature


class RollingBallFeature(_Proxy):
    """Proxy of a rolling-ball blend feature (see the module docstring)."""

    TYPE = "BlendSpline::RollingBall"

    def __init__(self, obj):
        super().__init__(obj)
        g = "Rolling ball"
        _add(obj, "App::PropertyLinkSubList", "Faces", g, "The two faces to blend (natural quadrics)")
        _add(obj, "App::PropertyString", "FacesSignature", g, "Geometry of the chosen faces, to re-find them",
             "", _HIDDEN | _OUTPUT)
        _add(obj, "App::PropertyFloat", "Radius", g, "Ball radius (> 0)", 1.0)
        _add(obj, "App::PropertyFloat", "Tolerance", g, "Certified tolerance of fitted blends (> 0)", 1e-6)
        if "BallSide" not in obj.PropertiesList:
            obj.addProperty("App::PropertyEnumeration", "BallSide", g,
                            "Side of the ball on each face's quadric (+1: its outward side); Auto: in the wedge "
                            "of the common edge, else outward on both")
            obj.BallSide = BALL_SIDES
            obj.BallSide = "Auto"
        _add(obj, "App::PropertyBool", "ExactWhenPossible", g,
             "Always on: exact torus / cylinder / pipe whenever the configuration allows, else a certified fit",
             True, _RO)
        r = "Result"
        _add(obj, "App::PropertyString", "Configuration", r, "Kernel configuration: revolution, extrusion, conic, "
             "general", "", _RO | _OUTPUT)
        _add(obj, "App::PropertyBool", "Exact", r, "True when every blend face is exact", False, _RO | _OUTPUT)
        _add(obj, "App::PropertyStringList", "FaceKinds", r, "Kind of each blend face", [], _RO | _OUTPUT)
        _add(obj, "App::PropertyIntegerList", "BallSides", r, "Kernel ball side used on each quadric", [],
             _RO | _OUTPUT)
        _add(obj, "App::PropertyFloat", "MaxRadius", r, "Largest feasible radius (-1: no limit or not known, "
             "see MaxRadiusInfo)", -1.0, _RO | _OUTPUT)
        _add(obj, "App::PropertyString", "MaxRadiusInfo", r, "limit / unlimited / unknown", "", _RO | _OUTPUT)
        _add(obj, "App::PropertyIntegerList", "Poles", r, "Pole counts n_u, n_v of each blend face", [],
             _RO | _OUTPUT)
        c = "Certificate"
        _add(obj, "App::PropertyFloat", "CertificateBound", c, "Proven bound of the envelope error (0: exact)",
             0.0, _RO | _OUTPUT)
        _add(obj, "App::PropertyFloat", "CertificateMeasured", c, "Largest envelope error measured at samples",
             0.0, _RO | _OUTPUT)
        _add(obj, "App::PropertyString", "CertificateMethod", c, "How bound and measurement were obtained", "",
             _RO | _OUTPUT)
        _add(obj, "App::PropertyString", "Error", "Base", "Why the last recompute failed (empty when it worked)",
             "", _RO | _OUTPUT)

    def onChanged(self, obj, prop):
        if prop == "Faces" and not getattr(self, "_resolving", False):
            if "FacesSignature" in obj.PropertiesList and obj.FacesSignature:
                obj.FacesSignature = ""

    def build(self, obj):
        import Part
        from kernel.errors import BadInputError, BlendSplineError, RadiusTooLargeError, ToleranceUnreachableError
        from kernel.rolling_ball import rolling_ball_blend

        from ..backends import get_backend

        if not obj.Radius > 0:
            raise BadInputError(f"{obj.Label}: Radius must be > 0, got {obj.Radius}")
        if not obj.Tolerance > 0:
            raise BadInputError(f"{obj.Label}: Tolerance must be > 0, got {obj.Tolerance}")
        links = face_links(obj)
        if len(links) != 2:
            raise BadInputError(f"{obj.Label}: select exactly two faces (Faces names {len(links)})")
        faces = _resolve_faces(obj)
        links = face_links(obj)
        labels = [f"{b.Label}.{s}" for b, s in links]
        inp = blend_inputs(faces, [b for b, _ in links], float(obj.Radius), obj.BallSide, labels)
        obj.BallSides = list(inp["sides"])
        try:
            blend = rolling_ball_blend(inp["quadrics"], float(obj.Radius), inp["sides"], bounds=inp["bounds"],
                                       near=inp["near"], tolerance=float(obj.Tolerance), with_max_radius=False)
        except BlendSplineError as exc:
            # only a radius error's limit is a radius (a tolerance error's limit is the reachable deviation)
            lim = exc.limit if isinstance(exc, RadiusTooLargeError) else None
            if lim is None and not isinstance(exc, ToleranceUnreachableError):
                try:
                    lim, _ = _limit(inp["quadrics"], inp["sides"], inp["bounds"], inp["near"], float(obj.Radius))
                except BlendSplineError:
                    lim = None
                if lim is not None and not lim < float(obj.Radius):
                    lim = None  # a limit above the radius does not explain this failure
            obj.MaxRadius = -1.0 if lim is None else float(lim)
            obj.MaxRadiusInfo = "limit" if lim is not None else ""
            msg = f"{labels[0]} / {labels[1]}: {exc}"
            if lim is not None and "largest feasible radius" not in msg:
                msg += f"; the largest feasible radius is {lim:.12g}"
            raise type(exc)(msg, limit=lim) from None
        lim, info = _limit(inp["quadrics"], inp["sides"], inp["bounds"], inp["near"], float(obj.Radius))
        backend = get_backend("freecad")
        shape = Part.makeCompound([backend.face_from_surface(f.surface) for f in blend.faces])
        cert = blend.certificate
        obj.Configuration = blend.configuration
        obj.Exact = bool(blend.exact)
        obj.FaceKinds = [f.kind for f in blend.faces]
        obj.Poles = [int(n) for f in blend.faces for n in f.surface.poles.shape[:2]]
        obj.CertificateBound = float(cert.bound)
        obj.CertificateMeasured = float(cert.measured)
        obj.CertificateMethod = cert.method
        obj.MaxRadius = -1.0 if lim is None else float(lim)
        obj.MaxRadiusInfo = info
        obj.Shape = shape


class ViewProviderRollingBall(ViewProviderBlendSpline):
    """View provider of the rolling-ball feature: its icon; double-click opens the task panel."""

    ICONS = dict(ViewProviderBlendSpline.ICONS, RollingBall="BlendSplineRollingBall.svg")

    def setEdit(self, vobj, mode=0):
        if mode != 0 or feature_kind(vobj.Object) != "RollingBall":
            return False
        import FreeCADGui
        FreeCADGui.Control.showDialog(RollingBallTaskPanel(feature=vobj.Object))
        return True


def make_rolling_ball(face_links_, *, doc=None, **props):
    """A rolling-ball blend feature of ``face_links_`` = [(object, "FaceN"), (object2, "FaceM")]; ``props``
    set further properties (Radius, Tolerance, BallSide).  Not recomputed."""
    doc = doc or face_links_[0][0].Document
    obj = doc.addObject("Part::FeaturePython", "RollingBall")
    RollingBallFeature(obj)
    if FreeCAD.GuiUp and getattr(obj, "ViewObject", None) is not None:
        ViewProviderRollingBall(obj.ViewObject)
    obj.Faces = [(o, s) for o, s in face_links_]
    for k, v in props.items():
        setattr(obj, k, v)
    return obj


# ----------------------------------------------------------------------------------- task panel

#: the rolling-ball panel currently shown (for scripts and tests that drive it), or None
ACTIVE: "RollingBallTaskPanel | None" = None


class RollingBallTaskPanel(TaskPanel):
    """Panel for a new feature (``links`` = two (object, "FaceN")) or for editing ``feature``: Radius,
    Tolerance, Ball side; OK / Cancel.  A failed recompute shows the reason and the largest feasible radius
    in the panel and the Report view; the panel stays open and the document is as before (a created feature
    is removed, an edited one gets its previous values back)."""

    TITLE = "Rolling-ball blend"
    ICON = "BlendSplineRollingBall.svg"
    FAILURE = "Rolling-ball blend failed"

    def __init__(self, links=None, feature=None):
        from PySide import QtGui

        super().__init__()
        self.links, self.feature, self.created = links, feature, None
        if feature is not None:
            what = ", ".join(f"{b.Label}.{s}" for b, s in face_links(feature))
            radius, tol, side = feature.Radius, feature.Tolerance, feature.BallSide
        else:
            what = ", ".join(f"{b.Label}.{s}" for b, s in links)
            radius, tol, side = 1.0, 1e-6, "Auto"
        self.layout.addRow("Faces:", QtGui.QLabel(what))
        self.radius = self.line("Radius:", f"{radius:g}")
        self.tolerance = self.line("Tolerance:", f"{tol:g}",
                                   "Certified tolerance of a fitted blend (exact blends: bound 0)")
        self.ball_side = QtGui.QComboBox()
        self.ball_side.addItems(BALL_SIDES)
        self.ball_side.setCurrentIndex(BALL_SIDES.index(side))
        self.layout.addRow("Ball side:", self.ball_side)
        self.add_status()

    def accept(self) -> bool:
        """Create/update and recompute; True (closed) on success, False (open, reason shown) on failure."""
        values, bad = self.positive({"Radius": self.radius, "Tolerance": self.tolerance})
        if bad:
            return self.fail(bad)
        radius, tol = values["Radius"], values["Tolerance"]
        side = BALL_SIDES[self.ball_side.currentIndex()]
        if self.feature is not None:
            obj = self.feature
            old = (obj.Radius, obj.Tolerance, obj.BallSide)
            obj.Radius, obj.Tolerance, obj.BallSide = radius, tol, side
        else:
            obj = make_rolling_ball(self.links, Radius=radius, Tolerance=tol, BallSide=side)
            self.created = obj
        reason = recompute_failed(obj)
        if reason is not None:
            if obj.MaxRadius > 0 and "largest feasible radius" not in reason:
                reason += f"; the largest feasible radius is {obj.MaxRadius:.12g}"
            doc = obj.Document
            if self.feature is not None:
                obj.Radius, obj.Tolerance, obj.BallSide = old
            else:
                doc.removeObject(obj.Name)
                self.created = None
            doc.recompute()
            return self.fail(reason)
        self.show(f"{obj.Configuration}: {', '.join(obj.FaceKinds)}, "
                  f"{'exact' if obj.Exact else f'bound {obj.CertificateBound:.3g}'}")
        self.close(self.feature)
        return True


# ----------------------------------------------------------------------------------- commands


def _two_faces():
    sel = selected_subs()
    if len(sel) == 2 and all(n.startswith("Face") for _, n in sel):
        return sel
    return None


def solid_edges():
    """(object, ["EdgeN", ...]) when only edges of one object whose shape is one solid are selected, else
    None."""
    sel = selection()
    if len(sel) != 1 or not sel[0][1] or not all(n.startswith("Edge") for n in sel[0][1]):
        return None
    obj, names = sel[0]
    shape = getattr(obj, "Shape", None)
    try:
        if shape is None or len(shape.Solids) != 1:
            return None
    except Exception:  # noqa: BLE001 - not a Part shape: simply not active
        return None
    return obj, list(dict.fromkeys(names))


def _quadric_edge():
    """(object, "EdgeN") when exactly one edge is selected and its two faces are quadrics, else None."""
    sel = selected_subs()
    if len(sel) != 1 or not sel[0][1].startswith("Edge"):
        return None
    obj, sub = sel[0]
    try:
        faces = edge_faces(obj.Shape, obj.Shape.getElement(sub))
    except Exception:  # noqa: BLE001 - a stale selection: simply not active
        return None
    if len(faces) == 2 and all(type(f.Surface).__name__ in _QUADRIC_SURFACES for f in faces):
        return sel[0]
    return None


class RollingBallCommand(Command):
    """Rolling-ball blend of the selected edges of one solid (:mod:`.edge_blend`) or between two selected
    faces (:class:`RollingBallFeature`); opens the matching task panel."""

    PIXMAP = "BlendSplineRollingBall.svg"
    MENU = "Rolling-ball blend"
    TIP = ("Rolling-ball blend of the selected edges of a solid (the result replaces the solid), or between two "
           "selected quadric faces; exact cylinders, tori and corner spheres where possible")

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and (_two_faces() is not None or solid_edges() is not None)

    def Activated(self):
        import FreeCADGui

        faces = _two_faces()
        if faces is not None:
            FreeCADGui.Control.showDialog(RollingBallTaskPanel(links=faces))
            return
        from .edge_blend import EdgeBlendTaskPanel

        base, edges = solid_edges()
        panel = EdgeBlendTaskPanel(base=base, edges=edges)
        FreeCADGui.Control.showDialog(panel)
        panel.schedule_preview()


class MaxRadiusCommand(Command):
    PIXMAP = "BlendSplineMaxRadius.svg"
    MENU = "Max radius"
    TIP = ("Largest feasible rolling-ball radius for the selected edge (between two quadric faces) or the two "
           "selected faces")

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and (_two_faces() is not None or _quadric_edge() is not None)

    def Activated(self):
        links = _two_faces() or [_quadric_edge()]
        try:
            lim, text = max_feasible_radius(links)
        except Exception as exc:  # noqa: BLE001 - reported to the user, not hidden
            text = f"Max radius: {exc}"
            FreeCAD.Console.PrintError(text + "\n")
        else:
            FreeCAD.Console.PrintMessage(text + "\n")
        if FreeCAD.GuiUp:
            from PySide import QtGui
            import FreeCADGui
            QtGui.QMessageBox.information(FreeCADGui.getMainWindow(), "Max radius", text)
        return text


COMMANDS = {"BlendSpline_RollingBall": RollingBallCommand(), "BlendSpline_MaxRadius": MaxRadiusCommand()}

if FreeCAD.GuiUp:
    import FreeCADGui as _Gui

    for _name, _cmd in COMMANDS.items():
        if _name not in _Gui.listCommands():
            _Gui.addCommand(_name, _cmd)
