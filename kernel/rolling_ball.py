"""Rolling-ball blends of constant radius between two natural quadrics.

The ball of radius R touches both surfaces; its centre lies at signed distance ``ball_side[k] * R``
from surface k (positive on the outward side, JOBS.md ``blend``), i.e. on the intersection of the
two offset surfaces (the *spine*).  The blend is the envelope of the balls between the two contact
points, each cross-section an arc of a great circle of the ball (canal_digest.md F.3).

Classification (canal_digest.md F.3), tried in this order:

* **common axis of revolution**: both surfaces are surfaces of revolution about one line L (a plane
  normal to L, a sphere centred on L, a cylinder, cone or torus with axis L; two spheres: the line
  through their centres; plane and sphere: the normal through the centre).  In a meridian half-plane
  both meridians are lines or circles, so are their offsets; each intersection point (rho, h) with
  rho > 0 is a spine circle and the blend is the **exact torus** of major radius rho and minor radius
  R about L.  This covers plane-sphere, sphere-sphere, sphere with a coaxial cylinder or cone, cone
  and coaxial cylinder, plane-cylinder/cone/torus with the axis normal to the plane, and every other
  coaxial pair, including those where OCC approximates (anchors.md 1.6).
* **common direction of extrusion**: two planes, a plane and a cylinder whose axis is parallel to it,
  two cylinders with parallel axes.  In a cross-section the offsets are lines and circles; each
  intersection point is a spine line and the blend is the **exact cylinder** of radius R.
* **conic spine**: an oblique plane with a cylinder or cone (the spine is the conic plane n offset),
  and cylinders/cones whose axes meet at a point o and whose offsets touch one sphere about o
  (equal-offset cylinders with intersecting axes, a cone tangent to a cylinder's sphere, ...): then
  the offsets meet in two plane conics (F.3).  The blend is the **exact rational pipe** of the F.2(b)
  arcs between the contact curves, which are rational in the conic's parameter (when its degree
  would exceed OCC's 25, e.g. two cones, the general case below is used instead).
* **nodal quartic**: offsets (spheres, cylinders, cones) that touch at one point: the spine is the
  exact rational quartic with a node there (:mod:`kernel.nodal_spine`), two lobes, each an exact pipe.
* otherwise the **general case**: the spine is traced numerically and the blend fitted with a
  certificate (:mod:`kernel.offset_intersection`, :mod:`kernel.blend_fit`).

The cross-section arc is the shorter arc between the two contact points (the side facing the edge
the blend replaces: its angle is pi minus the dihedral angle of the surfaces there).  Contact points
are the feet of the ball centre on the two surfaces (``Quadric.closest_point``), verified to lie at
distance R.  ``bounds`` clips the spine: ball centres outside the box are dropped, the cut ends are
characteristic arcs (JOBS.md).

The largest feasible radius (:func:`max_radius`) is found by bisection on the feasibility of the
same construction: the offsets meet in the bounds, the contact points lie on the surfaces, the arc is
shorter than a half turn, and the torus does not self-intersect (R < rho, the pipe condition
r < 1/curvature of the spine circle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .certify import Certificate
from .errors import BadInputError, NoContactError, RadiusTooLargeError, ToleranceUnreachableError, UnsupportedError
from .nurbs import NurbsCurve, NurbsSurface
from .quadrics import Cone, Cylinder, Frame, Plane, Quadric, Sphere, Torus

__all__ = ["BlendFace", "RollingBallBlend", "rolling_ball_blend", "classify", "max_radius",
           "iso_curve", "DEFAULT_TOLERANCE"]

DEFAULT_TOLERANCE = 1e-6
_ANGLE_EPS = 1e-12          # parallel / perpendicular test on unit vectors (|cross| or |dot|)
_REL_EPS = 1e-10            # on-axis and on-surface tests, relative to the model scale
_MIN_ARC = 1e-9             # radians: a shorter section means the surfaces are tangent there
_MAX_ARC = math.pi - 1e-9   # a half turn or more: the ball touches at opposite points


# --------------------------------------------------------------------------- value types


@dataclass(frozen=True)
class BlendFace:
    """One face of a blend.

    ``surface`` is the NURBS; ``across`` the parameter direction of the cross-section arcs ("u" or
    "v"): its start boundary touches quadric 0, its end boundary quadric 1.  ``analytic`` is the exact
    surface it is a patch of (a :class:`Torus` or :class:`Cylinder`) with ``analytic_range`` its
    ((u0, u1), (v0, v1)) in that surface's OCC parametrisation, or None for a fitted surface.
    ``spine`` (the ball centres) and ``contacts`` (on quadric 0 and 1) are 3D NURBS curves in the
    along-spine parameter of ``surface``; ``pcurves`` the contacts in each quadric's (u, v) in the
    same parameter (:func:`kernel.pcurves.pcurve_on_quadric`), ``pcurve_deviation`` their measured
    3D deviation from the contacts.
    """

    surface: NurbsSurface
    kind: str
    exact: bool
    across: str
    spine: NurbsCurve
    contacts: tuple[NurbsCurve, NurbsCurve]
    analytic: Quadric | None = None
    analytic_range: tuple[tuple[float, float], tuple[float, float]] | None = None
    closed: bool = False
    pcurves: tuple[NurbsCurve, NurbsCurve] | None = None
    pcurve_deviation: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.across not in ("u", "v"):
            raise ValueError(f"across must be 'u' or 'v', got {self.across!r}")


@dataclass(frozen=True)
class RollingBallBlend:
    """The blend: its faces, the certificate, the configuration found and the radius limit."""

    faces: tuple[BlendFace, ...]
    certificate: Certificate
    configuration: str
    radius: float
    ball_side: tuple[int, int]
    max_radius: float | None = None
    details: dict = field(default_factory=dict)

    @property
    def exact(self) -> bool:
        return all(f.exact for f in self.faces)


# --------------------------------------------------------------------------- 2D primitives


@dataclass(frozen=True)
class _Line2:
    """Line p + t e with unit normal n (the offset direction of the surface's outward side)."""
    p: np.ndarray
    e: np.ndarray
    n: np.ndarray

    def offset(self, d: float) -> "_Line2":
        return _Line2(self.p + d * self.n, self.e, self.n)


@dataclass(frozen=True)
class _Circle2:
    """Circle of centre c and radius r; the outward side is away from the centre."""
    c: np.ndarray
    r: float

    def offset(self, d: float) -> "_Circle2 | None":
        r = self.r + d
        return _Circle2(self.c, r) if r > 0.0 else None


def _intersect(a: Any, b: Any, scale: float) -> list[np.ndarray]:
    """Intersection points of two 2D lines/circles (tangent contacts counted once)."""
    if isinstance(a, _Circle2) and isinstance(b, _Line2):
        a, b = b, a
    if isinstance(a, _Line2) and isinstance(b, _Line2):
        det = a.e[0] * (-b.e[1]) - a.e[1] * (-b.e[0])
        if abs(det) <= _ANGLE_EPS:
            return []
        rhs = b.p - a.p
        t = (rhs[0] * (-b.e[1]) - rhs[1] * (-b.e[0])) / det
        return [a.p + t * a.e]
    if isinstance(a, _Line2):  # line-circle
        q = a.p - b.c
        t0 = -float(q @ a.e)
        foot = a.p + t0 * a.e
        dist2 = float((foot - b.c) @ (foot - b.c))
        disc = b.r * b.r - dist2
        if disc < -(_REL_EPS * scale) ** 2:
            return []
        if disc <= (_REL_EPS * scale) ** 2:
            return [foot]
        s = math.sqrt(disc)
        return [foot - s * a.e, foot + s * a.e]
    # circle-circle
    d_vec = b.c - a.c
    d = float(np.hypot(*d_vec))
    if d <= _REL_EPS * scale:
        return []
    x = (d * d + a.r * a.r - b.r * b.r) / (2.0 * d)
    h2 = a.r * a.r - x * x
    if h2 < -(_REL_EPS * scale) ** 2:
        return []
    ex = d_vec / d
    ey = np.array([-ex[1], ex[0]])
    base = a.c + x * ex
    if h2 <= (_REL_EPS * scale) ** 2:
        return [base]
    h = math.sqrt(h2)
    return [base - h * ey, base + h * ey]


# --------------------------------------------------------------------------- classification


def _scale(q: Quadric) -> float:
    """A length typical of the surface (for relative tests)."""
    f = q.frame
    size = float(np.linalg.norm(f.origin))
    for name in ("radius", "major_radius", "minor_radius"):
        if hasattr(q, name):
            size = max(size, getattr(q, name))
    return max(size, 1.0)


def _axis_of(q: Quadric) -> tuple[str, np.ndarray | None, np.ndarray | None]:
    """('line', point, dir) for cylinder/cone/torus, ('point', centre, None) for a sphere,
    ('dir', None, normal) for a plane."""
    if isinstance(q, (Cylinder, Cone, Torus)):
        return "line", q.frame.origin, q.frame.z_dir
    if isinstance(q, Sphere):
        return "point", q.frame.origin, None
    return "dir", None, q.frame.z_dir


def _on_line(point: np.ndarray, origin: np.ndarray, direction: np.ndarray, tol: float) -> bool:
    r = point - origin
    return float(np.linalg.norm(r - (r @ direction) * direction)) <= tol


def _parallel(a: np.ndarray, b: np.ndarray) -> bool:
    return float(np.linalg.norm(np.cross(a, b))) <= _ANGLE_EPS * 1e3


def common_axis(q0: Quadric, q1: Quadric) -> tuple[np.ndarray, np.ndarray] | None:
    """A line (point, unit direction) about which both surfaces are surfaces of revolution, or None."""
    tol = _REL_EPS * max(_scale(q0), _scale(q1))
    k0, p0, d0 = _axis_of(q0)
    k1, p1, d1 = _axis_of(q1)
    if k0 != "line" and k1 == "line":
        (k0, p0, d0), (k1, p1, d1) = (k1, p1, d1), (k0, p0, d0)
    if k0 == "line":
        if k1 == "line":
            ok = _parallel(d0, d1) and _on_line(p1, p0, d0, tol)
        elif k1 == "point":
            ok = _on_line(p1, p0, d0, tol)
        else:
            ok = _parallel(d0, d1)
        return (p0, d0) if ok else None
    if k0 == "point" and k1 == "point":
        d = p1 - p0
        n = float(np.linalg.norm(d))
        return (p0, d / n) if n > tol else (p0, np.array([0.0, 0.0, 1.0]))
    if k0 == "point" and k1 == "dir":
        return p0, d1
    if k0 == "dir" and k1 == "point":
        return p1, d0
    return None


def common_direction(q0: Quadric, q1: Quadric) -> np.ndarray | None:
    """A direction along which both surfaces are extrusions (planes and cylinders), or None."""
    if not all(isinstance(q, (Plane, Cylinder)) for q in (q0, q1)):
        return None
    planes = [q for q in (q0, q1) if isinstance(q, Plane)]
    cyls = [q for q in (q0, q1) if isinstance(q, Cylinder)]
    if len(planes) == 2:
        c = np.cross(planes[0].frame.z_dir, planes[1].frame.z_dir)
        n = float(np.linalg.norm(c))
        if n <= _ANGLE_EPS * 1e3:  # parallel planes: any direction in them
            return Frame((0, 0, 0), planes[0].frame.z_dir).x_dir
        return c / n
    if len(cyls) == 2:
        return cyls[0].frame.z_dir if _parallel(cyls[0].frame.z_dir, cyls[1].frame.z_dir) else None
    d = cyls[0].frame.z_dir
    return d if abs(float(d @ planes[0].frame.z_dir)) <= _ANGLE_EPS * 1e3 else None


def classify(q0: Quadric, q1: Quadric, radius: float | None = None, ball_side: Sequence[int] = (1, 1)) -> str:
    """'revolution', 'extrusion', 'conic' or 'general' (see the module docstring).  Cylinders and
    cones with intersecting axes are 'conic' only when their offsets touch one sphere about that point
    (equal-offset cylinders, or a cone tangent to the cylinder's sphere...), which depends on ``radius``
    and ``ball_side`` (without a radius they are 'general')."""
    if common_axis(q0, q1) is not None:
        return "revolution"
    if common_direction(q0, q1) is not None:
        return "extrusion"
    kinds = {type(q0), type(q1)}
    if Plane in kinds and (Cylinder in kinds or Cone in kinds):
        return "conic"
    if kinds <= {Cylinder, Cone} and radius is not None and _common_sphere_planes((q0, q1), radius, ball_side):
        return "conic"
    if kinds <= {Sphere, Cylinder, Cone} and radius is not None:
        from .nodal_spine import offset_node

        if offset_node((q0, q1), radius, ball_side) is not None:
            return "nodal"
    return "general"


def _meridian(q: Quadric, o: np.ndarray, z: np.ndarray) -> Any:
    """The meridian of a surface of revolution about (o, z) in the half-plane (rho, h)."""
    if isinstance(q, Plane):
        s = float(np.sign(q.frame.z_dir @ z))
        return _Line2(np.array([0.0, float((q.frame.origin - o) @ z)]), np.array([1.0, 0.0]),
                      np.array([0.0, s]))
    if isinstance(q, Sphere):
        return _Circle2(np.array([0.0, float((q.frame.origin - o) @ z)]), q.radius)
    if isinstance(q, Cylinder):
        return _Line2(np.array([q.radius, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 0.0]))
    if isinstance(q, Cone):
        s = float(np.sign(q.frame.z_dir @ z))
        phi = q.half_angle
        return _Line2(np.array([0.0, float((q.frame.origin - o) @ z)]),
                      np.array([math.sin(phi), s * math.cos(phi)]),
                      np.array([math.cos(phi), -s * math.sin(phi)]))
    if isinstance(q, Torus):
        return _Circle2(np.array([q.major_radius, float((q.frame.origin - o) @ z)]), q.minor_radius)
    raise UnsupportedError(f"not a natural quadric: {type(q).__name__}")


def _section(q: Quadric, o: np.ndarray, e1: np.ndarray, e2: np.ndarray) -> Any:
    """The cross-section of an extrusion (plane or cylinder) in the plane (o; e1, e2)."""
    if isinstance(q, Plane):
        n = np.array([q.frame.z_dir @ e1, q.frame.z_dir @ e2])
        n = n / np.hypot(*n)
        r = q.frame.origin - o
        return _Line2(np.array([r @ e1, r @ e2]), np.array([-n[1], n[0]]), n)
    r = q.frame.origin - o
    return _Circle2(np.array([r @ e1, r @ e2]), q.radius)


# --------------------------------------------------------------------------- bounds


def _check_bounds(bounds: Any) -> tuple[np.ndarray, np.ndarray] | None:
    if bounds is None:
        return None
    try:
        lo, hi = (np.asarray(b, dtype=float).reshape(3) for b in bounds)
    except (TypeError, ValueError):
        raise BadInputError(f"bounds must be (min, max) with three numbers each, got {bounds!r}") from None
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))) or not np.all(lo < hi):
        raise BadInputError(f"bounds must be finite with min < max in every coordinate, got {lo.tolist()}, "
                            f"{hi.tolist()}")
    return lo, hi


