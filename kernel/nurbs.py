"""NURBS curve and surface value types with vectorised evaluation.

Conventions follow OpenCascade (``Geom_BSplineCurve`` / ``Geom_BSplineSurface``):

* ``knots`` are the *distinct* knot values, strictly increasing, and ``mults`` their
  multiplicities.
* Non-periodic: ``sum(mults) == n_poles + degree + 1``; end multiplicities are at most
  ``degree + 1`` and interior ones at most ``degree``.
* Periodic: ``mults[0] == mults[-1] <= degree``, every multiplicity at most ``degree`` and
  ``sum(mults[:-1]) == n_poles``; poles are used cyclically.  On the span that starts at
  ``knots[i]`` the first pole used is ``sum(mults[:i+1]) - mults[0]`` (OCC's
  ``BSplCLib::PoleIndex``), which fixes which pole belongs to which basis function.
* Weights, when given, are strictly positive; ``None`` means a polynomial spline.
* At a knot, evaluation takes the span to its right (right-continuous derivatives), except at the
  end of the domain, which belongs to the last span; for periodic splines too, as OCC does.
  Periodic parameters outside the domain are wrapped into it; non-periodic ones extrapolate
  the end spans.

Evaluation uses the Cox-de Boor recurrence for basis functions and their derivatives
(Piegl & Tiller, *The NURBS Book*, A2.3), vectorised over arrays of parameters, and the
quotient rule on homogeneous coordinates for rational splines (ibid. A4.2, A4.4).
"""

from __future__ import annotations

from math import comb
from typing import Any, Sequence

import numpy as np

MAX_DEGREE = 25
"""The largest B-spline degree OpenCascade accepts (``Geom_BSplineCurve::MaxDegree``)."""

__all__ = [
    "MAX_DEGREE",
    "NurbsCurve",
    "NurbsSurface",
    "flat_knots",
    "basis_derivatives",
]


# --------------------------------------------------------------------------- validation


def _check_degree(degree: Any, name: str) -> int:
    if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {degree!r}")
    degree = int(degree)
    if not 1 <= degree <= MAX_DEGREE:
        raise ValueError(f"{name} must be between 1 and {MAX_DEGREE} (OCC's limit), got {degree}")
    return degree


