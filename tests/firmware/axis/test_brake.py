"""Integer square root and the braking curve (runs in both lanes)."""

import profiles as profile
from axis import brake
from axis.config import AxisConfig


def test_isqrt_exact():
    for n in list(range(0, 2000)) + [(1 << 29) - 1, 1 << 29, (1 << 30) - 1, 999999999]:
        r = brake.isqrt(n)
        assert r * r <= n < (r + 1) * (r + 1), n


def test_brake_speed_is_the_kinematic_curve():
    cfg = AxisConfig(profile.RA_DEFAULT, "ra")
    a = cfg.brake_hz_s
    prev = 0
    for d in range(0, cfg.cruise_pulses + 50, 97):
        v = cfg.brake_speed(d)
        assert v >= prev                       # monotone in distance
        prev = v
        # v^2 = 2 a d + vmin^2 within the shift's rounding (2**shift Hz)
        exact = brake.isqrt(2 * a * d + cfg.fine_hz * cfg.fine_hz)
        tol = (2 << cfg.sq_shift) + exact // 5000
        assert abs(v - min(exact, cfg.vrel_max_hz)) <= tol, (d, v, exact)
    assert cfg.brake_speed(cfg.cruise_pulses) == cfg.vrel_max_hz


def test_stop_speed_never_steps_past_the_limit():
    cfg = AxisConfig(profile.RA_DEFAULT, "ra")
    for d in (0, 1, 2, 5, 17, 100, 1000, 20000):
        v = cfg.stop_speed(d)
        assert v * cfg.tick_ms <= d * 1000
        # and it still allows braking at the available deceleration
        assert v * v <= 2 * cfg.accel_hz_s * d + 1
