"""PHD2 guide-log parser: every log, guiding section, calibration block, INFO line and DROP row.

Survives what real logs contain (../shared/data/phd2): several logs appended
in one file, an empty version field, guide speeds "Unknown", header lines
ending with ", ", INFO lines between the CSV rows, DROP rows carrying a
reason, calibration blocks, and a file cut off in the middle of a row.
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field

_KV = re.compile(r"\s*([A-Za-z][\w .()/#-]*?)\s*=\s*([^,]*)")


def parse_kv(line: str) -> dict:
    """'A = 1, B = x y, C = ' -> {'A': '1', 'B': 'x y', 'C': ''} (text before the first '=' kept as a key)."""
    out = {}
    for m in _KV.finditer(line):
        out[m.group(1).strip()] = m.group(2).strip()
    return out


def number(text: str) -> float | None:
    m = re.match(r"\s*([-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)", text or "")
    return float(m.group(1)) if m else None


@dataclass
class Row:
    frame: int
    time_s: float
    mount: str
    ra_raw_px: float | None
    dec_raw_px: float | None
    ra_ms: int
    ra_dir: str
    dec_ms: int
    dec_dir: str
    error_code: int
    drop_reason: str = ""

    @property
    def dropped(self) -> bool:
        return self.mount.upper() == "DROP"


@dataclass
class Calibration:
    started: str
    header: dict = field(default_factory=dict)
    steps: list = field(default_factory=list)      # (direction, step, dx, dy)
    complete: bool = False


@dataclass
class Section:
    started: str
    ended: str | None = None
    header: dict = field(default_factory=dict)
    rows: list = field(default_factory=list)
    info: list = field(default_factory=list)        # (time_s of the last row, text)
    truncated: bool = False

    @property
    def pixel_scale(self) -> float | None:
        return number(self.header.get("Pixel scale", ""))

    def rate_px_s(self, axis: str) -> float | None:
        return number(self.header.get("xRate" if axis == "ra" else "yRate", ""))

    def guide_speed_arcsec_s(self, axis: str) -> float | None:
        """'RA Guide Speed = 7.5 a-s/s' -> 7.5; 'Unknown' -> None."""
        v = self.header.get("RA Guide Speed" if axis == "ra" else "Dec Guide Speed", "")
        return None if "unknown" in v.lower() else number(v)


@dataclass
class Log:
    version: str
    enabled_at: str
    sections: list = field(default_factory=list)
    calibrations: list = field(default_factory=list)


def _int(v: str) -> int:
    try:
        return int(float(v)) if v.strip() else 0
    except ValueError:
        return 0


def _float(v: str) -> float | None:
    try:
        return float(v) if v.strip() else None
    except ValueError:
        return None


def parse(text: str) -> list[Log]:
    logs: list[Log] = []
    sec: Section | None = None
    cal: Calibration | None = None
    cols: list[str] | None = None
    lines = text.splitlines()
    cut_off = bool(text) and not text.endswith("\n")
    for n, line in enumerate(lines):
        s = line.strip()
        last_line = n == len(lines) - 1
        if s.startswith("PHD2 version"):
            m = re.match(r"PHD2 version\s*([^,]*),\s*Log version\s*([^.]*(?:\.\d+)?)\.?\s*Log enabled at\s*(.*)", s)
            ver = (m.group(1).strip() if m else "") or "unknown"
            logs.append(Log(version=ver, enabled_at=m.group(3).strip() if m else ""))
            sec, cal, cols = None, None, None
            continue
        if not logs:
            logs.append(Log(version="unknown", enabled_at=""))
        log = logs[-1]
        if s.startswith("Guiding Begins at"):
            sec = Section(started=s[len("Guiding Begins at"):].strip())
            log.sections.append(sec)
            cal, cols = None, None
            continue
        if s.startswith("Guiding Ends at"):
            if sec is not None:
                sec.ended = s[len("Guiding Ends at"):].strip()
            sec, cols = None, None
            continue
        if s.startswith("Calibration Begins at"):
            cal = Calibration(started=s[len("Calibration Begins at"):].strip())
            log.calibrations.append(cal)
            sec, cols = None, None
            continue
        if cal is not None and (s.startswith("Calibration complete") or s.startswith("Calibration Ends")
                                or s.startswith("Calibration failed")):
            cal.complete = not s.startswith("Calibration failed")
            cal, cols = None, None
            continue
        if s.startswith("INFO:"):
            if sec is not None:
                sec.info.append((sec.rows[-1].time_s if sec.rows else 0.0, s[5:].strip()))
            continue
        if s.startswith("Frame,") or s.startswith("Direction,"):
            cols = [c.strip() for c in s.split(",")]
            continue
        if not s:
            continue
        target = sec if sec is not None else cal
        if target is None:
            continue
        if cols is None or not (s[0].isdigit() or (cal is not None and s[0].isalpha() and "," in s)):
            if "=" in s:
                target.header.update(parse_kv(s))
            continue
        try:
            rec = next(csv.reader(io.StringIO(s)))
        except (csv.Error, StopIteration):
            rec = []
        if cal is not None:
            if len(rec) >= 4:
                cal.steps.append((rec[0], _int(rec[1]), _float(rec[2]), _float(rec[3])))
            continue
        if len(rec) < len(cols) - 1 or (last_line and cut_off and len(rec) < len(cols)):
            sec.truncated = True                   # cut off mid-row: keep what came before
            continue
        d = dict(zip(cols, rec))
        try:
            row = Row(frame=int(d["Frame"]), time_s=float(d["Time"]), mount=d.get("mount", "").strip(),
                      ra_raw_px=_float(d.get("RARawDistance", "")), dec_raw_px=_float(d.get("DECRawDistance", "")),
                      ra_ms=_int(d.get("RADuration", "")), ra_dir=d.get("RADirection", "").strip(),
                      dec_ms=_int(d.get("DECDuration", "")), dec_dir=d.get("DECDirection", "").strip(),
                      error_code=_int(d.get("ErrorCode", "")),
                      drop_reason=rec[len(cols)].strip() if len(rec) > len(cols) else "")
        except (KeyError, ValueError):
            sec.truncated = True
            continue
        sec.rows.append(row)
    return logs
