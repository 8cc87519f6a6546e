"""kernel.quadrics against OCC through OCP (independent reference).

The OCC surfaces are built from the *raw* inputs (point, axis, x direction, handedness) with
``gp_Ax3(P, V)`` / ``gp_Ax3(P, N, Vx)`` (+ ``YReverse`` for left-handed frames), never from our
Frame, so the default X direction and the parametrisation are checked, not assumed.
Reference distances come from ``GeomAPI_ProjectPointOnSurf`` (analytic extrema for these surface
types) and, for the cone nappe whose nearest point may be the apex, ``BRepExtrema_DistShapeShape``
against a face of the trimmed cone.
"""

from __future__ import annotations

import json
import math
import zlib
from typing import NamedTuple

import numpy as np
import pytest


from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeVertex  # noqa: E402
from OCP.BRepExtrema import BRepExtrema_DistShapeShape  # noqa: E402
from OCP.Geom import (  # noqa: E402
    Geom_BSplineSurface,
    Geom_ConicalSurface,
    Geom_CylindricalSurface,
    Geom_OffsetSurface,
    Geom_Plane,
    Geom_RectangularTrimmedSurface,
    Geom_SphericalSurface,
    Geom_ToroidalSurface,
)
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf  # noqa: E402
from OCP.GeomConvert import GeomConvert  # noqa: E402
from OCP.gp import gp_Ax2, gp_Ax3, gp_Dir, gp_Pnt, gp_Vec  # noqa: E402
from OCP.TColgp import TColgp_Array2OfPnt  # noqa: E402
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal, TColStd_Array2OfReal  # noqa: E402

from kernel.nurbs import NurbsSurface  # noqa: E402
from kernel.quadrics import (  # noqa: E402
    MAX_ARC,
    TWO_PI,
    CircleArc,
    Cone,
    Cylinder,
    Frame,
    Plane,
    Sphere,
    Torus,
    circle_arc_nurbs,
    default_x_direction,
    quadric_from_dict,
)

HALF_PI = 0.5 * math.pi


# ----------------------------------------------------------------------------- OCC helpers


def _xyz(p) -> np.ndarray:
    return np.array([p.X(), p.Y(), p.Z()])


def _pnt(p) -> gp_Pnt:
    return gp_Pnt(*map(float, p))


def _gp_branch(v) -> int:
    """Which of the six cases of gp_Ax3(P, V)'s X rule applies (an independent transcription)."""
    a, b, c = (abs(float(t)) for t in np.asarray(v) / np.linalg.norm(v))
    if b <= a and b <= c:
        return 0 if a > c else 1
    if a <= b and a <= c:
        return 2 if b > c else 3
    return 4 if a > b else 5


# ----------------------------------------------------------------------------- cases

# every branch of the gp_Ax2/gp_Ax3 default-X rule, (0,0,-1) and a tie
AXES = [(0, 0, 1), (0, 0, -1), (3, 0.5, 1), (0.1, -2, 1), (0.2, 1, 2), (-2, 1, 0.3), (1, 3, -0.5),
        (1, 1, 1)]
KINDS = ["plane", "sphere", "cylinder", "cone", "torus"]


class Case(NamedTuple):
    kind: str
    point: tuple
    axis: tuple | None
    params: tuple
    x_dir: tuple | None
    direct: bool

    @property
    def size(self) -> float:
        """Characteristic length of the surface for relative tolerances."""
        if self.kind in ("sphere", "cylinder"):
            return self.params[0]
        if self.kind == "torus":
            return self.params[0] + self.params[1]
        return 5.0  # plane and cone: the patches used below are about that big

    def ours(self):
        kw = {"x_dir": self.x_dir, "direct": self.direct}
        if self.kind == "plane":
            return Plane(self.point, self.axis, **kw)
        if self.kind == "sphere":
            if self.axis is None:
                return Sphere(self.point, self.params[0], **kw)
            return Sphere(self.point, self.params[0], self.axis, **kw)
        if self.kind == "cylinder":
            return Cylinder(self.point, self.axis, self.params[0], **kw)
        if self.kind == "cone":
            return Cone(self.point, self.axis, self.params[0], **kw)
        return Torus(self.point, self.axis, self.params[0], self.params[1], **kw)

    def ax3(self) -> gp_Ax3:
        axis = (0.0, 0.0, 1.0) if self.axis is None else self.axis
        if self.x_dir is None:
            ax = gp_Ax3(_pnt(self.point), gp_Dir(*map(float, axis)))
        else:
            ax = gp_Ax3(_pnt(self.point), gp_Dir(*map(float, axis)), gp_Dir(*map(float, self.x_dir)))
        if not self.direct:
            ax.YReverse()
        return ax

    def occ(self):
        ax = self.ax3()
        if self.kind == "plane":
            return Geom_Plane(ax)
        if self.kind == "sphere":
            return Geom_SphericalSurface(ax, self.params[0])
        if self.kind == "cylinder":
            return Geom_CylindricalSurface(ax, self.params[0])
        if self.kind == "cone":
            return Geom_ConicalSurface(ax, self.params[0], 0.0)
        return Geom_ToroidalSurface(ax, self.params[0], self.params[1])

    @property
    def hand(self) -> float:
        """+1 if OCC's natural normal D1U x D1V is outward, -1 for left-handed frames."""
        return 1.0 if self.direct else -1.0


def _make_cases() -> list[Case]:
    rng = np.random.default_rng(20240611)
    cases = []
    for k, kind in enumerate(KINDS):
        for j in range(len(AXES)):
            axis = tuple(float(t) * rng.uniform(0.3, 3.0) for t in AXES[(j + k) % len(AXES)])
            point = tuple(rng.normal(0.0, 10.0, 3).tolist())
            x_dir = tuple(rng.normal(size=3).tolist()) if j in (5, 7) else None
            direct = j not in (6, 7)
            if kind == "plane":
                params = ()
            elif kind in ("sphere", "cylinder"):
                params = (float(rng.uniform(0.5, 5.0)),)
            elif kind == "cone":
                params = (float(rng.uniform(0.15, 1.4)),)
            else:
                big = float(rng.uniform(2.0, 6.0))
                params = (big, float(rng.uniform(0.15, 0.9)) * big)
            if kind == "sphere" and j == 0:
                axis = None
            cases.append(Case(kind, point, axis, params, x_dir, direct))
    return cases


