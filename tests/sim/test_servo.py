"""The simulated drive train shows what seed 000 measured: PE, lag, backlash."""

import math

import numpy as np
from axis import codes as C


def test_periodic_error_is_1_arcsec_at_55s_while_tracking(sim_board):
    b = sim_board
    assert b.mount.set_tracking(True) == C.OK
    b.run(10)
    t, err = [], []
    b.observers.append(lambda bd: (t.append(bd.elapsed_s),
                                   err.append(bd.true_angle_arcsec("ra") - bd.machine_arcsec("ra"))))
    b.run(330)                                 # six periods
    t = np.array(t)
    e = np.array(err) - np.mean(err)
    w = 2 * math.pi / 55.0
    A = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t), t - t.mean()])
    coef, *_ = np.linalg.lstsq(A, e, rcond=None)
    amp = math.hypot(coef[0], coef[1])
    print(f"periodic error while tracking: {amp:.3f} arcsec at 55 s (seed 000 §6: 1 arcsec)")
    assert abs(amp - 1.0) < 0.05


def test_following_error_and_backlash(sim_board):
    b = sim_board
    ra = b.ra
    mech = b.ra_sim.mech
    b.ra_sim.mech.pe = []                      # isolate lag and backlash
    assert ra.goto_fixed(ra.x + 2000) == C.OK  # take up the backlash on the + side, stop
    b.run_until(lambda bd: ra.mode == C.MODE_IDLE, 60)
    rest = b.machine_arcsec("ra") - b.true_angle_arcsec("ra")
    assert ra.goto_fixed(ra.x + ra.cfg.mdeg_to_pulses(20000)) == C.OK
    b.run(8)                                   # cruising at 1 deg/s
    lag = b.machine_arcsec("ra") - b.true_angle_arcsec("ra") - rest
    expected = 3600.0 * mech.servo_lag_s
    print(f"following error at 1 deg/s: {lag:.2f} arcsec (tau*v = {expected:.2f})")
    assert abs(lag - expected) < 0.3
    b.run_until(lambda bd: ra.mode == C.MODE_IDLE, 60)
    fwd = b.machine_arcsec("ra") - b.true_angle_arcsec("ra")
    assert ra.goto_fixed(ra.x - ra.cfg.mdeg_to_pulses(1000)) == C.OK
    b.run_until(lambda bd: ra.mode == C.MODE_IDLE, 60)
    back = b.machine_arcsec("ra") - b.true_angle_arcsec("ra")
    print(f"backlash seen on reversal: {fwd - back:.2f} arcsec (model {mech.backlash_arcsec})")
    assert abs((fwd - back) - mech.backlash_arcsec) < 0.2
