"""LX200 command parser: Meade/OnStep-style commands onto the shared mount model.

Owns the protocol's text formats only (house rule 6: the parser sits beside
the mount model, not inside it).  One ``Lx200Session`` per connection keeps
what an LX200 keeps per handset: the target, the precision (:U#), the
selected rate (:RG/:RC/:RM/:RS) and the local-time offset.  ``feed(bytes)``
returns the reply bytes.  Replies follow Meade's LX200 command set: values
end with '#', the setters :Sr :Sd :St :Sg :SG :SL :SC answer one character
without '#', movement commands answer nothing, ACK (0x06) answers 'G'
(German equatorial).  Longitudes are west-positive as Meade defines them.
"""

from __future__ import annotations

import datetime as dt
import math
import re
from typing import Optional

from host.ascom_bridge import errors as E
from host.ascom_bridge.mount import MountModel

_RATES = {"G": 0.5 * 15.041067 / 3600, "C": 8 * 15.041067 / 3600, "M": 0.25, "S": 1.0}   # deg/s


def hms(hours: float, high: bool) -> str:
    h = hours % 24
    if high:
        s = int(round(h * 3600)) % 86400
        return f"{s // 3600:02d}:{s // 60 % 60:02d}:{s % 60:02d}"
    t = int(round(h * 600)) % 14400                     # tenths of a minute
    return f"{t // 600:02d}:{t // 10 % 60:02d}.{t % 10}"


def dms(deg: float, high: bool, sign: bool = True, deg_digits: int = 2) -> str:
    sg = "-" if deg < 0 else "+"
    a = abs(deg)
    if high:
        s = int(round(a * 3600))
        body = f"{s // 3600:0{deg_digits}d}*{s // 60 % 60:02d}'{s % 60:02d}"
    else:
        m = int(round(a * 60))
        body = f"{m // 60:0{deg_digits}d}*{m % 60:02d}"
    return (sg if sign else "") + body


def parse_hms(text: str) -> Optional[float]:
    m = re.fullmatch(r"\s*(\d{1,2}):(\d{1,2})(?::(\d{1,2}(?:\.\d+)?)|\.(\d))\s*", text)
    if not m:
        return None
    h, mi = int(m.group(1)), int(m.group(2))
    sec = float(m.group(3)) if m.group(3) is not None else int(m.group(4)) * 6.0
    if h > 23 or mi > 59 or sec >= 60:
        return None
    return h + mi / 60 + sec / 3600


def parse_dms(text: str, max_deg: float = 90, signed: bool = True) -> Optional[float]:
    m = re.fullmatch(r"\s*([+-]?)(\d{1,3})[*:\xdf ](\d{1,2})(?:[:'](\d{1,2}(?:\.\d+)?))?\s*", text)
    if not m:
        return None
    if m.group(1) and not signed:
        return None
    d, mi = int(m.group(2)), int(m.group(3))
    sec = float(m.group(4)) if m.group(4) else 0.0
    if mi > 59 or sec >= 60:
        return None
    v = d + mi / 60 + sec / 3600
    v = -v if m.group(1) == "-" else v
    return v if -max_deg <= v <= max_deg else None


