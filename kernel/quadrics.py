"""Natural quadrics (plane, sphere, cylinder, cone, torus) in OpenCascade's parametrisation.

Every surface lives in a :class:`Frame` ``(O, X, Y, Z)`` (OCC's ``gp_Ax3``) and is parametrised
exactly as the matching ``Geom_*Surface`` built on that frame (``ElSLib``), with
``C(u) = cos u X + sin u Y``:

============  =====================================================  ==========================
type          ``S(u, v)``                                            natural range
============  =====================================================  ==========================
plane         ``O + u X + v Y``                                      R x R
cylinder      ``O + R C(u) + v Z``                                   [0, 2pi) x R
cone          ``O + v sin(a) C(u) + v cos(a) Z`` (O = apex)          [0, 2pi) x [0, inf)
sphere        ``O + R cos(v) C(u) + R sin(v) Z``                     [0, 2pi) x [-pi/2, pi/2]
torus         ``O + (R + r cos v) C(u) + r sin(v) Z``                [0, 2pi) x [0, 2pi)
============  =====================================================  ==========================

The cone is OCC's ``Geom_ConicalSurface(gp_Ax3, a, 0.0)``: location at the apex, reference
radius 0, so ``v`` is the distance from the apex along the generatrix (not the height); only the
nappe ``v >= 0`` (on the ``axis`` side of the apex) belongs to our cone, whereas OCC's is double.

A quadric given only by a point and an axis (the JOBS.md JSON) gets the frame OCC's
``gp_Ax3(P, V)`` / ``gp_Ax2(P, V)`` constructors compute (:func:`default_x_direction`), so its
``(u, v)`` agree with those of the OCC surface built from the same point and axis.

Outward normals follow JOBS.md, independently of the frame's handedness: plane ``normal`` (= Z),
sphere away from the centre, cylinder away from the axis, cone away from the axis, torus away
from the core circle.  In a right-handed frame this is ``S_u x S_v`` (OCC's natural normal) except
at singular points; in a left-handed frame (``Frame(direct=False)``, OCC's ``gp_Ax3`` with
``YReverse``) ``S_u x S_v`` points inward.

Surfaces of revolution share one scheme: in the meridian half-plane ``(rho, h)`` (distance from
the axis, height along Z) the generatrix is ``(a(v), b(v))`` and ``S(u, v) = O + a(v) C(u) + b(v) Z``.
Exact NURBS are the tensor product of the rational circle in ``u`` with the rational generatrix
in ``v``: ``P_ij = O + a_j (cx_i X + cy_i Y) + b_j Z`` and ``w_ij = w_i w_j`` (homogeneous
coordinates multiply), as OCCT's ``Convert_*ToBSplineSurface`` do.  Circular directions are
split into equal arcs of at most ``MAX_ARC`` = 120 degrees (``max_arc=`` chooses another limit;
``5*pi/6`` reproduces OCCT's span counts for trimmed ranges), knots at the OCC parameters of the
arc ends, interior multiplicity 2; a full turn is clamped and closed (7 poles) or, with
``periodic=True``, periodic (6 poles, as ``GeomConvert`` gives).
"""

from __future__ import annotations

import math
from numbers import Real
from typing import Any, NamedTuple, Sequence

import numpy as np

from .nurbs import NurbsCurve, NurbsSurface

__all__ = [
    "TWO_PI",
    "MAX_ARC",
    "default_x_direction",
    "Frame",
    "CircleArc",
    "circle_arc_nurbs",
    "Quadric",
    "Plane",
    "Sphere",
    "Cylinder",
    "Cone",
    "Torus",
    "quadric_from_dict",
]

TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi

MAX_ARC = TWO_PI / 3.0
"""Largest angle of one rational quadratic arc in :func:`circle_arc_nurbs` (120 degrees, middle
weight cos 60 = 1/2; a full circle is 3 arcs, 7 poles, as OCCT's ``Convert_CircleToBSplineCurve``
with ``Convert_TgtThetaOver2``)."""

_FULL_TOL = 1e-12  # relative tolerance for "this range is a full turn"
_ORTHO_TOL = 1e-9  # tolerance of Frame.from_axes on the orthonormality of given axes


# --------------------------------------------------------------------------- validation


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite (no NaN or infinity), got {x}")
    return x


def _vec3(value: Any, name: str) -> np.ndarray:
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be three numbers, got {value!r}")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be three numbers, got {value!r}") from None
    if arr.shape != (3,):
        raise ValueError(f"{name} must be three numbers, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or infinity), got {arr.tolist()}")
    return arr


def _normalised(arr: np.ndarray, name: str) -> np.ndarray:
    """``arr / |arr|`` computed as OCC's ``gp_Dir`` does (``sqrt(x*x + y*y + z*z)``)."""
    x, y, z = (float(c) for c in arr)
    scale = max(abs(x), abs(y), abs(z))
    if scale == 0.0:
        raise ValueError(f"{name} must not be a zero vector")
    if not 1e-150 < scale < 1e150:  # avoid under/overflow of the squares
        x, y, z = x / scale, y / scale, z / scale
    norm = math.sqrt(x * x + y * y + z * z)
    return np.array([x / norm, y / norm, z / norm])


def _direction(value: Any, name: str) -> np.ndarray:
    return _normalised(_vec3(value, name), name)


def _direction_kept(value: Any, name: str) -> np.ndarray:
    """Like :func:`_direction`, but a vector already unit within rounding is kept as it is."""
    arr = _vec3(value, name)
    if abs(float(np.dot(arr, arr)) - 1.0) <= 1e-15:
        return arr
    return _normalised(arr, name)


def _positive(value: Any, name: str) -> float:
    x = _number(value, name)
    if x <= 0.0:
        raise ValueError(f"{name} must be positive, got {x}")
    return x


def _points(points: Any) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.shape[-1:] != (3,):
        raise ValueError(f"points must have shape (..., 3), got {p.shape}")
    return p


def _range(value: Any, name: str) -> tuple[float, float]:
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair [start, end], got {value!r}") from None
    lo = _number(lo, f"{name}[0]")
    hi = _number(hi, f"{name}[1]")
    if not lo < hi:
        raise ValueError(f"{name} must be increasing (start < end), got [{lo}, {hi}]")
    return lo, hi


def _angle_range(value: Any, name: str) -> tuple[float, float]:
    lo, hi = _range(value, name)
    if hi - lo > TWO_PI * (1.0 + _FULL_TOL):
        raise ValueError(f"{name} spans {hi - lo} > 2*pi: a circular range is at most one full turn")
    return lo, hi


