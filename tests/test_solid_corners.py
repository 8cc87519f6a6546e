"""Vertices of three blended box edges with unequal radii (freecad_blendspline.solid): torus corners
(two equal radii), spherical corners (three different radii), all twelve edges of a box with radii by
direction, and radii the edges are too short for; the same cases in both backends.

Volumes are compared with references computed here from the geometry alone, never from our result:

* a corner's *removed region* (the material between the vertex, the three cut sections where the
  edge blends start and the corner faces) by the divergence theorem with the origin at the vertex:
  ``V = (1/3) (sum over its faces of the integral of p.n)``; the three faces through the vertex give
  0, each cut section ``c (1 - pi/4) r^2`` (c its distance from the vertex), the corner faces their
  flux by Gauss-Legendre quadrature of their analytic descriptions (the vertex ball's octant in closed
  form, pi R^3 / 4; the torus; the transitions as the canal surfaces of kernel/corner.py's docstring:
  cubic spine ``Q + s e, Q + s e/2, c + s e/2, c``, radius law ``r, r, R, R``, sections the arcs of the
  characteristic circles between the two constant contact normals);
* beyond the cut sections, prisms of section ``(1 - pi/4) r^2``.

The machinery is checked on the sphere corner's closed form ``r^3 (1 - pi/6)``, on a transition of
constant radius (a cylinder piece) and, for the torus corner, against the volume swept by its
sections (at height h from the torus' centre plane: the quadrant cut back by ``d = r (1 - sqrt(1 -
(h/r)^2))`` on both sides and rounded with radius ``r3 - d``).  The solid's volume is OCC's adaptive
integration (a FreeCAD shape through a BREP file into OCP).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from freecad_blendspline.backends import get_backend
from freecad_blendspline.solid import blend_solid
from kernel.errors import BadInputError, RadiusTooLargeError, UnsupportedError
from tests.test_solid import accurate_volume, make_notched_cube  # make_notched_cube: [0, 4]^3 without [2, 4]^3

BACKENDS = ["ocp", "freecad"]
K = 1.0 - math.pi / 4.0          # a fillet's section is K r^2
G1_DEG = 0.01


@pytest.fixture(scope="module", params=BACKENDS)
def backend(request):
    return get_backend(request.param)


# --------------------------------------------------------------------------- independent references


def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def _flux(point, t_nodes: int = 48, s_nodes: int = 32, h: float = 1e-5) -> float:
    """Integral of p.n dA over the patch ``point(t, s)`` (t, s in [0, 1], arrays in, (..., 3) and
    the unit normal n toward the material out), by Gauss-Legendre; p_t, p_s by 4th-order differences."""
    t, wt = _gauss(t_nodes)
    s, ws = _gauss(s_nodes)
    T, S = np.meshgrid(t, s, indexing="ij")
    p, n = point(T, S)

    def d(fn):
        return (fn(-2) - 8 * fn(-1) + 8 * fn(1) - fn(2)) / (12 * h)
    pt = d(lambda k: point(T + k * h, S)[0])
    ps = d(lambda k: point(T, S + k * h)[0])
    da = np.linalg.norm(np.cross(pt, ps), axis=-1)
    return float(np.einsum("i,j,ij->", wt, ws, np.sum(p * n, axis=-1) * da))


def _bezier(poles: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value and derivative of a cubic Bezier (poles (4, ...)) at t (any shape)."""
    b = np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t * t * (1 - t), t ** 3], axis=-1)
    db = np.stack([-3 * (1 - t) ** 2, 3 * (1 - t) ** 2 - 6 * t * (1 - t), 6 * t * (1 - t) - 3 * t * t, 3 * t * t],
                  axis=-1)
    return np.tensordot(b, poles, axes=(-1, 0)), np.tensordot(db, poles, axes=(-1, 0))


