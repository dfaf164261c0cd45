"""Plan a frame series of a moving object (seed 002 P2-9): frame times with the most reference stars.

From the object's ephemeris (seed 002/EPOS, JPL Horizons or MPC table) and a reference
catalogue of its path (CSV: ra_deg, dec_deg, mag; ICRS, e.g. a Gaia or UCAC download of the
strip): the night between --start and --end is cut into slots of one exposure plus the
read-out; for each, the stars in the field centred on the object (--fov-arcmin square, to
--mag-limit) and the object's altitude.  The series is --frames slots (2..10), spread so that
it shows at least --detect-arcsec of motion within an hour (else the plan says when to
revisit), with at least 3 reference stars in every field and the object above --min-alt;
of those the one whose poorest field has the most stars, the earliest on ties.  Times are
UTC; rates arcsec/h; the series is printed as start and mid-exposure times with each
field's star count.
"""

from __future__ import annotations

from host.astro.astrometry import Astrometry
from host.ephemeris.ephemeris import Ephemeris
from host.ephemeris.formats import read
from host.stare.plan import plan_series
from host.stare.refcat import read_refcat
from host.tools.args import add_site_arguments, site_of, utc


def add_arguments(p) -> None:
    p.add_argument("table", help="ephemeris file: seed 002/EPOS, JPL Horizons observer table, MPC")
    p.add_argument("--refcat", required=True, help="reference catalogue CSV of the path: ra_deg, dec_deg, mag (ICRS)")
    p.add_argument("--start", required=True, help="start of the night, ISO UTC (e.g. 2005-03-10T20:00Z)")
    p.add_argument("--end", required=True, help="end of the night, ISO UTC")
    p.add_argument("--frames", type=int, default=5, help="frames in the series, 2..10 (default 5)")
    p.add_argument("--exposure", type=float, default=60.0, help="exposure, s (default 60)")
    p.add_argument("--readout", type=float, default=10.0, help="read-out and overhead between frames, s (default 10)")
    p.add_argument("--fov-arcmin", type=float, default=11.0, help="the camera's field, arcmin square (default 11)")
    p.add_argument("--mag-limit", type=float, default=15.0, help="faintest usable reference star, mag (default 15)")
    p.add_argument("--min-alt", type=float, default=25.0, help="lowest altitude of the object, deg (default 25)")
    p.add_argument("--detect-arcsec", type=float, default=6.0,
                   help="motion the series must show to tell the object from the stars, arcsec (default 6: "
                        "three 2\" star images)")
    add_site_arguments(p)


def run(a) -> dict:
    site = site_of(a)
    eph = Ephemeris(read(a.table))
    return plan_series(eph, Astrometry(site), read_refcat(a.refcat), utc(a.start, "--start"), utc(a.end, "--end"),
                       a.frames, a.exposure, a.readout, a.fov_arcmin, a.mag_limit, a.min_alt, a.detect_arcsec)


def report(r: dict) -> str:
    lines = [f"frame series for {r['object']}: {r['rate_arcsec_h']:.1f}\"/h, {r['slots']} slots of "
             f"{r['exposure_s']:g} + {r['readout_s']:g} s in the night, field {r['fov_arcmin']:g}'"]
    if not r["series"]:
        lines.append(f"  no series: {r['why']}")
    else:
        lines.append(
            f"  {len(r['series'])} frames, {r['gap_slots']} slot(s) apart, over {r['span_s'] / 60:.1f} min "
            f'({r["motion_arcsec"]:.1f}" of motion); poorest field {r["poorest_field_stars"]} reference stars'
        )
        for k, s in enumerate(r["series"], start=1):
            lines.append(f"  frame {k}: start {s['start'][:19]} UTC, mid {s['mid'][11:19]}, object at RA "
                         f"{s['ra_deg']:.5f} Dec {s['dec_deg']:+.5f} (ICRS), altitude {s['alt_deg']:.1f} deg, "
                         f"{s['ref_stars']} reference stars")
    lines.append(f"  revisit: {r['revisit']}")
    return "\n".join(lines)
