"""Faces bounded by exact pcurves, in both backends: valid, with the analytic area."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from freecad_blendspline.backends import get_backend
from kernel.nurbs import NurbsCurve
from kernel.quadrics import Plane, Torus, circle_arc_nurbs

BACKENDS = ["ocp", "freecad"]


@pytest.fixture(scope="module", params=BACKENDS)
def backend(request):
    return get_backend(request.param)


def accurate_area(backend, face, tmp_path) -> float:
    """OCC's adaptive area; a FreeCAD face is measured by OCP through a BREP file, since
    FreeCAD's Shape.Area only has OCC's default rule (about 3e-3 off on trimmed curved faces)."""
    if backend.name == "ocp":
        return backend.area(face)
    path = str(tmp_path / "face.brep")
    backend.write_brep(face, path)
    ocp = get_backend("ocp")
    return ocp.area(ocp.read_brep(path))


def uv_circle(center, radius, clockwise=False) -> NurbsCurve:
    """The exact rational circle in (u, v), from the kernel's arc (degree 2, positive weights)."""
    arc = circle_arc_nurbs(0.0, 2 * math.pi)
    poles = np.asarray(center) + radius * arc.poles
    if clockwise:
        poles = poles * [1, -1] + [0, 2 * center[1]]
    return NurbsCurve(2, arc.knots, arc.mults, poles, arc.weights)


def uv_segment(a, b) -> NurbsCurve:
    return NurbsCurve(1, [0.0, 1.0], [2, 2], [a, b])


def torus_area_over_annulus(torus, center, r_out, r_in):
    """Reference: integral of |S_u x S_v| = r (R + r cos v) over the (u, v) annulus, by scipy."""
    R, r = torus.major_radius, torus.minor_radius
    f = lambda rho, phi: r * (R + r * math.cos(center[1] + rho * math.sin(phi))) * rho  # noqa: E731
    val, _ = integrate.dblquad(f, 0, 2 * math.pi, r_in, r_out, epsabs=1e-13, epsrel=1e-13)
    return val


def test_torus_face_with_a_hole_has_the_analytic_area(backend, tmp_path):
    torus = Torus((0, 0, 0), (0.3, 0.1, 1), 5.0, 1.5)
    native = backend.quadric_to_native(torus)
    center = (2.0, 1.0)
    # the hole is given counter-clockwise on purpose: the loop check must turn it round
    boundary = [[uv_circle(center, 0.8)], [uv_circle(center, 0.3)]]
    face = backend.face_from_surface(native, boundary=boundary)
    assert backend.is_valid(face)
    want = torus_area_over_annulus(torus, center, 0.8, 0.3)
    assert accurate_area(backend, face, tmp_path) == pytest.approx(want, rel=1e-9)


def test_planar_nurbs_face_bounded_by_a_polygon(backend, tmp_path):
    plane = Plane((1, 2, 3), (0.2, -0.3, 1))
    nurbs = plane.to_nurbs((-10, 10), (-10, 10))
    square = [(-2, -1), (3, -1), (3, 4), (-2, 4)]
    loop = [uv_segment(square[-i], square[-i - 1]) for i in range(4)]  # clockwise: turned round by us
    face = backend.face_from_surface(nurbs, boundary=[loop])
    assert backend.is_valid(face)
    assert accurate_area(backend, face, tmp_path) == pytest.approx(25.0, rel=1e-12)  # the plane's (u, v) are lengths


def test_boundary_that_does_not_close_is_bad_input(backend):
    nurbs = Plane((0, 0, 0), (0, 0, 1)).to_nurbs((-5, 5), (-5, 5))
    loop = [uv_segment((0, 0), (1, 0)), uv_segment((1, 0), (1, 1)), uv_segment((1, 1), (0.0, 0.5))]
    with pytest.raises(ValueError, match="not closed: curve 2 ends"):
        backend.face_from_surface(nurbs, boundary=[loop])
    with pytest.raises(ValueError, match="2-D"):
        backend.face_from_surface(nurbs, boundary=[[NurbsCurve(1, [0, 1], [2, 2], [[0, 0, 0], [1, 0, 0]])]])
