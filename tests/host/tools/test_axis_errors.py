"""Seed 003 study tool: Table 2 reproduced, Table 3 where the paper is self-consistent, both models."""

import argparse
import math

import pytest

from host.tools import axis_errors as AE


def args(**kw):
    d = dict(alpha=1.1, beta=1.09, gamma=0.0, lat=40.0, step_s=1.0, plot=None)
    d.update(kw)
    return argparse.Namespace(**d)


@pytest.fixture(scope="module")
def result():
    return AE.run(args())


def test_table2_within_0_01_arcsec_rms_by_both_models(result):
    assert result["table2_rms_diff_model"] <= 0.01
    assert result["table2_rms_diff_rigorous"] <= 0.01
    assert max(abs(r["model"] - r["paper"]) for r in result["table2"]) < 0.01     # rounding of the table
    assert result["table2_max"] == pytest.approx(3.23, abs=0.01)


def test_table3_max_column_and_the_circumpolar_rms_rows(result):
    rows = {t["dec_deg"]: t for t in result["table3"]}
    for dec, t in rows.items():
        if dec != 40:                       # 40 deg passes the zenith at latitude 40 deg
            assert t["max"] == pytest.approx(t["paper_max"], abs=0.01), dec
    for dec in (50, 60, 70, 80):
        assert rows[dec]["rms"] == pytest.approx(rows[dec]["paper_rms"], abs=0.02), dec
    # with the azimuth folded as arctan's principal value around the culmination point, the rows of
    # the setting stars follow too (30 deg misses by 0.022", 40 deg - through the zenith - by 0.11")
    for dec in (10, 20, 50, 60, 70, 80):
        assert rows[dec]["rms_folded_azimuth"] == pytest.approx(rows[dec]["paper_rms"], abs=0.02), dec
    assert abs(rows[10]["rms"] - rows[10]["paper_rms"]) > 0.05       # the unfolded reading does not


def test_errors_scale_with_the_axis_errors():
    """Doubled errors: the pointing error doubles exactly (the paper's 6.27" is < 2 x 3.3")."""
    r2 = AE.run(args(alpha=2.2, beta=2.18))
    assert r2["table2_max"] == pytest.approx(2 * 3.2305, abs=0.02)
    # the small-angle model and the rotation matrices still agree at 10x
    assert AE.rigorous_delta(75, 30, 11, 10.9, 40) == pytest.approx(float(AE.paper_delta(75, 30, 11, 10.9, 40)),
                                                                   rel=1e-3)


def test_gamma_means_the_same_in_both_models():
    """The tilt direction gamma (clockwise from the zenith) and alpha measured at A = 0 agree
    between the paper's small-angle form and the rotation matrices at any gamma."""
    for g in (45.0, 90.0, 200.0, 300.0):
        for a, z in ((0, 10), (75, 40), (225, 70), (300, 20)):
            assert AE.rigorous_delta(a, z, 1.1, 1.09, g) == pytest.approx(
                float(AE.paper_delta(a, z, 1.1, 1.09, g)), abs=2e-3), (g, a, z)
    # and gamma matters: the pattern at 90 deg is not the one at 0
    assert abs(float(AE.paper_delta(0, 10, 1.1, 1.09, 90)) - float(AE.paper_delta(0, 10, 1.1, 1.09, 0))) > 0.5


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="alpha and beta"):
        AE.run(args(alpha=-1))
    with pytest.raises(ValueError, match="--lat"):
        AE.run(args(lat=95))


def test_plot(tmp_path):
    r = AE.run(args(step_s=60, plot=str(tmp_path / "ae.png")))
    assert (tmp_path / "ae.png").stat().st_size > 10000 and r["plot"].endswith("ae.png")


def test_table1_the_base_plane_from_the_pad_heights():
    import argparse

    from host.tools import pad_plane as pp
    t1 = pp.table1()                    # the pads' middles 800 mm apart: a circle of radius 1545.5 mm
    assert abs(t1["tilt_arcsec"] - 1.13) < 0.005 and abs(t1["rise_over_base_um"] - 21.9) < 0.1
    assert abs(t1["rise_over_base_um"] - 21.0) / 21.0 < 0.05          # the paper's 2.1e-2 mm over 4 m
    # points on the 4 m rim itself would give 0.87": the paper's geometry is the 800 mm blocks
    rim = pp.run(argparse.Namespace(heights=",".join(map(str, pp.TABLE1_UM)), radius=2000.0, chord=None, xy=None,
                                    base_diameter=4000.0))
    assert abs(rim["tilt_arcsec"] - 0.873) < 0.005
    # a known plane is recovered exactly, direction and all: 1" tilted toward 130 deg
    xy = pp.ring(12, 1500.0)
    slope = math.tan(1.0 / pp.AS_PER_RAD)
    down = math.radians(130.0)
    h = [-(slope * 1e3) * (x * math.cos(down) + y * math.sin(down)) + 7.0 for x, y in xy]
    f = pp.fit(h, xy)
    assert abs(f["tilt_arcsec"] - 1.0) < 1e-9 and abs(f["downhill_deg"] - 130.0) < 1e-6 and f["rms_residual_um"] < 1e-9


def test_table4_doubling_is_exactly_linear_and_the_paper_doubled_its_own_figures():
    import argparse

    from host.tools import axis_errors as ae
    r = ae.run(argparse.Namespace(alpha=1.1, beta=1.09, gamma=0.0, lat=40.0, step_s=1.0, plot=None, table="4"))
    assert abs(r["table4"]["pointing_max"] - 2 * r["table2_max"]) < 1e-3        # 6.46, not the paper's 6.27
    for dur, w in r["table4"]["windows_dec50"].items():
        base = r["windows_dec50"][dur]
        for k in ("rms_max_over_starts", "rms_median_over_starts"):
            assert abs(w[k] - 2 * base[k]) <= 2e-4 + 1e-3 * w[k], (dur, k)
        # the paper's Table 4 is twice its 1x figures, to its rounding
        assert abs(w["paper"] - 2 * ae.PAPER_WINDOWS[int(dur)]) <= 0.0015
    # the paper's 1x windows lie within the spread over start times, near the median
    for _dur, w in r["windows_dec50"].items():
        assert w["rms_min_over_starts"] <= w["paper"] <= w["rms_max_over_starts"]
