"""The moving object of a frame series, found by its motion against the fixed stars (seed 002 P2-9, item 2).

Every frame's detections have their ICRS places through its plate constants.  A detection
is fixed (a star) if it is one of the frame's reference stars or if the other frames have a
detection within ``static_arcsec`` of it in all of them but at most one (a star the
catalogue lacks; a slow mover is near itself only in the neighbouring frames).  What is left are candidates.
Any two candidates in two different
frames define a uniform motion; it is kept if it is no faster than ``max_rate_arcsec_h`` and
moves at least ``min_motion_arcsec`` over the series (else it cannot be told from a star),
and counts the frames in which a candidate lies within ``tol_arcsec`` of the predicted
place.  The motion seen in the most frames (at least 3, or both of a 2-frame series) is
the object: its places are fitted with a straight line in the tangent plane (the internal
accuracy: residuals per frame) and its rate and position angle reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from host.stare.refcat import project
from host.units import ARCSEC


@dataclass
class FrameSources:
    t_s: float                 # mid-exposure, seconds from the series' first frame
    ra: np.ndarray             # ICRS rad, every detection
    dec: np.ndarray
    mag: np.ndarray
    is_reference: np.ndarray   # bool: matched to a reference star


@dataclass
class Track:
    frames: list               # frame index per hit
    det: list                  # detection index per hit (in that frame)
    rate_arcsec_h: float
    pa_deg: float              # direction of motion, from north through east
    fit_residual_arcsec: list = field(default_factory=list)    # each hit against the straight line


def _plane(frames: list[FrameSources], ra0: float, dec0: float):
    out = []
    for f in frames:
        xi, eta, _ = project(f.ra, f.dec, ra0, dec0)
        out.append(np.column_stack([xi, eta]) / ARCSEC)
    return out


def _candidates(pts: list, reference: list, n: int, static_arcsec: float) -> list[np.ndarray]:
    """Per frame, the detections that are neither reference stars nor fixed: a star is near a
    detection of (nearly) every other frame, a slow mover only near its neighbours'."""
    out = []
    for k in range(n):
        seen = np.zeros(len(pts[k]), dtype=int)
        for m in range(n):
            if m == k or not len(pts[m]) or not len(pts[k]):
                continue
            d = np.hypot(pts[m][None, :, 0] - pts[k][:, None, 0], pts[m][None, :, 1] - pts[k][:, None, 1])
            seen += d.min(axis=1) <= static_arcsec
        out.append(np.flatnonzero(~np.asarray(reference[k], dtype=bool) & (seen < max(1, n - 2))))
    return out


_BLOCK = 4096          # motions judged at once: bounds the distance matrix to BLOCK x candidates


