"""Seed 000's own pointing procedures (P0-5 … P0-9, §5.2-5.4) on a mount, with real plate solves.

The project's variants stay in workflows.py (error_run: gotos over chosen places, a 1' *Dec*
offset; kx_run: tracking off, the axis stopped).  These are the paper's procedures, step for
step, through the same Alpaca telescope and camera (SEEDS.md numbers them):

P0-6 ``absolute_run``  Sync at the zenith, lower the tube in RA in one-hour steps, t = 0 → 20 h
    and back 20 → 0 h (the commanded places the same both ways), at each step the telescope's
    RA/Dec reading minus the solve; the mean of ``iterations`` runs (the paper: 3; Table 2).
P0-7 ``relative_run``  at t = 0, 23, 22, 21, 20 h: Sync there, lower the tube toward the horizon
    by one minute of RA with the Dec axis clamped (a pulse offset: the Dec axis is not
    commanded at all), solve, the reading minus the solve (Table 3).
P0-8 ``flip_run``  Sync near the zenith, move the tube to the other side of the pier on the same
    place (SideOfPier), solve, the reading minus the solve.  The paper's "add or subtract 12 h"
    is for its raw counters; the bridge's reading is already sky coordinates.
P0-5 ``kx_tracking_run``  K_x with tracking on: t1, t2 about 30° from the zenith on opposite
    sides (HA -2 h and +2 h), dX the counter difference between them at the board's present
    K_x (dX only sets the length of the move; K_x comes from the solves); then repeatedly: at t1
    solve, move by dX with tracking on (the board's offset move: the tracked sky position
    changes by exactly dX), solve; dt = the observed hour-angle change at fixed time.  Eq (19)
    on the pairs, written as the CSV `python -m host.tools kx` reads.
P0-9 ``correction_run``  §5.4 after a goto: solve, and either (a) move by the measured error
    (an offset move) or (b) Sync on the solved place and go to the target again; the residual
    of each, both from the same uncorrected goto.

Readings.  t = 0 h is taken 0.05 h (3 min) east of the meridian ("near the zenith" in the
paper): the bridge then puts the tube on the pier side it uses for the eastern sky, and the
absolute and relative runs stay on that one side (a flip between the Sync and the steps would
add P0-8's error to P0-6's).  "One minute" in RA is one minute of time (15' on the axis); the
paper counts RA and t in time units throughout.  A Sync here is the paper's counter re-zero
(skyaxis:sync.rezero: no pointing-model point is added); the pointing model the bridge already
has stays in force (clear it first with skyaxis:pointing.clear to measure the bare mount as
the paper did: the answers say how many points it had).  A frame that does not solve is
recorded and the run goes on.  Errors: ``sep_arcsec`` the separation, ``ra_arcsec`` and
``dec_arcsec`` the reading minus the solve on the sky (RA times cos Dec).
"""

from __future__ import annotations

import datetime as dt
import json
import math
import statistics
from collections.abc import Callable

from host.platesolve.frames import solve_camera
from host.platesolve.solver import NotSolved
from host.platesolve.workflows import _clock, _wait_slew, separation_arcsec, write_kx_log

TABLE2_T_H = (0, 23, 22, 21, 20, 21, 22, 23, 0)
TABLE3_T_H = (0, 23, 22, 21, 20)
ZENITH_HA_H = -0.05                     # "near the zenith": 3 minutes east of the meridian


def ha_of_t(t_h: float) -> float:
    """The paper's t (0..24 h, 23 h = one hour east) as a signed hour angle in hours; t = 0 → -0.05 h."""
    ha = t_h - 24.0 if t_h > 12 else float(t_h)
    return ZENITH_HA_H if ha == 0 else ha


def _act(tel, name: str, arg: str = ""):
    v = tel.Action(name, arg)
    return json.loads(v) if isinstance(v, str) else v


def _goto_ha(tel, ha_h: float, dec_deg: float, kw) -> tuple[float, float]:
    ra = (tel.SiderealTime - ha_h) % 24
    tel.SlewToCoordinatesAsync(ra, dec_deg)
    _wait_slew(tel, _clock(kw))
    return ra, dec_deg


def _solve(tel, camera, solver, focal_mm, exposure_s, kw):
    return solve_camera(camera, solver, focal_mm, exposure_s, near=(tel.RightAscension, tel.Declination), **kw)


def _offset_and_solve(tel, dx_ra: int, camera, solver, focal_mm, exposure_s, kw):
    """Move the RA axis by dx_ra pulses with tracking on and Dec not commanded, then solve."""
    tel.Action("skyaxis:offset.pulses", f"{dx_ra} 0")
    _wait_slew(tel, _clock(kw))
    return _solve(tel, camera, solver, focal_mm, exposure_s, kw)


