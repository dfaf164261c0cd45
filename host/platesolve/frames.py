"""Camera frames as FITS files, and the workflows that solve them on a mount (seed 000 §5.2-5.4).

Owns: ``write_fits`` (an [x, y] array as a FITS image: NAXIS1 = x, so FITS pixel (i + 1, j + 1)
is our (i, j); header with the exposure, its mid-time, pixel size, focal length and the
mount's belief of the pointing as the hint), ``expose`` (one frame from an Alpaca camera
with its mid-exposure UTC), ``solve_camera`` (expose, write, solve), ``solve_and_sync``
and ``center`` -- seed 000 §5.4's automatic correction: slew, solve, and while the solved
place is more than the tolerance from the target, Sync on the solved place and slew again.
A frame that does not solve changes nothing: no Sync, no model point, no slew.
"""

from __future__ import annotations

import datetime as dt
import math
import os
import tempfile
import time
from typing import Callable, Optional

import numpy as np

from host.platesolve.solver import Hint, NotSolved, Solution


def write_fits(path: str, img: np.ndarray, exposure_s: float, mid_utc: dt.datetime, pixel_um: float,
               focal_mm: float, ra_hint_deg: Optional[float] = None, dec_hint_deg: Optional[float] = None) -> str:
    from astropy.io import fits
    data = np.ascontiguousarray(np.asarray(img).T)
    if data.min() >= 0 and data.max() <= 65535:
        data = data.astype(np.uint16)
    else:
        data = data.astype(np.int32)
    h = fits.PrimaryHDU(data).header
    h["EXPTIME"] = (float(exposure_s), "s")
    h["DATE-OBS"] = (mid_utc.astimezone(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3], "UTC, mid-exposure")
    h["XPIXSZ"] = (float(pixel_um), "um")
    h["YPIXSZ"] = (float(pixel_um), "um")
    h["FOCALLEN"] = (float(focal_mm), "mm")
    if ra_hint_deg is not None:
        h["RA"] = (float(ra_hint_deg), "deg, the mount's belief (apparent)")
        h["DEC"] = (float(dec_hint_deg), "deg")
    fits.PrimaryHDU(data, header=h).writeto(path, overwrite=True)
    return path


def expose(camera, seconds: float, timeout_s: float = 120.0, sleep=time.sleep) -> tuple[np.ndarray, dt.datetime]:
    """One light frame; returns the image [x, y] and its mid-exposure UTC."""
    camera.StartExposure(seconds, True)
    t_end = time.monotonic() + timeout_s
    while not camera.ImageReady:
        if time.monotonic() > t_end:
            raise NotSolved(f"no image within {timeout_s:g} s of the exposure's start")
        sleep(0.02)
    img = np.asarray(camera.ImageArray, dtype=np.int64)
    start = dt.datetime.fromisoformat(camera.LastExposureStartTime).replace(tzinfo=dt.timezone.utc)
    return img, start + dt.timedelta(seconds=camera.LastExposureDuration / 2)


def solve_camera(camera, solver, focal_mm: float, exposure_s: float, near: Optional[tuple[float, float]] = None,
                 radius_deg: float = 5.0, scale_tolerance: float = 0.1, timeout_s: float = 30.0,
                 keep: Optional[str] = None) -> Solution:
    """Expose, write FITS, solve with the scale from the camera and focal_mm (+- scale_tolerance) and an
    optional position hint near = (RA h, Dec deg), apparent."""
    img, mid = expose(camera, exposure_s)
    scale = camera.PixelSizeX * camera.BinX * 1e-3 / focal_mm * 206264.806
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


def separation_arcsec(ra1_deg, dec1_deg, ra2_deg, dec2_deg) -> float:
    r1, d1, r2, d2 = map(math.radians, (ra1_deg, dec1_deg, ra2_deg, dec2_deg))
    c = math.sin(d1) * math.sin(d2) + math.cos(d1) * math.cos(d2) * math.cos(r1 - r2)
    return math.degrees(math.acos(max(-1.0, min(1.0, c)))) * 3600


def _wait_slew(tel, timeout_s: float = 300.0) -> None:
    t_end = time.monotonic() + timeout_s
    while tel.Slewing:
        if time.monotonic() > t_end:
            raise NotSolved("the mount is still slewing after the timeout")
        time.sleep(0.05)


def solve_and_sync(tel, camera, solver, focal_mm: float, exposure_s: float, **kw) -> Solution:
    """Solve where the mount points and Sync it there (topocentric apparent, as the bridge speaks)."""
    sol = solve_camera(camera, solver, focal_mm, exposure_s, near=(tel.RightAscension, tel.Declination), **kw)
    tel.SyncToCoordinates(sol.ra_app_deg / 15, sol.dec_app_deg)
    return sol


def center(tel, camera, solver, ra_h: float, dec_deg: float, focal_mm: float, exposure_s: float,
           tolerance_arcsec: float = 2.0, max_iterations: int = 3, settle_s: float = 0.0,
           progress: Callable[[str], None] = lambda s: None, **kw) -> list[dict]:
    """Seed 000 §5.4: goto, solve, and until within tolerance (at most max_iterations corrections):
    Sync on the solved place, goto again.  Returns one row per solve (its error, arcsec)."""
    rows = []
    tel.SlewToCoordinatesAsync(ra_h, dec_deg)
    _wait_slew(tel)
    for k in range(max_iterations + 1):
        if settle_s:
            time.sleep(settle_s)
        sol = solve_camera(camera, solver, focal_mm, exposure_s, near=(ra_h, dec_deg), **kw)
        err = separation_arcsec(sol.ra_app_deg, sol.dec_app_deg, ra_h * 15, dec_deg)
        rows.append({"iteration": k, "error_arcsec": err, "solve_s": sol.solve_s, "stars": sol.stars,
                     "sigma_arcsec": sol.sigma_arcsec})
        progress(f"iteration {k}: {err:.1f}\" from the target ({sol.stars} stars, solved in {sol.solve_s:.1f} s)")
        if err <= tolerance_arcsec or k == max_iterations:
            break
        tel.SyncToCoordinates(sol.ra_app_deg / 15, sol.dec_app_deg)
        tel.SlewToCoordinatesAsync(ra_h, dec_deg)
        _wait_slew(tel)
    return rows
