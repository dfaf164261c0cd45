"""A camera of the camera domain (host/camera/camera.py) as an INDI CCD device, with the names
and meanings of INDI's CCD base class (libindi indiccd.cpp): CCD_EXPOSURE, CCD_ABORT_EXPOSURE,
CCD_FRAME, CCD_BINNING, CCD_INFO, CCD_TEMPERATURE, CCD_COOLER, CCD_FRAME_TYPE, CCD_CONTROLS (gain,
offset), UPLOAD_MODE (client only) and the image as the FITS BLOB CCD1; a camera with an ST-4 port
also has the guider's TELESCOPE_TIMED_GUIDE_NS/WE.

INDI's CCD_FRAME is in unbinned pixels, the domain's subframe in binned ones: the one conversion
here. The FITS carries what INDI drivers write: DATE-OBS (the exposure's start, UTC), EXPTIME,
PIXSIZE1/2, XBINNING/YBINNING, FOCALLEN, FRAME, CCD-TEMP and the mount's RA/DEC (OBJCTRA/OBJCTDEC,
from the mount's published state, JNow) - no WCS.
"""

from __future__ import annotations

import io
import math

from version import VERSION

from host.camera.camera import EXPOSING, EXPOSURE_MAX_S, EXPOSURE_MIN_S, GAIN_MAX, MAX_BIN, OFFSET_MAX, READING
from host.indi.device import IndiDevice, base_vectors
from host.indi.vectors import ALERT, BUSY, IDLE, OK, blobs, numbers, switches
from host.mount import errors as E

MAIN, IMAGE, GUIDE, OPTIONS = "Main Control", "Image Settings", "Guider Control", "Options"
FRAME_TYPES = (("FRAME_LIGHT", "Light", True, "Light"), ("FRAME_BIAS", "Bias", False, "Bias"),
               ("FRAME_DARK", "Dark", False, "Dark"), ("FRAME_FLAT", "Flat", True, "Flat"))


def _hms(x: float, sign: bool = False) -> str:
    s = "-" if x < 0 else ("+" if sign else "")
    x = abs(x)
    d = int(x)
    m = int((x - d) * 60)
    sec = (x - d - m / 60) * 3600
    return f"{s}{d:02d} {m:02d} {sec:05.2f}"


