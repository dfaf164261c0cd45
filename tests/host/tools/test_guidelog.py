"""PHD2 guide-log parsing and analysis: the real log in ../shared/data/phd2, and synthetic quirks."""

import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from host.tools import guidelog, phd2log

REAL = os.path.join(os.path.dirname(__file__), "..", "..", "..", "..", "shared", "data", "phd2",
                    "PHD2_GuideLog_2022-03-18_210258.txt")
REAL = os.path.abspath(REAL)
needs_real = pytest.mark.skipif(not os.path.exists(REAL), reason="shared/data/phd2 not present")


@needs_real
def test_real_log_structure_and_quirks():
    with open(REAL, encoding="utf-8") as f:
        logs = phd2log.parse(f.read())
    assert len(logs) == 1 and logs[0].version == "unknown"          # empty version field
    secs = logs[0].sections
    assert len(secs) == 10
    assert all(s.pixel_scale == 6.04 for s in secs)
    assert all(s.guide_speed_arcsec_s("ra") is None for s in secs)   # "Unknown"
    assert secs[0].rate_px_s("ra") == 0.420 and secs[0].rate_px_s("dec") == 1.190
    last = secs[-1]
    assert last.ended is None and sum(r.dropped for r in last.rows) == 80
    reasons = {r.drop_reason for r in last.rows if r.dropped}
    assert "Star lost - low SNR" in reasons and all(x.startswith("Star lost") for x in reasons)
    assert all(s.info for s in secs)                                 # INFO lines kept with the section


