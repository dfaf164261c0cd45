"""Seed 000 §5.1 tracking calibration on the virtual board with an unknown gear-ratio error (python -m
sim.scenarios calibrate-tracking: the host tool's eq 18 and gear search in the loop)."""

import argparse

import pytest

from sim.scenarios import calibrate_tracking as ct


def args(**kw):
    p = argparse.ArgumentParser()
    ct.add_arguments(p)
    a = p.parse_args([])
    for k, v in kw.items():
        setattr(a, k, v)
    return a


@pytest.mark.parametrize("seed,err", [(1, -2.6e-3), (2, -2.6e-3), (3, 1.1e-3), (4, -4.0e-4)])
def test_converges_within_3_iterations(seed, err):
    r = ct.run(args(seed=seed, true_ratio_error=err))
    it = r["iterations"]
    print(f"seed {seed}, gear error {err:+.1e}: {len(it)} iteration(s), final drift "
          f"{it[-1]['drift_arcsec_per_20min']:+.3f}\" per 20 min, F {r['final']['F']} j {r['final']['j']} "
          f"k {r['final']['k']}")
    assert r["converged"] and len(it) <= 3
    assert abs(it[-1]["drift_arcsec_per_20min"]) < 0.1
    final_w = r["final"]["F"] * r["final"]["j"] / r["final"]["k"]
    # independent check: 0.1" per 20 min is a relative rate error of 5.5e-6
    assert abs(final_w / r["true_W"] - 1) < 8e-6


def test_changing_the_drive_gear_does_not_jump_the_motor():
    b = ct.make_board(0.0, 5)
    servo = b.parts["ra"].servo
    before = b.true_angle_arcsec("ra")
    ct.set_gear(b, 31989, 730)
    b.step(1)
    assert abs(b.true_angle_arcsec("ra") - before) < 1.0       # one tick of tracking, no jump
    assert (servo.m.egear_j, servo.m.egear_k) == (31989, 730)


def test_refuses_unbracketed_errors():
    with pytest.raises(ValueError, match="bracket"):
        ct.run(args(true_ratio_error=2e-2, run_s=120))
