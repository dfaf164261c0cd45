"""The firmware on the real MicroPython rp2 port, in an emulated RP2040 (rp2040js).

One board for the module, in the order a commissioning engineer works: flash it with
`make flash`'s own code path, see it boot, check every pin's function against
docs/wiring.md, see motion refused before calibration, commit a configuration and
see it survive a watchdog reset, calibrate from the SSI encoders, track, slew,
guide, trip a limit switch and a drive alarm, and flash it again while it runs.
Everything goes through the board's real interfaces: Modbus RTU on the UART pins
(the host's own BoardClient, in emulated time), the STEP/DIR pins (every edge
counted with its emulated time), the encoder model on the SPI pins, limit and
alarm inputs on their GPIOs.  The emulator runs ~0.05-0.2x real time; every
duration here is emulated time.
"""

import os
import re
from fractions import Fraction

import pytest
import regmap as R
from axis import codes as C
from emu import ROOT, UTC0, client, flash

pytestmark = pytest.mark.rp2

DEG = Fraction(1, 360)
RA_X0_DEG, DEC_X0_DEG = 100, 60          # where the axes stand at power-up (encoder angle)
PIN = {"ra_lim_pos": 7, "dec_lim_neg": 10, "ra_alarm": 11, "estop": 28, "ra_enable": 17, "dec_enable": 21}
HIGH = 1                                 # rp2040js GPIOPinState.High (Low 0; 2.. an input: not driven)
FAST = {"calib_mdeg_s": 500, "accel_mdeg_s2": 2000}   # the committed configuration (short runs)


def _status(b):
    return b.c.read_status()


def _run_until(b, cond, emu_s, what, step_s=0.2):
    b.wait_until(lambda: cond(_status(b)), emu_s, step_s=step_s, what=what)
    return _status(b)


def _drives(b) -> tuple:
    """Are the drive enable outputs (SON) driven high now?"""
    return tuple(b.ctl("gpio", pin=PIN[k])["value"] == HIGH for k in ("ra_enable", "dec_enable"))


def _true_x(b, axis):
    """The axis angle in pulses from the encoder model's zero: the pin count plus the start."""
    return b.steps()[axis]["net"] + b.x0[axis]


@pytest.fixture(scope="module")
def b(rp2):
    """The flashed board with a host link; encoders on both SPI buses."""
    assert rp2.flash_result.returncode == 0, rp2.flash_result.stdout[-2000:] + rp2.flash_result.stderr[-2000:]
    rp2.wait_until(lambda: "running: Modbus RTU" in rp2.printed(), 10, what="the firmware's boot banner")
    rp2.c = client(rp2, UTC0, rp2.ports)
    s = rp2.c.read_status()
    rp2.ppr = s.ra.ppr
    rp2.x0 = {"ra": int(rp2.ppr * RA_X0_DEG * DEG), "dec": int(rp2.ppr * DEC_X0_DEG * DEG)}
    for bus, axis in ((0, "ra"), (1, "dec")):
        rp2.ctl("encoder", bus=bus, axis=axis, ppr_num=rp2.ppr.numerator, ppr_den=rp2.ppr.denominator,
                bits=12, x0=rp2.x0[axis])
    return rp2


def test_make_flash_puts_the_firmware_on_and_it_boots(b):
    out = b.flash_result.stdout
    from host.tools.flash import firmware_files
    assert f"skyaxis firmware swapped in: {len(firmware_files())} files" in out, out[-1500:]
    assert b.boots() == 2                            # the flash tool's reset, once
    text = b.printed()
    assert "skyaxis firmware" in text and "uncalibrated: no goto is accepted" in text
    s = _status(b)
    assert s.protocol == R.PROTOCOL_VERSION
    assert (s.ra.mode, s.dec.mode) == (C.MODE_UNCALIBRATED, C.MODE_UNCALIBRATED)


def _wiring_table():
    rows = {}
    with open(os.path.join(ROOT, "docs", "wiring.md")) as f:
        for line in f:
            m = re.match(r"\|\s*(\d+)\s*\|\s*[\d—-]+\s*\|.*\|\s*(\w+)\s*\|[^|]*\|\s*$", line)
            if m:
                rows[int(m.group(1))] = m.group(2)
    return rows


