"""Guide a mount from an Alpaca camera's frames, PHD2-style: calibrate, guide, report the RMS.

Connects to an ASCOM Alpaca camera and telescope (the bridge's simulated guide camera is
camera 0 beside telescope 0 under `make sim`), selects the brightest unsaturated star,
calibrates (west/east, then north, steps of --calib-step-ms until the star moved
--calib-px pixels), then guides --frames exposures of --exposure seconds: the star's
offset from the lock position (pixels, centroided from the downloaded ImageBytes frame)
is turned into RA and Dec pulse durations (ms) through the calibration, scaled by the
aggressiveness, RA with hysteresis, both with a minimum move (pixels).  Reports the guided
RMS in arcsec (pixel scale = pixel size / --focal-mm) and writes a PHD2-format guide log
(--log FILE) that `python -m host.tools guidelog FILE` analyses.
The mount must be tracking (unparked).
"""

from __future__ import annotations

import sys
from dataclasses import asdict


def add_arguments(p) -> None:
    p.add_argument("--alpaca", default="127.0.0.1:11111", help="Alpaca server HOST:PORT (default 127.0.0.1:11111)")
    p.add_argument("--camera", type=int, default=0, help="Alpaca camera device number (default 0: the guide camera)")
    p.add_argument("--telescope", type=int, default=0, help="Alpaca telescope device number (default 0)")
    p.add_argument("--exposure", type=float, default=2.0, help="exposure, seconds (default 2)")
    p.add_argument("--frames", type=int, default=60, help="guide frames after calibration (default 60)")
    p.add_argument("--focal-mm", type=float, default=240.0,
                   help="guide scope focal length, mm, for the pixel scale (default 240)")
    p.add_argument("--calib-step-ms", type=int, default=1500, help="calibration pulse, ms (default 1500)")
    p.add_argument("--calib-px", type=float, default=20.0,
                   help="calibration distance, pixels of star motion per axis (default 20)")
    p.add_argument(
        "--aggressiveness", type=float, default=0.7, help="fraction of the offset corrected, 0..1 (default 0.7)"
    )
    p.add_argument("--hysteresis", type=float, default=0.1, help="RA hysteresis, 0..1 (default 0.1)")
    p.add_argument("--min-move", type=float, default=0.15, help="smallest corrected offset, pixels (default 0.15)")
    p.add_argument("--log", metavar="FILE", help="write a PHD2-format guide log here")


def run(a) -> dict:
    from alpaca.camera import Camera
    from alpaca.telescope import Telescope

    from host.guiding.loop import AlpacaGuider, GuideError, GuideSettings
    from host.wiring import WallClock
    if a.exposure <= 0 or a.frames < 1 or a.focal_mm <= 0 or a.calib_px <= 0 or a.calib_step_ms < 10:
        raise ValueError("--exposure, --frames, --focal-mm, --calib-px must be positive, --calib-step-ms >= 10")
    if not 0 < a.aggressiveness <= 1 or not 0 <= a.hysteresis < 1 or a.min_move < 0:
        raise ValueError("--aggressiveness 0..1 (not 0), --hysteresis 0..1 (not 1), --min-move >= 0")
    cam = Camera(a.alpaca, a.camera)
    tel = Telescope(a.alpaca, a.telescope)
    try:
        cam.Connected = True
        tel.Connected = True
        if not tel.Tracking:
            raise ValueError("the mount is not tracking: unpark it and switch tracking on first")
        s = GuideSettings(exposure_s=a.exposure, focal_mm=a.focal_mm, calib_step_ms=a.calib_step_ms,
                          calib_px=a.calib_px, ra_aggressiveness=a.aggressiveness, ra_hysteresis=a.hysteresis,
                          dec_aggressiveness=a.aggressiveness, min_move_px=a.min_move)
        g = AlpacaGuider(cam, tel, s, progress=lambda t: print(t, file=sys.stderr, flush=True), clock=WallClock())
        res = g.guide(a.frames)
    except GuideError as e:
        raise ValueError(f"guiding stopped: {e}") from None
    except OSError as e:
        raise OSError(f"Alpaca server {a.alpaca}: {e}") from None
    except Exception as e:                      # an Alpaca error the device reported (alpyca's classes)
        if type(e).__module__.startswith("alpaca"):
            raise ValueError(f"the Alpaca device refused: {type(e).__name__}: {e}") from None
        raise
    res["settings"] = asdict(s)
    if a.log:
        with open(a.log, "w") as f:
            f.write(g.phd2_log(cam.Name, tel.Name))
        res["log"] = a.log
    return res


def report(r: dict) -> str:
    c = r["calibration"]
    lines = [
        f'guided {r["frames"]} frames at {r["pixel_scale_arcsec"]:.2f}"/px:',
        f'  RMS RA {r["ra_rms_arcsec"]:.2f}", Dec {r["dec_rms_arcsec"]:.2f}", total {r["total_rms_arcsec"]:.2f}"',
        f"  calibration: RA at {c['ra_angle_deg']:.1f} deg, {c['ra_px_per_s']:.2f} px/s; "
        f"Dec at {c['dec_angle_deg']:.1f} deg, {c['dec_px_per_s']:.2f} px/s",
    ]
    if r.get("log"):
        lines.append(f"  guide log (PHD2 format): {r['log']}  ->  python -m host.tools guidelog {r['log']}")
    return "\n".join(lines)
