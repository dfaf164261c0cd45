# lane: cpython
"""A stand-in for MicroPython's ``rp2`` module: the ``asm_pio`` assembler with
MicroPython's DSL semantics (the decorated function runs with the instruction
names as its globals), encoding to RP2040 opcodes (datasheet 3.4), and a
``StateMachine`` that runs the program on the emulator in pio_emu.py.

The encoding is checked against adafruit_pioasm (a real, independent PIO
assembler) in test_hal_rp2.py, so a mistake here cannot hide one in the HAL.
"""

import pio_emu


class PIO:
    IN_LOW, IN_HIGH, OUT_LOW, OUT_HIGH = 0, 1, 2, 3
    SHIFT_LEFT, SHIFT_RIGHT = 0, 1
    JOIN_NONE, JOIN_TX, JOIN_RX = 0, 1, 2


class Program:
    def __init__(self, name, code, wrap_target, wrap, sideset_count, kw):
        self.name, self.code, self.wrap_target, self.wrap = name, code, wrap_target, wrap
        self.sideset_count = sideset_count
        self.out_count = _count(kw.get("out_init"))
        self.set_count = _count(kw.get("set_init"))
        self.out_shiftdir = kw.get("out_shiftdir", 0)
        self.in_shiftdir = kw.get("in_shiftdir", 0)
        self.pull_thresh = kw.get("pull_thresh", 32)
        self.push_thresh = kw.get("push_thresh", 32)
        self.autopull = kw.get("autopull", False)
        self.autopush = kw.get("autopush", False)


def _count(init):
    if init is None:
        return 0
    return len(init) if isinstance(init, tuple) else 1


class _Instr:
    def __init__(self, asm, op, fields, label=None, cond=None):
        self.asm, self.op, self.fields, self.label = asm, op, fields, label
        self.side_v = 0
        self.delay_v = 0

    def side(self, v):
        self.side_v = v
        return self

    def delay(self, n):
        self.delay_v = n
        return self

    def __getitem__(self, n):
        return self.delay(n)


class _Asm:
    SRC = {"pins": 0, "x": 1, "y": 2, "null": 3, "status": 5, "isr": 6, "osr": 7}
    OUT_DEST = {"pins": 0, "x": 1, "y": 2, "null": 3, "pindirs": 4, "pc": 5, "isr": 6, "exec": 7}
    MOV_DEST = {"pins": 0, "x": 1, "y": 2, "exec": 4, "pc": 5, "isr": 6, "osr": 7}
    SET_DEST = {"pins": 0, "x": 1, "y": 2, "pindirs": 4}
    COND = {None: 0, "not_x": 1, "x_dec": 2, "not_y": 3, "y_dec": 4, "x_not_y": 5, "pin": 6, "not_osre": 7}

    def __init__(self, sideset_count):
        self.ss = sideset_count
        self.instrs = []
        self.labels = {}
        self.wrap_target = 0
        self.wrap_at = None

    def add(self, op, fields, label=None):
        i = _Instr(self, op, fields, label)
        self.instrs.append(i)
        return i

    def names(self):
        a = self

        def inv(x):
            return ("invert", x)

        def rev(x):
            return ("reverse", x)

        def jmp(cond, label=None):
            if label is None:
                cond, label = None, cond
            return a.add(0, a.COND[cond] << 5, label)

        def wait(pol, src, idx):
            s = {"gpio": 0, "pin": 1, "irq": 2}[src]
            return a.add(1, (pol << 7) | (s << 5) | idx)

        def in_(src, n):
            return a.add(2, (a.SRC[src] << 5) | (n & 31))

        def out(dest, n):
            return a.add(3, (a.OUT_DEST[dest] << 5) | (n & 31))

        def push(*flags):
            iffull = 1 if "iffull" in flags else 0
            block = 0 if "noblock" in flags else 1
            return a.add(4, (iffull << 6) | (block << 5))

        def pull(*flags):
            ifempty = 1 if "ifempty" in flags else 0
            block = 0 if "noblock" in flags else 1
            return a.add(4, 0x80 | (ifempty << 6) | (block << 5))

        def mov(dest, src):
            op = 0
            if isinstance(src, tuple):
                op = {"invert": 1, "reverse": 2}[src[0]]
                src = src[1]
            return a.add(5, (a.MOV_DEST[dest] << 5) | (op << 3) | a.SRC[src])

        def set_(dest, data):
            return a.add(7, (a.SET_DEST[dest] << 5) | (data & 31))

        def nop():
            return mov("y", "y")

        def label(name):
            a.labels[name] = len(a.instrs)

        def wrap_target():
            a.wrap_target = len(a.instrs)

        def wrap():
            a.wrap_at = len(a.instrs) - 1

        g = {"jmp": jmp, "wait": wait, "in_": in_, "out": out, "push": push, "pull": pull, "mov": mov,
             "set": set_, "nop": nop, "label": label, "wrap_target": wrap_target, "wrap": wrap,
             "invert": inv, "reverse": rev}
        for n in ("pins", "x", "y", "null", "isr", "osr", "status", "pindirs", "pc", "exec", "gpio", "pin",
                  "irq", "block", "noblock", "iffull", "ifempty", "not_x", "x_dec", "not_y", "y_dec", "x_not_y",
                  "not_osre"):
            g[n] = n
        return g

    def encode(self):
        code = []
        delay_bits = 5 - self.ss
        for i in self.instrs:
            if i.delay_v >= (1 << delay_bits) or i.delay_v < 0:
                raise ValueError(f"delay {i.delay_v} does not fit {delay_bits} bits")
            if not 0 <= i.side_v < (1 << self.ss):
                raise ValueError(f"side value {i.side_v} does not fit {self.ss} bits")
            ds = (i.side_v << delay_bits) | i.delay_v
            f = i.fields
            if i.label is not None:
                f |= self.labels[i.label]
            code.append((i.op << 13) | (ds << 8) | f)
        return code


