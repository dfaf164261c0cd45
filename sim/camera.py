"""A camera on the simulated telescope: exposures in simulated time, rendered from the true pointing.

Owns one simulated camera body: its exposure state (idle, exposing, reading,
error), the pointing samples taken during an exposure, its cooler, and its
on-camera ST-4 guide port.  Every control tick of the virtual board
(``board.observers``) an exposing camera records the true axis angles (the
servo model's: periodic error, backlash, servo lag, guide pulses, slews); the
frame is rendered (sim/render.py) when the exposure has ended, from at most
48 of those samples converted to the true sky (sim/sky.py ``tube_apparent``,
the real air, the mount's true errors) with the sensor's position angle taken
from the same geometry: +y points where the second axis turns (Dec axis on an
equatorial mount, altitude on an alt-az one).

The Alpaca face (host/ascom_bridge/camera.py) drives this through
``start``/``stop``/``abort``/``poll``/``image`` and reads its properties; the
ST-4 port (``pulse_guide``) pulls the board's ST-4 input pins low for the pulse's
time, in the axes' own sense, as a guide cable from a camera to a mount's ST-4
socket does: nothing reaches the firmware but the pins.
"""

from __future__ import annotations

import datetime as dt
import math
import threading

import numpy as np
from axis import codes as C

from host.camera.camera import ERROR, EXPOSING, IDLE, READING
from sim.render import CameraModel, render

# ASCOM guide direction -> the ST-4 line the camera's relay closes (regmap.INP_ST4_* bit numbers):
# north Dec+, south Dec-, east RA-, west RA+
_ST4_PIN = {0: 2, 1: 3, 2: 1, 3: 0}

MAX_SAMPLES = 48
AS2R = math.pi / (180 * 3600)


def guide_camera() -> CameraModel:
    """The default guide camera: 1280 x 960, 3.75 um pixels, 240 mm focal length (3.22"/px, 69' x 52')."""
    return CameraModel()


def finder_camera() -> CameraModel:
    """The finder for plate solving: 1280 x 960, 3.75 um, 55 mm lens (14.1"/px, 5.0 x 3.75 deg),
    the real catalogue only (about a hundred stars a field)."""
    return CameraModel(
        name="finder camera",
        focal_mm=55.0,
        aperture_mm=25.0,
        seeing_fwhm_arcsec=35.0,
        focus_offset_mm=0.0,
        limit_mag=10.5,
        synthetic=False,
        sky_mag_arcsec2=20.0,
        seed=12,
    )


def stare_camera() -> CameraModel:
    """The main camera for frame series (seed 002 P2-8/P2-9): 1024 x 1024, 13 um pixels at the
    telescope's 4 m focus (0.67"/px, an 11.4' field), 0.5 m aperture, 2" seeing, stars to 15th mag;
    each star's image moves on its own by 0.35" RMS in 2 s (0.064" in 60 s): differential image
    motion over the field, what limits astrometry against an exact (Gaia-like) catalogue."""
    return CameraModel(name="main camera", width=1024, height=1024, pixel_um=13.0, focal_mm=4000.0,
                       aperture_mm=500.0, seeing_fwhm_arcsec=2.0, focus_offset_mm=0.0, read_noise_e=6.0,
                       gain_e_adu=2.0, full_well_e=100000.0, limit_mag=15.0, sky_mag_arcsec2=20.5,
                       jitter_arcsec_2s=0.3, differential_jitter_arcsec_2s=0.35, seed=21)


