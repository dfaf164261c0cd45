"""N pointing points on the simulated sky, written as a points file and fitted by the pointing-model tool.

The simulated sky (sim/sky.py) carries the default mount errors; each point is a
star on a grid over the sky, its observed place and the axis angles the simulated
board read, with plate-solver noise 0.2" (sim/pointing_session.py).  One Sync near
the meridian first, as at the telescope.  --out writes the points CSV (the format
the bridge writes and python -m host.tools pointing-model reads); the fit is that
tool's, with --terms / --no-select / --save / --plot as there.
"""

from __future__ import annotations

import argparse
import math

from host.pointing.points_file import write_points
from host.pointing.terms import TERM_SETS
from host.tools import pointing_model as tool


def add_arguments(p) -> None:
    p.add_argument("n", type=int, metavar="N", help="number of points, 1..1000")
    p.add_argument("--mount", choices=("equatorial", "altaz"), default="equatorial", help="mount type")
    p.add_argument("--out", metavar="CSV", help="write the points file here")
    p.add_argument("--terms", help=f"comma-separated terms, or a set name: {', '.join(TERM_SETS)}")
    p.add_argument("--no-select", action="store_true", help="keep every requested term")
    p.add_argument("--save", metavar="JSON", help="write the fitted model")
    p.add_argument("--plot", metavar="PNG", help="write a residual plot over the sky")


def points(n: int, mount: str):
    """(points, site latitude deg) from a fresh simulated session."""
    from sim.pointing_session import Session
    s = Session(mount=mount)
    s.sync(*s.star_at(math.pi, math.radians(50)))
    return [s.point(r, d) for r, d in s.grid_stars(n)], s.site.latitude_deg


def run(a) -> dict:
    if not 1 <= a.n <= 1000:
        raise ValueError("N: from 1 to 1000 points")
    pts, lat = points(a.n, a.mount)
    if a.out:
        write_points(a.out, pts)
    r = tool.fit(pts, argparse.Namespace(mount=a.mount, lat=lat, terms=a.terms, no_select=a.no_select,
                                         save=a.save, plot=a.plot))
    if a.out:
        r["points_file"] = a.out
    return r


def report(r: dict) -> str:
    return tool.report(r) + (f"\n  points file: {r['points_file']}" if "points_file" in r else "")
