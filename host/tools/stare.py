"""Reduce a frame series (seed 002 P2-9): plate constants, the moving object, MPC astrometry, O-C.

FRAMES are 2..10 FITS files of one field (DATE-OBS mid-exposure UTC, EXPTIME, XPIXSZ um,
FOCALLEN mm, RA/DEC deg of the pointing: what host/platesolve and most capture programs
write).  Each frame's stars are matched to --refcat (CSV ra_deg, dec_deg, mag, ICRS) and
its six plate constants fitted (at least 3 reference stars; residual RMS printed in arcsec);
the object is what moves uniformly against the fixed stars across the frames (rate arcsec/h,
direction from north through east); its ICRS place per frame goes out as MPC 80-column
lines (--mpc FILE; --number/--designation, --code the observatory's MPC code, --band).
With --ephemeris TABLE each place is compared with the object's topocentric astrometric
place at the frame's mid-time: O-C in RA (times cos Dec) and Dec, arcsec, per frame and
the night's mean with its scatter.  --plot writes the O-C and the track as PNG.
"""

from __future__ import annotations

import datetime as dt
import math

from host.stare import mpc
from host.stare.reduce import read_frame, reduce_series
from host.stare.refcat import read_refcat
from host.tools.args import add_site_arguments, site_of


def add_arguments(p) -> None:
    p.add_argument("frames", nargs="+", help="FITS frames of the series (2..10)")
    p.add_argument("--refcat", required=True, help="reference catalogue CSV: ra_deg, dec_deg, mag (ICRS)")
    p.add_argument("--ephemeris", help="ephemeris table of the object, for O-C")
    p.add_argument("--number", type=int, help="the minor planet's number (MPC columns 1-5)")
    p.add_argument("--designation", default="", help="provisional or temporary designation (columns 6-12)")
    p.add_argument("--code", default="095", help="MPC observatory code (default 095, Crimea-Nauchnij)")
    p.add_argument("--band", default="V", help="magnitude band letter (default V)")
    p.add_argument("--mpc", metavar="FILE", help="write the MPC 80-column observations here")
    p.add_argument("--max-rate", type=float, default=3600.0, help="fastest motion looked for, arcsec/h (default 3600)")
    p.add_argument("--min-motion", type=float, default=4.0,
                   help="least motion over the series that counts as moving, arcsec (default 4)")
    p.add_argument("--plot", metavar="PNG", help="plot the O-C (with --ephemeris) and the track")
    add_site_arguments(p, " (for O-C)")


def run(a) -> dict:
    if a.number is None and not a.designation:
        raise ValueError("give the object's --number or --designation (MPC lines need one)")
    if a.max_rate <= 0 or a.min_motion <= 0:
        raise ValueError("--max-rate and --min-motion must be positive")
    site = site_of(a)
    eph = None
    if a.ephemeris:
        from host.ephemeris.ephemeris import Ephemeris
        from host.ephemeris.formats import read
        eph = Ephemeris(read(a.ephemeris))
    frames = [read_frame(p) for p in a.frames]
    r = reduce_series(frames, read_refcat(a.refcat), eph, site, max_rate_arcsec_h=a.max_rate,
                      min_motion_arcsec=a.min_motion)
    if r["object"]:
        lines = [mpc.observation(dt.datetime.fromisoformat(p["mid_utc"]), math.radians(p["ra_deg"]),
                                 math.radians(p["dec_deg"]), a.code, a.number, a.designation, p["mag"], a.band)
                 for p in r["object"]["places"]]
        r["mpc"] = lines
        if a.mpc:
            with open(a.mpc, "w") as f:
                f.write("\n".join(lines) + "\n")
            r["mpc_file"] = a.mpc
        if a.plot:
            r["plot"] = plot(r, a.plot)
    return r


def plot(r: dict, path: str) -> str:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    places = r["object"]["places"]
    t = [
        (dt.datetime.fromisoformat(p["mid_utc"]) - dt.datetime.fromisoformat(places[0]["mid_utc"])).total_seconds() / 60
        for p in places
    ]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    if "o_c_ra_arcsec" in places[0]:
        axes[0].plot(t, [p["o_c_ra_arcsec"] for p in places], "o-", label="RA cos Dec")
        axes[0].plot(t, [p["o_c_dec_arcsec"] for p in places], "s-", label="Dec")
        axes[0].axhline(0, color="k", lw=0.5)
        axes[0].set(xlabel="minutes from the first frame", ylabel="O - C, arcsec", title="against the ephemeris")
        axes[0].legend()
    ra0, dec0 = places[0]["ra_deg"], places[0]["dec_deg"]
    axes[1].plot([(p["ra_deg"] - ra0) * 3600 * math.cos(math.radians(dec0)) for p in places],
                 [(p["dec_deg"] - dec0) * 3600 for p in places], "o-")
    axes[1].invert_xaxis()
    axes[1].set(xlabel="east, arcsec", ylabel="north, arcsec", title=f"track: {r['object']['rate_arcsec_h']:.1f}\"/h")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=85)
    plt.close(fig)
    return path


def report(r: dict) -> str:
    lines = ["frame series (seed 002 P2-9):"]
    for f in r["frames"]:
        lines.append(f"  {f['frame']}: {f['mid_utc'][:19]} UTC, {f['detections']} stars detected, "
                     + (f"{f['ref_stars']} reference stars, plate residual {f['plate_rms_arcsec']:.2f}\" at "
                        f"{f['scale_arcsec']:.3f}\"/px" if not f["error"] else f"not reduced: {f['error']}"))
    o = r["object"]
    if not o:
        lines.append(f"  no moving object: {r.get('why')}")
        return "\n".join(lines)
    lines.append(f"  moving object in {o['frames_found']} of {o['of_frames']} frames: {o['rate_arcsec_h']:.2f}\"/h "
                 f"towards {o['pa_deg']:.1f} deg")
    for p in o["places"]:
        oc = (f", O-C {p['o_c_ra_arcsec']:+.2f}\" {p['o_c_dec_arcsec']:+.2f}\"" if "o_c_ra_arcsec" in p else "")
        lines.append(f"    {p['mid_utc'][11:19]}  RA {p['ra_deg']:.6f} Dec {p['dec_deg']:+.6f}  mag {p['mag']:.1f}"
                     f"  off the straight line {p['line_residual_arcsec']:.2f}\"{oc}")
    if "o_c_mean_arcsec" in o:
        m, s, sm = o["o_c_mean_arcsec"], o["o_c_sigma_arcsec"], o["o_c_sigma_mean_arcsec"]
        lines.append(f"  O-C mean RA {m[0]:+.2f}\" Dec {m[1]:+.2f}\" (scatter {s[0]:.2f}\" / {s[1]:.2f}\"; the mean "
                     f"to {sm[0]:.2f}\" / {sm[1]:.2f}\")")
    lines.append("  MPC 80-column:")
    lines += ["    " + ln for ln in r.get("mpc", [])]
    for k in ("mpc_file", "plot"):
        if k in r:
            lines.append(f"  {k.replace('_', ' ')}: {r[k]}")
    return "\n".join(lines)
