"""The board's clock set by a host that stalls before every request: the setting's own
instant is then off by the stall, and a second absolute setting would be off again - the offset
measured from dated status reads is taken out by a relative shift (CMD_SHIFT_CLOCK), right however
late it leaves. Virtual time: the truth is the simulated board's own clock against the time line."""

import datetime as dt

from host.link.client import J2000  # the board counts UT1 days from 2000-01-01 0h
from sim.clock import VirtualClock
from sim.scenarios.whole_stack import StallingPort
from sim.vstack import vstack


def _true_offset_ms(vs) -> float:
    """Board UT1 at its last tick minus the time line's UTC then (DUT1 0), ms."""
    c = vs.board.mount.clock
    board = J2000 + dt.timedelta(days=c.day, milliseconds=c.ms, microseconds=c._us)
    b = vs.board
    tick_us = b.clock.t_us - VirtualClock.ticks_diff(b.clock.ticks_us(), b.mount.last_us)
    host = vs.clock.utc0 + dt.timedelta(microseconds=tick_us - vs.clock.t0_us)
    return (board - host).total_seconds() * 1000


def test_a_host_stalling_300_ms_sets_the_board_clock_within_half_a_millisecond(tmp_path):
    vs = vstack(tmp_path, seed=3)
    assert abs(_true_offset_ms(vs)) < 0.5
    vs.link.t.port = StallingPort(vs.link.t.port, vs.clock, 0.3, 7)
    for error_ms in (250.0, -40.0, 3.0):
        vs.board.mount.shift_clock(int(error_ms * 1000))          # the board's clock put off
        vs.mount.board_clock.forget()         # its earlier reads describe the clock before the jump
        assert abs(_true_offset_ms(vs) - error_ms) < 0.6
        vs.mount.board_clock.sync()
        assert abs(_true_offset_ms(vs)) < 0.5, error_ms
        assert abs(vs.mount.board_clock.offset_ms) <= 0.5
    # unset (a restarted board): set absolutely first, the stall then shifted out
    vs.board.mount.clock.time_set = False
    vs.mount.board_clock.sync()
    assert abs(_true_offset_ms(vs)) < 0.5


def test_a_setting_seconds_late_is_set_again_not_shifted_out_of_range(tmp_path):
    """The host stalls 12 s once, after choosing the instant and before set_utc leaves: the board is
    12 s behind, beyond a shift's +-10 s, so the clock is set again (it used to fail the connect with
    'd_us out of range', found with a 10x simulated board under load)."""
    vs = vstack(tmp_path, seed=4)
    b = vs.link
    real = b.set_utc
    stalls = []

    def late_set_utc(*a, **k):
        if not stalls:
            stalls.append(12.0)
            vs.clock.sleep(12.0)
        return real(*a, **k)
    b.set_utc = late_set_utc
    vs.board.mount.clock.time_set = False            # a restarted board: set absolutely
    vs.mount.board_clock.sync()
    assert stalls == [12.0]
    assert abs(_true_offset_ms(vs)) < 0.5 and abs(vs.mount.board_clock.offset_ms) <= 0.5
