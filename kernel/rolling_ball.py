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
from .errors import BadInputError, NoContactError, RadiusTooLargeError, UnsupportedError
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
    along-spine parameter of ``surface``.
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


def classify(q0: Quadric, q1: Quadric) -> str:
    """'revolution', 'extrusion' or 'general' (see the module docstring)."""
    if common_axis(q0, q1) is not None:
        return "revolution"
    if common_direction(q0, q1) is not None:
        return "extrusion"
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


def _circle_intervals(c: np.ndarray, rho: float, x: np.ndarray, y: np.ndarray,
                      bounds: tuple[np.ndarray, np.ndarray] | None) -> list[tuple[float, float]]:
    """Parameter intervals [a, b] (b - a <= 2 pi) where c + rho (cos u x + sin u y) is inside the box."""
    if bounds is None:
        return [(0.0, 2.0 * math.pi)]
    lo, hi = bounds
    roots = []
    for i in range(3):
        a, b = rho * x[i], rho * y[i]
        amp = math.hypot(a, b)
        if amp == 0.0:
            continue
        phase = math.atan2(b, a)
        for level in (lo[i], hi[i]):
            s = (level - c[i]) / amp
            if -1.0 < s < 1.0:
                acs = math.acos(s)
                roots += [(phase + acs) % (2 * math.pi), (phase - acs) % (2 * math.pi)]

    def inside(u: float) -> bool:
        p = c + rho * (math.cos(u) * x + math.sin(u) * y)
        return bool(np.all(p >= lo) and np.all(p <= hi))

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
    the bounds).  Only for the exact configurations; the general case raises UnsupportedError."""
    (q0, q1), _, sides, _ = _check_inputs(quadrics, 1.0, ball_side, 1.0)
    config = classify(q0, q1)
    if config == "general":
        raise UnsupportedError("max_radius is computed for the exact (coaxial or extrusion) configurations only")
    box = _check_bounds(bounds)
    nearp = None if near is None else np.asarray(near, dtype=float)

    def feasible(r: float) -> bool:
        ok = [sp for sp, why in _feasible_spines((q0, q1), r, sides, config, box) if not why]
        return bool(ok)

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
    del nearp
    return lo


def rolling_ball_blend(quadrics: Sequence[Quadric], radius: float, ball_side: Sequence[int] = (1, 1), *,
                       bounds: Any = None, near: Any = None, tolerance: float = DEFAULT_TOLERANCE,
                       measure_samples: int = 48) -> RollingBallBlend:
    """The rolling-ball blend of constant ``radius`` between two quadrics (module docstring).

    Returns the blend faces (exact tori or cylinders where the configuration allows, else fitted
    rational B-splines), its :class:`Certificate` (exact: bound 0, measured = the envelope error of
    the NURBS faces at samples) and the largest feasible radius.  Errors: :class:`BadInputError`
    (bad numbers, same surface, tangent surfaces), :class:`NoContactError` (the offsets do not meet
    in the bounds, for no radius), :class:`RadiusTooLargeError` with ``limit`` (a smaller radius
    works), :class:`ToleranceUnreachableError` (general case).
    """
    (q0, q1), radius, sides, tolerance = _check_inputs(quadrics, radius, ball_side, tolerance)
    box = _check_bounds(bounds)
    config = classify(q0, q1)
    if config == "general":
        return _general_blend((q0, q1), radius, sides, box, near, tolerance)
    spines = _feasible_spines((q0, q1), radius, sides, config, box)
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
    if near is not None:
        p = np.asarray(near, dtype=float).reshape(3)
        if not np.all(np.isfinite(p)):
            raise BadInputError(f"near must be three finite numbers, got {near!r}")
        good = [min(good, key=lambda sp: _distance_to_spine(sp, p))]
    faces: list[BlendFace] = []
    for sp in good:
        faces += (_torus_faces if sp.kind == "circle" else _cylinder_faces)((q0, q1), radius, sides, sp, box)
    if not faces:
        raise NoContactError(f"no part of the blend of {_describe(q0)} and {_describe(q1)} lies inside the bounds")
    from .envelope import envelope_error
    measured, samples = 0.0, 0
    for f in faces:
        e, n = envelope_error(f.surface, (q0, q1), radius, sides, measure_samples)
        measured, samples = max(measured, e), samples + n
    kind = "torus" if config == "revolution" else "cylinder"
    cert = Certificate(tolerance, 0.0, float(measured), int(samples),
                       f"exact {kind} ({config} configuration: the spine is a "
                       f"{'circle' if kind == 'torus' else 'line'}); measured: envelope error of the NURBS "
                       f"at {measure_samples}x{measure_samples} samples per face", exact=True).require()
    try:
        limit = max_radius((q0, q1), sides, bounds, near, start=radius)
    except RadiusTooLargeError:  # pragma: no cover - max_radius does not raise it
        limit = None
    return RollingBallBlend(tuple(faces), cert, config, radius, sides, limit,
                            {"spines": [{"kind": sp.kind, "point": sp.point.tolist(), "direction": sp.direction.tolist(),
                                         "rho": sp.rho} for sp in good]})


def _distance_to_spine(sp: _Spine, p: np.ndarray) -> float:
    r = p - sp.point
    along = float(r @ sp.direction)
    perp = float(np.linalg.norm(r - along * sp.direction))
    if sp.kind == "line":
        return perp
    return math.hypot(along, perp - sp.rho)


def _general_blend(quadrics, radius, sides, box, near, tolerance) -> RollingBallBlend:
    """The general configuration: spine traced, blend fitted with a certificate."""
    try:
        from .blend_fit import fit_rolling_ball
        from .offset_intersection import trace_offset_intersection
    except ImportError:  # pragma: no cover - the modules are part of the package
        raise UnsupportedError("the general rolling-ball blend is not available") from None
    if box is None:
        raise BadInputError("the general rolling-ball blend needs 'bounds' (the spine is traced inside them)")
    q0, q1 = quadrics
    try:
        offsets = (q0.offset(sides[0] * radius), q1.offset(sides[1] * radius))
    except ValueError as exc:
        raise RadiusTooLargeError(f"radius {radius:g} is too large: {exc}") from None
    branches = trace_offset_intersection(offsets[0], offsets[1], box, near=near)
    faces, certs = [], []
    for br in branches:
        fit = fit_rolling_ball(quadrics, radius, sides, br, tolerance)
        faces.append(BlendFace(fit.surface, "approximated", False, fit.across, fit.spine, tuple(fit.contacts),
                               None, None, bool(br.closed)))
        certs.append(fit.certificate)
    cert = Certificate(tolerance, max(c.bound for c in certs), max(c.measured for c in certs),
                       sum(c.samples for c in certs), certs[0].method).require()
    return RollingBallBlend(tuple(faces), cert, "general", radius, sides, None, {})
