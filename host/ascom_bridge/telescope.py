"""ASCOM ITelescopeV4 responder over the shared mount model: one method per Alpaca member.

Each member follows one order: connected? -> parse -> range-check -> call the
mount model -> value.  Every answer about the mount is read from its one published state
(``MountModel.state()``: the same for every face, at once, never waiting for the link).  Members the mount
cannot do are refused honestly:
their Can... flag is false and the member answers NotImplemented (0x400).
Units are ASCOM's: RA in hours, Dec/Alt/Az in degrees, rates in deg/s
(guide, MoveAxis), RightAscensionRate in seconds of RA per sidereal second,
DeclinationRate in arcseconds per SI second, durations in ms.
"""

from __future__ import annotations

import datetime as dt
import math

from host.ascom_bridge.actions import SkyaxisActions
from host.ascom_bridge.alpaca import DeviceCommon, Params, member_function
from host.mount import errors as E
from host.mount.errors import check_value
from host.mount.model import DRIVE_RATES, MountModel

ALG_ALTAZ, ALG_GERMAN_POLAR = 0, 2
EQU_TOPOCENTRIC = 1
# reachable without a connection (ASCOM: static information and capabilities)
STATIC = {"connected", "connecting", "description", "driverinfo", "driverversion", "interfaceversion",
          "name", "supportedactions", "connect", "disconnect", "alignmentmode", "equatorialsystem",
          "aperturearea", "aperturediameter", "focallength", "trackingrates", "doesrefraction"}