def _is_full_turn(span: float) -> bool:
    return abs(span - TWO_PI) <= _FULL_TOL * TWO_PI


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles mapped into [0, 2pi) (OCC's natural range of periodic parameters)."""
    a = np.mod(angle, TWO_PI)
    return np.where(a >= TWO_PI, 0.0, a)


def _trig_derivative(c: np.ndarray, s: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """k-th derivative of (cos t, sin t) given c = cos t, s = sin t (exact sign shuffles)."""
    k %= 4
    if k == 0:
        return c, s
    if k == 1:
        return -s, c
    if k == 2:
        return -c, -s
    return s, -c


def _check_order(order: Any) -> int:
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise ValueError(f"order must be a non-negative integer, got {order!r}")
    return int(order)


class _Frozen:
    """Immutability for the value types: attributes are set once in ``__init__``."""

    __slots__ = ()

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable; make a new one instead")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable")

    def _set(self, name: str, value: Any) -> None:
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
        object.__setattr__(self, name, value)


# --------------------------------------------------------------------------- frames


def default_x_direction(z_dir: Any) -> np.ndarray:
    """The X direction OCC's ``gp_Ax3(P, V)`` / ``gp_Ax2(P, V)`` choose for the main direction V.

    With ``(A, B, C) = V`` (unit): if ``|B| <= |A|`` and ``|B| <= |C|``:
    ``D = (-C, 0, A)`` if ``|A| > |C|`` else ``(C, 0, -A)``; elif ``|A| <= |B|`` and ``|A| <= |C|``:
    ``D = (0, -C, B)`` if ``|B| > |C|`` else ``(0, C, -B)``; else ``D = (-B, A, 0)`` if ``|A| > |B|``
    else ``(B, -A, 0)``; then ``X = D / |D|`` (D is orthogonal to V by construction).
    (``gp_Ax2`` re-orthogonalises D with ``V x (D x V)``, which differs from ``gp_Ax3`` by at most an
    ulp; this follows ``gp_Ax3``, the frame of ``Geom_*Surface``.)
    """
    return _default_x(_direction(z_dir, "z_dir"))


def _default_x(z: np.ndarray) -> np.ndarray:
    """:func:`default_x_direction` of an already unit vector (not normalised again)."""
    a, b, c = (float(t) for t in z)
    aa, ba, ca = abs(a), abs(b), abs(c)
    if ba <= aa and ba <= ca:
        d = (-c, 0.0, a) if aa > ca else (c, 0.0, -a)
    elif aa <= ba and aa <= ca:
        d = (0.0, -c, b) if ba > ca else (0.0, c, -b)
    else:
        d = (-b, a, 0.0) if aa > ba else (b, -a, 0.0)
    return _normalised(np.array(d), "x_dir")


class Frame(_Frozen):
    """An orthonormal frame ``(origin, X, Y, Z)``, right- or left-handed (OCC's ``gp_Ax3``).

    ``Frame(origin, z_dir, x_dir=None, direct=True)`` mirrors ``gp_Ax3(P, N, Vx)``:
    ``Z = N / |N|``; ``X = Z x (Vx x Z)`` normalised (Vx projected on the plane normal to Z;
    without ``x_dir`` the OCC default :func:`default_x_direction`); ``Y = Z x X``, or ``-(Z x X)``
    when ``direct`` is False (``gp_Ax3::YReverse``; then ``X x Y = -Z``).
    Use :meth:`from_axes` to adopt the axes of an existing OCC frame as they are.
    """

    __slots__ = ("origin", "x_dir", "y_dir", "z_dir")

    def __init__(self, origin: Any = (0.0, 0.0, 0.0), z_dir: Any = (0.0, 0.0, 1.0),
                 x_dir: Any = None, direct: bool = True):
        o = _vec3(origin, "origin")
        z = _direction(z_dir, "z_dir")
        if not isinstance(direct, (bool, np.bool_)):
            raise ValueError(f"direct must be true or false, got {direct!r}")
        if x_dir is None:
            x = _default_x(z)
        else:
            xv = _direction(x_dir, "x_dir")
            c = np.cross(xv, z)
            if np.linalg.norm(c) <= 1e-12:
                raise ValueError(f"x_dir {np.asarray(x_dir, dtype=float).tolist()} is parallel to the axis "
                                 f"{z.tolist()}; it must have a component orthogonal to it")
            x = _normalised(np.cross(z, c), "x_dir")
        y = _normalised(np.cross(z, x), "y_dir")
        if not direct:
            y = -y
        self._set("origin", o)
        self._set("x_dir", x)
        self._set("y_dir", y)
        self._set("z_dir", z)

    @classmethod
    def from_axes(cls, origin: Any, x_dir: Any, y_dir: Any, z_dir: Any) -> "Frame":
        """A frame from three given axes (e.g. read from an OCC ``gp_Ax3``), which must be
        orthonormal within 1e-9; they are normalised (unless unit within rounding: then kept bit
        for bit, so OCC's axes give OCC's parametrisation exactly), not re-orthogonalised."""
        o = _vec3(origin, "origin")
        x, y, z = (_direction_kept(v, n) for v, n in ((x_dir, "x_dir"), (y_dir, "y_dir"), (z_dir, "z_dir")))
        pairs = ((("x_dir", x), ("y_dir", y)), (("x_dir", x), ("z_dir", z)), (("y_dir", y), ("z_dir", z)))
        for (n1, a), (n2, b) in pairs:
            dot = float(np.dot(a, b))
            if abs(dot) > _ORTHO_TOL:
                raise ValueError(f"{n1} and {n2} must be orthogonal, their unit vectors have dot product {dot}")
        frame = cls.__new__(cls)
        frame._set("origin", o)
        frame._set("x_dir", x)
        frame._set("y_dir", y)
        frame._set("z_dir", z)
        return frame

    @property
    def direct(self) -> bool:
        """True for a right-handed frame (``X x Y = Z``)."""
        return bool(np.dot(np.cross(self.x_dir, self.y_dir), self.z_dir) > 0.0)

    @property
    def matrix(self) -> np.ndarray:
        """Rows X, Y, Z: ``local = matrix @ (p - origin)``."""
        return np.stack([self.x_dir, self.y_dir, self.z_dir])

    def to_local(self, points: Any) -> np.ndarray:
        """Coordinates ``((p - O).X, (p - O).Y, (p - O).Z)`` of points of shape (..., 3)."""
        return (_points(points) - self.origin) @ self.matrix.T

    def to_world(self, local: Any) -> np.ndarray:
        """Points ``O + x X + y Y + z Z`` from local coordinates of shape (..., 3)."""
        return self.origin + np.asarray(local, dtype=float) @ self.matrix

    def moved(self, origin: Any) -> "Frame":
        """The same axes at another origin."""
        return Frame.from_axes(origin, self.x_dir, self.y_dir, self.z_dir)

    def _key(self) -> tuple:
        return tuple(np.concatenate([self.origin, self.x_dir, self.y_dir, self.z_dir]).tolist())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Frame) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        hand = "" if self.direct else ", direct=False"
        return (f"Frame(origin={self.origin.tolist()}, z_dir={self.z_dir.tolist()}, "
                f"x_dir={self.x_dir.tolist()}{hand})")


