"""Benchmark: the exact (F, j, k) search of `host.tools rates` against a vectorised brute force.

Prints figures, asserts nothing.  Full seed 000 range: F 50..200 Hz, j, k 1..32765.
"""

import os
import sys
import time
from fractions import Fraction

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from host.tools import rates


def brute(w, fmin, fmax, jkmax):
    k = np.arange(1, jkmax + 1, dtype=np.float64)
    best = (np.inf, 0, 0, 0)
    for f in range(fmin, fmax + 1):
        j = np.clip(np.round(w * k / f), 1, jkmax)     # for each k the nearest j (the optimum's neighbour)
        err = np.abs(f * j / k - w)
        i = int(np.argmin(err))
        if err[i] < best[0]:
            best = (float(err[i]), f, int(j[i]), int(k[i]))
    return best


def main() -> None:
    w = rates.target_w(Fraction("0.004178"), 112000, Fraction(3380))
    t0 = time.perf_counter()
    ex = rates.search(w, 50, 200, 32765, 1)[0]
    t_ex = time.perf_counter() - t0
    t0 = time.perf_counter()
    br = brute(float(w), 50, 200, 32765)
    t_br = time.perf_counter() - t0
    print(f"exact search (continued fractions): {t_ex * 1000:.1f} ms -> F={ex['F']} j={ex['j']} k={ex['k']} "
          f"rel. error {ex['rel_error']:+.2e}")
    print(f"vectorised brute force (numpy, 151 x 32765 k's): {t_br * 1000:.1f} ms -> F={br[1]} j={br[2]} k={br[3]} "
          f"rel. error {br[0] / float(w):.2e}")
    print(f"speed-up {t_br / t_ex:.0f}x")


if __name__ == "__main__":
    main()
