"""The commissioning tools against seed 000's published numbers, and the rate search's optimality."""

import json
import subprocess
import sys
from fractions import Fraction

import numpy as np
import pytest

from host.tools import kx, rates


def tool(*args):
    r = subprocess.run([sys.executable, "-m", "host.tools", *args], capture_output=True, text=True)
    return r


def test_sizing_reproduces_the_papers_numbers():
    r = tool("sizing", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert round(d["tracking_rev_s"], 3) == 0.039 and round(d["slewing_rev_s"], 1) == 9.4
    assert round(d["motor_torque_nm"], 2) == 1.22
    assert round(d["mechanical_power_w"]) == 72 and round(d["motor_power_w"]) == 80
    assert abs(d["pixel_scale_arcsec"] - 0.3163) < 0.0002
    assert round(d["rate_tolerance_percent"], 3) == 0.055
    assert round(d["arcsec_per_axis_count"], 5) == 0.00292
    assert round(d["abs_encoder_arcmin"], 2) == 5.27
    assert any("3386.13" in n for n in d["notes"]) and any("342.6" in n for n in d["notes"])


def test_rates_known_answers():
    r = tool("rates", "--json", "--d-mode", "0.039166", "--experiment", "100", "2556")
    d = json.loads(r.stdout)
    assert [x["D"] for x in d["d_mode"]["rows"] if x["F"] == 100] == [2553]
    assert round(d["experiment"]["i_ge"], 2) == 3371.11
    assert round(d["experiment"]["W_e_printed_i_ge"], 2) == 4381.84
    best = d["candidates"][0]
    assert 50 <= best["F"] <= 200 and abs(best["rel_error"]) < 1e-8
    assert abs(best["rel_error"]) < 0.00055          # far inside the 0.055 % tolerance


def test_secant_eq18():
    r = json.loads(tool("rates", "--json", "--top", "1", "--secant", "4381.0", "4", "4383.0", "-4").stdout)
    assert r["secant"]["W3"] == pytest.approx(4382.0)


def brute_best(w, fmin, fmax, jkmax):
    """Vectorised exhaustive search: every F, j, k."""
    j = np.arange(1, jkmax + 1, dtype=np.float64)
    best = None
    for f in range(fmin, fmax + 1):
        # for each k the best j is round(W k / F); check neighbours too
        k = np.arange(1, jkmax + 1, dtype=np.float64)
        jj = np.clip(np.round(w * k / f), 1, jkmax)
        for cand in (jj - 1, jj, jj + 1):
            c = np.clip(cand, 1, jkmax)
            err = np.abs(f * c / k - w)
            i = int(np.argmin(err))
            if best is None or err[i] < best[0] - 1e-15:
                best = (float(err[i]), f, int(c[i]), int(k[i]))
    assert len(j) == jkmax
    return best


@pytest.mark.parametrize("w", [Fraction(4393399111, 10 ** 6), Fraction(438184, 100), Fraction(1234567, 1000),
                               Fraction(77777, 1000)])
def test_search_is_optimal_against_exhaustive_search(w):
    fmin, fmax, jkmax = 50, 70, 600
    got = rates.search(w, fmin, fmax, jkmax, 1)[0]
    err_got = abs(float(Fraction(got["F"]) * Fraction(got["j"], got["k"]) - w))
    err_brute, *_ = brute_best(float(w), fmin, fmax, jkmax)
    assert err_got <= err_brute + 1e-9 * float(w), (got, err_brute)


def test_best_fraction_respects_both_bounds():
    for t in (Fraction(3, 7), Fraction(43934, 1000), Fraction(1, 40000), Fraction(50000, 1)):
        f = rates.best_fraction(t, 32765, 32765)
        assert 1 <= f.numerator <= 32765 and 1 <= f.denominator <= 32765


def test_kx_with_outlier(tmp_path):
    rng = np.random.default_rng(19)
    true_kx = 1_296_000 / 8_616_407.72               # arcsec per pulse
    rows = ["dX,dt"]
    for i in range(12):
        dx = 2_000_000 + 1000 * i
        rows.append(f"{dx},{dx * true_kx + rng.normal(0, 0.2)}")
    rows.append(f"2000000,{2_000_000 * true_kx + 40.0}")      # a bad plate solve
    p = tmp_path / "kx.csv"
    p.write_text("\n".join(rows) + "\n")
    r = json.loads(tool("kx", str(p), "--json").stdout)
    assert r["used"] == 12 and [o["row"] for o in r["outliers"]] == [14]
    assert abs(r["pulses_per_rev"] - 8_616_407.72) < 4 * r["pulses_per_rev_sigma"] + 1
    with pytest.raises(ValueError, match="dX = 0"):
        kx.analyse(kx.load(str(_write(tmp_path, "0,1\n1,2\n")), "arcsec"))


def _write(tmp_path, text):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    return p


def test_pointing_errors_reproduce_tables_2_and_3(tmp_path):
    png = tmp_path / "pe.png"
    r = json.loads(tool("pointing-errors", "--paper", "--json", "--plot", str(png)).stdout)
    assert round(r["absolute"]["rms_arcsec"], 2) == 15.71
    assert round(r["relative"]["rms_arcsec"], 3) == 0.118
    assert png.stat().st_size > 5000


def test_bad_input_is_refused_with_a_message(tmp_path):
    r = tool("rates", "--fmin", "300", "--fmax", "100")
    assert r.returncode == 2 and "F range" in r.stderr
    r = tool("pointing-errors")
    assert r.returncode == 2 and "--paper" in r.stderr
    r = tool("sizing", "--efficiency", "1.5")
    assert r.returncode == 2 and "efficienc" in r.stderr
    assert "deg/s" in tool("sizing", "--help").stdout
