"""Pipe and fitted rolling-ball blends on BRep solids (freecad_blendspline.solid), the same cases in both
backends: closed edges whose blend is no analytic cylinder or torus.  The pipe tee (a R5 main and a R3
branch, its quartic edge cut in two by the main's seam, or whole) and its relatives (an oblique branch,
an offset branch on a moved solid, a branch into a sphere or a cone, a cross hole: convex) get fitted,
certified NURBS; a plate with an oblique boss and the equal tee (R5 x R5, whose blend pinches to a
point where the cylinders are tangent) get exact rational pipes.

References, all independent of the code under test:

* validity, one solid, free edges, edge tolerances: OCC (BRepCheck_Analyzer, the shape's tolerances);
* G1: OCC's normals of the two faces (BRepGProp_Face, orientation counted) at points of every edge of
  the blend faces, the points evaluated on the edge by OCC; at most 0.01 degrees;
* envelope error: points of the blend face and its normal n by OCC (D1 of the face's surface, turned
  as OCC's face normal); the ball centre ``c = p + r n`` (outside the material at a concave edge,
  ``p - r n`` inside at a convex one) must be at distance r from both surfaces, measured by the
  analytic distance functions below (to a cylinder's axis, a sphere's centre, a plane, a cone's
  generatrix), not by the kernel;
* volume: the unblended tee's by 1D quadrature (the main cylinder plus the branch outside it), and the
  blended tee's (a) against the planar fillet section r^2 (cot(psi/2) - (pi - psi)/2) of the wedge of
  opening psi (from OCC's normals of the two faces along the original edge) integrated over the edge's
  length: a first-order estimate that ignores the surfaces' curvature (error of order r/R: within 5 %
  on the tee, 14 % off on the branch into a sphere, so used on the tee only), (b) with the branch's top
  rim blended too (an exact torus), less by the rim's Pappus volume; in every case (c) against OCC's
  own fillet (BRepFilletAPI_MakeFillet) of the same chain of edges: ``|V - V_occ| <= (e_occ + e) A``,
  e the two blends' envelope errors measured as above, A our blend's area.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from freecad_blendspline.backends import get_backend
from freecad_blendspline.solid import blend_edges, blend_solid
from kernel.errors import BadInputError, RadiusTooLargeError, UnsupportedError
from tests.test_solid import accurate_volume, assert_sound

BACKENDS = ["ocp", "freecad"]
G1_LIMIT_DEG = 0.01


@pytest.fixture(scope="module", params=BACKENDS)
def backend(request):
    return get_backend(request.param)


# --------------------------------------------------------------------------- solids, in either backend


def cylinder(bk, r, base, axis, h, seam_down=False):
    """A solid cylinder; ``seam_down``: its seam turned to the side opposite the default."""
    if bk.name == "ocp":
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
        from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
        ax = gp_Ax2(gp_Pnt(*base), gp_Dir(*axis))
        if seam_down:
            ax = gp_Ax2(gp_Pnt(*base), gp_Dir(*axis), gp_Dir(*(-np.array(ax.XDirection().Coord()))))
        return BRepPrimAPI_MakeCylinder(ax, r, h).Shape()
    import FreeCAD
    import Part
    c = Part.makeCylinder(r, h, FreeCAD.Vector(*base), FreeCAD.Vector(*axis))
    if seam_down:
        c.rotate(FreeCAD.Vector(*base), FreeCAD.Vector(*axis), 180.0)
    return c


def box(bk, corner, size):
    if bk.name == "ocp":
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
        from OCP.gp import gp_Pnt
        return BRepPrimAPI_MakeBox(gp_Pnt(*corner), *size).Shape()
    import FreeCAD
    import Part
    return Part.makeBox(*size, FreeCAD.Vector(*corner))


def ball(bk, centre, r):
    if bk.name == "ocp":
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere
        from OCP.gp import gp_Pnt
        return BRepPrimAPI_MakeSphere(gp_Pnt(*centre), r).Shape()
    import FreeCAD
    import Part
    return Part.makeSphere(r, FreeCAD.Vector(*centre))


def frustum(bk, r1, r2, h, base, axis):
    if bk.name == "ocp":
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeCone
        from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
        return BRepPrimAPI_MakeCone(gp_Ax2(gp_Pnt(*base), gp_Dir(*axis)), r1, r2, h).Shape()
    import FreeCAD
    import Part
    return Part.makeCone(r1, r2, h, FreeCAD.Vector(*base), FreeCAD.Vector(*axis))


TURN_AXIS, TURN_ANGLE, SHIFT = np.array([0.3, -0.5, 0.8]) / math.sqrt(0.98), 0.7, np.array([10.0, -3.0, 7.0])


def turn(v):
    """The rotation by TURN_ANGLE about TURN_AXIS (Rodrigues) of a vector."""
    v = np.asarray(v, float)
    k, c, s = TURN_AXIS, math.cos(TURN_ANGLE), math.sin(TURN_ANGLE)
    return v * c + np.cross(k, v) * s + k * (k @ v) * (1.0 - c)


def moved(bk, shape):
    """The shape turned by TURN_ANGLE about TURN_AXIS through the origin, then shifted by SHIFT, as a
    location (OCP: BRepBuilderAPI_Transform without copying; FreeCAD: its placement): its faces are
    located, their surfaces not moved."""
    if bk.name == "ocp":
        from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
        from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
        rot, move = gp_Trsf(), gp_Trsf()
        rot.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(*TURN_AXIS)), TURN_ANGLE)
        move.SetTranslation(gp_Vec(*SHIFT))
        return BRepBuilderAPI_Transform(shape, move.Multiplied(rot), False).Shape()
    import FreeCAD
    shape.rotate(FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(*TURN_AXIS), math.degrees(TURN_ANGLE))
    shape.translate(FreeCAD.Vector(*SHIFT))
    return shape


def cut(bk, a, b):
    if bk.name == "ocp":
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
        from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
        unify = ShapeUpgrade_UnifySameDomain(BRepAlgoAPI_Cut(a, b).Shape(), True, True, True)
        unify.Build()
        return unify.Shape()
    return a.cut(b).removeSplitter()


def fuse(bk, a, b):
    if bk.name == "ocp":
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
        from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
        unify = ShapeUpgrade_UnifySameDomain(BRepAlgoAPI_Fuse(a, b).Shape(), True, True, True)
        unify.Build()
        return unify.Shape()
    return a.fuse(b).removeSplitter()


# --------------------------------------------------------------------------- analytic distances


class Cyl:
    def __init__(self, origin, axis, radius):
        self.o, self.a, self.r = np.array(origin, float), np.array(axis, float) / np.linalg.norm(axis), radius

    def distance(self, p):
        d = p - self.o
        return abs(float(np.linalg.norm(d - (d @ self.a) * self.a)) - self.r)


class Sph:
    def __init__(self, centre, radius):
        self.c, self.r = np.array(centre, float), radius

    def distance(self, p):
        return abs(float(np.linalg.norm(p - self.c)) - self.r)


class Pln:
    def __init__(self, origin, normal):
        self.o, self.n = np.array(origin, float), np.array(normal, float) / np.linalg.norm(normal)

    def distance(self, p):
        return abs(float((p - self.o) @ self.n))


class Con:
    """The cone nappe with ``apex``, ``axis`` into the opening and half angle ``alpha``: in the meridian
    half plane (rho, h) the generatrix is the line through the apex at alpha from the axis, at distance
    |rho cos(alpha) - h sin(alpha)| from a point whose foot lies on the nappe."""

    def __init__(self, apex, axis, alpha):
        self.p, self.a, self.alpha = np.array(apex, float), np.array(axis, float) / np.linalg.norm(axis), alpha

    def distance(self, p):
        d = p - self.p
        h = float(d @ self.a)
        rho = float(np.linalg.norm(d - h * self.a))
        return abs(rho * math.cos(self.alpha) - h * math.sin(self.alpha))


TILT = math.radians(30.0)   # the oblique boss
BRANCH_TILT = 0.3           # the oblique branch, radians from z towards x
CONE_HALF = math.atan(0.5)  # the frustum R5 at z = 0 to R1 at z = 8: apex at z = 10


def tee(bk, branch_radius=3.0, height=15.0, seam_down=False):
    """The pipe tee: main cylinder R5 along x (x in [-15, 15]) and a branch along z from its axis up to
    ``height``."""
    return fuse(bk, cylinder(bk, 5.0, (-15, 0, 0), (1, 0, 0), 30.0, seam_down),
                cylinder(bk, branch_radius, (0, 0, 0), (0, 0, 1), height))


# name: (solid builder, a point of the edge, radius, the two analytic surfaces, blend kind, blend faces,
# convex)
CASES = {
    "tee, main seam away from the branch": (
        lambda bk: tee(bk, seam_down=True), [0.0, 3.0, 4.0], 1.0,
        (Cyl((0, 0, 0), (1, 0, 0), 5.0), Cyl((0, 0, 0), (0, 0, 1), 3.0)), "fitted", 1, False),
    "oblique branch": (
        lambda bk: fuse(bk, cylinder(bk, 5.0, (-15, 0, 0), (1, 0, 0), 30.0),
                        cylinder(bk, 2.0, (0, 0, 0), (math.sin(BRANCH_TILT), 0, math.cos(BRANCH_TILT)), 14.0)),
        [math.sqrt(21.0) * math.tan(BRANCH_TILT), 2.0, math.sqrt(21.0)], 0.8,
        (Cyl((0, 0, 0), (1, 0, 0), 5.0), Cyl((0, 0, 0), (math.sin(BRANCH_TILT), 0, math.cos(BRANCH_TILT)), 2.0)),
        "fitted", 1, False),
    "offset branch, the solid moved (located faces)": (
        lambda bk: moved(bk, fuse(bk, cylinder(bk, 5.0, (-15, 0, 0), (1, 0, 0), 30.0),
                                  cylinder(bk, 2.0, (0, 1.5, 0), (0, 0, 1), 14.0))),
        turn([0.0, 3.5, math.sqrt(25.0 - 3.5 ** 2)]) + SHIFT, 0.8,
        (Cyl(SHIFT, turn((1, 0, 0)), 5.0), Cyl(turn((0, 1.5, 0)) + SHIFT, turn((0, 0, 1)), 2.0)), "fitted", 1, False),
    "branch into a sphere": (
        lambda bk: fuse(bk, ball(bk, (0, 0, 0), 5.0), cylinder(bk, 2.0, (1, 0.5, 0), (0, 0, 1), 9.0)),
        [3.0, 0.5, math.sqrt(25.0 - 9.25)], 0.8,
        (Sph((0, 0, 0), 5.0), Cyl((1, 0.5, 0), (0, 0, 1), 2.0)), "fitted", 1, False),
    "branch into a cone": (
        lambda bk: fuse(bk, frustum(bk, 5.0, 1.0, 8.0, (0, 0, 0), (0, 0, 1)),
                        cylinder(bk, 1.2, (0, 0.5, 3), (1, 0, 0), 8.0)),
        [math.sqrt(2.9 ** 2 - 0.25), 0.5, 4.2], 0.4,
        (Con((0, 0, 10), (0, 0, -1), CONE_HALF), Cyl((0, 0.5, 3), (1, 0, 0), 1.2)), "fitted", 1, False),
    "oblique boss on a plate": (
        lambda bk: fuse(bk, box(bk, (-10, -10, -3), (20, 20, 3)),
                        cylinder(bk, 2.0, (-1.5 * math.tan(TILT), 0, -1.5), (math.sin(TILT), 0, math.cos(TILT)), 8.0)),
        [2.0 / math.cos(TILT), 0.0, 0.0], 0.5,
        (Pln((0, 0, 0), (0, 0, 1)), Cyl((0, 0, 0), (math.sin(TILT), 0, math.cos(TILT)), 2.0)), "exact pipe", 1, False),
    "cross hole through the main (convex)": (
        lambda bk: cut(bk, cylinder(bk, 5.0, (-15, 0, 0), (1, 0, 0), 30.0),
                       cylinder(bk, 2.0, (0, 0, -10), (0, 0, 1), 20.0)),
        [0.0, 2.0, math.sqrt(21.0)], 0.5,
        (Cyl((0, 0, 0), (1, 0, 0), 5.0), Cyl((0, 0, 0), (0, 0, 1), 2.0)), "fitted", 1, True),
    "equal tee": (
        lambda bk: tee(bk, branch_radius=5.0), [4.0, 3.0, 4.0], 1.0,
        (Cyl((0, 0, 0), (1, 0, 0), 5.0), Cyl((0, 0, 0), (0, 0, 1), 5.0)), "exact pipe", 2, False),
}


# --------------------------------------------------------------------------- measurements


def edge_points(bk, edge, n):
    """n points of the edge, interior parameters only, evaluated by OCC."""
    if bk.name == "ocp":
        from OCP.BRepAdaptor import BRepAdaptor_Curve
        c = BRepAdaptor_Curve(edge)
        t = np.linspace(c.FirstParameter(), c.LastParameter(), n + 2)[1:-1]
        return np.array([c.Value(float(x)).Coord() for x in t])
    t = np.linspace(edge.FirstParameter, edge.LastParameter, n + 2)[1:-1]
    return np.array([tuple(edge.valueAt(float(x))) for x in t])


def blend_faces(bk, shape):
    return [f for f in bk.faces(shape) if bk.face_info(f)["surface"] == "bspline"]


def g1_jumps(bk, shape, face, n=12):
    """The largest angle (degrees) between the normals of ``face`` and its neighbour at n points of
    each of its edges that bound two faces, and the number of such edges."""
    worst, count = 0.0, 0
    for e in bk.edges(face):
        faces = bk.edge_faces(shape, e)
        if len(faces) != 2:
            continue   # a seam or a degenerate edge
        count += 1
        for p in edge_points(bk, e, n):
            n0, n1 = (bk.face_normal(f, p) for f in faces)
            worst = max(worst, math.degrees(math.atan2(float(np.linalg.norm(np.cross(n0, n1))), float(n0 @ n1))))
    return worst, count


def envelope_error(bk, face, surfaces, r, n=(33, 9), convex=False):
    """Largest | distance(c, S_k) - r | over the ball centres c = p -+ r n (the ball inside the material
    at a ``convex`` edge, outside at a concave one) at an n grid of the face's
    parameter box: p and the unit normal Su x Sv by OCC's evaluation of the face's surface (D1), turned
    outward as OCC's face normal (BRepGProp_Face) at the middle of the box; points where the surface
    degenerates (Su x Sv ~ 0) skipped."""
    u0, u1, v0, v1 = bk.face_info(face)["bounds"]
    native = bk.face_surface(face)
    _, su, sv, *_ = bk.surface_derivatives(native, 0.5 * (u0 + u1), 0.5 * (v0 + v1))
    p_mid = bk.evaluate_surface(native, np.array([0.5 * (u0 + u1)]), np.array([0.5 * (v0 + v1)]))[0]
    sign = 1.0 if float(np.cross(su, sv) @ bk.face_normal(face, p_mid)) > 0 else -1.0
    typical = float(np.linalg.norm(np.cross(su, sv)))
    err = 0.0
    for u in np.linspace(u0, u1, n[0]):
        for v in np.linspace(v0, v1, n[1]):
            p, su, sv, *_ = bk.surface_derivatives(native, u, v)
            nrm = np.cross(su, sv)
            if np.linalg.norm(nrm) <= 1e-6 * typical:
                continue   # a pinched end of the equal tee's pipes (a row of poles at one point): no normal
            c = p + (-1.0 if convex else 1.0) * sign * r * nrm / np.linalg.norm(nrm)
            err = max(err, max(abs(s.distance(c) - r) for s in surfaces))
    return err


def the_chain(bk, shape, near):
    """The two faces of the edge nearest ``near`` and the edges between them connected to it (through
    common end points)."""
    e0 = min(bk.edges(shape), key=lambda e: bk.distance(e, near))
    pair = bk.edge_faces(shape, e0)
    assert len(pair) == 2
    shared = [e for e in bk.edges(shape) if all(any(bk.is_same(f, g) for g in bk.edge_faces(shape, e)) for f in pair)]
    ends = [(bk.edge_info(e)["first"], bk.edge_info(e)["last"]) for e in shared]
    chain = [next(i for i, e in enumerate(shared) if bk.is_same(e, e0))]
    grown = True
    while grown:
        grown = False
        for j in range(len(shared)):
            if j not in chain and any(np.linalg.norm(a - b) < 1e-7 for i in chain for a in ends[i] for b in ends[j]):
                chain.append(j)
                grown = True
    return pair, [shared[i] for i in chain]


def section_estimate(bk, shape, near, r, n=200):
    """The material a fillet r adds along the chain of edges at ``near``: the planar wedge section
    r^2 (cot(psi/2) - (pi - psi)/2), psi = pi - the angle between the faces' normals, integrated over
    the edges' length (trapezoids on n points per edge, plus the ends)."""
    pair, chain = the_chain(bk, shape, near)
    total = 0.0
    for e in chain:
        info = bk.edge_info(e)
        pts = np.vstack([info["first"], edge_points(bk, e, n), info["last"]])
        area = []
        for p in pts:
            n0, n1 = (bk.face_normal(f, p) for f in pair)
            psi = math.pi - math.atan2(float(np.linalg.norm(np.cross(n0, n1))), float(n0 @ n1))
            area.append(r * r * (1.0 / math.tan(0.5 * psi) - 0.5 * (math.pi - psi)) if psi > 1e-9 else 0.0)
        ds = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        total += float(np.sum(0.5 * (np.array(area[1:]) + np.array(area[:-1])) * ds))
    return total


