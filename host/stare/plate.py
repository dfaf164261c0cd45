"""A frame's plate constants from its reference stars (classical photographic astrometry, seed 002 P2-8).

The frame's stars (host/guiding/stars.py detections, pixel [x, y] about the frame centre)
are matched to the reference catalogue's stars projected on the tangent plane at the
frame's approximate centre (the FITS header's RA/DEC, the mount's belief): the rotation and
parity of the sensor on the sky are not assumed - a search over both, with the shift found
by voting over every star pair, at the nominal scale (pixel size / focal length).  Then the
six plate constants of the linear model

    xi  = a0 + a1 x + a2 y,      eta = b0 + b1 x + b2 y        (standard coordinates, rad)

are fitted by least squares to the matched pairs, pairs off by more than 3 sigma dropped,
the stars matched again with the fitted model and fitted again (three rounds).  At least 3
reference stars are needed (6 constants), and a 4th that the orientation search agrees on
(3 random pairs always fit); the fitted plate must be what a telescope makes (equal scales
within 2 %, the nominal scale within 5 %), else the frame is refused as the wrong field.
The residual RMS and the number used are reported.  Any detection then has its ICRS place through the
constants; a magnitude from
the frame's zero point (the median over the reference stars of mag + 2.5 log10 flux).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from host.stare.refcat import deproject
from host.units import ARCSEC


class PlateError(ValueError):
    """The frame cannot be reduced (too few reference stars matched), with the reason."""


@dataclass
class Plate:
    ra0: float               # tangent point, rad (ICRS)
    dec0: float
    a: np.ndarray            # xi = a0 + a1 x + a2 y
    b: np.ndarray            # eta = b0 + b1 x + b2 y
    n_ref: int               # reference stars used in the final fit
    rms_arcsec: float        # their residual RMS (per coordinate)
    zero_point: float        # mag = zero_point - 2.5 log10(flux)
    matched: list            # (detection index, reference index) pairs used

    def sky(self, x, y):
        """ICRS (ra, dec) rad of pixel offsets (x, y) from the frame centre."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        xi = self.a[0] + self.a[1] * x + self.a[2] * y
        eta = self.b[0] + self.b[1] * x + self.b[2] * y
        return deproject(xi, eta, self.ra0, self.dec0)

    def magnitude(self, flux: float) -> float:
        return self.zero_point - 2.5 * math.log10(max(flux, 1e-9))

    @property
    def scale_arcsec(self) -> float:
        return math.sqrt(abs(self.a[1] * self.b[2] - self.a[2] * self.b[1])) / ARCSEC


def _vote(p: np.ndarray, u: np.ndarray, bin_px: float, max_shift_px: float) -> tuple[int, np.ndarray]:
    """The shift t (p ~ u + t) most star pairs agree on, and how many do."""
    d = (p[:, None, :] - u[None, :, :]).reshape(-1, 2)
    d = d[np.all(np.abs(d) <= max_shift_px, axis=1)]
    if not len(d):
        return 0, np.zeros(2)
    keys = np.floor(d / bin_px).astype(np.int64)
    # a shift on a bin edge splits its votes: count each pair in its bin and the 3 neighbours above
    best, where = 0, np.zeros(2)
    for ox in (0, 1):
        for oy in (0, 1):
            k = (keys[:, 0] + ox) * 1_000_003 + (keys[:, 1] + oy)
            vals, counts = np.unique(k, return_counts=True)
            i = int(np.argmax(counts))
            if counts[i] > best:
                sel = k == vals[i]
                best, where = int(counts[i]), d[sel].mean(axis=0)
    return best, where


def _rot(theta: float, parity: int, q: np.ndarray) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    x, y = q[:, 0], parity * q[:, 1]
    return np.column_stack([c * x - s * y, s * x + c * y])


def initial_match(p: np.ndarray, q: np.ndarray, max_shift_px: float) -> tuple[float, int, np.ndarray, int]:
    """(rotation, parity, shift, votes) mapping reference offsets q (px, nominal scale) onto
    detections p (px): a coarse 1-degree search, then 0.1 degree about the best."""
    best = (0, 0.0, 1, np.zeros(2))
    for parity in (1, -1):
        for deg in np.arange(0.0, 360.0, 1.0):
            n, t = _vote(p, _rot(math.radians(deg), parity, q), 12.0, max_shift_px)
            if n > best[0]:
                best = (n, deg, parity, t)
    _, deg0, parity, _ = best
    best = (0, deg0, parity, np.zeros(2))
    for deg in np.arange(deg0 - 1.0, deg0 + 1.05, 0.1):
        n, t = _vote(p, _rot(math.radians(deg), parity, q), 3.0, max_shift_px)
        if n > best[0]:
            best = (n, deg, parity, t)
    n, deg, parity, t = best
    return math.radians(deg), parity, t, n


def _fit(x, y, xi, eta):
    A = np.column_stack([np.ones_like(x), x, y])
    a, *_ = np.linalg.lstsq(A, xi, rcond=None)
    b, *_ = np.linalg.lstsq(A, eta, rcond=None)
    return a, b


