"""calibrate-tracking at the telescope (seed 000 §5.1): eq 18 and the drive gear from runs measured by
plate solves, PHD2 guide logs or numbers; every bad input named."""

import csv
import datetime as dt
import math
from fractions import Fraction

import numpy as np
import pytest

from host.tools import calibrate_tracking as ct
from host.tools.__main__ import main
from host.units import SIDEREAL_ARCSEC_S

F = 100
W_TRUE = 4381.7125                              # what the mount really needs (the nominal is 4393.48)


def axis_rate_error(j, k):
    """arcsec of axis per s, + = the axis runs fast, for a drive gear j/k on this mount."""
    return SIDEREAL_ARCSEC_S * (F * j / k / W_TRUE - 1)


def solves_csv(path, j, k, seconds=600, every_s=10, noise_arcsec=0.3, seed=1):
    """The finder's solved centres while tracking: RA falls when the axis runs fast."""
    rng = np.random.default_rng(seed)
    t0 = dt.datetime(2026, 12, 16, 21, 0, tzinfo=dt.UTC)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["when_utc", "ra_deg", "dec_deg"])
        for i in range(int(seconds / every_s) + 1):
            t = i * every_s
            ra = 359.999 - (axis_rate_error(j, k) * t + rng.normal(0, noise_arcsec)) / 3600   # across RA 0h
            w.writerow([(t0 + dt.timedelta(seconds=t)).isoformat(), f"{ra % 360:.7f}", "30.0"])
    return str(path)


HEAD = """PHD2 version 2.6.11, Log version 2.5. Log enabled at 2026-12-16 20:00:00

Guiding Begins at 2026-12-16 20:01:00
Pixel scale = 1.20 arc-sec/px, Binning = 1, Focal length = 1000 mm
Mount = Alpaca, connected, guiding enabled, xAngle = 0.0, xRate = 5.000, yAngle = 90.0, yRate = 5.000, parity = +/+,
RA Guide Speed = 7.5 a-s/s, Dec Guide Speed = 7.5 a-s/s, Cal Dec = 30.0
Frame,Time,mount,dx,dy,RARawDistance,DECRawDistance,RAGuideDistance,DECGuideDistance,RADuration,RADirection,DECDuration,DECDirection,XStep,YStep,StarMass,SNR,ErrorCode
"""


def phd2_log(path, j, k, seconds=900, every_s=2.0, seed=2):
    """A guided run: the star's unguided drift (the gear's rate error, plus a 1"/55 s periodic error) is
    corrected by a proportional guider; PHD2 logs the offsets and the pulses."""
    rng = np.random.default_rng(seed)
    scale, speed = 1.2, 7.5
    lines, applied = [HEAD], 0.0
    for i in range(1, int(seconds / every_s) + 1):
        t = i * every_s
        true_px = (-axis_rate_error(j, k) * math.cos(math.radians(30)) * t + math.sin(2 * math.pi * t / 55)) / scale
        raw = true_px - applied + rng.normal(0, 0.1)
        ms = int(round(abs(0.7 * raw) * scale / speed * 1000))
        d = "W" if raw > 0 else "E"
        applied += (1 if d == "W" else -1) * speed / scale * ms / 1000
        lines.append(f'{i},{t:.3f},"Mount",0,0,{raw:.4f},0.0000,{0.7 * raw:.4f},0.0000,{ms},{d},0,,,,1000,20.0,0\n')
    path.write_text("".join(lines))
    return str(path)


def args(*runs, **kw):
    import argparse
    p = argparse.ArgumentParser()
    ct.add_arguments(p)
    a = p.parse_args([x for r in runs for x in ("--run", r)])
    for key, v in kw.items():
        setattr(a, key, v)
    return a


def gear_w(r):
    return F * r["j"] / r["k"]


def test_eq_18_on_exact_drifts_gives_the_true_rate():
    j1, k1, j2, k2 = 2031, 46, 2011, 46                  # W 4415.2 and 4371.7 Hz: either side of W_TRUE
    r = ct.run(args(f"{j1}:{k1}:{axis_rate_error(j1, k1)!r}", f"{j2}:{k2}:{axis_rate_error(j2, k2)!r}"))
    assert r["bracketed"] and abs(r["W3"] / W_TRUE - 1) < 1e-9          # the rate is linear in W
    assert abs(gear_w(r) / W_TRUE - 1) < 2e-7                            # the best j/k <= 32765
    assert r["j"] <= ct.JK_MAX and r["k"] <= ct.JK_MAX and r["unit"] == "arcsec"
    assert abs(r["total_ratio"] - 3380 * W_TRUE / 4393.478) < 0.2


