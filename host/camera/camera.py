"""A camera as every face sees it: its settings, their rules and its exposures, protocol-neutral.

Owns one camera's client-side state - binning (symmetric), subframe (binned pixels), gain, offset,
the sub-exposure, whether a client connected, the last exposure's start - and checks every value
the same way for every face (Alpaca's ICameraV3 in host/ascom_bridge/camera.py, INDI's CCD in
host/indi/ccd.py): a duration outside EXPOSURE_MIN_S..EXPOSURE_MAX_S, a bin beyond MAX_BIN, a
subframe outside the binned sensor, a setpoint outside -40..+40 C, a gain or offset outside its
range are E.InvalidValue; a second exposure while one runs, a pulse without an ST-4 port are
E.InvalidOperation. The driver (the camera itself: sim/camera.py SimCamera on the virtual
observatory) runs the exposure; this object is the only one that talks to it.
"""

from __future__ import annotations

import threading

from host.mount import errors as E

IDLE, WAITING, EXPOSING, READING, DOWNLOAD, ERROR = range(6)      # ASCOM's CameraStates numbers
EXPOSURE_MIN_S = 0.001
EXPOSURE_MAX_S = 3600.0
MAX_BIN = 4
GAIN_MAX = 300                 # 0.1 dB steps: electrons per ADU = base * 10**(-gain / 200)
OFFSET_MAX = 500               # ADU of bias
SETPOINT_C = (-40.0, 40.0)


class Camera:
    def __init__(self, driver, name: str, short_name: str = ""):
        """name: the camera's full name (Alpaca's device name); short_name: where a protocol wants a
        short one (INDI's device name), the full name if not given."""
        self.driver = driver
        self.name = name
        self.short_name = short_name or name
        self.connected = False
        self.lock = threading.RLock()
        m = driver.model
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
        self.exposures = 0             # exposures that ended with an image (the faces' new-frame count)

    @property
    def model(self):
        """The sensor and optics (sim/render.py CameraModel): size, pixels, scale, ADU range."""
        return self.driver.model

    @property
    def st4(self) -> bool:
        return self.driver.st4

    # ---- binning and subframe ----

    def set_bin(self, b: int, name: str = "Bin") -> None:
        if not 1 <= b <= MAX_BIN:
            raise E.InvalidValue(f"{name} = {b}: 1..{MAX_BIN} (MaxBin)")
        self.bin = b                   # symmetric binning: X and Y together

    def set_start(self, x: int | None = None, y: int | None = None) -> None:
        for name, v in (("StartX", x), ("StartY", y)):
            if v is not None and v < 0:
                raise E.InvalidValue(f"{name} = {v}: must be >= 0 (binned pixels)")
        self.start_x = self.start_x if x is None else x
        self.start_y = self.start_y if y is None else y

    def set_size(self, nx: int | None = None, ny: int | None = None) -> None:
        for name, v in (("NumX", nx), ("NumY", ny)):
            if v is not None and v < 1:
                raise E.InvalidValue(f"{name} = {v}: must be >= 1 (binned pixels)")
        self.num_x = self.num_x if nx is None else nx
        self.num_y = self.num_y if ny is None else ny

    def subframe(self) -> tuple[int, int, int, int]:
        m = self.model
        wx, wy = m.width // self.bin, m.height // self.bin
        if self.start_x + self.num_x > wx or self.start_y + self.num_y > wy:
            raise E.InvalidValue(f"subframe StartX {self.start_x} + NumX {self.num_x}, StartY {self.start_y} + "
                                 f"NumY {self.num_y} exceeds the sensor at bin {self.bin}: {wx} x {wy}")
        return self.start_x, self.start_y, self.num_x, self.num_y

    # ---- gain, offset, temperature ----

    def set_gain(self, g: int) -> None:
        if not 0 <= g <= GAIN_MAX:
            raise E.InvalidValue(f"Gain = {g}: 0..{GAIN_MAX} (0.1 dB)")
        self.gain = g
        self.model.gain_e_adu = self.base_gain * 10 ** (-g / 200)

    def set_offset(self, o: int) -> None:
        if not 0 <= o <= OFFSET_MAX:
            raise E.InvalidValue(f"Offset = {o}: 0..{OFFSET_MAX} ADU")
        self.offset = o
        self.model.offset_adu = o

    def set_setpoint(self, t_c: float) -> None:
        if not SETPOINT_C[0] <= t_c <= SETPOINT_C[1]:
            raise E.InvalidValue(f"SetCCDTemperature = {t_c}: -40..+40 C")
        self.driver.setpoint_c = t_c

    def set_cooler(self, on: bool) -> None:
        self.driver.cooler_on = bool(on)

    def temperatures(self) -> dict:
        d = self.driver
        return {"ccd_c": d.ccd_temp_c, "setpoint_c": d.setpoint_c, "heatsink_c": d.ambient_c,
                "cooler_on": d.cooler_on, "cooler_power": d.cooler_power}

    def set_sub_exposure(self, s: float) -> None:
        if not EXPOSURE_MIN_S <= s <= EXPOSURE_MAX_S:
            raise E.InvalidValue(f"SubExposureDuration = {s} s: {EXPOSURE_MIN_S}..{EXPOSURE_MAX_S} s")
        self.sub_exposure_s = s

    # ---- exposures ----

    def start_exposure(self, duration_s: float, light: bool = True) -> None:
        if not EXPOSURE_MIN_S <= duration_s <= EXPOSURE_MAX_S:
            raise E.InvalidValue(f"Duration = {duration_s} s out of range {EXPOSURE_MIN_S}..{EXPOSURE_MAX_S} s")
        if self.driver.state in (EXPOSING, READING):
            raise E.InvalidOperation("StartExposure: an exposure is already running (StopExposure or "
                                     "AbortExposure first)")
        sub = self.subframe()
        self.driver.start(duration_s, light, self.bin, sub)
        self.last_start = self.driver.utc_start

    def stop_exposure(self) -> None:
        self.driver.stop()

    def abort_exposure(self) -> None:
        self.driver.abort()

    def state(self) -> int:
        self.driver.poll()
        return self.driver.state

    def image_ready(self) -> bool:
        return self.driver.poll()

    def percent_completed(self) -> int:
        return self.driver.percent_completed()

    def image(self):
        if not self.driver.poll():
            raise E.InvalidOperation("ImageArray: no image ready (start an exposure and wait for ImageReady)")
        return self.driver.image()

    @property
    def last_duration_s(self) -> float | None:
        return self.driver.last_duration_s

    # ---- the ST-4 port ----

    def pulse_guide(self, direction: int, duration_ms: int) -> None:
        if not self.st4:
            raise E.InvalidOperation("PulseGuide: this camera has no ST-4 port connected (CanPulseGuide false)")
        if direction not in (0, 1, 2, 3):
            raise E.InvalidValue(f"PulseGuide Direction {direction}: 0 north, 1 south, 2 east, 3 west")
        if not 0 <= duration_ms <= 65535:
            raise E.InvalidValue(f"PulseGuide Duration {duration_ms} ms out of range 0..65535 ms")
        if duration_ms == 0:
            return
        err = self.driver.pulse_guide(direction, duration_ms)
        if err:
            from axis import codes as C
            raise E.InvalidOperation(f"PulseGuide through the ST-4 port refused: {C.ERR_NAMES[err]}")

    def is_pulse_guiding(self) -> bool:
        return self.driver.is_pulse_guiding() if self.st4 else False
