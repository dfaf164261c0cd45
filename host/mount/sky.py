"""Sky <-> axes for the mount: where it points (``Pointing``) and where a place puts its axes.

Observed HA/Dec -> ideal axis angles (German equatorial with a pier side, or alt-az: the strategy
object of host/mount/axes.py) -> the pointing model's demand (host/mount/pointing_state.py), and
back; the board's machine coordinates of an axis angle (its zero constant and exact pulses per
revolution, seed 000 eq 11/12) and whether the board's limits accept them.
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass
from fractions import Fraction

from host.link.client import Status
from host.mount import errors as E
from host.pointing import geometry as G
from host.units import MAS_PER_RAD, REV_MAS

PIER_EAST, PIER_WEST, PIER_UNKNOWN = G.PIER_EAST, G.PIER_WEST, G.PIER_UNKNOWN


def board_mas(axis_rad: float) -> int:
    """An axis angle for the board: milliarcseconds in (-180, 180] deg (a flipped Dec axis at
    180 deg - Dec exceeds 180 deg for southern targets; the board takes it modulo a turn)."""
    return int(round(G.wrap_pi(axis_rad) * MAS_PER_RAD))


def axis_rad(axis_status, x: int | None = None) -> float:
    """An axis's angle (at machine coordinate x, default X now), radians."""
    return float(axis_status.angle_mas(x)) / MAS_PER_RAD


def x_of(axis_status, angle_mas: float) -> int:
    """The machine coordinate of an axis angle (mas) under the board's zero constant."""
    a = (Fraction(angle_mas) - axis_status.zero_mas) % REV_MAS
    return int(a * axis_status.ppr / REV_MAS)


def separation_deg(ra1: float, dec1: float, ra2: float, dec2: float) -> float:
    """Angle between two places (radians in), degrees: the haversine form, exact at small angles."""
    h = math.sin((dec2 - dec1) / 2) ** 2 + math.cos(dec1) * math.cos(dec2) * math.sin((ra2 - ra1) / 2) ** 2
    return math.degrees(2 * math.asin(min(1.0, math.sqrt(h))))


@dataclass(frozen=True)
class Pointing:
    """The mount's position at one status read."""
    when: dt.datetime
    ha_axis: float                  # rad, RA axis angle expressed as an hour angle
    dec_axis: float                 # rad, Dec axis angle
    side: int
    ha: float                       # observed HA, rad
    dec: float                      # observed Dec, rad
    ra_app: float                   # apparent RA, rad
    dec_app: float
    az: float
    alt: float


class Sky:
    def __init__(self, m):
        self.m = m
        self.site_version = 0            # bumped by a site change: cached pointings are stale
        self.cache = None

    def ideal_axes(self, ha: float, dec: float, side: int = PIER_EAST) -> tuple[float, float]:
        """Observed HA/Dec -> ideal axis angles: German (pier side) or alt-az (the azimuth nearest
        the middle of the axis's travel: seed 002 P2-3 step 6 against a reference azimuth)."""
        return self.m.axes.ideal_axes(self.m, ha, dec, side)

    def demand_axes(self, ha: float, dec: float, side: int) -> tuple[float, float]:
        """Observed HA/Dec -> the axis angles to drive to: ideal geometry, then the pointing model."""
        return self.m.pstate.model.demand(*self.ideal_axes(ha, dec, side))

    def sky_of_axes(self, a1: float, a2: float) -> tuple[float, float, int]:
        """Axis angles -> observed HA, Dec and pier side (alt-az: PIER_UNKNOWN), through the model."""
        i1, i2 = self.m.pstate.model.ideal_from_axis(a1, a2)
        return self.m.axes.sky_of_ideal(self.m, i1, i2)

    def pointing(self, s: Status, when: dt.datetime) -> Pointing:
        """Where the mount points, at the instant of the status read (its counters' time); the same
        status asked again costs nothing (the key changes with the status, the instant, the model
        and the site)."""
        ps = self.m.pstate
        key = (id(s), when, id(ps.model.fit_result), len(ps.points), self.site_version)
        hit = self.cache
        if hit is not None and hit[0] == key and hit[1] is s:
            return hit[2]
        ha_axis, dec_axis = axis_rad(s.ra), axis_rad(s.dec)
        ha, dec, side = self.sky_of_axes(ha_axis, dec_axis)
        astro = self.m.astro
        ra_app, dec_app = astro.observed_hd_to_apparent(ha, dec, when)
        az, alt = astro.observed_hd_to_altaz(ha, dec)
        pt = Pointing(when, ha_axis, dec_axis, side, ha, dec, ra_app, dec_app, az, alt)
        self.cache = (key, s, pt)
        return pt

    def within(self, s: Status, ha_axis: float, dec_axis: float) -> bool:
        """Would the board accept these axis angles?  (Its limits, from its own configuration.)"""
        cfg = self.m.cfg
        return all(c.x_min <= x_of(st, ang * MAS_PER_RAD) <= c.x_max
                   for st, c, ang in ((s.ra, cfg[0], ha_axis), (s.dec, cfg[1], dec_axis)))

    def destination_side(self, s: Status, ha: float, dec: float) -> int:
        return self.m.axes.destination_side(self.m, s, ha, dec)

    @staticmethod
    def side_of(dec_axis: float) -> int:
        return G.side_of(dec_axis)

    def set_site(self, **kw) -> None:
        """Change the site (kept in the bridge's state); a new longitude re-sets the board's clock
        (its local sidereal time)."""
        m = self.m
        site = m.astro.site
        old = {k: getattr(site, k) for k in kw}
        for k, v in kw.items():
            setattr(site, k, v)
        try:
            site.validate()
        except ValueError as e:
            for k, v in old.items():
                setattr(site, k, v)
            raise E.InvalidValue(str(e)) from None
        m.bridge_state.site.update(kw)
        m.bridge_state.save(m.state_path)
        self.site_version += 1
        if m.connected and "longitude_deg" in kw:
            m.board_clock.sync()

    def set_refraction(self, on: bool) -> None:
        self.m.astro.refraction = bool(on)
        self.site_version += 1
