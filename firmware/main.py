"""Board entry point: build the HAL, the mount and the link, then run the loop for ever.

The only firmware file besides the board HAL that may import ``machine``/
``rp2`` (through the HAL, ``hal_rp2``: PIO step/dir with exact pulse counting,
RS-485 UART, limit inputs, SSI absolute encoders, watchdog).  Prints a boot
banner with the version and both profiles; the axes start uncalibrated and
refuse every motion command until the host has run the power-on calibration.
"""

import time

import micropython

from config_store import ConfigStore, FileFs
from link import Link
from mount import Mount
from runloop import RunLoop
from version import VERSION

UNIT_ID = 1          # Modbus unit id of this board (1..247)
BAUD = 115200

micropython.alloc_emergency_exception_buf(100)


def banner(ra_profile, dec_profile):
    print("skyaxis firmware", VERSION)
    for name, p in (("RA", ra_profile), ("Dec", dec_profile)):
        print("  %s: worm %d, gearbox %d, C %d, j/k %d/%d, track %d Hz, slew %d mdeg/s, tick %d ms"
              % (name, p["worm_ratio"], p["gearbox_ratio"], p["egear_c"], p["egear_j"], p["egear_k"],
                 p["track_hz"], p["slew_mdeg_s"], p["tick_ms"]))
    print("  uncalibrated: no goto is accepted before power-on calibration")


def main(loops=-1):
    """Run the board; ``loops`` >= 0 stops after that many loop passes (tests)."""
    store = ConfigStore(FileFs())
    ra_p, dec_p = store.load()          # the stored configuration, else the validated defaults
    banner(ra_p, dec_p)
    if store.defaults:
        print("  no valid stored configuration: defaults in use")
    try:
        import hal_rp2
    except ImportError:
        print("no board HAL (hal_rp2) on this board: copy the whole firmware/ with `make flash`; stopping")
        return None
    ra_hal, dec_hal, uart, services = hal_rp2.build(ra_p, dec_p, BAUD)
    mount = Mount(ra_p, dec_p, ra_hal, dec_hal, time.ticks_diff, time.ticks_us)
    link = Link(mount, uart, store, ra_p, dec_p, UNIT_ID, BAUD, time.ticks_us, time.ticks_diff,
                hal_rp2.boot_id())
    loop = RunLoop(mount, ra_p["tick_ms"] * 1000, time.ticks_us, time.ticks_diff, time.ticks_add,
                   (link,) + tuple(services))
    link.bank.runloop = loop            # its overrun count and lateness go into the status
    print("  running: Modbus RTU unit %d at %d baud" % (UNIT_ID, BAUD))
    if loops < 0:
        while True:
            loop.poll()
    for _ in range(loops):
        loop.poll()
    return loop


if __name__ == "__main__":
    main()
