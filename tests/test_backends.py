"""Both backends: exact conversion of kernel NURBS to OCC geometry and back, faces, STEP round trips."""

from __future__ import annotations

import numpy as np
import pytest

from freecad_blendspline.backends import Backend, get_backend
from tests._random_nurbs import random_curve, random_surface

BACKENDS = ["ocp", "freecad"]


@pytest.fixture(scope="module", params=BACKENDS)
def backend(request):
    return get_backend(request.param)


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


def assert_same_nurbs(got, want, rtol=1e-12, periodic=True):
    assert got.degree == want.degree
    if periodic:
        assert got.periodic == want.periodic
    for name in (("knots_u", "mults_u", "knots_v", "mults_v") if hasattr(want, "knots_u") else ("knots", "mults")):
        g, w = getattr(got, name), getattr(want, name)
        assert g.shape == w.shape, name
        assert _rel(g, w) <= rtol, name
    assert got.poles.shape == want.poles.shape
    assert _rel(got.poles, want.poles) <= rtol
    assert (got.weights is None) == (want.weights is None)
    if want.weights is not None:
        assert _rel(got.weights, want.weights) <= rtol


def test_backends_follow_the_protocol(backend):
    assert isinstance(backend, Backend)
    assert backend.name in BACKENDS


@pytest.mark.parametrize("seed", range(10))
def test_curve_conversion_is_exact(backend, seed):
    curve = random_curve(np.random.default_rng(seed), max_degree=9)
    assert_same_nurbs(backend.curve_from_native(backend.curve_to_native(curve)), curve, rtol=0.0)


@pytest.mark.parametrize("seed", range(10))
def test_surface_conversion_is_exact(backend, seed):
    surf = random_surface(np.random.default_rng(seed), max_degree=9)
    assert_same_nurbs(backend.surface_from_native(backend.surface_to_native(surf)), surf, rtol=0.0)


def test_face_from_surface_is_valid(backend):
    surf = random_surface(np.random.default_rng(11), max_degree=3, periodic=(False, False))
    face = backend.face_from_surface(surf)
    assert backend.is_valid(face)
    info = backend.face_info(face)
    assert info["surface"] == "bspline"
    assert_same_nurbs(info["nurbs"], surf, rtol=0.0)


def _write_read(writer, reader, surfaces, tmp_path, name):
    path = str(tmp_path / f"{name}.step")
    writer.write_step(writer.compound([writer.face_from_surface(s) for s in surfaces]), path)
    faces = reader.faces(reader.read_step(path))
    assert len(faces) == len(surfaces)
    return [reader.face_info(f)["nurbs"] for f in faces]


@pytest.mark.parametrize("writer_name, reader_name", [("ocp", "ocp"), ("freecad", "freecad"),
                                                      ("ocp", "freecad"), ("freecad", "ocp")])
def test_step_round_trip_keeps_nurbs(writer_name, reader_name, tmp_path):
    """Degrees, knots, multiplicities, poles and weights survive STEP (1e-12 relative)."""
    rng = np.random.default_rng(21)
    surfaces = [random_surface(rng, max_degree=7, rational=bool(k % 2), periodic=(False, False)) for k in range(6)]
    writer, reader = get_backend(writer_name), get_backend(reader_name)
    back = _write_read(writer, reader, surfaces, tmp_path, f"{writer_name}_{reader_name}")
    for got, want in zip(back, surfaces):
        assert got is not None
        assert_same_nurbs(got, want)


def test_step_round_trip_of_periodic_surfaces(backend, tmp_path):
    """STEP has no periodic B-spline: a periodic surface comes back clamped, with the same geometry.

    OCC's STEP writer keeps 12 significant digits of every real.  Unrolling the periodic knots moves
    them by up to 5e-13 of their size, which moves points by |S_u| times that: 1e-11 of the pole
    scale bounds it for these surfaces.
    """
    rng = np.random.default_rng(5)
    surfaces = [random_surface(rng, max_degree=4, rational=True, periodic=(True, False)),
                random_surface(rng, max_degree=3, rational=False, periodic=(True, True))]
    back = _write_read(backend, backend, surfaces, tmp_path, "periodic")
    for got, want in zip(back, surfaces):
        (a, b), (c, d) = want.domain
        assert np.allclose(np.array(got.domain), np.array(want.domain), atol=1e-12)
        uu, vv = np.meshgrid(np.linspace(a, b, 23), np.linspace(c, d, 19), indexing="ij")
        scale = np.abs(want.poles).max()
        assert np.abs(got.evaluate(uu, vv) - want.evaluate(uu, vv)).max() <= 1e-11 * scale
        assert got.is_rational == want.is_rational


def test_read_missing_step_is_bad_input(backend, tmp_path):
    with pytest.raises(ValueError, match="no such STEP file"):
        backend.read_step(str(tmp_path / "nothing.step"))


def test_unknown_backend():
    with pytest.raises(ValueError, match="unknown backend"):
        get_backend("acis")
