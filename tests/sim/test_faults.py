"""Fault injection on the simulated board: a dead or slipped absolute encoder."""

import pytest
from axis import codes as C


@pytest.mark.parametrize("fault", ["dead", "slipped"])
def test_encoder_fault_latches_and_needs_calibration(sim_board, fault):
    b = sim_board
    assert b.mount.set_tracking(True) == C.OK
    b.run(30)
    assert b.ra.mode == C.MODE_TRACKING and b.ra.enc_watch
    enc = b.parts["ra"].encoder
    if fault == "dead":
        enc.failed = True                            # reads 0 for ever
    else:
        enc.zero_arcsec += 1800                      # the encoder's coupling slipped by 30'
    t = b.run_until(lambda bd: bd.ra.mode == C.MODE_FAULT, 10)
    assert b.ra.reason == C.REASON_ENCODER
    print(f"\nencoder {fault}: fault latched {t:.1f} s after the fault")
    assert t <= 4.0
    x = b.ra.x
    b.run(5)
    assert abs(b.ra.x - x) <= 1                      # stopped, stays stopped
    assert b.dec.mode != C.MODE_FAULT               # the other axis goes on
    assert b.ra.clear_fault() == C.OK
    assert b.ra.mode == C.MODE_UNCALIBRATED
    assert b.mount.goto_axes(b.ra.x + 1000, b.dec.x, False) == C.ERR_NOT_CALIBRATED
    enc.failed = False                               # repaired: calibrate again
    if fault == "slipped":
        enc.zero_arcsec -= 1800
    assert b.ra.calibrate() == C.OK
    b.run_until(lambda bd: bd.ra.mode == C.MODE_IDLE, 600)
    assert b.ra.calibrated and b.ra.enc_watch


def test_no_false_encoder_fault_while_tracking_and_slewing(sim_board):
    b = sim_board
    assert b.mount.set_tracking(True) == C.OK
    worst = [0]
    b.observers.append(lambda bd: worst.__setitem__(0, max(worst[0], bd.ra.enc_bad, bd.dec.enc_bad)))
    b.run(300)
    assert b.mount.goto_axes(b.ra.x + 3_000_000, b.dec.x - 2_000_000, True) == C.OK
    b.run(300)
    assert b.ra.mode == C.MODE_TRACKING and b.dec.mode == C.MODE_TRACKING
    assert b.ra.enc_watch and b.dec.enc_watch
    assert worst[0] <= 1                             # at most an isolated glitch, forgiven
