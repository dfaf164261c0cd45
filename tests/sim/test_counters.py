"""Seed 000 §4.1: the object counter and the hardware pulse counter stay in step.

The firmware's object counter (firmware/axis/nco.py) and the simulator's
pulse engine (sim/pulse_engine.py, exact rationals, an independent
implementation) are started together at the same fractional rate; after 24
simulated hours of jittered control ticks they are 0 pulses apart (the paper
accepted +-1 after a few minutes).
"""

import random

from axis import codes as C
from axis.nco import Nco

from sim.clock import VirtualClock
from sim.pulse_engine import SimPulseEngine


def test_object_counter_equals_machine_counter_after_24h():
    clock = VirtualClock(start_us=(1 << 30) - 1_000_000)
    engine = SimPulseEngine(clock)
    obj = Nco()
    rate = (100, 18_743, 65_536)            # 100.286 pulses/s: a fraction, not an integer
    engine.set_rate(*rate)
    obj.set_rate(*rate)
    rng = random.Random(24)
    t_end = clock.t_us + 86_400_000_000
    last = clock.ticks_us()
    worst = 0
    ticks = 0
    while clock.t_us < t_end:
        clock.advance(rng.randint(1_000, 199_000))      # jittered loop, mean 100 ms
        now = clock.ticks_us()
        obj.advance(VirtualClock.ticks_diff(now, last))  # the firmware sees wrapping ticks
        last = now
        worst = max(worst, abs(obj.count - engine.count()))
        ticks += 1
    expected = (100 * 65_536 + 18_743) * (clock.t_us - (t_end - 86_400_000_000)) // (65_536 * 1_000_000)
    assert ticks > 800_000
    assert engine.count() == expected
    assert obj.count == engine.count()
    assert worst == 0


def test_tracking_loop_holds_lock_for_8h(sim_board):
    """The whole firmware loop on the Dec axis at a fractional rate (8 h, 1 s ticks: a night; the
    counters themselves are compared over 24 h above)."""
    b = sim_board
    dec = b.dec
    x0 = dec.cfg.mdeg_to_pulses(20000)
    assert dec.goto(x0, 45, 12_345, 65_536, C.MODE_TRACKING) == C.OK   # 45.19 pulses/s
    b.run_until(lambda bd: dec.mode == C.MODE_TRACKING, 200)
    lock_count = dec.obj.count
    worst = 0
    for _ in range(28_800):
        b.step(1, tick_us=1_000_000)
        worst = max(worst, abs(dec.xd))
    assert dec.mode == C.MODE_TRACKING
    assert worst <= 1
    moved = dec.obj.count - lock_count
    assert abs(moved - (45 * 65_536 + 12_345) * 28_800 // 65_536) <= 1
