"""Parametric BlendSpline features: ``Part::FeaturePython`` proxies and their view providers.

Three features, each made by a ``make_*`` function (usable headless, without FreeCADGui):

* **ErbsCurve** (:func:`make_erbs_curve`): an ERBS curve by Hermite construction (kernel.erbs) from an edge
  (``Edge``, a LinkSub to one edge: derivatives of the edge's own curve at the knots) or from ``Points``
  (``ErbsCurve.from_points``, chord-length parameters).  Its shape is the ERBS converted to NURBS at
  ``Tolerance`` (kernel.erbs_to_nurbs): an ERBS is displayed as its certified NURBS.
* **ErbsSurface** (:func:`make_erbs_surface`): likewise from a face (``Face``, derivatives of the face's
  surface) or from a grid of points (``Points`` row-major with ``GridColumns``; OCC interpolates the grid,
  ``Part.BSplineSurface.interpolate``, and the ERBS is the Hermite construction from that B-spline).
* **ConvertToNurbs** (:func:`make_convert_to_nurbs`): ``Source`` is an ERBS feature (its ERBS, read from its
  ``ErbsJson``, converted at this feature's ``Tolerance``) or a face (a quadric face: the exact rational
  NURBS of kernel.quadrics; a B-spline face: itself).  The certificate is shown in read-only properties.

The ERBS itself is stored in the document (``ErbsJson``, kernel JSON), and every input is a property, so a
saved ``.FCStd`` reopens and recomputes without the proxies carrying state (``__getstate__`` only records
the type, for FreeCAD 0.20's pickling of proxies).

Sub-element references (an edge or face of an upstream shape) keep a *geometry signature* (type, element
count, a few points, length/area; :func:`.references.signature`) in a hidden property.  On every recompute
:func:`resolve_reference` checks that the named element still is the chosen one; if the upstream shape was
renumbered it finds the element with the same signature and re-targets the link (saying so in the Report
view); if the shape kept its topology (same element count, same type at that name) the element is taken as
edited (e.g. a radius change) and the signature refreshed; otherwise the recompute fails with a message
naming what was chosen, instead of silently using a different element.

A failing recompute (e.g. a tolerance the conversion cannot meet) raises from ``execute``: FreeCAD marks the
object ``Invalid`` and keeps its previous shape (the FreeCAD convention for Part features); the reason is in
the feature's ``Error`` property and in the Report view (``FreeCAD.Console.PrintError``).  Every other object
and the document stay as they were.

Geometry is not computed here: execute calls the kernel and FreeCAD's Part (through the freecad backend).
Heavy imports (numpy, the kernel) are done inside the functions, so importing this module is cheap.
"""

from __future__ import annotations

import json
from typing import Any

import FreeCAD

from . import icon
from .references import SIGNATURE_RTOL, resolve_reference, signature, signatures_match  # noqa: F401

__all__ = [
    "make_erbs_curve", "make_erbs_surface", "make_convert_to_nurbs", "is_erbs_feature", "feature_kind",
    "signature", "signatures_match", "resolve_reference", "bfunction_of", "erbs_of",
    "ErbsCurveFeature", "ErbsSurfaceFeature", "ConvertToNurbsFeature", "ViewProviderBlendSpline",
    "BFUNCTION_KINDS",
]

BFUNCTION_KINDS = ["ERB", "Beta", "Rational"]

# FreeCAD property attributes (App::PropertyType): read-only in the editor, hidden, output (no touch)
_RO, _HIDDEN, _OUTPUT = 1, 4, 8


# ----------------------------------------------------------------------------------- properties


def _add(obj, kind: str, name: str, group: str, tip: str, value: Any = None, attr: int = 0) -> None:
    if name not in obj.PropertiesList:
        obj.addProperty(kind, name, group, tip, attr)
        if value is not None:
            setattr(obj, name, value)


