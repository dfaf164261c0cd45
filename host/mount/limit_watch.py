"""The limits at run time: the meridian window armed on the board, tracking stopped before the
horizon or the overhead limit, and the report (docs/limits.md; the limits themselves: limits.py).

The meridian limits are bounds of the RA axis angle, sent to the board as run-time software
limits (CMD_AXIS_LIMITS) so they hold with the host silent; they are armed again whenever the
machine coordinate of the meridian moves (a re-zeroing Sync, a restart). The horizon and the
overhead limit are the host's: while tracking, the pointing is checked now and ``lead_s`` ahead,
and tracking is stopped (CMD_ABORT), latched and reported before it crosses one.
"""

from __future__ import annotations

import datetime as dt
import logging
import math

from axis import codes as C

from host.mount import errors as E
from host.mount import intent as I
from host.mount.sky import x_of
from host.units import MAS_PER_RAD

log = logging.getLogger("skyaxis.mount")
NOT_ARMED = -1


class LimitWatch:
    def __init__(self, m):
        self.m = m
        self.latched: str | None = None         # why tracking was stopped at a limit
        self.window_zero: int | None = None     # RA zero the board's meridian window was computed for

    def forget(self) -> None:
        """The board lost its run-time limits (a restart): arm them again."""
        self.window_zero = None

    @property
    def armed(self) -> bool:
        return self.window_zero not in (None, NOT_ARMED)

    def arm(self, s) -> None:
        """Send the meridian limits to the board as RA run-time limits; again after a Sync or
        restart (the machine coordinate of the meridian moves with the zero)."""
        m = self.m
        w = m.axes.ra_axis_window(m)
        if w is None or s is None or not s.ra.calibrated or self.window_zero == s.ra.zero_mas:
            return
        lo_rad, hi_rad = w
        cfg = m.cfg[0]
        lo = cfg.x_min_profile if lo_rad is None else max(cfg.x_min_profile, x_of(s.ra, lo_rad * MAS_PER_RAD))
        hi = cfg.x_max_profile if hi_rad is None else min(cfg.x_max_profile, x_of(s.ra, hi_rad * MAS_PER_RAD))
        try:
            m.command(m.board().set_axis_limits, 0, lo, hi)
        except E.MountError as e:
            if self.window_zero != NOT_ARMED:
                log.warning("meridian limits not armed (%s): the RA axis stands outside them; slew inside", e)
            self.window_zero = NOT_ARMED
            return
        cfg.x_min, cfg.x_max = lo, hi
        self.window_zero = s.ra.zero_mas
        log.info("meridian limits armed: RA axis %d..%d pulses", lo, hi)

    def watch(self, s) -> None:
        """While tracking, stop before the pointing crosses the horizon or the overhead limit:
        checked now and lead_s ahead (the pointing's own motion), latched and reported."""
        m = self.m
        if s.ra.mode != C.MODE_TRACKING and s.dec.mode != C.MODE_TRACKING:
            return
        why = self.ahead(m.pointing(s))
        if why is not None:
            m.command(m.board().abort)
            m.motion.end(I.ABORTED, f"limit: {why}")
            m.motion.tracking_owner = None
            self.latched = f"tracking stopped: {why}"
            log.error("limit: %s", self.latched)

    def ahead(self, pt) -> str | None:
        """The limit the pointing violates now, or would within lead_s of tracking."""
        m = self.m
        lim = m.limits
        why = lim.violation(math.degrees(pt.az), math.degrees(pt.alt))
        if why is None:
            later = pt.when + dt.timedelta(seconds=lim.lead_s)
            az, zd, _, _ = m.astro.apparent_to_observed(pt.ra_app, pt.dec_app, later)
            why = lim.violation(math.degrees(az), 90 - math.degrees(zd))
            if why is not None:
                why = f"within {lim.lead_s:g} s of tracking " + why
        return why

    def report_now(self) -> dict:
        return self.report(self.m.fresh())

    def report(self, s) -> dict:
        m = self.m
        pt = m.pointing(s)
        board = {n: st.reason_name for n, st in (("ra", s.ra), ("dec", s.dec))
                 if st.reason in (C.REASON_SOFT_MAX, C.REASON_SOFT_MIN, C.REASON_SWITCH_POS, C.REASON_SWITCH_NEG)}
        meridian = None
        if s.ra.reason == C.REASON_SOFT_MAX and self.armed:
            meridian = "the RA axis stopped at the meridian limit: slew to the target again (it flips)"
        return dict(m.limits.report(), latched=self.latched, board_limits=board, meridian=meridian,
                    meridian_armed=self.armed,
                    pointing_violates=m.limits.violation(math.degrees(pt.az), math.degrees(pt.alt)))
