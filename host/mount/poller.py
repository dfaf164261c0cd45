"""The status poller: one poll a period that never dies, the link's health, and what a poll finds.

``poll_once`` reads the status and does what it calls for: the recovery after a board restart
(one step a poll: clock, calibration, park, PEC, so the faces' requests go on meanwhile), the
meridian window and the limits, the corrected or ephemeris rates, the clock check. Every failure -
the link's, a bug's - is caught, counted, logged once per change of state and reported as the
link's health (``link_health``: ok / degraded / down with the counts); the next poll tries again.
A new boot id is a restarted board (its RAM lost: time, calibration, park, PEC, limits, Sync);
a watchdog stop a silent host's slew. Neither is resumed: the client that asked is told once.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass
from typing import Optional

from axis import codes as C
from host.link import LinkError
from host.link.client import Status
from host.mount import errors as E

log = logging.getLogger("skyaxis.mount")


@dataclass
class LinkHealth:
    """What the poller knows of the link: "ok", "degraded" (a read failed, answers since) or
    "down" (no answer in the last poll), with the counts and the last error."""
    state: str = "ok"
    since_utc: Optional[str] = None
    polls: int = 0
    poll_errors: int = 0
    consecutive_errors: int = 0
    last_error: str = ""
    longest_gap_s: float = 0.0     # longest time between two good status reads
    restarts: int = 0
    watchdog_stops: int = 0


def poll_once(m) -> None:
    """One poll: the status, then what it calls for (restart recovery, limits, rates, the clock).
    Never raises: every failure - the link's, a bug's - is counted, logged once per change of
    state and reported as the link's health; the next poll tries again."""
    now = m.clock.monotonic()
    if m._last_rates is None:
        m._last_rates = m._last_time_check = now
    try:
        s = m.refresh()
        if m.recovering is not None:
            recover_step(m)
        else:
            with m.lock:
                m._arm_meridian_window(s)
                m._watch_limits(s)
        if (m.track_correction != "off" or m.ephemeris is not None) and \
                now - m._last_rates > m.track_update_s / m.speed:
            m._last_rates = now
            with m.lock:
                if m.ephemeris is not None:
                    m._ephemeris_rates()
                if m._corrected_rates_apply(s) or m.ephemeris is not None:
                    m._apply_rates()
        if m.time_check_s and now - m._last_time_check > m.time_check_s:
            m._last_time_check = now
            with m.lock:
                m.sync_time()
    except Exception as e:              # the poller must outlive anything (issue 23)
        poll_failed(m, e)


def poll_failed(m, e: Exception) -> None:
    if m._stop.is_set():
        return                          # disconnecting: a read cut short is not a fault
    h = m.health
    h.poll_errors += 1
    h.consecutive_errors += 1
    h.last_error = f"{type(e).__name__}: {e}"
    state = "down" if m.clock.monotonic() - m.status_time > m.down_after_s else "degraded"
    if state != h.state:
        h.state, h.since_utc = state, m.clock.utc().isoformat()
        log.warning("board link %s: %s", state, h.last_error)
    if not isinstance(e, (LinkError, E.MountError)):
        log.exception("status poll failed (a bug, reported and survived)")

def poll_ok(m) -> None:
    h = m.health
    h.polls += 1
    h.consecutive_errors = 0
    if h.state != "ok":
        h.state, h.since_utc = "ok", m.clock.utc().isoformat()
        log.info("board link ok again")

def link_health(m) -> dict:
    """The link as the poller sees it, for clients (Alpaca skyaxis:link, the console, EPICS)."""
    h = m.health
    st = m.link.stats
    age = m.clock.monotonic() - m.status_time
    return dict(asdict(h), status_age_s=round(age, 3) if m.status is not None else None,
                stale_statuses=m.link.stale_statuses, commands=m.link.commands_sent,
                requests=st.requests, sent=st.sent, retries=st.retries, timeouts=st.timeouts,
                frames_discarded=st.frames_discarded, bytes_dropped=st.bytes_dropped + st.stale_dropped,
                reconnects=st.reconnects, board_duplicates=m.status.dup_cmds if m.status else None,
                board_restarts=m.board_restarts, interrupted=m.interrupted)


def board_restarted(m, prev: Status, s: Status) -> None:
    """A new boot id: the board lost its RAM (time, calibration, park, PEC, limits, Sync zero).
    Re-establish what the bridge knows, report it, and never replay an interrupted goto."""
    m.board_restarts += 1
    m.health.restarts += 1
    was_slewing = m.goto_pending is not None or any(
        st.mode in (C.MODE_SLEWING, C.MODE_STOPPING) for st in (prev.ra, prev.dec))
    m.goto_pending = None
    m.moving = [0.0, 0.0]
    m.at_home = False
    m.homing = False
    m._window_zero = None            # the meridian window must be armed again
    m.timefilter.clear()
    m._req_delays.clear()
    if was_slewing:
        m.interrupted = ("the slew was interrupted: the board restarted (power cut or watchdog reset) "
                            "during it; it is not resumed - slew again")
        m.interrupted_owner = m.slew_owner
    m.recovering = "time"
    log.warning("the board restarted (boot id %08x -> %08x): its time, calibration, park position, "
                "limits, PEC and Sync are gone; recovering (time, %s, park, limits, PEC, backlash). "
                "The next Sync re-zeroes.", prev.boot_id, s.boot_id,
                "calibration" if m.auto_calibrate else "no auto-calibration")

def watchdog_stopped(m, s: Status) -> None:
    """The board's comms watchdog stopped a slew (the host was silent past watchdog_ms)."""
    m.health.watchdog_stops += 1
    if m.goto_pending is not None or any(st.reason == C.REASON_COMM_TIMEOUT for st in (s.ra, s.dec)):
        m.interrupted = ("the slew was stopped by the board's watchdog: the host was silent past "
                            "its limit (host silent during slew); it is not resumed - slew again")
        m.interrupted_owner = m.slew_owner
    m.goto_pending = None
    m.moving = [0.0, 0.0]
    log.error("board watchdog: %s", m.interrupted or "a slew was stopped (host silent)")


def recover_step(m) -> None:
    """After a board restart: set its clock, calibrate it (if allowed), send the park position.
    One step per status poll, so Alpaca and LX200 requests go on meanwhile."""
    with m.lock:
        s = m.status
        if m.recovering == "time":
            m._sync_time()
            if m.auto_calibrate and not (s.ra.calibrated and s.dec.calibrated):
                m._cmd(m._need().calibrate)
                m.recovering = "calibrating"
            else:
                m.recovering = "park"
        elif m.recovering == "calibrating":
            if s.ra.mode == C.MODE_FAULT or s.dec.mode == C.MODE_FAULT:
                log.error("recovery: calibration failed (RA %s, Dec %s)", s.ra.reason_name, s.dec.reason_name)
                m.recovering = None
            elif s.ra.calibrated and s.dec.calibrated:
                m.recovering = "park"
        if m.recovering == "park":
            if m.state.park_ha_axis_mas is not None and s.ra.calibrated:
                m._send_park()
            if s.ra.calibrated and s.dec.calibrated:
                m.pec.apply()          # PEC terms and backlash settings
            m._arm_meridian_window(s)
            m.recovering = None
            log.info("recovered from the board restart")