# --------------------------------------------------------------------------- circle arcs


class CircleArc(NamedTuple):
    """Exact rational quadratic B-spline of ``(cos t, sin t)`` for t in ``[knots[0], knots[-1]]``.

    Degree 2; ``knots`` are the angles of the arc ends (equally spaced), ``mults`` are
    ``[3, 2, ..., 2, 3]`` (``[2, ..., 2]`` when ``periodic``).  Pole ``2k`` is
    ``(cos t_k, sin t_k)`` with weight 1, pole ``2k+1`` is ``(cos m, sin m) / cos h`` with weight
    ``cos h``, ``m = (t_k + t_(k+1)) / 2``, ``h = (t_(k+1) - t_k) / 2``.  At each knot the curve is the
    point at that angle; between knots the rational parameter is not the angle.
    """

    knots: np.ndarray
    mults: np.ndarray
    poles: np.ndarray  # (n, 2) Cartesian
    weights: np.ndarray  # (n,)
    periodic: bool

    @property
    def homogeneous(self) -> np.ndarray:
        """Homogeneous poles ``(w x, w y, w)``, shape (n, 3)."""
        return np.hstack([self.poles * self.weights[:, None], self.weights[:, None]])

    @property
    def is_full(self) -> bool:
        return _is_full_turn(float(self.knots[-1] - self.knots[0]))

    def curve(self) -> NurbsCurve:
        """The arc as a 2-D :class:`NurbsCurve`."""
        return NurbsCurve(2, self.knots, self.mults, self.poles, self.weights, self.periodic)

    def as_periodic(self) -> "CircleArc":
        """The periodic form of a full circle (last pole dropped, end multiplicities 2)."""
        if self.periodic:
            return self
        if not self.is_full:
            raise ValueError("only a full circle (a 2*pi range) has a periodic form")
        mults = self.mults.copy()
        mults[0] = mults[-1] = 2
        return CircleArc(self.knots, mults, self.poles[:-1], self.weights[:-1], True)


def circle_arc_nurbs(theta0: float, theta1: float, max_arc: float = MAX_ARC,
                     periodic: bool = False) -> CircleArc:
    """The exact rational quadratic arc of the unit circle from angle ``theta0`` to ``theta1``.

    The range (``0 < theta1 - theta0 <= 2 pi``) is split into ``n = ceil((theta1 - theta0) / max_arc)``
    equal arcs (``max_arc`` in (0, pi), default 120 degrees) with knots at their end angles and
    interior multiplicity 2 (C0, G1 joins), ``2n + 1`` poles, weights ``1, cos h, 1, ..., 1``:
    see :class:`CircleArc`.  For a full turn the last pole is set exactly equal to the first (a
    closed seam); ``periodic=True`` returns the periodic form (full turns only).
    Poles in another frame or scale: ``P = centre + r (x X + y Y)`` with the same weights.
    """
    t0 = _number(theta0, "theta0")
    t1 = _number(theta1, "theta1")
    max_arc = _number(max_arc, "max_arc")
    if not 0.0 < max_arc < math.pi:
        raise ValueError(f"max_arc must be in (0, pi), got {max_arc}")
    t0, t1 = _angle_range((t0, t1), "arc range [theta0, theta1]")
    span = t1 - t0
    n = max(1, math.ceil(span / max_arc * (1.0 - 1e-12)))
    knots = np.linspace(t0, t1, n + 1)
    knots[0], knots[-1] = t0, t1
    half = 0.5 * (knots[1:] - knots[:-1])
    mid = 0.5 * (knots[1:] + knots[:-1])
    ch = np.cos(half)
    poles = np.empty((2 * n + 1, 2))
    poles[0::2, 0] = np.cos(knots)
    poles[0::2, 1] = np.sin(knots)
    poles[1::2, 0] = np.cos(mid) / ch
    poles[1::2, 1] = np.sin(mid) / ch
    weights = np.ones(2 * n + 1)
    weights[1::2] = ch
    mults = np.full(n + 1, 2, dtype=int)
    mults[0] = mults[-1] = 3
    full = _is_full_turn(span)
    if full:
        poles[-1] = poles[0]
    for arr in (knots, mults, poles, weights):
        arr.setflags(write=False)
    arc = CircleArc(knots, mults, poles, weights, False)
    if periodic:
        arc = arc.as_periodic()
    return arc


class _Profile(NamedTuple):
    """A rational generatrix ``(a(v), b(v))`` in the meridian half-plane, as a B-spline."""

    degree: int
    knots: np.ndarray
    mults: np.ndarray
    poles: np.ndarray  # (n, 2): (a_j, b_j)
    weights: np.ndarray
    periodic: bool


def _line_profile(v0: float, v1: float, a: tuple[float, float], b: tuple[float, float]) -> _Profile:
    """Degree-1 generatrix ``(a0 + a1 v, b0 + b1 v)`` on [v0, v1]."""
    poles = np.array([[a[0] + a[1] * v0, b[0] + b[1] * v0], [a[0] + a[1] * v1, b[0] + b[1] * v1]])
    return _Profile(1, np.array([v0, v1]), np.array([2, 2]), poles, np.ones(2), False)


# --------------------------------------------------------------------------- quadrics


