"""Power-on calibration from the absolute axis encoder (seed 000 §4.3, P0-2).

Owns the per-pass edge records and the arithmetic that turn a slow rotation
across several code edges of the coarse absolute encoder (12 bit: 5.27' a
count) into the machine-counter offset, far finer than one code.

Method: rotate forward across ``calib_edges`` code boundaries, then back over
the same ones.  For each boundary the edge position is the midpoint of the
first reading at or past it and the last reading before it (edge noise makes
the code flicker near a boundary; the midpoint is unbiased for symmetric
noise).  Forward edges read late by the servo lag and the worm backlash,
backward ones early by the same amount: averaging both directions cancels
them.  The scatter of the per-edge offsets gives the reported uncertainty.

Storage: the midpoint needs, for each boundary, only the first reading past it
and the last reading before it.  "Past boundary i" is "code at least i codes
from the pass's first code", so it is enough to keep, for each code the pass
reads, the first and the last reading of it (count and tick index): the first
reading past i is the earliest first-reading among codes >= i, the last reading
before i the latest last-reading among codes < i.  That is the same answer as
keeping every sample, in ``calib_edges + 11`` slots a pass instead of a sample
buffer (the former 2 x 2048 samples an axis, 32 KB for two axes, left no RAM for
native code on the RP2040: docs/rp2.md).  Every tick's reading counts, where the
buffer kept every other one.

The tick path only updates preallocated arrays; the arithmetic runs once, at
the end.
"""

from array import array

from axis import brake

_BELOW = 2          # slots for codes below the pass's first code (edge noise)
_ABOVE = 7          # slots past the last boundary measured (noise, a longer stop)


def _ints(n):
    """A zeroed int32 array without building an n-element list first."""
    return array("i", bytes(4 * n))


