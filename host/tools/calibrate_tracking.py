"""Tracking-rate calibration at the telescope (seed 000 §5.1, P0-4 steps 4-7): the drive's gear from drift runs.

As the paper did: track a star with the drive's electronic gear set to j/k
(W = F * j / k Hz at the board's tracking frequency F), measure the star's
drift over the run, change j/k to the other side of the right rate, measure
again; the secant step of eq (18) gives W3 = W2 - Q2 (W1 - W2) / (Q1 - Q2),
and the best j/k for W3 at the same F is what to set.  Repeat with longer runs
until the drift is below --goal.

Each run is given as --run J:K:SOURCE (at least two), SOURCE being one of
  PATH[#SECTION]   a PHD2 guide log of the run: the unguided RA drift the
                   guidelog tool reconstructs (offsets plus every correction
                   applied; the 55 s periodic error fitted out), px/s - the
                   paper's Q read off the guide graph.  Guide with the usual
                   settings or with guide output off: either way the drift is
                   the mount's;
  PATH.csv         plate solves of the finder while tracking: columns when_utc
                   and ra_deg (the solved centre); the drift is -dRA/dt,
                   arcsec of axis per second (positive: the axis runs fast);
  NUMBER           a drift rate measured any other way, arcsec of axis per
                   second, positive when the axis runs fast.
All runs of one calibration come from the same kind of source (eq 18 needs
drifts in one unit and one sign convention; a guide log's pixels carry the
camera's orientation).  Runs of different lengths are fine: rates are used.

The board keeps its tracking frequency F (--track-hz, default the RA
profile's); the result is the drive's electronic gear numerator j and
denominator k (servo parameters; set the board profile's egear_j/egear_k to
the same so its pulses-per-revolution follow), with the measured total gear
ratio.  The same procedure on the simulated mount: python -m sim.scenarios
calibrate-tracking.
"""

from __future__ import annotations

import csv
import datetime as dt
import math
import os
from fractions import Fraction

import numpy as np

from host.tools import rates
from host.units import SIDEREAL_DEG_S

JK_MAX = 32765                     # the drive's gear parameter range (and the profile's egear_j/k)


def add_arguments(p) -> None:
    p.add_argument("--run", action="append", default=[], metavar="J:K:SOURCE",
                   help="a tracking run: the drive gear numerator J and denominator K it ran with and its drift "
                        "SOURCE (a PHD2 log PATH[#SECTION], a plate-solve CSV of when_utc, ra_deg, or a number in "
                        "arcsec of axis per s, + = axis fast); give at least two")
    p.add_argument("--track-hz", type=int, help="the board's tracking pulse frequency F, Hz (default the RA profile's)")
    p.add_argument("--egear-c", type=int, help="the drive's electronic-gear coefficient C (default the RA profile's)")
    p.add_argument("--goal", type=float, default=0.1,
                   help="target drift, arcsec per 20 minutes (default 0.1); for guide logs in px per 20 minutes")
    p.add_argument("--min-duration", type=float, default=120.0,
                   help="shortest run accepted, s (default 120: two periodic-error periods)")


def secant_w(w1, r1, w2, r2) -> Fraction:
    """Eq (18) with drift rates: the W at which the drift is zero, from two runs at W1, W2."""
    w1, w2, r1, r2 = Fraction(w1), Fraction(w2), Fraction(r1), Fraction(r2)
    if r1 == r2:
        raise ValueError("the two runs drift alike: eq (18) has no solution (change the gear more)")
    return w2 - r2 * (w1 - w2) / (r1 - r2)


def gear_for(w, track_hz: int) -> Fraction:
    """The drive gear j/k nearest W / F within the drive's parameter range."""
    return rates.best_fraction(Fraction(w) / track_hz, JK_MAX, JK_MAX)


