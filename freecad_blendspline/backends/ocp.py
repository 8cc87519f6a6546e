"""Backend over OCP (cadquery-ocp): kernel NURBS and quadrics <-> OCCT ``Geom`` and ``TopoDS``."""

from __future__ import annotations

import os
from typing import Any, Sequence

import numpy as np

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
from OCP.BRepGProp import BRepGProp
from OCP.BRepLib import BRepLib
from OCP.GProp import GProp_GProps
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepTools import BRepTools
from OCP.Geom2d import Geom2d_BSplineCurve
from OCP.Geom import (Geom_BSplineCurve, Geom_BSplineSurface, Geom_ConicalSurface,
                      Geom_CylindricalSurface, Geom_Plane, Geom_SphericalSurface,
                      Geom_ToroidalSurface)
from OCP.GeomAbs import (GeomAbs_BSplineSurface, GeomAbs_Cone, GeomAbs_Cylinder, GeomAbs_Plane,
                         GeomAbs_Sphere, GeomAbs_Torus)
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt, gp_Pnt2d, gp_Vec
from OCP.IFSelect import IFSelect_RetDone
from OCP.Interface import Interface_Static
from OCP.Message import Message, Message_Gravity
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Reader, STEPControl_Writer
from OCP.TColgp import TColgp_Array1OfPnt, TColgp_Array1OfPnt2d, TColgp_Array2OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal, TColStd_Array2OfReal
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Shape

from kernel.errors import BadInputError
from kernel.nurbs import NurbsCurve, NurbsSurface

from . import FaceInfo, _unit_normals, _unit_rows
from ._boundary import prepare_loops
from ._quadric_map import frame_of_quadric, pcurve_to_native_cone, quadric_from_evaluator

__all__ = ["OcpBackend"]


def _real_array(values: Sequence[float]) -> TColStd_Array1OfReal:
    arr = TColStd_Array1OfReal(1, len(values))
    for i, x in enumerate(values):
        arr.SetValue(i + 1, float(x))
    return arr


def _int_array(values: Sequence[int]) -> TColStd_Array1OfInteger:
    arr = TColStd_Array1OfInteger(1, len(values))
    for i, x in enumerate(values):
        arr.SetValue(i + 1, int(x))
    return arr


def _ax3(frame: Any) -> gp_Ax3:
    ax = gp_Ax3(gp_Pnt(*frame.origin), gp_Dir(*frame.z_dir), gp_Dir(*frame.x_dir))
    if not frame.direct:
        ax.YReverse()
    return ax


def _quiet_messenger() -> None:
    """Keep OCC's transfer statistics off stdout (a library should not print); failures still show."""
    printers = Message.DefaultMessenger_s().Printers()
    for i in range(1, printers.Length() + 1):
        printers.Value(i).SetTraceLevel(Message_Gravity.Message_Fail)


