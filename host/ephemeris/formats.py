"""Ephemeris tables in the formats observers get them: seed 002's EPOS table, JPL Horizons, MPC.

Every reader returns an ``EphemerisTable``: epochs as two-part TT Julian dates,
RA/Dec in radians, geocentric distance in AU when the table gives one, and
what the positions are:

  kind "apparent"    geocentric apparent place of date (EPOS "Apparent
                     coordinates Equinox: INST"; Horizons "a-apparent")
  kind "astrometric" ICRF/J2000 astrometric place (Horizons "ICRF", MPC "J2000")
  center "geocentric" or "topocentric" (Horizons with an observing site)

Time scales: EPOS's "DT" header means dynamical time (taken as TT); Horizons
says "(UT)" or "(TT)"/"(TDB)" in its date column (UT taken as UTC); the MPC
service lists UT.  Errors name the file, the line and what was expected.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import erfa

MONTHS = {m: i + 1 for i, m in enumerate(("jan", "feb", "mar", "apr", "may", "jun", "jul", "aug", "sep", "oct",
                                           "nov", "dec"))}


@dataclass
class EphemerisTable:
    name: str
    kind: str                         # "apparent" or "astrometric"
    center: str                       # "geocentric" or "topocentric"
    tt1: list = field(default_factory=list)     # two-part TT JD per row
    tt2: list = field(default_factory=list)
    ra: list = field(default_factory=list)      # rad
    dec: list = field(default_factory=list)
    delta_au: list = field(default_factory=list)  # geocentric distance, or None
    source: str = ""


def _hms(h, m, s) -> float:
    return math.radians((int(h) + int(m) / 60 + float(s) / 3600) * 15)


def _dms(sign_deg: str, m, s) -> float:
    sign = -1 if sign_deg.strip().startswith("-") else 1
    return sign * math.radians(abs(int(sign_deg)) + int(m) / 60 + float(s) / 3600)


def _tt(scale: str, y: int, mo: int, d: int, h: int, mi: int, sec: float):
    if scale == "TT":
        return erfa.dtf2d("TT", y, mo, d, h, mi, sec)
    u1, u2 = erfa.dtf2d("UTC", y, mo, d, h, mi, sec)
    a1, a2 = erfa.utctai(u1, u2)
    return erfa.taitt(a1, a2)


def _check(t: EphemerisTable, path: str) -> EphemerisTable:
    if len(t.ra) < 2:
        raise ValueError(f"{path}: {len(t.ra)} ephemeris rows found (need at least 2)")
    jd = [a + b for a, b in zip(t.tt1, t.tt2)]
    if any(b <= a for a, b in zip(jd, jd[1:])):
        raise ValueError(f"{path}: epochs are not strictly increasing")
    return t


# seed 002 Table 1 (EPOS compressed ephemeris)
_EPOS_ROW = re.compile(r"^\s*(\d{4})\s+(\d{1,2})\s+(\d{1,2}\.\d+)\s+(\d{1,2})\s+(\d{1,2})\s+(\d{1,2}(?:\.\d+)?)\s+"
                       r"([+-−]?\s?\d{1,2})\s+(\d{1,2})\s+(\d{1,2}(?:\.\d+)?)\s+(\d+\.\d+)")


def read_epos(text: str, path: str = "EPOS table") -> EphemerisTable:
    name = "object"
    m = re.search(r"^\s*(\d+\s+[A-Za-z][\w-]*)\s+Compressed Ephemeris", text, re.M)
    if m:
        name = m.group(1)
    t = EphemerisTable(name, "apparent", "geocentric", source="EPOS")
    for _n, line in enumerate(text.splitlines(), start=1):
        r = _EPOS_ROW.match(line.replace("−", "-"))
        if not r:
            continue
        y, mo, dd = int(r.group(1)), int(r.group(2)), float(r.group(3))
        day = int(dd)
        frac_s = (dd - day) * 86400
        hh, rest = divmod(frac_s, 3600)
        mi, sec = divmod(rest, 60)
        a, b = _tt("TT", y, mo, day, int(hh), int(mi), sec)       # "DT": dynamical time
        t.tt1.append(a)
        t.tt2.append(b)
        t.ra.append(_hms(r.group(4), r.group(5), r.group(6)))
        t.dec.append(_dms(r.group(7).replace(" ", ""), r.group(8), r.group(9)))
        t.delta_au.append(float(r.group(10)))
    return _check(t, path)


_HZ_ROW = re.compile(r"^\s*(\d{4})-([A-Za-z]{3})-(\d{2})\s+(\d{2}):(\d{2})(?::(\d{2}(?:\.\d+)?))?\s+[*CNAmrst ]{0,3}\s*"
                     r"(\d{1,2})\s+(\d{2})\s+(\d{2}(?:\.\d+)?)\s+([+-]\d{1,2})\s+(\d{2})\s+(\d{2}(?:\.\d+)?)(.*)$")


def read_horizons(text: str, path: str = "Horizons table") -> EphemerisTable:
    if "$$SOE" not in text or "$$EOE" not in text:
        raise ValueError(f"{path}: no $$SOE ... $$EOE block (a JPL Horizons observer table in text form?)")
    head, body = text.split("$$SOE", 1)
    body = body.split("$$EOE", 1)[0]
    m = re.search(r"Target body name:\s*(.+?)\s{2,}", head)
    name = m.group(1).strip() if m else "object"
    kind = "apparent" if "a-app" in head else "astrometric"
    center = "geocentric" if re.search(r"Center-site name:\s*GEOCENTRIC", head, re.I) or "Center-site" not in head \
        else "topocentric"
    scale = "TT" if re.search(r"Date_+\((TT|TDB)\)", head) else "UTC"
    cols = [ln for ln in head.splitlines() if "R.A." in ln and "DEC" in ln.upper()]
    want_delta = bool(cols) and " delta" in cols[-1]
    t = EphemerisTable(name, kind, center, source="JPL Horizons")
    for n, line in enumerate([ln for ln in body.splitlines() if ln.strip()], start=1):
        r = _HZ_ROW.match(line)
        if not r:
            raise ValueError(f"{path}: ephemeris line {n} not understood (want 'YYYY-Mon-DD HH:MM  HH MM SS.ff "
                             f"sDD MM SS.f ...', sexagesimal angles): {line.strip()[:60]!r}")
        mon = MONTHS.get(r.group(2).lower())
        if mon is None:
            raise ValueError(f"{path}: ephemeris line {n}: month {r.group(2)!r}")
        a, b = _tt(scale, int(r.group(1)), mon, int(r.group(3)), int(r.group(4)), int(r.group(5)),
                   float(r.group(6) or 0))
        t.tt1.append(a)
        t.tt2.append(b)
        t.ra.append(_hms(r.group(7), r.group(8), r.group(9)))
        t.dec.append(_dms(r.group(10), r.group(11), r.group(12)))
        delta = None
        if want_delta:
            nums = re.findall(r"[-+]?\d+\.\d+", r.group(13))
            big = [float(x) for x in nums if "." in x and len(x.split(".")[1]) >= 6]
            delta = big[0] if big else None
        t.delta_au.append(delta)
    return _check(t, path)


_MPC_ROW = re.compile(
    r"^\s*(\d{4})\s+(\d{2})\s+(\d{2})\s+(\d{2})(\d{2})(\d{2})\s+(\d{1,2})\s+(\d{2})\s+(\d{2}(?:\.\d+)?)\s+"
    r"([+-]\d{1,2})\s+(\d{2})\s+(\d{2}(?:\.\d+)?)\s+(\d+\.\d+)"
)


def read_mpc(text: str, path: str = "MPC table") -> EphemerisTable:
    m = re.search(r"^\s*\(?(\d+)\)?\s+([A-Z][a-z]+)\s*$", text, re.M)
    t = EphemerisTable(f"({m.group(1)}) {m.group(2)}" if m else "object", "astrometric", "geocentric",
                       source="MPC ephemeris service")
    if re.search(r"^\s*Observatory code\s*[:=]?\s*(?!500)\w{3}", text, re.M | re.I):
        t.center = "topocentric"
    for line in text.splitlines():
        r = _MPC_ROW.match(line)
        if not r:
            continue
        a, b = _tt("UTC", int(r.group(1)), int(r.group(2)), int(r.group(3)), int(r.group(4)), int(r.group(5)),
                   float(r.group(6)))
        t.tt1.append(a)
        t.tt2.append(b)
        t.ra.append(_hms(r.group(7), r.group(8), r.group(9)))
        t.dec.append(_dms(r.group(10), r.group(11), r.group(12)))
        t.delta_au.append(float(r.group(13)))
    return _check(t, path)


def read(path: str) -> EphemerisTable:
    """Read a table, recognising its format from its content."""
    with open(path, encoding="utf-8", errors="replace") as f:
        text = f.read()
    if "$$SOE" in text:
        return read_horizons(text, path)
    if "Compressed Ephemeris" in text or "Apparent coordinates" in text:
        return read_epos(text, path)
    if re.search(r"^\s*\d{4}\s+\d{2}\s+\d{2}\s+\d{6}\s", text, re.M):
        return read_mpc(text, path)
    raise ValueError(f"{path}: not an ephemeris table this reads (seed 002/EPOS, JPL Horizons observer table "
                     f"with $$SOE/$$EOE, MPC ephemeris service)")
