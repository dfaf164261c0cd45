"""Simulated axis sensors: the coarse absolute encoder and the limit switches."""

from __future__ import annotations

import random

from sim.servo import ARCSEC_PER_REV


class AbsoluteEncoder:
    """N-bit absolute encoder on the axis (seed 000: 12 bit, 5.27' a count).

    Edge noise: each reading sees the axis displaced by a Gaussian of
    ``edge_noise_counts`` (in counts), so codes flicker near a boundary.
    ``zero_arcsec``: axis angle (past the reference point) where code 0 begins.
    """

    def __init__(self, bits: int = 12, zero_arcsec: float = 0.0,
                 edge_noise_counts: float = 0.25, seed: int = 1):
        self.codes = 1 << bits
        self.zero_arcsec = zero_arcsec
        self.noise = edge_noise_counts
        self.rng = random.Random(seed)
        self.failed = False

    def read(self, axis_arcsec: float) -> int:
        if self.failed:
            return 0
        c = (axis_arcsec - self.zero_arcsec) / ARCSEC_PER_REV * self.codes
        if self.noise:
            c += self.rng.gauss(0.0, self.noise)
        return int(c // 1) % self.codes


class LimitSwitches:
    """Two switches at fixed axis angles; ``forced`` injects a trip (or a stuck switch)."""

    def __init__(self, neg_arcsec: float, pos_arcsec: float):
        self.neg_arcsec = neg_arcsec
        self.pos_arcsec = pos_arcsec
        self.forced_pos = False
        self.forced_neg = False

    def pos(self, axis_arcsec: float) -> bool:
        return self.forced_pos or axis_arcsec >= self.pos_arcsec

    def neg(self, axis_arcsec: float) -> bool:
        return self.forced_neg or axis_arcsec <= self.neg_arcsec
