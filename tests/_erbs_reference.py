"""Independent references for the ERBS tests, written from the JOBS.md text and the book, not from
kernel/erbs.py.

* B-functions in mpmath: the ERB as S * integral_0^w phi by mpmath quadrature (B^(k) = S phi^(k-1) by
  mpmath differentiation of the closed-form phi), the Beta function from its Bernstein form.
* Bezier curves/patches by the Bernstein sum in mpmath.
* ``mp_erbs_curve`` / ``mp_erbs_surface``: the JOBS.md blending formula
  c(t) = L(omega_L(t)) (1 - B(w)) + R(omega_R(t)) B(w), scalar and in mpmath, with the knot conventions
  (open: curve i centred at t(i+1) on [t(i), t(i+2)]; closed: curve i centred at t(i) on [t(i-1), t(i+1)],
  knots extended periodically, curve n = curve 0).
"""

from __future__ import annotations

from functools import lru_cache
from math import comb

import mpmath as mp

mp.mp.dps = 30


class MpERB:
    """The ERB with parameters (gamma, mu, alpha, beta) in mpmath."""

    def __init__(self, gamma=1.0, mu=0.5, alpha=1.0, beta=1.0):
        self.g, self.mu, self.a, self.b = (mp.mpf(gamma), mp.mpf(mu), mp.mpf(alpha), mp.mpf(beta))
        self.S = 1 / mp.quad(self.phi, [0, self.mu, 1])

    def phi(self, s):
        s = mp.mpf(s)
        if s <= 0 or s >= 1:
            return mp.mpf(0)
        return mp.exp(-self.g * abs(s - self.mu) ** (self.a + self.b) / (s ** self.a * (1 - s) ** self.b))

    @lru_cache(maxsize=None)
    def _value(self, w):
        w = mp.mpf(w)
        if w <= 0:
            return mp.mpf(0)
        if w >= 1:
            return mp.mpf(1)
        pts = [0, w] if w <= self.mu else [0, self.mu, w]
        return self.S * mp.quad(self.phi, pts)

    def __call__(self, w, k=0):
        if k == 0:
            return self._value(mp.mpf(w))
        w = mp.mpf(w)
        if w <= 0 or w >= 1:
            return mp.mpf(0)
        if k == 1:
            return self.S * self.phi(w)
        return self.S * mp.diff(self.phi, w, k - 1)


class MpBeta:
    """Beta B-function of order S: Bernstein coefficients (0^(S+1), 1^(S+1)) in degree 2S + 1."""

    def __init__(self, order):
        self.S = int(order)

    def poly(self, w):
        n = 2 * self.S + 1
        return sum(comb(n, j) * w ** j * (1 - w) ** (n - j) for j in range(self.S + 1, n + 1))

    def __call__(self, w, k=0):
        w = mp.mpf(w)
        if k == 0:
            return self.poly(w)
        return mp.diff(self.poly, w, k)


def mp_bezier(poles, weights, s):
    """Point of a (rational) Bezier curve, poles a list of coordinate lists."""
    n = len(poles) - 1
    s = mp.mpf(s)
    dim = len(poles[0])
    num = [mp.mpf(0)] * dim
    den = mp.mpf(0)
    for i, p in enumerate(poles):
        b = comb(n, i) * s ** i * (1 - s) ** (n - i)
        w = mp.mpf(1) if weights is None else mp.mpf(weights[i])
        den += w * b
        for c in range(dim):
            num[c] += w * b * mp.mpf(p[c])
    return [x / den for x in num]


def mp_bezier_patch(poles, weights, u, v):
    m, n = len(poles) - 1, len(poles[0]) - 1
    u, v = mp.mpf(u), mp.mpf(v)
    dim = len(poles[0][0])
    num = [mp.mpf(0)] * dim
    den = mp.mpf(0)
    for i in range(m + 1):
        for j in range(n + 1):
            b = comb(m, i) * u ** i * (1 - u) ** (m - i) * comb(n, j) * v ** j * (1 - v) ** (n - j)
            w = mp.mpf(1) if weights is None else mp.mpf(weights[i][j])
            den += w * b
            for c in range(dim):
                num[c] += w * b * mp.mpf(poles[i][j][c])
    return [x / den for x in num]


def _extended(knots, closed):
    """Return (centre, lo, hi, curve_index) for each 'slot' and the list of intervals (a, b, slotL, slotR)."""
    t = [mp.mpf(x) for x in knots]
    if closed:
        n = len(t) - 1
        T = t[n] - t[0]
        ext = {i: t[i] for i in range(n + 1)}
        ext[-1] = t[n - 1] - T
        ext[n + 1] = t[1] + T
        slots = [(ext[i], ext[i - 1], ext[i + 1], i % n) for i in range(n + 1)]
        intervals = [(t[k], t[k + 1], k, k + 1) for k in range(n)]
    else:
        n = len(t) - 2
        slots = [(t[i + 1], t[i], t[i + 2], i) for i in range(n)]
        intervals = [(t[k], t[k + 1], k - 1, k) for k in range(1, n) if t[k + 1] > t[k]]
    return slots, intervals


def mp_erbs_curve(knots, closed, local, B, t):
    """c(t) by the JOBS.md formula.  ``local[i] = (fn, s0, s1)``: fn(s) -> list of mpf, domain [s0, s1]."""
    slots, intervals = _extended(knots, closed)
    t = mp.mpf(t)
    if closed:
        t0, tn = mp.mpf(knots[0]), mp.mpf(knots[-1])
        T = tn - t0
        while t < t0:
            t += T
        while t >= tn:
            t -= T
    for a, b, sl, sr in intervals:
        if a <= t <= b:
            break
    w = (t - a) / (b - a)
    out = []
    vals = []
    for s in (sl, sr):
        _, lo, hi, idx = slots[s]
        fn, s0, s1 = local[idx]
        om = mp.mpf(s0) + (t - lo) * (mp.mpf(s1) - mp.mpf(s0)) / (hi - lo)
        vals.append(fn(om))
    bw = B(w)
    for c in range(len(vals[0])):
        out.append(vals[0][c] * (1 - bw) + vals[1][c] * bw)
    return out


