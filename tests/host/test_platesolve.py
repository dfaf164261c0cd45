"""Real plate solving in the loop: finder frames rendered from Hipparcos 2 at the simulated
mount's true pointing, solved by astrometry.net's solve-field with the Tycho-2 index; the automatic
correction of seed 000 §5.4; and every way a frame can fail to solve, leaving mount and model alone.
In virtual time (tests/host/hostutil.py vobservatory): a solve takes no simulated time, its frame is
dated by its exposure; the Alpaca HTTP path of the cameras is tested in tests/host/test_camera.py."""

import datetime as dt
import json
import math
import os
import re
import shutil
import stat
import time

import pytest
from hostutil import fast_board, vobservatory

from host.astro.astrometry import Site
from host.platesolve.astrometry_net import AstrometryNet
from host.platesolve.frames import expose, solve_camera, write_fits
from host.platesolve.solver import Hint, NotSolved
from host.platesolve.workflows import center, separation_arcsec, solve_and_sync
from sim.sky import MountErrors, Sky

UTC0 = dt.datetime(2026, 12, 13, 22, 0, tzinfo=dt.UTC)
FINDER_MM = 55.0

if shutil.which("solve-field") is None:
    if os.environ.get("SKYAXIS_REQUIRE_ASTROMETRY"):
        raise RuntimeError("solve-field missing but SKYAXIS_REQUIRE_ASTROMETRY is set (.ci/run installs it)")
    pytest.skip("astrometry.net's solve-field is not installed (apt install astrometry.net "
                "astrometry-data-tycho2-10-19-littleendian)", allow_module_level=True)


def _observatory(tmp_path, errors, seed=41):
    """(vs, the simulated cameras, telescope, finder camera, clock) on a tracking mount."""
    vs, t, cams, clock = vobservatory(tmp_path, fast_board(seed=seed), Sky(Site(), errors), UTC0, seed=seed)
    t.Tracking = True
    cams[1].Connected = True
    return vs, [c._dev.cam for c in cams], t, cams[1], clock


def _point(vs, t, ha_h, dec):
    ra = (vs.mount.astro.last_rad(vs.clock.now()) * 12 / math.pi - ha_h) % 24
    t.SlewToCoordinatesAsync(ra, dec)
    assert vs.until(lambda: not t.Slewing, 120)
    return ra


def test_automatic_correction_brings_a_15_arcmin_goto_error_within_2_arcsec(tmp_path):
    errors = MountErrors.none()
    errors.ih, errors.id = 740.0, -715.0                      # index errors: the goto lands 15' off
    vs, sims, t, cam, clock = _observatory(tmp_path, errors)
    ra = (vs.mount.astro.last_rad(clock.now()) * 12 / math.pi - 1.2) % 24
    rows = center(t, cam, AstrometryNet(clock=clock), ra, 40.0, FINDER_MM, 5.0, tolerance_arcsec=2.0,
                  max_iterations=3, settle_s=0.5, clock=clock)
    # seed 000 §5.2 on the same mount (index errors do not change K_x): the RA axis stopped at
    # three hour angles, X and a solve at each, eq (19) from the pairs
    from host.platesolve.workflows import kx_run
    from host.tools import kx
    kx_log = str(tmp_path / "kx.csv")
    run = kx_run(t, cam, AstrometryNet(clock=clock), FINDER_MM, 3.0, [0.8, 1.3, 1.8], dec_deg=35.0,
                 log_path=kx_log, clock=clock)
    ppr_board = json.loads(json.dumps(t.Action("skyaxis:status", "")))["ra_ppr"]
    print("\n" + "\n".join(f"iteration {r['iteration']}: {r['error_arcsec']:.1f}\" ({r['stars']} stars, "
                           f"{r['solve_s']:.2f} s)" for r in rows))
    assert rows[0]["error_arcsec"] > 900                     # the uncorrected goto: over 15'
    assert rows[-1]["error_arcsec"] <= 2.0 and len(rows) - 1 <= 3
    assert len(run["rows"]) == 2
    res = kx.analyse(kx.load(kx_log, "arcsec"))
    print(f"K_x run: {run['rows']} -> {res}")
    ppr = res["pulses_per_rev"] if "pulses_per_rev" in res else 1_296_000 / res["kx_arcsec_per_pulse"]
    assert abs(ppr / ppr_board - 1) < 5e-5                    # 7.5 and 15 deg moves solved to ~0.5"


