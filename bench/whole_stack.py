"""Simulated seconds per wall second for the whole stack in virtual time: the firmware on simulated
drives, the in-process line, the bridge's poller and a 2 s guider (sim/scenarios/whole_stack.py).

    .venv/bin/python bench/whole_stack.py [--seconds 1800]

Prints the speed with a prompt host and with one that stalls up to 300 ms before every request,
and the run's digest (the same figures every run).
"""

from __future__ import annotations

import argparse
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "firmware"), ROOT]

from sim.scenarios.whole_stack import simulate  # noqa: E402  (after the sys.path set-up above)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=1800.0, help="virtual seconds of guided tracking (default 1800)")
    a = ap.parse_args(argv)
    print(f"{'host':<22} {'virtual s':>9} {'wall s':>7} {'x real time':>11}  digest")
    for delay in (0.0, 300.0):
        r = simulate(a.seconds, seed=1, host_delay_ms=delay)
        name = "prompt" if not delay else f"stalling <= {delay:.0f} ms"
        print(f"{name:<22} {r['seconds_simulated']:>9.0f} {r['wall_s']:>7.1f} {r['sim_per_wall']:>11.0f}  "
              f"{r['digest'][:16]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
