"""Bernstein-Bezier toolkit on control-point arrays.

Conventions
-----------
* A Bezier *curve* of degree n is an array of control points of shape ``(n + 1, dim)`` over [0, 1]:
  ``b(t) = sum_i b_i B_i^n(t)``, ``B_i^n(t) = C(n, i) (1 - t)^(n - i) t^i``.  Every curve function
  works along axis 0 and accepts any trailing shape (``(n + 1,)`` is a scalar function), so the
  same code serves curves of points, curves of rows of a patch and scalar functions.
* A *patch* of bidegree (m, n) has shape ``(m + 1, n + 1, dim)`` (first index u, second v).
* A *rational* curve or patch is given in homogeneous form: the last column is the weight and the
  other columns are ``w * P``.  ``to_homogeneous`` / ``from_homogeneous`` convert; every polynomial
  operation (subdivision, restriction, elevation, blossoming) is linear and so applies unchanged to
  the homogeneous form, and ``rational_*`` helpers project the result.
* Degree 0 (one control point, a constant) is allowed everywhere here; ``elevate`` and
  ``product`` refuse results above ``kernel.nurbs.MAX_DEGREE`` (25, OCC's limit) unless told
  otherwise with ``max_degree``.

Sources: Prautzsch-Boehm-Paluszny (PBP), *Bezier and B-spline Techniques*, Ch. 2-3 (de Casteljau,
hodograph 2.5, polar form and subdivision Ch. 3, degree elevation 3.11) and Ch. 9 (tensor patches);
Piegl & Tiller, *The NURBS Book*, A1.5 (de Casteljau), A4.2/A4.4 (rational derivatives); Farin,
*Curves and Surfaces for CAGD*, 5th ed., 5.8 (products of Bernstein polynomials).
"""

from __future__ import annotations

from math import comb
from typing import Any

import numpy as np

from .nurbs import MAX_DEGREE, NurbsCurve, NurbsSurface, _as_float_array

__all__ = [
    "to_homogeneous",
    "from_homogeneous",
    "project",
    "bernstein_basis",
    "de_casteljau",
    "blossom",
    "hodograph",
    "bezier_derivatives",
    "rational_bezier_derivatives",
    "subdivide",
    "restrict",
    "elevation_matrix",
    "elevate",
    "product",
    "rational_product",
    "patch_points",
    "patch_derivatives",
    "rational_patch_derivatives",
    "restrict_patch",
    "elevate_patch",
    "product_patch",
    "rational_product_patch",
    "bezier_curve",
    "bezier_patch",
]


# --------------------------------------------------------------------------- validation


