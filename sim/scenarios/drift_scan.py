"""A drift scan on the simulated telescope (seed 002 P2-8): the charge clocked at the host tool's line rate.

The bridge (its mount model on the virtual board, in virtual time) points the telescope at
hour angle --ha, declination --dec and then either stands still (--mode still: tracking off,
the sky drifts at the sidereal rate times cos Dec) or tracks with an RA rate offset that
leaves the sky drifting at --scan-rate arcsec/s (--mode scan-rate: a slower scan, longer
exposures, or a moving object's own motion).  The simulated scan camera (the main camera
turned so its columns run east-west, 256 columns by --rows rows) reads out in time-delay
integration at python -m host.tools drift-scan's line rate for that drift, and also at that
rate off by --errors (relative), to show the tolerance: each star's image is measured by its
second moments (FWHM along the columns, the scan direction, and across them).  At the right
rate the stars are round; a rate error e smears them by e x rows pixels.  The frame is the
fully exposed part of the strip: every star in it crossed all the rows (those entering or
leaving during the scan are partial, as on a real strip's ends).
"""

from __future__ import annotations

import argparse
import datetime as dt
import math
import shutil
import tempfile

import numpy as np

from host.guiding.stars import detect
from host.tools import drift_scan as tool
from host.units import SIDEREAL_PER_SOLAR

AS2R = math.pi / (180 * 3600)


def add_arguments(p) -> None:
    p.add_argument("--dec", type=float, default=20.0, help="declination of the strip, deg (default 20)")
    p.add_argument("--ha", type=float, default=0.0, help="hour angle of the strip, h (default 0: the meridian)")
    p.add_argument("--rows", type=int, default=1024, help="rows along the scan (default 1024)")
    p.add_argument("--mode", choices=("still", "scan-rate"), default="still",
                   help="telescope standing still (tracking off) or tracking at a scan rate (default still)")
    p.add_argument(
        "--scan-rate", type=float, default=5.0, help="--mode scan-rate: the sky's drift, arcsec/s (default 5)"
    )
    p.add_argument("--errors", default="0.001,0.01", help="line-rate errors to compare, relative, comma separated")
    p.add_argument("--seed", type=int, default=5, help="noise seed")


def scan_camera(rows: int):
    from sim.camera import stare_camera
    cam = stare_camera()
    cam.name, cam.width, cam.height, cam.rotation_deg = "scan camera", 256, rows, 90.0
    cam.differential_jitter_arcsec_2s = 0.0
    return cam


def moments(img: np.ndarray, saturation: float, half: int = 14) -> list[tuple[float, float]]:
    """(FWHM along y = the columns, FWHM along x) in px of the frame's bright unsaturated stars."""
    from host.guiding.stars import background
    level, noise = background(img)
    out = []
    for s in detect(img, sigma=20.0, radius=6, saturation=saturation, max_stars=60):
        if s.saturated or s.pixels < 5 or s.peak > 0.3 * s.flux:     # a hot pixel has its light in one pixel
            continue
        x0, y0 = int(round(s.x)), int(round(s.y))
        if x0 < half or y0 < half or x0 >= img.shape[0] - half or y0 >= img.shape[1] - half:
            continue
        cut = img[x0 - half:x0 + half + 1, y0 - half:y0 + half + 1].astype(float)
        cut -= level
        cut[cut < 3 * noise] = 0                  # the star's pixels only: noise would widen every moment
        gx, gy = np.mgrid[-half:half + 1, -half:half + 1]
        f = cut.sum()
        mx, my = (gx * cut).sum() / f, (gy * cut).sum() / f
        vx, vy = ((gx - mx) ** 2 * cut).sum() / f, ((gy - my) ** 2 * cut).sum() / f
        out.append((2.3548 * math.sqrt(vy), 2.3548 * math.sqrt(vx)))
    return out


