"""The board link under a late, lossy line, in virtual time through a fault relay.

The host's BoardClient talks to the unchanged firmware through ``sim.faulty_line.FaultyLine``
(requests and replies lost, corrupted, cut short, held past the timeout, duplicated, preceded
by noise) on one virtual time line: every run the same faults at the same microseconds, as
fast as the CPU allows.  The board's own bookkeeping (which command ids its bank executed, its
counters) is the judge:

  - every command the host was told ran (ok or refused) ran exactly once, with that result;
    a command the host was told failed (LinkDown) ran at most once; no id ever ran twice;
  - no reply was taken for another request's: after each command the next status the host
    accepts names that command as the board's last;
  - every guide pulse moved the object counter by exactly rate x duration.
"""

import datetime as dt
import math
import random
from fractions import Fraction

import regmap as R
from axis import codes as C

from host.link.client import BoardClient
from host.link.errors import CommandRefused, LinkDown
from sim.board import Board
from sim.faulty_line import FaultMix, FaultyLine
from sim.inproc import InProcessPort, VirtualHostClock
from sim.world import World

UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)
HOUR_MAS = 54_000_000
DEG_MAS = 3_600_000


def faulty_stack(seed, mix=None, timeout_s=0.25):
    b = Board(link=True, seed=seed)
    b.calibrate()
    b.set_time(UTC0)
    w = World(b)
    clock = VirtualHostClock(w, UTC0)
    line = FaultyLine(InProcessPort(w), w, seed=seed, mix=mix or FaultMix())
    c = BoardClient(line, clock, timeout_s=timeout_s, retries=3, reconnect_s=1.0).connect()
    executed = []                      # (command id, code, result) as the bank ran them
    bank = b.link.bank
    run = bank.execute

    def spy(cmd):
        err = run(cmd)
        executed.append((bank.hold[R.HR_CMD_ID], cmd, err))
        return err
    bank.execute = spy
    return b, w, clock, line, c, executed


def status(c, tries=20):
    for _ in range(tries):
        try:
            return c.read_status()
        except LinkDown:
            continue
    raise AssertionError("the link never came back")


def command_mix(rng):
    """(name, call(client)) for every command the board has, arguments drawn to stay mostly legal."""
    ha = lambda: rng.randint(-3 * HOUR_MAS, 3 * HOUR_MAS)     # noqa: E731  (a one-line local helper)
    dec = lambda: rng.randint(-10 * DEG_MAS, 70 * DEG_MAS)     # noqa: E731  (a one-line local helper)
    rate = lambda: Fraction(rng.randint(90_000, 110_000), 1000)  # noqa: E731  (a one-line local helper)
    x = lambda: rng.randint(-2_000_000, 2_000_000)              # noqa: E731  (a one-line local helper)
    return [
        ("goto_hadec", lambda c: c.goto_hadec(ha(), dec(), rng.random() < 0.8)),
        ("goto_radec", lambda c: c.goto_radec(rng.randint(0, 24 * HOUR_MAS - 1), dec())),
        ("goto_axes", lambda c: c.goto_axes(x(), x(), rng.random() < 0.5)),
        ("abort", lambda c: c.abort()),
        ("stop_slew", lambda c: c.stop_slew()),
        ("tracking", lambda c: c.set_tracking(rng.random() < 0.8)),
        ("track_rate", lambda c: c.set_track_rate(rng.randint(0, 1), rate())),
        ("guide_rate", lambda c: c.set_guide_rate(rng.randint(0, 1), Fraction(rng.randint(10, 90)), 1)),
        ("pulse_guide", lambda c: c.pulse_guide(rng.randint(0, 3), rng.randint(1, 400))),
        ("pulse_axis", lambda c: c.pulse_axis(rng.randint(0, 1), 1, rng.choice((1, -1)), rng.randint(1, 400))),
        ("sync_ha", lambda c: c.sync_ha(ha())),
        ("sync_ra", lambda c: c.sync_ra(rng.randint(0, 24 * HOUR_MAS - 1))),
        ("sync_dec", lambda c: c.command(R.CMD_SYNC_DEC, dec())),
        ("park", lambda c: c.park()),
        ("unpark", lambda c: c.unpark()),
        ("set_park", lambda c: c.command(R.CMD_SET_PARK, x(), x())),
        ("move_axis", lambda c: c.command(R.CMD_MOVE_AXIS, rng.randint(0, 1), rng.randint(-500, 500), 0, 0)),
        ("set_utc", lambda c: c.set_utc(UTC0 + dt.timedelta(seconds=c.clock.monotonic() % 1000), 0.0, 34.016)),
        ("clear_fault", lambda c: c.clear_fault()),
        ("set_kx", lambda c: c.set_kx(Fraction(8_640_000 + rng.randint(-50, 50), 1))),
        ("pec_term", lambda c: c.pec_term(0, rng.randint(0, 11), Fraction(rng.randint(3000, 90000), 7),
                                          rng.randint(-2000, 2000), rng.randint(-2000, 2000))),
        ("pec_config", lambda c: c.pec_config(0, rng.randint(0, 12), rng.random() < 0.5)),
        ("pec_clear", lambda c: c.pec_clear(rng.randint(0, 1))),
        ("backlash", lambda c: c.set_backlash(1, rng.randint(0, 50), 2000)),
        ("axis_limits", lambda c: c.set_axis_limits(0, 0, 0)),
        ("segment", lambda c: c.segment(rng.randint(0, 1), (72_000_000 + int(c.clock.monotonic() * 1000)) % 86_400_000,
                                        Fraction(x()), rate(), 0)),
    ]


