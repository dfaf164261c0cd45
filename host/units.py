"""Physical constants and unit conversions of the host, one definition each.

Angles: the board counts milliarcseconds (mas) of axis angle; 24 h of hour angle is a turn.
Rates: arcsec of sky per SI second.
"""

import math

REV_MAS = 1_296_000_000                      # one turn, mas
MAS_PER_RAD = REV_MAS / (2 * math.pi)
AS_PER_RAD = 180 * 3600 / math.pi            # 206264.806...
# 360 deg per sidereal day in arcsec per SI second: 1296000 / 86164.0905
SIDEREAL_ARCSEC_S = 15.041067178669
SIDEREAL_PER_SOLAR = 1.00273790935           # sidereal seconds per SI second
# ASCOM DriveRates: sidereal, lunar, solar, King (arcsec per SI second)
DRIVE_RATES = {0: SIDEREAL_ARCSEC_S, 1: 14.685, 2: 15.0, 3: 15.0369}
DRIVE_NAMES = {0: "sidereal", 1: "lunar", 2: "solar", 3: "King"}