CASES = _make_cases()
IDS = [f"{c.kind}{i % len(AXES)}{'' if c.direct else '-left'}{'-x' if c.x_dir else ''}"
       for i, c in enumerate(CASES)]


def _seed(*parts) -> int:
    """A deterministic seed (str hashes are salted per process)."""
    return zlib.crc32(repr(parts).encode())


def _ranges(case: Case, which: str, rng) -> tuple[tuple[float, float], tuple[float, float]]:
    """Parameter ranges: 'full' (whole circles) or 'partial' (random sub-ranges)."""
    kind = case.kind
    if which == "full":
        if kind == "plane":
            return (-4.0, 3.0), (-2.0, 5.0)
        v = {"sphere": (-HALF_PI, HALF_PI), "cylinder": (-2.0, 3.0), "cone": (0.0, 4.0),
             "torus": (0.0, TWO_PI)}[kind]
        return (0.0, TWO_PI), v
    u0 = float(rng.uniform(-7.0, 7.0))
    u = (u0, u0 + float(rng.uniform(0.3, 6.0)))
    if kind == "plane":
        v0 = float(rng.uniform(-5, 5))
        return u, (v0, v0 + float(rng.uniform(0.5, 5.0)))
    if kind == "sphere":
        a, b = np.sort(rng.uniform(-HALF_PI, HALF_PI, 2))
        return u, ((float(a), float(max(b, a + 0.2))) if b < HALF_PI - 0.2 else (-HALF_PI, float(b)))
    if kind == "cylinder":
        v0 = float(rng.uniform(-3, 3))
        return u, (v0, v0 + float(rng.uniform(0.5, 5.0)))
    if kind == "cone":
        v0 = float(rng.uniform(0.1, 2.0))
        return u, (v0, v0 + float(rng.uniform(0.5, 3.0)))
    v0 = float(rng.uniform(-7.0, 7.0))
    return u, (v0, v0 + float(rng.uniform(0.3, 6.2)))


def _implicit_residual(case: Case, g, pts: np.ndarray) -> np.ndarray:
    """Distance-like residual of points to the OCC surface from its implicit equation, using only
    OCC's own placement and radii (cone: residual to the nappe, negative heights count)."""
    pos = g.Position()
    loc, z = _xyz(pos.Location()), _xyz(pos.Direction())
    q = pts - loc
    h = q @ z
    rho = np.linalg.norm(q - h[..., None] * z, axis=-1)
    if case.kind == "plane":
        return np.abs(h)
    if case.kind == "sphere":
        return np.abs(np.linalg.norm(q, axis=-1) - g.Radius())
    if case.kind == "cylinder":
        return np.abs(rho - g.Radius())
    if case.kind == "cone":
        a = g.SemiAngle()
        return np.abs(rho * math.cos(a) - h * math.sin(a)) + np.maximum(-h, 0.0)
    return np.abs(np.hypot(rho - g.MajorRadius(), h) - g.MinorRadius())


def _project(g, p):
    """(distance, foot, (u, v)) of GeomAPI_ProjectPointOnSurf, or None if it finds nothing."""
    pr = GeomAPI_ProjectPointOnSurf(_pnt(p), g)
    if pr.NbPoints() == 0:
        return None
    return pr.LowerDistance(), _xyz(pr.NearestPoint()), pr.LowerDistanceParameters()


def _occ_normal(g, u, v) -> np.ndarray:
    p, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    g.D1(u, v, p, du, dv)
    n = np.cross(_xyz(du), _xyz(dv))
    return n / np.linalg.norm(n)


def _unwrap_near(angle: float, ref: float) -> float:
    """angle + 2 pi k closest to ref."""
    return angle + TWO_PI * round((ref - angle) / TWO_PI)


def _to_occ_bspline(s: NurbsSurface) -> Geom_BSplineSurface:
    nu, nv = s.shape
    poles = TColgp_Array2OfPnt(1, nu, 1, nv)
    for i in range(nu):
        for j in range(nv):
            poles.SetValue(i + 1, j + 1, _pnt(s.poles[i, j]))

    def arr(values, cls):
        a = cls(1, len(values))
        for i, x in enumerate(values):
            a.SetValue(i + 1, x.item())
        return a

    ku, kv = arr(s.knots_u, TColStd_Array1OfReal), arr(s.knots_v, TColStd_Array1OfReal)
    mu, mv = arr(s.mults_u, TColStd_Array1OfInteger), arr(s.mults_v, TColStd_Array1OfInteger)
    if s.weights is None:
        return Geom_BSplineSurface(poles, ku, kv, mu, mv, s.degree[0], s.degree[1], *s.periodic)
    w = TColStd_Array2OfReal(1, nu, 1, nv)
    for i in range(nu):
        for j in range(nv):
            w.SetValue(i + 1, j + 1, float(s.weights[i, j]))
    return Geom_BSplineSurface(poles, w, ku, kv, mu, mv, s.degree[0], s.degree[1], *s.periodic)


# worst measured deviations, printed by test_zz_report (run pytest -s to see them)
WORST: dict[str, float] = {}
POLES: dict[str, tuple] = {}


def _record(key: str, value: float) -> None:
    WORST[key] = max(WORST.get(key, 0.0), float(value))


# ----------------------------------------------------------------------------- frames


def test_default_x_direction_matches_gp_ax3_and_gp_ax2():
    rng = np.random.default_rng(7)
    dirs = [np.array(a, dtype=float) for a in AXES] + [np.array(v) for v in
                                                       [(1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0),
                                                        (1, 1, 0), (0, 1, -1), (1, 0, 1), (-1, 1, 1)]]
    dirs += list(rng.normal(size=(300, 3)) * rng.uniform(0.01, 100.0, (300, 1)))
    assert {_gp_branch(v) for v in dirs} == set(range(6))
    worst = 0.0
    for v in dirs:
        ours = Frame((1.0, -2.0, 3.0), v)
        for ax in (gp_Ax3(gp_Pnt(1, -2, 3), gp_Dir(*v)), gp_Ax2(gp_Pnt(1, -2, 3), gp_Dir(*v))):
            for mine, theirs in ((ours.x_dir, ax.XDirection()), (ours.y_dir, ax.YDirection()),
                                 (ours.z_dir, ax.Direction())):
                worst = max(worst, np.abs(mine - _xyz(theirs)).max())
        assert np.array_equal(default_x_direction(v), ours.x_dir)
        assert ours.direct
    _record("frame default x vs gp_Ax3/gp_Ax2", worst)
    assert worst <= 4e-16


