"""ASCOM Alpaca Dome (IDomeV3) on a few-speed dome motor, slaved to the telescope (docs/dome.md).

The dome itself, its control thread and every command's rules are the dome domain's
(host/dome/model.py ``DomeModel``, shared with the INDI face); ``DomeDevice`` is the Alpaca
members. Capabilities are honest: azimuth, park, home, shutter, slaving and azimuth sync yes;
shutter altitude no (CanSetAltitude false: Altitude and SlewToAltitude raise not-implemented).
"""

from __future__ import annotations

from host.ascom_bridge.alpaca import DeviceCommon, Params, member_function
from host.dome.model import DomeModel
from host.mount import errors as E

STATIC = {"connected", "connect", "disconnect", "connecting", "description", "driverinfo", "driverversion",
          "interfaceversion", "name", "supportedactions", "canfindhome", "canpark", "cansetaltitude",
          "cansetazimuth", "cansetpark", "cansetshutter", "canslave", "cansyncazimuth"}


class DomeDevice(DeviceCommon):
    device_type = "Dome"

    def __init__(self, model: DomeModel, name: str = ""):
        self.dm = model
        self.name = name or model.name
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
        return (
            "skyaxis dome: a one-speed rotation motor planned as a few-speed actuator (seed 001), slaved to the mount"
        )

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
        return self.dm.at_home()

    def get_atpark(self, p):
        return self.dm.at_park

    def get_azimuth(self, p):
        return self.dm.azimuth_deg()

    def get_shutterstatus(self, p):
        return self.dm.d.shutter

    def get_slaved(self, p):
        return self.dm.slaved

    def put_slaved(self, p):
        self.dm.set_slaved(p.bool_("Slaved"))

    def get_slewing(self, p):
        return self.dm.d.slewing

    # ---- commands ----

    def put_abortslew(self, p):
        self.dm.abort()

    def put_openshutter(self, p):
        self.dm.open_shutter()

    def put_closeshutter(self, p):
        self.dm.close_shutter()

    def put_findhome(self, p):
        self.dm.find_home()

    def put_park(self, p):
        self.dm.park()

    def put_setpark(self, p):
        self.dm.set_park()

    def put_slewtoazimuth(self, p):
        self.dm.slew_to(p.float_("Azimuth"))

    def put_synctoazimuth(self, p):
        self.dm.sync_to(p.float_("Azimuth"))
