"""ERBS -> NURBS conversion (issue 4, items 1 and 3): exact paths, continuity, output form, bad input.

References are independent of the conversion: the ERBS is evaluated by its own evaluator
(``ErbsCurve.evaluate``: B-function values and local-curve evaluation, no Bernstein products) and for a
few points by the mpmath JOBS.md formula (``tests/_erbs_reference.py``); the NURBS is evaluated by OCC
through OCP.  Test points are random, so the converter (which samples on a uniform grid per span) never
saw them.
"""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

from freecad_blendspline.backends import get_backend
from kernel import bezier
from kernel.bfunctions import BetaFunction, BFunction, ERBFunction, RationalBFunction
from kernel.bspline import bezier_pieces
from kernel.erbs import (ArcLocalCurve, BezierLocalCurve, BezierLocalPatch, ErbsCurve, ErbsSurface,
                         NurbsLocalCurve)
from kernel.erbs_to_nurbs import DEFAULT_MAX_DEGREE, SAMPLES_PER_SPAN, erbs_to_nurbs
from kernel.errors import BadInputError, ToleranceUnreachableError, UnsupportedError
from kernel.nurbs import MAX_DEGREE, NurbsCurve, NurbsSurface

from ._erbs_reference import MpBeta, mp_bezier, mp_erbs_curve

OCP = get_backend("ocp")

BFUNCS = [BetaFunction(0), BetaFunction(1), BetaFunction(2), BetaFunction(3),
          RationalBFunction(0), RationalBFunction(1), RationalBFunction(2)]


def _knots(rng, n, closed):
    """Uneven knots in the JOBS.md convention (open: n + 2 values with doubled ends; closed: n + 1)."""
    k = np.concatenate([[rng.uniform(-1, 1)], rng.uniform(0.3, 2.5, n)]).cumsum()
    return k if closed else np.concatenate([[k[0]], k[:n], [k[n - 1]]])


def _curve(rng, bf, n=5, closed=False, dim=3, rational=False, degrees=None):
    degrees = degrees if degrees is not None else rng.integers(1, 6, n)
    lcs = [BezierLocalCurve(rng.normal(size=(int(d) + 1, dim)) * 3.0,
                            rng.uniform(0.4, 2.5, int(d) + 1) if rational else None) for d in degrees]
    return ErbsCurve(_knots(rng, n, closed), lcs, bf, closed)


def _surface(rng, bf, n=(4, 4), closed=(False, False), deg=None, rational=False, spread=None):
    """Random local patches; with ``spread`` (and ``deg``) they are one random patch plus noise of that
    size, as for an ERBS that approximates a smooth surface (neighbouring patches nearly agree)."""
    rows = []
    base = None if spread is None else rng.normal(size=(deg[0] + 1, deg[1] + 1, 3)) * 2.0
    for _ in range(n[0]):
        row = []
        for _ in range(n[1]):
            du, dv = deg if deg is not None else rng.integers(1, 4, 2)
            poles = (rng.normal(size=(du + 1, dv + 1, 3)) * 2.0 if base is None
                     else base + spread * rng.normal(size=base.shape))
            row.append(BezierLocalPatch(poles,
                                        rng.uniform(0.5, 2.0, (du + 1, dv + 1)) if rational else None))
        rows.append(row)
    return ErbsSurface(_knots(rng, n[0], closed[0]), _knots(rng, n[1], closed[1]), rows, bf,
                       closed[0], closed[1])


def _occ_curve_points(nurbs: NurbsCurve, t):
    """OCC's values; 2-D curves are embedded in z = 0 (OCC curves are 3-D)."""
    c = nurbs
    if c.dim == 2:
        c = NurbsCurve(c.degree, c.knots, c.mults, np.c_[c.poles, np.zeros(c.n_poles)], c.weights, c.periodic)
    native = OCP.curve_to_native(c)
    out = np.array([OCP.curve_derivatives(native, float(x))[0] for x in t])
    return out[:, :nurbs.dim]


def _random_params(rng, domain, n):
    a, b = domain
    return rng.uniform(a, b, n)


def _scale(poles):
    return max(1.0, float(np.max(np.abs(poles))))


def _seed(*key) -> int:
    return zlib.crc32(repr(key).encode())


def _occ_rtol(degree) -> float:
    """OCC evaluates a span from a cached power-basis (Taylor) form, which loses digits as the degree
    grows: measured up to ~4e-12 relative at degrees 12..18 against the kernel's de Boor evaluation,
    which agrees with the ERBS to ~1e-15 there (checked separately with EXACT_RTOL below)."""
    return 1e-12 if max(np.atleast_1d(degree)) <= 11 else 2e-11


EXACT_RTOL = 1e-13


# --------------------------------------------------------------------------- exact curves


CURVE_CASES = [(bf, closed, dim, rational) for bf in BFUNCS for closed in (False, True)
               for dim, rational in ((3, False), (2, False), (3, True))]


@pytest.mark.parametrize("bf, closed, dim, rational", CURVE_CASES,
                         ids=[f"{bf!r}-{'closed' if c else 'open'}-{d}d{'-rat' if r else ''}"
                              for bf, c, d, r in CURVE_CASES])
def test_exact_curve_equals_erbs_by_occ(bf, closed, dim, rational):
    rng = np.random.default_rng(_seed(bf, closed, dim, rational))
    erbs = _curve(rng, bf, n=5, closed=closed, dim=dim, rational=rational)
    nurbs, cert = erbs_to_nurbs(erbs, 1e-9, max_degree=25)
    assert cert.exact and cert.bound == 0.0 and cert.measured <= 1e-9
    assert cert.samples >= 50 * (5 if closed else 4)
    assert isinstance(nurbs, NurbsCurve)
    # the ERBS's own parametrisation
    assert nurbs.domain == pytest.approx(erbs.domain, abs=1e-15)
    assert nurbs.periodic == closed
    # the rational B-function of order 0 is B(w) = w / (w + 1 - w) = w: a polynomial result
    assert nurbs.is_rational == (rational or (isinstance(bf, RationalBFunction) and bf.order > 0))
    if nurbs.weights is not None:
        assert np.all(nurbs.weights > 0)
    t = _random_params(rng, erbs.domain, 60)
    ref = erbs.evaluate(t)
    assert np.max(np.abs(nurbs.evaluate(t) - ref)) <= EXACT_RTOL * _scale(ref)
    got = _occ_curve_points(nurbs, t)
    assert np.max(np.abs(got - ref)) <= _occ_rtol(nurbs.degree) * _scale(ref)


