"""Seed 001 study: a FAST reflector node's trajectory and its few-speed motor plans.

The node model is eqs (5)-(10): R = 300 m, F = 0.467 R, the polar angle between
the node and the paraboloid's vertex w = 15 deg/h * t over 0..7200 s, the node's
radial length r(w) from eq (7), written in the cancellation-free form
r = 2 F R / (F cos w + sqrt(F^2 cos^2 w + F R sin^2 w)) (equal to eq 7, and r(0) = R).
Its speed |dr/dt| peaks at 0.6992 mm/s.  The firmware's planner
(firmware/planner/levels.py) plans the motor per control period on the reference
sampled in integer units of 0.1 um; the tables give, per strategy, break_n (start/stops),
RMS_R (the error's RMS, mm, over the whole run, sampled 20 times a period), k_0
(periods stopped), k_1 (periods running throughout) and k_n (periods with a stop
inside), beside the paper's.  Periods 1 .. N-3 of the N = 7200/T are planned:
that is the count the paper's k_0 + k_1 + k_n add up to (7197 at T = 1 s).
--json prints the same figures.
"""

from __future__ import annotations

import math

from planner.levels import LevelPlanner

import host  # noqa: F401  (firmware/ on sys.path)

R_MM = 300000.0
F_MM = 0.467 * R_MM
DURATION_S = 7200.0

# (T s, limit mm, levels mm/s, overshoot) -> the paper's (break_n, RMS_R mm, k0, k1, kn)
PAPER = {
    "table1": [((0.5, 0.7, (1.6,), False), (1631, 0.3845, 12437, 329, 1631)),
               ((1.0, 0.7, (1.6,), False), (1563, 0.3817, 5634, 0, 1563)),
               ((1.5, 0.7, (1.6,), False), (1545, 0.3595, 3252, 0, 1545)),
               ((2.0, 0.7, (1.6,), False), (1545, 0.3595, 2112, 0, 1485)),
               ((0.5, 0.7, (0.7,), False), (1124, 0.3711, 10122, 3151, 1124)),
               ((1.0, 0.7, (0.7,), False), (1110, 0.3478, 4658, 1429, 1110)),
               ((1.5, 0.7, (0.7,), False), (1507, 0.3563, 3215, 75, 1507)),
               ((2.0, 0.7, (0.7,), False), (1458, 0.3366, 2112, 0, 1458))],
    "table3": [((1.0, 0.7, (1.6,), False), (1563, 0.3817, 5634, 0, 1563)),
               ((1.0, 0.7, (0.7,), False), (1110, 0.3478, 4658, 1429, 1110)),
               ((1.0, 0.7, (0.25, 0.7), False), (692, 0.3517, 3118, 3387, 692))],
    "table4": [((1.0, 0.7, (1.6,), False), (1563, 0.3817, 5634, 0, 1563)),
               ((1.0, 0.7, (0.7,), False), (1110, 0.3478, 4658, 1429, 1110)),
               ((1.0, 0.7, (0.25, 0.7), False), (692, 0.3517, 3118, 3387, 692)),
               ((1.0, 0.7, (0.25, 0.7), True), (598, 0.3344, 3146, 3453, 598)),
               ((1.0, 0.7, (0.25, 0.67), True), (574, 0.3347, 3115, 3508, 574))],
}
# rows the digest flags as printed inconsistently (docs/planner.md)
FLAGGED = {("table1", 3): "k_n 1485 but break_n 1545 (copied from the T = 1.5 s row)",
           ("table1", 7): "k_0 + k_1 + k_n = 3570, not 3597"}


def radius_mm(t_s: float, w0_deg: float = 0.0) -> float:
    """Eq (7) with eq (10): the node's radial length at time t; w0_deg: the node's polar angle
    from the paraboloid's vertex at t = 0 (0: the paper's node, at the vertex then)."""
    w = math.radians(w0_deg + 15.0 * t_s / 3600.0)
    c, s = math.cos(w), math.sin(w)
    return 2 * F_MM * R_MM / (F_MM * c + math.sqrt(F_MM * F_MM * c * c + F_MM * R_MM * s * s))


def max_speed_mm_s(step_s: float = 0.01) -> float:
    n = int(DURATION_S / step_s)
    return max(abs(radius_mm((i + 1) * step_s) - radius_mm(i * step_s)) / step_s for i in range(n))


