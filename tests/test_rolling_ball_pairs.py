"""One generic placement of every one of the 15 quadric pairs, blended at 1e-6 and 1e-9.

The placements are deliberately off-axis and tilted (no shared axis unless the pair always has one:
plane-sphere and sphere-sphere are surfaces of revolution about the line through the centre(s)).
For every face the test measures, itself: the envelope error (kernel.envelope against the analytic
quadrics, on a grid denser than the certificate's, and OCC's GeomAPI_ProjectPointOnSurf distances of
the ball centres), the contact gap along both contact curves, and the tangent-plane angle there; and
checks measured <= bound <= tolerance in the certificate.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from freecad_blendspline.backends import get_backend
from freecad_blendspline.job_blend import occ_envelope_error
from kernel.envelope import contact_measures, envelope_error
from kernel.quadrics import Cone, Cylinder, Plane, Sphere, Torus
from kernel.rolling_ball import classify, rolling_ball_blend

BOX = ((-12.0, -12.0, -12.0), (12.0, 12.0, 12.0))


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


PAIRS = {
    "plane-plane": (Plane((0, 0, 0), (0, 0, 1)), Plane((0.5, 0, 0), _unit((1, 0.2, 0.6))), 0.7),
    "plane-sphere": (Plane((0, 0, 0), (0, 0, 1)), Sphere((0.3, -0.2, -1.0), 3.0), 0.7),
    "plane-cylinder": (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0.1, 0.2, 0), _unit((0.3, 0.4, 1)), 2.0), 0.5),
    "plane-cone": (Plane((0, 0, 0), (0, 0, 1)), Cone((0.2, 0, 4), _unit((0.2, 0.1, -1)), 0.5), 0.5),
    "plane-torus": (Plane((0, 0, 0), (0, 0, 1)), Torus((0, 0, 0.5), _unit((0.2, 0.1, 1)), 5.0, 1.5), 0.5),
    "sphere-sphere": (Sphere((0, 0, 0), 4.0), Sphere((1.0, 2.0, 3.5), 3.0), 0.6),
    "sphere-cylinder": (Sphere((1.0, 0.5, 0), 4.0), Cylinder((0, 0, 0), _unit((0.1, 0.2, 1)), 1.5), 0.5),
    "sphere-cone": (Sphere((0.5, 0.3, 0), 3.0), Cone((0, 0, 6), _unit((0.1, 0, -1)), 0.4), 0.5),
    "sphere-torus": (Sphere((5.0, 0.3, 1.5), 2.0), Torus((0, 0, 0), (0, 0, 1), 5.0, 1.5), 0.4),
    "cylinder-cylinder": (Cylinder((0, 0, 0), (1, 0, 0), 5.0), Cylinder((0.5, 0.3, 0), _unit((0.1, 0.2, 1)), 3.0), 1.0),
    "cylinder-cone": (Cylinder((0, 0, 0), (1, 0, 0), 4.0), Cone((0.3, 0.2, 9), _unit((0.05, 0.1, -1)), 0.35), 0.6),
    "cylinder-torus": (Cylinder((5.0, 0.3, 0), _unit((0.1, 0.2, 1)), 1.0), Torus((0, 0, 0), (0, 0, 1), 5.0, 2.0), 0.3),
    "cone-cone": (Cone((0, 0, 8), (0, 0, -1), 0.5), Cone((0.5, 0.2, -6), _unit((0.15, 0.1, 1)), 0.4), 0.5),
    "cone-torus": (Cone((0.3, 0.2, 9), _unit((0.05, 0.05, -1)), 0.45), Torus((0, 0, 0), (0, 0, 1), 5.0, 1.5), 0.4),
    "torus-torus": (Torus((0, 0, 0), (0, 0, 1), 5.0, 1.5), Torus((1.0, 0.5, 0.3), _unit((1, 0.2, 0.1)), 4.0, 1.2), 0.4),
}


@pytest.mark.parametrize("tolerance", [1e-6, 1e-9])
@pytest.mark.parametrize("name", sorted(PAIRS))
def test_generic_pair(name, tolerance):
    q0, q1, r = PAIRS[name]
    quadrics = (q0, q1)
    blend = rolling_ball_blend(quadrics, r, (1, 1), bounds=BOX, tolerance=tolerance, with_max_radius=False)
    cert = blend.certificate
    assert cert.measured <= cert.bound or cert.exact
    assert cert.bound <= tolerance and cert.measured <= tolerance
    assert blend.faces
    ocp = get_backend("ocp")
    for face in blend.faces:
        err, _ = envelope_error(face.surface, quadrics, r, (1, 1), 97)
        assert err <= tolerance, (name, err)
        occ, _ = occ_envelope_error(face, quadrics, r, ocp, 12)
        assert occ <= tolerance + 1e-12, (name, occ)
        cm = contact_measures(face.surface, quadrics, across=face.across, samples=150)
        assert cm["gap"] <= 1e-9 and cm["angle_deg"] <= 1e-3, (name, cm)
        w = face.surface.weights
        assert w is None or w.min() > 0
    assert classify(q0, q1, r, (1, 1)) == blend.configuration
