"""Axis modes, refusals and positioning on fake hardware (both lanes)."""

from axis import codes as C
from fw_fakes import FakeClock, make_mount, step


def test_refuses_goto_before_calibration():
    m, ra_hal, dec_hal = make_mount(calibrated=False)
    assert m.goto_ha_dec(0, 0, True) == C.ERR_NOT_CALIBRATED
    assert m.ra.mode == C.MODE_UNCALIBRATED


def test_out_of_limit_target_refused_not_clipped():
    m, ra_hal, dec_hal = make_mount()
    ra = m.ra
    x0 = ra.x
    for x in (ra.cfg.x_min - 1, ra.cfg.x_max + 1, -5, ra.cfg.x_rev + 3):
        assert ra.goto_tracking(x) == C.ERR_LIMIT
    assert ra.mode == C.MODE_IDLE and ra.obj.count == 0 and ra.x == x0
    # through the mount: HA 18h00m (the reference point) is outside the limits
    assert m.goto_ha_dec(-324000000, 0, False) == C.ERR_LIMIT
    assert m.dec.mode == C.MODE_IDLE          # neither axis moved


def test_short_slew_locks_on_moving_target():
    m, ra_hal, dec_hal = make_mount()
    clock = FakeClock()
    m.tick(clock.now)
    ra = m.ra
    target = ra.x + 5000
    assert ra.goto_tracking(target) == C.OK
    step(m, clock, (ra_hal, dec_hal), 300)
    assert ra.mode == C.MODE_TRACKING
    assert -1 <= ra.xd <= 1
    assert ra.v_hz == ra.cfg.track_hz and ra.u_hz == 0


def test_abort_brakes_to_rest():
    m, ra_hal, dec_hal = make_mount()
    clock = FakeClock()
    m.tick(clock.now)
    ra = m.ra
    assert ra.goto_fixed(ra.x + 200000) == C.OK
    step(m, clock, (ra_hal, dec_hal), 150)
    assert ra.mode == C.MODE_SLEWING and ra.v_hz > 10000
    ra.abort()
    assert ra.mode == C.MODE_STOPPING
    prev = ra.v_hz
    for _i in range(300):
        step(m, clock, (ra_hal, dec_hal), 1)
        assert prev - ra.v_hz <= ra.cfg.dv_tick_hz      # braking within the deceleration limit
        prev = ra.v_hz
    assert ra.mode == C.MODE_IDLE and ra.v_hz == 0


def test_limit_switch_latches_and_allows_only_motion_away():
    m, ra_hal, dec_hal = make_mount()
    clock = FakeClock()
    m.tick(clock.now)
    ra = m.ra
    assert ra.goto_fixed(ra.x + 100000) == C.OK
    step(m, clock, (ra_hal, dec_hal), 100)
    ra_hal.pos = True
    step(m, clock, (ra_hal, dec_hal), 400)
    assert ra.mode == C.MODE_LIMIT and ra.reason == C.REASON_SWITCH_POS and ra.v_hz == 0
    assert ra.goto_fixed(ra.x + 10) == C.ERR_TOWARD_LIMIT
    assert ra.goto_fixed(ra.x - 10000) == C.OK
    ra_hal.pos = False
    step(m, clock, (ra_hal, dec_hal), 300)
    assert ra.reason == C.REASON_NONE and ra.mode == C.MODE_IDLE


def test_drive_alarm_latches_fault_and_stops_output():
    m, ra_hal, dec_hal = make_mount()
    clock = FakeClock()
    m.tick(clock.now)
    ra = m.ra
    assert ra.goto_fixed(ra.x + 100000) == C.OK
    step(m, clock, (ra_hal, dec_hal), 50)
    ra_hal.alarm = True
    step(m, clock, (ra_hal, dec_hal), 1)
    assert ra.mode == C.MODE_FAULT and ra.reason == C.REASON_DRIVE_ALARM
    assert ra_hal.nco.hz == 0 and ra_hal.nco.frac == 0
    assert ra.goto_fixed(ra.x) == C.ERR_FAULT        # latched: refused until cleared
    assert ra.clear_fault() == C.ERR_FAULT           # alarm still present
    ra_hal.alarm = False
    assert ra.clear_fault() == C.OK and ra.mode == C.MODE_IDLE


def test_stop_slew_keeps_tracking():
    m, ra_hal, dec_hal = make_mount()
    clock = FakeClock()
    m.tick(clock.now)
    ra = m.ra
    assert ra.goto_tracking(ra.x + 300000) == C.OK
    step(m, clock, (ra_hal, dec_hal), 200)
    ra.stop_slew(C.REASON_COMM_TIMEOUT)
    step(m, clock, (ra_hal, dec_hal), 400)
    assert ra.mode == C.MODE_TRACKING and ra.v_hz == ra.cfg.track_hz
    assert ra.reason == C.REASON_COMM_TIMEOUT


def test_sync_and_ha_conversion_round_trip():
    m, ra_hal, dec_hal = make_mount()
    m.set_ut1(9843, 0, 0)
    assert m.sync_ra(123456789) == C.OK
    ha = m.x_to_ha(m.ra.x)
    assert abs((m.lst_mas() - 123456789) - ha) <= 1
    for ha_mas in (-600000000, -1, 0, 1, 123456789, 600000000):
        x = m.ha_to_x(ha_mas)
        back = m.x_to_ha(x)
        # one pulse is 0.150": the round trip is within one pulse
        assert abs(back - ha_mas) <= 151, (ha_mas, back)


def test_park_refuses_gotos_until_unparked():
    m, ra_hal, dec_hal = make_mount()
    clock = FakeClock()
    m.tick(clock.now)
    assert m.set_tracking(True) == C.OK
    assert m.park() == C.OK
    step(m, clock, (ra_hal, dec_hal), 12000)
    assert m.ra.mode == C.MODE_PARKED and m.dec.mode == C.MODE_PARKED
    assert m.ra.x == m.ra.park_x and m.ra.v_hz == 0 and not m.ra.track_on
    assert m.goto_ha_dec(0, 0, True) == C.ERR_PARKED
    assert m.set_tracking(True) == C.ERR_PARKED
    assert m.unpark() == C.OK and m.ra.mode == C.MODE_IDLE
    assert m.goto_ha_dec(0, 0, False) == C.OK


def test_set_utc_applies_dut1_across_midnight():
    m, ra_hal, dec_hal = make_mount()
    assert m.set_utc(9843, 86399800, 500, 0) == C.OK      # 23:59:59.8 UTC + 0.5 s = next day UT1
    assert m.clock.day == 9844 and m.clock.ms == 300
    assert m.set_utc(9843, 100, -400, 0) == C.OK
    assert m.clock.day == 9842 and m.clock.ms == 86399700
    assert m.set_utc(9843, 0, 1500, 0) == C.ERR_RANGE     # |DUT1| < 0.9 s by definition
    assert m.set_utc(9843, 86400000, 0, 0) == C.ERR_RANGE
