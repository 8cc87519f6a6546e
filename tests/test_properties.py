"""Robustness as hypothesis properties (issue 10 item 2): the kernel's rolling-ball blend, the job
runner and the STEP round trip.

1. :func:`kernel.rolling_ball.rolling_ball_blend` on random pairs of natural quadrics in random
   placements (generic, coincident origins, coaxial, parallel and nearly parallel axes, tangent and
   nearly tangent surfaces), radii, ball sides and tolerances, the whole configuration (positions,
   sizes, radius, tolerance, bounds) scaled by s in 1e-3 .. 1e4: either a result whose certificate
   meets the tolerance and whose envelope error, measured here independently, is within twice the
   tolerance (plus 1e-10 s of rounding), or a documented :class:`kernel.errors.BlendSplineError`;
   anything else (another exception, NaN, a call over ``HANG_SECONDS``) fails.  The independent
   measure (JOBS.md ``blend``): OCC evaluates the face (``Geom_BSplineSurface::D1``) on a grid, the
   ball centre is ``c = p + sigma r n`` with ``n = S_u x S_v / |S_u x S_v|`` (sigma = +-1, one choice per
   face, the better one: a NURBS normal's orientation is arbitrary) and the error is
   ``max_k |q_k.signed_distance(c) - ball_side[k] r|`` by the quadrics' exact distances.  Scale
   invariance: a configuration that succeeds at scale 1 and at scale s gives the same blend, poles / s
   within the scale-1 tolerance.
2. :func:`freecad_blendspline.jobs.run_job` and the CLI's ``run`` on valid jobs of every kind (JOBS.md)
   and on mutations of them (wrong types in every field, NaN / infinities / huge / tiny numbers,
   huge integer literals, missing and unknown keys, nested garbage, truncated text, NaN / Infinity
   literals): exit 0 or 2, never 1 nor an exception; exit 2 reports a documented error kind with a
   message and leaves no STEP; exit 0 writes a STEP that reads back with as many faces as the report
   lists (a valid single solid for ``blend_solid``); the job file and the ``blend_solid`` input are
   byte-identical afterwards (SHA-256).
3. STEP round trip of exact blends: the faces written by OCC's STEP writer and read back stay
   rational, with the same degrees, knots and poles and weights to 1e-12 relative (OCC writes 13
   significant digits, E-format, so one value moves by at most 5e-13 of itself).  OCC's reader turns a
   closed clamped circular direction (a full-turn torus: 7 poles, end multiplicities 3) into a periodic
   one (6 poles, the duplicate row dropped): then the surfaces are compared by OCC's evaluation on a
   grid, to 1e-12 of the pole scale.

Every call runs under ``signal.setitimer`` (tests run in the main thread of their xdist worker on
Linux): a hang fails the example instead of blocking the suite.  All tests are derandomized.
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import json
import math
import os
import signal
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, event, example, given, note, settings
from hypothesis import strategies as st

from kernel.errors import ERROR_KINDS, BlendSplineError
from kernel.nurbs import NurbsSurface
from kernel.quadrics import Cone, Cylinder, Plane, Sphere, Torus
from kernel.rolling_ball import RollingBallBlend, rolling_ball_blend

HANG_SECONDS = 60.0
DOCUMENTED = tuple(k for k in ERROR_KINDS if k != "internal")
KINDS = ("plane", "sphere", "cylinder", "cone", "torus")
# no shrinking: an example costs up to seconds and shrinking one takes minutes; failures print the
# example as drawn (and the notes say what the kernel returned)
FAST = (Phase.explicit, Phase.generate)


class Hang(Exception):
    """A call ran longer than its time limit."""


@contextlib.contextmanager
def time_limit(seconds: float = HANG_SECONDS):
    def _raise(signum, frame):
        raise Hang(f"the call ran longer than {seconds} s")

    old = signal.signal(signal.SIGALRM, _raise)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


@pytest.fixture(scope="module")
def ocp():
    from freecad_blendspline.backends import get_backend

    return get_backend("ocp")


# --------------------------------------------------------------------------- configurations


@dataclass(frozen=True)
class Spec:
    """A quadric at unit scale: kind, point (origin / centre / apex), unit axis, shape numbers
    (a: radius, half angle or major radius; b: minor radius)."""

    kind: str
    point: tuple
    axis: tuple
    a: float = 0.0
    b: float = 0.0

    def build(self, s: float):
        p = np.asarray(self.point, float) * s
        return {"plane": lambda: Plane(p, self.axis), "sphere": lambda: Sphere(p, self.a * s, self.axis),
                "cylinder": lambda: Cylinder(p, self.axis, self.a * s),
                "cone": lambda: Cone(p, self.axis, self.a),
                "torus": lambda: Torus(p, self.axis, self.a * s, self.b * s)}[self.kind]()


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _perp(d: np.ndarray, t: float) -> np.ndarray:
    """A unit vector normal to d, turned by angle t about it."""
    e1 = _unit(np.cross(d, [1.0, 0, 0] if abs(d[0]) < 0.9 else [0, 1.0, 0]))
    e2 = np.cross(d, e1)
    return math.cos(t) * e1 + math.sin(t) * e2


SPECIAL_DIRS = [(0, 0, 1), (1, 0, 0), (0, 1, 0), (0, 0, -1), (1, 1, 0), (1, 1, 1), (1e-9, 0, 1)]
directions = st.one_of(st.sampled_from(SPECIAL_DIRS),
                       st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: math.hypot(*v) > 0.1)).map(
    lambda v: tuple(_unit(v)))
angle = st.floats(0.0, 2 * math.pi)


@st.composite
def shape_numbers(draw, kind: str):
    if kind == "sphere":
        return draw(st.floats(0.5, 4.0)), 0.0
    if kind == "cylinder":
        return draw(st.floats(0.3, 3.0)), 0.0
    if kind == "cone":
        return draw(st.floats(0.15, 1.35)), 0.0
    if kind == "torus":
        big = draw(st.floats(2.0, 5.0))
        return big, big * draw(st.floats(0.1, 0.9))
    return 0.0, 0.0


def _tangent_spec(kind: str, p: np.ndarray, n: np.ndarray, t: np.ndarray, a: float, b: float, w: float) -> Spec:
    """A quadric of ``kind`` through p with outward normal n there (t: a unit vector normal to n;
    w: the cone's / torus's free angle).  The cone's point apex + v (sin a C + cos a Z) has outward
    normal cos a C - sin a Z, the torus's c + (R + r cos w) C + r sin w Z has cos w C + sin w Z; C and Z
    are chosen orthonormal so that these equal n."""
    if kind == "plane":
        return Spec("plane", tuple(p), tuple(n))
    if kind == "sphere":
        return Spec("sphere", tuple(p - a * n), tuple(t), a)
    if kind == "cylinder":
        return Spec("cylinder", tuple(p - a * n), tuple(t), a)
    if kind == "cone":
        c, z = math.cos(a) * n + math.sin(a) * t, -math.sin(a) * n + math.cos(a) * t
        v = 1.0 + w  # distance from the apex along the generatrix
        return Spec("cone", tuple(p - v * (math.sin(a) * c + math.cos(a) * z)), tuple(z), a)
    c, z = math.cos(w) * n - math.sin(w) * t, math.sin(w) * n + math.cos(w) * t
    return Spec("torus", tuple(p - (a + b * math.cos(w)) * c - b * math.sin(w) * z), tuple(z), a, b)


PLACEMENTS = ("random", "coincident", "coaxial", "parallel", "nearly parallel", "tangent", "nearly tangent")


@st.composite
def configurations(draw, placements=PLACEMENTS, kinds=KINDS):
    """(spec0, spec1, placement) at unit scale."""
    k0, k1 = draw(st.sampled_from(kinds)), draw(st.sampled_from(kinds))
    how = draw(st.sampled_from(placements))
    p0 = np.array(draw(st.sampled_from([(0.0, 0.0, 0.0), (0.3, -0.2, 0.1)])))
    d0 = np.array(draw(directions))
    s0 = Spec(k0, tuple(p0), tuple(d0), *draw(shape_numbers(k0)))
    a1, b1 = draw(shape_numbers(k1))
    flip = draw(st.sampled_from([1.0, -1.0]))
    if how == "random":
        off = draw(st.tuples(*[st.floats(-2.0, 2.0)] * 3))
        s1 = Spec(k1, tuple(p0 + off), draw(directions), a1, b1)
    elif how == "coincident":
        s1 = Spec(k1, tuple(p0), draw(directions), a1, b1)
    elif how in ("coaxial", "parallel", "nearly parallel"):
        h = draw(st.floats(-3.0, 3.0))
        q = p0 + h * d0
        d1 = flip * d0
        if how != "coaxial":
            q = q + draw(st.floats(0.01, 4.0)) * _perp(d0, draw(angle))
        if how == "nearly parallel":
            d1 = _unit(d1 + 10.0 ** draw(st.floats(-10.0, -4.0)) * _perp(d0, draw(angle)))
        s1 = Spec(k1, tuple(q), tuple(d1), a1, b1)
    else:  # tangent at a point of surface 0, with the same or the opposite outward normal
        q0 = s0.build(1.0)
        u = draw(angle)
        v = {"plane": draw(st.floats(-1.0, 1.0)), "sphere": draw(st.floats(-1.4, 1.4)),
             "cylinder": draw(st.floats(-1.0, 1.0)), "cone": draw(st.floats(0.3, 3.0)),
             "torus": draw(angle)}[k0]
        p, n = q0.point(u, v), flip * q0.normal_at(u, v)
        if how == "nearly tangent":
            p = p + draw(st.sampled_from([1.0, -1.0])) * 10.0 ** draw(st.floats(-9.0, -3.0)) * n
        s1 = _tangent_spec(k1, p, n, _perp(n, draw(angle)), a1, b1, draw(st.floats(0.0, 2 * math.pi)))
    return s0, s1, how


sides = st.tuples(st.sampled_from([1, -1]), st.sampled_from([1, -1]))
radii = st.floats(-2.0, 0.8).map(lambda e: 10.0 ** e)          # at unit scale
tolerances = st.sampled_from([1e-9, 1e-7, 1e-6, 1e-4, 1e-3])   # relative to the scale
scales = st.sampled_from([1e-3, 1e-2, 1.0, 10.0, 1e3, 1e4])


# --------------------------------------------------------------------------- the kernel property


def _independent_envelope_error(ocp, surface: NurbsSurface, quadrics, r: float, ball_side, n: int = 17) -> float:
    """JOBS.md's envelope error of one face, by OCC's evaluation and the quadrics' exact distances."""
    from OCP.gp import gp_Pnt, gp_Vec

    native = ocp.surface_to_native(surface)
    u0, u1, v0, v1 = native.Bounds()
    pts, nrm = [], []
    p, su, sv = gp_Pnt(), gp_Vec(), gp_Vec()
    for u in np.linspace(u0, u1, n):
        for v in np.linspace(v0, v1, n):
            native.D1(float(u), float(v), p, su, sv)
            a, b = np.array(su.Coord()), np.array(sv.Coord())
            c = np.cross(a, b)
            if np.linalg.norm(c) <= 1e-9 * np.linalg.norm(a) * np.linalg.norm(b):
                continue  # a collapsed row (a section shrinking to a point): no normal there
            pts.append(p.Coord())
            nrm.append(c / np.linalg.norm(c))
    assert len(pts) >= n, "the face is degenerate almost everywhere"
    pts, nrm = np.array(pts), np.array(nrm)
    best = math.inf
    for sigma in (1.0, -1.0):
        centres = pts + sigma * r * nrm
        err = max(float(np.max(np.abs(q.signed_distance(centres) - s * r))) for q, s in zip(quadrics, ball_side))
        best = min(best, err)
    return best


