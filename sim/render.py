"""Sky renderer: what a camera on the simulated telescope records in one exposure.

Owns the camera model (``CameraModel``: sensor, optics, PSF, noise) and
``render``, which turns the telescope's *true* pointing during an exposure
into a frame of electrons and then ADU:

  geometry   for each pointing sample (apparent RA/Dec of the optical axis and the
             position angle of the sensor's +y axis, from north through east) every
             star is projected gnomonically (standard coordinates xi east, eta north)
             and rotated onto the sensor: +y along the position angle, +x 90 deg
             clockwise from it on the sky (north up puts west at +x, east left: the
             sky as seen, not mirrored); pixel (i, j) = column i, row j; the centre
             of a pixel is at its integer coordinate (pixel 0 spans -0.5 .. 0.5), so
             a FITS pixel coordinate is ours + 1 (docs/cameras.md).  Rows count
             downward from +y: a star north of the centre has a smaller row.
  motion     a star's light is shared equally among the samples: slews trail, periodic
             error and guide pulses move and smear the star as the mount moves; one
             seeing tip-tilt offset per frame (0.3" rms for a 2 s exposure, shrinking
             as 1/sqrt(exposure)); optionally each star's own offset too (differential
             image motion, the floor of astrometry in a wide field; the main camera's).
  PSF        built from the optics and the air (``psf_sigma_arcsec``): seeing (a Gaussian of
             its FWHM), the aperture's diffraction (the Airy core's Gaussian equivalent,
             sigma = 0.42 lambda / D), a focus offset (the geometric blur disc, diameter
             offset / focal ratio, whose per-axis sigma is a quarter of its diameter), and a
             guide scope's aberration (a Gaussian of its FWHM).  Under convolution variances
             add, so the star is drawn as the Gaussian of their summed variance (its second
             moments exact; the Airy rings and the disc's flat top are below the noise of a
             guide frame), integrated over each pixel (error functions along x and y), so
             centroids carry no pixel-phase bias.  The default guide camera's 60 mm f/4 with
             2.5" seeing and a 0.06 mm focus offset gives a 2.5 px FWHM, in PHD2's preferred
             range (it rejects stars below an HFD of 1.5 px; an in-focus 60 mm star at 3.2"/px
             is 1.0 px and locks PHD2 onto hot pixels).
  signal     Hipparcos Hp magnitude -> photo-electrons: 8.8e9 photons/s/m^2 at mag 0
             (V band) x aperture area x throughput x QE; sky background in mag/arcsec^2;
             dark current and a fixed set of hot pixels (seeded per camera); Poisson
             shot noise, Gaussian read noise once per binned pixel (charge binning),
             gain, bias offset, clipped to 0..max_adu.

Arrays are indexed [x, y] (ASCOM's ImageArray order).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from host.units import ARCSEC, AS_PER_RAD, pixel_scale_arcsec
from sim import stars

PHOTONS_MAG0 = 8.8e9                # photons / s / m^2, V band, mag 0


@dataclass
class CameraModel:
    name: str = "guide camera"
    width: int = 1280
    height: int = 960
    pixel_um: float = 3.75
    focal_mm: float = 240.0
    aperture_mm: float = 60.0
    rotation_deg: float = 0.0        # sensor +y from the mount's "up" (Dec axis / altitude), clockwise
    qe: float = 0.8
    throughput: float = 0.7
    read_noise_e: float = 3.0
    gain_e_adu: float = 1.0
    offset_adu: int = 100
    max_adu: int = 65535
    full_well_e: float = 60000.0
    dark_e_s: float = 0.05
    hot_fraction: float = 2e-4
    hot_dark_e_s: float = 300.0
    sky_mag_arcsec2: float = 20.5
    seeing_fwhm_arcsec: float = 2.5
    defocus_fwhm_arcsec: float = 0.0     # an extra Gaussian blur (a legacy knob; focus_offset_mm is the physical one)
    focus_offset_mm: float = 0.06        # sensor distance from focus: the blur disc is offset / focal ratio
    aberration_fwhm_arcsec: float = 0.0  # a guide scope's own blur (coma, spherical), as a Gaussian FWHM
    wavelength_nm: float = 550.0
    jitter_arcsec_2s: float = 0.3
    differential_jitter_arcsec_2s: float = 0.0   # each star's own image motion (anisoplanatic seeing), per axis
    limit_mag: float = 13.5
    transparency: float = 1.0        # fraction of the starlight through the clouds (1: clear)
    synthetic: bool = True
    seed: int = 11

    @property
    def scale_arcsec(self) -> float:
        """Pixel scale, arcsec per (unbinned) pixel."""
        return pixel_scale_arcsec(self.pixel_um, self.focal_mm)

    @property
    def fov_radius(self) -> float:
        """Half the sensor diagonal, rad."""
        return 0.5 * math.hypot(self.width, self.height) * self.scale_arcsec * ARCSEC

    @property
    def psf_sigma_arcsec(self) -> float:
        """The star image's per-axis sigma, arcsec: seeing, diffraction, focus blur and aberration."""
        seeing = self.seeing_fwhm_arcsec / 2.3548
        diffraction = 0.42 * self.wavelength_nm * 1e-9 / (self.aperture_mm * 1e-3) * AS_PER_RAD
        focal_ratio = self.focal_mm / self.aperture_mm
        disc_arcsec = abs(self.focus_offset_mm) / focal_ratio / self.focal_mm * AS_PER_RAD
        extra = math.hypot(self.defocus_fwhm_arcsec, self.aberration_fwhm_arcsec) / 2.3548
        return math.sqrt(seeing ** 2 + diffraction ** 2 + (disc_arcsec / 4) ** 2 + extra ** 2)

    @property
    def psf_fwhm_px(self) -> float:
        """The star image's FWHM in (unbinned) pixels; for a Gaussian PHD2's HFD equals it."""
        return 2.3548 * self.psf_sigma_arcsec / self.scale_arcsec

    def electrons_s(self, mag):
        area = math.pi * (self.aperture_mm * 5e-4) ** 2
        return PHOTONS_MAG0 * area * self.throughput * self.qe * 10 ** (-0.4 * np.asarray(mag))

    def hot_pixels(self) -> tuple[np.ndarray, np.ndarray]:
        rng = np.random.default_rng(self.seed)
        n = int(self.hot_fraction * self.width * self.height)
        return rng.integers(0, self.width, n), rng.integers(0, self.height, n)


