"""The simulated sky's error sources and the pointing accuracy a model reaches against them.

Issue 7 item 3: uncorrected (one Sync) about seed 000's 15.71" RMS; after a
20-point model <= 2" RMS over the sky above 20 deg altitude, meridian-flip
error <= 5" (paper 2'30"), relative error for 1' offsets <= 0.05" RMS (paper
0.118").  Geometry here is the rigorous one of sim/sky.py, the model the
linearised terms of host/pointing: they must agree only as far as physics does.
"""

import math

import pytest

from host.astro.astrometry import Site
from host.pointing import geometry as G
from sim.pointing_session import Session
from sim.sky import AS2R, MountErrors, Sky


def rms(v):
    return math.sqrt(sum(x * x for x in v) / len(v))


@pytest.fixture(scope="module")
def session():
    s = Session()
    s.test_stars = s.random_stars(150)
    s.sync(*s.star_at(math.pi, math.radians(50)))
    s.uncorrected = s.absolute_rms(s.test_stars)
    s.uncorrected_flip = s.flip_errors(s.test_stars[:40])
    s.build_model(20)
    return s


def test_a_perfect_mount_in_the_assumed_air_points_exactly():
    s = Session(MountErrors.none())
    assert max(s.goto_error_arcsec(r, d) for r, d in s.random_stars(30)) < 0.01


def test_each_error_source_moves_the_pointing_as_physics_says():
    site = Site()
    ha, dec = 0.4, math.radians(30)
    for field, arcsec, expect in (("ch", 10.0, 10.0), ("ih", 10.0, 10 * math.cos(dec)), ("id", 10.0, 10.0)):
        sky = Sky(site, MountErrors(**{**MountErrors.none().__dict__, field: arcsec}))
        h, d = sky.tube_observed(*G.axes_for(ha, dec, G.PIER_EAST))
        moved = math.hypot(G.wrap_pi(h - ha) * math.cos(dec), d - dec) / AS2R
        assert moved == pytest.approx(expect, rel=1e-3), field
    # collimation reverses across the flip; polar misalignment does not
    for field, flips in (("ch", True), ("me", False)):
        sky = Sky(site, MountErrors(**{**MountErrors.none().__dict__, field: 10.0}))
        he = sky.tube_observed(*G.axes_for(ha, dec, G.PIER_EAST))
        hw = sky.tube_observed(*G.axes_for(ha, dec, G.PIER_WEST))
        de = (G.wrap_pi(he[0] - ha), he[1] - dec)
        dw = (G.wrap_pi(hw[0] - ha), hw[1] - dec)
        if flips:
            assert de[0] == pytest.approx(-dw[0], rel=1e-6) and abs(de[0]) > 5 * AS2R
        else:
            assert de[0] == pytest.approx(dw[0], rel=1e-6) and de[1] == pytest.approx(dw[1], rel=1e-6)


def test_refraction_error_grows_toward_the_horizon():
    e = MountErrors(**{**MountErrors.none().__dict__, "pressure_error_hpa": 10.0})
    s = Session(e)
    low = s.goto_error_arcsec(*s.star_at(1.0, math.radians(15)))
    high = s.goto_error_arcsec(*s.star_at(1.0, math.radians(75)))
    assert low > 1.0 and high < 0.25 and low > 10 * high


def test_uncorrected_pointing_is_close_to_the_papers(session):
    assert 13.0 < session.uncorrected < 18.5          # seed 000: 15.71" RMS
    assert max(session.uncorrected_flip) > 20          # collimation and NP double across the flip


def test_twenty_point_model_points_within_2_arcsec(session):
    f = session.model.fit_result
    assert f.n_points == 20 and f.rms_arcsec < 1.0
    assert session.absolute_rms(session.test_stars) <= 2.0


def test_meridian_flip_error_within_5_arcsec(session):
    assert max(session.flip_errors(session.test_stars[:40])) <= 5.0


def test_relative_error_for_1_arcmin_offsets(session):
    assert rms(session.relative_errors(session.test_stars[:40])) <= 0.05


def test_seed003_altaz_axis_errors_are_modelled():
    """An alt-az mount with seed 003's errors (alpha, beta at gamma) plus collimation and flexure."""
    e = MountErrors(**{**MountErrors.none().__dict__, "alpha": 4.0, "beta": 6.0, "gamma_deg": 30.0,
                       "ca": 5.0, "tf": 4.0, "ia": 20.0, "ie": -10.0})
    for terms in ("altaz", "seed002"):
        s = Session(e, mount="altaz")
        stars = s.random_stars(100)
        before = s.absolute_rms(stars)
        from host.pointing.terms import TERM_SETS
        s.build_model(20, TERM_SETS[terms])
        after = s.absolute_rms(stars)
        assert before > 10 and after < 0.5, (terms, before, after)


@pytest.mark.parametrize("mount,field,value,term,expect", [
    ("equatorial", "ch", 10.0, "CH", 10.0), ("equatorial", "np", 10.0, "NP", 10.0),
    ("equatorial", "me", 10.0, "ME", 10.0), ("equatorial", "ma", 10.0, "MA", 10.0 * math.cos(math.radians(44.7277))),
    ("equatorial", "tf", 10.0, "TF", 10.0),
    ("altaz", "ca", 10.0, "CA", 10.0), ("altaz", "alpha", 10.0, "NPAE", 10.0),
    ("altaz", "beta", 10.0, "AN", 10.0), ("altaz", "tf", 10.0, "TFA", 10.0),
])
def test_each_physical_error_is_found_by_its_term(mount, field, value, term, expect):
    """One error at a time, noise-free: the named term takes it, the others stay near zero."""
    e = MountErrors(**{**MountErrors.none().__dict__, field: value})
    s = Session(e, mount=mount, solver_noise_arcsec=0.0)
    m = s.build_model(24, select=False)
    c = m.fit_result.coef_arcsec
    assert abs(c[term]) == pytest.approx(expect, rel=0.03), c
    others = [abs(v) for k, v in c.items() if k not in (term, "IH", "ID", "IA", "IE")]
    assert max(others) < 0.1 * expect, c


def test_azimuth_tilt_toward_west_is_aw():
    e = MountErrors(**{**MountErrors.none().__dict__, "beta": 10.0, "gamma_deg": 90.0})
    s = Session(e, mount="altaz", solver_noise_arcsec=0.0)
    c = s.build_model(24, select=False).fit_result.coef_arcsec
    assert abs(c["AW"]) == pytest.approx(10.0, rel=0.03) and abs(c["AN"]) < 0.3
