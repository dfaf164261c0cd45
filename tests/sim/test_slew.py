"""Seed 000 §4.2 positioning on the simulated board: 90 deg slews onto a moving target."""

import math

import pytest
from axis import codes as C


def optimal_time_s(dist_pulses, u0_hz, vmax_hz, a_hz_s):
    """Time-optimal rest-to-rest (relative frame) trapezoid from speed u0 toward +dist."""
    # accelerate u0 -> v, cruise, brake v -> 0; triangle if dist is short
    d_acc = (vmax_hz ** 2 - u0_hz ** 2) / (2 * a_hz_s)
    d_brk = vmax_hz ** 2 / (2 * a_hz_s)
    if d_acc + d_brk <= dist_pulses:
        return (vmax_hz - u0_hz) / a_hz_s + (dist_pulses - d_acc - d_brk) / vmax_hz + vmax_hz / a_hz_s
    vp = math.sqrt(a_hz_s * dist_pulses + u0_hz ** 2 / 2)
    return (vp - u0_hz) / a_hz_s + vp / a_hz_s


@pytest.mark.parametrize("direction", [+1, -1])
@pytest.mark.parametrize("start", ["tracking", "rest"])
def test_90deg_slew_onto_sidereal_target(sim_board, direction, start):
    b = sim_board
    ra = b.ra
    cfg = ra.cfg
    # start from hour angle -45 deg for +, +45 deg for - (90 deg swing either way)
    x_start = cfg.mdeg_to_pulses(90000 + (-45000 if direction > 0 else 45000))
    assert ra.goto_fixed(x_start) == C.OK
    b.run_until(lambda bd: ra.mode == C.MODE_IDLE, 200)
    if start == "tracking":
        assert ra.set_tracking(True) == C.OK
        b.run_until(lambda bd: ra.mode == C.MODE_TRACKING, 10)
        b.run(2)
    target = ra.x + direction * cfg.mdeg_to_pulses(90000)
    u0 = 0 if start == "tracking" else -cfg.track_hz        # relative speed at the start
    t0 = b.clock.t_us
    b.parts["ra"].engine.max_step_hz = 0.0
    assert ra.goto_tracking(target) == C.OK
    worst_overshoot = 0
    lock_t = None
    locked_dev = 0

    def watch(bd):
        nonlocal worst_overshoot, lock_t, locked_dev
        e = ra.xd * direction                  # remaining distance toward the target
        worst_overshoot = max(worst_overshoot, -e)
        if lock_t is None and ra.mode == C.MODE_TRACKING:
            lock_t = (bd.clock.t_us - t0) / 1e6
        elif lock_t is not None:
            locked_dev = max(locked_dev, abs(ra.xd))

    b.observers.append(watch)
    b.run(130)
    assert lock_t is not None, "never locked"
    # relative frame: max relative speed toward a target moving with/against the slew
    vmax_rel = cfg.slew_hz - direction * cfg.track_hz
    t_opt = optimal_time_s(cfg.mdeg_to_pulses(90000), direction * u0, vmax_rel, cfg.accel_hz_s)
    print(f"dir {direction:+d} from {start}: locked after {lock_t:.2f} s, optimal {t_opt:.2f} s "
          f"(+{100 * (lock_t / t_opt - 1):.2f} %), overshoot {worst_overshoot} pulses, "
          f"locked within +-{locked_dev} pulses")
    assert worst_overshoot <= 1
    assert locked_dev <= 1
    assert lock_t <= 1.05 * t_opt
    eng = b.parts["ra"].engine
    assert eng.max_abs_hz_seen <= cfg.slew_hz + 1           # output frequency enforced
    assert eng.max_step_hz <= cfg.dv_tick_hz + 1            # acceleration enforced, every tick