def transition_flux(r: float, big_r: float, setback: float, axis: int) -> float:
    """Flux of p.n over the transition of the edge along ``axis`` (faces x_i = 0, x_j = 0, material
    x >= 0) from radius r to the vertex ball (centre (R, R, R)), by its analytic description (module
    docstring): spine ``Q + s e, Q + s e/2, c + s e/2, c`` with ``Q = c + (r - R)(u_i + u_j)``, radius
    law ``r, r, R, R``; the section at t is the arc of the characteristic circle ``N.m' = -r'`` between
    the contact normals ``A = -u_i``, ``B = -u_j`` (slerp about its centre ``alpha m'/|m'|``)."""
    i, j = [k for k in range(3) if k != axis]
    eye = np.eye(3)
    c = np.full(3, big_r)
    e = eye[axis]
    q = c + (r - big_r) * (eye[i] + eye[j])
    spine = np.array([q + setback * e, q + 0.5 * setback * e, c + 0.5 * setback * e, c])
    law = np.array([r, r, big_r, big_r])
    a_dir, b_dir = -eye[i], -eye[j]

    def point(t, s):
        m, dm = _bezier(spine, t)
        rad, drad = _bezier(law, t)
        speed = np.linalg.norm(dm, axis=-1)
        alpha = -drad / speed
        centre = alpha[..., None] * dm / speed[..., None]
        a1, b1 = a_dir - centre, b_dir - centre
        cos_th = np.sum(a1 * b1, -1) / np.sum(a1 * a1, -1)
        th = np.arccos(np.clip(cos_th, -1.0, 1.0))
        nrm = centre + (np.sin((1 - s) * th)[..., None] * a1 + np.sin(s * th)[..., None] * b1) / np.sin(th)[..., None]
        return m + rad[..., None] * nrm, -nrm
    return _flux(point)


def torus_flux(r: float, r3: float, big: int, shared: int) -> float:
    """Flux of p.n over the torus corner: the big edge along ``big`` (radius r3), the two edges of
    radius r sharing the face x_shared = 0; the torus' axis is along x_shared through the point at
    distance r3 from the big edge's faces, its centre plane x_shared = r, major r3 - r, minor r; the
    patch: the quadrant of the tube facing the vertex, from its centre plane to the face."""
    o_axes = [k for k in range(3) if k != shared]
    eye = np.eye(3)
    o = np.zeros(3)
    o[o_axes] = r3
    o[shared] = r
    rho = r3 - r

    def point(t, s):
        phi, psi = 0.5 * math.pi * t, 0.5 * math.pi * s
        radial = -(np.cos(phi)[..., None] * eye[o_axes[0]] + np.sin(phi)[..., None] * eye[o_axes[1]])
        tube = np.cos(psi)[..., None] * radial - np.sin(psi)[..., None] * eye[shared]
        p = o + rho * radial + r * tube
        return p, -tube
    return _flux(point, 32, 32)


def corner_reference(radii, setback=None) -> tuple[np.ndarray, float, str]:
    """(cut distances along x, y, z, volume of the removed region, method) of the convex box corner at
    the origin (material x, y, z >= 0) whose edges along x, y, z have ``radii`` (module docstring; the
    constructions as kernel/corner.py's docstring defines them: the vertex ball the median radius, or
    1.5 r for equal radii with a setback; default setback ``max(3 |r - R|, R)``)."""
    rs = np.asarray(radii, dtype=float)
    if setback is not None:
        return _spherical_reference(rs, 1.5 * rs[0] if np.ptp(rs) <= 1e-12 * rs.max() else float(np.median(rs)),
                                    setback)
    if np.ptp(rs) <= 1e-12 * rs.max():
        r = rs[0]
        cuts = np.full(3, r)
        return cuts, (np.sum(cuts * K * rs ** 2) + math.pi * r ** 3 / 4) / 3, "sphere"
    for big in range(3):
        small = [k for k in range(3) if k != big]
        r, r3 = rs[small[0]], rs[big]
        if abs(rs[small[1]] - r) <= 1e-12 * r3 and r3 > r:
            # the two small edges share the face normal to the big edge's direction
            cuts = np.full(3, r3)
            cuts[big] = r
            return cuts, (np.sum(cuts * K * rs ** 2) + torus_flux(r, r3, big, big)) / 3, "torus"
    return _spherical_reference(rs, float(np.median(rs)), None)


