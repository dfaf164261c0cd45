"""Physical constants and unit conversions of the host, one definition each.

Angles: the board counts milliarcseconds (mas) of axis angle; 24 h of hour angle is a turn.
Rates: arcsec of sky per SI second.
"""

import math

from regmap import REV_MAS  # one turn, mas: the board's unit (firmware/regmap.py)

MAS_PER_RAD = REV_MAS / (2 * math.pi)
MAS_PER_DEG = 3_600_000
AS_PER_RAD = 180 * 3600 / math.pi            # 206264.806...
ARCSEC = math.pi / (180 * 3600)              # one arcsecond, rad
SIDEREAL_DAY_S = 86164.0905                  # one turn of the sky in hour angle (GMST), SI s
SIDEREAL_RAD_S = 2 * math.pi / SIDEREAL_DAY_S
SIDEREAL_DEG_S = 360.0 / SIDEREAL_DAY_S
# 360 deg per sidereal day in arcsec per SI second: 1296000 / 86164.0905
SIDEREAL_ARCSEC_S = 15.041067178669
SIDEREAL_PER_SOLAR = 1.00273790935           # sidereal seconds per SI second
# ASCOM DriveRates: sidereal, lunar, solar, King (arcsec per SI second)
DRIVE_RATES = {0: SIDEREAL_ARCSEC_S, 1: 14.685, 2: 15.0, 3: 15.0369}
DRIVE_NAMES = {0: "sidereal", 1: "lunar", 2: "solar", 3: "King"}


def pixel_scale_arcsec(pixel_um: float, focal_mm: float, binning: int = 1) -> float:
    """The sky on one (binned) pixel, arcsec: its size over the focal length, in radians."""
    return pixel_um * binning * 1e-3 / focal_mm * AS_PER_RAD