def _erf(x):
    """Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7): numpy has no erf."""
    s = np.sign(x)
    a = np.abs(x)
    t = 1 / (1 + 0.3275911 * a)
    y = 1 - (((((1.061405429 * t - 1.453152027) * t) + 1.421413741) * t - 0.284496736) * t
             + 0.254829592) * t * np.exp(-a * a)
    return s * y


def project(ra, dec, ra0: float, dec0: float, pa: float):
    """Stars (rad) -> sensor offsets (rad) from the axis at (ra0, dec0), +y along position angle pa."""
    cd, sd = np.cos(dec), np.sin(dec)
    cd0, sd0 = math.cos(dec0), math.sin(dec0)
    dra = ra - ra0
    den = sd * sd0 + cd * cd0 * np.cos(dra)
    xi = cd * np.sin(dra) / den                   # east
    eta = (sd * cd0 - cd * sd0 * np.cos(dra)) / den
    y = eta * math.cos(pa) + xi * math.sin(pa)
    x = -(xi * math.cos(pa) - eta * math.sin(pa))   # +x: west when north is up
    return x, y, den > 0


def render(cam: CameraModel, samples: Sequence[tuple[float, float, float]], exposure_s: float, when,
           bin_xy: int = 1, sub: tuple[int, int, int, int] | None = None, light: bool = True,
           rng: np.random.Generator | None = None, movers: Sequence[tuple] = (),
           tdi_rows_s: float = 0.0) -> np.ndarray:
    """One frame: samples = [(ra_app, dec_app, pa)] of the optical axis spread evenly over the
    exposure; sub = (start_x, start_y, num_x, num_y) in binned pixels; returns int32 ADU [x, y].
    movers: objects moving against the stars (an asteroid), each (ra_app, dec_app, mag) with the
    places (rad, arrays) at K instants spread evenly over the exposure, as the samples are; each
    instant is seen through the optical-axis sample nearest it in time.
    tdi_rows_s: drift-scan (time-delay integration) readout, rows per second along +y: the charge
    deposited at time t is shifted on by tdi * (T - t) before it is read, so a star whose image moves
    along the columns at that speed stays one point (the frame is re-centred on mid-exposure)."""
    rng = rng or np.random.default_rng()
    b = bin_xy
    w, h = cam.width, cam.height
    if sub is None:
        sub = (0, 0, w // b, h // b)
    # only the read-out window is rendered (unbinned pixels ux0 .. ux0 + uw): a guider's subframe is cheap
    ux0, uy0, uw, uh = sub[0] * b, sub[1] * b, sub[2] * b, sub[3] * b
    e = np.zeros((uw, uh))
    scale = cam.scale_arcsec
    if light and samples and exposure_s > 0:
        ra_c = float(np.mean([s[0] for s in samples]))
        dec_c = float(np.mean([s[1] for s in samples]))
        spread = max(math.hypot((s[0] - ra_c) * math.cos(dec_c), s[1] - dec_c) for s in samples)
        # as many samples as the motion needs: one per 0.2 px of trail (field rotation at the corner too)
        turn = max(abs(math.remainder(s[2] - samples[0][2], 2 * math.pi)) for s in samples)
        trail_px = (2 * spread + 2 * turn * cam.fov_radius) / (scale * ARCSEC)
        n_use = int(min(len(samples), max(1, math.ceil(trail_px / 0.2) + 1)))
        every = list(samples)
        frac = np.linspace(0.0, 1.0, len(samples)) if len(samples) > 1 else np.array([0.5])
        r_ra, r_dec, mag, _ = stars.field(ra_c, dec_c, cam.fov_radius * 1.05 + spread, cam.limit_mag, when,
                                          with_synthetic=cam.synthetic)
        rot = math.radians(cam.rotation_deg)
        if tdi_rows_s and len(samples) > 2:
            # the readout carries the charge with the sky: what trails is the stars' motion on the strip
            # (the sky's drift less the clocking), one sample per 0.2 px of that
            ends = []
            for i, fr in ((0, 0.0), (len(samples) - 1, 1.0)):
                ra0, dec0, pa = samples[i]
                x, y, _ = project(r_ra, r_dec, ra0, dec0, pa + rot)
                ends.append((x / (scale * ARCSEC), -y / (scale * ARCSEC) + tdi_rows_s * exposure_s * (0.5 - fr)))
            ra0, dec0, pa = samples[len(samples) // 2]
            xm, ym, _ = project(r_ra, r_dec, ra0, dec0, pa + rot)
            on = (np.abs(xm / (scale * ARCSEC)) < w / 2) & (np.abs(ym / (scale * ARCSEC)) < h / 2)
            if on.any():
                net = np.hypot(ends[1][0] - ends[0][0], ends[1][1] - ends[0][1])[on].max()
                n_use = int(min(len(samples), max(3, math.ceil(net / 0.2) + 1)))
        if n_use < len(samples):
            pick = np.linspace(0, len(samples) - 1, n_use).round().astype(int)
            samples, frac = [samples[i] for i in pick], frac[pick]
        flux = cam.electrons_s(mag) * cam.transparency * exposure_s / len(samples)
        jit = cam.jitter_arcsec_2s * math.sqrt(2.0 / max(exposure_s, 0.05)) / scale
        jx, jy = rng.normal(0, min(jit, 3 * cam.jitter_arcsec_2s / scale), 2)
        # the air above the telescope moves stars an arcminute apart differently: one offset per star a
        # frame, shrinking as 1/sqrt(exposure) like the common tip-tilt (astrometry's "seeing" floor)
        dsig = cam.differential_jitter_arcsec_2s * math.sqrt(2.0 / max(exposure_s, 0.05)) / scale
        djx, djy = (rng.normal(0, dsig, (2, len(r_ra))) if dsig > 0 else (0.0, 0.0))
        xs, ys, fs = [], [], []
        for (ra0, dec0, pa), fr in zip(samples, frac):
            x, y, front = project(r_ra, r_dec, ra0, dec0, pa + rot)
            shift = tdi_rows_s * exposure_s * (0.5 - fr)            # rows the charge moves on after t
            xs.append((w - 1) / 2 + x / (scale * ARCSEC) + jx + djx - ux0)
            ys.append((h - 1) / 2 - y / (scale * ARCSEC) + jy + djy + shift - uy0)
            fs.append(np.where(front, flux, 0.0))
        for m_ra, m_dec, m_mag in movers:
            m_ra, m_dec = np.atleast_1d(m_ra), np.atleast_1d(m_dec)
            k = len(m_ra)
            idx = np.linspace(0, len(every) - 1, k).round().astype(int) if k > 1 else [len(every) // 2]
            m_flux = float(cam.electrons_s(m_mag)) * cam.transparency * exposure_s / k
            mjx, mjy = rng.normal(0, dsig, 2) if dsig > 0 else (0.0, 0.0)
            for n, i in enumerate(idx):
                ra0, dec0, pa = every[i]
                x, y, front = project(m_ra[n:n + 1], m_dec[n:n + 1], ra0, dec0, pa + rot)
                xs.append((w - 1) / 2 + x / (scale * ARCSEC) + jx + mjx - ux0)
                ys.append((h - 1) / 2 - y / (scale * ARCSEC) + jy + mjy - uy0)
                fs.append(np.where(front, m_flux, 0.0))
        _add_stars(e, np.concatenate(xs), np.concatenate(ys), np.concatenate(fs),
                   cam.psf_sigma_arcsec / scale)
        sky_e_s = cam.electrons_s(cam.sky_mag_arcsec2) * scale * scale
        e += sky_e_s * exposure_s
    e += cam.dark_e_s * max(exposure_s, 0.0)
    hx, hy = cam.hot_pixels()
    inside = (hx >= ux0) & (hx < ux0 + uw) & (hy >= uy0) & (hy < uy0 + uh)
    e[hx[inside] - ux0, hy[inside] - uy0] += cam.hot_dark_e_s * max(exposure_s, 0.0)
    e = np.minimum(e, cam.full_well_e)
    e = rng.poisson(e).astype(np.float64)
    if b > 1:
        e = e.reshape(uw // b, b, uh // b, b).sum(axis=(1, 3))
    e += rng.normal(0, cam.read_noise_e, e.shape)
    adu = np.rint(cam.offset_adu + e / cam.gain_e_adu)
    return np.clip(adu, 0, cam.max_adu).astype(np.int32)


def _add_stars(img: np.ndarray, x, y, f, sigma_px: float) -> None:
    """Add Gaussian stars (pixel-integrated) at (x, y) with total electrons f."""
    w, h = img.shape
    r = int(math.ceil(4 * sigma_px)) + 1
    keep = (f > 0) & (x > -r) & (x < w + r) & (y > -r) & (y < h + r)
    x, y, f = x[keep], y[keep], f[keep]
    if not len(x):
        return
    off = np.arange(-r, r + 1)
    ix = np.rint(x).astype(int)[:, None] + off[None, :]            # (n, k) pixel columns
    iy = np.rint(y).astype(int)[:, None] + off[None, :]
    s2 = math.sqrt(2) * sigma_px
    wx = 0.5 * (_erf((ix + 0.5 - x[:, None]) / s2) - _erf((ix - 0.5 - x[:, None]) / s2))
    wy = 0.5 * (_erf((iy + 0.5 - y[:, None]) / s2) - _erf((iy - 0.5 - y[:, None]) / s2))
    vals = f[:, None, None] * wx[:, :, None] * wy[:, None, :]
    gx = np.broadcast_to(ix[:, :, None], vals.shape)
    gy = np.broadcast_to(iy[:, None, :], vals.shape)
    ok = (gx >= 0) & (gx < w) & (gy >= 0) & (gy < h)
    np.add.at(img, (gx[ok], gy[ok]), vals[ok])
