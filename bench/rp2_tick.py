"""The control tick's cost on the real MicroPython rp2 port (emulated RP2040), per mode.

    .venv/bin/python bench/rp2_tick.py [--image build/rp2/flashed.bin]

Boots MicroPython v1.27 (RPI_PICO) in rp2040js (tests/rp2/emu.py), puts the firmware on it
with `make flash`'s own code path (or starts from a saved flash image), then runs
bench/rp2/tick_modes.py on the board: Mount.tick timed with ticks_us in every mode
(uncalibrated, calibration, idle, slewing, tracking both axes, guiding both axes), the
heap allocated meanwhile, and what one status read costs the loop (filling the 101
registers, the CRC of the 179-byte reply).  Emulated time at 125 MHz with the flash timed
through the RP2040's XIP cache (tests/rp2/runner/xip.mjs; --no-xip: one cycle per flash access).
The tick period is 10 ms; a tick plus a status read beyond it makes the next tick late.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(ROOT, "tests", "rp2"), os.path.join(ROOT, "firmware"), ROOT]

from emu import Rp2040, flash  # noqa: E402  (after the sys.path set-up above)

BOARD_SCRIPT = os.path.join(ROOT, "bench", "rp2", "tick_modes.py")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--image", help="start from this saved 2 MiB flash image instead of flashing the firmware")
    ap.add_argument("--work", default=os.path.join(ROOT, "build", "rp2-bench"), help="scratch directory")
    ap.add_argument("--save-image", help="after flashing, save the 2 MiB flash image here (for --image)")
    ap.add_argument("--script", default=BOARD_SCRIPT, help="the board-side script (default bench/rp2/tick_modes.py)")
    ap.add_argument("--native", metavar="MODULES",
                    help="flash with these modules compiled to machine code (host.tools.flash --native)")
    ap.add_argument("--boot-s", type=float, default=10.0, help="emulated seconds allowed for booting")
    ap.add_argument("--no-xip", action="store_true",
                    help="time flash accesses at one cycle each (stock rp2040js) instead of through the XIP "
                         "cache model (tests/rp2/runner/xip.mjs)")
    a = ap.parse_args(argv)
    t0 = time.monotonic()
    board = Rp2040(a.work, flash_image=a.image, xip=not a.no_xip)
    try:
        board.wait_until(lambda: board.ctl("time")["cdcConnected"], 5, what="USB enumerating")
        if not a.image:
            print("flashing the firmware with host.tools.flash ...", flush=True)
            r = flash(board, os.path.join(a.work, "build"), ("--native", a.native) if a.native else ())
            if r.returncode:
                print(r.stdout[-2000:], r.stderr[-2000:])
                return 1
        try:
            board.wait_until(lambda: "running: Modbus RTU" in board.printed(), a.boot_s, what="the firmware booting")
        except AssertionError as e:
            print(f"{e}; the board printed:\n{board.printed()[-2000:]}")     # e.g. a MemoryError at import
            return 1
        if a.save_image:
            board.save_flash(os.path.abspath(a.save_image))
        ppr_num, ppr_den = 17413760000, 2021        # the default profile's K_x (both axes)
        for bus, axis, deg in ((0, "ra", 100), (1, "dec", 60)):
            board.ctl("encoder", bus=bus, axis=axis, ppr_num=ppr_num, ppr_den=ppr_den, bits=12,
                      x0=ppr_num * deg // (360 * ppr_den))
        print("running bench/rp2/tick_modes.py on the board (emulated; a few minutes) ...", flush=True)
        mpremote = os.path.join(os.path.dirname(sys.executable), "mpremote")
        r = subprocess.run([mpremote, "connect", board.tty, "resume", "run", a.script],
                           capture_output=True, text=True, timeout=3600)
        if r.returncode or a.script != BOARD_SCRIPT:
            print(r.stdout[-3000:], r.stderr[-3000:])
            return r.returncode
        print("\nMount.tick on the emulated RP2040 (125 MHz, MicroPython v1.27 rp2), period 10 000 us:")
        print(f"  {'mode':<14} {'mean us':>8} {'max us':>8} {'heap B':>7} {'ticks':>6}")
        for line in r.stdout.splitlines():
            if line.startswith("mode "):
                name, rest = line[5:].split(":")
                mean, worst, alloc, n = (int(v) for v in rest.split())
                print(f"  {name:<14} {mean:>8} {worst:>8} {alloc:>7} {n:>6}")
            elif line.startswith(("status", "overruns", "heap free")):
                print("  " + line)
        read = crc = worst_guiding = None
        for line in r.stdout.splitlines():
            if line.startswith("mode guiding:"):
                worst_guiding = int(line.split(":")[1].split()[1])
            elif line.startswith("status fill_us"):
                crc = int(line.split()[4])
            elif line.startswith("status read_regs_us"):
                read = int(line.split()[2])
        if None not in (read, crc, worst_guiding):
            print(f"  the worst sequence: a guiding tick (max) {worst_guiding} + the status read (fill and copy) "
                  f"{read} + its CRC {crc} = {worst_guiding + read + crc} us of the 10 000 us period")
        x = board.ctl("xip")
        if x.get("model"):
            print(f"  XIP cache: {x['accesses']} flash accesses, hit rate {100 * x['hit_rate']:.2f} %, "
                  f"{x['misses']} misses x {x['miss_cycles']} cycles (the whole run)")
        else:
            print("  flash timed at one cycle per access (--no-xip)")
        print(f"({time.monotonic() - t0:.0f} s wall, {board.emu_s():.1f} emulated s)")
        return 0
    finally:
        board.close()


if __name__ == "__main__":
    sys.exit(main())