def test_frame_explicit_x_and_left_handed_match_gp_ax3():
    rng = np.random.default_rng(8)
    worst = 0.0
    for _ in range(100):
        o, n, vx = rng.normal(size=(3, 3))
        for direct in (True, False):
            ours = Frame(o, n, vx, direct=direct)
            ax = gp_Ax3(_pnt(o), gp_Dir(*n), gp_Dir(*vx))
            if not direct:
                ax.YReverse()
            assert ax.Direct() == ours.direct == direct
            for mine, theirs in ((ours.x_dir, ax.XDirection()), (ours.y_dir, ax.YDirection()),
                                 (ours.z_dir, ax.Direction())):
                worst = max(worst, np.abs(mine - _xyz(theirs)).max())
            np.testing.assert_allclose(ours.matrix @ ours.matrix.T, np.eye(3), atol=1e-15)
            adopted = Frame.from_axes(o, ours.x_dir, ours.y_dir, ours.z_dir)
            assert adopted == ours and adopted.direct == direct
            p = rng.normal(size=(4, 3))
            np.testing.assert_allclose(ours.to_world(ours.to_local(p)), p, atol=1e-14)
    _record("frame explicit x / left-handed vs gp_Ax3", worst)
    assert worst <= 4e-16


# ----------------------------------------------------------------------------- parametrisation


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_parametrisation_matches_occ_d0_d1_d2(case):
    q, g = case.ours(), case.occ()
    rng = np.random.default_rng(_seed(case))
    (u0, u1), (v0, v1) = _ranges(case, "full", rng)
    u = rng.uniform(-8.0, 8.0, 12) if case.kind != "plane" else rng.uniform(u0, u1, 12)
    v = rng.uniform(v0, v1, 12)
    d = q.derivatives(u, v, 2)
    assert d.shape == (3, 3, 12, 3)
    np.testing.assert_array_equal(q.point(u, v), d[0, 0])
    worst = 0.0
    for i in range(12):
        p, vs = gp_Pnt(), [gp_Vec() for _ in range(5)]
        g.D2(float(u[i]), float(v[i]), p, *vs)
        ref = {(0, 0): p, (1, 0): vs[0], (0, 1): vs[1], (2, 0): vs[2], (0, 2): vs[3], (1, 1): vs[4]}
        for (k, l), r in ref.items():
            worst = max(worst, np.abs(d[k, l, i] - _xyz(r)).max() / case.size)
        if case.kind != "cone" or v[i] > 1e-6:
            n_ref = case.hand * _occ_normal(g, float(u[i]), float(v[i]))
            worst = max(worst, np.abs(q.normal_at(u[i], v[i]) - n_ref).max())
    _record(f"D0/D1/D2/normal vs OCC ({case.kind})", worst)
    assert worst <= 1e-13


# ----------------------------------------------------------------------------- exact NURBS


def _nurbs_case(case: Case, which: str):
    q, g = case.ours(), case.occ()
    rng = np.random.default_rng(_seed(case, which))
    ur, vr = _ranges(case, which, rng)
    return q, g, ur, vr, q.to_nurbs(ur, vr)


@pytest.mark.parametrize("which", ["full", "partial"])
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_nurbs_is_exact_and_covers_the_range(case, which):
    q, g, (u0, u1), (v0, v1), s = _nurbs_case(case, which)
    size = case.size
    assert s.domain == ((u0, u1), (v0, v1))
    circular_v = case.kind in ("sphere", "torus")
    assert s.degree == ((1, 1) if case.kind == "plane" else (2, 2 if circular_v else 1))
    if case.kind == "plane":
        assert s.weights is None
    else:
        assert s.weights is not None and np.all(s.weights > 0)
        for knots, circ in ((s.knots_u, True), (s.knots_v, circular_v)):
            if circ:  # arcs of at most 120 degrees, as few as possible
                assert np.all(np.diff(knots) <= MAX_ARC * (1 + 1e-12))
                assert len(knots) - 1 == math.ceil((knots[-1] - knots[0]) / MAX_ARC - 1e-9)

    # (1) at every knot pair the NURBS is OCC's analytic point at those parameters
    ku, kv = np.meshgrid(s.knots_u, s.knots_v, indexing="ij")
    ours = s(ku, kv)
    ref = np.array([[_xyz(g.Value(float(a), float(b))) for a, b in zip(ra, rb)] for ra, rb in zip(ku, kv)])
    err_knots = np.abs(ours - ref).max() / size
    _record("NURBS at knots vs OCC Value", err_knots)
    assert err_knots <= 1e-12

    # (2) dense samples (between knots too) lie on OCC's surface (implicit equation)
    su = np.union1d(np.linspace(u0, u1, 25), s.knots_u)
    sv = np.union1d(np.linspace(v0, v1, 25), s.knots_v)
    uu, vv = np.meshgrid(su, sv, indexing="ij")
    pts = s(uu, vv)
    err_on = _implicit_residual(case, g, pts).max() / size
    _record("NURBS samples off the OCC surface (implicit)", err_on)
    assert err_on <= 1e-12

    # (3) OCC's projection of a coarser grid: distance 0, parameters inside the range, boundary rows
    #     on the range ends, monotone along rows and columns, equal to ours at the knots
    cu = np.union1d(np.linspace(u0, u1, 9), s.knots_u)
    cv = np.union1d(np.linspace(v0, v1, 7), s.knots_v)
    U = np.full((cu.size, cv.size), np.nan)
    V = np.full((cu.size, cv.size), np.nan)
    worst_d = 0.0
    for i, a in enumerate(cu):
        for j, b in enumerate(cv):
            p = s(a, b)
            res = _project(g, p)
            if res is None:  # OCC finds no orthogonal projection at the cone apex / sphere poles
                assert case.kind in ("cone", "sphere")
                continue
            dist, _, (pu, pv) = res
            if case.kind == "cone" and b < 1e-9:
                continue  # the apex row: OCC's double cone may pick any u there
            worst_d = max(worst_d, dist / size)
            on_axis = case.kind in ("sphere", "cone") and np.hypot(*(q.frame.to_local(p)[:2])) < 1e-7 * size
            if case.kind != "plane":
                pu = _unwrap_near(pu, a)
            if case.kind == "torus":
                pv = _unwrap_near(pv, b)
            if not on_axis:
                U[i, j] = pu
            V[i, j] = pv
    _record("NURBS samples: OCC projection distance", worst_d)
    assert worst_d <= 1e-12
    eps = 1e-9
    assert np.nanmin(U) >= u0 - eps and np.nanmax(U) <= u1 + eps
    assert np.nanmin(V) >= v0 - eps and np.nanmax(V) <= v1 + eps
    _close(U[0], u0, eps)
    _close(U[-1], u1, eps)
    _close(V[:, 0], v0, eps)
    _close(V[:, -1], v1, eps)
    with np.errstate(invalid="ignore"):
        assert not np.any(np.diff(U, axis=0) <= 0), "u must increase along the rows"
        assert not np.any(np.diff(V, axis=1) <= 0), "v must increase along the columns"
    iu = np.isin(cu, s.knots_u)
    iv = np.isin(cv, s.knots_v)
    _close(U[np.ix_(iu, iv)], np.broadcast_to(cu[iu][:, None], (iu.sum(), iv.sum())), eps)
    _close(V[np.ix_(iu, iv)], np.broadcast_to(cv[iv][None, :], (iu.sum(), iv.sum())), eps)
    assert np.count_nonzero(~np.isnan(U)) > U.size // 2 and np.count_nonzero(~np.isnan(V)) > V.size // 2
    if case.kind in ("plane", "cylinder", "cone"):  # straight directions are affine in the parameter
        _close(V, np.broadcast_to(cv, V.shape), eps)


