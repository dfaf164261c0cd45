"""An actuator board's register bank (seed 001's reflector node; also a few-speed dome motor).

The board owns one actuator: a motor with a few fixed speeds, planned each control period by
the speed-level planner (planner/levels.py) on the reference the host sends.  One Modbus
function-23 transaction per board per period carries both ways: the host writes the
reference one period on and 1.5 periods on (and the period's number); the write runs the
planner at once, the motor is driven for the period (HAL drive(level, dir, run_ms)), and the
read that follows in the same transaction returns the new state.  The period is a number the
host gives, not a clock: a period the host skips shows as a gap (``missed``).

Holding registers (the host writes; big-endian words, s32 as two):
    0-1  r_next   s32 q      reference one period on
    2-3  r_look   s32 q      reference 1.5 periods on (strategy 3's overshoot target)
    4    seq      u16        this period's number: writing it runs the planner once
    8-9  p_set    s32 q      position to start from; writing register 9 resets the planner there
State (input registers 0.., and the same read as holding registers 100..):
    0    seq      u16        the last period run
    1-2  p        s32 q      planned (and driven) position at the period's end
    3    level    u16 q/s    4 dir s16 (-1, 0, 1)    5 run_ms u16
    6-7  break_n  u32        start/stops so far
    8-9  k0 u32   10-11 k1 u32   12-13 kn u32
    14   missed   u16        periods the host skipped (gaps in seq)
    15   periods  u16        periods run (wraps)

Integer only, no allocation per transaction (the planner's ``step`` allocates nothing).
"""

try:
    from micropython import const
except ImportError:  # CPython
    def const(x):
        return x

from planner.levels import LevelPlanner

HR_R_NEXT = const(0)
HR_R_LOOK = const(2)
HR_SEQ = const(4)
HR_P_SET = const(8)
HOLD_COUNT = const(10)
STATE_COUNT = const(16)
STATE_AS_HOLDING = const(100)


def _s32(hi, lo):
    """Two words -> a signed value, never leaving the small-int range (|v| < 2**30: 107 m in q)."""
    return (((hi ^ 0x8000) - 0x8000) << 16) + lo


class ActuatorBank:
    def __init__(self, planner, hal):
        if not isinstance(planner, LevelPlanner):
            raise ValueError("an actuator bank needs a LevelPlanner")
        self.pl = planner
        self.hal = hal
        self.hold = [0] * HOLD_COUNT
        self.state = [0] * STATE_COUNT
        self.seq = 0
        self.started = False
        self.missed = 0
        self.periods = 0
        self.r_prev = 0
        self.p_set = 0
        self._fill()

    def _fill(self):
        s = self.state
        pl = self.pl
        s[0] = self.seq
        p = pl.p_q
        s[1] = (p >> 16) & 0xFFFF       # arithmetic shift: two's complement words, no long int
        s[2] = p & 0xFFFF
        s[3] = pl.level
        s[4] = pl.dir & 0xFFFF if pl.level else 0
        s[5] = pl.run_ms
        self._u32(6, pl.break_n)        # one by one: a tuple to loop over would be allocated
        self._u32(8, pl.k0)
        self._u32(10, pl.k1)
        self._u32(12, pl.kn)
        s[14] = self.missed & 0xFFFF
        s[15] = self.periods & 0xFFFF

    def _u32(self, i, v):
        self.state[i] = (v >> 16) & 0xFFFF
        self.state[i + 1] = v & 0xFFFF

    # ---- the RTU slave's interface ----

    def read_regs(self, is_input, addr, qty, tx, off):
        if not is_input:
            if addr < STATE_AS_HOLDING:
                if addr + qty > HOLD_COUNT:
                    return 2
                src = self.hold
                base = addr
            else:
                base = addr - STATE_AS_HOLDING
                src = self.state
        else:
            base = addr
            src = self.state
        if base + qty > len(src):
            return 2
        for i in range(qty):
            v = src[base + i]
            tx[off] = v >> 8
            tx[off + 1] = v & 0xFF
            off += 2
        return 0

    def write_regs(self, addr, qty, buf, off, report=False):
        """Store the registers, run the period's planner step; report (FC23) changes nothing here:
        this board has no refusals to carry in the data (the interface of registers.py)."""
        end = addr + qty
        if end > HOLD_COUNT:
            return 2
        h = self.hold
        for i in range(qty):
            h[addr + i] = (buf[off] << 8) | buf[off + 1]
            off += 2
        if addr <= HR_P_SET + 1 < end:
            p = _s32(h[HR_P_SET], h[HR_P_SET + 1])
            self.pl.reset(p)
            self.p_set = p
            self.r_prev = p
            self.started = False
            self.hal.drive(0, 0, 0)
        if addr <= HR_SEQ < end:
            self._period(h[HR_SEQ])
        self._fill()
        return 0

    def _period(self, seq):
        h = self.hold
        r_next = _s32(h[HR_R_NEXT], h[HR_R_NEXT + 1])
        r_look = _s32(h[HR_R_LOOK], h[HR_R_LOOK + 1])
        if self.started:
            gap = (seq - self.seq) & 0xFFFF
            if gap == 0:
                return                  # the same period again (a retried write): done already
            self.missed += gap - 1
        self.started = True
        self.seq = seq
        pl = self.pl
        pl.step(self.r_prev, r_next, r_look)
        self.r_prev = r_next
        self.periods += 1
        self.hal.drive(pl.level, pl.dir, pl.run_ms)
