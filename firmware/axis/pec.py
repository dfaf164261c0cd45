"""Periodic-error correction (PEC) of one axis, indexed by the machine count.

Owns a set of sinusoidal terms, each locked to a rotating part of the drive
train (motor, gearbox stage, worm, or a part the host found by its period,
docs/pec.md).  A part turns a fixed number of times per Step pulse, so the
machine count alone gives its phase: term k has the period P_k = pn_k / pd_k
pulses (an exact fraction; harmonic h of a part of period P has P/h) and the
phase accumulator phi_k = (X * pd_k) mod pn_k, advanced by the pulses that
actually left the pin (no index sensor needed).  A part that has an index
sensor may set the term's INDEX flag: its phase restarts at the index edge.

The correction c(X) = sum_k a_k cos(2 pi phi_k/pn_k) + b_k sin(...) is in
units of 2**-shift pulses.  It is applied as an exact rate modulation: every
tick the rate of an NCO (pulses/s as hz + frac/den, the same den as the
object rate, so the two add exactly) is set so that the NCO's own position
reaches c at the end of the next tick, rate-limited to ``MAX_HZ``; the NCO's
whole-pulse count is the correction that the pulse train carries, and the
axis subtracts it from X, so X stays the corrected pointing (axis.py).
Because the next tick starts from the NCO's real position, no rounding ever
accumulates.

Small-int budget: pn < 2**29, pd <= 65535, |a|,|b| <= 32767, so |c| <= 12 * 2 *
32767 < 2**20 by construction; |dx| per step <= 4096 pulses.
The tick allocates nothing.
"""

from axis.nco import Nco
from axis.sine import cos_q14, sin_q14

try:
    from micropython import const
except ImportError:  # CPython (simulator, tests)
    def const(x):
        return x

MAX_TERMS = const(12)
MAX_HZ = const(64)              # fastest correction rate, pulses/s (catch-up after a slew)
PN_MAX = const(536870911)       # 2**29 - 1
SHIFT_MAX = const(12)
FLAG_INDEX = const(1)
_DX_STEP = const(4096)


class Pec:
    def __init__(self, tick_ms):
        self.tick_ms = tick_ms
        self.nco = Nco()                  # its count: the correction now in the pulse train
        self.pn = [0] * MAX_TERMS         # period numerator, pulses (0: slot unused)
        self.pd = [1] * MAX_TERMS
        self.ps = [1] * MAX_TERMS         # pn >> sh, the divisor of the Q14 angle
        self.sh = [0] * MAX_TERMS
        self.phi = [0] * MAX_TERMS        # phase accumulator, 0 .. pn-1
        self.a = [0] * MAX_TERMS          # cosine amplitude, 2**-shift pulses
        self.b = [0] * MAX_TERMS          # sine amplitude
        self.flags = [0] * MAX_TERMS
        self.n = 0                        # slots in use: 0 .. n-1 may hold terms
        self.shift = 8
        self.lim = 1
        self.playing = False
        self.applied = False              # the rate modulation ran in the last tick
        self.value = 0                    # c at the last evaluation, 2**-shift pulses
        self.set_shift(8)

    # ---- load (outside the tick; long ints allowed) ----

    def set_shift(self, shift):
        if shift < 0 or shift > SHIFT_MAX:
            return False
        self.shift = shift
        self.lim = (MAX_HZ << shift) * self.tick_ms // 1000
        if self.lim < 1:
            self.lim = 1
        return True

    def set_term(self, slot, pn, pd, a, b, flags, x_raw):
        """Load slot with period pn/pd pulses and amplitudes a, b; pn = 0 empties it."""
        if slot < 0 or slot >= MAX_TERMS or flags < 0 or flags > FLAG_INDEX:
            return False
        if pn == 0:
            self.pn[slot] = 0
            self.a[slot] = self.b[slot] = 0
            self._count_slots()
            return True
        if pn < 2 or pn > PN_MAX or pd < 1 or pd > 65535 or pn < pd:
            return False
        if a < -32767 or a > 32767 or b < -32767 or b > 32767:
            return False
        s = 0
        while (pn >> s) >= 65536:
            s += 1
        self.pn[slot] = pn
        self.pd[slot] = pd
        self.sh[slot] = s
        self.ps[slot] = pn >> s
        self.a[slot] = a
        self.b[slot] = b
        self.flags[slot] = flags
        self.phi[slot] = (x_raw * pd) % pn
        self._count_slots()
        return True

    def _count_slots(self):
        n = 0
        for k in range(MAX_TERMS):
            if self.pn[k]:
                n = k + 1
        self.n = n

    def terms(self):
        c = 0
        for k in range(MAX_TERMS):
            if self.pn[k]:
                c += 1
        return c

    def reseed(self, x_raw):
        """X was redefined (calibration): phases from the new machine coordinate."""
        for k in range(MAX_TERMS):
            if self.pn[k] and not self.flags[k] & FLAG_INDEX:
                self.phi[k] = (x_raw * self.pd[k]) % self.pn[k]

    def clear(self):
        for k in range(MAX_TERMS):
            self.pn[k] = 0
            self.a[k] = self.b[k] = 0
        self.n = 0
        self.playing = False

    # ---- the tick (no allocation) ----

    def on_index(self):
        for k in range(self.n):
            if self.flags[k] & FLAG_INDEX:
                self.phi[k] = 0

    def advance(self, dx):
        """The axis moved dx pulses (signed): advance every part's phase."""
        while dx > _DX_STEP or dx < -_DX_STEP:
            step = _DX_STEP if dx > 0 else -_DX_STEP
            self._advance(step)
            dx -= step
        if dx:
            self._advance(dx)

    def _advance(self, dx):
        for k in range(self.n):
            pn = self.pn[k]
            if pn:
                self.phi[k] = (self.phi[k] + dx * self.pd[k]) % pn

    def evaluate(self, lead):
        """c at lead pulses ahead of the current phase, 2**-shift pulses."""
        c = 0
        for k in range(self.n):
            pn = self.pn[k]
            if pn:
                p = self.phi[k] + lead * self.pd[k]
                if p >= pn or p < 0:
                    p %= pn
                s = self.sh[k]
                q = ((p >> s) << 14) // self.ps[k]
                c += (self.a[k] * cos_q14(q) + 8192) >> 14
                c += (self.b[k] * sin_q14(q) + 8192) >> 14
        self.value = c
        return c

    def update(self, on, lead, den):
        """Set the NCO's rate for the next tick: toward c (on) or hold (off)."""
        nco = self.nco
        if not on or self.n == 0:
            self.applied = False
            nco.set_rate(0, 0, 1)
            return
        self.applied = True
        sh = self.shift
        target = self.evaluate(lead)
        pos = (nco.count << sh) + (((nco._acc_up >> 6) << sh) // 15625)
        d = target - pos
        if d > self.lim:
            d = self.lim
        elif d < -self.lim:
            d = -self.lim
        rate = d * 1000 // self.tick_ms           # 2**-shift pulses per second
        hz = rate >> sh
        rem = rate - (hz << sh)
        nco.set_rate(hz, (rem * den) >> sh, den)