def _finite_surface(surface: NurbsSurface) -> bool:
    ok = np.all(np.isfinite(surface.poles)) and np.all(np.isfinite(surface.knots_u)) and np.all(
        np.isfinite(surface.knots_v))
    return bool(ok and (surface.weights is None or (np.all(np.isfinite(surface.weights))
                                                    and np.all(surface.weights > 0))))


def _blend_or_error(ocp, spec0: Spec, spec1: Spec, s: float, r_unit: float, ball_side, tol_rel: float,
                    with_max_radius: bool = False):
    """Run the blend at scale s and check the property; the blend, or None for a documented error."""
    quadrics = (spec0.build(s), spec1.build(s))
    r, tol = r_unit * s, tol_rel * s
    centre = np.asarray(spec0.point) * s
    box = (centre - 12.0 * s, centre + 12.0 * s)
    note(f"scale {s}: {quadrics[0]!r}, {quadrics[1]!r}, r={r!r}, ball_side={ball_side}, tol={tol!r}")
    try:
        with time_limit():
            blend = rolling_ball_blend(quadrics, r, ball_side, bounds=box, tolerance=tol,
                                       with_max_radius=with_max_radius)
    except BlendSplineError as exc:
        assert exc.kind in DOCUMENTED and str(exc), (type(exc).__name__, exc.kind, str(exc))
        if exc.limit is not None:
            assert math.isfinite(exc.limit) and exc.limit >= 0.0, exc.limit
            if exc.kind == "radius_too_large":
                assert exc.limit < r, (exc.limit, r)
        note(f"  -> {type(exc).__name__}: {str(exc)[:200]}")
        event(f"documented error: {exc.kind}")
        return None
    assert isinstance(blend, RollingBallBlend) and blend.faces
    cert = blend.certificate
    note(f"  -> {blend.configuration}, {len(blend.faces)} face(s), certificate {cert.bound:.3g} / "
         f"{cert.measured:.3g} of {tol:.3g}")
    event(f"blend: {blend.configuration}")
    assert math.isfinite(cert.bound) and math.isfinite(cert.measured)
    assert cert.bound <= tol and cert.measured <= tol, cert
    assert blend.radius == pytest.approx(r, rel=1e-15) and tuple(blend.ball_side) == tuple(ball_side)
    if blend.max_radius is not None:
        assert math.isfinite(blend.max_radius) and blend.max_radius >= r * (1.0 - 1e-6), (blend.max_radius, r)
    for face in blend.faces:
        assert _finite_surface(face.surface), "NaN or infinity in a blend face"
        err = _independent_envelope_error(ocp, face.surface, quadrics, r, ball_side)
        assert err <= 2.0 * tol + 1e-10 * s, (face.kind, err, tol)
    return blend


