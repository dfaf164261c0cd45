"""`python -m sim.scenarios <name>`: the commissioning procedures on the simulated mount.

Every scenario prints a human-readable report (the host tool's, with the simulator's
truth beside the measurement) and with --json the same figures as JSON.
"""

from __future__ import annotations

import sys

from host.tools.__main__ import cli
from sim.scenarios import backlash, calibrate_tracking, drift_scan, pec, pointing_points, stare, whole_stack

COMMANDS = {
    "calibrate-tracking": calibrate_tracking,
    "backlash": backlash,
    "pec": pec,
    "pointing-points": pointing_points,
    "stare": stare,
    "drift-scan": drift_scan,
    "whole-stack": whole_stack,
}


def main(argv=None) -> int:
    return cli("python -m sim.scenarios", __doc__, COMMANDS, argv)


if __name__ == "__main__":
    sys.exit(main())
