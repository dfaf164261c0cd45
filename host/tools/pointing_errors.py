"""Absolute, relative and meridian-flip pointing errors (seed 000 §5.3, P0-6..P0-8), with a plot.

Input: a CSV log with columns kind, ha_h, commanded_arcsec, measured_arcsec,
one row per astrometric measurement: kind is "absolute", "relative" or
"flip"; ha_h the hour angle (hours); the errors are (measured - commanded)
in arcseconds.  Without a file, --paper reproduces seed 000's Tables 2 and 3
(given as error magnitudes).  Reports RMS, mean, extremes per kind and, with
--plot FILE.png, the error against hour angle.
"""

from __future__ import annotations

import csv
import math
import statistics

PAPER_TABLE2 = [(0, 7), (23, 14), (22, 16), (21, 18), (20, 15), (21, 18), (22, 19), (23, 17), (0, 14)]
PAPER_TABLE3 = [(0, 0.1), (23, 0.2), (22, 0.1), (21, 0.0), (20, 0.1)]


def add_arguments(p) -> None:
    p.add_argument("csv", nargs="?", help="log: kind, ha_h, commanded_arcsec, measured_arcsec")
    p.add_argument("--paper", action="store_true", help="use seed 000's Tables 2 (absolute) and 3 (relative)")
    p.add_argument("--plot", metavar="PNG", help="write a plot of error against hour angle")


def load(path: str) -> dict:
    out: dict = {}
    with open(path, newline="", encoding="utf-8") as f:
        for i, rec in enumerate(csv.reader(f), start=1):
            if not rec or rec[0].strip().startswith("#"):
                continue
            kind = rec[0].strip().lower()
            if kind == "kind":
                continue
            if kind not in ("absolute", "relative", "flip"):
                raise ValueError(f"{path} row {i}: kind {kind!r} is not absolute, relative or flip")
            try:
                ha, cmd, meas = float(rec[1]), float(rec[2]), float(rec[3])
            except (ValueError, IndexError):
                raise ValueError(f"{path} row {i}: expected kind, ha_h, commanded_arcsec, measured_arcsec") from None
            out.setdefault(kind, []).append((ha, meas - cmd))
    if not out:
        raise ValueError(f"{path}: no measurements")
    return out


def stats(points: list[tuple[float, float]]) -> dict:
    e = [v for _, v in points]
    return {"n": len(e), "rms_arcsec": math.sqrt(statistics.fmean(v * v for v in e)),
            "mean_arcsec": statistics.fmean(e), "min_arcsec": min(e), "max_arcsec": max(e)}


def run(a) -> dict:
    if a.paper == bool(a.csv):
        raise ValueError("give a log file or --paper (not both)")
    data = ({"absolute": [(h, float(v)) for h, v in PAPER_TABLE2],
             "relative": [(h, float(v)) for h, v in PAPER_TABLE3]} if a.paper else load(a.csv))
    res = {k: stats(v) for k, v in data.items()}
    if a.plot:
        plot(data, a.plot)
        res["plot"] = a.plot
    return res


def plot(data: dict, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for kind, pts in data.items():
        ha = [((h + 12) % 24) - 12 for h, _ in pts]
        ax.plot(ha, [v for _, v in pts], "o-", label=f"{kind} (RMS {stats(pts)['rms_arcsec']:.3f}\")")
    ax.set_xlabel("hour angle, h")
    ax.set_ylabel("pointing error, arcsec")
    ax.set_title("pointing error against hour angle (seed 000 §5.3)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def report(r: dict) -> str:
    lines = ["Pointing errors (seed 000 §5.3)"]
    for kind in ("absolute", "relative", "flip"):
        if kind in r:
            s = r[kind]
            lines.append(f"  {kind:9s} n={s['n']:3d}  RMS {s['rms_arcsec']:8.3f}\"  mean {s['mean_arcsec']:+8.3f}\"  "
                         f"range {s['min_arcsec']:+.3f}..{s['max_arcsec']:+.3f}\"")
    if "plot" in r:
        lines.append(f"  plot: {r['plot']}")
    return "\n".join(lines)
