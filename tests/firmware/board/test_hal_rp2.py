# lane: cpython
"""The RP2040 HAL without a board: its PIO programs assembled (and checked against
adafruit_pioasm), run cycle by cycle on an emulated RP2040, its waveforms
measured against the servo driver's timing, its pulse count against the edges
that really left the pin, and its pins, UART, watchdog and boot path as
configured.  A wrong program, clock divider, pin or formula fails here."""

import math
from fractions import Fraction

import fake_machine
import pytest

STEP, DIR = 3, 4
TICK_US = 10_000


def asm_text_step_burst():
    """The generator in pioasm syntax: a second, independent transcription."""
    return """
.side_set 1
.wrap_target
    pull block        side 0
    out pins, 1       side 0
    out x, 31         side 0
    mov y, isr        side 0
setup:
    jmp y-- setup     side 0
    pull block        side 0
pulse:
    mov y, osr        side 1
high:
    jmp y-- high      side 1
    mov y, osr        side 0
low:
    jmp y-- low       side 0
    jmp x-- pulse     side 0
    mov y, isr        side 0
hold:
    jmp y-- hold      side 0
.wrap
"""


def asm_text_step_count():
    return """
.wrap_target
    wait 1 pin 0
    jmp pin up
    jmp x-- rearm
    jmp rearm
up:
    mov y, ~x
    jmp y-- inc
inc:
    mov x, ~y
rearm:
    wait 0 pin 0
.wrap
"""


def test_programs_match_an_independent_assembler(emu):
    import adafruit_pioasm
    import hal_rp2_pio as P
    for prog, text in ((P.step_burst, asm_text_step_burst()), (P.step_count, asm_text_step_count())):
        ref = adafruit_pioasm.Program(text)
        assert prog.code == list(ref.assembled), prog.name
        assert prog.wrap_target == ref.pio_kwargs.get("wrap_target", 0)
        assert prog.wrap == ref.pio_kwargs.get("wrap", len(prog.code) - 1)
    # both axes' four programs share PIO0's 32-word instruction memory (the same two programs)
    assert len(P.step_burst.code) + len(P.step_count.code) <= 32
    # the sampling opcodes the CPU writes to SMx_INSTR
    assert adafruit_pioasm.assemble("in x, 16")[0] == P.COUNT_SAMPLE_IN
    assert adafruit_pioasm.assemble("push block")[0] == P.COUNT_SAMPLE_PUSH


def make_axis(**kw):
    import hal_rp2_axis
    args = dict(tick_us=TICK_US, max_hz=65535, min_pulse_us=3, dir_setup_us=5)
    args.update(kw)
    return hal_rp2_axis.PioStepAxis(0, 1, STEP, DIR, **args)


def run_ticks(emu, ax, rates, counts=None):
    """Call set_rate once per tick (as Axis.tick does) and let the PIO run the tick."""
    for hz, frac, den in rates:
        ax.set_rate(hz, frac, den)
        emu.run_us(TICK_US)
        if counts is not None:
            counts.append(ax.count())


def signed_edges(emu, dir_pos=1, since=0, until=None):
    """Rising STEP edges, +1 when DIR was at its positive level, from the GPIO log alone."""
    level_dir = 0
    n = 0
    for t, p, v in emu.log:
        if until is not None and t > until:
            break
        if p == DIR:
            level_dir = v
        elif p == STEP and v == 1 and t >= since:
            n += 1 if level_dir == dir_pos else -1
    return n


def waveform(emu):
    """(rise times, fall times, DIR change times) in us."""
    us = emu.t_to_us
    rises = [us(t) for t, p, v in emu.log if p == STEP and v == 1]
    falls = [us(t) for t, p, v in emu.log if p == STEP and v == 0]
    dirs = [us(t) for t, p, v in emu.log if p == DIR]
    return rises, falls, dirs