def test_solved_centre_is_the_true_pointing_and_bad_frames_say_why_and_change_nothing(tmp_path):
    vs, sims, t, cam, clock = _observatory(tmp_path, MountErrors.none())
    ra = _point(vs, t, 0.5, 25.0)
    # accuracy: against where the simulated sky put the optical axis during the exposure (its mean)
    sol = solve_camera(cam, AstrometryNet(clock=clock), FINDER_MM, 5.0, near=(ra, 25.0), clock=clock)
    truth = sims[1].last_pointing
    tr = math.atan2(sum(math.sin(p[0]) for p in truth), sum(math.cos(p[0]) for p in truth))
    td = sum(p[1] for p in truth) / len(truth)
    err = separation_arcsec(sol.ra_app_deg, sol.dec_app_deg, math.degrees(tr) % 360, math.degrees(td))
    print(f"\nsolved in {sol.solve_s:.2f} s, {sol.stars} stars, centre {err:.2f}\" from the truth "
          f"(sigma {sol.sigma_arcsec:.2f}\"), scale {sol.scale_arcsec:.3f}\"/px")
    assert sol.stars >= 15 and abs(sol.scale_arcsec - 14.06) < 0.05
    assert err < 1.0
    # the frame's rotation: the position angle of its up, against the sky's, with its uncertainty
    pa_true = math.degrees(math.atan2(sum(math.sin(p[2]) for p in truth), sum(math.cos(p[2]) for p in truth)))
    dpa = (sol.pa_deg - pa_true + 180) % 360 - 180
    print(f"position angle {sol.pa_deg:.4f} deg (+- {sol.pa_sigma_deg:.4f}), truth {pa_true:.4f}")
    assert sol.pa_sigma_deg < 0.01 and abs(dpa) < max(0.01, 5 * sol.pa_sigma_deg)
    finder = sims[1].model
    before = json.loads(t.Action("skyaxis:pointing", ""))["points"]
    solver = AstrometryNet(clock=clock)
    cases = {}

    def attempt(name, fn):
        with pytest.raises(NotSolved) as e:
            fn()
        cases[name] = str(e.value)

    # clouds: 2 % of the starlight and a bright sky
    finder.transparency, sky_mag = 0.02, finder.sky_mag_arcsec2
    finder.sky_mag_arcsec2 = 17.0
    attempt("clouds", lambda: solve_and_sync(t, cam, solver, FINDER_MM, 2.0, clock=clock))
    finder.transparency, finder.sky_mag_arcsec2 = 1.0, sky_mag
    # an empty field: nothing brighter than the camera's limit
    limit, finder.limit_mag = finder.limit_mag, -5.0
    attempt("empty", lambda: solve_and_sync(t, cam, solver, FINDER_MM, 2.0, clock=clock))
    finder.limit_mag = limit
    # a wrong scale hint: a 240 mm focal length for the 55 mm finder
    attempt("scale", lambda: solve_and_sync(t, cam, solver, 240.0, 2.0, timeout_s=4.0, clock=clock))
    # a corrupt file
    bad = tmp_path / "bad.fits"
    bad.write_bytes(b"SIMPLE  =                    T" + b"\0" * 500)
    attempt("corrupt", lambda: solver.solve(str(bad), Hint(13, 15), UTC0))
    # a solver that hangs
    hang = tmp_path / "solve-field"
    hang.write_text("#!/bin/sh\nsleep 120\n")
    hang.chmod(hang.stat().st_mode | stat.S_IEXEC)
    img, mid = expose(cam, 1.0, clock=clock)
    good = write_fits(str(tmp_path / "good.fits"), img, 1.0, mid, 3.75, FINDER_MM)
    t0 = time.monotonic()
    attempt("hang", lambda: AstrometryNet(clock=clock, command=str(hang)).solve(good, Hint(13, 15, timeout_s=2.0), mid))
    hung_s = time.monotonic() - t0
    after = json.loads(t.Action("skyaxis:pointing", ""))["points"]
    # the mount still points where it did: no Sync moved its idea of the sky
    pointed = (t.RightAscension - ra) * 15 * math.cos(math.radians(25.0)) * 3600, (t.Declination - 25.0) * 3600
    print("\n" + "\n".join(f"{k}: not solved: {v}" for k, v in cases.items()))
    assert "clouds" in cases["clouds"]
    # an empty field: no star, or a noise peak or two the detector kept - named as too few, with the causes
    assert re.search(r"no stars in the frame|only [12] star images? in the frame", cases["empty"]), cases["empty"]
    assert "clouds, a closed cover or too short an exposure" in cases["empty"]
    assert "3.22" in cases["scale"] or "2.9" in cases["scale"]        # the hinted scale is named
    assert "not a readable FITS image" in cases["corrupt"]
    assert "stopped" in cases["hang"] and hung_s < 15                  # the fake solver sleeps 120 s
    assert after == before
    assert abs(pointed[0]) < 30 and abs(pointed[1]) < 30


def test_model_points_and_an_error_run_with_real_solves(tmp_path):
    """Seed 000 §5.3-5.4 with solve-field: Sync on 5 solved points over the sky (the bridge's model
    learns them), then absolute and relative errors at two new places, logged for pointing-errors."""
    from host.platesolve.workflows import error_run, model_points
    from host.tools import pointing_errors
    sky_errors = MountErrors()                                # the default: 16" RMS after one Sync
    vs, sims, t, cam, clock = _observatory(tmp_path, sky_errors, seed=43)
    solver = AstrometryNet(clock=clock)
    rows = model_points(t, cam, solver, FINDER_MM, 3.0, n=5, min_alt_deg=40.0, clock=clock)
    model = json.loads(t.Action("skyaxis:pointing", ""))
    log = str(tmp_path / "errors.csv")
    run = error_run(t, cam, solver, FINDER_MM, 3.0, [(-1.5, 20.0), (2.0, 50.0)], log_path=log, clock=clock)
    print("\n" + "\n".join(f"point {r['point']}: {r.get('error_arcsec', float('nan')):.1f}\"" for r in rows))
    print(f"model: {model['points']} points, fit {model['fit'] and round(model['fit']['rms_arcsec'], 2)}\" RMS; "
          f"errors after: {[(round(r['absolute_arcsec'], 2), round(r['relative_arcsec'], 3)) for r in run['rows']]}")
    assert all(r["solved"] for r in rows) and model["points"] >= 5
    before = [r["error_arcsec"] for r in rows[1:3]]          # after the first (re-zeroing) Sync only
    assert max(before) > 8.0                                 # the uncorrected mount, as seed 000 measured
    assert len(run["rows"]) == 2
    assert max(r["absolute_arcsec"] for r in run["rows"]) < 0.5 * max(before)
    assert max(abs(r["relative_arcsec"]) for r in run["rows"]) < 1.0
    data = pointing_errors.load(log)                          # the tool reads what the run wrote
    assert len(data["absolute"]) == 2 and len(data["relative"]) == 2
