"""A frame series reduced: plate constants per frame, the moving object, its places, O-C (seed 002 P2-9).

Each frame is a FITS file as host/platesolve/frames.py writes them (and cameras commonly do):
DATE-OBS the mid-exposure UTC, EXPTIME, XPIXSZ (um) and FOCALLEN (mm) for the nominal scale,
RA/DEC (deg, apparent of date: the mount's belief) for the field's approximate centre,
SATURATE (ADU, optional) where the pixels saturate (saturated stars are not used).
Detections are host/guiding/stars.py's; images of one pixel (hot pixels, cosmic rays) and
saturated stars are not used for the plate.  The object's places are ICRS (J2000), as the MPC
wants them; against an ephemeris each is compared with the object's topocentric astrometric
place at the frame's mid-time (the ephemeris' apparent place through ERFA, without annual
aberration and light deflection: what a place measured against catalogue stars is).
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass

import numpy as np

from host.guiding.stars import detect
from host.stare.movers import FrameSources, find_mover
from host.stare.plate import Plate, PlateError, solve_plate
from host.stare.refcat import RefCat, project
from host.units import ARCSEC, pixel_scale_arcsec


@dataclass
class Frame:
    path: str
    mid: dt.datetime
    exposure_s: float
    img: np.ndarray            # [x, y]
    scale_arcsec: float
    ra_hint: float             # ICRS rad
    dec_hint: float
    saturation_adu: float      # the header's SATURATE, else 95 % of a 16-bit converter


def read_frame(path: str) -> Frame:
    from astropy.io import fits

    from host.astro.astrometry import icrs_of_apparent
    try:
        with fits.open(path) as hd:
            data = np.asarray(hd[0].data, dtype=np.float64)
            h = hd[0].header
    except (OSError, TypeError, IndexError) as e:
        raise ValueError(f"{path}: not a readable FITS image ({e})") from None
    if data.ndim != 2:
        raise ValueError(f"{path}: a frame is a 2-D image, this one has {data.ndim} axes")
    missing = [k for k in ("DATE-OBS", "EXPTIME", "XPIXSZ", "FOCALLEN", "RA", "DEC") if k not in h]
    if missing:
        raise ValueError(f"{path}: the header lacks {', '.join(missing)} (mid-exposure time, exposure, pixel size, "
                         "focal length and the pointing are needed)")
    try:
        mid = dt.datetime.fromisoformat(str(h["DATE-OBS"])).replace(tzinfo=dt.UTC)
    except ValueError:
        raise ValueError(f"{path}: DATE-OBS {h['DATE-OBS']!r} is not an ISO time") from None
    scale = pixel_scale_arcsec(float(h["XPIXSZ"]), float(h["FOCALLEN"]))
    when = mid
    r, d = icrs_of_apparent(math.radians(float(h["RA"])), math.radians(float(h["DEC"])), when)
    return Frame(path, mid, float(h["EXPTIME"]), data.T, scale, r, d, float(h.get("SATURATE", 0.95 * 65535)))


@dataclass
class Reduced:
    frame: Frame
    plate: Plate | None
    error: str
    ra: np.ndarray
    dec: np.ndarray
    mag: np.ndarray
    is_ref: np.ndarray
    n_det: int


SHARP_PEAK_FRACTION = 0.6   # a source with this much of its flux in its peak pixel is not a star


def reduce_frame(f: Frame, refcat: RefCat, sigma: float = 6.0) -> Reduced:
    # a star or the object spreads its light over the seeing disc; a hot pixel or a cosmic-ray hit
    # keeps nearly all of it in one pixel (peak/flux ~ 1, a 2 px FWHM image ~ 0.2), however many
    # of its neighbours the noise lifts above the threshold: never an object candidate
    stars = [s for s in detect(f.img, sigma=sigma, radius=5, saturation=0.97 * f.saturation_adu, max_stars=300)
             if s.pixels >= 3 and (s.saturated or s.peak < SHARP_PEAK_FRACTION * s.flux)]
    w, h = f.img.shape
    cx, cy = (w - 1) / 2, (h - 1) / 2
    xy = np.array([[s.x - cx, s.y - cy] for s in stars]) if stars else np.zeros((0, 2))
    flux = np.array([s.flux for s in stars])
    ok = np.array([not s.saturated for s in stars], dtype=bool)
    half = math.hypot(w, h) / 2 * f.scale_arcsec * ARCSEC * 1.2
    near = refcat.near(f.ra_hint, f.dec_hint, half)
    xi, eta, _ = project(refcat.ra[near], refcat.dec[near], f.ra_hint, f.dec_hint)
    try:
        plate = solve_plate(xy, flux, ok, xi, eta, refcat.mag[near], f.ra_hint, f.dec_hint, f.scale_arcsec)
    except PlateError as e:
        return Reduced(f, None, str(e), np.empty(0), np.empty(0), np.empty(0), np.empty(0, bool), len(stars))
    ra, dec = plate.sky(xy[:, 0], xy[:, 1])
    is_ref = np.zeros(len(stars), dtype=bool)
    for i, _ in plate.matched:
        is_ref[i] = True
    # a saturated or unmatched star of the catalogue is still a star: mark detections on a catalogue place
    cat_x, cat_y, _ = project(refcat.ra[near], refcat.dec[near], plate.ra0, plate.dec0)
    for i in range(len(stars)):
        if not is_ref[i]:
            x0, y0, _ = project(ra[i:i + 1], dec[i:i + 1], plate.ra0, plate.dec0)
            if len(near) and np.min(np.hypot(cat_x - x0, cat_y - y0)) / ARCSEC <= max(1.5, 3 * plate.rms_arcsec):
                is_ref[i] = True
    mag = np.array([plate.magnitude(s.flux) for s in stars])
    return Reduced(f, plate, "", ra, dec, mag, is_ref, len(stars))


def ephemeris_place(eph, site, when: dt.datetime) -> tuple[float, float]:
    """The object's topocentric astrometric (ICRS-aligned) place, rad."""
    from host.astro.astrometry import icrs_of_apparent
    ra_app, dec_app = eph.apparent(when, site)
    return icrs_of_apparent(ra_app, dec_app, when)