def mp_erbs_surface(knots_u, closed_u, knots_v, closed_v, local, Bu, Bv, u, v):
    """S(u, v) by the tensor-product formula; ``local[i][j] = fn(su, sv)`` over [0, 1]^2."""
    su_, iu_ = _extended(knots_u, closed_u)
    sv_, iv_ = _extended(knots_v, closed_v)
    u, v = mp.mpf(u), mp.mpf(v)
    for au, bu, lu, ru in iu_:
        if au <= u <= bu:
            break
    for av, bv, lv, rv in iv_:
        if av <= v <= bv:
            break
    wu, wv = (u - au) / (bu - au), (v - av) / (bv - av)
    BU, BV = Bu(wu), Bv(wv)
    total = None
    for s, fu in ((lu, 1 - BU), (ru, BU)):
        _, lo, hi, i = su_[s]
        x = (u - lo) / (hi - lo)
        for r, fv in ((lv, 1 - BV), (rv, BV)):
            _, lo2, hi2, j = sv_[r]
            y = (v - lo2) / (hi2 - lo2)
            p = local[i][j](x, y)
            term = [c * fu * fv for c in p]
            total = term if total is None else [a + b for a, b in zip(total, term)]
    return total


class StandInBeta:
    """A numpy Beta B-function of order S (exact polynomial), used only when kernel.bfunctions is absent."""

    def __init__(self, order):
        import numpy as np
        self.order = int(order)
        n = 2 * self.order + 1
        coef = np.zeros(n + 1)
        for j in range(self.order + 1, n + 1):
            # C(n, j) t^j (1 - t)^(n - j) in the monomial basis
            for k in range(n - j + 1):
                coef[j + k] += comb(n, j) * comb(n - j, k) * (-1) ** k
        self.poly = np.polynomial.Polynomial(coef)
        self.max_order = 1 << 20

    def derivatives(self, t, order):
        import numpy as np
        t = np.asarray(t, dtype=float)
        return np.array([self.poly.deriv(k)(t) if k else self.poly(t) for k in range(order + 1)])

    def __call__(self, t, nu=0):
        return self.derivatives(t, nu)[nu]

    def to_json(self):
        return {"kind": "beta", "order": self.order}


class StandInERB:
    """The ERB in numpy (Gauss-Legendre quadrature of phi; B^(k) = S phi f_k with f_2 = g', f_3 = g'' + g'^2,
    g = log phi), used only while kernel.bfunctions.ERBFunction is not yet implemented."""

    def __init__(self, gamma=1.0, mu=0.5, alpha=1.0, beta=1.0):
        import numpy as np
        self.p = (float(gamma), float(mu), float(alpha), float(beta))
        self._x, self._w = np.polynomial.legendre.leggauss(80)
        self.S = 1.0 / (self._int(np.array(0.0), np.array(mu)) + self._int(np.array(mu), np.array(1.0)))
        self.max_order = 3

    def _phi(self, s):
        import numpy as np
        g, mu, a, b = self.p
        with np.errstate(divide="ignore", over="ignore", invalid="ignore", under="ignore"):
            out = np.exp(-g * np.abs(s - mu) ** (a + b) / (s ** a * (1 - s) ** b))
        return np.where((s > 0) & (s < 1), out, 0.0)

    def _int(self, lo, hi):
        import numpy as np
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        x = lo[..., None] + 0.5 * (hi - lo)[..., None] * (self._x + 1)
        return 0.5 * (hi - lo) * np.sum(self._w * self._phi(x), axis=-1)

    def derivatives(self, t, order):
        import numpy as np
        g, mu, a, b = self.p
        t = np.asarray(t, dtype=float)
        left = self.S * (self._int(0.0 * t, np.minimum(t, mu)))
        right = 1 - self.S * (self._int(np.maximum(t, mu), np.ones_like(t)))
        val = np.where(t <= mu, left, right)
        out = [np.clip(val, 0, 1)]
        ph = self.S * self._phi(t)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            q = a + b
            h = g * np.abs(t - mu) ** q / (t ** a * (1 - t) ** b)
            l1 = q / (t - mu) - a / t + b / (1 - t)
            l1p = -q / (t - mu) ** 2 + a / t ** 2 + b / (1 - t) ** 2
            g1 = -h * l1
            g2 = -h * (l1 ** 2 + l1p)
            fs = [None, 1.0, g1, g2 + g1 ** 2]
            for k in range(1, order + 1):
                out.append(np.where(ph > 0, fs[k] * ph, 0.0) + 0.0 * t)
        return np.array(out)

    def __call__(self, t, nu=0):
        return self.derivatives(t, nu)[nu]

    def to_json(self):
        g, mu, a, b = self.p
        return {"kind": "erb", "gamma": g, "mu": mu, "alpha": a, "beta": b}


def erb(**params):
    """The real kernel.bfunctions.ERBFunction if it evaluates, else the stand-in above."""
    import numpy as np
    from kernel.bfunctions import ERBFunction
    b = ERBFunction(**params)
    try:
        b.derivatives(np.array([0.3]), 3)
        return b
    except NotImplementedError:
        return StandInERB(**params)
