"""Drift-scan (TDI) line rate: clock the CCD rows at the speed the sky drifts across it (seed 002 P2-8).

With the telescope standing still, a star crosses the focal plane at
v = omega * cos(Dec) * f (omega = 15.0411"/s, the sidereal rate; f = focal
length); the charge must be shifted along the columns at the same speed, one
row (pixel) every pixel / v.  The rows must run east-west (columns along RA).
The exposure of each star is the time it takes to cross the chip's rows.
For a moving object give its own rate (arcsec/s along the columns).
"""

from __future__ import annotations

import math

from host.units import SIDEREAL_ARCSEC_S, pixel_scale_arcsec


def add_arguments(p) -> None:
    p.add_argument("--pixel-um", type=float, required=True, help="pixel size along the columns, micrometres")
    p.add_argument("--focal-mm", type=float, required=True, help="focal length, millimetres")
    p.add_argument("--dec", type=float, required=True, help="declination of the strip, degrees")
    p.add_argument("--rows", type=int, default=1024, help="rows along the drift direction (for the exposure)")
    p.add_argument("--rate", type=float, help="drift rate on the sky, arcsec/s along RA (default: sidereal)")


def run(a) -> dict:
    if a.pixel_um <= 0 or a.focal_mm <= 0 or a.rows <= 0:
        raise ValueError("--pixel-um, --focal-mm and --rows must be positive")
    if not -90 < a.dec < 90:
        raise ValueError("--dec must be between -90 and 90 degrees (open): at the pole nothing drifts")
    scale = pixel_scale_arcsec(a.pixel_um, a.focal_mm)                # arcsec per pixel
    rate = a.rate if a.rate is not None else SIDEREAL_ARCSEC_S * math.cos(math.radians(a.dec))
    if rate <= 0:
        raise ValueError("the drift rate must be positive")
    line_hz = rate / scale
    return {"pixel_scale_arcsec": scale, "drift_arcsec_s": rate, "image_speed_um_s": rate / scale * a.pixel_um,
            "line_rate_hz": line_hz, "line_period_ms": 1000 / line_hz, "exposure_s": a.rows / line_hz}


def report(r: dict) -> str:
    return "\n".join([
        "Drift scan (TDI), seed 002 P2-8",
        f"  pixel scale     {r['pixel_scale_arcsec']:.4f}\"/px",
        f"  drift on sky    {r['drift_arcsec_s']:.4f}\"/s  (image {r['image_speed_um_s']:.2f} um/s)",
        f"  line rate       {r['line_rate_hz']:.4f} rows/s  (one row every {r['line_period_ms']:.3f} ms)",
        f"  exposure        {r['exposure_s']:.2f} s per star (crossing the rows)"])
