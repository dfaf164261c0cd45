"""Slaving the dome to the telescope: the slit azimuth for the coming minutes, planned as a
few-speed actuator (firmware/planner, seed 001) so that the motor starts as rarely as possible
while the aperture stays clear.

Owns ``DomeSlaver``: every control period it computes the slit azimuth the pointing needs now
and for ``horizon`` periods ahead (``pointing(t) -> (ha, dec, side)`` gives where the telescope
will point: a tracked target moves predictably), unwraps it next to the dome's azimuth, and
lets the planner choose: stay, run the whole period, or run and stop.  The limit is the
narrowest clearance of the slit (at the horizon) less a margin, so the light path clears at
every altitude.  After a goto or a meridian flip the slit is far off: the dome turns at full
speed straight to it (a catch-up, counted apart) and the planner takes over once within the
limit.  Units for the planner: 0.01 deg.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from planner.levels import LevelPlanner
from planner.optimal import OptimalPlanner

import host  # noqa: F401  (firmware/ on sys.path)

Q_PER_DEG = 100


def _near(az: float, ref: float) -> float:
    return ref + ((az - ref + 180.0) % 360.0) - 180.0


@dataclass
class DomeSlaver:
    geometry: object
    speed_deg_s: float = 2.0
    period_s: float = 5.0
    horizon: int = 8
    grid_deg: float = 1.0
    margin_deg: float = 1.0
    strategy: str = "optimal"            # or "levels" (the paper's rule, with overshoot)
    catchups: int = 0
    violations: int = field(default=0)

    def __post_init__(self):
        g = self.geometry
        g.validate()
        half = (g.slit_width_m - g.aperture_m) / 2
        self.clearance_deg = math.degrees(math.asin(half / g.radius_m))      # at the horizon: the narrowest
        if self.strategy not in ("optimal", "levels"):
            raise ValueError(f"strategy {self.strategy!r}: 'optimal' or 'levels'")
        self._build(self.clearance_deg - self.margin_deg)
        self.catching_up = True

    def set_track(self, pointing: Callable, t_from_s: float, t_to_s: float) -> float:
        """A new target (a goto, a flip): the limit becomes the narrowest clearance along its track
        from t_from to t_to (the slit is wider in azimuth higher up), less the margin; the dome
        catches up first.  Returns the limit, deg."""
        tol = 90.0
        t = t_from_s
        while True:
            _, alt, tl = self.geometry.slit(*pointing(t))
            if alt > 0:
                tol = min(tol, tl)
            if t >= t_to_s:
                break
            t = min(t_to_s, t + 300.0)
        self._build(min(tol, 60.0) - self.margin_deg)
        self.catching_up = True
        return self.limit_deg

    def _build(self, limit_deg: float) -> None:
        if limit_deg < 2 * self.grid_deg:
            raise ValueError(f"the slit leaves only {limit_deg + self.margin_deg:.1f} deg of clearance: less "
                             f"than the margin {self.margin_deg} deg plus two grid steps")
        self.limit_deg = limit_deg
        period_ms = int(round(self.period_s * 1000))
        level = int(round(self.speed_deg_s * Q_PER_DEG))
        limit = int(round(limit_deg * Q_PER_DEG))
        if self.strategy == "optimal":
            self.planner = OptimalPlanner((level,), limit, period_ms, int(round(self.grid_deg * Q_PER_DEG)),
                                          self.horizon)
        else:
            self.planner = LevelPlanner((level,), limit, period_ms, overshoot=True)

    def needed_deg(self, pointing: Callable, t_s: float, ref_deg: float) -> float:
        az, _, _ = self.geometry.slit(*pointing(t_s))
        return _near(az, ref_deg)

    def step(self, pointing: Callable, t_s: float, dome) -> None:
        """Decide this period's motor command and give it to the dome (sim or real driver)."""
        here = dome.az_unwrapped_deg
        now = self.needed_deg(pointing, t_s, here)
        err = now - here
        if self.catching_up or abs(err) > self.limit_deg:
            if not self.catching_up:
                self.catchups += 1
                self.catching_up = True
            if abs(err) <= self.limit_deg / 2:
                self.catching_up = False
                self.planner.reset(int(round(here * Q_PER_DEG)))
            else:
                dome.run(1 if err > 0 else -1, min(self.period_s, abs(err) / self.speed_deg_s))
                return
        T = self.period_s
        refs = []
        prev = now
        for h in range(self.horizon + 2):
            prev = self.needed_deg(pointing, t_s + h * T, prev)
            refs.append(int(round(prev * Q_PER_DEG)))
        pl = self.planner
        pl.p_q = int(round(here * Q_PER_DEG))
        if self.strategy == "optimal":
            pl.step(refs[:self.horizon + 1])
        else:
            pl.step(refs[0], refs[1], (refs[1] + refs[2]) // 2)
        self.violations = getattr(pl, "violations", 0)
        if pl.level:
            dome.run(pl.dir, pl.run_ms / 1000.0)
        else:
            dome.run(0, 0)
