"""The pointing model end to end: Syncs through Alpaca build it, gotos through Alpaca use it.

The virtual board's true pointing comes from sim/sky.py (the default error
sources: polar misalignment, collimation, non-perpendicularity, flexure, air
the bridge misjudges); a plate solver reports where the telescope really
points.  Backlash and periodic error are switched off in the mechanics here:
they are not pointing-model terms (not fitted here) and would add
+-2" of approach-direction scatter.  The run is in virtual time (sim/vstack.py: the
telescope's Alpaca device driven member by member), on one pier side (no flips); the
flip and the 1' relative accuracy are asserted on the same sky in
tests/sim/test_sky.py.
"""

import datetime as dt
import json
import math

import erfa
from hostutil import fast_board, vobservatory

from host.astro.astrometry import Site
from sim.pointing_session import separation_arcsec
from sim.sky import MountErrors, PlateSolver, Sky, board_axes

UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)


def test_syncs_build_a_model_that_every_goto_uses(tmp_path):
    site = Site()
    sky = Sky(site, MountErrors())
    solver = PlateSolver(sky, noise_arcsec=0.2)
    vs, t, _, _ = vobservatory(tmp_path, fast_board(), utc0=UTC0)
    mount = vs.mount
    t.Connected = True
    t.Tracking = True
    lat = math.radians(site.latitude_deg)

    def star(az_deg, alt_deg):
        ha, dec = erfa.ae2hd(math.radians(az_deg), math.radians(alt_deg), lat)
        return mount.astro.observed_hd_to_apparent(float(ha), float(dec), mount.clock.now())

    def look(noise=True):
        a, when = board_axes(vs.board), mount.clock.now()
        return solver.solve(*a, when) if noise else sky.tube_apparent(*a, when)

    def goto(ra, dec):
        t.SlewToCoordinatesAsync(math.degrees(ra) / 15, math.degrees(dec))
        assert vs.until(lambda: not t.Slewing, 960)
        tr, td = look(noise=False)
        return separation_arcsec(ra, dec, tr, td)

    # west of the meridian only (one pier side): a spiral of model stars, then test stars
    model_stars = [(200 + 22 * k, 25 + 9 * k) for k in range(7)]
    test_stars = ((215, 55), (260, 30), (300, 70))

    def sync_here():
        sr, sd = look()                     # solve, then Sync on the solved place
        t.SyncToCoordinates(math.degrees(sr) / 15, math.degrees(sd))
        return json.loads(t.Action("skyaxis:pointing", ""))

    goto(*star(*model_stars[0]))
    report = sync_here()                    # the first Sync re-zeroes the board
    # ... to the solve's noise: the zero shift is computed from the status dated by the board's
    # tick (a zero set for an estimated command instant left 2" in RA at this speed)
    tr, td = look(noise=False)
    assert separation_arcsec(math.radians(t.RightAscension * 15), math.radians(t.Declination), tr, td) < 0.6
    assert report["points"] == 1 and report["fit"]["terms"] == ["IH", "ID"]
    before = [goto(*star(az, alt)) for az, alt in test_stars]
    for az, alt in model_stars[1:]:
        goto(*star(az, alt))
        report = sync_here()
    assert report["points"] == 7 and report["fit"]["n_used"] == 7
    fit = report["fit"]
    # the 5-term model's residual on this sky (air the bridge misjudges at 25 deg altitude,
    # 0.2" solves): 0.62-0.72" now that the first Sync re-zeroes the board to 0.2" (it used to
    # leave 2" in HA: the zero was set for an estimated command instant, not the dated status)
    assert fit["rms_arcsec"] < 0.8
    # the index terms and the polar axis's misalignment (MA and ME: with 7 points on one pier side
    # the stepwise selection may take NP, CH or FO for a share of one of them; the gotos below
    # judge the model as a whole)
    assert {"IH", "ID"} <= set(fit["terms"]) and {"MA", "ME"} & set(fit["terms"]), fit
    rms = [math.sqrt(sum(e * e for e in v) / len(v)) for v in (before, [goto(*star(*s)) for s in test_stars])]
    assert rms[0] > 5.0 and rms[1] <= 2.0, (rms, fit)
    # the model survives a bridge restart: the file holds points, frame and fit
    saved = json.load(open(tmp_path / "pointing.json"))
    assert len(saved["points"]) == 7 and saved["model"]["coef_arcsec"]