def bracket(points: list[tuple]) -> tuple[tuple, tuple, bool]:
    """The two runs eq (18) should use: the nearest-to-zero drift on each side (regula falsi), or, if
    every run drifts the same way, the two nearest to zero (an extrapolation: bracketed False)."""
    pos = [p for p in points if p[1] > 0]
    neg = [p for p in points if p[1] < 0]
    if pos and neg:
        return min(pos, key=lambda p: p[1]), max(neg, key=lambda p: p[1]), True
    a, b = sorted(points, key=lambda p: abs(p[1]))[:2]
    return a, b, False


def _parse_run(spec: str) -> tuple[int, int, str]:
    parts = spec.split(":", 2)
    if len(parts) != 3:
        raise ValueError(f"--run {spec!r}: expected J:K:SOURCE, e.g. 2031:46:guide.txt")
    try:
        j, k = int(parts[0]), int(parts[1])
    except ValueError:
        raise ValueError(f"--run {spec!r}: J and K are whole numbers (the drive's gear parameters)") from None
    if not (1 <= j <= JK_MAX and 1 <= k <= JK_MAX):
        raise ValueError(f"--run {spec!r}: J and K must be 1..{JK_MAX}")
    return j, k, parts[2]


def drift_from_solves(path: str) -> tuple[float, float]:
    """(drift arcsec of axis per s, + = axis fast; run length s) from a CSV of solved centres."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f)]
    if not rows or not {"when_utc", "ra_deg"} <= set(rows[0]):
        raise ValueError(f"{path}: needs the columns when_utc, ra_deg")
    t, ra = [], []
    for n, r in enumerate(rows, start=2):
        try:
            when = dt.datetime.fromisoformat(r["when_utc"].strip().replace("Z", "+00:00"))
            t.append(when.timestamp())
            ra.append(float(r["ra_deg"]))
        except ValueError:
            raise ValueError(f"{path}:{n}: bad time or number in {dict(r)}") from None
    if len(t) < 3:
        raise ValueError(f"{path}: {len(t)} solves; a drift needs at least 3")
    t = np.array(t) - t[0]
    ra = np.unwrap(np.radians(ra))                # a run across RA 0h
    slope_deg_s = math.degrees(np.polyfit(t, ra, 1)[0])
    return -slope_deg_s * 3600.0, float(t[-1] - t[0])


def drift_from_log(spec: str) -> tuple[float, float]:
    """(unguided RA drift px/s, run length s) of a PHD2 log's section (default: the longest)."""
    from host.tools.guidelog import analyse_section, parse_parts
    from host.tools.phd2log import parse
    path, _, sec = spec.partition("#")
    with open(path, encoding="utf-8", errors="replace") as f:
        sections = [s for lg in parse(f.read()) for s in lg.sections]
    if not sections:
        raise ValueError(f"{path}: no guiding section found (is it a PHD2 guide log?)")
    parts = parse_parts("worm:338,motor:3380")
    found = [analyse_section(s, parts, i) for i, s in enumerate(sections, start=1)]
    if sec:
        if not sec.isdigit() or not 1 <= int(sec) <= len(found):
            raise ValueError(f"{spec}: section {sec!r}: the log has sections 1..{len(found)}")
        r = found[int(sec) - 1]
    else:
        r = max(found, key=lambda x: x["duration_s"])
    if "ra_drift_px_s" not in r:
        raise ValueError(f"{spec}: the section has fewer than two guided frames")
    return r["ra_drift_px_s"], r["duration_s"]


def measure(source: str) -> tuple[str, float, float]:
    """(kind, drift rate, run length s or nan) of one run's SOURCE."""
    try:
        return "number", float(source), float("nan")
    except ValueError:
        pass
    path = source.partition("#")[0]
    if not os.path.exists(path):
        raise ValueError(f"{source!r} is neither a number nor a file")
    if path.lower().endswith(".csv"):
        return ("solves", *drift_from_solves(path))
    return ("log", *drift_from_log(source))


