"""Seed 000 §5.3-5.4's pointing runs as the paper ran them (sim/paper_pointing.py)."""

import json

import pytest

from sim.paper_pointing import PAPER_T_H, PaperRuns, main
from sim.pointing_session import Session
from sim.sky import MountErrors


def test_absolute_run_grows_toward_the_horizon_and_is_the_same_out_and_back():
    a = PaperRuns(seed=5).absolute(iterations=3)
    assert len(a) == len(PAPER_T_H) == 9
    assert a[0] < 1.0 and a[-1] < 1.0                 # at the zenith, where it was synced: solver noise
    out = a[:5]
    assert all(x < y for x, y in zip(out, out[1:])), out     # 0 -> 20 h: larger at every step down
    # no backlash in this sky model: forward and backward at the same commanded places agree
    for k in range(1, 5):
        assert abs(a[k] - a[8 - k]) < 1.0, (k, a)
    assert max(a) < 30.0


def test_relative_run_is_limited_by_the_solver():
    r = PaperRuns(seed=5).relative(iterations=3)
    assert len(r) == 5 and max(r) < 1.0               # two solves of 0.2" noise each


def test_flip_error_is_the_geometry_that_changes_sign_across_the_pier():
    none = PaperRuns(session=Session(errors=MountErrors.none(), seed=5)).flip(3)
    assert max(none) < 1.0                            # a perfect mount flips cleanly
    real = PaperRuns(seed=5).flip(3)
    assert min(real) > 10.0                           # collimation 8" and non-perpendicularity 5", both sides


def test_both_corrections_of_section_5_4_remove_the_error():
    c = PaperRuns(seed=5).correction(21.0)
    assert c["before_arcsec"] > 5.0
    assert c["after_move_arcsec"] < 1.0 and c["after_resync_arcsec"] < 1.0


def test_the_cli_prints_the_paper_beside_the_simulation(capsys):
    assert main(["--iterations", "1"]) == 0
    out = capsys.readouterr().out
    assert "P0-6" in out and "paper          7    14" in out and "P0-9" in out
    assert main(["--json", "--iterations", "1"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert set(res) == {"absolute", "relative", "flip", "correction", "project"}
    with pytest.raises(SystemExit):
        main(["--iterations", "0"])
