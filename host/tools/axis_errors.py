"""Seed 003: pointing and tracking errors of an alt-az telescope from its axis errors alpha, beta, gamma.

alpha: altitude-axis horizontality error, arcsec, measured against the horizon
with the telescope at A = 0 (as the paper's autocollimator measurement is made);
beta: azimuth-axis verticality error, arcsec, tilted toward the end P of the
altitude axis at A = 0, then turned clockwise (seen from the zenith) by gamma,
degrees.  A: the paper's azimuth, degrees; Z: zenith distance, degrees.

Two models side by side:
  paper     the small-angle form of the paper's chain (eqs 1-7):
            |Delta|^2 = ((alpha + beta cos g) + beta cos(A - g))^2 cos^2 Z + (beta sin(A - g))^2
  rigorous  rotation matrices (sim/sky.py): the altitude axis tilted against the
            azimuth axis by alpha + beta cos(gamma), the azimuth axis tilted by beta.
Table 2 (35 positions, alpha = 1.1", beta = 1.09", gamma = 0) is reproduced to
0.003" RMS by both.  Tracking (Table 3): one 24-hour track per declination at
latitude 40 deg, sampled every --step-s seconds; max and min of |Delta| - |Delta|
at upper transit, and the standard deviation of |Delta| (the paper's "RMS"),
also with the azimuth folded as arctan's principal value around the culmination
point, the reading that reproduces the rows of setting stars (docs/axis-errors.md).
"""

from __future__ import annotations

import math

import numpy as np

from host.units import SIDEREAL_PER_SOLAR

AS2R = math.pi / (180 * 3600)

PAPER_TABLE2 = [(0, 10, 3.23), (75, 10, 2.65), (150, 10, 1.34), (225, 10, 1.60), (300, 10, 2.85),
                (0, 20, 3.08), (75, 20, 2.55), (150, 20, 1.29), (225, 20, 1.54), (300, 20, 2.74),
                (0, 30, 2.84), (75, 30, 2.39), (150, 30, 1.21), (225, 30, 1.45), (300, 30, 2.55),
                (0, 40, 2.51), (75, 40, 2.17), (150, 40, 1.10), (225, 40, 1.33), (300, 40, 2.30),
                (0, 50, 2.11), (75, 50, 1.91), (150, 50, 0.97), (225, 50, 1.19), (300, 50, 2.00),
                (0, 60, 1.64), (75, 60, 1.62), (150, 60, 0.82), (225, 60, 1.05), (300, 60, 1.66),
                (0, 70, 1.12), (75, 70, 1.35), (150, 70, 0.69), (225, 70, 0.91), (300, 70, 1.33)]
# declination: (max, min, RMS), arcsec
PAPER_TABLE3 = {10: (1.16, 0, 0.23), 20: (0.73, 0, 0.39), 30: (0.98, 0, 0.58), 40: (3.08, 0, 0.83),
                50: (3.23, 0, 1.00), 60: (2.51, 0, 0.84), 70: (1.72, 0, 0.60), 80: (0.87, 0, 0.31)}
PAPER_WINDOWS = {60: 0.0014, 600: 0.015, 7200: 0.149}      # delta = 50 deg, RMS, arcsec
PAPER_TABLE4 = {60: 0.003, 600: 0.029, 7200: 0.298}        # the same with the axis errors doubled
PAPER_DOUBLED_MAX = 6.27                                   # "the maximum pointing error is 6.27 arcsec"


