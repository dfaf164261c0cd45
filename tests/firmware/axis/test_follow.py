"""Seed 002's following law (P2-7, eqs 18-20) on the alt-az axes (both lanes).

The law against eq (19) evaluated in floating point, its proportional limit
k*|D| with each axis's k, the carried sub-pulse remainder, eq (20)'s gates,
and the whole axis: a jump worked off with time constant 1/k, a guide pulse
followed without a mismatch (the guide rate is part of the base speed), a
mismatch beyond the fine zone handed back to the slew law (step 5)."""

import profiles
from axis import codes as C
from axis.config import AxisConfig
from axis.follow import Follow
from fw_fakes import step, tracking_mount


def _cfg(p):
    return AxisConfig(p, "t")


def test_vmism_is_eq19_for_both_axes():
    for p, k in ((profiles.AZ_DEFAULT, 0.75), (profiles.ALT_DEFAULT, 0.5)):
        cfg = _cfg(p)
        f = Follow(cfg)
        a = cfg.brake_hz_s
        c = a / k
        worst = 0.0
        for ae in (1, 2, 3, 5, 10, 31, 77, 150, cfg.fine_pulses):
            want = ((2 * ae * a + c * c) ** 0.5 - c) * 1000
            got = f.vmism_mhz(ae)
            err = abs(got - want)
            assert err <= 2 + 2e-4 * want, (p is profiles.AZ_DEFAULT, ae, got, want)
            worst = max(worst, err)
        assert f.vmism_mhz(0) == 0


def test_small_mismatch_is_k_times_mismatch():
    for p, k_milli in ((profiles.AZ_DEFAULT, 750), (profiles.ALT_DEFAULT, 500)):
        f = Follow(_cfg(p))
        for ae in (1, 4, 10):
            v = f.vmism_mhz(ae)
            assert abs(v - k_milli * ae) <= k_milli * ae // 100 + 1, (ae, v)


def test_remainder_is_carried_so_the_mean_keeps_the_milli_hz():
    f = Follow(_cfg(profiles.AZ_DEFAULT))
    total = 0
    for _ in range(100):                 # 1 s at 10 ms: V_corr does not act in the first 2 s
        total += f.step(1, 0)
    assert total in (74, 75, 76)         # 0.75 pulses/s for 1 s = 0.75 pulse


def _run_seconds(f, e_of_s, drive_hz, seconds):
    for s in range(seconds):
        for _ in range(f.ticks_per_s):
            f.step(e_of_s(s), drive_hz)


def test_vcorr_steps_toward_a_steady_mismatch_once_a_second():
    f = Follow(_cfg(profiles.AZ_DEFAULT))
    _run_seconds(f, lambda s: 3, 200, 6)          # 3 pulses, within 5 % of 200 pulses/s (10)
    # no update in the first two seconds (the 0.35" change needs two seconds of history)
    assert f.corr_mhz == 4 * f.step_mhz
    g = Follow(_cfg(profiles.AZ_DEFAULT))
    _run_seconds(g, lambda s: -3, -200, 6)
    assert g.corr_mhz == -4 * g.step_mhz


def test_vcorr_gates():
    cfg = _cfg(profiles.AZ_DEFAULT)
    f = Follow(cfg)                                # beyond 5 % of the drive speed: 30 > 200/20
    _run_seconds(f, lambda s: 30, 200, 6)
    assert f.corr_mhz == 0
    f = Follow(cfg)                                # changing faster than 0.35" in 2 s
    _run_seconds(f, lambda s: (s % 2) * (cfg.follow_change_pulses + 2), 2000, 8)
    assert f.corr_mhz == 0
    f = Follow(cfg)                                # no mismatch: nothing to correct
    _run_seconds(f, lambda s: 0, 200, 6)
    assert f.corr_mhz == 0
    f = Follow(cfg)                                # capped at 100 steps (1"/s)
    _run_seconds(f, lambda s: 2, 100, 150)
    assert f.corr_mhz == 100 * f.step_mhz


def _jump(altaz_axis_index, jump):
    m, clock, hals = tracking_mount(altaz=True)
    ax = m.ra if altaz_axis_index == 0 else m.dec
    assert ax.set_track_rate(150, 1, 3) == C.OK
    step(m, clock, hals, 300)
    assert ax.mode == C.MODE_TRACKING and abs(ax.obj.count - ax.x) <= 1
    ax.obj.count += jump
    return m, clock, hals, ax


def test_a_jump_is_worked_off_with_time_constant_one_over_k():
    for i, tau_ticks in ((0, 133), (1, 200)):      # k_A = 0.75 /s, k_Z = 0.5 /s
        m, clock, hals, ax = _jump(i, 60)
        step(m, clock, hals, tau_ticks)
        left = ax.obj.count - ax.x
        assert 18 <= left <= 26, (i, left)        # 60 / e = 22
        assert ax.mode == C.MODE_TRACKING
        step(m, clock, hals, 10 * tau_ticks)
        assert abs(ax.obj.count - ax.x) <= 1


def test_beyond_the_fine_zone_the_slew_law_takes_over_and_settles_back():
    m, clock, hals, ax = _jump(0, 5000)
    step(m, clock, hals, 1)
    assert ax.mode == C.MODE_SLEWING                 # P2-7 step 5
    step(m, clock, hals, 300)
    assert ax.mode == C.MODE_TRACKING and abs(ax.obj.count - ax.x) <= 1


def test_guide_pulse_is_followed_without_a_mismatch():
    m, clock, hals = tracking_mount(altaz=True)
    ax = m.ra
    step(m, clock, hals, 300)
    assert ax.guide.set_rate(50, 1, 4)
    x0 = ax.obj.count
    assert ax.pulse_guide(1, 2000) == C.OK
    worst = 0
    for _ in range(220):
        step(m, clock, hals, 1)
        d = ax.obj.count - ax.x
        worst = max(worst, d if d >= 0 else -d)
    assert worst <= 2
    assert ax.obj.count - x0 in (100, 101)         # 50.25 pulses/s for 2 s


def test_equatorial_profiles_keep_seed_000s_law():
    m, clock, hals = tracking_mount()
    assert not m.ra.follow.on and not m.dec.follow.on


def test_follow_k_too_small_for_the_acceleration_is_refused():
    p = dict(profiles.AZ_DEFAULT)
    p["follow_k_milli"] = 10
    try:
        AxisConfig(p, "az")
    except ValueError as e:
        assert "follow_k_milli" in str(e)
    else:
        raise AssertionError("k = 0.01/s accepted")
