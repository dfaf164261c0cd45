"""A night of stare-mode astrometry on the simulated telescope (seed 002 P2-8, P2-9): plan, observe, reduce.

The object: seed 002's Table 1, (94) Aurora in March 2005 (--table for another).  The
scenario writes the reference catalogue of the object's path (the simulated sky's stars to
15th magnitude, ICRS: what one downloads from Gaia), plans the series with
python -m host.tools stare-plan's planner, and observes it: the bridge (its mount model on
the virtual board, in virtual time) follows the object from its ephemeris (--follow object,
the mount's rates from the table) or tracks the stars (--follow stars, sidereal, aimed at
the object's place mid-series); each frame is rendered by the simulated main camera
(1024 x 1024, 0.67"/px) from the mount's true pointing during the exposure, with the object
drawn at its ephemeris place at every instant, and written as FITS with the mount's belief
of the pointing in the header.  The frames are reduced by python -m host.tools stare
(plate constants from the reference stars, the object found by its motion, MPC 80-column
lines, O-C against the ephemeris); --out keeps the frames, catalogue and MPC file.
"""

from __future__ import annotations

import datetime as dt
import math
import os
import shutil
import tempfile

import numpy as np

from host.astro.astrometry import Astrometry, Site, icrs_of_apparent
from host.ephemeris.ephemeris import Ephemeris
from host.ephemeris.formats import read
from host.platesolve.frames import write_fits
from host.stare import mpc
from host.stare.plan import plan_series
from host.stare.reduce import read_frame, reduce_series
from host.stare.refcat import read_refcat, write_refcat

TABLE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "aurora_seed002.txt")
AS2R = math.pi / (180 * 3600)


def add_arguments(p) -> None:
    p.add_argument("--table", default=TABLE, help="ephemeris of the object (default seed 002 Table 1, (94) Aurora)")
    p.add_argument("--number", type=int, default=94, help="its minor planet number (default 94)")
    p.add_argument("--night", default="2005-03-10T20:00:00Z", help="start of the night, ISO UTC")
    p.add_argument("--hours", type=float, default=8.0, help="length of the night, h (default 8)")
    p.add_argument("--frames", type=int, default=5, help="frames in the series, 2..10 (default 5)")
    p.add_argument("--exposure", type=float, default=60.0,
                   help="exposure, s (default 60: the 0.5 m telescope saturates a 13th-mag object in 3-5 min)")
    p.add_argument("--follow", choices=("object", "stars"), default="object",
                   help="what the mount follows during the series (default the object)")
    p.add_argument("--mag", type=float, help="the object's magnitude (default the table's)")
    p.add_argument("--out", help="keep the frames, reference catalogue and MPC file in this directory")
    p.add_argument("--seed", type=int, default=7, help="noise seed")


def write_path_refcat(path: str, eph, site, start: dt.datetime, end: dt.datetime, radius_deg: float,
                      mag_limit: float) -> int:
    """The simulated sky's stars along the object's path (ICRS at the night's epoch)."""
    from sim import stars
    mid = start + (end - start) / 2
    ra_app, dec_app = eph.apparent(mid, site)
    ra, dec, mag, _ = stars.field(ra_app, dec_app, math.radians(radius_deg), mag_limit, mid)
    icrs = [icrs_of_apparent(float(r), float(d), mid) for r, d in zip(ra, dec)]
    write_refcat(path, [c[0] for c in icrs], [c[1] for c in icrs], mag)
    return len(ra)


def _stack(site, utc0: dt.datetime, tmp: str):
    from host.link.client import BoardClient
    from host.mount.model import MountModel
    from sim.board import Board
    from sim.inproc import InProcessPort, VirtualHostClock
    from sim.world import World
    b = Board(link=True, seed=11)
    b.calibrate()
    w = World(b)
    clock = VirtualHostClock(w, utc0)
    link = BoardClient(InProcessPort(w), clock, timeout_s=0.25, retries=2, reconnect_s=0.5)
    m = MountModel(link, clock, site=site, state_path=os.path.join(tmp, "bridge.json"),
                   pointing_path=os.path.join(tmp, "pointing.json"), pec_path=os.path.join(tmp, "pec.json"))
    m.connect(poller=False)
    return b, clock, m


def _poll_until(m, clock, when: dt.datetime, period_s: float = 0.5, sample=None) -> None:
    while clock.utc() < when:
        m.poll_once()
        if sample:
            sample()
        clock.sleep(min(period_s, max(0.001, (when - clock.utc()).total_seconds())))


def settle(m, clock, timeout_s: float = 900.0) -> None:
    """Poll until the slew has ended (both axes tracking or idle), as a client waits on Slewing."""
    from axis import codes as C
    busy = (C.MODE_SLEWING, C.MODE_STOPPING)
    t_end = clock.monotonic() + timeout_s
    while clock.monotonic() < t_end:
        m.poll_once()
        s = m.fresh()
        if s.ra.mode not in busy and s.dec.mode not in busy and m.motion.live_intent() is None:
            return
        clock.sleep(0.5)
    raise RuntimeError("the simulated mount did not finish its slew")


