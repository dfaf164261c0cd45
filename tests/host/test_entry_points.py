"""The documented entry points start from a fresh interpreter (outside the source tree's cwd)."""

import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(*args):
    env = dict(os.environ, PYTHONPATH=ROOT)
    return subprocess.run([sys.executable, "-m", *args], cwd="/", env=env, capture_output=True, text=True,
                          timeout=60)


def test_bridge_help_names_the_pointing_model_file():
    r = run("host.ascom_bridge", "--help")
    assert r.returncode == 0, r.stderr
    assert "--pointing-model" in r.stdout


def test_pointing_model_tool_simulates_fits_and_refuses_bad_input(tmp_path):
    pts = tmp_path / "points.csv"
    r = run("host.tools", "pointing-model", "--simulate", "20", "--out", str(pts), "--save",
            str(tmp_path / "m.json"), "--plot", str(tmp_path / "r.png"), "--json")
    assert r.returncode == 0, r.stderr
    import json
    res = json.loads(r.stdout)
    assert res["points"] == 20 and res["rms_arcsec"] < 1.0 and "MA" in res["terms"]
    assert (tmp_path / "r.png").stat().st_size > 10000
    again = run("host.tools", "pointing-model", str(pts), "--json")
    assert abs(json.loads(again.stdout)["rms_arcsec"] - res["rms_arcsec"]) < 1e-4, again.stderr   # the file holds the points
    wrong = run("host.tools", "pointing-model", str(pts), "--mount", "altaz")
    assert wrong.returncode == 2 and "wrong mount type" in wrong.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("when_utc,ha_deg,dec_deg,axis1_deg,axis2_deg\n2026-12-13,1,2,x,4\n")
    r = run("host.tools", "pointing-model", str(bad))
    assert r.returncode == 2 and "row 2" in r.stderr
    r = run("host.tools", "pointing-model", str(pts), "--terms", "IH,XX")
    assert r.returncode == 2 and "unknown pointing term 'XX'" in r.stderr