class Lx200Session:
    def __init__(self, mount: MountModel):
        self.m = mount
        self.high = True
        self.rate = "S"
        self.target_ra: Optional[float] = None
        self.target_dec: Optional[float] = None
        self.utc_offset_h = 0.0                 # Meade :SG: hours to add to local time for UTC
        self.buf = b""

    def feed(self, data: bytes) -> bytes:
        out = b""
        self.buf += data
        while self.buf:
            if self.buf[0] == 0x06:             # ACK: mount type
                out += b"G"
                self.buf = self.buf[1:]
                continue
            start = self.buf.find(b":")
            if start < 0:
                self.buf = b""
                break
            end = self.buf.find(b"#", start)
            if end < 0:
                self.buf = self.buf[start:]
                break
            cmd = self.buf[start + 1:end].decode("latin-1")
            self.buf = self.buf[end + 1:]
            out += self.command(cmd).encode("latin-1")
        return out

    # ---- one command (without ':' and '#'); returns the reply text ----

    def command(self, c: str) -> str:
        try:
            return self._command(c)
        except E.MountError as e:
            if c.startswith("MS"):
                return f"2{e}#"
            return "0" if c[:2] in ("Sr", "Sd", "St", "Sg", "SG", "SL", "SC") else ""

    def _command(self, c: str) -> str:
        m = self.m
        now = dt.datetime.now(dt.timezone.utc)
        if c == "GR":
            return hms(math.degrees(m.pointing().ra_app) / 15, self.high) + "#"
        if c == "GD":
            return dms(math.degrees(m.pointing().dec_app), self.high) + "#"
        if c == "GA":
            return dms(math.degrees(m.pointing().alt), self.high) + "#"
        if c == "GZ":
            return dms(math.degrees(m.pointing().az) % 360, self.high, sign=False, deg_digits=3) + "#"
        if c == "U":
            self.high = not self.high
            return ""
        if c.startswith("Sr"):
            v = parse_hms(c[2:])
            if v is None:
                return "0"
            self.target_ra = v
            return "1"
        if c.startswith("Sd"):
            v = parse_dms(c[2:])
            if v is None:
                return "0"
            self.target_dec = v
            return "1"
        if c == "MS":
            if self.target_ra is None or self.target_dec is None:
                return "2No target set#"
            if not m.fresh().ra.tracking:
                m.set_tracking(True)
            try:
                m.slew_to_apparent(self.target_ra, self.target_dec)
            except E.InvalidValue as e:
                return ("1" if "below" in str(e) else "2") + f"{e}#"
            return "0"
        if c == "CM":
            if self.target_ra is None or self.target_dec is None:
                return "No target set#"
            m.sync_to_apparent(self.target_ra, self.target_dec)
            return "Coordinates     matched.        #"
        if c == "D":
            from axis import codes as C
            s = m.fresh()
            moving = s.ra.mode in (C.MODE_SLEWING, C.MODE_STOPPING) or s.dec.mode in (C.MODE_SLEWING,
                                                                                      C.MODE_STOPPING)
            return "|#" if moving or m.goto_pending is not None else "#"
        if c == "Q":
            for axis in (0, 1):
                if m.moving[axis]:
                    m.move_axis(axis, 0.0)
            m.abort_slew()
            return ""
        if c in ("Mn", "Ms", "Me", "Mw"):
            axis, sign = {"Mn": (1, 1), "Ms": (1, -1), "Me": (0, -1), "Mw": (0, 1)}[c]
            m.move_axis(axis, sign * _RATES[self.rate])
            return ""
        if c in ("Qn", "Qs", "Qe", "Qw"):
            m.move_axis(1 if c in ("Qn", "Qs") else 0, 0.0)
            return ""
        if c in ("RG", "RC", "RM", "RS"):
            self.rate = c[1]
            return ""
        if c.startswith("Mg") and len(c) >= 4:
            d = {"n": 0, "s": 1, "e": 2, "w": 3}.get(c[2])
            if d is not None and c[3:].isdigit():
                m.pulse_guide(d, int(c[3:]))
            return ""
        if c in ("TQ", "TS", "TL", "TM"):
            m.set_tracking_rate({"TQ": 0, "TS": 2, "TL": 1, "TM": 3}[c])
            return ""
        if c == "GT":
            return f"{60.1 * {0: 1.0, 1: 14.685 / 15.041067, 2: 15.0 / 15.041067, 3: 15.0369 / 15.041067}[m.tracking_rate]:04.1f}#"
        if c == "hP":
            m.park()
            return ""
        if c == "hR":
            m.unpark()
            return ""
        # ---- site and time ----
        if c == "Gt":
            return dms(m.astro.site.latitude_deg, False) + "#"
        if c.startswith("St"):
            v = parse_dms(c[2:])
            if v is None:
                return "0"
            m.set_site(latitude_deg=v)
            return "1"
        if c == "Gg":
            west = (-m.astro.site.longitude_deg) % 360
            return dms(west, False, sign=False, deg_digits=3) + "#"
        if c.startswith("Sg"):
            v = parse_dms(c[2:], max_deg=360, signed=False)
            if v is None:
                return "0"
            east = -v if v <= 180 else 360 - v
            m.set_site(longitude_deg=east)
            return "1"
        if c == "GG":
            return f"{self.utc_offset_h:+05.1f}#"
        if c.startswith("SG"):
            try:
                v = float(c[2:])
            except ValueError:
                return "0"
            if not -24 <= v <= 24:
                return "0"
            self.utc_offset_h = v
            return "1"
        local = now - dt.timedelta(hours=self.utc_offset_h)
        if c == "GL":
            return local.strftime("%H:%M:%S") + "#"
        if c == "GC":
            return local.strftime("%m/%d/%y") + "#"
        if c.startswith("SL"):
            return "1" if parse_hms(c[2:]) is not None else "0"
        if c.startswith("SC"):
            try:
                dt.datetime.strptime(c[2:].strip(), "%m/%d/%y")
            except ValueError:
                return "0"
            return "1Updating Planetary Data#                              #"
        if c == "Gc":
            return "24#"
        if c == "H":
            return ""
        if c == "GM":
            return "skyaxis#"
        if c == "GVP":
            return "skyaxis#"
        if c == "GVN":
            from version import VERSION
            return VERSION + "#"
        if c == "GVD":
            return "Dec 13 2026#"
        if c == "GVT":
            return "00:00:00#"
        return ""                                # unknown command: no reply, as a Meade does
