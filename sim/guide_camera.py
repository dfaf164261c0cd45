"""Simulated guide camera: where the guide star sits relative to where it should, per exposure.

The star is fixed on the sky, so its offset on the guide chip is the mount's
*true* pointing error (what the firmware cannot see): the true axis angles
from the servo model (periodic error, backlash, servo lag) against the
target's ideal path (the sidereal rate exactly), plus an optional Dec drift
(polar misalignment) and Gaussian seeing noise per exposure.  The centroid is
the mean error over the exposure, as an integrating camera measures it.
Offsets are arcsec on the sky: RA multiplied by cos(Dec), positive = the mount
points west (RA axis) / north of the star.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from host.units import SIDEREAL_ARCSEC_S


@dataclass
class GuideCamera:
    board: object
    dec_deg: float
    side_sign: int = 1                   # +1 normal, -1 through the pole (Dec axis reversed)
    seeing_rms_arcsec: float = 0.3
    dec_drift_arcsec_s: float = 0.0
    seed: int = 8
    samples: list = field(default_factory=list)    # (t_s, ra_err, dec_err), every control tick

    def __post_init__(self):
        self.rng = random.Random(self.seed)
        b = self.board
        self.t0 = b.clock.t_us
        self.ra0 = b.true_angle_arcsec("ra")
        self.dec0 = b.true_angle_arcsec("dec")
        b.observers.append(self._sample)

    def _sample(self, b) -> None:
        t = (b.clock.t_us - self.t0) / 1e6
        ra_err = (b.true_angle_arcsec("ra") - self.ra0 - SIDEREAL_ARCSEC_S * t) * math.cos(math.radians(self.dec_deg))
        dec_err = self.side_sign * (b.true_angle_arcsec("dec") - self.dec0) + self.dec_drift_arcsec_s * t
        self.samples.append((t, ra_err, dec_err))

    def expose(self, t_start: float, t_end: float) -> tuple[float, float]:
        """Centroid offset over [t_start, t_end) (seconds since start), with seeing noise."""
        win = [s for s in self.samples if t_start <= s[0] < t_end]
        if not win:
            raise ValueError("no samples in the exposure window")
        ra = sum(s[1] for s in win) / len(win) + self.rng.gauss(0, self.seeing_rms_arcsec)
        dec = sum(s[2] for s in win) / len(win) + self.rng.gauss(0, self.seeing_rms_arcsec)
        return ra, dec