def _add_certificate_properties(obj) -> None:
    g = "Certificate"
    _add(obj, "App::PropertyFloat", "CertificateBound", g,
         "Proven upper bound of |ERBS - NURBS| (0 for exact conversions)", 0.0, _RO | _OUTPUT)
    _add(obj, "App::PropertyFloat", "CertificateMeasured", g,
         "Largest |ERBS - NURBS| measured over the samples", 0.0, _RO | _OUTPUT)
    _add(obj, "App::PropertyString", "CertificateMethod", g,
         "How the bound and the measurement were obtained", "", _RO | _OUTPUT)
    _add(obj, "App::PropertyInteger", "CertificateSamples", g, "Number of measured samples", 0, _RO | _OUTPUT)
    _add(obj, "App::PropertyBool", "CertificateExact", g, "True for an exact conversion (bound 0)", False,
         _RO | _OUTPUT)
    _add(obj, "App::PropertyIntegerList", "Poles", g, "Pole counts of the NURBS: [n] or [n_u, n_v]", [],
         _RO | _OUTPUT)
    _add(obj, "App::PropertyIntegerList", "Degree", g, "Degree of the NURBS: [d] or [d_u, d_v]", [],
         _RO | _OUTPUT)
    _add(obj, "App::PropertyString", "Error", "Base", "Why the last recompute failed (empty when it worked)",
         "", _RO | _OUTPUT)


def _add_bfunction_properties(obj) -> None:
    g = "B-function"
    if "BFunction" not in obj.PropertiesList:
        obj.addProperty("App::PropertyEnumeration", "BFunction", g,
                        "ERB (expo-rational, C-infinity; certified approximate conversion), Beta (polynomial of "
                        "order BOrder, exact conversion) or Rational (order BOrder, exact conversion)")
        obj.BFunction = BFUNCTION_KINDS
        obj.BFunction = "ERB"
    _add(obj, "App::PropertyFloat", "ErbGamma", g, "ERB slope gamma > 0 (default 1)", 1.0)
    _add(obj, "App::PropertyFloat", "ErbMu", g, "ERB balance mu in (0, 1) (default 0.5)", 0.5)
    _add(obj, "App::PropertyFloat", "ErbAlpha", g, "ERB tightening alpha > 0 (default 1)", 1.0)
    _add(obj, "App::PropertyFloat", "ErbBeta", g, "ERB tightening beta > 0 (default 1)", 1.0)
    _add(obj, "App::PropertyInteger", "BOrder", g, "Order S of the Beta / Rational B-function (flat to order S)", 2)


def _add_conversion_properties(obj, tolerance: float) -> None:
    g = "Conversion"
    _add(obj, "App::PropertyFloat", "Tolerance", g, "Certified tolerance of the NURBS (> 0)", tolerance)
    _add(obj, "App::PropertyInteger", "MaxDegree", g, "Highest degree of the NURBS (1..25, default 11)", 11)


def bfunction_of(obj):
    """The kernel B-function named by obj's B-function properties."""
    from kernel.bfunctions import BetaFunction, ERBFunction, RationalBFunction

    kind = obj.BFunction
    if kind == "ERB":
        return ERBFunction(gamma=obj.ErbGamma, mu=obj.ErbMu, alpha=obj.ErbAlpha, beta=obj.ErbBeta)
    if obj.BOrder < 0:
        from kernel.errors import BadInputError
        raise BadInputError(f"BOrder must be >= 0, got {obj.BOrder}")
    return (BetaFunction if kind == "Beta" else RationalBFunction)(int(obj.BOrder))


# ----------------------------------------------------------------------------------- references
# signature / signatures_match / resolve_reference live in .references (shared with the blend features)


# ----------------------------------------------------------------------------------- ERBS builders


def _curve_evaluator(curve):
    import numpy as np

    def f(t, order):
        out = [tuple(curve.value(float(t)))]
        out += [tuple(curve.getDN(float(t), k)) for k in range(1, order + 1)]
        return np.array(out, dtype=float)
    return f