def _trig_intervals(constraints: Sequence[tuple[float, float, float]], inside: Any) -> list[tuple[float, float]]:
    """Intervals [a, b] of theta (b - a <= 2 pi) where every ``A cos + B sin + C <= 0``.

    The boundary angles are the exact roots ``phase +- acos(-C / amp)`` of each constraint; the
    arcs between consecutive roots are kept when ``inside(midpoint)`` holds.
    """
    roots = []
    for a, b, c in constraints:
        amp = math.hypot(a, b)
        if amp <= 1e-15 * abs(c):  # a constant constraint (to rounding): no boundary angle
            continue
        phase = math.atan2(b, a)
        s = -c / amp
        if -1.0 < s < 1.0:
            acs = math.acos(s)
            roots += [(phase + acs) % (2 * math.pi), (phase - acs) % (2 * math.pi)]
    if not roots:
        return [(0.0, 2.0 * math.pi)] if inside(0.0) else []
    roots = sorted(set(roots))
    arcs = []
    for k, a in enumerate(roots):
        b = roots[k + 1] if k + 1 < len(roots) else roots[0] + 2 * math.pi
        if b - a > 1e-12 and inside(0.5 * (a + b)):
            arcs.append([a, b])
    # merge arcs that meet (a root where the curve only touches a face)
    merged: list[list[float]] = []
    for arc in arcs:
        if merged and abs(arc[0] - merged[-1][1]) <= 1e-12:
            merged[-1][1] = arc[1]
        else:
            merged.append(arc)
    if len(merged) > 1 and abs(merged[-1][1] - (merged[0][0] + 2 * math.pi)) <= 1e-12:
        merged[0] = [merged[-1][0], merged[0][1] + 2 * math.pi]
        merged.pop()
    if len(merged) == 1 and merged[0][1] - merged[0][0] >= 2 * math.pi - 1e-12:
        return [(0.0, 2.0 * math.pi)]
    return [(a, b) for a, b in merged]


