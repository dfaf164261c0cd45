"""Offset moves: the axes moved by a number of pulses, or the pointing by a small sky offset.

Seed 000 runs three procedures on this primitive: P0-5 "with tracking on, move by dX" (the
K_x calibration against plate solves), P0-7's "lower the tube by one minute in RA" with the
Dec axis clamped, and section 5.4's "move the telescope by the measured error".  The board does
the move (CMD_OFFSET_AXES): a tracking axis's target is the tracked sky's object counter plus dx,
so the sky position changes by exactly dx pulses however long the move takes, and an axis
given dx = 0 is not commanded at all (clamped).  The move is a client's motion intent (kind
"offset"), ended when both axes are back at rest or tracking.

Refused, with the reason: on an alt-az mount (the host's tracking stream re-seats the object
counters every segment and would undo an offset), parked, while a slew or MoveAxis runs (its
own landing would overwrite the offset), and where the result would be below the horizon
limits; the board refuses what leaves its axis or meridian limits.
"""

from __future__ import annotations

import datetime as dt
import math

from axis import codes as C

from host.mount import errors as E
from host.mount import intent as I
from host.mount.sky import axis_rad
from host.pointing.geometry import wrap_pi

AS2R = math.pi / 648000
SETTLED = (C.MODE_TRACKING, C.MODE_IDLE)


def _pulses(axis_status, d_rad: float) -> int:
    return int(round(d_rad / (2 * math.pi) * axis_status.ppr))


class Offsets:
    def __init__(self, m):
        self.m = m

    def _check(self, s) -> None:
        m = self.m
        if m.axes.offsets_refusal:
            raise E.InvalidOperation(m.axes.offsets_refusal)
        m.check_not_parked(s)
        m.check_calibrated(s)
        if m.motion.live() or C.MODE_SLEWING in (s.ra.mode, s.dec.mode):
            raise E.InvalidOperation("an offset is taken while the mount stands or tracks, not during a slew "
                                     "or MoveAxis (wait for Slewing = false)")

    def pulses(self, dx_ra: int, dx_dec: int, owner: str | None = None) -> dict:
        """Move the RA and Dec axes by dx pulses each (machine sense); 0 leaves an axis clamped."""
        for name, v in (("dX_ra", dx_ra), ("dX_dec", dx_dec)):
            if not isinstance(v, int) or isinstance(v, bool) or not -(1 << 31) <= v < (1 << 31):
                raise E.InvalidValue(f"{name} {v!r} invalid: whole pulses -2147483648..2147483647")
        m = self.m
        b = m.board()
        s = m.fresh()
        self._check(s)
        # where the pointing would end: the horizon and altitude limits are the host's to keep
        ha_axis = axis_rad(s.ra) + dx_ra * 2 * math.pi / float(s.ra.ppr)
        dec_axis = axis_rad(s.dec) + dx_dec * 2 * math.pi / float(s.dec.ppr)
        ha, dec, _ = m.sky.sky_of_axes(ha_axis, dec_axis)
        az, alt = m.astro.observed_hd_to_altaz(ha, dec)
        m.limits.check_altaz(math.degrees(az), math.degrees(alt))
        if dx_ra or dx_dec:
            it = m.motion.begin(I.OFFSET, owner, s.boot_id, (dx_ra, dx_dec))
            try:
                m.command(b.offset_axes, dx_ra, dx_dec)
            except E.MountError as e:
                m.motion.failed(it, str(e))
                raise
            m.motion.started(it)
            m.park_home.at_home = False
        m.refresh()
        return {"dx_ra_pulses": dx_ra, "dx_dec_pulses": dx_dec}

    def sky(self, d_ra_arcsec: float, d_dec_arcsec: float, owner: str | None = None) -> dict:
        """Move the pointing by a change of right ascension (arcseconds *of RA*: 15" is one second of
        time) and of declination (arcsec), keeping the pier side and tracking: both places are
        reduced to the axes for the same instant (refraction, pointing model), the axis difference
        is sent as pulses."""
        for name, v in (("dRA", d_ra_arcsec), ("dDec", d_dec_arcsec)):
            if not math.isfinite(v) or abs(v) > 36000:
                raise E.InvalidValue(f"{name} {v!r} arcsec invalid: an offset move is at most 10 degrees (36000\")")
        m = self.m
        s = m.fresh()
        self._check(s)
        pt = m.pointing(s)
        when = m.clock.utc() + dt.timedelta(seconds=m.board_clock.command_delay_s)
        here = self._axes_of(pt.ra_app, pt.dec_app, pt.side, when)
        dec_to = pt.dec_app + d_dec_arcsec * AS2R
        if abs(dec_to) > math.pi / 2:
            raise E.InvalidValue(f"dDec {d_dec_arcsec}\" would pass the pole")
        there = self._axes_of(pt.ra_app + d_ra_arcsec * AS2R, dec_to, pt.side, when)
        out = self.pulses(_pulses(s.ra, wrap_pi(there[0] - here[0])),
                          _pulses(s.dec, wrap_pi(there[1] - here[1])), owner)
        out.update(d_ra_arcsec=d_ra_arcsec, d_dec_arcsec=d_dec_arcsec)
        return out

    def _axes_of(self, ra_app: float, dec_app: float, side: int, when) -> tuple[float, float]:
        m = self.m
        _, _, ha, dec = m.astro.apparent_to_observed(ra_app, dec_app, when)
        return m.sky.demand_axes(ha, dec, side)

    def on_status(self, s) -> None:
        """The offset's end: both axes back at rest or tracking (or stopped short by a limit)."""
        m = self.m
        if not m.motion.live(kind=I.OFFSET) or m.motion.current.phase != I.RUNNING:
            return
        if s.ra.mode in SETTLED and s.dec.mode in SETTLED:
            m.motion.end(I.LANDED, "offset done")
        elif C.MODE_LIMIT in (s.ra.mode, s.dec.mode) or C.MODE_FAULT in (s.ra.mode, s.dec.mode):
            m.motion.end(I.ABORTED, f"the offset ended short: RA {s.ra.mode_name}, Dec {s.dec.mode_name}")
