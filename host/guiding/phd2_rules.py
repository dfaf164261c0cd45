"""PHD2's rules for accepting a guide star, to check frames against what the real PHD2 will do.

Written from PHD2's documented behaviour and its source (``src/star.cpp``: ``Star::Find`` and
``GuideStar::AutoFind``), so that a simulated camera's frames can be tested for what decides
whether PHD2 auto-selects a star and calibrates on it:

  hot pixels      AutoFind runs a 3x3 median over the frame first: a single bright pixel has no
                  neighbours and vanishes; a star (several pixels) survives
  the peak        the brightest pixel of a 3x3 smoothing (1-2-1 weights) in the search region
  background      mean and sigma in an annulus 7 < r <= 12 px around the peak, clipped at 2
                  sigma until the mean settles (at most 9 passes)
  the star        pixels within 7 px of the peak above mean + 3 sigma: their excess over the
                  background is the mass, its first moment the centroid
  SNR             mass / sqrt(mass / gain + sigma^2 n (1 + 1/n_bg)), nominal gain 0.5 e/ADU;
                  below 3 (or a smoothed peak not above the threshold): no star
  HFD             twice the half-flux radius of those pixels about the centroid (a single pixel:
                  0.5); below min_hfd_px (PHD2's default 1.5 px) or above max_hfd_px: no star
  saturation      the raw peak, less the camera's pedestal, at or above its full scale

Arrays are [x, y] (ASCOM order), ADU.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MIN_HFD_PX = 1.5          # PHD2's default "minimum star HFD"
MAX_HFD_PX = 10.0
LOW_SNR = 3.0
GAIN_E_ADU = 0.5          # PHD2's nominal gain in its SNR formula
A_PX, B_PX = 7, 12        # star aperture and background annulus radii


@dataclass(frozen=True)
class Found:
    x: float
    y: float
    mass: float
    snr: float
    hfd: float
    peak: int
    result: str           # "ok", "saturated", "low mass", "low SNR", "low HFD", "high HFD"

    @property
    def accepted(self) -> bool:
        return self.result in ("ok", "saturated")


def median3(img: np.ndarray) -> np.ndarray:
    """The 3x3 median AutoFind runs first (edges left as they are)."""
    a = img.astype(float)
    out = a.copy()
    stack = np.stack([a[1 + dx:a.shape[0] - 1 + dx, 1 + dy:a.shape[1] - 1 + dy]
                      for dx in (-1, 0, 1) for dy in (-1, 0, 1)])
    out[1:-1, 1:-1] = np.median(stack, axis=0)
    return out


def find(img: np.ndarray, x0: int, y0: int, search_px: int = 15, min_hfd_px: float = MIN_HFD_PX,
         max_hfd_px: float = MAX_HFD_PX, max_adu: int = 65535, pedestal: int = 0) -> Found | None:
    """PHD2's Star::Find (centroid mode) around (x0, y0) on the raw frame."""
    a = img.astype(float)
    w, h = a.shape
    sx0, sx1 = max(x0 - search_px, 1), min(x0 + search_px, w - 2)
    sy0, sy1 = max(y0 - search_px, 1), min(y0 + search_px, h - 2)
    if sx1 <= sx0 or sy1 <= sy0:
        return None
    k = np.array([[1, 2, 1], [2, 4, 2], [1, 2, 1]], float)
    best, px, py = -1.0, x0, y0
    for x in range(sx0, sx1 + 1):
        v = (a[x - 1:x + 2, sy0 - 1:sy1 + 2])
        sm = (np.convolve(v[0], k[0], "valid") + np.convolve(v[1], k[1], "valid") + np.convolve(v[2], k[2], "valid"))
        j = int(np.argmax(sm))
        if sm[j] > best:
            best, px, py = sm[j], x, sy0 + j
    peak_smoothed = best / 16
    raw_peak = int(a[sx0:sx1 + 1, sy0:sy1 + 1].max())
    xs = np.arange(max(px - B_PX, 0), min(px + B_PX, w - 1) + 1)
    ys = np.arange(max(py - B_PX, 0), min(py + B_PX, h - 1) + 1)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    r2 = (X - px) ** 2 + (Y - py) ** 2
    win = a[xs[0]:xs[-1] + 1, ys[0]:ys[-1] + 1]
    ring = win[(r2 > A_PX * A_PX) & (r2 <= B_PX * B_PX)]
    mean, sigma = float(ring.mean()), float(ring.std(ddof=1))
    n_bg = ring.size
    for _ in range(8):
        keep = ring[(ring >= mean - 2 * sigma) & (ring <= mean + 2 * sigma)]
        if keep.size < 10:
            break
        prev = mean
        mean, sigma, n_bg = float(keep.mean()), float(keep.std(ddof=1)), keep.size
        if abs(mean - prev) < 0.5:
            break
    thresh = int(mean + 3 * sigma + 0.5)
    inside = (r2 <= A_PX * A_PX) & (win >= thresh)
    d = win[inside] - mean
    mass = float(d.sum())
    n = int(inside.sum())
    snr = mass / math.sqrt(mass / GAIN_E_ADU + sigma * sigma * n * (1 + 1 / n_bg)) if n and mass > 0 else 0.0
    if peak_smoothed <= thresh and snr >= LOW_SNR:
        snr = LOW_SNR - 0.1                  # scattered pixels over the threshold: a false star
    if mass < 10:
        return Found(px, py, mass, snr, 0.0, raw_peak, "low mass")
    if snr < LOW_SNR:
        return Found(px, py, mass, snr, 0.0, raw_peak, "low SNR")
    cx = px + float(((X[inside] - px) * d).sum()) / mass
    cy = py + float(((Y[inside] - py) * d).sum()) / mass
    hfd = 2 * _hfr(X[inside], Y[inside], d, cx, cy, mass)
    if hfd < min_hfd_px:
        return Found(cx, cy, mass, snr, hfd, raw_peak, "low HFD")
    if hfd > max_hfd_px:
        return Found(cx, cy, mass, snr, hfd, raw_peak, "high HFD")
    sat = raw_peak - pedestal >= max_adu
    return Found(cx, cy, mass, snr, hfd, raw_peak, "saturated" if sat else "ok")