def test_exact_degree_and_multiplicity_beta():
    """Beta order S, local degree d -> degree d + 2S + 1, interior multiplicity degree - S (C^S)."""
    rng = np.random.default_rng(1)
    for S in range(4):
        for d in range(1, 6):
            erbs = _curve(rng, BetaFunction(S), n=4, degrees=[d] * 4)
            nurbs, _ = erbs_to_nurbs(erbs, max_degree=25)
            p = d + 2 * S + 1
            assert nurbs.degree == p
            assert nurbs.weights is None
            np.testing.assert_array_equal(nurbs.mults, [p + 1, p - S, p - S, p + 1])
            np.testing.assert_allclose(nurbs.knots, erbs.knots[1:-1], rtol=0, atol=1e-15)
            assert nurbs.n_poles == 3 * (p - S) + S + 1


def test_exact_degree_rational_bfunction():
    """Rational B-function of order s: degree max(d + s + 1, 2s + 1) (D elevated for positive weights)."""
    rng = np.random.default_rng(2)
    for s in range(3):
        for d in (1, 3, 5):
            nurbs, _ = erbs_to_nurbs(_curve(rng, RationalBFunction(s), n=4, degrees=[d] * 4), max_degree=25)
            assert nurbs.degree == max(d + s + 1, 2 * s + 1)
            assert (nurbs.weights is None) == (s == 0) and (s == 0 or np.all(nurbs.weights > 0))


def test_exact_curve_against_mpmath_formula():
    """An independent reference: the JOBS.md blend in mpmath (30 digits) at random points."""
    rng = np.random.default_rng(3)
    erbs = _curve(rng, BetaFunction(2), n=4, degrees=[3, 2, 4, 1])
    nurbs, _ = erbs_to_nurbs(erbs)
    B = MpBeta(2)
    local = [((lambda s, p=lc.poles: mp_bezier(p.tolist(), None, s)), 0.0, 1.0) for lc in erbs.local_curves]
    t = _random_params(rng, erbs.domain, 12)
    ref = np.array([[float(x) for x in mp_erbs_curve(erbs.knots.tolist(), False, local, B, float(x))] for x in t])
    got = _occ_curve_points(nurbs, t)
    assert np.max(np.abs(got - ref)) <= 1e-13 * _scale(ref)


# --------------------------------------------------------------------------- continuity and Hermite data


def _piece_end_derivatives(nurbs: NurbsCurve, order: int):
    """Left/right derivative limits at every interior break, from the NURBS's Bezier pieces."""
    pieces = bezier_pieces(nurbs)
    out = []
    for (iv0, c0), (iv1, c1) in zip(pieces[:-1], pieces[1:]):
        h0, h1 = iv0[1] - iv0[0], iv1[1] - iv1[0]
        if nurbs.weights is None:
            d0 = bezier.bezier_derivatives(c0, 1.0, order)
            d1 = bezier.bezier_derivatives(c1, 0.0, order)
        else:
            d0 = bezier.rational_bezier_derivatives(c0, 1.0, order)
            d1 = bezier.rational_bezier_derivatives(c1, 0.0, order)
        f0 = np.array([h0 ** -j for j in range(order + 1)])[:, None]
        f1 = np.array([h1 ** -j for j in range(order + 1)])[:, None]
        out.append((iv0[1], d0.reshape(order + 1, -1) * f0, d1.reshape(order + 1, -1) * f1))
    return out


def _hermite(erbs: ErbsCurve, k: int, order: int) -> np.ndarray:
    """Derivatives at knot t(k+1) of the open ERBS's local curve k (centred there), by the chain rule."""
    t = erbs.knots
    lc = erbs.local_curves[k]
    scale = 1.0 / (t[k + 2] - t[k])
    d = lc.derivatives((t[k + 1] - t[k]) * scale, order)
    return np.array([d[j] * scale ** j for j in range(order + 1)])


@pytest.mark.parametrize("bf", BFUNCS, ids=repr)
@pytest.mark.parametrize("rational", [False, True])
def test_continuity_and_hermite_data_at_knots(bf, rational):
    rng = np.random.default_rng(10 + bf.order + 7 * rational)
    erbs = _curve(rng, bf, n=5, degrees=[3, 4, 2, 5, 3], rational=rational)
    nurbs, _ = erbs_to_nurbs(erbs, max_degree=25)
    S = bf.order
    joints = _piece_end_derivatives(nurbs, S + 1)
    assert [round(x, 12) for x, _, _ in joints] == [round(x, 12) for x in erbs.knots[2:-2]]
    for k, (x, left, right) in enumerate(joints):
        sc = np.abs(left).max(axis=1, initial=1.0)
        for j in range(S + 1):  # C^S: left and right limits agree
            assert np.max(np.abs(left[j] - right[j])) <= 1e-10 * max(1.0, sc[j]), (x, j)
        herm = _hermite(erbs, k + 1, S)  # Hermite data: the local curve centred at the knot
        for j in range(S + 1):
            assert np.max(np.abs(left[j] - herm[j])) <= 1e-10 * max(1.0, np.abs(herm[j]).max()), (x, j)
    # ... and OCC agrees with the kernel's derivatives at the knots (D3 at the knot itself)
    native = OCP.curve_to_native(nurbs)
    for k, (x, left, _) in enumerate(joints):
        occ = OCP.curve_derivatives(native, x)
        for j in range(min(S, 3) + 1):
            assert np.max(np.abs(occ[j] - left[j])) <= 1e-9 * max(1.0, np.abs(left[j]).max())


def test_beta_jump_starts_at_order_S_plus_1():
    """Digest section 5: C^S exactly, with a jump at order S + 1 (so the multiplicity is not too high)."""
    rng = np.random.default_rng(20)
    erbs = _curve(rng, BetaFunction(2), n=4, degrees=[2, 2, 2, 2])
    nurbs, _ = erbs_to_nurbs(erbs)
    jumps = [np.abs(l[3] - r[3]).max() for _, l, r in _piece_end_derivatives(nurbs, 3)]
    assert max(jumps) > 1e-3


# --------------------------------------------------------------------------- closed curves


