"""Backlash take-up on the simulated Dec worm (4" dead zone): guide-pulse reversals lose the
backlash without take-up and nothing with it; a slew reversal lands on target only with it;
the take-up never shows in X."""

import datetime as dt

import pytest
from axis import codes as C

from sim.board import Board

BACKLASH_ARCSEC = 4.0


def _board():
    b = Board(seed=7)
    assert b.dec_sim.mech.backlash_arcsec == BACKLASH_ARCSEC
    b.calibrate()
    b.set_time(dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC))
    return b


def _pulses(ax, arcsec):
    return int(round(arcsec * ax.cfg.ppr_num / (ax.cfg.ppr_den * 1296000)))


def _guide_steps(b, directions, ms=1000):
    """True Dec motion and reported X motion for each pulse, arcsec."""
    dec = b.mount.dec
    asec = 1296000 * dec.cfg.ppr_den / dec.cfg.ppr_num
    out = []
    for d in directions:
        a0, x0 = b.true_angle_arcsec("dec"), dec.x
        assert b.mount.pulse_guide(d, ms) == C.OK
        b.run(2.0)
        out.append((b.true_angle_arcsec("dec") - a0, (dec.x - x0) * asec))
    return out


@pytest.mark.parametrize("take_up", [False, True])
def test_dec_guide_reversals(take_up):
    b = _board()
    dec = b.mount.dec
    assert b.mount.set_tracking(True) == C.OK
    b.run(3)
    if take_up:
        assert dec.set_backlash(_pulses(dec, BACKLASH_ARCSEC), _pulses(dec, 150.0)) == C.OK
    pattern = [0, 0, 0, 1, 1, 1, 0, 0, 1, 1]           # N N N S S S N N S S: three reversals
    steps = _guide_steps(b, pattern)
    commanded = 1.0 * 15.041 * 0.5                        # 1 s at 0.5x sidereal = 7.52"
    for i, (true, reported) in enumerate(steps[1:], start=1):
        sign = 1 if pattern[i] == 0 else -1
        assert abs(reported - sign * commanded) < 0.3       # X reports the commanded motion only
        reversal = pattern[i] != pattern[i - 1]
        lost = commanded - sign * true
        if take_up or not reversal:
            assert abs(lost) < 0.35, (i, lost)
        else:
            assert abs(lost - min(BACKLASH_ARCSEC, commanded)) < 0.35, (i, lost)
    print(f"take-up {'on ' if take_up else 'off'}: lost motion per step",
          " ".join(f"{commanded - (1 if p == 0 else -1) * s[0]:+.2f}" for p, s in zip(pattern[1:], steps[1:])))


@pytest.mark.parametrize("take_up", [False, True])
def test_slew_reversal_lands_only_with_take_up(take_up):
    b = _board()
    dec = b.mount.dec
    if take_up:
        dec.set_backlash(_pulses(dec, BACKLASH_ARCSEC), _pulses(dec, 150.0))
    x0 = dec.x
    a0 = b.true_angle_arcsec("dec")
    asec = 1296000 * dec.cfg.ppr_den / dec.cfg.ppr_num
    for dx in (+40000, -20000, +5000):                     # out, back past the start, out again
        assert dec.goto_fixed(dec.x + dx) == C.OK
        b.run_until(lambda bb: bb.dec.mode == C.MODE_IDLE, 120)
    moved_true = b.true_angle_arcsec("dec") - a0
    moved_x = (dec.x - x0) * asec
    assert abs(moved_x - 25000 * asec) < 1.0               # X: exactly the commanded 25000 pulses
    err = moved_true - moved_x
    if take_up:
        assert abs(err) < 0.5
    else:
        assert abs(abs(err) - BACKLASH_ARCSEC) < 0.6        # the gear sits on the other flank