def test_every_pin_has_the_function_of_the_wiring_table(b):
    table = _wiring_table()
    assert len(table) >= 20, table
    # an ADC input is an analogue pad: its digital function is switched off (NULL)
    want = {pin: ("NULL" if fn == "ADC" else fn) for pin, fn in table.items()}
    got = {pin: b.funcsel(pin) for pin in range(30)}
    for pin in range(30):
        assert got[pin] == want.get(pin, "NULL"), (pin, got[pin], want.get(pin, "not in docs/wiring.md"))


def test_motion_is_refused_before_calibration_and_no_pulse_leaves(b):
    from host.link.errors import CommandRefused
    for cmd in (lambda: b.c.goto_axes(1000, 1000), lambda: b.c.set_tracking(True)):
        with pytest.raises(CommandRefused) as e:
            cmd()
        assert e.value.err == C.ERR_NOT_CALIBRATED
    b.run_for(0.3)
    st = b.steps()
    assert st["ra"]["rises"] == 0 and st["dec"]["rises"] == 0


def test_a_committed_configuration_survives_a_watchdog_reset(b):
    ra, dec = b.c.read_config()
    ra.update(FAST)
    dec.update(FAST)
    b.c.write_config(ra, dec)
    s = _status(b)
    assert s.config_pending
    boot_id, boots = s.boot_id, b.boots()
    assert _drives(b) == (True, True)            # the firmware enabled both drives
    # hang the main loop as a firmware bug would: Ctrl-C to the REPL (the maintenance stop),
    # then interrupts off and a busy loop - only the hardware watchdog (2 s) gets out of that
    # Each step waits for the board's own answer, not for a span of emulated time: on a loaded
    # machine the bytes reach the emulated USB late, while the emulated clock runs on.
    with open(b.tty, "wb", buffering=0) as tty:
        tty.write(b"\x03")
        b.run_for(0.3)
        tty.write(b"\x03")
        b.wait_until(lambda: _drives(b) == (False, False) and b.printed().rstrip().endswith(">>>"), 10,
                     what="the maintenance stop's REPL prompt, the drives off")
        shown = len(b.printed())
        tty.write(b'exec("import machine\\nmachine.disable_irq()\\nwhile True:\\n pass")\r')
        b.wait_until(lambda: "disable_irq" in b.printed()[shown:], 10, what="the REPL taking the hanging line")
        b.wait_until(lambda: b.boots() > boots, 5, what="the watchdog resetting the hung board")
    assert _drives(b) == (False, False)          # from the reset on: not driven (the pull-down holds)
    assert "WATCHDOG/RESET trigger" in b.log()
    b.wait_until(lambda: b.printed().count("running: Modbus RTU") >= 2 or any(_drives(b)), 10,
                 what="the banner after the reset", step_s=0.01)
    assert b.printed().count("running: Modbus RTU") >= 2, "a drive was enabled before the firmware ran"
    b.wait_until(lambda: _drives(b) == (True, True), 1, what="the drives enabled by the first tick")
    s = _status(b)
    assert s.boot_id != boot_id and not s.config_pending and not s.config_defaults
    ra_now, dec_now = b.c.read_config()
    assert {k: ra_now[k] for k in FAST} == FAST and {k: dec_now[k] for k in FAST} == FAST


def test_calibration_finds_the_encoder_zero_and_x_is_the_pin_count(b):
    b.c.calibrate()
    s = _run_until(b, lambda s: s.ra.mode == C.MODE_IDLE and s.dec.mode == C.MODE_IDLE, 20, "calibration")
    assert s.ra.calibrated and s.dec.calibrated
    st = b.steps()
    assert st["ra"]["rises"] > 0 and st["dec"]["rises"] > 0      # both axes turned across encoder edges
    # a noise-free encoder sampled every 10 ms tick at 500 mdeg/s (120 pulses a tick): each
    # edge is placed within half a tick's travel, 60 pulses (9")
    print("calibration: X - true zero", {a: getattr(s, a).x - _true_x(b, a) for a in ("ra", "dec")}, "pulses")
    for axis in ("ra", "dec"):
        x = getattr(s, axis).x
        assert abs(x - _true_x(b, axis)) <= 60, (axis, x, _true_x(b, axis))
    b.x_minus_pins = {a: getattr(s, a).x - b.steps()[a]["net"] for a in ("ra", "dec")}


