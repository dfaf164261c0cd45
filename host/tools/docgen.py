"""Generate docs/profile.md, docs/registers.md and docs/lx200.md from the code's own tables.

Sources of truth: firmware/profiles.py (profile fields), firmware/regmap.py
(the Modbus register map) and host/lx200/session.py (the LX200 command
table).  `python -m host.tools.docgen` rewrites all
files; `--check` exits 1 if either is stale.
"""

from __future__ import annotations

import argparse
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "firmware"))

import profiles as fw_profile  # noqa: E402  (firmware/profiles.py)
from axis.config import AxisConfig  # noqa: E402  (after the sys.path set-up above)

from host.tools.lx200doc import render_lx200  # noqa: E402  (after the sys.path set-up above)
from host.tools.regdoc import render_registers  # noqa: E402  (after the sys.path set-up above)

TARGET = os.path.join(ROOT, "docs", "profile.md")
REG_TARGET = os.path.join(ROOT, "docs", "registers.md")
LX200_TARGET = os.path.join(ROOT, "docs", "lx200.md")


def render() -> str:
    ra = AxisConfig(fw_profile.RA_DEFAULT, "ra")
    lines = [
        "# Mount profile",
        "",
        "Generated from `firmware/profiles.py` by `python -m host.tools.docgen`; a test fails when",
        "this file is stale. One profile per axis; a value outside its range is refused at start",
        "with the field's name and range.",
        "",
        "| field | RA default | Dec default | allowed | meaning |",
        "|---|---:|---:|---|---|",
    ]
    for name, lo, hi, meaning in fw_profile.FIELDS:
        lines.append(f"| `{name}` | {fw_profile.RA_DEFAULT[name]} | {fw_profile.DEC_DEFAULT[name]} "
                     f"| {lo} … {hi} | {meaning} |")
    lines += [
        "",
        "Derived on the RA default (`firmware/axis/config.py`):",
        "",
        f"- pulses per axis revolution: {ra.ppr_num}/{ra.ppr_den} = {ra.ppr_num / ra.ppr_den:.3f}"
        f" ({1_296_000 * ra.ppr_den / ra.ppr_num:.4f}\" per pulse)",
        f"- slew speed {ra.slew_hz} pulses/s, acceleration {ra.accel_hz_s} pulses/s², "
        f"{ra.dv_tick_hz} pulses/s per {ra.tick_ms} ms tick",
        f"- software limits X = {ra.x_min} … {ra.x_max} pulses; braking distance from slew speed "
        f"{ra.brake_max_pulses} pulses",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--check", action="store_true", help="exit 1 if a generated doc is stale")
    args = ap.parse_args(argv)
    stale = 0
    for target, text in ((TARGET, render()), (REG_TARGET, render_registers()), (LX200_TARGET, render_lx200())):
        rel = os.path.relpath(target, ROOT)
        if args.check:
            try:
                with open(target, encoding="utf-8") as f:
                    current = f.read()
            except FileNotFoundError:
                current = None
            if current != text:
                print(f"{rel} is stale: run python -m host.tools.docgen", file=sys.stderr)
                stale = 1
            continue
        with open(target, "w", encoding="utf-8") as f:
            f.write(text)
        print(f"wrote {rel}")
    return stale


if __name__ == "__main__":
    sys.exit(main())