def _check_knots(knots: Any, mults: Any, degree: int, periodic: bool, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Validate distinct knots and multiplicities; return them as arrays."""
    knots_a = np.array(knots, dtype=float)  # a copy: the value type freezes it, the caller's stays
    if knots_a.ndim != 1 or knots_a.size < 2:
        raise ValueError(f"{name}knots must be a 1-D sequence of at least 2 values, got shape {knots_a.shape}")
    if not np.all(np.isfinite(knots_a)):
        raise ValueError(f"{name}knots must be finite, got {knots_a.tolist()}")
    if np.any(np.diff(knots_a) <= 0):
        raise ValueError(f"{name}knots must be distinct and strictly increasing, got {knots_a.tolist()}")
    mults_raw = np.asarray(mults)
    if mults_raw.shape != knots_a.shape:
        raise ValueError(
            f"{name}mults must have one entry per knot ({knots_a.size}), got shape {mults_raw.shape}")
    if not np.all(np.isfinite(mults_raw.astype(float))) or np.any(mults_raw.astype(float) != np.round(mults_raw.astype(float))):
        raise ValueError(f"{name}mults must be whole numbers, got {mults_raw.tolist()}")
    mults_a = mults_raw.astype(int)
    if np.any(mults_a < 1):
        raise ValueError(f"{name}mults must be at least 1, got {mults_a.tolist()}")
    if periodic:
        if mults_a[0] != mults_a[-1]:
            raise ValueError(
                f"{name}mults of a periodic spline must be equal at both ends, got {mults_a[0]} and {mults_a[-1]}")
        if np.any(mults_a > degree):
            raise ValueError(
                f"{name}mults of a periodic spline must be at most the degree {degree}, got {mults_a.tolist()}")
    else:
        if mults_a[0] > degree + 1 or mults_a[-1] > degree + 1:
            raise ValueError(
                f"{name}mults at the ends must be at most degree + 1 = {degree + 1}, got {mults_a.tolist()}")
        if mults_a.size > 2 and np.any(mults_a[1:-1] > degree):
            raise ValueError(
                f"{name}mults of interior knots must be at most the degree {degree}, got {mults_a.tolist()}")
    return knots_a, mults_a


def _check_enough_poles(n: int, degree: int, periodic: bool, name: str) -> None:
    """A spline needs poles; a periodic one at least degree + 1 per period, else its basis
    functions wrap onto themselves (OCC then evaluates something else than the definition)."""
    if n < 1:
        raise ValueError(f"the {name}knots and mults give {n} poles, too few for a spline")
    if periodic and n < degree + 1:
        raise ValueError(f"a periodic spline of degree {degree} needs at least {degree + 1} poles per "
                         f"period; the {name}knots and mults give {n}")


def _pole_count(mults: np.ndarray, degree: int, periodic: bool) -> int:
    return int(mults[:-1].sum()) if periodic else int(mults.sum()) - degree - 1


def flat_knots(knots: np.ndarray, mults: np.ndarray, degree: int, periodic: bool) -> np.ndarray:
    """The flat knot sequence used for evaluation.

    Non-periodic: each knot repeated by its multiplicity (length ``n_poles + degree + 1``).
    Periodic: the periodic extension of one period, starting ``degree + 1 - mults[0]`` knots
    before ``knots[0]``, of length ``n_poles + 2 * degree + 1``; it belongs with the poles
    extended cyclically to ``n_poles + degree`` (see the module docstring for the indexing).
    """
    knots = np.asarray(knots, dtype=float)
    mults = np.asarray(mults, dtype=int)
    if not periodic:
        return np.repeat(knots, mults)
    period = knots[-1] - knots[0]
    one = np.repeat(knots[:-1], mults[:-1])  # one period, length n_poles
    n = one.size
    lead = degree + 1 - int(mults[0])
    length = n + 2 * degree + 1
    idx = np.arange(length) - lead
    shift, pos = np.divmod(idx, n)
    flat = one[pos] + shift * period
    flat[(shift == 1) & (pos < mults[0])] = knots[-1]  # knots[0] + T is knots[-1] only up to rounding
    return flat


def basis_derivatives(flat: np.ndarray, degree: int, span: np.ndarray, u: np.ndarray, order: int) -> np.ndarray:
    """Non-zero B-spline basis functions and derivatives, vectorised over parameters.

    Piegl & Tiller A2.3.  ``span[i]`` is the flat-knot index k with ``flat[k] <= u[i] < flat[k+1]``.
    Returns an array of shape ``(len(u), order + 1, degree + 1)`` where ``[i, d, j]`` is the d-th
    derivative of basis function ``span[i] - degree + j`` at ``u[i]``.
    """
    p = degree
    npt = u.size
    left = np.empty((npt, p + 1))
    right = np.empty((npt, p + 1))
    ndu = np.empty((npt, p + 1, p + 1))  # ndu[:, j, r]: basis (upper) and knot differences (lower)
    ndu[:, 0, 0] = 1.0
    for j in range(1, p + 1):
        left[:, j] = u - flat[span + 1 - j]
        right[:, j] = flat[span + j] - u
        saved = np.zeros(npt)
        for r in range(j):
            ndu[:, j, r] = right[:, r + 1] + left[:, j - r]
            temp = ndu[:, r, j - 1] / ndu[:, j, r]
            ndu[:, r, j] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        ndu[:, j, j] = saved
    ders = np.zeros((npt, order + 1, p + 1))
    ders[:, 0, :] = ndu[:, :, p]
    nd = min(order, p)
    a = np.zeros((npt, 2, p + 1))
    for r in range(p + 1):
        s1, s2 = 0, 1
        a[:, 0, :] = 0.0
        a[:, 0, 0] = 1.0
        for k in range(1, nd + 1):
            d = np.zeros(npt)
            rk = r - k
            pk = p - k
            a[:, s2, :] = 0.0
            if r >= k:
                a[:, s2, 0] = a[:, s1, 0] / ndu[:, pk + 1, rk]
                d = a[:, s2, 0] * ndu[:, rk, pk]
            j1 = 1 if rk >= -1 else -rk
            j2 = k - 1 if r - 1 <= pk else p - r
            for j in range(j1, j2 + 1):
                a[:, s2, j] = (a[:, s1, j] - a[:, s1, j - 1]) / ndu[:, pk + 1, rk + j]
                d = d + a[:, s2, j] * ndu[:, rk + j, pk]
            if r <= pk:
                a[:, s2, k] = -a[:, s1, k - 1] / ndu[:, pk + 1, r]
                d = d + a[:, s2, k] * ndu[:, r, pk]
            ders[:, k, r] = d
            s1, s2 = s2, s1
    factor = float(p)
    for k in range(1, nd + 1):
        ders[:, k, :] *= factor
        factor *= p - k
    return ders


class _Direction:
    """Knot data of one parametric direction, precomputed for evaluation."""

    __slots__ = ("degree", "knots", "mults", "periodic", "n_poles", "flat", "first", "last", "pole_index",
                 "start", "end")

    def __init__(self, degree: int, knots: np.ndarray, mults: np.ndarray, periodic: bool):
        self.degree = degree
        self.knots = knots
        self.mults = mults
        self.periodic = periodic
        self.n_poles = _pole_count(mults, degree, periodic)
        self.flat = flat_knots(knots, mults, degree, periodic)
        if periodic:
            self.pole_index = np.arange(self.n_poles + degree) % self.n_poles
            n_basis = self.n_poles + degree
        else:
            self.pole_index = np.arange(self.n_poles)
            n_basis = self.n_poles
        # the domain is [flat[p], flat[n]] (OCC's FirstParameter/LastParameter): the knot range for
        # clamped and periodic splines, narrower for unclamped ones (end multiplicity < p + 1)
        self.start, self.end = float(self.flat[degree]), float(self.flat[n_basis])
        self.first = int(np.searchsorted(self.flat, self.start, side="right")) - 1
        self.last = int(np.searchsorted(self.flat, self.end, side="left")) - 1

    def spans(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wrap periodic parameters and locate their spans (last span closed at the end)."""
        u = np.asarray(u, dtype=float)
        if self.periodic:
            a, b = self.start, self.end
            # wrap only what is outside [a, b]: a + mod(u - a, T) may round a knot down, and OCC
            # evaluates u == b on the last span (the left limit), as a non-periodic spline would
            outside = (u < a) | (u > b)
            if np.any(outside):
                w = a + np.mod(u - a, b - a)
                w = np.where(w >= b, a, w)  # mod may round up to the period
                u = np.where(outside, w, u)
        span = np.searchsorted(self.flat, u, side="right") - 1
        span = np.clip(span, self.first, self.last)
        return u, span

    def basis(self, u: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
        """Return (first pole index per point, basis derivatives (npt, order+1, degree+1))."""
        u, span = self.spans(u)
        ders = basis_derivatives(self.flat, self.degree, span, u, order)
        return span - self.degree, ders


def _rational_curve_derivatives(hom: np.ndarray, order: int) -> np.ndarray:
    """Derivatives of C = A / w from those of (A, w) (Piegl & Tiller A4.2).

    ``hom`` has shape (order+1, npt, dim+1) with the weight last.
    """
    a = hom[..., :-1]
    w = hom[..., -1:]
    out = np.empty_like(a)
    for k in range(order + 1):
        v = a[k].copy()
        for i in range(1, k + 1):
            v -= comb(k, i) * w[i] * out[k - i]
        out[k] = v / w[0]
    return out


def _rational_surface_derivatives(hom: np.ndarray, order: int) -> np.ndarray:
    """Derivatives of S = A / w from those of (A, w) (Piegl & Tiller A4.4).

    ``hom`` has shape (order+1, order+1, npt, dim+1); returns (order+1, order+1, npt, dim).
    """
    a = hom[..., :-1]
    w = hom[..., -1:]
    out = np.empty_like(a)
    for k in range(order + 1):
        for l in range(order + 1):
            v = a[k, l].copy()
            for j in range(1, l + 1):
                v -= comb(l, j) * w[0, j] * out[k, l - j]
            for i in range(1, k + 1):
                v -= comb(k, i) * w[i, 0] * out[k - i, l]
                v2 = np.zeros_like(v)
                for j in range(1, l + 1):
                    v2 += comb(l, j) * w[i, j] * out[k - i, l - j]
                v -= comb(k, i) * v2
            out[k, l] = v / w[0, 0]
    return out


def _as_float_array(values: Any, name: str) -> np.ndarray:
    try:
        arr = np.array(values, dtype=float)  # a copy: value types freeze it, the caller's array stays
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numbers: {exc}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or infinity)")
    return arr


def _check_weights(weights: Any, shape: tuple[int, ...]) -> np.ndarray | None:
    if weights is None:
        return None
    w = _as_float_array(weights, "weights")
    if w.shape != shape:
        raise ValueError(f"weights must have shape {shape} (one per pole), got {w.shape}")
    if np.any(w <= 0):
        raise ValueError(f"weights must be strictly positive, smallest is {w.min()!r}")
    return w


def _freeze(*arrays: np.ndarray | None) -> None:
    for a in arrays:
        if a is not None:
            a.setflags(write=False)


# --------------------------------------------------------------------------- curves


class NurbsCurve:
    """A B-spline or NURBS curve in any dimension (OCC's knot convention).

    Parameters
    ----------
    degree : int, 1..25
    knots, mults : distinct increasing knots and their multiplicities
    poles : array (n_poles, dim); a 1-D array is a scalar function (dim 1)
    weights : array (n_poles,) of positive numbers, or None for a polynomial spline
    periodic : bool

    ``C(u) = sum_i N_i,p(u) w_i P_i / sum_i N_i,p(u) w_i``.
    """

    __slots__ = ("degree", "knots", "mults", "poles", "weights", "periodic", "_dir")

    def __init__(self, degree: int, knots: Sequence[float], mults: Sequence[int], poles: Any,
                 weights: Any = None, periodic: bool = False):
        self.degree = _check_degree(degree, "degree")
        self.periodic = bool(periodic)
        self.knots, self.mults = _check_knots(knots, mults, self.degree, self.periodic, "")
        poles_a = _as_float_array(poles, "poles")
        if poles_a.ndim == 1:
            poles_a = poles_a[:, None]
        if poles_a.ndim != 2 or poles_a.shape[1] < 1:
            raise ValueError(f"poles must have shape (n_poles, dim), got {poles_a.shape}")
        n = _pole_count(self.mults, self.degree, self.periodic)
        _check_enough_poles(n, self.degree, self.periodic, "")
        if poles_a.shape[0] != n:
            rule = "sum(mults[:-1])" if self.periodic else "sum(mults) - degree - 1"
            raise ValueError(f"wrong pole count: {rule} = {n} poles expected, got {poles_a.shape[0]}")
        self.poles = poles_a
        self.weights = _check_weights(weights, (n,))
        _freeze(self.knots, self.mults, self.poles, self.weights)
        self._dir = _Direction(self.degree, self.knots, self.mults, self.periodic)

    # -- properties
    @property
    def dim(self) -> int:
        return self.poles.shape[1]

    @property
    def n_poles(self) -> int:
        return self.poles.shape[0]

    @property
    def is_rational(self) -> bool:
        return self.weights is not None

    @property
    def domain(self) -> tuple[float, float]:
        """``[flat[p], flat[n]]``: the knot range, narrower for an unclamped spline (as OCC)."""
        return self._dir.start, self._dir.end

    def flat_knots(self) -> np.ndarray:
        return self._dir.flat.copy()

    def homogeneous_poles(self) -> np.ndarray:
        """Poles ``(w P, w)`` of shape (n_poles, dim + 1)."""
        w = self.weights if self.weights is not None else np.ones(self.n_poles)
        return np.hstack([self.poles * w[:, None], w[:, None]])

    # -- evaluation
    def derivatives(self, u: Any, order: int = 1) -> np.ndarray:
        """Point and derivatives up to ``order``: shape ``(order + 1,) + u.shape + (dim,)``."""
        if order < 0:
            raise ValueError(f"order must be non-negative, got {order}")
        u = np.asarray(u, dtype=float)
        shape = u.shape
        first, ders = self._dir.basis(u.ravel(), order)
        p = self.degree
        idx = self._dir.pole_index[first[:, None] + np.arange(p + 1)]  # (npt, p+1)
        if self.weights is None:
            ctrl = self.poles[idx]  # (npt, p+1, dim)
            out = np.einsum("ndj,njk->dnk", ders, ctrl)
        else:
            ctrl = self.homogeneous_poles()[idx]
            hom = np.einsum("ndj,njk->dnk", ders, ctrl)
            out = _rational_curve_derivatives(hom, order)
        return out.reshape((order + 1,) + shape + (self.dim,))

    def evaluate(self, u: Any) -> np.ndarray:
        """Points: shape ``u.shape + (dim,)``."""
        return self.derivatives(u, 0)[0]

    __call__ = evaluate

    def tangent(self, u: Any) -> np.ndarray:
        d = self.derivatives(u, 1)[1]
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    # -- conversions
    def to_dict(self) -> dict:
        """The JOBS.md NURBS-curve JSON form."""
        poles = self.poles[:, 0].tolist() if self.dim == 1 else self.poles.tolist()
        return {"degree": self.degree, "knots": self.knots.tolist(), "mults": self.mults.tolist(),
                "poles": poles, "weights": None if self.weights is None else self.weights.tolist(),
                "periodic": self.periodic}

    @classmethod
    def from_dict(cls, data: dict) -> "NurbsCurve":
        if not isinstance(data, dict):
            raise ValueError(f"a NURBS curve must be an object, got {type(data).__name__}")
        missing = [k for k in ("degree", "knots", "mults", "poles") if k not in data]
        if missing:
            raise ValueError(f"NURBS curve misses the field(s) {', '.join(missing)}")
        return cls(data["degree"], data["knots"], data["mults"], data["poles"],
                   data.get("weights"), bool(data.get("periodic", False)))

    def with_poles(self, poles: Any, weights: Any = "same") -> "NurbsCurve":
        w = self.weights if isinstance(weights, str) and weights == "same" else weights
        return NurbsCurve(self.degree, self.knots, self.mults, poles, w, self.periodic)

    def __repr__(self) -> str:
        kind = "rational" if self.is_rational else "polynomial"
        per = ", periodic" if self.periodic else ""
        return (f"NurbsCurve(degree={self.degree}, {self.n_poles} poles in {self.dim}D, "
                f"{kind}, domain={self.domain}{per})")


# --------------------------------------------------------------------------- surfaces


class NurbsSurface:
    """A tensor-product B-spline or NURBS surface (OCC's knot convention per direction).

    ``poles`` has shape (n_u, n_v, dim), ``weights`` (n_u, n_v) or None; ``degree``,
    ``periodic`` are pairs (u, v).  ``S(u, v) = sum_ij N_i(u) M_j(v) w_ij P_ij / sum_ij N_i M_j w_ij``.
    """

    __slots__ = ("degree", "knots_u", "mults_u", "knots_v", "mults_v", "poles", "weights",
                 "periodic", "_du", "_dv")

    def __init__(self, degree: Sequence[int], knots_u: Sequence[float], mults_u: Sequence[int],
                 knots_v: Sequence[float], mults_v: Sequence[int], poles: Any, weights: Any = None,
                 periodic: Sequence[bool] = (False, False)):
        try:
            du, dv = degree
        except (TypeError, ValueError):
            raise ValueError(f"degree must be a pair (degree_u, degree_v), got {degree!r}") from None
        try:
            pu, pv = periodic
        except (TypeError, ValueError):
            raise ValueError(f"periodic must be a pair of booleans, got {periodic!r}") from None
        du = _check_degree(du, "degree_u")
        dv = _check_degree(dv, "degree_v")
        self.degree = (du, dv)
        self.periodic = (bool(pu), bool(pv))
        self.knots_u, self.mults_u = _check_knots(knots_u, mults_u, du, self.periodic[0], "u ")
        self.knots_v, self.mults_v = _check_knots(knots_v, mults_v, dv, self.periodic[1], "v ")
        nu = _pole_count(self.mults_u, du, self.periodic[0])
        nv = _pole_count(self.mults_v, dv, self.periodic[1])
        for n, d, name, per in ((nu, du, "u ", self.periodic[0]), (nv, dv, "v ", self.periodic[1])):
            _check_enough_poles(n, d, per, name)
        poles_a = _as_float_array(poles, "poles")
        if poles_a.ndim != 3:
            raise ValueError(f"poles must have shape (n_u, n_v, dim), got {poles_a.shape}")
        if poles_a.shape[:2] != (nu, nv):
            raise ValueError(
                f"wrong pole count: the knots and mults give {nu} x {nv} poles, got "
                f"{poles_a.shape[0]} x {poles_a.shape[1]}")
        self.poles = poles_a
        self.weights = _check_weights(weights, (nu, nv))
        _freeze(self.knots_u, self.mults_u, self.knots_v, self.mults_v, self.poles, self.weights)
        self._du = _Direction(du, self.knots_u, self.mults_u, self.periodic[0])
        self._dv = _Direction(dv, self.knots_v, self.mults_v, self.periodic[1])

    @property
    def dim(self) -> int:
        return self.poles.shape[2]

    @property
    def shape(self) -> tuple[int, int]:
        """Number of poles (n_u, n_v)."""
        return self.poles.shape[0], self.poles.shape[1]

    @property
    def is_rational(self) -> bool:
        return self.weights is not None

    @property
    def domain(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return (self._du.start, self._du.end), (self._dv.start, self._dv.end)

    def homogeneous_poles(self) -> np.ndarray:
        w = self.weights if self.weights is not None else np.ones(self.shape)
        return np.concatenate([self.poles * w[..., None], w[..., None]], axis=2)

    def derivatives(self, u: Any, v: Any, order: int = 1) -> np.ndarray:
        """Partial derivatives ``D[k, l] = d^(k+l) S / du^k dv^l`` for k, l <= order.

        Returns shape ``(order + 1, order + 1) + shape + (dim,)`` where ``shape`` is the broadcast
        shape of u and v.  (Entries with k + l > order are computed too; they are exact.)
        """
        if order < 0:
            raise ValueError(f"order must be non-negative, got {order}")
        u, v = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(v, dtype=float))
        shape = u.shape
        fu, nu_d = self._du.basis(u.ravel(), order)
        fv, nv_d = self._dv.basis(v.ravel(), order)
        pu, pv = self.degree
        iu = self._du.pole_index[fu[:, None] + np.arange(pu + 1)]  # (npt, pu+1)
        iv = self._dv.pole_index[fv[:, None] + np.arange(pv + 1)]
        ctrl_src = self.poles if self.weights is None else self.homogeneous_poles()
        ctrl = ctrl_src[iu[:, :, None], iv[:, None, :]]  # (npt, pu+1, pv+1, c)
        hom = np.einsum("nka,nlb,nabc->klnc", nu_d, nv_d, ctrl, optimize=True)
        out = hom if self.weights is None else _rational_surface_derivatives(hom, order)
        return out.reshape((order + 1, order + 1) + shape + (self.dim,))

    def evaluate(self, u: Any, v: Any) -> np.ndarray:
        return self.derivatives(u, v, 0)[0, 0]

    __call__ = evaluate

    def normal(self, u: Any, v: Any) -> np.ndarray:
        """Unit normal ``Su x Sv / |Su x Sv|`` (NaN where the surface is singular)."""
        d = self.derivatives(u, v, 1)
        n = np.cross(d[1, 0], d[0, 1])
        norm = np.linalg.norm(n, axis=-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(norm > 0, n / np.where(norm > 0, norm, 1.0), np.nan)

    def to_dict(self) -> dict:
        return {"degree": list(self.degree), "knots_u": self.knots_u.tolist(),
                "mults_u": self.mults_u.tolist(), "knots_v": self.knots_v.tolist(),
                "mults_v": self.mults_v.tolist(), "poles": self.poles.tolist(),
                "weights": None if self.weights is None else self.weights.tolist(),
                "periodic": list(self.periodic)}

    @classmethod
    def from_dict(cls, data: dict) -> "NurbsSurface":
        if not isinstance(data, dict):
            raise ValueError(f"a NURBS surface must be an object, got {type(data).__name__}")
        missing = [k for k in ("degree", "knots_u", "mults_u", "knots_v", "mults_v", "poles") if k not in data]
        if missing:
            raise ValueError(f"NURBS surface misses the field(s) {', '.join(missing)}")
        return cls(data["degree"], data["knots_u"], data["mults_u"], data["knots_v"], data["mults_v"],
                   data["poles"], data.get("weights"), tuple(data.get("periodic", (False, False))))

    def with_poles(self, poles: Any, weights: Any = "same") -> "NurbsSurface":
        w = self.weights if isinstance(weights, str) and weights == "same" else weights
        return NurbsSurface(self.degree, self.knots_u, self.mults_u, self.knots_v, self.mults_v,
                            poles, w, self.periodic)

    def __repr__(self) -> str:
        kind = "rational" if self.is_rational else "polynomial"
        return (f"NurbsSurface(degree={self.degree}, poles={self.shape}, {kind}, "
                f"domain={self.domain}, periodic={self.periodic})")