def _surface_evaluator(surface):
    import numpy as np

    def f(u, v, order):
        d = np.empty((order + 1, order + 1, 3))
        for i in range(order + 1):
            for j in range(order + 1):
                d[i, j] = tuple(surface.value(u, v) if i == j == 0 else surface.getDN(u, v, i, j))
        return d
    return f


def _knot_line(a: float, b: float, count: int, fractions: list[float], closed: bool, what: str):
    """ERBS knots (JOBS.md convention) for ``count`` local curves on [a, b], or from ``fractions`` of
    [a, b] (distinct knots, first 0, last 1) when given: open -> ends doubled, closed -> as they are."""
    import numpy as np
    from kernel.errors import BadInputError

    if fractions:
        fr = np.asarray(fractions, dtype=float)
        if fr.size < 2 or fr[0] != 0.0 or fr[-1] != 1.0 or np.any(np.diff(fr) <= 0):
            raise BadInputError(f"{what}: the knot list must rise strictly from 0 to 1 (fractions of the "
                                f"parameter range), got {list(fractions)}")
        t = a + (b - a) * fr
    else:
        if count < 2:
            raise BadInputError(f"{what}: at least 2 knots are needed, got {count}")
        t = np.linspace(a, b, count + 1 if closed else count)
    if closed:
        if t.size < 3:
            raise BadInputError(f"{what}: a closed ERBS needs at least 2 local curves")
        return t
    return np.concatenate([[t[0]], t, [t[-1]]])


def _closed_edge(edge) -> bool:
    """A closed edge whose curve is periodic over exactly the edge's range (a full circle, a periodic
    B-spline): the ERBS is closed."""
    c = edge.Curve
    if not edge.isClosed() or not c.isPeriodic():
        return False
    a, b = edge.ParameterRange
    return abs((b - a) - c.period()) <= 1e-9 * max(1.0, c.period())


def _closed_dir(face, d: int) -> bool:
    s = face.Surface
    periodic = s.isUPeriodic() if d == 0 else s.isVPeriodic()
    if not periodic:
        return False
    period = s.UPeriod() if d == 0 else s.VPeriod()
    r = face.ParameterRange
    return abs((r[2 * d + 1] - r[2 * d]) - period) <= 1e-9 * max(1.0, period)


def _chord_params(pts, closed: bool):
    import numpy as np

    p = np.asarray(pts, dtype=float)
    seg = np.linalg.norm(np.diff(np.vstack([p, p[:1]]) if closed else p, axis=0), axis=1)
    if np.any(seg <= 0):
        from kernel.errors import BadInputError
        raise BadInputError("two consecutive points coincide")
    t = np.concatenate([[0.0], np.cumsum(seg)])
    return t / t[-1]


