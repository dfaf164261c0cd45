"""Workflows that solve frames on a mount (seed 000 §5.2-5.4), each runnable from `python -m host.tools solve`.

Owns: ``solve_and_sync``; ``center`` -- seed 000 §5.4's automatic correction: slew, solve,
and while the solved place is more than the tolerance from the target, Sync on the solved
place and slew again; ``model_points`` -- slew over a grid of the sky above a minimum
altitude, solve, and Sync on every solved place (after the first Sync the bridge keeps
each as a pointing-model point and refits: docs/pointing.md); ``error_run`` -- seed 000
§5.3's absolute error (goto, solve: solved minus commanded) and relative error (a 1'
offset, solve again: the measured offset minus 1'), written as the log
`python -m host.tools pointing-errors` reads; ``kx_run`` -- seed 000 §5.2: tracking off,
the RA axis stopped at several hour angles, at each the machine coordinate X (the
bridge's skyaxis:status) and a solve, the observed hour angle at mid-exposure (ERFA, the
site's air from its defaults: refraction changes between positions); the
pairs (dX, dt) against the first are eq (19)'s measurements, written as the CSV
`python -m host.tools kx` reads.  A frame that does not solve changes
nothing: no Sync, no model point; the runs record it and go on.

Every workflow takes clock= (monotonic(), sleep(): handed in by host/wiring.py, never the
wall clock read here) for its waits, and passes it on to solve_camera with the other keywords.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable

from host.platesolve.frames import solve_camera
from host.platesolve.solver import NotSolved, Solution


def separation_arcsec(ra1_deg, dec1_deg, ra2_deg, dec2_deg) -> float:
    r1, d1, r2, d2 = map(math.radians, (ra1_deg, dec1_deg, ra2_deg, dec2_deg))
    c = math.sin(d1) * math.sin(d2) + math.cos(d1) * math.cos(d2) * math.cos(r1 - r2)
    return math.degrees(math.acos(max(-1.0, min(1.0, c)))) * 3600


def _clock(kw):
    if "clock" not in kw:
        raise TypeError("the plate-solve workflows need clock= (host/wiring.py's WallClock at a telescope)")
    return kw["clock"]


def _wait_slew(tel, clock, timeout_s: float = 300.0) -> None:
    t_end = clock.monotonic() + timeout_s
    while tel.Slewing:
        if clock.monotonic() > t_end:
            raise NotSolved("the mount is still slewing after the timeout")
        clock.sleep(0.05)


def solve_and_sync(tel, camera, solver, focal_mm: float, exposure_s: float, **kw) -> Solution:
    """Solve where the mount points and Sync it there (topocentric apparent, as the bridge speaks)."""
    sol = solve_camera(camera, solver, focal_mm, exposure_s, near=(tel.RightAscension, tel.Declination), **kw)
    tel.SyncToCoordinates(sol.ra_app_deg / 15, sol.dec_app_deg)
    return sol


def center(tel, camera, solver, ra_h: float, dec_deg: float, focal_mm: float, exposure_s: float,
           tolerance_arcsec: float = 2.0, max_iterations: int = 3, settle_s: float = 0.0,
           progress: Callable[[str], None] = lambda s: None, **kw) -> list[dict]:
    """Seed 000 §5.4: goto, solve, and until within tolerance (at most max_iterations corrections):
    Sync on the solved place, goto again.  Returns one row per solve (its error, arcsec)."""
    rows = []
    tel.SlewToCoordinatesAsync(ra_h, dec_deg)
    _wait_slew(tel, _clock(kw))
    for k in range(max_iterations + 1):
        if settle_s:
            _clock(kw).sleep(settle_s)
        sol = solve_camera(camera, solver, focal_mm, exposure_s, near=(ra_h, dec_deg), **kw)
        err = separation_arcsec(sol.ra_app_deg, sol.dec_app_deg, ra_h * 15, dec_deg)
        rows.append({"iteration": k, "error_arcsec": err, "solve_s": sol.solve_s, "stars": sol.stars,
                     "sigma_arcsec": sol.sigma_arcsec})
        progress(f"iteration {k}: {err:.1f}\" from the target ({sol.stars} stars, solved in {sol.solve_s:.1f} s)")
        if err <= tolerance_arcsec or k == max_iterations:
            break
        tel.SyncToCoordinates(sol.ra_app_deg / 15, sol.dec_app_deg)
        tel.SlewToCoordinatesAsync(ra_h, dec_deg)
        _wait_slew(tel, _clock(kw))
    return rows


def _radec_of_altaz(tel, az_deg: float, alt_deg: float) -> tuple[float, float]:
    """The apparent place at (az, alt) now (geometric: refraction is the bridge's business)."""
    lat = math.radians(tel.SiteLatitude)
    a, e = math.radians(az_deg), math.radians(alt_deg)
    dec = math.asin(math.sin(lat) * math.sin(e) + math.cos(lat) * math.cos(e) * math.cos(a))
    ha = math.atan2(-math.sin(a) * math.cos(e), math.cos(lat) * math.sin(e) - math.sin(lat) * math.cos(e) * math.cos(a))
    return (tel.SiderealTime - math.degrees(ha) / 15) % 24, math.degrees(dec)


def sky_grid(n: int, min_alt_deg: float = 25.0) -> list[tuple[float, float]]:
    """n (az, alt) points spread over the sky above min_alt (a golden-angle spiral in cos(zenith distance))."""
    out = []
    zmax = math.radians(90 - min_alt_deg)
    for k in range(n):
        z = math.acos(1 - (1 - math.cos(zmax)) * (k + 0.5) / n)
        out.append(((k * 137.50776) % 360, 90 - math.degrees(z)))
    return out


def model_points(tel, camera, solver, focal_mm: float, exposure_s: float, n: int = 12, min_alt_deg: float = 25.0,
                 progress: Callable[[str], None] = lambda s: None, **kw) -> list[dict]:
    """Slew over n sky points, solve, Sync on each solved place: the bridge's pointing model learns."""
    rows = []
    for k, (az, alt) in enumerate(sky_grid(n, min_alt_deg)):
        ra, dec = _radec_of_altaz(tel, az, alt)
        tel.SlewToCoordinatesAsync(ra, dec)
        _wait_slew(tel, _clock(kw))
        try:
            sol = solve_camera(camera, solver, focal_mm, exposure_s, near=(ra, dec), **kw)
        except NotSolved as e:
            rows.append({"point": k, "az_deg": az, "alt_deg": alt, "solved": False, "why": str(e)})
            progress(f"point {k + 1}/{n} at A {az:.0f} E {alt:.0f}: not solved: {e}")
            continue
        err = separation_arcsec(sol.ra_app_deg, sol.dec_app_deg, ra * 15, dec)
        tel.SyncToCoordinates(sol.ra_app_deg / 15, sol.dec_app_deg)
        rows.append({"point": k, "az_deg": az, "alt_deg": alt, "solved": True, "error_arcsec": err,
                     "stars": sol.stars})
        progress(f"point {k + 1}/{n} at A {az:.0f} E {alt:.0f}: {err:.1f}\" off, synced")
    return rows


def error_run(tel, camera, solver, focal_mm: float, exposure_s: float, targets: list[tuple[float, float]],
              offset_arcmin: float = 1.0, log_path: str | None = None,
              progress: Callable[[str], None] = lambda s: None, **kw) -> dict:
    """Seed 000 §5.3 with real solves: targets are (hour angle h, Dec deg); each one's absolute error
    (solved minus commanded, arcsec) and relative error (a Dec offset of offset_arcmin, measured
    minus commanded); returns the rows and writes the pointing-errors log if log_path is given."""
    rows = []
    for ha, dec in targets:
        ra = (tel.SiderealTime - ha) % 24
        tel.SlewToCoordinatesAsync(ra, dec)
        _wait_slew(tel, _clock(kw))
        try:
            s1 = solve_camera(camera, solver, focal_mm, exposure_s, near=(ra, dec), **kw)
            tel.SlewToCoordinatesAsync(ra, dec + offset_arcmin / 60)
            _wait_slew(tel, _clock(kw))
            s2 = solve_camera(camera, solver, focal_mm, exposure_s, near=(ra, dec + offset_arcmin / 60), **kw)
        except NotSolved as e:
            progress(f"HA {ha:+.2f} h Dec {dec:+.1f}: not solved: {e}")
            continue
        absolute = separation_arcsec(s1.ra_app_deg, s1.dec_app_deg, ra * 15, dec)
        moved = separation_arcsec(s1.ra_app_deg, s1.dec_app_deg, s2.ra_app_deg, s2.dec_app_deg)
        relative = moved - offset_arcmin * 60
        rows.append({"ha_h": ha, "dec_deg": dec, "absolute_arcsec": absolute, "relative_arcsec": relative})
        progress(f"HA {ha:+.2f} h Dec {dec:+.1f}: absolute {absolute:.2f}\", relative {relative:+.3f}\"")
    if log_path:
        with open(log_path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["kind", "ha_h", "commanded_arcsec", "measured_arcsec"])
            for r in rows:
                w.writerow(["absolute", f"{r['ha_h']:.4f}", "0", f"{r['absolute_arcsec']:.3f}"])
                w.writerow(["relative", f"{r['ha_h']:.4f}", f"{offset_arcmin * 60:.3f}",
                            f"{offset_arcmin * 60 + r['relative_arcsec']:.3f}"])
    return {"rows": rows, "log": log_path}


def kx_run(tel, camera, solver, focal_mm: float, exposure_s: float, has_h: list[float], dec_deg: float = 20.0,
           log_path: str | None = None, progress: Callable[[str], None] = lambda s: None, **kw) -> dict:
    """Seed 000 §5.2 with real solves: for each hour angle (h) goto there, switch tracking off and
    let the axis stop, read X, solve; dt = the astrometric change of hour angle (arcsec) for the
    change dX of the machine coordinate against the first position."""
    import json

    from host.astro.astrometry import Astrometry, Site
    astro = Astrometry(Site(latitude_deg=tel.SiteLatitude, longitude_deg=tel.SiteLongitude,
                            elevation_m=tel.SiteElevation))
    pts = []
    for ha in has_h:
        tel.Tracking = True
        tel.SlewToCoordinatesAsync((tel.SiderealTime - ha) % 24, dec_deg)
        _wait_slew(tel, _clock(kw))
        tel.Tracking = False                      # the axis stands: X holds still, the sky drifts
        clock = _clock(kw)
        t_end = clock.monotonic() + 60
        while json.loads(_status(tel))["ra_mode"] not in ("idle", "limit") and clock.monotonic() < t_end:
            clock.sleep(0.05)
        x = json.loads(_status(tel))["ra_x"]
        try:
            sol = solve_camera(camera, solver, focal_mm, exposure_s, near=(tel.RightAscension, dec_deg),
                               radius_deg=8.0, **kw)
        except NotSolved as e:
            progress(f"HA {ha:+.2f} h: not solved: {e}")
            continue
        from datetime import datetime
        mid = datetime.fromisoformat(sol.when)
        # the observed (refracted) hour angle: the axis turns in it, and refraction changes by ~10"
        # between positions an hour apart (eq 12 leaves refraction out; seed 000 §5.2 measures K_x)
        _, _, hob, _ = astro.apparent_to_observed(math.radians(sol.ra_app_deg), math.radians(sol.dec_app_deg), mid)
        ha_arcsec = math.degrees(hob) * 3600
        pts.append((x, ha_arcsec))
        progress(f"HA {ha:+.2f} h: X = {x} pulses, solved HA {ha_arcsec / 54000:+.5f} h")
    tel.Tracking = True
    rows = []
    for x, h in pts[1:]:
        d = (h - pts[0][1] + 648000) % 1296000 - 648000        # the HA change, wrapped to +-12 h
        rows.append((x - pts[0][0], d))
    if log_path:
        write_kx_log(log_path, rows)
    return {"rows": rows, "log": log_path}


def write_kx_log(path: str, rows) -> None:
    """(dX pulses, dt arcsec) pairs as the CSV `python -m host.tools kx` reads (eq 19)."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["dX_pulses", "dt_arcsec"])
        for dx, d in rows:
            w.writerow([dx, f"{d:.4f}"])


def _status(tel) -> str:
    v = tel.Action("skyaxis:status", "")
    return v if isinstance(v, str) else __import__("json").dumps(v)