class Quadric(_Frozen):
    """Base of the five natural quadrics: a :class:`Frame` plus shape numbers.

    Common methods: ``point(u, v)``, ``derivatives(u, v, order)``, ``normal_at(u, v)``,
    ``normal(points)``, ``signed_distance(points)``, ``closest_point(points)``, ``offset(d)``,
    ``to_nurbs(u_range, v_range)``, ``to_dict()``.  All are vectorised over arrays.
    """

    __slots__ = ("frame",)
    kind: str = ""
    natural_bounds: tuple[tuple[float, float], tuple[float, float]]

    # -- parametrisation
    def derivatives(self, u: Any, v: Any, order: int = 1) -> np.ndarray:
        """Partial derivatives ``D[k, l] = d^(k+l) S / du^k dv^l`` for k, l <= order, of shape
        ``(order + 1, order + 1) + broadcast(u, v).shape + (3,)`` (as ``NurbsSurface.derivatives``)."""
        raise NotImplementedError

    def point(self, u: Any, v: Any) -> np.ndarray:
        """``S(u, v)``, shape ``broadcast(u, v).shape + (3,)``."""
        return self.derivatives(u, v, 0)[0, 0]

    __call__ = point

    def normal_at(self, u: Any, v: Any) -> np.ndarray:
        """Outward unit normal at parameters (u, v), defined also at singular points."""
        raise NotImplementedError

    # -- distance queries
    def signed_distance(self, points: Any) -> np.ndarray:
        """Exact signed distance to the surface, positive on the outward side; shape (...)."""
        return self._project(_points(points))[0]

    def normal(self, points: Any) -> np.ndarray:
        """Outward unit normal at the closest surface point of each point (the gradient of the
        signed distance where it is smooth); shape (..., 3)."""
        return self._project(_points(points))[1]

    def closest_point(self, points: Any) -> tuple[np.ndarray, np.ndarray]:
        """Closest surface points (..., 3) and their OCC parameters (..., 2) as ``(u, v)``;
        periodic parameters in [0, 2pi)."""
        _, _, foot, uv = self._project(_points(points))
        return foot, uv

    def _project(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    # -- equality, repr
    def _scalars(self) -> tuple:
        raise NotImplementedError

    def _key(self) -> tuple:
        return (self.kind, self.frame._key(), self._scalars())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Quadric) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def _frame_extras(self, default_axis: Any = None) -> dict:
        """JSON fields beyond JOBS.md needed to reproduce a non-default frame."""
        f = self.frame
        out: dict = {}
        if default_axis is not None and not np.array_equal(f.z_dir, default_axis):
            out["axis"] = f.z_dir.tolist()
        if np.max(np.abs(f.x_dir - _default_x(f.z_dir))) > 1e-15:
            out["x_dir"] = f.x_dir.tolist()
        if not f.direct:
            out["direct"] = False
        return out

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={v!r}" for k, v in self.to_dict().items() if k != "type")
        return f"{type(self).__name__}({fields})"

    def to_dict(self) -> dict:
        raise NotImplementedError


class Plane(Quadric):
    """The plane ``S(u, v) = O + u X + v Y`` (OCC ``Geom_Plane``); outward normal ``Z = normal``.

    Signed distance ``(p - O).Z``; closest point ``p - ((p - O).Z) Z`` at ``u = (p - O).X``,
    ``v = (p - O).Y``.
    """

    __slots__ = ()
    kind = "plane"
    natural_bounds = ((-math.inf, math.inf), (-math.inf, math.inf))

    def __init__(self, origin: Any, normal: Any, x_dir: Any = None, *, direct: bool = True):
        _direction(normal, "normal")
        self._set("frame", Frame(origin, normal, x_dir, direct))

    @classmethod
    def from_frame(cls, frame: Frame) -> "Plane":
        obj = cls.__new__(cls)
        obj._set("frame", _check_frame(frame))
        return obj

    @property
    def origin(self) -> np.ndarray:
        return self.frame.origin

    @property
    def normal_dir(self) -> np.ndarray:
        """The unit normal (the JSON ``normal``)."""
        return self.frame.z_dir

    def _scalars(self) -> tuple:
        return ()

    def derivatives(self, u: Any, v: Any, order: int = 1) -> np.ndarray:
        order = _check_order(order)
        u, v = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(v, dtype=float))
        f = self.frame
        out = np.zeros((order + 1, order + 1) + u.shape + (3,))
        out[0, 0] = f.origin + u[..., None] * f.x_dir + v[..., None] * f.y_dir
        if order >= 1:
            out[1, 0] = f.x_dir
            out[0, 1] = f.y_dir
        return out

    def normal_at(self, u: Any, v: Any) -> np.ndarray:
        u, v = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(v, dtype=float))
        return np.broadcast_to(self.frame.z_dir, u.shape + (3,)).copy()

    def _project(self, p):
        f = self.frame
        q = (p - f.origin) @ f.matrix.T
        sd = q[..., 2]
        foot = p - sd[..., None] * f.z_dir
        nrm = np.broadcast_to(f.z_dir, p.shape).copy()
        return sd, nrm, foot, q[..., :2].copy()

    def offset(self, d: float) -> "Plane":
        """The parallel plane at signed distance d: origin moved by ``d * normal`` (same axes)."""
        d = _number(d, "offset")
        return Plane.from_frame(self.frame.moved(self.frame.origin + d * self.frame.z_dir))

    def to_nurbs(self, u_range: Sequence[float], v_range: Sequence[float],
                 periodic: bool = False, max_arc: float = MAX_ARC) -> NurbsSurface:
        """Bilinear patch: degree (1, 1), 2 x 2 poles ``O + u_i X + v_j Y``, no weights
        (polynomial).  Both ranges are required and finite (``max_arc`` is unused)."""
        if u_range is None or v_range is None:
            raise ValueError("a plane is unbounded: u_range and v_range are required")
        u0, u1 = _range(u_range, "u_range")
        v0, v1 = _range(v_range, "v_range")
        if periodic:
            raise ValueError("periodic: a plane has no periodic direction")
        f = self.frame
        uu = np.array([u0, u1])[:, None, None]
        vv = np.array([v0, v1])[None, :, None]
        poles = f.origin + uu * f.x_dir + vv * f.y_dir
        return NurbsSurface((1, 1), [u0, u1], [2, 2], [v0, v1], [2, 2], poles, None)

    def to_dict(self) -> dict:
        return {"type": "plane", "origin": self.frame.origin.tolist(), "normal": self.frame.z_dir.tolist(),
                **self._frame_extras()}


def _check_frame(frame: Any) -> Frame:
    if not isinstance(frame, Frame):
        raise ValueError(f"frame must be a Frame, got {type(frame).__name__}")
    return frame


