"""A guide-pulse reversal test on the simulated mount's Dec worm, analysed by the backlash tool.

The simulated Dec worm has --backlash arcsec of dead zone.  While tracking, N and
S guide pulses of 2 s at 0.5x sidereal go out in runs of 1..4 per direction (21
runs); after each pulse the simulated guide camera (0.2" seeing) measures the
star along N.  The test is written in the telescope's file format (--out, the
CSV python -m host.tools backlash --frames reads: direction, duration_ms,
offset_arcsec) and analysed by that tool, with the simulator's true backlash
beside its answer.
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import os
import tempfile

import numpy as np

from host.tools import backlash as tool
from host.units import SIDEREAL_ARCSEC_S

GUIDE_RATE = 0.5 * SIDEREAL_ARCSEC_S            # arcsec of sky per second, the bridge's default
PULSE_MS = 2000


def add_arguments(p) -> None:
    p.add_argument("--backlash", type=float, default=4.0, help="the simulated Dec worm's backlash, arcsec (default 4)")
    p.add_argument("--out", help="write the reversal test CSV here (default: a temporary file, removed)")
    p.add_argument("--seed", type=int, default=4, help="seed of the run lengths (default 4)")


def record(backlash_arcsec: float, path: str, seed: int = 4) -> int:
    """Run the reversal test on a fresh simulated board; write it as CSV; return the pulses sent."""
    from sim.board import Board, default_dec
    from sim.guide_camera import GuideCamera
    dec_sim = default_dec()
    dec_sim.mech.backlash_arcsec = backlash_arcsec
    b = Board(dec=dec_sim, seed=12)
    b.calibrate()
    b.set_time(dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC))
    b.mount.set_tracking(True)
    b.run(3)
    cam = GuideCamera(b, 30.0, seeing_rms_arcsec=0.2, seed=5)
    rng = np.random.default_rng(seed)
    b.run(1.0)
    t = 1.0
    rows = [("-", 0, cam.expose(0.5, 1.0)[1])]
    sign = 1
    for _ in range(21):
        for _ in range(int(rng.integers(1, 5))):
            b.mount.pulse_guide(0 if sign > 0 else 1, PULSE_MS)       # 0: north
            b.run(3.0)
            t += 3.0
            rows.append(("N" if sign > 0 else "S", PULSE_MS, cam.expose(t - 0.5, t)[1]))
        sign = -sign
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["direction", "duration_ms", "offset_arcsec"])
        w.writerows((d, ms, f"{off:.4f}") for d, ms, off in rows)
    return len(rows) - 1


def run(a) -> dict:
    if not 0 <= a.backlash <= 120:
        raise ValueError(f"--backlash {a.backlash} arcsec out of range 0..120")
    path = a.out or os.path.join(tempfile.mkdtemp(prefix="skyaxis-backlash-"), "reversal.csv")
    try:
        pulses = record(a.backlash, path, a.seed)
        r = tool.run(argparse.Namespace(frames=path, axis="dec", rate=GUIDE_RATE))
    finally:
        if not a.out:
            os.remove(path)
            os.rmdir(os.path.dirname(path))
    r.update(source=f"simulated reversal test ({pulses} pulses" + (f", {a.out}" if a.out else "") + ")",
             true_backlash=a.backlash)
    return r


def report(r: dict) -> str:
    return tool.report(r) + f"\n  the simulated worm's true backlash: {r['true_backlash']:g} arcsec"