def erbs_of(obj):
    """The ERBS (kernel ErbsCurve / ErbsSurface) an ERBS feature describes, built from its properties."""
    import numpy as np
    from kernel.erbs import ErbsCurve, ErbsSurface
    from kernel.errors import BadInputError

    bf = bfunction_of(obj)
    kind = feature_kind(obj)
    if kind == "ErbsCurve":
        if obj.Mode == "Edge":
            edge = resolve_reference(obj, "Edge", "Edge")
            a, b = edge.ParameterRange
            closed = _closed_edge(edge)
            knots = _knot_line(a, b, obj.NumberOfKnots, list(obj.KnotList), closed, obj.Label)
            return ErbsCurve.from_function(_curve_evaluator(edge.Curve), knots, obj.LocalDegree, bf, closed)
        pts = np.array([tuple(v) for v in obj.Points], dtype=float)
        closed = bool(obj.Closed)
        if len(pts) < 2:
            raise BadInputError(f"{obj.Label}: at least 2 points are needed, got {len(pts)}")
        params = _chord_params(pts, closed)
        n = obj.NumberOfKnots if (obj.NumberOfKnots >= 2 or obj.KnotList) else len(pts)
        if not obj.KnotList and n == len(pts) and not closed:
            knots = np.concatenate([[0.0], params, [1.0]])
        elif not obj.KnotList and n == len(pts):
            knots = params
        else:
            knots = _knot_line(0.0, 1.0, n, list(obj.KnotList), closed, obj.Label)
        prm = params[:-1] if closed else params
        return ErbsCurve.from_points(pts, knots, obj.LocalDegree, bf, closed, params=prm)
    if kind == "ErbsSurface":
        if obj.Mode == "Face":
            face = resolve_reference(obj, "Face", "Face")
            surface = face.Surface
            u0, u1, v0, v1 = face.ParameterRange
        else:
            surface = _grid_surface(obj)
            u0, u1, v0, v1 = surface.bounds()
        cu = _closed_dir(face, 0) if obj.Mode == "Face" else False
        cv = _closed_dir(face, 1) if obj.Mode == "Face" else False
        ku = _knot_line(u0, u1, obj.KnotsU, list(obj.KnotListU), cu, obj.Label + " (u)")
        kv = _knot_line(v0, v1, obj.KnotsV, list(obj.KnotListV), cv, obj.Label + " (v)")
        return ErbsSurface.from_function(_surface_evaluator(surface), ku, kv,
                                         (obj.LocalDegreeU, obj.LocalDegreeV), bf, cu, cv)
    raise BadInputError(f"{obj.Label} is not an ERBS feature")


