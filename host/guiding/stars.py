"""Stars in a frame: detection and sub-pixel centroids (arrays indexed [x, y], as ASCOM's ImageArray).

Pixel convention: the centre of pixel (i, j) is at (i, j), as sim/render.py draws them.
Background and noise from the median and the median absolute deviation (robust to the
stars themselves); a star is a local maximum more than ``sigma`` noise levels above the
background; its centroid is the intensity-weighted mean of the background-subtracted
pixels above half that threshold within ``radius`` pixels, re-centred twice.  Saturated
stars (any pixel at or above ``saturation``) are flagged, as a guider must not use them.
``detect(..., median3=True)`` looks for the peaks in the frame's 3x3 median, as PHD2's
auto-select does, so that hot pixels - alone, or two a few pixels apart, which a centroid
window takes for one wide "star" - are never candidates; centroids still come from the frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Star:
    x: float
    y: float
    flux: float             # background-subtracted ADU within the window
    peak: float
    snr: float
    saturated: bool
    pixels: int = 0         # pixels above the noise: a hot pixel has one, a star image several


def background(img: np.ndarray) -> tuple[float, float]:
    """(level, noise) of a frame: median and 1.4826 x median absolute deviation."""
    a = img[::2, ::2].astype(np.float64) if img.size > 200_000 else img.astype(np.float64)
    med = float(np.median(a))
    mad = float(np.median(np.abs(a - med)))
    return med, max(1.4826 * mad, 0.5)


def centroid(img: np.ndarray, x0: float, y0: float, radius: int = 6, bg: tuple[float, float] | None = None,
             saturation: float = 65000) -> Star | None:
    """The star nearest (x0, y0) within radius: None if there is none above the noise."""
    level, noise = bg or background(img)
    w, h = img.shape
    x, y = float(x0), float(y0)
    star = None
    for _ in range(3):
        ix, iy = int(round(x)), int(round(y))
        xa, xb = max(0, ix - radius), min(w, ix + radius + 1)
        ya, yb = max(0, iy - radius), min(h, iy + radius + 1)
        if xa >= xb or ya >= yb:
            return None
        box = img[xa:xb, ya:yb].astype(np.float64) - level
        wgt = np.where(box > 1.5 * noise, box, 0.0)
        s = wgt.sum()
        if s <= 0:
            return None
        gx, gy = np.mgrid[xa:xb, ya:yb]
        x, y = float((wgt * gx).sum() / s), float((wgt * gy).sum() / s)
        n_px = max(1, int((wgt > 0).sum()))
        star = Star(x, y, float(s), float(box.max()), float(s / (noise * np.sqrt(n_px))),
                    bool(img[xa:xb, ya:yb].max() >= saturation), n_px)
    return star


def median_3x3(img: np.ndarray) -> np.ndarray:
    """The 3x3 median of a frame (edge pixels repeated): a pixel brighter than five of its eight
    neighbours is a star's core, one brighter than all of them alone a hot pixel."""
    p = np.pad(img, 1, mode="edge")
    w, h = img.shape
    stack = np.stack([p[dx:dx + w, dy:dy + h] for dx in range(3) for dy in range(3)])
    return np.partition(stack, 4, axis=0)[4]


def detect(img: np.ndarray, sigma: float = 8.0, radius: int = 6, saturation: float = 65000,
           edge: int = 8, max_stars: int = 200, median3: bool = False) -> list[Star]:
    """Stars of a frame, brightest first (median3: peaks looked for in the 3x3 median)."""
    level, noise = background(img)
    a = (median_3x3(img) if median3 else img).astype(np.float64)
    thr = level + sigma * noise
    core = a[1:-1, 1:-1]
    peak = (core > thr)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            if dx or dy:
                peak &= core >= a[1 + dx:a.shape[0] - 1 + dx, 1 + dy:a.shape[1] - 1 + dy]
    xs, ys = np.nonzero(peak)
    xs, ys = xs + 1, ys + 1
    order = np.argsort(-a[xs, ys])[: 4 * max_stars]
    out: list[Star] = []
    w, h = img.shape
    for i in order:
        x, y = xs[i], ys[i]
        if x < edge or y < edge or x >= w - edge or y >= h - edge:
            continue
        if any(abs(s.x - x) < radius and abs(s.y - y) < radius for s in out):
            continue
        s = centroid(img, x, y, radius, (level, noise), saturation)
        if s is not None:
            out.append(s)
        if len(out) >= max_stars:
            break
    out.sort(key=lambda s: -s.flux)
    return out