def _spherical_reference(rs: np.ndarray, big_r: float, setback) -> tuple[np.ndarray, float, str]:
    cuts = np.empty(3)
    flux = math.pi * big_r ** 3 / 4
    for axis, r in enumerate(rs):
        if abs(r - big_r) <= 1e-12 * big_r:
            cuts[axis] = big_r
            continue
        s = max(3 * abs(r - big_r), big_r) if setback is None else setback
        cuts[axis] = big_r + s
        flux += transition_flux(r, big_r, s, axis)
    return cuts, (np.sum(cuts * K * rs ** 2) + flux) / 3, "spherical"


def three_edge_volume(dims, radii, setback=None) -> float:
    """The box [0, L] with its three edges at the origin blended (radii along x, y, z), caps at
    their far ends: the box minus the corner's removed region minus the three prisms."""
    cuts, v_corner, _ = corner_reference(radii, setback)
    return float(np.prod(dims) - v_corner - sum(K * r * r * (L - c) for r, L, c in zip(radii, dims, cuts)))


def box_volume(dims, radius_of) -> float:
    """All twelve edges of the box [0, L] blended, ``radius_of(axis, corner)`` the radius of the
    edge along ``axis`` through the corner (a tuple of 0/1 per coordinate; it must not depend on
    ``corner[axis]``, which tells the edge's two ends apart): each corner's removed
    region in its own (mirrored) frame, and the prisms between the cuts at the two ends of each edge."""
    total = float(np.prod(dims))
    cuts = {}
    for corner in np.ndindex(2, 2, 2):
        radii = [radius_of(a, corner) for a in range(3)]
        c, v, _ = corner_reference(radii)
        total -= v
        cuts[corner] = c
    for axis in range(3):
        for corner in np.ndindex(2, 2, 2):
            if corner[axis] == 0:
                other = tuple(1 if k == axis else corner[k] for k in range(3))
                r = radius_of(axis, corner)
                total -= K * r * r * (dims[axis] - cuts[corner][axis] - cuts[other][axis])
    return total


def torus_sweep_volume(dims, r: float, r3: float) -> float:
    """The box with the three edges at the origin blended, the edge along z with r3 and the edges
    along x and y with r < r3 (a torus corner), by sections z = const (module docstring): below the
    torus' centre plane (z > r) only the big fillet's section K r3^2; for h = r - z in [0, r] the
    L-shaped strip of width d along both faces plus the corner K (r3 - d)^2, by quad."""
    lx, ly, lz = dims

    def area(h: float) -> float:
        d = r * (1.0 - math.sqrt(max(0.0, 1.0 - (h / r) ** 2)))
        return d * (lx + ly) - d * d + K * (r3 - d) ** 2
    top, _ = integrate.quad(area, 0.0, r, epsabs=1e-14, epsrel=1e-13)
    return lx * ly * lz - top - K * r3 * r3 * (lz - r)


def test_references_agree_with_closed_forms():
    # the sphere corner: removed region r^3 (1 - pi/6) beyond three prisms K r^2 (L - r)
    dims = (10.0, 8.0, 6.0)
    r = 1.5
    want = np.prod(dims) - K * r * r * (sum(dims) - 3 * r) - r ** 3 * (1 - math.pi / 6)
    assert three_edge_volume(dims, (r, r, r)) == pytest.approx(want, rel=1e-14)
    # a transition of constant radius is a quarter cylinder of length s along z: flux r^2 (2 - pi/2) s
    # plus, with the origin at the vertex, nothing else (its sections are the same quarter circles)
    s = 2.5
    assert transition_flux(r, r, s, 2) == pytest.approx(r * r * (2 - math.pi / 2) * s + 0.0, rel=1e-11)
    # the torus corner by divergence and by sweeping its sections
    for r, r3 in ((1.0, 3.0), (0.5, 0.8)):
        assert three_edge_volume(dims, (r, r, r3)) == pytest.approx(torus_sweep_volume(dims, r, r3), rel=1e-12)


# --------------------------------------------------------------------------- solids and measurements


def make_box(backend, dims):
    if backend.name == "ocp":
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
        return BRepPrimAPI_MakeBox(*dims).Shape()
    import Part
    return Part.makeBox(*dims)


