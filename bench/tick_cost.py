"""Benchmark: cost of one firmware control tick and the simulator's speed-up.

Prints figures, asserts nothing.  The MicroPython figure is measured by
bench/tick_cost_mpy.mjs (run by this script when node is available).
"""

import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from axis import codes as C  # noqa: E402  (after the sys.path set-up above)

from sim.board import Board  # noqa: E402  (puts firmware/ on sys.path)


def main() -> None:
    b = Board()
    b.calibrate()
    b.mount.set_tracking(True)
    b.run(2)
    n = 20000
    fw = 0.0
    for _ in range(n):
        b.clock.advance(b.tick_us)
        for p in b.parts.values():
            p.servo.step(b.tick_us / 1e6, p.engine.position())
        t0 = time.perf_counter()
        b.mount.tick(b.clock.ticks_us())
        fw += time.perf_counter() - t0
    fw /= n
    t0 = time.perf_counter()
    b.step(n)
    full = (time.perf_counter() - t0) / n
    print(f"CPython {sys.version.split()[0]}: firmware Mount.tick (2 axes, tracking) {fw * 1e6:.1f} us")
    print(f"simulator step (physics + tick) {full * 1e6:.1f} us -> {b.tick_us / 1e6 / full:.0f}x real time")
    assert b.ra.mode == C.MODE_TRACKING
    mjs = os.path.join(ROOT, "bench", "tick_cost_mpy.mjs")
    if os.path.exists(os.path.join(ROOT, "node_modules")):
        r = subprocess.run(["node", mjs], capture_output=True, text=True, cwd=ROOT)
        print(r.stdout.strip() or r.stderr.strip())
    else:
        print("MicroPython figure skipped: run `make venv` to install node_modules")


if __name__ == "__main__":
    main()
