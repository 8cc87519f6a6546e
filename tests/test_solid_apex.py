"""Vertices of N = 4, 5, 6 blended edges (freecad_blendspline.solid): the apex of a regular N-sided
pyramid with its side edges blended at r = 0.5, each side edge ending on an end cap square to it; the
same cases in both backends (FreeCAD's input read from a BREP file written by OCP).

The volume is compared with a reference computed here from the geometry alone.  The removed region D
(between the pyramid and the blended solid) is bounded by pieces of the side planes, the N cylinders
from the plane through the ball centre c normal to their edge to the caps, the ball's spherical N-gon
and the N fillet sections on the caps.  By the divergence theorem with the origin at the apex,
``|D| = (1/3) (sum over its faces of the integral of p.n)`` (n out of D):

* side planes: they pass through the apex, p.n = 0;
* cap k (square to edge e_k at distance L): p.n = L over the fillet section, of area
  ``r^2 (cot(phi/2) - (pi - phi)/2)`` (phi the interior dihedral angle);
* cylinder k (axis through c along e_k, radial directions rho on the arc from the outward normals
  m_k to m_(k+1)): p.n = -(c.rho) - r, so its flux is ``(L - c.e_k) r int (-(c.rho) - r) dtheta``,
  with ``int rho dtheta = sin(a) m_k + (1 - cos(a)) w`` over the arc of angle a;
* the ball's polygon (vertices m_k on the unit sphere): p.n = -(c.nu) - r, flux ``-r^2 c.int nu dOmega
  - r^3 Omega``; Omega by the Van Oosterom-Strackee formula on the fan about the axis, ``int nu
  dOmega`` = half the sum of the arcs' angles times their planes' unit normals toward the polygon (both
  checked here against a quadrature in spherical coordinates).

The unblended solid's volume and the result's are OCC's adaptive integration.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from freecad_blendspline.backends import get_backend
from freecad_blendspline.solid import blend_solid
from kernel.errors import UnsupportedError
from tests.test_solid_corners import accurate_volume, edge_points

BETA = math.radians(50.0)   # the side faces' normals make this angle with the axis
LENGTH = 6.0                # each side edge is capped this far from the apex
R = 0.5
G1_DEG = 0.01


def pyramid_normals(n: int) -> list[np.ndarray]:
    return [np.array([math.cos(2 * math.pi * k / n) * math.sin(BETA), math.sin(2 * math.pi * k / n) * math.sin(BETA),
                      math.cos(BETA)]) for k in range(n)]


def edge_dirs(n: int) -> list[np.ndarray]:
    """Unit directions from the apex along side edge k (between faces k and k + 1)."""
    m = pyramid_normals(n)
    out = []
    for k in range(n):
        d = np.cross(m[k], m[(k + 1) % n])
        d = d / np.linalg.norm(d)
        out.append(-d if d[2] > 0 else d)
    return out


def capped_pyramid_ocp(n: int, height: float = 20.0, big: float = 50.0):
    """bench/bench_solids.py's ``_capped_pyramid``: the pyramid with apex at the origin and faces
    ``m_k . x = 0``, base z = -height, each side edge cut at LENGTH from the apex by a plane square to it."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakePolygon, BRepBuilderAPI_MakeSolid, \
        BRepBuilderAPI_Sewing
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
    from OCP.TopoDS import TopoDS

    normals = pyramid_normals(n)
    base = []
    for k in range(n):
        d = np.cross(normals[k], normals[(k + 1) % n])
        base.append(d * (-height / d[2]))

    def face(pts):
        poly = BRepBuilderAPI_MakePolygon()
        for p in pts:
            poly.Add(gp_Pnt(*map(float, p)))
        poly.Close()
        return BRepBuilderAPI_MakeFace(poly.Wire(), True).Face()

    sew = BRepBuilderAPI_Sewing(1e-7)
    for k in range(n):
        sew.Add(face([np.zeros(3), base[(k - 1) % n], base[k]]))
    sew.Add(face(base[::-1]))
    sew.Perform()
    solid = BRepBuilderAPI_MakeSolid(TopoDS.Shell_s(sew.SewedShape())).Solid()
    for d in edge_dirs(n):
        ax = gp_Ax2(gp_Pnt(*map(float, LENGTH * d)), gp_Dir(*map(float, d)))
        x, y = np.array(ax.XDirection().Coord()), np.array(ax.YDirection().Coord())
        corner = LENGTH * d - big * (x + y)
        box_ax = gp_Ax2(gp_Pnt(*map(float, corner)), gp_Dir(*map(float, d)), gp_Dir(*map(float, x)))
        cut = BRepAlgoAPI_Cut(solid, BRepPrimAPI_MakeBox(box_ax, 2 * big, 2 * big, big).Shape()).Shape()
        unify = ShapeUpgrade_UnifySameDomain(cut, True, True, True)
        unify.Build()
        solid = unify.Shape()
    return solid


