"""The board's clock: every status dated by it, the command delay measured by it, and the board kept
within 0.5 ms of UTC (docs/time-and-coordinates.md).

Dating: a status's positions describe the control tick ``tick_age_us`` before the board answered,
at the board's own UT1 then - never the host's receive time, which a loaded host or a slow line
makes late. The board-host offset is filtered from the status reads themselves (host/link/
timesync.py: the least-slack read of a window), so the poller's reads are the measurement and
no request waits for extra reads. Setting: an absolute setting (CMD_SET_UTC, sent so that the
instant it runs at is a whole millisecond) when the board has no time or is seconds off, then
relative shifts (CMD_SHIFT_CLOCK, |d| <= 10 s) by the offset measured on dated reads, which are
right however late the request leaves the host.
"""

from __future__ import annotations

import datetime as dt
import logging
from collections import deque

import regmap as R

from host.link.client import Status
from host.link.rtu import BITS_PER_CHAR
from host.link.timesync import BoardClockFilter
from host.mount import errors as E

log = logging.getLogger("skyaxis.mount")

SHIFT_LIMIT_MS = R.SHIFT_CLOCK_MAX_US / 1000   # a larger clock error is set anew (set_utc), a smaller one shifted
GOOD_MS = 0.5                      # the board's clock is kept within this of UTC