def _grid_surface(obj):
    """OCC's interpolating B-spline surface of the point grid (Part.BSplineSurface.interpolate)."""
    import Part
    from kernel.errors import BadInputError

    pts = list(obj.Points)
    cols = int(obj.GridColumns)
    if cols < 2 or len(pts) % cols or len(pts) // cols < 2:
        raise BadInputError(f"{obj.Label}: Points must be a grid of at least 2 x 2 with GridColumns ({cols}) "
                            f"points per row; got {len(pts)} points")
    grid = [pts[i * cols:(i + 1) * cols] for i in range(len(pts) // cols)]
    s = Part.BSplineSurface()
    try:
        s.interpolate(grid)
    except Part.OCCError as exc:
        raise BadInputError(f"{obj.Label}: OCC could not interpolate the point grid: {exc}") from None
    return s


# ----------------------------------------------------------------------------------- conversion


def _to_shape(nurbs):
    from kernel.nurbs import NurbsSurface

    from ..backends import get_backend

    backend = get_backend("freecad")
    if isinstance(nurbs, NurbsSurface):
        return backend.face_from_surface(nurbs)
    return backend.edge_from_curve(nurbs)


def _write_certificate(obj, nurbs, cert) -> None:
    from kernel.nurbs import NurbsSurface

    obj.CertificateBound = float(cert.bound)
    obj.CertificateMeasured = float(cert.measured)
    obj.CertificateMethod = cert.method
    obj.CertificateSamples = int(cert.samples)
    obj.CertificateExact = bool(cert.exact)
    if isinstance(nurbs, NurbsSurface):
        obj.Poles = [int(nurbs.poles.shape[0]), int(nurbs.poles.shape[1])]
        obj.Degree = [int(nurbs.degree[0]), int(nurbs.degree[1])]
    else:
        obj.Poles = [int(nurbs.n_poles)]
        obj.Degree = [int(nurbs.degree)]


def _check_tolerance(obj) -> None:
    from kernel.errors import BadInputError
    if not obj.Tolerance > 0:
        raise BadInputError(f"{obj.Label}: Tolerance must be > 0, got {obj.Tolerance}")


def _convert_face(face, tolerance: float):
    """(NurbsSurface, Certificate) of a face: exact rational NURBS of a quadric face over its parameter
    range (kernel.quadrics; measured by OCC as in the nurbs_of_quadric job), a B-spline face as it is."""
    from kernel.certify import Certificate
    from kernel.errors import UnsupportedError

    from ..backends import get_backend
    from ..jobs import has_full_turn, measure_quadric_nurbs

    backend = get_backend("freecad")
    info = backend.face_info(face)
    u0, u1, v0, v1 = face.ParameterRange
    if info["quadric"] is not None:
        q = info["quadric"]
        nurbs = q.to_nurbs((u0, u1), (v0, v1), periodic=has_full_turn(info["surface"], (u0, u1), (v0, v1)))
        measured, samples = measure_quadric_nurbs(q, nurbs, (u0, u1), (v0, v1), backend)
        cert = Certificate(tolerance, 0.0, measured, samples, exact=True,
                           method=f"exact rational NURBS of the {info['surface']} (kernel.quadrics); measured: "
                                  "OCC's distance of sampled NURBS points to the analytic surface")
        return nurbs, cert.require()
    if info["nurbs"] is not None:
        return info["nurbs"], Certificate(tolerance, 0.0, 0.0, 0, "the face is a B-spline already", exact=True)
    raise UnsupportedError(f"a {type(face.Surface).__name__} face has no exact NURBS conversion here: make an "
                           "ERBS surface of it first (BlendSpline ERBS surface) and convert that")


def _trimmed_like(source_face, nurbs_face):
    """The NURBS face bounded and oriented like source_face.  A face that fills its parameter rectangle
    (area equal to the rectangle's, both by OCC's same rule) keeps the natural bounds; a trimmed one gets
    the source's wires (their 3D curves lie on the NURBS, which is the same surface) with pcurves on the
    NURBS added by OCC's ShapeFix (``fix``: projections, so the trimmed area agrees to ~1e-6 relative)."""
    import Part
    from kernel.errors import UnsupportedError

    u0, u1, v0, v1 = source_face.ParameterRange
    rect = source_face.Surface.toShape(u0, u1, v0, v1).Area
    face = nurbs_face
    if abs(rect - source_face.Area) > 1e-9 * max(1.0, source_face.Area):
        try:
            face = Part.Face(nurbs_face.Surface, source_face.OuterWire)
            face.fix(1e-7, 1e-7, 1e-7)
            holes = [w for w in source_face.Wires if not w.isSame(source_face.OuterWire)]
            if holes:
                face.cutHoles(holes)
                face.fix(1e-7, 1e-7, 1e-7)
        except Part.OCCError as exc:
            raise UnsupportedError(f"could not bound the NURBS face like the source face: {exc}") from None
        if not face.isValid() or abs(face.Area - source_face.Area) > 1e-4 * max(1.0, source_face.Area):
            raise UnsupportedError(f"could not bound the NURBS face like the source face (area {face.Area:.6g}, "
                                   f"source {source_face.Area:.6g})")
    if source_face.Orientation != face.Orientation:
        face.reverse()
    return face


# ----------------------------------------------------------------------------------- proxies


class _Proxy:
    """Common proxy: type tag, pickling for FreeCAD 0.20, failure reporting."""

    TYPE = ""

    def __init__(self, obj):
        obj.Proxy = self
        self.Type = self.TYPE
        self._resolving = False

    def __getstate__(self):
        return {"Type": self.TYPE}

    def __setstate__(self, state):
        self.Type = state.get("Type", self.TYPE) if isinstance(state, dict) else self.TYPE
        self._resolving = False

    # FreeCAD >= 0.21 calls dumps/loads
    def dumps(self):
        return self.__getstate__()

    def loads(self, state):
        self.__setstate__(state)

    def onDocumentRestored(self, obj):
        self._resolving = False

    def onChanged(self, obj, prop):
        # a new selection: forget the old element's signature (it is recorded at the next recompute)
        if prop in ("Edge", "Face", "Source") and not getattr(self, "_resolving", False):
            sig = prop + "Signature"
            if sig in obj.PropertiesList and getattr(obj, sig):
                setattr(obj, sig, "")

    def execute(self, obj):
        try:
            self.build(obj)
        except Exception as exc:
            msg = str(exc) or type(exc).__name__
            if not msg.startswith(obj.Label):
                msg = f"{obj.Label}: {msg}"
            obj.Error = msg
            FreeCAD.Console.PrintError(msg + "\n")
            raise
        obj.Error = ""

    def build(self, obj):  # pragma: no cover - overridden
        raise NotImplementedError


class _ErbsProxy(_Proxy):
    def build(self, obj):
        from kernel.erbs_to_nurbs import erbs_to_nurbs

        _check_tolerance(obj)
        erbs = erbs_of(obj)
        nurbs, cert = erbs_to_nurbs(erbs, tolerance=obj.Tolerance, max_degree=int(obj.MaxDegree))
        shape = _to_shape(nurbs)
        obj.ErbsJson = json.dumps(erbs.to_json())
        _write_certificate(obj, nurbs, cert)
        obj.Shape = shape


class ErbsCurveFeature(_ErbsProxy):
    """Proxy of an ERBS curve feature (see the module docstring)."""

    TYPE = "BlendSpline::ErbsCurve"

    def __init__(self, obj):
        super().__init__(obj)
        g = "ERBS curve"
        obj.addProperty("App::PropertyEnumeration", "Mode", g, "Build from an Edge or from a list of Points")
        obj.Mode = ["Edge", "Points"]
        _add(obj, "App::PropertyLinkSub", "Edge", g, "The edge the ERBS is built from (Hermite data at the knots)")
        _add(obj, "App::PropertyString", "EdgeSignature", g, "Geometry of the chosen edge, to re-find it",
             "", _HIDDEN | _OUTPUT)
        _add(obj, "App::PropertyVectorList", "Points", g, "Points the ERBS is built from (Mode Points)")
        _add(obj, "App::PropertyBool", "Closed", g, "Closed curve through the Points (Mode Points)", False)
        _add(obj, "App::PropertyInteger", "NumberOfKnots", g,
             "Number of local curves (knots where Hermite data are taken), equally spaced; Mode Points: 0 = "
             "one per point", 6)
        _add(obj, "App::PropertyFloatList", "KnotList", g,
             "Explicit knots as fractions of the parameter range, rising from 0 to 1 (overrides NumberOfKnots)")
        _add(obj, "App::PropertyInteger", "LocalDegree", g, "Degree of the local Bezier curves", 3)
        _add(obj, "App::PropertyString", "ErbsJson", g, "The ERBS (kernel JSON)", "", _RO | _HIDDEN | _OUTPUT)
        _add_bfunction_properties(obj)
        _add_conversion_properties(obj, 1e-6)
        _add_certificate_properties(obj)


class ErbsSurfaceFeature(_ErbsProxy):
    """Proxy of an ERBS surface feature (see the module docstring)."""

    TYPE = "BlendSpline::ErbsSurface"

    def __init__(self, obj):
        super().__init__(obj)
        g = "ERBS surface"
        obj.addProperty("App::PropertyEnumeration", "Mode", g, "Build from a Face or from a grid of Points")
        obj.Mode = ["Face", "Points"]
        _add(obj, "App::PropertyLinkSub", "Face", g, "The face the ERBS is built from (Hermite data at the knots)")
        _add(obj, "App::PropertyString", "FaceSignature", g, "Geometry of the chosen face, to re-find it",
             "", _HIDDEN | _OUTPUT)
        _add(obj, "App::PropertyVectorList", "Points", g, "Grid of points, row by row (Mode Points)")
        _add(obj, "App::PropertyInteger", "GridColumns", g, "Points per row of the grid (Mode Points)", 0)
        _add(obj, "App::PropertyInteger", "KnotsU", g, "Number of local curves in u (equally spaced)", 4)
        _add(obj, "App::PropertyInteger", "KnotsV", g, "Number of local curves in v (equally spaced)", 2)
        _add(obj, "App::PropertyFloatList", "KnotListU", g, "Explicit u knots, fractions from 0 to 1 (overrides KnotsU)")
        _add(obj, "App::PropertyFloatList", "KnotListV", g, "Explicit v knots, fractions from 0 to 1 (overrides KnotsV)")
        _add(obj, "App::PropertyInteger", "LocalDegreeU", g, "Degree in u of the local Bezier patches", 3)
        _add(obj, "App::PropertyInteger", "LocalDegreeV", g, "Degree in v of the local Bezier patches", 3)
        _add(obj, "App::PropertyString", "ErbsJson", g, "The ERBS (kernel JSON)", "", _RO | _HIDDEN | _OUTPUT)
        _add_bfunction_properties(obj)
        _add_conversion_properties(obj, 1e-4)
        _add_certificate_properties(obj)


class ConvertToNurbsFeature(_Proxy):
    """Proxy of a Convert-to-NURBS feature (see the module docstring)."""

    TYPE = "BlendSpline::ConvertToNurbs"

    def __init__(self, obj):
        super().__init__(obj)
        g = "Convert to NURBS"
        _add(obj, "App::PropertyLinkSub", "Source", g, "An ERBS feature, or a face of a shape")
        _add(obj, "App::PropertyString", "SourceSignature", g, "Geometry of the chosen face, to re-find it",
             "", _HIDDEN | _OUTPUT)
        _add_conversion_properties(obj, 1e-6)
        _add_certificate_properties(obj)

    def build(self, obj):
        from kernel.erbs import erbs_from_json
        from kernel.erbs_to_nurbs import erbs_to_nurbs
        from kernel.errors import BadInputError

        _check_tolerance(obj)
        link = obj.Source
        if link is None or link[0] is None:
            raise BadInputError(f"{obj.Label}: no source (an ERBS feature or a face)")
        src = link[0]
        if is_erbs_feature(src):
            if not src.ErbsJson:
                raise BadInputError(f"{obj.Label}: {src.Label} has no ERBS yet ({src.Error or 'not recomputed'})")
            nurbs, cert = erbs_to_nurbs(erbs_from_json(json.loads(src.ErbsJson)), tolerance=obj.Tolerance,
                                        max_degree=int(obj.MaxDegree))
            shape = _to_shape(nurbs)
        else:
            face = resolve_reference(obj, "Source", "Face")
            nurbs, cert = _convert_face(face, obj.Tolerance)
            shape = _trimmed_like(face, _to_shape(nurbs))
        _write_certificate(obj, nurbs, cert)
        obj.Shape = shape


def feature_kind(obj) -> str | None:
    """"ErbsCurve", "ErbsSurface", "ConvertToNurbs" for BlendSpline features, else None."""
    proxy = getattr(obj, "Proxy", None)
    t = getattr(proxy, "Type", "")
    if isinstance(t, str) and t.startswith("BlendSpline::"):
        return t.split("::", 1)[1]
    return None


def is_erbs_feature(obj) -> bool:
    return feature_kind(obj) in ("ErbsCurve", "ErbsSurface")


# ----------------------------------------------------------------------------------- view provider


class ViewProviderBlendSpline:
    """View provider: the feature's icon; an ERBS or converted feature hides nothing (its inputs stay);
    double-click opens the feature's task panel."""

    ICONS = {"ErbsCurve": "BlendSplineErbsCurve.svg", "ErbsSurface": "BlendSplineErbsSurface.svg",
             "ConvertToNurbs": "BlendSplineConvertToNurbs.svg"}

    def __init__(self, vobj):
        vobj.Proxy = self
        self.kind = feature_kind(vobj.Object) or ""

    def attach(self, vobj):
        self.Object = vobj.Object
        self.kind = feature_kind(vobj.Object) or getattr(self, "kind", "")

    def getIcon(self):
        return icon(self.ICONS.get(getattr(self, "kind", ""), "BlendSplineWorkbench.svg"))

    def claimChildren(self):
        return []

    def setEdit(self, vobj, mode=0):
        kind = feature_kind(vobj.Object)
        if mode != 0 or kind not in ("ConvertToNurbs", "ErbsCurve", "ErbsSurface"):
            return False
        import FreeCADGui
        if kind == "ConvertToNurbs":
            from .task_convert import ConvertTaskPanel
            panel = ConvertTaskPanel(feature=vobj.Object)
        else:
            from .task_erbs import ErbsTaskPanel
            panel = ErbsTaskPanel(feature=vobj.Object)
        FreeCADGui.Control.showDialog(panel)
        return True

    def unsetEdit(self, vobj, mode=0):
        return False

    def __getstate__(self):
        return {"kind": getattr(self, "kind", "")}

    def __setstate__(self, state):
        self.kind = state.get("kind", "") if isinstance(state, dict) else ""

    def dumps(self):
        return self.__getstate__()

    def loads(self, state):
        self.__setstate__(state)


# ----------------------------------------------------------------------------------- factories


def _new(doc, name: str, proxy_cls):
    doc = doc or FreeCAD.ActiveDocument
    if doc is None:
        doc = FreeCAD.newDocument()
    obj = doc.addObject("Part::FeaturePython", name)
    proxy_cls(obj)
    if FreeCAD.GuiUp and getattr(obj, "ViewObject", None) is not None:
        ViewProviderBlendSpline(obj.ViewObject)
    return obj


def make_erbs_curve(edge_link=None, points=None, *, doc=None, closed: bool = False, **props):
    """An ERBS curve feature from ``edge_link`` = (object, "EdgeN") or from ``points`` (Vectors or
    triples); ``props`` set further properties (NumberOfKnots, LocalDegree, BFunction, Tolerance, ...).
    Not recomputed."""
    obj = _new(doc, "ErbsCurve", ErbsCurveFeature)
    if points is not None:
        obj.Mode = "Points"
        obj.Points = [FreeCAD.Vector(*p) for p in points]
        obj.Closed = closed
        obj.NumberOfKnots = 0
    elif edge_link is not None:
        obj.Edge = (edge_link[0], [edge_link[1]] if isinstance(edge_link[1], str) else list(edge_link[1]))
    for k, v in props.items():
        setattr(obj, k, v)
    return obj


def make_erbs_surface(face_link=None, points=None, columns: int = 0, *, doc=None, **props):
    """An ERBS surface feature from ``face_link`` = (object, "FaceN") or from a grid of ``points`` (row by
    row, ``columns`` per row); ``props`` as for :func:`make_erbs_curve`.  Not recomputed."""
    obj = _new(doc, "ErbsSurface", ErbsSurfaceFeature)
    if points is not None:
        obj.Mode = "Points"
        obj.Points = [FreeCAD.Vector(*p) for p in points]
        obj.GridColumns = int(columns)
    elif face_link is not None:
        obj.Face = (face_link[0], [face_link[1]] if isinstance(face_link[1], str) else list(face_link[1]))
    for k, v in props.items():
        setattr(obj, k, v)
    return obj


def make_convert_to_nurbs(source, sub: str | None = None, *, doc=None, **props):
    """A Convert-to-NURBS feature of ``source`` (an ERBS feature, or an object with ``sub`` = "FaceN").
    Not recomputed."""
    obj = _new(doc or source.Document, "NurbsFace", ConvertToNurbsFeature)
    obj.Source = (source, [sub] if sub else [])
    for k, v in props.items():
        setattr(obj, k, v)
    return obj