def corner_edges(dims):
    """The three edges at the origin, along x, y and z."""
    return [{"near": [0.5 * dims[0], 0.0, 0.0]}, {"near": [0.0, 0.5 * dims[1], 0.0]},
            {"near": [0.0, 0.0, 0.5 * dims[2]]}]


def all_edges(backend, box, radius_of):
    """Specs and radii of all twelve edges of the box at the origin; ``radius_of(axis, corner)`` as in
    :func:`box_volume`, corner the end of the edge at the lower coordinate."""
    lo, hi = backend.bounding_box(box)
    specs, radii = [], []
    for e in backend.edges(box):
        info = backend.edge_info(e)
        axis = int(np.argmax(np.abs(info["tangent"])))
        corner = tuple(0 if k == axis else int(info["mid"][k] > 0.5 * (lo[k] + hi[k])) for k in range(3))
        specs.append({"near": info["mid"].tolist()})
        radii.append(radius_of(axis, corner))
    return specs, radii


def edge_points(backend, edge, fractions) -> np.ndarray:
    """Points of the edge's 3D curve at the given fractions of its parameter range (OCC's evaluation)."""
    if backend.name == "ocp":
        from OCP.BRepAdaptor import BRepAdaptor_Curve
        c = BRepAdaptor_Curve(edge)
        a, b = c.FirstParameter(), c.LastParameter()
        return np.array([c.Value(a + f * (b - a)).Coord() for f in fractions])
    a, b = edge.FirstParameter, edge.LastParameter
    return np.array([tuple(edge.valueAt(a + f * (b - a))) for f in fractions])


def measure_edges(backend, shape) -> tuple[list[float], float]:
    """For every edge with a non-planar face on either side: the largest angle (degrees) between the
    outward normals of its two faces at 5 interior points (OCC's face normals at the points'
    projections); and the largest distance of those points from either face (the gap)."""
    angles, gap = [], 0.0
    for e in backend.edges(shape):
        faces = backend.edge_faces(shape, e)
        if len(faces) != 2 or all(backend.face_info(f)["surface"] == "plane" for f in faces):
            continue
        worst = 0.0
        for p in edge_points(backend, e, (0.1, 0.3, 0.5, 0.7, 0.9)):
            n0, n1 = (backend.face_normal(f, p) for f in faces)
            worst = max(worst, math.degrees(math.atan2(float(np.linalg.norm(np.cross(n0, n1))), float(n0 @ n1))))
            gap = max(gap, *(backend.distance(f, p) for f in faces))
        angles.append(worst)
    return angles, gap


def assert_sound(backend, shape):
    assert backend.is_valid(shape)
    assert backend.solid_count(shape) == 1
    assert backend.free_edges(shape) == 0
    assert backend.max_tolerance(shape) <= 1e-6


def surface_types(backend, shape) -> list[str]:
    return sorted(backend.face_info(f)["surface"] for f in backend.faces(shape))


def assert_volume(backend, shape, box_volume_: float, want: float, tmp_path) -> float:
    """The solid's volume is ``want`` and the removed volume ``box - want`` to 1e-7 relative;
    returns the relative error of the removed volume."""
    got = accurate_volume(backend, shape, tmp_path)
    assert got == pytest.approx(want, rel=1e-9)
    assert box_volume_ - got == pytest.approx(box_volume_ - want, rel=1e-7)
    return abs(got - want) / (box_volume_ - want)


def assert_input_kept(backend, box, dims, tmp_path):
    assert backend.solid_count(box) == 1 and len(backend.faces(box)) == 6 and len(backend.edges(box)) == 12
    assert accurate_volume(backend, box, tmp_path) == pytest.approx(float(np.prod(dims)), rel=1e-12)


def rational_nurbs_faces(backend, shape) -> list:
    """The kernel NURBS of the B-spline faces; each must be rational (the exact circles)."""
    out = [backend.face_info(f)["nurbs"] for f in backend.faces(shape) if backend.face_info(f)["surface"] == "bspline"]
    assert all(s.is_rational for s in out)
    return out


# --------------------------------------------------------------------------- three edges at a corner

DIMS = (10.0, 8.0, 6.0)


