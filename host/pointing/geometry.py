"""Ideal mount geometry: observed sky place <-> axis angles, for German equatorial and alt-az mounts.

German equatorial on the MTM-500's 360-degree RA axis:
  normal   (ASCOM pierEast, looking west): axis HA = HA,       Dec axis = Dec
  flipped  (ASCOM pierWest, looking east): axis HA = HA + 12h, Dec axis = 180 deg - Dec
Alt-azimuth: axis 1 = azimuth from north through east, axis 2 = altitude; the
azimuth axis may turn more than once round (cable wrap), so the azimuth to drive
to is chosen against a reference azimuth (seed 002 P2-3 step 6, ``near_azimuth``).
Angles in radians.
"""

from __future__ import annotations

import math

PIER_EAST, PIER_WEST, PIER_UNKNOWN = 0, 1, -1
TAU = 2 * math.pi
AS2R = math.pi / (180 * 3600)


def wrap_pi(a: float) -> float:
    return (a + math.pi) % TAU - math.pi


def side_of(dec_axis: float) -> int:
    return PIER_WEST if abs(wrap_pi(dec_axis)) > math.pi / 2 else PIER_EAST


def axes_for(ha: float, dec: float, side: int) -> tuple[float, float]:
    if side == PIER_WEST:
        return wrap_pi(ha + math.pi), math.pi - dec
    return wrap_pi(ha), dec


def sky_from_axes(ha_axis: float, dec_axis: float) -> tuple[float, float, int]:
    side = side_of(dec_axis)
    if side == PIER_WEST:
        return wrap_pi(ha_axis - math.pi), math.pi - wrap_pi(dec_axis), side
    return wrap_pi(ha_axis), wrap_pi(dec_axis), side


def near_azimuth(az: float, reference: float) -> float:
    """The azimuth axis angle equal to az (mod 360 deg) nearest to the reference angle.

    Seed 002 P2-3 step 6: in the northern zone two axis positions reach the same
    azimuth; the one nearest the comparison azimuth wins (cable wrap).
    """
    return reference + wrap_pi(az - reference)
