"""Seed 000 P0-2: power-on calibration from the 12-bit absolute encoder.

The paper reaches 1-2'; the requirement is 2' with the default encoder edge
noise (0.25 count RMS = 79").  The figure reached is printed.
"""

import random
import statistics

from axis import codes as C

from sim.board import Board, default_dec, default_ra


def calibrated_errors(seed, ra_start_deg, dec_start_deg):
    ra = default_ra()
    dec = default_dec()
    ra.mech.start_arcsec = ra_start_deg * 3600
    dec.mech.start_arcsec = dec_start_deg * 3600
    b = Board(ra, dec, seed=seed)
    assert b.ra.mode == C.MODE_UNCALIBRATED
    b.calibrate()
    out = []
    for name in ("ra", "dec"):
        ax = getattr(b.mount, name)
        assert ax.mode == C.MODE_IDLE and ax.calibrated
        err = b.machine_arcsec(name) - b.true_angle_arcsec(name)
        sigma = ax.calib.sigma_pulses * 1_296_000 / ax.cfg.x_rev
        out.append((err, sigma))
    return out


def test_calibration_within_2_arcmin():
    rng = random.Random(43)
    errs = []
    worst_z = 0.0
    for seed in range(12):
        res = calibrated_errors(seed, rng.uniform(20, 340), rng.uniform(20, 340))
        for err, sigma in res:
            errs.append(err)
            worst_z = max(worst_z, abs(err) / max(sigma, 1.0))
    rms = statistics.pstdev(errs + [-e for e in errs])
    worst = max(abs(e) for e in errs)
    print(f"calibration over {len(errs)} axes: RMS {rms:.1f}\", worst {worst:.1f}\" "
          f"(limit 120\"; paper 60-120\"); worst |error|/reported sigma {worst_z:.1f}")
    assert worst <= 120.0
    assert worst_z < 5                 # the reported uncertainty is honest


def test_calibration_near_the_upper_limit_turns_back():
    (err_ra, _), _ = calibrated_errors(5, 351.0, 100.0)
    assert abs(err_ra) <= 120.0


def test_dead_encoder_latches_a_calibration_fault():
    b = Board(seed=2)
    b.parts["ra"].encoder.failed = True       # reads 0 for ever: no edge to find
    b.calibrate()
    assert b.ra.mode == C.MODE_FAULT and b.ra.reason == C.REASON_CALIB_FAILED
    assert not b.ra.calibrated
    assert b.mount.goto_ha_dec(0, 0, True) == C.ERR_FAULT