def asm_pio(**kw):
    ss_init = kw.get("sideset_init")
    ss = _count(ss_init)

    def deco(fn):
        asm = _Asm(ss)
        g = fn.__globals__
        saved = dict(g)
        g.clear()
        g.update(asm.names())               # MicroPython's semantics: the DSL names are the globals
        try:
            fn()
        finally:
            g.clear()
            g.update(saved)
        code = asm.encode()
        wrap = asm.wrap_at if asm.wrap_at is not None else len(code) - 1
        return Program(fn.__name__, code, asm.wrap_target, wrap, ss, kw)
    return deco


class StateMachine:
    """Records its configuration and runs the program on the current emulator."""

    def __init__(self, sm_id, prog, freq=-1, *, in_base=None, out_base=None, set_base=None, jmp_pin=None,
                 sideset_base=None, in_shiftdir=None, out_shiftdir=None, push_thresh=None, pull_thresh=None):
        emu = pio_emu.current()
        pin = lambda p: None if p is None else p.id   # noqa: E731  (a one-line local helper)
        self.sm_id, self.prog, self.freq = sm_id, prog, freq
        self.config = dict(in_base=pin(in_base), out_base=pin(out_base), set_base=pin(set_base),
                           jmp_pin=pin(jmp_pin), sideset_base=pin(sideset_base))
        self.emu_sm = emu.add_sm(sm_id, prog, freq if freq > 0 else emu.sys_hz, **self.config)
        import fake_machine
        pio = "PIO0" if sm_id < 4 else "PIO1"      # out, set and side-set pins become the PIO's
        for base, n in ((sideset_base, max(1, prog.sideset_count)), (out_base, 1), (set_base, 1)):
            if base is not None:
                for k in range(n):
                    fake_machine.FUNCTIONS[base.id + k] = pio

    def active(self, v=None):
        if v is not None:
            self.emu_sm.active = bool(v)
        return self.emu_sm.active

    def put(self, value, shift=0):
        self.emu_sm.cpu_put(value >> shift)

    def get(self, buf=None, shift=0):
        return self.emu_sm.cpu_get() >> shift

    def tx_fifo(self):
        return len(self.emu_sm.tx)

    def rx_fifo(self):
        return len(self.emu_sm.rx)

    def exec(self, instr):
        self.emu_sm.exec_now(assemble_one(instr, self.prog.sideset_count))


def assemble_one(text, sideset_count=0):
    """One instruction written as MicroPython's StateMachine.exec takes it, e.g. "mov(isr, osr)"."""
    asm = _Asm(sideset_count)
    g = asm.names()
    eval(text, {"__builtins__": {}}, g)
    return asm.encode()[0]
