"""`python -m host.tools <command>`: commissioning and analysis tools (seed 000 §3, §5).

Every command explains its units in --help, prints a human-readable report,
and with --json prints the same figures as JSON for scripts.
"""

from __future__ import annotations

import argparse
import json
import sys

from host.tools import (
    axis_errors,
    backlash,
    calibrate_tracking,
    drift_scan,
    ephemeris,
    fast_nodes,
    guide,
    guidelog,
    kx,
    pad_plane,
    pec,
    pointing_errors,
    pointing_model,
    rates,
    sizing,
    solve,
    stare,
    stare_plan,
)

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
    "stare-plan": stare_plan,
    "stare": stare,
    "guidelog": guidelog,
    "guide": guide,
    "solve": solve,
    "calibrate-tracking": calibrate_tracking,
    "pec": pec,
    "backlash": backlash,
    "fast-nodes": fast_nodes,
}


def cli(prog: str, doc: str, commands: dict, argv=None) -> int:
    """Subcommands from modules with add_arguments(p), run(args) -> dict and report(dict) -> str;
    a ValueError or OSError is the user's mistake: its message and exit status 2, no traceback."""
    ap = argparse.ArgumentParser(prog=prog, description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, metavar="command")
    for name, mod in commands.items():
        p = sub.add_parser(name, help=mod.__doc__.splitlines()[0], description=mod.__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.add_arguments(p)
        p.add_argument("--json", action="store_true", help="print the results as JSON")
    args = ap.parse_args(argv)
    mod = commands[args.command]
    try:
        result = mod.run(args)
    except (ValueError, OSError) as e:
        print(f"{args.command}: {e}", file=sys.stderr)
        return 2
    print(json.dumps(result, indent=2) if args.json else mod.report(result))
    return 0


def main(argv=None) -> int:
    return cli("python -m host.tools", __doc__, COMMANDS, argv)

if __name__ == "__main__":
    sys.exit(main())