def _x_is_pins(b, s):
    st = b.steps()
    for a in ("ra", "dec"):
        assert getattr(s, a).x - st[a]["net"] == b.x_minus_pins[a], (a, getattr(s, a).x, st[a]["net"])


def _rate_fit(times_ns):
    """Least-squares pulse rate (Hz) of edge timestamps."""
    n = len(times_ns)
    t = [x / 1e9 for x in times_ns]
    tm = sum(t) / n
    km = (n - 1) / 2
    return sum((k - km) * (tk - tm) for k, tk in enumerate(t)) / sum((tk - tm) ** 2 for tk in t)


def test_tracking_steps_at_the_sidereal_rate_for_5_s(b):
    b.c.set_tracking(True)
    s = _run_until(b, lambda s: s.ra.mode == C.MODE_TRACKING, 2, "tracking")
    want_hz = s.ra.rate_hz
    assert abs(want_hz - s.ra.ppr / Fraction(86164090530, 1000000)) < Fraction(1, 1000)  # x_rev a sidereal day
    b.run_for(0.5)                                   # past the start
    n0 = len(b.steps(times=True)["ra"]["times"])
    dec0 = b.steps()["dec"]["rises"]
    core0 = b.ctl("core_stats")
    b.run_for(5.2)
    core1 = b.ctl("core_stats")
    st = b.steps(times=True)
    times = st["ra"]["times"][n0:]
    span_s = (times[-1] - times[0]) / 1e9
    assert span_s >= 5.0
    fit = _rate_fit(times)
    print(f"tracking on the RA STEP pin: {len(times)} edges in {span_s:.3f} emulated s, "
          f"{fit:.4f} Hz (want {float(want_hz):.4f})")
    assert abs(fit - float(want_hz)) <= 1e-4 * float(want_hz)
    # whole-window count: within one pulse of rate x time
    assert abs((len(times) - 1) - float(want_hz) * span_s) <= 1.0
    assert st["dec"]["rises"] == dec0                # Dec holds still
    # between ticks the loop sleeps (machine.idle, runloop.py) instead of spinning: measured
    # 65 % of the emulated time (tick ~19 %, the busy last 1.5 ms before each tick ~15 %)
    asleep = core1["wait_ns"] - core0["wait_ns"]
    awake = core1["run_ns"] - core0["run_ns"]
    print(f"core asleep {100 * asleep / (asleep + awake):.0f} % of the emulated time while tracking")
    assert asleep >= 0.5 * (asleep + awake)
    _x_is_pins(b, _at_rest(b))


def _at_rest(b):
    """Tracking off and both axes standing: X is then comparable with the pins' count at any
    instant (while moving, the status is a few ms older than the edge count read after it)."""
    b.c.set_tracking(False)
    return _run_until(b, lambda s: s.ra.rate_hz == 0 and s.dec.rate_hz == 0 and s.ra.mode != C.MODE_STOPPING
                      and s.dec.mode != C.MODE_STOPPING, 3, "the axes at rest")


def _bin_rates(times_ns, bin_s):
    t0 = times_ns[0]
    n = int((times_ns[-1] - t0) / 1e9 / bin_s) + 1
    bins = [0] * n
    for t in times_ns:
        bins[int((t - t0) / 1e9 / bin_s)] += 1
    return [k / bin_s for k in bins]