def expected_per_tick(hz, frac, den, ticks):
    r = Fraction(hz * den + frac, den)
    return [math.floor(r * TICK_US * (k + 1) / 1_000_000) - math.floor(r * TICK_US * k / 1_000_000)
            for k in range(ticks)]


@pytest.mark.parametrize("rate", [(100, 0, 1), (100, 1, 3), (-3000, 1, 2), (65535, 0, 1), (70, 0, 1)])
def test_pulses_per_tick_and_timing(emu, rate):
    hz, frac, den = rate
    ax = make_axis()
    ticks = 6
    run_ticks(emu, ax, [rate] * ticks)
    rises, falls, dirs = waveform(emu)
    want = expected_per_tick(hz, frac, den, ticks)
    sign = 1 if hz >= 0 else -1
    for k in range(ticks):                       # each tick's pulses leave within that tick
        lo, hi = k * TICK_US, (k + 1) * TICK_US
        n = sum(1 for r in rises if lo <= r < hi)
        assert n == abs(want[k]), (k, n, want[k])
        inside = [r for r in rises if lo <= r < hi]
        if len(inside) >= 2:                     # evenly spread over at most 90 % of the tick
            gaps = [b - a for a, b in zip(inside, inside[1:])]
            assert max(gaps) - min(gaps) < 1e-6
            assert gaps[0] * len(inside) <= 0.9 * TICK_US + 1e-6
            assert gaps[0] * len(inside) >= 0.9 * TICK_US - 2 * gaps[0]
    highs = [f - r for r, f in zip(rises, falls)]
    lows = [r - f for f, r in zip(falls, rises[1:])]
    assert min(highs) >= 3.0 and (not lows or min(lows) >= 3.0)      # min_pulse_us
    for r in rises:                              # DIR setup and hold around every STEP edge
        before = [d for d in dirs if d <= r]
        after = [d for d in dirs if d > r]
        if before:
            assert r - before[-1] >= 5.0
        if after:
            assert after[0] - r >= 5.0
    assert ax.count() == sum(want) == signed_edges(emu) * 1
    assert sign * ax.count() >= 0


def test_count_follows_reversals_and_16_bit_wrap(emu):
    ax = make_axis()
    seq = [(65535, 0, 1)] * 101 + [(-20000, 0, 1)] * 5 + [(0, 0, 1)] * 2 + [(-1, 0, 1)] * 3 + [(123, 45, 67)] * 4
    counts = []
    run_ticks(emu, ax, seq, counts)
    assert counts[100] == signed_edges(emu, until=emu.us_to_t(101 * TICK_US)) == 65535 * 101 // 100
    assert counts[-1] == signed_edges(emu)
    exact = Fraction(0)
    for hz, frac, den in seq:
        exact += Fraction(hz * den + frac, den) * TICK_US / 1_000_000
    assert abs(counts[-1] - exact) <= 1          # the NCO carries every remainder


def test_inverted_direction(emu):
    ax = make_axis(dir_invert=True)
    run_ticks(emu, ax, [(500, 0, 1)] * 3)
    assert ax.count() == 15
    assert signed_edges(emu, dir_pos=0) == 15    # DIR low for positive motion


def test_a_late_loop_never_blocks_and_loses_nothing(emu):
    ax = make_axis()
    for _ in range(5):                           # five ticks' calls with no time between them
        ax.set_rate(1000, 0, 1)
    assert ax.gen.tx_fifo() <= 4
    assert ax.backlog != 0
    run_ticks(emu, ax, [(1000, 0, 1)] * 6)
    emu.run_us(3 * TICK_US)
    ax.set_rate(0, 0, 1)
    emu.run_us(2 * TICK_US)
    assert ax.count() == signed_edges(emu) == 110   # 11 ticks of 10 ms at 1 kHz, none lost


def test_rate_beyond_the_pulse_width_budget_is_refused(emu):
    with pytest.raises(ValueError):
        make_axis(min_pulse_us=100)              # 65535 Hz cannot have 100 us pulses


# ---- inputs ----