@pytest.mark.parametrize("odd", [0, 1, 2])
def test_torus_corner_two_equal_radii(backend, tmp_path, odd):
    # radius 3 on the edge along axis ``odd``, 1 on the other two: the exact torus corner
    radii = [1.0, 1.0, 1.0]
    radii[odd] = 3.0
    box = make_box(backend, DIMS)
    result = blend_solid(box, corner_edges(DIMS), radii)
    solid = result.shape
    assert_sound(backend, solid)
    assert surface_types(backend, solid) == ["cylinder"] * 3 + ["plane"] * 6 + ["torus"]
    # reference: the removed region by divergence (checked against the sweep of its sections above)
    assert_volume(backend, solid, float(np.prod(DIMS)), three_edge_volume(DIMS, radii), tmp_path)
    angles, gap = measure_edges(backend, solid)
    # G1 across the contact lines, the torus' circle on the shared face and its three sides on the
    # blends; square with the three end caps
    assert len(angles) == 6 + 1 + 3 + 3
    assert sorted(angles)[-3:] == pytest.approx([90.0] * 3, abs=1e-7)
    assert max(sorted(angles)[:-3]) <= G1_DEG
    assert gap <= 1e-7
    assert_input_kept(backend, box, DIMS, tmp_path)


@pytest.mark.parametrize("radii", [(1.0, 2.0, 3.0), (2.0, 3.0, 1.0)])
def test_spherical_corner_three_radii(backend, tmp_path, radii):
    box = make_box(backend, DIMS)
    result = blend_solid(box, corner_edges(DIMS), list(radii))
    solid = result.shape
    assert_sound(backend, solid)
    assert corner_reference(radii)[2] == "spherical"
    # three edge blends, two transitions, the vertex ball's octant: exact rational patches
    assert surface_types(backend, solid) == ["bspline"] * 6 + ["plane"] * 6
    nurbs = rational_nurbs_faces(backend, solid)
    assert sorted(s.shape for s in nurbs) == [(3, 2)] * 3 + [(3, 3)] + [(8, 3)] * 2
    assert_volume(backend, solid, float(np.prod(DIMS)), three_edge_volume(DIMS, radii), tmp_path)
    angles, gap = measure_edges(backend, solid)
    # contact lines (6) and curves (4), blend to transition (2), to the ball (1 + 2), end caps (3)
    assert len(angles) == 6 + 4 + 2 + 3 + 3
    assert sorted(angles)[-3:] == pytest.approx([90.0] * 3, abs=1e-7)
    assert max(sorted(angles)[:-3]) <= G1_DEG
    assert gap <= 1e-7
    assert_input_kept(backend, box, DIMS, tmp_path)
    # STEP keeps the faces, valid, rational
    path = str(tmp_path / "corner.step")
    backend.write_step(solid, path)
    back = backend.read_step(path)
    assert backend.is_valid(back) and surface_types(backend, back) == surface_types(backend, solid)
    rational_nurbs_faces(backend, back)


# --------------------------------------------------------------------------- all twelve edges

LAWS = {
    # edges along x radius 1, along y 2, along z 3: every corner a (1, 2, 3) spherical corner
    "123": ((12.0, 9.0, 11.0), lambda axis, corner: (1.0, 2.0, 3.0)[axis]),
    # along x and y 1, along z 3: every corner a torus corner
    "113": (DIMS, lambda axis, corner: (1.0, 1.0, 3.0)[axis]),
}


@pytest.mark.parametrize("law", sorted(LAWS))
def test_all_twelve_edges_unequal_radii(backend, tmp_path, law):
    dims, radius_of = LAWS[law]
    box = make_box(backend, dims)
    specs, radii = all_edges(backend, box, radius_of)
    result = blend_solid(box, specs, radii)
    solid = result.shape
    assert_sound(backend, solid)
    types = surface_types(backend, solid)
    if law == "113":
        assert types == ["cylinder"] * 12 + ["plane"] * 6 + ["torus"] * 8
    else:   # 12 blends, 8 vertex balls, two transitions per corner
        assert types == ["bspline"] * (12 + 8 + 16) + ["plane"] * 6
        rational_nurbs_faces(backend, solid)
    assert_volume(backend, solid, float(np.prod(dims)), box_volume(dims, radius_of), tmp_path)
    angles, gap = measure_edges(backend, solid)
    assert max(angles) <= G1_DEG     # no edge of the result is sharp
    assert gap <= 1e-7
    assert_input_kept(backend, box, dims, tmp_path)