# BUG (issue 10, found by this property): a torus tangent to a plane, ball inside both, radius 10: the
# fitted blend succeeds (certificate 4.2e-6 of 1e-2) but its max_radius is 0.0 (general_max_radius).
@example(config=(Spec("torus", (0.3, -0.2, 0.1), (0.5773502691896258,) * 3, 2.654315848842902, 1.6696452411046165),
                 Spec("plane", (2.4953612036337076, 0.6575963824761275, -0.38016843868145256),
                      (0.19074499160987296, 0.5136398807142722, 0.8365347698186716)), "tangent"),
         s=10.0, r_unit=0.9999999999999994, ball_side=(-1, -1), tol_rel=1e-3, with_max_radius=True)
@settings(derandomize=True, deadline=None, phases=FAST, max_examples=14, suppress_health_check=[HealthCheck.too_slow])
@given(config=configurations(placements=("coincident", "coaxial", "parallel", "nearly parallel", "tangent")), s=scales,
       r_unit=radii, ball_side=sides, tol_rel=tolerances, with_max_radius=st.sampled_from([False, False, True]))
def test_special_placements_meet_their_tolerance_or_raise_a_documented_error(ocp, config, s, r_unit, ball_side,
                                                                            tol_rel, with_max_radius):
    """Coincident origins, coaxial, parallel and nearly parallel axes, tangent surfaces (mostly exact
    blends).  too_slow is suppressed: some of these fall to the fitted case, about a second each."""
    spec0, spec1, how = config
    note(f"placement {how}")
    _blend_or_error(ocp, spec0, spec1, s, r_unit, ball_side, tol_rel, with_max_radius)