def _error(tel, sol) -> dict:
    """The telescope's reading (tracking: constant over the exposure) minus the solve."""
    ra, dec = tel.RightAscension * 15, tel.Declination
    d_ra = math.remainder(ra - sol.ra_app_deg, 360) * 3600 * math.cos(math.radians(dec))
    return {"sep_arcsec": separation_arcsec(ra, dec, sol.ra_app_deg, sol.dec_app_deg),
            "ra_arcsec": d_ra, "dec_arcsec": (dec - sol.dec_app_deg) * 3600, "when": sol.when,
            "solve_sigma_arcsec": sol.sigma_arcsec}


def _rezero_on(tel, sol) -> None:
    tel.Action("skyaxis:sync.rezero", f"{sol.ra_app_deg / 15:.9f} {sol.dec_app_deg:.9f}")


def _model_points(tel) -> int:
    try:
        return int(_act(tel, "skyaxis:pointing")["points"])
    except (KeyError, TypeError, ValueError):
        return -1


def absolute_run(tel, camera, solver, focal_mm: float, exposure_s: float, iterations: int = 3,
                 t_h=TABLE2_T_H, progress: Callable[[str], None] = lambda s: None, **kw) -> dict:
    """P0-6 (Table 2): per iteration a zenith Sync, then the steps; the mean error per step."""
    lat = tel.SiteLatitude
    points = _model_points(tel)
    runs = []
    for it in range(iterations):
        _goto_ha(tel, ZENITH_HA_H, lat, kw)
        side = tel.SideOfPier
        try:
            _rezero_on(tel, _solve(tel, camera, solver, focal_mm, exposure_s, kw))
        except NotSolved as e:
            progress(f"iteration {it + 1}: the zenith frame did not solve ({e}): iteration skipped")
            continue
        row = []
        for t in t_h:
            _goto_ha(tel, ha_of_t(t), lat, kw)
            if tel.SideOfPier != side:
                raise RuntimeError(f"the mount changed pier side at t = {t} h: the run must stay on one side")
            try:
                e = _error(tel, _solve(tel, camera, solver, focal_mm, exposure_s, kw))
            except NotSolved as err:
                progress(f"iteration {it + 1}, t = {t} h: not solved ({err})")
                e = None
            row.append(e)
            if e:
                progress(f"iteration {it + 1}, t = {t:>2} h: {e['sep_arcsec']:.2f}\"")
        runs.append(row)
    mean = []
    for k in range(len(t_h)):
        vals = [r[k]["sep_arcsec"] for r in runs if r[k] is not None]
        mean.append(statistics.fmean(vals) if vals else float("nan"))
    return {"procedure": "P0-6", "t_h": list(t_h), "mean_arcsec": mean, "runs": runs,
            "model_points": points}


def relative_run(tel, camera, solver, focal_mm: float, exposure_s: float, iterations: int = 1,
                 t_h=TABLE3_T_H, progress: Callable[[str], None] = lambda s: None, **kw) -> dict:
    """P0-7 (Table 3): at each t a Sync, a one-minute RA step toward the horizon with Dec clamped, a solve."""
    lat = tel.SiteLatitude
    out = []
    for t in t_h:
        errs = []
        for _ in range(iterations):
            _goto_ha(tel, ha_of_t(t), lat, kw)
            try:
                s0 = _solve(tel, camera, solver, focal_mm, exposure_s, kw)
                _rezero_on(tel, s0)
                ppr = float(_act(tel, "skyaxis:status")["ra_ppr"])
                dx = -int(round(ppr / 1440))            # one minute of time: hour angle down, toward the east
                e = _error(tel, _offset_and_solve(tel, dx, camera, solver, focal_mm, exposure_s, kw))
            except NotSolved as err:
                progress(f"t = {t} h: not solved ({err})")
                continue
            e["dx_pulses"] = dx
            e["sync_sigma_arcsec"] = s0.sigma_arcsec      # the Sync's solve: its noise is in the result too
            errs.append(e)
        out.append(errs)
        if errs:
            progress(f"t = {t:>2} h: {statistics.fmean(x['sep_arcsec'] for x in errs):.3f}\"")
    mean = [statistics.fmean(x["sep_arcsec"] for x in errs) if errs else float("nan") for errs in out]
    return {"procedure": "P0-7", "t_h": list(t_h), "mean_arcsec": mean, "runs": out}


def flip_run(tel, camera, solver, focal_mm: float, exposure_s: float, iterations: int = 1,
             progress: Callable[[str], None] = lambda s: None, **kw) -> dict:
    """P0-8: Sync near the zenith on one side, the same place from the other side, solve."""
    lat = tel.SiteLatitude
    out = []
    for it in range(iterations):
        ra, dec = _goto_ha(tel, ZENITH_HA_H, lat, kw)
        side = int(tel.SideOfPier)
        try:
            _rezero_on(tel, _solve(tel, camera, solver, focal_mm, exposure_s, kw))
            tel.SideOfPier = _pier_side(1 - side)      # re-slews to the same RA/Dec on the other side
            _wait_slew(tel, _clock(kw))
            if int(tel.SideOfPier) == side:
                raise RuntimeError("the mount did not change pier side")
            e = _error(tel, _solve(tel, camera, solver, focal_mm, exposure_s, kw))
        except NotSolved as err:
            progress(f"flip {it + 1}: not solved ({err})")
            continue
        e["from_side"], e["to_side"] = side, 1 - side
        out.append(e)
        progress(f"flip {it + 1}: {e['sep_arcsec']:.1f}\" (RA {e['ra_arcsec']:+.1f}\", Dec {e['dec_arcsec']:+.1f}\")")
    rms = math.sqrt(statistics.fmean(e["sep_arcsec"] ** 2 for e in out)) if out else float("nan")
    return {"procedure": "P0-8", "runs": out, "rms_arcsec": rms}


