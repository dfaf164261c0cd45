"""Ephemeris tables: the three formats, interpolation to 0.02" at a 2-day spacing, topocentric place, rates."""

import datetime as dt
import math
import os

import erfa
import numpy as np
import pytest

from host.astro.astrometry import Site
from host.ephemeris.ephemeris import Ephemeris
from host.ephemeris.formats import read, read_horizons, read_mpc

DATA = os.path.join(os.path.dirname(__file__), "data")
AS = 206264.806


def sep_arcsec(r1, d1, r2, d2):
    return float(erfa.seps(r1, d1, r2, d2)) * AS


def test_seed002_table1_reads_as_printed():
    t = read(os.path.join(DATA, "aurora_seed002.txt"))
    assert t.name == "94 Aurora" and t.kind == "apparent" and t.center == "geocentric" and len(t.ra) == 16
    assert math.degrees(t.ra[0]) / 15 == pytest.approx(13 + 28 / 60 + 8.9055 / 3600, abs=1e-9)
    assert math.degrees(t.dec[-1]) == pytest.approx(-(10 + 29 / 60 + 13.001 / 3600), abs=1e-9)
    assert t.delta_au[0] == 2.54067579
    # "DT": the 2005 03 01.00 row is TT 2005-03-01 00:00 = JD 2453430.5
    assert t.tt1[0] + t.tt2[0] == pytest.approx(2453430.5, abs=1e-9)


def test_linear_interpolation_of_table1_would_be_off_by_8_6_arcsec():
    e = Ephemeris(read(os.path.join(DATA, "aurora_seed002.txt")))
    worst = 0.0
    for i in range(15):
        x = e.t0 + (e.t[i] + e.t[i + 1]) / 2
        a, b = e.interpolate(x), e.interpolate(x, linear=True)
        worst = max(worst, abs(a[0] - b[0]) * math.cos(a[1]) * AS)
    assert 8.3 < worst < 9.0


def kepler_truth(tt_jd):
    """Geocentric direction of an Aurora-like main-belt orbit (a 3.16 AU, e 0.09, i 8 deg) from ERFA's Earth."""
    a, ecc, inc, node, peri = 3.16, 0.09, math.radians(8.0), math.radians(2.6), math.radians(60.0)
    n = 0.01720209895 / a ** 1.5
    m = math.radians(200.0) + n * (tt_jd - 2453430.5)
    e_an = m
    for _ in range(30):
        e_an = m + ecc * math.sin(e_an)
    x, y = a * (math.cos(e_an) - ecc), a * math.sqrt(1 - ecc * ecc) * math.sin(e_an)
    # orbit plane -> ecliptic -> equator (J2000 obliquity)
    cw, sw, cn, sn, ci, si = (
        math.cos(peri),
        math.sin(peri),
        math.cos(node),
        math.sin(node),
        math.cos(inc),
        math.sin(inc),
    )
    xe = (cw * cn - sw * sn * ci) * x + (-sw * cn - cw * sn * ci) * y
    ye = (cw * sn + sw * cn * ci) * x + (-sw * sn + cw * cn * ci) * y
    ze = (sw * si) * x + (cw * si) * y
    eps = math.radians(23.4392911)
    ast = np.array([xe, ye * math.cos(eps) - ze * math.sin(eps), ye * math.sin(eps) + ze * math.cos(eps)])
    pvh, _ = erfa.epv00(tt_jd, 0.0)
    v = ast - np.array(pvh[0])
    return math.atan2(v[1], v[0]) % (2 * math.pi), math.asin(v[2] / np.linalg.norm(v)), float(np.linalg.norm(v))


def epos_text(jd0, days, step):
    lines = ["99 Synthetic Compressed Ephemeris DE200/LE20 DT", "Apparent coordinates Equinox: INST"]
    for k in range(0, days + 1, step):
        jd = jd0 + k
        ra, dec, dist = kepler_truth(jd)
        y, mo, d, frac = erfa.jd2cal(jd, 0.0)
        h = math.degrees(ra) / 15
        hh, mm = int(h), int((h - int(h)) * 60)
        ss = (h - hh - mm / 60) * 3600
        dd = abs(math.degrees(dec))
        dg, dm = int(dd), int((dd - int(dd)) * 60)
        ds = (dd - dg - dm / 60) * 3600
        sign = "-" if dec < 0 else "+"
        lines.append(f"{y:4d} {mo:02d} {d + frac:05.2f}  {hh:02d} {mm:02d} {ss:07.4f}  {sign}{dg:02d} {dm:02d} "
                     f"{ds:06.3f}  {dist:.8f}  3.3  10.0  12.8  150.0W")
    return "\n".join(lines) + "\n"


