"""Seed 002 P2-8's drift scan on the simulated telescope: clocked at the drift-scan tool's line rate the
stars are round; off by e they smear by e x rows pixels along the scan."""

import argparse

import pytest

from sim.scenarios import drift_scan as sc


def _run(**kw):
    a = dict(dec=20.0, ha=0.0, rows=1024, mode="still", scan_rate=5.0, errors="0.001,0.003,0.01", seed=5)
    a.update(kw)
    return sc.run(argparse.Namespace(**a))


def test_standing_still_the_tool_line_rate_gives_round_stars_and_an_error_smears_them():
    r = _run()
    exact, e1, e3, e10 = r["scans"]
    print("\n" + sc.report(r))
    assert r["calculator"]["line_rate_hz"] == pytest.approx(14.1340 / 0.67036, rel=1e-3)   # cos 20 deg x sidereal
    assert exact["stars"] >= 3 and abs(exact["elongation"] - 1) < 0.08
    assert abs(exact["fwhm_along_px"] - exact["fwhm_across_px"]) < 0.3
    assert abs(e1["elongation"] - 1) < 0.1                       # 1 px of smear: within the 3 px image
    assert e3["elongation"] > exact["elongation"] + 0.1          # 3 px: visible
    assert e10["elongation"] > 2.0 and e10["fwhm_along_px"] > 6.0   # 10 px: a trail
    assert all(abs(s["fwhm_across_px"] - exact["fwhm_across_px"]) < 0.3 for s in r["scans"])   # across: untouched


def test_tracking_at_a_scan_rate_scans_slower_and_shows_the_drive():
    still = _run(errors="")
    r = _run(mode="scan-rate", scan_rate=5.0, errors="0.01")
    exact, e10 = r["scans"]
    assert r["calculator"]["exposure_s"] == pytest.approx(1024 / (5.0 / 0.67036), rel=1e-3)     # 137 s per star
    # the drive's periodic error (1" at 55 s: +-1.5 px at 0.67"/px) moves the sky along the columns
    # while the mount tracks; standing still it does not: the scan at the scan rate is the less sharp
    # one along the scan - the sinusoid's RMS added to the 3.1 px image makes it 28 % wider. (Judged
    # along, not by the along/across ratio: across, the median of a few catalogue stars moves by a
    # pixel with a few arcsec of pointing, when an unresolved pair enters the strip.)
    assert exact["fwhm_along_px"] > 1.2 * still["scans"][0]["fwhm_along_px"]
    assert e10["fwhm_along_px"] > exact["fwhm_along_px"]


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="--dec"):
        _run(dec=85.0)
    with pytest.raises(ValueError, match="--rows"):
        _run(rows=10)
    with pytest.raises(ValueError, match="--scan-rate"):
        _run(mode="scan-rate", scan_rate=30.0)
    with pytest.raises(ValueError, match="--errors"):
        _run(errors="x")
