"""Allocation-free test doubles for firmware tests (run under CPython and MicroPython).

FakeClock gives MicroPython ticks semantics on a counter the test moves;
FakeHal is an axis HAL whose pulse engine is an exact NCO driven by that
clock (the firmware's own Nco stands in for the hardware here; the CPython
simulator's engine is an independent implementation).
"""

from axis.nco import Nco

# 2**30 itself is not a MicroPython small int: arithmetic uses MASK = 2**30 - 1
MASK = (1 << 30) - 1
HALF = 1 << 29


class Lcg:
    """Tiny deterministic generator (MicroPython has no full `random`)."""

    def __init__(self, seed):
        self.s = seed

    def below(self, n):
        self.s = (self.s * 1103515245 + 12345) & 0x7FFFFFFF
        return (self.s >> 8) % n


def ticks_diff(a, b):
    d = (a - b) & MASK
    if d >= HALF:
        d = d - MASK - 1
    return d


class FakeClock:
    """ticks_us() of a board, wrapping at 2**30 like MicroPython's."""

    def __init__(self, start_us=MASK - 5000000):
        self.now = start_us

    def advance(self, dt_us):
        n = self.now - MASK + dt_us          # stays a small int near the wrap
        if n > 0:
            n = n - 1
        else:
            n = n + MASK
        self.now = n


class FakeHal:
    def __init__(self, code=0):
        self.nco = Nco()
        self.code = code
        self.pos = False
        self.neg = False
        self.alarm = False
        self.torque = 90

    def set_rate(self, hz, frac, den):
        self.nco.set_rate(hz, frac, den)

    def count(self):
        return self.nco.count

    def advance(self, dt_us):
        self.nco.advance(dt_us)

    def limit_pos(self):
        return self.pos

    def limit_neg(self):
        return self.neg

    def abs_code(self):
        return self.code

    def drive_alarm(self):
        return self.alarm

    def torque_mnm(self):
        return self.torque


def make_mount(calibrated=True, altaz=False):
    """A Mount on fake hardware (equatorial or alt-az profiles); optionally marked calibrated at
    X = 90 deg."""
    import profiles as profile
    from mount import Mount
    ra_hal = FakeHal()
    dec_hal = FakeHal()
    if altaz:
        m = Mount(profile.AZ_DEFAULT, profile.ALT_DEFAULT, ra_hal, dec_hal, ticks_diff)
    else:
        m = Mount(profile.RA_DEFAULT, profile.DEC_DEFAULT, ra_hal, dec_hal, ticks_diff)
    if calibrated:
        for ax in (m.ra, m.dec):
            ax.calibrated = True
            ax.mode = 2          # codes.MODE_IDLE
            ax.x_offset = ax.cfg.x_rev // 4
            ax.x = ax.x_offset
    return m, ra_hal, dec_hal


def tracking_mount(altaz=False):
    """A calibrated mount with its clock set, tracking for 0.5 s: (mount, clock, hals)."""
    m, ra_hal, dec_hal = make_mount(altaz=altaz)
    clock = FakeClock()
    m.tick(clock.now)
    m.set_ut1(9843, 64800000, 122457600)
    assert m.set_tracking(True) == 0
    hals = (ra_hal, dec_hal)
    step(m, clock, hals, 50)
    assert m.ra.mode == 4                # codes.MODE_TRACKING
    return m, clock, hals


def step(m, clock, hals, n, dt_us=10000):
    for _ in range(n):
        clock.advance(dt_us)
        for h in hals:
            h.advance(dt_us)
        m.tick(clock.now)


class FakeUart:
    """Bytes the host sends go in with feed(); what the board writes collects in sent."""

    def __init__(self):
        self.inbox = bytearray()
        self.sent = []

    def feed(self, data):
        self.inbox.extend(data)

    def any(self):
        return len(self.inbox)

    def readinto(self, buf):
        k = min(len(buf), len(self.inbox))
        for i in range(k):
            buf[i] = self.inbox[i]
        self.inbox = self.inbox[k:]
        return k

    def write(self, buf):
        self.sent.append(bytes(buf))
        return len(buf)


class MemFs:
    """In-memory flash for config_store; fail_after cuts a write short (power cut)."""

    def __init__(self):
        self.files = {}
        self.fail_after = None

    def read(self, name):
        return self.files.get(name)

    def write(self, name, data):
        if self.fail_after is not None:
            self.files[name] = bytes(data[:self.fail_after])
            self.fail_after = None
            raise OSError(5)          # power lost mid-write
        self.files[name] = bytes(data)


def make_link(unit_id=1, baud=115200):
    """Mount + Link on fake hardware and a fake UART; returns (mount, link, uart, clock, hals)."""
    import profiles
    from config_store import ConfigStore
    from link import Link
    m, ra_hal, dec_hal = make_mount()
    clock = FakeClock()
    uart = FakeUart()
    store = ConfigStore(MemFs())
    link = Link(m, uart, store, profiles.RA_DEFAULT, profiles.DEC_DEFAULT, unit_id, baud,
                lambda: clock.now, ticks_diff)
    m.tick(clock.now)
    return m, link, uart, clock, (ra_hal, dec_hal)


def words(*vals):
    """16-bit register values as the big-endian bytes a Modbus write carries."""
    b = bytearray()
    for v in vals:
        b.append((v >> 8) & 0xFF)
        b.append(v & 0xFF)
    return b


def cmd(link, code, *args):
    """Write a command's arguments, then its code, through the register bank: (exception, result)."""
    import regmap as R
    bank = link.bank
    exc = bank.write_regs(R.HR_ARG0, len(args), words(*args), 0) if args else 0
    assert exc == 0
    return bank.write_regs(R.HR_CMD, 1, words(code), 0), bank.last_result