def test_a_reply_held_past_the_timeout_neither_repeats_the_command_nor_answers_the_next_request():
    """The issue's probe: host timeout 0.5 s, a reply held 0.7 s."""
    b, w, clock, line, c, executed = faulty_stack(seed=3, mix=FaultMix.none(), timeout_s=0.5)
    c.set_tracking(True)
    clock.sleep(2.0)
    s0 = status(c)
    line.force("rep", "delay", 0.7)
    c.pulse_guide(R.GUIDE_WEST, 1000)                # its reply comes after the host has resent it
    clock.sleep(1.2)
    s1 = status(c)
    assert s1.guide_ra - s0.guide_ra == 50           # 1 s at 50 pulses/s: once, not 75
    assert s1.cmd_seq - s0.cmd_seq == 1 and b.link.bank.dup_cmds == 1
    # a late status reply arriving during the next request is not taken for its answer
    line.force("rep", "delay", 0.7)
    s2 = status(c)                                   # resent; the late copy comes in during ...
    ra, dec = c.read_config()                        # ... this read: discarded, not decoded as config
    assert ra["worm_ratio"] == 338 and s2.tick_seq != s1.tick_seq
    zero0 = status(c).ra.zero_mas
    line.force("rep", "delay", 0.7)
    c.sync_ha(2 * HOUR_MAS)                          # a Sync that times out once runs once
    assert status(c).ra.zero_mas != zero0 and b.link.bank.dup_cmds == 2
    assert [e[1] for e in executed].count(R.CMD_SYNC_HA) == 1


def test_ten_thousand_commands_under_faults_each_run_exactly_once():
    b, w, clock, line, c, executed = faulty_stack(seed=23)
    rng = random.Random(2323)
    kinds = command_mix(rng)
    outcome = {}                       # command id -> "ok" / error code / "down"
    names = {}
    for _ in range(10_000):
        name, call = rng.choice(kinds)
        cid = c._next_id
        try:
            call(c)
            outcome[cid] = C.OK
        except CommandRefused as e:
            outcome[cid] = e.err
        except LinkDown:
            outcome[cid] = "down"
        names[cid] = name
        if outcome[cid] != "down":
            # the status the host takes next is the board's own, after this command
            assert status(c).last_cmd_id == cid, (name, cid)
    ran = {}
    for cid, _code, err in executed:
        assert cid not in ran, f"command id {cid} ({names.get(cid)}) ran twice"
        ran[cid] = err
    for cid, out in outcome.items():
        if out == "down":
            continue                   # the host was told: it may or may not have run, never twice
        assert cid in ran, f"command id {cid} ({names[cid]}) reported {out} but never ran"
        assert ran[cid] == out, f"command id {cid} ({names[cid]}): host was told {out}, the board ran {ran[cid]}"
    bank = b.link.bank
    assert bank.cmd_seq == len(executed) % 65536
    st = c.stats
    print(
        f"\ncommands sent {len(outcome)}, executed {len(executed)}, "
        f"told down {sum(o == 'down' for o in outcome.values())}, "
        f"duplicates suppressed by the board {bank.dup_cmds}, stale copies refused {bank.stale_cmds}, "
        f"replies discarded {st.frames_discarded}, bytes dropped {st.bytes_dropped + st.stale_dropped}, "
        f"stale statuses dropped {c.stale_statuses}, retries {st.retries}; line faults {dict(line.counts)}"
    )
    # the faults really happened, and the defences really worked
    assert sum(line.counts.values()) > 2000
    assert bank.dup_cmds > 100 and st.frames_discarded > 50 and st.retries > 500
    # every kind reached the board and was decided there (run, or refused by its state)
    assert {n for cid, n in names.items() if outcome[cid] != "down"} == {n for n, _ in kinds}
    taken = {n for cid, n in names.items() if outcome[cid] == C.OK}
    assert len(taken) >= len(kinds) - 2, sorted({n for n, _ in kinds} - taken)


def test_every_guide_pulse_moves_exactly_rate_times_duration_under_faults():
    b, w, clock, line, c, executed = faulty_stack(seed=7)
    line.enabled = False
    c.set_tracking(True)
    clock.sleep(2.0)
    line.enabled = True
    rng = random.Random(77)

    def rate(axis):
        g = axis.guide
        return g.rate_hz + Fraction(g.rate_frac, g.rate_den)
    r_ra, r_dec = rate(b.ra), rate(b.dec)
    s0 = status(c)
    want_ra = want_dec = Fraction(0)       # the displacement every pulse run once adds up to
    pulses = 0
    for _ in range(600):
        direction = rng.randint(0, 3)
        ms = rng.randint(1, 500)
        try:
            c.pulse_guide(direction, ms)
        except LinkDown:
            continue                       # told: a pulse that may have run is not counted below
        pulses += 1
        sign = 1 if direction in (R.GUIDE_NORTH, R.GUIDE_WEST) else -1
        if direction in (R.GUIDE_EAST, R.GUIDE_WEST):
            want_ra += sign * r_ra * Fraction(ms, 1000)
        else:
            want_dec += sign * r_dec * Fraction(ms, 1000)
        clock.sleep(ms / 1000 + 0.03)
        s = status(c)
        assert not s.ra.guiding and not s.dec.guiding
        # the guide NCO carries its phase from pulse to pulse: the count is the floor of the sum
        assert s.guide_ra - s0.guide_ra == math.floor(want_ra), (direction, ms)
        assert s.guide_dec - s0.guide_dec == math.floor(want_dec), (direction, ms)
    assert pulses > 550 and b.link.bank.dup_cmds > 0
    print(f"\n{pulses} pulses, every one exact to the pulse; duplicates suppressed {b.link.bank.dup_cmds}; "
          f"faults {dict(line.counts)}")
