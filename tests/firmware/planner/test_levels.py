"""Speed-level planner (seed 001): the error limit at every period end, the counters, the level
choice, overshoot, and refusals -- on synthetic references (both lanes)."""

from planner.levels import LevelPlanner
from planner.optimal import OptimalPlanner


def ramp(n, speed_q_s, period_ms, wobble=0):
    """A reference moving at speed_q_s, optionally with a slow triangular wobble in its speed."""
    out = []
    r = 0
    for i in range(n + 40):
        out.append(r)
        v = speed_q_s
        if wobble:
            ph = i % 400
            v += wobble * (ph if ph < 200 else 400 - ph) // 200
        r += v * period_ms // 1000
    return out


def run_levels(pl, ref):
    worst = 0
    for i in range(len(ref) - 40):
        p = pl.step(ref[i], ref[i + 1], ref[i + 1] + (ref[i + 2] - ref[i + 1]) // 2)
        e = ref[i + 1] - p
        worst = max(worst, e if e >= 0 else -e)
    return worst


def test_constant_speed_keeps_the_limit_and_counts():
    ref = ramp(600, 2000, 1000)                    # 0.2 mm/s in 0.1 um quanta
    pl = LevelPlanner((7000,), 7000, 1000)         # one level 0.7 mm/s, limit 0.7 mm
    pl.reset(ref[0])
    worst = run_levels(pl, ref)
    assert worst <= 7000
    assert pl.k0 + pl.k1 + pl.kn == 600
    assert pl.break_n == pl.kn > 0
    # the cycle at 0.2 mm/s: stopped while the coming error stays <= 0.7 mm (3 periods: 0.2, 0.4,
    # 0.6), then 0.8 mm to catch up: one full period at 0.7 mm/s and one that stops inside it
    assert (pl.k0, pl.k1, pl.kn) == (360, 120, 120)
    assert pl.samples == 600 and pl.sum_sq_q2() > 0


def test_several_levels_run_longer_with_fewer_stops():
    ref = ramp(1200, 2000, 1000, wobble=1500)
    one = LevelPlanner((7000,), 7000, 1000)
    two = LevelPlanner((2500, 7000), 7000, 1000)
    over = LevelPlanner((2500, 7000), 7000, 1000, overshoot=True)
    for pl in (one, two, over):
        pl.reset(ref[0])
        assert run_levels(pl, ref) <= 7000 + 7000 // 2     # overshoot may add half a period
    assert two.break_n < one.break_n and two.k1 > one.k1
    assert over.break_n <= two.break_n


def test_the_optimal_planner_keeps_the_limit_with_fewer_stops():
    ref = ramp(300, 2000, 1000, wobble=1500)
    heur = LevelPlanner((2500, 7000), 7000, 1000)
    heur.reset(ref[0])
    run_levels(heur, ref)
    opt = OptimalPlanner((2500, 7000), 7000, 1000, 1000, 8)
    opt.reset(ref[0])
    worst = 0
    for i in range(300):
        p = opt.step(ref[i:i + 9])
        e = ref[i + 1] - p
        worst = max(worst, e if e >= 0 else -e)
    assert worst <= 7000 and opt.violations == 0
    assert opt.k0 + opt.k1 + opt.kn == 300
    assert opt.break_n < heur.break_n


def test_bad_settings_refused():
    cases = (((), 7000, 1000), ((7000, 2500), 7000, 1000), ((2500, 2500), 7000, 1000),
             ((3333,), 7000, 1500), ((2500,), 0, 1000), ((2500,), 7000, 5))
    for args in cases:
        try:
            LevelPlanner(*args)
        except ValueError:
            continue
        raise AssertionError(f"accepted {args!r}")
    try:
        OptimalPlanner((2500,), 7000, 1000, 5000, 8)       # grid too coarse for the limit
    except ValueError:
        pass
    else:
        raise AssertionError("a grid coarser than half the limit was accepted")
