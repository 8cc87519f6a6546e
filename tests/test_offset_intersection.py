"""Tracing of quadric intersection curves (kernel.offset_intersection) against implicit equations."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from kernel.errors import BadInputError, NoContactError
from kernel.offset_intersection import PointField, SpineBranch, trace_offset_intersection
from kernel.quadrics import Cone, Cylinder, Plane, Sphere, Torus

BOX = ((-50.0, -50.0, -50.0), (50.0, 50.0, 50.0))
# pipe tee R5 (axis x) x R3 (axis z), ball radius 1 outside both: offsets 6 and 4
TEE = (Cylinder((0, 0, 0), (1, 0, 0), 5.0).offset(1.0), Cylinder((0, 0, 0), (0, 0, 1), 3.0).offset(1.0))


def _tee_loop_length() -> float:
    # x = 4 cos f, y = 4 sin f, z = sqrt(36 - 16 sin^2 f)
    def speed(f):
        z = math.sqrt(36.0 - 16.0 * math.sin(f) ** 2)
        dz = -16.0 * math.sin(f) * math.cos(f) / z
        return math.sqrt(16.0 + dz * dz)
    return quad(speed, 0.0, 2 * math.pi, epsabs=1e-13, limit=200)[0]


def test_tee_two_closed_loops_on_both_offsets():
    branches = trace_offset_intersection(*TEE, BOX)
    assert len(branches) == 2
    length = _tee_loop_length()
    zs = []
    for b in branches:
        assert isinstance(b, SpineBranch) and b.closed and b.ends == ("closed", "closed")
        x, y, z = b.points.T
        # implicit equations of the offsets, independent of the signed-distance code
        assert np.max(np.abs(np.hypot(y, z) - 6.0)) < 1e-12
        assert np.max(np.abs(np.hypot(x, y) - 4.0)) < 1e-12
        # unit tangents, perpendicular to both normals
        assert np.allclose(np.linalg.norm(b.tangents, axis=1), 1.0, atol=1e-12)
        n0 = np.stack([np.zeros_like(x), y, z], axis=1) / 6.0
        n1 = np.stack([x, y, np.zeros_like(x)], axis=1) / 4.0
        assert np.max(np.abs(np.sum(b.tangents * n0, axis=1))) < 1e-12
        assert np.max(np.abs(np.sum(b.tangents * n1, axis=1))) < 1e-12
        # consecutive points advance along the tangent; the polyline is the whole loop
        d = np.diff(np.vstack([b.points, b.points[:1]]), axis=0)
        assert np.all(np.sum(d * b.tangents, axis=1) > 0)
        assert b.length == pytest.approx(length, rel=2e-4)
        assert b.length < length
        zs.append(np.sign(z))
    # one loop above (z > 0), one below
    assert sorted(float(s[0]) for s in zs) == [-1.0, 1.0]
    assert all(np.all(s == s[0]) for s in zs)


def test_plane_sphere_circle():
    plane, sphere = Plane((0, 0, 1), (0, 0, 1)), Sphere((0.3, 0.2, 0.0), 2.0)
    (b,) = trace_offset_intersection(plane, sphere, ((-5, -5, -5), (5, 5, 5)))
    assert b.closed
    assert np.max(np.abs(b.points[:, 2] - 1.0)) < 1e-14
    rho = np.hypot(b.points[:, 0] - 0.3, b.points[:, 1] - 0.2)
    assert np.max(np.abs(rho - math.sqrt(3.0))) < 1e-13
    assert b.length == pytest.approx(2 * math.pi * math.sqrt(3.0), rel=2e-4)


def test_no_contact_and_tangent_contact():
    sphere = Sphere((0.3, 0.2, 0.0), 2.0)
    with pytest.raises(NoContactError, match="do not meet inside the bounds"):
        trace_offset_intersection(Plane((0, 0, 3), (0, 0, 1)), sphere, ((-5, -5, -5), (5, 5, 5)))
    with pytest.raises(NoContactError, match="touch tangentially"):
        trace_offset_intersection(Plane((0, 0, 2), (0, 0, 1)), sphere, ((-5, -5, -5), (5, 5, 5)))
    # the tee's loops lie in |x| <= 4: a box beside them holds nothing
    with pytest.raises(NoContactError, match="do not meet"):
        trace_offset_intersection(*TEE, ((10, -50, -50), (50, 50, 50)))


def test_box_clipping_gives_open_branch_ending_on_the_box():
    lo, hi = np.array([-50.0, -2.0, 0.0]), np.array([50.0, 50.0, 50.0])
    (b,) = trace_offset_intersection(*TEE, (lo, hi))
    assert not b.closed and b.ends == ("bounds", "bounds")
    assert np.all(b.points >= lo - 1e-12) and np.all(b.points <= hi + 1e-12)
    # the ends are where the upper loop crosses y = -2: x = +-sqrt(12), z = sqrt(32)
    ends = b.points[[0, -1]]
    assert np.max(np.abs(ends[:, 1] + 2.0)) < 1e-12
    assert np.allclose(np.sort(ends[:, 0]), [-math.sqrt(12.0), math.sqrt(12.0)], atol=1e-12)
    assert np.allclose(ends[:, 2], math.sqrt(32.0), atol=1e-12)


def test_near_keeps_one_component():
    (b,) = trace_offset_intersection(*TEE, BOX, near=(0.0, 0.0, -10.0))
    assert b.closed and np.all(b.points[:, 2] < 0)


def test_singular_point_stops_branches():
    # R6 about x and R4 about the line (0, 2, t): internally tangent at (0, 6, 0), a node
    branches = trace_offset_intersection(Cylinder((0, 0, 0), (1, 0, 0), 6.0),
                                         Cylinder((0, 2, 0), (0, 0, 1), 4.0), BOX)
    assert len(branches) == 2
    node = np.array([0.0, 6.0, 0.0])
    for b in branches:
        assert b.ends == ("singular", "singular") and not b.closed
        assert np.linalg.norm(b.points[0] - node) < 1e-5
        assert np.linalg.norm(b.points[-1] - node) < 1e-5
        assert np.max(np.abs(np.hypot(b.points[:, 1], b.points[:, 2]) - 6.0)) < 1e-12


def test_bad_input():
    with pytest.raises(BadInputError, match="min < max"):
        trace_offset_intersection(*TEE, ((0, 0, 0), (1, -1, 1)))
    with pytest.raises(BadInputError, match="step"):
        trace_offset_intersection(*TEE, BOX, step=-1.0)
    with pytest.raises(BadInputError, match="Quadric"):
        trace_offset_intersection(TEE[0], "cylinder", BOX)
    with pytest.raises(BadInputError, match="max_turn"):
        trace_offset_intersection(*TEE, BOX, max_turn=2.0)
    with pytest.raises(BadInputError, match="seeds"):
        trace_offset_intersection(*TEE, BOX, seeds=[[0.0, float("nan"), 0.0]])


def _implicit(q, p):
    """Signed distances and outward normals from each surface's own definition (not _project)."""
    loc = q.frame.to_local(p)
    x, y, h = loc[..., 0], loc[..., 1], loc[..., 2]
    rho = np.hypot(x, y)
    radial = (x[..., None] * q.frame.x_dir + y[..., None] * q.frame.y_dir) / rho[..., None]
    z = q.frame.z_dir
    if isinstance(q, Plane):
        return h, np.broadcast_to(z, p.shape)
    if isinstance(q, Sphere):
        d = p - q.frame.origin
        r = np.linalg.norm(d, axis=-1)
        return r - q.radius, d / r[..., None]
    if isinstance(q, Cylinder):
        return rho - q.radius, radial
    if isinstance(q, Torus):
        dr, big = rho - q.major_radius, q.major_radius
        d = np.hypot(dr, h)
        return d - q.minor_radius, (dr[..., None] * radial + h[..., None] * z) / d[..., None]
    a = q.half_angle  # cone nappe: generatrix distance in front of the apex, the apex behind it
    front = rho * math.sin(a) + h * math.cos(a) >= 0
    d = np.linalg.norm(p - q.apex, axis=-1)
    sd = np.where(front, rho * math.cos(a) - h * math.sin(a), d)
    n_front = math.cos(a) * radial - math.sin(a) * z
    n_back = (p - q.apex) / d[..., None]
    return sd, np.where(front[..., None], n_front, n_back)