def test_a_goto_brakes_onto_its_target_and_x_is_the_pin_count(b):
    s = _status(b)
    overruns = s.tick_overruns
    target = {"ra": s.ra.x + 30_000, "dec": s.dec.x - 20_000}
    n0 = {a: len(b.steps(times=True)[a]["times"]) for a in ("ra", "dec")}
    b.c.goto_axes(target["ra"], target["dec"], track=False)
    s = _run_until(b, lambda s: s.ra.mode == C.MODE_IDLE and s.dec.mode == C.MODE_IDLE, 10, "the goto",
                   step_s=0.1)
    assert (s.ra.x, s.dec.x) == (target["ra"], target["dec"])
    _x_is_pins(b, s)
    # the status was read every 0.1 s during the slew: no read made a control tick late
    assert s.tick_overruns == overruns, (s.tick_overruns - overruns, s.tick_late_max_us)
    ra_p, _ = b.c.read_config()
    slew_hz = ra_p["slew_mdeg_s"] / 360000 * float(s.ra.ppr)
    accel_hz_s = ra_p["accel_mdeg_s2"] / 360000 * float(s.ra.ppr)
    burst = slew_hz * 0.01                           # one tick's pulses at full speed
    st = b.steps(times=True)
    for a in ("ra", "dec"):
        times = st[a]["times"][n0[a]:]
        # 200 ms bins: a tick's burst (10 ms) landing in the neighbouring bin moves a bin by
        # one burst at most
        rates = _bin_rates(times, 0.2)
        peak = max(rates)
        assert peak <= slew_hz + burst / 0.2, (a, peak, slew_hz)
        assert peak > 0.5 * slew_hz                  # it reached slewing speed
        changes = [abs(r1 - r0) for r0, r1 in zip(rates, rates[1:])]
        # speed changes no faster than the acceleration
        assert max(changes) <= accel_hz_s * 0.2 + 2 * burst / 0.2, (a, max(changes), accel_hz_s * 0.2)
        fine = _bin_rates(times, 0.01)
        assert fine[-1] < 0.2 * peak                 # braked to the target, no full-speed stop
        # the pulse train never pauses while the axis moves fast (a late tick would leave a
        # 10 ms bin empty between full ones)
        for i in range(1, len(fine) - 1):
            if fine[i - 1] > 2000 and fine[i + 1] > 2000:
                assert fine[i] > 0, (a, i, fine[i - 3:i + 4])


def test_guide_pulses_are_exact_to_the_pulse(b):
    b.c.set_tracking(True)
    _run_until(b, lambda s: s.ra.mode == C.MODE_TRACKING and s.dec.mode == C.MODE_TRACKING, 2, "tracking")
    for axis in (0, 1):
        b.c.set_guide_rate(axis, Fraction(50))
    s0 = _status(b)
    dec0 = b.steps()["dec"]["net"]
    b.c.pulse_axis(0, 0, 1, 400)                     # 50 Hz x 0.4 s = 20 pulses each
    b.c.pulse_axis(1, 0, -1, 400)
    s = _run_until(b, lambda s: not s.ra.guiding and not s.dec.guiding and s.guide_dec != s0.guide_dec, 3,
                   "the guide pulses ending")
    assert s.guide_ra - s0.guide_ra == 20 and s.guide_dec - s0.guide_dec == -20
    b.run_for(0.3)                                   # the position loop delivers them
    assert b.steps()["dec"]["net"] - dec0 == -20     # on the pin, to the pulse (Dec does not track)
    # guiding both axes while the host reads the status at 10 Hz: no read makes a control tick late
    s0 = _status(b)
    b.c.pulse_axis(0, 0, 1, 2000)
    b.c.pulse_axis(1, 0, 1, 2000)
    reads = []
    s = _run_until(b, lambda s: reads.append(s.ra.guiding and s.dec.guiding) or not (s.ra.guiding or s.dec.guiding),
                   3, "the long guide pulses ending", step_s=0.1)
    print(f"\nguiding both axes, {sum(reads)} status reads at 10 Hz while both guided: "
          f"{s.tick_overruns - s0.tick_overruns} overruns, worst tick lateness {s.tick_late_max_us} us since boot")
    assert sum(reads) >= 10 and s.tick_overruns == s0.tick_overruns
    _x_is_pins(b, _at_rest(b))