@settings(derandomize=True, deadline=None, phases=FAST, max_examples=14, suppress_health_check=[HealthCheck.too_slow])
@given(config=configurations(placements=("random", "nearly tangent")), s=scales, r_unit=radii, ball_side=sides, tol_rel=tolerances,
       with_max_radius=st.sampled_from([False, False, True]))
def test_generic_placements_meet_their_tolerance_or_raise_a_documented_error(ocp, config, s, r_unit, ball_side,
                                                                            tol_rel, with_max_radius):
    """Generic and nearly tangent placements (mostly fitted blends).  too_slow is suppressed: a fitted
    blend, or the radius limit of one, takes seconds, by design."""
    spec0, spec1, how = config
    note(f"placement {how}")
    _blend_or_error(ocp, spec0, spec1, s, r_unit, ball_side, tol_rel, with_max_radius)


def _same_blend(a: RollingBallBlend, b: RollingBallBlend, s: float, tol: float, ocp) -> None:
    """b (at scale s) is a (at scale 1) scaled: poles / s within tol, weights and knots alike."""
    assert a.configuration == b.configuration and len(a.faces) == len(b.faces)
    for fa, fb in zip(a.faces, b.faces):
        sa, sb = fa.surface, fb.surface
        assert fa.exact == fb.exact
        if fa.exact:   # an exact construction is the same NURBS, scaled
            assert sa.degree == sb.degree and sa.shape == sb.shape and sa.periodic == sb.periodic
            assert np.abs(sb.poles / s - sa.poles).max() <= tol
            assert (sa.weights is None) == (sb.weights is None)
            if sa.weights is not None:  # homogeneous: one common factor is free (the conic pipes' scale as s^2)
                assert np.abs(sa.weights / sa.weights.max() - sb.weights / sb.weights.max()).max() <= 1e-9
        # a fitted face may take more spans or a higher degree at another scale (its contact curves must lie
        # within an absolute 1e-9 of the surfaces, issue 5, which is relatively tighter on a larger part):
        # only the geometry is compared for it
        # knots of lengths scale, knots of angles do not: compare points at the same relative parameters
        uu, vv = np.meshgrid(np.linspace(0, 1, 9), np.linspace(0, 1, 9), indexing="ij")

        def grid(surf):
            (x0, x1), (y0, y1) = surf.domain
            return surf.evaluate(x0 + uu * (x1 - x0), y0 + vv * (y1 - y0))

        assert np.abs(grid(sb) / s - grid(sa)).max() <= 2.0 * tol


