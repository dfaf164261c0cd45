"""Plate-solve time and accuracy per frame: N finder frames over the sky, solved by astrometry.net.

Renders the simulated finder (docs/cameras.md) at N random places (Dec -60..+85, fixed seed), writes
each as FITS, solves it with solve-field (scale hint +-10 %, position hint 2 deg off the truth) and
prints, per frame and summarised: solve time (s), matched stars, centre error against the rendered
truth (arcsec).  Figures, not pass/fail: `make bench` runs it when solve-field is installed.
"""

import argparse
import datetime as dt
import math
import os
import shutil
import statistics
import sys
import tempfile

import numpy as np

sys.path[:0] = [os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."),
                os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "firmware")]

from host.platesolve.astrometry_net import AstrometryNet  # noqa: E402  (after the sys.path set-up above)
from host.platesolve.frames import write_fits  # noqa: E402  (after the sys.path set-up above)
from host.platesolve.solver import Hint, NotSolved, apparent_to_icrs  # noqa: E402  (after the sys.path set-up above)
from host.platesolve.workflows import separation_arcsec  # noqa: E402  (after the sys.path set-up above)
from host.wiring import WallClock  # noqa: E402  (after the sys.path set-up above)
from sim.camera import finder_camera  # noqa: E402  (after the sys.path set-up above)
from sim.render import render  # noqa: E402  (after the sys.path set-up above)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-n", type=int, default=12, help="frames (default 12)")
    ap.add_argument("--exposure", type=float, default=5.0, help="exposure, s (default 5)")
    a = ap.parse_args(argv)
    if shutil.which("solve-field") is None:
        print("solve-field not installed: apt install astrometry.net astrometry-data-tycho2-10-19-littleendian")
        return 0
    cam = finder_camera()
    rng = np.random.default_rng(7)
    when = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)
    solver = AstrometryNet(clock=WallClock())
    times, errs, fails = [], [], []
    d = tempfile.mkdtemp()
    for k in range(a.n):
        ra = rng.uniform(0, 2 * math.pi)
        dec = math.asin(rng.uniform(math.sin(math.radians(-60)), math.sin(math.radians(85))))
        img = render(cam, [(ra, dec, rng.uniform(-math.pi, math.pi))], a.exposure, when, rng=rng)
        path = write_fits(os.path.join(d, f"f{k}.fits"), img, a.exposure, when, cam.pixel_um, cam.focal_mm)
        hr, hd = apparent_to_icrs(math.degrees(ra) + 1.5, math.degrees(dec) + 1.5, when)
        s = cam.scale_arcsec
        try:
            sol = solver.solve(path, Hint(0.9 * s, 1.1 * s, hr, hd, 5.0, 30.0, 0.9 * cam.full_well_e), when)
        except NotSolved as e:
            fails.append(str(e))
            print(f"frame {k:2d} RA {math.degrees(ra) / 15:6.3f} h Dec {math.degrees(dec):+6.2f}: not solved: {e}")
            continue
        err = separation_arcsec(sol.ra_app_deg, sol.dec_app_deg, math.degrees(ra), math.degrees(dec))
        times.append(sol.solve_s)
        errs.append(err)
        print(f"frame {k:2d} RA {math.degrees(ra) / 15:6.3f} h Dec {math.degrees(dec):+6.2f}: {sol.solve_s:5.2f} s, "
              f"{sol.stars:3d} stars, centre {err:5.2f}\" off")
    shutil.rmtree(d, ignore_errors=True)
    if times:
        print(f"solved {len(times)}/{a.n}: time median {statistics.median(times):.2f} s (max {max(times):.2f}); "
              f"centre error median {statistics.median(errs):.2f}\" (max {max(errs):.2f}\")")
    return 0


if __name__ == "__main__":
    sys.exit(main())
