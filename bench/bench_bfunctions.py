"""ERB evaluation throughput: value + 2 derivatives per second on one core (not a timed test).

Compares the tabulated evaluator of kernel.bfunctions.ERBFunction against
(a) scipy.integrate.quad per point (B) plus closed forms (B', B''),
(b) the closed-form derivative path alone (B' and B'' = S phi f_2, no table), and
(c) a degree-7 polynomial evaluated with numpy (np.polynomial.polynomial.polyval, Horner) on the same array.
Run: .venv/bin/python bench/bench_bfunctions.py
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np
from scipy.integrate import quad

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the checkout
from kernel.bfunctions import ERBFunction  # noqa: E402


def best(f, repeat=5):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main(n: int = 10**6) -> None:
    E = ERBFunction()
    E(0.3)  # build the table
    t = np.random.default_rng(0).uniform(0.0, 1.0, n)
    t_tab = best(lambda: E.derivatives(t, 2))

    S = E.scale
    phi = lambda s: np.exp(-((s - 0.5) ** 2) / (s * (1.0 - s))) if 0.0 < s < 1.0 else 0.0  # noqa: E731
    nq = 2000
    tq = t[:nq]

    def quad_path():
        for x in tq:
            quad(phi, 0.0, x, epsabs=1e-16, epsrel=1e-13)[0]
        E._f(tq, 2)

    t_quad = best(quad_path, 1) * n / nq

    def closed():
        ph = E._phi(t)
        f = E._f(t, 2)
        return S * ph, S * ph * f[1]

    t_closed = best(closed)
    c = np.arange(1.0, 9.0)
    t_poly = best(lambda: np.polynomial.polynomial.polyval(t, c))

    print(f"{'method':44s} {'points/s':>12s} {'ratio to table':>15s}")
    rows = [("tabulated evaluator (B, B', B'')", t_tab), ("scipy quad per point + closed forms", t_quad),
            ("closed-form derivative path (B', B'' only)", t_closed), ("degree-7 polynomial, numpy polyval", t_poly)]
    for name, tt in rows:
        print(f"{name:44s} {n / tt:12.3e} {tt / t_tab:15.3g}")
    print(f"\ntable vs quad per point: {t_quad / t_tab:.0f}x faster (target >= 1000x)")
    print(f"table / degree-7 polynomial time: {t_tab / t_poly:.2f} (target <= 3)")


if __name__ == "__main__":
    main()
