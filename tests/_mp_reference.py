"""Independent high-precision references (mpmath, 40 digits) for B-spline evaluation.

Cox-de Boor recursion on the flat knot sequence, written from the definition and nothing else:
N_{i,0} = [t_i <= u < t_{i+1}], N_{i,p} = (u - t_i)/(t_{i+p} - t_i) N_{i,p-1} + (t_{i+p+1} - u)/(t_{i+p+1} - t_{i+1}) N_{i+1,p-1},
N'_{i,p} = p/(t_{i+p} - t_i) N_{i,p-1} - p/(t_{i+p+1} - t_{i+1}) N_{i+1,p-1}.
"""

from __future__ import annotations

from functools import lru_cache
from math import comb

import mpmath as mp

mp.mp.dps = 40


def basis(flat, p: int, u, order: int):
    """All basis derivatives [d][i] at u (right-continuous at knots), as mpf."""
    t = [mp.mpf(float(x)) for x in flat]
    u = mp.mpf(float(u))

    @lru_cache(None)
    def N(i: int, q: int, d: int):
        if d > q:
            return mp.mpf(0)
        if q == 0:
            return mp.mpf(1) if t[i] <= u < t[i + 1] else mp.mpf(0)
        a, b = t[i + q] - t[i], t[i + q + 1] - t[i + 1]
        r = mp.mpf(0)
        if d == 0:
            if a:
                r += (u - t[i]) / a * N(i, q - 1, 0)
            if b:
                r += (t[i + q + 1] - u) / b * N(i + 1, q - 1, 0)
        else:
            if a:
                r += q / a * N(i, q - 1, d - 1)
            if b:
                r -= q / b * N(i + 1, q - 1, d - 1)
        return r

    n = len(t) - p - 1
    return [[N(i, p, d) for i in range(n)] for d in range(order + 1)]


def curve_derivatives(flat, p: int, poles, weights, u, order: int):
    """[d][k]: d-th derivative of the (rational) curve with extended poles, as floats."""
    B = basis(flat, p, u, order)
    n = len(B[0])
    w = [mp.mpf(1)] * n if weights is None else [mp.mpf(float(x)) for x in weights]
    dim = len(poles[0])
    A = [[sum(B[d][i] * w[i] * mp.mpf(float(poles[i][k])) for i in range(n)) for k in range(dim)]
         for d in range(order + 1)]
    W = [sum(B[d][i] * w[i] for i in range(n)) for d in range(order + 1)]
    C = []
    for d in range(order + 1):
        v = [A[d][k] - sum(comb(d, i) * W[i] * C[d - i][k] for i in range(1, d + 1)) for k in range(dim)]
        C.append([x / W[0] for x in v])
    return [[float(x) for x in row] for row in C]
