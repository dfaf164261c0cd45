"""Stare-mode parts on synthetic data: MPC 80 columns, plate constants, the mover search, the planner."""

import datetime as dt
import math

import numpy as np
import pytest

from host.stare import mpc
from host.stare.movers import FrameSources, find_mover
from host.stare.plate import ARCSEC, PlateError, solve_plate
from host.stare.refcat import deproject, project

UTC = dt.UTC


# ---- MPC ----

def test_mpc_line_columns_as_the_mpc_defines_them():
    when = dt.datetime(2005, 3, 10, 22, 39, 21, 600000, tzinfo=UTC)           # 0.94400 of the day
    ra = math.radians((13 + 24 / 60 + 49.123 / 3600) * 15)
    dec = -math.radians(11 + 6 / 60 + 58.47 / 3600)
    line = mpc.observation(when, ra, dec, "095", number=94, mag=12.94)
    assert len(line) == 80
    assert line[0:5] == "00094" and line[5:12] == " " * 7 and line[12:14] == "  " and line[14] == "C"
    assert line[15:32] == "2005 03 10.94400 "
    assert line[32:44] == "13 24 49.12 "
    assert line[44:56] == "-11 06 58.5  "[:12]
    assert line[56:65] == " " * 9 and line[65:71] == "12.9 V" and line[71:77] == " " * 6 and line[77:80] == "095"
    back = mpc.parse_observation(line)
    assert abs((back["when"] - when).total_seconds()) < 0.5                  # 5 decimals of a day: 0.86 s
    assert abs(back["ra"] - ra) / ARCSEC < 0.08 and abs(back["dec"] - dec) / ARCSEC < 0.06
    assert back["code"] == "095" and back["mag"] == 12.9


def test_mpc_rounding_carries_and_packing():
    # 23h59m59.999s rounds to 00 00 00.00, a -0.04" Dec is +00 00 00.0 (no negative zero)
    line = mpc.observation(dt.datetime(2026, 1, 1, tzinfo=UTC), math.radians(359.9999999), -0.04 * ARCSEC, "I41",
                           designation="K26A01B")
    assert line[32:44] == "00 00 00.00 " and line[44:56] == "+00 00 00.0 " and line[5:12] == "K26A01B"
    assert (
        mpc.pack_number(94) == "00094" and mpc.pack_number(100_000) == "A0000" and mpc.pack_number(619_999) == "z9999"
    )
    for bad in (0, 620_000):
        with pytest.raises(ValueError):
            mpc.pack_number(bad)
    with pytest.raises(ValueError, match="observatory code"):
        mpc.observation(dt.datetime(2026, 1, 1, tzinfo=UTC), 0.0, 0.0, "95")
    with pytest.raises(ValueError, match="at most 7"):
        mpc.observation(dt.datetime(2026, 1, 1, tzinfo=UTC), 0.0, 0.0, "095", designation="TOOLONG1")


# ---- plate constants ----

def _field(seed=1, n=40, ra0=3.5, dec0=-0.19, half_arcsec=300.0):
    rng = np.random.default_rng(seed)
    xi = rng.uniform(-half_arcsec, half_arcsec, n) * ARCSEC
    eta = rng.uniform(-half_arcsec, half_arcsec, n) * ARCSEC
    ra, dec = deproject(xi, eta, ra0, dec0)
    return ra, dec, rng.uniform(10, 15, n)


@pytest.mark.parametrize("rot_deg,parity", [(0.0, 1), (37.3, 1), (181.0, -1)])
def test_plate_constants_recover_the_sky_whatever_the_sensor_orientation(rot_deg, parity):
    ra, dec, mag = _field()
    ra0, dec0, scale = 3.5, -0.19, 0.67
    # the true frame centre is 40" off the hint; the sensor is rotated and maybe mirrored
    tc_ra, tc_dec = ra0 + 40 * ARCSEC / math.cos(dec0), dec0 - 25 * ARCSEC
    xi, eta, _ = project(ra, dec, tc_ra, tc_dec)
    c, s = math.cos(math.radians(rot_deg)), math.sin(math.radians(rot_deg))
    px = (c * xi - s * parity * eta) / (scale * ARCSEC) * 1.003          # a 0.3 % scale error too
    py = (s * xi + c * parity * eta) / (scale * ARCSEC) * 1.003
    rng = np.random.default_rng(2)
    xy = np.column_stack([px, py]) + rng.normal(0, 0.05, (len(px), 2))
    keep = np.abs(xy).max(axis=1) < 500                                   # inside the 1024-px frame
    hx, he, _ = project(ra, dec, ra0, dec0)
    pl = solve_plate(xy[keep], 10 ** (-0.4 * (mag[keep] - 25)), np.ones(keep.sum(), bool), hx, he, mag, ra0, dec0,
                     scale)
    r, d = pl.sky(xy[keep, 0], xy[keep, 1])
    err = np.hypot((r - ra[keep]) * math.cos(dec0), d - dec[keep]) / ARCSEC
    assert pl.n_ref >= 0.9 * keep.sum() and err.max() < 0.15 and pl.rms_arcsec < 0.06
    assert abs(pl.scale_arcsec - scale / 1.003) < 0.002
    assert abs(pl.zero_point - 25) < 1e-6                                 # mag = 25 - 2.5 log10 flux


def test_a_frame_of_the_wrong_field_is_refused():
    ra, dec, mag = _field(seed=1)
    other, odec, _ = _field(seed=9)
    xi, eta, _ = project(other, odec, 3.5, -0.19)
    xy = np.column_stack([xi, eta]) / (0.67 * ARCSEC)
    hx, he, _ = project(ra, dec, 3.5, -0.19)
    with pytest.raises(PlateError):
        solve_plate(xy, np.ones(len(xy)), np.ones(len(xy), bool), hx, he, mag, 3.5, -0.19, 0.67)