def _close(actual, desired, atol):
    """assert_allclose over the entries that are not NaN."""
    actual = np.asarray(actual)
    desired = np.broadcast_to(desired, actual.shape)
    keep = ~np.isnan(actual)
    np.testing.assert_allclose(actual[keep], desired[keep], atol=atol, rtol=0)


@pytest.mark.parametrize("which", ["full", "partial", "periodic"])
@pytest.mark.parametrize("case", CASES[::3], ids=IDS[::3])
def test_nurbs_agrees_with_occ_bspline_and_geomconvert(case, which):
    """Our NURBS data as an OCC Geom_BSplineSurface evaluates like kernel.nurbs; GeomConvert's own
    exact conversion of the trimmed OCC surface is the same surface."""
    q, g, (u0, u1), (v0, v1), s = _nurbs_case(case, "partial" if which == "partial" else "full")
    if which == "periodic":
        if case.kind == "plane":
            with pytest.raises(ValueError, match="periodic"):
                q.to_nurbs((u0, u1), (v0, v1), periodic=True)
            return
        s = q.to_nurbs((u0, u1), (v0, v1), periodic=True)
        assert s.periodic == (True, case.kind == "torus")
        clamped = q.to_nurbs((u0, u1), (v0, v1))
        uu, vv = np.meshgrid(np.linspace(u0, u1, 15), np.linspace(v0, v1, 11), indexing="ij")
        np.testing.assert_allclose(s(uu, vv), clamped(uu, vv), atol=1e-13 * case.size)
    size = case.size
    b = _to_occ_bspline(s)
    assert b.IsUPeriodic() == s.periodic[0] and b.IsVPeriodic() == s.periodic[1]
    rng = np.random.default_rng(3)
    uu, vv = rng.uniform(u0, u1, 40), rng.uniform(v0, v1, 40)
    ours = s(uu, vv)
    theirs = np.array([_xyz(b.Value(float(a), float(c))) for a, c in zip(uu, vv)])
    err = np.abs(ours - theirs).max() / size
    _record("kernel.nurbs vs OCC Geom_BSplineSurface of our data", err)
    assert err <= 1e-13

    conv = GeomConvert.SurfaceToBSplineSurface_s(Geom_RectangularTrimmedSurface(g, u0, u1, v0, v1))
    spans = tuple(round(math.degrees(hi - lo)) if circ else None
                  for lo, hi, circ in ((u0, u1, case.kind != "plane"), (v0, v1, case.kind in ("sphere", "torus"))))
    POLES[f"{case.kind}-{which} {spans}"] = ((conv.NbUPoles(), conv.NbVPoles()), s.shape)
    if which == "partial":  # with 150-degree arcs our span counts are OCCT's: trunc(1.2 range / pi) + 1
        s150 = q.to_nurbs((u0, u1), (v0, v1), max_arc=5 * math.pi / 6)
        expected = []
        for lo, hi, circ in ((u0, u1, case.kind != "plane"), (v0, v1, case.kind in ("sphere", "torus"))):
            expected.append(2 * (math.trunc(1.2 * (hi - lo) / math.pi) + 1) + 1 if circ else 2)
        assert s150.shape == tuple(expected) == (conv.NbUPoles(), conv.NbVPoles())
    worst = 0.0
    for p in ours[:15]:
        pr = GeomAPI_ProjectPointOnSurf(_pnt(p), conv)
        assert pr.NbPoints() > 0
        worst = max(worst, pr.LowerDistance() / size)
    (cu0, cu1, cv0, cv1) = conv.Bounds()
    cpts = np.array([_xyz(conv.Value(float(a), float(c)))
                     for a, c in zip(rng.uniform(cu0, cu1, 40), rng.uniform(cv0, cv1, 40))])
    worst = max(worst, np.abs(q.signed_distance(cpts)).max() / size)
    _record("ours vs GeomConvert.SurfaceToBSplineSurface (both ways)", worst)
    assert worst <= 1e-11


