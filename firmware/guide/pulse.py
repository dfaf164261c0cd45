"""Guide-pulse engine for one axis (seed 000 §4.4): a rate change for an exact duration.

Owns the guide rate (pulses/s, an exact fraction) and the pulse in progress.
A pulse adds guide_rate x duration to the axis's object counter, integrated
by its own NCO over exactly ``duration_ms`` (not rounded to control ticks: a
pulse ending mid-tick contributes only its part of that tick), so the
target moves by the commanded amount and the position loop carries the axis
after it.  Whole pulses are handed over each tick; the sub-pulse phase is
kept between guide pulses, so a long series of guide pulses loses nothing.

An ST-4 press (guide/st4.py) is a pulse held open: ``hold`` starts it with the
longest duration a Modbus pulse may have, ``release`` ends it at the tick that
sees the pin released, so the counters treat both alike.
"""

from axis.nco import Nco


class GuideEngine:
    def __init__(self, rate_hz, rate_frac, rate_den):
        self.nco = Nco()
        self.rate_hz = rate_hz
        self.rate_frac = rate_frac
        self.rate_den = rate_den
        self.remaining_us = 0
        self.direction = 0          # +1, -1 while a pulse runs, else 0
        self.pulses_total = 0       # guide pulses issued since start (diagnostics)
        self.held = False           # the pulse running is an ST-4 press (ends on release)
        self._handed = 0

    def set_rate(self, hz, frac, den):
        if hz < 0 or hz > 65535 or den < 1 or den > 65536 or frac < 0 or frac >= den:
            return False
        self.rate_hz, self.rate_frac, self.rate_den = hz, frac, den
        return True

    def start(self, direction, duration_ms):
        """Start (or replace) a pulse: direction +1/-1 in machine sense, 1..65535 ms."""
        if direction != 1 and direction != -1:
            return False
        if duration_ms < 1 or duration_ms > 65535:
            return False
        if direction > 0:
            self.nco.set_rate(self.rate_hz, self.rate_frac, self.rate_den)
        elif self.rate_frac == 0:
            self.nco.set_rate(-self.rate_hz, 0, self.rate_den)
        else:
            self.nco.set_rate(-self.rate_hz - 1, self.rate_den - self.rate_frac, self.rate_den)
        self.direction = direction
        self.remaining_us = duration_ms * 1000
        self.pulses_total += 1
        self.held = False
        return True

    def hold(self, direction):
        """An ST-4 input asserted: guide until release(), at most 65.535 s (a stuck input ends)."""
        if not self.start(direction, 65535):
            return False
        self.held = True
        return True

    def release(self):
        """The ST-4 input released: end the press (a Modbus pulse that replaced it runs on)."""
        if self.held:
            self.stop()

    def stop(self):
        self.remaining_us = 0
        self.direction = 0
        self.held = False

    def advance(self, dt_us):
        """Advance by dt_us; return the whole pulses to add to the object counter."""
        if self.remaining_us <= 0:
            return 0
        d = dt_us if dt_us < self.remaining_us else self.remaining_us
        self.nco.advance(d)
        self.remaining_us -= d
        if self.remaining_us <= 0:
            self.direction = 0
            self.held = False
        c = self.nco.count
        delta = c - self._handed
        self._handed = c
        return delta
