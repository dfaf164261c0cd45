"""The rotating parts of an axis's drive train and their periods, from the mount profile.

Owns ``Part`` (a name and the exact number of turns it makes per axis turn) and
``chain_parts()``: the worm (its shaft is the gearbox output, so the coupling that
seed 000 §5.1 blames turns with it) and the motor (gearbox_ratio x worm_ratio turns),
plus any part the user declares (a gearbox stage, a belt pulley) as
name:turns_per_axis_turn.  A part's period in pulses of the motor coordinate is
pulses_per_axis_turn / turns: exact, so the firmware can index it by the count.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from host.units import SIDEREAL_DAY_S


@dataclass(frozen=True)
class Part:
    name: str
    turns_per_axis_turn: Fraction

    def period_pulses(self, ppr: Fraction, harmonic: int = 1) -> Fraction:
        return Fraction(ppr) / (self.turns_per_axis_turn * harmonic)

    def period_sidereal_s(self, harmonic: int = 1) -> float:
        return SIDEREAL_DAY_S / float(self.turns_per_axis_turn * harmonic)


def parse_extra(spec: str) -> list[Part]:
    """'stage:1690,pulley:5.5' -> parts (turns per axis turn, a positive number or fraction a/b)."""
    out = []
    for item in filter(None, (s.strip() for s in (spec or "").split(","))):
        name, _, turns = item.partition(":")
        try:
            t = Fraction(turns.strip())
        except (ValueError, ZeroDivisionError):
            raise ValueError(f"part {item!r} is not name:turns_per_axis_turn (e.g. stage:1690)") from None
        if not name.strip() or t <= 0:
            raise ValueError(f"part {item!r}: a name and a positive number of turns per axis turn are needed")
        out.append(Part(name.strip(), t))
    return out


def chain_parts(profile: dict, extra: str = "") -> list[Part]:
    w = Fraction(profile["worm_ratio"])
    g = Fraction(profile["gearbox_ratio"])
    parts = [Part("worm", w), Part("motor", w * g)] + parse_extra(extra)
    names = [p.name for p in parts]
    if len(set(names)) != len(names):
        raise ValueError(f"part names must be unique: {', '.join(names)}")
    return parts
