"""Board entry point: build the HAL, the mount and the link, then run the loop for ever.

The only firmware file besides the board HAL that may import ``machine``/
``rp2`` (through the HAL, ``hal_rp2``: PIO step/dir with exact pulse counting,
RS-485 UART, limit inputs, SSI absolute encoders, watchdog).  Prints a boot
banner with the version and both profiles; the axes start uncalibrated and
refuse every motion command until the host has run the power-on calibration.
"""

import time

import micropython

from axis import codes as C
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
    ra_hal, dec_hal, uart, services, safety, inputs = hal_rp2.build(ra_p, dec_p, BAUD)
    mount = Mount(ra_p, dec_p, ra_hal, dec_hal, time.ticks_diff, time.ticks_us, safety, inputs)
    link = Link(mount, uart, store, ra_p, dec_p, UNIT_ID, BAUD, time.ticks_us, time.ticks_diff,
                hal_rp2.boot_id())
    loop = RunLoop(mount, ra_p["tick_ms"] * 1000, time.ticks_us, time.ticks_diff, time.ticks_add,
                   (link,) + tuple(services), hal_rp2.idle, uart.any)
    link.bank.runloop = loop            # its overrun count and lateness go into the status
    print("  running: Modbus RTU unit %d at %d baud" % (UNIT_ID, BAUD))
    try:
        if loops < 0:
            while True:
                loop.poll()
        for _ in range(loops):
            loop.poll()
    except KeyboardInterrupt:            # Ctrl-C at the USB REPL: mpremote, `make flash`, `make repl`
        maintenance_stop(mount, loop, services, (ra_hal, dec_hal))
    return loop


def _moving(ax):
    m = ax.mode
    return m == C.MODE_SLEWING or m == C.MODE_STOPPING or m == C.MODE_TRACKING or m == C.MODE_CALIBRATING


def maintenance_stop(mount, loop, services, hals=(), brake_ms=15000):
    """Leave the control loop for the REPL without a runaway, a reset or a hard stop.

    mpremote sends Ctrl-C more than once: the first ends the loop, a later one must not end
    this stop half-way (on the emulated RP2040 a second Ctrl-C after the braking left the
    watchdog unfed and reset the board in the middle of `make flash`).  So Ctrl-C is a plain
    byte until the stop is complete, and the soft timer that feeds the watchdog for the REPL
    - and for mpremote copying a new firmware - starts first.  Then both axes brake to rest
    with their normal deceleration (the loop keeps ticking until they stand or brake_ms has
    passed), tracking stops (the Step pins fall silent: the PIO emits only the bursts the
    loop hands it) and the RS-485 driver is released.  Axes that came to rest have their PIO
    state machines stopped as well: nothing more is emitted or counted until the reset (on the
    emulated RP2040 a running counter at 125 MHz made every emulated second of the REPL cost
    four times the wall time)."""
    try:
        micropython.kbd_intr(-1)
    except KeyboardInterrupt:          # the next Ctrl-C came before the line above ran
        micropython.kbd_intr(-1)
    for s in services:
        if hasattr(s, "keep_fed"):
            s.keep_fed()
    op = mount.operator
    mount.set_inputs(False, False, op.pad_rate)   # no ST-4 or hand-pad press starts a move now
    mount.abort()                      # brake to rest, tracking off
    t0 = time.ticks_ms()
    while time.ticks_diff(time.ticks_ms(), t0) < brake_ms:
        loop.poll()
        if not _moving(mount.ra) and not _moving(mount.dec):
            break
    for s in services:
        if hasattr(s, "release"):
            s.release()
    mount.hold_drives_off()            # servo off until the reset (docs/safety.md)
    if not _moving(mount.ra) and not _moving(mount.dec):
        for h in hals:
            h.release()
    print("skyaxis stopped for maintenance: axes at rest, drives off, watchdog fed by a timer; "
          "machine.reset() restarts")
    micropython.kbd_intr(3)            # Ctrl-C works again at the REPL


if __name__ == "__main__":
    main()
