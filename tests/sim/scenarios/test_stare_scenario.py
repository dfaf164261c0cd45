"""Seed 002 P2-9 on the simulated telescope: a planned frame series of (94) Aurora taken while the
bridge follows it, reduced by the host's stare tool (plate constants, the mover, MPC lines, O-C)."""

import argparse
import json
import math
import os

import pytest

from host.stare import mpc
from host.tools.__main__ import main as tools
from sim.scenarios import stare as sc

ARCSEC = math.pi / (180 * 3600)


def _args(**kw):
    a = dict(table=sc.TABLE, number=94, night="2005-03-10T20:00:00Z", hours=8.0, frames=5, exposure=60.0,
             follow="object", mag=None, out=None, seed=7)
    a.update(kw)
    return argparse.Namespace(**a)


@pytest.fixture(scope="module")
def night(tmp_path_factory):
    out = tmp_path_factory.mktemp("stare")
    return sc.run(_args(out=str(out))), out


def test_the_series_finds_aurora_and_its_place_to_a_tenth_of_an_arcsec(night):
    r, _ = night
    o = r["object"]
    print(f"\n{o['frames_found']} frames, {o['rate_arcsec_h']:.2f}\"/h; O-C mean {o['o_c_mean_arcsec']}, "
          f"scatter {o['o_c_sigma_arcsec']}; plates {[f['plate_rms_arcsec'] for f in r['frames']]}")
    assert o["frames_found"] == 5 and all(f["ref_stars"] >= 3 for f in r["frames"])
    assert abs(o["rate_arcsec_h"] / r["plan"]["rate_arcsec_h"] - 1) < 0.03         # the ephemeris' motion
    # differential image motion 0.064" per star and axis in 60 s: the night's mean to ~0.05"
    assert all(abs(m) < 0.1 for m in o["o_c_mean_arcsec"]) and all(s < 0.25 for s in o["o_c_sigma_arcsec"])
    assert all(f["plate_rms_arcsec"] < 0.15 for f in r["frames"])
    assert abs(o["places"][0]["mag"] - 12.9) < 0.3
    # the plan: at least 6" of motion over the series, every field with its reference stars
    assert r["plan"]["motion_arcsec"] >= 6.0 and r["plan"]["poorest_field_stars"] >= 3


def test_mpc_lines_carry_the_measured_places(night):
    r, out = night
    lines = open(os.path.join(out, "mpc.txt")).read().splitlines()
    assert len(lines) == 5 and all(len(ln) == 80 for ln in lines)
    for ln, p in zip(lines, r["object"]["places"]):
        back = mpc.parse_observation(ln)
        assert back["number"] == "00094" and back["code"] == "095" and back["note2"] == "C"
        assert abs(back["ra"] - math.radians(p["ra_deg"])) * math.cos(back["dec"]) / ARCSEC < 0.08
        assert abs(back["dec"] - math.radians(p["dec_deg"])) / ARCSEC < 0.06


def test_the_host_tools_reduce_the_saved_frames_alike_and_refuse_bad_input(night, tmp_path, capsys):
    r, out = night
    frames = sorted(str(out / f) for f in os.listdir(out) if f.endswith(".fits"))
    mpc_file = tmp_path / "aurora.txt"
    assert tools(["stare", *frames, "--refcat", str(out / "refcat.csv"), "--ephemeris", sc.TABLE, "--number", "94",
                  "--mpc", str(mpc_file), "--plot", str(tmp_path / "oc.png"), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["object"]["o_c_mean_arcsec"] == pytest.approx(r["object"]["o_c_mean_arcsec"], abs=1e-9)
    assert mpc_file.read_text().splitlines() == open(out / "mpc.txt").read().splitlines()
    assert (tmp_path / "oc.png").stat().st_size > 10000
    # bad input: one frame, no designation, a catalogue without its columns, a file that is no FITS
    assert tools(["stare", frames[0], "--refcat", str(out / "refcat.csv"), "--number", "94"]) == 2
    assert "2 to 10 frames" in capsys.readouterr().err
    assert tools(["stare", *frames, "--refcat", str(out / "refcat.csv")]) == 2
    assert "--number or --designation" in capsys.readouterr().err
    bad = tmp_path / "cat.csv"
    bad.write_text("ra,dec\n1,2\n")
    assert tools(["stare", *frames, "--refcat", str(bad), "--number", "94"]) == 2
    assert "ra_deg, dec_deg, mag" in capsys.readouterr().err
    junk = tmp_path / "junk.fits"
    junk.write_bytes(b"not a fits file")
    assert tools(["stare", frames[0], str(junk), "--refcat", str(out / "refcat.csv"), "--number", "94"]) == 2
    assert "junk.fits" in capsys.readouterr().err


def test_the_planner_on_the_night_and_when_it_cannot(night, tmp_path, capsys):
    _, out = night
    base = ["stare-plan", sc.TABLE, "--refcat", str(out / "refcat.csv"), "--start", "2005-03-10T20:00Z",
            "--end", "2005-03-11T04:00Z", "--json"]
    assert tools(base) == 0
    p = json.loads(capsys.readouterr().out)
    assert len(p["series"]) == 5 and all(s["ref_stars"] >= 3 and s["alt_deg"] >= 25 for s in p["series"])
    assert p["motion_arcsec"] >= 6.0 and "none needed" in p["revisit"]
    # a slow object (or a demand for more motion than an hour shows): revisit, with the interval
    assert tools(base + ["--detect-arcsec", "100"]) == 0
    slow = json.loads(capsys.readouterr().out)
    assert (
        slow["revisit_h"] == pytest.approx(100 / p["rate_arcsec_h"], rel=1e-6)
        and "revisit the field" in slow["revisit"]
    )
    # a catalogue too sparse for 3 reference stars a field: no series, and why
    sparse = tmp_path / "sparse.csv"
    lines = open(out / "refcat.csv").read().splitlines()
    sparse.write_text("\n".join(lines[:3]) + "\n")
    assert tools(base[:3] + [str(sparse)] + base[4:]) == 0
    none = json.loads(capsys.readouterr().out)
    assert none["series"] == [] and "at least 3 reference stars" in none["why"]
    assert tools(base + ["--frames", "11"]) == 2
    assert "2 to 10 frames" in capsys.readouterr().err


def test_following_the_stars_instead_finds_it_too():
    r = sc.run(_args(follow="stars", frames=3))
    o = r["object"]
    assert o["frames_found"] == 3 and all(abs(m) < 0.15 for m in o["o_c_mean_arcsec"])
