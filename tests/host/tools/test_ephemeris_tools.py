"""The ephemeris and drift-scan tools from the command line: known answers and clear refusals."""

import json
import math
import os
import subprocess
import sys

import pytest

TABLE = os.path.join(os.path.dirname(os.path.dirname(__file__)), "data", "aurora_seed002.txt")


def tool(*args):
    return subprocess.run([sys.executable, "-m", "host.tools", *args], capture_output=True, text=True)


def test_ephemeris_tool_interpolates_table1_and_gives_ascom_rates():
    r = tool("ephemeris", TABLE, "--at", "2005-03-16T00:00:00Z", "--geocentric", "--linear", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    row = d["at"][0]
    # between the 03-15 and 03-17 rows, close to their mean but not on the chord (the path curves)
    mean_ra_h = (13 + 21 / 60 + 19.2938 / 3600 + 13 + 20 / 60 + 4.5556 / 3600) / 2
    assert abs(row["ra_h"] - mean_ra_h) * 15 * 3600 < 20
    assert 4.0 < row["linear_error_arcsec"] < 9.0
    assert row["ra_rate_s_per_sidereal_s"] == pytest.approx(-74.7382 / 172800 / 1.0027379, rel=0.03)
    topo = json.loads(tool("ephemeris", TABLE, "--at", "2005-03-16T00:00:00Z", "--json").stdout)["at"][0]
    shift = math.hypot((topo["ra_h"] - row["ra_h"]) * 15 * 3600 * math.cos(math.radians(row["dec_deg"])),
                       (topo["dec_deg"] - row["dec_deg"]) * 3600)
    assert 0.5 < shift < 3.6                                 # parallax at 2.4 AU


def test_ephemeris_tool_refuses_what_it_cannot_do(tmp_path):
    r = tool("ephemeris", TABLE, "--at", "2005-04-02T00:00:00Z")
    assert r.returncode == 2 and "no extrapolation" in r.stderr
    r = tool("ephemeris", TABLE, "--at", "yesterday")
    assert r.returncode == 2 and "not an ISO time" in r.stderr
    bad = tmp_path / "bad.txt"
    bad.write_text("hello\n")
    r = tool("ephemeris", str(bad))
    assert r.returncode == 2 and "not an ephemeris table" in r.stderr


def test_drift_scan_line_rate():
    d = json.loads(tool("drift-scan", "--pixel-um", "9", "--focal-mm", "1000", "--dec", "0", "--rows", "2048",
                        "--json").stdout)
    assert d["pixel_scale_arcsec"] == pytest.approx(math.degrees(9e-6) * 3600, rel=1e-9)   # 9 um at 1 m: 9e-6 rad
    assert d["line_rate_hz"] == pytest.approx(15.041067178669 / d["pixel_scale_arcsec"], rel=1e-9)
    d60 = json.loads(tool("drift-scan", "--pixel-um", "9", "--focal-mm", "1000", "--dec", "60", "--json").stdout)
    assert d60["line_rate_hz"] == pytest.approx(d["line_rate_hz"] / 2, rel=1e-9)     # cos 60 deg
    assert d["exposure_s"] == pytest.approx(2048 / d["line_rate_hz"])
    r = tool("drift-scan", "--pixel-um", "9", "--focal-mm", "1000", "--dec", "90")
    assert r.returncode == 2 and "pole" in r.stderr
