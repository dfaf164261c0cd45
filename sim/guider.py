"""A guider of the PHD2 kind: turns measured star offsets into PulseGuide commands.

RA: PHD2's Hysteresis algorithm, correction = aggression * ((1 - hysteresis) *
offset + hysteresis * previous correction); Dec: PHD2's ResistSwitch idea, a
proportional correction that needs two frames agreeing in sign before it
reverses direction.  A correction smaller than the minimum move is not sent.
Corrections become pulse durations at the mount's guide rate.  PHD2 itself
is not available here; this reproduces its default algorithms closely enough
to test the mount with realistic guiding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class Guider:
    guide_rate_arcsec_s: float = 7.52       # 0.5x sidereal
    ra_aggression: float = 0.7
    ra_hysteresis: float = 0.1
    dec_aggression: float = 0.8
    min_move_arcsec: float = 0.15
    max_pulse_ms: int = 2000
    _ra_last: float = 0.0
    _dec_sign: int = 0
    _dec_pending: int = 0

    def corrections(self, ra_off: float, dec_off: float) -> list[tuple[int, int]]:
        """[(direction, ms)]: 0 N, 1 S, 2 E, 3 W (ASCOM GuideDirections)."""
        out = []
        ra = self.ra_aggression * ((1 - self.ra_hysteresis) * ra_off + self.ra_hysteresis * self._ra_last)
        self._ra_last = ra
        if abs(ra) >= self.min_move_arcsec:
            ms = min(self.max_pulse_ms, int(round(abs(ra) / self.guide_rate_arcsec_s * 1000)))
            out.append((2 if ra > 0 else 3, ms))      # mount west of the star: move east
        sign = 1 if dec_off > 0 else -1
        if abs(dec_off) >= self.min_move_arcsec:
            if self._dec_sign in (0, sign) or self._dec_pending == sign:
                self._dec_sign = sign
                self._dec_pending = 0
                d = self.dec_aggression * abs(dec_off)
                ms = min(self.max_pulse_ms, int(round(d / self.guide_rate_arcsec_s * 1000)))
                out.append((1 if sign > 0 else 0, ms))   # mount north of the star: move south
            else:
                self._dec_pending = sign                 # resist one switch of direction
        return out


@dataclass
class PredictiveGuider(Guider):
    """Hysteresis guiding plus a periodic-error prediction, like PHD2's Predictive PEC.

    The unguided RA path is reconstructed as the measured offset plus every
    correction sent so far; a sinusoid at the known period (the user enters
    the worm/gear period in PHD2 too) plus a linear drift is fitted to the last
    three periods by least squares (numpy), and the path's predicted change
    over the next frame is sent together with the feedback correction.
    """

    period_s: float = 55.0
    frame_s: float = 2.0
    feedback: float = 0.5

    def __post_init__(self):
        self._hist: list[tuple[float, float]] = []
        self._applied = 0.0
        self._t = 0.0

    def _predicted_change(self) -> float:
        import numpy as np
        h = [p for p in self._hist if p[0] >= self._t - 3 * self.period_s]
        if len(h) < 10 or self._t < 1.5 * self.period_s:
            return 0.0
        t = np.array([p[0] for p in h])
        y = np.array([p[1] for p in h])
        w = 2 * np.pi / self.period_s
        A = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t), t])
        c, *_ = np.linalg.lstsq(A, y, rcond=None)

        def f(x):
            return c[0] * np.sin(w * x) + c[1] * np.cos(w * x) + c[3] * x

        # the frame just measured is centred half a frame back; its pulse acts for the next one
        return float(f(self._t + self.frame_s) - f(self._t))

    def corrections(self, ra_off: float, dec_off: float) -> list[tuple[int, int]]:
        self._t += self.frame_s
        self._hist.append((self._t - self.frame_s / 2, ra_off + self._applied))
        ra = self.feedback * ra_off + self._predicted_change()
        out = []
        if abs(ra) >= self.min_move_arcsec:
            ms = min(self.max_pulse_ms, int(round(abs(ra) / self.guide_rate_arcsec_s * 1000)))
            out.append((2 if ra > 0 else 3, ms))
            self._applied += math.copysign(ms / 1000 * self.guide_rate_arcsec_s, ra)
        dec_only = Guider.corrections(self, 0.0, dec_off)
        return out + [c for c in dec_only if c[0] in (0, 1)]
