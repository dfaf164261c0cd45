"""The planners' per-period step allocates nothing (MicroPython lane: the heap is locked)."""

import gc

from planner.levels import LevelPlanner
from planner.optimal import OptimalPlanner


def test_planner_steps_allocate_nothing():
    ref = [i * 2000 + (i % 7) * 300 for i in range(80)]
    lp = LevelPlanner((2500, 7000), 7000, 1000, overshoot=True)
    op = OptimalPlanner((2500, 7000), 7000, 1000, 1000, 6)
    window = [0] * 7                       # the caller's preallocated reference window
    lp.reset(ref[0])
    op.reset(ref[0])
    locked = hasattr(gc, "mem_alloc")
    if locked:
        import micropython
        gc.collect()
        micropython.heap_lock()
    try:
        for i in range(60):
            lp.step(ref[i], ref[i + 1], ref[i + 2])
            for h in range(7):
                window[h] = ref[i + h]
            op.step(window)
    finally:
        if locked:
            micropython.heap_unlock()
    assert lp.k0 + lp.k1 + lp.kn == 60 and op.k0 + op.k1 + op.kn == 60
    assert op.violations == 0
