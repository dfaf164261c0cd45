"""A board restart, seen by more than one number, and what the bridge restores without moving anything.

A restart is recognised by any of (docs/link.md, "Restarts are always seen"):

  boot id         IN_BOOT_ID changed (a power-up counter in the board's flash mixed with noise)
  uptime          IN_UPTIME_TICKS went back, or is shorter than the time since the last good read
                  (the board was not up the whole time: it booted since)
  time lost       the board's clock was set and is not any more
  calibration     an axis was calibrated and is not, with no calibration of ours running
  lost

One number can repeat (a simulator seeded alike in every process, a ring oscillator that locks,
a counter file lost with a reflashed filesystem); the uptime and the lost state cannot be faked
by a board that kept running. Nothing here moves the mount: after a restart the live motion intent
is interrupted (reported once to its client), tracking is no longer the client's, and the recovery
restores what the board lost - its clock, the park position, the meridian limits, PEC and backlash -
without a motion command. Calibration moves the axes, so it runs only when a client asks for it
(FindHome, Unpark, the console) or the configuration opts in (``auto_calibrate``): no unexpected
start-up when the power returns (IEC 60204-1 section 7.5).
"""

from __future__ import annotations

import logging

from axis import codes as C

from host.link.client import Status

log = logging.getLogger("skyaxis.mount")

UPTIME_WRAP = 1 << 30
SLACK_S = 0.5                      # the uptime may trail the elapsed time by this (overruns, dating)


def restart_signs(prev: Status, s: Status, calibrating: bool, tick_s: float, speed: float = 1.0) -> list[str]:
    """Why s is the status of a board that restarted since prev ([] if it did not).

    calibrating: a calibration of ours may be running (an axis then reads uncalibrated); tick_s:
    the board's control period (its profile's tick_ms); speed: board seconds per host second."""
    why = []
    if s.boot_id != prev.boot_id:
        why.append(f"boot id {prev.boot_id:08x} -> {s.boot_id:08x}")
    back = (prev.uptime_ticks - s.uptime_ticks) % UPTIME_WRAP
    if 0 < back < UPTIME_WRAP // 2:
        why.append(f"uptime went back {prev.uptime_ticks * tick_s:.2f} s -> {s.uptime_ticks * tick_s:.2f} s")
    else:
        # the least board time between the two reads: from prev's arrival to s's request leaving
        least_s = (s.tx_s - prev.rx_s) * speed
        up_s = s.uptime_ticks * tick_s
        if (
            least_s > 2 * SLACK_S
            and up_s < least_s - SLACK_S
            and s.uptime_ticks < prev.uptime_ticks + least_s / tick_s / 2
        ):
            why.append(f"uptime {up_s:.2f} s is shorter than the {least_s:.2f} s since the last read")
    if prev.time_set and not s.time_set:
        why.append("the board's clock was set and is not")
    for name, a, b in (("RA", prev.ra, s.ra), ("Dec", prev.dec, s.dec)):
        # a drive that was off (an emergency stop, a drive fault) loses its calibration by design:
        # the axis may have been turned by hand meanwhile (firmware Axis.drives_lost)
        if a.calibrated and not b.calibrated and not calibrating and b.mode != C.MODE_CALIBRATING \
                and a.drive_on and b.drive_on:
            why.append(f"the {name} axis lost its calibration")
    return why


class Recovery:
    """After a restart: what the board lost, restored one step per poll without moving it (so the
    faces' requests go on meanwhile), and what it still needs reported in the published state."""

    def __init__(self, m, auto_calibrate: bool):
        self.m = m
        self.auto_calibrate = auto_calibrate
        self.step: str | None = None           # "time", "calibrating", "restore" or None
        self.restarts = 0
        self.last_signs: list[str] = []

    def restarted(self, prev: Status, s: Status, signs: list[str]) -> None:
        """The board restarted between prev and s: end what ran, forget what the board forgot."""
        m = self.m
        self.restarts += 1
        m.poller.health.restarts += 1
        self.last_signs = signs
        was = m.motion.live_intent()
        kind = was.kind if was is not None else "motion"
        m.motion.interrupt(f"the {kind} was interrupted: the board restarted (power cut or watchdog reset) "
                           "during it; it is not resumed - " + ("slew again" if kind in ("goto", "altaz-goto")
                                                                else "ask again"))
        if was is None:
            m.motion.interrupted = None          # nothing was running: nothing to report
        m.on_board_lost()
        m.hand_controls.remember(prev)           # the pad's rate before it: restored below
        self.step = "time"
        log.warning("the board restarted (%s): its time, calibration, park position, limits, PEC and "
                    "Sync are gone; restoring them without moving the mount%s. The next Sync re-zeroes.",
                    "; ".join(signs), "" if self.auto_calibrate else
                    " (calibration waits for a client: FindHome or Unpark)")

    def watchdog_stopped(self, s: Status) -> None:
        """The board's comms watchdog stopped a slew (the host was silent past watchdog_ms): the
        intent ends, interrupted (reported once), and is not resumed."""
        m = self.m
        m.poller.health.watchdog_stops += 1
        why = ("the slew was stopped by the board's watchdog: the host was silent past its limit (host "
               "silent during slew); it is not resumed - slew again")
        it = m.motion.live_intent()
        if it is not None:
            m.motion.end("interrupted", why)
        elif any(st.reason == C.REASON_COMM_TIMEOUT for st in (s.ra, s.dec)):
            m.motion.interrupted, m.motion.interrupted_owner = why, None
        log.error("board watchdog: %s", m.motion.interrupted or "a slew was stopped (host silent)")

    def needs(self, s: Status | None) -> str | None:
        """What the mount needs before it can move, in words for the faces, or None."""
        if s is None:
            return None
        if s.estop:
            return ("the EMERGENCY STOP is latched" + (" and its loop is open: close it, then clear it"
                                                       if s.estop_open else ": clear it (action skyaxis:clear)")
                    + "; the axes must then be calibrated again (FindHome)")
        if not (s.ra.calibrated and s.dec.calibrated) and C.MODE_CALIBRATING not in (s.ra.mode, s.dec.mode):
            return ("the board is not calibrated (it lost power or restarted): FindHome or Unpark runs "
                    "the power-on calibration (the axes move)")
        return None

    def poll(self, s: Status) -> None:
        """One recovery step (the poller calls it with each status while a step is pending)."""
        m = self.m
        if self.step == "time":
            m.board_clock.sync()
            if self.auto_calibrate and not (s.ra.calibrated and s.dec.calibrated):
                log.info("recovery: calibrating (auto_calibrate is on)")
                m.park_home.calibrate(owner="auto-calibrate")
                self.step = "calibrating"
            else:
                self.step = "restore"
        elif self.step == "calibrating":
            if not m.motion.live(kind="home"):
                self.step = "restore"
        if self.step == "restore":
            self.restore(s)
            m.hand_controls.apply()
            self.step = None
            log.info("recovered from the board restart%s", "" if s.ra.calibrated and s.dec.calibrated
                     else " (not calibrated: waiting for FindHome or Unpark)")

    def restore(self, s: Status) -> None:
        """What a calibrated board needs from the bridge: park position, PEC and backlash, meridian
        limits (none of them moves the mount)."""
        m = self.m
        if s.ra.calibrated and s.dec.calibrated:
            m.park_home.send_park()
            m.pec.apply()
        m.limits_watch.arm(s)