@settings(derandomize=True, deadline=None, phases=FAST, max_examples=12, suppress_health_check=[HealthCheck.too_slow])
@given(config=configurations(), s=st.sampled_from([1e-3, 1e-2, 10.0, 1e3, 1e4]), r_unit=radii, ball_side=sides,
       tol_rel=st.sampled_from([1e-7, 1e-6, 1e-4]))
# found by hypothesis 6.177 in CI: a fitted plane-torus blend takes degree 11 at scale 1e4 and 7 at scale 1 (the
# absolute 1e-9 contact gap is relatively tighter on the larger part); the geometry agrees
@example(config=(Spec("plane", (0.0, 0.0, 0.0), (0.4588142889765077, -0.5588176686063753, -0.6908055163968487)),
                 Spec("torus", (0.0, 0.0, 0.0), tuple(_unit((0.822869194074618, 0.14906131399008715, 2.220446049250313e-16))),
                      4.190768493028898, 2.5911806239010335), "coincident"),
         s=1e4, r_unit=0.07652284984932878, ball_side=(1, -1), tol_rel=1e-6)
def test_blends_are_scale_invariant(ocp, config, s, r_unit, ball_side, tol_rel):
    """too_slow is suppressed: two fitted blends per example take a few seconds, by design."""
    spec0, spec1, how = config
    note(f"placement {how}")
    one = _blend_or_error(ocp, spec0, spec1, 1.0, r_unit, ball_side, tol_rel)
    if one is None:
        return
    other = _blend_or_error(ocp, spec0, spec1, s, r_unit, ball_side, tol_rel)
    if other is not None:
        _same_blend(one, other, s, tol_rel, ocp)


