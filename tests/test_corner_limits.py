"""Corners against the lengths of their edges (issue 6, bad input: "radii that do not fit the edges'
lengths: clear error with the largest radius that fits").

References are independent of the kernel: the analytic length a corner uses along each edge (a ball of
radius r in a box corner touches the faces r from the edges; R + setback where a transition starts; the
angle of the ball's foot on a circular edge; the pipe cross's elliptic edge integrated by mpmath), and
the radii where that length equals the edge's, solved by hand."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

from kernel.corner import corner_blend, corner_edge_needs, fold_measure
from kernel.errors import BadInputError, RadiusTooLargeError
from kernel.quadrics import Cylinder, Plane

BOX = (Plane((0, 0, 0), (1, 0, 0)), Plane((0, 0, 0), (0, 1, 0)), Plane((0, 0, 0), (0, 0, 1)))
INSIDE = (-1, -1, -1)
LENS = (Plane((0, 0, 0), (0, 0, 1)), Cylinder((-3, 0, 0), (0, 0, 1), 5), Cylinder((3, 0, 0), (0, 0, 1), 5))


def _check_goals(cb):
    assert cb.gap_max <= 1e-7 and cb.g1_max_deg <= 0.01 and cb.fold_min > 0
    for f in cb.corner_faces:
        assert fold_measure(f.surface, 81) > 0
    assert cb.certificate.met


def test_box_sphere_corner_needs_r_along_each_edge():
    r = 1.3
    cb = corner_blend(BOX, (r, r, r), INSIDE)
    # the ball at (-r, -r, -r) touches each face r from both of its edges
    assert corner_edge_needs(cb) == pytest.approx((r, r, r), rel=1e-14)
    ok = corner_blend(BOX, (r, r, r), INSIDE, edge_lengths=(r * (1 + 1e-9), None, math.inf))
    assert ok.method == "sphere"
    _check_goals(ok)
    with pytest.raises(RadiusTooLargeError) as err:
        corner_blend(BOX, (r, r, r), INSIDE, edge_lengths=(10.0, r * (1 - 1e-9), 10.0))
    msg = str(err.value)
    assert "edge 1 (between surfaces 1 and 2" in msg and f"{r * (1 - 1e-9):.12g}" in msg
    assert "largest radius that fits" in msg
    # need = r, so the largest radius that fits is the edge length itself
    assert err.value.limit == pytest.approx(r * (1 - 1e-9), rel=1e-11)
    assert err.value.radii_limit == pytest.approx((r * (1 - 1e-9),) * 3, rel=1e-11)
    corner_blend(BOX, err.value.radii_limit, INSIDE, edge_lengths=(10.0, r * (1 - 1e-9), 10.0))  # the limit fits


@pytest.mark.parametrize("radii, needs", [((1, 1, 3), (3, 3, 1)), ((1, 2, 3), (5, 3, 5))])
def test_box_torus_and_spherical_corner_needs(radii, needs):
    # torus (1, 1, 3): the r = 1 edges are cut where the torus ends, r3 = 3 from the vertex; the r = 3 edge at
    # the torus' plane, 1 from it.  Spherical (1, 2, 3): vertex ball R = 2 (the median), default setback
    # max(3 |r - R|, R) = 3 on the edges with r != R, so they are cut R + 3 = 5 from the vertex; the x edge
    # (r = R) is cut at 2, but the r = 3 blend of the y edge touches its face z = 0 at x = -3
    cb = corner_blend(BOX, radii, INSIDE)
    assert corner_edge_needs(cb) == pytest.approx(needs, rel=1e-12)


@pytest.mark.parametrize("lengths, t", [((4.0, 10.0, 10.0), 4.0 / 5.0), ((10.0, 2.7, 10.0), 2.7 / 3.0)])
def test_box_three_radii_short_edge_limit_is_feasible(lengths, t):
    radii = (1.0, 2.0, 3.0)
    with pytest.raises(RadiusTooLargeError) as err:
        corner_blend(BOX, radii, INSIDE, edge_lengths=lengths)
    exc = err.value
    bad = int(np.argmin(lengths))
    assert f"edge {bad} (between surfaces {bad} and {bad + 1}" in str(exc)
    assert f"has length {lengths[bad]:g}" in str(exc) and "largest radii that fit" in str(exc)
    # needs (5, 3, 5) scale with the radii about the vertex: t = L / need on the binding edge
    assert exc.radii_limit == pytest.approx(tuple(t * r for r in radii), rel=1e-11)
    assert exc.limit == pytest.approx(3.0 * t, rel=1e-11)
    below = tuple(0.999 * x for x in exc.radii_limit)
    cb = corner_blend(BOX, below, INSIDE, edge_lengths=lengths)
    assert cb.method == "spherical"
    _check_goals(cb)
    with pytest.raises(RadiusTooLargeError):
        corner_blend(BOX, tuple(1.001 * x for x in exc.radii_limit), INSIDE, edge_lengths=lengths)


def test_given_setback_limit_by_search():
    # setback 6 (not scaled with the radii): need on the z edge R + 6 = 2 t + 6 at radii t (1, 2, 3),
    # so an edge of length 7 allows t = 1/2
    with pytest.raises(RadiusTooLargeError) as err:
        corner_blend(BOX, (1, 2, 3), INSIDE, setback=6.0, edge_lengths=(7.0, None, None))
    assert err.value.scale_limit == pytest.approx(0.5, rel=1e-6)
    assert err.value.edge_needs == pytest.approx((8.0, 3.0, 8.0), rel=1e-12)
    cb = corner_blend(BOX, (0.4995, 0.999, 1.4985), INSIDE, setback=6.0, edge_lengths=(7.0, None, None))
    _check_goals(cb)


def test_curved_edge_of_a_plane_and_two_cylinders():
    # the lens prism (inside two cylinders of radius 5 about x = -3 and x = 3, under z = 0), vertex (0, 4, 0).
    # A ball of radius r: centre (0, y, -r), y = sqrt((5 - r)^2 - 9); its feet on the plane and on the
    # cylinder about x = -3 are at the polar angle atan2(y, 3) about that axis, so along the circular edge
    # (radius 5) the corner needs 5 (atan(4/3) - atan(y/3)); along the straight edge x = 0, y = 4 it needs r
    def need(r):
        return 5.0 * (math.atan(4.0 / 3.0) - math.atan(math.sqrt((5.0 - r) ** 2 - 9.0) / 3.0))

    cb = corner_blend(LENS, (1, 1, 1), INSIDE, near=(0, 4, 0))
    assert corner_edge_needs(cb) == pytest.approx((need(1.0), 1.0, need(1.0)), rel=1e-12)
    with pytest.raises(RadiusTooLargeError) as err:
        corner_blend(LENS, (1, 1, 1), INSIDE, near=(0, 4, 0), edge_lengths=(0.5, 10.0, 10.0))
    assert "edge 0 (between surfaces 0 and 1" in str(err.value) and "largest radius that fits" in str(err.value)
    # need(r) = 0.5: atan(y/3) = atan(4/3) - 0.1
    r_star = 5.0 - math.sqrt(9.0 + (3.0 * math.tan(math.atan(4.0 / 3.0) - 0.1)) ** 2)
    assert err.value.limit == pytest.approx(r_star, rel=1e-6)
    assert err.value.limit <= r_star * (1 + 1e-9)       # reported on the side that fits
    cb = corner_blend(LENS, (0.999 * r_star,) * 3, INSIDE, near=(0, 4, 0), edge_lengths=(0.5, 10.0, 10.0))
    _check_goals(cb)


def test_pipe_cross_elliptic_edges():
    # three unit cylinders along x, y, z, concave corner at (1, 1, 1)/sqrt(2); the edge between the x and y
    # cylinders is the ellipse X(phi) = (cos phi, cos phi, sin phi), the vertex at phi = pi/4.  The ball's foot
    # on the x cylinder P (and symmetrically on y) has its foot where (P - X).X' = 0; the length used is the
    # arc length int sqrt(1 + sin^2 phi) dphi from there to pi/4
    r = 0.2
    c = np.full(3, (1.0 + r) / math.sqrt(2.0))
    cyls = tuple(Cylinder((0, 0, 0), a, 1.0) for a in np.eye(3))
    cb = corner_blend(cyls, (r, r, r), (1, 1, 1), near=c)
    p = np.array([c[0], *(c[1:] / np.linalg.norm(c[1:]))])
    phi = mp.findroot(lambda x: -(p[0] + p[1]) * mp.sin(x) + mp.sin(x) * mp.cos(x) + p[2] * mp.cos(x), 0.7)
    arc = float(mp.quad(lambda x: mp.sqrt(1 + mp.sin(x) ** 2), [phi, mp.pi / 4]))
    assert corner_edge_needs(cb) == pytest.approx((arc,) * 3, rel=1e-10)


@pytest.mark.parametrize("n", [5, 6])
def test_pyramid_apex_needs_and_limit(n):
    # faces n_k . x = 0, n_k = (cos a_k sin b, sin a_k sin b, cos b); the ball centre c = (0, 0, -r / cos b)
    # touches face k at c + r n_k, whose projection on the edge direction d = n_k x n_(k+1) / |...| is c . d
    beta = math.radians(50)
    faces = tuple(Plane((0, 0, 0), (math.cos(2 * math.pi * k / n) * math.sin(beta),
                                    math.sin(2 * math.pi * k / n) * math.sin(beta), math.cos(beta))) for k in range(n))
    r = 0.5
    n0, n1 = faces[0].frame.z_dir, faces[1].frame.z_dir
    need = r / math.cos(beta) * math.sin(beta) ** 2 * math.sin(2 * math.pi / n) / np.linalg.norm(np.cross(n0, n1))
    cb = corner_blend(faces, [r] * n, [-1] * n)
    assert corner_edge_needs(cb) == pytest.approx((need,) * n, rel=1e-12)
    lengths = [1.0] * n
    lengths[2] = 0.8 * need
    with pytest.raises(RadiusTooLargeError) as err:
        corner_blend(faces, [r] * n, [-1] * n, edge_lengths=lengths)
    assert f"edge 2 (between surfaces 2 and 3" in str(err.value)
    assert err.value.limit == pytest.approx(0.8 * r, rel=1e-11)


def test_edge_lengths_bad_input():
    with pytest.raises(BadInputError, match="3 positive lengths"):
        corner_blend(BOX, (1, 1, 1), INSIDE, edge_lengths=(1, 2))
    with pytest.raises(BadInputError, match="positive lengths"):
        corner_blend(BOX, (1, 1, 1), INSIDE, edge_lengths=5.0)
    with pytest.raises(BadInputError, match=r"edge_lengths\[1\] must be positive"):
        corner_blend(BOX, (1, 1, 1), INSIDE, edge_lengths=(1, -2, 1))
    with pytest.raises(BadInputError, match=r"edge_lengths\[0\] must be a number"):
        corner_blend(BOX, (1, 1, 1), INSIDE, edge_lengths=(float("nan"), 2, 2))
    with pytest.raises(BadInputError, match=r"edge_lengths\[2\] must be a number"):
        corner_blend(BOX, (1, 1, 1), INSIDE, edge_lengths=(2, 2, "3"))
