"""RP2040 axis HAL: PIO step/dir output with hardware pulse counting, limit inputs,
the SSI absolute encoder, the drive's alarm output and its torque monitor.

Implements the firmware's per-axis HAL duck type (``set_rate``, ``count``,
``limit_pos``, ``limit_neg``, ``abs_code``, ``drive_alarm``, ``torque_mnm``),
exactly as ``sim/hal.py`` does on simulated hardware.

Pulse accounting.  ``set_rate`` is called once per control tick (Axis.tick);
it advances an exact NCO (axis/nco.py) by one nominal tick and hands the whole
pulses due to the ``step_burst`` PIO program as one burst spread evenly over
``BURST_SHARE_PCT`` % of the tick, so a burst has ended before the next one is
queued.  Pulses that cannot be queued (TX FIFO full after a late tick) are
carried to the next tick, never dropped.  ``count`` does not trust that
bookkeeping: it samples the ``step_count`` state machine, which counts the
Step pin's actual rising edges with the Dir pin's sign — so the machine
counter X is the count of pulses that really left the pin (seed 000 §4.1).
Average rate resolution: the NCO's 1/65536 Hz; pulse spacing quantised to
2 PIO cycles (0.2 us); timing jitter within a tick below one pulse period.

No allocation after construction: every value on these paths is a small int,
the PIO registers' addresses are bound once, samples are 16 bits wide.
"""

import machine
import rp2
from time import ticks_diff, ticks_ms

from axis.nco import Nco
import hal_rp2_pio as P

PIO0_BASE = 0x50200000
PIO1_BASE = 0x50300000
SM0_INSTR = 0x0D8               # SMx_INSTR = base + 0x0D8 + 0x18 * x (RP2040 datasheet 3.7)
SM_STRIDE = 0x18
BURST_SHARE_PCT = 90            # a burst uses at most this share of the tick
SYS_HZ = 125_000_000


def instr_address(sm_id):
    base = PIO0_BASE if sm_id < 4 else PIO1_BASE
    return base + SM0_INSTR + SM_STRIDE * (sm_id & 3)


class Debounced:
    """A limit or alarm input, debounced in time: a change is accepted once the raw
    level has been stable for assert_ms (becoming active) or release_ms (inactive).
    Wire limit switches normally closed with active_high=True: a cut wire then
    reads as 'at the limit' (fail safe)."""

    def __init__(self, pin_no, active_high, assert_ms, release_ms, pull=None):
        self.pin = machine.Pin(pin_no, machine.Pin.IN, pull)
        self.active_high = 1 if active_high else 0
        self.assert_ms = assert_ms
        self.release_ms = release_ms
        self.raw = self._read()
        self.state = self.raw           # power-on: believe the input at once
        self.changed_ms = ticks_ms()

    def _read(self):
        return 1 if self.pin.value() == self.active_high else 0

    def active(self):
        raw = 1 if self.pin.value() == self.active_high else 0
        if raw == self.state and raw == self.raw:
            return raw                  # steady (nearly every tick): no clock read
        now_ms = ticks_ms()
        if raw != self.raw:
            self.raw = raw
            self.changed_ms = now_ms
        elif raw != self.state:
            need = self.assert_ms if raw else self.release_ms
            if ticks_diff(now_ms, self.changed_ms) >= need:
                self.state = raw
        return self.state


class IndexSensor:
    """A PEC index sensor (a Hall sensor and a magnet on the worm shaft): ``edge()`` is True
    once per debounced rising edge, polled every control tick (the magnet passes in far
    more than one tick).  None of it is needed without a sensor: the PEC phase comes from
    the pulse count (docs/pec.md)."""

    def __init__(self, pin_no, active_high=True):
        self.input = Debounced(pin_no, active_high, 2, 20, machine.Pin.PULL_UP)
        self.last = self.input.state

    def edge(self):
        s = self.input.active()
        rising = s == 1 and self.last == 0
        self.last = s
        return rising


class SsiEncoder:
    """Absolute encoder over SSI, read with the hardware SPI (clock idles high,
    data sampled on the rising edge): ``bits`` data bits after ``lead`` leading
    clocks, MSB first, optionally Gray coded."""

    def __init__(self, spi_id, sck, miso, bits, lead=1, gray=True, baud=500_000, mosi=None, reclaim_mosi=False):
        # mosi: the TX pin machine.SPI claims whatever (the port's default if left out, another
        # signal's pin on this board); reclaim_mosi: give it back to SIO as an input at once
        if mosi is None:                  # the port's default TX pin is taken: know what it is
            self.spi = machine.SPI(spi_id, baudrate=baud, polarity=1, phase=1, bits=8,
                                   sck=machine.Pin(sck), miso=machine.Pin(miso))
        else:
            self.spi = machine.SPI(spi_id, baudrate=baud, polarity=1, phase=1, bits=8,
                                   sck=machine.Pin(sck), mosi=machine.Pin(mosi), miso=machine.Pin(miso))
        if mosi is not None and reclaim_mosi:
            machine.Pin(mosi, machine.Pin.IN)
        self.buf = bytearray(4)
        self.bits = bits
        self.shift = 32 - lead - bits
        self.mask = (1 << bits) - 1
        self.gray = gray

    def read(self):
        b = self.buf
        self.spi.readinto(b, 0xFF)
        hi = (b[0] << 8) | b[1]                 # 16-bit halves: every value a small int
        lo = (b[2] << 8) | b[3]
        s = self.shift
        if s >= 16:
            v = hi >> (s - 16)
        else:
            v = ((hi << (16 - s)) | (lo >> s))
        v &= self.mask
        if self.gray:                            # Gray -> binary: v ^= v >> 1 ^ v >> 2 ...
            sh = 1
            while sh < self.bits:
                v ^= v >> sh
                sh <<= 1
        return v