# --------------------------------------------------------------------------- the job runner

_PLANE_CYL = [{"type": "plane", "origin": [0, 0, 0], "normal": [0, 0, 1]},
              {"type": "cylinder", "origin": [0, 0, 0], "axis": [0, 0, 1], "radius": 3}]
BASE_JOBS = {  # one cheap valid job of every kind of JOBS.md (README examples)
    "nurbs_of_quadric": {"format": "blendspline/1", "job": "nurbs_of_quadric",
                         "surface": {"type": "cylinder", "origin": [0, 0, 0], "axis": [0, 0, 1], "radius": 5},
                         "u_range": [0, 3.141592653589793], "v_range": [0, 10]},
    "erbs_to_nurbs": {"format": "blendspline/1", "job": "erbs_to_nurbs", "tolerance": 1e-8,
                      "erbs": {"kind": "surface", "bfunction": {"kind": "beta", "order": 1},
                               "knots_u": [0, 0, 1, 1], "closed_u": False, "knots_v": [0, 0, 1, 1], "closed_v": False,
                               "local_patches": [[{"kind": "bezier", "poles": [[[0, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 1]]]},
                                                  {"kind": "bezier", "poles": [[[0, 0, 0], [0, 1, 0.5]], [[1, 0, 0], [1, 1, 1]]]}],
                                                 [{"kind": "bezier", "poles": [[[0, 0, 0.5], [0, 1, 0]], [[1, 0, 0], [1, 1, 1]]]},
                                                  {"kind": "bezier", "poles": [[[0, 0, 0], [0, 1, 0]], [[1, 0, 0.5], [1, 1, 1]]]}]]}},
    "blend": {"format": "blendspline/1", "job": "blend", "tolerance": 1e-6, "surfaces": _PLANE_CYL, "radius": 1.0,
              "ball_side": [1, 1], "bounds": {"min": [-50, -50, -50], "max": [50, 50, 50]}, "near": [3, 0, 0]},
    "canal": {"format": "blendspline/1", "job": "canal", "tolerance": 1e-6, "radius": 0.5,
              "spine": {"degree": 2, "knots": [0, 1], "mults": [3, 3], "poles": [[0, 0, 0], [2, 0, 1], [2, 2, 2]],
                        "weights": None, "periodic": False}},
    "corner": {"format": "blendspline/1", "job": "corner", "tolerance": 1e-6,
               "surfaces": [{"type": "plane", "origin": [0, 0, 0], "normal": [-1, 0, 0]},
                            {"type": "plane", "origin": [0, 0, 0], "normal": [0, -1, 0]},
                            {"type": "plane", "origin": [0, 0, 0], "normal": [0, 0, -1]}],
               "ball_side": [-1, -1, -1], "radii": [1, 1, 1], "setback": None, "near": [0, 0, 0]},
    "blend_solid": {"format": "blendspline/1", "job": "blend_solid", "tolerance": 1e-6, "input": "box.step",
                    "edges": [{"near": [5, 0, 0], "radius": 1.0}], "radius": 1.0, "fallback": "none"},
}

_leaf = st.one_of(
    st.none(), st.booleans(), st.sampled_from([0, -1, 1, 2, 3, 10 ** 30, -(10 ** 30), 10 ** 400, -(10 ** 400)]),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0, 1e-300, 1e300]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["", "one", "NaN", "box.step", "job.json", "../", "all", "occ", "plane", "torus", "\x00", "é" * 3]))
garbage = st.recursive(_leaf, lambda kids: st.one_of(st.lists(kids, max_size=4),
                                                     st.dictionaries(st.sampled_from(["type", "radius", "x", "poles"]),
                                                                     kids, max_size=3)), max_leaves=8)


