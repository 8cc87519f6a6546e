"""Tracing of quadric intersection curves (kernel.offset_intersection) against implicit equations."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from kernel.errors import BadInputError, NoContactError
from kernel.offset_intersection import SpineBranch, trace_offset_intersection
from kernel.quadrics import Cylinder, Plane, Sphere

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