class SimCamera:
    def __init__(self, server, sky, model: CameraModel, utc_now, st4: bool = True, seed: int = 5):
        """server: the VirtualBoardServer (its board and lock); sky: sim.sky.Sky of that mount;
        utc_now: the simulated UTC (the bridge's clock)."""
        self.srv = server
        self.board = server.board
        self.sky = sky
        self.model = model
        self.utc_now = utc_now
        self.st4 = st4
        self.rng = np.random.default_rng(seed)
        self.lock = threading.Lock()
        self.state = IDLE
        self.samples: list[tuple[int, float, float]] = []
        self.t_start_us = 0
        self.t_end_us = 0
        self.utc_start: dt.datetime | None = None
        self.light = True
        self.bin = 1
        self.sub = (0, 0, model.width, model.height)
        self.frame: np.ndarray | None = None
        self.last_pointing: list = []
        self.last_duration_s: float | None = None
        self.ccd_temp_c = 20.0
        self.ambient_c = 20.0
        self.setpoint_c = 20.0
        self.cooler_on = False
        self._last_us = self.board.clock.t_us
        self.board.observers.append(self._tick)

    # ---- simulated time (runs inside the board's tick, under the server's lock) ----

    def _tick(self, b) -> None:
        now = b.clock.t_us
        dt_s = (now - self._last_us) / 1e6
        self._last_us = now
        if dt_s > 0:
            goal = self.setpoint_c if self.cooler_on else self.ambient_c
            goal = max(goal, self.ambient_c - 35.0)
            step = min(abs(goal - self.ccd_temp_c), 1.0 * dt_s)
            self.ccd_temp_c += math.copysign(step, goal - self.ccd_temp_c)
        if self.state == EXPOSING:
            self.samples.append((now, b.true_angle_arcsec("ra"), b.true_angle_arcsec("dec")))
            if now >= self.t_end_us:
                self.state = READING

    @property
    def cooler_power(self) -> float:
        if not self.cooler_on:
            return 0.0
        return max(0.0, min(100.0, (self.ambient_c - self.ccd_temp_c) / 35.0 * 100.0 + 5.0))

    # ---- exposure control (the Alpaca face's threads) ----

    def start(self, duration_s: float, light: bool, bin_xy: int, sub: tuple[int, int, int, int]) -> None:
        with self.srv.lock:
            now = self.board.clock.t_us
            self.samples = [(now, self.board.true_angle_arcsec("ra"), self.board.true_angle_arcsec("dec"))]
            self.t_start_us = now
            self.t_end_us = now + int(round(duration_s * 1e6))
            self.utc_start = self.utc_now()
            self.light, self.bin, self.sub = light, bin_xy, sub
            self.frame = None
            self.state = EXPOSING if duration_s > 0 else READING

    def stop(self) -> None:
        """End the exposure now; the frame holds what was collected."""
        with self.srv.lock:
            if self.state == EXPOSING:
                self.t_end_us = self.board.clock.t_us
                self.state = READING

    def abort(self) -> None:
        with self.srv.lock:
            if self.state in (EXPOSING, READING):
                self.state = IDLE
                self.frame = None

    def poll(self) -> bool:
        """Is the frame ready?  Renders it once the exposure has ended."""
        with self.lock:
            if self.state == READING and self.frame is None:
                self._render()
            return self.frame is not None

    def image(self) -> np.ndarray | None:
        return self.frame

    def percent_completed(self) -> int:
        if self.state != EXPOSING:
            return 100 if self.frame is not None else 0
        span = max(1, self.t_end_us - self.t_start_us)
        return int(min(100, 100 * (self.board.clock.t_us - self.t_start_us) / span))

    def _render(self) -> None:
        with self.srv.lock:
            samples = [s for s in self.samples if s[0] <= self.t_end_us]
            t_start, t_end = self.t_start_us, self.t_end_us
            utc0 = self.utc_start
            refs = [getattr(self.board, f"{n}_sim").profile["ref_angle_mdeg"] * 3.6 for n in ("ra", "dec")]
        exposure = (t_end - t_start) / 1e6
        if len(samples) > MAX_SAMPLES:
            idx = np.linspace(0, len(samples) - 1, MAX_SAMPLES).round().astype(int)
            samples = [samples[i] for i in idx]
        sky = []
        for t_us, a1, a2 in samples:
            when = utc0 + dt.timedelta(microseconds=t_us - t_start)
            r1, r2 = (refs[0] + a1) * AS2R, (refs[1] + a2) * AS2R
            ra, dec = self.sky.tube_apparent(r1, r2, when)
            ra_u, dec_u = self.sky.tube_apparent(r1, r2 + 60 * AS2R, when)     # where +y points
            pa = math.atan2(math.sin(ra_u - ra) * math.cos(dec_u),
                            math.cos(dec) * math.sin(dec_u) - math.sin(dec) * math.cos(dec_u) * math.cos(ra_u - ra))
            sky.append((ra, dec, pa))
        m = self.model
        dark = m.dark_e_s
        try:
            m.dark_e_s = dark * 2 ** ((self.ccd_temp_c - 20.0) / 6.0)     # dark current halves every 6 C
            mid = utc0 + dt.timedelta(seconds=exposure / 2)
            self.frame = render(m, sky, exposure, mid, self.bin, self.sub, self.light, self.rng)
            self.last_pointing = sky          # the truth the frame shows: (ra, dec, pa) samples, apparent
        except Exception:
            self.state = ERROR
            raise
        finally:
            m.dark_e_s = dark
        self.last_duration_s = exposure
        self.state = IDLE

    # ---- the ST-4 port ----

    def pulse_guide(self, direction: int, duration_ms: int) -> int:
        """Direction 0 N (+Dec axis), 1 S, 2 E (-RA axis), 3 W (+RA axis): the camera's relay pulls
        that ST-4 line low for duration_ms, on the board's ST-4 input pins (sim/hal.py
        SimOperatorIo; the firmware samples them each tick, firmware/guide/inputs.py)."""
        if direction not in _ST4_PIN or not 1 <= duration_ms <= 65535:
            return C.ERR_RANGE
        with self.srv.lock:
            self.board.operator_io.press(_ST4_PIN[direction], duration_ms * 1000)
        return C.OK

    def is_pulse_guiding(self) -> bool:
        """The camera's own ST-4 relays still closed (what an ASCOM camera reports)."""
        with self.srv.lock:
            io = self.board.operator_io
            return any(io.is_pressed(b) for b in _ST4_PIN.values())


def sim_cameras(server, sky, utc_now, st4: bool = True, guide_optics: dict | None = None):
    """The cameras of the virtual observatory as domains every face shares (host/camera): 0 the
    guide camera, 1 the finder. guide_optics: CameraModel fields for the guide camera
    (seeing_fwhm_arcsec, focus_offset_mm, aperture_mm, focal_mm, aberration_fwhm_arcsec), from the
    command line."""
    from dataclasses import replace

    from host.camera.camera import Camera
    guide = replace(guide_camera(), **(guide_optics or {}))
    return [Camera(SimCamera(server, sky, guide, utc_now, st4=st4, seed=5),
                   "skyaxis guide camera (simulated)", "skyaxis guide camera"),
            Camera(SimCamera(server, sky, finder_camera(), utc_now, st4=False, seed=6),
                   "skyaxis finder camera (simulated)", "skyaxis finder")]