class _Revolution(Quadric):
    """Surfaces ``S(u, v) = O + a(v) C(u) + b(v) Z`` with ``C(u) = cos u X + sin u Y``."""

    __slots__ = ()

    # subclasses: generatrix and its derivatives, meridian projection, generatrix as NURBS
    def _generatrix(self, v: np.ndarray, order: int) -> tuple[list, list]:
        raise NotImplementedError

    def _meridian_normal(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def _meridian_project(self, rho, h):
        """(signed distance, normal (n_rho, n_h), foot (rho_f, h_f), v) in the half-plane rho >= 0."""
        raise NotImplementedError

    def _profile(self, v_range: Any, periodic: bool, max_arc: float) -> _Profile:
        """The generatrix on ``v_range`` (periodic form only if asked and it is a full turn)."""
        raise NotImplementedError

    def derivatives(self, u: Any, v: Any, order: int = 1) -> np.ndarray:
        """``D[k, l] = a^(l)(v) C^(k)(u) + [k = 0] b^(l)(v) Z (+ O for k = l = 0)``, with
        ``C^(k)`` the k-th derivative of ``cos u X + sin u Y``."""
        order = _check_order(order)
        u, v = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(v, dtype=float))
        f = self.frame
        c, s = np.cos(u), np.sin(u)
        a, b = self._generatrix(v, order)
        out = np.empty((order + 1, order + 1) + u.shape + (3,))
        for k in range(order + 1):
            ck, sk = _trig_derivative(c, s, k)
            circ = ck[..., None] * f.x_dir + sk[..., None] * f.y_dir
            for l in range(order + 1):
                out[k, l] = np.broadcast_to(a[l], u.shape)[..., None] * circ
                if k == 0:
                    out[k, l] += np.broadcast_to(b[l], u.shape)[..., None] * f.z_dir
        out[0, 0] += f.origin
        return out

    def normal_at(self, u: Any, v: Any) -> np.ndarray:
        u, v = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(v, dtype=float))
        f = self.frame
        nr, nh = self._meridian_normal(v)
        nr = np.broadcast_to(nr, u.shape)[..., None]
        nh = np.broadcast_to(nh, u.shape)[..., None]
        return nr * (np.cos(u)[..., None] * f.x_dir + np.sin(u)[..., None] * f.y_dir) + nh * f.z_dir

    def _project(self, p):
        f = self.frame
        q = (p - f.origin) @ f.matrix.T
        x, y, h = q[..., 0], q[..., 1], q[..., 2]
        rho = np.hypot(x, y)
        on_axis = rho == 0.0
        rs = np.where(on_axis, 1.0, rho)
        cx = np.where(on_axis, 1.0, x / rs)  # unit radial direction; X on the axis (u = 0)
        cy = np.where(on_axis, 0.0, y / rs)
        u = _wrap(np.arctan2(cy, cx))
        sd, (nr, nh), (rf, hf), v = self._meridian_project(rho, h)
        radial = cx[..., None] * f.x_dir + cy[..., None] * f.y_dir
        nrm = nr[..., None] * radial + nh[..., None] * f.z_dir
        foot = f.origin + rf[..., None] * radial + hf[..., None] * f.z_dir
        return sd, nrm, foot, np.stack([u, v], axis=-1)

    def to_nurbs(self, u_range: Sequence[float] | None = None, v_range: Sequence[float] | None = None,
                 periodic: bool = False, max_arc: float = MAX_ARC) -> NurbsSurface:
        """Exact rational NURBS of the patch ``u_range x v_range`` in OCC's parametrisation.

        ``u``: :func:`circle_arc_nurbs` (degree 2, arcs of at most 120 degrees, knots at the arc-end
        angles, interior multiplicity 2); ``v``: the generatrix (degree 1 for a line, else degree 2
        arcs likewise).  ``P_ij = O + a_j (cx_i X + cy_i Y) + b_j Z``, ``w_ij = w_i w_j``.  At every
        knot pair the NURBS point is the analytic point at those parameters; between knots the
        parameters differ (the rational circle is not arc-length).  A full turn (range 2 pi) gives a
        closed, clamped direction with its seam at the range start, or the periodic form with
        ``periodic=True``.  ``u_range`` defaults to [0, 2pi].  ``max_arc`` is the largest arc per
        span (default 120 degrees; ``5*pi/6`` gives OCCT's span counts for trimmed ranges,
        whose ``Convert_*`` use ``trunc(1.2 * range / pi) + 1`` spans).
        """
        u0, u1 = (0.0, TWO_PI) if u_range is None else _angle_range(u_range, "u_range")
        if not isinstance(periodic, (bool, np.bool_)):
            raise ValueError(f"periodic must be true or false, got {periodic!r}")
        arc = circle_arc_nurbs(u0, u1, max_arc)
        prof = self._profile(v_range, bool(periodic), max_arc)
        if periodic:
            if not arc.is_full and not prof.periodic:
                raise ValueError("periodic=True needs a full turn (a 2*pi range) in u (or in v for a torus)")
            if arc.is_full:
                arc = arc.as_periodic()
        f = self.frame
        circ = arc.poles[:, 0, None] * f.x_dir + arc.poles[:, 1, None] * f.y_dir  # (nu, 3)
        poles = (f.origin + prof.poles[None, :, 0, None] * circ[:, None, :]
                 + prof.poles[None, :, 1, None] * f.z_dir)
        weights = arc.weights[:, None] * prof.weights[None, :]
        return NurbsSurface((2, prof.degree), arc.knots, arc.mults, prof.knots, prof.mults, poles, weights,
                            (arc.periodic, prof.periodic))


def _arc_profile(v0: float, v1: float, centre: tuple[float, float], r: float, periodic: bool,
                 max_arc: float) -> _Profile:
    """Generatrix ``centre + r (cos v, sin v)`` on [v0, v1] (periodic form if asked and full)."""
    arc = circle_arc_nurbs(v0, v1, max_arc)
    if periodic and arc.is_full:
        arc = arc.as_periodic()
    poles = np.array(centre) + r * arc.poles
    return _Profile(2, arc.knots, arc.mults, poles, arc.weights, arc.periodic)