class TelescopeDevice(DeviceCommon, SkyaxisActions):
    device_type = "Telescope"
    interface_version = 4

    def __init__(self, mount: MountModel, name: str = "skyaxis MTM-500 mount",
                 aperture_m: float = 0.5, focal_length_m: float = 6.52, obstruction: float = 0.3):
        self.m = mount
        self.name = name
        self.aperture_m = aperture_m
        self.focal_length_m = focal_length_m
        self.area_m2 = math.pi * (aperture_m / 2) ** 2 * (1 - obstruction ** 2)
        self.connecting = False
        self.target_ra = None
        self.target_dec = None

    def handle(self, method: str, member: str, p: Params):
        fn = member_function(self, method, member, "telescope", _NOT_IMPLEMENTED)
        if member not in STATIC and not self.m.connected:
            raise E.NotConnected(f"{member}: not connected (set Connected = true first)")
        return fn(p)

    # ---- common members ----

    def get_connected(self, p):
        return self.m.connected

    def put_connected(self, p):
        if p.bool_("Connected"):
            self.m.connect()
        else:
            self.m.disconnect()

    def put_connect(self, p):
        self.connecting = True
        try:
            self.m.connect()
        finally:
            self.connecting = False

    def put_disconnect(self, p):
        self.m.disconnect()

    def get_connecting(self, p):
        return self.connecting

    def get_description(self, p):
        return "skyaxis: MicroPython servo mount controller (MTM-500 retrofit), via Modbus RTU"

    def get_driverinfo(self, p):
        return "skyaxis Alpaca bridge: ERFA astrometry on the host, exact pulse accounting on the board"

    def put_commandblind(self, p):
        raise E.NotImplementedMember("CommandBlind is not implemented: use the skyaxis actions")

    put_commandbool = put_commandstring = put_commandblind

    def get_devicestate(self, p):
        st = self.m.state()
        pt = st.pointing
        names = {"Altitude": math.degrees(pt.alt), "AtHome": st.at_home, "AtPark": st.at_park,
                 "Azimuth": math.degrees(pt.az) % 360, "Declination": math.degrees(pt.dec_app),
                 "IsPulseGuiding": self.m.is_pulse_guiding(), "RightAscension": math.degrees(pt.ra_app) / 15,
                 "SideOfPier": pt.side, "SiderealTime": math.degrees(self.m.astro.last_rad(pt.when)) / 15,
                 "Slewing": st.slewing, "Tracking": st.tracking,
                 "UTCDate": _iso(self.m.clock.now()),
                 "TimeStamp": _iso(self.m.clock.now())}
        return [{"Name": k, "Value": v} for k, v in names.items()]

    # ---- capabilities and static values ----

    def get_alignmentmode(self, p):
        return ALG_ALTAZ if self.m.altaz else ALG_GERMAN_POLAR

    def get_equatorialsystem(self, p):
        return EQU_TOPOCENTRIC

    def get_aperturearea(self, p):
        return self.area_m2

    def get_aperturediameter(self, p):
        return self.aperture_m

    def get_focallength(self, p):
        return self.focal_length_m

    def get_trackingrates(self, p):
        return sorted(DRIVE_RATES)

    def get_doesrefraction(self, p):
        return self.m.astro.refraction

    def put_doesrefraction(self, p):
        self.m.set_refraction(p.bool_("DoesRefraction"))

    def get_canmoveaxis(self, p):
        return _axis(p) in (0, 1)

    def get_axisrates(self, p):
        a = _axis(p)
        if a == 2:
            return []
        return [{"Maximum": self.m.max_rate_deg_s(), "Minimum": 0.0}]

    # ---- position ----

    def get_rightascension(self, p):
        return math.degrees(self.m.state().pointing.ra_app) / 15

    def get_declination(self, p):
        return math.degrees(self.m.state().pointing.dec_app)

    def get_altitude(self, p):
        return math.degrees(self.m.state().pointing.alt)

    def get_azimuth(self, p):
        return math.degrees(self.m.state().pointing.az) % 360

    def get_siderealtime(self, p):
        return math.degrees(self.m.astro.last_rad(self.m.clock.now())) / 15

    def get_sideofpier(self, p):
        return self.m.state().pier_side

    def put_sideofpier(self, p):
        """Flip to the given side, keeping the same sky position (a slew through the pole)."""
        side = p.int_("SideOfPier")
        if self.m.altaz:
            raise E.NotImplementedMember("SideOfPier cannot be set on an alt-az mount")
        if side not in (0, 1):
            raise E.InvalidValue(f"SideOfPier {side} invalid: 0 pierEast, 1 pierWest")
        st = self.m.state()
        if side == st.pier_side:
            return
        if not st.tracking:
            raise E.InvalidOperation("SideOfPier can be set while tracking (it re-slews to the same RA/Dec)")
        pt = st.pointing
        self.m.slew_to_apparent(math.degrees(pt.ra_app) / 15, math.degrees(pt.dec_app), side=side, owner=_client(p))

    def get_destinationsideofpier(self, p):
        ra, dec = self._radec(p)
        return self.m.destination_side_of(ra, dec)      # pierUnknown (-1) on an alt-az mount

    # ---- slewing ----

    def _radec(self, p):
        ra = check_value("RightAscension", p.float_("RightAscension"), 0, 24, "hours", hi_open=True)
        dec = check_value("Declination", p.float_("Declination"), -90, 90, "degrees")
        return ra, dec

    def get_slewing(self, p):
        why = self.m.take_interrupted(_client(p))
        if why is not None:                # the slew this client asked for ended short: say so once
            raise E.DriverError(why)
        return self.m.state().slewing

    def _wait_slew(self, p):
        """A synchronous slew: the mount waits for its motion to end (or raises its interruption)."""
        self.m.wait_motion(_client(p))

    def put_slewtocoordinatesasync(self, p):
        ra, dec = self._radec(p)
        self.m.slew_to_apparent(ra, dec, owner=_client(p))
        self.target_ra, self.target_dec = ra, dec

    def put_slewtocoordinates(self, p):
        self.put_slewtocoordinatesasync(p)
        self._wait_slew(p)

    def _target(self):
        if self.target_ra is None or self.target_dec is None:
            raise E.ValueNotSet("TargetRightAscension and TargetDeclination must be set first")
        return self.target_ra, self.target_dec

    def put_slewtotargetasync(self, p):
        self.m.slew_to_apparent(*self._target(), owner=_client(p))

    def put_slewtotarget(self, p):
        self.put_slewtotargetasync(p)
        self._wait_slew(p)

    def _altaz(self, p):
        az = check_value("Azimuth", p.float_("Azimuth"), 0, 360, "degrees", hi_open=True)
        alt = check_value("Altitude", p.float_("Altitude"), -90, 90, "degrees")
        return az, alt

    def put_slewtoaltazasync(self, p):
        self.m.slew_to_altaz(*self._altaz(p), owner=_client(p))

    def put_slewtoaltaz(self, p):
        self.put_slewtoaltazasync(p)
        self._wait_slew(p)

    def put_abortslew(self, p):
        self.m.abort_slew()

    def put_synctocoordinates(self, p):
        ra, dec = self._radec(p)
        self.m.sync_to_apparent(ra, dec)
        self.target_ra, self.target_dec = ra, dec

    def put_synctotarget(self, p):
        self.m.sync_to_apparent(*self._target())

    def get_targetrightascension(self, p):
        if self.target_ra is None:
            raise E.ValueNotSet("TargetRightAscension has not been set")
        return self.target_ra

    def put_targetrightascension(self, p):
        self.target_ra = check_value("TargetRightAscension", p.float_("TargetRightAscension"), 0, 24, "hours",
                                hi_open=True)

    def get_targetdeclination(self, p):
        if self.target_dec is None:
            raise E.ValueNotSet("TargetDeclination has not been set")
        return self.target_dec

    def put_targetdeclination(self, p):
        self.target_dec = check_value("TargetDeclination", p.float_("TargetDeclination"), -90, 90, "degrees")

    def get_slewsettletime(self, p):
        return self.m.state().settle_s

    def put_slewsettletime(self, p):
        self.m.set_slew_settle(check_value("SlewSettleTime", p.int_("SlewSettleTime"), 0, 3600, "s"))

    # ---- tracking and rates ----

    def get_tracking(self, p):
        return self.m.state().tracking

    def put_tracking(self, p):
        self.m.set_tracking(p.bool_("Tracking"), owner=_client(p))

    def get_trackingrate(self, p):
        return self.m.state().tracking_rate

    def put_trackingrate(self, p):
        self.m.set_tracking_rate(p.int_("TrackingRate"))

    def get_rightascensionrate(self, p):
        return self.m.state().ra_rate

    def put_rightascensionrate(self, p):
        self.m.set_ra_rate(p.float_("RightAscensionRate"))

    def get_declinationrate(self, p):
        return self.m.state().dec_rate

    def put_declinationrate(self, p):
        self.m.set_dec_rate(p.float_("DeclinationRate"))

    def get_guideraterightascension(self, p):
        return self.m.state().guide_rate_ra_deg_s

    def put_guideraterightascension(self, p):
        self.m.set_guide_rate(0, p.float_("GuideRateRightAscension"))

    def get_guideratedeclination(self, p):
        return self.m.state().guide_rate_dec_deg_s

    def put_guideratedeclination(self, p):
        self.m.set_guide_rate(1, p.float_("GuideRateDeclination"))

    def put_moveaxis(self, p):
        a = _axis(p)
        if a == 2:
            raise E.InvalidValue("MoveAxis: this mount has no tertiary axis (CanMoveAxis(2) is false)")
        self.m.move_axis(a, p.float_("Rate"), owner=_client(p))

    # ---- guiding ----

    def put_pulseguide(self, p):
        d = p.int_("Direction")
        ms = p.int_("Duration")
        self.m.pulse_guide(d, ms)

    def get_ispulseguiding(self, p):
        return self.m.is_pulse_guiding()

    # ---- park and home ----

    def get_atpark(self, p):
        return self.m.state().at_park

    def put_park(self, p):
        """ITelescopeV4: returns at once; Slewing is true until AtPark."""
        self.m.park(owner=_client(p))

    def put_unpark(self, p):
        """On a board that lost its calibration (a power cut) Unpark runs it first: Slewing meanwhile."""
        self.m.unpark(owner=_client(p))

    def put_setpark(self, p):
        self.m.set_park()

    def get_athome(self, p):
        return self.m.state().at_home

    def put_findhome(self, p):
        self.m.find_home(owner=_client(p))

    # ---- site and time ----

    def get_sitelatitude(self, p):
        return self.m.astro.site.latitude_deg

    def put_sitelatitude(self, p):
        self.m.set_site(latitude_deg=check_value("SiteLatitude", p.float_("SiteLatitude"), -90, 90, "degrees"))

    def get_sitelongitude(self, p):
        return self.m.astro.site.longitude_deg

    def put_sitelongitude(self, p):
        self.m.set_site(longitude_deg=check_value("SiteLongitude", p.float_("SiteLongitude"), -180, 180, "degrees"))

    def get_siteelevation(self, p):
        return self.m.astro.site.elevation_m

    def put_siteelevation(self, p):
        self.m.set_site(elevation_m=check_value("SiteElevation", p.float_("SiteElevation"), -300, 10000, "m"))

    def get_utcdate(self, p):
        return _iso(self.m.clock.now())


