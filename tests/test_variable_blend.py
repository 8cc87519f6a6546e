"""Variable-radius rolling-ball blends (kernel.variable_blend), against exact ball centres worked out
by hand: every surface point p(u, v) must lie on the ball of its own parameter u (|p - m(u)| = r(u)),
the contact curves on the surfaces, and the certificate must hold (measured <= bound <= tolerance)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from freecad_blendspline.backends import get_backend
from freecad_blendspline.job_blend import occ_envelope_error
from kernel.envelope import contact_measures
from kernel.errors import BadInputError, NoContactError
from kernel.nurbs import NurbsCurve
from kernel.quadrics import Cylinder, Plane
from kernel.rolling_ball import rolling_ball_blend

BOX = ((-50.0, -50.0, -50.0), (50.0, 50.0, 50.0))


def _grid(surface, nu=61, nv=9):
    (a, b), (c, d) = surface.domain
    uu, vv = np.meshgrid(np.linspace(a, b, nu), np.linspace(c, d, nv), indexing="ij")
    return uu, surface.evaluate(uu, vv)


def _law_values(law, u):
    return law.evaluate(np.ravel(u))[:, 0].reshape(np.shape(u))


def test_box_edge_linear_law():
    q = (Plane((0, 0, 0), (-1, 0, 0)), Plane((0, 0, 0), (0, -1, 0)))
    law = NurbsCurve(1, [0, 1], [2, 2], [[1.0], [3.0]], None)
    blend = rolling_ball_blend(q, law, (-1, -1), bounds=((-1, -1, 0), (11, 11, 10)), law_start=(0, 0, 0))
    face, = blend.faces
    uu, p = _grid(face.surface)
    r = 1.0 + 2.0 * uu
    centre = np.stack([r, r, 10.0 * uu], axis=-1)   # distance r from x = 0 and y = 0, in the plane z = 10 u
    assert np.max(np.abs(np.linalg.norm(p - centre, axis=-1) - r)) <= 1e-12
    cert = blend.certificate
    assert cert.measured <= cert.bound <= 1e-6
    cm = contact_measures(face.surface, q, across="v", samples=200)
    assert cm["gap"] <= 1e-12 and cm["angle_deg"] <= 1e-6
    occ, _ = occ_envelope_error(face, q, law, get_backend("ocp"), 16)
    assert occ <= 1e-12


@pytest.mark.parametrize("tolerance", [1e-6, 1e-8])
def test_boss_with_a_cubic_law_around_the_circle(tolerance):
    # plate z = 0 and boss R3; a C1 cubic law, C1 across the seam (r(0) = r(1), r'(0) = r'(1) = 3), around
    # the circular edge; the exact centre
    # for tau: height r, distance 3 + r from the axis, at the angle theta0 + sigma 2 pi tau
    q = (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0))
    law = NurbsCurve(3, [0, 0.5, 1], [4, 2, 4], [[1.0], [1.5], [0.6], [0.8], [0.5], [1.0]], None)
    blend = rolling_ball_blend(q, law, (1, 1), bounds=BOX, tolerance=tolerance, law_start=(4, 0, 0))
    face, = blend.faces
    assert face.closed
    sp = face.spine.evaluate(np.array([0.0, 1e-3]))
    theta0 = math.atan2(sp[0, 1], sp[0, 0])
    sigma = math.copysign(1.0, math.remainder(math.atan2(sp[1, 1], sp[1, 0]) - theta0, 2 * math.pi))
    # law_start (4, 0, 0): tau = 0 at the edge point (3, 0, 0) (a minimum of distance: located to ~1e-8)
    assert abs(theta0) <= 1e-7
    uu, p = _grid(face.surface, 201, 9)
    r = _law_values(law, uu)
    th = theta0 + sigma * 2 * math.pi * uu
    centre = np.stack([(3 + r) * np.cos(th), (3 + r) * np.sin(th), r], axis=-1)
    assert np.max(np.abs(np.linalg.norm(p - centre, axis=-1) - r)) <= tolerance
    cert = blend.certificate
    assert cert.measured <= cert.bound <= tolerance
    cm = contact_measures(face.surface, q, across="v", samples=400)
    assert cm["gap"] <= 1e-9 and cm["angle_deg"] <= 1e-3
    # closed: the first and last sections coincide
    assert np.max(np.abs(face.surface.poles[0] - face.surface.poles[-1])) <= 1e-9


def test_pipe_tee_with_a_variable_radius():
    q = (Cylinder((0, 0, 0), (1, 0, 0), 5.0), Cylinder((0, 0, 0), (0, 0, 1), 3.0))
    # a law flat at the seam of the closed edge (r'(0) = r'(1) = 0), down to about 0.77 half-way
    law = NurbsCurve(4, [0, 1], [5, 5], [[1.0], [1.0], [0.6], [1.0], [1.0]], None)
    blend = rolling_ball_blend(q, law, (1, 1), bounds=((-20, -20, 0), (20, 20, 20)))
    face, = blend.faces
    occ, _ = occ_envelope_error(face, q, law, get_backend("ocp"), 20)
    assert occ <= 1e-6
    cm = contact_measures(face.surface, q, across="v", samples=300)
    assert cm["gap"] <= 1e-9 and cm["angle_deg"] <= 1e-3


@pytest.mark.parametrize("case, kind, text", [
    ("closed law mismatch", BadInputError, "end where it starts"),
    ("closed slope mismatch", BadInputError, "same slope"),
    ("negative law", BadInputError, "positive"),
    ("no edge", NoContactError, "edge"),
    ("vector law", BadInputError, "single numbers"),
    ("no bounds", BadInputError, "bounds"),
])
def test_bad_variable_input(case, kind, text):
    boss = (Plane((0, 0, 0), (0, 0, 1)), Cylinder((0, 0, 0), (0, 0, 1), 3.0))
    edge = (Plane((0, 0, 0), (-1, 0, 0)), Plane((0, 0, 0), (0, -1, 0)))
    args = {
        "closed law mismatch": (boss, NurbsCurve(1, [0, 1], [2, 2], [[1.0], [2.0]], None), (1, 1), BOX),
        "closed slope mismatch": (boss, NurbsCurve(2, [0, 1], [3, 3], [[1.0], [2.0], [1.0]], None), (1, 1), BOX),
        "negative law": (edge, NurbsCurve(1, [0, 1], [2, 2], [[1.0], [-1.0]], None), (-1, -1), BOX),
        "no edge": ((Plane((0, 0, 0), (0, 0, 1)), Plane((0, 0, 5), (0, 0, 1))),
                    NurbsCurve(1, [0, 1], [2, 2], [[1.0], [2.0]], None), (1, -1), BOX),
        "vector law": (edge, NurbsCurve(1, [0, 1], [2, 2], [[1.0, 0.0], [2.0, 0.0]], None), (-1, -1), BOX),
        "no bounds": (edge, NurbsCurve(1, [0, 1], [2, 2], [[1.0], [2.0]], None), (-1, -1), None),
    }[case]
    with pytest.raises(kind, match=text):
        rolling_ball_blend(args[0], args[1], args[2], bounds=args[3])
