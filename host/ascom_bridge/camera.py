"""ASCOM Alpaca Camera (ICameraV3) on a camera backend: the simulated cameras of the virtual observatory.

Owns the Alpaca members of a camera and their validation; the backend (today
sim/camera.py ``SimCamera``: frames rendered from the simulated mount's true
pointing) owns the exposure itself.  Members PHD2's and N.I.N.A.'s Alpaca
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

import threading

from host.mount import errors as E
from host.ascom_bridge.alpaca import DeviceCommon, ImageValue, Params, member_function

IDLE, WAITING, EXPOSING, READING, DOWNLOAD, ERROR = range(6)      # ASCOM CameraStates
EXPOSURE_MIN_S = 0.001
EXPOSURE_MAX_S = 3600.0
MAX_BIN = 4
GAIN_MAX = 300                 # 0.1 dB steps: electrons per ADU = base * 10**(-gain / 200)
OFFSET_MAX = 500               # ADU of bias
STATIC = {"connected", "connect", "disconnect", "connecting", "description", "driverinfo", "driverversion",
          "interfaceversion", "name", "supportedactions"}


class CameraDevice(DeviceCommon):
    device_type = "Camera"

    def __init__(self, backend, name: str):
        self.cam = backend
        self.name = name
        self.connected = False
        self.lock = threading.RLock()
        m = backend.model
        self.bin = 1
        self.start_x = 0
        self.start_y = 0
        self.num_x = m.width
        self.num_y = m.height
        self.gain = 0
        self.base_gain = m.gain_e_adu
        self.offset = m.offset_adu
        self.sub_exposure_s = 1.0
        self.last_start = None

    def handle(self, method: str, member: str, p: Params):
        fn = member_function(self, method, member, "camera",
                             ("commandblind", "commandbool", "commandstring", "fastreadout", "gains", "offsets",
                              "bayeroffsetx", "bayeroffsety", "imagearrayvariant", "action"))
        if member not in STATIC and not self.connected:
            raise E.NotConnected(f"{member}: not connected (set Connected = true first)")
        with self.lock:
            return fn(p)

    # ---- common ----

    def get_connected(self, p):
        return self.connected

    def put_connected(self, p):
        self.connected = p.bool_("Connected")

    def put_connect(self, p):
        self.connected = True

    def put_disconnect(self, p):
        self.connected = False

    def get_description(self, p):
        m = self.cam.model
        return (f"skyaxis {m.name} (simulated): {m.width} x {m.height} x {m.pixel_um} um, {m.focal_mm:g} mm, "
                f"{m.scale_arcsec:.2f}\"/px; images follow the simulated mount")

    def get_driverinfo(self, p):
        return "skyaxis Alpaca bridge: frames rendered from the simulated telescope's true pointing"

    def get_supportedactions(self, p):
        return []

    # ---- sensor ----

    def get_cameraxsize(self, p):
        return self.cam.model.width

    def get_cameraysize(self, p):
        return self.cam.model.height

    def get_pixelsizex(self, p):
        return self.cam.model.pixel_um

    def get_pixelsizey(self, p):
        return self.cam.model.pixel_um

    def get_sensortype(self, p):
        return 0                              # monochrome

    def get_sensorname(self, p):
        return "simulated CMOS"

    def get_maxadu(self, p):
        return self.cam.model.max_adu

    def get_electronsperadu(self, p):
        return self.cam.model.gain_e_adu

    def get_fullwellcapacity(self, p):
        return self.cam.model.full_well_e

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
        return self.bin

    def get_biny(self, p):
        return self.bin

    def _set_bin(self, name: str, p) -> None:
        b = p.int_(name)
        if not 1 <= b <= MAX_BIN:
            raise E.InvalidValue(f"{name} = {b}: 1..{MAX_BIN} (MaxBin{name[-1]})")
        self.bin = b                          # symmetric binning: BinX and BinY together

    def put_binx(self, p):
        self._set_bin("BinX", p)

    def put_biny(self, p):
        self._set_bin("BinY", p)

    def get_startx(self, p):
        return self.start_x

    def put_startx(self, p):
        self.start_x = self._nonneg("StartX", p)

    def get_starty(self, p):
        return self.start_y

    def put_starty(self, p):
        self.start_y = self._nonneg("StartY", p)

    def get_numx(self, p):
        return self.num_x

    def put_numx(self, p):
        self.num_x = self._positive("NumX", p)

    def get_numy(self, p):
        return self.num_y

    def put_numy(self, p):
        self.num_y = self._positive("NumY", p)

    @staticmethod
    def _nonneg(name, p) -> int:
        v = p.int_(name)
        if v < 0:
            raise E.InvalidValue(f"{name} = {v}: must be >= 0 (binned pixels)")
        return v

    @staticmethod
    def _positive(name, p) -> int:
        v = p.int_(name)
        if v < 1:
            raise E.InvalidValue(f"{name} = {v}: must be >= 1 (binned pixels)")
        return v

    def _subframe(self) -> tuple[int, int, int, int]:
        m = self.cam.model
        wx, wy = m.width // self.bin, m.height // self.bin
        if self.start_x + self.num_x > wx or self.start_y + self.num_y > wy:
            raise E.InvalidValue(f"subframe StartX {self.start_x} + NumX {self.num_x}, StartY {self.start_y} + "
                                 f"NumY {self.num_y} exceeds the sensor at bin {self.bin}: {wx} x {wy}")
        return self.start_x, self.start_y, self.num_x, self.num_y

    # ---- gain, offset, temperature ----

    def get_gain(self, p):
        return self.gain

    def put_gain(self, p):
        g = p.int_("Gain")
        if not 0 <= g <= GAIN_MAX:
            raise E.InvalidValue(f"Gain = {g}: 0..{GAIN_MAX} (0.1 dB)")
        self.gain = g
        self.cam.model.gain_e_adu = self.base_gain * 10 ** (-g / 200)

    def get_gainmin(self, p):
        return 0

    def get_gainmax(self, p):
        return GAIN_MAX

    def get_offset(self, p):
        return self.offset

    def put_offset(self, p):
        o = p.int_("Offset")
        if not 0 <= o <= OFFSET_MAX:
            raise E.InvalidValue(f"Offset = {o}: 0..{OFFSET_MAX} ADU")
        self.offset = o
        self.cam.model.offset_adu = o

    def get_offsetmin(self, p):
        return 0

    def get_offsetmax(self, p):
        return OFFSET_MAX

    def get_cansetccdtemperature(self, p):
        return True

    def get_cangetcoolerpower(self, p):
        return True

    def get_ccdtemperature(self, p):
        return round(self.cam.ccd_temp_c, 2)

    def get_heatsinktemperature(self, p):
        return self.cam.ambient_c

    def get_setccdtemperature(self, p):
        return self.cam.setpoint_c

    def put_setccdtemperature(self, p):
        t = p.float_("SetCCDTemperature")
        if not -40 <= t <= 40:
            raise E.InvalidValue(f"SetCCDTemperature = {t}: -40..+40 C")
        self.cam.setpoint_c = t

    def get_cooleron(self, p):
        return self.cam.cooler_on

    def put_cooleron(self, p):
        self.cam.cooler_on = p.bool_("CoolerOn")

    def get_coolerpower(self, p):
        return round(self.cam.cooler_power, 1)

    # ---- exposures ----

    def get_exposuremin(self, p):
        return EXPOSURE_MIN_S

    def get_exposuremax(self, p):
        return EXPOSURE_MAX_S

    def get_exposureresolution(self, p):
        return 0.001

    def get_subexposureduration(self, p):
        return self.sub_exposure_s

    def put_subexposureduration(self, p):
        v = p.float_("SubExposureDuration")
        if not EXPOSURE_MIN_S <= v <= EXPOSURE_MAX_S:
            raise E.InvalidValue(f"SubExposureDuration = {v} s: {EXPOSURE_MIN_S}..{EXPOSURE_MAX_S} s")
        self.sub_exposure_s = v

    def get_canabortexposure(self, p):
        return True

    def get_canstopexposure(self, p):
        return True

    def get_camerastate(self, p):
        self.cam.poll()
        return self.cam.state

    def get_imageready(self, p):
        return self.cam.poll()

    def get_percentcompleted(self, p):
        return self.cam.percent_completed()

    def put_startexposure(self, p):
        d = p.float_("Duration")
        light = p.bool_("Light")
        if not EXPOSURE_MIN_S <= d <= EXPOSURE_MAX_S:
            raise E.InvalidValue(f"Duration = {d} s out of range {EXPOSURE_MIN_S}..{EXPOSURE_MAX_S} s")
        if self.cam.state in (EXPOSING, READING):
            raise E.InvalidOperation("StartExposure: an exposure is already running (StopExposure or "
                                     "AbortExposure first)")
        sub = self._subframe()
        self.cam.start(d, light, self.bin, sub)
        self.last_start = self.cam.utc_start

    def put_stopexposure(self, p):
        self.cam.stop()

    def put_abortexposure(self, p):
        self.cam.abort()

    def get_imagearray(self, p):
        if not self.cam.poll():
            raise E.InvalidOperation("ImageArray: no image ready (start an exposure and wait for ImageReady)")
        return ImageValue(self.cam.image())

    def get_lastexposureduration(self, p):
        if self.cam.last_duration_s is None:
            raise E.ValueNotSet("LastExposureDuration: no exposure taken yet")
        return self.cam.last_duration_s

    def get_lastexposurestarttime(self, p):
        if self.last_start is None:
            raise E.ValueNotSet("LastExposureStartTime: no exposure taken yet")
        return self.last_start.strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3]

    # ---- the ST-4 port ----

    def get_canpulseguide(self, p):
        return self.cam.st4

    def put_pulseguide(self, p):
        d = p.int_("Direction")
        ms = p.int_("Duration")
        if not self.cam.st4:
            raise E.InvalidOperation("PulseGuide: this camera has no ST-4 port connected (CanPulseGuide false)")
        if d not in (0, 1, 2, 3):
            raise E.InvalidValue(f"PulseGuide Direction {d}: 0 north, 1 south, 2 east, 3 west")
        if not 0 <= ms <= 65535:
            raise E.InvalidValue(f"PulseGuide Duration {ms} ms out of range 0..65535 ms")
        if ms == 0:
            return
        err = self.cam.pulse_guide(d, ms)
        if err:
            from axis import codes as C
            raise E.InvalidOperation(f"PulseGuide through the ST-4 port refused by the mount: {C.ERR_NAMES[err]}")

    def get_ispulseguiding(self, p):
        return self.cam.is_pulse_guiding() if self.cam.st4 else False
