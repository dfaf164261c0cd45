"""Frames a real guider accepts: the default guide camera's stars, rendered in several
pixel phases, pass PHD2's star rules (host/guiding/phd2_rules.py: HFD >= 1.5 px, SNR, saturation,
the 3x3 median that removes hot pixels); the old in-focus PSF (0.8 px) is what PHD2 rejected, and
a hot pixel is never taken for a star."""

import datetime as dt
import math

import numpy as np

from host.guiding import phd2_rules as P
from sim.render import ARCSEC, CameraModel, render

WHEN = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)
RA0, DEC0 = math.radians(83.8), math.radians(-5.4)


def frame(cam, phase_px=(0.0, 0.0), seed=1):
    s = cam.scale_arcsec * ARCSEC
    ra = RA0 + phase_px[0] * s / math.cos(DEC0)
    dec = DEC0 + phase_px[1] * s
    return render(cam, [(ra, dec, 0.0)], 2.0, WHEN, rng=np.random.default_rng(seed))


def accepted(img, cam, n=15):
    out = []
    for x, y in P.candidates(img, n):
        f = P.find(img, x, y, max_adu=cam.max_adu, pedestal=cam.offset_adu)
        if f is not None and f.result == "ok":
            out.append(f)
    return out


def test_the_default_guide_camera_gives_stars_phd2_accepts_in_every_pixel_phase():
    cam = CameraModel()
    assert 2.0 <= cam.psf_fwhm_px <= 3.0            # the physically built PSF: 60 mm f/4, 2.5" seeing, 0.06 mm
    medians = []
    for phase in ((0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5), (0.25, 0.75)):
        stars = accepted(frame(cam, phase), cam)
        assert len(stars) >= 5, phase               # auto-select has stars to choose from
        assert all(f.hfd >= P.MIN_HFD_PX and f.snr >= 10 for f in stars)
        medians.append(float(np.median([f.hfd for f in stars])))
    # the HFD does not swing with the pixel phase (as it did, down to 0, at 0.8 px); a blended
    # pair may read wider, the typical star reads the PSF's FWHM
    assert all(0.8 * cam.psf_fwhm_px <= m <= 1.3 * cam.psf_fwhm_px for m in medians), medians


def test_an_in_focus_star_of_this_camera_is_what_phd2_rejected():
    sharp = CameraModel(focus_offset_mm=0.0)
    assert sharp.psf_fwhm_px < 1.1
    found = [P.find(frame(sharp, p), x, y, max_adu=sharp.max_adu, pedestal=sharp.offset_adu)
             for p in ((0.0, 0.0), (0.5, 0.5)) for x, y in P.candidates(frame(sharp, p), 10)]
    assert found and sum(f is not None and f.result == "ok" for f in found) <= len(found) // 5


def test_a_hot_pixel_is_never_a_guide_star():
    cam = CameraModel(limit_mag=-5.0, synthetic=False)             # no stars at all, hot pixels only
    img = frame(cam)
    hx, hy = cam.hot_pixels()
    assert img[hx[0], hy[0]] > cam.offset_adu + 200                  # they are there, bright
    for x, y in zip(hx[:20], hy[:20]):
        f = P.find(img, int(x), int(y), search_px=2, max_adu=cam.max_adu, pedestal=cam.offset_adu)
        assert f is None or not f.accepted                           # a single pixel: HFD 0.5 at most
    med = P.median3(img)
    assert med[hx[0], hy[0]] < cam.offset_adu + 50                   # AutoFind's median removes them
