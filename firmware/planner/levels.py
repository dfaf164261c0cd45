"""Speed-level planner for drives with a few fixed speeds (seed 001; also a dome motor).

Owns one actuator's planned position p against a reference
trajectory sampled once per control period T, and the choice, each period, of
what the motor does: stay stopped, run the whole period at one of a few speed
levels, or run part of the period and stop -- with |reference - p| kept within
the error limit and as few start/stops as possible (motor wear).  Seed 001's
flow chart (its Fig. 5) is not in the text; this is the reading that
reproduces its Tables 1, 3 and 4 (docs/planner.md):

  * a stopped motor starts when the error at the end of the coming period,
    r(t+T) - p, would exceed the limit;
  * a running motor keeps running until it has caught up with the target,
    then stops inside that period (a k_n period, one start/stop);
  * the speed is the only level (strategy 1) or the smallest level not below
    the reference's own speed over the period (strategy 2);
  * with overshoot (strategy 3) the target it runs to is half a period ahead,
    r(t + 1.5 T): "up to half a period of the next period's motion executed
    in advance".

Units: positions and the limit in the caller's integer quantum q (the FAST
study uses 0.1 um, a dome 0.01 deg), speed levels in q/s; a level times the
period must be a whole number of q.

Counters: break_n start/stops, k0 periods stopped, k1 periods running
throughout, kn periods with a stop inside; the error at every period end is
accumulated for its RMS (sum of squares split into units of 1e8 q^2 and a
remainder, so it never leaves the small-int range).  Integer only, no
allocation in ``step``.
"""

try:
    from micropython import const
except ImportError:  # CPython
    def const(x):
        return x

MAX_LEVELS = const(8)
_SQ_UNIT = const(100000000)     # 1e8 q^2


class LevelPlanner:
    def __init__(self, levels_q_s, limit_q, period_ms, overshoot=False):
        n = len(levels_q_s)
        if n < 1 or n > MAX_LEVELS:
            raise ValueError("1..%d speed levels, got %d" % (MAX_LEVELS, n))
        prev = 0
        for v in levels_q_s:
            if v <= prev or v > 1000000:
                raise ValueError("levels must rise, each 1..1000000 q/s: %r" % (levels_q_s,))
            if v * period_ms % 1000:
                raise ValueError("level %d q/s x period %d ms is not a whole q" % (v, period_ms))
            prev = v
        if limit_q < 1 or limit_q > 10000000 or period_ms < 10 or period_ms > 60000:
            raise ValueError("limit 1..1e7 q and period 10..60000 ms")
        self.levels = tuple(levels_q_s)
        self.limit_q = limit_q
        self.period_ms = period_ms
        self.overshoot = overshoot
        self.p_q = 0
        self.running = False
        self.level = 0              # q/s of the current run (0 stopped)
        self.dir = 0
        self.break_n = 0
        self.k0 = 0
        self.k1 = 0
        self.kn = 0
        self.sq_units = 0           # sum of squared period-end errors: sq_units * 1e8 + sq_rem
        self.sq_rem = 0
        self.samples = 0
        self.run_ms = 0             # this period: how long the motor runs (0..period_ms)

    def reset(self, p_q):
        self.p_q = p_q
        self.running = False
        self.level = 0
        self.dir = 0

    def step(self, r_now_q, r_next_q, r_look_q):
        """One control period from r_now (reference now) to r_next (one period on);
        r_look is the reference 1.5 periods on (used with overshoot).  Sets level,
        dir and run_ms for the period and returns the planned position at its end."""
        p = self.p_q
        e_next = r_next_q - p
        lim = self.limit_q
        if not self.running and -lim <= e_next <= lim:
            self.k0 += 1
            self.level = 0
            self.run_ms = 0
            self._error(e_next)
            return p
        tgt = r_look_q if self.overshoot else r_next_q
        e = tgt - p
        d = 1 if e >= 0 else -1
        ae = e * d
        T = self.period_ms
        # the level: the smallest not below the reference's own speed this period
        node = r_next_q - r_now_q
        if node < 0:
            node = -node
        need = node * 1000 // T
        levels = self.levels
        v = levels[len(levels) - 1]
        for lv in levels:
            if lv >= need:
                v = lv
                break
        self.running = True
        self.level = v
        self.dir = d
        full = v * T // 1000            # q in a whole period
        if ae >= full:
            self.k1 += 1
            self.run_ms = T
            p += d * full
        else:
            self.kn += 1
            self.break_n += 1
            self.run_ms = ae * 1000 // v
            p = tgt
            self.running = False
        self.p_q = p
        self._error(r_next_q - p)
        return p

    def _error(self, e_q):
        if e_q < 0:
            e_q = -e_q
        if e_q > 30000:            # a gross error (3 mm at 0.1 um): clipped, the sum stays small
            e_q = 30000
        s = self.sq_rem + e_q * e_q
        while s >= _SQ_UNIT:
            s -= _SQ_UNIT
            self.sq_units += 1
        self.sq_rem = s
        self.samples += 1

    def sum_sq_q2(self):
        """Outside the tick: the exact sum of squares (a long int is fine here)."""
        return self.sq_units * _SQ_UNIT + self.sq_rem