def find_mover(frames: list[FrameSources], static_arcsec: float = 1.5, tol_arcsec: float = 1.5,
               max_rate_arcsec_h: float = 3600.0, min_motion_arcsec: float = 4.0) -> Track | None:
    n = len(frames)
    if n < 2:
        raise ValueError("a moving object needs at least 2 frames (seed 002: a series of 2 to 10)")
    ra0, dec0 = (
        float(frames[0].ra[0]) if len(frames[0].ra) else 0.0,
        float(frames[0].dec[0]) if len(frames[0].dec) else 0.0,
    )
    pts = _plane(frames, ra0, dec0)
    cands = _candidates(pts, [f.is_reference for f in frames], n, static_arcsec)
    t = np.array([f.t_s for f in frames])
    span = float(t.max() - t.min())
    need = 2 if n == 2 else 3
    best, best_key = None, None
    # every motion through a candidate of frame a and one of a later frame b, in that order (the
    # first of equally good motions wins), judged as whole arrays
    for a in range(n):
        for b in range(a + 1, n):
            dt = t[b] - t[a]
            if dt <= 0 or not len(cands[a]) or not len(cands[b]):
                continue
            v = (pts[b][cands[b]][None, :, :] - pts[a][cands[a]][:, None, :]) / dt      # arcsec/s
            speed = np.hypot(v[..., 0], v[..., 1])
            ii, jj = np.nonzero(~((speed * 3600 > max_rate_arcsec_h) | (speed * span < min_motion_arcsec)))
            for s in range(0, len(ii), _BLOCK):
                i, j = ii[s:s + _BLOCK], jj[s:s + _BLOCK]
                det, nhits, rms = _hits(pts, cands, t, a, pts[a][cands[a][i]], v[i, j], tol_arcsec)
                ok = nhits >= need
                if not ok.any():
                    continue
                top = nhits[ok].max()
                low = rms[ok & (nhits == top)].min()
                p = int(np.flatnonzero(ok & (nhits == top) & (rms == low))[0])
                key = (int(top), -float(low))
                if best_key is None or key > best_key:
                    ks = [k for k in range(n) if det[k, p] >= 0]
                    best, best_key = (ks, [int(det[k, p]) for k in ks]), key
    if best is None:
        return None
    hits_f, hits_d = best
    p = np.array([pts[k][i] for k, i in zip(hits_f, hits_d)])
    tt = t[hits_f]
    A = np.column_stack([np.ones_like(tt), tt])
    cx, *_ = np.linalg.lstsq(A, p[:, 0], rcond=None)
    cy, *_ = np.linalg.lstsq(A, p[:, 1], rcond=None)
    res = np.hypot(A @ cx - p[:, 0], A @ cy - p[:, 1])
    rate = math.hypot(cx[1], cy[1]) * 3600
    pa = math.degrees(math.atan2(cx[1], cy[1])) % 360          # xi east, eta north
    return Track(hits_f, hits_d, rate, pa, [float(r) for r in res])


def _hits(pts, cands, t, a, p0, v, tol_arcsec):
    """For motions p0 + v (t - t[a]): per frame the nearest candidate to the predicted place if within
    tol (det[k] its index, else -1), the number of such frames and their RMS distance (0 if none)."""
    n = len(pts)
    det = np.full((n, len(p0)), -1)
    nhits = np.zeros(len(p0), dtype=int)
    ss = np.zeros(len(p0))
    for k in range(n):
        c = cands[k]
        if not len(c):
            continue
        p = p0 + v * (t[k] - t[a])
        d, m = _nearest(pts[k][c], c, p, tol_arcsec)
        hit = d <= tol_arcsec
        det[k] = np.where(hit, m, -1)
        nhits += hit
        ss += np.where(hit, d * d, 0.0)
    rms = np.sqrt(ss / np.maximum(nhits, 1))
    return det, nhits, rms


def _nearest(q: np.ndarray, c: np.ndarray, p: np.ndarray, tol: float):
    """Per place p, the nearest of the places q (their indices c, ascending) if one lies within tol:
    (distance, index), else (inf, -1).  Only the q within tol in x can be within tol: q sorted by x,
    each p looks at its window of them (a few), not at all; equal distances go to the lower index,
    as an argmin over all would."""
    order = np.argsort(q[:, 0], kind="stable")
    qs, cs = q[order], c[order]
    lo = np.searchsorted(qs[:, 0], p[:, 0] - tol, "left")
    hi = np.searchsorted(qs[:, 0], p[:, 0] + tol, "right")
    best_d = np.full(len(p), np.inf)
    best_c = np.full(len(p), -1)
    for o in range(int((hi - lo).max()) if len(p) else 0):
        j = lo + o
        ok = j < hi
        j = np.minimum(j, len(qs) - 1)
        d = np.hypot(qs[j, 0] - p[:, 0], qs[j, 1] - p[:, 1])
        better = ok & ((d < best_d) | ((d == best_d) & (cs[j] < best_c)))
        best_d = np.where(better, d, best_d)
        best_c = np.where(better, cs[j], best_c)
    return best_d, best_c
