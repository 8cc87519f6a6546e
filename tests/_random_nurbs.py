"""Random NURBS curves and surfaces for the tests (uneven and multiple knots, rational or not)."""

from __future__ import annotations

import numpy as np

from kernel.nurbs import NurbsCurve, NurbsSurface


def random_knots(rng: np.random.Generator, degree: int, periodic: bool, min_span: float = 0.2):
    """Distinct uneven knots with random multiplicities valid for OCC."""
    while True:
        nk = int(rng.integers(2, 7))
        knots = np.cumsum(rng.uniform(min_span, 2.0, nk)) - rng.uniform(0, 3)
        mults = rng.integers(1, degree + 1, nk)
        if periodic:
            mults[-1] = mults[0]
            if mults[:-1].sum() >= degree + 1:
                return knots, mults
        else:
            mults[0] = mults[-1] = degree + 1
            return knots, mults


def random_curve(rng: np.random.Generator, degree: int | None = None, periodic: bool | None = None,
                 rational: bool | None = None, max_degree: int = 9, dim: int = 3) -> NurbsCurve:
    degree = int(rng.integers(1, max_degree + 1)) if degree is None else degree
    periodic = bool(rng.integers(0, 2)) if periodic is None else periodic
    rational = bool(rng.integers(0, 2)) if rational is None else rational
    knots, mults = random_knots(rng, degree, periodic)
    n = int(mults[:-1].sum()) if periodic else int(mults.sum()) - degree - 1
    poles = rng.normal(scale=3.0, size=(n, dim))
    weights = rng.uniform(0.3, 3.0, n) if rational else None
    return NurbsCurve(degree, knots, mults, poles, weights, periodic)


def random_surface(rng: np.random.Generator, max_degree: int = 9, rational: bool | None = None,
                   periodic: tuple[bool, bool] | None = None) -> NurbsSurface:
    du, dv = (int(x) for x in rng.integers(1, max_degree + 1, 2))
    per = tuple(bool(x) for x in rng.integers(0, 2, 2)) if periodic is None else periodic
    rational = bool(rng.integers(0, 2)) if rational is None else rational
    ku, mu = random_knots(rng, du, per[0])
    kv, mv = random_knots(rng, dv, per[1])
    nu = int(mu[:-1].sum()) if per[0] else int(mu.sum()) - du - 1
    nv = int(mv[:-1].sum()) if per[1] else int(mv.sum()) - dv - 1
    poles = rng.normal(scale=3.0, size=(nu, nv, 3))
    weights = rng.uniform(0.3, 3.0, (nu, nv)) if rational else None
    return NurbsSurface((du, dv), ku, mu, kv, mv, poles, weights, per)


def derivative_scale(poles: np.ndarray, weights, flat_spans: list[np.ndarray], degrees, order: tuple[int, ...]) -> float:
    """Natural magnitude of a derivative of the given orders: max|P| * prod (p / h_min)^k * (w_max / w_min)^(k+1).

    Rounding errors of any evaluation algorithm scale with this, so it is the right denominator
    for "relative" deviations of derivatives between two independent evaluators.
    """
    scale = float(np.abs(poles).max())
    ksum = 0
    for knots, p, k in zip(flat_spans, degrees, order):
        h = np.diff(knots)
        scale *= (p / h[h > 0].min()) ** k
        ksum += k
    if weights is not None:
        scale *= (weights.max() / weights.min()) ** (ksum + 1)
    return scale
