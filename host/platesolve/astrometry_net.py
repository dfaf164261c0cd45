"""astrometry.net's solve-field as a plate solver (Debian: astrometry.net + the Tycho-2 index files).

Owns one solve: the FITS frame checked first (a corrupt file is refused before any solver
runs), solve-field run in a private work directory with the scale and position hints, a
CPU limit and a wall-clock timeout (the whole process group is killed when it passes),
then the answer read back: the WCS (astropy.wcs) at the frame's centre pixel and one
pixel-column "up", the matched stars (the .corr table) for the residuals and the
centre's uncertainty, the source count (the .axy table) to say *why* a frame did not
solve: no stars (clouds, a closed cover), too few, or no match at the hinted scale and
position.

Pixel convention: our pixel (i, j) (centre at integer coordinates, 0-based, rows down)
is FITS pixel (i + 1, j + 1) of an image written as ``img.T`` (NAXIS1 = our x), so the
optical axis, our ((W-1)/2, (H-1)/2), is FITS ((W+1)/2, (H+1)/2).
"""

from __future__ import annotations

import datetime as dt
import math
import os
import shutil
import signal
import subprocess
import tempfile
import warnings

import numpy as np

from host.platesolve.solver import Hint, NotSolved, Solution, icrs_to_apparent

MIN_STARS = 8


