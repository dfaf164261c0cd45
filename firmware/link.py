"""The host link service: Modbus RTU slave, register bank and the communications watchdog.

Owns the watchdog rule (a silent host stops a slew but not tracking):
when a host has been heard but no valid frame has arrived for
``watchdog_ms`` (holding register, default 5000 ms, 0 = off) while an axis slews, both axes stop their slew with
normal braking and keep tracking; the axis reason says "host silent during
slew" and a status flag stays set until the host has read the status.
``poll()`` is a main-loop service (runloop.py).
"""

import regmap as R
from axis import codes as C
from modbus.rtu import RtuSlave
from registers import RegisterBank
from version import VERSION_CODE


class Link:
    def __init__(self, mount, uart, store, ra_profile, dec_profile, unit_id, baud,
                 ticks_us, ticks_diff, boot_id=0):
        self.m = mount
        self.ticks_us = ticks_us
        self.ticks_diff = ticks_diff
        self.bank = RegisterBank(mount, store, ra_profile, dec_profile, unit_id, ticks_us, ticks_diff, boot_id)
        self.bank.firmware_code = VERSION_CODE
        self.slave = RtuSlave(uart, self.bank, unit_id, baud, ticks_us, ticks_diff)
        self.watchdog_trips = 0

    def poll(self):
        slave = self.slave
        seen = slave.frames_ok
        bank = self.bank
        loop = bank.runloop
        # a whole frame is answered right after a control tick (at most one tick later):
        # filling and sending a reply then never pushes the next tick late
        slave.poll(loop is None or loop.after_tick)
        if slave.frames_ok != seen:
            bank.frames_ok = slave.frames_ok
        timeout_ms = bank.hold[R.HR_WATCHDOG_MS]
        if timeout_ms == 0 or not slave.valid_seen:
            return          # no host has spoken yet: nothing to lose contact with
        m = self.m
        if m.ra.mode != C.MODE_SLEWING and m.dec.mode != C.MODE_SLEWING:
            return
        silent_us = self.ticks_diff(self.ticks_us(), slave.last_valid_us)
        if silent_us > timeout_ms * 1000:
            m.ra.stop_slew(C.REASON_COMM_TIMEOUT)
            m.dec.stop_slew(C.REASON_COMM_TIMEOUT)
            bank.comm_timeout = True
            bank.watchdog_trips += 1
            self.watchdog_trips += 1