class Cylinder(_Revolution):
    """The cylinder ``S(u, v) = O + R (cos u X + sin u Y) + v Z`` (OCC ``Geom_CylindricalSurface``).

    Meridian: ``(a, b) = (R, v)``.  Signed distance ``rho - R`` (``rho`` the distance from the
    axis); closest point at ``u = atan2(y, x)``, ``v = h`` (on the axis: u = 0).
    """

    __slots__ = ("radius",)
    kind = "cylinder"
    natural_bounds = ((0.0, TWO_PI), (-math.inf, math.inf))

    def __init__(self, origin: Any, axis: Any, radius: float, x_dir: Any = None, *, direct: bool = True):
        _direction(axis, "axis")
        frame = Frame(origin, axis, x_dir, direct)
        self._set("frame", frame)
        self._set("radius", _positive(radius, "radius"))

    @classmethod
    def from_frame(cls, frame: Frame, radius: float) -> "Cylinder":
        obj = cls.__new__(cls)
        obj._set("frame", _check_frame(frame))
        obj._set("radius", _positive(radius, "radius"))
        return obj

    @property
    def origin(self) -> np.ndarray:
        return self.frame.origin

    @property
    def axis(self) -> np.ndarray:
        return self.frame.z_dir

    def _scalars(self) -> tuple:
        return (self.radius,)

    def _generatrix(self, v, order):
        zero = np.zeros_like(v)
        a = [np.full_like(v, self.radius)] + [zero] * order
        b = [v] + ([np.ones_like(v)] if order >= 1 else []) + [zero] * max(order - 1, 0)
        return a, b

    def _meridian_normal(self, v):
        return np.ones_like(v), np.zeros_like(v)

    def _meridian_project(self, rho, h):
        one = np.ones_like(rho)
        return rho - self.radius, (one, np.zeros_like(rho)), (self.radius * one, h.copy()), h.copy()

    def _profile(self, v_range, periodic, max_arc):
        if v_range is None:
            raise ValueError("v_range is required: a cylinder is infinite along its axis")
        v0, v1 = _range(v_range, "v_range")
        return _line_profile(v0, v1, (self.radius, 0.0), (0.0, 1.0))

    def offset(self, d: float) -> "Cylinder":
        """The coaxial cylinder of radius ``R + d`` (same frame and (u, v)); needs ``d > -R``."""
        d = _number(d, "offset")
        r = self.radius + d
        if not r > 0.0:
            raise ValueError(f"offset {d} would make the radius {r} <= 0; offsets must be greater than "
                             f"{-self.radius}")
        return Cylinder.from_frame(self.frame, r)

    def to_dict(self) -> dict:
        return {"type": "cylinder", "origin": self.frame.origin.tolist(), "axis": self.frame.z_dir.tolist(),
                "radius": self.radius, **self._frame_extras()}


class Cone(_Revolution):
    """The cone nappe ``S(u, v) = O + v sin(a) (cos u X + sin u Y) + v cos(a) Z``, ``v >= 0``.

    OCC ``Geom_ConicalSurface(gp_Ax3(apex, axis), a, 0.0)``: location at the apex, reference
    radius 0, ``v`` = distance from the apex along the generatrix.  ``axis`` points into the
    opening, ``0 < a < pi/2``.  Only the nappe ``v >= 0`` is the surface (OCC's is double).

    Meridian: with ``t = rho sin a + h cos a`` and ``s = rho cos a - h sin a``: if ``t >= 0`` the
    closest point is on the generatrix at ``v = t`` and the signed distance is ``s``; else (behind
    the apex, in its polar cone) the closest point is the apex and the signed distance is
    ``+|p - apex|`` (outside).  Outward normal ``cos(a) rho_hat - sin(a) Z`` (at the apex:
    that of the generatrix u = 0, or ``(p - apex)/|p - apex|`` from behind).

    A cone of OCC with ``RefRadius R0 != 0`` and ``SemiAngle a > 0`` at location L is this cone with
    apex ``L - (R0 / tan a) Z`` and ``v = v_occ + R0 / sin a``; a negative ``SemiAngle`` flips Z
    (and the frame's handedness) and the sign of v: see :meth:`from_occ`.
    """

    __slots__ = ("half_angle", "_sin", "_cos")
    kind = "cone"
    natural_bounds = ((0.0, TWO_PI), (0.0, math.inf))

    def __init__(self, apex: Any, axis: Any, half_angle: float, x_dir: Any = None, *, direct: bool = True):
        _vec3(apex, "apex")
        _direction(axis, "axis")
        frame = Frame(apex, axis, x_dir, direct)
        self._init(frame, half_angle)

    def _init(self, frame: Frame, half_angle: float) -> None:
        a = _number(half_angle, "half_angle")
        if not 0.0 < a < HALF_PI:
            raise ValueError(f"half_angle must be in (0, pi/2) radians, got {a}")
        self._set("frame", frame)
        self._set("half_angle", a)
        self._set("_sin", math.sin(a))
        self._set("_cos", math.cos(a))

    @classmethod
    def from_frame(cls, frame: Frame, half_angle: float) -> "Cone":
        """Cone with apex at ``frame.origin`` opening along ``frame.z_dir``."""
        obj = cls.__new__(cls)
        obj._init(_check_frame(frame), half_angle)
        return obj

    @classmethod
    def from_occ(cls, frame: Frame, semi_angle: float, ref_radius: float = 0.0) -> tuple["Cone", tuple[float, float]]:
        """The nappe of OCC's ``Geom_ConicalSurface(frame, semi_angle, ref_radius)`` that its
        parameters ``v`` lie on, and the map ``(k, c)`` of its parameters to ours: OCC's
        ``S_occ(u, v) = L + (R0 + v sin a) C(u) + v cos a Z`` equals ``cone.point(u, k v + c)``.

        ``a > 0``: apex ``L - (R0 / tan a) Z``, same axes, ``k = 1``, ``c = R0 / sin a``.
        ``a < 0``: the cone opens along ``-Z``: apex ``L + (R0 / tan|a|) Z``, axes ``(X, Y, -Z)`` (the
        handedness flips), ``k = -1``, ``c = R0 / sin|a|``.  OCC's ``v`` with ``k v + c < 0`` are on
        the other nappe, which is not part of the returned cone.
        """
        frame = _check_frame(frame)
        a = _number(semi_angle, "semi_angle")
        r0 = _number(ref_radius, "ref_radius")
        if r0 < 0.0:
            raise ValueError(f"ref_radius must be >= 0 (as OCC requires), got {r0}")
        if not 0.0 < abs(a) < HALF_PI:
            raise ValueError(f"semi_angle must be in (-pi/2, pi/2) and not 0, got {a}")
        f = frame
        if a > 0.0:
            apex = f.origin - (r0 / math.tan(a)) * f.z_dir
            cone = cls.from_frame(f.moved(apex), a)
            return cone, (1.0, r0 / math.sin(a))
        b = -a
        apex = f.origin + (r0 / math.tan(b)) * f.z_dir
        cone = cls.from_frame(Frame.from_axes(apex, f.x_dir, f.y_dir, -f.z_dir), b)
        return cone, (-1.0, r0 / math.sin(b))

    @property
    def apex(self) -> np.ndarray:
        return self.frame.origin

    @property
    def axis(self) -> np.ndarray:
        return self.frame.z_dir

    def _scalars(self) -> tuple:
        return (self.half_angle,)

    def _generatrix(self, v, order):
        zero = np.zeros_like(v)
        a = [v * self._sin] + ([np.full_like(v, self._sin)] if order >= 1 else []) + [zero] * max(order - 1, 0)
        b = [v * self._cos] + ([np.full_like(v, self._cos)] if order >= 1 else []) + [zero] * max(order - 1, 0)
        return a, b

    def _meridian_normal(self, v):
        return np.full_like(v, self._cos), np.full_like(v, -self._sin)

    def _meridian_project(self, rho, h):
        sa, ca = self._sin, self._cos
        t = rho * sa + h * ca
        s = rho * ca - h * sa
        on = t >= 0.0
        d = np.hypot(rho, h)
        ds = np.where(on, 1.0, d)  # d > 0 wherever t < 0
        sd = np.where(on, s, d)
        nr = np.where(on, ca, rho / ds)
        nh = np.where(on, -sa, h / ds)
        tv = np.where(on, t, 0.0)
        return sd, (nr, nh), (tv * sa, tv * ca), tv

    def _profile(self, v_range, periodic, max_arc):
        if v_range is None:
            raise ValueError("v_range is required: a cone is infinite along its axis")
        v0, v1 = _range(v_range, "v_range")
        if v0 < 0.0:
            raise ValueError(f"v_range must lie in [0, inf) (the nappe on the axis side of the apex), got "
                             f"[{v0}, {v1}]")
        return _line_profile(v0, v1, (0.0, self._sin), (0.0, self._cos))

    def offset(self, d: float) -> "Cone":
        """The cone of the same half angle with apex moved by ``-d / sin(a)`` along the axis.

        Point (u, v) moves to (u, v + d cot a) of the new cone (``S + d N``).  For ``d < 0`` the new
        nappe is exactly the level set {signed distance = d}; for ``d > 0`` that level set also has
        a spherical cap of radius d about the old apex, where the new nappe (near its apex) is not at
        distance d.  Any finite d is allowed.
        """
        d = _number(d, "offset")
        f = self.frame
        return Cone.from_frame(f.moved(f.origin - (d / self._sin) * f.z_dir), self.half_angle)

    def to_dict(self) -> dict:
        return {"type": "cone", "apex": self.frame.origin.tolist(), "axis": self.frame.z_dir.tolist(),
                "half_angle": self.half_angle, **self._frame_extras()}


