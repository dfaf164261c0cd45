"""`python -m host.observatory --plant plant.json [--epics PREFIX]`: one host for many boards.

Polls every board of the plant (docs/scale.md: buses, unit ids, board names), all buses at
once, and — with --epics — publishes their state and commands as EPICS Channel Access PVs
(caproto's server; list them with --list-pvs).  Prints a line per bus every --report seconds:
boards online, polls, bus utilisation, and any board that is offline with the reason.
EPICS uses its usual environment (EPICS_CA_SERVER_PORT, EPICS_CAS_INTF_ADDR_LIST, ...); the
server listens on 127.0.0.1 unless --lan: a CA client that reaches it can move the telescopes.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading

from host.observatory.host import ObservatoryHost
from host.observatory.plant import load_plant
from host.wiring import WallClock


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m host.observatory", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--plant", required=True, help="the plant file (JSON: buses, their ports and boards)")
    ap.add_argument("--period", type=float, default=0.2,
                    help="status poll period per bus, s (default 0.2: each board 5 times a second)")
    ap.add_argument("--timeout", type=float, default=0.15, help="answer timeout per transaction, s (default 0.15)")
    ap.add_argument("--epics", metavar="PREFIX", help="serve the EPICS face with this PV prefix (e.g. OBS:)")
    ap.add_argument("--lan", action="store_true", help="EPICS on every interface (default 127.0.0.1 only)")
    ap.add_argument("--list-pvs", action="store_true", help="print the EPICS PV names and exit")
    ap.add_argument("--report", type=float, default=10.0, help="seconds between status lines (0: none)")
    from host.access import AccessPolicy, add_access_arguments
    add_access_arguments(ap)
    args = ap.parse_args(argv)
    if not 0.01 <= args.period <= 60 or not 0.01 <= args.timeout <= 10:
        ap.error("--period 0.01..60 s, --timeout 0.01..10 s")
    try:
        plant = load_plant(args.plant)
    except (OSError, ValueError) as e:
        print(f"cannot load the plant: {e}", file=sys.stderr)
        return 2
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    logging.getLogger("pymodbus").setLevel(logging.CRITICAL)   # a silent board is reported once, by us
    host = ObservatoryHost(plant, args.period, args.timeout, clock=WallClock())
    faces = []
    if args.epics or args.list_pvs:
        from host.observatory.epics import EpicsFace
        try:
            access = AccessPolicy.from_args(args, WallClock())
        except ValueError as e:
            ap.error(str(e))
        face = EpicsFace(host, args.epics or "OBS:", interfaces=["0.0.0.0"] if args.lan else ["127.0.0.1"],
                         access=access)
        print(access.describe(args.lan), flush=True)
        if args.list_pvs:
            face.build()
            print("\n".join(sorted(face.pvdb)))
            return 0
        faces.append(face.run)
    host.start(faces)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *a: stop.set())
    signal.signal(signal.SIGTERM, lambda *a: stop.set())
    while not stop.wait(args.report or 3600):
        if args.report:
            for n, r in host.report()["buses"].items():
                on = sum(b["online"] for b in r["boards"].values())
                bad = "; ".join(f"{k}: {b['error']}" for k, b in r["boards"].items() if not b["online"])
                print(f"bus {n} ({r['where']}): {'up' if r['up'] else 'DOWN ' + r['error']}, {on}/{len(r['boards'])} "
                      f"boards online, {r['cycles']} cycles, {100 * r['utilisation']:.0f}% busy"
                      + (f"; offline: {bad}" if bad else ""), flush=True)
    clean = host.stop()
    if not clean:
        print("the bus loop did not stop within 5 s; exiting anyway", file=sys.stderr, flush=True)
    # a library's worker thread left blocked on a port (seen once in CI: SIGTERM, then no exit) must not
    # keep a stopped service alive: everything is flushed, so leave without waiting for it
    sys.stdout.flush()
    sys.stderr.flush()
    logging.shutdown()
    os._exit(0 if clean else 1)


if __name__ == "__main__":
    os.environ.setdefault("EPICS_CAS_INTF_ADDR_LIST", "127.0.0.1")
    sys.exit(main())
