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

After its pass the loop may idle (``idle``, injected: ``machine.idle`` on the board, a
wait for an interrupt or at most 1 ms), again and again, until the next tick is no more
than ``IDLE_MARGIN_US`` away (so a wait never makes a tick late) or ``wake()`` says input
has come (the link's UART: the next pass reads and time-stamps the bytes at once, so the
3.5-character silence that ends a frame is measured as before).  Nothing is lost
meanwhile: UART bytes go to the port's interrupt-driven ring buffer (and their interrupt
ends the wait), the RS-485 driver is released by a hard timer, the STEP pulses come from
the PIO, the limit inputs are read in the tick and the other services (watchdog, LED,
the host-silence watchdog) need no more than a pass a tick.  A wait that ends early (any
interrupt ends a WFE) costs only the check, not a pass of every service.  A board that
sat in a busy loop between ticks (~80 % of its time once the tick path went native) now
sleeps there; on the emulated RP2040 a sleeping core costs next to nothing.

Time functions are injected (``time.ticks_us`` etc. on the board, the
virtual clock in tests), so the same file runs everywhere.
"""


IDLE_MARGIN_US = 1500      # machine.idle() returns within 1 ms (rp2: MICROPY_INTERNAL_WFE(1)) + wake-up


class RunLoop:
    def __init__(self, mount, tick_us, ticks_us, ticks_diff, ticks_add, services=(), idle=None, wake=None):
        self.mount = mount
        self.tick_us = tick_us
        self.ticks_us = ticks_us
        self.ticks_diff = ticks_diff
        self.ticks_add = ticks_add
        self.services = services
        self.idle = idle
        self.wake = wake                 # () -> truthy when input waits for a pass (UART.any)
        self.ticks = 0
        self.overruns = 0
        self.max_late_us = 0
        self.after_tick = False          # this pass ran the tick: the services have the most time
        now = ticks_us()
        mount.tick(now)
        self.due_us = ticks_add(now, tick_us)

    def poll(self):
        """One pass: the control tick if due, then every service, then idle waits while the
        next tick is far enough away and no input has come. Returns True if it ticked."""
        now = self.ticks_us()
        late = self.ticks_diff(now, self.due_us)
        ticked = False
        if late >= 0:
            self.mount.tick(now)
            self.ticks = (self.ticks + 1) & 0x3FFFFFFF   # wraps: a small int for ever (124 days at 100 Hz)
            ticked = True
            if late > self.max_late_us:
                self.max_late_us = late
            if late >= self.tick_us:
                self.overruns = (self.overruns + 1) & 0x3FFFFFFF
                self.due_us = self.ticks_add(now, self.tick_us)
            else:
                self.due_us = self.ticks_add(self.due_us, self.tick_us)
        self.after_tick = ticked
        for s in self.services:
            s.poll()
        idle = self.idle
        if idle is not None:
            wake = self.wake
            ticks_us = self.ticks_us
            ticks_diff = self.ticks_diff
            while ticks_diff(self.due_us, ticks_us()) > IDLE_MARGIN_US:
                if wake is not None and wake():
                    break
                idle()
        return ticked
