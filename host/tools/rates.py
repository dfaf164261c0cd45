"""Tracking-rate coefficients: (F, j, k) with F*j/k = W by best rational approximation (seed 000 §5.1, eqs 13-18).

W = omega_t * C * i / 360 deg (eq 17), in Hz, the pulse frequency the drive
needs at the tracking rate omega_t (deg/s) with electronic-gear coefficient C
and total gear ratio i.  For every integer F in the range, the best j/k with
j, k <= 32765 is found exactly (continued fractions, `Fraction.limit_denominator`
with the bound applied to whichever of j and k binds first), not by brute force;
the best candidates are listed with their relative error.

Also: D mode (D = F / n, n in rev/s, eq 13), the experimental gear ratio and
W from a measured (F_e, D_e) (eqs 15, 17), and the secant update of eq (18)
from two guide runs' drifts Q1, Q2 (pixels, same duration) at W1, W2.
"""

from __future__ import annotations

from fractions import Fraction


def add_arguments(p) -> None:
    p.add_argument("--omega", type=str, default="0.004178", help="tracking rate omega_t, deg/s (default 0.004178)")
    p.add_argument("--C", type=int, default=112000, help="electronic-gear coefficient C (default 112000)")
    p.add_argument("--ratio", type=str, default="3380", help="total gear ratio i (default 3380 = 338*10)")
    p.add_argument("--W", type=str, help="target W in Hz directly (overrides omega, C, ratio)")
    p.add_argument("--fmin", type=int, default=50, help="lowest control frequency F, Hz (default 50)")
    p.add_argument("--fmax", type=int, default=200, help="highest control frequency F, Hz (default 200)")
    p.add_argument("--jk-max", type=int, default=32765, help="largest j and k (default 32765)")
    p.add_argument("--top", type=int, default=10, help="candidates to list (default 10)")
    p.add_argument("--d-mode", type=float, metavar="N_REV_S", help="D mode: D = F / n for this motor speed, rev/s")
    p.add_argument("--experiment", nargs=2, type=float, metavar=("F_E", "D_E"),
                   help="measured F_e (Hz) and D_e: experimental ratio i_ge (eq 15) and W_e (eq 17)")
    p.add_argument("--secant", nargs=4, type=float, metavar=("W1", "Q1", "W2", "Q2"),
                   help="eq (18): W3 from two settings W1, W2 (Hz) and their drifts Q1, Q2 (px)")


def target_w(omega: Fraction, c: int, ratio: Fraction) -> Fraction:
    """Eq (17): W = omega_t * C * i / 360."""
    return omega * c * ratio / 360


def best_fraction(t: Fraction, jmax: int, kmax: int) -> Fraction:
    """The fraction j/k closest to t with 1 <= j <= jmax, 1 <= k <= kmax (t > 0).

    limit_denominator gives the best approximation with k <= kmax; its
    reciprocal form the best with j <= jmax.  Whichever of the two respects the
    other bound is the constrained optimum (tests/host/tools/test_rates.py
    proves it against exhaustive search).
    """
    if t <= 0:
        raise ValueError("the target ratio must be positive")
    cands = []
    a = t.limit_denominator(kmax)
    if 1 <= a.numerator <= jmax and a.denominator <= kmax:
        cands.append(a)
    b = 1 / (1 / t).limit_denominator(jmax)
    if 1 <= b.numerator <= jmax and b.denominator <= kmax:
        cands.append(b)
    if not cands:                       # t outside [1/kmax, jmax]: clamp to the extreme
        cands.append(Fraction(jmax, 1) if t > jmax else Fraction(1, kmax))
    return min(cands, key=lambda f: (abs(f - t), f.denominator))


def search(w: Fraction, fmin: int, fmax: int, jkmax: int, top: int) -> list[dict]:
    if fmin < 1 or fmax < fmin:
        raise ValueError(f"F range {fmin}..{fmax} Hz is empty or not positive")
    rows = []
    for f in range(fmin, fmax + 1):
        jk = best_fraction(w / f, jkmax, jkmax)
        got = f * jk
        rows.append({"F": f, "j": jk.numerator, "k": jk.denominator, "W": float(got),
                     "rel_error": float((got - w) / w)})
    rows.sort(key=lambda r: (abs(r["rel_error"]), r["F"]))
    return rows[:top]


def run(a) -> dict:
    try:
        omega, ratio = Fraction(a.omega), Fraction(a.ratio)
        w = Fraction(a.W) if a.W else target_w(omega, a.C, ratio)
    except ValueError as e:
        raise ValueError(f"not a number: {e}") from None
    if w <= 0:
        raise ValueError("W must be positive")
    out = {"W_hz": float(w), "candidates": search(w, a.fmin, a.fmax, a.jk_max, a.top)}
    if a.d_mode:
        d = [{"F": f, "D_exact": f / a.d_mode, "D": round(f / a.d_mode)} for f in (a.fmin, 100, a.fmax)]
        out["d_mode"] = {"n_rev_s": a.d_mode, "rows": d}
    if a.experiment:
        fe, de = a.experiment
        i_ge = 360 * fe / (float(omega) * de)                    # eq (15)
        out["experiment"] = {"F_e": fe, "D_e": de, "i_ge": i_ge,
                             "W_e": float(omega) * a.C * i_ge / 360,        # eq (17) with i_ge
                             "W_e_printed_i_ge": float(omega) * a.C * round(i_ge, 2) / 360}
    if a.secant:
        w1, q1, w2, q2 = a.secant
        if q1 == q2:
            raise ValueError("eq (18) needs two different drifts Q1 != Q2")
        out["secant"] = {"W1": w1, "Q1": q1, "W2": w2, "Q2": q2, "W3": w2 - q2 * (w1 - w2) / (q1 - q2)}
    return out


def report(r: dict) -> str:
    lines = [f"target W = {r['W_hz']:.6f} Hz (eq 17)", "  best (F, j, k) by exact rational approximation:",
             "      F      j      k          F*j/k      rel. error"]
    for c in r["candidates"]:
        lines.append(f"  {c['F']:5d} {c['j']:6d} {c['k']:6d}  {c['W']:14.6f}  {c['rel_error']:+.3e}")
    if "d_mode" in r:
        lines.append(f"  D mode at n = {r['d_mode']['n_rev_s']} rev/s (eq 13, D = F/n, integer):")
        for d in r["d_mode"]["rows"]:
            lines.append(f"    F = {d['F']} Hz: D = {d['D']} ({d['D_exact']:.2f})")
    if "experiment" in r:
        e = r["experiment"]
        lines.append(f"  experiment F_e = {e['F_e']:g} Hz, D_e = {e['D_e']:g}: i_ge = {e['i_ge']:.2f} (eq 15), "
                     f"W_e = {e['W_e']:.2f} Hz (eq 17; {e['W_e_printed_i_ge']:.2f} with i_ge rounded "
                     "as the paper prints it)")
    if "secant" in r:
        s = r["secant"]
        lines.append(f"  secant (eq 18): W3 = {s['W3']:.6f} Hz from W1 = {s['W1']:g} (Q1 = {s['Q1']:g} px), "
                     f"W2 = {s['W2']:g} (Q2 = {s['Q2']:g} px)")
    return "\n".join(lines)