def test_cone_from_occ_reference_radius_and_negative_angle():
    rng = np.random.default_rng(21)
    worst = 0.0
    for _ in range(20):
        o, n, vx = rng.normal(size=(3, 3))
        a = float(rng.uniform(0.1, 1.4)) * rng.choice([-1.0, 1.0])
        r0 = float(rng.uniform(0.0, 3.0))
        direct = bool(rng.integers(2))
        ax = gp_Ax3(_pnt(o), gp_Dir(*n), gp_Dir(*vx))
        if not direct:
            ax.YReverse()
        g = Geom_ConicalSurface(ax, a, r0)
        frame = Frame.from_axes(_xyz(ax.Location()), _xyz(ax.XDirection()), _xyz(ax.YDirection()),
                                _xyz(ax.Direction()))
        cone, (k, c) = Cone.from_occ(frame, a, r0)
        assert cone.half_angle == abs(a) and cone.frame.direct == (direct == (a > 0))
        np.testing.assert_allclose(cone.apex, _xyz(g.Apex()), atol=1e-14 * (1 + np.abs(o).max()))
        u = rng.uniform(-7, 7, 10)
        v = (rng.uniform(0, 5, 10) - c) / k  # OCC parameters on our nappe
        ours = cone.point(u, k * v + c)
        ref = np.array([_xyz(g.Value(float(x), float(y))) for x, y in zip(u, v)])
        worst = max(worst, np.abs(ours - ref).max())
        # outward normals agree with OCC's natural normal up to the frame's handedness
        n_occ = np.array([_occ_normal(g, float(x), float(y)) for x, y in zip(u, v)])
        assert np.all(np.abs(np.sum(cone.normal_at(u, k * v + c) * n_occ, axis=1)) > 1 - 1e-12)
    _record("Cone.from_occ vs Geom_ConicalSurface with RefRadius / negative angle", worst)
    assert worst <= 1e-13
    with pytest.raises(ValueError, match="ref_radius"):
        Cone.from_occ(Frame(), 0.3, -1.0)
    with pytest.raises(ValueError, match="semi_angle"):
        Cone.from_occ(Frame(), 0.0)


def test_sphere_and_cone_caps_collapse_exactly():
    sph = Sphere((1, 2, 3), 2.0, (0, 1, 1)).to_nurbs()
    assert sph.shape == (7, 5)
    np.testing.assert_array_equal(sph.poles[:, 0], np.broadcast_to(sph.poles[0, 0], (7, 3)))
    np.testing.assert_array_equal(sph.poles[:, -1], np.broadcast_to(sph.poles[0, -1], (7, 3)))
    cone = Cone((1, 2, 3), (0, 0, -1), 0.5).to_nurbs(None, (0.0, 2.0))
    np.testing.assert_array_equal(cone.poles[:, 0], np.full((7, 3), (1.0, 2.0, 3.0)))
    # a full turn is closed exactly at the seam
    tor = Torus((0, 0, 0), (1, 2, 3), 3, 1).to_nurbs()
    np.testing.assert_array_equal(tor.poles[0], tor.poles[-1])
    np.testing.assert_array_equal(tor.poles[:, 0], tor.poles[:, -1])
    assert Torus((0, 0, 0), (1, 2, 3), 3, 1).to_nurbs(periodic=True).shape == (6, 6)


# ----------------------------------------------------------------------------- circle arcs


def test_circle_arc_nurbs():
    rng = np.random.default_rng(11)
    spans = list(rng.uniform(1e-3, TWO_PI, 30)) + [TWO_PI, MAX_ARC, 2 * MAX_ARC, math.pi, 1e-6]
    for span in spans:
        t0 = float(rng.uniform(-10, 10))
        arc = circle_arc_nurbs(t0, t0 + span)
        assert isinstance(arc, CircleArc)
        n = len(arc.knots) - 1
        assert n == max(1, math.ceil(span / MAX_ARC - 1e-9))
        assert arc.knots[0] == t0 and arc.knots[-1] == t0 + span
        assert arc.poles.shape == (2 * n + 1, 2) and np.all(arc.weights > 0)
        assert arc.mults.tolist() == [3] + [2] * (n - 1) + [3]
        np.testing.assert_allclose(arc.homogeneous[:, :2] / arc.homogeneous[:, 2:], arc.poles)
        c = arc.curve()
        np.testing.assert_allclose(c(arc.knots), np.stack([np.cos(arc.knots), np.sin(arc.knots)], -1),
                                   atol=2e-16)
        t = np.linspace(t0, t0 + span, 301)
        p = c(t)
        np.testing.assert_allclose(np.linalg.norm(p, axis=1), 1.0, atol=4e-16)
        ang = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
        ang += TWO_PI * round((t0 - ang[0]) / TWO_PI)
        assert np.all(np.diff(ang) > 0) and abs(ang[0] - t0) < 1e-12 and abs(ang[-1] - (t0 + span)) < 1e-9
    per = circle_arc_nurbs(0.5, 0.5 + TWO_PI, periodic=True)
    assert per.periodic and per.poles.shape == (6, 2) and per.mults.tolist() == [2, 2, 2, 2]
    t = np.linspace(0.5, 0.5 + TWO_PI, 50)
    np.testing.assert_allclose(per.curve()(t), circle_arc_nurbs(0.5, 0.5 + TWO_PI).curve()(t), atol=1e-15)
    assert len(circle_arc_nurbs(0, 3, max_arc=math.pi / 2).knots) == 3
    for bad, field in [((1.0, 1.0), "increasing"), ((0.0, 7.0), "2\\*pi"), ((0.0, math.nan), "theta1")]:
        with pytest.raises(ValueError, match=field):
            circle_arc_nurbs(*bad)
    with pytest.raises(ValueError, match="max_arc"):
        circle_arc_nurbs(0, 1, max_arc=4.0)
    with pytest.raises(ValueError, match="full circle"):
        circle_arc_nurbs(0, 1).as_periodic()


# ----------------------------------------------------------------------------- distances


