"""Pointing model: terms, least squares with uncertainties, term selection, outliers, persistence."""

import math
import random

import pytest

from host.pointing import geometry as G
from host.pointing.model import AS2R, Point, PointingModel
from host.pointing.terms import TERM_SETS, lookup

LAT = 44.7277


def synthetic_points(model: PointingModel, n: int, noise_arcsec: float, seed: int = 1, dec_range=(-20, 85)):
    """Points a mount following `model` exactly would give (plus measurement noise), both pier sides."""
    rng = random.Random(seed)
    pts = []
    for _ in range(n):
        ha = rng.uniform(-math.pi * 0.9, math.pi * 0.9)
        dec = math.radians(rng.uniform(*dec_range))
        side = G.PIER_WEST if ha < 0 else G.PIER_EAST
        a1, a2 = model.demand(*model.ideal_axes(ha, dec, side))
        pts.append(Point(ha + rng.gauss(0, noise_arcsec * AS2R) / math.cos(dec),
                         dec + rng.gauss(0, noise_arcsec * AS2R), a1, a2))
    return pts


def test_demand_and_inverse_agree_and_ih_is_an_axis_offset():
    m = PointingModel("equatorial", LAT)
    m.coef_arcsec = {"IH": 30.0, "ID": -12.0, "CH": 20.0, "MA": 40.0, "TF": 10.0}
    a = m.ideal_axes(0.3, 0.5, G.PIER_EAST)
    d = m.demand(*a)
    back = m.ideal_from_axis(*d)
    assert abs(back[0] - a[0]) / AS2R < 1e-4 and abs(back[1] - a[1]) / AS2R < 1e-4
    only_ih = PointingModel("equatorial", LAT)
    only_ih.coef_arcsec = {"IH": 30.0}
    assert only_ih.demand(*a)[0] - a[0] == pytest.approx(30 * AS2R, rel=1e-12)


def test_collimation_changes_sign_on_the_sky_across_the_flip():
    """CH written in axis angles: sec(180 deg - Dec) = -sec(Dec), so the sky effect reverses."""
    m = PointingModel("equatorial", LAT)
    m.coef_arcsec = {"CH": 10.0}
    ha, dec = 0.2, 0.6
    east = m.demand(*m.ideal_axes(ha, dec, G.PIER_EAST))
    west = m.demand(*m.ideal_axes(ha, dec, G.PIER_WEST))
    sky_e = G.sky_from_axes(*east)[0] - ha
    sky_w = G.sky_from_axes(*west)[0] - ha
    assert sky_e / AS2R == pytest.approx(10 / math.cos(dec), rel=1e-3)
    assert sky_w / AS2R == pytest.approx(-10 / math.cos(dec), rel=1e-3)


def test_fit_recovers_coefficients_within_their_uncertainty():
    truth = PointingModel("equatorial", LAT)
    truth.coef_arcsec = {"IH": -20.0, "ID": 15.0, "CH": 12.0, "NP": -7.0, "MA": 30.0, "ME": -25.0,
                         "TF": 9.0, "FO": 4.0, "DAF": -5.0}
    pts = synthetic_points(truth, 40, noise_arcsec=0.5)
    m = PointingModel("equatorial", LAT)
    f = m.fit(pts, select=False)
    for name, c in truth.coef_arcsec.items():
        assert abs(f.coef_arcsec[name] - c) < 4 * f.sigma_arcsec[name] + 1e-9, name
        assert 0 < f.sigma_arcsec[name] < 1.0
    assert 0.4 < f.rms_arcsec < 1.0             # 0.5" per coordinate: about 0.7" per point
    # a fit that cannot see the noise would give nonsense sigmas: scale the noise, sigmas follow
    f2 = PointingModel("equatorial", LAT).fit(synthetic_points(truth, 40, noise_arcsec=2.0), select=False)
    assert f2.sigma_arcsec["MA"] > 2.5 * f.sigma_arcsec["MA"]


