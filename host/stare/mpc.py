"""Optical astrometry in the Minor Planet Center's 80-column format (the "MPC1992" observation record).

Columns (1-based):  1-5 packed number, 6-12 provisional designation, 13 discovery asterisk,
14 note 1, 15 note 2 ('C': CCD), 16-32 date of observation (UT: YYYY MM DD.dddddd, here 5
decimals and a blank), 33-44 RA J2000 (HH MM SS.ss and a blank), 45-56 Dec J2000
(sDD MM SS.s and a blank), 57-65 blank, 66-71 magnitude (F4.1 + blank) and band, 72-77
blank, 78-80 observatory code.  The time is the mid-exposure instant.
"""

from __future__ import annotations

import datetime as dt
import math
import re

_PACK = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"


def pack_number(n: int) -> str:
    """A numbered minor planet's packed form: 00094; 100000-619999 as A0000..z9999."""
    if not 1 <= n <= 619_999:
        raise ValueError(f"minor planet number {n}: 1 to 619999 in the packed form")
    if n < 100_000:
        return f"{n:05d}"
    return _PACK[n // 10_000] + f"{n % 10_000:04d}"


def _date(when: dt.datetime) -> str:
    w = when.astimezone(dt.UTC)
    day = w.day + (w.hour * 3600 + w.minute * 60 + w.second + w.microsecond * 1e-6) / 86400
    s = f"{w.year:04d} {w.month:02d} {day:08.5f}"
    if s.endswith("32.00000") or day >= 32:          # cannot happen from a real date; guard the width
        raise ValueError(f"bad date {when}")
    return s


def _ra(ra_rad: float) -> str:
    cs = int(round(math.degrees(ra_rad) % 360 / 15 * 360000))      # centiseconds of time
    cs %= 24 * 360000
    h, rem = divmod(cs, 360000)
    m, rem = divmod(rem, 6000)
    return f"{h:02d} {m:02d} {rem // 100:02d}.{rem % 100:02d}"


def _dec(dec_rad: float) -> str:
    ds = int(round(abs(math.degrees(dec_rad)) * 36000))            # tenths of arcsec
    d, rem = divmod(ds, 36000)
    m, rem = divmod(rem, 600)
    sign = "-" if dec_rad < 0 and ds else "+"
    return f"{sign}{d:02d} {m:02d} {rem // 10:02d}.{rem % 10:01d}"


def observation(when: dt.datetime, ra_rad: float, dec_rad: float, code: str, number: int | None = None,
                designation: str = "", mag: float | None = None, band: str = "V", note2: str = "C") -> str:
    """One 80-column line."""
    if not re.fullmatch(r"[0-9A-Z]{3}", code):
        raise ValueError(f"observatory code {code!r}: three characters, e.g. 095")
    if len(designation) > 7:
        raise ValueError(f"provisional designation {designation!r}: at most 7 characters (packed)")
    num = pack_number(number) if number is not None else "     "
    magstr = f"{mag:4.1f} {band:1s}" if mag is not None else "      "
    line = (num + f"{designation:<7s}" + " " + " " + note2[:1] + _date(when) + " " + _ra(ra_rad) + " "
            + _dec(dec_rad) + " " + " " * 9 + magstr + " " * 6 + code)
    if len(line) != 80:
        raise AssertionError(f"MPC line is {len(line)} columns: {line!r}")
    return line


def parse_observation(line: str) -> dict:
    """The fields of an 80-column line back (for checks): when (UTC), ra/dec (rad), mag, code."""
    if len(line) != 80:
        raise ValueError(f"an MPC observation line has 80 columns, this one {len(line)}")
    y, mo, d = line[15:32].split()
    day = float(d)
    when = dt.datetime(int(y), int(mo), int(day), tzinfo=dt.UTC) + dt.timedelta(days=day - int(day))
    h, m, s = line[32:44].split()
    ra = math.radians((int(h) + int(m) / 60 + float(s) / 3600) * 15)
    dd, dm, dsec = line[44:56].split()
    dec = math.radians((abs(int(dd)) + int(dm) / 60 + float(dsec) / 3600) * (-1 if dd.startswith("-") else 1))
    mag = line[65:70].strip()
    return {"number": line[0:5].strip(), "note2": line[14], "when": when, "ra": ra, "dec": dec,
            "mag": float(mag) if mag else None, "band": line[70].strip(), "code": line[77:80]}