def test_a_limit_switch_stops_a_slew_within_braking_distance(b):
    from host.link.errors import CommandRefused
    s = _status(b)
    b.c.goto_axes(s.ra.x, s.dec.x - 200_000, track=False)    # 8.4 deg toward Dec minus
    _run_until(b, lambda s: s.dec.mode == C.MODE_SLEWING and abs(s.dec.rate_hz) > 10_000, 3, "the slew",
               step_s=0.05)
    ra_p, _ = b.c.read_config()
    v = abs(float(_status(b).dec.rate_hz))
    b.set_input(PIN["dec_lim_neg"], True)            # the switch opens
    at_trip = b.steps()["dec"]["net"]
    s = _run_until(b, lambda s: s.dec.mode == C.MODE_LIMIT and s.dec.rate_hz == 0, 3, "the limit stop")
    assert s.dec.reason == C.REASON_SWITCH_NEG and s.dec.limit_neg
    travel = at_trip - b.steps()["dec"]["net"]
    accel_hz_s = ra_p["accel_mdeg_s2"] / 360000 * float(s.dec.ppr)
    braking = v * v / (2 * accel_hz_s)
    # braking distance + what one more slow host read and the 2 ms debounce and a tick allow
    print(f"limit at {v:.0f} Hz: stopped in {travel} pulses (braking distance {braking:.0f})")
    assert 0 < travel <= braking + v * 0.08
    with pytest.raises(CommandRefused) as e:
        b.c.goto_axes(s.ra.x, s.dec.x - 1000)
    assert e.value.err == C.ERR_TOWARD_LIMIT
    b.set_input(PIN["dec_lim_neg"], False)
    b.run_for(0.2)
    b.c.clear_fault()
    b.c.goto_axes(s.ra.x, s.dec.x + 2000)            # away from it: allowed
    s = _run_until(b, lambda s: s.dec.mode == C.MODE_IDLE, 5, "moving off the limit")
    _x_is_pins(b, s)


def test_an_emergency_stop_brakes_within_its_distance_latches_and_switches_the_drives_off(b):
    s = _status(b)
    assert not s.estop and _drives(b) == (True, True)
    b.c.goto_axes(s.ra.x + 300_000, s.dec.x, track=False)        # a long RA slew
    _run_until(b, lambda s: s.ra.mode == C.MODE_SLEWING and abs(s.ra.rate_hz) >= 20_000, 5, "the slew at 20 kHz",
               step_s=0.05)
    ra_p, _ = b.c.read_config()
    v = abs(float(_status(b).ra.rate_hz))
    at_open = b.set_input(PIN["estop"], True)["net"]["ra"]     # the loop opens (the red button)
    s = _run_until(b, lambda s: s.ra.mode != C.MODE_STOPPING and s.ra.rate_hz == 0, 3, "the braked stop",
                   step_s=0.05)
    assert s.estop and s.estop_open and s.ra.reason == C.REASON_ESTOP and s.dec.reason == C.REASON_ESTOP
    travel = b.steps()["ra"]["net"] - at_open
    accel_hz_s = ra_p["accel_mdeg_s2"] / 360000 * float(s.ra.ppr)
    braking = v * v / (2 * accel_hz_s)
    # the braking distance of the tick-wise ramp (v^2/2a + v dt/2) plus one tick until the loop is
    # sampled and the 1 ms debounce, at full speed
    tick_s = ra_p["tick_ms"] / 1000
    ramp = braking + v * tick_s / 2
    print(f"E-stop at {v:.0f} Hz: stopped in {travel} pulses (braking distance {ramp:.0f} + one tick "
          f"{v * tick_s:.0f} + debounce {v * 0.001:.0f})")
    assert 0 < travel <= ramp + v * (tick_s + 0.001) + 2
    b.run_for(0.05)
    assert _drives(b) == (False, False)              # off once both stand (stop category 1)
    from host.link.errors import CommandRefused
    with pytest.raises(CommandRefused) as e:
        b.c.goto_axes(s.ra.x + 1000, s.dec.x)
    assert e.value.err == C.ERR_ESTOP
    with pytest.raises(CommandRefused) as e:
        b.c.clear_fault()                            # the loop still open: nothing cleared
    assert e.value.err == C.ERR_ESTOP and _status(b).estop
    b.set_input(PIN["estop"], False)                 # closed again (200 ms debounce) ...
    b.run_for(0.3)
    assert _status(b).estop and _drives(b) == (False, False)     # ... still latched
    b.c.clear_fault()
    s = _status(b)
    assert not s.estop and _drives(b) == (True, True) and s.ra.drive_on
    assert not s.ra.calibrated and s.ra.mode == C.MODE_UNCALIBRATED    # turned by hand? calibrate again
    b.c.calibrate()
    s = _run_until(b, lambda s: s.ra.calibrated and s.dec.calibrated and s.ra.mode == C.MODE_IDLE
                   and s.dec.mode == C.MODE_IDLE, 120, "the calibration after the stop", step_s=0.5)
    # the new calibration's X against the pins, for the tests after this one
    b.x_minus_pins = {a: getattr(s, a).x - b.steps()[a]["net"] for a in ("ra", "dec")}