class Sphere(_Revolution):
    """The sphere ``S(u, v) = O + R cos v (cos u X + sin u Y) + R sin v Z`` (OCC
    ``Geom_SphericalSurface``), u the longitude, v in [-pi/2, pi/2] the latitude.

    Meridian: ``(a, b) = R (cos v, sin v)``.  Signed distance ``|p - O| - R``; closest point
    ``O + R (p - O)/|p - O|`` at ``u = atan2(y, x)``, ``v = atan2(h, rho)`` (at the centre: u = v = 0).
    """

    __slots__ = ("radius",)
    kind = "sphere"
    natural_bounds = ((0.0, TWO_PI), (-HALF_PI, HALF_PI))

    def __init__(self, center: Any, radius: float, axis: Any = (0.0, 0.0, 1.0), x_dir: Any = None, *,
                 direct: bool = True):
        _vec3(center, "center")
        _direction(axis, "axis")
        frame = Frame(center, axis, x_dir, direct)
        self._set("frame", frame)
        self._set("radius", _positive(radius, "radius"))

    @classmethod
    def from_frame(cls, frame: Frame, radius: float) -> "Sphere":
        obj = cls.__new__(cls)
        obj._set("frame", _check_frame(frame))
        obj._set("radius", _positive(radius, "radius"))
        return obj

    @property
    def center(self) -> np.ndarray:
        return self.frame.origin

    @property
    def axis(self) -> np.ndarray:
        return self.frame.z_dir

    def _scalars(self) -> tuple:
        return (self.radius,)

    def _generatrix(self, v, order):
        c, s = np.cos(v), np.sin(v)
        a, b = [], []
        for l in range(order + 1):
            cl, sl = _trig_derivative(c, s, l)
            a.append(self.radius * cl)
            b.append(self.radius * sl)
        return a, b

    def _meridian_normal(self, v):
        return np.cos(v), np.sin(v)

    def _meridian_project(self, rho, h):
        d = np.hypot(rho, h)
        zero = d == 0.0
        ds = np.where(zero, 1.0, d)
        nr = np.where(zero, 1.0, rho / ds)
        nh = np.where(zero, 0.0, h / ds)
        v = np.arctan2(nh, nr)
        return d - self.radius, (nr, nh), (self.radius * nr, self.radius * nh), v

    def _profile(self, v_range, periodic, max_arc):
        v0, v1 = (-HALF_PI, HALF_PI) if v_range is None else _range(v_range, "v_range")
        if v0 < -HALF_PI or v1 > HALF_PI:
            raise ValueError(f"v_range must lie in [-pi/2, pi/2] (the latitude), got [{v0}, {v1}]")
        prof = _arc_profile(v0, v1, (0.0, 0.0), self.radius, False, max_arc)
        poles = prof.poles.copy()
        if v0 == -HALF_PI:  # collapse the cap rows exactly (cos(pi/2) is 6e-17 in floating point)
            poles[0] = (0.0, -self.radius)
        if v1 == HALF_PI:
            poles[-1] = (0.0, self.radius)
        return prof._replace(poles=poles)

    def to_nurbs(self, u_range=None, v_range=None, periodic=False, max_arc=MAX_ARC) -> NurbsSurface:
        """As :meth:`_Revolution.to_nurbs`; ``v_range`` within [-pi/2, pi/2] (default the whole
        sphere: a full turn is 3 arcs of 120 degrees in u, 2 arcs of 90 degrees in v, 7 x 5 poles);
        at v = +-pi/2 the pole row collapses to the pole point."""
        return super().to_nurbs(u_range, v_range, periodic, max_arc)

    def offset(self, d: float) -> "Sphere":
        """The concentric sphere of radius ``R + d`` (same frame and (u, v)); needs ``d > -R``."""
        d = _number(d, "offset")
        r = self.radius + d
        if not r > 0.0:
            raise ValueError(f"offset {d} would make the radius {r} <= 0; offsets must be greater than "
                             f"{-self.radius}")
        return Sphere.from_frame(self.frame, r)

    def to_dict(self) -> dict:
        return {"type": "sphere", "center": self.frame.origin.tolist(), "radius": self.radius,
                **self._frame_extras(default_axis=(0.0, 0.0, 1.0))}