def run(a) -> dict:
    if not -80 <= a.dec <= 80:
        raise ValueError(f"--dec {a.dec}: -80..80 deg (near the pole nothing drifts)")
    if not 64 <= a.rows <= 4096:
        raise ValueError(f"--rows {a.rows}: 64..4096")
    try:
        errors = [float(x) for x in a.errors.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--errors {a.errors!r}: relative errors, comma separated") from None
    from host.astro.astrometry import Site
    from sim.render import project, render
    from sim.scenarios.stare import _poll_until, _stack, settle
    from sim.sky import MountErrors, Sky
    cam = scan_camera(a.rows)
    drift = None if a.mode == "still" else a.scan_rate
    if drift is not None and not 0.1 <= drift <= 14.0:
        raise ValueError(f"--scan-rate {drift}: 0.1..14 arcsec/s")
    calc = tool.run(
        argparse.Namespace(pixel_um=cam.pixel_um, focal_mm=cam.focal_mm, dec=a.dec, rows=a.rows, rate=drift)
    )
    site = Site()
    utc0 = dt.datetime(2026, 12, 16, 21, 0, tzinfo=dt.UTC)
    d = tempfile.mkdtemp(prefix="skyaxis-scan-")
    try:
        b, clock, m = _stack(site, utc0, d)
        m.set_tracking(True)
        lst_h = math.degrees(m.astro.last_rad(clock.utc())) / 15
        m.slew_to_apparent((lst_h - a.ha) % 24, a.dec)
        settle(m, clock)
        if drift is None:
            m.set_tracking(False)                        # the telescope stands; the sky drifts
        else:   # slower than sidereal by the drift: RightAscensionRate, s of RA per sidereal s (+: RA grows)
            m.set_ra_rate((drift / math.cos(math.radians(a.dec))) / 15.0 / SIDEREAL_PER_SOLAR)
        _poll_until(m, clock, clock.utc() + dt.timedelta(seconds=5))
        sky = Sky(site, MountErrors())
        refs = [getattr(b, f"{n}_sim").profile["ref_angle_mdeg"] * 3.6 for n in ("ra", "dec")]
        T = calc["exposure_s"]
        step = 0.2 / calc["line_rate_hz"]                # one sample per 0.2 row of drift
        t0 = clock.utc()
        samples = []

        def take():
            when = clock.utc()
            r1 = (refs[0] + b.true_angle_arcsec("ra")) * AS2R
            r2 = (refs[1] + b.true_angle_arcsec("dec")) * AS2R
            ra, dec = sky.tube_apparent(r1, r2, when)
            ra_u, dec_u = sky.tube_apparent(r1, r2 + 60 * AS2R, when)
            pa = math.atan2(math.sin(ra_u - ra) * math.cos(dec_u),
                            math.cos(dec) * math.sin(dec_u) - math.sin(dec) * math.cos(dec_u) * math.cos(ra_u - ra))
            samples.append((ra, dec, pa))
        take()
        _poll_until(m, clock, t0 + dt.timedelta(seconds=T), period_s=step, sample=take)
        # which way the sky moves along the columns: a star at the centre at the start, at the end
        ra_c, dec_c, pa_c = samples[len(samples) // 2]
        y = [project(np.array([ra_c]), np.array([dec_c]), s[0], s[1], s[2] + math.radians(cam.rotation_deg))[1][0]
             for s in (samples[0], samples[-1])]
        sign = 1.0 if y[1] < y[0] else -1.0              # pixel rows grow as the sky's y falls
        mid = t0 + dt.timedelta(seconds=T / 2)
        sat = cam.offset_adu + cam.full_well_e / cam.gain_e_adu
        rows = []
        for e in [0.0] + errors:
            rate = calc["line_rate_hz"] * (1 + e)
            img = render(cam, samples, T, mid, rng=np.random.default_rng(a.seed), tdi_rows_s=sign * rate)
            fw = moments(img, 0.97 * sat)
            if not fw:
                raise ValueError("no star bright enough to measure in the strip: widen it or scan elsewhere")
            along, across = float(np.median([f[0] for f in fw])), float(np.median([f[1] for f in fw]))
            rows.append({"rate_error": e, "line_rate_hz": rate, "stars": len(fw), "fwhm_along_px": along,
                         "fwhm_across_px": across, "elongation": along / across,
                         "expected_smear_px": abs(e) * a.rows})
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return {"mode": a.mode, "dec_deg": a.dec, "rows": a.rows, "calculator": calc, "psf_fwhm_px": cam.psf_fwhm_px,
            "samples": len(samples), "scans": rows}


def report(r: dict) -> str:
    c = r["calculator"]
    lines = [
        f"drift scan at Dec {r['dec_deg']:+.1f} deg, "
        f"telescope {'standing still' if r['mode'] == 'still' else 'at the scan rate'}: "
        f'sky drift {c["drift_arcsec_s"]:.4f}"/s, line rate {c["line_rate_hz"]:.4f} rows/s (drift-scan tool), '
        f"{c['exposure_s']:.1f} s per star over {r['rows']} rows; the PSF alone {r['psf_fwhm_px']:.2f} px FWHM"
    ]
    for s in r["scans"]:
        which = "exact" if s["rate_error"] == 0 else f"{s['rate_error']:+.1%} off"
        lines.append(f"  line rate {which}: "
                     f"{s['fwhm_along_px']:.2f} px along the scan x {s['fwhm_across_px']:.2f} px across "
                     f"(elongation {s['elongation']:.2f}; smear expected {s['expected_smear_px']:.1f} px) over "
                     f"{s['stars']} stars")
    return "\n".join(lines)
