"""ASCOM Alpaca Dome (IDomeV3) on a few-speed dome motor, slaved to the telescope (docs/dome.md).

Owns ``DomeModel`` -- the dome driver (injected; by default the simulated dome, sim/dome.py, as
no dome controller board exists yet: a motor that is off
or on at one speed, a shutter with ASCOM's five states), a control thread on the bridge's clock
(the simulation's when it runs faster than real time) that advances the driver and, while
slaved, plans the motor every period with host/dome/slaving.py from where the telescope points
and will point -- and ``DomeDevice``, the Alpaca members.  Capabilities are honest: azimuth,
park, home, shutter, slaving and azimuth sync yes; shutter altitude no (CanSetAltitude false:
Altitude and SlewToAltitude raise not-implemented).
"""

from __future__ import annotations

import datetime as dt
import logging
import math
import threading
from typing import Optional

from host.mount import errors as E
from host.ascom_bridge.alpaca import DeviceCommon, Params, member_function
from host.dome.geometry import DomeGeometry
from host.dome.slaving import DomeSlaver, _near

SHUTTER_ERROR = 4                       # ASCOM ShutterState (0 open, 1 closed, 2 opening, 3 closing)

log = logging.getLogger("skyaxis.dome")
STATIC = {"connected", "connect", "disconnect", "connecting", "description", "driverinfo", "driverversion",
          "interfaceversion", "name", "supportedactions", "canfindhome", "canpark", "cansetaltitude",
          "cansetazimuth", "cansetpark", "cansetshutter", "canslave", "cansyncazimuth"}


class DomeModel:
    def __init__(self, mount, driver, geometry: Optional[DomeGeometry] = None,
                 home_deg: float = 0.0, park_deg: float = 180.0, tick_s: float = 0.2, thread: bool = True):
        """driver: the dome's motor and shutter (the simulated one, sim/dome.py, handed in by the
        wiring; a real dome's driver has the same methods).  thread: connecting starts the control
        thread ticking every tick_s; False leaves tick() to the caller (a run in virtual time)."""
        self.m = mount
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
        self._thread: Optional[threading.Thread] = None
        self._last: Optional[dt.datetime] = None
        self._next_plan: Optional[dt.datetime] = None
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


class DomeDevice(DeviceCommon):
    device_type = "Dome"

    def __init__(self, model: DomeModel, name: str = "skyaxis dome (simulated)"):
        self.dm = model
        self.name = name
        self.connecting = False

    def handle(self, method: str, member: str, p: Params):
        fn = member_function(self, method, member, "dome", ("commandblind", "commandbool", "commandstring"))
        if member not in STATIC and not self.dm.connected:
            raise E.NotConnected(f"{member}: not connected (set Connected = true first)")
        with self.dm.lock:
            return fn(p)

    # ---- common ----

    def get_connected(self, p):
        return self.dm.connected

    def put_connected(self, p):
        (self.dm.connect if p.bool_("Connected") else self.dm.disconnect)()

    def put_connect(self, p):
        self.dm.connect()

    def put_disconnect(self, p):
        self.dm.disconnect()

    def get_description(self, p):
        return "skyaxis dome: a one-speed rotation motor planned as a few-speed actuator (seed 001), slaved to the mount"

    def get_driverinfo(self, p):
        return "skyaxis Alpaca bridge: dome slit from the mount geometry, motor start/stops minimised"

    def get_supportedactions(self, p):
        return ["skyaxis:dome"]

    def put_action(self, p):
        a = p.raw("Action").lower()
        if a != "skyaxis:dome":
            raise E.MountError(f"action {a!r} not supported: skyaxis:dome")
        import json
        return json.dumps(self.dm.required())

    def get_devicestate(self, p):
        d = self.dm.d
        return [{"Name": k, "Value": v} for k, v in (
            ("AtHome", self.get_athome(p)), ("AtPark", self.dm.at_park), ("Azimuth", self.dm.azimuth_deg()),
            ("ShutterStatus", d.shutter), ("Slewing", d.slewing),
            ("TimeStamp", self.dm.m.clock.now().isoformat()))]

    # ---- capabilities ----

    def get_canfindhome(self, p):
        return True

    def get_canpark(self, p):
        return True

    def get_cansetaltitude(self, p):
        return False

    def get_cansetazimuth(self, p):
        return True

    def get_cansetpark(self, p):
        return True

    def get_cansetshutter(self, p):
        return True

    def get_canslave(self, p):
        return True

    def get_cansyncazimuth(self, p):
        return True

    # ---- state ----

    def get_altitude(self, p):
        raise E.NotImplementedMember("Altitude: this dome's shutter has no altitude control (CanSetAltitude false)")

    def put_slewtoaltitude(self, p):
        raise E.NotImplementedMember("SlewToAltitude: this dome's shutter has no altitude control")

    def get_athome(self, p):
        return not self.dm.d.slewing and abs(self.dm.err_deg(self.dm.home_deg)) < 0.5

    def get_atpark(self, p):
        return self.dm.at_park

    def get_azimuth(self, p):
        return self.dm.azimuth_deg()

    def get_shutterstatus(self, p):
        return self.dm.d.shutter

    def get_slaved(self, p):
        return self.dm.slaved

    def put_slaved(self, p):
        on = p.bool_("Slaved")
        if on and not self.dm.m.connected:
            raise E.InvalidOperation("Slaved needs the telescope connected (its pointing drives the dome)")
        self.dm.slaved = on
        self.dm.side = None
        self.dm.at_park = False
        if not on:
            self.dm.d.run(0, 0)

    def get_slewing(self, p):
        return self.dm.d.slewing

    # ---- commands ----

    def put_abortslew(self, p):
        self.dm.slaved = False
        self.dm.parking = self.dm.homing = False
        self.dm.d.run(0, 0)

    def put_openshutter(self, p):
        if self.dm.d.shutter == SHUTTER_ERROR:
            raise E.DriverError("the shutter reported an error: inspect it, then close and open it again")
        self.dm.d.open_shutter()

    def put_closeshutter(self, p):
        self.dm.d.close_shutter()             # also the way out of an error: the driver tries again

    def put_findhome(self, p):
        self.dm.slew_to(self.dm.home_deg)
        self.dm.homing = True

    def put_park(self, p):
        self.dm.slaved = False
        self.dm.slew_to(self.dm.park_deg)
        self.dm.parking = True

    def put_setpark(self, p):
        self.dm.park_deg = self.dm.azimuth_deg()

    def put_slewtoazimuth(self, p):
        self.dm.slew_to(p.float_("Azimuth"))

    def put_synctoazimuth(self, p):
        az = p.float_("Azimuth")
        if not 0 <= az < 360:
            raise E.InvalidValue(f"azimuth {az} out of range 0 <= Azimuth < 360 deg")
        if self.dm.d.slewing:
            raise E.InvalidOperation("SyncToAzimuth while the dome turns: abort or wait first")
        self.dm.sync_offset_deg = (az - self.dm.d.az_unwrapped_deg) % 360
