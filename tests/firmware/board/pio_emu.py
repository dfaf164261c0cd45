# lane: cpython
"""A cycle-exact emulator of RP2040 PIO state machines and GPIO levels (datasheet 3.4),
enough for the HAL's programs: JMP (all conditions), WAIT (gpio/pin), IN, OUT,
PUSH/PULL (block/noblock), MOV (invert/reverse), SET; side-set (non-optional)
applied as the instruction issues, delay after it completes, stalls, wrap,
fractional clock dividers (16.8, as the hardware), the 2-cycle input
synchroniser, and instructions executed through SMx_INSTR.

Time is kept in 1/256 system-clock cycles.  Event driven: a state machine
stalled on WAIT, PULL or PUSH sleeps until a pin, FIFO or CPU action can wake
it, and a ``jmp y--``/``jmp x--`` to itself (a delay loop) is run in one step,
so seconds of output emulate in well under a second.  Every GPIO transition is
logged for the tests' waveform checks.
"""

from collections import deque

M32 = 0xFFFFFFFF
SYNC = 2 * 256                       # input synchroniser: 2 system cycles
_current = None


def current():
    return _current


class Emulator:
    def __init__(self, sys_hz=125_000_000):
        global _current
        _current = self
        self.sys_hz = sys_hz
        self.t = 0                                   # now, 1/256 system cycles
        self.level = [0] * 30
        self.log = []                                # (t, pin, level)
        self.sms = {}
        self.waiting = []                            # SMs stalled on WAIT

    # ---- time ----

    def us_to_t(self, us):
        return us * self.sys_hz * 256 // 1_000_000

    def t_to_us(self, t):
        return t * 1_000_000 / (self.sys_hz * 256)

    def run_us(self, us):
        self.run_until(self.t + self.us_to_t(us))

    def run_until(self, t_end):
        while True:
            sm = None
            for s in self.sms.values():
                if s.active and s.t_next is not None and (sm is None or s.t_next < sm.t_next):
                    sm = s
            if sm is None or sm.t_next > t_end:
                break
            self.t = sm.t_next
            sm.step()
        self.t = t_end

    # ---- pins ----

    def set_pin(self, pin, v, t=None):
        t = self.t if t is None else t
        if self.level[pin] != v:
            self.level[pin] = v
            self.log.append((t, pin, v))
            for s in list(self.waiting):
                s.pin_changed(t)

    def edges(self, pin, rising=True, since=0):
        want = 1 if rising else 0
        return [t for (t, p, v) in self.log if p == pin and v == want and t >= since]

    def add_sm(self, sm_id, prog, freq, **pins):
        sm = Sm(self, sm_id, prog, freq, **pins)
        self.sms[sm_id] = sm
        return sm