# --------------------------------------------------------------------------- radii the edges are too short for


def test_corner_reaching_past_the_edge_end(backend, tmp_path):
    # radii (2, 4, 6) at the corner of the 10 x 8 x 6 box: the vertex ball has R = 4, the blends of
    # radius 2 (along x) and 6 (along z) end 4 + max(3 |r - R|, R) = 10 from the vertex, past the z
    # edge's other end (6 away) and at the x edge's (10 away); every corner length scales with the
    # radii, so they fit scaled by 6 / 10
    box = make_box(backend, DIMS)
    with pytest.raises(RadiusTooLargeError) as info:
        blend_solid(box, corner_edges(DIMS), [2.0, 4.0, 6.0])
    msg = str(info.value)
    assert "the line from (0, 0, 0) to (0, 0, 6)" in msg and "the line from (0, 0, 0) to (10, 0, 0)" in msg
    assert "(0, 8, 0)" not in msg.split(";")[0]          # the y edge (R = 4, reach 6 < 8) is not named
    assert info.value.limit == pytest.approx(0.6 * 6.0, rel=1e-5) and info.value.limit < 3.6
    result = blend_solid(box, corner_edges(DIMS), [0.6 * 0.999 * r for r in (2.0, 4.0, 6.0)])   # just below: fits
    assert_sound(backend, result.shape)
    assert_volume(backend, result.shape, float(np.prod(DIMS)),
                  three_edge_volume(DIMS, [0.6 * 0.999 * r for r in (2.0, 4.0, 6.0)]), tmp_path)
    with pytest.raises(RadiusTooLargeError):
        blend_solid(box, corner_edges(DIMS), [0.6 * 1.001 * r for r in (2.0, 4.0, 6.0)])   # just above


def test_corners_running_into_each_other(backend):
    # the z edge through the origin of the 10 x 8 x 6 box with the x and y edges at both its ends,
    # radii 1 (x), 2 (y), 3 (z): the z blend ends 2 + 3 = 5 from each corner, 10 in all on an edge of 6
    box = make_box(backend, DIMS)
    specs = corner_edges(DIMS) + [{"near": [5.0, 0.0, 6.0]}, {"near": [0.0, 4.0, 6.0]}]
    with pytest.raises(RadiusTooLargeError) as info:
        blend_solid(box, specs, [1.0, 2.0, 3.0, 1.0, 2.0])
    msg = str(info.value)
    assert msg.startswith("edge ") and "the line from (0, 0, 0) to (0, 0, 6)" in msg
    assert "reach 5 and 5 along it, together more than its length 6" in msg and msg.count("reach") == 1
    assert info.value.limit == pytest.approx(0.6 * 3.0, rel=1e-5) and info.value.limit < 1.8
    result = blend_solid(box, specs, [0.599 * r for r in (1.0, 2.0, 3.0, 1.0, 2.0)])
    assert_sound(backend, result.shape)


def test_bad_setback(backend):
    box = make_box(backend, DIMS)
    with pytest.raises(BadInputError, match="setback"):
        blend_solid(box, corner_edges(DIMS), [1.0, 2.0, 3.0], setback=-1.0)
    # too short for the transition from radius 1 to the vertex ball 2: the kernel's reason, the edge named
    with pytest.raises(BadInputError, match=r"\(0, 0, 0\): edge \d+, the line from \(0, 0, 0\) to \(10, 0, 0\): "
                                            r"the transition from radius 1 to the vertex ball 2 folds"):
        blend_solid(box, corner_edges(DIMS), [1.0, 2.0, 3.0], setback=0.5)


def make_wedge(backend):
    """OCC's wedge 10 x 8 x 6 whose face y = 8 is 4 long: its vertex (10, 0, 0) joins the planes
    y = 0, z = 0 and 0.8 x + 0.6 y = 8, not mutually perpendicular."""
    if backend.name == "ocp":
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeWedge
        return BRepPrimAPI_MakeWedge(10.0, 8.0, 6.0, 4.0).Shape()
    import Part
    # xmin, ymin, zmin, z2min, x2min, xmax, ymax, zmax, z2max, x2max
    return Part.makeWedge(0, 0, 0, 0, 0, 10, 8, 6, 6, 4)


