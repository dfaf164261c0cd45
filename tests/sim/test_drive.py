"""Seed 000 §3.2 and §6: drive torque in each mode, and the overload alarm."""

from axis import codes as C

from sim.board import Board, default_ra


def mean_abs_torque(b, seconds):
    vals = []
    b.observers.append(lambda bd: vals.append(abs(bd.parts["ra"].servo.torque_nm)))
    b.run(seconds)
    b.observers.pop()
    return sum(vals) / len(vals)


def test_torque_by_mode_matches_the_papers_table(sim_board):
    b = sim_board
    ra = b.ra
    assert b.mount.set_tracking(True) == C.OK
    b.run(5)
    tracking = mean_abs_torque(b, 20)
    assert ra.goto_tracking(ra.x + ra.cfg.mdeg_to_pulses(30000)) == C.OK
    b.run(5)
    slewing = mean_abs_torque(b, 15)
    print(f"motor torque: tracking {tracking:.3f} N*m (paper 0.09), slewing {slewing:.3f} N*m (paper 0.14)")
    assert abs(tracking - 0.09) < 0.03
    assert abs(slewing - 0.14) < 0.04


def test_overload_raises_alarm_and_firmware_latches_fault():
    ra = default_ra()
    ra.mech.unbalance_worm_nm = 80.0          # far beyond the limiting unbalance of seed 000 §3.2
    ra.mech.balance_angle_arcsec = 0.0
    b = Board(ra)
    b.calibrate(timeout_s=120)        # the drive trips while the axis turns; the firmware latches it
    b.run(1)
    assert b.parts["ra"].servo.alarm
    assert b.ra.mode == C.MODE_FAULT and b.ra.reason == C.REASON_DRIVE_ALARM
    assert b.parts["ra"].engine.rate_hz() == 0.0
    assert b.mount.goto_ha_dec(0, 0, True) == C.ERR_FAULT
