"""The PEC model one axis plays: terms, their firmware form, refinement, save and load.

Owns ``PecModel``: the learned components of one axis (period in pulses of the
motor coordinate, a cos + b sin in pulses), the profile's pulses per axis turn
and tracking rate (for seconds and arcsec in reports), conversion to the
firmware's integer terms (amplitude unit 2**-shift pulses, the finest unit that
keeps every amplitude within s16; at most 12 terms, the largest kept),
``refined()`` (a model learned while the old one played is a residual: the two
add term by term), and JSON save/load with the unit and the axis named.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from fractions import Fraction

from host.pec.learn import Component, Learned

MAX_TERMS = 12
FORMAT = "skyaxis-pec-1"


@dataclass
class PecModel:
    axis: str
    ppr: Fraction                       # pulses per axis turn (K_x)
    track_hz: float                     # the axis's tracking rate, pulses/s
    components: list = field(default_factory=list)
    info: dict = field(default_factory=dict)

    @property
    def arcsec_per_pulse(self) -> float:
        return 1296000.0 / float(self.ppr)

    @classmethod
    def from_learned(cls, axis: str, ppr: Fraction, track_hz: float, learned: Learned, **info) -> PecModel:
        return cls(axis, Fraction(ppr), float(track_hz), list(learned.components),
                   dict(info, samples=learned.samples, rejected=learned.rejected,
                        rms_in_arcsec=learned.rms_in_pulses * 1296000.0 / float(ppr),
                        rms_out_arcsec=learned.rms_out_pulses * 1296000.0 / float(ppr)))

    def correction_pulses(self, motor) -> float:
        """c(M) as the firmware plays it (floats; numpy arrays welcome)."""
        import numpy as np
        mm = np.asarray(motor, dtype=float)
        c = np.zeros_like(mm)
        for x in self.components:
            w = 2 * math.pi * mm / float(x.period_pulses)
            c = c + x.a_pulses * np.cos(w) + x.b_pulses * np.sin(w)
        return c

    def refined(self, residual: PecModel) -> PecModel:
        """This model plus one learned while it played (same periods add, new ones append)."""
        out = [Component(x.part, x.harmonic, x.period_pulses, x.a_pulses, x.b_pulses, x.sigma_pulses)
               for x in self.components]
        for r in residual.components:
            for x in out:
                if abs(float(x.period_pulses) / float(r.period_pulses) - 1) < 1e-6:
                    x.a_pulses += r.a_pulses
                    x.b_pulses += r.b_pulses
                    x.sigma_pulses = math.hypot(x.sigma_pulses, r.sigma_pulses)
                    break
            else:
                out.append(r)
        return PecModel(self.axis, self.ppr, self.track_hz, out, dict(self.info, refined=True))

    # ---- the firmware's form ----

    def firmware_terms(self) -> tuple[int, list]:
        """(shift, [(period Fraction, a, b)]): integers for CMD_PEC_TERM, largest terms first."""
        comps = sorted(self.components, key=lambda x: -x.amplitude_pulses)[:MAX_TERMS]
        peak = max((max(abs(x.a_pulses), abs(x.b_pulses)) for x in comps), default=0.0)
        shift = 12
        while shift > 0 and peak * (1 << shift) > 32767:
            shift -= 1
        if peak * (1 << shift) > 32767:
            raise ValueError(f"a PEC amplitude of {peak:.0f} pulses exceeds the firmware's 32767 pulses")
        terms = []
        for x in comps:
            per = Fraction(x.period_pulses)
            if per < 2 or per >= (1 << 29):
                raise ValueError(f"PEC period {float(per):.1f} pulses outside 2 .. 2**29 pulses")
            terms.append((per, int(round(x.a_pulses * (1 << shift))), int(round(x.b_pulses * (1 << shift)))))
        return shift, terms

    def load_into(self, board, axis_index: int, play: bool = True) -> int:
        """Send the model to a BoardClient: clear, the terms, the unit, play. Returns terms sent."""
        shift, terms = self.firmware_terms()
        board.pec_clear(axis_index)
        for slot, (per, a, b) in enumerate(terms):
            board.pec_term(axis_index, slot, per, a, b)
        if terms:
            board.pec_config(axis_index, shift, play)
        return len(terms)

    # ---- files ----

    def to_json(self) -> dict:
        return {"format": FORMAT, "axis": self.axis, "ppr": str(self.ppr), "track_hz": self.track_hz,
                "info": self.info,
                "components": [{"part": x.part, "harmonic": x.harmonic, "period_pulses": str(x.period_pulses),
                                "period_s": float(x.period_pulses) / self.track_hz if self.track_hz else None,
                                "a_pulses": x.a_pulses, "b_pulses": x.b_pulses, "sigma_pulses": x.sigma_pulses,
                                "amplitude_arcsec": x.amplitude_pulses * self.arcsec_per_pulse}
                               for x in self.components]}

    @classmethod
    def from_json(cls, d: dict) -> PecModel:
        if d.get("format") != FORMAT:
            raise ValueError(f"not a skyaxis PEC model (format {d.get('format')!r}, expected {FORMAT!r})")
        try:
            comps = [Component(c["part"], int(c["harmonic"]), Fraction(c["period_pulses"]),
                               float(c["a_pulses"]), float(c["b_pulses"]), float(c.get("sigma_pulses", 0.0)))
                     for c in d["components"]]
            return cls(d["axis"], Fraction(d["ppr"]), float(d["track_hz"]), comps, dict(d.get("info", {})))
        except (KeyError, ValueError, TypeError, ZeroDivisionError) as e:
            raise ValueError(f"PEC model damaged: {e}") from None

    def save(self, path: str) -> None:
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            json.dump(self.to_json(), f, indent=1)
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: str) -> PecModel:
        try:
            with open(path) as f:
                d = json.load(f)
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}: not JSON ({e})") from None
        return cls.from_json(d)

    def check_board(self, ppr: Fraction, axis: str | None = None) -> None:
        """Refuse a model learned on another drive train (its periods would be wrong)."""
        if Fraction(ppr) != self.ppr:
            raise ValueError(f"PEC model for {float(self.ppr):.0f} pulses per axis turn; this axis has "
                             f"{float(ppr):.0f}: learn it again on this mount")
        if axis is not None and axis != self.axis:
            raise ValueError(f"PEC model is for the {self.axis} axis, not {axis}")