def add_arguments(p) -> None:
    p.add_argument("--alpha", type=float, default=1.1, help="altitude-axis horizontality error, arcsec (paper: 1.1)")
    p.add_argument("--beta", type=float, default=1.09, help="azimuth-axis verticality error, arcsec (paper: 1.09)")
    p.add_argument("--gamma", type=float, default=0.0, help="direction of the verticality error, degrees")
    p.add_argument("--lat", type=float, default=40.0, help="site latitude for the tracking runs, degrees")
    p.add_argument("--step-s", type=float, default=1.0, help="tracking sample interval, s (paper: 1)")
    p.add_argument("--plot", metavar="PNG", help="write Table 2 and the 24-hour tracking errors as a plot")
    p.add_argument("--table", choices=("1", "2", "3", "4", "all"), default="all",
                   help="which of the paper's tables to report (default all): 1 the base plane from the oil-pad "
                        "heights (also: python -m host.tools pad-plane), 2 pointing, 3 tracking, 4 tracking with "
                        "the errors doubled")


def paper_delta(a_deg, z_deg, alpha, beta, gamma_deg):
    """|Delta|, arcsec, at paper azimuth A and zenith distance Z (numpy arrays welcome)."""
    a = np.radians(a_deg)
    g = math.radians(gamma_deg)
    z = np.radians(z_deg)
    cross = (alpha + beta * math.cos(g) + beta * np.cos(a - g)) * np.cos(z)
    along = beta * np.sin(a - g)
    return np.hypot(cross, along)


def rigorous_delta(a_deg: float, z_deg: float, alpha: float, beta: float, gamma_deg: float) -> float:
    """The same with rotation matrices: the angle between the ideal and the real optical axis."""
    from host.pointing.axis_chain import rotation as _rot
    from host.pointing.axis_chain import tube as _tube
    e = math.radians(90 - z_deg)
    a = math.radians(a_deg)
    rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    v = rz @ _tube(0.0, e, (alpha + beta * math.cos(math.radians(gamma_deg))) * AS2R, 0.0)
    g = math.radians(270 + gamma_deg)          # A = 0 looks north; P (the tilt's start) is west
    v = _rot(np.array([-math.sin(g), math.cos(g), 0.0]), beta * AS2R) @ v
    ideal = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    return math.acos(min(1.0, float(v @ ideal))) / AS2R


def track(dec_deg: float, lat_deg: float, alpha, beta, gamma, t0_s=0.0, dur_s=86400.0, step_s=1.0,
          folded: bool = False):
    """|Delta| along a star's diurnal path starting t0_s after upper transit (paper azimuth from north).

    folded: the azimuth as a principal value of arctan around the point where the star culminates
    (north if Dec > latitude, else south) - what eqs (9)-(10) give when A is taken as
    arctan(sin A / cos A) from that origin, and the reading under which Table 3's RMS column is
    reproduced for the stars that set as well (docs/axis-errors.md)."""
    t = np.arange(0.0, dur_s, step_s) + t0_s
    h = np.radians(t * 15 / 3600 * SIDEREAL_PER_SOLAR)
    d, f = math.radians(dec_deg), math.radians(lat_deg)
    s_a = np.cos(d) * np.sin(h)
    c_a = -np.sin(d) * math.cos(f) + np.cos(d) * math.sin(f) * np.cos(h)
    cz = math.sin(f) * math.sin(d) + math.cos(f) * math.cos(d) * np.cos(h)
    az = np.degrees(np.arctan2(s_a, c_a)) + 180.0              # from north
    if folded:
        origin = 0.0 if dec_deg > lat_deg else 180.0
        az = origin + np.degrees(np.arctan(np.tan(np.radians(az - origin))))
    return paper_delta(az, np.degrees(np.arccos(np.clip(cz, -1, 1))), alpha, beta, gamma)