def _box_constraints(bounds: tuple[np.ndarray, np.ndarray], num: np.ndarray,
                     den: np.ndarray | None = None) -> list[tuple[float, float, float]]:
    """Box constraints on the point ``num @ (cos, sin, 1) / den @ (cos, sin, 1)`` (den > 0), each
    as (A, B, C) with ``A cos + B sin + C <= 0``; ``num`` is (3, 3): columns for cos, sin, 1."""
    lo, hi = bounds
    den = np.array([0.0, 0.0, 1.0]) if den is None else den
    out = []
    for i in range(3):
        out.append(tuple(num[i] - hi[i] * den))
        out.append(tuple(lo[i] * den - num[i]))
    return out


def _circle_intervals(c: np.ndarray, rho: float, x: np.ndarray, y: np.ndarray,
                      bounds: tuple[np.ndarray, np.ndarray] | None) -> list[tuple[float, float]]:
    """Parameter intervals [a, b] (b - a <= 2 pi) where c + rho (cos u x + sin u y) is inside the box
    (x, y need not be orthonormal: an ellipse works the same)."""
    if bounds is None:
        return [(0.0, 2.0 * math.pi)]
    lo, hi = bounds
    num = np.column_stack([rho * x, rho * y, c])

    def inside(u: float) -> bool:
        p = c + rho * (math.cos(u) * x + math.sin(u) * y)
        return bool(np.all(p >= lo) and np.all(p <= hi))

    return _trig_intervals(_box_constraints(bounds, num), inside)


def _line_interval(p: np.ndarray, d: np.ndarray, bounds: tuple[np.ndarray, np.ndarray]) -> tuple[float, float] | None:
    """The parameter interval of p + t d inside the box (slab method), or None."""
    lo, hi = bounds
    t0, t1 = -math.inf, math.inf
    for i in range(3):
        if abs(d[i]) <= 1e-15:
            if p[i] < lo[i] or p[i] > hi[i]:
                return None
            continue
        a, b = (lo[i] - p[i]) / d[i], (hi[i] - p[i]) / d[i]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    return (t0, t1) if t1 - t0 > 1e-12 else None


# --------------------------------------------------------------------------- exact constructions


@dataclass(frozen=True)
class _Spine:
    """An exact spine component: a circle (centre, axis, rho) or a line (point, direction)."""
    kind: str
    point: np.ndarray       # circle centre, or a point of the line
    direction: np.ndarray   # circle axis, or line direction
    rho: float = 0.0
    sample: np.ndarray | None = None   # one ball centre on it