ST4_RA_POS, PAD_W = 1 << 0, 1 << 4       # the expander's GPA0 (ST-4 RA+) and GPA4 (hand pad W)


def test_an_st4_input_held_2_s_moves_guide_rate_times_2_s_through_the_expander(b):
    """The ST-4 RA+ pin of the I/O expander held low for 2.000 emulated s: the firmware reads it
    over I2C1 every tick and guides, counted as a Modbus pulse - to the pulse on the STEP pin."""
    e = b.ctl("expander")
    assert e["iodir"] == [0xFF, 0xFF] and e["gppu"] == [0xFF, 0xFF]     # all inputs, pulled up
    b.c.set_tracking(True)
    _run_until(b, lambda s: s.ra.mode == C.MODE_TRACKING and s.dec.mode == C.MODE_TRACKING, 3, "tracking")
    b.c.set_guide_rate(0, Fraction(50))
    b.run_for(0.5)
    s0 = _status(b)
    assert s0.inputs == 0 and s0.input_state & R.INS_FITTED and s0.input_state & R.INS_ST4_ON
    # a first press, read while it is held: the status says what the pin does
    b.ctl("expander", low=ST4_RA_POS)
    b.run_for(0.3)
    s = _status(b)
    assert s.inputs == R.INP_ST4_RA_POS and s.st4_guiding and s.ra.guiding
    b.ctl("expander", low=0)
    s0 = _run_until(b, lambda s: not s.ra.guiding and not s.st4_guiding, 1, "the first press ending")
    # the measured one: 2.000 emulated s between the pin's two edges
    reads0 = b.ctl("expander")["reads"]
    b.ctl("expander", low=ST4_RA_POS, for_us=2_000_000)     # released by the emulator's own clock
    s = _run_until(b, lambda s: not s.ra.guiding and not s.st4_guiding, 3, "the ST-4 press ending")
    e = b.ctl("expander")
    held_s = (e["released_ns"] - e["pressed_ns"]) / 1e9
    reads = e["reads"] - reads0
    moved = s.guide_ra - s0.guide_ra
    print(f"ST-4 RA+ held {held_s:.6f} s: guide counter {moved} pulses (want {50 * held_s:.2f}); "
          f"{reads} expander port reads")
    assert abs(held_s - 2.0) < 1e-6
    assert abs(moved - 50 * held_s) <= 1.0                # within one pulse
    assert reads / 2 >= 0.95 * held_s * 100               # sampled every 10 ms tick (2 ports a read)
    # the STEP pin: the pins' count is X, whatever the guide moved (below, at rest)
    # on the pin: the sky's 100 Hz plus the guide pulses, X still the pin count
    _x_is_pins(b, _at_rest(b))


def test_a_hand_pad_press_moves_and_its_release_brakes_to_rest(b):
    _at_rest(b)
    b.c.set_inputs(True, True, R.PAD_RATE_CENTRE)
    x0 = b.steps()["ra"]["net"]
    b.ctl("expander", low=PAD_W)
    s = _run_until(b, lambda s: s.pad_moving and s.ra.rate_hz > 0, 1, "the pad's move", step_s=0.05)
    b.run_for(1.0)
    s = _status(b)
    assert s.pad_moving and s.pad_rate == R.PAD_RATE_CENTRE and s.ra.mode in (C.MODE_SLEWING, C.MODE_TRACKING)
    v = float(s.ra.rate_hz)
    at_release = b.ctl("expander", low=0)["net"]["ra"]      # the count at the release itself
    s = _run_until(b, lambda s: not s.pad_moving and s.ra.mode == C.MODE_IDLE and s.ra.rate_hz == 0, 2,
                   "braked to rest", step_s=0.05)
    over = b.steps()["ra"]["net"] - at_release
    ra_p, _ = b.c.read_config()
    braking = v * v / (2 * ra_p["accel_mdeg_s2"] / 360000 * float(s.ra.ppr))
    print(f"hand pad W at {v:.0f} Hz: moved {at_release - x0} pulses, braked in {over} "
          f"(braking distance {braking:.0f})")
    # the braking distance of the tick-wise ramp, plus the tick that sees the release
    tick_s = ra_p["tick_ms"] / 1000
    assert at_release - x0 > 1.0 * v * 0.9 and 0 <= over <= braking + v * tick_s * 1.5 + 2
    rises = b.steps()["ra"]["rises"]
    b.run_for(0.3)
    assert b.steps()["ra"]["rises"] == rises              # at rest: no return, no creep
    _x_is_pins(b, _status(b))


