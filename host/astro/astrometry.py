"""Astrometry on the host with ERFA (pyerfa): time scales, apparent <-> observed place, refraction.

Owns the site and ambient conditions and every conversion between the sky
coordinates clients speak and the mount's axes:

  topocentric apparent RA/Dec (equinox of date; ASCOM equTopocentric, what
  PHD2 and N.I.N.A. send when EquatorialSystem says so)
      <-> CIRS (RA_cirs = RA_app + EO, ERFA eo06a)
      <-> observed HA/Dec and Az/ZD (ERFA atio13 / atoi13: polar motion,
          diurnal aberration, refraction from pressure, temperature, humidity
          and wavelength)
  apparent sidereal time: ERFA gst06a with UT1 = UTC + DUT1 (configurable).

The mount's axes point at the *observed* (refracted) hour angle and
declination; a pointing model (seed 002 eqs 10-11, seed 003) sits between
observed place and axes in a later layer.  Angles are radians inside this
module; callers convert at the edges.  Seed 002 eq (8) is kept only as a
comparison model (``seed002_refraction_arcsec``).
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass

import erfa

TAU = 2 * math.pi
AS2R = math.pi / (180 * 3600)


@dataclass
class Site:
    latitude_deg: float = 44.7277         # Crimean Astrophysical Observatory (Nauchny)
    longitude_deg: float = 34.0160        # east positive
    elevation_m: float = 600.0
    pressure_hpa: float = 950.0           # 0 disables refraction
    temperature_c: float = 5.0
    humidity: float = 0.6                 # relative, 0..1
    wavelength_um: float = 0.55
    dut1_s: float = 0.0                   # UT1 - UTC (IERS Bulletin A), |DUT1| < 0.9 s
    xp_rad: float = 0.0                   # polar motion (negligible for pointing)
    yp_rad: float = 0.0

    def validate(self) -> None:
        checks = (("latitude_deg", self.latitude_deg, -90, 90), ("longitude_deg", self.longitude_deg, -180, 180),
                  ("elevation_m", self.elevation_m, -300, 10000), ("pressure_hpa", self.pressure_hpa, 0, 1200),
                  ("temperature_c", self.temperature_c, -60, 60), ("humidity", self.humidity, 0, 1),
                  ("wavelength_um", self.wavelength_um, 0.3, 20), ("dut1_s", self.dut1_s, -0.9, 0.9))
        for name, v, lo, hi in checks:
            if not (lo <= v <= hi):
                raise ValueError(f"site {name} = {v} out of range {lo}..{hi}")


def utc_jd(when: dt.datetime) -> tuple[float, float]:
    """Two-part quasi-JD UTC (ERFA's convention, leap seconds handled by dtf2d)."""
    w = when.astimezone(dt.UTC)
    sec = w.second + w.microsecond * 1e-6
    return erfa.dtf2d("UTC", w.year, w.month, w.day, w.hour, w.minute, sec)


def tt_jd(utc1: float, utc2: float) -> tuple[float, float]:
    tai1, tai2 = erfa.utctai(utc1, utc2)
    return erfa.taitt(tai1, tai2)


def ut1_jd(utc1: float, utc2: float, dut1_s: float) -> tuple[float, float]:
    return erfa.utcut1(utc1, utc2, dut1_s)


HIP_EPOCH_JD = 2448349.0625              # J1991.25 (TT): the Hipparcos catalogue epoch


def apparent_of_icrs(ra, dec, when: dt.datetime, pmra=None, pmde=None, epoch_jd: float = HIP_EPOCH_JD):
    """ICRS (rad, arrays welcome; proper motions mas/yr at epoch_jd, optional) -> geocentric
    apparent RA/Dec of date (rad): ERFA atci13 (precession-nutation, aberration, light
    deflection), RA_app = RA_cirs - EO.  Diurnal aberration (< 0.3") is not included."""
    import numpy as np
    tt1, tt2 = tt_jd(*utc_jd(when))
    if pmra is not None:
        years = ((tt1 - epoch_jd) + tt2) / 365.25
        mas = math.pi / (180 * 3600 * 1000)
        dec_t = dec + pmde * mas * years
        ra = ra + pmra * mas * years / np.cos(dec_t)
        dec = dec_t
    ri, di, eo = erfa.atci13(ra, dec, 0.0, 0.0, 0.0, 0.0, tt1, tt2)
    return (ri - eo) % TAU, di


def icrs_of_apparent(ra_app: float, dec_app: float, when: dt.datetime) -> tuple[float, float]:
    """The inverse of apparent_of_icrs for one place (ERFA atic13), rad."""
    tt1, tt2 = tt_jd(*utc_jd(when))
    eo = erfa.eo06a(tt1, tt2)
    rc, dc, _ = erfa.atic13((ra_app + eo) % TAU, dec_app, tt1, tt2)
    return float(rc), float(dc)


class Astrometry:
    def __init__(self, site: Site, refraction: bool = True):
        site.validate()
        self.site = site
        self.refraction = refraction

    def _args(self, when: dt.datetime):
        s = self.site
        u1, u2 = utc_jd(when)
        phpa = s.pressure_hpa if self.refraction else 0.0
        return (u1, u2, s.dut1_s, math.radians(s.longitude_deg), math.radians(s.latitude_deg),
                s.elevation_m, s.xp_rad, s.yp_rad, phpa, s.temperature_c, s.humidity, s.wavelength_um)

    def eo(self, when: dt.datetime) -> float:
        u1, u2 = utc_jd(when)
        return erfa.eo06a(*tt_jd(u1, u2))

    def last_rad(self, when: dt.datetime) -> float:
        """Local apparent sidereal time, radians (ERFA gst06a, UT1 = UTC + DUT1)."""
        u1, u2 = utc_jd(when)
        t1, t2 = tt_jd(u1, u2)
        g = erfa.gst06a(*ut1_jd(u1, u2, self.site.dut1_s), t1, t2)
        return (g + math.radians(self.site.longitude_deg)) % TAU

    def apparent_to_observed(self, ra_rad: float, dec_rad: float, when: dt.datetime):
        """Topocentric apparent RA/Dec -> observed (az, zd, ha, dec), radians; az from north through east."""
        ri = (ra_rad + self.eo(when)) % TAU
        aob, zob, hob, dob, rob = erfa.atio13(ri, dec_rad, *self._args(when))
        return aob, zob, hob, dob

    def observed_hd_to_apparent(self, ha_rad: float, dec_rad: float, when: dt.datetime):
        """Observed HA/Dec -> topocentric apparent RA/Dec, radians: the exact inverse of
        apparent_to_observed.  ERFA's atoi13 alone is not: below ~5 deg altitude its refraction
        inverse misses atio13's forward refraction by up to 20" (found by the web console's goto to
        a star 2 deg up), so its answer is corrected by Newton steps on the forward transform."""
        args = self._args(when)
        eo = self.eo(when)
        ri, di = erfa.atoi13("H", ha_rad, dec_rad, *args)
        for _ in range(4):
            _, _, h, d, _ = erfa.atio13(ri, di, *args)
            # both differences wrapped: the Dec given may be unwrapped (pi - Dec axis, flipped side)
            dh = (float(h) - ha_rad + math.pi) % TAU - math.pi
            dd = (float(d) - dec_rad + math.pi) % TAU - math.pi
            if abs(dh) < 1e-10 and abs(dd) < 1e-10:          # 20 microarcsec
                break
            ri, di = ri + dh, di - dd                         # HA grows as RA shrinks
        return (ri - eo) % TAU, di

    def observed_hd_to_altaz(self, ha_rad: float, dec_rad: float):
        """Observed HA/Dec -> observed (azimuth from north through east, altitude), radians."""
        az, el = erfa.hd2ae(ha_rad, dec_rad, math.radians(self.site.latitude_deg))
        return az, el

    def altaz_to_observed_hd(self, az_rad: float, alt_rad: float):
        return erfa.ae2hd(az_rad, alt_rad, math.radians(self.site.latitude_deg))

    def parallactic_angle(self, ha_rad: float, dec_rad: float) -> float:
        return erfa.hd2pa(ha_rad, dec_rad, math.radians(self.site.latitude_deg))

    def refraction_arcsec(self, zd_rad: float) -> float:
        """ERFA's refraction (refco: A tan z + B tan^3 z) for this site's air, arcsec."""
        s = self.site
        a, b = erfa.refco(s.pressure_hpa, s.temperature_c, s.humidity, s.wavelength_um)
        t = math.tan(zd_rad)
        return (a * t + b * t ** 3) / AS2R


def seed002_refraction_arcsec(zd_rad: float, pressure_mmhg: float, temperature_c: float) -> float:
    """Seed 002 eq (8), magnitude in arcsec (the paper prints it with a minus sign, unit unstated).

    Kept as a comparison model only: ERFA's refco model is used for pointing.
    """
    t = temperature_c
    tz = math.tan(zd_rad)
    sec2 = 1 / math.cos(zd_rad) ** 2
    return 60.25 * 273 * pressure_mmhg / (760 * (273 + t)) * tz * (1 - (273 + t) / 273 * 0.00726 * sec2)