def capped_pyramid(backend, n: int, tmp_path):
    solid = capped_pyramid_ocp(n)
    if backend.name == "ocp":
        return solid
    path = str(tmp_path / f"pyramid{n}.brep")
    get_backend("ocp").write_brep(solid, path)
    return backend.read_brep(path)


# --------------------------------------------------------------------------- the independent reference


def _unit(v):
    return v / np.linalg.norm(v)


def ball_polygon(n: int) -> tuple[float, np.ndarray]:
    """(Omega, int nu dOmega) of the unit-sphere polygon with vertices m_k (closed forms, module docstring)."""
    m = pyramid_normals(n)
    z = np.array([0.0, 0.0, 1.0])
    omega, vec = 0.0, np.zeros(3)
    for k in range(n):
        a, b = m[k], m[(k + 1) % n]
        omega += 2.0 * math.atan2(abs(float(z @ np.cross(a, b))), 1.0 + float(a @ b + b @ z + z @ a))
        nk = _unit(np.cross(a, b))
        nk = nk if nk @ z > 0 else -nk
        vec += 0.5 * math.acos(float(a @ b)) * nk
    return omega, vec


def ball_polygon_quadrature(n: int, nodes: int = 64) -> tuple[float, np.ndarray]:
    """The same by Gauss-Legendre in spherical coordinates about the axis: per sector between the
    azimuths of m_k and m_(k+1), polar angle from 0 to where the ray meets the great arc's plane."""
    m = pyramid_normals(n)
    x, w = np.polynomial.legendre.leggauss(nodes)
    omega, vec = 0.0, np.zeros(3)
    for k in range(n):
        a, b = m[k], m[(k + 1) % n]
        nk = np.cross(a, b)
        p0, p1 = math.atan2(a[1], a[0]), math.atan2(b[1], b[0])
        p1 = p1 + 2 * math.pi if p1 < p0 else p1
        for xp, wp in zip(x, w):
            psi = p0 + 0.5 * (xp + 1) * (p1 - p0)
            h = np.array([math.cos(psi), math.sin(psi), 0.0])
            # nu = cos(t) z + sin(t) h on the arc's plane: nk.z cos t + nk.h sin t = 0
            tb = math.atan2(-nk[2], nk @ h)
            tb = tb if tb > 0 else tb + math.pi
            t = 0.5 * (x + 1) * tb
            nu = np.outer(np.cos(t), [0, 0, 1]) + np.outer(np.sin(t), h)
            da = np.sin(t) * w * 0.5 * tb * wp * 0.5 * (p1 - p0)
            omega += float(da.sum())
            vec += da @ nu
    return omega, vec


def removed_volume(n: int, r: float = R, length: float = LENGTH) -> float:
    """|D| by the divergence theorem (module docstring)."""
    m = pyramid_normals(n)
    c = np.array([0.0, 0.0, -r / math.cos(BETA)])   # m_k . c = -r for every k
    flux = 0.0
    for k, e in enumerate(edge_dirs(n)):
        a, b = m[k], m[(k + 1) % n]
        ang = math.acos(float(a @ b))
        phi = math.pi - ang
        flux += length * r * r * (1.0 / math.tan(0.5 * phi) - 0.5 * (math.pi - phi))
        w = _unit(b - (b @ a) * a)
        rho_int = math.sin(ang) * a + (1.0 - math.cos(ang)) * w
        flux += (length - float(c @ e)) * r * (-float(c @ rho_int) - r * ang)
    omega, vec = ball_polygon(n)
    flux += -r * r * float(c @ vec) - r ** 3 * omega
    return flux / 3.0


def test_reference_pieces():
    for n in (3, 4, 5, 6):
        omega, vec = ball_polygon(n)
        q_omega, q_vec = ball_polygon_quadrature(n)
        assert omega == pytest.approx(q_omega, rel=1e-12)
        assert vec == pytest.approx(q_vec, rel=1e-12, abs=1e-12)


# --------------------------------------------------------------------------- measuring


def measure_edges(backend, shape) -> tuple[list[float], float]:
    """For every edge with a non-planar face on either side: the largest angle (degrees) between its
    two faces' normals (OCC's, at the points' projections) at 7 interior points, and the largest
    distance of those points from either face."""
    angles, gap = [], 0.0
    for e in backend.edges(shape):
        faces = backend.edge_faces(shape, e)
        if len(faces) != 2 or all(backend.face_info(f)["surface"] == "plane" for f in faces):
            continue
        worst = 0.0
        for p in edge_points(backend, e, (0.02, 0.1, 0.3, 0.5, 0.7, 0.9, 0.98)):
            n0, n1 = (backend.face_normal(f, p) for f in faces)
            worst = max(worst, math.degrees(math.atan2(float(np.linalg.norm(np.cross(n0, n1))), float(n0 @ n1))))
            gap = max(gap, *(backend.distance(f, p) for f in faces))
        angles.append(worst)
    return angles, gap