def run(a) -> dict:
    import profiles  # firmware/profiles.py: the board's RA profile
    p = profiles.RA_DEFAULT
    F = a.track_hz or p["track_hz"]
    c_gear = a.egear_c or p["egear_c"]
    if not 1 <= F <= 65535:
        raise ValueError(f"--track-hz {F} out of range 1..65535")
    if not a.goal > 0:
        raise ValueError("--goal must be positive")
    if len(a.run) < 2:
        raise ValueError("give at least two --run J:K:SOURCE (two gear settings on either side of the right rate)")
    runs = []
    for spec in a.run:
        j, k, source = _parse_run(spec)
        kind, rate, length = measure(source)
        if not math.isnan(length) and length < a.min_duration:
            raise ValueError(f"--run {spec}: {length:.0f} s is shorter than --min-duration {a.min_duration:g} s")
        runs.append({"j": j, "k": k, "W": float(Fraction(F * j, k)), "source": source, "kind": kind,
                     "drift_per_s": rate, "drift_per_20min": rate * 1200, "run_s": length})
    kinds = {r["kind"] for r in runs}
    if len(kinds) > 1:
        raise ValueError(f"the runs mix drift sources ({', '.join(sorted(kinds))}): give them all one way")
    unit = "px" if kinds == {"log"} else "arcsec"
    if len({(r["j"], r["k"]) for r in runs}) < 2:
        raise ValueError("the runs all used one gear setting: eq (18) needs two different W")
    pts = [(Fraction(F * r["j"], r["k"]), r["drift_per_s"], n) for n, r in enumerate(runs)]
    best = min(runs, key=lambda r: abs(r["drift_per_s"]))
    (w1, r1, n1), (w2, r2, n2), bracketed = bracket(pts)
    w3 = secant_w(w1, r1, w2, r2)
    jk = gear_for(w3, F)
    # the total gear ratio this rate implies (eq 17 solved for i): W = omega_t C i / 360
    ratio = float(w3) * 360.0 / (SIDEREAL_DEG_S * c_gear)
    return {"track_hz": F, "egear_c": c_gear, "unit": unit, "runs": runs, "used": [n1, n2], "bracketed": bracketed,
            "W3": float(w3), "j": jk.numerator, "k": jk.denominator, "W_set": float(F * jk),
            "relative_error": float(F * jk / w3 - 1), "total_ratio": ratio,
            "converged": abs(best["drift_per_20min"]) < a.goal, "best_run": runs.index(best), "goal": a.goal}


def report(r: dict) -> str:
    u = r["unit"]
    lines = [f"tracking-rate calibration (seed 000 §5.1) at F = {r['track_hz']} Hz:"]
    for n, x in enumerate(r["runs"]):
        mark = " *" if n in r["used"] else ""
        lines.append(
            f"  run {n + 1}: j/k {x['j']}/{x['k']} (W {x['W']:.5f} Hz): drift {x['drift_per_s']:+.5f} {u}/s = "
            f"{x['drift_per_20min']:+.3f} {u} per 20 min"
            + (f" over {x['run_s']:.0f} s" if x["run_s"] == x["run_s"] else "")
            + f"  [{x['kind']} {x['source']}]{mark}"
        )
    if r["converged"]:
        b = r["runs"][r["best_run"]]
        lines.append(f"  converged: run {r['best_run'] + 1} drifts less than {r['goal']:g} {u} per 20 min; keep "
                     f"j = {b['j']}, k = {b['k']}")
    lines.append(f"  eq (18) from the runs marked *: W3 = {r['W3']:.6f} Hz -> set the drive's electronic gear "
                 f"numerator j = {r['j']}, denominator k = {r['k']} (W {r['W_set']:.6f} Hz, "
                 f"{r['relative_error']:+.1e} from W3), and the board profile's egear_j/egear_k to the same")
    if not r["bracketed"]:
        lines.append("  warning: every run drifts the same way, so W3 is an extrapolation: make the next run with "
                     "this gear and expect its drift on the other side")
    lines.append(f"  measured total gear ratio i = {r['total_ratio']:.3f} (eq 17 at C = {r['egear_c']}); then a "
                 "longer run at the new gear, and this tool again with it added")
    return "\n".join(lines)
