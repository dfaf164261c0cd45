"""Offset moves (CMD_OFFSET_AXES): seed 000 P0-5's "with tracking on, move by dX", P0-7's 1-minute
step with Dec clamped, §5.4's "move by the measured error" (both lanes)."""

import regmap as R
from axis import codes as C
from fw_fakes import FakeClock, cmd, make_link, make_mount, step, tracking_mount


def _twins():
    """Two tracking mounts run tick for tick: one is offset, the other is the reference."""
    a = tracking_mount()
    b = tracking_mount()
    return a, b


def _both(a, b, n):
    step(a[0], a[1], a[2], n)
    step(b[0], b[1], b[2], n)


def test_tracking_offset_moves_the_sky_position_by_exactly_dx_pulses():
    (m, clock, hals), ref = _twins()
    dec_x = m.dec.x
    dx = 250000
    assert m.offset_axes(dx, 0) == C.OK
    assert m.ra.mode == C.MODE_SLEWING
    _both((m, clock, hals), ref, 1500)
    assert m.ra.mode == C.MODE_TRACKING
    # the object counter: the reference's plus dx to the pulse, its sub-pulse phase kept
    assert m.ra.obj.count == ref[0].ra.obj.count + dx
    assert m.ra.obj.phase16() == ref[0].ra.obj.phase16()
    # and the axis is on it: the machine counter and the Step pulses follow
    assert abs(m.ra.x - (ref[0].ra.x + dx)) <= 1
    assert abs(hals[0].count() - (ref[2][0].count() + dx)) <= 1
    # Dec clamped: not commanded, not moved, still tracking as before
    assert m.dec.x == dec_x and m.dec.mode == ref[0].dec.mode


def test_negative_offset_and_an_offset_during_the_offset_add_up():
    (m, clock, hals), ref = _twins()
    assert m.offset_axes(-40000, 0) == C.OK
    _both((m, clock, hals), ref, 20)
    assert m.ra.mode == C.MODE_SLEWING
    assert m.offset_axes(-10000, 3000) == C.OK       # still slewing onto the tracked target: allowed
    _both((m, clock, hals), ref, 500)
    assert m.ra.mode == C.MODE_TRACKING and m.dec.mode == C.MODE_TRACKING
    assert m.ra.obj.count == ref[0].ra.obj.count - 50000
    assert m.dec.obj.count == ref[0].dec.obj.count + 3000


def test_resting_axis_moves_from_x_and_stays():
    m, ra_hal, dec_hal = make_mount()
    clock = FakeClock()
    m.tick(clock.now)
    x0 = m.ra.x
    assert m.offset_axes(12345, 0) == C.OK
    step(m, clock, (ra_hal, dec_hal), 300)
    assert m.ra.mode == C.MODE_IDLE and m.ra.x == x0 + 12345


def test_refusals_leave_both_axes_alone():
    m, ra_hal, dec_hal = make_mount(calibrated=False)
    assert m.offset_axes(100, 0) == C.ERR_NOT_CALIBRATED
    m, clock, hals = tracking_mount()
    ra_obj, dec_obj = m.ra.obj.count, m.dec.obj.count
    # the Dec move would leave the limits: the RA part does not run either
    assert m.offset_axes(1000, m.dec.cfg.x_max) == C.ERR_LIMIT
    assert m.ra.mode == C.MODE_TRACKING and m.ra.obj.count == ra_obj and m.dec.obj.count == dec_obj
    assert m.offset_axes(-m.ra.cfg.x_max, 0) == C.ERR_LIMIT
    # a slew to a fixed place is not a tracked target: refused, not re-aimed
    assert m.goto_axes(m.ra.x + 50000, m.dec.x, False) == C.OK
    step(m, clock, hals, 5)
    assert m.offset_axes(100, 0) == C.ERR_BUSY
    assert m.offset_axes(0, 0) == C.OK                # nothing asked, nothing done


def test_through_the_register_bank():
    m, link, uart, clock, hals = make_link()
    bank = link.bank
    assert cmd(link, R.CMD_TRACKING, 1) == (0, C.OK)
    step(m, clock, hals, 50)
    before = m.ra.obj.count
    # dx_ra = -70000 (s32 as two words, high first), dx_dec = 0
    v = -70000 & 0xFFFFFFFF
    assert cmd(link, R.CMD_OFFSET_AXES, v >> 16, v & 0xFFFF, 0, 0) == (0, C.OK)
    assert m.ra.mode == C.MODE_SLEWING and m.ra.obj.count == before - 70000
    assert bank.last_result == C.OK


def test_shift_zero_moves_the_sky_frame_not_the_axes():
    m, clock, hals = tracking_mount()
    x, ha0, dec0 = m.ra.x, m.x_to_ha(m.ra.x), m.x_to_dec(m.dec.x)
    assert m.shift_zero(3600000, -7200) == C.OK          # +1 deg in HA, -7.2" on the Dec axis
    assert m.ra.x == x and m.ra.mode == C.MODE_TRACKING   # nothing moves
    assert m.x_to_ha(x) == ha0 + 3600000 and m.x_to_dec(m.dec.x) == dec0 - 7200
    assert m.shift_zero(648000001, 0) == C.ERR_RANGE and m.x_to_ha(x) == ha0 + 3600000
    u, _, _ = make_mount(calibrated=False)
    assert u.shift_zero(1, 1) == C.ERR_NOT_CALIBRATED