class Torus(_Revolution):
    """The ring torus ``S(u, v) = O + (R + r cos v)(cos u X + sin u Y) + r sin v Z`` (OCC
    ``Geom_ToroidalSurface``), ``0 < r < R``; v = 0 on the outer equator.

    Meridian: ``(a, b) = (R + r cos v, r sin v)``.  Signed distance ``|p - core| - r`` with
    ``|p - core| = hypot(rho - R, h)`` (exact: the torus is the tube of radius r about the core
    circle); closest point at ``u = atan2(y, x)``, ``v = atan2(h, rho - R)`` in [0, 2pi)
    (on the axis: u = 0; on the core circle: v = 0).
    """

    __slots__ = ("major_radius", "minor_radius")
    kind = "torus"
    natural_bounds = ((0.0, TWO_PI), (0.0, TWO_PI))

    def __init__(self, center: Any, axis: Any, major_radius: float, minor_radius: float, x_dir: Any = None,
                 *, direct: bool = True):
        _vec3(center, "center")
        _direction(axis, "axis")
        frame = Frame(center, axis, x_dir, direct)
        self._init(frame, major_radius, minor_radius)

    def _init(self, frame: Frame, major_radius: float, minor_radius: float) -> None:
        big = _positive(major_radius, "major_radius")
        small = _positive(minor_radius, "minor_radius")
        if not small < big:
            raise ValueError(f"minor_radius must be smaller than major_radius (a ring torus), got minor "
                             f"{small} >= major {big}")
        self._set("frame", frame)
        self._set("major_radius", big)
        self._set("minor_radius", small)

    @classmethod
    def from_frame(cls, frame: Frame, major_radius: float, minor_radius: float) -> "Torus":
        obj = cls.__new__(cls)
        obj._init(_check_frame(frame), major_radius, minor_radius)
        return obj

    @property
    def center(self) -> np.ndarray:
        return self.frame.origin

    @property
    def axis(self) -> np.ndarray:
        return self.frame.z_dir

    def _scalars(self) -> tuple:
        return (self.major_radius, self.minor_radius)

    def _generatrix(self, v, order):
        c, s = np.cos(v), np.sin(v)
        r = self.minor_radius
        a, b = [], []
        for l in range(order + 1):
            cl, sl = _trig_derivative(c, s, l)
            a.append(r * cl + (self.major_radius if l == 0 else 0.0))
            b.append(r * sl)
        return a, b

    def _meridian_normal(self, v):
        return np.cos(v), np.sin(v)

    def _meridian_project(self, rho, h):
        dr = rho - self.major_radius
        d = np.hypot(dr, h)
        zero = d == 0.0
        ds = np.where(zero, 1.0, d)
        nr = np.where(zero, 1.0, dr / ds)
        nh = np.where(zero, 0.0, h / ds)
        v = _wrap(np.arctan2(nh, nr))
        r = self.minor_radius
        return d - r, (nr, nh), (self.major_radius + r * nr, r * nh), v

    def _profile(self, v_range, periodic, max_arc):
        v0, v1 = (0.0, TWO_PI) if v_range is None else _angle_range(v_range, "v_range")
        return _arc_profile(v0, v1, (self.major_radius, 0.0), self.minor_radius, periodic, max_arc)

    def to_nurbs(self, u_range=None, v_range=None, periodic=False, max_arc=MAX_ARC) -> NurbsSurface:
        """As :meth:`_Revolution.to_nurbs`, both directions circular (default the whole torus,
        7 x 7 poles; 6 x 6 periodic).  ``periodic=True`` makes every full-turn direction periodic."""
        return super().to_nurbs(u_range, v_range, periodic, max_arc)

    def offset(self, d: float) -> "Torus":
        """The torus of minor radius ``r + d`` (same frame, core circle and (u, v)); needs
        ``-r < d < R - r`` (a ring torus)."""
        d = _number(d, "offset")
        r = self.minor_radius + d
        if not r > 0.0:
            raise ValueError(f"offset {d} would make the minor radius {r} <= 0; offsets must be greater than "
                             f"{-self.minor_radius}")
        if not r < self.major_radius:
            raise ValueError(f"offset {d} would make the minor radius {r} >= the major radius "
                             f"{self.major_radius} (not a ring torus); offsets must be smaller than "
                             f"{self.major_radius - self.minor_radius}")
        return Torus.from_frame(self.frame, self.major_radius, r)

    def to_dict(self) -> dict:
        return {"type": "torus", "center": self.frame.origin.tolist(), "axis": self.frame.z_dir.tolist(),
                "major_radius": self.major_radius, "minor_radius": self.minor_radius, **self._frame_extras()}


# --------------------------------------------------------------------------- JSON

_SCHEMA: dict[str, tuple[type, tuple[str, ...], tuple[str, ...]]] = {
    # type: (class, required fields in constructor order, optional fields)
    "plane": (Plane, ("origin", "normal"), ("x_dir", "direct")),
    "sphere": (Sphere, ("center", "radius"), ("axis", "x_dir", "direct")),
    "cylinder": (Cylinder, ("origin", "axis", "radius"), ("x_dir", "direct")),
    "cone": (Cone, ("apex", "axis", "half_angle"), ("x_dir", "direct")),
    "torus": (Torus, ("center", "axis", "major_radius", "minor_radius"), ("x_dir", "direct")),
}


def quadric_from_dict(data: Any) -> Quadric:
    """A quadric from its JOBS.md JSON object (``{"type": "cylinder", "origin": ..., ...}``).

    Besides the JOBS.md fields, ``x_dir`` (the frame's X, projected orthogonally to the axis),
    ``direct: false`` (a left-handed frame) and, for a sphere, ``axis`` are accepted, so that
    ``quadric_from_dict(q.to_dict())`` reproduces q's parametrisation.  Missing, unknown or bad
    fields raise ``ValueError`` naming the field.
    """
    if not isinstance(data, dict):
        raise ValueError(f"a quadric must be a JSON object, got {type(data).__name__}")
    if "type" not in data:
        raise ValueError("quadric misses the field 'type' (one of " + ", ".join(_SCHEMA) + ")")
    kind = data["type"]
    if kind not in _SCHEMA:
        raise ValueError(f"quadric type must be one of {', '.join(_SCHEMA)}, got {kind!r}")
    cls, required, optional = _SCHEMA[kind]
    missing = [k for k in required if k not in data]
    if missing:
        raise ValueError(f"{kind} misses the field(s) {', '.join(missing)}")
    unknown = [k for k in data if k != "type" and k not in required and k not in optional]
    if unknown:
        raise ValueError(f"{kind} has unknown field(s) {', '.join(map(str, unknown))}; expected "
                         f"{', '.join(required + optional)}")
    kwargs = {k: data[k] for k in required + optional if k in data}
    if "direct" in kwargs and not isinstance(kwargs["direct"], bool):
        raise ValueError(f"{kind}.direct must be true or false, got {kwargs['direct']!r}")
    try:
        return cls(**kwargs)
    except ValueError as exc:
        raise ValueError(f"{kind}: {exc}") from None