@needs_real
def test_real_log_rms_matches_an_independent_reading():
    text = open(REAL, encoding="utf-8").read().splitlines()
    a = text.index("Guiding Begins at 2022-03-18 21:17:07")
    b = text.index("Guiding Ends at 2022-03-18 22:03:31")
    ra = [float(line.split(",")[5]) for line in text[a:b] if re.match(r"^\d+,[\d.]+,\"Mount\"", line)]
    mean = sum(ra) / len(ra)
    want = math.sqrt(sum((v - mean) ** 2 for v in ra) / len(ra))        # PHD2's RMS: the standard deviation
    want0 = math.sqrt(sum(v * v for v in ra) / len(ra))
    r = subprocess.run([sys.executable, "-m", "host.tools", "guidelog", REAL, "--section", "4", "--json",
                        "--parts", "worm:144"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)["sections"][0]
    assert s["ra_rms_px"] == pytest.approx(want, rel=1e-12) and s["ra_rms0_px"] == pytest.approx(want0, rel=1e-12)
    assert s["ra_rms_arcsec"] == pytest.approx(want * 6.04, rel=1e-12)
    # the Celestron AVX's 144-tooth worm: 598.4 s at the sidereal rate
    assert s["pe_part"]["part"] == "worm" and s["pe_part"]["harmonic"] == 1
    assert abs(s["pe_period_s"] - 598.4) / 598.4 < 0.03
    assert s["ra_rate_source"] == "calibration rate"


SYNTH_HEAD = """PHD2 version 2.6.11, Log version 2.5. Log enabled at 2024-01-01 20:00:00

Calibration Begins at 2024-01-01 20:00:10
Direction = West, Pixel scale = 1.00 arc-sec/px
Direction,Step,dx,dy,x,y,Dist
West,0,0.000,0.000,0.000,0.000,0.000
West,1,2.000,0.100,2.000,0.100,2.002
Calibration complete, mount = Sim.

Guiding Begins at 2024-01-01 20:01:00
Pixel scale = 1.00 arc-sec/px, Binning = 1, Focal length = 1000 mm
Mount = Sim, connected, guiding enabled, xAngle = 0.0, xRate = 5.000, yAngle = 90.0, yRate = 5.000, parity = +/+,
RA Guide Speed = 7.5 a-s/s, Dec Guide Speed = 7.5 a-s/s, Cal Dec = 10.0
Frame,Time,mount,dx,dy,RARawDistance,DECRawDistance,RAGuideDistance,DECGuideDistance,RADuration,RADirection,DECDuration,DECDirection,XStep,YStep,StarMass,SNR,ErrorCode
"""


def synthetic_log(period=480.0, amp=2.0, n=900, dt=2.0, seed=3, cut=False):
    """Unguided PE + drift, a proportional guider's pulses, rows written as PHD2 would."""
    rng = np.random.default_rng(seed)
    lines = [SYNTH_HEAD]
    applied = 0.0
    for i in range(1, n + 1):
        t = i * dt
        true = amp * math.sin(2 * math.pi * t / period) + 0.002 * t
        raw = true - applied + rng.normal(0, 0.05)
        corr = 0.7 * raw
        ms = int(round(abs(corr) / 7.5 * 1000))
        d = "W" if corr > 0 else "E"
        applied += (1 if d == "W" else -1) * 7.5 * ms / 1000
        if i == 100:
            lines.append("INFO: DITHER by 1.000, 0.500, new lock pos = 100, 100\n")
        if i == 200:
            lines.append(f'{i},{t:.3f},"DROP",,,,,,,,,,,,,0,0.00,2,"Star lost - low mass"\n')
            continue
        lines.append(f'{i},{t:.3f},"Mount",0,0,{raw:.4f},0.0000,{corr:.4f},0.0000,{ms},{d},0,,,,1000,20.0,0\n')
    text = "".join(lines)
    if cut:
        text = text.rstrip("\n")
        text = text[: text.rfind(",") - 3]          # the file ends in the middle of a row
    return text


def test_synthetic_pe_recovered_through_the_guide_pulses(tmp_path):
    p = tmp_path / "g.txt"
    p.write_text(synthetic_log())
    r = json.loads(subprocess.run([sys.executable, "-m", "host.tools", "guidelog", str(p), "--json",
                                   "--parts", "worm:179.5", "--plot-dir", str(tmp_path / "png")],
                                  capture_output=True, text=True).stdout)
    s = r["sections"][0]
    assert r["logs"][0]["calibrations"] == 1 and r["logs"][0]["version"] == "2.6.11"
    assert abs(s["pe_period_s"] - 480) / 480 < 0.02
    assert abs(s["pe_amplitude_arcsec"] - 2.0) < 0.1
    assert s["ra_drift_arcsec_s"] == pytest.approx(0.002, abs=3e-4)
    assert s["ra_rate_source"] == "guide speed" and s["dropped"] == 1
    assert s["drop_reasons"] == ["Star lost - low mass"]
    assert s["pe_part"]["part"] == "worm" and s["pe_part"]["mismatch"] < 0.01
    assert len(s["plots"]) == 3 and all(os.path.getsize(f) > 5000 for f in s["plots"])


def test_a_period_far_from_every_part_names_no_part(tmp_path):
    """The simulator's 55 s error against the MTM-500's worm (255 s) and motor (25.5 s): no part is
    within 10 %, so none is named (it once said "worm (x3, 85.0 s, off by 49.4 %)")."""
    p = tmp_path / "g.txt"
    p.write_text(synthetic_log(period=55.0, amp=1.0, n=400))
    out = subprocess.run([sys.executable, "-m", "host.tools", "guidelog", str(p)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "no known part within 10 %" in out.stdout and "part worm" not in out.stdout
    r = json.loads(subprocess.run([sys.executable, "-m", "host.tools", "guidelog", str(p), "--json"],
                                  capture_output=True, text=True).stdout)
    part = r["sections"][0]["pe_part"]
    assert part["part"] is None and part["mismatch"] > 0.10 and part["nearest"] in ("worm", "motor")


def test_appended_logs_and_a_file_cut_mid_row():
    text = synthetic_log(n=120) + synthetic_log(n=150, cut=True).replace(
        "PHD2 version 2.6.11", "PHD2 version ")
    logs = phd2log.parse(text)
    assert len(logs) == 2 and logs[1].version == "unknown"
    assert len(logs[0].sections[0].rows) == 120
    s = logs[1].sections[0]
    assert s.truncated and len(s.rows) == 149                       # the cut row is dropped, not guessed
    assert logs[0].calibrations[0].complete and len(logs[0].calibrations[0].steps) == 2


def test_bad_parts_spec_is_refused():
    with pytest.raises(ValueError, match="name:turns"):
        guidelog.parse_parts("worm=144")
