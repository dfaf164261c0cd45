"""Camera frames as FITS files: write one, expose one on an Alpaca camera, solve one.

Owns ``write_fits`` (an [x, y] array as a FITS image: NAXIS1 = x, so FITS pixel (i + 1, j + 1)
is our (i, j); header with the exposure, its mid-time, pixel size, focal length and the
mount's belief of the pointing as the hint), ``expose`` (one frame from an Alpaca camera
with its mid-exposure UTC) and ``solve_camera`` (expose, write, solve with the camera's
scale and saturation).  The workflows on a mount are in workflows.py.
"""

from __future__ import annotations

import datetime as dt
import os
import tempfile

import numpy as np

from host.platesolve.solver import Hint, NotSolved, Solution
from host.units import pixel_scale_arcsec


def write_fits(path: str, img: np.ndarray, exposure_s: float, mid_utc: dt.datetime, pixel_um: float,
               focal_mm: float, ra_hint_deg: float | None = None, dec_hint_deg: float | None = None,
               saturate_adu: float | None = None) -> str:
    fits_hdu(img, exposure_s, mid_utc, pixel_um, focal_mm, ra_hint_deg, dec_hint_deg,
             saturate_adu).writeto(path, overwrite=True)
    return path


def fits_hdu(img: np.ndarray, exposure_s: float, mid_utc: dt.datetime, pixel_um: float, focal_mm: float,
             ra_hint_deg: float | None = None, dec_hint_deg: float | None = None,
             saturate_adu: float | None = None, extra: dict | None = None):
    """A frame ([x, y] as the cameras give it) as a FITS primary HDU: rows are y. extra: more
    header cards, key -> value or (value, comment)."""
    from astropy.io import fits
    data = np.ascontiguousarray(np.asarray(img).T)
    if data.min() >= 0 and data.max() <= 65535:
        data = data.astype(np.uint16)
    else:
        data = data.astype(np.int32)
    h = fits.PrimaryHDU(data).header
    h["EXPTIME"] = (float(exposure_s), "s")
    h["DATE-OBS"] = (mid_utc.astimezone(dt.UTC).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3], "UTC, mid-exposure")
    h["XPIXSZ"] = (float(pixel_um), "um")
    h["YPIXSZ"] = (float(pixel_um), "um")
    h["FOCALLEN"] = (float(focal_mm), "mm")
    if saturate_adu is not None:
        h["SATURATE"] = (float(saturate_adu), "ADU, where the pixels saturate")
    if ra_hint_deg is not None:
        h["RA"] = (float(ra_hint_deg), "deg, the mount's belief (apparent)")
        h["DEC"] = (float(dec_hint_deg), "deg")
    for k, v in (extra or {}).items():
        h[k] = v
    return fits.PrimaryHDU(data, header=h)


def expose(camera, seconds: float, *, clock, timeout_s: float = 120.0) -> tuple[np.ndarray, dt.datetime]:
    """One light frame; returns the image [x, y] and its mid-exposure UTC.  clock: monotonic() and
    sleep() (host/wiring.py) for the wait."""
    camera.StartExposure(seconds, True)
    t_end = clock.monotonic() + timeout_s
    while not camera.ImageReady:
        if clock.monotonic() > t_end:
            raise NotSolved(f"no image within {timeout_s:g} s of the exposure's start")
        clock.sleep(0.02)
    img = np.asarray(camera.ImageArray, dtype=np.int64)
    start = dt.datetime.fromisoformat(camera.LastExposureStartTime).replace(tzinfo=dt.UTC)
    return img, start + dt.timedelta(seconds=camera.LastExposureDuration / 2)


def solve_camera(camera, solver, focal_mm: float, exposure_s: float, near: tuple[float, float] | None = None,
                 *, clock, radius_deg: float = 5.0, scale_tolerance: float = 0.1, timeout_s: float = 30.0,
                 keep: str | None = None) -> Solution:
    """Expose, write FITS, solve with the scale from the camera and focal_mm (+- scale_tolerance) and an
    optional position hint near = (RA h, Dec deg), apparent."""
    img, mid = expose(camera, exposure_s, clock=clock)
    scale = pixel_scale_arcsec(camera.PixelSizeX, focal_mm, camera.BinX)
    hint = Hint(scale * (1 - scale_tolerance), scale * (1 + scale_tolerance), timeout_s=timeout_s,
                saturation_adu=0.9 * min(camera.MaxADU, camera.FullWellCapacity / camera.ElectronsPerADU))
    ra_hint = dec_hint = None
    if near is not None:
        from host.platesolve.solver import apparent_to_icrs
        ra_hint, dec_hint = apparent_to_icrs(near[0] * 15, near[1], mid)
        hint.ra_deg, hint.dec_deg, hint.radius_deg = ra_hint, dec_hint, radius_deg
    d = keep or tempfile.mkdtemp(prefix="skyaxis-frame-")
    path = write_fits(os.path.join(d, "frame.fits"), img, camera.LastExposureDuration, mid, camera.PixelSizeX,
                      focal_mm, near[0] * 15 if near else None, near[1] if near else None)
    try:
        return solver.solve(path, hint, mid)
    finally:
        if keep is None:
            os.unlink(path)
            os.rmdir(d)
