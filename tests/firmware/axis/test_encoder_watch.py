"""The encoder watch: after an encoder calibration, a code that disagrees with X latches a fault (both lanes)."""

from axis import codes as C
from fw_fakes import FakeClock, make_mount, step


def test_small_int_code_to_x_matches_the_exact_one():
    m, ra_hal, dec_hal = make_mount(calibrated=False)
    cal = m.ra.calib
    for code in (0, 1, 2, 100, 1000, 2047, 2048, 3000, 4094, 4095):
        assert abs(cal.code_to_x_small(code) - cal.code_to_x(code)) <= 1


def _armed(m, hal, ax):
    """An axis calibrated against its encoder, the fake encoder reading the matching code."""
    ax.calibrated = True
    ax.enc_watch = True
    ax.mode = C.MODE_IDLE
    ax.x_offset = ax.cfg.x_rev // 4 + 7
    cal = ax.calib
    x = hal.count() + ax.x_offset
    code = 0
    while cal.code_to_x_small(code + 1) <= x:
        code += 1
    hal.code = code
    return code


def test_agreeing_encoder_keeps_the_axis_running():
    m, ra_hal, dec_hal = make_mount(calibrated=False)
    clock = FakeClock()
    m.tick(clock.now)
    _armed(m, dec_hal, m.dec)
    step(m, clock, (ra_hal, dec_hal), 600)
    assert m.dec.mode == C.MODE_IDLE and m.dec.reason == C.REASON_NONE


def test_disagreeing_encoder_latches_a_fault_and_needs_calibration():
    m, ra_hal, dec_hal = make_mount(calibrated=False)
    clock = FakeClock()
    m.tick(clock.now)
    code = _armed(m, dec_hal, m.dec)
    step(m, clock, (ra_hal, dec_hal), 150)
    dec_hal.code = (code + 5) % 4096              # the coupling slipped by 5 codes (26')
    step(m, clock, (ra_hal, dec_hal), 240)        # checks at ticks 200 and 300: two bad
    assert m.dec.mode == C.MODE_IDLE              # not yet
    step(m, clock, (ra_hal, dec_hal), 100)
    assert m.dec.mode == C.MODE_FAULT and m.dec.reason == C.REASON_ENCODER
    assert m.dec.clear_fault() == C.OK
    assert m.dec.mode == C.MODE_UNCALIBRATED and not m.dec.calibrated


def test_one_bad_reading_is_forgiven():
    m, ra_hal, dec_hal = make_mount(calibrated=False)
    clock = FakeClock()
    m.tick(clock.now)
    code = _armed(m, dec_hal, m.dec)
    for _ in range(3):
        step(m, clock, (ra_hal, dec_hal), 99)
        dec_hal.code = (code + 9) % 4096          # one glitch per check period
        step(m, clock, (ra_hal, dec_hal), 1)
        dec_hal.code = code
        step(m, clock, (ra_hal, dec_hal), 100)
    assert m.dec.mode == C.MODE_IDLE
