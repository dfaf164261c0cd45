"""NCO exactness: count == floor(integral of the rate), for random rates and steps.

Runs under CPython (pytest) and MicroPython (tests/mpy/run.mjs).
"""

from axis.nco import Nco
from fw_fakes import Lcg


def test_count_is_exact_floor_of_integral():
    rng = Lcg(7)
    for trial in range(30):
        n = Nco()
        den = 1 + rng.below(65536)
        total = 0          # exact phase in 1 / (den * 1e6) pulses (long int is fine here)
        for seg in range(20):
            hz = rng.below(131071) - 65535
            frac = rng.below(den)
            assert n.set_rate(hz, frac, den)
            for k in range(5):
                dt = rng.below(30000)
                n.advance(dt)
                total += (hz * den + frac) * dt
                assert n.count == total // (den * 1000000), (trial, seg, k)


def test_same_rate_counters_agree_whatever_the_tick_split():
    # 10 minutes of 10 ms ticks, split differently (the 24 h version runs
    # against the simulator's independent engine in tests/sim/)
    a = Nco()
    b = Nco()
    a.set_rate(100, 12345, 65536)
    b.set_rate(100, 12345, 65536)
    for _i in range(60000):
        a.advance(10000)
        b.advance(3001)
        b.advance(6999)
    assert a.count == b.count
    assert a.count == (100 * 65536 + 12345) * 600 // 65536


def test_rate_change_keeps_phase():
    n = Nco()
    n.set_rate(0, 1, 2)          # 0.5 Hz
    n.advance(1500000)           # 0.75 pulse
    assert n.count == 0
    n.set_rate(1, 0, 2)          # 1 Hz, same den: phase kept
    n.advance(250000)
    assert n.count == 1


def test_refuses_out_of_budget_rates():
    n = Nco()
    assert not n.set_rate(65536, 0, 1)
    assert not n.set_rate(0, 2, 2)
    assert not n.set_rate(0, 0, 65537)
    assert not n.set_rate(0, -1, 5)
    assert n.set_rate(-65536, 0, 1)


def test_the_largest_step_keeps_every_intermediate_a_small_int():
    """The worst case of one _step (fastest rate, largest fraction, fullest accumulators) stays
    below 2**30, MicroPython's small-int limit on a 32-bit board: no long int, no allocation."""
    from axis import nco as N
    step = N._STEP_MAX_US if hasattr(N, "_STEP_MAX_US") else 12287
    hz, frac, den = N.HZ_MAX, N.DEN_MAX - 1, N.DEN_MAX
    b = (den - 1) + frac * step
    c = b // den
    m = (1000000 - 1) + hz * step + c
    assert b < (1 << 30) and m < (1 << 30) and abs(-(hz + 1) * step - 1000000) < (1 << 30)
    assert step >= 10000                       # a 10 ms tick advances in one step
