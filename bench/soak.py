"""Soak and load: the virtual board, the bridge, N Alpaca client processes polling,
a PHD2-style guider and an LX200 client, for many simulated hours.  Prints figures
(requests, errors, each client's achieved poll rate, the object counter's error against
the exact integral, peak RSS and the traced Python heap over the run); asserts nothing.

    .venv/bin/python bench/soak.py --hours 12 --speed 8 --clients 20

The clients poll at --poll-hz of wall-clock time; at --speed S that is S times fewer
requests per simulated second than at the telescope.  On a 2-core machine the board
simulation, the bridge and 20 client processes share the CPU: a client rate below
--poll-hz then measures the machine, not the bridge (see the printed rates).
"""

import argparse
import os
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "firmware"))

from sim import soak  # noqa: E402  (after the sys.path set-up above)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hours", type=float, default=12.0, help="simulated hours (default 12)")
    ap.add_argument("--speed", type=float, default=8.0,
                    help="simulated seconds per wall second (default 8: about the most one process sustains "
                         "with 20 clients on 2 cores, where board, bridge and clients share the CPU)")
    ap.add_argument("--clients", type=int, default=20, help="Alpaca client processes (default 20)")
    ap.add_argument("--poll-hz", type=float, default=10.0, help="each client's poll rate, Hz of wall time")
    args = ap.parse_args()

    def progress(sim_s, target_s, r):
        print(f"  {sim_s / 3600:5.2f} of {target_s / 3600:.2f} simulated h: RSS {r.rss_mb[-1][1]:.0f} MB, "
              f"Python heap {r.py_heap_mb[-1][1]:.2f} MB, {r.guide_pulses} guide pulses, "
              f"{r.lx200_requests} LX200 reads, errors so far {len(r.alpaca_errors) + len(r.guide_errors)}",
              flush=True)

    with tempfile.TemporaryDirectory() as tmp:
        r = soak.run(args.hours, args.speed, clients=args.clients, poll_hz=args.poll_hz,
                     tmp_state=os.path.join(tmp, "b.json"), progress=progress)
    print(f"soak: {r.sim_s / 3600:.2f} simulated h in {r.wall_s / 60:.1f} min at speed {args.speed:g}")
    print(f"  Alpaca: {r.alpaca_requests} requests from {args.clients} clients, each "
          f"{min(r.client_hz):.2f}..{max(r.client_hz):.2f} Hz (asked {args.poll_hz:g}), errors {len(r.alpaca_errors)}")
    for e in r.alpaca_errors[:5]:
        print("    ", e)
    print(f"  guiding: {r.guide_pulses} pulses, errors {len(r.guide_errors)}; LX200: {r.lx200_requests} reads, "
          f"errors {len(r.lx200_errors)}")
    print(f"  RA object counter vs the exact integral: {r.obj_counter_error} pulses; X_d at the end "
          f"{r.xd_end}; board {r.board_mode}")
    print("  bridge peak RSS (MB) by simulated hour: " + ", ".join(f"{h:.1f} h {mb:.0f}" for h, mb in r.rss_mb))
    print(f"  board process peak RSS: {r.board_rss_mb:.0f} MB")
    print("  traced Python heap (MB):         " + ", ".join(f"{h:.1f} h {mb:.2f}" for h, mb in r.py_heap_mb))


if __name__ == "__main__":
    main()