class BoardClock:
    def __init__(self, m, check_s: float = 60.0):
        self.m = m
        self.check_s = check_s               # re-check this often (0: never; a faster-than-real-time
                                             # simulation must not be "corrected")
        self.filter = BoardClockFilter()
        self.req_delays: deque = deque(maxlen=512)   # (host monotonic, request -> board read, UTC s)
        self.offset_ms: float | None = None
        self.uncertainty_ms: float | None = None
        self.last_check_s: float | None = None

    def forget(self) -> None:
        """The board's clock changed under us (set, shifted, restarted): the samples describe another."""
        self.filter.clear()
        self.req_delays.clear()

    # ---- dating ----

    def date(self, s: Status) -> dt.datetime:
        """The UTC of the tick whose counters s holds: the board's UT1 at that tick, less DUT1, less
        the filtered board-host offset (0 once the board's clock is set to within a millisecond).
        Before the board's clock is set: the host's clock at the reply's arrival, less the reply's
        wire time and the tick's age."""
        m = self.m
        clock, speed = m.clock, m.speed
        dut1 = dt.timedelta(seconds=m.astro.site.dut1_s)
        host_rx = clock.utc() - dt.timedelta(seconds=(clock.monotonic() - s.rx_s) * speed)
        if not s.time_set:
            return host_rx - dt.timedelta(seconds=s.wire_reply_s * speed, microseconds=s.tick_age_us)
        t = m.link.t
        slack = (s.rx_s - s.tx_s) - (t.wire_s(8) + t.t35_s + s.wire_reply_s)
        self.filter.add(s.read_ut1 - dut1, host_rx - dt.timedelta(seconds=s.wire_reply_s * speed), slack, s.rx_s)
        est = self.filter.estimate(s.rx_s)
        off = dt.timedelta(milliseconds=est[0] if est else 0.0)
        host_tx = clock.utc() - dt.timedelta(seconds=(clock.monotonic() - s.tx_s) * speed)
        self.req_delays.append((s.rx_s, (s.read_ut1 - dut1 - off - host_tx).total_seconds()))
        return s.counters_ut1 - dut1 - off

    @property
    def command_delay_s(self) -> float:
        """How long after the host writes it a command runs on the board, in UTC seconds.

        Measured on the way there only: for every status read, the board's own UT1 at its read
        (less the filtered offset) against the host's clock when the request left - the request's
        wire time, the silence, the adapter's and the board loop's latency, in the board's time,
        however fast a simulation runs.  The least of the last 30 s (a host delayed in sending
        makes a sample late, never early), plus the command request's extra bytes over the
        status request's.  Never the round trip: a host slow to read its replies inflates that."""
        m = self.m
        t = m.link.t
        extra = t.char_s * (13 + 2 * 10 - 8)
        now = m.clock.monotonic()
        recent = [d for at, d in self.req_delays if now - at <= 30.0]
        if recent:
            return max(0.0, min(recent)) + extra
        if not m.link.baudrate:
            return 0.002 * m.speed
        return t.wire_s(13 + 2 * 10) + t.t35_s + 0.0005

    # ---- setting ----

    def sync(self) -> None:
        """Set the board's clock if it is off by more than 0.5 ms, compensating the link delay (at
        connect and after a restart: it reads the status until the filter holds a good sample)."""
        m = self.m
        b = m.board()
        s = m.refresh()
        off = unc = None
        if s.time_set:
            off, unc = self._measure(9)
        if off is None or abs(off) > SHIFT_LIMIT_MS:
            off, unc = self._set(b)
        tries = 0
        while abs(off) > GOOD_MS and tries < 6:
            if abs(off) > SHIFT_LIMIT_MS:
                off, unc = self._set(b)        # the setting left after a host stall of seconds: again
            else:
                m.command(b.shift_clock, -int(round(off * 1000)))
                off, unc = self._remeasure()
            tries += 1
        self.offset_ms, self.uncertainty_ms = off, unc
        self.last_check_s = m.clock.monotonic()
        log.info("board clock offset %.3f ms (+- %.3f ms)", off, unc)

    def check(self) -> None:
        """The periodic check, from the poller's own reads (no extra read): a shift if the filtered
        offset is past 0.5 ms and known to better than that."""
        m = self.m
        if not self.check_s:
            return
        now = m.clock.monotonic()
        if self.last_check_s is not None and now - self.last_check_s < self.check_s:
            return
        self.last_check_s = now
        est = self.filter.estimate(now)
        if est is None:
            return
        off, unc = est
        self.offset_ms, self.uncertainty_ms = off, unc
        if abs(off) > SHIFT_LIMIT_MS:
            self.sync()
        elif abs(off) > GOOD_MS and unc < GOOD_MS:
            d_us = int(round(off * 1000))
            m.command(m.board().shift_clock, -d_us)
            self.forget()
            self.offset_ms = off - d_us / 1000           # what is left after the shift (< 1 us)
            self.last_check_s = now - self.check_s + 2.0    # look again once new reads came in

    def _wire_s(self, nbytes: int) -> float:
        b = self.m.link
        return nbytes * BITS_PER_CHAR / b.baudrate * self.m.speed if b.baudrate else 0.0

    def _set(self, b) -> tuple[float, float]:
        """Set the board's clock absolutely; returns the offset then measured (ms, +- ms).  The
        set_utc request is executed after its wire time and the silence, and the board takes whole
        milliseconds - so send when the instant it will run at is one, not truncate a random 0-1 ms
        off it.  What the host's own send path adds (a stall before the bytes leave) this cannot
        know: the shifts after it take it out."""
        m = self.m
        delay = self._wire_s(13 + 2 * (2 + 7)) + b.t.t35_s * m.speed    # FC23, 7 words
        target = m.clock.utc() + dt.timedelta(seconds=delay)
        when = target + dt.timedelta(microseconds=(1000 - target.microsecond % 1000) % 1000)
        m.clock.sleep((when - target).total_seconds() / m.speed)
        site = m.astro.site
        m.command(b.set_utc, when, site.dut1_s, site.longitude_deg)
        return self._remeasure()

    def _remeasure(self) -> tuple[float, float]:
        self.forget()
        return self._measure(9)

    def _measure(self, samples: int, most: int = 60) -> tuple[float, float]:
        """Read the status at least ``samples`` times, and on until the filter holds a sample whose
        slack is within GOOD_MS (a loaded host makes most of them late) or ``most`` reads."""
        est = None
        for n in range(1, most + 1):
            s = self.m.refresh()
            if n >= samples:
                est = self.filter.estimate(s.rx_s)
                if est is not None and est[1] <= GOOD_MS:
                    break
        if est is None:
            raise E.DriverError("the board's clock is not set: no offset to measure")
        return est
