"""The pointing-points file: CSV, one star per row (when_utc, ha_deg, dec_deg, axis1_deg, axis2_deg[, label]).

ha/dec: the star's observed (refracted) place; axis1/axis2: the axis angles the
mount read then (docs/pointing.md).  '#' starts a comment; errors name the row.
"""

from __future__ import annotations

import csv
import math

from host.pointing.model import Point


def read_points(path: str) -> list[Point]:
    pts = []
    with open(path, newline="", encoding="utf-8") as f:
        for i, rec in enumerate(csv.reader(f), start=1):
            if not rec or rec[0].strip().startswith("#") or rec[0].strip().lower() == "when_utc":
                continue
            try:
                ha, dec, a1, a2 = (math.radians(float(x)) for x in rec[1:5])
            except (ValueError, IndexError):
                raise ValueError(f"{path} row {i}: expected when_utc, ha_deg, dec_deg, axis1_deg, axis2_deg") from None
            if not (-90 <= math.degrees(dec) <= 90):
                raise ValueError(f"{path} row {i}: dec_deg {math.degrees(dec):g} outside -90..90")
            pts.append(Point(ha, dec, a1, a2, rec[0].strip(), rec[5].strip() if len(rec) > 5 else ""))
    if not pts:
        raise ValueError(f"{path}: no points")
    return pts


def write_points(path: str, points: list[Point]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["when_utc", "ha_deg", "dec_deg", "axis1_deg", "axis2_deg", "label"])
        for p in points:
            w.writerow([p.when] + [f"{math.degrees(v):.9f}" for v in (p.ha, p.dec, p.axis1, p.axis2)] + [p.label])
