"""Fit a pointing model (TPOINT terms, seed 002 eqs 10-11) to a points file, save it, plot residuals.

A points file is CSV, one star per row:
  when_utc, ha_deg, dec_deg, axis1_deg, axis2_deg[, label]
ha/dec: the star's observed (refracted) hour angle and declination, degrees
(from a plate solve or a catalogue place through ERFA); axis1/axis2: the axis
angles the mount read at that moment, degrees (German equatorial: RA axis as an
hour angle and Dec axis, 180 - Dec on the flipped side; alt-az: azimuth from
north through east and altitude).  '#' starts a comment.  The bridge writes
its Sync points in this form (Alpaca action skyaxis:pointing, docs/pointing.md).

Points from the simulated sky (sim/sky.py default errors, plate-solver noise
0.2"), to try the fit: python -m sim.scenarios pointing-points N.  Coefficients are arcsec;
each has its standard error; terms the data do not support are dropped
(--no-select keeps all).
"""

from __future__ import annotations

from host.pointing.model import PointingModel
from host.pointing.points_file import read_points
from host.pointing.terms import TERM_SETS


def add_arguments(p) -> None:
    p.add_argument("points", help="points CSV: when_utc, ha_deg, dec_deg, axis1_deg, axis2_deg[, label]")
    p.add_argument("--mount", choices=("equatorial", "altaz"), default="equatorial", help="mount type")
    p.add_argument("--lat", type=float, default=44.7277, help="site latitude, degrees north (default CrAO)")
    p.add_argument("--terms", help=f"comma-separated terms, or a set name: {', '.join(TERM_SETS)}")
    p.add_argument("--no-select", action="store_true", help="keep every requested term")
    p.add_argument("--save", metavar="JSON", help="write the fitted model")
    p.add_argument("--plot", metavar="PNG", help="write a residual plot over the sky")


def _terms(a) -> list[str] | None:
    if not a.terms:
        return None
    if a.terms in TERM_SETS:
        return TERM_SETS[a.terms]
    return [t for t in a.terms.replace(" ", ",").split(",") if t]


def run(a) -> dict:
    return fit(read_points(a.points), a)


def fit(pts, a) -> dict:
    """Fit the model of a.mount/a.lat/a.terms to the points; save and plot as a asks."""
    m = PointingModel(a.mount, a.lat, _terms(a))
    f = m.fit(pts, select=not a.no_select)
    res = {"mount": a.mount, "points": f.n_points, "used": f.n_used, "rejected": f.rejected,
           "rms_arcsec": f.rms_arcsec, "terms": {n: {"coef_arcsec": f.coef_arcsec[n], "sigma_arcsec": f.sigma_arcsec[n]}
                                                 for n in f.terms}, "dropped": f.dropped}
    if a.save:
        m.save(a.save)
        res["saved"] = a.save
    if a.plot:
        from host.pointing.plot import plot_residuals
        res["plot"] = plot_residuals(m, pts, a.plot)
    return res


def report(r: dict) -> str:
    lines = [f"Pointing model ({r['mount']}): {r['used']} of {r['points']} points used, "
             f"residual RMS {r['rms_arcsec']:.3f}\""]
    for n, t in r["terms"].items():
        lines.append(f"  {n:5s} {t['coef_arcsec']:+10.3f}\"  +- {t['sigma_arcsec']:.3f}\"")
    for d in r["dropped"]:
        lines.append(f"  dropped {d}")
    if r["rejected"]:
        lines.append(f"  rejected points (rows, from 0): {r['rejected']}")
    for k in ("saved", "plot"):
        if k in r:
            lines.append(f"  {k}: {r[k]}")
    return "\n".join(lines)
