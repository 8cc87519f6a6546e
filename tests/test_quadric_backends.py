"""Kernel quadrics through both backends: OCC's analytic surfaces built from them, recognised back
from faces, exact NURBS of them through STEP."""

from __future__ import annotations

import math

import numpy as np
import pytest

from freecad_blendspline.backends import get_backend
from kernel.quadrics import Cone, Cylinder, Frame, Plane, Sphere, Torus

BACKENDS = ["ocp", "freecad"]


@pytest.fixture(scope="module", params=BACKENDS)
def backend(request):
    return get_backend(request.param)


def _frames(rng, n):
    for k in range(n):
        z = rng.normal(size=3)
        yield Frame(rng.normal(scale=5, size=3), z, rng.normal(size=3), direct=bool(k % 2 == 0))


def _quadrics(seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for k, f in enumerate(_frames(rng, 10)):
        out += [Plane.from_frame(f), Cylinder.from_frame(f, 0.5 + k), Cone.from_frame(f, 0.2 + 0.12 * k),
                Sphere.from_frame(f, 1.0 + k), Torus.from_frame(f, 4.0 + k, 0.5 + 0.3 * k)]
    return out


def _params(q, rng, n=20):
    u = rng.uniform(0, 2 * math.pi, n)
    if q.kind == "plane":
        return rng.uniform(-5, 5, n), rng.uniform(-5, 5, n)
    if q.kind == "cylinder":
        return u, rng.uniform(-5, 5, n)
    if q.kind == "cone":
        return u, rng.uniform(0, 8, n)
    if q.kind == "sphere":
        return u, rng.uniform(-math.pi / 2, math.pi / 2, n)
    return u, rng.uniform(0, 2 * math.pi, n)


@pytest.mark.parametrize("index", range(50))
def test_native_quadric_has_the_kernel_parametrisation(backend, index):
    """OCC's surface built by the backend evaluates to the kernel's point at the same (u, v)."""
    q = _quadrics()[index]
    native = backend.quadric_to_native(q)
    u, v = _params(q, np.random.default_rng(index))
    got = backend.evaluate_surface(native, u, v)
    want = q.point(u, v)
    assert np.abs(got - want).max() <= 1e-12 * (1 + np.abs(want).max())


@pytest.mark.parametrize("index", range(50))
def test_face_quadric_is_recognised(backend, index):
    """A face on OCC's analytic surface is read back as the same quadric with the same frame."""
    q = _quadrics(1)[index]
    native = backend.quadric_to_native(q)
    info = backend.face_info(backend.face_from_surface(native))
    assert info["surface"] == q.kind
    got = info["quadric"]
    assert got.kind == q.kind
    scale = 1 + np.abs(q.frame.origin).max()
    for name in ("origin", "x_dir", "y_dir", "z_dir"):
        assert np.abs(getattr(got.frame, name) - getattr(q.frame, name)).max() <= 1e-12 * scale, name
    for attr in ("radius", "half_angle", "major_radius", "minor_radius"):
        if hasattr(q, attr):
            assert getattr(got, attr) == pytest.approx(getattr(q, attr), rel=1e-14)


@pytest.mark.parametrize("semi_angle, ref_radius", [(0.5, 0.0), (0.5, 2.0), (-0.7, 1.5), (-0.3, 0.0)])
def test_occ_cones_of_any_form_are_recognised(semi_angle, ref_radius):
    """OCC cones with a reference radius and negative semi-angles become apex-form kernel cones."""
    from OCP.Geom import Geom_ConicalSurface
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt

    backend = get_backend("ocp")
    native = Geom_ConicalSurface(gp_Ax3(gp_Pnt(1, 2, 3), gp_Dir(0.3, -0.2, 1)), semi_angle, ref_radius)
    cone = backend.face_info(backend.face_from_surface(native))["quadric"]
    assert cone.kind == "cone" and cone.half_angle == pytest.approx(abs(semi_angle), rel=1e-14)
    rng = np.random.default_rng(0)
    pts = backend.evaluate_surface(native, rng.uniform(0, 6, 40), rng.uniform(-3, 3, 40))
    on_nappe = ((pts - cone.apex) @ cone.axis) >= 0
    assert np.abs(cone.signed_distance(pts[on_nappe])).max() <= 1e-12 * 10


@pytest.mark.parametrize("writer_name, reader_name", [("ocp", "ocp"), ("freecad", "freecad"), ("freecad", "ocp")])
def test_rational_torus_patch_survives_step(writer_name, reader_name, tmp_path):
    """A rational torus patch is written to STEP and comes back rational with the same poles."""
    writer, reader = get_backend(writer_name), get_backend(reader_name)
    torus = Torus((1, 2, 3), (0.2, 0.1, 1), 6.0, 1.5)
    nurbs = torus.to_nurbs((0.2, 2.0), (-1.0, 2.5))
    path = str(tmp_path / "torus.step")
    writer.write_step(writer.face_from_surface(nurbs), path)
    (face,) = reader.faces(reader.read_step(path))
    back = reader.face_info(face)["nurbs"]
    assert back.is_rational
    assert back.degree == nurbs.degree and back.shape == nurbs.shape
    assert np.abs(back.poles - nurbs.poles).max() <= 1e-12 * np.abs(nurbs.poles).max()
    assert np.abs(back.weights - nurbs.weights).max() <= 1e-12 * nurbs.weights.max()
    # and it still lies on OCC's analytic torus
    (a, b), (c, d) = back.domain
    uu, vv = np.meshgrid(np.linspace(a, b, 15), np.linspace(c, d, 15), indexing="ij")
    dist = reader.distance_to_surface(reader.quadric_to_native(torus), back.evaluate(uu, vv).reshape(-1, 3))
    assert dist.max() <= 1e-11