def test_limit_input_debounce(emu):
    import hal_rp2_axis
    emu.set_pin(7, 0)
    lim = hal_rp2_axis.Debounced(7, True, 2, 50)
    assert fake_machine.Pin.registry[7].mode == fake_machine.Pin.IN
    assert lim.active() == 0
    emu.set_pin(7, 1)                            # the switch opens (NC wiring: active high)
    assert lim.active() == 0
    emu.run_us(1000)
    assert lim.active() == 0                     # 1 ms: not yet
    emu.run_us(1500)
    assert lim.active() == 1                     # stable 2.5 ms: active
    for _ in range(10):                          # chatter: never 50 ms low in a row
        emu.set_pin(7, 0)
        emu.run_us(20_000)
        assert lim.active() == 1
        emu.set_pin(7, 1)
        emu.run_us(1000)
        assert lim.active() == 1
    emu.set_pin(7, 0)
    lim.active()
    emu.run_us(51_000)
    assert lim.active() == 0                     # released after 50 ms stable


def ssi_stream(code, bits, lead=1, gray=True):
    g = code ^ (code >> 1) if gray else code
    word = [1] * lead + [(g >> (bits - 1 - i)) & 1 for i in range(bits)]
    return lambda n: (word + [0] * n)[:n]


@pytest.mark.parametrize("gray", [True, False])
def test_ssi_encoder(emu, gray):
    import hal_rp2_axis
    enc = hal_rp2_axis.SsiEncoder(0, 18, 16, 12, gray=gray)
    spi = fake_machine.SPI.instances[0]
    assert spi.cfg["polarity"] == 1 and spi.cfg["phase"] == 1 and spi.cfg["sck"] == 18 and spi.cfg["miso"] == 16
    for code in (0, 1, 2, 3, 1000, 2047, 2048, 4094, 4095):
        spi.stream = ssi_stream(code, 12, gray=gray)
        assert enc.read() == code


def test_drive_alarm_and_torque(emu):
    import hal_rp2_axis
    alarm = hal_rp2_axis.Debounced(11, True, 2, 50)
    adc = fake_machine.ADC(26)
    ax = make_axis(alarm=alarm, torque_adc=adc, torque_full_mnm=3820)
    assert not ax.drive_alarm()
    emu.set_pin(11, 1)
    ax.drive_alarm()
    emu.run_us(3000)
    assert ax.drive_alarm()
    fake_machine.ADC.values[26] = 32768 + 16384  # half of the positive range
    assert ax.torque_mnm() == 1910
    fake_machine.ADC.values[26] = 0
    assert ax.torque_mnm() == -3820


def test_rs485_driver_enable(emu):
    import hal_rp2
    u = hal_rp2.Rs485Uart(0, 115200, 0, 1, 2)
    cfg = fake_machine.UART.instances[0].cfg
    assert (cfg["baudrate"], cfg["tx"], cfg["rx"], cfg["bits"], cfg["stop"]) == (115200, 0, 1, 8, 1)
    assert emu.level[2] == 0                     # receiving
    u.write(b"\x01" * 20)                        # 20 bytes: 1.74 ms on the wire
    assert emu.level[2] == 1
    u.poll()
    assert emu.level[2] == 1                     # still sending: the bus stays ours
    # a one-shot hard timer for the wire time, in microseconds, not the next loop pass
    t = fake_machine.Timer.instances[-1]
    assert t.mode == fake_machine.Timer.ONE_SHOT and t.hard and t.tick_hz == 1_000_000
    lead = hal_rp2.RS485_LEAD_US                     # the IRQ's latency, allowed for
    assert 20 * 86 - lead <= t.period <= 20 * 88 - lead   # 10 bits a byte at 115200 baud
    emu.run_us(t.period)                             # the timer fires before the last stop bit ...
    t0 = emu.t
    t.fire()                                         # ... and the callback waits on the busy flag
    assert emu.level[2] == 0 and u.late_releases == 0
    waited_us = (emu.t - t0) / emu.us_to_t(1)
    assert lead - 10 <= waited_us <= lead + 10       # released at the end, not a character later