def speed_mm_s(t_s: float, w0_deg: float = 0.0) -> float:
    """The paper's v = dr/dt (mm/s) at time t: eq (7)'s derivative by w times eq (10)'s dw/dt, exact."""
    w = math.radians(w0_deg + 15.0 * t_s / 3600.0)
    c, s = math.cos(w), math.sin(w)
    q = math.sqrt(F_MM * F_MM * c * c + F_MM * R_MM * s * s)
    d = F_MM * c + q
    dd_dw = -F_MM * s + (F_MM * R_MM - F_MM * F_MM) * s * c / q
    return abs(-2 * F_MM * R_MM * dd_dw / (d * d) * math.radians(15.0 / 3600.0))


TABLE2_EDGES = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7)
# the paper's Table 2 prints six columns, 0-0.1 ... 0.3-0.4, 0.5-0.6, 0.6-0.7: 1987 3170 962 303 278 241
TABLE2_PAPER = {(0.0, 0.1): 1987, (0.1, 0.2): 3170, (0.2, 0.3): 962, (0.3, 0.4): 303, (0.5, 0.6): 278, (0.6, 0.7): 241}


def speed_histogram(edges=TABLE2_EDGES, method: str = "derivative") -> list:
    """Table 2: the node speed at each second t = 1 .. 7200 s, counted per bin (mm/s).

    method "derivative": the paper's v = dr/dt at t (speed_mm_s), which gives the printed counts
    exactly; "difference": |r(t) - r(t-1)| over the second before t, which puts 6 of the 7200
    samples near a bin edge into the neighbouring bin (two bins then miss by 1-2)."""
    if method == "derivative":
        v = [speed_mm_s(t) for t in range(1, int(DURATION_S) + 1)]
    elif method == "difference":
        v = [abs(radius_mm(t) - radius_mm(t - 1)) for t in range(1, int(DURATION_S) + 1)]
    else:
        raise ValueError(f"method {method!r}: 'derivative' or 'difference'")
    return [sum(1 for x in v if lo <= x < hi) for lo, hi in zip(edges, edges[1:])]


def edge_samples(edges=TABLE2_EDGES) -> list:
    """The seconds whose speed falls in a different bin by dr/dt than by the backward difference:
    (t, difference, derivative, the edge between them)."""
    out = []
    for t in range(1, int(DURATION_S) + 1):
        d, v = abs(radius_mm(t) - radius_mm(t - 1)), speed_mm_s(t)
        for e in edges[1:-1]:
            if (d < e) != (v < e):
                out.append((t, d, v, e))
    return out


# ---- eqs (1)-(4): where the paraboloid's vertex is for a source ----

MU = 1 / 365.2422


def hour_angle_h(s0_h: float, t_beijing_h: float, lon_h: float, ra_h: float) -> float:
    """Eq (2): H = S_0 + (t - 8)(1 + mu) + lambda - alpha, hours.  Read as: S_0 the Greenwich
    sidereal time at 0 h UT of the date (the paper: "at local time 0 h"), t - 8 the UT of
    Beijing time t, (1 + mu) solar to sidereal time, lambda the longitude east in hours."""
    return (s0_h + (t_beijing_h - 8.0) * (1 + MU) + lon_h - ra_h) % 24.0


def vertex_direction(dec_rad: float, ha_rad: float, lat_rad: float) -> tuple[float, float]:
    """Eqs (1), (3), (4): the source's direction in the site's horizontal frame, i.e. the direction
    of the paraboloid's vertex O_m from the sphere's centre: (theta_om, beta_om) = (zenith
    distance, azimuth from north through east), rad.  Eq (4)'s arctan(y/x) is taken with both
    signs (atan2): the principal value alone would fold the azimuth into one half of the sky."""
    x = -math.sin(lat_rad) * math.cos(dec_rad) * math.cos(ha_rad) + math.cos(lat_rad) * math.sin(dec_rad)
    y = -math.cos(dec_rad) * math.sin(ha_rad)
    z = math.cos(lat_rad) * math.cos(dec_rad) * math.cos(ha_rad) + math.sin(lat_rad) * math.sin(dec_rad)
    theta = math.acos(max(-1.0, min(1.0, z)))
    beta = math.atan2(y, x) % (2 * math.pi)        # x north, y east (a west hour angle gives y < 0)
    return theta, beta


Q_PER_MM = 10000                    # the planner's quantum: 0.1 um