def _paths(obj, prefix=()):
    """Every path (tuple of keys / indices) into a JSON tree, containers included."""
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, prefix + (i,))


@st.composite
def mutated_jobs(draw):
    """(kind, job object or None, job file text, how)."""
    kind = draw(st.sampled_from(sorted(BASE_JOBS)))
    job = copy.deepcopy(BASE_JOBS[kind])
    hows = []
    for _ in range(draw(st.integers(0, 3))):
        paths = [p for p in _paths(job) if p]
        op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "unknown key", "wrap"]))
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = job
        for k in path[:-1]:
            parent = parent[k]
        if op == "replace":
            parent[path[-1]] = draw(garbage)
        elif op == "delete":
            del parent[path[-1]]
        elif op == "wrap":
            parent[path[-1]] = [parent[path[-1]]]
        else:
            target = parent[path[-1]] if isinstance(parent[path[-1]], dict) else job
            target[draw(st.sampled_from(["extra", "Radius", "surfaces_", "\u00e9"]))] = draw(garbage)
        hows.append(f"{op} {path}")
    text = json.dumps(job, allow_nan=True)  # NaN and infinities become the NaN / Infinity literals
    tweak = draw(st.sampled_from(["none", "none", "truncate", "literal"]))
    if tweak == "truncate":
        text = text[: draw(st.integers(0, max(0, len(text) - 1)))]
        job = None
    elif tweak == "literal":
        numbers = [m for m in ("1.0", "1e-06", "0", "3", "5", "10", "50")
                   if f" {m}," in text or f" {m}]" in text or f" {m}}}" in text]
        if numbers:
            m = draw(st.sampled_from(numbers))
            new = draw(st.sampled_from(["NaN", "Infinity", "-Infinity", "1e999", "-1e999", "1" + "0" * 400, "1e-999"]))
            text = text.replace(f" {m}", f" {new}", 1)
            job = None
            hows.append(f"literal {m} -> {new[:12]}")
    return kind, job, text, hows


def _sha(path: str) -> str:
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


@pytest.fixture(scope="module")
def job_folder(tmp_path_factory, ocp):
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.gp import gp_Pnt

    folder = tmp_path_factory.mktemp("jobs")
    ocp.write_step(BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0), 10.0, 8.0, 6.0).Shape(), str(folder / "box.step"))
    return folder


def _check_report(ocp, code: int, report: dict, out: str | None) -> None:
    assert code in (0, 2), f"exit {code}: {report.get('error')}"
    if code == 2:
        err = report["error"] or {}
        assert err.get("kind") in DOCUMENTED and err.get("message"), err
        assert report["ok"] is False
        assert out is None or not os.path.exists(out), "exit 2 left a STEP"
        event(f"exit 2: {err['kind']}")
        return
    event(f"exit 0: {report['job']}")
    assert report["ok"] is True and report["error"] is None
    if out is None:
        return
    shape = ocp.read_step(out)
    if report["job"] == "blend_solid":
        assert ocp.is_valid(shape) and ocp.solid_count(shape) == 1
    elif report["faces"] and "curve" in report["faces"][0]:
        assert len(ocp.edges(shape)) >= len(report["faces"])
    else:
        assert len(ocp.faces(shape)) == len(report["faces"]) > 0


@example(mutation=("blend", None, json.dumps(dict(BASE_JOBS["blend"], radius=10 ** 400)), ["huge integer radius"]),
         via="cli")
