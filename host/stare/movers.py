"""The moving object of a frame series, found by its motion against the fixed stars (seed 002 P2-9, item 2).

Every frame's detections have their ICRS places through its plate constants.  A detection
is fixed (a star) if it is one of the frame's reference stars or if the other frames have a
detection within ``static_arcsec`` of it in all of them but at most one (a star the
catalogue lacks; a slow mover is near itself only in the neighbouring frames).  What is left are candidates.  Any two candidates in two different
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

ARCSEC = math.pi / (180 * 3600)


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


def find_mover(frames: list[FrameSources], static_arcsec: float = 1.5, tol_arcsec: float = 1.5,
               max_rate_arcsec_h: float = 3600.0, min_motion_arcsec: float = 4.0) -> Track | None:
    n = len(frames)
    if n < 2:
        raise ValueError("a moving object needs at least 2 frames (seed 002: a series of 2 to 10)")
    ra0, dec0 = float(frames[0].ra[0]) if len(frames[0].ra) else 0.0, float(frames[0].dec[0]) if len(frames[0].dec) else 0.0
    pts = _plane(frames, ra0, dec0)
    cands = []
    for k, f in enumerate(frames):
        ok = []
        for i in range(len(f.ra)):
            if f.is_reference[i]:
                continue
            seen = sum(1 for m in range(n) if m != k and len(pts[m]) and
                       np.min(np.hypot(*(pts[m] - pts[k][i]).T)) <= static_arcsec)
            if seen < max(1, n - 2):       # a star is in (nearly) every frame; a slow mover only near its neighbours
                ok.append(i)
        cands.append(ok)
    t = np.array([f.t_s for f in frames])
    span = float(t.max() - t.min())
    need = 2 if n == 2 else 3
    best, best_key = None, None
    for a in range(n):
        for b in range(a + 1, n):
            dt = t[b] - t[a]
            if dt <= 0:
                continue
            for i in cands[a]:
                for j in cands[b]:
                    v = (pts[b][j] - pts[a][i]) / dt                  # arcsec/s
                    speed = float(np.hypot(*v))
                    if speed * 3600 > max_rate_arcsec_h or speed * span < min_motion_arcsec:
                        continue
                    hits_f, hits_d, res = [], [], []
                    for k in range(n):
                        if not cands[k]:
                            continue
                        p = pts[a][i] + v * (t[k] - t[a])
                        c = np.array(cands[k])
                        d = np.hypot(*(pts[k][c] - p).T)
                        m = int(np.argmin(d))
                        if d[m] <= tol_arcsec:
                            hits_f.append(k)
                            hits_d.append(int(c[m]))
                            res.append(float(d[m]))
                    key = (len(hits_f), -float(np.sqrt(np.mean(np.square(res)))) if res else 0.0)
                    if len(hits_f) >= need and (best_key is None or key > best_key):
                        best, best_key = (hits_f, hits_d), key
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