def _q(t_s: float, r0: float) -> int:
    return int(round((radius_mm(t_s) - r0) * Q_PER_MM))


def plan(T_s: float, limit_mm: float, levels_mm_s, overshoot: bool, n_sub: int = 20) -> dict:
    """Run the firmware planner over the node's trajectory; figures as the paper's tables."""
    T_ms = int(round(T_s * 1000))
    pl = LevelPlanner(tuple(int(round(v * Q_PER_MM)) for v in levels_mm_s), int(round(limit_mm * Q_PER_MM)),
                      T_ms, overshoot)
    n = int(round(DURATION_S / T_s))
    r0 = radius_mm(0.0)
    pl.reset(_q(T_s, r0))
    sq = 0.0
    cnt = 0
    for i in range(1, n - 2):
        t0 = i * T_s
        p0 = pl.p_q
        pl.step(_q(t0, r0), _q(t0 + T_s, r0), _q(t0 + 1.5 * T_s, r0))
        # the continuous error over the period, from what the motor did (level, dir, run time)
        run_s = pl.run_ms / 1000.0
        v = pl.dir * pl.level / Q_PER_MM
        for j in range(n_sub):
            dt = (j + 0.5) * T_s / n_sub
            pos = p0 / Q_PER_MM + v * min(dt, run_s)
            e = radius_mm(t0 + dt) - r0 - pos
            sq += e * e
            cnt += 1
    return {"T_s": T_s, "limit_mm": limit_mm, "levels_mm_s": list(levels_mm_s), "overshoot": overshoot,
            "break_n": pl.break_n, "rms_mm": math.sqrt(sq / cnt), "k0": pl.k0, "k1": pl.k1, "kn": pl.kn,
            "periods": pl.k0 + pl.k1 + pl.kn,
            "rms_period_end_mm": math.sqrt(pl.sum_sq_q2() / max(1, pl.samples)) / Q_PER_MM}


def add_arguments(p) -> None:
    p.add_argument("--table", choices=("1", "3", "4", "all"), default="all",
                   help="which of the paper's tables to recompute (default all)")
    p.add_argument("--horizon", type=int, default=8,
                   help="optimal planner: periods planned ahead (default 8; 0: skip it)")
    p.add_argument("--grid", type=float, default=0.1,
                   help="optimal planner: error grid, mm (default 0.1; finer is slower and a little better)")


def run(a) -> dict:
    out = {"model": {"R_m": R_MM / 1000, "F_over_R": F_MM / R_MM, "duration_s": DURATION_S,
                     "max_speed_mm_s": max_speed_mm_s(),
                     "table2_speed_bins_mm_s": [[lo, lo + 0.1] for lo in (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)],
                     "table2_counts": speed_histogram(),
                     "table2_counts_by_difference": speed_histogram(method="difference"),
                     "table2_paper": [[lo, hi, n] for (lo, hi), n in TABLE2_PAPER.items()],
                     "table2_edge_samples": [list(e) for e in edge_samples()]}}
    for name, rows in PAPER.items():
        if a.table != "all" and name != "table" + a.table:
            continue
        res = []
        for k, (cfg, paper) in enumerate(rows):
            got = plan(*cfg)
            got["paper"] = dict(zip(("break_n", "rms_mm", "k0", "k1", "kn"), paper))
            got["flagged"] = FLAGGED.get((name, k))
            res.append(got)
        out[name] = res
    horizon = getattr(a, "horizon", 8)
    if horizon:
        if not 1 <= horizon <= 200:
            raise ValueError(f"--horizon {horizon}: 1..200 periods (0 skips the optimal planner)")
        grid = getattr(a, "grid", 0.1)
        if not 0.005 <= grid <= 0.3:
            raise ValueError(f"--grid {grid} mm: 0.005..0.3 mm (it must be finer than half the 0.7 mm limit)")
        out["optimal"] = plan_optimal(1.0, 0.7, (0.25, 0.7), grid_mm=grid, horizon=horizon)
    return out


