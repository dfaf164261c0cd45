"""A PHD2-style guider on an ASCOM Alpaca camera and an Alpaca mount, from real pixels.

Owns the loop a guiding program runs (PHD2's defaults where it has them):

  1. select   expose, detect the stars, take the brightest unsaturated one with a
              clear box around it away from the edges;
  2. calibrate  pulse west in steps until the star has moved ``calib_px`` pixels (at
              most 12 steps), back east the same; clear the Dec backlash with north
              pulses, then north steps the same way: the camera's RA and Dec directions
              and rates (px per ms of pulse) -- a 2 x 2 matrix, whatever the camera's
              angle or the mirror image;
  3. guide    each frame: the star's offset from the lock position in pixels, through
              the inverse matrix into ms of west and north, a correction of
              aggressiveness x that (RA with hysteresis, Dec with a minimum move),
              at most ``max_pulse_ms``, sent with PulseGuide (RA and Dec pulses both;
              the mount may run them at once);
  4. report   RA and Dec RMS of the measured offsets, arcsec (pixel scale from the
              camera's pixel size and ``focal_mm``), and a guide log in PHD2's format
              (``python -m host.tools guidelog`` reads it).

Frames are waited for by ImageReady and downloaded with ImageBytes (alpyca); after the
star is chosen on a full frame, only a subframe of four search radii around it is read
(PHD2's "use subframes"), re-centred on the star every frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from host.guiding.stars import Star, centroid, detect
from host.units import pixel_scale_arcsec

WEST, EAST, NORTH, SOUTH = 3, 2, 0, 1


@dataclass
class GuideSettings:
    exposure_s: float = 2.0
    focal_mm: float = 240.0
    calib_step_ms: int = 1500
    calib_px: float = 20.0
    ra_aggressiveness: float = 0.7
    ra_hysteresis: float = 0.1
    dec_aggressiveness: float = 0.7
    min_move_px: float = 0.15
    max_pulse_ms: int = 2500
    search_px: int = 15
    timeout_s: float = 60.0


@dataclass
class Calibration:
    ra_px_per_ms: tuple[float, float]        # star motion on the sensor per ms of WEST pulse
    dec_px_per_ms: tuple[float, float]       # ... per ms of NORTH pulse
    steps: list = field(default_factory=list)

    def to_ms(self, dx: float, dy: float) -> tuple[float, float]:
        """An offset (px) -> (ms of west, ms of north) pulses that would have caused it."""
        m = np.array([[self.ra_px_per_ms[0], self.dec_px_per_ms[0]], [self.ra_px_per_ms[1], self.dec_px_per_ms[1]]])
        w, n = np.linalg.solve(m, np.array([dx, dy]))
        return float(w), float(n)

    def angle_deg(self, which: str) -> float:
        v = self.ra_px_per_ms if which == "ra" else self.dec_px_per_ms
        return math.degrees(math.atan2(v[1], v[0]))


class GuideError(RuntimeError):
    """The guider cannot go on (no star, lost star, calibration failed), with the reason."""


class AlpacaGuider:
    def __init__(self, camera, telescope, settings: GuideSettings | None = None,
                 progress: Callable[[str], None] = lambda s: None, *, clock, on_camera: bool = False):
        self.cam = camera
        self.tel = telescope
        # PHD2's "On-camera" mount: the pulses go out of the camera's ST-4 port (a cable to the
        # mount's ST-4 socket), not to the mount's PulseGuide; the same Alpaca calls on the camera
        self.port = camera if on_camera else telescope
        self.s = settings or GuideSettings()
        self.progress = progress
        self.clock = clock                  # monotonic(), sleep(), utc(): handed in (host/wiring.py)
        self.sleep = clock.sleep
        self.scale = pixel_scale_arcsec(camera.PixelSizeX, self.s.focal_mm, camera.BinX)
        self.cal: Calibration | None = None
        self.lock: tuple[float, float] | None = None
        self.rows: list[dict] = []
        self.t0 = self.clock.monotonic()
        self._prev_ra_ms = 0.0
        b = camera.BinX
        self._size = (camera.CameraXSize // b, camera.CameraYSize // b)
        # a star whose peak reaches 90 % of what the sensor can hold is saturated (flat-topped)
        self.saturation = 0.9 * min(camera.MaxADU, camera.FullWellCapacity / camera.ElectronsPerADU)
        self._sub = (camera.StartX, camera.StartY, camera.NumX, camera.NumY)
        self.origin = (0, 0)

    # ---- frames ----

    def _window(self, near: tuple[float, float] | None) -> tuple[int, int]:
        """Full frame (near None) or a subframe of 4 search radii around near, as PHD2's subframes;
        returns its origin."""
        cam = self.cam
        wx, wy = self._size
        if near is None:
            sub = (0, 0, wx, wy)
        else:
            n = 4 * self.s.search_px
            x0 = int(min(max(0, round(near[0]) - n // 2), wx - n))
            y0 = int(min(max(0, round(near[1]) - n // 2), wy - n))
            sub = (x0, y0, n, n)
        if sub != self._sub:
            # shrink before moving, so that no intermediate window leaves the sensor
            cam.NumX, cam.NumY = min(sub[2], self._sub[2]), min(sub[3], self._sub[3])
            cam.StartX, cam.StartY = sub[0], sub[1]
            cam.NumX, cam.NumY = sub[2], sub[3]
            self._sub = sub
        return sub[0], sub[1]

    def frame(self, near: tuple[float, float] | None = None) -> np.ndarray:
        """One exposure: the full frame, or the subframe around near (then star coordinates in the
        returned array are offset by self.origin)."""
        self.origin = self._window(near)
        self.cam.StartExposure(self.s.exposure_s, True)
        t_end = self.clock.monotonic() + self.s.timeout_s
        while not self.cam.ImageReady:
            if self.clock.monotonic() > t_end:
                raise GuideError(f"no image within {self.s.timeout_s:g} s of the exposure's start")
            self.sleep(0.02)
        return np.asarray(self.cam.ImageArray, dtype=np.int64)

    def select(self, img: np.ndarray) -> Star:
        """Auto-select as PHD2 does: the brightest isolated, unsaturated star that PHD2's own star
        rules accept (host/guiding/phd2_rules.py: HFD >= 1.5 px, SNR, no hot pixel), its peak
        found in the frame's 3x3 median (two hot pixels 6 px apart had passed for a wide star:
        calibration then 'moved' a star fixed on the chip)."""
        from host.guiding import phd2_rules
        stars = detect(img, edge=3 * self.s.search_px, saturation=self.saturation, median3=True)
        rejected = 0
        for st in stars:
            if st.saturated or st.snr < 20:
                continue
            if not all(math.hypot(o.x - st.x, o.y - st.y) > 2 * self.s.search_px for o in stars if o is not st):
                continue
            f = phd2_rules.find(img, int(round(st.x)), int(round(st.y)), search_px=5)
            if f is None or f.result != "ok":
                rejected += 1
                continue
            return st
        raise GuideError(f"no usable guide star among {len(stars)} detected (saturated, faint or crowded; "
                         f"{rejected} refused by PHD2's star rules, e.g. HFD below {phd2_rules.MIN_HFD_PX} px)")

    def _find(self, near: tuple[float, float]) -> Star:
        """Expose the subframe around near and centroid the star there (full-frame pixels)."""
        img = self.frame(near)
        ox, oy = self.origin
        st = centroid(img, near[0] - ox, near[1] - oy, radius=self.s.search_px, saturation=self.saturation)
        if st is not None:
            st.x += ox
            st.y += oy
        if st is None or math.hypot(st.x - near[0], st.y - near[1]) > self.s.search_px:
            raise GuideError(f"star lost near ({near[0]:.1f}, {near[1]:.1f}) px")
        return st

    def _pulse(self, direction: int, ms: int) -> None:
        if ms <= 0:
            return
        from alpaca.telescope import GuideDirections
        self.port.PulseGuide(GuideDirections(direction), int(ms))

    def _wait_pulses(self) -> None:
        t_end = self.clock.monotonic() + self.s.timeout_s
        while self.port.IsPulseGuiding:
            if self.clock.monotonic() > t_end:
                raise GuideError("the mount still pulse-guides long after the pulse")
            self.sleep(0.01)

    # ---- calibration ----

    def _calibrate_axis(self, star: Star, forward: int, back: int | None) -> tuple[tuple[float, float], Star, list]:
        start = (star.x, star.y)
        pos = start
        steps = []
        n = 0
        while math.hypot(pos[0] - start[0], pos[1] - start[1]) < self.s.calib_px:
            if n >= 12:
                raise GuideError(
                    f"calibration: the star moved only {math.hypot(pos[0] - start[0], pos[1] - start[1]):.1f}"
                    f" px in 12 steps of {self.s.calib_step_ms} ms (guide rate too low, or the mount"
                    " does not move)"
                )
            self._pulse(forward, self.s.calib_step_ms)
            self._wait_pulses()
            st = self._find(pos)
            pos = (st.x, st.y)
            n += 1
            steps.append((forward, n, pos[0] - start[0], pos[1] - start[1]))
            self.progress(f"calibration {'west' if forward == WEST else 'north'} step {n}: "
                          f"{math.hypot(pos[0] - start[0], pos[1] - start[1]):.1f} px")
        ms = n * self.s.calib_step_ms
        vec = ((pos[0] - start[0]) / ms, (pos[1] - start[1]) / ms)
        if back is not None:
            for _ in range(n):
                self._pulse(back, self.s.calib_step_ms)
                self._wait_pulses()
            st = self._find((start[0], start[1]))
        else:
            st = self._find(pos)
        return vec, st, steps

    def calibrate(self) -> Calibration:
        img = self.frame()
        star = self.select(img)
        self.progress(f"guide star at ({star.x:.1f}, {star.y:.1f}) px, SNR {star.snr:.0f}")
        ra, star, st1 = self._calibrate_axis(star, WEST, EAST)
        # clear the Dec backlash before measuring (PHD2 does the same)
        for _ in range(3):
            self._pulse(NORTH, self.s.calib_step_ms)
            self._wait_pulses()
        star = self._find((star.x, star.y))
        dec, star, st2 = self._calibrate_axis(star, NORTH, None)
        cross = ra[0] * dec[1] - ra[1] * dec[0]
        ortho = abs(math.degrees(math.asin(max(-1.0, min(1.0, cross / (math.hypot(*ra) * math.hypot(*dec)))))))
        if ortho < 60:
            raise GuideError(f"calibration: RA and Dec directions only {ortho:.0f} deg apart (need ~90)")
        self.cal = Calibration(ra, dec, st1 + st2)
        self.lock = (star.x, star.y)
        return self.cal

    # ---- guiding ----

    def step(self, n: int) -> dict:
        st = self._find(self.lock)
        dx, dy = st.x - self.lock[0], st.y - self.lock[1]
        w_ms, n_ms = self.cal.to_ms(dx, dy)        # the pulses that would have caused the offset
        c = self.cal
        ra_px = w_ms * math.hypot(*c.ra_px_per_ms)
        dec_px = n_ms * math.hypot(*c.dec_px_per_ms)
        # RA: hysteresis filter; Dec: plain aggressiveness; both with a minimum move
        ra_cmd = (1 - self.s.ra_hysteresis) * self.s.ra_aggressiveness * w_ms + self.s.ra_hysteresis * self._prev_ra_ms
        self._prev_ra_ms = ra_cmd
        dec_cmd = self.s.dec_aggressiveness * n_ms
        if abs(ra_px) < self.s.min_move_px:
            ra_cmd = 0.0
        if abs(dec_px) < self.s.min_move_px:
            dec_cmd = 0.0
        ra_ms = int(min(self.s.max_pulse_ms, round(abs(ra_cmd))))
        dec_ms = int(min(self.s.max_pulse_ms, round(abs(dec_cmd))))
        ra_dir = EAST if ra_cmd > 0 else WEST          # an offset caused by west motion is undone by east
        dec_dir = SOUTH if dec_cmd > 0 else NORTH
        self._pulse(ra_dir, ra_ms)
        self._pulse(dec_dir, dec_ms)
        self._wait_pulses()
        row = {"frame": n, "time_s": self.clock.monotonic() - self.t0, "dx": dx, "dy": dy, "ra_px": ra_px,
               "dec_px": dec_px, "ra_ms": ra_ms, "ra_dir": "E" if ra_dir == EAST else "W", "dec_ms": dec_ms,
               "dec_dir": "S" if dec_dir == SOUTH else "N", "mass": st.flux, "snr": st.snr}
        self.rows.append(row)
        return row

    def guide(self, frames: int) -> dict:
        if self.cal is None:
            self.calibrate()
        self.t0 = self.clock.monotonic()
        self.rows = []
        try:
            for n in range(1, frames + 1):
                r = self.step(n)
                self.progress(f"frame {n}/{frames}: RA {r['ra_px'] * self.scale:+.2f}\" "
                              f"Dec {r['dec_px'] * self.scale:+.2f}\" -> {r['ra_dir']}{r['ra_ms']} "
                              f"{r['dec_dir']}{r['dec_ms']} ms")
        finally:
            self._window(None)                  # leave the camera on its full frame
        return self.summary()

    def summary(self) -> dict:
        ra = np.array([r["ra_px"] for r in self.rows]) * self.scale
        dec = np.array([r["dec_px"] for r in self.rows]) * self.scale
        # RMS as PHD2 reports it: the standard deviation about the mean; about zero (the lock) beside it
        rms = lambda a: float(np.std(a)) if len(a) else float("nan")             # noqa: E731  (a one-line local helper)
        rms0 = lambda a: float(np.sqrt(np.mean(a * a))) if len(a) else float("nan")  # noqa: E731  (a one-line local helper)
        c = self.cal
        return {"frames": len(self.rows), "pixel_scale_arcsec": self.scale,
                "ra_rms_arcsec": rms(ra), "dec_rms_arcsec": rms(dec),
                "total_rms_arcsec": float(np.hypot(rms(ra), rms(dec))) if len(ra) else float("nan"),
                "ra_rms0_arcsec": rms0(ra), "dec_rms0_arcsec": rms0(dec),
                "calibration": {"ra_angle_deg": c.angle_deg("ra"), "dec_angle_deg": c.angle_deg("dec"),
                                "ra_px_per_s": 1000 * math.hypot(*c.ra_px_per_ms),
                                "dec_px_per_s": 1000 * math.hypot(*c.dec_px_per_ms)},
                "lock": self.lock}

    def phd2_log(self, camera_name: str = "Alpaca camera", mount_name: str = "Alpaca mount") -> str:
        """The guiding run as a PHD2 guide log (the columns PHD2 2.6 writes)."""
        now = self.clock.utc().astimezone().strftime("%Y-%m-%d %H:%M:%S")
        c = self.cal
        lines = [f"PHD2 version skyaxis-guide, Log version 2.5. Log enabled at {now}", "",
                 f"Guiding Begins at {now}",
                 f"Pixel scale = {self.scale:.2f} arc-sec/px, Binning = 1, Focal length = {self.s.focal_mm:g} mm",
                 f"Camera = {camera_name}", f"Exposure = {int(self.s.exposure_s * 1000)} ms",
                 f"Mount = {mount_name},  connected, guiding enabled, xAngle = {c.angle_deg('ra'):.1f}, "
                 f"xRate = {math.hypot(*c.ra_px_per_ms):.3f}, yAngle = {c.angle_deg('dec'):.1f}, "
                 f"yRate = {math.hypot(*c.dec_px_per_ms):.3f}, parity = +/+, ",
                 f"X guide algorithm = Hysteresis, Hysteresis = {self.s.ra_hysteresis:.3f}, "
                 f"Aggression = {self.s.ra_aggressiveness:.3f}, Minimum move = {self.s.min_move_px:.3f}",
                 f"Lock position = {self.lock[0]:.3f}, {self.lock[1]:.3f}",
                 "Frame,Time,mount,dx,dy,RARawDistance,DECRawDistance,RAGuideDistance,DECGuideDistance,"
                 "RADuration,RADirection,DECDuration,DECDirection,XStep,YStep,StarMass,SNR,ErrorCode"]
        for r in self.rows:
            # PHD2's sign: a raw distance answered by an east (south) pulse is negative
            ra, dec = -r["ra_px"], -r["dec_px"]
            lines.append(f"{r['frame']},{r['time_s']:.3f},\"Mount\",{r['dx']:.3f},{r['dy']:.3f},{ra:.3f},"
                         f"{dec:.3f},{ra:.3f},{dec:.3f},{r['ra_ms']},{r['ra_dir']},"
                         f"{r['dec_ms']},{r['dec_dir']},,,{r['mass']:.0f},{r['snr']:.2f},0")
        lines += [f"Guiding Ends at {self.clock.utc().astimezone().strftime('%Y-%m-%d %H:%M:%S')}", ""]
        return "\n".join(lines)
