"""Simulated step/dir pulse generator: an exact NCO on the virtual clock.

Stands in for the board's hardware pulse engine (PIO on an RP2040, the
PLC's pulse output in seed 000): it emits pulses at exactly the commanded
rational rate and counts them; a rate change keeps the phase.  Implemented
independently of firmware/axis/nco.py (exact rationals here), so tests that
compare the two counters compare two implementations.
"""

from fractions import Fraction

from sim.clock import VirtualClock


class RateViolation(Exception):
    """The firmware commanded a rate the output stage cannot produce."""


class SimPulseEngine:
    def __init__(self, clock: VirtualClock, max_hz: int = 65535):
        self.clock = clock
        self.max_hz = max_hz
        self._den = 1
        self._num = 0                  # rate = _num / _den pulses per second
        self._base = Fraction(0)       # phase at the last den change, pulses
        self._acc = 0                  # phase since then, in 1 / (_den * 1e6) pulses
        self._t = clock.t_us
        self.max_abs_hz_seen = 0.0
        self.max_step_hz = 0.0         # largest change between consecutive commands
        self.rate_changes = 0

    def _sync(self) -> None:
        t = self.clock.t_us
        if t != self._t:
            self._acc += self._num * (t - self._t)
            self._t = t

    def set_rate(self, hz: int, frac: int, den: int) -> None:
        self._sync()
        num = hz * den + frac
        if abs(num) > self.max_hz * den:
            raise RateViolation(f"commanded {num / den:.3f} Hz exceeds {self.max_hz} Hz")
        if den != self._den:
            self._base += Fraction(self._acc, self._den * 1_000_000)
            self._acc = 0
            self._den = den
        if num * self._den != self._num * den:
            self.rate_changes += 1
            self.max_step_hz = max(self.max_step_hz, abs(num / den - self._num / self._den))
        self._num = num
        self.max_abs_hz_seen = max(self.max_abs_hz_seen, abs(num) / den)

    def rate_hz(self) -> float:
        return self._num / self._den

    def count(self) -> int:
        self._sync()
        d = self._den * 1_000_000
        b = self._base
        return (b.numerator * d + self._acc * b.denominator) // (b.denominator * d)

    def position(self) -> float:
        """Fractional phase in pulses (for the servo model)."""
        self._sync()
        return float(self._base) + self._acc / (self._den * 1_000_000)