def assert_near_occ_fillet(bk, solid0, chain, r, surfaces, volume, err, faces, tmp_path, convex=False):
    """OCC's fillet of the same chain: valid, its envelope error e_occ measured as ours, and its volume
    within (e_occ + err) times our blend's area of ``volume``."""
    occ = bk.occ_fillet(solid0, chain, r)
    assert bk.is_valid(occ)
    e_occ = max(envelope_error(bk, f, surfaces, r, convex=convex) for f in blend_faces(bk, occ))
    assert 1e-6 < e_occ < 1e-2   # OCC approximates (anchors.md: ~1e-3 on the tee)
    area = sum(accurate_area(bk, f, tmp_path) for f in faces)
    assert abs(volume - accurate_volume(bk, occ, tmp_path)) <= (e_occ + err) * area


def accurate_area(bk, shape, tmp_path):
    """OCC's adaptive surface area (through a BREP file into OCP for FreeCAD shapes)."""
    ocp = get_backend("ocp")
    if bk.name == "ocp":
        return ocp.area(shape)
    path = str(tmp_path / "face.brep")
    bk.write_brep(shape, path)
    return ocp.area(ocp.read_brep(path))


# --------------------------------------------------------------------------- tests


def tee_union_volume(rb=3.0, rm=5.0, length=30.0, height=15.0):
    """The unblended tee: the main cylinder plus the branch's part outside it, pi rb^2 height minus
    the integral over the branch's disc of the main's top sqrt(rm^2 - y^2) (1D in y: the chord
    2 sqrt(rb^2 - y^2) times that height)."""
    inner, _ = integrate.quad(lambda y: 2.0 * math.sqrt(rb * rb - y * y) * math.sqrt(rm * rm - y * y), -rb, rb,
                              epsabs=1e-13, epsrel=1e-13)
    return math.pi * rm * rm * length + math.pi * rb * rb * height - inner