def test_the_io_expander_reads_the_st4_port_and_hand_pad_active_low(emu):
    """The MCP23017 of the operator inputs: all pins inputs with their pull-ups, both ports in
    one read, a pin held low reads pressed; a silent expander reads -1 and is tried again only
    once a second (IO_RETRY_TICKS reads later), then read as before."""
    import hal_rp2
    io = hal_rp2.OperatorIo()
    bus = fake_machine.I2C.instances[hal_rp2.PINS["io_i2c"]]
    assert io.read() == -1                            # nothing on the bus yet: unreachable
    chip = fake_machine.Mcp23017()
    chip.regs[0x0C] = chip.regs[0x0D] = 0            # pull-ups off after its own power-on reset
    bus.devices[hal_rp2.PINS["io_addr"]] = chip
    for _ in range(hal_rp2.IO_RETRY_TICKS):
        assert io.read() == -1                        # not asked again before its time
    assert io.read() == 0                             # set up now: nothing pressed
    assert list(chip.regs[0x00:0x02]) == [0xFF, 0xFF] and list(chip.regs[0x0C:0x0E]) == [0xFF, 0xFF]
    for pins, bits in ((0x0001, 1), (0x000C, 12), (0x0010, 16), (0x0100, 256), (0x0200, 0), (0xFFFF, 0x1FF)):
        chip.low = pins                               # GPA0 ST-4 RA+ ... GPB0 the rate key, GPB1 a spare
        assert io.read() == bits, hex(pins)
    del bus.devices[hal_rp2.PINS["io_addr"]]          # the cable pulled
    assert io.read() == -1 and io.read() == -1


# ---- the whole board ----

def test_build_uses_the_documented_pins(emu):
    import hal_rp2
    import profiles
    ra, dec, uart, services, safety, inputs = hal_rp2.build(profiles.RA_DEFAULT, profiles.DEC_DEFAULT, 115200)
    P = hal_rp2.PINS
    reg = fake_machine.Pin.registry
    for name in ("ra_step", "ra_dir", "dec_step", "dec_dir", "rs485_de", "led", "ra_enable", "dec_enable"):
        assert reg[P[name]].mode == fake_machine.Pin.OUT, name
    for name in ("ra_lim_pos", "ra_lim_neg", "dec_lim_pos", "dec_lim_neg", "ra_alarm", "dec_alarm",
                 "ra_index", "dec_index", "estop"):
        assert reg[P[name]].mode == fake_machine.Pin.IN, name
    # the drives stay off until the firmware's first tick turns them on
    assert reg[P["ra_enable"]].value() == 0 and reg[P["dec_enable"]].value() == 0
    safety.drive(0, True)
    assert reg[P["ra_enable"]].value() == 1 and reg[P["dec_enable"]].value() == 0
    assert ra.gen.config["sideset_base"] == P["ra_step"] and ra.gen.config["out_base"] == P["ra_dir"]
    assert ra.cnt.config["in_base"] == P["ra_step"] and ra.cnt.config["jmp_pin"] == P["ra_dir"]
    assert dec.gen.config["sideset_base"] == P["dec_step"] and dec.cnt.config["jmp_pin"] == P["dec_dir"]
    assert {ra.gen.sm_id, ra.cnt.sm_id, dec.gen.sm_id, dec.cnt.sm_id} == {0, 1, 2, 3}
    assert fake_machine.WDT.instances[0].timeout == hal_rp2.WATCHDOG_MS
    # the expander's bus: I2C1 on SDA 22, SCL 15 (taken over from SPI1's unused TX), fast mode
    bus = fake_machine.I2C.instances[P["io_i2c"]]
    assert (bus.cfg["sda"], bus.cfg["scl"], bus.cfg["freq"]) == (P["io_sda"], P["io_scl"], hal_rp2.IO_I2C_HZ)
    used = [v for k, v in P.items() if not k.endswith(("_id", "_spi", "_ssi_mosi", "_i2c", "_addr"))]
    assert len(used) == len(set(used)), "a GPIO is assigned twice"
    # every pin's function select, once built, is docs/wiring.md's (the rp2 port's default SPI
    # TX pins included: left out, SPI1 would take GPIO 11, the RA drive alarm)
    assert fake_machine.FUNCTIONS == wiring_functions()
    # each axis moves on its own pins
    run_ticks(emu, dec, [(200, 0, 1)] * 2)
    assert emu.edges(P["dec_step"]) and not emu.edges(P["ra_step"])