def _query_points(case: Case, q, rng) -> np.ndarray:
    """Random points around the surface, near it, and on it."""
    size = case.size
    o = np.asarray(case.point, dtype=float)
    far = o + rng.uniform(-2.0, 2.0, (30, 3)) * size
    (u0, u1), (v0, v1) = _ranges(case, "full", rng)
    u, v = rng.uniform(u0, u1, 20), rng.uniform(v0, v1, 20)
    lim = {"sphere": 0.5 * size, "cylinder": 0.5 * size}.get(case.kind, size)
    if case.kind == "torus":
        lim = 0.5 * case.params[1]
    near = q.point(u, v) + rng.uniform(-lim, lim, (20, 1)) * q.normal_at(u, v)
    return np.concatenate([far, near, q.point(u[:5], v[:5])])


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_signed_distance_closest_point_and_normal_vs_occ(case):
    q, g = case.ours(), case.occ()
    rng = np.random.default_rng(_seed(case, "sd"))
    pts = _query_points(case, q, rng)
    sd = q.signed_distance(pts)
    foot, uv = q.closest_point(pts)
    nrm = q.normal(pts)
    size = case.size
    assert sd.shape == (len(pts),) and foot.shape == pts.shape and uv.shape == (len(pts), 2)
    np.testing.assert_allclose(q.point(uv[:, 0], uv[:, 1]), foot, atol=1e-13 * size + 1e-14 * np.abs(foot).max())
    np.testing.assert_allclose(np.linalg.norm(pts - foot, axis=1), np.abs(sd), atol=1e-13 * size)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-15)
    if case.kind != "plane":
        assert np.all((uv[:, 0] >= 0) & (uv[:, 0] < TWO_PI))
    worst = {"distance": 0.0, "foot": 0.0, "params": 0.0, "normal": 0.0}
    face = None
    if case.kind == "cone":
        vmax = 10.0 * (np.linalg.norm(pts - q.apex, axis=1).max())
        face = BRepBuilderAPI_MakeFace(g, 0.0, TWO_PI, 0.0, vmax, 1e-7).Face()
    for i, p in enumerate(pts):
        if face is not None:
            ext = BRepExtrema_DistShapeShape(BRepBuilderAPI_MakeVertex(_pnt(p)).Vertex(), face)
            dist, ofoot = ext.Value(), _xyz(ext.PointOnShape2(1))
            pu = pv = None
        else:
            res = _project(g, p)
            assert res is not None
            dist, ofoot, (pu, pv) = res
        worst["distance"] = max(worst["distance"], abs(abs(sd[i]) - dist) / size)
        if abs(sd[i]) > 1e-9 * size:
            # sign: outward = OCC's natural normal (times the frame's handedness); behind the apex +
            local = q.frame.to_local(p)
            behind = case.kind == "cone" and (np.hypot(*local[:2]) * math.sin(case.params[0])
                                              + local[2] * math.cos(case.params[0])) < 0
            if behind:
                assert sd[i] > 0
            else:
                ouv = (pu, pv) if pu is not None else _project(g, ofoot)[2]
                side = np.dot(p - ofoot, case.hand * _occ_normal(g, *ouv))
                assert np.sign(side) == np.sign(sd[i]), (i, p, sd[i], side)
        # the foot and the parameters are well-conditioned away from the medial loci
        local = q.frame.to_local(p)
        rho = np.hypot(local[0], local[1])
        if case.kind == "sphere":
            medial = np.linalg.norm(local) < 0.05 * size
        elif case.kind == "cylinder":
            medial = rho < 0.05 * size
        elif case.kind == "torus":
            medial = np.hypot(rho - case.params[0], local[2]) < 0.05 * case.params[1] or rho < 0.05 * size
        else:
            medial = False
        if medial:
            continue
        worst["foot"] = max(worst["foot"], np.abs(foot[i] - ofoot).max() / size)
        if pu is not None:
            du = abs(_unwrap_near(pu, uv[i, 0]) - uv[i, 0]) if case.kind != "plane" else abs(pu - uv[i, 0])
            dv = abs(_unwrap_near(pv, uv[i, 1]) - uv[i, 1]) if case.kind == "torus" else abs(pv - uv[i, 1])
            near_pole = case.kind == "sphere" and abs(abs(uv[i, 1]) - HALF_PI) < 1e-6
            worst["params"] = max(worst["params"], dv, 0.0 if near_pole else du)
            if not near_pole:
                worst["normal"] = max(worst["normal"], np.abs(nrm[i] - case.hand * _occ_normal(g, pu, pv)).max())
        elif uv[i, 1] > 1e-9:  # cone, foot on the smooth part
            worst["normal"] = max(worst["normal"],
                                  np.abs(nrm[i] - case.hand * _occ_normal(g, uv[i, 0], uv[i, 1])).max())
    for k, val in worst.items():
        _record(f"signed distance / closest point vs OCC: {k}", val)
    assert worst["distance"] <= 1e-12
    assert worst["foot"] <= 1e-10
    assert worst["params"] <= 1e-9
    assert worst["normal"] <= 1e-10


def test_normal_is_gradient_of_signed_distance():
    rng = np.random.default_rng(5)
    h = 1e-6
    for case in CASES[::4]:
        q = case.ours()
        pts = _query_points(case, q, rng)[:40]
        grad = np.stack([(q.signed_distance(pts + h * e) - q.signed_distance(pts - h * e)) / (2 * h)
                         for e in np.eye(3)], axis=-1)
        np.testing.assert_allclose(grad, q.normal(pts), atol=2e-5 * max(1.0, 1 / case.size))


def test_degenerate_query_points():
    sph = Sphere((1, 2, 3), 2.0)
    foot, uv = sph.closest_point([(1, 2, 3), (1, 2, 7), (1, 2, -1)])
    np.testing.assert_allclose(sph.signed_distance([(1, 2, 3), (1, 2, 7)]), [-2.0, 2.0])
    np.testing.assert_allclose(foot, [(3, 2, 3), (1, 2, 5), (1, 2, 1)])
    np.testing.assert_allclose(uv, [(0, 0), (0, HALF_PI), (0, -HALF_PI)])
    cyl = Cylinder((0, 0, 0), (0, 0, 2), 1.5)
    np.testing.assert_allclose(cyl.closest_point([(0, 0, 4)])[1], [(0, 4)])
    np.testing.assert_allclose(cyl.signed_distance([(0, 0, 4)]), [-1.5])
    tor = Torus((0, 0, 0), (0, 0, 1), 3.0, 1.0)
    np.testing.assert_allclose(tor.signed_distance([(0, 0, 0), (3, 0, 0), (0, 0, 4)]), [2.0, -1.0, 4.0])
    np.testing.assert_allclose(tor.closest_point([(3, 0, 0)])[0], [(4, 0, 0)])
    # cone: the apex is the closest point from behind (distance positive), also on the axis
    cone = Cone((0, 0, 0), (0, 0, 1), math.pi / 6)
    pts = np.array([(0, 0, -2.0), (0.1, 0, -1.0), (0, 0, 0), (0, 0, 2.0), (2.0, 0, 0)])
    sd = cone.signed_distance(pts)
    np.testing.assert_allclose(sd, [2.0, math.hypot(0.1, 1.0), 0.0, -2.0 * math.sin(math.pi / 6),
                                    2.0 * math.cos(math.pi / 6)], atol=1e-15)
    foot, uv = cone.closest_point(pts)
    np.testing.assert_allclose(foot[:3], 0.0, atol=0)
    np.testing.assert_allclose(uv[:3, 1], 0.0, atol=0)
    np.testing.assert_allclose(cone.normal(pts[:2]), pts[:2] / np.linalg.norm(pts[:2], axis=1)[:, None])
    assert np.all(np.isfinite(cone.normal(pts)))
    # shapes: any leading shape
    grid = np.zeros((2, 3, 4, 3)) + (0.3, 0.2, 1.0)
    assert cone.signed_distance(grid).shape == (2, 3, 4)
    assert cone.closest_point(grid)[1].shape == (2, 3, 4, 2)
    assert Plane((0, 0, 0), (0, 0, 1)).normal(grid).shape == grid.shape