class AstrometryNet:
    name = "astrometry.net"

    def __init__(self, *, clock, command: str = "solve-field", downsample: int = 1, keep_dir: str | None = None,
                 refine: bool = True):
        self.clock = clock            # times the solve (monotonic()): handed in by host/wiring.py
        self.command = command
        self.refine = refine
        self.downsample = downsample
        self.keep_dir = keep_dir

    def available(self) -> bool:
        return shutil.which(self.command) is not None

    def solve(self, path: str, hint: Hint, when: dt.datetime) -> Solution:
        width, height = _check_fits(path)
        if shutil.which(self.command) is None:
            raise NotSolved(f"the solver {self.command!r} is not installed (Debian: apt install astrometry.net "
                            "astrometry-data-tycho2-10-19-littleendian)")
        if not 0 < hint.scale_low_arcsec < hint.scale_high_arcsec:
            raise NotSolved(f"bad scale hint {hint.scale_low_arcsec}..{hint.scale_high_arcsec}\"/px")
        n_img = _star_images(path)
        if n_img < MIN_STARS:
            raise NotSolved("no stars in the frame (clouds, a closed cover or too short an exposure)" if n_img == 0
                            else f"only {n_img} star image{'s' if n_img > 1 else ''} in the frame: too few to solve "
                                 "(clouds, a closed cover or too short an exposure?)")
        work = tempfile.mkdtemp(prefix="skyaxis-solve-", dir=self.keep_dir)
        try:
            return self._run(path, hint, when, width, height, work)
        finally:
            if self.keep_dir is None:
                shutil.rmtree(work, ignore_errors=True)

    def _run(self, path, hint, when, width, height, work) -> Solution:
        base = os.path.join(work, "frame")
        path = _without_hot_pixels(path, base + "-clean.fits")
        cmd = [self.command, "--overwrite", "--no-plots", "--no-remove-lines", "--uniformize", "0",
               "--tweak-order", "1", "--scale-units", "arcsecperpix",
               "--scale-low", f"{hint.scale_low_arcsec:.4f}", "--scale-high", f"{hint.scale_high_arcsec:.4f}",
               "--cpulimit", str(max(1, int(hint.timeout_s))), "--dir", work, "--out", "frame",
               "--new-fits", "none", "--index-xyls", "none", "--rdls", "none", "--match", "none",
               "--corr", base + ".corr", "--wcs", base + ".wcs", "--solved", base + ".solved"]
        if self.downsample > 1:                # faster, but the centroids lose precision (1" on the finder)
            cmd += ["--downsample", str(self.downsample)]
        if hint.ra_deg is not None and hint.dec_deg is not None:
            cmd += ["--ra", f"{hint.ra_deg:.5f}", "--dec", f"{hint.dec_deg:.5f}", "--radius", f"{hint.radius_deg:.3f}"]
        t0 = self.clock.monotonic()
        p = subprocess.Popen(cmd + [os.path.abspath(path)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True, start_new_session=True)
        try:
            out, _ = p.communicate(timeout=hint.timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)       # solve-field and every engine it started
            p.communicate()
            where = (f" near RA {hint.ra_deg:.3f} Dec {hint.dec_deg:+.3f}" if hint.ra_deg is not None else "")
            raise NotSolved(f"no solution within {hint.timeout_s:g} s at {hint.scale_low_arcsec:.2f}.."
                            f"{hint.scale_high_arcsec:.2f}\"/px{where}: the solver was stopped (a wrong scale or "
                            "position hint, or a hung solver)") from None
        solve_s = self.clock.monotonic() - t0
        n_src = _count_rows(base + ".axy")
        if not os.path.exists(base + ".solved") or not os.path.exists(base + ".wcs"):
            if p.returncode != 0 and n_src is None:
                last = [ln for ln in out.splitlines() if ln.strip()][-1:] or ["(no output)"]
                raise NotSolved(f"solve-field failed (exit {p.returncode}): {last[0]}")
            if not n_src:
                raise NotSolved("no stars in the frame (clouds, a closed cover or too short an exposure): "
                                "0 sources extracted")
            if n_src < MIN_STARS:
                raise NotSolved(f"only {n_src} stars extracted: too few to solve (clouds, too short an exposure?)")
            where = (f" within {hint.radius_deg:g} deg of RA {hint.ra_deg:.3f} Dec {hint.dec_deg:+.3f}"
                     if hint.ra_deg is not None else "")
            raise NotSolved(f"no match at {hint.scale_low_arcsec:.2f}..{hint.scale_high_arcsec:.2f}\"/px{where} "
                            f"({n_src} stars extracted): wrong scale or position hint?")
        sol = self._solution(base, out, when, width, height, solve_s, n_src)
        if self.refine:
            from astropy.io import fits

            from host.platesolve.refine import refine
            img = np.asarray(fits.getdata(path)).T.astype(np.float64)
            sol = refine(img, fits.getheader(base + ".wcs"), sol, when, saturation=hint.saturation_adu)
            sol.solve_s = self.clock.monotonic() - t0
        return sol

    @staticmethod
    def _solution(base, out, when, width, height, solve_s, n_src) -> Solution:
        import numpy as np
        from astropy.io import fits
        from astropy.wcs import WCS
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            w = WCS(fits.getheader(base + ".wcs"))
        cx, cy = (width + 1) / 2, (height + 1) / 2
        (ra, dec), (ra_u, dec_u) = w.all_pix2world([[cx, cy], [cx, cy - 10.0]], 1)
        # the frame's "up" as a position angle in the apparent frame of date (precession turns it)
        r0, d0 = map(math.radians, icrs_to_apparent(ra, dec, when))
        r1, d1 = map(math.radians, icrs_to_apparent(ra_u, dec_u, when))
        pa = math.degrees(math.atan2(math.sin(r1 - r0) * math.cos(d1),
                                     math.cos(d0) * math.sin(d1) - math.sin(d0) * math.cos(d1) * math.cos(r1 - r0)))
        # pixel scale from the WCS's linear part: sqrt(|det|) of the CD matrix, deg/px
        scale = math.sqrt(abs(float(np.linalg.det(w.pixel_scale_matrix)))) * 3600
        n, res = 0, float("nan")
        if os.path.exists(base + ".corr"):
            c = fits.getdata(base + ".corr", 1)
            fr, fd = np.radians(c["field_ra"]), np.radians(c["field_dec"])
            ir, idd = np.radians(c["index_ra"]), np.radians(c["index_dec"])
            cs = np.sin(fd) * np.sin(idd) + np.cos(fd) * np.cos(idd) * np.cos(fr - ir)
            sep = np.degrees(np.arccos(np.clip(cs, -1, 1))) * 3600
            n = len(sep)
            res = float(np.sqrt(np.mean(sep ** 2))) if n else float("nan")
        parity = "neg" if "parity: neg" in out else "pos"
        ra_app, dec_app = icrs_to_apparent(ra, dec, when)
        sigma = res / math.sqrt(2 * n) if n else float("nan")       # per coordinate
        return Solution(float(ra), float(dec), ra_app, dec_app, pa, scale, parity, n, sigma, res, solve_s,
                        when.isoformat(), {"sources": n_src})


def _check_fits(path: str) -> tuple[int, int]:
    """(width, height) of a 2-D FITS image, or NotSolved saying what is wrong with the file."""
    from astropy.io import fits
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with fits.open(path, memmap=False) as h:
                h.verify("exception")
                data = h[0].data
                if data is None or data.ndim != 2:
                    raise NotSolved(
                        f"{path}: not a 2-D image (primary HDU data {None if data is None else data.shape})"
                    )
                ny, nx = data.shape
                if not (nx >= 16 and ny >= 16):
                    raise NotSolved(f"{path}: {nx} x {ny} pixels is too small to solve")
                return nx, ny
    except NotSolved:
        raise
    except FileNotFoundError:
        raise NotSolved(f"{path}: no such file") from None
    except Exception as e:                     # astropy raises many kinds for a damaged file
        raise NotSolved(f"{path}: not a readable FITS image ({type(e).__name__}: {e})") from None


def _hot_mask(img: np.ndarray) -> np.ndarray:
    """Pixels 8 sigma above the background whose 8 neighbours all stay below 30 % of that excess:
    hot pixels and cosmic rays (a star's light always spreads over its neighbours)."""
    from host.guiding.stars import background
    level, noise = background(img)
    p = np.pad(img, 1, mode="edge")
    w, h = img.shape
    neigh = np.max([p[1 + dx:1 + dx + w, 1 + dy:1 + dy + h] for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                    if dx or dy], axis=0)
    excess = img - level
    return (excess > 8 * noise) & (neigh - level < 0.3 * excess)


def _without_hot_pixels(path: str, out: str) -> str:
    """The frame with its hot pixels replaced by the background (a cosmetic correction, as a dark
    frame or a defect map does): the solver's brightest sources must be stars."""
    from astropy.io import fits

    from host.guiding.stars import background
    with fits.open(path) as h:
        data = np.asarray(h[0].data)
        header = h[0].header.copy()
    img = data.T.astype(np.float64)
    mask = _hot_mask(img)
    if not mask.any():
        return path
    img[mask] = background(img)[0]
    fits.PrimaryHDU(np.rint(img.T).astype(data.dtype), header=header).writeto(out, overwrite=True)
    return out


def _star_images(path: str) -> int:
    """Star images in the frame, before any solver is run: local maxima 8 sigma above the
    background whose light spreads over their neighbours as a star's image does (at least 4 of
    the 8 above 30 % of the peak); a hot pixel or a cosmic ray lights one pixel."""
    from astropy.io import fits

    from host.guiding.stars import background, detect
    img = np.asarray(fits.getdata(path)).T.astype(np.float64)
    level, _ = background(img)
    n = 0
    for s in detect(img, sigma=8.0, radius=4, saturation=float("inf"), edge=4, max_stars=2000):
        i, j = int(round(s.x)), int(round(s.y))
        box = img[i - 1:i + 2, j - 1:j + 2] - level
        peak = box.max()
        if peak > 0 and int((box > 0.3 * peak).sum()) - 1 >= 4:
            n += 1
    return n


def _count_rows(path: str) -> int | None:
    if not os.path.exists(path):
        return None
    from astropy.io import fits
    try:
        with fits.open(path) as h:
            return len(h[1].data) if len(h) > 1 and h[1].data is not None else 0
    except Exception:
        return None
