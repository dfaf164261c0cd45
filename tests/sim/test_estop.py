"""The emergency stop and the drives' enable outputs on the simulated board: the
unchanged firmware on the simulated safety I/O (sim/hal.py SimSafety)."""

from axis import codes as C


def _slewing(b):
    assert b.mount.goto_axes(b.ra.x + 2_000_000, b.dec.x - 1_500_000, False) == C.OK
    b.run_until(lambda bd: abs(bd.ra.v_hz) > 0.9 * bd.ra.cfg.slew_hz, 30)


def test_an_opened_loop_brakes_both_axes_latches_and_refuses_every_motion(sim_board):
    b = sim_board
    assert all(b.safety.enabled)                      # enabled at the first tick
    _slewing(b)
    v = abs(b.ra.v_hz)
    x0 = b.ra.x
    b.safety.opened = True                            # the red button
    b.step()
    assert b.mount.estop and b.ra.reason == C.REASON_ESTOP and b.dec.reason == C.REASON_ESTOP
    assert b.ra.mode == C.MODE_STOPPING               # braking within the tick, not a hard stop
    b.run_until(lambda bd: bd.ra.mode != C.MODE_STOPPING and bd.dec.mode != C.MODE_STOPPING, 30)
    travel = abs(b.ra.x - x0)
    braking = v * v / (2 * b.ra.cfg.accel_hz_s)
    print(f"\nE-stop at {v} Hz: braked in {travel} pulses (braking distance {braking:.0f})")
    assert travel <= braking + v * b.ra.cfg.tick_ms / 1000 + 50    # the braking distance and one tick
    assert b.ra.mode == C.MODE_IDLE and b.dec.mode == C.MODE_IDLE
    b.step()
    assert b.safety.enabled == [False, False]         # the drives off once both stand
    # nothing moves while it is latched
    for err in (b.mount.goto_axes(b.ra.x + 1000, b.dec.x, False), b.mount.set_tracking(True),
                b.mount.calibrate(), b.mount.pulse_guide(0, 500), b.mount.park()):
        assert err == C.ERR_ESTOP
    # closed again: still latched until cleared; cleared: the drives on, the axes uncalibrated
    b.safety.opened = False
    b.run(0.5)
    assert b.mount.estop and b.safety.enabled == [False, False]
    assert b.mount.clear_fault() == C.OK
    assert not b.mount.estop and all(b.safety.enabled)
    assert b.ra.mode == C.MODE_UNCALIBRATED and not b.ra.calibrated and b.ra.reason == C.REASON_NONE
    assert b.mount.goto_axes(b.ra.x + 1000, b.dec.x, False) == C.ERR_NOT_CALIBRATED
    assert b.mount.calibrate() == C.OK                # the host calibrates again
    b.run_until(lambda bd: bd.ra.mode == C.MODE_IDLE and bd.dec.mode == C.MODE_IDLE, 600)
    assert b.ra.calibrated and b.dec.calibrated


def test_a_clear_with_the_loop_still_open_clears_nothing(sim_board):
    b = sim_board
    b.safety.opened = True
    b.run(0.1)
    assert b.mount.clear_fault() == C.ERR_ESTOP and b.mount.estop
    assert b.safety.enabled == [False, False]


def test_a_drive_fault_switches_off_that_drive_only_and_it_resyncs(sim_board):
    b = sim_board
    assert b.mount.set_tracking(True) == C.OK
    b.run(2)
    b.parts["ra"].servo.alarm = True                 # the RA drive's alarm
    b.run(0.1)
    assert b.ra.mode == C.MODE_FAULT and b.safety.enabled == [False, True]
    assert b.dec.mode == C.MODE_TRACKING              # the other axis goes on
    b.parts["ra"].servo.turn_by_hand(600.0)          # someone turns the free RA axis by 10'
    b.parts["ra"].servo.alarm = False
    assert b.mount.clear_fault() == C.OK
    assert b.safety.enabled == [True, True]
    assert b.ra.mode == C.MODE_UNCALIBRATED and not b.ra.calibrated   # X no longer trusted
    assert b.dec.calibrated and b.dec.mode == C.MODE_TRACKING


def test_the_maintenance_stop_holds_the_drives_off(sim_board):
    b = sim_board
    b.mount.hold_drives_off()
    b.run(1.0)
    assert b.safety.enabled == [False, False]
