"""The status poller: one read a period that never dies, the link's health, and what a read calls for.

``poll_once`` reads the status (the read publishes the mount's state, host/mount/state.py) and
does what it calls for: a recovery step after a board restart, the steps of the running motion
intent (landing, a park's or calibration's end), the meridian window and the limits, the
tracking rates, the clock check. Every failure - the link's, a bug's - is caught, counted, logged
once per change of state and reported as the link's health (ok / degraded / down); the next poll
tries again. Polls keep their period (a poll is due ``period_s`` after the last one began, not
after it ended) and are brought forward when a guide pulse ends, so the board's word on it is
published within a few milliseconds.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import asdict, dataclass

from host.link import LinkError
from host.mount import errors as E

log = logging.getLogger("skyaxis.mount")


@dataclass
class LinkHealth:
    """What the poller knows of the link: "ok", "degraded" (a read failed, answers since) or
    "down" (no answer for down_after_s), with the counts and the last error."""
    state: str = "ok"
    since_utc: str | None = None
    polls: int = 0
    poll_errors: int = 0
    consecutive_errors: int = 0
    last_error: str = ""
    longest_gap_s: float = 0.0     # longest time between two good status reads
    restarts: int = 0
    watchdog_stops: int = 0


class Poller:
    def __init__(self, m, period_s: float = 0.1, down_after_s: float = 2.0):
        self.m = m
        self.period_s = period_s
        self.down_after_s = down_after_s           # no good read for this long: the link is down
        self.health = LinkHealth()
        self.thread: threading.Thread | None = None
        self.stopping = threading.Event()
        self.woken = threading.Event()
        self.wake_s: float | None = None        # a poll brought forward to this instant
        self.last_poll_s: float | None = None

    # ---- the thread ----

    def start(self) -> None:
        self.stopping.clear()
        self.thread = threading.Thread(target=self._run, name="status-poller", daemon=True)
        self.thread.start()

    def stop(self) -> None:
        self.stopping.set()
        self.woken.set()
        if self.thread is not None:
            self.thread.join(timeout=5)
            self.thread = None

    def _run(self) -> None:
        clock = self.m.clock
        nxt = clock.monotonic()
        while not self.stopping.is_set():
            self.woken.clear()                    # before looking: a wake-up from now on is seen
            now = clock.monotonic()
            due = nxt if self.wake_s is None else min(nxt, self.wake_s)
            if now < due:
                self.woken.wait(due - now)        # a threaded poller runs on a wall-paced clock
                continue
            if self.wake_s is not None and self.wake_s <= now:
                self.wake_s = None
            self.poll_once()
            nxt = max(nxt + self.period_s, clock.monotonic() - self.period_s)

    def wake_at(self, t_s: float) -> None:
        """Poll at this instant of the clock (a guide pulse ends then) besides the period's polls."""
        self.wake_s = t_s if self.wake_s is None else min(self.wake_s, t_s)
        self.woken.set()

    # ---- one poll ----

    def poll_once(self) -> None:
        """One poll. Never raises: every failure is counted, logged once per change of state and
        reported as the link's health; the next poll tries again."""
        m = self.m
        self.last_poll_s = m.clock.monotonic()
        try:
            with m.lock:
                s = m.refresh()
                sent, step = m.link.commands_sent, m.recovery.step
                if m.recovery.step is not None:
                    m.recovery.poll(s)
                else:
                    m.limits_watch.arm(s)
                    m.limits_watch.watch(s)
                m.rates.poll(s)
                m.board_clock.check()
                if m.link.commands_sent != sent:
                    m.refresh()             # publish what the board is after the poll's own commands
                elif m.recovery.step != step:
                    m.publish()
        except Exception as e:              # the poller must outlive anything
            self.failed(e)

    def failed(self, e: Exception) -> None:
        if self.stopping.is_set():
            return                          # disconnecting: a read cut short is not a fault
        m = self.m
        h = self.health
        h.poll_errors += 1
        h.consecutive_errors += 1
        h.last_error = f"{type(e).__name__}: {e}"
        state = "down" if m.clock.monotonic() - m.status_time > self.down_after_s else "degraded"
        if state != h.state:
            h.state, h.since_utc = state, m.clock.utc().isoformat()
            log.warning("board link %s: %s", state, h.last_error)
        if not isinstance(e, (LinkError, E.MountError)):
            log.exception("status poll failed (a bug, reported and survived)")
        m.publish()

    def ok(self, gap_s: float) -> None:
        h = self.health
        h.polls += 1
        h.consecutive_errors = 0
        h.longest_gap_s = max(h.longest_gap_s, gap_s)
        if h.state != "ok":
            h.state, h.since_utc = "ok", self.m.clock.utc().isoformat()
            log.info("board link ok again")

    def report(self) -> dict:
        """The link as the poller sees it, for clients (Alpaca skyaxis:link, the console, EPICS)."""
        m = self.m
        st = m.link.stats
        age = m.clock.monotonic() - m.status_time
        s = m.status
        return dict(asdict(self.health), status_age_s=round(age, 3) if s is not None else None,
                    stale_statuses=m.link.stale_statuses, commands=m.link.commands_sent,
                    requests=st.requests, sent=st.sent, retries=st.retries, timeouts=st.timeouts,
                    frames_discarded=st.frames_discarded, bytes_dropped=st.bytes_dropped + st.stale_dropped,
                    reconnects=st.reconnects, board_duplicates=s.dup_cmds if s else None,
                    board_restarts=m.recovery.restarts, interrupted=m.motion.interrupted,
                    poll_period_s=self.period_s)
