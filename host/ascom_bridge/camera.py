"""ASCOM Alpaca Camera (ICameraV3) on a camera of the protocol-neutral camera domain.

Owns the Alpaca members of a camera; the rules of every value and the exposures
are the camera domain's (host/camera/camera.py), shared with the INDI face; the
driver (today sim/camera.py ``SimCamera``: frames rendered from the simulated
mount's true pointing) runs the exposure itself.  Members PHD2's and N.I.N.A.'s Alpaca
camera clients use are implemented; the rest are refused as ASCOM does it
(not implemented: FastReadout, Gains/Offsets lists (Gain and Offset are in
value mode), BayerOffsetX/Y (monochrome), ImageArrayVariant, Action).

ImageArray answers in the Alpaca ImageBytes binary format when the client
sends ``Accept: application/imagebytes`` (alpaca.py ``ImageValue``), JSON
otherwise; both carry the same int32 values, indexed [x][y].

Errors: a duration outside ExposureMin..ExposureMax, a bin beyond MaxBin, a
subframe outside the binned sensor, a setpoint outside -40..+40 C, a gain or
offset outside its range are InvalidValue (0x401); ImageArray before
ImageReady, StartExposure while one runs, PulseGuide without an ST-4 port are
InvalidOperation (0x40B); everything but the static members needs Connected.
"""

from __future__ import annotations

from host.ascom_bridge.alpaca import DeviceCommon, ImageValue, Params, member_function
from host.camera.camera import EXPOSURE_MAX_S, EXPOSURE_MIN_S, GAIN_MAX, MAX_BIN, OFFSET_MAX, Camera
from host.mount import errors as E

STATIC = {"connected", "connect", "disconnect", "connecting", "description", "driverinfo", "driverversion",
          "interfaceversion", "name", "supportedactions"}