@pytest.mark.parametrize("bf", [BetaFunction(1), BetaFunction(3), RationalBFunction(1)], ids=repr)
@pytest.mark.parametrize("rational", [False, True])
def test_closed_curve_periodic_across_the_seam(bf, rational):
    rng = np.random.default_rng(30 + bf.order + 5 * rational)
    erbs = _curve(rng, bf, n=4, closed=True, rational=rational, degrees=[3, 2, 3, 4])
    nurbs, cert = erbs_to_nurbs(erbs, max_degree=25)
    assert nurbs.periodic and "periodic" in cert.method
    t0, tn = erbs.domain
    native = OCP.curve_to_native(nurbs)
    assert native.IsPeriodic()
    S = bf.order
    # C^S across the seam: the last Bezier piece's end against the first piece's start (kernel)
    pieces = bezier_pieces(nurbs)
    (iv0, c0), (iv1, c1) = pieces[-1], pieces[0]
    assert iv0[1] == pytest.approx(tn) and iv1[0] == pytest.approx(t0)
    der = bezier.rational_bezier_derivatives if nurbs.weights is not None else bezier.bezier_derivatives
    left = der(c0, 1.0, S).reshape(S + 1, -1) / (iv0[1] - iv0[0]) ** np.arange(S + 1)[:, None]
    right = der(c1, 0.0, S).reshape(S + 1, -1) / (iv1[1] - iv1[0]) ** np.arange(S + 1)[:, None]
    for j in range(S + 1):
        assert np.max(np.abs(left[j] - right[j])) <= 1e-10 * max(1.0, np.abs(left[j]).max()), j
    # OCC at t0 (derivatives) and at tn (the same point: OCC wraps the period)
    a = OCP.curve_derivatives(native, t0)
    for j in range(min(S, 3) + 1):
        assert np.max(np.abs(a[j] - right[j])) <= 1e-10 * max(1.0, np.abs(a[j]).max())
    b = OCP.curve_derivatives(native, tn)
    assert np.max(np.abs(a[0] - b[0])) <= _occ_rtol(nurbs.degree) * _scale(a[0])
    # equal to the ERBS just before and just after the seam, and beyond the period (OCC wraps)
    eps = 1e-7 * (tn - t0)
    for x in (t0 + eps, tn - eps, t0 + 0.3 * (tn - t0)):
        ref = erbs.evaluate(x)
        tol = _occ_rtol(nurbs.degree) * _scale(ref)
        assert np.max(np.abs(OCP.curve_derivatives(native, x)[0] - ref)) <= tol
        assert np.max(np.abs(OCP.curve_derivatives(native, x + (tn - t0))[0] - ref)) <= 10 * tol
    # Hermite data at the seam: the local curve 0 (centred at t0)
    lc = erbs.local_curves[0]
    k = erbs.knots
    support = (k[-2] - (tn - t0), k[1])
    scale = 1.0 / (support[1] - support[0])
    d = lc.derivatives((t0 - support[0]) * scale, S)
    for j in range(S + 1):
        assert np.max(np.abs(right[j] - d[j] * scale ** j)) <= 1e-10 * max(1.0, np.abs(right[j]).max())


def test_closed_curve_clamped_seam():
    rng = np.random.default_rng(40)
    erbs = _curve(rng, BetaFunction(2), n=5, closed=True, degrees=[3] * 5)
    nurbs, cert = erbs_to_nurbs(erbs, seam="clamped")
    assert not nurbs.periodic and "clamped" in cert.method
    p = nurbs.degree
    assert nurbs.mults[0] == p + 1 and nurbs.mults[-1] == p + 1
    assert nurbs.domain == pytest.approx(erbs.domain)
    t = _random_params(rng, erbs.domain, 40)
    ref = erbs.evaluate(t)
    assert np.max(np.abs(_occ_curve_points(nurbs, t) - ref)) <= 1e-12 * _scale(ref)
    # the two ends meet with C^S (the ERBS is smooth there), though the knot vector is clamped
    a, b = nurbs.derivatives(np.array(erbs.domain), 2)[:, 0], nurbs.derivatives(np.array(erbs.domain), 2)[:, 1]
    assert np.max(np.abs(a - b)) <= 1e-9 * _scale(a)


# --------------------------------------------------------------------------- surfaces


SURF_CASES = [(BetaFunction(0), (False, False)), (BetaFunction(1), (True, False)),
              (BetaFunction(2), (False, True)), (BetaFunction(3), (True, True)),
              (RationalBFunction(0), (False, False)), (RationalBFunction(1), (True, False)),
              (RationalBFunction(2), (True, True))]


@pytest.mark.parametrize("bf, closed", SURF_CASES, ids=[f"{b!r}-{c}" for b, c in SURF_CASES])
def test_exact_surface_equals_erbs_by_occ(bf, closed):
    rng = np.random.default_rng(50 + bf.order + 3 * closed[0] + 5 * closed[1])
    erbs = _surface(rng, bf, n=(4, 3), closed=closed)
    surf, cert = erbs_to_nurbs(erbs, 1e-9, max_degree=25)
    assert isinstance(surf, NurbsSurface) and cert.exact and cert.bound == 0.0
    assert surf.periodic == closed
    (ua, ub), (va, vb) = erbs.domain
    assert surf.domain[0] == pytest.approx((ua, ub)) and surf.domain[1] == pytest.approx((va, vb))
    if surf.weights is not None:
        assert np.all(surf.weights > 0)
    u, v = rng.uniform(ua, ub, 80), rng.uniform(va, vb, 80)
    ref = erbs.evaluate(u, v)
    assert np.max(np.abs(surf.evaluate(u, v) - ref)) <= EXACT_RTOL * _scale(ref)
    got = OCP.evaluate_surface(OCP.surface_to_native(surf), u, v)
    assert np.max(np.abs(got - ref)) <= _occ_rtol(surf.degree) * _scale(ref)


def test_surface_4x4_beta2_bicubic_poles_and_continuity():
    rng = np.random.default_rng(60)
    erbs = _surface(rng, BetaFunction(2), n=(4, 4), deg=(3, 3))
    surf, cert = erbs_to_nurbs(erbs)
    assert surf.degree == (8, 8) and surf.shape == (21, 21)
    np.testing.assert_array_equal(surf.mults_u, [9, 6, 6, 9])
    assert cert.samples >= (50 * 3) ** 2
    # C^2 across the interior u knots: one-sided derivatives from the ERBS's own evaluator
    native = OCP.surface_to_native(surf)
    for x in erbs.knots_u[2:-2]:
        for y in rng.uniform(*erbs.domain[1], 3):
            dl = erbs.derivatives(x, y, 2, side_u="left")
            dr = erbs.derivatives(x, y, 2, side_u="right")
            np.testing.assert_allclose(dl, dr, atol=1e-9 * _scale(dl))
            occ = OCP.surface_derivatives(native, x, y)  # S, Su, Sv, Suu, Svv, Suv
            want = (dl[0, 0], dl[1, 0], dl[0, 1], dl[2, 0], dl[0, 2], dl[1, 1])
            for a, b in zip(occ, want):
                assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, np.abs(b).max())