# ----------------------------------------------------------------------------- offsets


@pytest.mark.parametrize("case", CASES[::2], ids=IDS[::2])
def test_offset_matches_geom_offset_surface(case):
    q, g = case.ours(), case.occ()
    rng = np.random.default_rng(13)
    size = case.size
    if case.kind in ("sphere", "cylinder"):
        ds = (-0.9 * size, 0.37 * size, 2.0 * size)
    elif case.kind == "torus":
        big, small = case.params
        ds = (-0.9 * small, 0.3 * (big - small), 0.95 * (big - small))
    else:
        ds = (-2.0, 0.37, 3.0)
    for d in ds:
        off = q.offset(d)
        assert type(off) is type(q) and off.frame.direct == q.frame.direct
        np.testing.assert_allclose(off.frame.x_dir, q.frame.x_dir)
        oc = Geom_OffsetSurface(g, case.hand * d)
        (u0, u1), (v0, v1) = _ranges(case, "full", rng)
        u, v = rng.uniform(u0, u1, 10), rng.uniform(max(v0, 0.2) if case.kind == "cone" else v0, v1, 10)
        v_new = v + d / math.tan(case.params[0]) if case.kind == "cone" else v
        ref = np.array([_xyz(oc.Value(float(a), float(b))) for a, b in zip(u, v)])
        err = np.abs(off.point(u, v_new) - ref).max() / size
        _record("offset vs Geom_OffsetSurface", err)
        assert err <= 1e-12
        # points near the surface: the signed distance drops by d
        pts = _query_points(case, q, rng)
        sd = q.signed_distance(pts)
        if case.kind == "cone":  # feet on the smooth part of both nappes
            t = q.closest_point(pts)[1][:, 1]
            keep = (t > 0) & (t + d / math.tan(case.params[0]) > 0)
            pts, sd = pts[keep], sd[keep]
        elif case.kind in ("sphere", "cylinder", "torus"):
            keep = sd > -(q.radius if case.kind != "torus" else q.minor_radius) - d
            pts, sd = pts[keep], sd[keep]
        np.testing.assert_allclose(off.signed_distance(pts), sd - d, atol=1e-12 * size)


def test_offset_limits_name_the_limit():
    with pytest.raises(ValueError, match=r"offset -3.0 would make the radius -0.5 <= 0; .*-2.5"):
        Sphere((0, 0, 0), 2.5).offset(-3)
    with pytest.raises(ValueError, match=r"greater than -1.0"):
        Cylinder((0, 0, 0), (0, 0, 1), 1.0).offset(-1.0)
    with pytest.raises(ValueError, match=r"minor radius .*greater than -1.0"):
        Torus((0, 0, 0), (0, 0, 1), 3.0, 1.0).offset(-1.5)
    with pytest.raises(ValueError, match=r"major radius 3.0 .*smaller than 2.0"):
        Torus((0, 0, 0), (0, 0, 1), 3.0, 1.0).offset(2.0)
    with pytest.raises(ValueError, match="offset"):
        Plane((0, 0, 0), (0, 0, 1)).offset(math.nan)
    cone = Cone((1, 2, 3), (0, 0, 2), 0.5).offset(1.0)
    np.testing.assert_allclose(cone.apex, (1, 2, 3 - 1 / math.sin(0.5)))
    np.testing.assert_allclose(Plane((1, 2, 3), (0, 0, 2)).offset(-1.5).origin, (1, 2, 1.5))


# ----------------------------------------------------------------------------- JSON and validation


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_json_round_trip(case):
    q = case.ours()
    d = q.to_dict()
    assert d["type"] == case.kind
    back = quadric_from_dict(json.loads(json.dumps(d)))
    assert type(back) is type(q)
    np.testing.assert_allclose(back.frame.matrix, q.frame.matrix, atol=1e-15)
    np.testing.assert_allclose(back.frame.origin, q.frame.origin)
    assert back.frame.direct == q.frame.direct
    assert back._scalars() == q._scalars()
    assert ("x_dir" in d) == (case.x_dir is not None)
    assert ("direct" in d) == (not case.direct)
    expected = {"plane": {"origin", "normal"}, "sphere": {"center", "radius"},
                "cylinder": {"origin", "axis", "radius"}, "cone": {"apex", "axis", "half_angle"},
                "torus": {"center", "axis", "major_radius", "minor_radius"}}[case.kind]
    assert expected <= set(d)


def test_jobs_md_examples():
    q = quadric_from_dict({"type": "cone", "apex": [0, 0, 0], "axis": [0, 0, 3], "half_angle": 0.5})
    assert isinstance(q, Cone) and q.half_angle == 0.5
    np.testing.assert_allclose(q.axis, (0, 0, 1))
    s = quadric_from_dict({"type": "sphere", "center": [1, 2, 3], "radius": 4})
    np.testing.assert_allclose(s.normal([(1, 2, 10)]), [(0, 0, 1)])
    assert s == Sphere((1, 2, 3), 4.0) and hash(s) == hash(Sphere((1, 2, 3), 4.0))
    assert s != Sphere((1, 2, 3), 4.5)
    p = quadric_from_dict({"type": "plane", "origin": [0, 0, 1], "normal": [0, 0, -2]})
    assert p.signed_distance([(0, 0, 0)]) == pytest.approx(1.0)
    assert "Cylinder(origin=" in repr(Cylinder((0, 0, 0), (0, 0, 1), 1.0))


