"""Seed 000's own procedures P0-5 … P0-9 with real plate solves: finder frames rendered at the
simulated mount's true pointing, solved by astrometry.net, through the bridge's Alpaca telescope and
camera - in virtual time (tests/host/hostutil.py vobservatory: board, bridge and the run on one clock,
in-process; a solve takes no simulated time, its frame is dated by its exposure).  The simulated sky has the
default mount errors (polar misalignment, collimation,
non-perpendicularity, tube flexure, air the bridge misjudges), so each run has something to find."""

import math
import os
import shutil

import pytest
from hostutil import fast_board, vobservatory
from test_platesolve import FINDER_MM, UTC0

from host.astro.astrometry import Site
from host.platesolve import paper_runs as P
from host.platesolve.astrometry_net import AstrometryNet
from host.tools import kx
from host.tools import solve as solve_tool
from host.tools.pointing_errors import PAPER_TABLE2
from sim.sky import MountErrors, Sky

if shutil.which("solve-field") is None:
    if os.environ.get("SKYAXIS_REQUIRE_ASTROMETRY"):
        raise RuntimeError("solve-field missing but SKYAXIS_REQUIRE_ASTROMETRY is set (.ci/run installs it)")
    pytest.skip("astrometry.net's solve-field is not installed", allow_module_level=True)


def _observatory(tmp_path, errors, seed):
    vs, t, cams, clock = vobservatory(tmp_path, fast_board(seed=seed), Sky(Site(), errors), UTC0, seed=seed)
    t.Tracking = True
    cams[1].Connected = True
    return t, cams[1], clock


def test_absolute_and_flip_runs_as_the_paper_ran_them(tmp_path):
    """P0-6: the error grows from the zenith Sync toward the horizon and the way back retraces it;
    P0-8: the other side of the pier shows the collimation and non-perpendicularity, which change
    sign across the pier, far above the solves' noise."""
    t, cam, clock = _observatory(tmp_path, MountErrors(), 51)
    solver = AstrometryNet(clock=clock)
    log = []
    ab = P.absolute_run(t, cam, solver, FINDER_MM, 3.0, iterations=1, clock=clock, progress=log.append)
    fl = P.flip_run(t, cam, solver, FINDER_MM, 3.0, iterations=1, clock=clock, progress=log.append)
    print("\n" + "\n".join(log))
    table = solve_tool.report({"paper_run": ab})                 # what `solve --paper-run absolute` prints
    print(table + "\n" + solve_tool.report({"paper_run": fl}))
    assert table.splitlines()[-1].split() == ["paper"] + [str(v) for _, v in PAPER_TABLE2]
    e = ab["mean_arcsec"]
    assert [float(v) for v in table.splitlines()[2].split()[1:]] == [round(v, 2) for v in e]
    assert ab["t_h"] == list(P.TABLE2_T_H) and ab["model_points"] <= 1
    assert all(math.isfinite(v) for v in e)
    assert e[0] < 2.0 and e[-1] < 2.0                 # the Sync's own place, out and back
    assert e[4] > 4 * max(e[0], 1.0)                  # 4 hours down: refraction and flexure
    assert e[1] < e[2] < e[3] < e[4]                  # growing toward the horizon
    for k in range(1, 4):                             # the way back retraces the way out (no backlash here)
        assert abs(e[k] - e[8 - k]) < 1.5
    assert len(fl["runs"]) == 1 and fl["runs"][0]["from_side"] != fl["runs"][0]["to_side"]
    assert fl["rms_arcsec"] > 10.0


def test_relative_kx_and_correction_runs_as_the_paper_ran_them(tmp_path):
    """P0-7: a one-minute RA step with Dec clamped is right to the solves' noise; P0-5 with tracking
    on gives the board's K_x; P0-9: both corrections bring a goto's error under 1.5"."""
    t, cam, clock = _observatory(tmp_path, MountErrors(), 52)
    solver = AstrometryNet(clock=clock)
    log = []
    rel = P.relative_run(t, cam, solver, FINDER_MM, 3.0, t_h=(0, 22, 20), clock=clock, progress=log.append)
    kx_log = str(tmp_path / "kx.csv")
    k = P.kx_tracking_run(t, cam, solver, FINDER_MM, 3.0, repeats=2, log_path=kx_log, clock=clock,
                          progress=log.append)
    cor = P.correction_run(t, cam, solver, FINDER_MM, 3.0, clock=clock, progress=log.append)
    print("\n" + "\n".join(log))
    print("\n".join(solve_tool.report({"paper_run": r}) for r in (rel, k, cor)))
    assert all(len(r) == 1 for r in rel["runs"])
    # the reading after the step is anchored by the Sync's solve and judged by the next: two finder
    # solves at 14"/px, which scatter 0.2-0.8" each (pairs measured 0.16-1.12"); a step of the wrong
    # size (1 % is 9") or a Dec axis that moved would show far above it
    assert max(rel["mean_arcsec"]) < 1.5
    assert all(r[0]["dx_pulses"] < 0 for r in rel["runs"])
    res = kx.analyse(kx.load(kx_log, "arcsec"))
    ppr = res["pulses_per_rev"] if "pulses_per_rev" in res else 1_296_000 / res["kx_arcsec_per_pulse"]
    # the sky's polar misalignment and non-perpendicularity differ between HA -2 h and +2 h by ~3"
    # in RA (the absolute run's errors there): a -1.4e-5 bias of the measured K_x, as the paper's own
    # calibration carries its mount's geometry; plus ~1" of solve noise over 216 000"
    assert len(k["rows"]) == 2 and abs(ppr / k["ppr_board"] - 1) < 3e-5
    for v in ("move_by_error", "resync_goto"):
        assert cor[v]["before_arcsec"] > 3.0 and cor[v]["after_arcsec"] < 1.5