def test_a_drive_alarm_is_latched_until_cleared(b):
    b.c.set_tracking(True)
    _run_until(b, lambda s: s.ra.mode == C.MODE_TRACKING, 2, "tracking")
    b.set_input(PIN["ra_alarm"], True)
    b.run_for(0.05)
    b.set_input(PIN["ra_alarm"], False)              # a short alarm: still latched
    s = _run_until(b, lambda s: s.ra.mode == C.MODE_FAULT, 1, "the alarm latching")
    assert s.ra.reason == C.REASON_DRIVE_ALARM
    rises = b.steps()["ra"]["rises"]
    b.run_for(0.5)
    s = _status(b)
    assert s.ra.mode == C.MODE_FAULT and b.steps()["ra"]["rises"] == rises   # the STEP pin silent
    b.c.clear_fault()
    s = _status(b)
    assert s.ra.mode != C.MODE_FAULT and s.ra.reason == C.REASON_NONE
    # its drive was off: on again, the RA axis may have been turned - calibrated again, the Dec
    # axis (its drive stayed on) kept its own
    assert s.ra.drive_on and s.dec.drive_on and not s.ra.calibrated and s.dec.calibrated
    b.c.abort()                                      # the Dec axis still tracks: to rest first
    _run_until(b, lambda s: s.dec.mode == C.MODE_IDLE, 5, "the Dec axis at rest", step_s=0.1)
    b.c.calibrate()
    _run_until(b, lambda s: s.ra.calibrated and s.ra.mode == C.MODE_IDLE and s.dec.mode == C.MODE_IDLE, 120,
               "the RA calibration after the alarm", step_s=0.5)


def test_the_rs485_driver_is_released_within_0_2_ms_of_every_reply(b):
    lags = []
    for port in b.ports:
        for ex in port.exchanges:
            if ex["reply_end_us"] is None:
                continue
            falls = [t for t, v in ex["de_edges_us"] if v == 0 and t >= ex["reply_end_us"] - 1]
            assert falls, ex
            lags.append(falls[0] - ex["reply_end_us"])
    assert len(lags) > 50
    print(f"DE released {min(lags):.0f}-{max(lags):.0f} us after the last stop bit over {len(lags)} replies")
    assert max(lags) <= 200


def test_a_second_make_flash_onto_the_running_board_succeeds_first_time(b):
    b.c.set_tracking(True)
    _run_until(b, lambda s: s.ra.mode == C.MODE_TRACKING, 2, "tracking")
    boots = b.boots()
    r = flash(b, os.path.join(b.work, "build2"))
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    b.wait_until(lambda: b.boots() > boots, 3, what="the flash tool's reset")
    b.run_for(0.5)
    assert b.boots() == boots + 1                    # the tool's own reset, no watchdog reset on the way
    assert b.log().count("WATCHDOG/RESET trigger, reason 1") == 1    # the hung-loop test's, none since
    b.wait_until(lambda: b.printed().count("running: Modbus RTU") >= 3, 10, what="the banner after the flash")
    s = _status(b)
    assert (s.ra.mode, s.dec.mode) == (C.MODE_UNCALIBRATED, C.MODE_UNCALIBRATED)
    ra_now, _ = b.c.read_config()
    assert {k: ra_now[k] for k in FAST} == FAST       # the configuration files are kept
