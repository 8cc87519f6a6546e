"""Certified polynomial stand-ins for rational and NURBS local patches of an ERBS surface (issue 4).

Why: on a cell of a tensor ERBS surface the four active rational patches N_ab / w_ab combine into one
rational Bezier patch with the common denominator prod w_ab, but along a knot line the neighbouring
cells' denominators differ by the weight functions of the patches one column further on (a function of
the other parameter, not a constant), so the cells do not join as one NURBS unless the common
denominator is global (the product of all patch weights, extended beyond their supports: its degree
grows with the number of patches and its positivity is not guaranteed).  ``kernel.erbs_to_nurbs``
converts such surfaces exactly where the cells do meet, and otherwise through this module:

1. every rational (or NURBS) local patch L = N / w over its domain, mapped to [0, 1]^2, is replaced by a
   polynomial Bezier patch P of bidegree (q, q), fitted by least squares at Chebyshev nodes;
2. its deviation is *proven*: E = N - P w is a polynomial (Bernstein product, exact up to rounding), so
   on any sub-rectangle R, ``sup_R |L - P| <= max_k |E_k^R| / min_k w_k^R`` (convex hull of the Bernstein
   coefficients of E and w restricted to R, w's coefficients positive), taken over a SPLITS x SPLITS
   subdivision; a NURBS local patch is bounded span by span (its Bezier extraction, P restricted to each
   span);
3. the ERBS basis functions are non-negative and sum to one (book section 6.1: B in [0, 1]), so
   ``S - S~ = sum_ab beta_a(u) beta_b(v) (L_ab - P_ab)`` and ``|S - S~| <= max_ab sup |L_ab - P_ab|``:
   the stand-in ERBS S~ with the polynomial patches is within ``delta = max_ab delta_ab`` of S, and the
   conversion of S~ adds its own bound (0 on the exact Beta/rational-B-function paths).

The degree q is the smallest (from the patch's own degree up) whose proven bound meets the requested
share of the tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
import numpy as np

from . import bezier
from .bspline import bezier_patches
from .erbs import BezierLocalPatch, ErbsSurface, LocalPatch, NurbsLocalPatch

__all__ = ["StandIn", "rational_patch_bound", "fit_polynomial_patch", "polynomial_stand_in",
           "polynomial_erbs_surface", "SPLITS", "ROUNDING_RTOL"]

SPLITS = 4
"""Sub-rectangles per direction for the convex-hull bound (tightens it by about SPLITS^-1 per degree)."""
ROUNDING_RTOL = 1e-13
"""Allowance for the floating-point products and restrictions, relative to the pole scale."""
_INTERNAL_MAX = 80


@dataclass(frozen=True)
class StandIn:
    """A polynomial Bezier stand-in ``patch`` for a local patch with the proven ``bound`` on their
    difference over the local patch's whole domain; ``degree`` its bidegree."""

    patch: BezierLocalPatch
    bound: float
    degree: tuple[int, int]


def _homogeneous(ctrl: np.ndarray, rational: bool) -> np.ndarray:
    return ctrl if rational else np.concatenate([ctrl, np.ones(ctrl.shape[:-1] + (1,))], axis=-1)


@lru_cache(maxsize=None)
def _restriction_matrix(n: int, a: float, b: float) -> np.ndarray:
    """The linear map of Bernstein coefficients of degree n onto those of the restriction to [a, b]."""
    return bezier.restrict(np.eye(n + 1), a, b)


def _restrict_grid(ctrl: np.ndarray, iu: tuple[float, float], iv: tuple[float, float]) -> np.ndarray:
    mu = _restriction_matrix(ctrl.shape[0] - 1, *iu)
    mv = _restriction_matrix(ctrl.shape[1] - 1, *iv)
    out = np.tensordot(mu, ctrl, axes=(1, 0))
    return np.moveaxis(np.tensordot(mv, out, axes=(1, 1)), 0, 1)


def rational_patch_bound(hom: np.ndarray, poly: np.ndarray, splits: int = SPLITS) -> float:
    """Proven ``sup |N / w - P|`` over [0, 1]^2 for the rational Bezier patch with homogeneous control
    points ``hom`` (w x, w; shape (m+1, n+1, dim+1)) and the polynomial patch ``poly`` (p+1, q+1, dim):
    module docstring, step 2.  ``inf`` if a weight coefficient is not positive."""
    hom = np.asarray(hom, dtype=float)
    poly = np.asarray(poly, dtype=float)
    num, w = hom[..., :-1], hom[..., -1]
    p, q = poly.shape[0] - 1, poly.shape[1] - 1
    # internal polynomials of the bound may exceed OCC's degree limit (they are never output)
    err = (bezier.elevate_patch(num, p, q, max_degree=_INTERNAL_MAX)
           - bezier.product_patch(poly, w[..., None], max_degree=_INTERNAL_MAX))
    scale = max(1.0, float(np.max(np.abs(poly))), float(np.max(np.abs(num))) / max(float(np.min(w)), 1e-300))
    worst = 0.0
    edges = [(k / splits, (k + 1) / splits) for k in range(splits)]
    we = bezier.elevate_patch(w[..., None], p, q, max_degree=_INTERNAL_MAX)   # w in err's degree
    both = np.concatenate([err, we], axis=-1)
    for iu in edges:
        for iv in edges:
            sub = _restrict_grid(both, iu, iv)
            wmin = float(np.min(sub[..., -1]))
            if not wmin > 0:
                return math.inf
            worst = max(worst, float(np.max(np.linalg.norm(sub[..., :-1], axis=-1))) / wmin)
    return worst + ROUNDING_RTOL * scale