_NOT_IMPLEMENTED = {"synctoaltaz", "utcdate"}

# capabilities: every member whose flag is false answers NotImplemented (0x400)
CAPABILITIES = {"canfindhome": True, "canpark": True, "canpulseguide": True, "cansetdeclinationrate": True,
                "cansetguiderates": True, "cansetpark": True, "cansetpierside": True,
                "cansetrightascensionrate": True, "cansettracking": True, "canslew": True,
                "canslewaltaz": True, "canslewaltazasync": True, "canslewasync": True, "cansync": True,
                "cansyncaltaz": False, "canunpark": True}


def _const(v):
    return lambda self, p: v


for _name, _value in CAPABILITIES.items():
    setattr(TelescopeDevice, "get_" + _name, _const(_value))
# an alt-az mount has no pier side: say so truthfully
TelescopeDevice.get_cansetpierside = lambda self, p: not self.m.altaz
STATIC.update(CAPABILITIES, {"canmoveaxis": 1, "axisrates": 1})


def _axis(p: Params) -> int:
    a = p.int_("Axis")
    if a not in (0, 1, 2):
        raise E.InvalidValue(f"Axis {a} invalid: 0 primary (RA), 1 secondary (Dec), 2 tertiary")
    return a


def _iso(t: dt.datetime) -> str:
    return t.astimezone(dt.UTC).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "0000Z"


def _client(p) -> str:
    """Who is asking: the Alpaca ClientID (every ASCOM client sends one), for reports owed to it."""
    return "alpaca:" + p.opt("ClientID", "?")
