"""Seed 000 §5.1's tracking-rate calibration (P0-4, steps 4-7) on the virtual board, to convergence.

The virtual board's drive train is given a true gear ratio that differs from
the nominal one by an unknown amount (--true-ratio-error, relative).  As at
the telescope (python -m host.tools calibrate-tracking): program the drive's
electronic gear j/k for the current W at F = the board's tracking frequency;
make two tracking runs with k bracketing the drift; measure each run's drift Q
(arcsec over the run, from the simulated star: the true axis angle against the
sidereal rate, the 1"/55 s periodic error fitted out as one reads it off a
guide graph, plus --q-noise); take the secant step of eq (18) to W3 and the
best j/k for it (the host tool's functions); repeat with a longer run until the
drift is below --goal arcsec per 20 minutes.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

import sim  # noqa: F401  (firmware/ on sys.path)
from host.tools.calibrate_tracking import gear_for, secant_w
from host.units import SIDEREAL_ARCSEC_S


def add_arguments(p) -> None:
    p.add_argument("--true-ratio-error", type=float, default=-2.6e-3,
                   help="relative error of the nominal gear ratio the simulated mount really has "
                        "(default -2.6e-3: the paper's 3371.11 against 3380)")
    p.add_argument("--run-s", type=float, default=600.0, help="length of the first drift runs, s (default 600)")
    p.add_argument("--goal", type=float, default=0.1, help="target drift, arcsec per 20 minutes (default 0.1)")
    p.add_argument("--max-iterations", type=int, default=3, help="secant iterations at most (default 3)")
    p.add_argument("--q-noise", type=float, default=0.05,
                   help="RMS error of each drift Q, arcsec (default 0.05: a straight-line fit through a run's "
                        "guide frames, 0.3\" seeing at 1 s frames over 10 min, gives about 0.04\")")
    p.add_argument("--seed", type=int, default=1, help="simulation seed")


def drift_arcsec(board, seconds: float, noise_arcsec: float = 0.0, rng=None) -> float:
    """Track for `seconds` and return the star's drift over the run (arcsec), PE fitted out."""
    t, e = [], []
    t0 = board.clock.t_us
    a0 = board.true_angle_arcsec("ra")

    def watch(b):
        dt = (b.clock.t_us - t0) / 1e6
        t.append(dt)
        e.append(b.true_angle_arcsec("ra") - a0 - SIDEREAL_ARCSEC_S * dt)

    board.observers.append(watch)
    board.run(seconds, tick_us=50_000)
    board.observers.remove(watch)
    t, e = np.array(t), np.array(e)
    w = 2 * math.pi / 55.0
    A = np.column_stack([t, np.ones_like(t), np.sin(w * t), np.cos(w * t)])
    c, *_ = np.linalg.lstsq(A, e, rcond=None)
    q = float(c[0] * seconds)
    return q + (rng.normal(0, noise_arcsec) if rng is not None and noise_arcsec else 0.0)


def make_board(true_ratio_error: float, seed: int):
    from axis import codes as C

    from sim.board import Board, default_ra
    ra = default_ra()
    ra.mech.worm_ratio = 338.0 * (1 + true_ratio_error)
    b = Board(ra, seed=seed)
    b.calibrate()
    if b.mount.set_tracking(True) != C.OK:
        raise RuntimeError("the virtual board refused tracking")
    b.run(5)
    return b


def set_gear(board, j: int, k: int) -> None:
    """Program the drive's electronic gear (the servo's parameters, not the board's)."""
    part = board.parts["ra"]
    part.servo.set_egear(j, k, part.engine.position())