def run(a) -> dict:
    if a.alpha < 0 or a.beta < 0 or not (a.alpha < 3600 and a.beta < 3600):
        raise ValueError("alpha and beta: 0 to 3600 arcsec (small-angle errors)")
    if not -90 < a.lat < 90 or not 0.1 <= a.step_s <= 600:
        raise ValueError("--lat -90..90 (open), --step-s 0.1..600")
    t2 = []
    for az, z, v in PAPER_TABLE2:
        p = float(paper_delta(az, z, a.alpha, a.beta, a.gamma))
        t2.append({"A_deg": az, "Z_deg": z, "paper": v, "model": round(p, 4),
                   "rigorous": round(rigorous_delta(az, z, a.alpha, a.beta, a.gamma), 4)})
    d_m = [r["model"] - r["paper"] for r in t2]
    d_r = [r["rigorous"] - r["paper"] for r in t2]
    t3 = []
    for dec, (pmax, pmin, prms) in PAPER_TABLE3.items():
        m = track(dec, a.lat, a.alpha, a.beta, a.gamma, step_s=a.step_s)
        x = np.abs(m - m[0])
        mf = track(dec, a.lat, a.alpha, a.beta, a.gamma, step_s=a.step_s, folded=True)
        t3.append({"dec_deg": dec, "max": round(float(x.max()), 3), "min": round(float(x.min()), 3),
                   "rms": round(float(np.std(m)), 3), "rms_folded_azimuth": round(float(np.std(mf)), 3),
                   "paper_max": pmax, "paper_min": pmin, "paper_rms": prms})
    windows = _windows(a.lat, a.alpha, a.beta, a.gamma, a.step_s, PAPER_WINDOWS)
    doubled = _windows(a.lat, 2 * a.alpha, 2 * a.beta, a.gamma, a.step_s, PAPER_TABLE4)
    d_max = max(float(paper_delta(az, z, 2 * a.alpha, 2 * a.beta, a.gamma)) for az, z, _ in PAPER_TABLE2)
    from host.tools import pad_plane
    t1 = pad_plane.table1()
    res = {"alpha_arcsec": a.alpha, "beta_arcsec": a.beta, "gamma_deg": a.gamma, "table2": t2,
           "table2_rms_diff_model": math.sqrt(sum(x * x for x in d_m) / len(d_m)),
           "table2_rms_diff_rigorous": math.sqrt(sum(x * x for x in d_r) / len(d_r)),
           "table2_max": max(r["model"] for r in t2), "table3": t3, "windows_dec50": windows,
           "table1": {"tilt_arcsec": round(t1["tilt_arcsec"], 3),
                      "rise_over_base_um": round(t1["rise_over_base_um"], 2),
                      "geometry": t1["geometry"], "paper_tilt_arcsec": 1.09, "paper_rise_mm": 2.1e-2},
           "table4": {"windows_dec50": doubled, "pointing_max": round(d_max, 3),
                      "paper_pointing_max": PAPER_DOUBLED_MAX},
           "table": getattr(a, "table", "all")}
    if a.plot:
        plot(res, a, a.plot)
        res["plot"] = a.plot
    return res


def _windows(lat, alpha, beta, gamma, step_s, paper: dict) -> dict:
    """Open-loop tracking windows at Dec 50 deg: the RMS over every start time (10-min steps over
    the day) - largest, median, smallest - beside the paper's (which does not say where they start)."""
    out = {}
    for dur, p in paper.items():
        v = np.array([float(np.std(track(50, lat, alpha, beta, gamma, t0, dur, min(step_s, dur / 60))))
                      for t0 in range(-43200, 43200, 600)])
        out[str(dur)] = {"rms_max_over_starts": round(float(v.max()), 4),
                         "rms_median_over_starts": round(float(np.median(v)), 4),
                         "rms_min_over_starts": round(float(v.min()), 4), "paper": p}
    return out