class OcpBackend:
    """The :class:`~freecad_blendspline.backends.Backend` over OCP."""

    name = "ocp"

    def __init__(self) -> None:
        _quiet_messenger()

    # ------------------------------------------------------------------ curves
    def curve_to_native(self, curve: NurbsCurve) -> Geom_BSplineCurve:
        if curve.dim != 3:
            raise BadInputError(f"OCC curves are 3-D; this curve has dimension {curve.dim}")
        poles = TColgp_Array1OfPnt(1, curve.n_poles)
        for i, p in enumerate(curve.poles):
            poles.SetValue(i + 1, gp_Pnt(*map(float, p)))
        knots, mults = _real_array(curve.knots), _int_array(curve.mults)
        if curve.weights is None:
            return Geom_BSplineCurve(poles, knots, mults, curve.degree, curve.periodic)
        return Geom_BSplineCurve(poles, _real_array(curve.weights), knots, mults, curve.degree,
                                 curve.periodic)

    def curve_from_native(self, native: Geom_BSplineCurve) -> NurbsCurve:
        n = native.NbPoles()
        poles = [native.Pole(i).Coord() for i in range(1, n + 1)]
        weights = [native.Weight(i) for i in range(1, n + 1)] if native.IsRational() else None
        knots = [native.Knot(i) for i in range(1, native.NbKnots() + 1)]
        mults = [native.Multiplicity(i) for i in range(1, native.NbKnots() + 1)]
        return NurbsCurve(native.Degree(), knots, mults, poles, weights, native.IsPeriodic())

    # ------------------------------------------------------------------ surfaces
    def surface_to_native(self, surface: NurbsSurface) -> Geom_BSplineSurface:
        if surface.dim != 3:
            raise BadInputError(f"OCC surfaces are 3-D; this surface has dimension {surface.dim}")
        nu, nv = surface.shape
        poles = TColgp_Array2OfPnt(1, nu, 1, nv)
        for i in range(nu):
            for j in range(nv):
                poles.SetValue(i + 1, j + 1, gp_Pnt(*map(float, surface.poles[i, j])))
        args = (_real_array(surface.knots_u), _real_array(surface.knots_v),
                _int_array(surface.mults_u), _int_array(surface.mults_v),
                surface.degree[0], surface.degree[1], surface.periodic[0], surface.periodic[1])
        if surface.weights is None:
            return Geom_BSplineSurface(poles, *args)
        weights = TColStd_Array2OfReal(1, nu, 1, nv)
        for i in range(nu):
            for j in range(nv):
                weights.SetValue(i + 1, j + 1, float(surface.weights[i, j]))
        return Geom_BSplineSurface(poles, weights, *args)

    def surface_from_native(self, native: Any) -> NurbsSurface:
        native = self._as_bspline_surface(native)
        nu, nv = native.NbUPoles(), native.NbVPoles()
        poles = np.array([[native.Pole(i, j).Coord() for j in range(1, nv + 1)] for i in range(1, nu + 1)])
        weights = None
        if native.IsURational() or native.IsVRational():
            weights = np.array([[native.Weight(i, j) for j in range(1, nv + 1)] for i in range(1, nu + 1)])
        ku = [native.UKnot(i) for i in range(1, native.NbUKnots() + 1)]
        mu = [native.UMultiplicity(i) for i in range(1, native.NbUKnots() + 1)]
        kv = [native.VKnot(i) for i in range(1, native.NbVKnots() + 1)]
        mv = [native.VMultiplicity(i) for i in range(1, native.NbVKnots() + 1)]
        return NurbsSurface((native.UDegree(), native.VDegree()), ku, mu, kv, mv, poles, weights,
                            (native.IsUPeriodic(), native.IsVPeriodic()))

    @staticmethod
    def _as_bspline_surface(native: Any) -> Geom_BSplineSurface:
        # OCP hands out the most derived Geom type, so an isinstance check is enough
        if not isinstance(native, Geom_BSplineSurface):
            raise BadInputError(f"not a B-spline surface: {type(native).__name__}")
        return native

    def quadric_to_native(self, quadric: Any) -> Any:
        """OCC's analytic surface (``Geom_Plane`` ... ``Geom_ToroidalSurface``) of a kernel quadric."""
        kind, frame, params = frame_of_quadric(quadric)
        ax = _ax3(frame)
        if kind == "plane":
            return Geom_Plane(ax)
        if kind == "cylinder":
            return Geom_CylindricalSurface(ax, params["radius"])
        if kind == "cone":
            return Geom_ConicalSurface(ax, params["half_angle"], 0.0)
        if kind == "sphere":
            return Geom_SphericalSurface(ax, params["radius"])
        if kind == "torus":
            return Geom_ToroidalSurface(ax, params["major_radius"], params["minor_radius"])
        raise BadInputError(f"not a quadric: {quadric!r}")

    # ------------------------------------------------------------------ evaluation by OCC
    def evaluate_surface(self, native: Any, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """OCC's own ``D0`` at each (u, v); shape ``u.shape + (3,)``."""
        u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
        out = np.empty(u.shape + (3,))
        flat = out.reshape(-1, 3)
        p = gp_Pnt()
        for k, (a, b) in enumerate(zip(u.ravel(), v.ravel())):
            native.D0(float(a), float(b), p)
            flat[k] = p.X(), p.Y(), p.Z()
        return out

    def surface_derivatives(self, native: Any, u: float, v: float) -> tuple[np.ndarray, ...]:
        """OCC's ``D2``: (S, Su, Sv, Suu, Svv, Suv) at one parameter pair."""
        p = gp_Pnt()
        vecs = [gp_Vec() for _ in range(5)]
        native.D2(float(u), float(v), p, *vecs)
        return (np.array(p.Coord()),) + tuple(np.array(w.Coord()) for w in vecs)

    def curve_derivatives(self, native: Any, u: float) -> tuple[np.ndarray, ...]:
        """OCC's ``D3``: (C, C', C'', C''') at one parameter."""
        p = gp_Pnt()
        vecs = [gp_Vec() for _ in range(3)]
        native.D3(float(u), p, *vecs)
        return (np.array(p.Coord()),) + tuple(np.array(w.Coord()) for w in vecs)

    def distance_to_surface(self, native: Any, points: np.ndarray) -> np.ndarray:
        """Distance of each point to the (untrimmed) surface by ``GeomAPI_ProjectPointOnSurf``."""
        pts = np.asarray(points, float).reshape(-1, 3)
        out = np.empty(len(pts))
        proj = GeomAPI_ProjectPointOnSurf()
        u0, u1, v0, v1 = native.Bounds()
        big = 1e6
        proj.Init(native, max(u0, -big), min(u1, big), max(v0, -big), min(v1, big))
        for k, p in enumerate(pts):
            proj.Perform(gp_Pnt(*map(float, p)))
            if not proj.IsDone() or proj.NbPoints() == 0:
                out[k] = np.inf
            else:
                out[k] = proj.LowerDistance()
        return out.reshape(np.shape(points)[:-1])

    # ------------------------------------------------------------------ topology
    def pcurve_to_native(self, curve: NurbsCurve) -> Geom2d_BSplineCurve:
        """A 2-D kernel NURBS (a curve in a surface's (u, v)) as ``Geom2d_BSplineCurve``."""
        if curve.dim != 2:
            raise BadInputError(f"a pcurve is 2-D (u, v); this curve has dimension {curve.dim}")
        poles = TColgp_Array1OfPnt2d(1, curve.n_poles)
        for i, p in enumerate(curve.poles):
            poles.SetValue(i + 1, gp_Pnt2d(float(p[0]), float(p[1])))
        knots, mults = _real_array(curve.knots), _int_array(curve.mults)
        if curve.weights is None:
            return Geom2d_BSplineCurve(poles, knots, mults, curve.degree, curve.periodic)
        return Geom2d_BSplineCurve(poles, _real_array(curve.weights), knots, mults, curve.degree,
                                   curve.periodic)

    def face_from_surface(self, surface: Any, tolerance: float = 1e-7, boundary: Any = None) -> Any:
        """A face on ``surface`` (kernel NURBS or native): natural bounds, or bounded by
        ``boundary``, loops of exact pcurves (see :mod:`._boundary`); OCC builds the edges' 3D
        curves from the pcurves.  Raises BadInputError when the result is not a valid face."""
        native = self.surface_to_native(surface) if isinstance(surface, NurbsSurface) else surface
        if boundary is None:
            maker = BRepBuilderAPI_MakeFace(native, tolerance)
            if not maker.IsDone():
                raise BadInputError(f"OCC could not make a face from the surface (error {maker.Error()})")
            return maker.Face()
        wires = []
        for k, loop in enumerate(prepare_loops(boundary)):
            wire_maker = BRepBuilderAPI_MakeWire()
            for curve in loop.curves:
                edge = BRepBuilderAPI_MakeEdge(self.pcurve_to_native(curve), native).Edge()
                BRepLib.BuildCurves3d_s(edge)
                wire_maker.Add(edge)
                if not wire_maker.IsDone():
                    raise BadInputError(f"boundary loop {k}: its edges do not connect on the surface")
            wire = wire_maker.Wire()
            wires.append(TopoDS.Wire_s(wire.Reversed()) if loop.reverse else wire)
        maker = BRepBuilderAPI_MakeFace(native, wires[0], True)
        for wire in wires[1:]:
            maker.Add(wire)
        if not maker.IsDone():
            raise BadInputError(f"OCC could not make a face from the boundary (error {maker.Error()})")
        face = maker.Face()
        if not BRepCheck_Analyzer(face).IsValid():
            raise BadInputError("the boundary does not make a valid face (BRepCheck_Analyzer)")
        return face

    def edge_on_face(self, face: Any, pcurve: NurbsCurve, curve: NurbsCurve, samples: int = 64) -> Any:
        """The edge of the 3D kernel curve ``curve`` on ``face``, with ``pcurve`` (a 2-D kernel NURBS in
        the same parameter, in the (u, v) of the face's kernel quadric ``face_info(face)["quadric"]``;
        a cone's v mapped onto OCC's by :func:`._quadric_map.pcurve_to_native_cone`) as its curve on
        the face's own surface handle and location, so OCC's splitter keeps it instead of projecting
        the edge.  Tolerance: twice the largest |C(t) - S(pcurve(t))| at ``samples`` parameters, by
        OCC's evaluation (at least 1e-7, Precision::Confusion); BadInputError above 1e-6 (the pcurve
        does not map onto the curve)."""
        from OCP.BRepAdaptor import BRepAdaptor_Curve
        from OCP.TopLoc import TopLoc_Location
        a, b = curve.domain
        if abs(a - pcurve.domain[0]) > 1e-12 or abs(b - pcurve.domain[1]) > 1e-12:
            raise BadInputError(f"the 3D curve's domain {curve.domain} is not the pcurve's {pcurve.domain}")
        face = TopoDS.Face_s(face)
        loc = TopLoc_Location()
        surf = BRep_Tool.Surface_s(face, loc)
        adaptor = BRepAdaptor_Surface(face, False)
        if adaptor.GetType() == GeomAbs_Cone:
            cone = adaptor.Cone()
            pcurve = pcurve_to_native_cone(pcurve, cone.SemiAngle(), cone.RefRadius())
        maker = BRepBuilderAPI_MakeEdge(self.curve_to_native(curve))
        if not maker.IsDone():
            raise BadInputError(f"OCC could not make an edge from the curve (error {maker.Error()})")
        edge = maker.Edge()
        builder = BRep_Builder()
        builder.UpdateEdge(edge, self.pcurve_to_native(pcurve), surf, loc, 1e-7)
        on_curve, on_face = BRepAdaptor_Curve(edge), BRepAdaptor_Curve(edge, face)
        t = np.linspace(on_curve.FirstParameter(), on_curve.LastParameter(), samples)
        dev = max(on_curve.Value(float(x)).Distance(on_face.Value(float(x))) for x in t)
        if dev > 1e-6:
            raise BadInputError(f"the pcurve on the face is {dev:.3g} from the 3D curve")
        builder.UpdateEdge(edge, max(1e-7, 2.0 * dev))
        return edge

    def area(self, shape: Any, eps: float = 1e-12) -> float:
        """Surface area by OCC's adaptive integration (``BRepGProp::SurfaceProperties`` with a
        relative precision); the default Gauss rule is off by ~3e-3 on trimmed curved faces."""
        props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(shape, props, eps)
        return float(props.Mass())

    def edge_from_curve(self, curve: Any) -> Any:
        native = self.curve_to_native(curve) if isinstance(curve, NurbsCurve) else curve
        maker = BRepBuilderAPI_MakeEdge(native)
        if not maker.IsDone():
            raise BadInputError(f"OCC could not make an edge from the curve (error {maker.Error()})")
        return maker.Edge()

    def compound(self, shapes: Sequence[Any]) -> TopoDS_Compound:
        comp = TopoDS_Compound()
        builder = BRep_Builder()
        builder.MakeCompound(comp)
        for s in shapes:
            builder.Add(comp, s)
        return comp

    def faces(self, shape: Any) -> list:
        out = []
        exp = TopExp_Explorer(shape, TopAbs_FACE)
        while exp.More():
            out.append(TopoDS.Face_s(exp.Current()))
            exp.Next()
        return out

    def face_info(self, face: Any) -> FaceInfo:
        adaptor = BRepAdaptor_Surface(face, False)
        kind = adaptor.GetType()
        info = FaceInfo(surface="other", quadric=None, nurbs=None,
                        reversed=face.Orientation() == TopAbs_REVERSED,
                        bounds=(adaptor.FirstUParameter(), adaptor.LastUParameter(),
                                adaptor.FirstVParameter(), adaptor.LastVParameter()))
        evaluate = lambda u, v: np.array(adaptor.Value(float(u), float(v)).Coord())  # noqa: E731
        if kind == GeomAbs_Plane:
            axis = np.array(adaptor.Plane().Axis().Direction().Coord())
            info.update(surface="plane", quadric=quadric_from_evaluator("plane", evaluate, axis=axis))
        elif kind == GeomAbs_Cylinder:
            info.update(surface="cylinder", quadric=quadric_from_evaluator(
                "cylinder", evaluate, radius=adaptor.Cylinder().Radius()))
        elif kind == GeomAbs_Cone:
            c = adaptor.Cone()
            info.update(surface="cone", quadric=quadric_from_evaluator(
                "cone", evaluate, half_angle=c.SemiAngle(), ref_radius=c.RefRadius()))
        elif kind == GeomAbs_Sphere:
            info.update(surface="sphere", quadric=quadric_from_evaluator(
                "sphere", evaluate, radius=adaptor.Sphere().Radius()))
        elif kind == GeomAbs_Torus:
            t = adaptor.Torus()
            info.update(surface="torus", quadric=quadric_from_evaluator(
                "torus", evaluate, major_radius=t.MajorRadius(), minor_radius=t.MinorRadius()))
        elif kind == GeomAbs_BSplineSurface:
            info.update(surface="bspline", nurbs=self.surface_from_native(adaptor.BSpline()))
        return info

    def face_surface(self, face: Any) -> Any:
        """The face's underlying native surface (``BRep_Tool::Surface``)."""
        return BRep_Tool.Surface_s(face)

    def is_valid(self, shape: Any) -> bool:
        return bool(BRepCheck_Analyzer(shape).IsValid())

    # ------------------------------------------------------------------ exchange
    def write_step(self, shape: Any, path: str) -> None:
        writer = STEPControl_Writer()
        Interface_Static.SetCVal_s("write.step.unit", "MM")
        if writer.Transfer(shape, STEPControl_AsIs) != IFSelect_RetDone:
            raise BadInputError("OCC's STEP writer could not transfer the shape")
        if writer.Write(os.fspath(path)) != IFSelect_RetDone:
            raise OSError(f"OCC's STEP writer could not write {path}")

    def read_step(self, path: str) -> TopoDS_Shape:
        if not os.path.isfile(path):
            raise BadInputError(f"no such STEP file: {path}")
        reader = STEPControl_Reader()
        if reader.ReadFile(os.fspath(path)) != IFSelect_RetDone:
            raise BadInputError(f"OCC's STEP reader could not read {path}")
        reader.TransferRoots()
        return reader.OneShape()

    def write_brep(self, shape: Any, path: str) -> None:
        if not BRepTools.Write_s(shape, os.fspath(path)):
            raise OSError(f"OCC could not write {path}")

    def read_brep(self, path: str) -> TopoDS_Shape:
        shape = TopoDS_Shape()
        if not BRepTools.Read_s(shape, os.fspath(path), BRep_Builder()):
            raise BadInputError(f"OCC could not read the BREP file {path}")
        return shape

    # ------------------------------------------------------------------ solids (freecad_blendspline.solid)
    # Small topology services for edge blends on solids; the FreeCAD backend has the same methods
    # with the same semantics.

    def edges(self, shape: Any) -> list:
        """The distinct edges of ``shape`` in OCC's indexed-map order (``TopExp::MapShapes``)."""
        from OCP.TopExp import TopExp
        from OCP.TopTools import TopTools_IndexedMapOfShape
        m = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(shape, TopAbs_EDGE, m)
        return [TopoDS.Edge_s(m.FindKey(i)) for i in range(1, m.Extent() + 1)]

    def edge_faces(self, shape: Any, edge: Any) -> list:
        """The distinct faces of ``shape`` that contain ``edge`` (a seam edge has one)."""
        out: list = []
        for face in self.faces(shape):
            exp = TopExp_Explorer(face, TopAbs_EDGE)
            while exp.More():
                if exp.Current().IsSame(edge):
                    if not any(f.IsSame(face) for f in out):
                        out.append(face)
                    break
                exp.Next()
        return out

    def is_same(self, a: Any, b: Any) -> bool:
        return bool(a.IsSame(b))

    def edge_info(self, edge: Any) -> dict:
        """``kind`` ("line", "circle", "other"), ``closed``, ``first``/``mid``/``last`` points,
        ``tangent`` (unit, at mid), ``length``; circles also ``center``, ``radius``, ``axis``."""
        from OCP.BRepAdaptor import BRepAdaptor_Curve
        from OCP.GeomAbs import GeomAbs_Circle, GeomAbs_Line
        c = BRepAdaptor_Curve(edge)
        t0, t1 = c.FirstParameter(), c.LastParameter()
        tm = 0.5 * (t0 + t1)
        p, d = gp_Pnt(), gp_Vec()
        c.D1(tm, p, d)
        props = GProp_GProps()
        BRepGProp.LinearProperties_s(edge, props)
        info = {"kind": "other", "first": np.array(c.Value(t0).Coord()), "last": np.array(c.Value(t1).Coord()),
                "mid": np.array(p.Coord()), "tangent": np.array(d.Coord()) / d.Magnitude(),
                "length": float(props.Mass()), "closed": bool(BRep_Tool.IsClosed_s(edge))}
        if c.GetType() == GeomAbs_Line:
            info["kind"] = "line"
        elif c.GetType() == GeomAbs_Circle:
            circ = c.Circle()
            info.update(kind="circle", center=np.array(circ.Location().Coord()), radius=circ.Radius(),
                        axis=np.array(circ.Axis().Direction().Coord()))
        return info

    def face_normal(self, face: Any, point: Sequence[float]) -> np.ndarray:
        """The face's outward unit normal (its orientation counted) at the foot of ``point``."""
        from OCP.BRepGProp import BRepGProp_Face
        surf = BRep_Tool.Surface_s(face)
        proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*map(float, point)), surf)
        u, v = proj.LowerDistanceParameters()
        p, n = gp_Pnt(), gp_Vec()
        BRepGProp_Face(face).Normal(u, v, p, n)
        return np.array(n.Coord()) / n.Magnitude()

    def is_inside(self, solid: Any, point: Sequence[float], tolerance: float = 1e-9) -> bool:
        """True when ``point`` is strictly inside the solid (``BRepClass3d_SolidClassifier``)."""
        from OCP.BRepClass3d import BRepClass3d_SolidClassifier
        from OCP.TopAbs import TopAbs_IN
        cls = BRepClass3d_SolidClassifier(solid, gp_Pnt(*map(float, point)), tolerance)
        return cls.State() == TopAbs_IN

    def distance(self, shape: Any, point: Sequence[float]) -> float:
        """Distance from ``point`` to ``shape`` (``BRepExtrema_DistShapeShape``)."""
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
        from OCP.BRepExtrema import BRepExtrema_DistShapeShape
        vertex = BRepBuilderAPI_MakeVertex(gp_Pnt(*map(float, point))).Vertex()
        dist = BRepExtrema_DistShapeShape(shape, vertex)
        return float(dist.Value())

    def bounding_box(self, shape: Any) -> tuple[np.ndarray, np.ndarray]:
        from OCP.Bnd import Bnd_Box
        from OCP.BRepBndLib import BRepBndLib
        box = Bnd_Box()
        BRepBndLib.Add_s(shape, box, False)
        x0, y0, z0, x1, y1, z1 = box.Get()
        return np.array([x0, y0, z0]), np.array([x1, y1, z1])

    def face_on_range(self, surface: Any, u0: float, u1: float, v0: float, v1: float,
                      tolerance: float = 1e-7) -> Any:
        """The face of ``surface`` (native) over the parameter rectangle [u0, u1] x [v0, v1]
        (a full period gives a seam edge)."""
        maker = BRepBuilderAPI_MakeFace(surface, float(u0), float(u1), float(v0), float(v1), tolerance)
        if not maker.IsDone():
            raise BadInputError(f"OCC could not make a face on the range (error {maker.Error()})")
        return maker.Face()

    def split_face(self, face: Any, edges: Sequence[Any]) -> list:
        """The pieces of ``face`` cut by ``edges`` (edges or faces; OCC's general-fuse splitter)."""
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Splitter
        from OCP.TopTools import TopTools_ListOfShape
        args, tools = TopTools_ListOfShape(), TopTools_ListOfShape()
        args.Append(face)
        for e in edges:
            tools.Append(e)
        splitter = BRepAlgoAPI_Splitter()
        splitter.SetArguments(args)
        splitter.SetTools(tools)
        splitter.Build()
        if not splitter.IsDone():
            raise BadInputError("OCC's splitter could not split the face")
        return self.faces(splitter.Shape())

    def sew(self, faces: Sequence[Any], tolerance: float = 1e-6) -> Any:
        """Faces sewn (``BRepBuilderAPI_Sewing``) into a closed shell, made a solid with its
        outward orientation (``BRepLib::OrientClosedSolid``).  BadInputError when the faces do not
        close up (free edges) or give no solid."""
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
        from OCP.TopAbs import TopAbs_SHELL
        sewing = BRepBuilderAPI_Sewing(tolerance)
        for f in faces:
            sewing.Add(f)
        sewing.Perform()
        if sewing.NbFreeEdges() > 0:
            raise BadInputError(f"the faces do not close up: {sewing.NbFreeEdges()} free edges after sewing")
        sewed = sewing.SewedShape()
        exp = TopExp_Explorer(sewed, TopAbs_SHELL)
        shells = []
        while exp.More():
            shells.append(TopoDS.Shell_s(exp.Current()))
            exp.Next()
        if len(shells) != 1:
            raise BadInputError(f"sewing gave {len(shells)} shells, not one")
        maker = BRepBuilderAPI_MakeSolid(shells[0])
        if not maker.IsDone():
            raise BadInputError("OCC could not make a solid from the sewn shell")
        solid = maker.Solid()
        BRepLib.OrientClosedSolid_s(solid)
        return solid

    def volume(self, shape: Any, eps: float = 1e-12) -> float:
        """Volume by OCC's adaptive integration (``BRepGProp::VolumeProperties`` with ``eps``)."""
        props = GProp_GProps()
        BRepGProp.VolumeProperties_s(shape, props, eps)
        return float(props.Mass())

    def free_edges(self, shape: Any) -> int:
        """Number of edges of ``shape`` bounding only one face (seams and degenerate edges excluded)."""
        n = 0
        for edge in self.edges(shape):
            if BRep_Tool.Degenerated_s(edge):
                continue
            faces = self.edge_faces(shape, edge)
            if len(faces) == 1 and not BRep_Tool.IsClosed_s(edge, faces[0]):
                n += 1
        return n

    def self_intersects(self, shape: Any) -> bool:
        """Whether faces of ``shape`` intersect one another away from their shared edges (OCC's
        ``BRepAlgoAPI_Check`` self-interference test, BOPAlgo_ArgumentAnalyzer): BRepCheck does not look
        for it, and overlapping blends can sew into a closed shell that passes BRepCheck."""
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Check

        check = BRepAlgoAPI_Check(shape, False, True)
        if check.IsValid():
            return False
        # a finding of one face alone is the analyzer's reading of a collapsed edge (an exact sphere or
        # corner patch written with a pole), not faces crossing: only findings of two faces count
        return any(len(list(r.GetFaultyShapes1())) + len(list(r.GetFaultyShapes2())) >= 2 for r in check.Result())

    def max_tolerance(self, shape: Any) -> float:
        """The largest edge tolerance of ``shape``."""
        return max((BRep_Tool.Tolerance_s(e) for e in self.edges(shape)), default=0.0)

    def solid_count(self, shape: Any) -> int:
        from OCP.TopAbs import TopAbs_SOLID
        exp, n = TopExp_Explorer(shape, TopAbs_SOLID), 0
        while exp.More():
            n += 1
            exp.Next()
        return n

    def occ_fillet(self, shape: Any, edges: Sequence[Any], radius: float) -> Any:
        """OCC's own ``BRepFilletAPI_MakeFillet`` on ``edges`` (the fallback); BadInputError when it fails."""
        from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
        maker = BRepFilletAPI_MakeFillet(shape)
        for e in edges:
            maker.Add(float(radius), e)
        try:
            maker.Build()
        except Exception as exc:  # OCC raises Standard_Failure subclasses
            raise BadInputError(f"OCC's BRepFilletAPI_MakeFillet failed: {exc}") from None
        if not maker.IsDone():
            raise BadInputError("OCC's BRepFilletAPI_MakeFillet failed")
        return maker.Shape()

    def planar_face_from_edges(self, edges: Sequence[Any]) -> Any:
        """The planar face bounded by ``edges`` (one closed loop, in order)."""
        wire = BRepBuilderAPI_MakeWire()
        for e in edges:
            wire.Add(e)
        if not wire.IsDone():
            raise BadInputError("the edges do not make a connected wire")
        maker = BRepBuilderAPI_MakeFace(wire.Wire(), True)
        if not maker.IsDone():
            raise BadInputError(f"OCC could not make a planar face from the wire (error {maker.Error()})")
        return maker.Face()

    # ------------------------------------------------------------------ sampling (freecad_blendspline.check)
    def edge_points(self, edge: Any, n: int = 16) -> np.ndarray:
        """``n`` points of the edge at uniform parameters of its curve, ends included
        (``BRepAdaptor_Curve``, the edge's location counted); shape (n, 3)."""
        from OCP.BRepAdaptor import BRepAdaptor_Curve
        c = BRepAdaptor_Curve(edge)
        ts = np.linspace(c.FirstParameter(), c.LastParameter(), int(n))
        return np.array([c.Value(float(t)).Coord() for t in ts]).reshape(-1, 3)

    def face_normals(self, face: Any, points: np.ndarray) -> np.ndarray:
        """The face's outward unit normals (orientation counted, ``BRepGProp_Face``) at the feet of
        ``points`` on its surface (one ``GeomAPI_ProjectPointOnSurf``, initialised once: ``face_normal``
        for many points); NaN rows where the projection fails or ``|S_u x S_v|`` is at most 1e-10 of
        its largest over the points (a collapsed iso-curve: the direction is noise).  Shape (k, 3)."""
        from OCP.BRepGProp import BRepGProp_Face
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        surf = BRep_Tool.Surface_s(face)
        u0, u1, v0, v1 = surf.Bounds()  # the whole surface, as face_normal's projection
        big = 1e6
        proj = GeomAPI_ProjectPointOnSurf()
        proj.Init(surf, max(u0, -big), min(u1, big), max(v0, -big), min(v1, big))
        prop = BRepGProp_Face(face)
        out = np.full((len(pts), 3), np.nan)
        p, d = gp_Pnt(), gp_Vec()
        for k, q in enumerate(pts):
            proj.Perform(gp_Pnt(*map(float, q)))
            if not proj.IsDone() or proj.NbPoints() == 0:
                continue
            u, v = proj.LowerDistanceParameters()
            prop.Normal(u, v, p, d)
            out[k] = d.Coord()
        return _unit_rows(out)

    def face_samples(self, face: Any, n: int = 16) -> tuple[np.ndarray, np.ndarray]:
        """Points and outward unit normals (the face's orientation counted, ``BRepGProp_Face``) at
        the nodes of an ``n`` x ``n`` grid over the face's parameter bounds (``BRepTools::UVBounds``)
        that lie in the face (``BRepTopAdaptor_FClass2d``: in or on its boundary); nodes where
        ``|S_u x S_v|`` is at most 1e-10 of its largest value on the nodes (a pole of a sphere, a
        collapsed iso-curve, where the normal's direction is rounding noise) are left out, as in
        :func:`kernel.envelope.grid_points_normals`.  Shapes (k, 3)."""
        from OCP.BRepGProp import BRepGProp_Face
        from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
        from OCP.TopAbs import TopAbs_OUT
        u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
        inside = BRepTopAdaptor_FClass2d(face, 1e-9)
        prop = BRepGProp_Face(face)
        pts, nrm = [], []
        p, d = gp_Pnt(), gp_Vec()
        for u in np.linspace(u0, u1, int(n)):
            for v in np.linspace(v0, v1, int(n)):
                if inside.Perform(gp_Pnt2d(float(u), float(v))) == TopAbs_OUT:
                    continue
                prop.Normal(float(u), float(v), p, d)
                pts.append(p.Coord())
                nrm.append(d.Coord())
        return _unit_normals(pts, nrm)

    def merge_faces(self, faces: Sequence[Any]) -> list:
        """The union of coplanar faces: fused (``BRepAlgoAPI_Fuse``) and their common edges removed
        (``ShapeUpgrade_UnifySameDomain``)."""
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
        from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
        shape = faces[0]
        for f in faces[1:]:
            fuse = BRepAlgoAPI_Fuse(shape, f)
            if not fuse.IsDone():
                raise BadInputError("OCC could not fuse the faces")
            shape = fuse.Shape()
        unify = ShapeUpgrade_UnifySameDomain(shape, True, True, True)
        unify.Build()
        return self.faces(unify.Shape())
