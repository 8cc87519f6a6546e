"""Quality measures of a rolling-ball blend surface: envelope error, contact gap and angle.

A constant-radius rolling-ball blend between quadrics ``q0, q1`` is the envelope of the balls of
radius ``R`` whose centres lie on both offsets ``q_k.offset(ball_side[k] * R)``, i.e. at signed
distance ``ball_side[k] * R`` from ``q_k`` (JOBS.md ``blend``; signed distance positive on the
outward side, as :meth:`kernel.quadrics.Quadric.signed_distance`).

Envelope error (JOBS.md ``blend``): for a surface point ``p`` with unit normal ``n`` the ball
centre is ``c = p + s R n``; the error there is ``max_k |q_k.signed_distance(c) - ball_side[k] R|``.
The sign ``s`` (which side of the blend the ball is on) is one global choice per surface, since a
NURBS normal ``S_u x S_v`` has an arbitrary orientation: :func:`envelope_error` evaluates both
``s = +1`` and ``s = -1`` and keeps the one with the smaller maximum.  A wrong surface fails with
either sign (with the wrong sign every centre is ``2R`` off).

Contact measures: along the boundary iso-curves at the start / end of the across direction (the
section direction) the blend must touch ``q0`` / ``q1``: ``gap`` is the largest ``|signed
distance|`` of those boundary points, ``angle_deg`` the largest angle between the blend's tangent
plane and the quadric's tangent plane at its closest point (orientation-free: the angle between the
normal lines, in [0, 90] degrees).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .nurbs import NurbsSurface, _Direction
from .quadrics import Quadric

__all__ = ["surface_points_normals", "grid_points_normals", "envelope_error", "contact_measures"]

_DEGENERATE = 1e-12  # |S_u x S_v| relative to |S_u| |S_v| below which the normal is taken nearby
_NUDGE = 1e-7  # relative parameter offset used to take the normal at a degenerate point


def _check_surface(surface: NurbsSurface) -> None:
    if not isinstance(surface, NurbsSurface):
        raise ValueError(f"surface must be a NurbsSurface, got {type(surface).__name__}")
    if surface.dim != 3:
        raise ValueError(f"surface must be 3-D, got dimension {surface.dim}")


def _check_quadrics(quadrics: Sequence[Quadric]) -> tuple[Quadric, Quadric]:
    try:
        q0, q1 = quadrics
    except (TypeError, ValueError):
        raise ValueError(f"quadrics must be a pair of Quadric, got {quadrics!r}") from None
    for q in (q0, q1):
        if not isinstance(q, Quadric):
            raise ValueError(f"quadrics must be Quadric instances, got {type(q).__name__}")
    return q0, q1


def _check_samples(samples: int | Sequence[int]) -> tuple[int, int]:
    if isinstance(samples, (int, np.integer)) and not isinstance(samples, bool):
        nu = nv = int(samples)
    else:
        try:
            nu, nv = (int(s) for s in samples)
        except (TypeError, ValueError):
            raise ValueError(f"samples must be an integer or a pair of integers, got {samples!r}") from None
    if nu < 2 or nv < 2:
        raise ValueError(f"samples must be at least 2 per direction (the boundary is included), got {samples!r}")
    return nu, nv


def _degenerate(nn: np.ndarray, su: np.ndarray, sv: np.ndarray) -> np.ndarray:
    """Samples whose normal is not reliable: ``|S_u x S_v|`` at most 1e-12 of ``|S_u| |S_v|`` there,
    or at most 1e-10 of the largest ``|S_u| |S_v|`` of the batch (a collapsed iso-curve whose
    tiny derivative is rounding noise, e.g. a blend section that shrinks to a point)."""
    scale = np.linalg.norm(su, axis=-1) * np.linalg.norm(sv, axis=-1)
    ref = float(np.max(scale)) if scale.size else 0.0
    return ~(nn > _DEGENERATE * scale) | (nn <= 1e-10 * ref)


def surface_points_normals(surface: NurbsSurface, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit normals ``S_u x S_v / |S_u x S_v|`` at broadcast (u, v).

    Where the surface is degenerate (``|S_u x S_v| <= 1e-12 |S_u| |S_v|``, e.g. a collapsed pole
    row) the normal is taken at the parameter moved by ``1e-7`` of the domain towards its centre
    (the limit normal, to about that relative accuracy), so that no sample is silently dropped.
    """
    u, v = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(v, dtype=float))
    d = surface.derivatives(u, v, 1)
    p = d[0, 0]
    su, sv = d[1, 0], d[0, 1]
    n = np.cross(su, sv)
    nn = np.linalg.norm(n, axis=-1)
    bad = _degenerate(nn, su, sv)
    if np.any(bad):
        n[bad] = _nudged_normals(surface, u[bad], v[bad])
        nn = np.linalg.norm(n, axis=-1)
    return p, n / nn[..., None]


