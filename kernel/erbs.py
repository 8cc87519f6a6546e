"""ERBS curves and tensor-product surfaces (Laksa, *Blending technics for Curve and Surface constructions*).

An ERBS curve blends local curves with a B-function B: on a knot interval [a, b] where the local curves
L and R (centred at a and b) are active,

    c(t) = L(omega_L(t)) (1 - B(w)) + R(omega_R(t)) B(w),   w = (t - a) / (b - a),

with ``omega`` the affine map of a local curve's support onto its own domain (book Def. 7.6/7.7, eq. 8.3).
Derivatives follow from Leibniz' rule (book 8.4-8.6): with D = R o omega_R - L o omega_L,

    c^(j) = L^(j) + sum_{i=0..j} C(j, i) B^(i)(w) / (b - a)^i D^(j-i),

where the derivatives of ``L o omega_L`` with respect to the global t carry the factor
``((s1 - s0) / (support length))^j`` of the affine map (book Thm 7.4).

Knot conventions (JOBS.md, "ERBS curves and surfaces"; the project's external interface):

* **Open**, n local curves: ``knots`` has n + 2 values t0 = t1 <= ... <= tn = t(n+1).  Local curve i
  (0-based) is centred at t(i+1) and lives on [t(i), t(i+2)].  The domain is [t1, tn].
  A *double interior knot* t(i) == t(i+1) (multiplicity 2, never more; book Sec. 7.8) is a **break**: the
  interval between them has zero length and is skipped; on its left the curve ends at the local curve
  centred at t(i) (B(1) = 1), on its right it starts at the one centred at t(i+1).  The curve is C0 there
  only if the two local curves meet, otherwise it jumps; derivatives are in general discontinuous (a
  corner).  Evaluation at the break takes the right side (``side="left"`` for the left limit).
* **Closed**, n local curves: ``knots`` has n + 1 strictly increasing values t0 < ... < tn, period
  T = tn - t0, extended periodically (t(-1) = t(n-1) - T, t(n+1) = t1 + T).  Local curve i is centred at
  t(i) and lives on [t(i-1), t(i+1)]; curve n is curve 0.  The domain is [t0, tn); parameters are wrapped.

Local curves (domain in brackets) each carry a homogeneous affine map ``matrix`` ((dim+1) x (dim+1),
last row (0, ..., 0, 1)) applied to the value (homogeneous coordinate 1) and to derivatives (coordinate 0)
(book Sec. 8.5), so a local curve can be translated, rotated or scaled without changing its data:
:class:`BezierLocalCurve` [0, 1], :class:`NurbsLocalCurve` [its knot range], :class:`ArcLocalCurve`
[arc-length parameter, book eq. 8.18], :class:`CallableLocalCurve` [any].  Patches:
:class:`BezierLocalPatch` [0, 1]^2, :class:`NurbsLocalPatch`, :class:`CallableLocalPatch`.

Surfaces (book Ch. 10): the tensor product; on a cell the four active patches are blended first in u with
B(w_u), then in v with B(w_v) (book Alg. 6/7); ``derivatives(u, v, order)`` gives the matrix of partial
derivatives D_u^a D_v^b S, a, b <= order.

Hermite construction (book 7.9, 8.3.1, 10.4): the local Bezier curve of degree d centred at knot t_i is
the one whose derivatives at omega_i(t_i) equal delta_i^-j g^(j)(t_i), j <= d (eq. 8.12/8.13; patches
eq. 10.21).  It is computed here in closed form (the Taylor polynomial's Bezier points are blossom values,
no matrix inversion), then translated so that the interpolation point is the local origin, the translation
kept in the local curve's matrix (book 8.3.1).  Since B^(j)(0) = B^(j)(1) = 0 for j <= S (the Hermite
order of B; infinite for the ERB), the ERBS matches g to order min(d, S) at every knot (Thm 7.4)... and to
every order d for the ERB.

JSON (JOBS.md): ``{"kind": "curve", "bfunction": {...}, "knots": [...], "closed": bool,
"local_curves": [{"kind": "bezier", "poles": [...], "weights": null}, {"kind": "nurbs", ...}]}``; surfaces
``knots_u, closed_u, knots_v, closed_v, local_patches``.  Affine maps are baked into the poles on output
(exact for Bezier and NURBS, which are affinely invariant).  ``closed`` and ``weights`` are optional
(default false / null); every other field is required.  Extension: ``{"kind": "arc", "curvature",
"domain", "matrix"}`` (an arc is trigonometric, not NURBS; the conversion job cannot take it).
"""

from __future__ import annotations

import copy
from math import comb, factorial
from typing import Any, Callable, NamedTuple, Sequence

import numpy as np

from .bezier import (bezier_derivatives, patch_derivatives, rational_bezier_derivatives,
                     rational_patch_derivatives, restrict, restrict_patch, to_homogeneous)
from .nurbs import NurbsCurve, NurbsSurface, _as_float_array

__all__ = [
    "LocalCurve", "BezierLocalCurve", "NurbsLocalCurve", "ArcLocalCurve", "CallableLocalCurve",
    "LocalPatch", "BezierLocalPatch", "NurbsLocalPatch", "CallableLocalPatch",
    "ErbsCurve", "ErbsSurface", "IntervalPiece", "CellPiece",
    "taylor_to_bezier_matrix", "local_curve_from_json", "local_patch_from_json", "erbs_from_json",
]


# --------------------------------------------------------------------------- helpers


def _default_bfunction():
    from .bfunctions import ERBFunction
    return ERBFunction()


def _bfunction_from_json(d: Any):
    from .bfunctions import bfunction_from_json
    return bfunction_from_json(d)


def _check_bfunction(b: Any, name: str = "bfunction"):
    if b is None:
        return _default_bfunction()
    if not callable(getattr(b, "derivatives", None)):
        raise ValueError(f"{name} must be a B-function (with .derivatives(t, order)), got {type(b).__name__}")
    return b


def _bfunction_max_order(b: Any) -> int:
    m = getattr(b, "max_order", None)
    if m is None:
        return 1 << 30
    return int(m)


def _check_order(order: Any, limit: int | None = None, name: str = "order") -> int:
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise ValueError(f"{name} must be a non-negative integer, got {order!r}")
    order = int(order)
    if limit is not None and order > limit:
        raise ValueError(f"{name} {order} is above what the B-function provides ({limit})")
    return order


_floats = _as_float_array  # finite float arrays, ValueError naming the field


def _check_matrix(matrix: Any, dim: int) -> np.ndarray:
    if matrix is None:
        return np.eye(dim + 1)
    m = _floats(matrix, "matrix")
    if m.shape != (dim + 1, dim + 1):
        raise ValueError(f"matrix must be a homogeneous ({dim + 1} x {dim + 1}) matrix for a {dim}-D local "
                         f"object, got shape {m.shape}")
    last = np.zeros(dim + 1)
    last[-1] = 1.0
    if not np.array_equal(m[-1], last):
        raise ValueError(f"matrix must be affine: its last row must be {last.tolist()}, got {m[-1].tolist()}")
    return m


def _apply_affine(matrix: np.ndarray, ders: np.ndarray, value_axes: int) -> np.ndarray:
    """Apply ``matrix`` to derivative arrays: the first ``value_axes`` axes are derivative orders; the
    entry with all orders 0 is the value (translated), the rest are vectors (not translated)."""
    dim = matrix.shape[0] - 1
    a, b = matrix[:dim, :dim], matrix[:dim, dim]
    out = ders @ a.T
    out[(0,) * value_axes] += b
    return out