# ---- the mover ----

def _frames(n=5, rate_arcsec_h=20.0, pa_deg=250.0, dt_s=280.0, with_object=True, seed=3):
    ra, dec, mag = _field(seed=seed, n=30)
    rng = np.random.default_rng(seed)
    ra0, dec0 = 3.5, -0.19
    stray = deproject(np.array([50 * ARCSEC]), np.array([-70 * ARCSEC]), ra0, dec0)   # a star no catalogue has
    out = []
    for k in range(n):
        t = k * dt_s
        d = rate_arcsec_h * t / 3600
        oxi = (-120 + d * math.sin(math.radians(pa_deg))) * ARCSEC
        oeta = (80 + d * math.cos(math.radians(pa_deg))) * ARCSEC
        o_ra, o_dec = deproject(np.array([oxi]), np.array([oeta]), ra0, dec0)
        r = np.concatenate([ra, stray[0]] + ([o_ra] if with_object else []))
        de = np.concatenate([dec, stray[1]] + ([o_dec] if with_object else []))
        noise = rng.normal(0, 0.08 * ARCSEC, (2, len(r)))
        isref = np.zeros(len(r), bool)
        isref[:len(ra)] = True
        out.append(FrameSources(t, r + noise[0] / math.cos(dec0), de + noise[1], np.full(len(r), 13.0), isref))
    return out


def test_the_mover_is_found_by_its_motion_and_the_uncatalogued_star_is_not_it():
    tr = find_mover(_frames())
    assert tr is not None and tr.frames == [0, 1, 2, 3, 4]
    assert all(i == 31 for i in tr.det)                                   # the object, not the stray star (30)
    assert abs(tr.rate_arcsec_h - 20.0) < 0.5 and abs(tr.pa_deg - 250.0) < 3
    assert max(tr.fit_residual_arcsec) < 0.3


def test_no_mover_without_one_and_too_little_motion_is_not_motion():
    assert find_mover(_frames(with_object=False)) is None
    assert find_mover(_frames(rate_arcsec_h=0.5)) is None                  # 0.16" over the series: a star
    two = find_mover(_frames(n=2, dt_s=1200))
    assert two is not None and len(two.frames) == 2
    with pytest.raises(ValueError, match="at least 2 frames"):
        find_mover(_frames(n=1))


def _mover_by_loops(frames, static_arcsec=1.5, tol_arcsec=1.5, max_rate_arcsec_h=3600.0, min_motion_arcsec=4.0):
    """The search written as the module's docstring says it, one detection and one motion at a
    time: the reference the array search must agree with.  Returns (frames, detections) or None."""
    from host.stare.movers import _plane
    n = len(frames)
    pts = _plane(frames, float(frames[0].ra[0]), float(frames[0].dec[0]))
    cands = []
    for k, f in enumerate(frames):
        ok = []
        for i in range(len(f.ra)):
            if f.is_reference[i]:
                continue
            seen = sum(1 for m in range(n) if m != k and len(pts[m]) and
                       np.min(np.hypot(*(pts[m] - pts[k][i]).T)) <= static_arcsec)
            if seen < max(1, n - 2):
                ok.append(i)
        cands.append(ok)
    t = np.array([f.t_s for f in frames])
    span = float(t.max() - t.min())
    need = 2 if n == 2 else 3
    best, best_key = None, None
    for a in range(n):
        for b in range(a + 1, n):
            dt = t[b] - t[a]
            for i in cands[a]:
                for j in cands[b]:
                    v = (pts[b][j] - pts[a][i]) / dt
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
    return cands, best


@pytest.mark.parametrize("seed", [11, 12, 13, 14, 15, 16])
def test_the_array_search_picks_the_motion_the_loops_pick(seed):
    """Crowded fields: uncatalogued stars, noise detections that come and go, two movers and
    frames with a dropped detection; the array search must choose what the plain loops choose."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 6))
    ra0, dec0 = 3.5, -0.19
    fixed = rng.uniform(-100, 100, (25, 2))                     # stars, arcsec
    movers = [(rng.uniform(-60, 60, 2), rng.uniform(-0.02, 0.02, 2)) for _ in range(2)]
    frames = []
    for k in range(n):
        t = k * float(rng.uniform(200, 400))
        pos = [fixed, *[(p + v * t)[None, :] for p, v in movers], rng.uniform(-80, 80, (40, 2))]
        xy = np.concatenate(pos) + rng.normal(0, 0.3, (sum(len(p) for p in pos), 2))     # 40 noise detections
        keep = rng.random(len(xy)) > 0.05
        xy = xy[keep]
        r, d = deproject(xy[:, 0] * ARCSEC, xy[:, 1] * ARCSEC, ra0, dec0)
        isref = np.zeros(len(xy), bool)
        isref[: int(keep[:8].sum())] = True                    # the first catalogued
        frames.append(FrameSources(t, r, d, np.full(len(xy), 14.0), isref))
    cands, want = _mover_by_loops(frames)
    from host.stare.movers import _candidates, _plane
    pts = _plane(frames, float(frames[0].ra[0]), float(frames[0].dec[0]))
    assert [list(c) for c in _candidates(pts, [f.is_reference for f in frames], n, 1.5)] == cands
    got = find_mover(frames)
    assert want is not None
    assert (got.frames, got.det) == tuple(want)