def wiring_functions() -> dict:
    """GPIO -> function, from the pin table of docs/wiring.md."""
    import os
    import re
    path = os.path.join(os.path.dirname(__file__), "..", "..", "..", "docs", "wiring.md")
    out = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"\| (\d+) \| [^|]+\| [^|]+\| [^|]+\| (\w+) \|", line)
            if m:
                out[int(m.group(1))] = m.group(2)
    assert len(out) >= 20, "the pin table of docs/wiring.md was not found"
    return out


def test_an_spi_without_its_tx_pin_takes_the_ports_default(emu):
    """What the emulated RP2040 found: machine.SPI(1, sck=, miso=) claims GPIO 11."""
    import hal_rp2_axis
    hal_rp2_axis.SsiEncoder(1, 14, 12, 12)
    assert fake_machine.FUNCTIONS[11] == "SPI"
    fake_machine.reset()
    hal_rp2_axis.SsiEncoder(1, 14, 12, 12, mosi=15)
    assert 11 not in fake_machine.FUNCTIONS and fake_machine.FUNCTIONS[15] == "SPI"


def test_ctrl_c_stops_for_maintenance_without_a_reset(emu, tmp_path, monkeypatch, capsys):
    """mpremote's Ctrl-C (make flash, make repl): the axes brake to rest, the bus is released and
    a soft timer feeds the watchdog, so the REPL - and a firmware copy - is not reset under it."""
    import runloop
    monkeypatch.chdir(tmp_path)
    emu.cpu_us_per_call = 50
    real = runloop.RunLoop.poll
    calls = [0]

    def poll(self):
        calls[0] += 1
        if calls[0] == 300:
            raise KeyboardInterrupt
        return real(self)
    monkeypatch.setattr(runloop.RunLoop, "poll", poll)
    import main
    import micropython
    main.micropython = micropython               # this test's fake (main may be cached from another)
    loop = main.main(loops=1000)
    out = capsys.readouterr().out
    assert "stopped for maintenance" in out and calls[0] < 1000
    # a later Ctrl-C cannot cut the stop short: Ctrl-C off for the stop, on again at its end
    assert micropython.kbd_intr_calls == [-1, 3]
    from axis import codes as C
    assert loop.mount.ra.mode != C.MODE_TRACKING and not loop.mount.ra.track_on
    # no ST-4 or hand-pad press starts a move in the stop, and the drives are off
    op = loop.mount.operator
    assert not op.st4_on and not op.pad_on and not loop.mount.ra.drive_on and not loop.mount.dec.drive_on
    wdt = fake_machine.WDT.instances[0]
    timer = fake_machine.Timer.instances[-1]
    assert timer.mode == fake_machine.Timer.PERIODIC and timer.period < wdt.timeout
    n = wdt.feeds
    timer.fire()
    assert wdt.feeds == n + 1                          # the timer really feeds it
    assert emu.level[hal_rp2().PINS["rs485_de"]] == 0  # the bus is not held


def hal_rp2():
    import hal_rp2 as h
    return h


