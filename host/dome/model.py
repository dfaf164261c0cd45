"""The dome as every face sees it: a few-speed dome motor slaved to the telescope (docs/dome.md),
protocol-neutral (Alpaca's IDomeV3 in host/ascom_bridge/dome.py, INDI's dome in host/indi/dome.py).

Owns the dome driver (injected; by default the simulated dome, sim/dome.py, as no dome controller
board exists yet: a motor that is off or on at one speed, a shutter with ASCOM's five states), a
control thread on the bridge's clock (the simulation's when it runs faster than real time) that
advances the driver and, while slaved, plans the motor every period with host/dome/slaving.py from
where the telescope points and will point, and every command's rules, the same for every face.
"""

from __future__ import annotations

import datetime as dt
import logging
import math
import threading

from host.dome.geometry import DomeGeometry
from host.dome.slaving import DomeSlaver, _near
from host.mount import errors as E

SHUTTER_OPEN, SHUTTER_CLOSED, SHUTTER_OPENING, SHUTTER_CLOSING, SHUTTER_ERROR = range(5)   # ASCOM ShutterState
log = logging.getLogger("skyaxis.dome")


class DomeModel:
    def __init__(self, mount, driver, geometry: DomeGeometry | None = None,
                 home_deg: float = 0.0, park_deg: float = 180.0, tick_s: float = 0.2, thread: bool = True,
                 name: str = "skyaxis dome", short_name: str = ""):
        """driver: the dome's motor and shutter (the simulated one, sim/dome.py, handed in by the
        wiring; a real dome's driver has the same methods).  thread: connecting starts the control
        thread ticking every tick_s; False leaves tick() to the caller (a run in virtual time).
        name: the full name (Alpaca's device name); short_name: INDI's device name (name if not given)."""
        self.m = mount
        self.name, self.short_name = name, short_name or name      # Alpaca's device name, INDI's
        self.geometry = geometry or DomeGeometry(latitude_deg=mount.astro.site.latitude_deg,
                                                 dec_offset_m=0.0 if mount.altaz else 0.6)
        self.d = driver
        self.slaver = DomeSlaver(self.geometry, speed_deg_s=self.d.speed_deg_s, strategy="levels")
        self.lock = threading.RLock()
        self.home_deg = home_deg % 360
        self.park_deg = park_deg % 360
        self.sync_offset_deg = 0.0            # SyncToAzimuth: reported = driver + offset
        self.slaved = False
        self.connected = False
        self.parking = False
        self.at_park = False
        self.homing = False
        self.tick_s = tick_s
        self.thread = thread
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last: dt.datetime | None = None
        self._next_plan: dt.datetime | None = None
        self.side = None

    # ---- the control thread ----

    def connect(self) -> None:
        with self.lock:
            if self.connected:
                return
            self.connected = True
            self._last = self.m.clock.now()
            self._stop.clear()
            if self.thread:
                self._thread = threading.Thread(target=self._loop, name="dome", daemon=True)
                self._thread.start()

    def disconnect(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        with self.lock:
            self.connected = False
            self.slaved = False
            self.d.run(0, 0)

    def _loop(self) -> None:
        while not self._stop.wait(self.tick_s / max(1.0, self.m.clock.speed)):
            try:
                self.tick()
            except Exception as e:                    # never die silently: logged, the next tick goes on
                log.warning("dome tick failed: %s: %s", type(e).__name__, e)

    def tick(self) -> None:
        with self.lock:
            now = self.m.clock.now()
            dt_s = (now - self._last).total_seconds() if self._last else 0.0
            self._last = now
            if dt_s > 0:
                self.d.step(min(dt_s, 5.0))
            if (self.parking or self.homing) and not self.d.slewing:
                self.at_park = self.parking and abs(self.err_deg(self.park_deg)) < 0.5
                self.parking = self.homing = False
            if self.slaved and self.m.connected and (self._next_plan is None or now >= self._next_plan):
                self._next_plan = now + dt.timedelta(seconds=self.slaver.period_s)
                self._plan(now)

    def _pointing_fn(self, now: dt.datetime):
        """Where the telescope points at a time t (s from now): its present apparent place, tracked."""
        pt = self.m.state().pointing          # the mount's published state (no read of its own)
        astro = self.m.astro

        def f(t: float):
            _, _, ha, dec = astro.apparent_to_observed(pt.ra_app, pt.dec_app, now + dt.timedelta(seconds=t))
            return ha, dec, pt.side if pt.side in (0, 1) else 0
        return f, pt.side

    def _plan(self, now: dt.datetime) -> None:
        f, side = self._pointing_fn(now)
        if side != self.side:                 # a flip (or the first plan): a new track to follow
            self.side = side
            self.slaver.set_track(f, 0.0, 3600.0)
        self.slaver.step(f, 0.0, self.d)

    # ---- helpers ----

    def azimuth_deg(self) -> float:
        return (self.d.az_unwrapped_deg + self.sync_offset_deg) % 360

    def err_deg(self, target_deg: float) -> float:
        a = self.azimuth_deg()
        return _near(target_deg, a) - a

    def slew_to(self, az_deg: float) -> None:
        if not (0 <= az_deg < 360 and math.isfinite(az_deg)):
            raise E.InvalidValue(f"azimuth {az_deg} out of range 0 <= Azimuth < 360 deg")
        if self.slaved:
            raise E.InvalidOperation("the dome is slaved to the telescope: set Slaved = false first")
        e = self.err_deg(az_deg)
        self.at_park = False
        self.d.run(1 if e > 0 else -1, abs(e) / self.d.speed_deg_s)

    def required(self) -> dict:
        """Where the slit must be for the telescope now, and how far off the dome is."""
        f, side = self._pointing_fn(self.m.clock.now())
        az, alt, tol = self.geometry.slit(*f(0.0))
        return {"slit_azimuth_deg": az, "hit_altitude_deg": alt, "clearance_deg": tol,
                "dome_azimuth_deg": self.azimuth_deg(), "error_deg": _near(az, self.azimuth_deg()) - self.azimuth_deg(),
                "start_stops": self.d.start_stops, "catchups": self.slaver.catchups,
                "limit_deg": self.slaver.limit_deg}

    # ---- the commands (every face's) ----

    def at_home(self) -> bool:
        return not self.d.slewing and abs(self.err_deg(self.home_deg)) < 0.5

    def set_slaved(self, on: bool) -> None:
        if on and not self.m.connected:
            raise E.InvalidOperation("Slaved needs the telescope connected (its pointing drives the dome)")
        self.slaved = on
        self.side = None
        self.at_park = False
        if not on:
            self.d.run(0, 0)

    def abort(self) -> None:
        self.slaved = False
        self.parking = self.homing = False
        self.d.run(0, 0)

    def open_shutter(self) -> None:
        if self.d.shutter == SHUTTER_ERROR:
            raise E.DriverError("the shutter reported an error: inspect it, then close and open it again")
        self.d.open_shutter()

    def close_shutter(self) -> None:
        self.d.close_shutter()             # also the way out of an error: the driver tries again

    def find_home(self) -> None:
        self.slew_to(self.home_deg)
        self.homing = True

    def park(self) -> None:
        self.slaved = False
        self.slew_to(self.park_deg)
        self.parking = True

    def unpark(self) -> None:
        self.at_park = False

    def set_park(self) -> None:
        self.park_deg = self.azimuth_deg()

    def sync_to(self, az_deg: float) -> None:
        if not 0 <= az_deg < 360:
            raise E.InvalidValue(f"azimuth {az_deg} out of range 0 <= Azimuth < 360 deg")
        if self.d.slewing:
            raise E.InvalidOperation("SyncToAzimuth while the dome turns: abort or wait first")
        self.sync_offset_deg = (az_deg - self.d.az_unwrapped_deg) % 360

    def turn(self, direction: int) -> None:
        """Turn on (+1 clockwise seen from below: azimuth increases, -1 back) until abort()."""
        if self.slaved:
            raise E.InvalidOperation("the dome is slaved to the telescope: set Slaved = false first")
        self.at_park = False
        self.d.run(direction, 3600.0)
