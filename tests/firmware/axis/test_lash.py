"""Backlash take-up: extra pulses on every reversal, never reported as motion (both lanes)."""

from axis import codes as C
from fw_fakes import FakeClock, make_mount, step

B = 27          # 4" of worm backlash on the default Dec axis (0.15" a pulse)


def _mount():
    m, ra_hal, dec_hal = make_mount()
    clock = FakeClock()
    m.tick(clock.now)
    return m, clock, (ra_hal, dec_hal)


def _move(m, clock, hals, ax, dx, ticks=400):
    hal = hals[1] if ax is m.dec else hals[0]
    c0, x0 = hal.count(), ax.x
    assert ax.goto_fixed(ax.x + dx) == C.OK
    worst_jump = 0
    prev = ax.x
    for _ in range(ticks):
        step(m, clock, hals, 1)
        worst_jump = max(worst_jump, abs(ax.x - prev))
        prev = ax.x
    assert ax.mode == C.MODE_IDLE and ax.x == x0 + dx
    return hal.count() - c0, worst_jump


def test_reversal_emits_the_backlash_and_x_does_not_see_it():
    m, clock, hals = _mount()
    dec = m.dec
    _move(m, clock, hals, dec, 2000)                    # engaged on the + flank, no backlash yet
    x = dec.x
    assert dec.set_backlash(B, 2000) == C.OK
    assert dec.x == x                                   # configuring moves nothing
    emitted, _ = _move(m, clock, hals, dec, 1000)       # same direction: no take-up
    assert emitted == 1000
    emitted, jump = _move(m, clock, hals, dec, -1000)   # reversal: B more pulses
    assert emitted == -1000 - B
    emitted, _ = _move(m, clock, hals, dec, -500)
    assert emitted == -500
    emitted, _ = _move(m, clock, hals, dec, 700)
    assert emitted == 700 + B
    assert jump < 60                                    # no step in X: only the slew's own motion


def test_guide_pulse_reversals_take_up_while_tracking():
    m, clock, hals = _mount()
    m.set_ut1(9843, 64800000, 122457600)
    assert m.set_tracking(True) == C.OK
    step(m, clock, hals, 50)
    dec = m.dec
    assert dec.set_backlash(B, 2000) == C.OK
    seen_taking_up = False
    for direction in (0, 1, 1, 0):                      # N, S (reversal), S, N (reversal)
        c0, x0 = hals[1].count(), dec.x
        assert m.pulse_guide(direction, 1000) == C.OK
        for _ in range(150):
            step(m, clock, hals, 1)
            seen_taking_up = seen_taking_up or dec.lash.taking_up
        moved = dec.x - x0
        emitted = hals[1].count() - c0
        assert abs(moved) > 20 and dec.mode == C.MODE_TRACKING
        assert emitted - moved in (0, B, -B)
    assert seen_taking_up
    assert dec.lash.nco.count == B                      # the last motion was north: + flank


def test_bad_backlash_settings_refused():
    m, clock, hals = _mount()
    assert m.dec.set_backlash(70000, 100) == C.ERR_RANGE
    assert m.dec.set_backlash(10, 0) == C.ERR_RANGE
    assert m.dec.set_backlash(0, 0) == C.OK


def test_move_axis_reversal_takes_up_too():
    m, clock, hals = _mount()
    dec = m.dec
    assert dec.set_backlash(B, 2000) == C.OK
    for rate, want_extra in ((1000, B), (-1000, -B), (-2000, 0), (1500, B)):
        c0, x0 = hals[1].count(), dec.x
        assert dec.move(rate, 0, 1) == C.OK
        step(m, clock, hals, 200)
        assert dec.abort() == C.OK
        step(m, clock, hals, 100)
        assert dec.mode == C.MODE_IDLE
        emitted, moved = hals[1].count() - c0, dec.x - x0
        assert emitted - moved == want_extra, (rate, emitted, moved)
