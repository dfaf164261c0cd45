"""`python -m host.tools <command>`: commissioning and analysis tools (seed 000 §3, §5).

Every command explains its units in --help, prints a human-readable report,
and with --json prints the same figures as JSON for scripts.
"""

from __future__ import annotations

import argparse
import json
import sys

from host.tools import (axis_errors, backlash, calibrate_tracking, drift_scan, ephemeris, fast_nodes, guide, guidelog,
                        kx, pad_plane, pec, pointing_errors, pointing_model, rates, sizing, solve)

COMMANDS = {
    "sizing": sizing,
    "rates": rates,
    "kx": kx,
    "pointing-errors": pointing_errors,
    "pointing-model": pointing_model,
    "axis-errors": axis_errors,
    "pad-plane": pad_plane,
    "ephemeris": ephemeris,
    "drift-scan": drift_scan,
    "guidelog": guidelog,
    "guide": guide,
    "solve": solve,
    "calibrate-tracking": calibrate_tracking,
    "pec": pec,
    "backlash": backlash,
    "fast-nodes": fast_nodes,
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m host.tools", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, metavar="command")
    for name, mod in COMMANDS.items():
        p = sub.add_parser(name, help=mod.__doc__.splitlines()[0], description=mod.__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.add_arguments(p)
        p.add_argument("--json", action="store_true", help="print the results as JSON")
    args = ap.parse_args(argv)
    mod = COMMANDS[args.command]
    try:
        result = mod.run(args)
    except (ValueError, OSError) as e:
        print(f"{args.command}: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(mod.report(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