@example(mutation=("blend", dict(BASE_JOBS["blend"], radius=10 ** 400), "", ["huge integer radius"]), via="run_job")
@settings(derandomize=True, deadline=None, phases=FAST, max_examples=60,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(mutation=mutated_jobs(), via=st.sampled_from(["cli", "cli", "run_job"]))
def test_job_runner_exits_0_or_2_and_modifies_nothing(ocp, job_folder, mutation, via):
    """function_scoped_fixture is suppressed: the fixtures are module-scoped (read-only backend, a folder
    whose files are checked unchanged); too_slow: a valid blend_solid job takes about a second."""
    from freecad_blendspline.cli import main
    from freecad_blendspline.jobs import JobContext, run_job

    kind, job, text, hows = mutation
    note(f"{kind}: {hows}: {text[:500]}")
    box = str(job_folder / "box.step")
    box_hash = _sha(box)
    if via == "run_job":
        if job is None:
            job = json.loads(text) if text else {}
        before = json.dumps(job, allow_nan=True, sort_keys=True)
        with time_limit():
            code, report = run_job(job, JobContext(ocp, str(job_folder)), None)
        assert json.dumps(job, allow_nan=True, sort_keys=True) == before, "run_job modified the job"
        json.dumps(report, allow_nan=False, default=str)  # the report is valid JSON
        _check_report(ocp, code, report, None)
    else:
        path, out, rep = (str(job_folder / n) for n in ("job.json", "out.step", "report.json"))
        for p in (out, rep):
            if os.path.exists(p):
                os.remove(p)
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
        job_hash = _sha(path)
        with time_limit():
            code = main(["run", path, "--out", out, "--report", rep])
        assert _sha(path) == job_hash, "the job file was modified"
        with open(rep, encoding="utf-8") as fh:
            report = json.load(fh, parse_constant=lambda c: pytest.fail(f"{c} in the report"))
        _check_report(ocp, code, report, out)
    assert _sha(box) == box_hash, "the input STEP was modified"


# --------------------------------------------------------------------------- STEP round trip


def _grid_distance(ocp, a: NurbsSurface, native_b, n: int = 9) -> float:
    """Largest distance between OCC's evaluations of a (kernel NURBS) and b (read back) on a grid of a's
    domain (the read-back surface has the same parametrisation)."""
    na = ocp.surface_to_native(a)
    (u0, u1), (v0, v1) = a.domain
    uu, vv = np.meshgrid(np.linspace(u0, u1, n), np.linspace(v0, v1, n), indexing="ij")
    return float(np.abs(ocp.evaluate_surface(na, uu, vv) - ocp.evaluate_surface(native_b, uu, vv)).max())


@settings(derandomize=True, deadline=None, phases=FAST, max_examples=20,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(config=configurations(placements=("coaxial", "coaxial", "parallel")), s=scales,
       r_unit=st.floats(-2.0, 0.0).map(lambda e: 10.0 ** e), ball_side=sides)
def test_step_round_trip_keeps_exact_blends(ocp, tmp_path_factory, config, s, r_unit, ball_side):
    """function_scoped_fixture is suppressed: tmp_path_factory is session-scoped; a folder per example."""
    spec0, spec1, how = config
    blend = _blend_or_error(ocp, spec0, spec1, s, r_unit, ball_side, 1e-6)
    if blend is None or not blend.exact:
        return
    path = str(tmp_path_factory.mktemp("step") / "blend.step")
    surfaces = [f.surface for f in blend.faces]
    ocp.write_step(ocp.compound([ocp.face_from_surface(srf) for srf in surfaces]), path)
    faces = ocp.faces(ocp.read_step(path))
    assert len(faces) == len(surfaces)
    for want, face in zip(surfaces, faces):
        got = ocp.face_info(face)["nurbs"]
        assert got is not None, "a B-spline face came back as another surface type"
        assert got.is_rational == want.is_rational and got.degree == want.degree
        scale = float(np.abs(want.poles).max())
        if got.shape == want.shape:
            event("round trip: same poles")
            for name in ("knots_u", "knots_v"):
                k0, k1 = getattr(want, name), getattr(got, name)
                assert np.abs(k0 - k1).max() <= 1e-12 * max(1.0, np.abs(k0).max()), name
            assert np.abs(got.poles - want.poles).max() <= 1e-12 * scale
            if want.weights is not None:
                assert np.abs(got.weights - want.weights).max() <= 1e-12 * np.abs(want.weights).max()
        else:  # a closed clamped direction read back periodic (module docstring)
            event("round trip: read back periodic")
            assert any(got.periodic) and not any(want.periodic), (got, want)
            assert _grid_distance(ocp, want, ocp.face_surface(face)) <= 1e-12 * scale
