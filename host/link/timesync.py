"""The board's clock against the host's, estimated from the status reads themselves.

Every status carries the board's UT1 at the moment it answered (to the
microsecond).  The host knows when its request left and when the reply's
last byte arrived; the board read its clock between the end of the request
(its wire time plus the 3.5-character silence) and the start of its reply
(the reply's wire time before the last byte).  What the round trip takes
beyond those wire times - the board's loop latency, the host's own
scheduling on a loaded machine, a USB adapter's latency - is the sample's
*slack*: it can only make the host's stamps late, never early.  So, as NTP
does, the filter keeps the samples of a recent window and believes the one
with the least slack; its offset is the estimate and its slack the
uncertainty (at least the board's 1 us resolution).  One stalled read
cannot skew it; a window of them is needed, and the poller supplies them.

offset = board UTC - host UTC, at the instant the board read its clock,
taken as (reply's last byte - reply's wire time) on the host's clock.
"""

from __future__ import annotations

import datetime as dt
from collections import deque
from dataclasses import dataclass


@dataclass(frozen=True)
class ClockSample:
    at_s: float          # host monotonic of the sample
    offset_ms: float     # board UTC - host UTC
    slack_ms: float      # round trip beyond the wire times: the sample's uncertainty


class BoardClockFilter:
    def __init__(self, window_s: float = 30.0, max_samples: int = 256):
        self.window_s = window_s
        self.samples: deque[ClockSample] = deque(maxlen=max_samples)

    def clear(self) -> None:
        """Forget every sample (the board's clock was set: the old ones describe another clock)."""
        self.samples.clear()

    def add(self, board_utc: dt.datetime, host_utc_at_board: dt.datetime, slack_s: float,
            at_s: float) -> ClockSample:
        """One status read: the board's UTC at its read, the host's UTC at that instant (the reply's
        last byte less its wire time), the exchange's slack (round trip beyond the wire times) and
        the host's monotonic time of the sample."""
        smp = ClockSample(at_s, (board_utc - host_utc_at_board).total_seconds() * 1000,
                          max(0.0, slack_s) * 1000)
        self.samples.append(smp)
        return smp

    def estimate(self, now_s: float | None = None) -> tuple[float, float] | None:
        """(offset ms, uncertainty ms) from the least-slack sample of the window, or None."""
        if not self.samples:
            return None
        now_s = self.samples[-1].at_s if now_s is None else now_s
        recent = [x for x in self.samples if now_s - x.at_s <= self.window_s] or [self.samples[-1]]
        best = min(recent, key=lambda x: x.slack_ms)
        return best.offset_ms, max(0.001, best.slack_ms)

    def __len__(self) -> int:
        return len(self.samples)