def test_pipe_tee_fitted_blend(backend, tmp_path):
    bk = backend
    solid0 = tee(bk)
    union = tee_union_volume()
    v0 = accurate_volume(bk, solid0, tmp_path)
    assert v0 == pytest.approx(union, rel=1e-10)
    n0 = len(bk.faces(solid0))
    r = 1.0
    surfaces = (Cyl((0, 0, 0), (1, 0, 0), 5.0), Cyl((0, 0, 0), (0, 0, 1), 3.0))
    # the main's seam runs through the branch: the quartic edge comes in two halves, blended as one chain
    pair, chain = the_chain(bk, solid0, [0.0, 3.0, 4.0])
    assert len(chain) == 2
    halves = [{"near": bk.edge_info(e)["mid"].tolist()} for e in chain]
    result = blend_solid(solid0, halves, r)
    solid = result.shape
    assert_sound(bk, solid)
    assert len(result.edges) == 2 and all(e.kind == "fitted" and e.convex is False for e in result.edges)
    cert = result.edges[0].certificate
    assert cert.bound <= 1e-6 and cert.measured <= cert.bound
    (face,) = blend_faces(bk, solid)
    assert len(bk.faces(solid)) == n0 + 1
    jump, edges = g1_jumps(bk, solid, face)
    assert edges >= 2 and jump <= G1_LIMIT_DEG
    err = envelope_error(bk, face, surfaces, r)
    assert err <= 1e-6
    # the input is not modified
    assert len(bk.faces(solid0)) == n0 and accurate_volume(bk, solid0, tmp_path) == pytest.approx(union, rel=1e-10)
    # volume: more than the union, by about the planar section estimate, and by OCC's fillet to within
    # the two blends' envelope errors times the blend area
    vol = accurate_volume(bk, solid, tmp_path)
    added = vol - union
    assert added > 0.0
    assert added == pytest.approx(section_estimate(bk, solid0, [0.0, 3.0, 4.0], r), rel=0.05)
    assert_near_occ_fillet(bk, solid0, chain, r, surfaces, vol, err, [face], tmp_path)
    # with the branch's top rim as well (an exact torus, convex, on the branch face the foot's blend also
    # cuts): the foot's blend is the same, so the volume drops by the rim's Pappus ring, its section
    # (1 - pi/4) r^2 at 3 - r (5/6 - pi/4) / (1 - pi/4) from the axis
    both = blend_solid(solid0, halves + [{"near": [0.0, 3.0, 15.0]}], [r, r, 0.5])
    assert_sound(bk, both.shape)
    assert [e.kind for e in both.edges] == ["fitted", "fitted", "exact torus"]
    ring = 2 * math.pi * (3.0 * 0.5 ** 2 * (1 - math.pi / 4) - 0.5 ** 3 * (5 / 6 - math.pi / 4))
    assert vol - accurate_volume(bk, both.shape, tmp_path) == pytest.approx(ring, rel=1e-9)
    # STEP keeps it valid, with the same faces
    path = str(tmp_path / "tee.step")
    bk.write_step(solid, path)
    back = bk.read_step(path)
    assert bk.is_valid(back) and len(blend_faces(bk, back)) == 1 and len(bk.faces(back)) == n0 + 1


