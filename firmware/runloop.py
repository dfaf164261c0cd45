"""The board's main loop, one iteration at a time: fixed-cadence control ticks plus services.

Owns the tick schedule: ``poll()`` runs the mount's control tick whenever
the next tick time has come (``ticks_diff``, wrap-safe), then gives each
service (Modbus link, watchdog feeder, ...) a turn.  A late loop runs the
tick once, counts an overrun and re-schedules from now rather than running
a burst of catch-up ticks: the control law uses the measured interval, so
one long tick is correct, a burst would only waste time.

Services learn whether a tick has just run (``after_tick``): the Modbus link answers a
frame only then, when the most time is left before the next tick (docs/link.md: a
status reply that started just before a tick was due made it late by a whole period
and left a gap in the STEP pulse train on the emulated RP2040).

Time functions are injected (``time.ticks_us`` etc. on the board, the
virtual clock in tests), so the same file runs everywhere.
"""


class RunLoop:
    def __init__(self, mount, tick_us, ticks_us, ticks_diff, ticks_add, services=()):
        self.mount = mount
        self.tick_us = tick_us
        self.ticks_us = ticks_us
        self.ticks_diff = ticks_diff
        self.ticks_add = ticks_add
        self.services = services
        self.ticks = 0
        self.overruns = 0
        self.max_late_us = 0
        self.after_tick = False          # this pass ran the tick: the services have the most time
        now = ticks_us()
        mount.tick(now)
        self.due_us = ticks_add(now, tick_us)

    def poll(self):
        """One pass: the control tick if due, then every service. Returns True if it ticked."""
        now = self.ticks_us()
        late = self.ticks_diff(now, self.due_us)
        ticked = False
        if late >= 0:
            self.mount.tick(now)
            self.ticks += 1
            ticked = True
            if late > self.max_late_us:
                self.max_late_us = late
            if late >= self.tick_us:
                self.overruns += 1
                self.due_us = self.ticks_add(now, self.tick_us)
            else:
                self.due_us = self.ticks_add(self.due_us, self.tick_us)
        self.after_tick = ticked
        for s in self.services:
            s.poll()
        return ticked
