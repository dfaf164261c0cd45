"""Interpolating an ephemeris table and turning it into the topocentric apparent place a mount needs.

Interpolation: Lagrange polynomials through the ``points`` tabular epochs
nearest the requested one (8 by default, centred), on RA unwrapped across
0/24 h.  At seed 002's 2-day spacing a main-belt asteroid's path is smooth
enough that this is good to far better than 0.02" (tests/host/test_ephemeris.py
checks it against a dense Keplerian truth); linear interpolation would be off
by up to 8.6" between Table 1's rows.  No extrapolation: a time outside the
table is refused.

Place: an astrometric (ICRF) table is made apparent with ERFA's atci13 (light
deflection, annual aberration, precession-nutation) and eo06a; a geocentric
table with distances is made topocentric by the observer's geocentric
position (erfa.gd2gc, rotated by the apparent sidereal time) - 3.5" for an
asteroid at 2.5 AU, not negligible.
"""

from __future__ import annotations

import bisect
import datetime as dt
import math

import erfa
import numpy as np

from host.ephemeris.formats import EphemerisTable
from host.units import SIDEREAL_PER_SOLAR

AU_M = 149_597_870_700.0
TAU = 2 * math.pi


class Ephemeris:
    def __init__(self, table: EphemerisTable, points: int = 8):
        if points < 2:
            raise ValueError("interpolation needs at least 2 points")
        self.table = table
        self.points = min(points, len(table.ra))
        self.t0 = table.tt1[0] + table.tt2[0]
        self.t = np.array([(a - table.tt1[0]) + (b - table.tt2[0]) for a, b in zip(table.tt1, table.tt2)])
        self.ra = np.unwrap(np.array(table.ra))
        self.dec = np.array(table.dec)
        d = [x for x in table.delta_au]
        self.delta = np.array(d, dtype=float) if all(x is not None for x in d) else None

    @property
    def span_days(self) -> tuple[float, float]:
        return float(self.t[0]), float(self.t[-1])

    def _window(self, x: float) -> slice:
        n = len(self.t)
        if not (self.t[0] - 1e-9 <= x <= self.t[-1] + 1e-9):
            raise ValueError(f"time outside the ephemeris ({self.t[0]:.3f}..{self.t[-1]:.3f} d from its start; "
                             f"asked {x:.3f} d): no extrapolation")
        i = bisect.bisect_left(self.t.tolist(), x)
        lo = max(0, min(n - self.points, i - self.points // 2))
        return slice(lo, lo + self.points)

    def _lagrange(self, y: np.ndarray, x: float, w: slice) -> float:
        xs, ys = self.t[w], y[w]
        total = 0.0
        for j in range(len(xs)):
            lj = 1.0
            for k in range(len(xs)):
                if k != j:
                    lj *= (x - xs[k]) / (xs[j] - xs[k])
            total += lj * ys[j]
        return total

    def interpolate(self, tt_jd: float, linear: bool = False) -> tuple[float, float, float | None]:
        """(RA, Dec, distance AU or None) of the table's kind, at a TT Julian date."""
        x = tt_jd - self.t0
        if linear:
            w = self._window(x)
            ra = float(np.interp(x, self.t, self.ra))
            return ra % TAU, float(np.interp(x, self.t, self.dec)), \
                (float(np.interp(x, self.t, self.delta)) if self.delta is not None else None)
        w = self._window(x)
        ra = self._lagrange(self.ra, x, w) % TAU
        dec = self._lagrange(self.dec, x, w)
        dist = self._lagrange(self.delta, x, w) if self.delta is not None else None
        return ra, dec, dist

    def apparent(self, when: dt.datetime, site=None) -> tuple[float, float]:
        """Topocentric (with a site) or geocentric apparent RA/Dec of date, radians, at a UTC instant."""
        w = when.astimezone(dt.UTC)
        lo, hi = self.span_utc()
        if not lo - dt.timedelta(milliseconds=2) <= w <= hi + dt.timedelta(milliseconds=2):
            raise ValueError(f"{w.isoformat()[:23]} UTC is outside the ephemeris ({lo.isoformat()[:19]} .. "
                             f"{hi.isoformat()[:19]} UTC): no extrapolation")
        u1, u2 = erfa.dtf2d("UTC", w.year, w.month, w.day, w.hour, w.minute, w.second + w.microsecond * 1e-6)
        a1, a2 = erfa.utctai(u1, u2)
        t1, t2 = erfa.taitt(a1, a2)
        ra, dec, dist = self.interpolate(t1 + t2)
        if self.table.kind == "astrometric":
            ri, di, eo = erfa.atci13(ra, dec, 0.0, 0.0, 0.0, 0.0, t1, t2)
            ra, dec = (ri - eo) % TAU, di
        if site is not None and self.table.center == "geocentric" and dist is not None:
            ra, dec = self._topocentric(ra, dec, dist, site, u1, u2, t1, t2)
        return ra, dec

    @staticmethod
    def _topocentric(ra, dec, dist_au, site, u1, u2, t1, t2):
        xyz = erfa.gd2gc(1, math.radians(site.longitude_deg), math.radians(site.latitude_deg), site.elevation_m)
        b1, b2 = erfa.utcut1(u1, u2, site.dut1_s)
        g = erfa.gst06a(b1, b2, t1, t2)
        obs = np.array([xyz[0] * math.cos(g) - xyz[1] * math.sin(g), xyz[0] * math.sin(g) + xyz[1] * math.cos(g),
                        xyz[2]])
        v = dist_au * AU_M * np.array([math.cos(dec) * math.cos(ra), math.cos(dec) * math.sin(ra), math.sin(dec)])
        v = v - obs
        return math.atan2(v[1], v[0]) % TAU, math.asin(v[2] / np.linalg.norm(v))

    def rates(self, when: dt.datetime, site=None, h_s: float = 60.0) -> tuple[float, float]:
        """(dRA/dt in s of RA per sidereal s, dDec/dt in arcsec per SI s): ASCOM's
        RightAscensionRate and DeclinationRate units, by a central difference."""
        lo, hi = self.span_utc()
        t0 = max(lo, when - dt.timedelta(seconds=h_s))      # one-sided at the table's ends
        t1 = min(hi, when + dt.timedelta(seconds=h_s))
        span = (t1 - t0).total_seconds()
        r0, d0 = self.apparent(t0, site)
        r1, d1 = self.apparent(t1, site)
        dra = ((r1 - r0 + math.pi) % TAU - math.pi) / span       # rad/s
        return math.degrees(dra) * 240 / SIDEREAL_PER_SOLAR, math.degrees(d1 - d0) * 3600 / span

    def span_utc(self) -> tuple[dt.datetime, dt.datetime]:
        """The first and last instant (UTC, to the millisecond inside) the table covers."""
        def utc(tt_jd):
            a1, a2 = erfa.tttai(tt_jd, 0.0)
            u1, u2 = erfa.taiutc(a1, a2)
            y, m, d, f = erfa.jd2cal(u1, u2)
            return dt.datetime(y, m, d, tzinfo=dt.UTC) + dt.timedelta(days=float(f))
        ms = dt.timedelta(milliseconds=1)
        return utc(self.t0) + ms, utc(self.t0 + float(self.t[-1])) - ms