def test_surface_face_valid_and_step_round_trip(tmp_path):
    rng = np.random.default_rng(70)
    for bf, closed in ((BetaFunction(2), (False, False)), (RationalBFunction(1), (True, False))):
        erbs = _surface(rng, bf, n=(4, 4), closed=closed, deg=(3, 3))
        surf, _ = erbs_to_nurbs(erbs)
        face = OCP.face_from_surface(surf)
        assert OCP.is_valid(face)
        path = tmp_path / f"erbs_{bf.order}_{closed[0]}.step"
        OCP.write_step(face, str(path))
        faces = OCP.faces(OCP.read_step(str(path)))
        assert len(faces) == 1
        back = OCP.face_info(faces[0])["nurbs"]
        assert back is not None and back.degree == surf.degree
        (ua, ub), (va, vb) = erbs.domain
        u, v = rng.uniform(ua, ub, 30), rng.uniform(va, vb, 30)
        ref = erbs.evaluate(u, v)
        got = OCP.evaluate_surface(OCP.surface_to_native(back), u, v)
        assert np.max(np.abs(got - ref)) <= 1e-10 * _scale(ref)


def test_closed_surface_periodic_across_seam():
    rng = np.random.default_rng(80)
    erbs = _surface(rng, BetaFunction(1), n=(4, 3), closed=(True, False), deg=(2, 3))
    surf, _ = erbs_to_nurbs(erbs)
    native = OCP.surface_to_native(surf)
    assert native.IsUPeriodic() and not native.IsVPeriodic()
    (ua, ub), (va, vb) = erbs.domain
    for y in rng.uniform(va, vb, 5):
        a = OCP.surface_derivatives(native, ua, y)
        b = OCP.surface_derivatives(native, ub, y)
        for x, z in zip(a[:3] + a[4:], b[:3] + b[4:]):  # S, Su, Sv, Svv, Suv (C^1 in u: not Suu)
            assert np.max(np.abs(x - z)) <= 1e-10 * max(1.0, np.abs(x).max())
        assert np.max(np.abs(a[0] - erbs.evaluate(ua, y))) <= 1e-12 * _scale(a[0])


def test_rational_local_patches():
    """Rational local patches: exact where the homogeneous cells meet (one cell column in each direction:
    a 2 x 2 ERBS), otherwise certified through polynomial stand-ins (kernel/local_polynomial.py)."""
    rng = np.random.default_rng(90)
    erbs = _surface(rng, BetaFunction(1), n=(2, 2), deg=(2, 2), rational=True)
    surf, cert = erbs_to_nurbs(erbs, max_degree=25)
    assert surf.weights is not None and np.all(surf.weights > 0) and cert.exact
    (ua, ub), (va, vb) = erbs.domain
    u, v = rng.uniform(ua, ub, 40), rng.uniform(va, vb, 40)
    ref = erbs.evaluate(u, v)
    got = OCP.evaluate_surface(OCP.surface_to_native(surf), u, v)
    assert np.max(np.abs(got - ref)) <= _occ_rtol(surf.degree) * _scale(ref)
    # 4 x 3 patches with independent random weights: the cells' denominators differ along the knot lines
    big = _surface(rng, BetaFunction(1), n=(4, 3), deg=(2, 2), rational=True)
    surf, cert = erbs_to_nurbs(big, 1e-4, max_degree=25)
    assert not cert.exact and "stand-ins" in cert.method and cert.bound <= 1e-4
    _assert_within_bound(big, surf, cert, rng)


def _assert_within_bound(erbs, surf, cert, rng, n=400):
    """OCC's evaluation of the result against the ERBS's own evaluator at random points: within the proven
    bound (plus OCC's evaluation rounding), and the certificate's measured value is no larger than it."""
    (ua, ub), (va, vb) = erbs.domain
    u, v = rng.uniform(ua, ub, n), rng.uniform(va, vb, n)
    ref = erbs.evaluate(u, v)
    got = OCP.evaluate_surface(OCP.surface_to_native(surf), u, v)
    dev = float(np.max(np.linalg.norm(got - ref, axis=-1)))
    assert dev <= cert.bound + _occ_rtol(surf.degree) * _scale(ref)
    assert cert.measured <= cert.bound
    return dev