class PioStepAxis:
    def __init__(self, sm_step, sm_count, step_pin, dir_pin, tick_us, max_hz, min_pulse_us=3,
                 dir_setup_us=5, dir_invert=False, limit_pos=None, limit_neg=None, alarm=None,
                 encoder=None, torque_adc=None, torque_full_mnm=0, index=None):
        self.tick_us = tick_us
        self.nco = Nco()
        self.backlog = 0                        # signed pulses owed to the output
        self.dir_pos = 0 if dir_invert else 1   # DIR level for positive motion
        self.count_sign = -1 if dir_invert else 1
        step = machine.Pin(step_pin, machine.Pin.OUT, value=0)
        dirp = machine.Pin(dir_pin, machine.Pin.OUT, value=0)
        cycles_per_us = P.STEP_SM_HZ // 1_000_000
        self.setup_loops = max(0, dir_setup_us * cycles_per_us - P.SETUP_OVERHEAD)
        self.d_min = max(0, min_pulse_us * cycles_per_us - 2)          # STEP high = D + 2 cycles
        tick_cycles = tick_us * cycles_per_us
        self.budget = tick_cycles * BURST_SHARE_PCT // 100 - 2 * self.setup_loops - 8
        self.max_per_tick = self.budget // (2 * self.d_min + P.STEP_OVERHEAD)
        if max_hz * tick_us // 1_000_000 + 1 > self.max_per_tick:
            raise ValueError("max_hz too high for min_pulse_us at this tick")
        self.gen = rp2.StateMachine(sm_step, P.step_burst, freq=P.STEP_SM_HZ,
                                    sideset_base=step, out_base=dirp)
        self.cnt = rp2.StateMachine(sm_count, P.step_count, freq=SYS_HZ, in_base=step, jmp_pin=dirp)
        # S (the DIR setup/hold loop count) lives in the generator's ISR
        self.gen.put(self.setup_loops)
        self.gen.exec("pull()")
        self.gen.exec("mov(isr, osr)")
        self.cnt.exec("set(x, 0)")
        self.instr = instr_address(sm_count)
        self.raw = 0
        self.total = 0
        self.cnt.active(1)
        self.gen.active(1)
        self.lim_pos = limit_pos
        self.lim_neg = limit_neg
        self.alarm = alarm
        self.encoder = encoder
        self.torque_adc = torque_adc
        self.torque_full_mnm = torque_full_mnm
        self.index_sensor = index

    def release(self):
        """Stop the step generator and the counter (maintenance stop, the axis at rest)."""
        self.gen.active(0)
        self.cnt.active(0)

    # ---- pulses ----

    def set_rate(self, hz, frac, den):
        nco = self.nco
        nco.set_rate(hz, frac, den)
        before = nco.count
        nco.advance(self.tick_us)
        n = nco.count - before + self.backlog
        self.backlog = 0
        if n == 0:
            return
        if self.gen.tx_fifo() > 2:              # no room for a burst's two words: carry, never block
            self.backlog = n
            return
        a = n if n > 0 else -n
        if a > self.max_per_tick:
            self.backlog = n - self.max_per_tick if n > 0 else n + self.max_per_tick
            a = self.max_per_tick
        d = (self.budget // a - P.STEP_OVERHEAD) >> 1
        if d < self.d_min:
            d = self.d_min
        level = self.dir_pos if n > 0 else 1 - self.dir_pos
        self.gen.put(((a - 1) << 1) | level)
        self.gen.put(d)

    def count(self):
        """Pulses that left the Step pin, signed: sampled from the counting state machine."""
        m = machine.mem32
        m[self.instr] = P.COUNT_SAMPLE_IN
        m[self.instr] = P.COUNT_SAMPLE_PUSH
        raw = self.cnt.get()
        delta = (raw - self.raw) & 0xFFFF
        if delta >= 0x8000:
            delta -= 0x10000
        self.raw = raw
        self.total += delta * self.count_sign
        return self.total

    # ---- inputs ----

    def limit_pos(self):
        return self.lim_pos is not None and self.lim_pos.active() == 1

    def limit_neg(self):
        return self.lim_neg is not None and self.lim_neg.active() == 1

    def drive_alarm(self):
        return self.alarm is not None and self.alarm.active() == 1

    def abs_code(self):
        return self.encoder.read() if self.encoder is not None else 0

    def index(self):
        return self.index_sensor is not None and self.index_sensor.edge()

    def torque_mnm(self):
        if self.torque_adc is None:
            return 0
        # the drive's monitor output: 0..3.3 V for -full..+full, mid-scale = 0
        return ((self.torque_adc.read_u16() - 32768) * self.torque_full_mnm) >> 15
