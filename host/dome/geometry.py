"""Where the dome's slit must be for the light path to clear it: German equatorial and alt-az.

Owns ``DomeGeometry``: dome radius, slit width, the mount's axis intersection offset
from the dome centre (north, east, up), the distance from the polar axis to the
optical axis along the Dec axis, the telescope's aperture.  For a pointing (observed
HA and Dec, pier side) the optical axis starts at O = pier offset + d * w, with w the
unit vector along the Dec axis toward the tube (w = -side * unit(p x u), p the polar
axis, u the pointing; on the normal side, pierEast, the tube is east of the polar
axis at the meridian) and meets the dome sphere at P = O + s u, |P| = R.  The slit
azimuth is P's azimuth; the aperture clears the slit while the dome's azimuth is
within asin(((slit - aperture) / 2) / (R cos alt_P)) of it.  Frame: x north, y east,
z up (metres); azimuth from north through east.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from host.pointing.geometry import PIER_EAST


@dataclass
class DomeGeometry:
    latitude_deg: float = 44.7277
    radius_m: float = 3.5
    slit_width_m: float = 1.8
    aperture_m: float = 0.5
    pier_north_m: float = 0.0
    pier_east_m: float = 0.0
    pier_up_m: float = 0.0
    dec_offset_m: float = 0.6          # polar axis to optical axis, along the Dec axis (0: alt-az or fork)

    def validate(self) -> None:
        if not 0.5 <= self.radius_m <= 50:
            raise ValueError(f"dome radius {self.radius_m} m out of range 0.5..50 m")
        if not 0 < self.aperture_m < self.slit_width_m < 2 * self.radius_m:
            raise ValueError(f"the aperture ({self.aperture_m} m) must be narrower than the slit "
                             f"({self.slit_width_m} m), and the slit narrower than the dome")
        off = math.sqrt(self.pier_north_m ** 2 + self.pier_east_m ** 2 + self.pier_up_m ** 2) + abs(self.dec_offset_m)
        if off >= 0.8 * self.radius_m:
            raise ValueError(f"the optical axis starts {off:.2f} m from the dome centre: more than 0.8 of its radius")

    def _vectors(self, ha: float, dec: float):
        phi = math.radians(self.latitude_deg)
        # pointing unit vector (x north, y east, z up) of hour angle ha, declination dec
        cd = math.cos(dec)
        u = (math.sin(dec) * math.cos(phi) - cd * math.cos(ha) * math.sin(phi),
             -cd * math.sin(ha),
             math.sin(dec) * math.sin(phi) + cd * math.cos(ha) * math.cos(phi))
        p = (math.cos(phi), 0.0, math.sin(phi))
        return u, p

    def optical_origin(self, ha: float, dec: float, side: int) -> tuple:
        u, p = self._vectors(ha, dec)
        w = (p[1] * u[2] - p[2] * u[1], p[2] * u[0] - p[0] * u[2], p[0] * u[1] - p[1] * u[0])
        n = math.sqrt(sum(c * c for c in w))
        if n < 1e-9:                        # pointing at the pole: the Dec axis is any horizontal
            w = (0.0, 1.0, 0.0)
            n = 1.0
        s = -1.0 if side == PIER_EAST else 1.0
        d = self.dec_offset_m * s / n
        return (self.pier_north_m + d * w[0], self.pier_east_m + d * w[1], self.pier_up_m + d * w[2]), u

    def slit(self, ha: float, dec: float, side: int) -> tuple[float, float, float]:
        """(slit azimuth deg, altitude of the hit point deg, azimuth half-tolerance deg)."""
        o, u = self.optical_origin(ha, dec, side)
        ou = sum(a * b for a, b in zip(o, u))
        oo = sum(a * a for a in o)
        s = -ou + math.sqrt(ou * ou - oo + self.radius_m ** 2)
        P = tuple(a + s * b for a, b in zip(o, u))
        az = math.degrees(math.atan2(P[1], P[0])) % 360
        alt = math.degrees(math.asin(max(-1.0, min(1.0, P[2] / self.radius_m))))
        horiz = self.radius_m * math.cos(math.radians(alt))
        half = (self.slit_width_m - self.aperture_m) / 2
        tol = 90.0 if horiz <= half else math.degrees(math.asin(half / horiz))
        return az, alt, tol