def test_unequal_radii_at_a_skew_corner_are_not_handled_yet(backend):
    specs = [{"near": [10.0, 0.0, 3.0]}, {"near": [7.0, 4.0, 0.0]}, {"near": [5.0, 0.0, 0.0]}]
    with pytest.raises(UnsupportedError, match=r"meet at \(10, 0, 0\) with unequal radii: only corners of "
                                               "mutually perpendicular planes"):
        blend_solid(make_wedge(backend), specs, [1.0, 2.0, 3.0])


# --------------------------------------------------------------------------- setbacks, concave corners, mixes


@pytest.mark.parametrize("radii, setback", [((1.0, 2.0, 3.0), 2.5), ((1.0, 1.0, 1.0), 2.0)])
def test_setback(backend, tmp_path, radii, setback):
    # every blend of radius r != R ends ``setback`` beyond the vertex ball's level; equal radii with a
    # setback make a spherical corner with the vertex ball 1.5 r (three transitions)
    box = make_box(backend, DIMS)
    solid = blend_solid(box, corner_edges(DIMS), list(radii), setback=setback).shape
    assert_sound(backend, solid)
    faces = 3 + (2 if len(set(radii)) == 3 else 3) + 1
    assert surface_types(backend, solid) == ["bspline"] * faces + ["plane"] * 6
    assert_volume(backend, solid, float(np.prod(DIMS)), three_edge_volume(DIMS, radii, setback), tmp_path)
    angles, gap = measure_edges(backend, solid)
    assert sorted(angles)[-3:] == pytest.approx([90.0] * 3, abs=1e-7) and max(sorted(angles)[:-3]) <= G1_DEG
    assert gap <= 1e-7


@pytest.mark.parametrize("radii", [(0.3, 0.5, 0.3), (0.2, 0.3, 0.4)])
def test_concave_inner_corner_unequal_radii(backend, tmp_path, radii):
    # the fillets add material; in the frame of the inner corner (the empty octant positive) the added
    # region is the convex corner's removed region: the same references, plus prisms up to the ends
    solid0 = make_notched_cube(backend)
    result = blend_solid(solid0, [{"near": [3, 2, 2]}, {"near": [2, 3, 2]}, {"near": [2, 2, 3]}], list(radii))
    solid = result.shape
    assert_sound(backend, solid)
    assert all(e.convex is False for e in result.edges)
    # (0.3, 0.5, 0.3) is a spindle torus (major 0.2 < minor 0.3): a rational patch, and so its blends
    assert surface_types(backend, solid) == ["bspline"] * (4 if radii[0] == radii[2] else 6) + ["plane"] * 9
    cuts, v_corner, method = corner_reference(radii)
    assert method == ("torus" if radii[0] == radii[2] else "spherical")
    added = v_corner + sum(K * r * r * (2.0 - c) for r, c in zip(radii, cuts))
    got = accurate_volume(backend, solid, tmp_path)
    assert got - 56.0 == pytest.approx(added, rel=1e-7)
    angles, gap = measure_edges(backend, solid)
    assert sorted(angles)[-3:] == pytest.approx([90.0] * 3, abs=1e-7) and max(sorted(angles)[:-3]) <= G1_DEG
    assert gap <= 1e-7


