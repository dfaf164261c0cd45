"""Astrometry checks: ERFA round trips, refraction, seed 002 eq (8) as a comparison model."""

import datetime as dt
import math

from host.astro.astrometry import Astrometry, Site, seed002_refraction_arcsec

WHEN = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)


def test_apparent_observed_round_trip_below_5_milliarcseconds():
    a = Astrometry(Site())
    for ra_h, dec in ((5.5, 20.0), (0.1, 80.0), (13.2, -10.0), (20.0, 45.0)):
        az, zd, ha, d = a.apparent_to_observed(math.radians(ra_h * 15), math.radians(dec), WHEN)
        if zd > math.radians(85):
            continue
        ra2, dec2 = a.observed_hd_to_apparent(ha, d, WHEN)
        assert abs(((math.degrees(ra2) / 15 - ra_h + 12) % 24) - 12) * 54e6 < 5
        assert abs(math.degrees(dec2) - dec) * 3.6e6 < 5


def test_round_trip_holds_down_to_the_horizon():
    """ERFA's atoi13 alone misses atio13 by up to 20" a few degrees up; the bridge's inverse must
    not (a goto to a low star would land "off" by that much in its own reported position)."""
    a = Astrometry(Site())
    lst_h = math.degrees(a.last_rad(WHEN)) / 15
    n = 0
    for ha_h in [k / 4 for k in range(-44, 45)]:
        for dec in (38.8, 20.0, 0.0, -10.0):
            ra_h = (lst_h - ha_h) % 24
            az, zd, ha, d = a.apparent_to_observed(math.radians(ra_h * 15), math.radians(dec), WHEN)
            if not 84 < math.degrees(zd) < 90:
                continue
            n += 1
            ra2, dec2 = a.observed_hd_to_apparent(ha, d, WHEN)
            assert abs(((math.degrees(ra2) / 15 - ra_h + 12) % 24) - 12) * 54e6 < 1, (ha_h, dec)
            assert abs(math.degrees(dec2) - dec) * 3.6e6 < 1, (ha_h, dec)
    assert n >= 6
    # a Dec handed over unwrapped (pi - Dec axis on the flipped pier side comes out near 2 pi)
    az, zd, ha, d = a.apparent_to_observed(math.radians(13.4 * 15), math.radians(-11.0), WHEN)
    ra2, dec2 = a.observed_hd_to_apparent(ha, d + 2 * math.pi, WHEN)
    assert abs(math.degrees(dec2) + 11.0) * 3.6e6 < 1


def test_refraction_raises_the_object_by_erfas_amount():
    a = Astrometry(Site(pressure_hpa=1013.25, temperature_c=10.0, humidity=0.5))
    no = Astrometry(Site(pressure_hpa=0.0))
    ra, dec = math.radians(15 * 3.0), math.radians(10.0)
    _, zd_r, _, _ = a.apparent_to_observed(ra, dec, WHEN)
    _, zd_0, _, _ = no.apparent_to_observed(ra, dec, WHEN)
    lift = math.degrees(zd_0 - zd_r) * 3600
    assert 0 < lift
    assert abs(lift - a.refraction_arcsec(zd_0)) < 0.5


def test_seed002_eq8_is_9_arcsec_off_at_70_degrees():
    a = Astrometry(Site(pressure_hpa=1013.25, temperature_c=10.0, humidity=0.5))
    z = math.radians(70)
    diff = seed002_refraction_arcsec(z, 1013.25 / 1.33322, 10.0) - a.refraction_arcsec(z)
    print(f"seed 002 eq (8) minus ERFA at 70 deg: {diff:.2f} arcsec")
    assert -10 < diff < -8
    assert abs(seed002_refraction_arcsec(math.radians(30), 760, 10) - a.refraction_arcsec(math.radians(30))) < 1


def test_last_is_ahead_of_lmst_by_the_equation_of_the_equinoxes():
    import erfa
    a = Astrometry(Site(longitude_deg=0.0))
    last = a.last_rad(WHEN)
    u1, u2 = erfa.dtf2d("UTC", 2026, 12, 13, 20, 0, 0.0)
    t1, t2 = erfa.taitt(*erfa.utctai(u1, u2))
    gmst = erfa.gmst06(u1, u2, t1, t2)
    ee = erfa.ee06a(t1, t2)
    assert abs(((last - gmst - ee + math.pi) % (2 * math.pi)) - math.pi) < 1e-9