def test_from_plate_solves_of_the_finder(tmp_path):
    a = solves_csv(tmp_path / "run1.csv", 2031, 46, seed=1)
    b = solves_csv(tmp_path / "run2.csv", 2011, 46, seed=2)
    r = ct.run(args(f"2031:46:{a}", f"2011:46:{b}"))
    # 61 solves of 0.3" over 600 s: the slope to ~2e-4 "/s, W3 to ~2e-5 of W
    assert abs(gear_w(r) / W_TRUE - 1) < 1e-4
    assert r["runs"][0]["drift_per_s"] > 0 > r["runs"][1]["drift_per_s"]       # + = the axis runs fast
    assert r["runs"][0]["run_s"] == pytest.approx(600)
    assert "numerator j" in ct.report(r)


def test_from_phd2_guide_logs_and_a_third_run_refines(tmp_path):
    a = phd2_log(tmp_path / "g1.txt", 2031, 46, seed=3)
    b = phd2_log(tmp_path / "g2.txt", 2011, 46, seed=4)
    r = ct.run(args(f"2031:46:{a}", f"2011:46:{b}"))
    assert r["unit"] == "px" and abs(gear_w(r) / W_TRUE - 1) < 1e-4
    # the next night: a run at the new gear, drifting far less; it replaces the farther run of its side
    c = phd2_log(tmp_path / "g3.txt", r["j"], r["k"], seconds=1800, seed=5)
    r2 = ct.run(args(f"2031:46:{a}", f"2011:46:{b}", f"{r['j']}:{r['k']}:{c}#1", goal=0.5))
    assert 2 in r2["used"] and r2["best_run"] == 2 and r2["converged"]
    assert abs(gear_w(r2) / W_TRUE - 1) < 1e-4


def test_unbracketed_runs_extrapolate_and_say_so():
    j1, k1, j2, k2 = 2031, 46, 2021, 46                  # both above W_TRUE: both run fast
    r = ct.run(args(f"{j1}:{k1}:{axis_rate_error(j1, k1)!r}", f"{j2}:{k2}:{axis_rate_error(j2, k2)!r}"))
    assert not r["bracketed"] and abs(r["W3"] / W_TRUE - 1) < 1e-9
    assert "extrapolation" in ct.report(r)


def test_secant_is_eq_18():
    # W3 = W2 - Q2 (W1 - W2) / (Q1 - Q2) with the paper's form
    assert ct.secant_w(4400, 3.0, 4380, -1.0) == Fraction(4380) + Fraction(1) * 20 / 4
    with pytest.raises(ValueError, match="drift alike"):
        ct.secant_w(4400, 1.0, 4380, 1.0)


@pytest.mark.parametrize("runs,message", [
    (["2031:46:0.01"], "at least two"),
    (["2031:46:0.01", "2031:46:-0.01"], "one gear setting"),
    (["2031:46", "2011:46:-0.01"], "J:K:SOURCE"),
    (["2031:x:0.01", "2011:46:-0.01"], "whole numbers"),
    (["40000:46:0.01", "2011:46:-0.01"], "1..32765"),
    (["2031:46:/nonexistent.txt", "2011:46:-0.01"], "neither a number nor a file"),
])
def test_bad_runs_are_named(runs, message, capsys):
    argv = ["calibrate-tracking"] + [x for r in runs for x in ("--run", r)]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_mixed_sources_and_short_runs_are_refused(tmp_path, capsys):
    a = solves_csv(tmp_path / "run1.csv", 2031, 46)
    assert main(["calibrate-tracking", "--run", f"2031:46:{a}", "--run", "2011:46:-0.01"]) == 2
    assert "mix drift sources" in capsys.readouterr().err
    short = solves_csv(tmp_path / "short.csv", 2011, 46, seconds=60)
    assert main(["calibrate-tracking", "--run", f"2031:46:{a}", "--run", f"2011:46:{short}"]) == 2
    assert "shorter than --min-duration" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("when_utc,ra_deg\n2026-12-16T21:00:00,abc\n")
    assert main(["calibrate-tracking", "--run", f"2031:46:{a}", "--run", f"2011:46:{bad}"]) == 2
    assert "bad.csv:2" in capsys.readouterr().err