def test_point_field_matches_the_surface_definitions():
    rng = np.random.default_rng(5)
    pts = rng.uniform(-10.0, 10.0, (300, 3))
    for q in (Plane((1, 2, 3), (0.3, -0.2, 1)), Sphere((1, -2, 0.5), 3.0), Cylinder((0, 1, 0), (1, 2, 0.5), 2.5),
              Cone((0.5, 0, 1), (0.2, 0.1, -1), 0.6), Torus((0, 0, 1), (0.1, 1, 0.2), 5.0, 1.5)):
        field = PointField(q)
        sd, n = _implicit(q, pts)
        got = [field(p) for p in pts]
        assert np.max(np.abs(np.array([g[0] for g in got]) - sd)) < 1e-12, q.kind
        assert np.max(np.abs(np.array([g[1] for g in got]) - n)) < 1e-12, q.kind


def test_seeds_continue_the_same_component_and_coarse_tracing():
    # tee offsets for a ball radius 1.05, traced from the points of the radius-1 loops
    full = trace_offset_intersection(*TEE, BOX)
    tee = (Cylinder((0, 0, 0), (1, 0, 0), 5.0).offset(1.05), Cylinder((0, 0, 0), (0, 0, 1), 3.0).offset(1.05))
    seeded = trace_offset_intersection(*tee, BOX, seeds=np.vstack([b.points[::20] for b in full]))
    assert len(seeded) == 2 and all(b.closed for b in seeded)
    # x = a cos f, y = a sin f, z = +-sqrt(b^2 - a^2 sin^2 f) with a = 4.05, b = 6.05
    def speed(f):
        z = math.sqrt(6.05 ** 2 - 4.05 ** 2 * math.sin(f) ** 2)
        return math.hypot(4.05, 4.05 ** 2 * math.sin(f) * math.cos(f) / z)
    length = quad(speed, 0.0, 2 * math.pi, epsabs=1e-13, limit=200)[0]
    for b in seeded:
        assert b.length == pytest.approx(length, rel=2e-4)
        assert np.max(np.abs(np.hypot(b.points[:, 0], b.points[:, 1]) - 4.05)) < 1e-12
    coarse = trace_offset_intersection(*tee, BOX, max_turn=0.3)
    assert len(coarse) == 2 and all(len(c) < len(b.points) / 3 for c, b in zip((c.points for c in coarse), seeded))
    for b in coarse:
        assert np.max(np.abs(np.hypot(b.points[:, 1], b.points[:, 2]) - 6.05)) < 1e-12
    with pytest.raises(NoContactError):  # seeds for surfaces that do not meet
        trace_offset_intersection(Sphere((0, 0, 0), 1.0), Sphere((5, 0, 0), 1.0), BOX, seeds=[[2.5, 0.0, 0.0]])