@pytest.mark.parametrize("case", sorted(CASES))
def test_closed_edges_with_pipe_and_fitted_blends(backend, case, tmp_path):
    bk = backend
    build, near, r, surfaces, kind, n_faces, convex = CASES[case]
    solid0 = build(bk)
    v0, n0 = accurate_volume(bk, solid0, tmp_path), len(bk.faces(solid0))
    result = blend_solid(solid0, {"near": near}, r)
    solid = result.shape
    assert_sound(bk, solid)
    assert [e.kind for e in result.edges] == [kind] and result.edges[0].convex is convex
    cert = result.edges[0].certificate
    assert cert.bound <= 1e-6 and cert.measured <= 1e-6
    faces = blend_faces(bk, solid)
    assert len(faces) == n_faces
    err = 0.0
    for f in faces:
        jump, edges = g1_jumps(bk, solid, f)
        assert edges >= 2 and jump <= G1_LIMIT_DEG, (jump, edges)
        err = max(err, envelope_error(bk, f, surfaces, r, convex=convex))
    assert err <= 1e-6
    assert len(bk.faces(solid0)) == n0 and accurate_volume(bk, solid0, tmp_path) == pytest.approx(v0, rel=1e-12)
    vol = accurate_volume(bk, solid, tmp_path)
    assert (vol < v0) if convex else (vol > v0)
    _, chain = the_chain(bk, solid0, near)
    assert_near_occ_fillet(bk, solid0, chain, r, surfaces, vol, err, faces, tmp_path, convex)


