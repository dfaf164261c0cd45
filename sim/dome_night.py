"""A simulated night of dome slaving: four targets tracked two hours each (one crossing the
meridian, so the mount flips), the slit azimuth from the mount geometry, the dome motor driven
per period by the planner, the aperture checked every second.

``run_night()`` returns the dome's start/stops, the catch-ups (after a goto or a flip, where
the dome turns straight to the new slit position while the mount slews), and the seconds in
which the light path was obstructed while observing (the aim: none).
"""

from __future__ import annotations

import math

from host.dome.geometry import DomeGeometry
from host.dome.slaving import DomeSlaver, _near
from host.pointing.geometry import PIER_EAST, PIER_WEST
from host.units import SIDEREAL_RAD_S
from sim.dome import SimDome

# (hour angle at the start of its two hours, deg; declination, deg)
TARGETS = ((-22.5, 20.0), (-7.5, 60.0), (-30.0, -10.0), (-15.0, 44.0))
BLOCK_S = 7200.0


def _pointing(k: int):
    ha0, dec = math.radians(TARGETS[k][0]), math.radians(TARGETS[k][1])

    def f(t: float):
        ha = ha0 + SIDEREAL_RAD_S * (t - k * BLOCK_S)
        return ha, dec, (PIER_WEST if ha < 0 else PIER_EAST)    # flips at the meridian
    return f


def run_night(strategy: str = "levels", track_limit: bool = True, geometry: DomeGeometry = None,
              speed_deg_s: float = 2.0) -> dict:
    g = geometry or DomeGeometry()
    sl = DomeSlaver(g, speed_deg_s=speed_deg_s, strategy=strategy)
    dome = SimDome(speed_deg_s=speed_deg_s, az_unwrapped_deg=0.0)
    T = sl.period_s
    obstructed = observed = 0
    limits = []
    for k in range(len(TARGETS)):
        f = _pointing(k)
        end = (k + 1) * BLOCK_S

        def retarget(t, f=f, end=end):          # this block's path and end
            if not track_limit:
                sl.catching_up = True
                return
            ha = f(t)[0]
            to = min(end, t - ha / SIDEREAL_RAD_S) if ha < 0 else end      # until the flip, or the end
            limits.append(sl.set_track(f, t, to))

        t = k * BLOCK_S
        retarget(t)
        side = f(t)[2]
        while t < end:
            sl.step(f, t, dome)
            for j in range(int(T)):
                dome.step(1.0)
                tt = t + j + 1
                p = f(tt)
                if p[2] != side:                   # the mount flips: a slew the dome is told of
                    side = p[2]
                    retarget(tt)
                az, alt, tol = g.slit(*p)
                if not sl.catching_up and alt > 0:
                    observed += 1
                    if abs(_near(az, dome.az_unwrapped_deg) - dome.az_unwrapped_deg) > tol:
                        obstructed += 1
            t += T
    return {"strategy": strategy, "track_limit": track_limit, "start_stops": dome.start_stops,
            "catchups": sl.catchups, "observed_s": observed, "obstructed_s": obstructed,
            "planner_violations": sl.violations, "limits_deg": limits}
