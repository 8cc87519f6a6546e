"""Envelope error and contact measures of kernel.envelope against analytic fillets."""

import math

import numpy as np
import pytest

from kernel.envelope import contact_measures, envelope_error
from kernel.nurbs import NurbsSurface
from kernel.quadrics import Cylinder, Plane, Sphere, Torus

# plane z = 0 and cylinder of radius 3 about z; ball R = 1 above the plane and outside the cylinder:
# centres on the circle rho = 4, z = 1, so the fillet is the torus (centre (0,0,1), major 4, minor 1)
# on the quarter v in [pi, 3pi/2] (v = pi touches the cylinder at rho = 3, v = 3pi/2 the plane).
PLANE = Plane((0, 0, 0), (0, 0, 1))
CYL = Cylinder((0, 0, 0), (0, 0, 1), 3.0)
QUADS = (CYL, PLANE)
SIDES = (1, 1)
V_RANGE = (math.pi, 1.5 * math.pi)


def _fillet(minor=1.0, centre=(0.0, 0.0, 1.0), u_range=(0.3, 2.0)):
    return Torus(centre, (0, 0, 1), 4.0, minor).to_nurbs(u_range, V_RANGE)


def _transposed(s: NurbsSurface) -> NurbsSurface:
    return NurbsSurface((s.degree[1], s.degree[0]), s.knots_v, s.mults_v, s.knots_u, s.mults_u,
                        np.swapaxes(s.poles, 0, 1), s.weights.T, (s.periodic[1], s.periodic[0]))


def test_exact_torus_fillet_has_zero_envelope_error():
    err, n = envelope_error(_fillet(), QUADS, 1.0, SIDES, samples=(30, 40))
    assert n == 1200
    assert err < 1e-14


def test_full_turn_fillet_either_normal_orientation():
    s = Torus((0, 0, 1), (0, 0, 1), 4.0, 1.0).to_nurbs(None, V_RANGE)
    err, _ = envelope_error(s, QUADS, 1.0, SIDES)
    err_t, _ = envelope_error(_transposed(s), QUADS, 1.0, SIDES)  # transposing flips S_u x S_v
    assert err < 1e-14 and err_t < 1e-14


def test_wrong_minor_radius_is_detected():
    err, _ = envelope_error(_fillet(minor=1.001), QUADS, 1.0, SIDES)
    # the surface is the tube of radius 1.001: centres p - n are 0.001 off the spine circle;
    # the worst is at the contact ends, where the 0.001 is along a quadric normal
    assert err == pytest.approx(1e-3, rel=1e-6)


def test_wrong_ball_side_is_detected():
    err, _ = envelope_error(_fillet(), QUADS, 1.0, (1, -1))
    assert err == pytest.approx(2.0, rel=1e-12)  # centres at z = 1, required at z = -1


def test_sphere_plane_fillet():
    # sphere radius 2 at the origin, plane z = 1 cutting it, ball R = 0.5 outside the sphere and
    # above the plane: centre height 1.5, |c| = 2.5, rho = 2, torus major 2, minor 0.5 at z = 1.5;
    # the contact with the sphere is along (c - 0)/|c| direction seen from the centre circle.
    sph, pl = Sphere((0, 0, 0), 2.0), Plane((0, 0, 1), (0, 0, 1))
    rho = math.sqrt(2.5 ** 2 - 1.5 ** 2)
    v_s = math.atan2(-1.5, -rho) % (2 * math.pi)  # direction from centre circle towards the origin
    s = Torus((0, 0, 1.5), (0, 0, 1), rho, 0.5).to_nurbs((0, 2 * math.pi), (v_s, 1.5 * math.pi))
    err, _ = envelope_error(s, (sph, pl), 0.5, (1, 1))
    assert err < 1e-14
    cm = contact_measures(s, (sph, pl))
    assert cm["gap"] < 1e-14 and cm["angle_deg"] < 1e-10


def test_contact_measures_exact_and_shifted():
    cm = contact_measures(_fillet(), QUADS)
    assert cm["gap"] < 1e-14
    assert cm["angle_deg"] < 1e-10
    assert cm["samples"] == 400
    cm_t = contact_measures(_transposed(_fillet()), QUADS, across="u")
    assert cm_t["gap"] < 1e-14 and cm_t["angle_deg"] < 1e-10
    shifted = contact_measures(_fillet(centre=(0.0, 0.0, 1.01)), QUADS)
    # the torus moved up by 0.01: its bottom circle is 0.01 above the plane; the cylinder side
    # is still touched (at rho = 3) and tangent there
    assert shifted["gap_per_side"][1] == pytest.approx(0.01, rel=1e-9)
    assert shifted["gap_per_side"][0] < 1e-12
    # a fatter torus: the start boundary point rho = 2.999 is off the cylinder
    fat = contact_measures(_fillet(minor=1.001), QUADS)
    assert fat["gap"] == pytest.approx(1e-3, rel=1e-9)
    # a tilted boundary: rotate the v-range so v = pi - 0.01 is the start; angle 0.01 rad there
    tilted = Torus((0, 0, 1), (0, 0, 1), 4.0, 1.0).to_nurbs((0.3, 2.0), (math.pi - 0.01, 1.5 * math.pi))
    tm = contact_measures(tilted, QUADS)
    assert tm["angle_per_side"][0] == pytest.approx(math.degrees(0.01), rel=1e-9)
    assert tm["angle_per_side"][1] < 1e-10


def test_bad_input():
    with pytest.raises(ValueError, match="radius"):
        envelope_error(_fillet(), QUADS, 0.0, SIDES)
    with pytest.raises(ValueError, match="ball_side"):
        envelope_error(_fillet(), QUADS, 1.0, (1, 0))
    with pytest.raises(ValueError, match="samples"):
        envelope_error(_fillet(), QUADS, 1.0, SIDES, samples=1)
    with pytest.raises(ValueError, match="across"):
        contact_measures(_fillet(), QUADS, across="w")
    with pytest.raises(ValueError, match="quadrics"):
        envelope_error(_fillet(), (CYL,), 1.0, SIDES)