def _torus_patch_erbs(bfunction):
    """An ERBS whose local patches are exact rational NURBS of one torus over each slot's support (each
    its own rational parametrisation, several spans where an arc exceeds the quadric's arc limit)."""
    from kernel.erbs import NurbsLocalPatch
    from kernel.quadrics import Torus

    torus = Torus((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 5.0, 2.0)
    ku, kv = np.array([0.0, 0.0, 0.8, 1.6, 2.4, 2.4]), np.array([0.0, 0.0, 1.0, 2.0, 2.0])
    probe = ErbsSurface(ku, kv, [[BezierLocalPatch(np.zeros((2, 2, 3)))] * 3] * 4, bfunction)
    rows = [[NurbsLocalPatch(torus.to_nurbs(probe._lu.support(i), probe._lv.support(j))) for j in range(3)]
            for i in range(4)]
    return ErbsSurface(ku, kv, rows, bfunction), torus


def test_nurbs_local_patches_are_certified():
    erbs, torus = _torus_patch_erbs(BetaFunction(1))
    assert any(p.surface.weights is not None for row in erbs.local_patches for p in row)
    surf, cert = erbs_to_nurbs(erbs, 1e-6, max_degree=25)
    assert not cert.exact and cert.bound <= 1e-6 and "stand-in bound" in cert.method
    dev = _assert_within_bound(erbs, surf, cert, np.random.default_rng(91))
    assert dev > 0.0
    # the stand-ins are of the ERBS, not of the torus: the ERBS of differently parametrised torus patches
    # leaves the torus by far more than the tolerance, and so does the result
    (ua, ub), (va, vb) = erbs.domain
    u, v = np.meshgrid(np.linspace(ua, ub, 40), np.linspace(va, vb, 30), indexing="ij")
    off = np.abs(torus.signed_distance(erbs.evaluate(u, v).reshape(-1, 3)))
    assert off.max() > 1e-4


def test_nurbs_local_patches_unreachable_tolerance_reports_best_bound():
    erbs, _ = _torus_patch_erbs(BetaFunction(1))
    with pytest.raises(ToleranceUnreachableError, match="stand-ins") as info:
        erbs_to_nurbs(erbs, 1e-12)   # default max_degree 11
    assert info.value.limit is not None and info.value.limit > 1e-12


def test_rational_patch_bound_holds_and_is_tight():
    """The convex-hull bound of kernel.local_polynomial against dense sampling of N / w - P (the patch's own
    rational evaluator): never below it, and within a small factor of it."""
    from kernel.local_polynomial import fit_polynomial_patch, rational_patch_bound

    rng = np.random.default_rng(92)
    for _ in range(5):
        poles = rng.normal(size=(3, 4, 3))
        weights = rng.uniform(0.6, 1.6, (3, 4))
        patch = BezierLocalPatch(poles, weights)
        for deg in (3, 6):
            poly = fit_polynomial_patch(patch.evaluate, deg, deg)
            bound = rational_patch_bound(bezier.to_homogeneous(poles, weights), poly)
            u, v = np.meshgrid(np.linspace(0, 1, 161), np.linspace(0, 1, 161), indexing="ij")
            sampled = float(np.max(np.linalg.norm(patch.evaluate(u, v) - BezierLocalPatch(poly).evaluate(u, v),
                                                  axis=-1)))
            assert sampled <= bound
            assert bound <= 20.0 * sampled + 1e-12


# --------------------------------------------------------------------------- bad input and limits


def test_bad_tolerance():
    erbs = _curve(np.random.default_rng(100), BetaFunction(1), n=3)
    for tol in (0.0, -1e-6, float("nan"), float("inf"), "x", None, True):
        with pytest.raises(BadInputError, match="tolerance"):
            erbs_to_nurbs(erbs, tol)
    assert issubclass(BadInputError, ValueError)


def test_unreachable_tolerance_reports_best_bound():
    erbs = _curve(np.random.default_rng(101), BetaFunction(1), n=4, degrees=[3] * 4)
    with pytest.raises(ToleranceUnreachableError, match="not met") as info:
        erbs_to_nurbs(erbs, 1e-300)
    assert info.value.limit is not None and 0 < info.value.limit < 1e-12
    assert isinstance(info.value, ValueError)


def test_degree_above_limits():
    rng = np.random.default_rng(102)
    erbs = _curve(rng, BetaFunction(3), n=3, degrees=[5, 5, 5])  # needs 5 + 7 = 12
    assert DEFAULT_MAX_DEGREE == 11
    with pytest.raises(BadInputError, match=r"degree 12 .*max_degree 11"):
        erbs_to_nurbs(erbs)
    nurbs, _ = erbs_to_nurbs(erbs, max_degree=12)
    assert nurbs.degree == 12
    with pytest.raises(BadInputError, match=r"max_degree .*25"):
        erbs_to_nurbs(erbs, max_degree=26)
    for bad in (0, 2.5, "9", True):
        with pytest.raises(BadInputError, match="max_degree"):
            erbs_to_nurbs(erbs, max_degree=bad)
    high = _curve(rng, BetaFunction(10), n=3, degrees=[5, 5, 5])  # 5 + 21 = 26 > 25
    with pytest.raises(BadInputError, match=r"degree 26 .*max_degree 25"):
        erbs_to_nurbs(high, max_degree=MAX_DEGREE)
    surf = _surface(rng, BetaFunction(3), n=(3, 3), deg=(5, 1))
    with pytest.raises(BadInputError, match=r"degree 12"):
        erbs_to_nurbs(surf)


def test_bad_seam_and_type():
    erbs = _curve(np.random.default_rng(103), BetaFunction(1), n=3)
    with pytest.raises(BadInputError, match="seam"):
        erbs_to_nurbs(erbs, seam="open")
    with pytest.raises(BadInputError, match="ErbsCurve or ErbsSurface"):
        erbs_to_nurbs("not an erbs")


def test_unsupported_inputs_are_named():
    rng = np.random.default_rng(104)

    class Smoothstep(BFunction):  # a B-function with neither an exact form nor a surrogate
        def _derivs(self, t, order):
            return [t * t * (3 - 2 * t), 6 * t * (1 - t), 6 - 12 * t, np.full_like(t, -12.0)][:order + 1]

        def to_json(self):
            return {"kind": "smoothstep"}

    erbs = _curve(rng, Smoothstep(), n=3)
    with pytest.raises(UnsupportedError, match="not yet"):
        erbs_to_nurbs(erbs)
    # an arc local curve (trigonometric: not NURBS)
    lcs = [ArcLocalCurve(0.7, (0.0, 1.0))] + [BezierLocalCurve(rng.normal(size=(3, 3))) for _ in range(2)]
    with pytest.raises(UnsupportedError, match="ArcLocalCurve"):
        erbs_to_nurbs(ErbsCurve(_knots(rng, 3, False), lcs, BetaFunction(1)))


@pytest.mark.parametrize("bf", [BetaFunction(1), RationalBFunction(1), ERBFunction()], ids=repr)
@pytest.mark.parametrize("rational, closed", [(False, False), (True, False), (False, True), (True, True)])
def test_multi_span_nurbs_local_curves(bf, rational, closed):
    """NURBS local curves with several spans (a simple and a double interior knot) are split at their
    knots; the result keeps the local curve's continuity there and equals the ERBS (exact paths) or meets
    the certificate (ERB)."""
    rng = np.random.default_rng(_seed("multi", bf, rational, closed))
    nc = NurbsCurve(3, [0.0, 0.3, 0.7, 1.0], [4, 1, 2, 4], rng.normal(size=(7, 3)),
                    rng.uniform(0.5, 2, 7) if rational else None)
    lcs = [NurbsLocalCurve(nc)] + [BezierLocalCurve(rng.normal(size=(3, 3))) for _ in range(3)]
    erbs = ErbsCurve(_knots(rng, 4, closed), lcs, bf, closed)
    nurbs, cert = erbs_to_nurbs(erbs, 1e-6, max_degree=13 if rational else DEFAULT_MAX_DEGREE)
    assert "split at their knots" in cert.method and nurbs.periodic == closed
    t = _random_params(rng, erbs.domain, 40)
    if isinstance(bf, ERBFunction):
        ref = _quadrature_twin_curve(erbs).evaluate(t)
        assert cert.measured <= cert.bound <= 1e-6
        assert np.max(np.linalg.norm(_occ_curve_points(nurbs, t) - ref, axis=-1)) <= cert.bound
    else:
        ref = erbs.evaluate(t)
        assert cert.exact
        assert np.max(np.abs(nurbs.evaluate(t) - ref)) <= EXACT_RTOL * _scale(ref)
        assert np.max(np.abs(_occ_curve_points(nurbs, t) - ref)) <= _occ_rtol(nurbs.degree) * _scale(ref)


def test_single_segment_nurbs_local_curve_and_double_knot():
    rng = np.random.default_rng(105)
    one = NurbsCurve(3, [2.0, 5.0], [4, 4], rng.normal(size=(4, 3)), rng.uniform(0.5, 2, 4))
    lcs = [BezierLocalCurve(rng.normal(size=(3, 3))), NurbsLocalCurve(one), BezierLocalCurve(rng.normal(size=(4, 3)))]
    erbs = ErbsCurve([0.0, 0.0, 1.0, 2.5, 2.5], lcs, BetaFunction(1))
    nurbs, _ = erbs_to_nurbs(erbs, max_degree=25)
    t = _random_params(rng, erbs.domain, 30)
    ref = erbs.evaluate(t)
    assert np.max(np.abs(_occ_curve_points(nurbs, t) - ref)) <= 1e-12 * _scale(ref)
    # a double interior knot (a break) where the local curves meet: C^0 there, exact elsewhere
    p0 = rng.normal(size=(3, 3))
    p1 = rng.normal(size=(3, 3))
    p1[0] = p0[-1]
    lcs = [BezierLocalCurve(rng.normal(size=(3, 3))), BezierLocalCurve(p0), BezierLocalCurve(p1),
           BezierLocalCurve(rng.normal(size=(3, 3)))]
    erbs = ErbsCurve([0.0, 0.0, 1.0, 1.0, 2.0, 2.0], lcs, BetaFunction(1))
    nurbs, _ = erbs_to_nurbs(erbs)
    t = _random_params(rng, erbs.domain, 30)
    ref = erbs.evaluate(t)
    assert np.max(np.abs(_occ_curve_points(nurbs, t) - ref)) <= 1e-12 * _scale(ref)


def test_samples_per_span_constant():
    assert SAMPLES_PER_SPAN >= 50


# --------------------------------------------------------------------------- ERB: certified approximation


def _quadrature_twin_curve(erbs: ErbsCurve) -> ErbsCurve:
    """The same ERBS with the ERB evaluated by the kernel's quadrature reference path."""
    bf = ERBFunction(*erbs.bfunction.params, method="quadrature")
    return ErbsCurve(erbs.knots, erbs.local_curves, bf, erbs.closed)


def _quadrature_twin_surface(erbs: ErbsSurface) -> ErbsSurface:
    bf = ERBFunction(*erbs.bfunction.params, method="quadrature")
    return ErbsSurface(erbs.knots_u, erbs.knots_v, erbs.local_patches, bf, erbs.closed_u, erbs.closed_v)


ERB_TOLS = [1e-3, 1e-5, 1e-7, 1e-9, 1e-10]
ERB_CURVE_CASES = [(tol, closed, rational, params) for tol in ERB_TOLS for closed, rational, params in
                   ((False, False, ()), (True, False, (2.0, 0.4, 1.5, 1.0)), (False, True, ()))]


@pytest.mark.parametrize("tol, closed, rational, params", ERB_CURVE_CASES,
                         ids=[f"{t:g}-{'closed' if c else 'open'}{'-rat' if r else ''}{'-nondefault' if p else ''}"
                              for t, c, r, p in ERB_CURVE_CASES])
def test_erb_curve_measured_le_bound_le_tolerance(tol, closed, rational, params):
    rng = np.random.default_rng(_seed("erb-curve", tol, closed, rational, params))
    n = 4
    degrees = rng.integers(1, 3 if rational else 6, n)
    erbs = _curve(rng, ERBFunction(*params), n=n, closed=closed, rational=rational, degrees=degrees)
    max_degree = 13 if rational else DEFAULT_MAX_DEGREE
    if tol == 1e-10 and not rational:
        max_degree = 13  # quintic local curves: 1e-10 needs a degree-7 surrogate (the default 11 leaves 6)
    nurbs, cert = erbs_to_nurbs(erbs, tol, max_degree=max_degree)
    assert not cert.exact and "approximate" in cert.method and "surrogate" in cert.method
    assert cert.measured <= cert.bound <= tol
    assert nurbs.degree <= max_degree and nurbs.periodic == closed
    assert nurbs.domain == pytest.approx(erbs.domain, abs=1e-15)
    # the test's own measurement: OCC for the NURBS, the quadrature ERB for the ERBS, random points
    t = np.concatenate([_random_params(rng, erbs.domain, 40), erbs.knots[1:-1]])
    ref = _quadrature_twin_curve(erbs).evaluate(t)
    got = _occ_curve_points(nurbs, t)
    measured = float(np.max(np.linalg.norm(got - ref, axis=-1)))
    assert measured <= cert.bound + 1e-13 * _scale(ref)
    # the local curves are interpolated exactly at the knots (p(0) = 0, p(1) = 1)
    knots = erbs.knots[2:-2] if not closed else erbs.knots[:-1]
    assert np.max(np.abs(nurbs.evaluate(knots) - erbs.evaluate(knots))) <= 1e-12 * _scale(ref)


ERB_SURF_CASES = [(tol, closed) for closed in ((False, False), (True, False)) for tol in ERB_TOLS]


@pytest.mark.parametrize("tol, closed", ERB_SURF_CASES, ids=[f"{t:g}-{c}" for t, c in ERB_SURF_CASES])
def test_erb_surface_measured_le_bound_le_tolerance(tol, closed):
    rng = np.random.default_rng(_seed("erb-surface", tol, closed))
    erbs = _surface(rng, ERBFunction(), n=(2, 2), closed=closed, deg=(1, 1), spread=0.3)
    surf, cert = erbs_to_nurbs(erbs, tol)
    assert not cert.exact and cert.measured <= cert.bound <= tol
    assert surf.periodic == closed
    (ua, ub), (va, vb) = erbs.domain
    u, v = rng.uniform(ua, ub, 30), rng.uniform(va, vb, 30)
    ref = _quadrature_twin_surface(erbs).evaluate(u, v)
    got = OCP.evaluate_surface(OCP.surface_to_native(surf), u, v)
    assert float(np.max(np.linalg.norm(got - ref, axis=-1))) <= cert.bound + 1e-13 * _scale(ref)


@pytest.mark.parametrize("tol", [1e-3, 1e-6])
def test_erb_surface_with_rational_local_patches(tol):
    """3 x 3 rational biquadratic patches (weights 0.8..1.25, neighbours close, as for an ERBS that
    approximates a smooth rational surface) with the default ERB: the cells do not meet in homogeneous form,
    so the polynomial stand-ins and the surrogate share the tolerance; checked against the quadrature ERB."""
    rng = np.random.default_rng(_seed("erb-rational-surface", tol))
    base, wb = rng.normal(size=(3, 3, 3)) * 2.0, rng.uniform(0.8, 1.25, (3, 3))
    rows = [[BezierLocalPatch(base + 0.05 * rng.normal(size=base.shape), wb * rng.uniform(0.97, 1.03, (3, 3)))
             for _ in range(3)] for _ in range(3)]
    erbs = ErbsSurface(_knots(rng, 3, False), _knots(rng, 3, False), rows, ERBFunction())
    surf, cert = erbs_to_nurbs(erbs, tol, max_degree=25)
    assert not cert.exact and cert.measured <= cert.bound <= tol and "stand-in" in cert.method
    (ua, ub), (va, vb) = erbs.domain
    u, v = rng.uniform(ua, ub, 40), rng.uniform(va, vb, 40)
    ref = _quadrature_twin_surface(erbs).evaluate(u, v)
    got = OCP.evaluate_surface(OCP.surface_to_native(surf), u, v)
    assert float(np.max(np.linalg.norm(got - ref, axis=-1))) <= cert.bound + _occ_rtol(surf.degree) * _scale(ref)


def test_erb_curve_continuity_and_hermite_data():
    """The surrogate is flat to order S at 0 and 1: C^S and the Hermite data survive exactly."""
    rng = np.random.default_rng(200)
    erbs = _curve(rng, ERBFunction(), n=5, degrees=[3, 2, 3, 3, 2])
    nurbs, cert = erbs_to_nurbs(erbs, 1e-6)
    S = 2  # the surrogate's default flat order
    assert "flat order 2" in cert.method
    knots = [round(x, 12) for x in erbs.knots[2:-2]]
    found = 0
    for x, left, right in _piece_end_derivatives(nurbs, S):
        if round(x, 12) not in knots:
            continue
        k = knots.index(round(x, 12)) + 1
        herm = _hermite(erbs, k, S)
        for j in range(S + 1):
            tol = 1e-9 * max(1.0, np.abs(herm[j]).max())
            assert np.max(np.abs(left[j] - right[j])) <= tol and np.max(np.abs(left[j] - herm[j])) <= tol
        found += 1
    assert found == len(knots)


def test_erb_unreachable_tolerance_names_best_bound():
    erbs = _curve(np.random.default_rng(201), ERBFunction(), n=3, degrees=[3, 3, 3])
    with pytest.raises(ToleranceUnreachableError, match="best bound") as info:
        erbs_to_nurbs(erbs, 1e-9, max_degree=6)  # leaves degree 3 for the surrogate
    assert info.value.limit is not None and info.value.limit > 1e-9
    with pytest.raises(ToleranceUnreachableError, match="rounding margin"):
        erbs_to_nurbs(erbs, 1e-15)
    with pytest.raises(BadInputError, match=r"max_degree 3"):
        erbs_to_nurbs(erbs, 1e-3, max_degree=3)  # no room for a surrogate next to cubic local curves


def test_erb_surrogate_per_interval_follows_local_difference():
    """The bound scales with sup|R - L| per knot interval: where neighbouring local curves nearly agree
    a coarser surrogate suffices, so that interval gets fewer spans."""
    rng = np.random.default_rng(202)
    base = rng.normal(size=(4, 3))
    lcs = [BezierLocalCurve(base + 1e-4 * rng.normal(size=(4, 3))) for _ in range(3)]
    lcs.append(BezierLocalCurve(rng.normal(size=(4, 3)) * 3))
    erbs = ErbsCurve([0.0, 0.0, 1.0, 2.0, 3.0, 3.0], lcs, ERBFunction())
    nurbs, cert = erbs_to_nurbs(erbs, 1e-8)
    assert "surrogates per knot interval" in cert.method
    spans = np.diff(nurbs.knots)
    first = int(np.sum(nurbs.knots < 1.0 - 1e-12))  # spans in [0, 1] (local curves nearly equal)
    last = int(np.sum(nurbs.knots > 2.0 + 1e-12))  # spans in [2, 3]
    assert first < last and spans.size == nurbs.knots.size - 1
    t = _random_params(rng, erbs.domain, 30)
    ref = _quadrature_twin_curve(erbs).evaluate(t)
    assert cert.measured <= cert.bound <= 1e-8
    assert np.max(np.linalg.norm(_occ_curve_points(nurbs, t) - ref, axis=-1)) <= cert.bound


def test_measurement_grid_evaluators_match_pointwise_evaluation():
    """The converter measures on tensor grids, separably: the ERBS (four Bezier local patches per cell,
    B-functions on 1-D samples) against ErbsSurface.evaluate point by point, and the NURBS (sparse basis
    matrices) against OCC; rational patches and a closed direction included."""
    from kernel.erbs_to_nurbs import _erbs_on_grid, _nurbs_on_grid

    rng = np.random.default_rng(203)
    for rational, closed in ((False, (False, False)), (True, (True, False)), (False, (False, True))):
        erbs = _surface(rng, ERBFunction(), n=(3, 4), closed=closed, rational=rational)
        (ua, ub), (va, vb) = erbs.domain
        gu = np.concatenate([[ua, ub], rng.uniform(ua, ub, 17)])
        gv = np.concatenate([[va, vb], rng.uniform(va, vb, 13)])
        uu, vv = np.meshgrid(gu, gv, indexing="ij")
        ref = erbs.evaluate(uu, vv)
        got = _erbs_on_grid(erbs, gu, gv)
        assert np.abs(got - ref).max() <= 1e-13 * _scale(ref)
    surf, _ = erbs_to_nurbs(_surface(rng, RationalBFunction(1), n=(3, 3), closed=(True, False), deg=(2, 2)), 1e-6)
    assert surf.is_rational and surf.periodic == (True, False)
    (ua, ub), (va, vb) = surf.domain
    gu, gv = rng.uniform(ua, ub, 11), rng.uniform(va, vb, 7)
    uu, vv = np.meshgrid(gu, gv, indexing="ij")
    occ = OCP.evaluate_surface(OCP.surface_to_native(surf), uu.ravel(), vv.ravel()).reshape(uu.shape + (3,))
    assert np.abs(_nurbs_on_grid(surf, gu, gv) - occ).max() <= 1e-12 * _scale(occ)


def test_measured_deviation_matches_pointwise_evaluation():
    """The converter's measured deviation (``_grid_deviation``: ERBS and NURBS separably in blocks, the
    denser direction contracted last) equals the largest distance between ErbsSurface.evaluate (point by
    point) and OCC's evaluation of the NURBS on the same grid: patches of one bidegree (separable) and of
    mixed degrees (cell by cell), both orientations, unsorted samples, a closed direction each way and a
    rational NURBS (rational B-function); the separable grid evaluator against the pointwise one too."""
    from kernel.erbs_to_nurbs import _erbs_on_grid, _grid_deviation

    rng = np.random.default_rng(205)
    cases = [(ERBFunction(), dict(n=(3, 4), deg=(3, 2), spread=1e-2), 1e-6),
             (ERBFunction(), dict(n=(4, 3), closed=(True, False), deg=(2, 3), spread=1e-2), 1e-6),
             (RationalBFunction(1), dict(n=(3, 3), closed=(False, True), deg=(2, 2)), 1e-6),
             (ERBFunction(), dict(n=(3, 3)), 1e-3)]
    for bf, kw, tol in cases:
        erbs = _surface(rng, bf, **kw)
        surf, cert = erbs_to_nurbs(erbs, tol)
        native = OCP.surface_to_native(surf)
        (ua, ub), (va, vb) = erbs.domain
        for nu, nv in ((23, 7), (6, 19)):
            gu, gv = np.sort(rng.uniform(ua, ub, nu)), rng.uniform(va, vb, nv)
            uu, vv = np.meshgrid(gu, gv, indexing="ij")
            ref = erbs.evaluate(uu, vv)
            occ = OCP.evaluate_surface(native, uu.ravel(), vv.ravel()).reshape(uu.shape + (3,))
            want = float(np.max(np.linalg.norm(ref - occ, axis=-1)))
            got, scale = _grid_deviation(erbs, surf, gu, gv, scale=True)
            assert abs(got - want) <= 1e-12 * _scale(ref), (bf, kw, got, want)
            assert abs(scale - np.max(np.abs(ref))) <= 1e-13 * _scale(ref)
            assert np.abs(_erbs_on_grid(erbs, gu, gv) - ref).max() <= 1e-13 * _scale(ref)
        assert cert.bound <= tol and (cert.exact or cert.measured <= cert.bound)


def test_erb_surface_surrogates_per_row_follow_local_difference():
    """Surfaces choose a surrogate per u interval and per v interval (a tensor B-spline shares its knots
    along whole knot lines): rows of cells whose neighbouring local patches nearly agree get a coarser
    surrogate, hence fewer spans; measured <= bound <= tolerance against OCC and the quadrature ERB."""
    rng = np.random.default_rng(204)
    flat = np.full((4, 4, 3), 0.7)
    rows = []
    for i in range(5):  # u intervals 0, 1 see nearly equal (nearly constant) patches, 2, 3 differing ones
        rows.append([BezierLocalPatch(flat + 1e-5 * rng.normal(size=flat.shape) if i < 3 else
                                      rng.normal(size=flat.shape)) for _ in range(3)])
    knots_u = [0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 4.0]
    knots_v = [0.0, 0.0, 1.0, 2.0, 2.0]
    erbs = ErbsSurface(knots_u, knots_v, rows, ERBFunction())
    tol = 1e-7
    surf, cert = erbs_to_nurbs(erbs, tol)
    assert "surrogates per u interval and per v interval" in cert.method
    spans_u = np.diff(surf.knots_u)
    first = int(np.sum(surf.knots_u < 1.0 - 1e-12))  # spans in [0, 1]
    last = int(np.sum(surf.knots_u > 3.0 + 1e-12))  # spans in [3, 4]
    assert first < last and spans_u.size == surf.knots_u.size - 1
    assert not cert.exact and cert.measured <= cert.bound <= tol
    u, v = rng.uniform(0.0, 4.0, 40), rng.uniform(0.0, 2.0, 40)
    ref = _quadrature_twin_surface(erbs).evaluate(u, v)
    got = OCP.evaluate_surface(OCP.surface_to_native(surf), u, v)
    assert float(np.max(np.linalg.norm(got - ref, axis=-1))) <= cert.bound + 1e-13 * _scale(ref)


def test_pole_budget_reports_best_bound_within_it():
    rng = np.random.default_rng(105)
    erbs = _surface(rng, BetaFunction(1), n=(4, 4), deg=(3, 3), spread=0.05)
    surf, cert = erbs_to_nurbs(erbs, 1e-6)
    poles = int(np.prod(surf.shape))
    assert erbs_to_nurbs(erbs, 1e-6, max_poles=poles)[0].shape == surf.shape   # the budget met exactly
    with pytest.raises(ToleranceUnreachableError, match=f"needs {poles} poles, max_poles is {poles - 1}"):
        erbs_to_nurbs(erbs, 1e-6, max_poles=poles - 1)   # exact Beta path: no looser conversion has fewer
    erb = _surface(rng, ERBFunction(), n=(3, 3), deg=(2, 2), spread=0.05)
    fine, _ = erbs_to_nurbs(erb, 1e-7)
    coarse, _ = erbs_to_nurbs(erb, 1e-4)
    budget = int(np.prod(coarse.shape))
    assert budget < int(np.prod(fine.shape))
    with pytest.raises(ToleranceUnreachableError, match="best proven bound found within the budget") as info:
        erbs_to_nurbs(erb, 1e-7, max_poles=budget)
    # the reported bound is a real conversion's: within the budget and no better than the 1e-7 request
    assert 1e-7 < info.value.limit <= 1e-4
    for bad in (0, 1, 2.5, True, "10"):
        with pytest.raises(BadInputError, match="max_poles"):
            erbs_to_nurbs(erb, 1e-6, max_poles=bad)
