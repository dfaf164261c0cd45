"""Benchmark: FAST-scale actuator plant (seed 001) driven from one host.  Prints figures.

The simulated actuator boards (firmware RTU slave + actuator bank + speed-level planner, each
line at the wire's 115200-baud pace: sim/actuator_bus.py) run in a separate process, so the
host's figures are the host's own: one asyncio pymodbus client per bus, one function-23
transaction per board per 1 s period (host/observatory/actuators.py).

Part 1, scale: N = 10, 100, 1000, 2300 boards, 100 a bus (ceil(N/100) buses), 20 paced periods:
host CPU per period, boards one host core sustains at 1 Hz, bus utilisation (time in
transactions per period), periods missed (a bus not through its boards in time), worst cycle.

Part 2, seed 001's start/stop statistics: the paper's 2-hour run (7197 periods of T = 1 s,
limit 0.7 mm) through the link, every period as fast as the wire allows (one bus a node):
Table 1's row (one level 1.6 mm/s) for 10 nodes (node 0 the paper's, at the vertex at t = 0,
the others across +-15 deg of the aperture), Table 3's two-level row and Table 4's overshoot
row for the paper's node; against the paper's and against the planner run directly.
"""

import json
import math
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from host.observatory.actuators import drive  # noqa: E402  (after the sys.path set-up above)

PER_BUS = 100


def plant(n: int, buses: int, levels=(1.6,), overshoot=False):
    cmd = [sys.executable, "-m", "sim.actuator_bus", "--boards", str(n), "--buses", str(buses),
           "--levels", ",".join(f"{v:g}" for v in levels)] + (["--overshoot"] if overshoot else [])
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, text=True)
    spec = json.loads(p.stdout.readline())
    return p, [(b["pty"], b["units"]) for b in spec["buses"]]


def scale() -> None:
    print("FAST-scale actuator plant, 1 s period, 115200 baud, one function-23 transaction per board per period")
    print(f"{'boards':>6} {'buses':>5} {'host CPU/period':>15} {'boards/core@1Hz':>15} {'bus busy':>8} "
          f"{'worst cycle':>11} {'missed':>6} {'errors':>6}")
    for n in (10, 100, 1000, 2300):
        k = math.ceil(n / PER_BUS)
        proc, buses = plant(n, k)
        try:
            periods = 20
            r = drive(buses, periods, 1.0, paced=True)
        finally:
            proc.terminate()
            proc.wait(10)
        cpu_per_period = r["host_cpu_s"] / periods
        busy = max(sum(run.cycles_s) / len(run.cycles_s) for run in r["runs"])
        print(f"{n:>6} {k:>5} {cpu_per_period * 1000:>12.0f} ms {n / cpu_per_period:>15.0f} {100 * busy:>7.0f}% "
              f"{r['worst_cycle_s'] * 1000:>8.0f} ms {r['late']:>6} {r['errors']:>6}", flush=True)


# (levels mm/s, overshoot, nodes, the paper's row: table, break_n, k0, k1, kn)
ROWS = [((1.6,), False, 10, ("Table 1, one level 1.6 mm/s", 1563, 5634, 0, 1563)),
        ((0.25, 0.7), False, 1, ("Table 3, levels 0.25 + 0.7 mm/s", 692, 3118, 3387, 692)),
        ((0.25, 0.7), True, 1, ("Table 4, levels 0.25 + 0.7 mm/s with overshoot", 598, 3146, 3453, 598))]


def tables() -> None:
    from planner.levels import LevelPlanner
    periods = 7197
    for levels, overshoot, nodes, paper in ROWS:
        proc, buses = plant(nodes, nodes, levels, overshoot)
        try:
            t0 = time.monotonic()
            r = drive(buses, periods, 1.0, paced=False)
            took = time.monotonic() - t0
        finally:
            proc.terminate()
            proc.wait(10)
        print(f"\nseed 001 {paper[0]}, T = 1 s, limit 0.7 mm, through the link ({periods} periods x {nodes} "
              f"node{'s' if nodes > 1 else ''} in {took:.0f} s): paper break_n {paper[1]}, k0 {paper[2]}, "
              f"k1 {paper[3]}, kn {paper[4]}")
        print(
            f"{'node':>4} {'w0 deg':>7} {'break_n':>7} {'k0':>5} {'k1':>5} {'kn':>5}  same as the planner run directly"
        )
        for j, n in enumerate(r["nodes"]):
            pl = LevelPlanner(tuple(int(round(v * 10000)) for v in levels), 7000, 1000, overshoot)
            pl.reset(n.q(1.0))
            for i in range(1, periods + 1):
                pl.step(n.q(float(i)), n.q(i + 1.0), n.q(i + 1.5))
            same = (pl.break_n, pl.k0, pl.k1, pl.kn) == (n.break_n, n.k0, n.k1, n.kn) and pl.p_q == n.p_q
            print(f"{j:>4} {n.w0_deg:>7.1f} {n.break_n:>7} {n.k0:>5} {n.k1:>5} {n.kn:>5}  {'yes' if same else 'NO'}",
                  flush=True)


if __name__ == "__main__":
    if "--no-scale" not in sys.argv:
        scale()
    if "--no-tables" not in sys.argv:
        tables()