def reduce_series(frames: list[Frame], refcat: RefCat, eph=None, site=None, **find_kw) -> dict:
    if not 2 <= len(frames) <= 10:
        raise ValueError(f"{len(frames)} frames: a series is 2 to 10 frames (seed 002 P2-9)")
    order = sorted(range(len(frames)), key=lambda k: frames[k].mid)
    frames = [frames[k] for k in order]
    red = [reduce_frame(f, refcat) for f in frames]
    good = [r for r in red if r.plate is not None]
    rows = [{"frame": r.frame.path, "mid_utc": r.frame.mid.isoformat(), "detections": r.n_det,
             "ref_stars": r.plate.n_ref if r.plate else 0,
             "plate_rms_arcsec": r.plate.rms_arcsec if r.plate else None,
             "scale_arcsec": r.plate.scale_arcsec if r.plate else None, "error": r.error} for r in red]
    out = {"frames": rows, "object": None}
    if len(good) < 2:
        out["why"] = "fewer than 2 frames reduced: " + "; ".join(r.error for r in red if r.error)
        return out
    t0 = good[0].frame.mid
    srcs = [FrameSources((r.frame.mid - t0).total_seconds(), r.ra, r.dec, r.mag, r.is_ref) for r in good]
    track = find_mover(srcs, **find_kw)
    if track is None:
        out["why"] = "no detection moves consistently across the frames (no moving object, or too little motion)"
        return out
    places = []
    for k, i in zip(track.frames, track.det):
        r = good[k]
        p = {"frame": r.frame.path, "mid_utc": r.frame.mid.isoformat(), "ra_deg": math.degrees(r.ra[i]) % 360,
             "dec_deg": math.degrees(r.dec[i]), "mag": float(r.mag[i]),
             "line_residual_arcsec": track.fit_residual_arcsec[len(places)]}
        if eph is not None:
            er, ed = ephemeris_place(eph, site, r.frame.mid)
            p["o_c_ra_arcsec"] = float(math.remainder(r.ra[i] - er, 2 * math.pi) * math.cos(ed) / ARCSEC)
            p["o_c_dec_arcsec"] = float((r.dec[i] - ed) / ARCSEC)
        places.append(p)
    obj = {"frames_found": len(places), "of_frames": len(good), "rate_arcsec_h": track.rate_arcsec_h,
           "pa_deg": track.pa_deg, "places": places}
    if eph is not None:
        oc_ra = np.array([p["o_c_ra_arcsec"] for p in places])
        oc_dec = np.array([p["o_c_dec_arcsec"] for p in places])
        n = len(places)
        obj["o_c_mean_arcsec"] = [float(oc_ra.mean()), float(oc_dec.mean())]
        obj["o_c_sigma_arcsec"] = [float(oc_ra.std(ddof=1)) if n > 1 else float("nan"),
                                   float(oc_dec.std(ddof=1)) if n > 1 else float("nan")]
        obj["o_c_sigma_mean_arcsec"] = [s / math.sqrt(n) for s in obj["o_c_sigma_arcsec"]]
    out["object"] = obj
    return out