def _control_points(ctrl: Any, name: str = "ctrl", min_ndim: int = 1) -> np.ndarray:
    """``ctrl`` as a float array with at least ``min_ndim`` axes and one control point."""
    try:
        arr = np.asarray(ctrl, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an array of numbers: {exc}") from None
    if arr.ndim < min_ndim:
        raise ValueError(f"{name} must have at least {min_ndim} axes, got shape {arr.shape}")
    if arr.shape[0] < 1 or (min_ndim >= 2 and arr.shape[1] < 1):
        raise ValueError(f"{name} needs at least one control point, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or infinity)")
    return arr


def _parameters(t: Any, name: str = "t") -> np.ndarray:
    return _as_float_array(t, name)


def _check_order(order: Any) -> int:
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise ValueError(f"order must be a non-negative integer, got {order!r}")
    return int(order)


def _check_elevation(r: Any, degree: int, max_degree: int, what: str = "r") -> int:
    if isinstance(r, bool) or not isinstance(r, (int, np.integer)) or r < 0:
        raise ValueError(f"{what} must be a non-negative integer, got {r!r}")
    r = int(r)
    if degree + r > max_degree:
        raise ValueError(f"elevating degree {degree} by {r} gives {degree + r}, above the maximum degree "
                         f"{max_degree} (OCC's limit is {MAX_DEGREE})")
    return r


# --------------------------------------------------------------------------- homogeneous form


def to_homogeneous(poles: Any, weights: Any = None) -> np.ndarray:
    """Homogeneous control points ``(w P, w)``: shape ``poles.shape[:-1] + (dim + 1,)``.

    ``poles`` has shape ``(..., dim)``; ``weights`` shape ``poles.shape[:-1]`` (positive) or None for
    all-ones weights.
    """
    poles = _control_points(poles, "poles", 2)
    if weights is None:
        w = np.ones(poles.shape[:-1])
    else:
        w = _control_points(weights, "weights")
        if w.shape != poles.shape[:-1]:
            raise ValueError(f"weights must have shape {poles.shape[:-1]} (one per pole), got {w.shape}")
        if np.any(w <= 0):
            raise ValueError(f"weights must be strictly positive, smallest is {w.min()!r}")
    return np.concatenate([poles * w[..., None], w[..., None]], axis=-1)


def from_homogeneous(hom: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(poles, weights)`` from homogeneous control points ``(w P, w)`` (weight last)."""
    hom = _control_points(hom, "homogeneous control points", 2)
    if hom.shape[-1] < 2:
        raise ValueError(f"homogeneous control points need a weight column and at least one coordinate, "
                         f"got shape {hom.shape}")
    w = hom[..., -1]
    if np.any(w <= 0):
        raise ValueError(f"weights must be strictly positive, smallest is {w.min()!r}")
    return hom[..., :-1] / w[..., None], w.copy()


def project(hom: Any) -> np.ndarray:
    """Points ``A / w`` of homogeneous points ``(A, w)`` (weight last, any leading shape)."""
    hom = np.asarray(hom, dtype=float)
    return hom[..., :-1] / hom[..., -1:]


# --------------------------------------------------------------------------- quotient rule


def _projected_curve_derivatives(hom_ders: np.ndarray) -> np.ndarray:
    """Derivatives of ``C = A / w`` from those of the homogeneous curve (A, w), axis 0 = order.

    ``C^(k) = (A^(k) - sum_(i=1..k) C(k, i) w^(i) C^(k-i)) / w`` (Leibniz; Piegl & Tiller A4.2).
    """
    a, w = hom_ders[..., :-1], hom_ders[..., -1:]
    out = np.empty_like(a)
    for k in range(hom_ders.shape[0]):
        v = a[k].copy()
        for i in range(1, k + 1):
            v -= comb(k, i) * w[i] * out[k - i]
        out[k] = v / w[0]
    return out


def _projected_patch_derivatives(hom_ders: np.ndarray) -> np.ndarray:
    """Partial derivatives of ``S = A / w`` from those of (A, w), axes 0, 1 = orders in u, v.

    ``S^(k,l) = (A^(k,l) - sum_((i,j) != (0,0)) C(k, i) C(l, j) w^(i,j) S^(k-i,l-j)) / w``
    (Leibniz in two variables; Piegl & Tiller A4.4).
    """
    a, w = hom_ders[..., :-1], hom_ders[..., -1:]
    out = np.empty_like(a)
    for k in range(hom_ders.shape[0]):
        for l in range(hom_ders.shape[1]):
            v = a[k, l].copy()
            for i in range(k + 1):
                for j in range(l + 1):
                    if i or j:
                        v -= comb(k, i) * comb(l, j) * w[i, j] * out[k - i, l - j]
            out[k, l] = v / w[0, 0]
    return out


# --------------------------------------------------------------------------- curves: evaluation


def bernstein_basis(n: int, t: Any) -> np.ndarray:
    """Bernstein polynomials ``B_i^n(t)``, i = 0..n: shape ``t.shape + (n + 1,)``.

    Computed by the triangular recurrence ``B_i^k = (1 - t) B_i^(k-1) + t B_(i-1)^(k-1)``
    (PBP 2.1; Piegl & Tiller A1.3), which is stable for t in [0, 1].
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"degree n must be a non-negative integer, got {n!r}")
    t = _parameters(t)[..., None]
    basis = np.zeros(t.shape[:-1] + (n + 1,))
    basis[..., 0] = 1.0
    s = 1.0 - t
    for k in range(1, n + 1):
        prev = basis[..., :k].copy()
        basis[..., :k] = s * prev
        basis[..., 1:k + 1] += t * prev
    return basis


def de_casteljau(ctrl: Any, t: Any) -> np.ndarray:
    """Points of the Bezier curve at parameters ``t``: shape ``t.shape + ctrl.shape[1:]``.

    ``b_i^k = (1 - t) b_i^(k-1) + t b_(i+1)^(k-1)``, ``b(t) = b_0^n`` (PBP 2.3; Piegl & Tiller A1.5),
    vectorised over the array ``t``; works for t outside [0, 1] too (extrapolation).
    """
    ctrl = _control_points(ctrl)
    t = _parameters(t)
    shape, trail = t.shape, ctrl.shape[1:]
    tt = t.reshape((-1,) + (1,) * (1 + len(trail)))  # (npt, 1, 1...)
    b = np.broadcast_to(ctrl, (tt.shape[0],) + ctrl.shape)
    for _ in range(ctrl.shape[0] - 1):
        b = (1.0 - tt) * b[:, :-1] + tt * b[:, 1:]
    return b[:, 0].reshape(shape + trail)


def blossom(ctrl: Any, args: Any) -> np.ndarray:
    """The polar form (blossom) ``b[x_1, ..., x_n]`` of a Bezier curve of degree n.

    ``args`` has shape ``(..., n)``; the k-th de Casteljau step uses ``x_k`` (PBP Ch. 3, main theorem:
    the de Casteljau entries are ``b_i^k = b[0^(n-i-k) x_1..x_k 1^i]``).  The blossom is symmetric and
    affine in each argument, ``b[t, ..., t] = b(t)``.  Returns shape ``args.shape[:-1] + ctrl.shape[1:]``.
    """
    ctrl = _control_points(ctrl)
    n = ctrl.shape[0] - 1
    args = _parameters(args, "args")
    if args.ndim == 0 or args.shape[-1] != n:
        raise ValueError(f"a blossom of degree {n} takes {n} arguments, got args of shape {args.shape}")
    lead, trail = args.shape[:-1], ctrl.shape[1:]
    x = args.reshape((-1, n) + (1,) * (1 + len(trail)))
    b = np.broadcast_to(ctrl, (x.shape[0],) + ctrl.shape)
    for k in range(n):
        s = x[:, k]
        b = (1.0 - s) * b[:, :-1] + s * b[:, 1:]
    return b[:, 0].reshape(lead + trail)


def hodograph(ctrl: Any) -> np.ndarray:
    """Control points ``n (b_(i+1) - b_i)`` of the derivative, degree n - 1 (PBP 2.5).

    The derivative of a constant (degree 0) is the zero constant, returned with one control point.
    """
    ctrl = _control_points(ctrl)
    n = ctrl.shape[0] - 1
    if n == 0:
        return np.zeros_like(ctrl)
    return n * np.diff(ctrl, axis=0)


def bezier_derivatives(ctrl: Any, t: Any, order: int = 1) -> np.ndarray:
    """Point and derivatives up to ``order``: shape ``(order + 1,) + t.shape + ctrl.shape[1:]``.

    ``d^k b / dt^k = n!/(n-k)! sum_i Delta^k b_i B_i^(n-k)(t)`` (PBP 2.5): repeated hodographs, each
    evaluated by de Casteljau.  Orders above the degree are zero.
    """
    ctrl = _control_points(ctrl)
    order = _check_order(order)
    t = _parameters(t)
    out = np.zeros((order + 1,) + t.shape + ctrl.shape[1:])
    d = ctrl
    for k in range(min(order, ctrl.shape[0] - 1) + 1):
        out[k] = de_casteljau(d, t)
        d = hodograph(d)
    return out


def rational_bezier_derivatives(hom: Any, t: Any, order: int = 1) -> np.ndarray:
    """Point and derivatives of a rational Bezier curve given homogeneous control points.

    ``hom`` has shape ``(n + 1, dim + 1)`` (weight last).  The derivatives of ``C = A / w`` follow
    from those of (A, w) by Leibniz' rule, ``C^(k) = (A^(k) - sum_(i=1..k) C(k, i) w^(i) C^(k-i)) / w``
    (Piegl & Tiller A4.2).  Returns shape ``(order + 1,) + t.shape + (dim,)``.
    """
    hom = _control_points(hom, "homogeneous control points", 2)
    return _projected_curve_derivatives(bezier_derivatives(hom, t, order))


# --------------------------------------------------------------------------- curves: operations


def subdivide(ctrl: Any, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Split at ``t``: control points over [0, t] and over [t, 1], each reparametrised to [0, 1].

    The upper diagonal ``b_0^k`` of the de Casteljau scheme at t is the polygon of the left part, the
    bottom row ``b_(n-k)^k`` that of the right part (PBP Ch. 3, subdivision); t outside [0, 1] is
    allowed (extrapolation).
    """
    ctrl = _control_points(ctrl)
    t = float(_parameters(t))
    n = ctrl.shape[0] - 1
    left = np.empty_like(ctrl)
    right = np.empty_like(ctrl)
    b = ctrl
    left[0], right[n] = b[0], b[n]
    for k in range(1, n + 1):
        b = (1.0 - t) * b[:-1] + t * b[1:]
        left[k], right[n - k] = b[0], b[-1]
    return left, right


def restrict(ctrl: Any, a: float, b: float) -> np.ndarray:
    """Control points of the same polynomial curve on [a, b], reparametrised to [0, 1].

    ``c_i = b[a^(n-i) b^i]`` (PBP Ch. 3: the Bezier points over [a, b] are blossom values), computed
    for all i at once by de Casteljau steps with argument a or b.  Any a != b is allowed, also outside
    [0, 1]; a > b reverses the direction.
    """
    ctrl = _control_points(ctrl)
    a, b = float(_parameters(a, "a")), float(_parameters(b, "b"))
    if a == b:
        raise ValueError(f"restrict needs a != b, got a = b = {a}")
    n = ctrl.shape[0] - 1
    if n == 0:
        return ctrl.copy()
    i = np.arange(n + 1)[:, None]
    k = np.arange(n)[None, :]
    args = np.where(k < n - i, a, b)  # row i: a (n - i times), then b (i times)
    return blossom(ctrl, args)


def elevation_matrix(n: int, r: int = 1) -> np.ndarray:
    """The (n + r + 1) x (n + 1) matrix E of r-fold degree elevation, ``b_hat = E b``.

    ``E[i, j] = C(n, j) C(r, i - j) / C(n + r, i)`` (PBP 3.11 iterated; Farin 6.1), each entry the
    correctly rounded quotient of exact integers; rows are convex weights summing to 1.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"degree n must be a non-negative integer, got {n!r}")
    if isinstance(r, bool) or not isinstance(r, (int, np.integer)) or r < 0:
        raise ValueError(f"r must be a non-negative integer, got {r!r}")
    n, r = int(n), int(r)
    mat = np.zeros((n + r + 1, n + 1))
    for i in range(n + r + 1):
        den = comb(n + r, i)
        for j in range(max(0, i - r), min(n, i) + 1):
            mat[i, j] = comb(n, j) * comb(r, i - j) / den
    return mat


def elevate(ctrl: Any, r: int = 1, max_degree: int = MAX_DEGREE) -> np.ndarray:
    """Degree elevation by r steps at once: the same curve written with degree n + r.

    ``b_hat_i = sum_j C(n, j) C(r, i - j) / C(n + r, i) b_j`` for i = 0..n+r (PBP 3.11; Farin 6.1).
    Raises ValueError if n + r exceeds ``max_degree`` (default 25, OCC's limit).
    """
    ctrl = _control_points(ctrl)
    n = ctrl.shape[0] - 1
    r = _check_elevation(r, n, max_degree)
    return np.tensordot(elevation_matrix(n, r), ctrl, axes=(1, 0))


def _product_coefficients(m: int, n: int) -> np.ndarray:
    """``coef[i, j] = C(m, i) C(n, j) / C(m + n, i + j)``, correctly rounded."""
    coef = np.empty((m + 1, n + 1))
    for i in range(m + 1):
        for j in range(n + 1):
            coef[i, j] = comb(m, i) * comb(n, j) / comb(m + n, i + j)
    return coef


def _product_along_axis0(f: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Bernstein product along axis 0; the trailing shapes broadcast against each other."""
    m, n = f.shape[0] - 1, g.shape[0] - 1
    coef = _product_coefficients(m, n)
    trail = np.broadcast_shapes(f.shape[1:], g.shape[1:])
    out = np.zeros((m + n + 1,) + trail)
    cshape = (n + 1,) + (1,) * len(trail)
    for i in range(m + 1):
        out[i:i + n + 1] += coef[i].reshape(cshape) * (f[i] * g)
    return out


def _check_product_degree(m: int, n: int, max_degree: int) -> None:
    if m + n > max_degree:
        raise ValueError(f"the product has degree {m} + {n} = {m + n}, above the maximum degree {max_degree} "
                         f"(OCC's limit is {MAX_DEGREE})")


def product(f: Any, g: Any, max_degree: int = MAX_DEGREE) -> np.ndarray:
    """Bernstein coefficients of the product of two Bezier functions, degree m + n.

    ``(fg)_k = sum_(i+j=k) C(m, i) C(n, j) / C(m + n, k) f_i g_j`` (Farin 5.8).  The trailing shapes
    broadcast: a scalar function ``f`` of shape (m + 1,) or (m + 1, 1) times a curve ``g`` of shape
    (n + 1, dim) scales the curve; two arrays of the same trailing shape multiply componentwise.

    Rational functions: multiply the homogeneous forms with ``rational_product``.
    """
    f = _control_points(f, "f")
    g = _control_points(g, "g")
    if f.ndim == 1 and g.ndim > 1:
        f = f.reshape(f.shape + (1,) * (g.ndim - 1))
    if g.ndim == 1 and f.ndim > 1:
        g = g.reshape(g.shape + (1,) * (f.ndim - 1))
    try:
        np.broadcast_shapes(f.shape[1:], g.shape[1:])
    except ValueError:
        raise ValueError(f"product needs a scalar factor or factors of the same dimension, got shapes "
                         f"{f.shape} and {g.shape}") from None
    _check_product_degree(f.shape[0] - 1, g.shape[0] - 1, max_degree)
    return _product_along_axis0(f, g)


def rational_product(f_hom: Any, g_hom: Any, max_degree: int = MAX_DEGREE) -> np.ndarray:
    """Product of two rational Bezier functions given in homogeneous form (weight last).

    ``(a / w) (B / v) = (a B) / (w v)``: the numerators multiply (``product`` of the leading columns,
    scalar times vector or componentwise) and so do the weight functions; the result is again
    homogeneous with the weight ``w v`` (positive if both weights are).  Shape
    ``(m + n + 1, dim + 1)``.
    """
    f_hom = _control_points(f_hom, "f_hom", 2)
    g_hom = _control_points(g_hom, "g_hom", 2)
    if f_hom.shape[-1] < 2 or g_hom.shape[-1] < 2:
        raise ValueError("homogeneous factors need a weight column and at least one coordinate")
    numerator = product(f_hom[..., :-1], g_hom[..., :-1], max_degree)
    weight = product(f_hom[..., -1:], g_hom[..., -1:], max_degree)
    return np.concatenate([numerator, weight], axis=-1)


# --------------------------------------------------------------------------- patches


def _along_v(fn, ctrl: np.ndarray, *args) -> np.ndarray:
    """Apply a curve operation (which works along axis 0) along axis 1 of a patch."""
    return np.moveaxis(fn(np.moveaxis(ctrl, 1, 0), *args), 0, 1)


def patch_points(ctrl: Any, u: Any, v: Any) -> np.ndarray:
    """Points of a tensor Bezier patch: ``S(u, v) = sum_ij b_ij B_i^m(u) B_j^n(v)`` (PBP 9.1).

    ``u`` and ``v`` broadcast; returns shape ``broadcast.shape + ctrl.shape[2:]``.
    """
    return patch_derivatives(ctrl, u, v, 0)[0, 0]


def patch_derivatives(ctrl: Any, u: Any, v: Any, order: int = 1) -> np.ndarray:
    """Partial derivatives ``D[k, l] = d^(k+l) S / du^k dv^l`` for k, l <= order.

    Differences along each axis (the hodograph rule per direction, PBP 9.2) evaluated with Bernstein
    bases.  Returns shape ``(order + 1, order + 1) + broadcast(u, v).shape + ctrl.shape[2:]``.
    """
    ctrl = _control_points(ctrl, "ctrl", 2)
    order = _check_order(order)
    u, v = np.broadcast_arrays(_parameters(u, "u"), _parameters(v, "v"))
    m, n = ctrl.shape[0] - 1, ctrl.shape[1] - 1
    trail = ctrl.shape[2:]
    uu, vv = u.ravel(), v.ravel()
    out = np.zeros((order + 1, order + 1, uu.size, int(np.prod(trail, dtype=int))))
    du = ctrl.reshape(m + 1, n + 1, -1)
    for k in range(min(order, m) + 1):
        bu = bernstein_basis(du.shape[0] - 1, uu)
        dv = du
        for l in range(min(order, n) + 1):
            bv = bernstein_basis(dv.shape[1] - 1, vv)
            out[k, l] = np.einsum("pi,pj,ijc->pc", bu, bv, dv, optimize=True)
            dv = _along_v(hodograph, dv)
        du = hodograph(du)
    return out.reshape((order + 1, order + 1) + u.shape + trail)


def rational_patch_derivatives(hom: Any, u: Any, v: Any, order: int = 1) -> np.ndarray:
    """Partial derivatives of a rational Bezier patch from homogeneous control points (Piegl & Tiller A4.4).

    ``hom`` has shape (m + 1, n + 1, dim + 1), weight last; returns
    ``(order + 1, order + 1) + broadcast(u, v).shape + (dim,)``.
    """
    hom = _control_points(hom, "homogeneous control points", 3)
    return _projected_patch_derivatives(patch_derivatives(hom, u, v, order))


def restrict_patch(ctrl: Any, interval_u: tuple[float, float], interval_v: tuple[float, float]) -> np.ndarray:
    """Control points of the same patch on [a, b] x [c, d], reparametrised to [0, 1]^2.

    ``c_ij = b[a^(m-i) b^i, c^(n-j) d^j]`` (PBP 9.3): a restriction of every column in u, then of every
    row in v.
    """
    ctrl = _control_points(ctrl, "ctrl", 2)
    (a, b), (c, d) = interval_u, interval_v
    return _along_v(restrict, restrict(ctrl, a, b), c, d)


def elevate_patch(ctrl: Any, ru: int = 1, rv: int = 1, max_degree: int = MAX_DEGREE) -> np.ndarray:
    """Elevate a patch of bidegree (m, n) to (m + ru, n + rv) (``elevate`` per direction)."""
    ctrl = _control_points(ctrl, "ctrl", 2)
    _check_elevation(ru, ctrl.shape[0] - 1, max_degree, "ru")
    _check_elevation(rv, ctrl.shape[1] - 1, max_degree, "rv")
    return _along_v(elevate, elevate(ctrl, ru, max_degree), rv, max_degree)


def product_patch(f: Any, g: Any, max_degree: int = MAX_DEGREE) -> np.ndarray:
    """Tensor-product Bernstein product of two patches, bidegree (m1 + n1, m2 + n2).

    ``(fg)_kl = sum_(i+i'=k, j+j'=l) C(m1,i) C(n1,i') / C(m1+n1,k) C(m2,j) C(n2,j') / C(m2+n2,l) f_ij g_i'j'``
    (Farin 5.8 in each direction).  A patch of shape (m1 + 1, m2 + 1) or (m1 + 1, m2 + 1, 1) is a scalar
    factor; otherwise the trailing shapes broadcast (componentwise product).
    """
    f = _control_points(f, "f", 2)
    g = _control_points(g, "g", 2)
    if f.ndim == 2 and g.ndim > 2:
        f = f[..., None]
    if g.ndim == 2 and f.ndim > 2:
        g = g[..., None]
    try:
        np.broadcast_shapes(f.shape[2:], g.shape[2:])
    except ValueError:
        raise ValueError(f"product_patch needs a scalar factor or factors of the same dimension, got shapes "
                         f"{f.shape} and {g.shape}") from None
    _check_product_degree(f.shape[0] - 1, g.shape[0] - 1, max_degree)
    _check_product_degree(f.shape[1] - 1, g.shape[1] - 1, max_degree)
    m1, m2 = f.shape[0] - 1, f.shape[1] - 1
    n1, n2 = g.shape[0] - 1, g.shape[1] - 1
    cu = _product_coefficients(m1, n1)
    cv = _product_coefficients(m2, n2)
    trail = np.broadcast_shapes(f.shape[2:], g.shape[2:])
    out = np.zeros((m1 + n1 + 1, m2 + n2 + 1) + trail)
    for i in range(m1 + 1):
        for j in range(m2 + 1):
            c = np.multiply.outer(cu[i], cv[j]).reshape((n1 + 1, n2 + 1) + (1,) * len(trail))
            out[i:i + n1 + 1, j:j + n2 + 1] += c * (f[i, j] * g)
    return out


def rational_product_patch(f_hom: Any, g_hom: Any, max_degree: int = MAX_DEGREE) -> np.ndarray:
    """Product of two rational patches in homogeneous form: numerators and weights multiply
    separately (see ``rational_product``)."""
    f_hom = _control_points(f_hom, "f_hom", 3)
    g_hom = _control_points(g_hom, "g_hom", 3)
    numerator = product_patch(f_hom[..., :-1], g_hom[..., :-1], max_degree)
    weight = product_patch(f_hom[..., -1:], g_hom[..., -1:], max_degree)
    return np.concatenate([numerator, weight], axis=-1)


# --------------------------------------------------------------------------- as NURBS


def _bezier_knots(degree: int, interval: tuple[float, float], name: str) -> tuple[list[float], list[int]]:
    a, b = (float(x) for x in interval)
    if not a < b:
        raise ValueError(f"{name} must be increasing, got ({a}, {b})")
    return [a, b], [degree + 1, degree + 1]


def bezier_curve(ctrl: Any, interval: tuple[float, float] = (0.0, 1.0), rational: bool = False) -> NurbsCurve:
    """The Bezier curve as a ``NurbsCurve`` on ``interval`` (knots a, b with multiplicity n + 1).

    With ``rational=True``, ``ctrl`` is homogeneous (weight last) and the curve has weights.  A constant
    (degree 0) is elevated to degree 1, since B-splines start at degree 1.
    """
    ctrl = _control_points(ctrl, "ctrl", 2)
    if ctrl.shape[0] == 1:
        ctrl = elevate(ctrl, 1)
    n = ctrl.shape[0] - 1
    knots, mults = _bezier_knots(n, interval, "interval")
    if rational:
        poles, weights = from_homogeneous(ctrl)
        return NurbsCurve(n, knots, mults, poles, weights)
    return NurbsCurve(n, knots, mults, ctrl)


def bezier_patch(ctrl: Any, interval_u: tuple[float, float] = (0.0, 1.0),
                 interval_v: tuple[float, float] = (0.0, 1.0), rational: bool = False) -> NurbsSurface:
    """The Bezier patch (m + 1, n + 1, dim) as a ``NurbsSurface`` on ``interval_u x interval_v``.

    With ``rational=True`` the control points are homogeneous (weight last).  Degree 0 directions are
    elevated to degree 1.
    """
    ctrl = _control_points(ctrl, "ctrl", 3)
    ctrl = elevate_patch(ctrl, int(ctrl.shape[0] == 1), int(ctrl.shape[1] == 1))
    m, n = ctrl.shape[0] - 1, ctrl.shape[1] - 1
    ku, mu = _bezier_knots(m, interval_u, "interval_u")
    kv, mv = _bezier_knots(n, interval_v, "interval_v")
    if rational:
        poles, weights = from_homogeneous(ctrl)
        return NurbsSurface((m, n), ku, mu, kv, mv, poles, weights)
    return NurbsSurface((m, n), ku, mu, kv, mv, ctrl)