class Calibrator:
    def __init__(self, cfg):
        self.cfg = cfg
        self.code_pulses = cfg.x_rev // cfg.abs_codes
        self.travel_pulses = (cfg.calib_edges + 2) * self.code_pulses
        # slot s of pass p at p * slots + s holds the code _BELOW + s codes past the
        # pass's first code (in the pass's direction); codes beyond are clamped
        self.slots = _BELOW + cfg.calib_edges + 2 + _ABOVE
        n = 2 * self.slots
        self.first_k = _ints(n)      # tick index of the first reading of the code (-1: none)
        self.first_count = _ints(n)
        self.last_k = _ints(n)
        self.last_count = _ints(n)
        self.code0 = [0, 0]          # each pass's first code
        self.steps = [0, 0]          # codes from the first to the last reading of a pass
        self.direction = 1
        self.start_count = 0
        self.phase = 0           # 0 idle, 1 first pass, 2 return pass, 3 done
        self.offset_pulses = 0
        self.sigma_pulses = 0
        self.hysteresis_pulses = 0
        self.edges_used = 0
        self._k = 0              # readings so far in this pass
        self._base = 0           # first slot of this pass

    def estimate_offset(self, code, count):
        """Coarse offset from one reading: the middle of the code's span."""
        x = self.code_to_x(code) + self.code_pulses // 2
        return x - count

    def code_to_x(self, code):
        """Machine coordinate of the lower boundary of ``code``."""
        cfg = self.cfg
        x = cfg.abs_zero_pulses + code * cfg.ppr_num // (cfg.ppr_den * cfg.abs_codes)
        return x % cfg.x_rev

    def code_to_x_small(self, code):
        """code_to_x in small ints for the tick (the encoder watch): the code span
        x_rev / codes split into whole and remainder, exact to < 1 pulse."""
        cfg = self.cfg
        codes = cfg.abs_codes
        step = cfg.x_rev // codes
        rem = cfg.x_rev - step * codes
        return (cfg.abs_zero_pulses + code * step + code * rem // codes) % cfg.x_rev

    def start(self, count, direction):
        for i in range(2 * self.slots):
            self.first_k[i] = -1
            self.last_k[i] = -1
        self.direction = direction
        self.start_count = count
        self._begin_pass(1)

    def _begin_pass(self, phase):
        self.phase = phase
        self._k = 0
        self._base = 0 if phase == 1 else self.slots

    def _record(self, count, code):
        """Note one reading of the pass under way (small ints, no allocation)."""
        p = self.phase - 1
        d = self.direction if p == 0 else -self.direction
        codes = self.cfg.abs_codes
        if self._k == 0:
            self.code0[p] = code
        rel = ((code - self.code0[p]) * d) % codes
        if rel >= codes >> 1:
            rel -= codes
        self.steps[p] = rel
        s = rel + _BELOW
        if s < 0:
            s = 0
        elif s >= self.slots:
            s = self.slots - 1
        s += self._base
        if self.first_k[s] < 0:
            self.first_k[s] = self._k
            self.first_count[s] = count
        self.last_k[s] = self._k
        self.last_count[s] = count
        self._k += 1

    def sample(self, count, code):
        """Note a reading; return the direction to move (0 when finished)."""
        if self.phase == 1:
            self._record(count, code)
            if (count - self.start_count) * self.direction >= self.travel_pulses:
                self._begin_pass(2)
            return self.direction
        if self.phase == 2:
            self._record(count, code)
            if (count - self.start_count) * self.direction <= 0:
                self.phase = 3
                return 0
            return -self.direction
        return 0

    def solve(self):
        """Compute offset, uncertainty and hysteresis; False if too few edges."""
        sums = [0, 0]
        nums = [0, 0]
        offs = []
        for p in (0, 1):
            for b, xc in self._edges(p):
                o = self.code_to_x(b) - xc
                offs.append((p, o))
                sums[p] += o
                nums[p] += 1
        if nums[0] < 1 or nums[1] < 1:
            return False
        mean_f = sums[0] // nums[0]
        mean_b = sums[1] // nums[1]
        self.offset_pulses = (mean_f + mean_b) // 2
        self.hysteresis_pulses = mean_b - mean_f
        ss = 0
        for p, o in offs:
            r = o - (mean_f if p == 0 else mean_b)
            ss += r * r
        n = nums[0] + nums[1]
        dof = n - 2 if n > 2 else 1
        # sigma of the mean: sqrt(ss/dof) / sqrt(n)
        var_mean = ss // (dof * n)
        self.sigma_pulses = brake.isqrt(var_mean if var_mean < (1 << 29) else (1 << 29) - 1)
        self.edges_used = n
        return True

    def _edges(self, p):
        """(boundary code, count at the edge) for the boundaries pass p crossed."""
        out = []
        codes = self.cfg.abs_codes
        d = self.direction if p == 0 else -self.direction
        steps = self.steps[p]
        if steps >= codes >> 1:
            return out
        base = p * self.slots
        top = self.slots - _BELOW           # boundaries past the slots cannot be told apart
        code0 = self.code0[p]
        for i in range(2, min(steps, top)):      # the outermost two may be partly seen
            # boundary i lies between the codes i-1 and i past the first (in the direction
            # of the pass); as a code: b for d > 0, the boundary between b-1 and b
            b = (code0 + i) % codes if d > 0 else (code0 - i + 1) % codes
            seen_k = -1
            seen = 0
            before_k = -1
            before = 0
            for s in range(self.slots):
                j = base + s
                if self.first_k[j] < 0:
                    continue
                if s - _BELOW >= i:                  # these readings are past boundary i
                    if seen_k < 0 or self.first_k[j] < seen_k:
                        seen_k = self.first_k[j]
                        seen = self.first_count[j]
                elif self.last_k[j] > before_k:
                    before_k = self.last_k[j]
                    before = self.last_count[j]
            if seen_k >= 0 and before_k >= 0:
                out.append((b, (seen + before) // 2))
        return out
