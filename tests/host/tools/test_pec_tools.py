"""The pec and backlash tools: the real PHD2 log, reversal-test files, bad input (their simulated runs:
tests/sim/scenarios)."""

import csv
import os

import numpy as np
import pytest

from host.tools import backlash as bl
from host.tools.__main__ import main

LOG = os.path.join(os.path.dirname(__file__), "..", "..", "..", "..", "shared", "data", "phd2",
                   "PHD2_GuideLog_2022-03-18_210258.txt")


def _args(**kw):
    import argparse
    base = dict(frames=None, axis="dec", rate=7.52)
    base.update(kw)
    return argparse.Namespace(**base)


def test_backlash_from_a_reversal_test_file(tmp_path):
    rng = np.random.default_rng(2)
    p = tmp_path / "rev.csv"
    pos, flank, b_true = 0.0, -1, 3.0
    rows = [("-", 0, 0.0)]
    for run in range(16):
        d = "N" if run % 2 == 0 else "S"
        s = 1 if d == "N" else -1
        for _ in range(1 + run % 3):
            move = 7.52 * 1.5
            if s != flank:                       # crossing the dead zone first
                move -= b_true
                flank = s
            pos += s * move
            rows.append((d, 1500, pos + rng.normal(0, 0.1)))
    with open(p, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["direction", "duration_ms", "offset_arcsec"])
        w.writerows(rows)
    r = bl.run(_args(frames=str(p)))
    assert abs(r["backlash"] - b_true) < 0.3 and abs(r["scale_error"]) < 0.03
    with open(p, "a") as f:
        f.write("X,100,1\n")
    with pytest.raises(ValueError, match="direction 'X'"):
        bl.run(_args(frames=str(p)))
    p.write_text("direction,duration_ms,offset_arcsec\nN,100,0\nS,100,1\n")
    with pytest.raises(ValueError, match="at least 4"):
        bl.run(_args(frames=str(p)))


def test_pec_tool_refuses_without_a_source(capsys):
    assert main(["pec"]) == 2
    assert "give a source" in capsys.readouterr().err


@pytest.mark.skipif(not os.path.exists(LOG), reason="the real PHD2 log lives in ../shared/data")
def test_pec_diagnosis_of_a_real_phd2_log(tmp_path, capsys):
    """Another mount's log: with its worm declared (144 turns per axis turn), the tool names the
    598 s worm error and its harmonic; alone, the log cannot give a loadable model."""
    assert main(["pec", "--phd2-log", LOG, "--worm-ratio", "144", "--gearbox-ratio", "4", "--json"]) == 0
    import json
    r = json.loads(capsys.readouterr().out)
    worm = {c["harmonic"]: c for c in r["components"] if c["part"] == "worm"}
    assert abs(worm[1]["period_s"] - 598.36) < 0.1 and 7.5 < worm[1]["amplitude_arcsec"] < 9.0
    assert 1.5 < worm[2]["amplitude_arcsec"] < 2.5
    assert r["anchored"] is False
    assert main(["pec", "--phd2-log", LOG, "--worm-ratio", "144", "--save", str(tmp_path / "m.json")]) == 2
    assert "does not tie the phases" in capsys.readouterr().err
