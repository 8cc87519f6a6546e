"""Backend over FreeCAD's ``Part`` module (the OCCT that FreeCAD ships, 7.6 in FreeCAD 0.20).

Outside FreeCAD, :func:`import_freecad` makes FreeCAD importable from an ordinary Python 3.11 by
adding the lib folder of Debian's ``freecad-python3`` package (or ``$FREECAD_LIB``) to
``sys.path``.
"""

from __future__ import annotations

import math
import os
import sys
from typing import Any, Sequence

import numpy as np

from kernel.errors import BadInputError
from kernel.nurbs import NurbsCurve, NurbsSurface

from . import FaceInfo, _unit_normals, _unit_rows
from ._boundary import prepare_loops
from ._quadric_map import frame_of_quadric, pcurve_to_native_cone, quadric_from_evaluator

__all__ = ["FreeCADBackend", "import_freecad", "FREECAD_LIB_CANDIDATES"]

FREECAD_LIB_CANDIDATES = (
    "/usr/lib/freecad-python3/lib",  # Debian / Ubuntu freecad-python3 (0.20)
    "/usr/lib/freecad/lib",
    "/usr/local/lib/freecad-python3/lib",
    "/usr/local/lib",
)


def import_freecad():
    """Import and return the ``FreeCAD`` module, finding Debian's install if needed.

    Raises ImportError with what to install when FreeCAD cannot be found.
    """
    try:
        import FreeCAD  # noqa: F401
        return sys.modules["FreeCAD"]
    except ImportError:
        pass
    candidates = [os.environ["FREECAD_LIB"]] if os.environ.get("FREECAD_LIB") else []
    candidates += list(FREECAD_LIB_CANDIDATES)
    for path in candidates:
        if os.path.isfile(os.path.join(path, "FreeCAD.so")):
            if path not in sys.path:
                sys.path.append(path)
            import FreeCAD  # noqa: F401
            return sys.modules["FreeCAD"]
    raise ImportError(
        "FreeCAD is not importable: install Debian's FreeCAD 0.20 with "
        "'apt-get install freecad-python3', or set FREECAD_LIB to the folder holding FreeCAD.so "
        f"(looked in: {', '.join(candidates)})")


_FreeCAD = import_freecad()
import Part  # noqa: E402  (needs FreeCAD on sys.path first)

_Vector = _FreeCAD.Vector
_Vector2d = _FreeCAD.Base.Vector2d

_SURFACE_KINDS = {"Plane": "plane", "Cylinder": "cylinder", "Cone": "cone", "Sphere": "sphere",
                  "Toroid": "torus", "BSplineSurface": "bspline"}


def _vec(p: Sequence[float]):
    return _Vector(float(p[0]), float(p[1]), float(p[2]))


