"""The alt-az segments are computed from the instant the counters were taken (virtual time).

``send_segments`` turns the status's object counters into a sky position and plans the next
segment from there: the place must be the one at the tick whose counters the status holds -
the board's own dating - not a tick-age earlier or the host's receive time.  The
truth here is the simulated board's own clock at that tick."""

import datetime as dt

from host.mount import altaz_stream
from sim.board import Board, altaz_axes
from sim.vstack import vstack


def test_each_segment_starts_from_the_counters_instant(tmp_path, monkeypatch):
    az, alt = altaz_axes()
    board = Board(az, alt, link=True, seed=9)
    tick_t_us = {}
    board.observers.append(lambda b: tick_t_us.__setitem__(b.mount.ticks & 0xFFFF, b.clock.t_us))
    vs = vstack(tmp_path, board=board, mount_type="altaz", track_correction="full", time_check_s=0)
    seen = []                        # (when, status) of each segment planned
    current = []
    real_path = altaz_stream.tracking.axis_path

    def axis_path(astro, model, ra, dec, ra_dot, dec_dot, when, *rest, **kw):
        if current:
            seen.append((when, current[0]))
        return real_path(astro, model, ra, dec, ra_dot, dec_dot, when, *rest, **kw)
    monkeypatch.setattr(altaz_stream.tracking, "axis_path", axis_path)
    real_send = altaz_stream.send_segments

    def send_segments(m, s):
        current.append(s)
        try:
            return real_send(m, s)
        finally:
            current.clear()
    monkeypatch.setattr(altaz_stream, "send_segments", send_segments)
    vs.mount.set_tracking(True)
    vs.poll(8.0)
    assert len(seen) >= 5
    clock = vs.clock
    ages = []
    for when, s in seen:
        truth = clock.utc0 + dt.timedelta(microseconds=tick_t_us[s.tick_seq] - clock.t0_us)
        # the filtered board-host clock offset is good to ~0.2 ms here; a tick's age is up to 10 ms
        assert abs((when - truth).total_seconds()) < 500e-6, (when, truth, s.tick_age_us)
        ages.append(s.tick_age_us)
    assert max(ages) > 1000          # the reads were not all at a tick: a tick-age slip would show