def _bake_poles(matrix: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Poles (..., dim) mapped by the affine matrix (affine invariance of (rational) Bezier/NURBS)."""
    dim = matrix.shape[0] - 1
    return poles @ matrix[:dim, :dim].T + matrix[:dim, dim]


def taylor_to_bezier_matrix(degree: int, s0: float) -> np.ndarray:
    """The (d+1) x (d+1) matrix T with ``poles = T @ a`` for the Bezier curve on [0, 1] of
    ``q(s) = sum_j a_j (s - s0)^j``.

    The Bezier points are blossom values q[0^(d-i), 1^i] (PBP Ch. 3), and the blossom of (s - s0)^j in
    degree d is the average over j-subsets of prod (x_k - s0), so
    ``T[i, j] = sum_m C(i, m) C(d - i, j - m) (1 - s0)^m (-s0)^(j - m) / C(d, j)``.
    This solves the book's Hermite system (8.12) in closed form: q^(j)(s0) = j! a_j.
    """
    d = int(degree)
    t = np.zeros((d + 1, d + 1))
    for i in range(d + 1):
        for j in range(d + 1):
            acc = 0.0
            for m in range(max(0, j - (d - i)), min(i, j) + 1):
                acc += comb(i, m) * comb(d - i, j - m) * (1.0 - s0) ** m * (-s0) ** (j - m)
            t[i, j] = acc / comb(d, j)
    return t


# --------------------------------------------------------------------------- local curves


class _BezierControl:
    """Control points of a Bezier local piece with its affine map baked in: (points, False), or
    (homogeneous points, True) when it is rational."""

    def baked_poles(self) -> np.ndarray:
        return _bake_poles(self.matrix, self.poles)

    def _bezier_ctrl(self):
        p = self.baked_poles()
        if self.weights is None:
            return p, False
        return to_homogeneous(p, self.weights), True


class LocalCurve:
    """Base class of local curves: a parametric curve over ``domain`` with a homogeneous affine ``matrix``.

    Subclasses implement ``_local_derivatives(s, order)`` (before the map), shape
    ``(order + 1,) + s.shape + (dim,)``.
    """

    kind = "local"

    def __init__(self, dim: int, domain: Sequence[float], matrix: Any = None):
        self.dim = int(dim)
        d = _floats(domain, "domain")
        if d.shape != (2,) or not d[0] < d[1]:
            raise ValueError(f"domain must be an increasing pair (s0, s1), got {np.asarray(domain).tolist()}")
        self.domain = (float(d[0]), float(d[1]))
        self.matrix = _check_matrix(matrix, self.dim)

    def _local_derivatives(self, s: np.ndarray, order: int) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def derivatives(self, s: Any, order: int = 1) -> np.ndarray:
        """Point and derivatives d^k/ds^k up to ``order`` after the affine map:
        shape ``(order + 1,) + s.shape + (dim,)``."""
        order = _check_order(order)
        s = _floats(s, "s")
        raw = self._local_derivatives(s, order)
        return _apply_affine(self.matrix, raw, 1)

    def evaluate(self, s: Any) -> np.ndarray:
        return self.derivatives(s, 0)[0]

    __call__ = evaluate

    # -- affine editing (new objects; the data is shared, only the map changes)
    def transformed(self, matrix: Any) -> "LocalCurve":
        """A copy whose map is ``matrix @ self.matrix`` (``matrix`` applied after the current map)."""
        m = _check_matrix(matrix, self.dim)
        out = copy.copy(self)
        out.matrix = m @ self.matrix
        return out

    def origin(self) -> np.ndarray:
        """The image of the local origin (for Hermite-built curves: the interpolation point)."""
        return self.matrix[:self.dim, self.dim].copy()

    def translated(self, shift: Any) -> "LocalCurve":
        m = np.eye(self.dim + 1)
        m[:self.dim, self.dim] = _floats(shift, "shift").reshape(self.dim)
        return self.transformed(m)

    def linear_mapped(self, a: Any, centre: Any = None) -> "LocalCurve":
        """Apply the linear map ``a`` (dim x dim) about ``centre`` (default: :meth:`origin`)."""
        a = _floats(a, "linear map")
        if a.shape != (self.dim, self.dim):
            raise ValueError(f"linear map must be {self.dim} x {self.dim}, got {a.shape}")
        c = self.origin() if centre is None else _floats(centre, "centre").reshape(self.dim)
        m = np.eye(self.dim + 1)
        m[:self.dim, :self.dim] = a
        m[:self.dim, self.dim] = c - a @ c
        return self.transformed(m)

    def scaled(self, factor: float, centre: Any = None) -> "LocalCurve":
        """Uniform scaling by ``factor`` about ``centre`` (default: :meth:`origin`)."""
        return self.linear_mapped(float(factor) * np.eye(self.dim), centre)

    def rotated(self, rotation: Any, centre: Any = None) -> "LocalCurve":
        """Rotation matrix ``rotation`` about ``centre`` (default: :meth:`origin`)."""
        return self.linear_mapped(rotation, centre)

    def to_json(self) -> dict:
        raise ValueError(f"a {type(self).__name__} has no JSON form (JOBS.md knows bezier and nurbs)")

    # for interval_pieces: control points of the mapped curve if it is a single Bezier segment
    def _bezier_ctrl(self) -> tuple[np.ndarray, bool] | None:
        return None


class BezierLocalCurve(_BezierControl, LocalCurve):
    """A (rational) Bezier curve over [0, 1] of any degree: ``poles`` (d+1, dim), or (d+1,) for a scalar
    law (dim 1); ``weights`` (d+1,) positive or None."""

    kind = "bezier"

    def __init__(self, poles: Any, weights: Any = None, matrix: Any = None):
        p = _floats(poles, "poles")
        if p.ndim == 1:
            p = p[:, None]
        if p.ndim != 2 or p.shape[0] < 1 or p.shape[1] < 1:
            raise ValueError(f"poles must have shape (degree + 1, dim), got {np.asarray(poles).shape}")
        self.poles = p
        if weights is not None:
            w = _floats(weights, "weights")
            if w.shape != (p.shape[0],):
                raise ValueError(f"weights must have shape ({p.shape[0]},) (one per pole), got {w.shape}")
            if np.any(w <= 0):
                raise ValueError(f"weights must be strictly positive, smallest is {w.min()!r}")
            self.weights = w
            self._hom = to_homogeneous(p, w)
        else:
            self.weights = None
            self._hom = None
        super().__init__(p.shape[1], (0.0, 1.0), matrix)

    @property
    def degree(self) -> int:
        return self.poles.shape[0] - 1

    def _local_derivatives(self, s, order):
        if self._hom is None:
            return bezier_derivatives(self.poles, s, order)
        return rational_bezier_derivatives(self._hom, s, order)

    def to_json(self) -> dict:
        p = self.baked_poles()
        return {"kind": "bezier", "poles": p[:, 0].tolist() if self.dim == 1 else p.tolist(),
                "weights": None if self.weights is None else self.weights.tolist()}


class NurbsLocalCurve(LocalCurve):
    """A kernel :class:`~kernel.nurbs.NurbsCurve` over its own knot range ``curve.domain``."""

    kind = "nurbs"

    def __init__(self, curve: NurbsCurve, matrix: Any = None):
        if not isinstance(curve, NurbsCurve):
            raise ValueError(f"NurbsLocalCurve needs a NurbsCurve, got {type(curve).__name__}")
        self.curve = curve
        super().__init__(curve.dim, curve.domain, matrix)

    def _local_derivatives(self, s, order):
        return self.curve.derivatives(s, order)

    def baked_curve(self) -> NurbsCurve:
        return self.curve.with_poles(_bake_poles(self.matrix, self.curve.poles))

    def to_json(self) -> dict:
        return {"kind": "nurbs", **self.baked_curve().to_dict()}

    def _bezier_ctrl(self):
        c = self.curve
        if c.periodic or len(c.knots) != 2 or c.mults[0] != c.degree + 1:
            return None
        p = _bake_poles(self.matrix, c.poles)
        # a single Bezier segment over [k0, k1]: reparametrise to [0, 1] by the caller's restrict
        if c.weights is None:
            return p, False
        return to_homogeneous(p, c.weights), True


class ArcLocalCurve(LocalCurve):
    """A circular arc in the book's local form (eq. 8.18), parametrised by arc length s over ``domain``:

    ``c(s) = (sin(k s) / k, (1 - cos(k s)) / k, 0, ...)`` for curvature k != 0, ``(s, 0, ...)`` for k = 0,

    so c(0) = 0, c'(0) = (1, 0, ...), c''(0) = (0, k, ...); placed in space by ``matrix`` (the book's
    frame matrix M = [x y z p], eq. 8.22).  ``dim`` >= 2.
    """

    kind = "arc"

    def __init__(self, curvature: float, domain: Sequence[float], dim: int = 3, matrix: Any = None):
        k = float(_floats(curvature, "curvature"))
        if int(dim) < 2:
            raise ValueError(f"an arc needs dim >= 2, got {dim}")
        self.curvature = k
        super().__init__(int(dim), domain, matrix)

    @classmethod
    def osculating(cls, point: Any, d1: Any, d2: Any, domain: Sequence[float]) -> "ArcLocalCurve":
        """The arc through ``point`` with unit tangent d1/|d1| and the curvature of a curve with
        derivatives d1, d2 there (book 8.4.1: x = d1/|d1|, y^ = (d2 - <x, d2> x)/|d1|^2, k = |y^|); the
        frame is completed right-handed (z = x cross y; the book's OpenGL frame is left-handed)."""
        p = _floats(point, "point").ravel()
        d1 = _floats(d1, "d1").ravel()
        d2 = _floats(d2, "d2").ravel()
        dim = p.size
        if dim < 2 or d1.size != dim or d2.size != dim:
            raise ValueError(f"point, d1 and d2 must have the same dimension >= 2, got {p.size}, {d1.size}, {d2.size}")
        speed = np.linalg.norm(d1)
        if speed == 0:
            raise ValueError("d1 must not be zero (the arc needs a tangent)")
        x = d1 / speed
        yh = (d2 - np.dot(x, d2) * x) / speed ** 2
        k = float(np.linalg.norm(yh))
        if k > 1e-300:
            y = yh / k
        else:
            k = 0.0
            e = np.eye(dim)[int(np.argmin(np.abs(x)))]
            y = e - np.dot(e, x) * x
            y /= np.linalg.norm(y)
        basis = [x, y]
        if dim == 3:
            basis.append(np.cross(x, y))
        elif dim > 3:
            q, _ = np.linalg.qr(np.column_stack([x, y, np.eye(dim)]))
            basis += [q[:, i] * 1.0 for i in range(2, dim)]
        m = np.eye(dim + 1)
        m[:dim, :dim] = np.column_stack(basis[:dim])
        m[:dim, dim] = p
        return cls(k, domain, dim, m)

    @classmethod
    def circle(cls, centre: Any, radius: float, x_dir: Any, y_dir: Any, theta0: float, theta1: float) -> "ArcLocalCurve":
        """The arc ``centre + r (cos th x + sin th y)``, th in [theta0, theta1], parametrised by arc length
        s = r th (domain [r theta0, r theta1]); x_dir, y_dir orthonormal."""
        c = _floats(centre, "centre").ravel()
        x = _floats(x_dir, "x_dir").ravel()
        y = _floats(y_dir, "y_dir").ravel()
        r = float(radius)
        if not r > 0:
            raise ValueError(f"radius must be positive, got {radius}")
        dim = c.size
        # raw point at s: (sin(s/r), 1 - cos(s/r)) r; world = c + r cos(s/r) x + r sin(s/r) y
        #   = c + r x + (raw_y) * (-x) + raw_x * y
        m = np.eye(dim + 1)
        m[:dim, 0] = y
        m[:dim, 1] = -x
        if dim == 3:
            m[:dim, 2] = np.cross(y, -x)
        elif dim > 3:
            q, _ = np.linalg.qr(np.column_stack([y, -x, np.eye(dim)]))
            m[:dim, 2:dim] = q[:, 2:dim]
        m[:dim, dim] = c + r * x
        return cls(1.0 / r, (r * float(theta0), r * float(theta1)), dim, m)

    def _local_derivatives(self, s, order):
        k = self.curvature
        out = np.zeros((order + 1,) + s.shape + (self.dim,))
        if k == 0.0:
            out[0, ..., 0] = s
            if order >= 1:
                out[1, ..., 0] = 1.0
            return out
        ks = k * s
        out[0, ..., 0] = np.sin(ks) / k
        out[0, ..., 1] = 2.0 * np.sin(0.5 * ks) ** 2 / k
        for j in range(1, order + 1):
            f = k ** (j - 1)
            out[j, ..., 0] = f * np.sin(ks + 0.5 * j * np.pi)
            out[j, ..., 1] = -f * np.cos(ks + 0.5 * j * np.pi)
        return out

    def to_json(self) -> dict:
        return {"kind": "arc", "curvature": self.curvature, "domain": list(self.domain),
                "matrix": self.matrix.tolist()}


class CallableLocalCurve(LocalCurve):
    """A sub-curve of any parametric curve: ``f(t, order)`` returns the point and derivatives up to
    ``order`` at the array t, shape ``(order + 1,) + t.shape + (dim,)`` (or without the last axis for a
    scalar law); the local curve is f over ``domain`` (GMlib's PSubCurve)."""

    kind = "callable"

    def __init__(self, f: Callable, domain: Sequence[float], dim: int | None = None, matrix: Any = None):
        if not callable(f):
            raise ValueError("f must be callable as f(t, order)")
        self.f = f
        if dim is None:
            d = _floats(domain, "domain")
            probe = np.asarray(f(np.array([0.5 * (d[0] + d[1])]), 0), dtype=float)
            dim = 1 if probe.ndim == 2 else probe.shape[-1]
        super().__init__(int(dim), domain, matrix)

    def _local_derivatives(self, s, order):
        out = np.asarray(self.f(s, order), dtype=float)
        if out.ndim == s.ndim + 1:
            out = out[..., None]
        if out.shape != (order + 1,) + s.shape + (self.dim,):
            raise ValueError(f"f(t, order) must return shape {(order + 1,) + s.shape + (self.dim,)}, got {out.shape}")
        return out


# --------------------------------------------------------------------------- local patches


class LocalPatch:
    """Base class of local patches over ``domain_u x domain_v`` with a homogeneous affine ``matrix``.

    Subclasses implement ``_local_derivatives(u, v, order)``: shape ``(order+1, order+1) + u.shape + (dim,)``.
    """

    kind = "local"

    def __init__(self, dim: int, domain_u: Sequence[float], domain_v: Sequence[float], matrix: Any = None):
        self.dim = int(dim)
        doms = []
        for name, dom in (("domain_u", domain_u), ("domain_v", domain_v)):
            d = _floats(dom, name)
            if d.shape != (2,) or not d[0] < d[1]:
                raise ValueError(f"{name} must be an increasing pair, got {np.asarray(dom).tolist()}")
            doms.append((float(d[0]), float(d[1])))
        self.domain_u, self.domain_v = doms
        self.matrix = _check_matrix(matrix, self.dim)

    def derivatives(self, u: Any, v: Any, order: int = 1) -> np.ndarray:
        order = _check_order(order)
        u, v = np.broadcast_arrays(_floats(u, "u"), _floats(v, "v"))
        raw = self._local_derivatives(u, v, order)
        return _apply_affine(self.matrix, raw, 2)

    def evaluate(self, u: Any, v: Any) -> np.ndarray:
        return self.derivatives(u, v, 0)[0, 0]

    __call__ = evaluate

    transformed = LocalCurve.transformed
    origin = LocalCurve.origin
    translated = LocalCurve.translated
    linear_mapped = LocalCurve.linear_mapped
    scaled = LocalCurve.scaled
    rotated = LocalCurve.rotated

    def to_json(self) -> dict:
        raise ValueError(f"a {type(self).__name__} has no JSON form (JOBS.md knows bezier and nurbs)")

    def _bezier_ctrl(self):
        return None


class BezierLocalPatch(_BezierControl, LocalPatch):
    """A (rational) tensor Bezier patch over [0, 1]^2: ``poles`` (du+1, dv+1, dim), ``weights``
    (du+1, dv+1) or None."""

    kind = "bezier"

    def __init__(self, poles: Any, weights: Any = None, matrix: Any = None):
        p = _floats(poles, "poles")
        if p.ndim == 2:
            p = p[..., None]
        if p.ndim != 3 or min(p.shape) < 1:
            raise ValueError(f"poles must have shape (du + 1, dv + 1, dim), got {np.asarray(poles).shape}")
        self.poles = p
        if weights is not None:
            w = _floats(weights, "weights")
            if w.shape != p.shape[:2]:
                raise ValueError(f"weights must have shape {p.shape[:2]} (one per pole), got {w.shape}")
            if np.any(w <= 0):
                raise ValueError(f"weights must be strictly positive, smallest is {w.min()!r}")
            self.weights = w
            self._hom = to_homogeneous(p, w)
        else:
            self.weights = None
            self._hom = None
        super().__init__(p.shape[2], (0.0, 1.0), (0.0, 1.0), matrix)

    @property
    def degree(self) -> tuple[int, int]:
        return self.poles.shape[0] - 1, self.poles.shape[1] - 1

    def _local_derivatives(self, u, v, order):
        if self._hom is None:
            return patch_derivatives(self.poles, u, v, order)
        return rational_patch_derivatives(self._hom, u, v, order)

    def to_json(self) -> dict:
        return {"kind": "bezier", "poles": self.baked_poles().tolist(),
                "weights": None if self.weights is None else self.weights.tolist()}


class NurbsLocalPatch(LocalPatch):
    """A kernel :class:`~kernel.nurbs.NurbsSurface` over its own domain."""

    kind = "nurbs"

    def __init__(self, surface: NurbsSurface, matrix: Any = None):
        if not isinstance(surface, NurbsSurface):
            raise ValueError(f"NurbsLocalPatch needs a NurbsSurface, got {type(surface).__name__}")
        self.surface = surface
        du, dv = surface.domain
        super().__init__(surface.dim, du, dv, matrix)

    def _local_derivatives(self, u, v, order):
        return self.surface.derivatives(u, v, order)

    def baked_surface(self) -> NurbsSurface:
        return self.surface.with_poles(_bake_poles(self.matrix, self.surface.poles))

    def to_json(self) -> dict:
        return {"kind": "nurbs", **self.baked_surface().to_dict()}


class CallableLocalPatch(LocalPatch):
    """A sub-patch of any parametric surface: ``f(u, v, order)`` returns shape
    ``(order+1, order+1) + u.shape + (dim,)``."""

    kind = "callable"

    def __init__(self, f: Callable, domain_u: Sequence[float], domain_v: Sequence[float], dim: int,
                 matrix: Any = None):
        if not callable(f):
            raise ValueError("f must be callable as f(u, v, order)")
        self.f = f
        super().__init__(dim, domain_u, domain_v, matrix)

    def _local_derivatives(self, u, v, order):
        out = np.asarray(self.f(u, v, order), dtype=float)
        if out.shape != (order + 1, order + 1) + u.shape + (self.dim,):
            raise ValueError(f"f(u, v, order) must return shape {(order + 1, order + 1) + u.shape + (self.dim,)}, "
                             f"got {out.shape}")
        return out


# --------------------------------------------------------------------------- knot structure


class _KnotLine:
    """Knots of one direction in the JOBS.md convention, as slots and intervals.

    Slot s (0..n_slots-1) is a local curve centred at ``ext[s+1]`` living on ``[ext[s], ext[s+2]]``;
    ``index[s]`` is its local curve.  Interval k is ``[ext[k+1], ext[k+2]]`` between slots k and k+1;
    only intervals of positive length are kept (double knots are breaks).
    """

    def __init__(self, knots: Any, n_local: int, closed: bool, name: str):
        k = _floats(knots, name)
        if k.ndim != 1:
            raise ValueError(f"{name} must be a 1-D sequence, got shape {k.shape}")
        self.closed = bool(closed)
        self.knots = k
        d = np.diff(k)
        if np.any(d < 0):
            i = int(np.argmax(d < 0))
            raise ValueError(f"{name} must be non-decreasing, got {name}[{i}] = {k[i]} > {name}[{i + 1}] = {k[i + 1]}")
        if self.closed:
            if k.size < 2:
                raise ValueError(f"{name} of a closed ERBS needs at least 2 values (n + 1 for n local curves)")
            if np.any(d <= 0):
                raise ValueError(f"{name} of a closed ERBS must be strictly increasing, got {k.tolist()}")
            n = k.size - 1
            if n_local != n:
                raise ValueError(f"a closed ERBS with {k.size} {name} needs n = {n} local curves "
                                 f"(n + 1 knots), got {n_local}")
            period = k[-1] - k[0]
            self.ext = np.concatenate([[k[n - 1] - period], k, [k[1] + period]])
            self.index = np.arange(n + 1) % n
            self.period = float(period)
            self.domain = (float(k[0]), float(k[-1]))
        else:
            if k.size < 4:
                raise ValueError(f"{name} of an open ERBS needs n + 2 >= 4 values (n >= 2 local curves), got {k.size}")
            n = k.size - 2
            if n_local != n:
                raise ValueError(f"an open ERBS with {k.size} {name} needs n = {n} local curves "
                                 f"(n + 2 knots), got {n_local}")
            if k[0] != k[1] or k[-1] != k[-2]:
                raise ValueError(f"{name} of an open ERBS must have t0 = t1 and tn = t(n+1), got {k.tolist()}")
            for i in range(k.size - 2):
                if k[i] == k[i + 2]:
                    raise ValueError(f"{name} has a knot of multiplicity > 2 at {k[i]} (only double knots, breaks, "
                                     f"are allowed; the ends count t0 = t1 as one)")
            self.ext = k
            self.index = np.arange(n)
            self.period = None
            self.domain = (float(k[1]), float(k[-2]))
        if not self.domain[0] < self.domain[1]:
            raise ValueError(f"{name} give an empty domain {self.domain}")
        self.n = n
        ks = [j for j in range(len(self.index) - 1) if self.ext[j + 2] > self.ext[j + 1]]
        self.intervals = np.array(ks, dtype=int)
        self.starts = self.ext[self.intervals + 1]
        self.ends = self.ext[self.intervals + 2]
        self.name = name

    def support(self, slot: int) -> tuple[float, float]:
        return float(self.ext[slot]), float(self.ext[slot + 2])

    def centre(self, slot: int) -> float:
        return float(self.ext[slot + 1])

    def locate(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Wrapped parameters and the position (into ``self.intervals``) of their interval."""
        if side not in ("right", "left"):
            raise ValueError(f"side must be 'right' or 'left', got {side!r}")
        a, b = self.domain
        if self.closed:
            outside = (t < a) | (t > b)
            if np.any(outside):
                w = a + np.mod(t - a, b - a)
                w = np.where(w >= b, a, w)
                t = np.where(outside, w, t)
            if side == "right":
                t = np.where(t == b, a, t)
            else:
                t = np.where(t == a, b, t)
        else:
            tol = 1e-12 * max(1.0, abs(a), abs(b))
            if np.any((t < a - tol) | (t > b + tol)):
                bad = t[(t < a - tol) | (t > b + tol)][0]
                raise ValueError(f"parameter {bad} is outside the domain [{a}, {b}] of the open ERBS ({self.name})")
            t = np.clip(t, a, b)
        m = self.intervals.size
        if side == "right":
            pos = np.searchsorted(self.starts, t, side="right") - 1
        else:
            pos = np.searchsorted(self.ends, t, side="left")
        return t, np.clip(pos, 0, m - 1)


def _omega(line: _KnotLine, slot: int, domain: tuple[float, float]) -> tuple[float, float]:
    """omega(t) = s0 + (t - a) * scale for the local object in ``slot``: returns (a, scale), and s0 is
    domain[0]."""
    a, b = line.support(slot)
    return a, (domain[1] - domain[0]) / (b - a)


def _blend(left: np.ndarray, right: np.ndarray, bd: np.ndarray, h: float, axis_order: int) -> np.ndarray:
    """Leibniz: c^(j) = L^(j) + sum_i C(j, i) B^(i)/h^i (R - L)^(j-i), derivatives along axis 0 of
    ``left``/``right`` (axis_order = 0) or axis 1 (axis_order = 1); ``bd`` (order+1, npt)."""
    if axis_order == 1:
        left, right = np.swapaxes(left, 0, 1), np.swapaxes(right, 0, 1)
    diff = right - left
    out = left.copy()
    order = left.shape[0] - 1
    for j in range(order + 1):
        for i in range(j + 1):
            out[j] += _bcast(comb(j, i) * bd[i] / h ** i, diff[j - i])
    if axis_order == 1:
        out = np.swapaxes(out, 0, 1)
    return out


def _bcast(coef: np.ndarray, arr: np.ndarray) -> np.ndarray:
    """coef (npt,) times arr (..., npt, dim) where npt is the second-to-last axis."""
    return coef[:, None] * arr


# --------------------------------------------------------------------------- curves


class IntervalPiece(NamedTuple):
    """One knot interval [a, b] of an ERBS curve with Bezier local curves: ``left`` and ``right`` are the
    control points of L o omega_L and R o omega_R restricted to [a, b] and reparametrised to w in [0, 1]
    (affine maps baked in); homogeneous (weight last) when ``rational``.  Then
    c(a + w (b - a)) = left(w) (1 - B(w)) + right(w) B(w)."""
    a: float
    b: float
    left: np.ndarray
    right: np.ndarray
    rational: bool


class ErbsCurve:
    """An ERBS curve (JOBS.md conventions, see the module docstring).

    Parameters
    ----------
    knots : open: n + 2 values t0 = t1 <= ... <= tn = t(n+1); closed: n + 1 increasing values
    local_curves : n :class:`LocalCurve` objects of one dimension
    bfunction : a B-function (``kernel.bfunctions``), default the ERB of the book
    closed : bool
    """

    def __init__(self, knots: Any, local_curves: Sequence[LocalCurve], bfunction: Any = None,
                 closed: bool = False):
        curves = list(local_curves)
        for i, lc in enumerate(curves):
            if not isinstance(lc, LocalCurve):
                raise ValueError(f"local_curves[{i}] must be a LocalCurve, got {type(lc).__name__}")
        self._line = _KnotLine(knots, len(curves), closed, "knots")
        dims = {lc.dim for lc in curves}
        if len(dims) != 1:
            raise ValueError(f"dimension mismatch: the local curves have dimensions {[lc.dim for lc in curves]}")
        self.local_curves = tuple(curves)
        self.bfunction = _check_bfunction(bfunction)
        self.closed = bool(closed)
        self.knots = self._line.knots
        self.dim = curves[0].dim

    @property
    def n(self) -> int:
        return len(self.local_curves)

    @property
    def domain(self) -> tuple[float, float]:
        return self._line.domain

    @property
    def max_order(self) -> int:
        return _bfunction_max_order(self.bfunction)

    def _slot_derivatives(self, slot: int, t: np.ndarray, order: int) -> np.ndarray:
        lc = self.local_curves[self._line.index[slot]]
        a, scale = _omega(self._line, slot, lc.domain)
        s = lc.domain[0] + (t - a) * scale
        d = lc.derivatives(s, order)
        for j in range(1, order + 1):
            d[j] *= scale ** j
        return d

    def derivatives(self, t: Any, order: int = 1, side: str = "right") -> np.ndarray:
        """Point and derivatives up to ``order``: shape ``(order + 1,) + t.shape + (dim,)``.

        At a knot the interval on the right is used (``side="left"``: the one on the left, i.e. left
        limits).  Closed curves wrap t into [t0, tn); open ones refuse t outside [t1, tn].
        """
        order = _check_order(order, self.max_order)
        t = _floats(t, "t")
        shape = t.shape
        tt, pos = self._line.locate(t.ravel(), side)
        out = np.empty((order + 1, tt.size, self.dim))
        for p in np.unique(pos):
            idx = np.nonzero(pos == p)[0]
            k = int(self._line.intervals[p])
            a, b = self._line.starts[p], self._line.ends[p]
            x = tt[idx]
            h = b - a
            w = np.clip((x - a) / h, 0.0, 1.0)
            bd = np.asarray(self.bfunction.derivatives(w, order), dtype=float).reshape(order + 1, x.size)
            left = self._slot_derivatives(k, x, order)
            right = self._slot_derivatives(k + 1, x, order)
            out[:, idx] = _blend(left, right, bd, h, 0)
        return out.reshape((order + 1,) + shape + (self.dim,))

    def evaluate(self, t: Any) -> np.ndarray:
        """Points: shape ``t.shape + (dim,)``."""
        return self.derivatives(t, 0)[0]

    __call__ = evaluate

    # -- editing
    def with_local_curve(self, i: int, local_curve: LocalCurve) -> "ErbsCurve":
        curves = list(self.local_curves)
        curves[i] = local_curve
        return ErbsCurve(self.knots, curves, self.bfunction, self.closed)

    def edited(self, i: int, matrix: Any) -> "ErbsCurve":
        """The curve with local curve i mapped by the affine ``matrix`` (applied after its own map)."""
        return self.with_local_curve(i, self.local_curves[i].transformed(matrix))

    # -- pieces for conversion
    def interval_pieces(self) -> list[IntervalPiece]:
        """For each knot interval of positive length, the two active local curves restricted to it as
        (rational) Bezier control points over w in [0, 1] (``kernel.bezier.restrict`` of the local
        curve's control points to [omega(a), omega(b)] in its own [0, 1] parameter).

        Needs Bezier local curves (or NURBS local curves of a single Bezier segment); ``ValueError``
        otherwise.  When one of the two is rational, both are returned homogeneous (weights 1 for the
        polynomial one)."""
        pieces = []
        line = self._line
        for p, k in enumerate(line.intervals):
            a, b = float(line.starts[p]), float(line.ends[p])
            ctrls = []
            for slot in (k, k + 1):
                lc = self.local_curves[line.index[slot]]
                got = lc._bezier_ctrl()
                if got is None:
                    raise ValueError(f"interval_pieces needs Bezier local curves; local curve {line.index[slot]} "
                                     f"is a {type(lc).__name__}")
                ctrl, rat = got
                sa, scale = _omega(line, slot, lc.domain)
                d0, d1 = lc.domain
                ua = (lc.domain[0] + (a - sa) * scale - d0) / (d1 - d0)
                ub = (lc.domain[0] + (b - sa) * scale - d0) / (d1 - d0)
                ctrls.append([restrict(ctrl, ua, ub), rat])
            rational = ctrls[0][1] or ctrls[1][1]
            if rational:
                for c in ctrls:
                    if not c[1]:
                        c[0] = np.concatenate([c[0], np.ones(c[0].shape[:-1] + (1,))], axis=-1)
            pieces.append(IntervalPiece(a, b, ctrls[0][0], ctrls[1][0], rational))
        return pieces

    # -- construction
    @classmethod
    def from_function(cls, f: Callable, knots: Any, degree: int | Sequence[int] = 2, bfunction: Any = None,
                      closed: bool = False) -> "ErbsCurve":
        """Hermite construction (book 7.9, 8.3.1): local Bezier curves of ``degree`` (one per local curve,
        or an int for all) from the derivatives of ``f`` at the knots.

        ``f(t, order)`` returns the point and derivatives up to ``order`` at the float t, shape
        ``(order + 1, dim)`` (or ``(order + 1,)`` for a scalar function).  Local curve i, centred at c
        and living on [a, b], is the Bezier curve whose derivatives at s0 = (c - a)/(b - a) are
        (b - a)^j f^(j)(c) (eq. 8.12), computed by :func:`taylor_to_bezier_matrix`; its poles are
        translated so that f(c) is the local origin, the translation kept in its matrix (8.3.1).
        The ERBS then has f's derivatives at every knot up to min(degree, Hermite order of B)."""
        line = _KnotLine(knots, _count(knots, closed), closed, "knots")
        degrees = _degrees(degree, line.n)
        curves = []
        for i in range(line.n):
            slot = i
            a, b = line.support(slot)
            c = line.centre(slot)
            d = degrees[i]
            g = np.asarray(f(float(c), d), dtype=float)
            if g.ndim == 1:
                g = g[:, None]
            if g.shape[0] < d + 1:
                raise ValueError(f"f(t, {d}) must return {d + 1} rows (point and {d} derivatives), got {g.shape}")
            curves.append(_hermite_bezier(g[:d + 1], a, b, c))
        return cls(knots, curves, bfunction, closed)

    @classmethod
    def from_points(cls, points: Any, knots: Any, degree: int = 2, bfunction: Any = None, closed: bool = False,
                    params: Any = None, fit_degree: int | None = None) -> "ErbsCurve":
        """Hermite construction from sampled data: ``points[k]`` sampled at ``params[k]`` (default: the
        knots the local curves are centred at, one point each).

        The derivatives at each centre c are those of a least-squares polynomial of degree
        ``fit_degree`` (default ``degree + 2``) through the ``fit_degree + 1`` (or +2 when available)
        samples nearest to c in parameter (periodically for closed curves); the fit is written in the
        scaled variable (t - c)/h for conditioning.  Exact for polynomial data of degree <= fit_degree;
        for smooth data the j-th derivative error is O(h^(fit_degree + 1 - j))."""
        pts = _floats(points, "points")
        if pts.ndim == 1:
            pts = pts[:, None]
        line = _KnotLine(knots, _count(knots, closed), closed, "knots")
        centres = np.array([line.centre(s) for s in range(line.n)])
        prm = centres if params is None else _floats(params, "params").ravel()
        if prm.size != pts.shape[0]:
            raise ValueError(f"points and params must have the same length, got {pts.shape[0]} and {prm.size}")
        q = degree + 2 if fit_degree is None else int(fit_degree)
        q = min(q, prm.size - 1)
        m = min(prm.size, q + 2 if prm.size > q + 1 else q + 1)
        derivs = []
        for c in centres:
            dt = prm - c
            if closed:
                dt = (dt + 0.5 * line.period) % line.period - 0.5 * line.period
            near = np.argsort(np.abs(dt), kind="stable")[:m]
            x = dt[near]
            h = max(np.max(np.abs(x)), 1e-300)
            v = np.vander(x / h, q + 1, increasing=True)
            coef, *_ = np.linalg.lstsq(v, pts[near], rcond=None)
            derivs.append(np.array([factorial(j) * coef[j] / h ** j if j <= q else np.zeros(pts.shape[1])
                                    for j in range(degree + 1)]))

        def f(t, order, _d={float(c): g for c, g in zip(centres, derivs)}):
            return _d[float(t)]
        return cls.from_function(f, knots, degree, bfunction, closed)

    @classmethod
    def from_nurbs(cls, curve: NurbsCurve, knots: Any = None, degree: int = 2, bfunction: Any = None,
                   closed: bool | None = None) -> "ErbsCurve":
        """Hermite construction from a kernel NURBS curve; ``knots`` default: the NURBS's distinct knots
        (open: the ends doubled; closed (default for periodic curves): as they are)."""
        if closed is None:
            closed = curve.periodic
        if knots is None:
            k = np.asarray(curve.knots, dtype=float)
            knots = k if closed else np.concatenate([[k[0]], k, [k[-1]]])

        def f(t, order):
            return curve.derivatives(t, order)
        return cls.from_function(f, knots, degree, bfunction, closed)

    @classmethod
    def from_function_arcs(cls, f: Callable, knots: Any, bfunction: Any = None, closed: bool = False,
                           scaling: str = "speed", quad_points: int = 64) -> "ErbsCurve":
        """Modified Hermite construction with arc local curves (book 8.4.1): position, unit tangent and
        curvature of f at each knot.  ``scaling="speed"``: omega_i(t) = (t - t_i)|f'(t_i)| (eq. 8.20);
        ``"length"``: omega_i(t) = (t - t_i) L_i/(t_(i+1) - t_(i-1)) with L_i the length of f over the
        support (8.4.2, Gauss-Legendre with ``quad_points``); ``"unit"``: omega_i(t) = t - t_i (for
        arc-length knots, 8.4.3).  ``f(t, order)`` as in :meth:`from_function`, dim >= 2."""
        line = _KnotLine(knots, _count(knots, closed), closed, "knots")
        xg, wg = np.polynomial.legendre.leggauss(quad_points)
        curves = []
        for i in range(line.n):
            a, b = line.support(i)
            c = line.centre(i)
            g = np.asarray(f(float(c), 2), dtype=float)
            if scaling == "speed":
                sc = float(np.linalg.norm(g[1]))
            elif scaling == "length":
                tq = 0.5 * (a + b) + 0.5 * (b - a) * xg
                sp = np.array([np.linalg.norm(np.asarray(f(float(x), 1), dtype=float)[1]) for x in tq])
                sc = float(0.5 * (b - a) * np.dot(wg, sp)) / (b - a)
            elif scaling == "unit":
                sc = 1.0
            else:
                raise ValueError(f"scaling must be 'speed', 'length' or 'unit', got {scaling!r}")
            d1 = g[1] * (sc / np.linalg.norm(g[1]))  # the tangent direction; the speed is set by omega
            curves.append(ArcLocalCurve.osculating(g[0], d1, g[2] * (sc / np.linalg.norm(g[1])) ** 2,
                                                   ((a - c) * sc, (b - c) * sc)))
        return cls(knots, curves, bfunction, closed)

    # -- JSON
    def to_json(self) -> dict:
        return {"kind": "curve", "bfunction": self.bfunction.to_json(), "knots": self.knots.tolist(),
                "closed": self.closed, "local_curves": [lc.to_json() for lc in self.local_curves]}

    @classmethod
    def from_json(cls, d: Any) -> "ErbsCurve":
        _check_kind(d, "curve")
        _require(d, ("bfunction", "knots", "local_curves"), "ERBS curve")
        closed = _closed(d, "closed")
        lcs = d["local_curves"]
        if not isinstance(lcs, list):
            raise ValueError(f"local_curves must be a list, got {type(lcs).__name__}")
        curves = [local_curve_from_json(x, f"local_curves[{i}]") for i, x in enumerate(lcs)]
        bf = _json_bfunction(d["bfunction"], "bfunction")
        return cls(_json_knots(d["knots"], "knots"), curves, bf, closed)

    def __repr__(self) -> str:
        kind = "closed" if self.closed else "open"
        return f"ErbsCurve({kind}, {self.n} local curves in {self.dim}D, domain={self.domain})"


def _count(knots: Any, closed: bool) -> int:
    k = np.asarray(knots)
    if k.ndim != 1:
        raise ValueError(f"knots must be a 1-D sequence, got shape {k.shape}")
    return k.size - 1 if closed else k.size - 2


def _degrees(degree: Any, n: int) -> list[int]:
    if isinstance(degree, (int, np.integer)) and not isinstance(degree, bool):
        degs = [int(degree)] * n
    else:
        degs = [int(x) for x in degree]
        if len(degs) != n:
            raise ValueError(f"degree must be an int or one per local curve ({n}), got {len(degs)}")
    for d in degs:
        if d < 0:
            raise ValueError(f"degree must be non-negative, got {d}")
    return degs


def _hermite_bezier(g: np.ndarray, a: float, b: float, c: float) -> BezierLocalCurve:
    """The local Bezier curve of degree len(g) - 1 on [0, 1] with derivatives (b - a)^j g[j] at
    s0 = (c - a)/(b - a), translated to the local origin g[0] (book 8.3.1)."""
    d = g.shape[0] - 1
    h = b - a
    s0 = (c - a) / h
    taylor = np.array([g[j] * h ** j / factorial(j) for j in range(d + 1)])
    taylor[0] = 0.0  # the local origin is the interpolation point
    poles = taylor_to_bezier_matrix(d, s0) @ taylor
    dim = g.shape[1]
    m = np.eye(dim + 1)
    m[:dim, dim] = g[0]
    return BezierLocalCurve(poles, None, m)


# --------------------------------------------------------------------------- surfaces


class CellPiece(NamedTuple):
    """One cell [ua, ub] x [va, vb] of an ERBS surface with Bezier patches: ``ctrl[a][b]`` (a, b in
    {0, 1}: left/right in u and v) are the control points of the four active patches restricted to the
    cell and reparametrised to (w_u, w_v) in [0, 1]^2 (homogeneous when ``rational``)."""
    ua: float
    ub: float
    va: float
    vb: float
    ctrl: list
    rational: bool


class ErbsSurface:
    """A tensor-product ERBS surface (book Ch. 10; JOBS.md): ``local_patches[i][j]`` for local curve i
    in u and j in v, each direction with its own knots and open/closed state (same rules as curves).

    ``bfunction_v`` (default: ``bfunction``) allows a different B-function in v.
    """

    def __init__(self, knots_u: Any, knots_v: Any, local_patches: Sequence[Sequence[LocalPatch]],
                 bfunction: Any = None, closed_u: bool = False, closed_v: bool = False, bfunction_v: Any = None):
        rows = [list(r) for r in local_patches]
        nu = len(rows)
        self._lu = _KnotLine(knots_u, nu, closed_u, "knots_u")
        nvs = {len(r) for r in rows}
        if len(nvs) != 1:
            raise ValueError(f"local_patches must be a rectangular n_u x n_v array, got row lengths {[len(r) for r in rows]}")
        self._lv = _KnotLine(knots_v, nvs.pop(), closed_v, "knots_v")
        for i, r in enumerate(rows):
            for j, p in enumerate(r):
                if not isinstance(p, LocalPatch):
                    raise ValueError(f"local_patches[{i}][{j}] must be a LocalPatch, got {type(p).__name__}")
        dims = {p.dim for r in rows for p in r}
        if len(dims) != 1:
            raise ValueError(f"dimension mismatch: the local patches have dimensions {sorted(dims)}")
        self.local_patches = tuple(tuple(r) for r in rows)
        self.bfunction = _check_bfunction(bfunction)
        self.bfunction_v = self.bfunction if bfunction_v is None else _check_bfunction(bfunction_v, "bfunction_v")
        self.closed_u, self.closed_v = bool(closed_u), bool(closed_v)
        self.knots_u, self.knots_v = self._lu.knots, self._lv.knots
        self.dim = dims.pop()

    @property
    def shape(self) -> tuple[int, int]:
        return self._lu.n, self._lv.n

    @property
    def domain(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return self._lu.domain, self._lv.domain

    def _patch_derivatives(self, su: int, sv: int, u, v, order):
        p = self.local_patches[self._lu.index[su]][self._lv.index[sv]]
        au, scu = _omega(self._lu, su, p.domain_u)
        av, scv = _omega(self._lv, sv, p.domain_v)
        d = p.derivatives(p.domain_u[0] + (u - au) * scu, p.domain_v[0] + (v - av) * scv, order)
        fu = scu ** np.arange(order + 1)
        fv = scv ** np.arange(order + 1)
        return d * np.multiply.outer(fu, fv)[(...,) + (None,) * (d.ndim - 2)]

    def derivatives(self, u: Any, v: Any, order: int = 1, side_u: str = "right", side_v: str = "right") -> np.ndarray:
        """Partial derivatives ``D[a, b] = d^(a+b) S / du^a dv^b`` for a, b <= order:
        shape ``(order + 1, order + 1) + broadcast(u, v).shape + (dim,)``."""
        order = _check_order(order, min(_bfunction_max_order(self.bfunction), _bfunction_max_order(self.bfunction_v)))
        u, v = np.broadcast_arrays(_floats(u, "u"), _floats(v, "v"))
        shape = u.shape
        uu, pu = self._lu.locate(u.ravel(), side_u)
        vv, pv = self._lv.locate(v.ravel(), side_v)
        out = np.empty((order + 1, order + 1, uu.size, self.dim))
        key = pu * (self._lv.intervals.size + 1) + pv
        for kk in np.unique(key):
            idx = np.nonzero(key == kk)[0]
            iu, iv = int(pu[idx[0]]), int(pv[idx[0]])
            ku, kv = int(self._lu.intervals[iu]), int(self._lv.intervals[iv])
            x, y = uu[idx], vv[idx]
            hu = self._lu.ends[iu] - self._lu.starts[iu]
            hv = self._lv.ends[iv] - self._lv.starts[iv]
            wu = np.clip((x - self._lu.starts[iu]) / hu, 0.0, 1.0)
            wv = np.clip((y - self._lv.starts[iv]) / hv, 0.0, 1.0)
            bu = np.asarray(self.bfunction.derivatives(wu, order), dtype=float).reshape(order + 1, x.size)
            bv = np.asarray(self.bfunction_v.derivatives(wv, order), dtype=float).reshape(order + 1, x.size)
            cols = []
            for sv in (kv, kv + 1):
                left = self._patch_derivatives(ku, sv, x, y, order)
                right = self._patch_derivatives(ku + 1, sv, x, y, order)
                cols.append(_blend(left, right, bu, hu, 0))
            out[:, :, idx] = _blend(cols[0], cols[1], bv, hv, 1)
        return out.reshape((order + 1, order + 1) + shape + (self.dim,))

    def evaluate(self, u: Any, v: Any) -> np.ndarray:
        return self.derivatives(u, v, 0)[0, 0]

    __call__ = evaluate

    def with_local_patch(self, i: int, j: int, patch: LocalPatch) -> "ErbsSurface":
        rows = [list(r) for r in self.local_patches]
        rows[i][j] = patch
        return ErbsSurface(self.knots_u, self.knots_v, rows, self.bfunction, self.closed_u, self.closed_v,
                           None if self.bfunction_v is self.bfunction else self.bfunction_v)

    def edited(self, i: int, j: int, matrix: Any) -> "ErbsSurface":
        return self.with_local_patch(i, j, self.local_patches[i][j].transformed(matrix))

    def cell_pieces(self) -> list[CellPiece]:
        """For each cell of positive area, the four active Bezier patches restricted to it
        (``kernel.bezier.restrict_patch``) over (w_u, w_v) in [0, 1]^2; see :class:`CellPiece`."""
        out = []
        lu, lv = self._lu, self._lv
        for iu, ku in enumerate(lu.intervals):
            for iv, kv in enumerate(lv.intervals):
                ua, ub = float(lu.starts[iu]), float(lu.ends[iu])
                va, vb = float(lv.starts[iv]), float(lv.ends[iv])
                ctrl = [[None, None], [None, None]]
                rats = []
                for a, su in enumerate((ku, ku + 1)):
                    for b, sv in enumerate((kv, kv + 1)):
                        p = self.local_patches[lu.index[su]][lv.index[sv]]
                        got = p._bezier_ctrl()
                        if got is None:
                            raise ValueError(f"cell_pieces needs Bezier local patches; patch "
                                             f"[{lu.index[su]}][{lv.index[sv]}] is a {type(p).__name__}")
                        c, rat = got
                        s0, scu = _omega(lu, su, p.domain_u)
                        t0, scv = _omega(lv, sv, p.domain_v)
                        iu_ = ((ua - s0) * scu, (ub - s0) * scu)
                        iv_ = ((va - t0) * scv, (vb - t0) * scv)
                        ctrl[a][b] = restrict_patch(c, iu_, iv_)
                        rats.append(rat)
                rational = any(rats)
                if rational:
                    k = 0
                    for a in range(2):
                        for b in range(2):
                            if not rats[k]:
                                c = ctrl[a][b]
                                ctrl[a][b] = np.concatenate([c, np.ones(c.shape[:-1] + (1,))], axis=-1)
                            k += 1
                out.append(CellPiece(ua, ub, va, vb, ctrl, rational))
        return out

    @classmethod
    def from_function(cls, f: Callable, knots_u: Any, knots_v: Any, degree: Any = (2, 2), bfunction: Any = None,
                      closed_u: bool = False, closed_v: bool = False) -> "ErbsSurface":
        """Hermite construction (book 10.4, eq. 10.21): local Bezier patches of bidegree ``degree`` from
        the derivative matrix ``f(u, v, order)`` -> shape ``(order+1, order+1, dim)`` at the knot pairs
        (float u, v; order = max(du, dv)).  The patch centred at (c_u, c_v) with support
        [a_u, b_u] x [a_v, b_v] has ``C = T_u @ A @ T_v^T`` with
        ``A[a, b] = D_u^a D_v^b f (b_u - a_u)^a (b_v - a_v)^b / (a! b!)`` and T the Taylor-to-Bezier
        matrices (:func:`taylor_to_bezier_matrix`), i.e. eq. 10.21 solved in closed form; translated to
        the local origin f(c_u, c_v) (matrix)."""
        try:
            du, dv = (int(degree), int(degree)) if isinstance(degree, (int, np.integer)) else (int(degree[0]), int(degree[1]))
        except (TypeError, ValueError, IndexError):
            raise ValueError(f"degree must be an int or a pair (du, dv), got {degree!r}") from None
        if du < 0 or dv < 0:
            raise ValueError(f"degree must be non-negative, got {(du, dv)}")
        lu = _KnotLine(knots_u, _count(knots_u, closed_u), closed_u, "knots_u")
        lv = _KnotLine(knots_v, _count(knots_v, closed_v), closed_v, "knots_v")
        order = max(du, dv)
        rows = []
        for i in range(lu.n):
            au, bu = lu.support(i)
            cu = lu.centre(i)
            tu = taylor_to_bezier_matrix(du, (cu - au) / (bu - au))
            row = []
            for j in range(lv.n):
                av, bv = lv.support(j)
                cv = lv.centre(j)
                tv = taylor_to_bezier_matrix(dv, (cv - av) / (bv - av))
                g = np.asarray(f(float(cu), float(cv), order), dtype=float)
                if g.ndim == 2:
                    g = g[..., None]
                if g.shape[0] < du + 1 or g.shape[1] < dv + 1:
                    raise ValueError(f"f(u, v, {order}) must return at least ({du + 1}, {dv + 1}, dim), got {g.shape}")
                a = np.empty((du + 1, dv + 1, g.shape[2]))
                for p in range(du + 1):
                    for q in range(dv + 1):
                        a[p, q] = g[p, q] * (bu - au) ** p * (bv - av) ** q / (factorial(p) * factorial(q))
                a[0, 0] = 0.0
                poles = np.einsum("ip,pqc,jq->ijc", tu, a, tv)
                dim = g.shape[2]
                m = np.eye(dim + 1)
                m[:dim, dim] = g[0, 0]
                row.append(BezierLocalPatch(poles, None, m))
            rows.append(row)
        return cls(knots_u, knots_v, rows, bfunction, closed_u, closed_v)

    @classmethod
    def from_nurbs(cls, surface: NurbsSurface, knots_u: Any = None, knots_v: Any = None, degree: Any = (2, 2),
                   bfunction: Any = None, closed_u: bool | None = None, closed_v: bool | None = None) -> "ErbsSurface":
        """Hermite construction from a kernel NURBS surface; knots default to its distinct knots (ends
        doubled for open directions), closed defaults to its periodicity."""
        cu = surface.periodic[0] if closed_u is None else closed_u
        cv = surface.periodic[1] if closed_v is None else closed_v
        if knots_u is None:
            k = np.asarray(surface.knots_u, dtype=float)
            knots_u = k if cu else np.concatenate([[k[0]], k, [k[-1]]])
        if knots_v is None:
            k = np.asarray(surface.knots_v, dtype=float)
            knots_v = k if cv else np.concatenate([[k[0]], k, [k[-1]]])

        def f(u, v, order):
            return surface.derivatives(u, v, order)
        return cls.from_function(f, knots_u, knots_v, degree, bfunction, cu, cv)

    def to_json(self) -> dict:
        d = {"kind": "surface", "bfunction": self.bfunction.to_json(),
             "knots_u": self.knots_u.tolist(), "closed_u": self.closed_u,
             "knots_v": self.knots_v.tolist(), "closed_v": self.closed_v,
             "local_patches": [[p.to_json() for p in r] for r in self.local_patches]}
        if self.bfunction_v is not self.bfunction:
            d["bfunction_v"] = self.bfunction_v.to_json()
        return d

    @classmethod
    def from_json(cls, d: Any) -> "ErbsSurface":
        _check_kind(d, "surface")
        _require(d, ("bfunction", "knots_u", "knots_v", "local_patches"), "ERBS surface")
        cu, cv = _closed(d, "closed_u"), _closed(d, "closed_v")
        lp = d["local_patches"]
        if not isinstance(lp, list) or not all(isinstance(r, list) for r in lp):
            raise ValueError("local_patches must be a list of lists (n_u rows of n_v patches)")
        rows = [[local_patch_from_json(p, f"local_patches[{i}][{j}]") for j, p in enumerate(r)]
                for i, r in enumerate(lp)]
        bf = _json_bfunction(d["bfunction"], "bfunction")
        bfv = _json_bfunction(d["bfunction_v"], "bfunction_v") if "bfunction_v" in d else None
        return cls(_json_knots(d["knots_u"], "knots_u"), _json_knots(d["knots_v"], "knots_v"), rows, bf, cu, cv, bfv)

    def __repr__(self) -> str:
        return (f"ErbsSurface({self.shape[0]} x {self.shape[1]} local patches in {self.dim}D, "
                f"closed=({self.closed_u}, {self.closed_v}), domain={self.domain})")


# --------------------------------------------------------------------------- JSON


def _check_kind(d: Any, kind: str) -> None:
    if not isinstance(d, dict):
        raise ValueError(f"an ERBS {kind} must be a JSON object, got {type(d).__name__}")
    if "kind" not in d:
        raise ValueError("ERBS object misses the field kind")
    if d["kind"] != kind:
        raise ValueError(f"kind must be {kind!r} here, got {d['kind']!r}")


def _require(d: dict, fields: Sequence[str], what: str) -> None:
    missing = [f for f in fields if f not in d]
    if missing:
        raise ValueError(f"{what} misses the field(s) {', '.join(missing)}")


def _closed(d: dict, name: str) -> bool:
    v = d.get(name, False)
    if not isinstance(v, bool):
        raise ValueError(f"{name} must be true or false, got {v!r}")
    return v


def _json_knots(k: Any, name: str) -> np.ndarray:
    if not isinstance(k, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in k):
        raise ValueError(f"{name} must be a list of numbers, got {k!r}")
    return _floats(k, name)


def _json_bfunction(b: Any, name: str):
    if not isinstance(b, dict):
        raise ValueError(f"{name} must be an object like {{\"kind\": \"erb\"}}, got {b!r}")
    try:
        return _bfunction_from_json(b)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def local_curve_from_json(d: Any, name: str = "local curve") -> LocalCurve:
    """A local curve from its JOBS.md JSON form (kinds bezier, nurbs; extension arc)."""
    if not isinstance(d, dict):
        raise ValueError(f"{name} must be an object, got {type(d).__name__}")
    kind = d.get("kind")
    try:
        if kind == "bezier":
            if "poles" not in d:
                raise ValueError("misses the field poles")
            return BezierLocalCurve(d["poles"], d.get("weights"))
        if kind == "nurbs":
            return NurbsLocalCurve(NurbsCurve.from_dict(d))
        if kind == "arc":
            _require(d, ("curvature", "domain"), "arc")
            m = d.get("matrix")
            dim = 3 if m is None else len(m) - 1
            return ArcLocalCurve(d["curvature"], d["domain"], dim, m)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None
    raise ValueError(f"{name}: unknown local curve kind {kind!r} (expected 'bezier', 'nurbs' or 'arc')")


def local_patch_from_json(d: Any, name: str = "local patch") -> LocalPatch:
    """A local patch from its JOBS.md JSON form (kinds bezier, nurbs)."""
    if not isinstance(d, dict):
        raise ValueError(f"{name} must be an object, got {type(d).__name__}")
    kind = d.get("kind")
    try:
        if kind == "bezier":
            if "poles" not in d:
                raise ValueError("misses the field poles")
            p = _floats(d["poles"], "poles")
            if p.ndim != 3:
                raise ValueError(f"poles of a Bezier patch must be (du+1) x (dv+1) x dim, got shape {p.shape}")
            return BezierLocalPatch(p, d.get("weights"))
        if kind == "nurbs":
            return NurbsLocalPatch(NurbsSurface.from_dict(d))
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None
    raise ValueError(f"{name}: unknown local patch kind {kind!r} (expected 'bezier' or 'nurbs')")


def erbs_from_json(d: Any) -> ErbsCurve | ErbsSurface:
    """An ERBS curve or surface from JOBS.md JSON, dispatching on ``kind``."""
    if not isinstance(d, dict):
        raise ValueError(f"an ERBS must be a JSON object, got {type(d).__name__}")
    kind = d.get("kind")
    if kind == "curve":
        return ErbsCurve.from_json(d)
    if kind == "surface":
        return ErbsSurface.from_json(d)
    raise ValueError(f"kind must be 'curve' or 'surface', got {kind!r}")