def solve_plate(det_xy: np.ndarray, det_flux: np.ndarray, det_ok: np.ndarray, ref_xi: np.ndarray,
                ref_eta: np.ndarray, ref_mag: np.ndarray, ra0: float, dec0: float, scale_arcsec: float,
                max_shift_arcsec: float = 300.0, tol_px: float = 2.0) -> Plate:
    """Plate constants of one frame.  det_xy: detections' pixel offsets from the frame centre (N, 2);
    det_ok: usable for the fit (not saturated); ref_*: the field's reference stars projected about
    (ra0, dec0) (rad); scale_arcsec: the nominal scale."""
    use_d = np.nonzero(det_ok)[0][:60]                  # the brightest unsaturated stars
    use_r = np.argsort(ref_mag)[:80]
    if len(use_d) < 3 or len(use_r) < 3:
        raise PlateError(f"{len(use_d)} usable stars in the frame, {len(use_r)} reference stars in the field: "
                         "at least 3 of each are needed")
    s = scale_arcsec * ARCSEC
    q = np.column_stack([ref_xi[use_r], ref_eta[use_r]]) / s
    theta, parity, t, votes = initial_match(det_xy[use_d], q, max_shift_arcsec / scale_arcsec)
    if votes < 4:                    # 3 random pairs always fit 6 constants: a plate needs a 4th to agree
        raise PlateError(f"only {votes} frame stars line up with the reference stars: wrong field, scale or catalogue?")
    # the first model from the search: pixel = R (xi, parity eta) / s + t, inverted
    c, sn = math.cos(theta), math.sin(theta)
    M = np.array([[c, -sn * parity], [sn, c * parity]]) / s          # (xi, eta) -> pixel
    Minv = np.linalg.inv(M)
    a = np.array([-(Minv @ t)[0], Minv[0, 0], Minv[0, 1]])
    b = np.array([-(Minv @ t)[1], Minv[1, 0], Minv[1, 1]])
    pairs: list = []
    rms = float("nan")
    cand_d = np.nonzero(det_ok)[0]
    for _ in range(3):
        # predict every reference star's pixel with the current constants and match
        A2 = np.array([[a[1], a[2]], [b[1], b[2]]])
        inv = np.linalg.inv(A2)
        rp = (inv @ np.vstack([ref_xi - a[0], ref_eta - b[0]])).T
        pairs = []
        taken = set()
        for i in cand_d:
            d = np.hypot(rp[:, 0] - det_xy[i, 0], rp[:, 1] - det_xy[i, 1])
            j = int(np.argmin(d))
            if d[j] <= tol_px and j not in taken:
                pairs.append((int(i), j))
                taken.add(j)
        if len(pairs) < 3:
            raise PlateError(f"{len(pairs)} reference stars matched: at least 3 are needed for 6 plate constants")
        di = np.array([p[0] for p in pairs])
        rj = np.array([p[1] for p in pairs])
        a, b = _fit(det_xy[di, 0], det_xy[di, 1], ref_xi[rj], ref_eta[rj])
        res = np.hypot(a[0] + a[1] * det_xy[di, 0] + a[2] * det_xy[di, 1] - ref_xi[rj],
                       b[0] + b[1] * det_xy[di, 0] + b[2] * det_xy[di, 1] - ref_eta[rj])
        rms = float(np.sqrt(np.mean(res ** 2) / 2)) / ARCSEC
        keep = res <= max(3 * rms * ARCSEC * math.sqrt(2), 0.05 * ARCSEC)
        if keep.sum() >= 3 and not keep.all():
            pairs = [p for p, k in zip(pairs, keep) if k]
            di, rj = di[keep], rj[keep]
            a, b = _fit(det_xy[di, 0], det_xy[di, 1], ref_xi[rj], ref_eta[rj])
            res = np.hypot(a[0] + a[1] * det_xy[di, 0] + a[2] * det_xy[di, 1] - ref_xi[rj],
                           b[0] + b[1] * det_xy[di, 0] + b[2] * det_xy[di, 1] - ref_eta[rj])
            rms = float(np.sqrt(np.mean(res ** 2) / 2)) / ARCSEC
        tol_px = min(tol_px, max(1.0, 5 * rms / scale_arcsec))
    # a telescope's plate is a similarity to a percent (the same scale along x and y, no skew) at the
    # nominal scale: a fit that is not one paired unrelated stars
    sv = np.linalg.svd(np.array([[a[1], a[2]], [b[1], b[2]]]), compute_uv=False)
    fit_scale = math.sqrt(sv[0] * sv[1]) / ARCSEC
    if sv[0] / sv[1] - 1 > 0.02 or abs(fit_scale / scale_arcsec - 1) > 0.05:
        raise PlateError(
            f"the fitted plate is no telescope's ({fit_scale:.3f}\"/px against {scale_arcsec:.3f}, "
            f"{100 * (sv[0] / sv[1] - 1):.1f} % anisotropy over {len(pairs)} stars): wrong field or catalogue?"
        )
    zp = float(np.median([ref_mag[j] + 2.5 * math.log10(max(det_flux[i], 1e-9)) for i, j in pairs]))
    return Plate(ra0, dec0, a, b, len(pairs), rms, zp, pairs)
