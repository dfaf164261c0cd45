"""Refine a plate solution against Hipparcos 2: many stars, precise centroids, the apparent place of date.

astrometry.net fits its WCS on the handful of index stars it verified (10-30 on a finder
frame) with its own source centroids, against Tycho-2 positions of epoch 2000; on a 14"/px
frame that leaves the centre 1-3" off.  This step, as a survey pipeline refines a WCS
against a better catalogue:

  1. detect the frame's stars with this project's centroider (host/guiding/stars.py:
     intensity-weighted, background from the median, pixel centres at integer
     coordinates);
  2. take the Hipparcos 2 stars of the field, move them to the date by their proper
     motions and to the apparent place of date (host/astro/astrometry.py
     ``apparent_of_icrs``: the frame shows the apparent sky), and predict their pixels
     with the solver's WCS (via ICRS) to pair each with the detected star within 3 px;
  3. fit a gnomonic projection about a tangent point plus an affine pixel map (6 terms)
     by least squares, move the tangent point to the frame's centre pixel and fit again
     (three rounds), rejecting pairs beyond 3 sigma;
  4. report the centre (apparent, and back to ICRS), the position angle of the frame's
     up, the scale, the pairs used and the centre's uncertainty (residual RMS / sqrt(N)).

Pixel coordinates here are ours (0-based, rows down, [x, y] arrays); the FITS WCS is
evaluated at ours + 1.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import math
import warnings

import numpy as np

from host.astro.astrometry import apparent_of_icrs, icrs_of_apparent
from host.catalog.hipparcos import hipparcos
from host.guiding.stars import detect
from host.platesolve.solver import Solution
from host.units import AS_PER_RAD

MATCH_PX = 3.0
MIN_PAIRS = 12


def _std(ra, dec, ra0, dec0):
    """Gnomonic standard coordinates (xi east, eta north) of (ra, dec) about (ra0, dec0), rad."""
    cd, sd = np.cos(dec), np.sin(dec)
    c0, s0 = math.cos(dec0), math.sin(dec0)
    dra = ra - ra0
    den = sd * s0 + cd * c0 * np.cos(dra)
    return cd * np.sin(dra) / den, (sd * c0 - cd * s0 * np.cos(dra)) / den


def _inv_std(xi, eta, ra0, dec0):
    c0, s0 = math.cos(dec0), math.sin(dec0)
    rho = math.hypot(xi, eta)
    c = math.atan(rho)
    if rho == 0:
        return ra0, dec0
    dec = math.asin(math.cos(c) * s0 + eta * math.sin(c) * c0 / rho)
    ra = ra0 + math.atan2(xi * math.sin(c), rho * c0 * math.cos(c) - eta * s0 * math.sin(c))
    return ra % (2 * math.pi), dec


def refine(img: np.ndarray, wcs_header, sol: Solution, when: dt.datetime, saturation: float = 60000.0,
           mag_limit: float = 11.0) -> Solution:
    """A better Solution from the frame img ([x, y]) and the solver's WCS header; the solver's
    own if fewer than MIN_PAIRS stars pair up (returned unchanged, extra['refined'] False)."""
    from astropy.wcs import WCS
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        w = WCS(wcs_header)
    width, height = img.shape
    found = detect(img, sigma=10.0, radius=4, saturation=saturation, edge=6, max_stars=400)
    found = [s for s in found if not s.saturated]
    if len(found) < MIN_PAIRS:
        return dataclasses.replace(sol, extra={**sol.extra, "refined": False, "why": "too few stars detected"})
    dx = np.array([s.x for s in found])
    dy = np.array([s.y for s in found])
    h = hipparcos()
    r0, d0 = math.radians(sol.ra_icrs_deg), math.radians(sol.dec_icrs_deg)
    c = np.array([math.cos(d0) * math.cos(r0), math.cos(d0) * math.sin(r0), math.sin(d0)])
    radius = 0.55 * math.hypot(width, height) * sol.scale_arcsec / AS_PER_RAD
    sel = np.nonzero((h["xyz"] @ c >= math.cos(radius)) & (h["mag"] <= mag_limit))[0]
    if len(sel) < MIN_PAIRS:
        return dataclasses.replace(sol, extra={**sol.extra, "refined": False, "why": "too few catalogue stars"})
    # the catalogue at the date: proper motion, then the apparent place (what the frame shows)
    ra_a, dec_a = apparent_of_icrs(h["ra"][sel], h["dec"][sel], when, h["pmra"][sel], h["pmde"][sel])
    # pixels predicted by the solver's WCS (ICRS): the same stars with proper motion, in ICRS
    years = (when - dt.datetime(1991, 4, 2, 13, 30, tzinfo=dt.UTC)).days / 365.25
    mas = math.pi / (180 * 3600 * 1000)
    dec_i = h["dec"][sel] + h["pmde"][sel] * mas * years
    ra_i = h["ra"][sel] + h["pmra"][sel] * mas * years / np.cos(dec_i)
    px, py = w.all_world2pix(np.degrees(ra_i), np.degrees(dec_i), 1)
    px, py = px - 1, py - 1
    pairs = []
    for k in range(len(sel)):
        d = np.hypot(dx - px[k], dy - py[k])
        j = int(np.argmin(d))
        if d[j] < MATCH_PX:
            pairs.append((j, k))
    if len(pairs) < MIN_PAIRS:
        return dataclasses.replace(sol, extra={**sol.extra, "refined": False, "why": f"only {len(pairs)} pairs"})
    j = np.array([p[0] for p in pairs])
    k = np.array([p[1] for p in pairs])
    X, Y = dx[j], dy[j]
    RA, DEC = ra_a[k], dec_a[k]
    ra0, dec0 = map(math.radians, (sol.ra_app_deg, sol.dec_app_deg))
    cx, cy = (width - 1) / 2, (height - 1) / 2
    keep = np.ones(len(X), bool)
    for _ in range(4):
        xi, eta = _std(RA, DEC, ra0, dec0)
        # pixel = A (xi, eta) + b, least squares on the kept pairs
        M = np.column_stack([xi, eta, np.ones_like(xi)])
        ax, *_ = np.linalg.lstsq(M[keep], X[keep], rcond=None)
        ay, *_ = np.linalg.lstsq(M[keep], Y[keep], rcond=None)
        res = np.hypot(M @ ax - X, M @ ay - Y)
        sig = float(np.sqrt(np.mean(res[keep] ** 2)))
        keep = res < max(3 * sig, 0.05)
        A = np.array([[ax[0], ax[1]], [ay[0], ay[1]]])
        xi_c, eta_c = np.linalg.solve(A, np.array([cx - ax[2], cy - ay[2]]))
        ra0, dec0 = _inv_std(float(xi_c), float(eta_c), ra0, dec0)
    scale_rad = 1 / math.sqrt(abs(np.linalg.det(A)))          # rad per px
    n = int(keep.sum())
    res_arcsec = sig * scale_rad * AS_PER_RAD
    # up: the direction of decreasing row index, as a position angle
    up = np.linalg.solve(A, np.array([0.0, -1.0]))
    pa = math.degrees(math.atan2(up[0], up[1]))
    # rotation: a residual of sig px against lever arms of rms radius r (px) over n stars
    lever = float(np.sqrt(np.mean((X[keep] - cx) ** 2 + (Y[keep] - cy) ** 2)))
    pa_sigma = math.degrees(sig / (lever * math.sqrt(n))) if lever > 0 else float("nan")
    ri, di = icrs_of_apparent(ra0, dec0, when)
    return dataclasses.replace(
        sol, ra_icrs_deg=math.degrees(ri) % 360, dec_icrs_deg=math.degrees(di), ra_app_deg=math.degrees(ra0) % 360,
        dec_app_deg=math.degrees(dec0), pa_deg=pa, scale_arcsec=scale_rad * AS_PER_RAD, stars=n,
        residual_arcsec=res_arcsec, sigma_arcsec=res_arcsec / math.sqrt(2 * n), pa_sigma_deg=pa_sigma,
        extra={**sol.extra, "refined": True, "solver_stars": sol.stars, "solver_ra_app_deg": sol.ra_app_deg,
               "solver_dec_app_deg": sol.dec_app_deg})
