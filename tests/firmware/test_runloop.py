"""The main loop's tick cadence, overrun handling and services (both lanes)."""

from fw_fakes import FakeClock, ticks_diff, MASK


def ticks_add(a, d):
    n = a - MASK + d
    return n - 1 if n > 0 else n + MASK


class CountingMount:
    def __init__(self):
        self.calls = []

    def tick(self, now_us):
        self.calls.append(now_us)


class Service:
    def __init__(self):
        self.polls = 0

    def poll(self):
        self.polls += 1


def test_ticks_on_cadence_across_the_wrap():
    from runloop import RunLoop
    clock = FakeClock(MASK - 35000)
    m = CountingMount()
    s = Service()
    loop = RunLoop(m, 10000, lambda: clock.now, ticks_diff, ticks_add, (s,))
    ticked = 0
    for i in range(10000):                 # 1 ms loop passes for 10 s: crosses the 2**30 wrap
        clock.advance(1000)
        if loop.poll():
            ticked += 1
    assert ticked == 1000 and loop.overruns == 0
    assert s.polls == 10000
    gaps = [ticks_diff(b, a) for a, b in zip(m.calls[1:], m.calls[2:])]
    assert min(gaps) == 10000 and max(gaps) == 10000


def test_late_loop_ticks_once_and_counts_an_overrun():
    from runloop import RunLoop
    clock = FakeClock()
    m = CountingMount()
    loop = RunLoop(m, 10000, lambda: clock.now, ticks_diff, ticks_add)
    clock.advance(10000)
    assert loop.poll()
    clock.advance(45000)                   # the loop stalled for 4.5 ticks (e.g. a gc pause)
    assert loop.poll()
    assert not loop.poll()                 # no burst of catch-up ticks
    assert loop.overruns == 1 and loop.max_late_us == 35000   # 45 ms since the last tick, 35 ms late
    clock.advance(9999)
    assert not loop.poll()
    clock.advance(1)
    assert loop.poll()


def test_services_are_told_when_a_tick_has_just_run():
    from runloop import RunLoop
    clock = FakeClock()
    seen = []

    class Watcher:
        def poll(self):
            seen.append(loop.after_tick)
    loop = RunLoop(CountingMount(), 10000, lambda: clock.now, ticks_diff, ticks_add, (Watcher(),))
    loop.poll()                               # not due yet
    clock.advance(10000)
    loop.poll()                               # the tick, then the services
    loop.poll()
    assert seen == [False, True, False]
