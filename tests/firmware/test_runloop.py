"""The main loop's tick cadence, overrun handling and services (both lanes)."""

from fw_fakes import MASK, FakeClock, ticks_diff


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
    for _i in range(10000):                 # 1 ms loop passes for 10 s: crosses the 2**30 wrap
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


def test_idles_between_ticks_but_never_makes_one_late():
    """An idle wait (machine.idle: up to 1 ms) only while the next tick is more than the margin
    away: with every wait taking the whole 1 ms and every pass 100 us, no tick is late by more
    than a pass and the loop spends most of the period idle."""
    from runloop import IDLE_MARGIN_US, RunLoop
    clock = FakeClock(MASK - 35000)
    m = CountingMount()
    waits = [0, 0]                          # idle calls, and how many began within the margin

    class Pass:                              # each service pass costs 100 us of CPU
        def poll(self):
            clock.advance(100)

    def idle():
        waits[0] += 1
        if ticks_diff(loop.due_us, clock.now) <= IDLE_MARGIN_US:
            waits[1] += 1
        clock.advance(1000)
    loop = RunLoop(m, 10000, lambda: clock.now, ticks_diff, ticks_add, (Pass(),), idle)
    passes = 0
    while len(m.calls) < 501:               # 5 s of ticks, across the 2**30 wrap
        loop.poll()
        passes += 1
    assert loop.overruns == 0 and loop.max_late_us <= 100
    assert waits[1] == 0
    assert waits[0] >= 8 * 500              # >= 8 ms of each 10 ms period asleep
    gaps = [ticks_diff(b, a) for a, b in zip(m.calls[1:], m.calls[2:])]
    assert max(gaps) - min(gaps) <= 100


def test_no_idle_without_an_idle_function_or_close_to_a_tick():
    from runloop import IDLE_MARGIN_US, RunLoop
    for spent, waits in ((10000 - IDLE_MARGIN_US, 0), (10000 - IDLE_MARGIN_US - 1, 1)):
        clock = FakeClock()
        calls = []

        def idle():
            calls.append(clock.now)
            clock.advance(1000)
        loop = RunLoop(CountingMount(), 10000, lambda: clock.now, ticks_diff, ticks_add, (), idle)
        clock.advance(spent)               # the margin left: no wait; a microsecond more: a wait
        loop.poll()
        assert len(calls) == waits
    plain = RunLoop(CountingMount(), 10000, lambda: clock.now, ticks_diff, ticks_add)
    assert plain.poll() is False           # no idle function: the pass just returns


def test_input_ends_the_idle_wait_and_the_next_pass_reads_it_at_once():
    """A byte arriving mid-wait (its interrupt ends the WFE) ends the pass's waiting: the next
    pass reads it within the wake-up, so the link time-stamps it as it did in a busy loop."""
    from runloop import RunLoop
    clock = FakeClock()
    t_byte = clock.now + 4321              # when the byte comes, on the board's clock
    arrive_us = [t_byte]
    read_at = []

    class Uart:
        def any(self):
            return 1 if arrive_us and ticks_diff(clock.now, arrive_us[0]) >= 0 else 0

    uart = Uart()

    class Link:
        def poll(self):
            if uart.any():
                read_at.append(clock.now)
                arrive_us.clear()
            clock.advance(50)

    def idle():                            # WFE: until the byte's interrupt, at most 1 ms
        left = ticks_diff(arrive_us[0], clock.now) if arrive_us else 1000
        clock.advance(min(1000, max(1, left)))
    loop = RunLoop(CountingMount(), 10000, lambda: clock.now, ticks_diff, ticks_add, (Link(),), idle, uart.any)
    loop.poll()                            # waits, and returns when the byte is there
    assert read_at == [] and 0 <= ticks_diff(clock.now, t_byte) <= 1
    loop.poll()
    assert len(read_at) == 1 and 0 <= ticks_diff(read_at[0], t_byte) <= 1