def test_selection_drops_unsupported_terms_and_keeps_real_ones():
    truth = PointingModel("equatorial", LAT)
    truth.coef_arcsec = {"IH": 5.0, "ID": -3.0, "MA": 40.0, "CH": 15.0}
    pts = synthetic_points(truth, 30, noise_arcsec=0.3)
    f = PointingModel("equatorial", LAT).fit(pts)
    assert {"IH", "ID", "MA", "CH"} <= set(f.terms)
    assert len(f.terms) <= 6                  # of the nine requested, the noise-only ones go
    assert any("not significant" in d for d in f.dropped)
    assert f.rms_arcsec < 0.6


def test_degenerate_terms_are_dropped_not_fitted():
    """All points on the equator: NP (tan D = 0) has no leverage and must not get a value."""
    truth = PointingModel("equatorial", LAT)
    truth.coef_arcsec = {"IH": 5.0, "ID": 2.0}
    pts = synthetic_points(truth, 12, 0.2, dec_range=(0, 0))
    f = PointingModel("equatorial", LAT, ["IH", "ID", "CH", "NP"]).fit(pts, select=False)
    assert "NP" not in f.terms
    assert any(d.startswith("NP (degenerate") for d in f.dropped)


def test_too_few_points_fit_only_what_they_can():
    truth = PointingModel("equatorial", LAT)
    truth.coef_arcsec = {"IH": 5.0, "ID": 2.0}
    f = PointingModel("equatorial", LAT).fit(synthetic_points(truth, 1, 0.0))
    assert f.terms == ["IH", "ID"] and f.coef_arcsec["IH"] == pytest.approx(5.0, abs=1e-6)
    with pytest.raises(ValueError, match="no pointing points"):
        PointingModel("equatorial", LAT).fit([])


def test_a_misidentified_star_is_rejected():
    truth = PointingModel("equatorial", LAT)
    truth.coef_arcsec = {"IH": 5.0, "ID": -3.0, "MA": 20.0}
    pts = synthetic_points(truth, 20, 0.3)
    bad = pts[7]
    pts[7] = Point(bad.ha + 300 * AS2R, bad.dec, bad.axis1, bad.axis2, label="wrong star")
    f = PointingModel("equatorial", LAT).fit(pts)
    assert f.rejected == [7]
    assert f.rms_arcsec < 0.7
    assert math.hypot(*f.residuals_arcsec[7]) > 200


def test_save_and_load_round_trip(tmp_path):
    truth = PointingModel("equatorial", LAT)
    truth.coef_arcsec = {"IH": 5.0, "ID": -3.0, "MA": 20.0}
    m = PointingModel("equatorial", LAT)
    m.fit(synthetic_points(truth, 10, 0.3))
    path = str(tmp_path / "model.json")
    m.save(path)
    m2 = PointingModel.load(path)
    assert m2.coef_arcsec == m.coef_arcsec and m2.fit_result.rms_arcsec == m.fit_result.rms_arcsec
    a = m.ideal_axes(0.4, 0.2)
    assert m2.demand(*a) == m.demand(*a)
    (tmp_path / "bad.json").write_text('{"format": "something else"}')
    with pytest.raises(ValueError, match="not a skyaxis pointing model"):
        PointingModel.load(str(tmp_path / "bad.json"))
    (tmp_path / "junk.json").write_text("not json")
    with pytest.raises(ValueError, match="not JSON"):
        PointingModel.load(str(tmp_path / "junk.json"))


def test_unknown_terms_and_mount_types_are_refused():
    with pytest.raises(ValueError, match="unknown pointing term 'XX'"):
        PointingModel("equatorial", LAT, ["IH", "XX"])
    with pytest.raises(ValueError, match="mount type"):
        PointingModel("dobsonian", LAT)


def test_every_named_set_is_known():
    for names in TERM_SETS.values():
        assert len(lookup(names)) == len(names)
    assert TERM_SETS["seed002"] == [f"K{i}" for i in range(8)]
