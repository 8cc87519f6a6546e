"""Kernel quadrics <-> the frames and parameters of OCC's analytic surfaces, written once.

Recognition reads a native surface only through its evaluator ``S(u, v)`` (OCC's parametrisation,
identical in both backends) and its scalar parameters, so it needs no binding-specific frame API:

* plane     ``S = O + u X + v Y``
* cylinder  ``S = O + R (cos u X + sin u Y) + v Z``
* cone      ``S = L + (R0 + v sin a)(cos u X + sin u Y) + v cos a Z``  (a may be negative in OCC)
* sphere    ``S = O + R cos v (cos u X + sin u Y) + R sin v Z``
* torus     ``S = O + (R + r cos v)(cos u X + sin u Y) + r sin v Z``

A left-handed OCC frame shows up as ``Y = -(Z x X)`` and is kept (``Frame.direct`` is False).
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from kernel.errors import UnsupportedError
from kernel.nurbs import NurbsCurve
from kernel.quadrics import Cone, Cylinder, Frame, Plane, Sphere, Torus

__all__ = ["frame_of_quadric", "quadric_from_evaluator", "pcurve_to_native_cone"]

Evaluator = Callable[[float, float], np.ndarray]


def frame_of_quadric(quadric: Any) -> tuple[str, Frame, dict]:
    """(kind, frame, scalar parameters) of a kernel quadric, for building OCC's surface.

    The cone's frame has its origin at the apex, so OCC's cone is built with reference radius 0.
    """
    kind = getattr(quadric, "kind", None)
    if kind == "plane":
        return kind, quadric.frame, {}
    if kind in ("cylinder", "sphere"):
        return kind, quadric.frame, {"radius": float(quadric.radius)}
    if kind == "cone":
        return kind, quadric.frame, {"half_angle": float(quadric.half_angle)}
    if kind == "torus":
        return kind, quadric.frame, {"major_radius": float(quadric.major_radius),
                                     "minor_radius": float(quadric.minor_radius)}
    raise UnsupportedError(f"not a natural quadric: {quadric!r}")


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def quadric_from_evaluator(kind: str, S: Evaluator, **params: float) -> Any:
    """The kernel quadric of OCC's surface of type ``kind`` with evaluator ``S``.

    ``params``: ``axis`` (plane: OCC's main direction, for left-handed frames), ``radius`` (cylinder, sphere), ``half_angle`` (OCC's signed semi-angle) and
    ``ref_radius`` (cone), ``major_radius`` and ``minor_radius`` (torus).  For a cone the kernel's
    ``v`` is OCC's ``v`` mapped by ``Cone.from_occ`` (apex form, axis into the opening).
    """
    pi = math.pi
    if kind == "plane":
        # the evaluation fixes X and Y; only the native axis tells a left-handed frame (Z = -X x Y)
        o = S(0.0, 0.0)
        x, y = _unit(S(1.0, 0.0) - o), _unit(S(0.0, 1.0) - o)
        z = _unit(np.cross(x, y))
        if "axis" in params and float(np.dot(params["axis"], z)) < 0.0:
            z = -z
        return Plane.from_frame(Frame.from_axes(o, x, y, z))
    if kind == "cylinder":
        c = 0.5 * (S(0.0, 0.0) + S(pi, 0.0))
        x, y = _unit(S(0.0, 0.0) - c), _unit(S(0.5 * pi, 0.0) - c)
        z = _unit(S(0.0, 1.0) - S(0.0, 0.0))
        return Cylinder.from_frame(Frame.from_axes(c, x, y, z), params["radius"])
    if kind == "sphere":
        c = 0.5 * (S(0.0, 0.0) + S(pi, 0.0))
        x, y, z = _unit(S(0.0, 0.0) - c), _unit(S(0.5 * pi, 0.0) - c), _unit(S(0.0, 0.5 * pi) - c)
        return Sphere.from_frame(Frame.from_axes(c, x, y, z), params["radius"])
    if kind == "torus":
        big, small = params["major_radius"], params["minor_radius"]
        c = 0.5 * (S(0.0, 0.0) + S(pi, 0.0))
        x, y = _unit(S(0.0, 0.0) - c), _unit(S(0.5 * pi, 0.0) - c)
        z = _unit(S(0.0, 0.5 * pi) - (c + big * x))
        return Torus.from_frame(Frame.from_axes(c, x, y, z), big, small)
    if kind == "cone":
        a, r0 = params["half_angle"], params["ref_radius"]
        loc = 0.5 * (S(0.0, 0.0) + S(pi, 0.0))
        z = _unit(0.5 * (S(0.0, 1.0) + S(pi, 1.0)) - loc)  # cos a > 0: OCC's main direction
        v1 = (abs(r0) + 1.0) / math.sin(a)  # a parameter where the circle radius is r0 + |r0| + 1 > 0
        x = _unit(S(0.0, v1) - S(pi, v1))
        y = _unit(S(0.5 * pi, v1) - S(1.5 * pi, v1))
        cone, _ = Cone.from_occ(Frame.from_axes(loc, x, y, z), a, r0)
        return cone
    raise UnsupportedError(f"{kind} is not a natural quadric (plane, sphere, cylinder, cone, torus)")


def pcurve_to_native_cone(pcurve: NurbsCurve, semi_angle: float, ref_radius: float) -> NurbsCurve:
    """A pcurve in the (u, v) of the kernel cone recognised from OCC's cone (``quadric_from_evaluator``)
    in OCC's own (u, v): u is the same, the kernel's v is ``k v_occ + c`` (``Cone.from_occ``), so
    ``v_occ = k (v - c)`` (k = +-1), an affine map of the poles (exact; weights unchanged).  For the
    other quadrics the two parametrisations are the same and a pcurve needs no map."""
    _, (k, c) = Cone.from_occ(Frame((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), semi_angle, ref_radius)
    poles = np.array(pcurve.poles, dtype=float)
    poles[:, 1] = k * (poles[:, 1] - c)
    return NurbsCurve(pcurve.degree, pcurve.knots, pcurve.mults, poles, pcurve.weights, pcurve.periodic)