class IndiCcd(IndiDevice):
    def __init__(self, camera, name: str, mount=None):
        super().__init__()
        self.c = camera
        self.name = name
        self.mount = mount                   # for the frame's RA/Dec (its published state)
        m = camera.model
        st4 = camera.st4
        vs = base_vectors() + [
            numbers("CCD_EXPOSURE", "Expose", MAIN, "rw",
                    (("CCD_EXPOSURE_VALUE", "Duration (s)", 1.0, "%5.2f", EXPOSURE_MIN_S, EXPOSURE_MAX_S, 1),)),
            switches("CCD_ABORT_EXPOSURE", "Abort", MAIN, "rw", (("ABORT", "Abort"),), rule="AtMostOne"),
            numbers("CCD_FRAME", "Frame", IMAGE, "rw",
                    (("X", "Left", 0, "%4.0f", 0, m.width - 1, 1), ("Y", "Top", 0, "%4.0f", 0, m.height - 1, 1),
                     ("WIDTH", "Width", m.width, "%4.0f", 1, m.width, 1),
                     ("HEIGHT", "Height", m.height, "%4.0f", 1, m.height, 1))),
            numbers("CCD_BINNING", "Binning", IMAGE, "rw",
                    (("HOR_BIN", "X", 1, "%2.0f", 1, MAX_BIN, 1), ("VER_BIN", "Y", 1, "%2.0f", 1, MAX_BIN, 1))),
            numbers("CCD_INFO", "CCD Information", IMAGE, "ro",
                    (("CCD_MAX_X", "Max. Width", m.width, "%.f", 1, 16000, 0),
                     ("CCD_MAX_Y", "Max. Height", m.height, "%.f", 1, 16000, 0),
                     ("CCD_PIXEL_SIZE", "Pixel size (um)", m.pixel_um, "%.2f", 1, 40, 0),
                     ("CCD_PIXEL_SIZE_X", "Pixel size X", m.pixel_um, "%.2f", 1, 40, 0),
                     ("CCD_PIXEL_SIZE_Y", "Pixel size Y", m.pixel_um, "%.2f", 1, 40, 0),
                     ("CCD_BITSPERPIXEL", "Bits per pixel", 16, "%.f", 8, 64, 0))),
            numbers("CCD_TEMPERATURE", "Temperature", MAIN, "rw",
                    (("CCD_TEMPERATURE_VALUE", "Temperature (C)", 0.0, "%5.2f", -40, 40, 0.1),)),
            switches("CCD_COOLER", "Cooler", MAIN, "rw", (("COOLER_ON", "On"), ("COOLER_OFF", "Off")), on="COOLER_OFF"),
            switches("CCD_FRAME_TYPE", "Frame Type", IMAGE, "rw", [(n, lab) for n, lab, _, _ in FRAME_TYPES],
                     on="FRAME_LIGHT"),
            numbers("CCD_CONTROLS", "Controls", MAIN, "rw",
                    (("Gain", "Gain (0.1 dB)", 0, "%.f", 0, GAIN_MAX, 1),
                     ("Offset", "Offset (ADU)", 0, "%.f", 0, OFFSET_MAX, 1))),
            switches("UPLOAD_MODE", "Upload", OPTIONS, "rw", (("UPLOAD_CLIENT", "Client"), ("UPLOAD_LOCAL", "Local"),
                                                              ("UPLOAD_BOTH", "Both")), on="UPLOAD_CLIENT"),
            blobs("CCD1", "Image Data", "Image Info", (("CCD1", "Image"),)),
        ]
        if st4:
            vs += [numbers("TELESCOPE_TIMED_GUIDE_NS", "Guide N/S", GUIDE, "rw",
                           (("TIMED_GUIDE_N", "North (ms)", 0.0, "%.f", 0, 60000, 100),
                            ("TIMED_GUIDE_S", "South (ms)", 0.0, "%.f", 0, 60000, 100))),
                   numbers("TELESCOPE_TIMED_GUIDE_WE", "Guide E/W", GUIDE, "rw",
                           (("TIMED_GUIDE_W", "West (ms)", 0.0, "%.f", 0, 60000, 100),
                            ("TIMED_GUIDE_E", "East (ms)", 0.0, "%.f", 0, 60000, 100)))]
        self.v = {x.name: x for x in vs}
        self.v["DRIVER_INFO"].set(DRIVER_NAME="skyaxis camera", DRIVER_EXEC="skyaxis-bridge", DRIVER_VERSION=VERSION,
                                  DRIVER_INTERFACE=str(2 | (4 if st4 else 0)))     # CCD (| GUIDER)
        self.frames_sent = 0
        self.exposing = False
        self.pending_blob: bytes | None = None

    # ---- from the camera ----

    def refresh(self, now_s: float) -> None:
        v, c = self.v, self.c
        v["CONNECTION"].select("CONNECT" if c.connected else "DISCONNECT")
        v["CONNECTION"].state = OK
        if not c.connected:
            return
        with c.lock:
            state = c.state()
            t = c.temperatures()
            ex = v["CCD_EXPOSURE"]
            if self.exposing and state not in (EXPOSING, READING) or self.exposing and c.image_ready():
                self.exposing = False
                if c.image_ready():
                    self.pending_blob = self._fits()
                    ex.set(OK, CCD_EXPOSURE_VALUE=0.0)
                else:
                    ex.state = IDLE if "CCD_EXPOSURE" not in self.alerts else ALERT
            elif self.exposing:
                whole_s = c.last_duration_s or ex.member("CCD_EXPOSURE_VALUE").value
                left = (100 - c.percent_completed()) / 100 * whole_s
                ex.set(BUSY, CCD_EXPOSURE_VALUE=round(max(0.0, left), 2))
            b = c.bin
            v["CCD_BINNING"].set(OK, HOR_BIN=b, VER_BIN=b)
            v["CCD_FRAME"].set(OK, X=c.start_x * b, Y=c.start_y * b, WIDTH=c.num_x * b, HEIGHT=c.num_y * b)
            v["CCD_TEMPERATURE"].set(BUSY if t["cooler_on"] and abs(t["ccd_c"] - t["setpoint_c"]) > 0.5 else OK,
                                     CCD_TEMPERATURE_VALUE=round(t["ccd_c"], 2))
            v["CCD_COOLER"].select("COOLER_ON" if t["cooler_on"] else "COOLER_OFF")
            v["CCD_CONTROLS"].set(OK, Gain=c.gain, Offset=c.offset)
            self.guide_vectors_done(c.is_pulse_guiding())
        for name in self.alerts:
            if name in v:
                v[name].state = ALERT

    def take_blob(self) -> bytes | None:
        """The frame that just ended as FITS, once (the server sends it to the clients that enabled BLOBs)."""
        b, self.pending_blob = self.pending_blob, None
        if b is not None:
            self.frames_sent += 1
        return b

    def _fits(self) -> bytes:
        c = self.c
        m = c.model
        img = c.image()
        start = c.last_start
        ftype = next(f for n, _, _, f in FRAME_TYPES if n == (self.v["CCD_FRAME_TYPE"].on() or ["FRAME_LIGHT"])[0])
        extra = {"PIXSIZE1": (m.pixel_um * c.bin, "um, binned"), "PIXSIZE2": (m.pixel_um * c.bin, "um, binned"),
                 "XBINNING": c.bin, "YBINNING": c.bin, "FRAME": ftype, "CCD-TEMP": (round(c.temperatures()["ccd_c"],
                                                                                          2), "C"),
                 "INSTRUME": self.name, "TELESCOP": "skyaxis"}
        ra = dec = None
        if self.mount is not None:
            try:
                pt = self.mount.state().pointing
                ra, dec = math.degrees(pt.ra_app) % 360, math.degrees(pt.dec_app)
                extra.update(OBJCTRA=(_hms(ra / 15), "JNow"), OBJCTDEC=(_hms(dec, True), "JNow"))
            except E.MountError:
                pass
        from host.platesolve.frames import fits_hdu
        hdu = fits_hdu(img, c.last_duration_s or 0.0, start, m.pixel_um, m.focal_mm, ra, dec, extra=extra)
        hdu.header["DATE-OBS"] = (start.strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3], "UTC, exposure start")
        buf = io.BytesIO()
        hdu.writeto(buf)
        return buf.getvalue()

    # ---- a client's write ----

    def check_write(self, name: str) -> None:
        if name != "CONNECTION" and not self.c.connected:
            raise E.NotConnected(f"{self.name}: not connected (CONNECTION.CONNECT first)")

    def handle(self, name: str, values: dict) -> str | None:
        with self.c.lock:
            return super().handle(name, values)

    def pulse(self, direction: int, duration_ms: int) -> None:
        self.c.pulse_guide(direction, duration_ms)

    def _connection(self, vec, values):
        what = self._one_of(vec, values)
        if what is not None:
            self.c.connected = what == "CONNECT"
        return None

    def _ccd_exposure(self, vec, values):
        d = self._num(vec, values, "CCD_EXPOSURE_VALUE")
        light = next(li for n, _, li, _ in FRAME_TYPES if n == (self.v["CCD_FRAME_TYPE"].on() or ["FRAME_LIGHT"])[0])
        self.c.start_exposure(d, light)
        self.exposing = True
        vec.set(BUSY, CCD_EXPOSURE_VALUE=d)
        return None

    def _ccd_abort_exposure(self, vec, values):
        if self._one_of(vec, values) == "ABORT":
            self.c.abort_exposure()
            self.exposing = False
            self.v["CCD_EXPOSURE"].set(IDLE, CCD_EXPOSURE_VALUE=0.0)
            return "exposure aborted"
        return None

    def _ccd_frame(self, vec, values):
        b = self.c.bin
        x, y = (int(self._num(vec, values, k)) for k in ("X", "Y"))
        w, h = (int(self._num(vec, values, k)) for k in ("WIDTH", "HEIGHT"))
        old = (self.c.start_x, self.c.start_y, self.c.num_x, self.c.num_y)
        self.c.set_start(x // b, y // b)
        self.c.set_size(max(1, w // b), max(1, h // b))
        try:
            self.c.subframe()
        except E.MountError:
            self.c.set_start(*old[:2])
            self.c.set_size(*old[2:])
            raise
        return None

    def _ccd_binning(self, vec, values):
        b = int(self._num(vec, values, "HOR_BIN" if "HOR_BIN" in values else "VER_BIN"))
        old = self.c.bin
        m = self.c.model
        self.c.set_bin(b, "HOR_BIN")
        # INDI keeps the frame in unbinned pixels: the same area, binned anew (the whole sensor if it no longer fits)
        self.c.set_start(self.c.start_x * old // b, self.c.start_y * old // b)
        self.c.set_size(max(1, self.c.num_x * old // b), max(1, self.c.num_y * old // b))
        try:
            self.c.subframe()
        except E.MountError:
            self.c.set_start(0, 0)
            self.c.set_size(m.width // b, m.height // b)
        return None

    def _ccd_temperature(self, vec, values):
        self.c.set_setpoint(self._num(vec, values, "CCD_TEMPERATURE_VALUE"))
        self.c.set_cooler(True)
        return None

    def _ccd_cooler(self, vec, values):
        what = self._one_of(vec, values)
        if what is not None:
            self.c.set_cooler(what == "COOLER_ON")
        return None

    def _ccd_frame_type(self, vec, values):
        self._select(vec, values)
        return None

    def _ccd_controls(self, vec, values):
        if "Gain" in values:
            self.c.set_gain(int(self._num(vec, values, "Gain")))
        if "Offset" in values:
            self.c.set_offset(int(self._num(vec, values, "Offset")))
        return None

    def _upload_mode(self, vec, values):
        what = self._one_of(vec, values)
        if what not in (None, "UPLOAD_CLIENT"):
            raise E.InvalidValue("UPLOAD_MODE: the frames go to the client (UPLOAD_CLIENT); the bridge keeps no files")
        return None