def run(a) -> dict:
    if not 1 <= a.max_iterations <= 10:
        raise ValueError("--max-iterations must be 1..10")
    if a.run_s < 60:
        raise ValueError("--run-s must be at least 60 s (several periodic-error periods)")
    import profiles
    p = profiles.RA_DEFAULT
    F = p["track_hz"]
    w_nom = Fraction(F * p["egear_j"], p["egear_k"])
    board = make_board(a.true_ratio_error, a.seed)
    rng = np.random.default_rng(a.seed)
    iterations = []
    run_s = a.run_s
    # first pair: two gear settings bracketing the nominal W by +-0.5 % (the paper: one
    # setting that drifts down, one that drifts up)
    pts = []                                     # (W, drift rate arcsec/s), bracketing pair kept
    for f in (Fraction(1005, 1000), Fraction(995, 1000)):
        jk = gear_for(w_nom * f, F)
        set_gear(board, jk.numerator, jk.denominator)
        pts.append((F * jk, drift_arcsec(board, run_s, a.q_noise, rng) / run_s))
    if (pts[0][1] > 0) == (pts[1][1] > 0):
        raise ValueError("the +-0.5 % settings do not bracket the drift: the gear error is larger")
    kept = -1                                    # which end was replaced last (Illinois rule)
    for it in range(1, a.max_iterations + 1):
        (w1, r1), (w2, r2) = pts
        w3 = secant_w(w1, r1, w2, r2)            # eq (18): the board keeps its tracking frequency F
        jk = gear_for(w3, F)
        set_gear(board, jk.numerator, jk.denominator)
        run_s *= 2                               # the paper lengthens the runs as the fit improves
        r3 = drift_arcsec(board, run_s, a.q_noise, rng) / run_s
        per20 = r3 * 1200
        iterations.append({"iteration": it, "W1": float(w1), "Q1_arcsec_per_20min": r1 * 1200, "W2": float(w2),
                           "Q2_arcsec_per_20min": r2 * 1200, "W3": float(w3), "F": F, "j": jk.numerator,
                           "k": jk.denominator, "run_s": run_s, "drift_arcsec_per_20min": per20})
        if abs(per20) < a.goal:
            break
        # keep the bracket (regula falsi on eq 18): replace the point whose drift has the
        # same sign; halve the other's drift when it is kept twice (Illinois), so that a
        # far point does not hold the convergence back
        new = (F * jk, r3)
        if (r3 > 0) == (pts[0][1] > 0):
            pts[0] = new
            if kept == 0:
                pts[1] = (pts[1][0], pts[1][1] / 2)
            kept = 0
        else:
            pts[1] = new
            if kept == 1:
                pts[0] = (pts[0][0], pts[0][1] / 2)
            kept = 1
    true_w = float(w_nom) * (1 + a.true_ratio_error)
    last = iterations[-1]
    return {"nominal_W": float(w_nom), "true_W": true_w, "iterations": iterations,
            "final": {"F": last["F"], "j": last["j"], "k": last["k"]},
            "converged": abs(last["drift_arcsec_per_20min"]) < a.goal, "goal_arcsec_per_20min": a.goal}


def report(r: dict) -> str:
    lines = [f"tracking-rate calibration (seed 000 §5.1): nominal W {r['nominal_W']:.4f} Hz, the simulated "
             f"mount really needs {r['true_W']:.4f} Hz"]
    for it in r["iterations"]:
        lines.append(
            f'  iteration {it["iteration"]}: W1 {it["W1"]:.4f} (Q1 {it["Q1_arcsec_per_20min"]:+.2f}"/20 min), '
            f'W2 {it["W2"]:.4f} (Q2 {it["Q2_arcsec_per_20min"]:+.2f}"/20 min) -> W3 {it["W3"]:.5f} Hz (eq 18) -> '
            f"F {it['F']} j {it['j']} k {it['k']}: {it['run_s']:.0f} s run, drift "
            f'{it["drift_arcsec_per_20min"]:+.3f}" per 20 min'
        )
    f = r["final"]
    lines.append(f"  {'converged' if r['converged'] else 'NOT converged'} (goal {r['goal_arcsec_per_20min']}\" per "
                 f"20 min): program F = {f['F']} Hz, j = {f['j']}, k = {f['k']}")
    return "\n".join(lines)