def plot(res: dict, a, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for az in (0, 75, 150, 225, 300):
        rows = [r for r in res["table2"] if r["A_deg"] == az]
        ax1.plot([r["Z_deg"] for r in rows], [r["paper"] for r in rows], "o", label=f"A={az} paper")
        ax1.plot([r["Z_deg"] for r in rows], [r["model"] for r in rows], "-", color=ax1.lines[-1].get_color())
    ax1.set_xlabel("zenith distance Z, deg")
    ax1.set_ylabel("pointing error, arcsec")
    ax1.set_title("seed 003 Table 2: points = paper, lines = model", fontsize=10)
    ax1.legend(fontsize=7)
    ax1.grid(alpha=0.3)
    for dec in (30, 50, 70):
        m = track(dec, a.lat, a.alpha, a.beta, a.gamma, step_s=60)
        ax2.plot(np.arange(len(m)) / 60, m, label=f"dec {dec} deg")
    ax2.set_xlabel("hours after upper transit")
    ax2.set_ylabel("|Delta|, arcsec")
    ax2.set_title(f"24 h tracking at latitude {a.lat:g} deg", fontsize=10)
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def report(r: dict) -> str:
    which = r.get("table", "all")
    lines = [f"Seed 003 axis errors: alpha {r['alpha_arcsec']}\", beta {r['beta_arcsec']}\", gamma {r['gamma_deg']} "
             f"deg"]
    if which in ("1", "all"):
        t1 = r["table1"]
        lines += [f"  Table 1 (oil-pad heights, least-squares plane, {t1['geometry']}: the pads' middles 800 mm "
                  f"apart):",
                  f"    tilt {t1['tilt_arcsec']:.2f}\" (paper 1.09\"), rise across the 4 m base "
                  f"{t1['rise_over_base_um'] / 1000:.4f} mm "
                  f"(paper 2.1e-2 mm; its own tan = 2.1e-2 / 4.0e3 is 1.08\")"]
    if which in ("2", "all"):
        lines.append(f"  Table 2 (35 positions): max {r['table2_max']:.2f}\" (paper 3.23, text 3.3); RMS difference "
                     f"from "
                     f"the paper {r['table2_rms_diff_model']:.4f}\" (model), {r['table2_rms_diff_rigorous']:.4f}\" "
                     f"(rigorous)")
    if which in ("3", "all"):
        lines.append("  Table 3 (24 h track):  dec    max   (paper)   RMS   folded-A RMS  (paper)")
        for t in r["table3"]:
            lines.append(f"                        {t['dec_deg']:3d}  {t['max']:5.2f}  ({t['paper_max']:4.2f})  "
                         f"{t['rms']:5.3f}  {t['rms_folded_azimuth']:5.3f}         ({t['paper_rms']:4.2f})")
        lines.append("  dec 50, open-loop windows, RMS over the start times: largest / median / smallest (paper):")
        for dur, w in r["windows_dec50"].items():
            lines.append(f"    {int(dur):5d} s: {w['rms_max_over_starts']:.4f} / {w['rms_median_over_starts']:.4f} / "
                         f"{w['rms_min_over_starts']:.4f}\"  ({w['paper']})")
    if which in ("4", "all"):
        t4 = r["table4"]
        lines.append(f"  Table 4 (errors doubled): pointing max {t4['pointing_max']:.2f}\" = exactly 2 x "
                     f"{r['table2_max']:.2f}\" "
                     f"(the model is linear in alpha, beta at arcsec scale; the paper's {t4['paper_pointing_max']}\" = "
                     f"{t4['paper_pointing_max'] / r['table2_max']:.3f} x is not reproducible from its own Table 2)")
        for dur, w in t4["windows_dec50"].items():
            lines.append(f"    {int(dur):5d} s: {w['rms_max_over_starts']:.4f} / {w['rms_median_over_starts']:.4f} / "
                         f"{w['rms_min_over_starts']:.4f}\"  (paper {w['paper']}: twice its own 1-x figure)")
        lines.append("    the 2 h figure is open-loop here: the paper calls it closed-loop but gives no guider model; "
                     "any "
                     "guider correcting at practical rates leaves far less, so its 0.149/0.298\" are the error a "
                     "guider "
                     "must take out (our median over start times: "
                     f"{r['windows_dec50']['7200']['rms_median_over_starts']:.3f}/{t4['windows_dec50']['7200']['rms_median_over_starts']:.3f}\")")
    if "plot" in r:
        lines.append(f"  plot: {r['plot']}")
    return "\n".join(lines)
