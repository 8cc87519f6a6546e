"""Exact blends whose offsets are tangent at one point: the nodal rational quartic spine (canal_digest F.3).

When the two offset quadrics Q0, Q1 (spheres, cylinders, cones: ``Q(x) = x^T A x + 2 b^T x + c``) touch at
a point p, the pencil member ``Q1 - mu Q0`` is singular at p (``grad Q1 = mu grad Q0`` there), i.e. the
cone ``(x - p)^T M (x - p) = 0`` with ``M = A1 - mu A0``; the intersection curve is ``Q0`` n that cone, a
quartic with a node at p.  Every line through p in a direction d of the cone meets Q0 at p and at

    m = p - (grad Q0(p) . d) / (d^T A0 d) d,

so a rational parametrisation of the conic of directions ``d^T M d = 0`` (through a branch tangent d0 at
the node: ``d = (e^T M e) d0 - 2 (d0^T M e) e`` for e on a circle, quadratic in (cos theta, sin theta), i.e.
linear in (cos 2theta, sin 2theta, 1)) gives the spine as an exact rational quartic.  The node splits it
into two lobes; the blend of each is the exact pipe between the contact curves (affine in m on spheres
and cylinders, rational on cones), built by :func:`kernel.rolling_ball._exact_pipe`.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .errors import UnsupportedError
from .nurbs import NurbsCurve
from .quadrics import Cone, Cylinder, Quadric, Sphere, circle_arc_nurbs

__all__ = ["offset_node", "nodal_lobes"]


def _implicit(q: Quadric, side: int, radius: float) -> tuple[np.ndarray, np.ndarray, float]:
    """(A, b, c) of the offset of q by side * radius as ``x^T A x + 2 b.x + c`` (a cone: both nappes)."""
    f = q.frame
    if isinstance(q, Sphere):
        rho = q.radius + side * radius
        return np.eye(3), -f.origin, float(f.origin @ f.origin - rho * rho)
    if isinstance(q, Cylinder):
        rho = q.radius + side * radius
        a = np.eye(3) - np.outer(f.z_dir, f.z_dir)
        return a, -a @ f.origin, float(f.origin @ a @ f.origin - rho * rho)
    if isinstance(q, Cone):
        apex = f.origin - (side * radius / math.sin(q.half_angle)) * f.z_dir
        a = math.cos(q.half_angle) ** 2 * np.eye(3) - np.outer(f.z_dir, f.z_dir)
        return a, -a @ apex, float(apex @ a @ apex)
    raise UnsupportedError(f"no quadratic implicit form for a {q.kind}")


def _block(a: np.ndarray, b: np.ndarray, c: float) -> np.ndarray:
    out = np.zeros((4, 4))
    out[:3, :3], out[:3, 3], out[3, :3], out[3, 3] = a, b, b, c
    return out


def offset_node(quadrics: Sequence[Quadric], radius: float, sides: Sequence[int]) -> tuple | None:
    """(p, mu, forms) when the two offsets touch at one point p (a real node of their intersection with two
    real branches), else None.  mu: grad Q1 = mu grad Q0 at p."""
    if not all(isinstance(q, (Sphere, Cylinder, Cone)) for q in quadrics):
        return None
    try:
        forms = [_implicit(q, s, radius) for q, s in zip(quadrics, sides)]
    except UnsupportedError:
        return None
    b0, b1 = (_block(*f) for f in forms)
    scale = max(1.0, float(np.max(np.abs(b0))), float(np.max(np.abs(b1))))
    # det(B1 - mu B0) is a polynomial of degree <= 4 in mu: interpolate it at 5 points
    mus = np.linspace(-2.0, 2.0, 5)
    coef = np.polyfit(mus, [np.linalg.det(b1 - m * b0) for m in mus], 4)
    # a tangency is a double root, which rounding splits into a pair ~sqrt(eps) apart (possibly complex):
    # accept near-real roots and let the singular value decide
    for mu in np.roots(coef):
        if abs(mu.imag) > 1e-5 * max(1.0, abs(mu.real)):
            continue
        mu = float(mu.real)
        _, sv, vt = np.linalg.svd(b1 - mu * b0)
        if sv[-1] > 1e-7 * scale:
            continue
        v = vt[-1]
        if abs(v[3]) < 1e-12 * np.linalg.norm(v):
            continue
        p = v[:3] / v[3]
        (a0, bb0, c0), (a1, bb1, c1) = forms
        lp = max(1.0, float(np.linalg.norm(p)))
        # p is only good to ~sqrt(eps) here (the split double root): a loose screen, Newton below decides
        if abs(p @ a0 @ p + 2 * bb0 @ p + c0) > 1e-4 * scale * lp * lp:
            continue
        g0 = 2.0 * (a0 @ p + bb0)
        if np.linalg.norm(g0) <= 1e-9 * scale * lp:
            continue  # a singular point of Q0 itself (a cone's apex), not a tangency
        # polish (p, mu) by Newton on Q0(p) = 0, (A1 - mu A0) p + b1 - mu b0 = 0 (the double root of the
        # pencil determinant is only good to ~sqrt(eps); the tangency equations are well conditioned)
        for _ in range(8):
            r = np.concatenate([(a1 - mu * a0) @ p + bb1 - mu * bb0, [p @ a0 @ p + 2 * bb0 @ p + c0]])
            jac = np.zeros((4, 4))
            jac[:3, :3] = a1 - mu * a0
            jac[:3, 3] = -(a0 @ p + bb0)
            jac[3, :3] = 2 * (a0 @ p + bb0)
            try:
                step = np.linalg.solve(jac, -r)
            except np.linalg.LinAlgError:
                break
            p, mu = p + step[:3], mu + float(step[3])
            if np.max(np.abs(step)) <= 1e-16 * lp:
                break
        g0 = 2.0 * (a0 @ p + bb0)
        lp = max(1.0, float(np.linalg.norm(p)))
        tangency = (a1 - mu * a0) @ p + bb1 - mu * bb0
        if np.linalg.norm(tangency) > 1e-10 * scale * lp or abs(p @ a0 @ p + 2 * bb0 @ p + c0) > 1e-9 * scale * lp * lp:
            continue  # Newton did not reach a tangency: the offsets only come close here
        # the ball at p must really touch both surfaces (the right nappe, the right sides)
        if any(abs(float(q.signed_distance(p)) - s * radius) > 1e-8 * max(lp, radius) for q, s in zip(quadrics, sides)):
            continue
        return p, mu, forms
    return None


def _tangent_basis(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = g / np.linalg.norm(g)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def nodal_lobes(quadrics: Sequence[Quadric], radius: float, sides: Sequence[int]) -> list[NurbsCurve] | None:
    """The two lobes of the nodal quartic spine as exact rational quartic NURBS (each from the node back
    to it), or None when the offsets do not touch at a node with two real branches."""
    got = offset_node(quadrics, radius, sides)
    if got is None:
        return None
    p, mu, ((a0, b0, _), (a1, _, _)) = got
    g0 = 2.0 * (a0 @ p + b0)
    m = a1 - mu * a0
    t1, t2 = _tangent_basis(g0)
    # branch tangents: (t1 + l t2)^T M (t1 + l t2) = 0
    qa, qb, qc = t2 @ m @ t2, 2 * t1 @ m @ t2, t1 @ m @ t1
    disc = qb * qb - 4 * qa * qc
    if disc <= 1e-14 * (qb * qb + abs(4 * qa * qc)) or abs(qa) < 1e-14:
        return None  # an isolated node: no real branches through it
    lam = (-qb + math.sqrt(disc)) / (2 * qa)
    d0 = t1 + lam * t2
    d0 /= np.linalg.norm(d0)
    u1, u2 = _tangent_basis(d0)
    m11, m12, m22 = u1 @ m @ u1, u1 @ m @ u2, u2 @ m @ u2
    k1, k2 = d0 @ m @ u1, d0 @ m @ u2
    p11 = m11 * d0 - 2 * k1 * u1
    p22 = m22 * d0 - 2 * k2 * u2
    p12 = 2 * m12 * d0 - 2 * k1 * u2 - 2 * k2 * u1
    dmat = np.column_stack([(p11 - p22) / 2, p12 / 2, (p11 + p22) / 2])  # d = dmat @ (cos, sin, 1)
    # the node's parameters: grad Q0 . d = 0 (linear in (cos, sin, 1))
    a, b, c = g0 @ dmat
    amp = math.hypot(a, b)
    if amp <= abs(c):
        return None
    phase, acs = math.atan2(b, a), math.acos(-c / amp)
    roots = sorted(((phase + acs) % (2 * math.pi), (phase - acs) % (2 * math.pi)))
    lobes = []
    for lo, hi in ((roots[0], roots[1]), (roots[1], roots[0] + 2 * math.pi)):
        lobes.append(_lobe(p, g0, a0, dmat, lo, hi))
    return lobes


def _lobe(p, g0, a0, dmat, lo, hi) -> NurbsCurve:
    """m = (p W - (g0.d) d) / W with W = d^T A0 d, d = dmat @ T: degree 4 on each arc span."""
    from .bezier import product
    from .rolling_ball import _bezier_pieces_to_curve

    arc = circle_arc_nurbs(lo, hi, math.pi / 3)
    h = np.column_stack([arc.poles * arc.weights[:, None], arc.weights])
    pieces = []
    for k in range(len(arc.knots) - 1):
        dh = h[2 * k: 2 * k + 3] @ dmat.T  # (3, 3): the direction's Bezier control points (degree 2)
        w = sum(product(dh[:, i:i + 1], (dh @ a0[i])[:, None]) for i in range(3))  # d^T A0 d, degree 4
        gd = (dh @ g0)[:, None]
        x = p[None, :] * w - product(gd, dh)
        pieces.append(np.hstack([x, w]))
    return _bezier_pieces_to_curve(arc.knots, pieces)


def _normal_parts(q: Quadric, side: int, radius: float) -> tuple:
    """The contact normal of q at the ball centre m as (N m + n0) / (l . m + l0): affine over constant on
    spheres and cylinders, linear over linear on cones (see rolling_ball._normal_on_spine)."""
    f = q.frame
    if isinstance(q, Sphere):
        rho = q.radius + side * radius
        return np.eye(3) / rho, -f.origin / rho, np.zeros(3), 1.0
    if isinstance(q, Cylinder):
        rho = q.radius + side * radius
        proj = np.eye(3) - np.outer(f.z_dir, f.z_dir)
        return proj / rho, -proj @ f.origin / rho, np.zeros(3), 1.0
    phi, d = q.half_angle, f.z_dir
    apex = f.origin - (side * radius / math.sin(phi)) * d
    proj = np.eye(3) - np.outer(d, d)
    big = math.cos(phi) * proj - math.sin(phi) * math.tan(phi) * np.outer(d, d)
    ell = math.tan(phi) * d
    return big, -big @ apex, ell, -float(ell @ apex)


def contact_curve(spine: NurbsCurve, q: Quadric, side: int, radius: float) -> NurbsCurve:
    """The contact curve c = m - side radius n(m) of the ball along a rational spine, exactly: the spine's
    own weights on spheres and cylinders (an affine map of its poles), degree doubled on cones."""
    from .bezier import product
    from .bspline import bezier_pieces
    from .rolling_ball import _bezier_pieces_to_curve

    big, n0, ell, l0 = _normal_parts(q, side, radius)
    if not np.any(ell):
        poles = spine.poles - side * radius * ((spine.poles @ big.T + n0) / l0)
        return NurbsCurve(spine.degree, spine.knots, spine.mults, poles, spine.weights)
    pieces, breaks = [], [spine.domain[0]]
    for (a, b), hom in bezier_pieces(spine):
        x, w = hom[:, :3], hom[:, 3:]
        nh = x @ big.T + w * n0
        lh = x @ ell[:, None] + w * l0
        num = product(x, lh) - side * radius * product(nh, w)
        den = product(w, lh)
        pieces.append(np.hstack([num, den]))
        breaks.append(b)
    return _bezier_pieces_to_curve(np.array(breaks), pieces)