def _nudged_normals(surface: NurbsSurface, ub: np.ndarray, vb: np.ndarray) -> np.ndarray:
    """Unnormalised normals at parameters moved by 1e-7 of the domain towards its centre."""
    (u0, u1), (v0, v1) = surface.domain
    ub = ub + _NUDGE * (u1 - u0) * np.sign(0.5 * (u0 + u1) - ub)
    vb = vb + _NUDGE * (v1 - v0) * np.sign(0.5 * (v0 + v1) - vb)
    db = surface.derivatives(ub, vb, 1)
    n = np.cross(db[1, 0], db[0, 1])
    if not np.all(np.linalg.norm(n, axis=-1) > 0.0):
        raise ValueError("the surface is degenerate (S_u x S_v = 0) on an open set of samples")
    return n


def _basis_band(degree: int, knots: np.ndarray, mults: np.ndarray, periodic: bool,
                t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The p + 1 non-zero basis functions at t and their first derivatives: pole indices
    (len(t), p + 1) and values (2, len(t), p + 1)."""
    d = _Direction(degree, np.asarray(knots, dtype=float), np.asarray(mults, dtype=int), periodic)
    first, ders = d.basis(np.asarray(t, dtype=float), 1)
    return d.pole_index[first[:, None] + np.arange(degree + 1)], np.moveaxis(ders, 1, 0)


def _contract(idx: np.ndarray, vals: np.ndarray, h: np.ndarray) -> np.ndarray:
    """``out[i] = sum_k vals[i, k] h[idx[i, k]]`` (banded basis times poles along axis 0), one
    basis function at a time: no dense basis table, no matrix product."""
    out = vals[:, 0].reshape((-1,) + (1,) * (h.ndim - 1)) * h[idx[:, 0]]
    for k in range(1, idx.shape[1]):
        out += vals[:, k].reshape((-1,) + (1,) * (h.ndim - 1)) * h[idx[:, k]]
    return out


def grid_points_normals(surface: NurbsSurface, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit normals on the tensor grid ``u x v`` (shapes (nu, nv, 3)), contracting the
    per-direction banded basis values with the homogeneous poles (much faster than pointwise
    evaluation); degenerate normals as :func:`surface_points_normals`."""
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    iu, bu = _basis_band(surface.degree[0], surface.knots_u, surface.mults_u, surface.periodic[0], u)
    iv, bv = _basis_band(surface.degree[1], surface.knots_v, surface.mults_v, surface.periodic[1], v)
    h = surface.homogeneous_poles()  # (n_u, n_v, 4)
    nu, nv, (pu, pv) = len(u), len(v), (iu.shape[1], iv.shape[1])
    if nu * pu * h.shape[1] + nu * nv * pv <= nv * pv * h.shape[0] + nu * nv * pu:
        # u first (many u samples, few poles across, as along a blend): (nu, n_v, 4), then v
        hu0 = _contract(iu, bu[0], h)
        hu1 = _contract(iu, bu[1], h)
        a00 = np.moveaxis(_contract(iv, bv[0], np.moveaxis(hu0, 1, 0)), 0, 1)
        a10 = np.moveaxis(_contract(iv, bv[0], np.moveaxis(hu1, 1, 0)), 0, 1)
        a01 = np.moveaxis(_contract(iv, bv[1], np.moveaxis(hu0, 1, 0)), 0, 1)
    else:
        hv0 = np.moveaxis(_contract(iv, bv[0], np.moveaxis(h, 1, 0)), 0, 1)  # (n_u, nv, 4)
        hv1 = np.moveaxis(_contract(iv, bv[1], np.moveaxis(h, 1, 0)), 0, 1)
        a00 = _contract(iu, bu[0], hv0)
        a10 = _contract(iu, bu[1], hv0)
        a01 = _contract(iu, bu[0], hv1)
    w = a00[..., 3:]
    p = a00[..., :3] / w
    su = (a10[..., :3] - a10[..., 3:] * p) / w
    sv = (a01[..., :3] - a01[..., 3:] * p) / w
    n = np.cross(su, sv)
    nn = np.linalg.norm(n, axis=-1)
    bad = _degenerate(nn, su, sv)
    if np.any(bad):
        uu, vv = np.meshgrid(u, v, indexing="ij")
        nb = _nudged_normals(surface, uu[bad], vv[bad])
        out = n / np.where(bad, 1.0, nn)[..., None]
        out[bad] = nb / np.linalg.norm(nb, axis=-1)[..., None]
        return p, out
    return p, n / nn[..., None]


def envelope_error(surface: NurbsSurface, quadrics: tuple[Quadric, Quadric], radius: float,
                   ball_side: tuple[int, int], samples: int | tuple[int, int] = 64) -> tuple[float, int]:
    """Largest envelope error of ``surface`` as the rolling-ball blend of radius ``radius``.

    Samples a uniform ``samples`` grid (``(n_u, n_v)`` or one number for both, boundary included)
    of the parameter domain; at each point ``p`` with unit normal ``n`` the ball centre is
    ``c = p + s R n`` and the error ``max_k |q_k.signed_distance(c) - ball_side[k] R|``.  The sign
    ``s`` in {+1, -1} is one global choice per surface: the one giving the smaller maximum error
    (the NURBS normal's orientation is arbitrary).  Returns ``(max error, number of samples)``.
    """
    _check_surface(surface)
    q0, q1 = _check_quadrics(quadrics)
    r = float(radius)
    if not np.isfinite(r) or r <= 0.0:
        raise ValueError(f"radius must be a positive finite number, got {radius!r}")
    sides = tuple(int(s) for s in ball_side)
    if len(sides) != 2 or any(s not in (-1, 1) for s in sides):
        raise ValueError(f"ball_side must be a pair of +1 / -1, got {ball_side!r}")
    nu, nv = _check_samples(samples)
    (u0, u1), (v0, v1) = surface.domain
    p, n = grid_points_normals(surface, np.linspace(u0, u1, nu), np.linspace(v0, v1, nv))
    best = np.inf
    for s in (1.0, -1.0):
        c = p + (s * r) * n
        err = max(float(np.max(np.abs(q.signed_distance(c) - k * r))) for q, k in ((q0, sides[0]), (q1, sides[1])))
        best = min(best, err)
    return best, nu * nv


def _angle_deg(n_surf: np.ndarray, n_quad: np.ndarray) -> np.ndarray:
    """Angle between normal lines in degrees (atan2 form: accurate near 0)."""
    cr = np.linalg.norm(np.cross(n_surf, n_quad), axis=-1)
    dt = np.abs(np.sum(n_surf * n_quad, axis=-1))
    return np.degrees(np.arctan2(cr, dt))


def contact_measures(surface: NurbsSurface, quadrics: tuple[Quadric, Quadric], across: str = "v",
                     samples: int = 200) -> dict:
    """Gap and tangent-plane angle of the blend's boundaries against the quadrics it touches.

    ``across`` is the section direction ("u" or "v"): the boundary iso-curve at its start must
    touch ``quadrics[0]``, the one at its end ``quadrics[1]``.  Each is sampled at ``samples``
    uniform parameters.  Returns ``{"gap": max |signed distance|, "angle_deg": max angle between
    tangent planes (normal of the blend at the boundary point against the quadric's normal at its
    closest point), "gap_per_side": (g0, g1), "angle_per_side": (a0, a1), "samples": 2 * samples}``.
    """
    _check_surface(surface)
    q0, q1 = _check_quadrics(quadrics)
    if across not in ("u", "v"):
        raise ValueError(f"across must be 'u' or 'v', got {across!r}")
    n = int(samples)
    if n < 2:
        raise ValueError(f"samples must be at least 2, got {samples!r}")
    (u0, u1), (v0, v1) = surface.domain
    gaps, angles = [], []
    for q, end in ((q0, 0), (q1, 1)):
        if across == "v":
            t = np.linspace(u0, u1, n)
            u, v = t, np.full(n, (v0, v1)[end])
        else:
            t = np.linspace(v0, v1, n)
            u, v = np.full(n, (u0, u1)[end]), t
        p, ns = surface_points_normals(surface, u, v)
        gaps.append(float(np.max(np.abs(q.signed_distance(p)))))
        angles.append(float(np.max(_angle_deg(ns, q.normal(p)))))
    return {"gap": max(gaps), "angle_deg": max(angles), "gap_per_side": tuple(gaps),
            "angle_per_side": tuple(angles), "samples": 2 * n}
