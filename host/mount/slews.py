"""Gotos, their landing, MoveAxis and abort: the client's motion intents and their steps.

A sky goto (SlewToCoordinates, LX200 :MS#, a pier flip) converts the topocentric apparent place to
the observed (refracted) HA/Dec with ERFA for the instant the command will run, picks the pier
side, adds the pointing model (docs/pointing.md) and sends the axes' target (host/mount/axes.py:
on an equatorial mount in the board's own sidereal time). The board lands on the place computed
for the moment the slew began and tracks at the sidereal rate; the refraction of a moving target
changes meanwhile (up to a few arcsec over a long slew), so the last approach is repeated from a
fresh ERFA computation until within ``landing_arcsec`` - each repetition a step of the goto's
intent, sent only while it is live (host/mount/intent.py).
"""

from __future__ import annotations

import datetime as dt
import logging
import math
from fractions import Fraction

import regmap as R
from axis import codes as C

from host.link.client import Status
from host.mount import errors as E
from host.mount import intent as I
from host.mount.rates import pulses_per_deg
from host.mount.sky import PIER_UNKNOWN, axis_rad
from host.pointing.geometry import wrap_pi
from host.units import AS_PER_RAD

log = logging.getLogger("skyaxis.mount")
ENDED_SHORT = (C.MODE_LIMIT, C.MODE_FAULT)
MOVING_MODES = (C.MODE_SLEWING, C.MODE_STOPPING)