def _tee_limit() -> float:
    """The tee's largest radius (the spine's curvature: r * kappa = 1): the root of
    r^2 (1 / (16 + 4 r) + 1 / (3 + r)^2) = 1 (see test_rolling_ball), by bisection."""
    lo, hi = 1.0, 10.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mid * mid * (1.0 / (16.0 + 4.0 * mid) + 1.0 / (3.0 + mid) ** 2) < 1.0 else (lo, mid)
    return lo


def test_radius_above_the_tee_limit(backend):
    bk = backend
    with pytest.raises(RadiusTooLargeError, match=r"edge \d+, the curve from .*largest feasible radius") as info:
        blend_edges(tee(bk), {"near": [0.0, 3.0, 4.0]}, 4.8)
    assert info.value.limit == pytest.approx(_tee_limit(), rel=1e-5)


def test_contact_running_off_a_short_branch(backend):
    # the branch ends at z = 7; the ball's contact on it is highest where the branch meets the main's top
    # line (x = +-3, y = 0): the ball centre (3 + r, 0, 5 + r) touches the branch at z = 5 + r, so the
    # largest radius is 2
    bk = backend
    solid0 = tee(bk, height=7.0)
    with pytest.raises(RadiusTooLargeError, match=r"edge \d+, the curve from .*runs off a face") as info:
        blend_edges(solid0, {"near": [0.0, 3.0, 4.0]}, 2.2)
    assert info.value.limit == pytest.approx(2.0, abs=3e-7)
    assert_sound(bk, blend_edges(solid0, {"near": [0.0, 3.0, 4.0]}, 1.99))