# --------------------------------------------------------------------------- the apex


@pytest.mark.parametrize("backend_name", ["ocp", "freecad"])
@pytest.mark.parametrize("n", [4, 5, 6])
def test_pyramid_apex(backend_name, n, tmp_path):
    backend = get_backend(backend_name)
    solid = capped_pyramid(backend, n, tmp_path)
    v0 = accurate_volume(backend, solid, tmp_path)
    faces0, edges0 = len(backend.faces(solid)), len(backend.edges(solid))
    dirs = edge_dirs(n)
    t0 = time.perf_counter()
    res = blend_solid(solid, [{"near": list(3.0 * d)} for d in dirs], R)
    took = time.perf_counter() - t0
    shape = res.shape
    assert backend.is_valid(shape) and backend.solid_count(shape) == 1 and backend.free_edges(shape) == 0
    assert not backend.self_intersects(shape)
    assert backend.max_tolerance(shape) <= 1e-6 and res.max_tolerance <= 1e-6
    # the faces: N side planes, N caps, the base, N blends and N fan triangles
    assert len(backend.faces(shape)) == faces0 + 2 * n
    kinds = [backend.face_info(f)["surface"] for f in backend.faces(shape)]
    assert kinds.count("plane") == faces0 and kinds.count("bspline") == 2 * n
    for f in backend.faces(shape):
        if backend.face_info(f)["surface"] == "bspline":
            assert backend.face_info(f)["nurbs"].is_rational
    # G1 everywhere but the blends' end arcs on the caps (square to the blends: 90 degrees)
    angles, gap = measure_edges(backend, shape)
    angles.sort()
    assert angles[-n:] == pytest.approx([90.0] * n, abs=1e-6)
    assert max(angles[:-n]) <= G1_DEG
    assert len(angles) - n >= 2 * n + n + n   # contact lines, arcs to the fan, the fan's own arcs
    assert gap <= 1e-6
    # the corner record
    (corner,) = res.corners
    assert corner.method == "sphere" and corner.exact and corner.certificate.exact
    assert corner.poles == 9 * n          # N biquadratic 3 x 3 triangles
    assert np.allclose(corner.vertex, 0.0, atol=1e-9)
    assert sorted(corner.edges) == sorted(e.index for e in res.edges) and corner.radii == (R,) * n
    # the volume against the divergence-theorem reference
    want = removed_volume(n)
    got = v0 - accurate_volume(backend, shape, tmp_path)
    assert got == pytest.approx(want, rel=1e-9)
    # the input unchanged
    assert len(backend.faces(solid)) == faces0 and len(backend.edges(solid)) == edges0
    assert accurate_volume(backend, solid, tmp_path) == pytest.approx(v0, rel=1e-12)
    print(f"apex{n} {backend_name}: {took:.2f} s, tolerance {res.max_tolerance:.3g}, G1 {max(angles[:-n]):.3g} deg, "
          f"gap {gap:.3g}, removed {got:.10g} vs {want:.10g} ({abs(got - want) / want:.2g})")


def test_unequal_radii_at_the_apex_name_the_edges():
    backend = get_backend("ocp")
    solid = capped_pyramid_ocp(4)
    dirs = edge_dirs(4)
    with pytest.raises(UnsupportedError, match=r"edge \d+, the line .*meet at \(0, 0, 0\) with unequal radii"):
        blend_solid(solid, [{"near": list(3.0 * d)} for d in dirs], [0.5, 0.5, 0.5, 0.6])


def test_apex_with_an_unblended_edge_names_the_edges():
    """Three of the four side edges at the apex: three edges on four faces is no corner handled."""
    backend = get_backend("ocp")
    solid = capped_pyramid_ocp(4)
    dirs = edge_dirs(4)
    with pytest.raises(UnsupportedError, match=r"edge \d+, the line .*meet at \(0, 0, 0\)"):
        blend_solid(solid, [{"near": list(3.0 * d)} for d in dirs[:3]], 0.5)


def test_radius_too_large_for_the_side_edges():
    """The blends end at the plane through the ball centre c = (0, 0, -r / cos(beta)) normal to each
    edge, c.e = r |e_z| / cos(beta) from the apex; past LENGTH they would cross the caps: the limit is
    LENGTH cos(beta) / |e_z| (less the 1e-6 margin)."""
    from kernel.errors import RadiusTooLargeError
    solid = capped_pyramid_ocp(4)
    dirs = edge_dirs(4)
    bound = LENGTH * math.cos(BETA) / abs(dirs[0][2])
    with pytest.raises(RadiusTooLargeError, match=r"edge \d+, the line .*the largest radius that fits") as info:
        blend_solid(solid, [{"near": list(3.0 * d)} for d in dirs], 7.0)
    assert info.value.limit < bound and info.value.limit == pytest.approx(bound, rel=2e-6)