class CameraDevice(DeviceCommon):
    device_type = "Camera"

    def __init__(self, camera, name: str):
        """camera: a host.camera.Camera (or a driver, wrapped in one)."""
        self.c = camera if isinstance(camera, Camera) else Camera(camera, name)
        self.cam = self.c.driver
        self.name = name

    def handle(self, method: str, member: str, p: Params):
        fn = member_function(self, method, member, "camera",
                             ("commandblind", "commandbool", "commandstring", "fastreadout", "gains", "offsets",
                              "bayeroffsetx", "bayeroffsety", "imagearrayvariant", "action"))
        if member not in STATIC and not self.c.connected:
            raise E.NotConnected(f"{member}: not connected (set Connected = true first)")
        with self.c.lock:
            return fn(p)

    # ---- common ----

    def get_connected(self, p):
        return self.c.connected

    def put_connected(self, p):
        self.c.connected = p.bool_("Connected")

    def put_connect(self, p):
        self.c.connected = True

    def put_disconnect(self, p):
        self.c.connected = False

    def get_description(self, p):
        m = self.c.model
        return (f"skyaxis {m.name} (simulated): {m.width} x {m.height} x {m.pixel_um} um, {m.focal_mm:g} mm, "
                f"{m.scale_arcsec:.2f}\"/px; images follow the simulated mount")

    def get_driverinfo(self, p):
        return "skyaxis Alpaca bridge: frames rendered from the simulated telescope's true pointing"

    def get_supportedactions(self, p):
        return []

    # ---- sensor ----

    def get_cameraxsize(self, p):
        return self.c.model.width

    def get_cameraysize(self, p):
        return self.c.model.height

    def get_pixelsizex(self, p):
        return self.c.model.pixel_um

    def get_pixelsizey(self, p):
        return self.c.model.pixel_um

    def get_sensortype(self, p):
        return 0                              # monochrome

    def get_sensorname(self, p):
        return "simulated CMOS"

    def get_maxadu(self, p):
        return self.c.model.max_adu

    def get_electronsperadu(self, p):
        return self.c.model.gain_e_adu

    def get_fullwellcapacity(self, p):
        return self.c.model.full_well_e

    def get_hasshutter(self, p):
        return False

    def get_readoutmode(self, p):
        return 0

    def put_readoutmode(self, p):
        if p.int_("ReadoutMode") != 0:
            raise E.InvalidValue("ReadoutMode: 0 (Normal) is the only mode")

    def get_readoutmodes(self, p):
        return ["Normal"]

    def get_canfastreadout(self, p):
        return False

    # ---- binning and subframe ----

    def get_maxbinx(self, p):
        return MAX_BIN

    def get_maxbiny(self, p):
        return MAX_BIN

    def get_canasymmetricbin(self, p):
        return False

    def get_binx(self, p):
        return self.c.bin

    def get_biny(self, p):
        return self.c.bin

    def put_binx(self, p):
        self.c.set_bin(p.int_("BinX"), "BinX")

    def put_biny(self, p):
        self.c.set_bin(p.int_("BinY"), "BinY")

    def get_startx(self, p):
        return self.c.start_x

    def put_startx(self, p):
        self.c.set_start(x=p.int_("StartX"))

    def get_starty(self, p):
        return self.c.start_y

    def put_starty(self, p):
        self.c.set_start(y=p.int_("StartY"))

    def get_numx(self, p):
        return self.c.num_x

    def put_numx(self, p):
        self.c.set_size(nx=p.int_("NumX"))

    def get_numy(self, p):
        return self.c.num_y

    def put_numy(self, p):
        self.c.set_size(ny=p.int_("NumY"))

    # ---- gain, offset, temperature ----

    def get_gain(self, p):
        return self.c.gain

    def put_gain(self, p):
        self.c.set_gain(p.int_("Gain"))

    def get_gainmin(self, p):
        return 0

    def get_gainmax(self, p):
        return GAIN_MAX

    def get_offset(self, p):
        return self.c.offset

    def put_offset(self, p):
        self.c.set_offset(p.int_("Offset"))

    def get_offsetmin(self, p):
        return 0

    def get_offsetmax(self, p):
        return OFFSET_MAX

    def get_cansetccdtemperature(self, p):
        return True

    def get_cangetcoolerpower(self, p):
        return True

    def get_ccdtemperature(self, p):
        return round(self.c.temperatures()["ccd_c"], 2)

    def get_heatsinktemperature(self, p):
        return self.c.temperatures()["heatsink_c"]

    def get_setccdtemperature(self, p):
        return self.c.temperatures()["setpoint_c"]

    def put_setccdtemperature(self, p):
        self.c.set_setpoint(p.float_("SetCCDTemperature"))

    def get_cooleron(self, p):
        return self.c.temperatures()["cooler_on"]

    def put_cooleron(self, p):
        self.c.set_cooler(p.bool_("CoolerOn"))

    def get_coolerpower(self, p):
        return round(self.c.temperatures()["cooler_power"], 1)

    # ---- exposures ----

    def get_exposuremin(self, p):
        return EXPOSURE_MIN_S

    def get_exposuremax(self, p):
        return EXPOSURE_MAX_S

    def get_exposureresolution(self, p):
        return 0.001

    def get_subexposureduration(self, p):
        return self.c.sub_exposure_s

    def put_subexposureduration(self, p):
        self.c.set_sub_exposure(p.float_("SubExposureDuration"))

    def get_canabortexposure(self, p):
        return True

    def get_canstopexposure(self, p):
        return True

    def get_camerastate(self, p):
        return self.c.state()

    def get_imageready(self, p):
        return self.c.image_ready()

    def get_percentcompleted(self, p):
        return self.c.percent_completed()

    def put_startexposure(self, p):
        d = p.float_("Duration")
        self.c.start_exposure(d, p.bool_("Light"))

    def put_stopexposure(self, p):
        self.c.stop_exposure()

    def put_abortexposure(self, p):
        self.c.abort_exposure()

    def get_imagearray(self, p):
        return ImageValue(self.c.image())

    def get_lastexposureduration(self, p):
        if self.c.last_duration_s is None:
            raise E.ValueNotSet("LastExposureDuration: no exposure taken yet")
        return self.c.last_duration_s

    def get_lastexposurestarttime(self, p):
        if self.c.last_start is None:
            raise E.ValueNotSet("LastExposureStartTime: no exposure taken yet")
        return self.c.last_start.strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3]

    # ---- the ST-4 port ----

    def get_canpulseguide(self, p):
        return self.c.st4

    def put_pulseguide(self, p):
        self.c.pulse_guide(p.int_("Direction"), p.int_("Duration"))

    def get_ispulseguiding(self, p):
        return self.c.is_pulse_guiding()
