"""K_x from repeated astrometric measurements (seed 000 §5.2, eq 19), with its uncertainty and outliers named.

Input: a CSV file with one row per measurement, columns dX (machine-counter
steps moved, pulses) and dt (the astrometric change of hour angle over that
move, arcseconds; or --dt-unit s for seconds of time).  A header row is
optional.  Eq (19) defines K_x = dt/dX (angle per count); eq (11) uses its
inverse (counts per angle): both are reported, with the pulses per axis
revolution the firmware takes (`set_kx`).  Outliers: |robust z| > 3.5
(median and MAD), named by their row and left out of the result.
"""

from __future__ import annotations

import csv
import math
import statistics


def add_arguments(p) -> None:
    p.add_argument("csv", help="measurements: columns dX (pulses), dt (arcsec, or seconds with --dt-unit s)")
    p.add_argument("--dt-unit", choices=("arcsec", "s"), default="arcsec",
                   help="unit of dt: arcseconds of hour angle (default) or seconds of time")


def load(path: str, dt_unit: str) -> list[tuple[int, float, float]]:
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        for i, rec in enumerate(csv.reader(f), start=1):
            if not rec or rec[0].strip().startswith("#"):
                continue
            try:
                dx, dt = float(rec[0]), float(rec[1])
            except (ValueError, IndexError):
                if i == 1:
                    continue                         # a header
                raise ValueError(f"{path} row {i}: expected two numbers dX, dt, got {rec!r}") from None
            if dx == 0:
                raise ValueError(f"{path} row {i}: dX = 0 pulses gives no K_x")
            rows.append((i, dx, dt * (15.0 if dt_unit == "s" else 1.0)))
    if len(rows) < 2:
        raise ValueError(f"{path}: need at least 2 measurements, found {len(rows)}")
    return rows


def analyse(rows: list[tuple[int, float, float]]) -> dict:
    ks = [(i, dt / dx) for i, dx, dt in rows]         # arcsec per pulse, eq (19)
    vals = [k for _, k in ks]
    med = statistics.median(vals)
    mad = statistics.median(abs(v - med) for v in vals) or 1e-15
    outliers = [(i, k, 0.6745 * (k - med) / mad) for i, k in ks if abs(0.6745 * (k - med) / mad) > 3.5]
    kept = [k for i, k in ks if all(i != o[0] for o in outliers)]
    mean = statistics.fmean(kept)
    sd = statistics.stdev(kept) if len(kept) > 1 else 0.0
    se = sd / math.sqrt(len(kept))
    return {
        "n": len(rows), "used": len(kept),
        "kx_arcsec_per_pulse": mean, "kx_sigma": se, "scatter_sd": sd,
        "pulses_per_arcsec": 1 / mean, "pulses_per_arcsec_sigma": se / mean ** 2,
        "pulses_per_rev": 1_296_000 / mean, "pulses_per_rev_sigma": 1_296_000 * se / mean ** 2,
        "outliers": [{"row": i, "kx": k, "robust_z": z} for i, k, z in outliers],
    }


def run(a) -> dict:
    return analyse(load(a.csv, a.dt_unit))


def report(r: dict) -> str:
    lines = [
        f"K_x from {r['used']} of {r['n']} measurements (seed 000 eq 19):",
        f"  K_x = {r['kx_arcsec_per_pulse']:.8f} +- {r['kx_sigma']:.8f} arcsec per pulse "
        f"(scatter {r['scatter_sd']:.2e})",
        f"      = {r['pulses_per_arcsec']:.5f} +- {r['pulses_per_arcsec_sigma']:.5f} pulses per arcsec (eq 11 form)",
        f"  pulses per axis revolution: {r['pulses_per_rev']:.1f} +- {r['pulses_per_rev_sigma']:.1f} "
        "(the value the board's set_kx takes)",
    ]
    for o in r["outliers"]:
        lines.append(f"  outlier, left out: row {o['row']} (K_x {o['kx']:.8f}, robust z {o['robust_z']:+.1f})")
    return "\n".join(lines)