class FreeCADBackend:
    """The :class:`~freecad_blendspline.backends.Backend` over FreeCAD's Part module."""

    name = "freecad"

    # ------------------------------------------------------------------ curves
    def curve_to_native(self, curve: NurbsCurve):
        if curve.dim != 3:
            raise BadInputError(f"FreeCAD curves are 3-D; this curve has dimension {curve.dim}")
        native = Part.BSplineCurve()
        weights = None if curve.weights is None else [float(w) for w in curve.weights]
        native.buildFromPolesMultsKnots([_vec(p) for p in curve.poles], [int(m) for m in curve.mults],
                                        [float(k) for k in curve.knots], curve.periodic, curve.degree,
                                        weights, False)
        return native

    def curve_from_native(self, native) -> NurbsCurve:
        weights = native.getWeights() if native.isRational() else None
        return NurbsCurve(native.Degree, native.getKnots(), native.getMultiplicities(),
                          [tuple(p) for p in native.getPoles()], weights, native.isPeriodic())

    # ------------------------------------------------------------------ surfaces
    def surface_to_native(self, surface: NurbsSurface):
        if surface.dim != 3:
            raise BadInputError(f"FreeCAD surfaces are 3-D; this surface has dimension {surface.dim}")
        native = Part.BSplineSurface()
        poles = [[_vec(p) for p in row] for row in surface.poles]
        weights = None if surface.weights is None else surface.weights.tolist()
        native.buildFromPolesMultsKnots(
            poles, [int(m) for m in surface.mults_u], [int(m) for m in surface.mults_v],
            [float(k) for k in surface.knots_u], [float(k) for k in surface.knots_v],
            surface.periodic[0], surface.periodic[1], surface.degree[0], surface.degree[1], weights)
        return native

    def surface_from_native(self, native) -> NurbsSurface:
        if not isinstance(native, Part.BSplineSurface):
            raise BadInputError(f"not a B-spline surface: {type(native).__name__}")
        poles = np.array([[tuple(p) for p in row] for row in native.getPoles()])
        weights = None
        if native.isURational() or native.isVRational():
            weights = np.array(native.getWeights())
        return NurbsSurface((native.UDegree, native.VDegree), native.getUKnots(), native.getUMultiplicities(),
                            native.getVKnots(), native.getVMultiplicities(), poles, weights,
                            (native.isUPeriodic(), native.isVPeriodic()))

    def quadric_to_native(self, quadric: Any):
        """FreeCAD's analytic surface (``Part.Plane`` ... ``Part.Toroid``) of a kernel quadric:
        built near the origin, its frame recognised from its own evaluation, then moved onto the
        quadric's frame (a mirror for a left-handed frame), so that its parametrisation is OCC's
        for the quadric's frame."""
        kind, frame, params = frame_of_quadric(quadric)
        if kind == "plane":
            native = Part.Plane()
        elif kind == "cylinder":
            native = Part.Cylinder()
            native.Radius = params["radius"]
        elif kind == "cone":
            # apex at the origin, opening along +Z, reference radius 0 at the apex
            a = params["half_angle"]
            native = Part.Cone(_Vector(0, 0, 0), _Vector(0, 0, 1), 0.0, math.tan(a))
        elif kind == "sphere":
            native = Part.Sphere()
            native.Radius = params["radius"]
        elif kind == "torus":
            native = Part.Toroid()
            native.MajorRadius = params["major_radius"]
            native.MinorRadius = params["minor_radius"]
        else:
            raise BadInputError(f"not a quadric: {quadric!r}")
        # move whatever frame FreeCAD chose (its two-point cone picks its own X) onto ours:
        # M = A_target A_native^-1, a mirror when the target frame is left-handed
        built = quadric_from_evaluator(kind, lambda u, v: np.array(tuple(native.value(float(u), float(v)))),
                                       **self._scalars(kind, native))
        matrix = _frame_matrix(frame) @ np.linalg.inv(_frame_matrix(built.frame))
        m = _FreeCAD.Matrix(*matrix.ravel().tolist())
        native.transform(m)
        return native

    @staticmethod
    def _scalars(kind: str, surf) -> dict:
        if kind == "plane":
            return {"axis": np.array(tuple(surf.Axis))}
        if kind in ("cylinder", "sphere"):
            return {"radius": surf.Radius}
        if kind == "cone":
            return {"half_angle": _cone_semi_angle(surf), "ref_radius": surf.Radius}
        if kind == "torus":
            return {"major_radius": surf.MajorRadius, "minor_radius": surf.MinorRadius}
        return {}

    # ------------------------------------------------------------------ evaluation by OCC
    def evaluate_surface(self, native, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
        out = np.array([tuple(native.value(float(a), float(b))) for a, b in zip(u.ravel(), v.ravel())])
        return out.reshape(u.shape + (3,))

    def surface_derivatives(self, native, u: float, v: float) -> tuple[np.ndarray, ...]:
        """(S, Su, Sv, Suu, Svv, Suv) by OCC through FreeCAD's ``getDN``."""
        u, v = float(u), float(v)
        get = lambda i, j: np.array(tuple(native.getDN(u, v, i, j)))  # noqa: E731
        return (np.array(tuple(native.value(u, v))), get(1, 0), get(0, 1), get(2, 0), get(0, 2), get(1, 1))

    def curve_derivatives(self, native, u: float) -> tuple[np.ndarray, ...]:
        u = float(u)
        return (np.array(tuple(native.value(u))),) + tuple(
            np.array(tuple(native.getDN(u, k))) for k in (1, 2, 3))

    def distance_to_surface(self, native, points: np.ndarray) -> np.ndarray:
        pts = np.asarray(points, float).reshape(-1, 3)
        out = np.array([native.projectPoint(_vec(p), "LowerDistance") for p in pts], dtype=float)
        return out.reshape(np.shape(points)[:-1])

    # ------------------------------------------------------------------ topology
    def pcurve_to_native(self, curve: NurbsCurve):
        """A 2-D kernel NURBS (a curve in a surface's (u, v)) as ``Part.Geom2d.BSplineCurve2d``."""
        if curve.dim != 2:
            raise BadInputError(f"a pcurve is 2-D (u, v); this curve has dimension {curve.dim}")
        native = Part.Geom2d.BSplineCurve2d()
        weights = None if curve.weights is None else [float(w) for w in curve.weights]
        native.buildFromPolesMultsKnots([_Vector2d(float(p[0]), float(p[1])) for p in curve.poles],
                                        [int(m) for m in curve.mults], [float(k) for k in curve.knots],
                                        curve.periodic, curve.degree, weights)
        return native

    def face_from_surface(self, surface: Any, tolerance: float = 1e-7, boundary: Any = None):
        """A face on ``surface``: natural bounds, or bounded by loops of exact pcurves
        (see :mod:`._boundary`); FreeCAD's ``toShape(surface)`` builds each edge's 3D curve."""
        native = self.surface_to_native(surface) if isinstance(surface, NurbsSurface) else surface
        try:
            if boundary is None:
                return Part.Face(native)
            wires = []
            for k, loop in enumerate(prepare_loops(boundary)):
                wire = Part.Wire([self.pcurve_to_native(c).toShape(native) for c in loop.curves])
                if not wire.isClosed():
                    raise BadInputError(f"boundary loop {k}: its edges do not connect on the surface")
                wires.append(wire.reversed() if loop.reverse else wire)
            # Part.Face(surface, [wires]) would keep the natural bounds and take every wire as a
            # hole: build the outer face from one wire, then cut the holes
            face = Part.Face(native, wires[0])
            if len(wires) > 1:
                face.cutHoles(wires[1:])
        except Part.OCCError as exc:
            raise BadInputError(f"FreeCAD could not make a face from the surface: {exc}") from None
        if not face.isValid():
            raise BadInputError("the boundary does not make a valid face (BRepCheck_Analyzer)")
        return face

    def edge_on_face(self, face, pcurve: NurbsCurve, curve: NurbsCurve, samples: int = 64):
        """An edge on ``face`` along ``pcurve`` (2-D kernel NURBS in the (u, v) of the face's kernel
        quadric; a cone's v mapped by :func:`._quadric_map.pcurve_to_native_cone`), following the 3D
        kernel curve ``curve`` (the same parameter), as the OCP backend's, with two differences that
        FreeCAD 0.20's API imposes: the 3D curve is OCC's approximation of S(pcurve)
        (``Curve2d.toShape(face)``; a given 3D curve cannot be attached), and ``toShape(face)`` builds
        on the face's unlocated surface, so for a located face (a moved shape) the edge is built on the
        located copy ``face.Surface`` instead, where OCC's splitter does not find the pcurve and
        projects the edge itself.  Tolerance: twice the largest distance from ``curve`` at ``samples``
        parameters (at least 1e-7); BadInputError above 1e-6."""
        if type(face.Surface).__name__ == "Cone":
            pcurve = pcurve_to_native_cone(pcurve, _cone_semi_angle(face.Surface), face.Surface.Radius)
        native = self.pcurve_to_native(pcurve)
        t = np.linspace(pcurve.domain[0], pcurve.domain[1], samples)
        want = curve.evaluate(t)
        try:
            for support in (face, face.Surface):
                edge = native.toShape(support)
                got = np.array([tuple(edge.valueAt(float(x))) for x in t])
                dev = float(np.max(np.linalg.norm(got - want, axis=1)))
                if dev <= 1e-6:
                    break
            else:
                raise BadInputError(f"the pcurve on the face is {dev:.3g} from the 3D curve")
        except Part.OCCError as exc:
            raise BadInputError(f"FreeCAD could not make an edge on the face: {exc}") from None
        if 2.0 * dev > edge.Tolerance:
            edge.fixTolerance(2.0 * dev)
        return edge

    def area(self, shape) -> float:
        """FreeCAD's ``Shape.Area``: OCC's default Gauss rule (no precision argument), which is
        off by up to ~3e-3 on trimmed curved faces; measure through OCP where accuracy matters."""
        return float(shape.Area)

    def edge_from_curve(self, curve: Any):
        native = self.curve_to_native(curve) if isinstance(curve, NurbsCurve) else curve
        return native.toShape()

    def compound(self, shapes: Sequence[Any]):
        return Part.makeCompound(list(shapes))

    def faces(self, shape) -> list:
        return list(shape.Faces)

    def face_info(self, face) -> FaceInfo:
        surf = face.Surface
        kind = _SURFACE_KINDS.get(type(surf).__name__, "other")
        info = FaceInfo(surface=kind, quadric=None, nurbs=None, reversed=face.Orientation == "Reversed",
                        bounds=tuple(face.ParameterRange))
        evaluate = lambda u, v: np.array(tuple(surf.value(float(u), float(v))))  # noqa: E731
        if kind in ("plane", "cylinder", "cone", "sphere", "torus"):
            info["quadric"] = quadric_from_evaluator(kind, evaluate, **self._scalars(kind, surf))
        elif kind == "bspline":
            info["nurbs"] = self.surface_from_native(surf)
        return info

    def face_surface(self, face):
        return face.Surface

    def is_valid(self, shape) -> bool:
        return bool(shape.isValid())

    # ------------------------------------------------------------------ exchange
    def write_step(self, shape, path: str) -> None:
        shape.exportStep(os.fspath(path))
        if not os.path.isfile(path):
            raise OSError(f"FreeCAD could not write {path}")

    def read_step(self, path: str):
        if not os.path.isfile(path):
            raise BadInputError(f"no such STEP file: {path}")
        try:
            return Part.read(os.fspath(path))
        except RuntimeError as exc:  # FreeCAD's "Error in reading STEP" (Base.FreeCADError)
            raise BadInputError(f"FreeCAD's STEP reader could not read {path}: {exc}") from None

    def write_brep(self, shape, path: str) -> None:
        shape.exportBrep(os.fspath(path))

    def read_brep(self, path: str):
        if not os.path.isfile(path):
            raise BadInputError(f"no such BREP file: {path}")
        shape = Part.Shape()
        try:
            shape.read(os.fspath(path))
        except RuntimeError as exc:
            raise BadInputError(f"FreeCAD could not read the BREP file {path}: {exc}") from None
        if shape.isNull():  # FreeCAD reads an unparsable BREP file as a null shape, silently
            raise BadInputError(f"FreeCAD could not read the BREP file {path}")
        return shape


    # ------------------------------------------------------------------ solids (freecad_blendspline.solid)
    # The same services as the OCP backend's, through FreeCAD's Part API.

    def edges(self, shape) -> list:
        """The distinct edges in OCC's indexed-map order (``TopExp::MapShapes``, as OCP's)."""
        return list(shape.Edges)

    def edge_faces(self, shape, edge) -> list:
        out: list = []
        for f in shape.ancestorsOfType(edge, Part.Face):
            if not any(f.isSame(g) for g in out):
                out.append(f)
        return out

    def is_same(self, a, b) -> bool:
        return bool(a.isSame(b))

    def edge_info(self, edge) -> dict:
        t0, t1 = edge.FirstParameter, edge.LastParameter
        tm = 0.5 * (t0 + t1)
        if edge.Degenerated:   # a collapsed edge (a sphere's pole): a point, no tangent (as the OCP backend)
            p = np.array(tuple(edge.Vertexes[0].Point))
            return {"kind": "other", "first": p, "last": p, "mid": p, "tangent": np.zeros(3), "length": 0.0,
                    "closed": True}
        tangent = np.array(tuple(edge.tangentAt(tm)))
        info = {"kind": "other", "first": np.array(tuple(edge.valueAt(t0))), "last": np.array(tuple(edge.valueAt(t1))),
                "mid": np.array(tuple(edge.valueAt(tm))), "tangent": tangent / np.linalg.norm(tangent),
                "length": float(edge.Length), "closed": bool(edge.isClosed())}
        curve = edge.Curve
        if isinstance(curve, Part.Line):
            info["kind"] = "line"
        elif isinstance(curve, Part.Circle):
            info.update(kind="circle", center=np.array(tuple(curve.Center)), radius=float(curve.Radius),
                        axis=np.array(tuple(curve.Axis)))
        return info

    def face_normal(self, face, point) -> np.ndarray:
        """The face's outward unit normal (``Face.normalAt``: BRepGProp_Face, orientation counted)."""
        u, v = face.Surface.parameter(_vec(point))
        n = np.array(tuple(face.normalAt(u, v)))
        return n / np.linalg.norm(n)

    def is_inside(self, solid, point, tolerance: float = 1e-9) -> bool:
        return bool(solid.isInside(_vec(point), float(tolerance), False))

    def distance(self, shape, point) -> float:
        return float(shape.distToShape(Part.Vertex(_vec(point)))[0])

    def bounding_box(self, shape) -> tuple[np.ndarray, np.ndarray]:
        b = shape.BoundBox
        return np.array([b.XMin, b.YMin, b.ZMin]), np.array([b.XMax, b.YMax, b.ZMax])

    def face_on_range(self, surface, u0: float, u1: float, v0: float, v1: float, tolerance: float = 1e-7):
        try:
            return surface.toShape(float(u0), float(u1), float(v0), float(v1))
        except Part.OCCError as exc:
            raise BadInputError(f"FreeCAD could not make a face on the range: {exc}") from None

    def split_face(self, face, edges: Sequence[Any]) -> list:
        """The pieces of ``face`` cut by ``edges`` (edges or faces; OCC's general fuse, of which only
        the pieces of ``face`` are kept, as OCC's splitter does)."""
        try:
            _, pieces = face.generalFuse(list(edges))
        except Part.OCCError as exc:
            raise BadInputError(f"FreeCAD could not split the face: {exc}") from None
        return [f for piece in pieces[0] for f in piece.Faces]

    def sew(self, faces: Sequence[Any], tolerance: float = 1e-6):
        """Faces sewn (``Shape.sewShape``: BRepBuilderAPI_Sewing) into one closed shell and made a
        solid (``Part.Solid``), turned outward when its volume is negative."""
        comp = Part.makeCompound(list(faces))
        comp.sewShape(float(tolerance))
        free = self.free_edges(comp)
        if free:
            raise BadInputError(f"the faces do not close up: {free} free edges after sewing")
        if len(comp.Shells) != 1:
            raise BadInputError(f"sewing gave {len(comp.Shells)} shells, not one")
        try:
            solid = Part.Solid(comp.Shells[0])
        except Part.OCCError as exc:
            raise BadInputError(f"FreeCAD could not make a solid from the sewn shell: {exc}") from None
        if solid.Volume < 0:
            solid.reverse()
        return solid

    def volume(self, shape) -> float:
        """FreeCAD's ``Shape.Volume`` (OCC's default Gauss rule, no precision argument); measure
        through OCP where accuracy matters (see ``area``)."""
        return float(shape.Volume)

    def self_intersects(self, shape) -> bool:
        """Whether faces intersect one another (FreeCAD's ``Shape.check(True)``: the same
        BOPAlgo_ArgumentAnalyzer as the OCP backend; only its self-interference findings count).  Its
        message does not say which faces; a face that the analyzer flags on its own (a collapsed edge of
        an exact sphere or corner patch) is left out and the rest checked again, as the OCP backend
        ignores findings of a single face."""
        import Part

        def flagged(s) -> bool:
            try:
                s.check(True)
            except Exception as exc:  # FreeCAD raises with one line per finding
                return "SelfIntersect" in str(exc)
            return False

        if not flagged(shape):
            return False
        alone = [f for f in shape.Faces if flagged(f)]
        if not alone:
            return True
        rest = [f for f in shape.Faces if not any(f.isSame(g) for g in alone)]
        return bool(rest) and flagged(Part.Compound(rest))

    def free_edges(self, shape) -> int:
        n = 0
        for edge in shape.Edges:
            if edge.Degenerated:
                continue
            faces = self.edge_faces(shape, edge)
            if len(faces) == 1 and not edge.isSeam(faces[0]):
                n += 1
        return n

    def max_tolerance(self, shape) -> float:
        return max((float(e.Tolerance) for e in shape.Edges), default=0.0)

    def solid_count(self, shape) -> int:
        return len(shape.Solids)

    def occ_fillet(self, shape, edges: Sequence[Any], radius: float):
        try:
            out = shape.makeFillet(float(radius), list(edges))
        except Part.OCCError as exc:
            raise BadInputError(f"OCC's BRepFilletAPI_MakeFillet failed: {exc}") from None
        return out


    def planar_face_from_edges(self, edges: Sequence[Any]):
        try:
            return Part.Face(Part.Wire(list(edges)))
        except Part.OCCError as exc:
            raise BadInputError(f"FreeCAD could not make a planar face from the edges: {exc}") from None

    # ------------------------------------------------------------------ sampling (freecad_blendspline.check)
    def edge_points(self, edge, n: int = 16) -> np.ndarray:
        """``n`` points of the edge at uniform parameters of its curve, ends included (``Edge.valueAt``)."""
        ts = np.linspace(edge.FirstParameter, edge.LastParameter, int(n))
        return np.array([tuple(edge.valueAt(float(t))) for t in ts], dtype=float).reshape(-1, 3)

    def face_normals(self, face, points) -> np.ndarray:
        """As the OCP backend's: ``S_u x S_v`` (``Face.derivative1At``, orientation counted) at the
        parameters of each point's foot (``Surface.parameter``); NaN rows where FreeCAD finds none or
        ``|S_u x S_v|`` is at most 1e-10 of its largest over the points.  Shape (k, 3)."""
        flip = -1.0 if face.Orientation == "Reversed" else 1.0
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        out = np.full((len(pts), 3), np.nan)
        for k, q in enumerate(pts):
            try:
                u, v = face.Surface.parameter(_vec(q))
                du, dv = face.derivative1At(u, v)
            except Part.OCCError:
                continue
            out[k] = flip * np.cross(tuple(du), tuple(dv))
        return _unit_rows(out)

    def face_samples(self, face, n: int = 16) -> tuple[np.ndarray, np.ndarray]:
        """As the OCP backend's: the nodes of an ``n`` x ``n`` grid over ``Face.ParameterRange``
        (``BRepTools::UVBounds``) that lie in the face (``Face.isPartOfDomain``: BRepTopAdaptor_FClass2d,
        in or on), with the outward unit normals (orientation counted) of ``S_u x S_v`` from
        ``Face.derivative1At``; nodes where ``|S_u x S_v|`` is at most 1e-10 of its largest value on
        the nodes (a pole, a collapsed iso-curve) are left out."""
        u0, u1, v0, v1 = face.ParameterRange
        flip = -1.0 if face.Orientation == "Reversed" else 1.0
        pts, nrm = [], []
        for u in np.linspace(u0, u1, int(n)):
            for v in np.linspace(v0, v1, int(n)):
                u_, v_ = float(u), float(v)
                if not face.isPartOfDomain(u_, v_):
                    continue
                du, dv = face.derivative1At(u_, v_)
                pts.append(tuple(face.valueAt(u_, v_)))
                nrm.append(flip * np.cross(tuple(du), tuple(dv)))
        return _unit_normals(pts, nrm)

    def merge_faces(self, faces: Sequence[Any]) -> list:
        """The union of coplanar faces: fused and their common edges removed (``removeSplitter``:
        ShapeUpgrade_UnifySameDomain)."""
        try:
            shape = faces[0].fuse(list(faces[1:])) if len(faces) > 1 else faces[0]
            return list(shape.removeSplitter().Faces)
        except Part.OCCError as exc:
            raise BadInputError(f"FreeCAD could not merge the faces: {exc}") from None

def _frame_matrix(frame) -> np.ndarray:
    """4 x 4 matrix with columns X, Y, Z, origin: local -> world."""
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = frame.x_dir, frame.y_dir, frame.z_dir, frame.origin
    return m


def _cone_semi_angle(surf) -> float:
    """FreeCAD 0.20's Part.Cone has ``SemiAngle``; the sign tells which way it opens."""
    return float(surf.SemiAngle)
