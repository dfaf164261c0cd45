"""The plate-solver interface: a frame in, the sky at its centre (or "not solved: why") out.

Owns ``Hint`` (what the caller knows: scale range, approximate centre and search radius),
``Solution`` (the centre of the frame -- the pixel at the optical axis, (W-1)/2, (H-1)/2 in
our 0-based pixels -- in ICRS and as a topocentric apparent place, the position angle of
the frame's +y axis, the pixel scale, the parity, the matched stars and the uncertainty) and
``NotSolved`` (an exception whose message says why, in the user's terms).  Solvers
(astrometry_net.py; ASTAP or a remote astrometry.net later) implement ``solve(path, hint,
width, height, when) -> Solution``.

ICRS -> apparent: ERFA atci13 (precession-nutation, aberration, light deflection) and
the equation of the origins, as the bridge's apparent place; diurnal aberration (up to
0.3") is not applied: the simulated frames do not contain it either.
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass, field


class NotSolved(Exception):
    """The frame was not solved; str() says why."""


@dataclass
class Hint:
    scale_low_arcsec: float
    scale_high_arcsec: float
    ra_deg: float | None = None          # approximate centre, ICRS or apparent (a few arcmin apart)
    dec_deg: float | None = None
    radius_deg: float = 10.0
    timeout_s: float = 30.0
    saturation_adu: float = 0.9 * 65535      # stars this bright are flat-topped: not used to refine


@dataclass
class Solution:
    ra_icrs_deg: float
    dec_icrs_deg: float
    ra_app_deg: float
    dec_app_deg: float
    pa_deg: float                     # position angle of the frame's +y (rows counting down: "up"), E of N
    scale_arcsec: float
    parity: str                       # "pos" or "neg" as astrometry.net reports it for the FITS frame
    stars: int                        # matched stars
    sigma_arcsec: float               # uncertainty of the centre (per coordinate)
    residual_arcsec: float            # RMS of the matched stars' residuals
    solve_s: float
    when: str | None = None
    pa_sigma_deg: float = float("nan")  # uncertainty of pa_deg (from the refinement's residuals)
    extra: dict = field(default_factory=dict)


def icrs_to_apparent(ra_deg: float, dec_deg: float, when: dt.datetime) -> tuple[float, float]:
    import numpy as np

    from host.astro.astrometry import apparent_of_icrs
    r, d = apparent_of_icrs(np.array([math.radians(ra_deg)]), np.array([math.radians(dec_deg)]), when)
    return math.degrees(float(r[0])) % 360, math.degrees(float(d[0]))


def apparent_to_icrs(ra_deg: float, dec_deg: float, when: dt.datetime) -> tuple[float, float]:
    from host.astro.astrometry import icrs_of_apparent
    r, d = icrs_of_apparent(math.radians(ra_deg), math.radians(dec_deg), when)
    return math.degrees(r) % 360, math.degrees(d)