def test_interpolation_at_a_2_day_spacing_is_good_to_0_02_arcsec(tmp_path):
    p = tmp_path / "synthetic.txt"
    p.write_text(epos_text(2453430.5, 30, 2))
    e = Ephemeris(read(str(p)))
    worst = worst_lin = 0.0
    for hour in range(0, 30 * 24 + 1, 5):
        jd = 2453430.5 + hour / 24
        ra, dec, _ = e.interpolate(jd)
        tr, td, _ = kepler_truth(jd)
        worst = max(worst, sep_arcsec(ra, dec, tr, td))
        lr, ld, _ = e.interpolate(jd, linear=True)
        worst_lin = max(worst_lin, sep_arcsec(lr, ld, tr, td))
    assert worst <= 0.02, worst
    assert worst_lin > 2.0                  # the same table, linearly: arcseconds off


def test_outside_the_table_is_refused():
    e = Ephemeris(read(os.path.join(DATA, "aurora_seed002.txt")))
    with pytest.raises(ValueError, match="no extrapolation"):
        e.apparent(dt.datetime(2005, 4, 2, tzinfo=dt.UTC))


def test_topocentric_parallax_of_an_asteroid_at_2_5_au():
    e = Ephemeris(read(os.path.join(DATA, "aurora_seed002.txt")))
    when = dt.datetime(2005, 3, 10, 22, 0, tzinfo=dt.UTC)
    geo = e.apparent(when)
    topo = e.apparent(when, Site())
    shift = sep_arcsec(*geo, *topo)
    assert 1.0 < shift < 8.794 / 2.46 + 0.01      # bounded by the horizontal parallax at that distance


def test_rates_in_ascom_units_match_the_tables_motion():
    e = Ephemeris(read(os.path.join(DATA, "aurora_seed002.txt")))
    when = dt.datetime(2005, 3, 16, 0, 0, tzinfo=dt.UTC)
    ra_rate, dec_rate = e.rates(when)
    # Table 1 from 03-15 to 03-17: RA -74.74 s of time in 2 days, Dec +165.06" in 2 days
    assert ra_rate == pytest.approx(-74.7382 / (2 * 86400) / 1.00273790935, rel=0.02)
    assert dec_rate == pytest.approx(165.055 / (2 * 86400), rel=0.02)


HORIZONS = """*******************************************************************************
Target body name: 94 Aurora (A867 RA)             {source: JPL#123}
Center body name: Earth (399)                     {source: DE441}
Center-site name: GEOCENTRIC
*******************************************************************************
 Date__(UT)__HR:MN     R.A._____(ICRF)_____DEC  APmag   S-brt             delta      deldot
*******************************************************************************
$$SOE
 2005-Mar-01 00:00     13 28 09.71 -11 08 31.0   12.90   7.39  2.54067579389740  -16.5463
 2005-Mar-03 00:00 *m  13 27 24.62 -11 08 42.9   12.89   7.39  2.52158776123456  -16.3010
 2005-Mar-05 00:00     13 26 34.85 -11 08 28.4   12.88   7.38  2.50331561111111  -16.0000
$$EOE
"""

MPC = """(94) Aurora
Date       UT      R.A. (J2000) Decl.    Delta     r     El.    Ph.   V
            h m s
2005 03 01 000000 13 28 09.7 -11 08 31   2.541   3.325  136.0  12.0  12.9
2005 03 03 000000 13 27 24.6 -11 08 43   2.522   3.326  138.1  11.5  12.9
2005 03 05 000000 13 26 34.9 -11 08 28   2.503   3.328  140.3  11.0  12.9
"""


def test_horizons_and_mpc_tables_read_and_agree_with_each_other(tmp_path):
    h = read_horizons(HORIZONS)
    m = read_mpc(MPC)
    assert h.kind == m.kind == "astrometric" and h.center == m.center == "geocentric"
    assert h.name.startswith("94 Aurora") and m.name == "(94) Aurora"
    assert h.delta_au[1] == pytest.approx(2.52158776123456)
    for k in range(3):
        assert sep_arcsec(h.ra[k], h.dec[k], m.ra[k], m.dec[k]) < 1.0
    # Horizons ICRF -> apparent of date moves the place by precession since J2000 (~5 years: ~4')
    f = tmp_path / "h.txt"
    f.write_text(HORIZONS)
    e = Ephemeris(read(str(f)))
    app = e.apparent(dt.datetime(2005, 3, 2, tzinfo=dt.UTC))
    ast = e.interpolate(e.t0 + 1.0)
    assert 100 < sep_arcsec(*app, ast[0], ast[1]) < 400


def test_bad_tables_say_what_is_wrong(tmp_path):
    f = tmp_path / "x.txt"
    f.write_text("hello\n")
    with pytest.raises(ValueError, match="not an ephemeris table"):
        read(str(f))
    with pytest.raises(ValueError, match="no \\$\\$SOE"):
        read_horizons("nothing here")
    bad = HORIZONS.replace(" 2005-Mar-03 00:00 *m  13 27 24.62", " 2005-Mar-03 00:00 *m  13h27m24")
    with pytest.raises(ValueError, match="line 2 not understood"):
        read_horizons(bad)
    backwards = HORIZONS.replace("2005-Mar-05", "2005-Feb-05")
    with pytest.raises(ValueError, match="not strictly increasing"):
        read_horizons(backwards)