def _pier_side(v: int):
    """0 pierEast, 1 pierWest as the client library wants it (alpyca: its PierSide enum)."""
    try:
        from alpaca.telescope import PierSide
    except ImportError:
        return v
    return PierSide(v)


def _observed_ra_arcsec(astro, sol) -> float:
    """The solved place as an observed (refracted) RA at its mid-exposure: LAST - observed HA.  The
    axis turns in the observed hour angle; refraction differs by ~10" between t1 and t2."""
    mid = dt.datetime.fromisoformat(sol.when)
    _, _, hob, _ = astro.apparent_to_observed(math.radians(sol.ra_app_deg), math.radians(sol.dec_app_deg), mid)
    return math.degrees(astro.last_rad(mid) - hob) * 3600


def kx_tracking_run(tel, camera, solver, focal_mm: float, exposure_s: float, t1_h: float = -2.0,
                    t2_h: float = 2.0, dec_deg: float | None = None, repeats: int = 2,
                    log_path: str | None = None, progress: Callable[[str], None] = lambda s: None,
                    **kw) -> dict:
    """P0-5 with tracking on: (dX, dt) pairs, dt = the observed hour-angle change (arcsec) at fixed time."""
    from host.astro.astrometry import Astrometry, Site
    astro = Astrometry(Site(latitude_deg=tel.SiteLatitude, longitude_deg=tel.SiteLongitude,
                            elevation_m=tel.SiteElevation))
    dec = tel.SiteLatitude if dec_deg is None else dec_deg
    ppr = float(_act(tel, "skyaxis:status")["ra_ppr"])
    dx = int(round(ppr * (t2_h - t1_h) / 24))
    rows = []
    tel.Tracking = True
    for k in range(repeats):
        _goto_ha(tel, t1_h, dec, kw)
        try:
            a1 = _observed_ra_arcsec(astro, _solve(tel, camera, solver, focal_mm, exposure_s, kw))
            a2 = _observed_ra_arcsec(astro, _offset_and_solve(tel, dx, camera, solver, focal_mm, exposure_s, kw))
        except NotSolved as e:
            progress(f"repeat {k + 1}: not solved ({e})")
            continue
        d_ha = -math.remainder(a2 - a1, 1296000.0)       # tracking on: RA falls as the hour angle grows
        rows.append((dx, d_ha))
        progress(f"repeat {k + 1}: dX = {dx} pulses, dt = {d_ha:.3f}\" ({d_ha / dx:.9f}\"/pulse)")
    if log_path:
        write_kx_log(log_path, rows)
    return {"procedure": "P0-5", "rows": rows, "log": log_path, "ppr_board": ppr}


def correction_run(tel, camera, solver, focal_mm: float, exposure_s: float, t_h: float = 21.0,
                   dec_offset_deg: float = -20.0, progress: Callable[[str], None] = lambda s: None,
                   **kw) -> dict:
    """P0-9 (§5.4): after a goto to t (Dec = the zenith's + dec_offset_deg), (a) move by the measured
    error, (b) Sync on the solved place and goto again; the error before and the residual of each."""
    dec = tel.SiteLatitude + dec_offset_deg
    res = {"procedure": "P0-9", "t_h": t_h, "dec_deg": dec}
    for variant in ("move_by_error", "resync_goto"):
        ra, _ = _goto_ha(tel, ha_of_t(t_h), dec, kw)
        try:
            s1 = _solve(tel, camera, solver, focal_mm, exposure_s, kw)
            before = separation_arcsec(ra * 15, dec, s1.ra_app_deg, s1.dec_app_deg)
            if variant == "move_by_error":
                d_ra = math.remainder(ra * 15 - s1.ra_app_deg, 360) * 3600      # arcsec of RA
                tel.Action("skyaxis:offset.sky", f"{d_ra:.4f} {(dec - s1.dec_app_deg) * 3600:.4f}")
            else:
                _rezero_on(tel, s1)
                tel.SlewToCoordinatesAsync(ra, dec)
            _wait_slew(tel, _clock(kw))
            s2 = _solve(tel, camera, solver, focal_mm, exposure_s, kw)
        except NotSolved as e:
            progress(f"{variant}: not solved ({e})")
            continue
        after = separation_arcsec(ra * 15, dec, s2.ra_app_deg, s2.dec_app_deg)
        res[variant] = {"before_arcsec": before, "after_arcsec": after}
        progress(f"{variant}: {before:.1f}\" -> {after:.2f}\"")
    return res