def observe(a, eph, site, series: list[dict], directory: str) -> list[str]:
    """Take the planned frames on the simulated telescope; returns the FITS paths."""
    from sim.camera import stare_camera
    from sim.render import render
    from sim.sky import MountErrors, Sky
    cam = stare_camera()
    mag = a.mag if a.mag is not None else _table_mag(a.table)
    starts = [dt.datetime.fromisoformat(s["start"]) for s in series]
    b, clock, m = _stack(site, starts[0] - dt.timedelta(minutes=3), directory)
    sky = Sky(site, MountErrors())
    refs = [getattr(b, f"{n}_sim").profile["ref_angle_mdeg"] * 3.6 for n in ("ra", "dec")]
    m.set_tracking(True)
    if a.follow == "object":
        m.follow_ephemeris(a.table)
    else:
        mid = starts[0] + (starts[-1] - starts[0]) / 2 + dt.timedelta(seconds=a.exposure / 2)
        ra, dec = eph.apparent(mid, site)
        m.slew_to_apparent(math.degrees(ra) / 15, math.degrees(dec))
    settle(m, clock)
    _poll_until(m, clock, starts[0] - dt.timedelta(seconds=5))
    rng = np.random.default_rng(a.seed)
    paths = []
    for k, t0 in enumerate(starts):
        _poll_until(m, clock, t0)
        samples, belief = [], []

        def take(samples=samples, belief=belief):       # this exposure's lists
            when = clock.utc()
            belief.append(m.pointing())              # the mount's own idea, dated by its status read
            r1 = (refs[0] + b.true_angle_arcsec("ra")) * AS2R
            r2 = (refs[1] + b.true_angle_arcsec("dec")) * AS2R
            ra, dec = sky.tube_apparent(r1, r2, when)
            ra_u, dec_u = sky.tube_apparent(r1, r2 + 60 * AS2R, when)          # where the sensor's +y points
            pa = math.atan2(math.sin(ra_u - ra) * math.cos(dec_u),
                            math.cos(dec) * math.sin(dec_u) - math.sin(dec) * math.cos(dec_u) * math.cos(ra_u - ra))
            samples.append((ra, dec, pa))
        take()
        _poll_until(m, clock, t0 + dt.timedelta(seconds=a.exposure), period_s=1.0, sample=take)
        mid = t0 + dt.timedelta(seconds=a.exposure / 2)
        inst = [t0 + dt.timedelta(seconds=a.exposure * (i + 0.5) / 30) for i in range(30)]
        obj = [eph.apparent(t, site) for t in inst]
        img = render(cam, samples, a.exposure, mid, rng=rng,
                     movers=[(np.array([o[0] for o in obj]), np.array([o[1] for o in obj]), mag)])
        pt = min(belief, key=lambda p: abs((p.when - mid).total_seconds()))    # for the header's hint
        paths.append(write_fits(os.path.join(directory, f"frame{k + 1:02d}.fits"), img, a.exposure, mid,
                                cam.pixel_um, cam.focal_mm, math.degrees(pt.ra_app) % 360, math.degrees(pt.dec_app),
                                saturate_adu=cam.offset_adu + cam.full_well_e / cam.gain_e_adu))
    return paths


def _table_mag(path: str) -> float:
    """The magnitude column of a seed 002 table's first row (default 13)."""
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) >= 12 and parts[0].isdigit() and len(parts[0]) == 4:
                return float(parts[-2])
    return 13.0


def run(a) -> dict:
    if not 2 <= a.frames <= 10:
        raise ValueError(f"--frames {a.frames}: 2..10")
    if not 1 <= a.exposure <= 1800:
        raise ValueError(f"--exposure {a.exposure} s out of range 1..1800")
    from host.tools.args import utc
    start = utc(a.night, "--night")
    end = start + dt.timedelta(hours=a.hours)
    site = Site()
    eph = Ephemeris(read(a.table))
    d = a.out or tempfile.mkdtemp(prefix="skyaxis-stare-")
    os.makedirs(d, exist_ok=True)
    try:
        cat = os.path.join(d, "refcat.csv")
        n_cat = write_path_refcat(cat, eph, site, start, end, 0.4, 15.0)
        refcat = read_refcat(cat)
        plan = plan_series(eph, Astrometry(site), refcat, start, end, a.frames, a.exposure, 10.0, 11.0, 15.0)
        if not plan["series"]:
            raise ValueError(f"the night offers no series: {plan['why']}")
        paths = observe(a, eph, site, plan["series"], d)
        r = reduce_series([read_frame(p) for p in paths], refcat, eph, site)
        r["plan"] = {k: plan[k] for k in ("rate_arcsec_h", "gap_slots", "span_s", "motion_arcsec", "revisit",
                                          "poorest_field_stars")}
        r["follow"] = a.follow
        r["refcat_stars"] = n_cat
        if r["object"]:
            r["mpc"] = [mpc.observation(dt.datetime.fromisoformat(p["mid_utc"]), math.radians(p["ra_deg"]),
                                        math.radians(p["dec_deg"]), "095", a.number, "", p["mag"], "V")
                        for p in r["object"]["places"]]
            if a.out:
                with open(os.path.join(d, "mpc.txt"), "w") as f:
                    f.write("\n".join(r["mpc"]) + "\n")
        return r
    finally:
        if not a.out:
            shutil.rmtree(d, ignore_errors=True)


def report(r: dict) -> str:
    from host.tools import stare as tool
    p = r["plan"]
    head = (f"planned: {p['rate_arcsec_h']:.1f}\"/h, frames {p['gap_slots']} slot(s) apart over {p['span_s'] / 60:.1f} "
            f"min ({p['motion_arcsec']:.1f}\" of motion), poorest field {p['poorest_field_stars']} of the catalogue's "
            f"{r['refcat_stars']} stars; the mount followed the {r['follow']}")
    return head + "\n" + tool.report(r)
