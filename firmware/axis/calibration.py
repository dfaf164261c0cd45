"""Power-on calibration from the absolute axis encoder (seed 000 §4.3, P0-2).

Owns the sample buffers and the arithmetic that turn a slow rotation across
several code edges of the coarse absolute encoder (12 bit: 5.27' a count)
into the machine-counter offset, far finer than one code.

Method: rotate forward across ``calib_edges`` code boundaries, then back over
the same ones.  For each boundary the edge position is the midpoint of the
first reading at or past it and the last reading before it (edge noise makes
the code flicker near a boundary; the midpoint is unbiased for symmetric
noise).  Forward edges read late by the servo lag and the worm backlash,
backward ones early by the same amount: averaging both directions cancels
them.  The scatter of the per-edge offsets gives the reported uncertainty.

The tick path only stores (count, code) into preallocated arrays; the
arithmetic runs once, at the end.
"""

from array import array

from axis import brake

_SAMPLES = 2048


class Calibrator:
    def __init__(self, cfg):
        self.cfg = cfg
        self.counts = array("i", [0] * _SAMPLES)
        self.codes = array("i", [0] * _SAMPLES)
        self.n = 0
        self.n_fwd = 0
        self.code_pulses = cfg.x_rev // cfg.abs_codes
        self.travel_pulses = (cfg.calib_edges + 2) * self.code_pulses
        self.direction = 1
        self.start_count = 0
        self.phase = 0           # 0 idle, 1 first pass, 2 return pass, 3 done
        self.offset_pulses = 0
        self.sigma_pulses = 0
        self.hysteresis_pulses = 0
        self.edges_used = 0
        # keep the stored samples within the buffer: decimate if the pass is long
        ticks = self.travel_pulses * 1000 // (cfg.calib_hz * cfg.tick_ms) + 1
        self.keep_every = 2 * ticks // _SAMPLES + 1
        self._k = 0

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
        self.n = 0
        self.n_fwd = 0
        self._k = 0
        self.direction = direction
        self.start_count = count
        self.phase = 1

    def sample(self, count, code):
        """Store a reading; return the direction to move (0 when finished)."""
        if self.phase == 1 or self.phase == 2:
            self._k += 1
            if self._k >= self.keep_every and self.n < _SAMPLES:
                self._k = 0
                self.counts[self.n] = count
                self.codes[self.n] = code
                self.n += 1
        if self.phase == 1:
            if (count - self.start_count) * self.direction >= self.travel_pulses:
                self.phase = 2
                self.n_fwd = self.n
            return self.direction
        if self.phase == 2:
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
            lo, hi = (0, self.n_fwd) if p == 0 else (self.n_fwd, self.n)
            d = self.direction if p == 0 else -self.direction
            for b, xc in self._edges(lo, hi, d):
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

    def _edges(self, lo, hi, d):
        """Yield (boundary code, count at the edge) for boundaries crossed in lo..hi."""
        if hi - lo < 2:
            return
        codes = self.cfg.abs_codes
        half = codes >> 1
        code_first = self.codes[lo]
        code_end = self.codes[hi - 1]
        steps = ((code_end - code_first) * d) % codes
        if steps >= half:
            return
        for i in range(2, steps):          # the outermost two may be partly seen
            # boundary b lies between codes b-1 and b
            b = (code_first + i) % codes if d > 0 else (code_first - i + 1) % codes
            seen = None
            before = None
            for k in range(lo, hi):
                if d > 0:
                    past = (self.codes[k] - b) % codes < half       # code >= b
                else:
                    past = (b - 1 - self.codes[k]) % codes < half   # code <= b-1
                if past:
                    if seen is None:
                        seen = self.counts[k]
                else:
                    before = self.counts[k]
            if seen is not None and before is not None:
                yield b, (seen + before) // 2