def _contacts(quadrics: Sequence[Quadric], m: np.ndarray, radius: float, sides: Sequence[int],
              scale: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The two contact points of the ball at m, or None when m is not a valid ball centre."""
    feet = []
    for q, s in zip(quadrics, sides):
        sd = float(q.signed_distance(m))
        if abs(sd - s * radius) > 1e-8 * max(scale, radius):
            return None
        foot, _ = q.closest_point(m)
        feet.append(np.asarray(foot, dtype=float))
    return feet[0], feet[1]


def _arc_angle(m: np.ndarray, c0: np.ndarray, c1: np.ndarray) -> float:
    a, b = c0 - m, c1 - m
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b))


def _spines(quadrics: Sequence[Quadric], radius: float, sides: Sequence[int], config: str) -> list[_Spine]:
    """All exact spine components (before clipping) of a revolution or extrusion configuration."""
    q0, q1 = quadrics
    scale = max(_scale(q0), _scale(q1), radius)
    out: list[_Spine] = []
    if config == "revolution":
        o, z = common_axis(q0, q1)
        x = Frame(o, z).x_dir
        prims = [_meridian(q, o, z).offset(s * radius) for q, s in zip(quadrics, sides)]
        if any(p is None for p in prims):
            return []
        for rho, h in _intersect(prims[0], prims[1], scale):
            if rho <= _REL_EPS * scale:
                continue
            m = o + rho * x + h * z
            if _contacts(quadrics, m, radius, sides, scale) is None:
                continue
            out.append(_Spine("circle", o + h * z, z, float(rho), m))
    else:
        d = common_direction(q0, q1)
        frame = Frame((0.0, 0.0, 0.0), d)
        e1, e2 = frame.x_dir, frame.y_dir
        o = np.zeros(3)
        prims = [_section(q, o, e1, e2).offset(s * radius) for q, s in zip(quadrics, sides)]
        if any(p is None for p in prims):
            return []
        for a, b in _intersect(prims[0], prims[1], scale):
            m = o + a * e1 + b * e2
            if _contacts(quadrics, m, radius, sides, scale) is None:
                continue
            out.append(_Spine("line", m, d, 0.0, m))
    return out


def _feasible_spines(quadrics, radius, sides, config, bounds) -> list[tuple[_Spine, str]]:
    """Spines with a regular blend inside the bounds, each with '' or the reason it is rejected."""
    q0, q1 = quadrics
    scale = max(_scale(q0), _scale(q1), radius)
    result = []
    for sp in _spines(quadrics, radius, sides, config):
        c0, c1 = _contacts(quadrics, sp.sample, radius, sides, scale)
        angle = _arc_angle(sp.sample, c0, c1)
        reason = ""
        if angle < _MIN_ARC:
            reason = "tangent"
        elif angle > _MAX_ARC:
            reason = "half turn"
        elif sp.kind == "circle" and not sp.rho > radius * (1.0 + 1e-12):
            reason = "self-intersection"
        elif bounds is not None:
            if sp.kind == "circle":
                fr = Frame(sp.point, sp.direction)
                if not _circle_intervals(sp.point, sp.rho, fr.x_dir, fr.y_dir, bounds):
                    reason = "outside bounds"
            elif _line_interval(sp.point, sp.direction, bounds) is None:
                reason = "outside bounds"
        result.append((sp, reason))
    return result


def iso_curve(surface: NurbsSurface, direction: str, at_end: bool) -> NurbsCurve:
    """The boundary curve of a clamped NURBS surface: the first/last row of poles across
    ``direction`` ("u": the curve u = u0 or u1, running in v; "v": v = v0 or v1, running in u)."""
    idx = -1 if at_end else 0
    w = surface.weights
    if direction == "u":
        poles = surface.poles[idx, :, :]
        weights = None if w is None else w[idx, :]
        return NurbsCurve(surface.degree[1], surface.knots_v, surface.mults_v, poles, weights, surface.periodic[1])
    poles = surface.poles[:, idx, :]
    weights = None if w is None else w[:, idx]
    return NurbsCurve(surface.degree[0], surface.knots_u, surface.mults_u, poles, weights, surface.periodic[0])


def _torus_faces(quadrics, radius, sides, sp: _Spine, bounds) -> list[BlendFace]:
    scale = max(_scale(quadrics[0]), _scale(quadrics[1]), radius)
    z = sp.direction
    frame = Frame(sp.point, z)
    m = sp.point + sp.rho * frame.x_dir
    c0, c1 = _contacts(quadrics, m, radius, sides, scale)
    v = [math.atan2(float((c - sp.point) @ z), float((c - sp.point) @ frame.x_dir) - sp.rho) for c in (c0, c1)]
    delta = math.remainder(v[1] - v[0], 2 * math.pi)
    if delta < 0:  # reverse the axis so that v runs from contact 0 to contact 1
        z = 0.0 - z
        frame = Frame(sp.point, z, frame.x_dir)
        v = [-v[0], -v[1]]
        delta = -delta
    v0 = math.remainder(v[0], 2 * math.pi)
    torus = Torus.from_frame(frame, sp.rho, radius)
    faces = []
    for a, b in _circle_intervals(sp.point, sp.rho, frame.x_dir, frame.y_dir, bounds):
        surf = torus.to_nurbs((a, b), (v0, v0 + delta))
        closed = b - a >= 2 * math.pi - 1e-12
        spine = _spine_circle(frame, sp.rho, (a, b))
        faces.append(BlendFace(surf, "torus", True, "v", spine, (iso_curve(surf, "v", False), iso_curve(surf, "v", True)),
                               torus, ((a, b), (v0, v0 + delta)), closed))
    return faces


def _spine_circle(frame: Frame, rho: float, u_range: tuple[float, float]) -> NurbsCurve:
    from .quadrics import circle_arc_nurbs
    arc = circle_arc_nurbs(u_range[0], u_range[1])
    poles = frame.origin + rho * (arc.poles[:, 0, None] * frame.x_dir + arc.poles[:, 1, None] * frame.y_dir)
    return NurbsCurve(2, arc.knots, arc.mults, poles, arc.weights, arc.periodic)


def _cylinder_faces(quadrics, radius, sides, sp: _Spine, bounds) -> list[BlendFace]:
    scale = max(_scale(quadrics[0]), _scale(quadrics[1]), radius)
    if bounds is None:
        raise BadInputError("this blend is an infinite cylinder (the surfaces are extrusions along "
                            f"{sp.direction.tolist()}): give 'bounds' to limit it")
    d = sp.direction
    c0, c1 = _contacts(quadrics, sp.point, radius, sides, scale)
    frame = Frame(sp.point, d)
    u = [math.atan2(float((c - sp.point) @ frame.y_dir), float((c - sp.point) @ frame.x_dir)) for c in (c0, c1)]
    delta = math.remainder(u[1] - u[0], 2 * math.pi)
    if delta < 0:
        d = 0.0 - d
        frame = Frame(sp.point, d, frame.x_dir)
        u = [-u[0], -u[1]]
        delta = -delta
    u0 = math.remainder(u[0], 2 * math.pi)
    interval = _line_interval(sp.point, d, bounds)
    if interval is None:
        return []
    cyl = Cylinder.from_frame(frame, radius)
    surf = cyl.to_nurbs((u0, u0 + delta), interval)
    spine = NurbsCurve(1, list(interval), [2, 2], [sp.point + t * d for t in interval], None)
    return [BlendFace(surf, "cylinder", True, "u", spine, (iso_curve(surf, "u", False), iso_curve(surf, "u", True)),
                      cyl, ((u0, u0 + delta), interval), False)]


# --------------------------------------------------------------------------- conic spines


@dataclass(frozen=True)
class _ConicSpine:
    """A spine that is a conic: ``m(theta) = num @ T / den @ T`` with ``T = (cos, sin, 1)`` and
    ``den @ T > 0`` on ``intervals``; ``normals[k]`` gives the unit normal of quadric k at the
    contact point as ``(N, ell)``: ``n = N @ T / ell @ T`` (see :func:`_normal_on_spine`), so the contact point is
    ``c_k = m - ball_side[k] R n_k`` (F.2 table), rational in theta."""
    num: np.ndarray
    den: np.ndarray
    normals: tuple
    intervals: tuple


def _trig(theta: np.ndarray) -> np.ndarray:
    theta = np.asarray(theta, dtype=float)
    return np.stack([np.cos(theta), np.sin(theta), np.ones_like(theta)], axis=-1)


def _conic_point_derivatives(sp: _ConicSpine, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """m, m', m'' at theta (quotient rule on N / D)."""
    t = _trig(theta)
    t1 = np.stack([-t[..., 1], t[..., 0], np.zeros_like(t[..., 0])], axis=-1)
    t2 = np.stack([-t[..., 0], -t[..., 1], np.zeros_like(t[..., 0])], axis=-1)
    n0, n1, n2 = t @ sp.num.T, t1 @ sp.num.T, t2 @ sp.num.T
    d0, d1, d2 = t @ sp.den, t1 @ sp.den, t2 @ sp.den
    m = n0 / d0[..., None]
    m1 = (n1 - m * d1[..., None]) / d0[..., None]
    m2 = (n2 - 2.0 * m1 * d1[..., None] - m * d2[..., None]) / d0[..., None]
    return m, m1, m2


def _conic_normal(kind_n: tuple, theta: np.ndarray) -> np.ndarray:
    big_n, ell = kind_n
    t = _trig(theta)
    return (t @ big_n.T) / (t @ ell)[..., None]


def _normal_on_spine(q: Quadric, side: int, radius: float, num: np.ndarray, den: np.ndarray) -> tuple:
    """The unit normal of quadric q at the contact point of the ball centred at ``m = num@T / den@T``
    (m on q's offset by side * radius), as ``(N, ell)`` with ``n = N@T / ell@T``: constant for a plane,
    ``(m - a)_perp / rho'`` (affine in m) for a cylinder, ``(m - c) / rho'`` for a sphere, and for a cone
    ``(cos(phi) (m - a')_perp - sin(phi) tan(phi) ((m - a').d) d) / (tan(phi) (m - a').d)`` (a' the
    offset cone's apex; linear over linear in m)."""
    f = q.frame
    if isinstance(q, Plane):
        return np.outer(f.z_dir, [0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0])
    if isinstance(q, Cylinder):
        proj = np.eye(3) - np.outer(f.z_dir, f.z_dir)
        rho = q.radius + side * radius
        return proj @ (num - np.outer(f.origin, den)) / rho, den
    if isinstance(q, Sphere):
        rho = q.radius + side * radius
        return (num - np.outer(f.origin, den)) / rho, den
    if isinstance(q, Cone):
        phi, d = q.half_angle, f.z_dir
        apex = f.origin - (side * radius / math.sin(phi)) * d
        rel = num - np.outer(apex, den)
        along = d @ rel
        proj = np.eye(3) - np.outer(d, d)
        big_n = math.cos(phi) * (proj @ rel) - math.sin(phi) * math.tan(phi) * np.outer(d, along)
        return big_n, math.tan(phi) * along
    raise UnsupportedError(f"no rational contact normal on a {q.kind}")


def _plane_cylinder_conic(cyl: Cylinder, s_cyl: int, p_point: np.ndarray, p_normal: np.ndarray,
                          radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The ellipse offset-cylinder n plane: (num, den, trig normal of the cylinder)."""
    rho = cyl.radius + s_cyl * radius
    if not rho > 0.0:
        return None
    f = cyl.frame
    nd = float(p_normal @ f.z_dir)
    if abs(nd) <= _ANGLE_EPS * 1e3:
        return None
    num = np.column_stack([rho * f.x_dir - (rho * float(p_normal @ f.x_dir) / nd) * f.z_dir,
                           rho * f.y_dir - (rho * float(p_normal @ f.y_dir) / nd) * f.z_dir,
                           f.origin + (float(p_normal @ (p_point - f.origin)) / nd) * f.z_dir])
    normal = (np.column_stack([f.x_dir, f.y_dir, np.zeros(3)]), np.array([0.0, 0.0, 1.0]))
    return num, np.array([0.0, 0.0, 1.0]), normal


def _conic_on_plane(q: Quadric, side: int, p_point: np.ndarray, p_normal: np.ndarray,
                    radius: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The conic (offset of q by side * radius) n (the plane through p_point with normal p_normal) as
    ``(num, den)``: an ellipse on a cylinder (the cylinder's angle), any conic on a cone (the cone's
    angle, ``den @ T > 0`` where the point is on the nappe)."""
    if isinstance(q, Cylinder):
        got = _plane_cylinder_conic(q, side, p_point, p_normal, radius)
        return None if got is None else got[:2]
    if isinstance(q, Cone):
        f = q.frame
        phi = q.half_angle
        apex = f.origin - (side * radius / math.sin(phi)) * f.z_dir
        c0 = float(p_normal @ (p_point - apex))
        if abs(c0) <= _REL_EPS * max(_scale(q), 1.0):
            return None
        sg = math.copysign(1.0, c0)
        tphi = math.tan(phi)
        den = sg * np.array([tphi * float(p_normal @ f.x_dir), tphi * float(p_normal @ f.y_dir),
                             float(p_normal @ f.z_dir)])
        num = np.outer(apex, den) + abs(c0) * np.column_stack([tphi * f.x_dir, tphi * f.y_dir, f.z_dir])
        return num, den
    return None


def _tangent_sphere(q: Quadric, side: int, radius: float, o: np.ndarray) -> tuple[float, float, float] | None:
    """For a cylinder or cone whose axis passes through o, the sphere about o its offset touches along a
    circle: (rho', k, h) with ``|x - o|^2 - rho'^2 = k ((x - o).d - h)^2`` on the offset (canal_digest F.3)."""
    f = q.frame
    if isinstance(q, Cylinder):
        rho = q.radius + side * radius
        return (rho, 1.0, 0.0) if rho > 0 else None
    if isinstance(q, Cone):
        phi = q.half_angle
        apex = f.origin - (side * radius / math.sin(phi)) * f.z_dir
        t_a = float((apex - o) @ f.z_dir)
        if not t_a < 0.0:  # o must be inside the nappe (the axis points into the opening)
            return None
        return -t_a * math.sin(phi), 1.0 / math.cos(phi) ** 2, math.sin(phi) ** 2 * t_a
    return None


def _common_sphere_planes(quadrics: Sequence[Quadric], radius: float,
                          sides: Sequence[int]) -> list[tuple[np.ndarray, np.ndarray]] | None:
    """Cylinders/cones whose axes meet at o and whose offsets touch one sphere about o (equal-offset
    cylinders are the simplest case): ``Q_k = S - k_k (L_k - h_k)^2`` with the same S, so the offsets
    meet in the two planes ``sqrt(k0) (L0 - h0) = +-sqrt(k1) (L1 - h1)`` (canal_digest F.3); returns
    them as (point, unit normal), or None when the pair is not of this kind."""
    q0, q1 = quadrics
    if not all(isinstance(q, (Cylinder, Cone)) for q in (q0, q1)):
        return None
    d0, d1 = q0.frame.z_dir, q1.frame.z_dir
    if _parallel(d0, d1):
        return None
    w = q1.frame.origin - q0.frame.origin
    c = np.cross(d0, d1)
    scale = max(_scale(q0), _scale(q1))
    if abs(float(w @ c)) / float(np.linalg.norm(c)) > _REL_EPS * scale:
        return None
    o = q0.frame.origin + (float(np.cross(w, d1) @ c) / float(c @ c)) * d0
    t0, t1 = _tangent_sphere(q0, sides[0], radius, o), _tangent_sphere(q1, sides[1], radius, o)
    if t0 is None or t1 is None or abs(t0[0] - t1[0]) > 1e-12 * max(t0[0], t1[0]):
        return None
    out = []
    for sg in (1.0, -1.0):
        normal = math.sqrt(t0[1]) * d0 - sg * math.sqrt(t1[1]) * d1
        offset = math.sqrt(t0[1]) * t0[2] - sg * math.sqrt(t1[1]) * t1[2]
        nn = float(np.linalg.norm(normal))
        out.append((o + (offset / nn) * (normal / nn), normal / nn))
    return out


def _conic_spines(quadrics: Sequence[Quadric], radius: float, sides: Sequence[int],
                  bounds: tuple[np.ndarray, np.ndarray] | None) -> list[_ConicSpine]:
    """Conic spines of plane-cylinder, plane-cone (oblique) and equal-offset cylinders with
    intersecting axes (two ellipses in the bisector planes), clipped to the bounds."""
    q0, q1 = quadrics
    raw: list[tuple[np.ndarray, np.ndarray, tuple]] = []
    kinds = {type(q0), type(q1)}
    if Plane in kinds and (Cylinder in kinds or Cone in kinds):
        k_pl = 0 if isinstance(q0, Plane) else 1
        pl, other = quadrics[k_pl], quadrics[1 - k_pl]
        s_pl, s_ot = sides[k_pl], sides[1 - k_pl]
        n_p = pl.frame.z_dir
        got = _conic_on_plane(other, s_ot, pl.frame.origin + s_pl * radius * n_p, n_p, radius)
        if got is None:
            return []
        raw.append(got)
    else:
        planes = _common_sphere_planes(quadrics, radius, sides)
        if planes is None:
            return []
        for point, normal in planes:
            got = _conic_on_plane(q0, sides[0], point, normal, radius)
            if got is not None:
                raw.append(got)
    raw = [(num, den, tuple(_normal_on_spine(q, s_, radius, num, den) for q, s_ in zip(quadrics, sides)))
           for num, den in raw]
    out = []
    for num, den, normals in raw:
        def inside(theta: float, num=num, den=den) -> bool:
            t = _trig(np.array(theta))
            dd = float(t @ den)
            if dd <= 0.0:
                return False
            if bounds is None:
                return True
            p = (t @ num.T) / dd
            return bool(np.all(p >= bounds[0]) and np.all(p <= bounds[1]))

        cons = [tuple(-den)]
        if bounds is not None:
            cons += _box_constraints(bounds, num, den)
        intervals = _trig_intervals(cons, inside)
        if intervals:
            out.append(_ConicSpine(num, den, normals, tuple(intervals)))
    return out


def _conic_reason(quadrics, radius, sides, sp: _ConicSpine, bounds) -> str:
    """'' when the pipe along the conic is a regular blend on all its intervals, else why not."""
    scale = max(_scale(quadrics[0]), _scale(quadrics[1]), radius)
    for a, b in sp.intervals:
        if bounds is None and b - a < 2 * math.pi - 1e-12:
            return "unbounded"
        theta = np.linspace(a, b, 401)
        m, m1, m2 = _conic_point_derivatives(sp, theta)
        kappa = np.linalg.norm(np.cross(m1, m2), axis=1) / np.linalg.norm(m1, axis=1) ** 3
        if np.max(kappa) * radius >= 1.0 - 1e-12:
            return "self-intersection"
        for q, s in zip(quadrics, sides):
            if np.max(np.abs(q.signed_distance(m) - s * radius)) > 1e-8 * scale:
                return "contact off the surface"
        ang = _conic_arc_angles(sp, theta, radius, sides)
        # the section may shrink to a point where the surfaces are tangent (the equal-radius tee):
        # the faces are split there (_zero_arc_splits); only tangency everywhere is rejected
        if np.max(ang) < _MIN_ARC:
            return "tangent"
        if np.max(ang) > _MAX_ARC:
            return "half turn"
    return ""


def _conic_arc_angles(sp: _ConicSpine, theta: np.ndarray, radius: float, sides: Sequence[int]) -> np.ndarray:
    """Angle of the section arc (between the two contact directions) at theta."""
    dirs = [-s * _conic_normal(nk, theta) for s, nk in zip(sides, sp.normals)]
    return np.arctan2(np.linalg.norm(np.cross(dirs[0], dirs[1]), axis=-1), np.sum(dirs[0] * dirs[1], axis=-1))


def _zero_arc_splits(sp: _ConicSpine, interval: tuple[float, float], radius: float,
                     sides: Sequence[int]) -> list[tuple[float, float]]:
    """The interval split at the parameters where the section arc shrinks to a point (surfaces
    tangent there), located by golden-section search on the arc angle to 1e-15 relative."""
    a, b = interval
    full = b - a >= 2 * math.pi - 1e-12
    step = (b - a) / 4000
    # a closed spine is scanned past both ends, so that a zero at the seam is found too
    theta = np.linspace(a - step, b + step, 4003) if full else np.linspace(a, b, 4001)
    ang = _conic_arc_angles(sp, theta, radius, sides)
    cuts: list[float] = []
    g = (math.sqrt(5.0) - 1.0) / 2.0
    for i in range(1, len(theta) - 1):
        if ang[i] <= ang[i - 1] and ang[i] <= ang[i + 1] and ang[i] < 1e-2:
            lo, hi = theta[i - 1], theta[i + 1]
            for _ in range(200):
                x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
                if _conic_arc_angles(sp, np.array(x1), radius, sides) < _conic_arc_angles(sp, np.array(x2), radius, sides):
                    hi = x2
                else:
                    lo = x1
                if hi - lo <= 1e-15 * max(1.0, abs(lo)):
                    break
            t = 0.5 * (lo + hi)
            if float(_conic_arc_angles(sp, np.array(t), radius, sides)) < 1e-7:
                if full:
                    t = a + (t - a) % (2 * math.pi)
                    if abs(t - b) <= 1e-9:
                        t = a
                if not any(abs(t - c) <= 1e-9 for c in cuts):
                    cuts.append(t)
    cuts.sort()
    if full and cuts:  # a closed spine cut at its zero points: start at the first cut
        edges = cuts + [cuts[0] + 2 * math.pi]
    else:
        edges = [a] + [t for t in cuts if a + 1e-9 < t < b - 1e-9] + [b]
    return [(edges[k], edges[k + 1]) for k in range(len(edges) - 1)]


def _proportional_vectors(a: np.ndarray, b: np.ndarray) -> float | None:
    """lambda with a = lambda b (to rounding), else None."""
    k = int(np.argmax(np.abs(b)))
    lam = float(a[k] / b[k])
    return lam if lam != 0.0 and np.allclose(a, lam * b, rtol=0, atol=1e-14 * max(1.0, float(np.max(np.abs(a))))) else None


def _bezier_pieces_to_curve(breaks: np.ndarray, pieces: list[np.ndarray]) -> NurbsCurve:
    """A C0 NURBS curve from homogeneous Bezier pieces (each (p+1, 4)) sharing their end poles;
    UnsupportedError when the weights are not all of one sign (no positive-weight form)."""
    p = pieces[0].shape[0] - 1
    hom = np.vstack([pieces[0]] + [pc[1:] for pc in pieces[1:]])
    if np.all(hom[:, 3] < 0.0):
        hom = -hom
    if not np.all(hom[:, 3] > 0.0):
        raise UnsupportedError("a contact curve of the conic pipe has no positive-weight rational form here")
    mults = [p + 1] + [p] * (len(pieces) - 1) + [p + 1]
    return NurbsCurve(p, breaks, mults, hom[:, :3] / hom[:, 3:], hom[:, 3])


def _conic_curves(sp: _ConicSpine, interval: tuple[float, float], radius: float,
                  sides: Sequence[int]) -> tuple[NurbsCurve, NurbsCurve, NurbsCurve]:
    """The spine and the two contact curves as exact rational NURBS on one theta interval."""
    from .bezier import product
    from .quadrics import circle_arc_nurbs

    a, b = interval
    max_arc = 2 * math.pi / 3
    for _ in range(8):
        arc = circle_arc_nurbs(a, b, max_arc)
        h = np.column_stack([arc.poles * arc.weights[:, None], arc.weights])  # (w cos, w sin, w)
        if np.all(h @ sp.den > 0.0) and all(np.all(h @ ell > 0.0) or np.all(h @ ell < 0.0)
                                            for _, ell in sp.normals):
            break
        max_arc *= 0.5  # finer arcs until the spine's and the normals' denominators have one sign
    else:
        raise UnsupportedError("the conic spine's rational form has no positive weights on this interval")
    wm = h @ sp.den
    xm = h @ sp.num.T
    spine = NurbsCurve(2, arc.knots, arc.mults, xm / wm[:, None], wm)
    contacts = []
    for s, (big_n, ell) in zip(sides, sp.normals):
        if np.all(big_n[:, :2] == 0.0) and np.all(ell[:2] == 0.0):  # a constant normal (a plane)
            xc = xm - s * radius * np.outer(wm, big_n[:, 2] / ell[2])
            contacts.append(NurbsCurve(2, arc.knots, arc.mults, xc / wm[:, None], wm))
            continue
        ratio = _proportional_vectors(ell, sp.den)
        if ratio is not None:  # same denominator as m: c = (X - sR N.H / ratio) / D, degree 2
            xc = xm - (s * radius / ratio) * (h @ big_n.T)
            contacts.append(NurbsCurve(2, arc.knots, arc.mults, xc / wm[:, None], wm))
            continue
        pieces = []  # c = (X (ell.H) - sR (N.H) D) / (D (ell.H)): degree 4 on each piece
        for k in range(len(arc.knots) - 1):
            sl = slice(2 * k, 2 * k + 3)
            x_, d_ = xm[sl], wm[sl]
            e_ = h[sl] @ ell
            nn = h[sl] @ big_n.T
            num = product(x_, e_[:, None]) - s * radius * product(nn, d_[:, None])
            den = product(d_[:, None], e_[:, None])
            pieces.append(np.hstack([num, den]))
        curve = _bezier_pieces_to_curve(arc.knots, pieces)
        if not np.all(curve.weights > 0):
            raise UnsupportedError("a contact curve of the conic pipe has no positive-weight rational form here")
        contacts.append(curve)
    return spine, contacts[0], contacts[1]


def _exact_pipe(spine: NurbsCurve, radius: float, c0: NurbsCurve, c1: NurbsCurve) -> NurbsSurface:
    """The exact pipe patch between the contact curves with the fewest poles: the F.2(b) arcs
    (kernel.canal.canal_arc_surface) or Dahl's (n, 2) construction (kernel.canal.dahl_patch)."""
    from .canal import canal_arc_surface, dahl_patch

    candidates, errors = [], []
    for build in (canal_arc_surface, dahl_patch):
        try:
            candidates.append(build(spine, radius, c0, c1))
        except (UnsupportedError, BadInputError) as exc:
            errors.append(exc)
    if not candidates:
        raise errors[0]
    return min(candidates, key=lambda s: (s.shape[0] * s.shape[1], s.degree[0]))


def _conic_faces(quadrics, radius, sides, sp: _ConicSpine) -> list[BlendFace]:
    faces = []
    pieces = [iv for interval in sp.intervals for iv in _zero_arc_splits(sp, interval, radius, sides)]
    for interval in pieces:
        spine, c0, c1 = _conic_curves(sp, interval, radius, sides)
        surf = _exact_pipe(spine, radius, c0, c1)
        closed = interval[1] - interval[0] >= 2 * math.pi - 1e-12
        faces.append(BlendFace(surf, "pipe", True, "v", spine, (iso_curve(surf, "v", False), iso_curve(surf, "v", True)),
                               None, None, closed))
    return faces


# --------------------------------------------------------------------------- entry points


def _check_inputs(quadrics: Any, radius: Any, ball_side: Any, tolerance: Any) -> tuple:
    try:
        q0, q1 = quadrics
    except (TypeError, ValueError):
        raise BadInputError("a blend needs exactly two surfaces") from None
    for q in (q0, q1):
        if not isinstance(q, Quadric):
            raise UnsupportedError(f"rolling-ball blends are made between natural quadrics (plane, sphere, cylinder, "
                                   f"cone, torus), got {type(q).__name__}")
    if isinstance(radius, bool) or not isinstance(radius, (int, float, np.floating)) or not math.isfinite(radius):
        raise BadInputError(f"radius must be a finite number, got {radius!r}")
    if not radius > 0:
        raise BadInputError(f"radius must be positive, got {radius}")
    try:
        sides = tuple(int(s) for s in ball_side)
    except (TypeError, ValueError):
        raise BadInputError(f"ball_side must be two numbers +1 or -1, got {ball_side!r}") from None
    if len(sides) != 2 or any(s not in (1, -1) for s in sides) or any(
            float(s) != float(t) for s, t in zip(sides, ball_side)):
        raise BadInputError(f"ball_side must be two numbers +1 or -1, got {ball_side!r}")
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not (
            math.isfinite(tolerance) and tolerance > 0):
        raise BadInputError(f"tolerance must be a positive number, got {tolerance!r}")
    if q0 == q1:
        raise BadInputError("the two surfaces are the same surface: there is no edge to blend")
    return (q0, q1), float(radius), sides, float(tolerance)


def _describe(q: Quadric) -> str:
    return f"the {q.kind} {q.to_dict()}"


def max_radius(quadrics: Sequence[Quadric], ball_side: Sequence[int] = (1, 1), bounds: Any = None,
               near: Any = None, start: float | None = None) -> float | None:
    """The largest radius for which the exact (revolution or extrusion) blend exists in ``bounds``
    without self-intersection, by bisection on the feasibility predicate (module docstring), to
    1e-12 relative.  None when no limit is found up to 1e6 times the model scale (or the size of
    the bounds).  The general configuration delegates to :func:`kernel.blend_fit.general_max_radius`
    (to 1e-6 relative, inside ``bounds``)."""
    (q0, q1), _, sides, _ = _check_inputs(quadrics, 1.0, ball_side, 1.0)
    config = classify(q0, q1, start, sides)
    if config == "general":
        from .blend_fit import general_max_radius

        if bounds is None:
            raise BadInputError("the largest radius of a general blend is searched inside 'bounds'; give them")
        return general_max_radius((q0, q1), sides, _check_bounds(bounds), near, start=start)
    box = _check_bounds(bounds)
    nearp = None if near is None else np.asarray(near, dtype=float).reshape(3)

    def feasible(r: float) -> bool:
        # with ``near``: the spine component nearest that point must be feasible (as rolling_ball_blend
        # keeps only that one), else any component
        if config == "conic":
            got = [(sp, _conic_reason((q0, q1), r, sides, sp, box)) for sp in _conic_spines((q0, q1), r, sides, box)]
        else:
            got = _feasible_spines((q0, q1), r, sides, config, box)
        if nearp is not None and got:
            return not min(got, key=lambda g: _distance_to_spine(g[0], nearp))[1]
        return any(not why for _, why in got)

    scale = max(_scale(q0), _scale(q1))
    top = 1e6 * scale if box is None else 2.0 * float(np.linalg.norm(box[1] - box[0]))
    r = start if start is not None else scale * 1e-3
    if not feasible(r):
        lo = r
        while lo > 1e-9 * scale and not feasible(lo):
            lo *= 0.5
        if not feasible(lo):
            return 0.0
        hi = r
    else:
        lo = r
        hi = r * 2.0
        while hi <= top and feasible(hi):
            lo, hi = hi, hi * 2.0
        if hi > top:
            return None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-13 * hi:
            break
    return lo


def rolling_ball_blend(quadrics: Sequence[Quadric], radius: float, ball_side: Sequence[int] = (1, 1), *,
                       bounds: Any = None, near: Any = None, tolerance: float = DEFAULT_TOLERANCE,
                       measure_samples: int = 48, with_max_radius: bool = True,
                       law_start: Any = None) -> RollingBallBlend:
    """The rolling-ball blend of constant ``radius`` between two quadrics (module docstring).

    Returns the blend faces (exact tori or cylinders where the configuration allows, else fitted
    rational B-splines), its :class:`Certificate` (exact: bound 0, measured = the envelope error of
    the NURBS faces at samples) and the largest feasible radius (:func:`max_radius`; skipped, None,
    with ``with_max_radius=False``).  ``radius`` may be a scalar NURBS law over the normalised length of
    the surfaces' intersection edge (:mod:`kernel.variable_blend`; ``law_start``: a point near which
    the law starts); such blends are fitted and certified, and report no radius limit.  Errors: :class:`BadInputError`
    (bad numbers, same surface, tangent surfaces), :class:`NoContactError` (the offsets do not meet
    in the bounds, for no radius), :class:`RadiusTooLargeError` with ``limit`` (a smaller radius
    works), :class:`ToleranceUnreachableError` (general case).
    """
    if isinstance(radius, NurbsCurve):
        return _variable_blend(quadrics, radius, ball_side, bounds, near, law_start, tolerance)
    (q0, q1), radius, sides, tolerance = _check_inputs(quadrics, radius, ball_side, tolerance)
    box = _check_bounds(bounds)
    config = classify(q0, q1, radius, sides)
    if config == "general":
        return _general_blend((q0, q1), radius, sides, box, near, tolerance, with_max_radius)
    if config == "nodal":
        try:
            return _nodal_blend((q0, q1), radius, sides, tolerance, measure_samples)
        except (UnsupportedError, BadInputError, ToleranceUnreachableError):  # no exact form: fit it instead
            return _general_blend((q0, q1), radius, sides, box, near, tolerance, with_max_radius)
    if config == "conic":
        spines = [(sp, _conic_reason((q0, q1), radius, sides, sp, box)) for sp in _conic_spines((q0, q1), radius, sides, box)]
        if any(why == "unbounded" for _, why in spines):
            raise BadInputError(f"the spine of the blend of {_describe(q0)} and {_describe(q1)} is unbounded "
                                "(a parabola or hyperbola): give 'bounds' to limit it")
    else:
        spines = _feasible_spines((q0, q1), radius, sides, config, box)
    if near is not None:
        p = np.asarray(near, dtype=float).reshape(3)
        if not np.all(np.isfinite(p)):
            raise BadInputError(f"near must be three finite numbers, got {near!r}")
        # the component nearest ``near`` (among those in the bounds), feasible or not: a blend of another
        # component would be a blend of another edge (as max_radius's feasibility assumes)
        inside = [g for g in spines if g[1] != "outside bounds"]
        if inside:
            spines = [min(inside, key=lambda g: _distance_to_spine(g[0], p))]
    good = [sp for sp, why in spines if not why]
    if not good:
        reasons = sorted({why for _, why in spines})
        if "tangent" in reasons and len(reasons) == 1:
            raise BadInputError(f"{_describe(q0)} and {_describe(q1)} are tangent where the ball touches them: "
                                "there is no edge to blend")
        limit = max_radius((q0, q1), sides, bounds, near, start=radius)
        if limit is not None and 0.0 < limit < radius:
            raise RadiusTooLargeError(
                f"radius {radius:g} is too large for the blend of {_describe(q0)} and {_describe(q1)} with "
                f"ball_side {list(sides)}" + (f" ({', '.join(reasons)})" if reasons else "")
                + f"; the largest feasible radius is {limit:.12g}", limit=limit)
        raise NoContactError(f"the offsets of {_describe(q0)} and {_describe(q1)} by {radius:g} (ball_side "
                             f"{list(sides)}) do not meet" + (" inside the bounds" if box is not None else "")
                             + (f" ({', '.join(reasons)})" if reasons else ""))
    faces: list[BlendFace] = []
    for sp in good:
        if config == "conic":
            try:
                faces += _conic_faces((q0, q1), radius, sides, sp)
            except UnsupportedError:  # the exact pipe's degree is above OCC's limit: fit it instead
                return _general_blend((q0, q1), radius, sides, box, near, tolerance, with_max_radius)
        else:
            faces += (_torus_faces if sp.kind == "circle" else _cylinder_faces)((q0, q1), radius, sides, sp, box)
    if not faces:
        raise NoContactError(f"no part of the blend of {_describe(q0)} and {_describe(q1)} lies inside the bounds")
    faces = [_with_pcurves(f, (q0, q1)) for f in faces]
    from .envelope import envelope_error
    measured, samples = 0.0, 0
    for f in faces:
        e, n = envelope_error(f.surface, (q0, q1), radius, sides, measure_samples)
        measured, samples = max(measured, e), samples + n
    kind, curve = {"revolution": ("torus", "circle"), "extrusion": ("cylinder", "line"),
                   "conic": ("pipe along a conic (rational arcs between rational contact curves)", "conic")}[config]
    cert = Certificate(tolerance, 0.0, float(measured), int(samples),
                       f"exact {kind} ({config} configuration: the spine is a {curve}); measured: envelope "
                       f"error of the NURBS at {measure_samples}x{measure_samples} samples per face",
                       exact=True).require()
    limit = max_radius((q0, q1), sides, bounds, near, start=radius) if with_max_radius else None
    return RollingBallBlend(tuple(faces), cert, config, radius, sides, limit,
                            {"spines": [_spine_record(sp) for sp in good]})


def _with_pcurves(face: BlendFace, quadrics: Sequence[Quadric]) -> BlendFace:
    from dataclasses import replace

    from .pcurves import pcurve_on_quadric

    got = [pcurve_on_quadric(c, q) for c, q in zip(face.contacts, quadrics)]
    return replace(face, pcurves=(got[0][0], got[1][0]), pcurve_deviation=(got[0][1], got[1][1]))


def _spine_record(sp: Any) -> dict:
    if isinstance(sp, _ConicSpine):
        return {"kind": "conic", "intervals": [list(iv) for iv in sp.intervals]}
    return {"kind": sp.kind, "point": sp.point.tolist(), "direction": sp.direction.tolist(), "rho": sp.rho}


def _distance_to_spine(sp: Any, p: np.ndarray) -> float:
    if isinstance(sp, _ConicSpine):
        pts = [_conic_point_derivatives(sp, np.linspace(a, b, 721))[0] for a, b in sp.intervals]
        return float(min(np.min(np.linalg.norm(q - p, axis=1)) for q in pts))
    r = p - sp.point
    along = float(r @ sp.direction)
    perp = float(np.linalg.norm(r - along * sp.direction))
    if sp.kind == "line":
        return perp
    return math.hypot(along, perp - sp.rho)


def _variable_blend(quadrics, law, ball_side, bounds, near, law_start, tolerance) -> RollingBallBlend:
    """A variable-radius blend (kernel.variable_blend) as a RollingBallBlend."""
    from .variable_blend import variable_rolling_ball_blend

    (q0, q1), _, sides, tolerance = _check_inputs(quadrics, 1.0, ball_side, tolerance)
    box = _check_bounds(bounds)
    if box is None:
        raise BadInputError("a variable-radius blend needs 'bounds' (its edge is traced inside them)")
    if near is not None:
        near = np.asarray(near, dtype=float).reshape(3)
    pairs = variable_rolling_ball_blend((q0, q1), law, sides, bounds=box, near=near, law_start=law_start,
                                        tolerance=tolerance)
    certs = [c for _, c in pairs]
    cert = Certificate(tolerance, max(c.bound for c in certs), max(c.measured for c in certs),
                       sum(c.samples for c in certs), certs[0].method).require()
    return RollingBallBlend(tuple(f for f, _ in pairs), cert, "variable radius", float("nan"), sides, None,
                            {"law_domain": [0.0, 1.0]})


def _nodal_blend(quadrics, radius, sides, tolerance, measure_samples) -> RollingBallBlend:
    """Offsets tangent at one point (kernel.nodal_spine): the two lobes of the exact nodal quartic spine,
    each blended by the exact pipe between its exact contact curves."""
    from .envelope import envelope_error
    from .nodal_spine import contact_curve, nodal_lobes

    lobes = nodal_lobes(quadrics, radius, sides)
    if not lobes:
        raise UnsupportedError("the offsets touch at an isolated point: no real spine through it")
    faces = []
    for spine in lobes:
        c0, c1 = (contact_curve(spine, q, s, radius) for q, s in zip(quadrics, sides))
        surf = _exact_pipe(spine, radius, c0, c1)
        faces.append(_with_pcurves(BlendFace(surf, "pipe", True, "v", spine,
                                             (iso_curve(surf, "v", False), iso_curve(surf, "v", True)),
                                             None, None, False), quadrics))
    measured, samples = 0.0, 0
    for f in faces:
        e, n = envelope_error(f.surface, quadrics, radius, sides, measure_samples)
        measured, samples = max(measured, e), samples + n
    cert = Certificate(tolerance, 0.0, float(measured), int(samples),
                       "exact pipe along the nodal rational quartic spine (the offsets touch at one point; "
                       "two lobes from the node); measured: envelope error of the NURBS at "
                       f"{measure_samples}x{measure_samples} samples per face", exact=True).require()
    return RollingBallBlend(tuple(faces), cert, "nodal", radius, sides, None, {})


def _general_blend(quadrics, radius, sides, box, near, tolerance, with_max_radius=True) -> RollingBallBlend:
    """The general configuration: spine traced, blend fitted with a certificate; the largest feasible
    radius by :func:`kernel.blend_fit.general_max_radius` (the pipe condition r * curvature < 1 on the
    traced spine, arcs below a half turn, the offsets meeting in the bounds)."""
    from .blend_fit import fit_rolling_ball, general_feasibility, general_max_radius
    from .offset_intersection import trace_offset_intersection

    if box is None:
        raise BadInputError("the general rolling-ball blend needs 'bounds' (the spine is traced inside them)")
    q0, q1 = quadrics
    why = general_feasibility((q0, q1), radius, sides, box, near).reason
    if why:
        limit = general_max_radius((q0, q1), sides, box, near, start=radius)
        if limit is not None and 0.0 < limit < radius:
            raise RadiusTooLargeError(
                f"radius {radius:g} is too large for the blend of {_describe(q0)} and {_describe(q1)} with "
                f"ball_side {list(sides)} ({why}); the largest feasible radius is {limit:.12g}", limit=limit)
        if why in ("no contact", "offset"):
            raise NoContactError(f"the offsets of {_describe(q0)} and {_describe(q1)} by {radius:g} (ball_side "
                                 f"{list(sides)}) do not meet inside the bounds ({why})")
    try:
        offsets = (q0.offset(sides[0] * radius), q1.offset(sides[1] * radius))
    except ValueError as exc:
        raise RadiusTooLargeError(f"radius {radius:g} is too large: {exc}") from None
    branches = trace_offset_intersection(offsets[0], offsets[1], box, near=near)
    faces, certs = [], []
    for br in branches:
        # the contact curves within 1e-9 of the surfaces (issue 5), whatever the envelope tolerance
        fit = fit_rolling_ball(quadrics, radius, sides, br, tolerance, gap_tolerance=min(tolerance, 1e-9))
        faces.append(BlendFace(fit.surface, "approximated", False, fit.across, fit.spine, tuple(fit.contacts),
                               None, None, bool(br.closed), tuple(fit.pcurves), tuple(fit.pcurve_deviation)))
        certs.append(fit.certificate)
    cert = Certificate(tolerance, max(c.bound for c in certs), max(c.measured for c in certs),
                       sum(c.samples for c in certs), certs[0].method).require()
    limit = (general_max_radius((q0, q1), sides, box, near, start=radius, start_feasible=True)
             if with_max_radius else None)
    return RollingBallBlend(tuple(faces), cert, "general", radius, sides, limit, {})
