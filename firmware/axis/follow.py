"""Seed 002's following law for a tracking axis (P2-7, eqs 18-20), integer only.

Owns the relative command of an axis that follows its object counter:

  V_drive = V_base + V_mism + V_corr                              (eq 18)
  V_mism  = sqrt(2|D|a + (a/k)^2) - a/k, with the sign of D       (eq 19)
  V_corr  = V_corr(n-1) + dk_corr, gated                          (eq 20)

D = X_t - X (pulses), a the axis's braking acceleration (pulses/s^2), k the
working-off coefficient (1/s: the digest's dimensional reading; k_A = 0.75,
k_Z = 0.5).  For small D eq (19) is k*|D|: a proportional law with time
constant 1/k; for large D it is the square-root braking curve.  It is
evaluated in its rationalised form 2|D|a / (sqrt(2|D|a + c^2) + c), c = a/k,
which keeps milli-pulse/s resolution with small ints; the caller passes
|D| <= K (the fine zone; beyond it the axis returns to the slew law, P2-7
step 5).

V_corr (eq 20) is updated once a second by dk_corr = 0.01"/s (seed 002
eq 15's increment; eq 20 gives no magnitude) toward the filtered mismatch,
only when both of P2-7 step 3.2's conditions hold:
  - the filtered mismatch is within 5 % of the drive speed: |D| <= |V|*1 s/20
    (the printed condition compares an angle with a speed; this is the angle
    the drive covers in 1 s at 5 % of its speed), at least one pulse;
  - D changed by at most 0.35" over the last two seconds (the range of D
    over the current and the previous second).
The filter (step 4) is a first-order low-pass of D with a 0.16 s time
constant (16 ticks): it checks the first condition and drives the update, so
a resonance the control might excite is not fed back into V_corr.

The command is in milli-pulses/s; whole pulses/s go out each tick and the
remainder is carried (error diffusion), so the mean rate keeps the mHz.
"""

from axis.brake import isqrt

_CORR_STEPS_MAX = 100            # |V_corr| <= 100 increments (1"/s)


class Follow:
    def __init__(self, cfg):
        self.on = cfg.follow_k_milli > 0
        self.two_a = 2 * cfg.brake_hz_s
        c = cfg.follow_c_hz
        self.c = c
        s = 0
        while (c >> s) * (c >> s) >= (1 << 28):
            s += 1
        self.shift = s
        self.cs2 = (c >> s) * (c >> s)
        self.step_mhz = cfg.follow_step_mhz
        self.corr_max_mhz = _CORR_STEPS_MAX * cfg.follow_step_mhz
        self.change_pulses = cfg.follow_change_pulses
        self.ticks_per_s = 1000 // cfg.tick_ms
        self.reset()

    def reset(self):
        """A new target (goto, segment jump beyond K): forget the history, keep nothing."""
        self.corr_mhz = 0          # V_corr
        self.acc_mhz = 0           # sub-pulse/s remainder carried between ticks
        self.f16 = 0               # filtered mismatch, 1/16 pulse
        self.n = 0                 # ticks into the current second
        self.lo = 0                # range of D in this second and the one before
        self.hi = 0
        self.lo1 = 0
        self.hi1 = 0
        self.seconds = 0           # seconds of history (the 2 s condition needs two)

    def vmism_mhz(self, ae):
        """Eq (19) for |D| = ae >= 0 pulses (ae <= K), milli-pulses/s."""
        if ae <= 0:
            return 0
        n = self.two_a * ae                       # < 2**29 (checked by AxisConfig)
        s = self.shift
        d = (isqrt((n >> (s + s)) + self.cs2) << s) + self.c
        v = n // d
        return v * 1000 + (n - v * d) * 1000 // d

    def step(self, e, drive_hz):
        """One tick at mismatch e (signed, |e| <= K) and drive speed drive_hz: whole pulses/s
        to add to the base rate (V_mism + V_corr, remainder carried)."""
        self.f16 += ((e << 4) - self.f16) >> 4
        if e < self.lo:
            self.lo = e
        elif e > self.hi:
            self.hi = e
        self.n += 1
        if self.n >= self.ticks_per_s:
            self.n = 0
            self._second(e, drive_hz)
        v = self.vmism_mhz(e if e >= 0 else -e)
        if e < 0:
            v = -v
        t = self.acc_mhz + v + self.corr_mhz
        u = t // 1000
        self.acc_mhz = t - u * 1000
        return u

    def _second(self, e, drive_hz):
        """Eq (20) with P2-7 step 3.2's gates, once a second."""
        change = (self.hi if self.hi > self.hi1 else self.hi1) - (self.lo if self.lo < self.lo1 else self.lo1)
        self.lo1, self.hi1 = self.lo, self.hi
        self.lo = e
        self.hi = e
        if self.seconds < 2:
            self.seconds += 1
            return
        lim16 = (drive_hz if drive_hz >= 0 else -drive_hz) * 16 // 20
        if lim16 < 16:
            lim16 = 16
        f = self.f16
        af = f if f >= 0 else -f
        if af > lim16 or change > self.change_pulses or af < 16:
            return
        c = self.corr_mhz + (self.step_mhz if f > 0 else -self.step_mhz)
        if -self.corr_max_mhz <= c <= self.corr_max_mhz:
            self.corr_mhz = c
