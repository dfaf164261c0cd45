"""A reference catalogue for a field and the gnomonic (tangent-plane) projection of photographic astrometry.

The catalogue is a CSV with the columns ra_deg, dec_deg, mag (ICRS/J2000 at the epoch of the
observations, as one downloads a field from Gaia or UCAC); extra columns are kept as the
star's label ('id' if present).  Standard coordinates xi (east) and eta (north) are in
radians on the plane tangent to the sky at the projection centre.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass

import numpy as np


@dataclass
class RefCat:
    ra: np.ndarray          # rad, ICRS
    dec: np.ndarray         # rad
    mag: np.ndarray
    ids: list

    def near(self, ra0: float, dec0: float, half_size: float, mag_limit: float = 99.0) -> np.ndarray:
        """Indices of the stars inside a square field of half-size (rad) centred on (ra0, dec0)."""
        xi, eta, front = project(self.ra, self.dec, ra0, dec0)
        return np.nonzero(front & (np.abs(xi) <= half_size) & (np.abs(eta) <= half_size) & (self.mag <= mag_limit))[0]


def read_refcat(path: str) -> RefCat:
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if not rows or not {"ra_deg", "dec_deg", "mag"} <= set(rows[0]):
        raise ValueError(f"{path}: a reference catalogue needs the columns ra_deg, dec_deg, mag")
    ra, dec, mag, ids = [], [], [], []
    for n, r in enumerate(rows, start=2):
        try:
            a, d, m = float(r["ra_deg"]), float(r["dec_deg"]), float(r["mag"])
        except ValueError:
            raise ValueError(f"{path}:{n}: bad number in {dict(r)}") from None
        if not (0 <= a < 360 and -90 <= d <= 90):
            raise ValueError(f"{path}:{n}: ra_deg {a} / dec_deg {d} out of range")
        ra.append(math.radians(a))
        dec.append(math.radians(d))
        mag.append(m)
        ids.append(r.get("id") or str(n - 1))
    return RefCat(np.array(ra), np.array(dec), np.array(mag), ids)


def write_refcat(path: str, ra, dec, mag, ids=None) -> str:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["id", "ra_deg", "dec_deg", "mag"])
        for k, (a, d, m) in enumerate(zip(ra, dec, mag)):
            w.writerow([ids[k] if ids is not None else k + 1, f"{math.degrees(a) % 360:.8f}",
                        f"{math.degrees(d):.8f}", f"{m:.3f}"])
    return path


def project(ra, dec, ra0: float, dec0: float):
    """(xi east, eta north, in front) of places (rad) on the plane tangent at (ra0, dec0)."""
    ra, dec = np.asarray(ra, dtype=float), np.asarray(dec, dtype=float)
    cd, sd = np.cos(dec), np.sin(dec)
    cd0, sd0 = math.cos(dec0), math.sin(dec0)
    dra = ra - ra0
    den = sd * sd0 + cd * cd0 * np.cos(dra)
    return cd * np.sin(dra) / den, (sd * cd0 - cd * sd0 * np.cos(dra)) / den, den > 0


def deproject(xi, eta, ra0: float, dec0: float):
    """The inverse of project: (ra, dec) rad of standard coordinates about (ra0, dec0)."""
    xi, eta = np.asarray(xi, dtype=float), np.asarray(eta, dtype=float)
    cd0, sd0 = math.cos(dec0), math.sin(dec0)
    den = cd0 - eta * sd0
    ra = ra0 + np.arctan2(xi, den)
    dec = np.arctan2(sd0 + eta * cd0, np.hypot(xi, den))
    return ra % (2 * math.pi), dec