class Slews:
    def __init__(self, m):
        self.m = m
        self.landing_arcsec = 0.3          # a slew has landed when within this of the target
        self.max_touchups = 3
        self.settle_s = 0                  # ASCOM SlewSettleTime
        self.target: tuple[float | None, float | None] = (None, None)   # hours, degrees

    # ---- checks ----

    def check_observed(self, s: Status, ha: float, dec: float, alt_deg: float, side=None) -> int:
        """Refuse what the limits refuse for an observed place; return the pier side to use."""
        m = self.m
        az, _ = m.astro.observed_hd_to_altaz(ha, dec)
        m.limits.check_altaz(math.degrees(az), alt_deg)
        if side is not None:
            if not m.sky.within(s, *m.sky.demand_axes(ha, dec, side)):
                raise E.InvalidValue("the requested pier side is outside the mount's limits for this target")
        else:
            side = m.sky.destination_side(s, ha, dec)
        if side == PIER_UNKNOWN:
            raise E.InvalidValue(m.axes.no_side_message)
        return side

    def check_apparent_target(self, ra_h: float, dec_deg: float) -> int:
        """Raise what SlewToCoordinates would refuse for this target, without moving; return the pier side."""
        m = self.m
        s = m.fresh()
        m.check_not_parked(s)
        m.check_calibrated(s)
        az, zd, ha, dec = m.astro.apparent_to_observed(math.radians(ra_h * 15), math.radians(dec_deg),
                                                      m.clock.utc())
        return self.check_observed(s, ha, dec, 90 - math.degrees(zd))

    # ---- gotos ----

    def slew_to_apparent(self, ra_h: float, dec_deg: float, side: int | None = None,
                         owner: str | None = None) -> None:
        """SlewToCoordinatesAsync: topocentric apparent RA (hours) and Dec (degrees).

        side: force a pier side (writing SideOfPier); default: DestinationSideOfPier."""
        m = self.m
        b = m.board()
        s = m.fresh()
        m.check_not_parked(s)
        m.check_calibrated(s)
        at_limit = s.ra.mode == C.MODE_LIMIT or s.dec.mode == C.MODE_LIMIT
        if not s.ra.tracking and not at_limit:      # at a limit tracking cannot run: a goto is the way out
            raise E.InvalidOperation("SlewToCoordinates needs Tracking = true (use SlewToAltAz with tracking off)")
        when = m.clock.utc() + dt.timedelta(seconds=m.board_clock.command_delay_s)
        ra, de = math.radians(ra_h * 15), math.radians(dec_deg)
        az, zd, ha, dec = m.astro.apparent_to_observed(ra, de, when)
        m.axes.before_sky_slew(m, s, ra, de, ha, dec, 90 - math.degrees(zd), side, when)
        side = self.check_observed(s, ha, dec, 90 - math.degrees(zd), side)
        it = m.motion.begin(I.GOTO, owner, s.boot_id, (ra_h, dec_deg, side))
        self._send(it, b, s, *m.sky.demand_axes(ha, dec, side), True, when)
        self.target = (ra_h, dec_deg)
        if m.motion.tracking_owner is None:
            m.motion.tracking_owner = owner or "a client"    # a tracking goto is a request to track

    def slew_to_altaz(self, az_deg: float, alt_deg: float, owner: str | None = None) -> None:
        m = self.m
        b = m.board()
        s = m.fresh()
        m.check_not_parked(s)
        m.check_calibrated(s)
        if s.ra.tracking:
            raise E.InvalidOperation("SlewToAltAz needs Tracking = false")
        ha, dec = m.astro.altaz_to_observed_hd(math.radians(az_deg), math.radians(alt_deg))
        side = self.check_observed(s, ha, dec, alt_deg)
        it = m.motion.begin(I.ALTAZ_GOTO, owner, s.boot_id, (az_deg, alt_deg, side))
        self._send(it, b, s, *m.sky.demand_axes(ha, dec, side), False, None)

    def _send(self, it, b, s: Status, ha_axis: float, dec_axis: float, track: bool, when) -> None:
        m = self.m
        try:
            m.axes.goto_at(m, b, s, ha_axis, dec_axis, track, when)
        except E.MountError as e:
            m.motion.failed(it, str(e))
            raise
        m.motion.started(it)
        m.limits_watch.latched = None            # a legal target: moving away from the limit
        m.park_home.at_home = False
        m.refresh()

    def on_status(self, s: Status) -> None:
        """A goto's steps from each status: land (touch up until within landing_arcsec), or end it
        where the board ended it short (a limit, a fault, an abort)."""
        m = self.m
        it = m.motion.live_intent()
        if it is None or it.kind not in (I.GOTO, I.ALTAZ_GOTO) or it.phase != I.RUNNING:
            return
        if s.ra.mode in ENDED_SHORT or s.dec.mode in ENDED_SHORT or (
                s.ra.mode == C.MODE_IDLE and it.kind == I.GOTO):
            log.warning("goto ended before landing: RA %s (%s), Dec %s (%s)", s.ra.mode_name,
                        s.ra.reason_name, s.dec.mode_name, s.dec.reason_name)
            m.motion.end(I.ABORTED, f"the board ended the slew: RA {s.ra.mode_name} ({s.ra.reason_name}), "
                                    f"Dec {s.dec.mode_name} ({s.dec.reason_name})")
            return
        if it.kind == I.ALTAZ_GOTO:
            if s.ra.mode == C.MODE_IDLE and s.dec.mode == C.MODE_IDLE:
                m.motion.end(I.LANDED)
            return
        if s.ra.mode == C.MODE_TRACKING and s.dec.mode == C.MODE_TRACKING:
            self._land(it, s)

    def _land(self, it, s: Status) -> None:
        m = self.m
        ra_h, dec_deg, side = it.target
        ra, de = math.radians(ra_h * 15), math.radians(dec_deg)
        # judged against the target at the instant the status describes (its board tick), not at
        # when a new command would arrive: the hour angle moves 15"/s
        _, _, ha, dec = m.astro.apparent_to_observed(ra, de, m.status_utc)
        ha_then, dec_then = m.sky.demand_axes(ha, dec, side)
        err = math.hypot(wrap_pi(ha_then - axis_rad(s.ra)) * math.cos(dec),
                         wrap_pi(dec_then - axis_rad(s.dec))) * AS_PER_RAD
        if err <= self.landing_arcsec or it.touchups >= self.max_touchups:
            m.motion.end(I.LANDED, f"{err:.2f} arcsec from the target after {it.touchups} touch-ups")
            if m.rates.corrected_apply(s):
                m.rates.apply(s)              # from the landing on, follow the refracted path
            return
        it.touchups += 1
        when = m.clock.utc() + dt.timedelta(seconds=m.board_clock.command_delay_s)
        _, _, ha, dec = m.astro.apparent_to_observed(ra, de, when)
        m.axes.goto_at(m, m.board(), s, *m.sky.demand_axes(ha, dec, side), True, when)

    # ---- MoveAxis and abort ----

    def move_axis(self, axis: int, rate_deg_s: float, owner: str | None = None) -> None:
        m = self.m
        if axis not in (0, 1):
            raise E.InvalidValue(f"MoveAxis axis {axis} invalid: 0 primary (RA), 1 secondary (Dec)")
        vmax = m.max_rate_deg_s()
        if abs(rate_deg_s) > vmax:
            raise E.InvalidValue(f"MoveAxis rate {rate_deg_s} deg/s out of range -{vmax}..{vmax} deg/s")
        b = m.board()
        s = m.fresh()
        m.check_not_parked(s)
        m.check_calibrated(s)
        st = s.ra if axis == 0 else s.dec
        it = m.motion.live_intent()
        if it is None or it.kind != I.MOVE:
            if rate_deg_s == 0 and not any(m.motion.moving_rates()):
                if st.mode not in MOVING_MODES:
                    return                 # nothing moves: a stop of nothing sends nothing
            it = m.motion.begin(I.MOVE, owner, s.boot_id)
        base = m.axes.move_base_hz(m, s, axis) if st.tracking else Fraction(0)   # adds to tracking
        hz = Fraction(base + Fraction(rate_deg_s) * pulses_per_deg(st)).limit_denominator(65536)
        whole = hz.numerator // hz.denominator
        try:
            m.command(b.command, R.CMD_MOVE_AXIS, axis, whole, hz.numerator - whole * hz.denominator,
                      hz.denominator - 1)
        except E.MountError as e:
            m.motion.failed(it, str(e))
            raise
        m.motion.started(it)
        it.rates_deg_s[axis] = rate_deg_s
        if rate_deg_s == 0 and not st.tracking:
            xr, xd = (st.x, s.dec.x) if axis == 0 else (s.ra.x, st.x)
            m.command(b.goto_axes, xr, xd, False)      # hold where it stops
        if not any(it.rates_deg_s):
            m.motion.end(I.LANDED, "MoveAxis stopped")
        m.park_home.at_home = False
        m.refresh()

    def abort(self) -> None:
        m = self.m
        b = m.board()
        s = m.fresh()
        m.check_not_parked(s)
        m.motion.end(I.ABORTED, "AbortSlew")
        m.command(b.stop_slew)
        m.refresh()

    def set_settle(self, seconds: int) -> None:
        self.settle_s = seconds

    def wait(self, owner: str | None, timeout_s: float = 400) -> None:
        """A synchronous slew's wait (on the mount's clock): until nothing moves, then the settle
        time; the motion's interruption, if reported to this client, is raised."""
        m = self.m
        clock = m.clock
        t_end = clock.monotonic() + timeout_s
        clock.sleep(0.05)
        while clock.monotonic() < t_end:
            with m.exclusive():
                m.refresh()
            why = m.take_interrupted(owner)
            if why is not None:
                raise E.DriverError(why)
            st = m.state()
            if not st.slewing:
                clock.sleep(st.settle_s)
                return
            clock.sleep(0.05)
        raise E.DriverError("slew did not finish")

    def report(self) -> dict:
        return {"landing_arcsec": self.landing_arcsec, "settle_s": self.settle_s,
                "target": None if self.target[0] is None else {"ra_h": self.target[0], "dec_deg": self.target[1]}}