def report(r: dict) -> str:
    m = r["model"]
    lines = [
        f"FAST node (seed 001 eqs 5-10): R = {m['R_m']:.0f} m, F = {m['F_over_R']:.3f} R, "
        f"0..{m['duration_s']:.0f} s; peak speed {m['max_speed_mm_s']:.4f} mm/s (paper 0.6992)",
        "  Table 2, v = dr/dt at t = 1..7200 s per 0.1 mm/s bin (0-0.1 .. 0.6-0.7): "
        + " ".join(str(c) for c in m["table2_counts"]),
        "    paper (six columns): 0-0.1 1987, 0.1-0.2 3170, 0.2-0.3 962, 0.3-0.4 303, '0.5-0.6' 278, 0.6-0.7 241:"
        " equal, with the paper's 278 being the 0.4-0.5 bin and its 0.5-0.6 column (259) left out",
        "    by the backward difference r(t) - r(t-1) instead: "
        + " ".join(str(c) for c in m["table2_counts_by_difference"])
        + "; the seconds on a bin edge: "
        + ", ".join(f"t = {t} s ({d:.5f} vs {v:.5f} across {e:g})" for t, d, v, e in m["table2_edge_samples"]),
    ]
    for name in ("table1", "table3", "table4"):
        if name not in r:
            continue
        lines.append(f"\n{name.replace('table', 'Table ')}: ours / paper")
        lines.append("   T s  levels mm/s        over  break_n        RMS_R mm          k_0           k_1          k_n")
        for g in r[name]:
            p = g["paper"]
            lv = ",".join(f"{v:g}" for v in g["levels_mm_s"])
            lines.append(f"  {g['T_s']:4.1f}  {lv:<17} {'yes' if g['overshoot'] else 'no ':>4}"
                         f"  {g['break_n']:5d}/{p['break_n']:<5d}  {g['rms_mm']:.4f}/{p['rms_mm']:.4f}"
                         f"  {g['k0']:5d}/{p['k0']:<5d}  {g['k1']:5d}/{p['k1']:<5d}  {g['kn']:5d}/{p['kn']:<5d}"
                         + (f"  (paper row flagged: {g['flagged']})" if g["flagged"] else ""))
    o = r.get("optimal")
    if o:
        lines.append(
            f"\noptimal planner (DP, horizon {o['horizon']}, grid {o['grid_mm']:g} mm), T = 1 s, limit 0.7 mm, "
            f"levels 0.25, 0.7 mm/s: break_n {o['break_n']} (paper's best 574: "
            f"{(o['break_n'] / 574 - 1) * 100:+.0f} %), RMS_R {o['rms_mm']:.4f} mm, k_0 {o['k0']}, "
            f"k_1 {o['k1']}, k_n {o['kn']}, largest period-end error {o['max_period_end_error_mm']:.3f} mm, "
            f"{o['violations']} periods beyond the limit"
        )
    return "\n".join(lines)


def plan_optimal(T_s: float, limit_mm: float, levels_mm_s, grid_mm: float = 0.05, horizon: int = 30,
                 n_sub: int = 20) -> dict:
    """The firmware's receding-horizon DP planner (firmware/planner/optimal.py) on the same node."""
    from planner.optimal import OptimalPlanner
    T_ms = int(round(T_s * 1000))
    pl = OptimalPlanner(tuple(int(round(v * Q_PER_MM)) for v in levels_mm_s), int(round(limit_mm * Q_PER_MM)),
                        T_ms, int(round(grid_mm * Q_PER_MM)), horizon)
    n = int(round(DURATION_S / T_s))
    r0 = radius_mm(0.0)
    ref = [_q(i * T_s, r0) for i in range(n + horizon + 2)]
    pl.reset(ref[1])
    sq = 0.0
    cnt = 0
    worst = 0.0
    for i in range(1, n - 2):
        p0 = pl.p_q
        pl.step(ref[i:i + horizon + 1])
        run_s = pl.run_ms / 1000.0
        v = pl.dir * pl.level / Q_PER_MM
        t0 = i * T_s
        for j in range(n_sub):
            dt = (j + 0.5) * T_s / n_sub
            e = radius_mm(t0 + dt) - r0 - (p0 / Q_PER_MM + v * min(dt, run_s))
            sq += e * e
            cnt += 1
        worst = max(worst, abs(ref[i + 1] - pl.p_q) / Q_PER_MM)
    return {"T_s": T_s, "limit_mm": limit_mm, "levels_mm_s": list(levels_mm_s), "horizon": horizon,
            "grid_mm": grid_mm, "break_n": pl.break_n, "rms_mm": math.sqrt(sq / cnt), "k0": pl.k0, "k1": pl.k1,
            "kn": pl.kn, "periods": pl.k0 + pl.k1 + pl.kn, "max_period_end_error_mm": worst,
            "violations": pl.violations}