def _hfr(xs, ys, d, cx, cy, mass) -> float:
    if len(d) == 1:
        return 0.25                          # PHD2: a hot pixel
    r2 = (xs - cx) ** 2 + (ys - cy) ** 2
    order = np.argsort(r2, kind="stable")
    r2, m = r2[order], d[order]
    half = 0.5 * mass
    cum = np.cumsum(m)
    i = int(np.searchsorted(cum, half, side="right"))
    i = min(i, len(m) - 1)
    m1, m0 = cum[i], cum[i - 1] if i > 0 else 0.0
    r1, r0 = math.sqrt(r2[i]), math.sqrt(r2[i - 1]) if i > 0 else 0.0
    return r0 + (r1 - r0) / (m1 - m0) * (half - m0) if m1 > m0 else 0.25


def candidates(img: np.ndarray, n: int = 20, edge_px: int = 20) -> list[tuple[int, int]]:
    """The brightest local maxima of the median-filtered frame (hot pixels gone), away from the edges."""
    m = median3(img)
    w, h = m.shape
    inner = m[edge_px:w - edge_px, edge_px:h - edge_px]
    flat = np.argsort(inner, axis=None)[::-1]
    out: list[tuple[int, int]] = []
    for idx in flat[:20000]:
        x, y = np.unravel_index(idx, inner.shape)
        x, y = int(x) + edge_px, int(y) + edge_px
        if all((x - a) ** 2 + (y - b) ** 2 > 25 ** 2 for a, b in out):
            out.append((x, y))
            if len(out) >= n:
                break
    return out
