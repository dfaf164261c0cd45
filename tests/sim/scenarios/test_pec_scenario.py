"""python -m sim.scenarios pec: learned by guiding on the simulated mount, saved as the host tool saves it."""

import json

from host.pec.model import PecModel
from sim.scenarios.__main__ import main


def test_pec_scenario_learns_saves_and_the_after_error_is_small(tmp_path, capsys):
    model = tmp_path / "pec.json"
    assert main(["pec", "--save", str(model), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["unguided_before_rms_arcsec"] > 1.0 and r["unguided_after_rms_arcsec"] <= 0.1
    # the worm named; the 55 s error belongs to no declared part (docs/pec.md): found, not named
    assert "worm" in {c["part"] for c in r["components"]}
    assert any(c["part"] == "unknown" and abs(c["period_s"] - 55.0) < 0.5 for c in r["components"])
    assert len(PecModel.load(str(model)).components) == len(r["components"])


def test_pec_scenario_refuses_a_bad_cycle_count(capsys):
    assert main(["pec", "--cycles", "0"]) == 2
    assert "--cycles" in capsys.readouterr().err
