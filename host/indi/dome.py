"""The dome domain (host/dome/model.py) as an INDI dome device, with the names and meanings of
INDI's dome base class (libindi indidome.cpp): DOME_MOTION (turn while On), DOME_ABORT_MOTION,
ABS_DOME_POSITION (go to an azimuth), DOME_SHUTTER, DOME_PARK, DOME_AUTOSYNC (slaving to the
mount), DOME_GOTO (home), and skyaxis's DOME_SYNC (the azimuth the dome is at now)."""

from __future__ import annotations

from version import VERSION

from host.dome.model import SHUTTER_CLOSED, SHUTTER_CLOSING, SHUTTER_ERROR, SHUTTER_OPEN, SHUTTER_OPENING
from host.indi.device import IndiDevice, base_vectors
from host.indi.vectors import ALERT, BUSY, IDLE, OK, numbers, switches
from host.mount import errors as E

MAIN, SITE = "Main Control", "Site Management"
DOME_INTERFACE = 32                       # INDI::BaseDevice DOME_INTERFACE


class IndiDome(IndiDevice):
    def __init__(self, dome, name: str = "skyaxis dome"):
        super().__init__()
        self.dm = dome
        self.name = name
        vs = base_vectors() + [
            switches("DOME_MOTION", "Motion", MAIN, "rw", (("DOME_CW", "Dome CW"), ("DOME_CCW", "Dome CCW")),
                     rule="AtMostOne"),
            switches("DOME_ABORT_MOTION", "Abort Motion", MAIN, "rw", (("ABORT", "Abort"),), rule="AtMostOne"),
            numbers("ABS_DOME_POSITION", "Absolute Position", MAIN, "rw",
                    (("DOME_ABSOLUTE_POSITION", "Degrees", 0.0, "%6.2f", 0, 360, 1),)),
            switches("DOME_SHUTTER", "Shutter", MAIN, "rw", (("SHUTTER_OPEN", "Open"), ("SHUTTER_CLOSE", "Close"))),
            switches("DOME_PARK", "Parking", MAIN, "rw", (("PARK", "Park(ed)"), ("UNPARK", "UnPark(ed)"))),
            switches("DOME_AUTOSYNC", "Slaving", MAIN, "rw", (("DOME_AUTOSYNC_ENABLE", "Enable"),
                                                              ("DOME_AUTOSYNC_DISABLE", "Disable")),
                     on="DOME_AUTOSYNC_DISABLE"),
            switches("DOME_GOTO", "Goto", MAIN, "rw", (("DOME_HOME", "Home"),), rule="AtMostOne"),
            numbers("DOME_SYNC", "Sync azimuth", SITE, "rw",
                    (("DOME_SYNC_VALUE", "Degrees", 0.0, "%6.2f", 0, 360, 1),)),
        ]
        self.v = {x.name: x for x in vs}
        self.v["DRIVER_INFO"].set(DRIVER_NAME="skyaxis dome", DRIVER_EXEC="skyaxis-bridge", DRIVER_VERSION=VERSION,
                                  DRIVER_INTERFACE=str(DOME_INTERFACE))

    def refresh(self, now_s: float) -> None:
        v, dm = self.v, self.dm
        v["CONNECTION"].select("CONNECT" if dm.connected else "DISCONNECT")
        v["CONNECTION"].state = OK
        if not dm.connected:
            return
        with dm.lock:
            d = dm.d
            turning = d.slewing
            pos = v["ABS_DOME_POSITION"]
            pos.set(self.alert_state(pos.name, BUSY if turning else OK), DOME_ABSOLUTE_POSITION=dm.azimuth_deg())
            mo = v["DOME_MOTION"]
            if not turning:
                mo.select(None)
            mo.state = self.alert_state(mo.name, BUSY if turning and mo.on() else IDLE)
            sh = v["DOME_SHUTTER"]
            shutter = d.shutter
            sh.select({SHUTTER_OPEN: "SHUTTER_OPEN", SHUTTER_OPENING: "SHUTTER_OPEN", SHUTTER_CLOSED: "SHUTTER_CLOSE",
                       SHUTTER_CLOSING: "SHUTTER_CLOSE"}.get(shutter))
            sh.state = self.alert_state(sh.name, ALERT if shutter == SHUTTER_ERROR else
                                        BUSY if shutter in (SHUTTER_OPENING, SHUTTER_CLOSING) else OK)
            pk = v["DOME_PARK"]
            pk.select("PARK" if dm.at_park else "UNPARK")
            pk.state = self.alert_state(pk.name, BUSY if dm.parking else OK)
            a = v["DOME_AUTOSYNC"]
            a.select("DOME_AUTOSYNC_ENABLE" if dm.slaved else "DOME_AUTOSYNC_DISABLE")
            a.state = self.alert_state(a.name, OK)
            g = v["DOME_GOTO"]
            g.select("DOME_HOME" if dm.homing else None)
            g.state = self.alert_state(g.name, BUSY if dm.homing else (OK if dm.at_home() else IDLE))

    def check_write(self, name: str) -> None:
        if name != "CONNECTION" and not self.dm.connected:
            raise E.NotConnected(f"{self.name}: not connected (CONNECTION.CONNECT first)")

    def handle(self, name: str, values: dict) -> str | None:
        with self.dm.lock:
            return super().handle(name, values)

    def _connection(self, vec, values):
        what = self._one_of(vec, values)
        if what == "CONNECT":
            self.dm.connect()
        elif what == "DISCONNECT":
            self.dm.disconnect()
        return None

    def _dome_motion(self, vec, values):
        what = self._one_of(vec, values)
        if what is None:
            self.dm.abort()
        else:
            self.dm.turn(1 if what == "DOME_CW" else -1)
            vec.select(what)
        return None

    def _dome_abort_motion(self, vec, values):
        if self._one_of(vec, values) == "ABORT":
            self.dm.abort()
            return "dome stopped; slaving off"
        return None

    def _abs_dome_position(self, vec, values):
        self.dm.slew_to(self._num(vec, values, "DOME_ABSOLUTE_POSITION") % 360)
        return None

    def _dome_shutter(self, vec, values):
        what = self._one_of(vec, values)
        if what == "SHUTTER_OPEN":
            self.dm.open_shutter()
        elif what == "SHUTTER_CLOSE":
            self.dm.close_shutter()
        return None

    def _dome_park(self, vec, values):
        what = self._one_of(vec, values)
        if what == "PARK":
            self.dm.park()
        elif what == "UNPARK":
            self.dm.unpark()
        return None

    def _dome_autosync(self, vec, values):
        what = self._one_of(vec, values)
        if what is not None:
            self.dm.set_slaved(what == "DOME_AUTOSYNC_ENABLE")
        return None

    def _dome_goto(self, vec, values):
        if self._one_of(vec, values) == "DOME_HOME":
            self.dm.find_home()
        return None

    def _dome_sync(self, vec, values):
        self.dm.sync_to(self._num(vec, values, "DOME_SYNC_VALUE"))
        return None