class Sm:
    def __init__(self, emu, sm_id, prog, freq, in_base=None, out_base=None, set_base=None, jmp_pin=None,
                 sideset_base=None):
        self.emu, self.id, self.prog = emu, sm_id, prog
        # the hardware's 16.8 fixed-point divider: sys_hz / freq, rounded down to 1/256
        self.div = emu.sys_hz * 256 // freq
        if not 256 <= self.div <= 65536 * 256:
            raise ValueError(f"clock divider {self.div / 256} out of range 1..65536")
        self.in_base, self.out_base, self.set_base = in_base, out_base, set_base
        self.jmp_pin, self.sideset_base = jmp_pin, sideset_base
        self.pc = 0                                  # a program starts at its first instruction
        self.x = self.y = self.isr = self.osr = 0
        self.isr_count = 0
        self.osr_count = 32                          # empty after reset
        self.tx, self.rx = deque(), deque()
        self.active = False
        self.t_next = emu.t
        self.stall = None                            # None, "wait", "pull", "push"
        self.executed = 0

    # ---- CPU side ----

    def cpu_put(self, v):
        if len(self.tx) >= 4:
            raise RuntimeError(f"SM{self.id}: put() on a full TX FIFO would block the CPU")
        self.tx.append(v & M32)
        if self.stall == "pull":
            self._wake(self.emu.t)

    def cpu_get(self):
        if not self.rx:
            raise RuntimeError(f"SM{self.id}: get() on an empty RX FIFO would block the CPU")
        v = self.rx.popleft()
        if self.stall == "push":
            self._wake(self.emu.t)
        return v

    def exec_now(self, ins):
        """An instruction written to SMx_INSTR: runs at once, then the program resumes."""
        saved_pc = self.pc
        if not self._execute(ins, from_exec=True):
            raise RuntimeError(f"SM{self.id}: exec'd instruction {ins:#06x} stalled")
        if ins >> 13 != 0:
            self.pc = saved_pc                       # only a jump moves the program

    # ---- stepping ----

    def _wake(self, t):
        self.stall = None
        if self in self.emu.waiting:
            self.emu.waiting.remove(self)
        # the next SM clock edge at or after t
        base = self.t_stalled
        k = max(0, -(-(t - base) // self.div))
        self.t_next = base + k * self.div

    def pin_changed(self, t):
        self._wake(t + SYNC)

    def _sleep(self, kind):
        self.stall = kind
        self.t_stalled = self.emu.t
        self.t_next = None
        if kind == "wait":
            self.emu.waiting.append(self)

    def _advance_pc(self):
        if self.pc == self.prog.wrap:
            self.pc = self.prog.wrap_target
        else:
            self.pc += 1

    def step(self):
        ins = self.prog.code[self.pc]
        ss = self.prog.sideset_count
        ds = (ins >> 8) & 0x1F
        delay = ds & ((1 << (5 - ss)) - 1)
        if ss and self.sideset_base is not None:
            side = ds >> (5 - ss)
            for i in range(ss):
                self.emu.set_pin(self.sideset_base + i, (side >> i) & 1)
        # a delay loop (jmp y--/x-- to itself): all but the last pass at once
        op, cond, addr = ins >> 13, (ins >> 5) & 7, ins & 0x1F
        if op == 0 and addr == self.pc and cond in (2, 4):
            reg = self.x if cond == 2 else self.y
            if reg > 1:
                n = reg - 1
                if cond == 2:
                    self.x = 1
                else:
                    self.y = 1
                self.t_next = self.emu.t + n * (1 + delay) * self.div
                self.executed += n
                return
        if self._execute(ins):
            self.executed += 1
            self.t_next = self.emu.t + (1 + delay) * self.div

    def _src(self, s):
        e = self.emu
        if s == 0:
            return sum(e.level[self.in_base + i] << i for i in range(min(32, 30 - self.in_base)))
        return {1: self.x, 2: self.y, 3: 0, 6: self.isr, 7: self.osr}[s]

    def _write_pins(self, base, count, value):
        for i in range(count):
            self.emu.set_pin(base + i, (value >> i) & 1)

    def _execute(self, ins, from_exec=False):
        """Run one instruction; False if it stalls (the PC stays)."""
        op = ins >> 13
        e = self.emu
        if op == 0:                                   # JMP
            cond, addr = (ins >> 5) & 7, ins & 0x1F
            if cond == 0:
                take = True
            elif cond == 1:
                take = self.x == 0
            elif cond == 2:
                take = self.x != 0
                self.x = (self.x - 1) & M32
            elif cond == 3:
                take = self.y == 0
            elif cond == 4:
                take = self.y != 0
                self.y = (self.y - 1) & M32
            elif cond == 5:
                take = self.x != self.y
            elif cond == 6:
                take = e.level[self.jmp_pin] == 1
            else:
                take = self.osr_count < self.prog.pull_thresh
            if take:
                self.pc = addr
            else:
                self._advance_pc()
            return True
        if op == 1:                                   # WAIT
            pol, src, idx = (ins >> 7) & 1, (ins >> 5) & 3, ins & 0x1F
            pin = idx if src == 0 else (self.in_base + idx) % 32
            if src == 2:
                raise NotImplementedError("wait irq")
            if e.level[pin] != pol:
                if from_exec:
                    return False
                self._sleep("wait")
                return False
            self._advance_pc()
            return True
        if op == 2:                                   # IN
            src, n = (ins >> 5) & 7, (ins & 0x1F) or 32
            data = self._src(src) & ((1 << n) - 1)
            if self.prog.in_shiftdir == 0:            # left
                self.isr = ((self.isr << n) | data) & M32
            else:
                self.isr = ((self.isr >> n) | (data << (32 - n))) & M32
            self.isr_count = min(32, self.isr_count + n)
            self._advance_pc()
            return True
        if op == 3:                                   # OUT
            dest, n = (ins >> 5) & 7, (ins & 0x1F) or 32
            if self.prog.out_shiftdir == 1:           # right
                data = self.osr & ((1 << n) - 1)
                self.osr = self.osr >> n if n < 32 else 0
            else:
                data = (self.osr >> (32 - n)) & ((1 << n) - 1)
                self.osr = (self.osr << n) & M32
            self.osr_count = min(32, self.osr_count + n)
            if dest == 0:
                self._write_pins(self.out_base, self.prog.out_count, data)
            elif dest == 1:
                self.x = data
            elif dest == 2:
                self.y = data
            elif dest == 5:
                self.pc = data & 0x1F
                return True
            elif dest == 6:
                self.isr, self.isr_count = data, n
            elif dest != 3:
                raise NotImplementedError(f"out dest {dest}")
            self._advance_pc()
            return True
        if op == 4:                                   # PUSH / PULL
            is_pull, ifx, block = (ins >> 7) & 1, (ins >> 6) & 1, (ins >> 5) & 1
            if is_pull:
                if ifx and self.osr_count < self.prog.pull_thresh:
                    self._advance_pc()
                    return True
                if self.tx:
                    self.osr = self.tx.popleft()
                    self.osr_count = 0
                elif block:
                    if from_exec:
                        return False
                    self._sleep("pull")
                    return False
                else:
                    self.osr, self.osr_count = self.x, 0
            else:
                if ifx and self.isr_count < self.prog.push_thresh:
                    self._advance_pc()
                    return True
                if len(self.rx) >= 4:
                    if block:
                        if from_exec:
                            return False
                        self._sleep("push")
                        return False
                else:
                    self.rx.append(self.isr)
                self.isr, self.isr_count = 0, 0
            self._advance_pc()
            return True
        if op == 5:                                   # MOV
            dest, mop, src = (ins >> 5) & 7, (ins >> 3) & 3, ins & 7
            v = self._src(src)
            if mop == 1:
                v = ~v & M32
            elif mop == 2:
                v = int(f"{v:032b}"[::-1], 2)
            if dest == 0:
                self._write_pins(self.out_base, self.prog.out_count, v)
            elif dest == 1:
                self.x = v
            elif dest == 2:
                self.y = v
            elif dest == 5:
                self.pc = v & 0x1F
                return True
            elif dest == 6:
                self.isr, self.isr_count = v, 0
            elif dest == 7:
                self.osr, self.osr_count = v, 0
            else:
                raise NotImplementedError(f"mov dest {dest}")
            self._advance_pc()
            return True
        if op == 7:                                   # SET
            dest, data = (ins >> 5) & 7, ins & 0x1F
            if dest == 0:
                self._write_pins(self.set_base, self.prog.set_count, data)
            elif dest == 1:
                self.x = data
            elif dest == 2:
                self.y = data
            else:
                raise NotImplementedError(f"set dest {dest}")
            self._advance_pc()
            return True
        raise NotImplementedError(f"opcode {ins:#06x}")
