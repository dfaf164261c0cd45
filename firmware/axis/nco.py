"""Exact rate accumulator (numerically controlled oscillator) for pulse counts.

Owns one signed rate ``hz + frac/den`` pulses per second and the whole-pulse
count it has produced.  Every remainder is carried, so the count after any
sequence of time steps is exactly floor(integral of the rate), with no
rounding drift (seed 000 §4.1: the object counter must stay in step with the
hardware pulse counter).

Small-int budget (|x| < 2**30 on 32-bit MicroPython), checked by
``tests/firmware/axis/test_nco.py``:
  |hz| <= 65535, 1 <= den <= 65536, 0 <= frac < den, step <= 12287 us
  hz * step  <= 65535 * 12287 = 8.05e8;  frac * step <= 65535 * 12287 = 8.05e8
  (a 10 ms control tick is one step: the RP2040 pays ~75 us a step)
"""

try:
    from micropython import const
except ImportError:  # CPython (simulator, tests)
    def const(x):
        return x

HZ_MAX = const(65535)
DEN_MAX = const(65536)
_STEP_MAX_US = const(12287)
_UPULSE_PER_PULSE = const(1000000)


def rate_valid(hz, frac, den):
    """Is hz + frac/den pulses/s a rate the NCO runs?  The check of every commanded rate
    (Nco.set_rate makes the same test inline: it is on the tick's path)."""
    return not (den < 1 or den > DEN_MAX or frac < 0 or frac >= den or hz > HZ_MAX or hz < -HZ_MAX - 1)


class Nco:
    def __init__(self):
        self.hz = 0
        self.frac = 0
        self.den = 1
        self.count = 0          # whole pulses produced (signed)
        self._acc_up = 0        # micro-pulses not yet a whole pulse, 0..999999
        self._acc_frac = 0      # frac*us remainder below one micro-pulse, 0..den-1

    def set_rate(self, hz, frac, den):
        """Set the rate to hz + frac/den pulses/s; the phase is kept (NCO)."""
        if hz == self.hz and frac == self.frac and den == self.den:
            return True                 # unchanged (most calls, most ticks): already valid
        if den < 1 or den > DEN_MAX or frac < 0 or frac >= den or hz > HZ_MAX or hz < -HZ_MAX - 1:
            return False
        if den != self.den:
            # the sub-micro-pulse remainder belongs to the old den; dropping
            # it moves the phase by less than 1e-6 pulse and allocates nothing.
            self._acc_frac = 0
        self.hz = hz
        self.frac = frac
        self.den = den
        return True

    def copy_rate(self, other):
        self.set_rate(other.hz, other.frac, other.den)

    def advance(self, dt_us):
        """Advance by dt_us microseconds (dt_us >= 0)."""
        if self.hz == 0 and self.frac == 0:
            return                      # nothing accrues at rate 0 (most NCOs, most ticks)
        while dt_us > _STEP_MAX_US:
            self._step(_STEP_MAX_US)
            dt_us -= _STEP_MAX_US
        if dt_us > 0:
            self._step(dt_us)

    def _step(self, dt_us):
        b = self._acc_frac + self.frac * dt_us
        c = b // self.den                      # whole micro-pulses from the fraction
        self._acc_frac = b - c * self.den
        m = self._acc_up + self.hz * dt_us + c
        whole = m // _UPULSE_PER_PULSE          # floor, also for negative rates
        self._acc_up = m - whole * _UPULSE_PER_PULSE
        self.count += whole

    def reset(self, count):
        """Re-seat the count (e.g. the object counter onto the machine counter)."""
        self.count = count
        self._acc_up = 0
        self._acc_frac = 0

    def phase16(self):
        """The sub-pulse phase, 1/65536 pulse (0..65535): acc * 65536 / 1e6 = acc * 1024 / 15625."""
        return (self._acc_up << 10) // 15625

    def reset_phase(self, count, phase16):
        """Re-seat count and sub-pulse phase (1/65536 pulse, 0..65535) exactly to 2**-16 pulse."""
        self.count = count
        self._acc_up = (phase16 * 15625) >> 10
        self._acc_frac = 0
