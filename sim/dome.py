"""A simulated observatory dome: a rotation motor that is off or on (one speed each way) and a
shutter that opens and closes in a set time, with ASCOM's shutter states.

The motor is commanded per control period as the planner decides: a direction and a run
time (it stops by itself at the end of it), or stop.  ``start_stops`` counts every start
(motor wear).  Azimuth in degrees from north through east, unwrapped (the planner works on a
continuous azimuth; ``azimuth_deg`` is mod 360).
"""

from __future__ import annotations

from dataclasses import dataclass

SHUTTER_OPEN, SHUTTER_CLOSED, SHUTTER_OPENING, SHUTTER_CLOSING, SHUTTER_ERROR = 0, 1, 2, 3, 4


@dataclass
class SimDome:
    speed_deg_s: float = 2.0
    shutter_s: float = 20.0
    az_unwrapped_deg: float = 180.0
    shutter: int = SHUTTER_CLOSED
    direction: int = 0                 # +1 / -1 while the motor runs
    run_left_s: float = 0.0
    start_stops: int = 0
    shutter_left_s: float = 0.0
    shutter_jammed: bool = False       # a fault to simulate: the shutter never finishes

    @property
    def azimuth_deg(self) -> float:
        return self.az_unwrapped_deg % 360

    @property
    def slewing(self) -> bool:
        return self.direction != 0

    def run(self, direction: int, seconds: float) -> None:
        """Turn in direction (+1 east, -1 west) for seconds (then stop); 0 or direction 0: stop."""
        if direction not in (-1, 0, 1) or seconds < 0:
            raise ValueError(f"dome motor: direction -1/0/+1 and a time >= 0 s, got {direction}, {seconds}")
        if direction == 0 or seconds == 0:
            self.direction, self.run_left_s = 0, 0.0
            return
        if self.direction != direction:
            self.start_stops += 1
        self.direction, self.run_left_s = direction, seconds

    def open_shutter(self) -> None:
        if self.shutter in (SHUTTER_OPEN, SHUTTER_OPENING):
            return
        self.shutter, self.shutter_left_s = SHUTTER_OPENING, self.shutter_s

    def close_shutter(self) -> None:
        if self.shutter in (SHUTTER_CLOSED, SHUTTER_CLOSING):
            return
        self.shutter, self.shutter_left_s = SHUTTER_CLOSING, self.shutter_s

    def step(self, dt_s: float) -> None:
        if self.direction:
            t = min(dt_s, self.run_left_s)
            self.az_unwrapped_deg += self.direction * self.speed_deg_s * t
            self.run_left_s -= t
            if self.run_left_s <= 1e-9:
                self.direction, self.run_left_s = 0, 0.0
        if self.shutter in (SHUTTER_OPENING, SHUTTER_CLOSING):
            if self.shutter_jammed:
                self.shutter_left_s -= dt_s
                if self.shutter_left_s < -self.shutter_s:
                    self.shutter = SHUTTER_ERROR
                return
            self.shutter_left_s -= dt_s
            if self.shutter_left_s <= 0:
                self.shutter = SHUTTER_OPEN if self.shutter == SHUTTER_OPENING else SHUTTER_CLOSED
