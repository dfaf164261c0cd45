"""Run-time software limits (meridian and axis limits): refused unless the axis stands inside,
gotos beyond refused, tracking into them stops at them without overshoot (both lanes)."""

from axis import codes as C
from fw_fakes import FakeClock, make_mount, step


def _mount():
    m, ra_hal, dec_hal = make_mount()
    clock = FakeClock()
    m.tick(clock.now)
    m.set_ut1(9843, 64800000, 122457600)
    return m, clock, (ra_hal, dec_hal)


def test_window_must_hold_the_axis_and_stay_inside_the_profile():
    m, clock, hals = _mount()
    ra = m.ra
    x = ra.x
    cfg = ra.cfg
    assert ra.set_limits(x + 10, x + 1000) == C.ERR_LIMIT             # the axis stands outside
    assert ra.set_limits(cfg.x_min_profile - 1, x + 1000) == C.ERR_RANGE
    assert ra.set_limits(x - 10, cfg.x_max_profile + 1) == C.ERR_RANGE
    assert ra.set_limits(x + 5, x - 5) == C.ERR_RANGE
    assert (cfg.x_min, cfg.x_max) == (cfg.x_min_profile, cfg.x_max_profile)   # refusals change nothing
    assert ra.set_limits(x - 1000, x + 500) == C.OK
    assert ra.goto_fixed(x + 501) == C.ERR_LIMIT
    assert m.goto_axes(x + 600, m.dec.x, False) == C.ERR_LIMIT
    assert ra.set_limits(0, 0) == C.OK
    assert (cfg.x_min, cfg.x_max) == (cfg.x_min_profile, cfg.x_max_profile)


def test_tracking_into_the_window_stops_there_latched():
    m, clock, hals = _mount()
    ra = m.ra
    hi = ra.x + 500                                                  # 5 s of sidereal tracking
    assert ra.set_limits(ra.x - 1000, hi) == C.OK
    assert m.set_tracking(True) == C.OK
    worst = -10**9
    for _ in range(1000):
        step(m, clock, hals, 1)
        worst = max(worst, ra.x)
    assert ra.mode == C.MODE_LIMIT and ra.reason == C.REASON_SOFT_MAX and not ra.track_on
    assert worst <= hi and ra.x >= hi - 2
    assert ra.set_tracking(True) == C.OK                             # tracking on again...
    step(m, clock, hals, 100)
    assert ra.x <= hi and ra.mode == C.MODE_LIMIT                    # ...cannot pass it
    assert ra.goto_fixed(hi - 1200) == C.OK                          # moving away is allowed
    step(m, clock, hals, 300)
    assert ra.mode == C.MODE_IDLE and ra.reason == C.REASON_NONE


def test_full_speed_move_toward_the_window_brakes_in_time():
    m, clock, hals = _mount()
    ra = m.ra
    hi = ra.x + 150000                                               # 6 deg ahead
    assert ra.set_limits(ra.x - 1000, hi) == C.OK
    assert ra.move(ra.cfg.slew_hz, 0, 1) == C.OK                     # MoveAxis at full speed
    worst = -10**9
    for _ in range(3000):
        step(m, clock, hals, 1)
        worst = max(worst, ra.x)
        if ra.mode == C.MODE_LIMIT:
            break
    assert ra.mode == C.MODE_LIMIT and worst <= hi