BAD = [
    (lambda: Cylinder((0, 0, 0), (0, 0, 0), 1.0), "axis must not be a zero vector"),
    (lambda: Cylinder((0, 0, 0), (0, 0, 1), -1.0), "radius must be positive"),
    (lambda: Cylinder((0, 0, 0), (0, 0, 1), math.nan), "radius must be finite"),
    (lambda: Cylinder((0, 0, math.inf), (0, 0, 1), 1.0), "origin must be finite"),
    (lambda: Sphere((math.nan, 0, 0), 1.0), "center must be finite"),
    (lambda: Sphere((0, 0, 0), 0.0), "radius must be positive"),
    (lambda: Sphere((0, 0), 1.0), "center must be three numbers"),
    (lambda: Plane((0, 0, 0), (0, 0, 1), x_dir=(0, 0, 2)), "x_dir .* parallel"),
    (lambda: Plane((0, 0, 0), (math.nan, 0, 1)), "normal must be finite"),
    (lambda: Cone((0, 0, 0), (0, 0, 1), 0.0), r"half_angle must be in \(0, pi/2\)"),
    (lambda: Cone((0, 0, 0), (0, 0, 1), HALF_PI), r"half_angle must be in \(0, pi/2\)"),
    (lambda: Cone((0, 0, 0), (0, 0, 1), -0.3), "half_angle"),
    (lambda: Cone(("a", 0, 0), (0, 0, 1), 0.3), "apex"),
    (lambda: Torus((0, 0, 0), (0, 0, 1), 1.0, 1.0), "minor_radius must be smaller than major_radius"),
    (lambda: Torus((0, 0, 0), (0, 0, 1), 1.0, 0.0), "minor_radius must be positive"),
    (lambda: Torus((0, 0, 0), (0, 0, 1), True, 0.5), "major_radius must be a number"),
    (lambda: Frame.from_axes((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 0, 1)), "x_dir and y_dir must be orthogonal"),
    (lambda: Frame((0, 0, 0), (0, 0, 1), direct=1), "direct"),
    (lambda: Plane((0, 0, 0), (0, 0, 1)).to_nurbs(None, (0, 1)), "u_range"),
    (lambda: Plane((0, 0, 0), (0, 0, 1)).to_nurbs((0, math.inf), (0, 1)), r"u_range\[1\] must be finite"),
    (lambda: Cylinder((0, 0, 0), (0, 0, 1), 1.0).to_nurbs((0, 1)), "v_range is required"),
    (lambda: Cylinder((0, 0, 0), (0, 0, 1), 1.0).to_nurbs((1, 0), (0, 1)), "u_range must be increasing"),
    (lambda: Cylinder((0, 0, 0), (0, 0, 1), 1.0).to_nurbs((0, 7), (0, 1)), "u_range spans"),
    (lambda: Cylinder((0, 0, 0), (0, 0, 1), 1.0).to_nurbs((0, 1), (0, 1), periodic=True), "periodic"),
    (lambda: Sphere((0, 0, 0), 1.0).to_nurbs((0, 1), (-2, 1)), r"v_range must lie in \[-pi/2, pi/2\]"),
    (lambda: Cone((0, 0, 0), (0, 0, 1), 0.3).to_nurbs((0, 1), (-1, 1)), r"v_range must lie in \[0, inf\)"),
    (lambda: Torus((0, 0, 0), (0, 0, 1), 2.0, 1.0).to_nurbs((0, 1), (0, 6.5)), "v_range spans"),
    (lambda: Sphere((0, 0, 0), 1.0).derivatives(0, 0, -1), "order"),
    (lambda: Sphere((0, 0, 0), 1.0).signed_distance([1, 2]), "points"),
    (lambda: quadric_from_dict([1, 2]), "JSON object"),
    (lambda: quadric_from_dict({"origin": [0, 0, 0]}), "'type'"),
    (lambda: quadric_from_dict({"type": "blob"}), "type must be one of"),
    (lambda: quadric_from_dict({"type": "cylinder", "origin": [0, 0, 0], "axis": [0, 0, 1]}),
     "cylinder misses the field.* radius"),
    (lambda: quadric_from_dict({"type": "sphere", "center": [0, 0, 0], "radius": "1"}),
     "sphere: radius must be a number"),
    (lambda: quadric_from_dict({"type": "sphere", "center": [0, 0, 0], "radius": 1, "radus": 2}),
     "unknown field.* radus"),
    (lambda: quadric_from_dict({"type": "torus", "center": [0, 0, 0], "axis": [0, 0, 1], "major_radius": 2,
                                "minor_radius": 3}), "torus: minor_radius must be smaller"),
    (lambda: quadric_from_dict({"type": "cone", "apex": [0, 0, 0], "axis": [0, 0, 0], "half_angle": 0.3}),
     "cone: axis must not be a zero vector"),
    (lambda: quadric_from_dict({"type": "plane", "origin": [0, 0, 0], "normal": [0, 0, 1], "direct": "no"}),
     "plane.direct must be true or false"),
]


@pytest.mark.parametrize("make, message", BAD, ids=[m for _, m in BAD])
def test_bad_input_raises_value_error_naming_the_field(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_value_types_are_immutable():
    c = Cylinder((0, 0, 0), (0, 0, 1), 1.0)
    with pytest.raises(AttributeError):
        c.radius = 2.0
    with pytest.raises(AttributeError):
        c.frame.origin = np.zeros(3)
    with pytest.raises(ValueError):
        c.frame.origin[0] = 1.0
    f = Frame((0, 0, 0), (0, 0, 1))
    assert Cylinder.from_frame(f, 1.0) == Cylinder((0, 0, 0), (0, 0, 1), 1.0)
    assert Torus.from_frame(f, 2.0, 1.0).center is f.origin
    assert Cone.from_frame(f, 0.3).apex is f.origin
    assert Plane.from_frame(f).normal_dir is f.z_dir
    assert Sphere.from_frame(f, 1.0).radius == 1.0


def test_zz_report(request, capsys):
    """Print the worst measured deviations and the pole counts (only with pytest -s)."""
    if request.config.getoption("capture") != "no":
        return
    with capsys.disabled():
        print()
        for k in sorted(WORST):
            print(f"  worst {k}: {WORST[k]:.2e}")
        for k in sorted(POLES):
            print(f"  poles {k}: GeomConvert {POLES[k][0]}, ours {POLES[k][1]}")
