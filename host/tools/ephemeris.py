"""Inspect and interpolate an ephemeris table: the place a mount must point at, and its rates.

Reads seed 002's EPOS table (Table 1), a JPL Horizons observer table (text,
$$SOE/$$EOE) or an MPC ephemeris-service table; interpolates it (8-point
Lagrange, no extrapolation) and prints, for each requested UTC time, the
topocentric apparent RA/Dec of date for the site (what SlewToCoordinates
takes: EquatorialSystem = topocentric) and the rates in ASCOM's units:
RightAscensionRate in seconds of RA per sidereal second, DeclinationRate in
arcsec per SI second (what the bridge's RightAscensionRate/DeclinationRate
take).  --linear shows how far linear interpolation would be off.
"""

from __future__ import annotations

import datetime as dt
import math

from host.ephemeris.ephemeris import Ephemeris
from host.ephemeris.formats import read
from host.tools.args import add_site_arguments, site_of, utc
from host.units import AS_PER_RAD


def add_arguments(p) -> None:
    p.add_argument("table", help="ephemeris file: seed 002/EPOS, JPL Horizons observer table, MPC")
    p.add_argument("--at", action="append", metavar="UTC", help="ISO UTC time (repeatable); default: every row")
    p.add_argument("--every-min", type=float, help="instead: from the table's start, every N minutes ...")
    p.add_argument("--hours", type=float, default=24.0, help="... for this many hours (default 24)")
    add_site_arguments(p)
    p.add_argument("--geocentric", action="store_true", help="no topocentric parallax")
    p.add_argument("--linear", action="store_true", help="also show linear interpolation's error (arcsec)")


def run(a) -> dict:
    site = site_of(a)
    t = read(a.table)
    e = Ephemeris(t)
    first, last = e.span_utc()
    if a.at:
        times = [utc(s, "--at") for s in a.at]
    elif a.every_min:
        if a.every_min <= 0 or a.hours <= 0:
            raise ValueError("--every-min and --hours must be positive")
        n = int(a.hours * 60 / a.every_min) + 1
        times = [first + dt.timedelta(minutes=a.every_min * k) for k in range(n)]
        times = [x for x in times if x <= last]
    else:
        times = [min(first + dt.timedelta(days=float(x)), last) for x in e.t]     # the table's rows
    rows = []
    where = None if a.geocentric else site
    for w in times:
        ra, dec = e.apparent(w, where)
        ra_rate, dec_rate = e.rates(w, where)
        row = {"utc": w.isoformat(), "ra_h": math.degrees(ra) / 15, "dec_deg": math.degrees(dec),
               "ra_rate_s_per_sidereal_s": ra_rate, "dec_rate_arcsec_s": dec_rate}
        if a.linear:
            import erfa
            u1, u2 = erfa.dtf2d("UTC", w.year, w.month, w.day, w.hour, w.minute, w.second + w.microsecond * 1e-6)
            tt = sum(erfa.taitt(*erfa.utctai(u1, u2)))
            p, q = e.interpolate(tt), e.interpolate(tt, linear=True)
            row["linear_error_arcsec"] = float(erfa.seps(p[0], p[1], q[0], q[1])) * AS_PER_RAD
        rows.append(row)
    return {"object": t.name, "source": t.source, "kind": t.kind, "center": t.center, "rows_in_table": len(t.ra),
            "span_utc": [first.isoformat(), last.isoformat()],
            "place": "geocentric" if a.geocentric else "topocentric", "at": rows}


def _hms(h: float) -> str:
    s = h * 3600
    return f"{int(s // 3600):02d}h{int(s % 3600 // 60):02d}m{s % 60:07.4f}s"


def _dms(d: float) -> str:
    sign = "-" if d < 0 else "+"
    s = abs(d) * 3600
    return f"{sign}{int(s // 3600):02d}d{int(s % 3600 // 60):02d}'{s % 60:06.3f}\""


def report(r: dict) -> str:
    lines = [f"{r['object']} ({r['source']}, {r['kind']}, {r['center']}; {r['rows_in_table']} rows, "
             f"{r['span_utc'][0][:16]} .. {r['span_utc'][1][:16]} UTC); {r['place']} apparent place of date:"]
    for x in r["at"]:
        extra = f"  linear off {x['linear_error_arcsec']:.3f}\"" if "linear_error_arcsec" in x else ""
        lines.append(f"  {x['utc'][:19]}  RA {_hms(x['ra_h'])}  Dec {_dms(x['dec_deg'])}  "
                     f"RA rate {x['ra_rate_s_per_sidereal_s']:+.7f} s/s  Dec rate {x['dec_rate_arcsec_s']:+.5f}\"/s"
                     + extra)
    return "\n".join(lines)
