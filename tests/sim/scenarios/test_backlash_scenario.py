"""The backlash reversal test on the simulated Dec worm, written as the telescope's CSV and analysed by
the host tool (python -m sim.scenarios backlash)."""

import argparse
import csv

import pytest

from sim.scenarios import backlash as sc


@pytest.mark.parametrize("true", [0.0, 4.0, 10.0])
def test_backlash_measured_on_the_simulated_worm(true, tmp_path):
    out = tmp_path / "reversal.csv"
    r = sc.run(argparse.Namespace(backlash=true, out=str(out), seed=4))
    # the simulated drive loses 0.1" more than its worm's dead zone (servo settling)
    assert abs(r["backlash"] - true) < max(0.6, 3 * r["sigma"])
    assert r["runs_used"] >= 15
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows[0]["direction"] == "-" and {r["direction"] for r in rows[1:]} == {"N", "S"}
    assert all(r["duration_ms"] == "2000" for r in rows[1:])


def test_refuses_an_impossible_backlash():
    with pytest.raises(ValueError, match="out of range"):
        sc.run(argparse.Namespace(backlash=-1.0, out=None, seed=4))
