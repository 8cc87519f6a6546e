"""Exact B-spline algorithms on ``NurbsCurve`` / ``NurbsSurface``: knot insertion, clamping, Bezier
extraction, merging Bezier pieces, degree elevation, common degree and knots, reparametrisation.

Every function returns new objects and leaves its inputs untouched.  Rational splines are handled in
homogeneous coordinates ``(w P, w)``: all the algorithms here are linear in the control points, so they
apply unchanged to the homogeneous poles, and the result is projected back to (poles, weights).  A
surface operation in one direction treats the surface as a curve whose "poles" are the rows of poles
in the other direction.

Knot conventions are OCC's (see ``kernel.nurbs``).  Non-periodic splines whose end multiplicities are
below degree + 1 (OCC allows them; their domain is ``flat[p] .. flat[n_poles]``) are clamped first by
the functions that need it.

Knot removal (merging Bezier pieces, and the last step of degree elevation).  Merging assembles the
poles directly (``_line_from_pieces_direct``): every pole is the blossom of one piece at the pole's knot
window (PBP 5.3), taken from the piece whose span needs the least extrapolation; with interior
multiplicity p - c most poles are Bezier points themselves (window inside one span's end knots, no
arithmetic at all), and only c - 1 poles per joint of continuity c >= 2 are blossomed, from one side, with
at most about c/2 arguments outside the piece's span.  The result is verified (the Bezier extraction of
the assembled spline must give the pieces back); if it does not (high degree and continuity, where one
piece is far from a pole's window), the least-squares solve of "Bezier extraction of the unknown poles =
the given pieces" (``_line_from_pieces``) is used instead and verified the same way.  Degree elevation
uses the least-squares form: the textbook division formulas (P&T A5.8) and blossoming each pole from one
piece lose up to 7 digits at degree 20-25 when the windows are far from the piece, the least-squares form
does not.

Sources: Piegl & Tiller, *The NURBS Book* (P&T): A5.1 (knot insertion), A5.6 (decomposition into
Bezier pieces), 5.4 (knot removal), 5.5 (degree elevation via Bezier pieces); Prautzsch-Boehm-Paluszny
(PBP), *Bezier and B-spline Techniques*: 5.3 main theorem (the de Boor points are blossom values,
``c_i = s[a_(i+1) .. a_(i+n)]``), 6.2 Boehm's insertion, 6.4 degree elevation.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from . import bezier
from .nurbs import MAX_DEGREE, NurbsCurve, NurbsSurface, flat_knots

__all__ = [
    "insert_knot",
    "insert_knots",
    "to_clamped",
    "bezier_pieces",
    "bezier_patches",
    "merge_bezier_pieces",
    "merge_bezier_patches",
    "elevate_degree",
    "common_degree_and_knots",
    "common_degree_and_knots_surfaces",
    "reparametrize",
    "MERGE_RTOL",
    "KNOT_SNAP_RTOL",
]

MERGE_RTOL = 1e-12
"""Default relative tolerance (to the pole scale) of the continuity check in the merge functions."""

KNOT_SNAP_RTOL = 1e-13
"""Knots of different splines closer than this (relative to the domain length) are made one knot by
``common_degree_and_knots``; it absorbs the rounding of an affine reparametrisation."""


# --------------------------------------------------------------------------- one direction of a spline


class _Line:
    """Knot data of one parametric direction with its control points ``ctrl`` of shape (n_poles, ...).

    ``ctrl`` holds homogeneous poles for rational splines; the trailing axes are whatever the caller
    carries along (a point, or a row of poles of a surface).
    """

    __slots__ = ("degree", "knots", "mults", "periodic", "ctrl")

    def __init__(self, degree: int, knots: np.ndarray, mults: np.ndarray, periodic: bool, ctrl: np.ndarray):
        self.degree = int(degree)
        self.knots = np.asarray(knots, dtype=float)
        self.mults = np.asarray(mults, dtype=int)
        self.periodic = bool(periodic)
        self.ctrl = np.asarray(ctrl, dtype=float)

    @property
    def flat(self) -> np.ndarray:
        return flat_knots(self.knots, self.mults, self.degree, self.periodic)

    @property
    def is_clamped(self) -> bool:
        p = self.degree
        return (not self.periodic) and self.mults[0] == p + 1 and self.mults[-1] == p + 1


def _curve_line(curve: NurbsCurve) -> _Line:
    ctrl = curve.homogeneous_poles() if curve.is_rational else curve.poles.copy()
    return _Line(curve.degree, curve.knots, curve.mults, curve.periodic, ctrl)


def _split_homogeneous(ctrl: np.ndarray, rational: bool) -> tuple[np.ndarray, np.ndarray | None]:
    if not rational:
        return ctrl, None
    w = ctrl[..., -1]
    if np.any(w <= 0):
        raise ValueError(f"the result has a non-positive weight ({w.min()!r}); it cannot be a NURBS")
    return ctrl[..., :-1] / w[..., None], w


def _line_curve(line: _Line, rational: bool) -> NurbsCurve:
    poles, weights = _split_homogeneous(line.ctrl, rational)
    return NurbsCurve(line.degree, line.knots, line.mults, poles, weights, line.periodic)


def _direction_index(direction: Any) -> int:
    if direction in ("u", 0):
        return 0
    if direction in ("v", 1):
        return 1
    raise ValueError(f"direction must be 'u' or 'v' for a surface, got {direction!r}")


def _surface_line(surface: NurbsSurface, direction: Any) -> _Line:
    d = _direction_index(direction)
    ctrl = surface.homogeneous_poles() if surface.is_rational else surface.poles.copy()
    if d == 0:
        return _Line(surface.degree[0], surface.knots_u, surface.mults_u, surface.periodic[0], ctrl)
    return _Line(surface.degree[1], surface.knots_v, surface.mults_v, surface.periodic[1],
                 ctrl.swapaxes(0, 1))


def _line_surface(surface: NurbsSurface, line: _Line, direction: Any) -> NurbsSurface:
    """``surface`` with the data of ``direction`` replaced by ``line``."""
    d = _direction_index(direction)
    ctrl = line.ctrl if d == 0 else line.ctrl.swapaxes(0, 1)
    poles, weights = _split_homogeneous(ctrl, surface.is_rational)
    if d == 0:
        return NurbsSurface((line.degree, surface.degree[1]), line.knots, line.mults, surface.knots_v,
                            surface.mults_v, poles, weights, (line.periodic, surface.periodic[1]))
    return NurbsSurface((surface.degree[0], line.degree), surface.knots_u, surface.mults_u, line.knots,
                        line.mults, poles, weights, (surface.periodic[0], line.periodic))


def _knots_from_flat(flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    knots, mults = np.unique(flat, return_counts=True)
    return knots, mults.astype(int)


def _check_count(value: Any, name: str, minimum: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check_parameter(value: Any, name: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    return x


def _pole_scale(arrays: Sequence[np.ndarray]) -> float:
    scale = max(float(np.max(np.abs(a))) for a in arrays)
    return scale if scale > 0 else 1.0


# --------------------------------------------------------------------------- knot insertion


def _insert_into_flat(flat: np.ndarray, ctrl: np.ndarray, p: int, u: float, r: int) -> tuple[np.ndarray, np.ndarray]:
    """Insert u r times into the flat knot vector ``flat`` with control points ``ctrl`` (P&T A5.1).

    Boehm's rule applied r times (PBP 6.2): with k the span ``flat[k] <= u < flat[k+1]`` and s the
    multiplicity of u, the new points ``Q_i = (1 - a_i) Q_(i-1) + a_i Q_i`` with
    ``a_i = (u - t_i) / (t_(i+p+1-j) - t_i)`` replace ``ctrl[k-p+j .. k-s]`` at step j.  Needs
    ``s + r <= p``, ``k >= p`` and ``k + p - s < len(flat)`` (the knots it uses exist).
    """
    k = int(np.searchsorted(flat, u, side="right")) - 1
    s = int(np.count_nonzero(flat == u))
    n = ctrl.shape[0]
    out = np.empty((n + r,) + ctrl.shape[1:])
    out[:k - p + 1] = ctrl[:k - p + 1]
    out[k - s + r:] = ctrl[k - s:]
    work = ctrl[k - p:k - s + 1].copy()
    lead = k - p
    for j in range(1, r + 1):
        lead = k - p + j
        m = p - j - s + 1
        i = np.arange(m)
        alpha = (u - flat[lead + i]) / (flat[i + k + 1] - flat[lead + i])
        alpha = alpha.reshape((m,) + (1,) * (ctrl.ndim - 1))
        work[:m] = alpha * work[1:m + 1] + (1.0 - alpha) * work[:m]
        out[lead] = work[0]
        out[k + r - j - s] = work[p - j - s]
    out[lead + 1:k - s] = work[1:k - s - lead]
    return np.insert(flat, k + 1, np.full(r, u)), out


def _insertable(flat: np.ndarray, p: int, u: float) -> bool:
    k = int(np.searchsorted(flat, u, side="right")) - 1
    s = int(np.count_nonzero(flat == u))
    return k - p >= 0 and k + p - s < flat.size


def _periodic_window(line: _Line, extra_periods: int) -> tuple[np.ndarray, np.ndarray]:
    """Flat knots and cyclic poles of a periodic spline, ``extra_periods`` periods beyond OCC's window.

    With ``extra_periods = 0`` this is ``kernel.nurbs.flat_knots`` (n + 2p + 1 knots) with the poles
    extended cyclically to n + p: a non-periodic B-spline equal to the curve on the domain.
    """
    p, n = line.degree, line.ctrl.shape[0]
    period = line.knots[-1] - line.knots[0]
    one = np.repeat(line.knots[:-1], line.mults[:-1])
    lead = p + 1 - int(line.mults[0])
    extra = extra_periods * n
    shift, pos = np.divmod(np.arange(-extra, n + 2 * p + 1 + extra) - lead, n)
    flat = one[pos] + shift * period
    ctrl = line.ctrl[np.arange(-extra, n + p + extra) % n]
    return flat, ctrl


def _insert_periodic(line: _Line, u: float, r: int) -> _Line:
    """Insert u (in [a, b)) r times into a periodic spline, keeping it periodic.

    The periodic spline is written out over several periods, u is inserted into every copy u + kT that
    fits (A5.1), and one period of the new poles is read off where the new periodic flat knot vector
    starts (its knot ``flat[p]`` is the last copy of ``knots[0]``).
    """
    p, n = line.degree, line.ctrl.shape[0]
    a, b = line.knots[0], line.knots[-1]
    period = b - a
    extra = (2 * p + 2) // n + 3
    flat, ctrl = _periodic_window(line, extra)
    for k in range(-extra, extra + 1):
        uk = u + k * period if k else u
        if _insertable(flat, p, uk):
            flat, ctrl = _insert_into_flat(flat, ctrl, p, uk, r)
    knots, mults = line.knots.copy(), line.mults.copy()
    hit = np.flatnonzero(knots == u)
    if hit.size:
        mults[hit[0]] += r
        if hit[0] == 0:
            mults[-1] += r
    else:
        at = int(np.searchsorted(knots, u))
        knots, mults = np.insert(knots, at, u), np.insert(mults, at, r)
    expected = flat_knots(knots, mults, p, True)
    start = int(np.searchsorted(flat, a, side="right")) - 1 - p
    window = flat[start:start + expected.size]
    if window.size != expected.size or not np.allclose(window, expected, rtol=0, atol=1e-12 * period):
        raise RuntimeError("internal error: periodic knot insertion lost the knot alignment")
    return _Line(p, knots, mults, True, ctrl[start:start + n + r])


def _line_to_clamped(line: _Line) -> _Line:
    """The same spline on the same domain with end multiplicities degree + 1 (non-periodic).

    The periodic (or unclamped) spline is written as a non-periodic B-spline on its flat knots; the domain
    ends ``lo = flat[p]`` and ``hi = flat[n]`` are inserted up to multiplicity p (A5.1), which makes the
    poles outside [lo, hi] irrelevant; they are dropped and the end knots repeated p + 1 times.
    """
    if line.is_clamped:
        return _Line(line.degree, line.knots.copy(), line.mults.copy(), False, line.ctrl.copy())
    p = line.degree
    if line.periodic:
        flat, ctrl = _periodic_window(line, 0)
    else:
        flat, ctrl = np.repeat(line.knots, line.mults), line.ctrl
    lo, hi = flat[p], flat[ctrl.shape[0]]
    for x in (lo, hi):
        s = int(np.count_nonzero(flat == x))
        if s < p:
            flat, ctrl = _insert_into_flat(flat, ctrl, p, x, p - s)
    k_lo = int(np.searchsorted(flat, lo, side="right")) - 1
    k_hi = int(np.searchsorted(flat, hi, side="left")) - 1
    inner, inner_mults = _knots_from_flat(flat[k_lo + 1:k_hi + 1])
    knots = np.concatenate([[lo], inner, [hi]])
    mults = np.concatenate([[p + 1], inner_mults, [p + 1]])
    return _Line(p, knots, mults, False, ctrl[k_lo - p:k_hi + 1])


def _line_insert(line: _Line, u: float, times: int) -> _Line:
    p = line.degree
    if not line.periodic:
        line = _line_to_clamped(line)
    a, b = float(line.knots[0]), float(line.knots[-1])
    if not a <= u <= b:
        raise ValueError(f"cannot insert the knot {u}: it is outside the domain [{a}, {b}]")
    if times == 0:
        return _Line(p, line.knots.copy(), line.mults.copy(), line.periodic, line.ctrl.copy())
    if line.periodic:
        if u == b:
            u = a
        hit = np.flatnonzero(line.knots == u)
        s = int(line.mults[hit[0]]) if hit.size else 0
        if s + times > p:
            raise ValueError(f"inserting the knot {u} {times} times gives multiplicity {s + times}, above the "
                             f"degree {p} (the largest multiplicity of a periodic spline)")
        return _insert_periodic(line, u, times)
    if u in (a, b):
        raise ValueError(f"cannot insert the knot {u}: it is an end knot of the domain [{a}, {b}] and already "
                         f"has the largest multiplicity, degree + 1 = {p + 1}")
    hit = np.flatnonzero(line.knots == u)
    s = int(line.mults[hit[0]]) if hit.size else 0
    if s + times > p:
        raise ValueError(f"inserting the knot {u} {times} times gives multiplicity {s + times}, above the "
                         f"degree {p} (the largest interior multiplicity)")
    flat, ctrl = _insert_into_flat(line.flat, line.ctrl, p, u, times)
    knots, mults = _knots_from_flat(flat)
    return _Line(p, knots, mults, False, ctrl)


def insert_knot(spline: NurbsCurve | NurbsSurface, u: float, times: int = 1,
                direction: str | None = None) -> NurbsCurve | NurbsSurface:
    """Insert the knot u ``times`` times (Boehm, P&T A5.1); the geometry is unchanged.

    Curves: ``insert_knot(curve, u, times)``.  Surfaces: ``insert_knot(surface, u, times, direction)``
    with direction 'u' or 'v'.  u must lie in the domain; the resulting multiplicity may not exceed the
    degree (interior and periodic knots; the ends of a clamped spline already have degree + 1).  Periodic
    splines stay periodic (u = the end of the period is the seam knot: both end multiplicities grow, as
    in OCC); rational splines are refined in homogeneous coordinates.
    """
    u = _check_parameter(u, "u")
    times = _check_count(times, "times")
    if isinstance(spline, NurbsSurface):
        return _line_surface(spline, _line_insert(_surface_line(spline, direction), u, times), direction)
    if direction is not None:
        raise ValueError(f"direction is only for surfaces, got {direction!r} for a curve")
    return _line_curve(_line_insert(_curve_line(spline), u, times), spline.is_rational)


def insert_knots(spline: NurbsCurve | NurbsSurface, values: Sequence[float], times: Sequence[int] | int = 1,
                 direction: str | None = None) -> NurbsCurve | NurbsSurface:
    """Insert several knots: ``values[i]`` ``times[i]`` times (or all ``times`` times); see ``insert_knot``."""
    values = [_check_parameter(x, "knot value") for x in np.atleast_1d(values)]
    counts = [times] * len(values) if np.ndim(times) == 0 else list(times)
    if len(counts) != len(values):
        raise ValueError(f"times must be one count or one per knot ({len(values)}), got {len(counts)}")
    if isinstance(spline, NurbsSurface):
        line = _surface_line(spline, direction)
    else:
        if direction is not None:
            raise ValueError(f"direction is only for surfaces, got {direction!r} for a curve")
        line = _curve_line(spline)
    for x, r in zip(values, counts):
        line = _line_insert(line, x, _check_count(r, "times"))
    if isinstance(spline, NurbsSurface):
        return _line_surface(spline, line, direction)
    return _line_curve(line, spline.is_rational)


def to_clamped(spline: NurbsCurve | NurbsSurface) -> NurbsCurve | NurbsSurface:
    """The same geometry as a non-periodic spline clamped at the ends of the same domain.

    Periodic splines (like OCC's ``SetNotPeriodic`` followed by ``Segment`` on the period) and
    non-periodic ones with end multiplicities below degree + 1 get end multiplicities degree + 1 and the
    same interior knots; the domain ends are inserted to multiplicity degree (Boehm) and the poles outside
    the domain dropped.  For a surface both directions are clamped.  Clamped input is returned as a copy.
    """
    if isinstance(spline, NurbsSurface):
        out = spline.with_poles(spline.poles)
        for d in ("u", "v"):
            line = _surface_line(out, d)
            if not line.is_clamped:
                out = _line_surface(out, _line_to_clamped(line), d)
        return out
    line = _curve_line(spline)
    if line.is_clamped:
        return spline.with_poles(spline.poles)
    return _line_curve(_line_to_clamped(line), spline.is_rational)


# --------------------------------------------------------------------------- Bezier extraction


def _line_bezier_pieces(line: _Line) -> tuple[np.ndarray, np.ndarray]:
    """Breakpoints and Bezier control points ``(n_pieces, p + 1, ...)`` (P&T A5.6 by insertion).

    Every interior knot is inserted up to multiplicity p; piece i then has the control points
    ``ctrl[i p .. i p + p]``.
    """
    line = _line_to_clamped(line)
    p = line.degree
    flat, ctrl = line.flat, line.ctrl
    for x, m in zip(line.knots[1:-1], line.mults[1:-1]):
        if m < p:
            flat, ctrl = _insert_into_flat(flat, ctrl, p, float(x), p - int(m))
    count = line.knots.size - 1
    index = p * np.arange(count)[:, None] + np.arange(p + 1)
    return line.knots.copy(), ctrl[index]


def bezier_pieces(curve: NurbsCurve) -> list[tuple[tuple[float, float], np.ndarray]]:
    """Bezier extraction: ``[((a, b), ctrl), ...]``, one entry per knot span (P&T A5.6).

    ``ctrl`` has shape (degree + 1, dim) and describes the curve on [a, b] reparametrised to [0, 1];
    for a rational curve it is homogeneous (weight last, see ``kernel.bezier``).  Periodic curves are
    clamped first (pieces over one period).
    """
    breaks, pieces = _line_bezier_pieces(_curve_line(curve))
    return [((float(breaks[i]), float(breaks[i + 1])), pieces[i]) for i in range(len(pieces))]


def bezier_patches(surface: NurbsSurface) -> list[list[tuple[tuple[float, float], tuple[float, float], np.ndarray]]]:
    """Bezier extraction of a surface: ``patches[i][j] = ((u0, u1), (v0, v1), ctrl)``.

    ``ctrl`` has shape (du + 1, dv + 1, dim) (homogeneous, weight last, if rational) and describes the
    surface on [u0, u1] x [v0, v1] reparametrised to [0, 1]^2; i runs over the u spans, j over v.
    """
    breaks_u, pieces_u = _line_bezier_pieces(_surface_line(surface, "u"))  # (nsu, du+1, nv, c)
    du = surface.degree[0]
    rows = pieces_u.swapaxes(1, 2)  # (nsu, nv, du+1, c): curves in v whose poles are Bezier columns in u
    vline = _surface_line(surface, "v")
    breaks_v, pieces = _line_bezier_pieces(
        _Line(vline.degree, vline.knots, vline.mults, vline.periodic,
              rows.swapaxes(0, 1).reshape(rows.shape[1], -1)))  # (nsv, dv+1, nsu*(du+1)*c)
    nsu, nsv = pieces_u.shape[0], pieces.shape[0]
    pieces = pieces.reshape(nsv, surface.degree[1] + 1, nsu, du + 1, -1)
    return [[((float(breaks_u[i]), float(breaks_u[i + 1])), (float(breaks_v[j]), float(breaks_v[j + 1])),
              pieces[j, :, i].swapaxes(0, 1).copy())
             for j in range(nsv)] for i in range(nsu)]


# --------------------------------------------------------------------------- splines from Bezier pieces


def _span_blocks(degree: int, knots: np.ndarray, mults: np.ndarray, periodic: bool) -> tuple[np.ndarray, np.ndarray]:
    """Per knot span i: the index of its first pole and the (p + 1) x (p + 1) matrix ``C_i`` with
    ``Bezier points of span i = C_i @ poles[first_i : first_i + p + 1]`` (indices cyclic if periodic).

    ``C_i`` is the Bezier extraction of the p + 1 basis functions alive on the span: the local spline with
    the 2p + 2 knots around the span and the identity as poles, clamped to the span by Boehm insertion.
    """
    p = degree
    flat = flat_knots(knots, mults, p, periodic)
    if periodic:
        first = np.concatenate([[0], np.cumsum(mults[1:-1])])  # BSplCLib::PoleIndex
    else:
        first = np.cumsum(mults[:-1]) - 1 - p
    blocks = np.empty((first.size, p + 1, p + 1))
    for i, f in enumerate(first):
        local_knots, local_mults = _knots_from_flat(flat[f:f + 2 * p + 2])
        blocks[i] = _line_to_clamped(_Line(p, local_knots, local_mults, False, np.eye(p + 1))).ctrl
    return first, blocks


GLOBAL_SOLVE_POLES = 200
"""Up to this many poles ``_line_from_pieces`` solves one dense least-squares system; above, local ones."""


def _line_from_pieces(breaks: np.ndarray, pieces: np.ndarray, mults: np.ndarray, periodic: bool) -> _Line:
    """The spline with knots ``breaks``/``mults`` whose Bezier pieces are ``pieces`` (n_pieces, p + 1, ...).

    Knot removal (P&T 5.4) as least squares: the Bezier points of span i are ``C_i`` times the p + 1 poles
    alive there (``_span_blocks``); stacked, ``C P = B`` is overdetermined and consistent when the pieces
    join with the continuity the multiplicities allow.  It is solved by Householder QR / SVD least squares,
    globally for up to ``GLOBAL_SOLVE_POLES`` poles, else per pole from the spans that see it.  Using every
    span that sees a pole keeps the result accurate to a few ulps of the geometry up to degree 25, where
    the division-based removal formulas, or blossoming each pole from one piece (PBP 5.3), lose up to
    7 digits.  Callers verify the result.
    """
    p = pieces.shape[1] - 1
    n = int(mults[:-1].sum()) if periodic else int(mults.sum()) - p - 1
    first, blocks = _span_blocks(p, breaks, mults, periodic)
    rhs = pieces.reshape(pieces.shape[0], p + 1, -1)
    if n <= GLOBAL_SOLVE_POLES or (periodic and n <= 2 * p + 1):
        poles = _solve_global(first, blocks, rhs, n)
    else:
        poles = _solve_local(first, blocks, rhs, n, periodic)
    return _Line(p, breaks, mults, periodic, poles.reshape((n,) + pieces.shape[2:]))


def _line_from_pieces_direct(breaks: np.ndarray, pieces: np.ndarray, mults: np.ndarray, periodic: bool) -> _Line:
    """The spline with knots ``breaks``/``mults`` whose Bezier pieces are ``pieces`` (n_pieces, p + 1, ...),
    assembled directly, without a solve (exact when the pieces join with the continuity the multiplicities
    allow; callers verify).

    PBP 5.3: pole k of a spline is the blossom ``s[t_(k+1) .. t_(k+p)]`` of its polynomial piece on *any*
    span in the support [t_k, t_(k+p+1)] of N_k.  For every pole the span is chosen whose Bezier form needs
    the least extrapolation: with the window's knots in the span's local parameter x, a de Casteljau step
    with argument x amplifies rounding by max(1, |2x - 1|); the product over the window is minimised.  A
    window made of the span's own end knots (x in {0, 1} only) is the Bezier point b_r, r = number of ones,
    taken as it is.  Periodic splines use the pieces extended by one period on each side (flat knots of
    ``kernel.nurbs.flat_knots``, poles cyclic).
    """
    p = pieces.shape[1] - 1
    trail = pieces.shape[2:]
    flat = flat_knots(breaks, mults, p, periodic)
    if periodic:
        n = int(mults[:-1].sum())
        period = breaks[-1] - breaks[0]
        ext_breaks = np.concatenate([breaks[:-1] - period, breaks, breaks[1:] + period])  # seam exact
        ext_pieces = np.concatenate([pieces, pieces, pieces])
        n_ext = n + p
    else:
        n = int(mults.sum()) - p - 1
        ext_breaks, ext_pieces, n_ext = breaks, pieces, n
    n_spans = ext_breaks.size - 1
    eps = 1e-12 * (breaks[-1] - breaks[0])
    k = np.arange(n_ext)
    windows = flat[k[:, None] + 1 + np.arange(p)]  # (n_ext, p)
    lo, hi = flat[k], flat[k + p + 1]
    s0 = np.searchsorted(ext_breaks, lo, side="right") - 2
    cand = s0[:, None] + np.arange(p + 3)  # (n_ext, p + 3) spans around the support
    valid = (cand >= 0) & (cand < n_spans)
    cc = np.clip(cand, 0, n_spans - 1)
    a, b = ext_breaks[cc], ext_breaks[cc + 1]
    valid &= (a >= lo[:, None] - eps) & (b <= hi[:, None] + eps)
    x = (windows[:, None, :] - a[..., None]) / (b - a)[..., None]  # (n_ext, cand, p)
    cost = np.log(np.maximum(1.0, np.abs(2.0 * x - 1.0))).sum(axis=-1)
    cost = np.where(valid, cost, np.inf)
    best = np.argmin(cost, axis=1)
    best_cost = cost[k, best]
    if periodic:  # ext poles j and j + n are one pole: keep the better window
        pick = k[:n].copy()
        j = np.arange(min(p, n))
        pick[j[best_cost[j + n] < best_cost[j]]] += n
    else:
        pick = k
    if not np.all(np.isfinite(best_cost[pick])):
        raise RuntimeError("internal error: a pole has no span in its support")
    span = cc[pick, best[pick]]
    args = x[pick, best[pick]]  # (n, p)
    pure = np.all((args == 0.0) | (args == 1.0), axis=1)
    poles = np.empty((n,) + trail)
    r = np.count_nonzero(args == 1.0, axis=1)
    poles[pure] = ext_pieces[span[pure], r[pure]]
    rest = np.flatnonzero(~pure)
    if rest.size:
        ctrl = ext_pieces[span[rest]]  # (m, p + 1, ...)
        xs = args[rest].reshape((rest.size, p) + (1,) * (1 + len(trail)))
        for step in range(p):
            s = xs[:, step]
            ctrl = (1.0 - s) * ctrl[:, :-1] + s * ctrl[:, 1:]
        poles[rest] = ctrl[:, 0]
    return _Line(p, breaks, mults, periodic, poles)


def _extraction_miss(line: _Line, pieces: np.ndarray) -> float:
    """Largest |Bezier extraction of ``line`` - ``pieces``| (extraction matrices of ``_span_blocks``)."""
    p = line.degree
    first, blocks = _span_blocks(p, line.knots, line.mults, line.periodic)
    n = line.ctrl.shape[0]
    idx = (first[:, None] + np.arange(p + 1)) % n if line.periodic else first[:, None] + np.arange(p + 1)
    ctrl = line.ctrl.reshape(n, -1)[idx]  # (spans, p + 1, D)
    again = np.einsum("sij,sjd->sid", blocks, ctrl)
    return float(np.max(np.abs(again - pieces.reshape(again.shape))))


def _solve_global(first: np.ndarray, blocks: np.ndarray, rhs: np.ndarray, n: int) -> np.ndarray:
    """Least-squares poles from all span blocks at once (columns cyclic for periodic splines)."""
    spans, size = blocks.shape[0], blocks.shape[1]
    matrix = np.zeros((spans, size, n))
    cols = (first[:, None] + np.arange(size)) % n  # (spans, p + 1)
    for i in range(spans):
        np.add.at(matrix[i], (slice(None), cols[i]), blocks[i])
    poles, *_ = np.linalg.lstsq(matrix.reshape(spans * size, n), rhs.reshape(spans * size, -1), rcond=None)
    return poles


def _solve_local(first: np.ndarray, blocks: np.ndarray, rhs: np.ndarray, n: int, periodic: bool,
                 batch: int = 128) -> np.ndarray:
    """Least-squares pole j from the spans whose first pole is j - p .. j (unknowns: poles j - p .. j + p).

    Needs n > 2p + 1 for periodic splines (no pole appears twice among the unknowns).
    """
    size = blocks.shape[1]
    p = size - 1
    width = 2 * p + 1
    poles = np.empty((n, rhs.shape[2]))
    for start in range(0, n, batch):
        j = np.arange(start, min(n, start + batch))
        system = np.zeros((j.size, size, size, width))  # [pole, span slot, Bezier row, unknown]
        values = np.zeros((j.size, size, size, rhs.shape[2]))
        for slot in range(size):  # the span whose first pole is j - p + slot, if there is one
            target = (j - p + slot) % n if periodic else j - p + slot
            span = np.searchsorted(first, target)
            found = (span < first.size) & (first[np.minimum(span, first.size - 1)] == target)
            rows = np.flatnonzero(found)
            system[rows, slot, :, slot:slot + size] = blocks[span[rows]]
            values[rows, slot] = rhs[span[rows]]
        system = system.reshape(j.size, size * size, width)
        values = values.reshape(j.size, size * size, -1)
        # unknowns no span of the window touches (beyond the ends of a non-periodic spline): pin them to 0
        pin = np.zeros((j.size, width, width))
        pin[:, np.arange(width), np.arange(width)] = ~np.any(system != 0, axis=1)
        system = np.concatenate([system, pin], axis=1)
        values = np.concatenate([values, np.zeros((j.size, width, values.shape[2]))], axis=1)
        q, r = np.linalg.qr(system)  # batched Householder QR: least squares without normal equations
        poles[j] = np.linalg.solve(r, np.einsum("pkw,pkc->pwc", q, values))[:, p]
    return poles


def _joint_jumps(left: np.ndarray, right: np.ndarray, h_left: float, h_right: float, order: int) -> list[float]:
    """Jumps of the derivatives 0..order where the piece ``left`` ends and ``right`` starts.

    ``jump_k = |D^k_left - D^k_right| h^k (p-k)!/p! / 2^k`` with h the shorter span: the jump of the
    k-th derivative written as a k-th difference of control points (PBP 2.5,
    ``D^k = p!/(p-k)! Delta^k b / h^k``), divided by 2^k, the norm of the difference operator, so that
    rounding in the control points contributes at most about one unit to every order.
    """
    h = min(h_left, h_right)
    jumps = []
    dl, dr = left, right
    for k in range(order + 1):
        jl = dl[-1] * (h / h_left) ** k
        jr = dr[0] * (h / h_right) ** k
        jumps.append(float(np.max(np.abs(jl - jr))) / 2.0 ** k)
        dl, dr = np.diff(dl, axis=0), np.diff(dr, axis=0)
    return jumps


def _piece_array(ctrl: Any, name: str, ndim: int) -> np.ndarray:
    try:
        arr = np.asarray(ctrl, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers") from None
    if arr.ndim < ndim or min(arr.shape) < 1:
        raise ValueError(f"{name} must have {ndim} axes (Bezier indices, then coordinates), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or infinity)")
    return arr


def _common_piece_degree(pieces: list[np.ndarray]) -> list[np.ndarray]:
    p = max(1, max(pc.shape[0] - 1 for pc in pieces))
    return [pc if pc.shape[0] == p + 1 else bezier.elevate(pc, p - (pc.shape[0] - 1)) for pc in pieces]


def _check_breakpoints(breakpoints: Any, count: int) -> np.ndarray:
    try:
        breaks = np.asarray(breakpoints, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"breakpoints must be numbers, got {breakpoints!r}") from None
    if breaks.ndim != 1 or breaks.size != count + 1:
        raise ValueError(f"{count} pieces need {count + 1} breakpoints, got shape {breaks.shape}")
    if not np.all(np.isfinite(breaks)) or np.any(np.diff(breaks) <= 0):
        raise ValueError(f"breakpoints must be finite and strictly increasing, got {breaks.tolist()}")
    return breaks


def _merge_line(pieces: list[np.ndarray], breakpoints: Any, continuity: Any, periodic: bool,
                rtol: float) -> _Line:
    """Join Bezier pieces (axis 0 is the Bezier index) into one spline, verified exact."""
    if len(pieces) < 1:
        raise ValueError("merging needs at least one Bezier piece")
    pieces = [_piece_array(pc, f"piece {i}", 2) for i, pc in enumerate(pieces)]
    if len({pc.shape[1:] for pc in pieces}) != 1:
        raise ValueError(f"the pieces must all have the same dimension, got shapes {[pc.shape for pc in pieces]}")
    pieces = _common_piece_degree(pieces)
    p = pieces[0].shape[0] - 1
    breaks = _check_breakpoints(breakpoints, len(pieces))
    joints = len(pieces) if periodic else len(pieces) - 1
    conts = [continuity] * joints if np.ndim(continuity) == 0 else list(continuity)
    if len(conts) != joints:
        raise ValueError(f"continuity must be one number or one per joint ({joints}), got {len(conts)}")
    for c in conts:
        if isinstance(c, bool) or not isinstance(c, (int, np.integer)) or not 0 <= c <= p - 1:
            raise ValueError(f"continuity must be an integer from 0 to degree - 1 = {p - 1}, got {c!r}")
    scale = _pole_scale(pieces)
    tol = rtol * scale
    for joint, c in enumerate(conts):
        i, k = joint, (joint + 1) % len(pieces)
        jumps = _joint_jumps(pieces[i], pieces[k], breaks[i + 1] - breaks[i], breaks[k + 1] - breaks[k], c)
        worst = int(np.argmax(jumps))
        if jumps[worst] > tol:
            at = breaks[-1] if k == 0 else breaks[k]
            raise ValueError(
                f"pieces {i} and {k} do not join C^{c} at the breakpoint {at}: the jump of derivative order "
                f"{worst} is {jumps[worst]:.3g} (as a control-point difference), above {rtol:g} x the pole "
                f"scale {scale:.3g}")
    inner = [p - c for c in conts]
    if periodic:
        seam = inner[-1]
        mults = np.array([seam] + inner[:-1] + [seam])
    else:
        mults = np.array([p + 1] + inner + [p + 1])
    stack = np.stack(pieces)
    line = _line_from_pieces_direct(breaks, stack, mults, periodic)
    miss = _extraction_miss(line, stack)
    if miss > tol:  # far windows at high degree and continuity: the least-squares form
        line = _line_from_pieces(breaks, stack, mults, periodic)
        miss = _extraction_miss(line, stack)
    if miss > tol:
        raise ValueError(f"the merged spline reproduces the pieces only to {miss:.3g}, above {rtol:g} x the pole "
                         f"scale {scale:.3g}: the pieces are not smooth enough for the requested continuity")
    return line


def merge_bezier_pieces(pieces: Sequence[Any], breakpoints: Sequence[float], continuity: int | Sequence[int],
                        rational: bool = False, periodic: bool = False, rtol: float = MERGE_RTOL) -> NurbsCurve:
    """Join Bezier pieces into one B-spline with interior multiplicity degree - continuity.

    ``pieces[i]`` (shape (n_i + 1, dim); homogeneous with the weight last if ``rational``) is the curve on
    ``[breakpoints[i], breakpoints[i+1]]`` written over [0, 1].  Pieces of lower degree are elevated to the
    highest degree p.  ``continuity`` (one value, or one per joint) is the order c, 0 <= c <= p - 1, to
    which neighbouring pieces must agree; the knot there gets multiplicity p - c.  ``periodic=True`` also
    joins the last piece to the first (one more joint, the seam) and returns a periodic spline.

    This is knot removal (P&T 5.4) that is verified: every joint's derivative jumps up to order c (written as
    control-point differences, see ``_joint_jumps``) must be at most ``rtol`` times the pole scale (the
    largest absolute control-point coordinate), and the merged spline must give back the pieces to the
    same tolerance; otherwise ValueError names the joint, the order and the measured jump.  Rational pieces
    are joined in homogeneous form, so they must join C^c as homogeneous curves (true for pieces extracted
    from one NURBS; pieces whose weights differ by a factor do not).
    """
    pieces = [np.asarray(pc, dtype=float) for pc in pieces]
    pieces = [pc[:, None] if pc.ndim == 1 else pc for pc in pieces]  # scalar functions
    for i, pc in enumerate(pieces):
        if pc.ndim != 2:
            raise ValueError(f"piece {i} must have shape (degree + 1, dim), got {pc.shape}")
    line = _merge_line(pieces, breakpoints, continuity, periodic, rtol)
    return _line_curve(line, rational)


def merge_bezier_patches(patches: Sequence[Sequence[Any]] | np.ndarray, breakpoints_u: Sequence[float],
                         breakpoints_v: Sequence[float], continuity_u: int | Sequence[int],
                         continuity_v: int | Sequence[int], rational: bool = False,
                         periodic: tuple[bool, bool] = (False, False), rtol: float = MERGE_RTOL) -> NurbsSurface:
    """Join a grid of Bezier patches ``patches[i][j]`` (u span i, v span j) into one B-spline surface.

    Each patch has shape (du_ij + 1, dv_ij + 1, dim), homogeneous if ``rational``; all are elevated to the
    highest bidegree.  ``patches`` may also be one array (n_u spans, n_v spans, du + 1, dv + 1, dim).
    First all rows of patches are merged in v at once (one curve whose "points" are the Bezier columns in
    u of every row), then the result is merged in u, each with the checks of ``merge_bezier_pieces``
    (the continuity check and the verification use the pole scale of the whole grid).
    """
    if isinstance(patches, np.ndarray) and patches.ndim == 5:
        stack = _piece_array(patches, "patches", 5)
    else:
        grid = [[_piece_array(pc, f"patch ({i}, {j})", 3) for j, pc in enumerate(row)]
                for i, row in enumerate(patches)]
        if not grid or any(len(row) != len(grid[0]) for row in grid) or not grid[0]:
            raise ValueError("patches must be a non-empty rectangular grid (a list of equally long rows)")
        du = max(1, max(pc.shape[0] - 1 for row in grid for pc in row))
        dv = max(1, max(pc.shape[1] - 1 for row in grid for pc in row))
        if len({pc.shape[2:] for row in grid for pc in row}) != 1:
            raise ValueError("the patches must all have the same dimension")
        stack = np.stack([np.stack([pc if pc.shape[:2] == (du + 1, dv + 1) else
                                    bezier.elevate_patch(pc, du - pc.shape[0] + 1, dv - pc.shape[1] + 1)
                                    for pc in row]) for row in grid])
    nsu, nsv, du1, dv1 = stack.shape[:4]
    trail = stack.shape[4:]
    # v: pieces (nsv, dv + 1, nsu * (du + 1) * dim)
    vpieces = stack.reshape(nsu, nsv, du1, dv1, -1).transpose(1, 3, 0, 2, 4).reshape(nsv, dv1, -1)
    vline = _merge_line(list(vpieces), breakpoints_v, continuity_v, periodic[1], rtol)
    nv = vline.ctrl.shape[0]
    # u: pieces (nsu, du + 1, nv * dim)
    upieces = vline.ctrl.reshape(nv, nsu, du1, -1).transpose(1, 2, 0, 3).reshape(nsu, du1, -1)
    merged = _merge_line(list(upieces), breakpoints_u, continuity_u, periodic[0], rtol)
    ctrl = merged.ctrl.reshape((merged.ctrl.shape[0], nv) + trail)
    poles, weights = _split_homogeneous(ctrl, rational)
    return NurbsSurface((du1 - 1, dv1 - 1), merged.knots, merged.mults, vline.knots, vline.mults, poles, weights,
                        (merged.periodic, vline.periodic))


# --------------------------------------------------------------------------- degree elevation


def _line_elevate(line: _Line, r: int) -> _Line:
    """Spline degree elevation by r keeping the continuity at every knot (P&T 5.5, PBP 6.4).

    Bezier extraction, ``bezier.elevate`` of every piece, then the pieces rebuilt with every multiplicity
    (and the periodic seam's) increased by r.
    """
    p = line.degree
    if p + r > MAX_DEGREE:
        raise ValueError(f"elevating degree {p} by {r} gives {p + r}, above the maximum degree {MAX_DEGREE} "
                         f"(OCC's limit)")
    if r == 0:
        return _Line(p, line.knots.copy(), line.mults.copy(), line.periodic, line.ctrl.copy())
    clamped = line if line.periodic else _line_to_clamped(line)
    breaks, pieces = _line_bezier_pieces(clamped)
    elevated = np.stack([bezier.elevate(pc, r) for pc in pieces])
    return _line_from_pieces(breaks, elevated, clamped.mults + r, line.periodic)


def elevate_degree(spline: NurbsCurve | NurbsSurface, r: int = 1, rv: int | None = None) -> NurbsCurve | NurbsSurface:
    """Raise the degree by r keeping the geometry and the continuity at every knot (multiplicities + r).

    Curves: ``elevate_degree(curve, r)``.  Surfaces: ``elevate_degree(surface, ru, rv)`` (both given).
    Periodic splines stay periodic (as OCC's ``IncreaseDegree``).  A result above degree 25 raises
    ValueError naming the limit.
    """
    if isinstance(spline, NurbsSurface):
        if rv is None:
            raise ValueError("elevate_degree(surface, ru, rv) needs both elevations ru and rv")
        steps = {"u": _check_count(r, "ru"), "v": _check_count(rv, "rv")}
        for (d, rd), degree in zip(steps.items(), spline.degree):
            if degree + rd > MAX_DEGREE:
                raise ValueError(f"elevating the {d} degree {degree} by {rd} gives {degree + rd}, above the "
                                 f"maximum degree {MAX_DEGREE} (OCC's limit)")
        out = spline
        for d, rd in steps.items():
            if rd:
                out = _line_surface(out, _line_elevate(_surface_line(out, d), rd), d)
        return out
    if rv is not None:
        raise ValueError("a curve has one degree: call elevate_degree(curve, r)")
    return _line_curve(_line_elevate(_curve_line(spline), _check_count(r, "r")), spline.is_rational)


# --------------------------------------------------------------------------- reparametrisation, common knots


def _line_reparametrize(line: _Line, a: float, b: float) -> _Line:
    """Affine change of parameter: the knots map from [k0, k1] onto [a, b]; the poles are unchanged."""
    if not (np.isfinite(a) and np.isfinite(b) and a < b):
        raise ValueError(f"the new domain must be finite and increasing, got [{a}, {b}]")
    k0, k1 = line.knots[0], line.knots[-1]
    knots = a + (line.knots - k0) * ((b - a) / (k1 - k0))
    knots[0], knots[-1] = a, b
    if np.any(np.diff(knots) <= 0):
        raise ValueError(f"the domain [{a}, {b}] is too short to keep the knots {line.knots.tolist()} distinct")
    return _Line(line.degree, knots, line.mults.copy(), line.periodic, line.ctrl.copy())


def reparametrize(spline: NurbsCurve | NurbsSurface, a: Any, b: Any) -> NurbsCurve | NurbsSurface:
    """Affine reparametrisation onto a new domain; the poles and the geometry are unchanged.

    ``reparametrize(curve, a, b)``: the knots map affinely from the curve's domain onto [a, b], a < b,
    so ``new(a + (u - u0) (b - a)/(u1 - u0)) = old(u)``.  ``reparametrize(surface, (a, b), (c, d))``
    does the same per direction (None keeps a direction).
    """
    if isinstance(spline, NurbsSurface):
        out = spline
        for d, interval in (("u", a), ("v", b)):
            if interval is not None:
                lo, hi = (_check_parameter(x, "domain end") for x in interval)
                out = _line_surface(out, _line_reparametrize(_surface_line(out, d), lo, hi), d)
        return out
    lo, hi = _check_parameter(a, "a"), _check_parameter(b, "b")
    return _line_curve(_line_reparametrize(_curve_line(spline), lo, hi), spline.is_rational)


def _snap_knots(lines: list[_Line], tol: float) -> list[_Line]:
    """Make knots of different lines closer than tol identical (the value of the first line having it)."""
    values = sorted({(float(x), i) for i, ln in enumerate(lines) for x in ln.knots})
    # representative of a cluster: its value in the earliest line that has one
    clusters: list[list[tuple[float, int]]] = []
    for x, i in values:
        if clusters and x - clusters[-1][0][0] <= tol:
            clusters[-1].append((x, i))
        else:
            clusters.append([(x, i)])
    rep_of = {}
    for cl in clusters:
        rep = min(cl, key=lambda xi: xi[1])[0]
        for x, _ in cl:
            rep_of[x] = rep
    out = []
    for ln in lines:
        knots = np.array([rep_of[float(x)] for x in ln.knots])
        if np.any(np.diff(knots) <= 0):
            raise ValueError(f"knots {ln.knots.tolist()} are closer than the snapping tolerance {tol:g}")
        out.append(_Line(ln.degree, knots, ln.mults, ln.periodic, ln.ctrl))
    return out


def _common_lines(lines: list[_Line], domain: tuple[float, float] | None) -> list[_Line]:
    """Elevate to the highest degree, map onto one domain, then insert the union of the knots."""
    if not lines:
        raise ValueError("common_degree_and_knots needs at least one spline")
    periodic = all(ln.periodic for ln in lines)
    if not periodic:
        lines = [_line_to_clamped(ln) for ln in lines]
    lo, hi = (float(lines[0].knots[0]), float(lines[0].knots[-1])) if domain is None else map(float, domain)
    lines = [ln if (ln.knots[0] == lo and ln.knots[-1] == hi) else _line_reparametrize(ln, lo, hi) for ln in lines]
    p = max(ln.degree for ln in lines)
    lines = [_line_elevate(ln, p - ln.degree) for ln in lines]
    lines = _snap_knots(lines, KNOT_SNAP_RTOL * (hi - lo))
    need: dict[float, int] = {}
    for ln in lines:
        for x, m in zip(ln.knots, ln.mults):
            need[float(x)] = max(need.get(float(x), 0), int(m))
    if periodic:
        need.pop(hi)  # the end of the period is the seam knot lo: inserting lo raises both ends
    out = []
    for ln in lines:
        have = {float(x): int(m) for x, m in zip(ln.knots, ln.mults)}
        for x in sorted(need):
            if need[x] > have.get(x, 0):
                ln = _line_insert(ln, x, need[x] - have.get(x, 0))
        out.append(ln)
    return out


def common_degree_and_knots(curves: Sequence[NurbsCurve],
                            domain: tuple[float, float] | None = None) -> list[NurbsCurve]:
    """Curves with one degree and one knot vector (knots and multiplicities), the geometry unchanged.

    Steps: every curve is reparametrised affinely onto ``domain`` (default: the first curve's domain) if its
    own domain differs; every curve is elevated to the highest degree (``elevate_degree``); knots of
    different curves closer than ``KNOT_SNAP_RTOL`` x the domain length are made equal; then every curve
    gets the union of the knots, each with the largest multiplicity any curve has there (``insert_knot``).
    If all curves are periodic the results are periodic; otherwise periodic ones are clamped first.
    Rational and polynomial curves may be mixed (each keeps its kind).
    """
    curves = list(curves)
    lines = _common_lines([_curve_line(c) for c in curves], domain)
    return [_line_curve(ln, c.is_rational) for ln, c in zip(lines, curves)]


def common_degree_and_knots_surfaces(surfaces: Sequence[NurbsSurface], directions: str = "uv",
                                     domain_u: tuple[float, float] | None = None,
                                     domain_v: tuple[float, float] | None = None) -> list[NurbsSurface]:
    """Surfaces with common degree and knots in the given directions ('u', 'v' or 'uv'), as
    ``common_degree_and_knots`` does for curves (per direction)."""
    if not directions or any(d not in "uv" for d in directions):
        raise ValueError(f"directions must be 'u', 'v' or 'uv', got {directions!r}")
    out = list(surfaces)
    for d in dict.fromkeys(directions):
        lines = _common_lines([_surface_line(s, d) for s in out], domain_u if d == "u" else domain_v)
        out = [_line_surface(s, ln, d) for s, ln in zip(out, lines)]
    return out