def _chebyshev(k: int) -> np.ndarray:
    return 0.5 - 0.5 * np.cos(np.pi * (np.arange(k) + 0.5) / k)


def fit_polynomial_patch(points_of, p: int, q: int) -> np.ndarray:
    """Least-squares Bezier patch of bidegree (p, q) to ``points_of(u, v)`` (grids in [0, 1]^2) at
    2 (p + 1) x 2 (q + 1) Chebyshev nodes (separable: pinv(A_u) F pinv(A_v)^T)."""
    tu, tv = _chebyshev(2 * (p + 1)), _chebyshev(2 * (q + 1))
    uu, vv = np.meshgrid(tu, tv, indexing="ij")
    f = np.asarray(points_of(uu, vv), dtype=float)  # (ku, kv, dim)
    au = np.linalg.pinv(bezier.bernstein_basis(p, tu))
    av = np.linalg.pinv(bezier.bernstein_basis(q, tv))
    return np.einsum("ik,klc,jl->ijc", au, f, av)


def _pieces(patch: LocalPatch) -> list[tuple[tuple[float, float], tuple[float, float], np.ndarray]]:
    """The patch's rational Bezier pieces as (u range, v range in [0, 1]^2 of the patch domain,
    homogeneous control points)."""
    if isinstance(patch, BezierLocalPatch):
        ctrl, rational = patch._bezier_ctrl()
        return [((0.0, 1.0), (0.0, 1.0), _homogeneous(ctrl, rational))]
    if isinstance(patch, NurbsLocalPatch):
        surf = patch.baked_surface()
        (ua, ub), (va, vb) = surf.domain
        out = []
        for row in bezier_patches(surf):
            for (u0, u1), (v0, v1), ctrl in row:
                out.append((((u0 - ua) / (ub - ua), (u1 - ua) / (ub - ua)),
                            ((v0 - va) / (vb - va), (v1 - va) / (vb - va)),
                            _homogeneous(ctrl, surf.weights is not None)))
        return out
    raise ValueError(f"a {type(patch).__name__} has no Bezier pieces to bound")


def _degree_of(patch: LocalPatch) -> tuple[int, int]:
    if isinstance(patch, BezierLocalPatch):
        return patch.degree
    return tuple(int(d) for d in patch.surface.degree)  # type: ignore[attr-defined]


def needs_stand_in(patch: LocalPatch) -> bool:
    """A rational Bezier patch or a NURBS patch (rational or with interior knots)."""
    if isinstance(patch, BezierLocalPatch):
        return patch.weights is not None
    return isinstance(patch, NurbsLocalPatch)


def _stand_in_at(points_of, pieces, pu: int, pv: int) -> StandIn:
    poly = fit_polynomial_patch(points_of, pu, pv)
    bound = 0.0
    for iu, iv, hom in pieces:
        sub = poly if (iu, iv) == ((0.0, 1.0), (0.0, 1.0)) else _restrict_grid(poly, iu, iv)
        bound = max(bound, rational_patch_bound(hom, sub))
    return StandIn(BezierLocalPatch(poly), bound, (pu, pv))


def polynomial_stand_in(patch: LocalPatch, target: float, max_degree: int) -> StandIn:
    """The polynomial stand-in of lowest degree found whose proven bound is <= ``target``: from the
    patch's own bidegree, raise (greedily) the degree in whichever direction lowers the bound more, up to
    ``max_degree`` in each; if none meets the target, the one with the smallest bound."""
    (ua, ub), (va, vb) = patch.domain_u, patch.domain_v

    def points_of(u, v):
        return patch.evaluate(ua + u * (ub - ua), va + v * (vb - va))

    pieces = _pieces(patch)
    du, dv = (max(1, d) for d in _degree_of(patch))
    cur = _stand_in_at(points_of, pieces, min(du, max_degree), min(dv, max_degree))
    best = cur
    while cur.bound > target:
        pu, pv = cur.degree
        options = [_stand_in_at(points_of, pieces, a, b) for a, b in ((pu + 1, pv), (pu, pv + 1))
                   if max(a, b) <= max_degree]
        if not options:
            break
        cur = min(options, key=lambda s: s.bound)
        if cur.bound < best.bound:
            best = cur
    return cur if cur.bound <= target else best


def polynomial_erbs_surface(erbs: ErbsSurface, target: float, max_degree: int) -> tuple[ErbsSurface, float, str]:
    """The stand-in ERBS (module docstring): every rational or NURBS local patch replaced by its
    polynomial stand-in; (surface, delta = largest proven patch bound, note)."""
    rows, delta, degrees, count = [], 0.0, set(), 0
    for row in erbs.local_patches:
        new_row = []
        for patch in row:
            if needs_stand_in(patch):
                s = polynomial_stand_in(patch, target, max_degree)
                new_row.append(s.patch)
                delta = max(delta, s.bound)
                degrees.add(s.degree)
                count += 1
            else:
                new_row.append(patch)
        rows.append(new_row)
    surf = ErbsSurface(erbs.knots_u, erbs.knots_v, rows, erbs.bfunction, erbs.closed_u, erbs.closed_v,
                       None if erbs.bfunction_v is erbs.bfunction else erbs.bfunction_v)
    note = (f"{count} rational/NURBS local patches replaced by polynomial Bezier stand-ins of bidegree "
            f"{', '.join(str(d) for d in sorted(degrees))} (least squares at Chebyshev nodes), each within a "
            f"proven {delta:.3g} (convex hull of N - P w over min w on a {SPLITS} x {SPLITS} split; the ERBS "
            f"basis is a partition of unity, so the surface moves by at most that)")
    return surf, delta, note
