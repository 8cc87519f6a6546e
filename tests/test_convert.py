"""freecad_blendspline.convert.to_nurbs: an ERBS as a face or edge of each world, valid, with its certificate."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.bfunctions import BetaFunction, ERBFunction
from kernel.erbs import BezierLocalCurve, BezierLocalPatch, ErbsCurve, ErbsSurface


def _surface(bfunction):
    rng = np.random.default_rng(3)
    def bilinear(i, j):  # the unit square at (i, j) with random heights
        xy = np.stack(np.meshgrid([i, i + 1.0], [j, j + 1.0], indexing="ij"), -1)
        return BezierLocalPatch(np.concatenate([xy, rng.uniform(0, 0.5, (2, 2, 1))], axis=-1))

    patches = [[bilinear(i, j) for j in range(2)] for i in range(3)]
    return ErbsSurface([0, 0, 1, 2, 2], [0, 0, 1, 1], patches, bfunction)


def _curve(bfunction):
    rng = np.random.default_rng(4)
    local = [BezierLocalCurve(rng.normal(size=(4, 3))) for _ in range(4)]
    return ErbsCurve([0, 0, 1, 2.5, 3, 3], local, bfunction)


@pytest.mark.parametrize("world", ["ocp", "freecad", "cadquery", "build123d"])
def test_surface_to_face_of_each_world(world):
    from freecad_blendspline.convert import to_nurbs

    erbs = _surface(ERBFunction())
    face, cert = to_nurbs(erbs, 1e-7, world=world)
    assert cert.met and not cert.exact and cert.bound <= 1e-7
    if world == "freecad":
        import Part
        assert isinstance(face, Part.Face) and face.isValid()
        native_value = lambda u, v: np.array(tuple(face.Surface.value(u, v)))  # noqa: E731
    else:
        from OCP.BRep import BRep_Tool
        from OCP.BRepCheck import BRepCheck_Analyzer
        from OCP.gp import gp_Pnt
        occ = face if world == "ocp" else face.wrapped
        if world == "cadquery":
            import cadquery as cq
            assert isinstance(face, cq.Face)
        elif world == "build123d":
            import build123d
            assert isinstance(face, build123d.Face)
        assert BRepCheck_Analyzer(occ).IsValid()
        surf = BRep_Tool.Surface_s(occ)

        def native_value(u, v):
            p = gp_Pnt()
            surf.D0(u, v, p)
            return np.array(p.Coord())
    rng = np.random.default_rng(5)
    (a, b), (c, d) = erbs.domain
    for u, v in zip(rng.uniform(a, b, 20), rng.uniform(c, d, 20)):
        assert np.linalg.norm(native_value(u, v) - erbs.evaluate(u, v)) <= cert.bound + 1e-13


def test_curve_to_edge_is_exact_for_beta():
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.BRepCheck import BRepCheck_Analyzer

    from freecad_blendspline.convert import to_nurbs

    erbs = _curve(BetaFunction(2))
    edge, cert = to_nurbs(erbs, 1e-9, world="ocp")
    assert cert.exact and cert.bound == 0.0 and BRepCheck_Analyzer(edge).IsValid()
    curve = BRepAdaptor_Curve(edge)
    assert (curve.FirstParameter(), curve.LastParameter()) == pytest.approx(erbs.domain, abs=1e-15)
    for t in np.linspace(*erbs.domain, 17):
        assert np.linalg.norm(np.array(curve.Value(float(t)).Coord()) - erbs.evaluate(t)) <= 1e-12


def test_unknown_world():
    from freecad_blendspline.convert import to_nurbs

    with pytest.raises(ValueError, match="unknown world"):
        to_nurbs(_curve(BetaFunction(1)), 1e-6, world="catia")