def test_boot_path(emu, tmp_path, monkeypatch, capsys):
    """main.py on the emulated board: banner, HAL built, the loop runs and feeds the
    watchdog, the Modbus link answers, and a goto is refused until calibration."""
    import regmap as R
    from axis import codes as C
    from modbus.crc import crc16
    monkeypatch.chdir(tmp_path)                  # the config files live in the board's flash root
    emu.cpu_us_per_call = 50
    import main
    loop = main.main(loops=400)
    out = capsys.readouterr().out
    from version import VERSION
    assert f"skyaxis firmware {VERSION}" in out
    assert "RA: worm 338" in out and "uncalibrated: no goto is accepted" in out
    assert "running: Modbus RTU unit 1 at 115200 baud" in out
    assert loop.ticks >= 2 and fake_machine.WDT.instances[0].feeds >= 400
    uart = fake_machine.UART.instances[0]

    def request(*words):
        body = bytearray([1, 16]) + R_bytes(R.HR_CMD) + R_bytes(len(words)) + bytes([2 * len(words)])
        for w in words:
            body += R_bytes(w)
        c = crc16(body, len(body))
        return bytes(body + bytes([c & 0xFF, c >> 8]))

    def R_bytes(v):
        return bytes(((v >> 8) & 0xFF, v & 0xFF))

    uart.sent = []
    uart.feed(request(R.CMD_GOTO_AXES, 0, 1000, 0, 1000, 1))
    for _ in range(200):
        loop.poll()
    assert len(uart.sent) == 1
    r = uart.sent[0]
    assert crc16(r, len(r)) == 0 and r[1] == 0x90 and r[2] == 4     # refused: exception 04
    assert loop.mount.ra.mode == C.MODE_UNCALIBRATED
    assert not emu.edges(hal_pins()["ra_step"])                      # and nothing moved


def hal_pins():
    import hal_rp2
    return hal_rp2.PINS


def test_pec_index_sensor_reports_each_rising_edge_once(emu):
    import hal_rp2_axis
    emu.set_pin(19, 0)
    idx = hal_rp2_axis.IndexSensor(19)
    assert fake_machine.Pin.registry[19].mode == fake_machine.Pin.IN
    seen = 0
    for _ in range(3):                           # three passes of the magnet
        emu.set_pin(19, 1)
        for _ in range(30):                      # 300 ms under the sensor, polled every 10 ms
            emu.run_us(10_000)
            seen += idx.edge()
        emu.set_pin(19, 0)
        for _ in range(30):
            emu.run_us(10_000)
            seen += idx.edge()
    assert seen == 3


class _Files:
    def __init__(self):
        self.files = {}

    def read(self, name):
        return self.files.get(name)

    def write(self, name, data):
        self.files[name] = bytes(data)


def test_boot_id_changes_at_every_power_up_even_when_the_noise_repeats(emu, monkeypatch):
    """The emulated RP2040's os.urandom gives the same bytes at every boot; the persisted
    power-up counter still makes each boot's id new."""
    import os

    import hal_rp2
    fs = _Files()
    monkeypatch.setattr(os, "urandom", lambda n: b"\x2a\x2a\x2a\x2a"[:n])
    ids = [hal_rp2.boot_id(fs) for _ in range(5)]
    assert len(set(ids)) == 5 and all(0 <= i < (1 << 30) for i in ids)
    assert fs.files[hal_rp2.BOOT_COUNT_FILE] == bytes((5, 0, 0, 0))
    fs.files[hal_rp2.BOOT_COUNT_FILE] = b"\xff"          # a torn or foreign file: start again
    first = hal_rp2.boot_id(fs)
    assert fs.files[hal_rp2.BOOT_COUNT_FILE] == bytes((1, 0, 0, 0)) and first == ids[0]


def test_boot_id_survives_a_filesystem_that_refuses_writes(emu, monkeypatch):
    import os

    import hal_rp2

    class ReadOnly(_Files):
        def write(self, name, data):
            raise OSError(30, "read-only filesystem")
    monkeypatch.setattr(os, "urandom", lambda n: bytes(range(1, n + 1)))
    assert hal_rp2.boot_id(ReadOnly()) == (((1 << 24) | (2 << 16) | (3 << 8) | 4) ^ (1 << 14))
