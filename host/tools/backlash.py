"""Measure an axis's backlash from guide-pulse reversals (Dec by default), in arcsec and pulses.

Method (docs/backlash.md): the pulses are grouped into runs of one direction; every run
starts with a reversal, so the gear first crosses its dead zone and the star moves less
than commanded.  For each run, the lost motion L = |commanded| - (observed motion in the
run's direction); a straight line L = B + s * |commanded| over the runs gives the backlash
B (the intercept) and s, a guide-rate scale error (the slope), with standard errors.
Runs shorter than 1.5 B are left out (they may not cross the whole dead zone); drift
biases the two directions oppositely and cancels when both are present.

Sources:
  --frames CSV     a reversal test measured at the telescope: one row per pulse with
                   direction (N/S or W/E), duration_ms and the star's offset (arcsec,
                   along N or W) measured after it settled; --rate gives the guide rate.
                   (Closed-loop guide logs are not used: each pulse is computed from the
                   same noisy offset it is compared with, which biases the response.)
The same test on the simulated mount: python -m sim.scenarios backlash.
Then give the result to the bridge: --backlash-dec ARCSEC (or the Alpaca action
skyaxis:backlash 'dec ARCSEC'), and leave PHD2's backlash compensation off.
"""

from __future__ import annotations

import math

import numpy as np


def add_arguments(p) -> None:
    p.add_argument("--frames", required=True, help="reversal test CSV: direction, duration_ms, offset_arcsec")
    p.add_argument("--axis", choices=("dec", "ra"), default="dec", help="which axis's pulses (default dec)")
    p.add_argument("--rate", type=float, default=7.52,
                   help="--frames: guide rate, arcsec of sky per second (default 7.52 = 0.5x sidereal)")


def runs_from_steps(commanded, observed) -> list[tuple[float, float]]:
    """Group consecutive same-sign pulses; each run -> (|commanded|, lost motion)."""
    out = []
    cur_sign, c_sum, o_sum = 0, 0.0, 0.0
    for c, o in zip(commanded, observed):
        if c == 0:
            o_sum += o
            continue
        s = 1 if c > 0 else -1
        if s != cur_sign and cur_sign != 0:
            out.append((c_sum, c_sum - cur_sign * o_sum))
            c_sum, o_sum = 0.0, 0.0
        cur_sign = s
        c_sum += abs(c)
        o_sum += o
    return out[1:]          # the first run does not follow a known reversal


def estimate(runs: list[tuple[float, float]]) -> dict:
    """B and the scale slope from runs (|commanded|, lost), with standard errors."""
    runs = [r for r in runs if r[0] > 0]
    if len(runs) < 4:
        raise ValueError(f"{len(runs)} reversals: at least 4 are needed to measure backlash")
    b_est = max(0.0, float(np.median([r[1] for r in runs])))
    for _ in range(3):
        use = [r for r in runs if r[0] >= 1.5 * b_est] or runs
        s = np.array([r[0] for r in use])
        lost = np.array([r[1] for r in use])
        if len(use) >= 3 and np.ptp(s) > 0:
            A = np.column_stack([np.ones_like(s), s])
            c, *_ = np.linalg.lstsq(A, lost, rcond=None)
            res = lost - A @ c
            dof = max(1, len(use) - 2)
            cov = np.linalg.inv(A.T @ A) * float(res @ res) / dof
            b, slope = float(c[0]), float(c[1])
            sb, ss = math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])
        else:
            b, slope = float(np.mean(lost)), 0.0
            sb = float(np.std(lost) / math.sqrt(max(1, len(use) - 1))) if len(use) > 1 else float("nan")
            ss = float("nan")
        if abs(b - b_est) < 1e-6:
            break
        b_est = max(0.0, b)
    return {"backlash": b, "sigma": sb, "scale_error": slope, "scale_sigma": ss,
            "runs": len(runs), "runs_used": len(use)}


def read_frames(path: str, axis: str) -> tuple[list, list]:
    """A reversal test as CSV: direction (N/S/E/W, '-' for the reference row), duration_ms,
    offset_arcsec (the star along N for Dec / W for RA, measured after the pulse settled)."""
    import csv
    plus, minus = ("N", "S") if axis == "dec" else ("W", "E")
    cmd, obs = [], []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or not {"direction", "duration_ms", "offset_arcsec"} <= set(rows[0]):
        raise ValueError(f"{path}: needs the columns direction, duration_ms, offset_arcsec")
    prev = None
    for n, r in enumerate(rows, start=2):
        try:
            off = float(r["offset_arcsec"])
            ms = float(r["duration_ms"] or 0)
        except ValueError:
            raise ValueError(f"{path}:{n}: bad number in {r}") from None
        d = r["direction"].strip().upper()
        if d not in (plus, minus, "-", ""):
            raise ValueError(f"{path}:{n}: direction {d!r} is not {plus}, {minus} or - for the {axis} axis")
        if prev is not None:
            cmd.append((1 if d == plus else -1 if d == minus else 0) * ms / 1000)
            obs.append(off - prev)
        prev = off
    return cmd, obs


def run(a) -> dict:
    if not 0.1 <= a.rate <= 100:
        raise ValueError(f"--rate {a.rate} arcsec/s out of range 0.1..100")
    cmd, obs = read_frames(a.frames, a.axis)
    r = estimate(runs_from_steps([c * a.rate for c in cmd], obs))
    r.update(source=f"reversal test {a.frames}", unit="arcsec")
    r["axis"] = a.axis
    return r


def report(r: dict) -> str:
    lines = [f"backlash of the {r['axis']} axis from {r['source']}:",
             f"  {r['backlash']:.2f} +- {r['sigma']:.2f} arcsec ({r['runs_used']} of {r['runs']} reversals used)",
             f"  guide-rate scale error {r['scale_error'] * 100:+.1f} % +- {r['scale_sigma'] * 100:.1f} %"
             if not math.isnan(r["scale_sigma"]) else "  guide-rate scale error not measurable (runs of one length)",
             f"  bridge: --backlash-{r['axis']} {max(0.0, r['backlash']):.1f} (and PHD2's backlash compensation off)"]
    return "\n".join(lines)