def test_spherical_torus_and_sphere_corners_on_one_box(backend, tmp_path):
    # radius 1 everywhere but 2 on the x edge and 3 on the y edge through the origin: a spherical
    # corner there, torus corners at their other ends (a horn torus, major = minor = 1, at x = 10, a
    # ring torus at y = 8), sphere corners elsewhere; all joined, so all rational
    dims = (10.0, 8.0, 8.0)

    def radius_of(axis, corner):
        if axis in (0, 1) and not any(corner[k] for k in range(3) if k != axis):
            return (2.0, 3.0)[axis]
        return 1.0
    box = make_box(backend, dims)
    specs, radii = all_edges(backend, box, radius_of)
    solid = blend_solid(box, specs, radii).shape
    assert_sound(backend, solid)
    # 12 blends; at the origin two transitions and the vertex ball; two tori; five sphere octants
    assert surface_types(backend, solid) == ["bspline"] * (12 + 2 + 1 + 2 + 5) + ["plane"] * 6
    rational_nurbs_faces(backend, solid)
    assert_volume(backend, solid, float(np.prod(dims)), box_volume(dims, radius_of), tmp_path)
    angles, gap = measure_edges(backend, solid)
    assert max(angles) <= G1_DEG and gap <= 1e-7


def test_mitre_next_to_a_spherical_corner_is_not_handled_yet(backend):
    # the four edges around the top of the box and the z edge through the origin: at (0, 0, 6) a
    # (1, 2, 3) corner, at (10, 0, 6) a mitre on the same x blend
    box = make_box(backend, DIMS)
    specs = [{"near": [5.0, 0.0, 6.0]}, {"near": [10.0, 4.0, 6.0]}, {"near": [5.0, 8.0, 6.0]},
             {"near": [0.0, 4.0, 6.0]}, {"near": [0.0, 0.0, 3.0]}]
    with pytest.raises(UnsupportedError, match="mitre"):
        blend_solid(box, specs, [1.0, 1.0, 1.0, 2.0, 3.0])


@pytest.mark.parametrize("radii, method", [((2.0, 2.0, 2.0), "sphere"), ((1.0, 3.0, 1.0), "torus"),
                                           ((1.0, 2.0, 3.0), "spherical")])
def test_corner_records(backend, radii, method):
    """The record of each corner: its vertex, the three edges and radii, the construction, exactness and
    (kernel corners) the kernel's certificate with its boundary gap."""
    box = make_box(backend, DIMS)
    result = blend_solid(box, corner_edges(DIMS), list(radii))
    assert len(result.corners) == 1
    rec = result.corners[0]
    assert rec.method == method and rec.exact
    assert rec.vertex == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    assert sorted(rec.edges) == sorted(e.index for e in result.edges)
    by_index = {e.index: e.radius for e in result.edges}
    assert [by_index[i] for i in rec.edges] == list(rec.radii)
    assert rec.poles >= 9
    if method != "sphere":
        assert rec.certificate.exact and rec.certificate.bound == 0.0 and rec.certificate.measured <= 1e-7
    assert all(e.exact for e in result.edges)


def test_setback_per_corner(backend, tmp_path):
    """All twelve edges at radius 1 with a setback of 2 at the corner nearest (0.2, 0.1, 0.3) only: that
    corner is a spherical corner, the seven others sphere octants; the volume is the Steiner box's
    (box_volume) plus the corner's own change, three_edge_volume with and without the setback."""
    box = make_box(backend, DIMS)
    specs, radii = all_edges(backend, box, lambda axis, corner: 1.0)
    result = blend_solid(box, specs, radii, setback=[{"near": [0.2, 0.1, 0.3], "setback": 2.0}])
    assert_sound(backend, result.shape)
    methods = sorted(c.method for c in result.corners)
    assert methods == ["sphere"] * 7 + ["spherical"]
    special = next(c for c in result.corners if c.method == "spherical")
    assert special.vertex == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    ones = (1.0, 1.0, 1.0)
    want = (box_volume(DIMS, lambda axis, corner: 1.0)
            + three_edge_volume(DIMS, ones, 2.0) - three_edge_volume(DIMS, ones))
    assert_volume(backend, result.shape, float(np.prod(DIMS)), want, tmp_path)
    for bad, words in (([{"near": [0, 0, 0]}], "setback spec 0"),
                       ([{"near": [0, 0, 0], "setback": 2.0}, {"near": [0.1, 0, 0], "setback": 1.0}], "twice"),
                       ([{"near": [0, 0, float("nan")], "setback": 2.0}], "three finite numbers"),
                       ([{"near": [5, 4, 3], "setback": 2.0}], "no corner of three blended edges near")):
        with pytest.raises(BadInputError, match=words):
            blend_solid(box, specs, radii, setback=bad)