def test_one_radius_per_closed_chain(backend):
    bk = backend
    solid0 = tee(bk)
    _, chain = the_chain(bk, solid0, [0.0, 3.0, 4.0])
    with pytest.raises(BadInputError, match="one closed chain"):
        blend_edges(solid0, [{"near": bk.edge_info(e)["mid"].tolist()} for e in chain], [1.0, 1.2])


def test_blend_solid_job_reports_the_fitted_certificate(tmp_path):
    # the job on a STEP tee: the fitted edge's certificate is the kernel's (not exact, bound <= tolerance),
    # and so is the report's; the solid read back is valid with one B-spline face more
    import json

    from tests.test_jobs import run_cli

    ocp = get_backend("ocp")
    solid0 = tee(ocp)
    ocp.write_step(solid0, str(tmp_path / "tee.step"))
    job = {"format": "blendspline/1", "job": "blend_solid", "tolerance": 1e-6, "input": "tee.step",
           "edges": [{"near": [0.0, 3.0, 4.0], "radius": 1.0}]}
    proc, report, out = run_cli(tmp_path, job)
    assert proc.returncode == 0, json.dumps(report)[:2000]
    (edge,) = report["edges"]
    assert edge["kind"] == "fitted" and not edge["certificate"]["exact"]
    assert 0.0 < edge["certificate"]["bound"] <= 1e-6
    cert = report["certificate"]
    assert not cert["exact"] and cert["bound"] == edge["certificate"]["bound"] and cert["measured"] <= 1e-6
    assert report["valid"] and report["max_edge_tolerance"] <= 1e-6
    back = ocp.read_step(str(out))
    assert ocp.is_valid(back) and len(blend_faces(ocp, back)) == 1
    assert len(ocp.faces(back)) == len(ocp.faces(solid0)) + 1


def test_open_fitted_edge_is_not_supported_yet(backend):
    # a branch at the main's end (x = 14, R3, the main ends at x = 15): the foot runs out onto the end face
    bk = backend
    solid0 = fuse(bk, cylinder(bk, 5.0, (-15, 0, 0), (1, 0, 0), 30.0), cylinder(bk, 3.0, (14, 0, 0), (0, 0, 1), 12.0))
    with pytest.raises(UnsupportedError, match=r"edge \d+, the curve from .*: an open edge with a fitted blend"):
        blend_edges(solid0, {"near": [14.0, 3.0, 4.0]}, 1.0)
