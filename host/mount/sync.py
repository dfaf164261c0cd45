"""Sync (seed 000 P0-3): the mount now points at this apparent place - a re-zeroing of the board's eq (12)
constants or a pointing-model point (host/mount/pointing_state.py, docs/pointing.md).

Refused while anything moves (a slew, its stop, a MoveAxis, the lock-on to tracking, a
calibration, any live motion intent), a guide pulse runs, or the mount is parked: the board's zero
would be set from a position that is not where the mount rests.
"""

from __future__ import annotations

import math
from dataclasses import asdict

from axis import codes as C

from host.link.client import Status
from host.mount import errors as E
from host.mount.sky import axis_rad, board_mas, separation_deg
from host.pointing.model import Point

MOVING = (C.MODE_SLEWING, C.MODE_STOPPING, C.MODE_CALIBRATING)


class Syncs:
    def __init__(self, m, radius_deg: float):
        if not 0 < radius_deg <= 180:
            raise ValueError(f"sync radius {radius_deg} deg: more than 0, at most 180 deg")
        self.m = m
        self.radius_deg = radius_deg     # a Sync farther from the model's idea is refused
        self.since_connect = 0

    def refusal(self, s: Status) -> str | None:
        """Why a Sync is refused in this state, or None."""
        m = self.m
        busy = [f"{n} axis {st.mode_name}" for n, st in (("RA", s.ra), ("Dec", s.dec)) if st.mode in MOVING]
        it = m.motion.live_intent()
        if busy or it is not None:
            return ("Sync refused: the mount is slewing ("
                    + (", ".join(busy) or f"a {it.kind} runs") + "); Sync once it has stopped")
        if s.ra.mode == C.MODE_PARKED or s.dec.mode == C.MODE_PARKED:
            return "Sync refused: the mount is parked; Unpark first"
        if s.ra.guiding or s.dec.guiding:
            return "Sync refused: a guide pulse is running; Sync between pulses"
        if not (s.ra.calibrated and s.dec.calibrated):
            return "Sync refused: " + m.recovery.needs(s)
        return None

    def to_apparent(self, ra_h: float, dec_deg: float, rezero: bool = False) -> dict | None:
        """Re-zeroes the board on the first Sync since the bridge connected, in sync mode "zero",
        after a board restart, or when asked (rezero: the action skyaxis:sync.rezero); otherwise adds
        a pointing-model point and refits.  A Sync farther than ``radius_deg`` from where the model
        says the mount points is refused with the distance, unless it re-zeroes as the first Sync or
        by request: one wrong star must not poison the model.  Returns the fit, if any."""
        m = self.m
        b = m.board()
        s = m.refresh()
        why = self.refusal(s)
        if why is not None:
            raise E.InvalidOperation(why)
        ps = m.pstate
        if not (self.since_connect == 0 or rezero):
            pt = m.pointing(s)
            sep = separation_deg(pt.ra_app, pt.dec_app, math.radians(ra_h * 15), math.radians(dec_deg))
            if sep > self.radius_deg:
                raise E.InvalidValue(
                    f"Sync refused: the target is {sep:.2f} deg from where the mount points "
                    f"(RA {math.degrees(pt.ra_app) / 15:.4f} h, Dec {math.degrees(pt.dec_app):+.3f} deg); "
                    f"the plausibility radius is {self.radius_deg:g} deg - a wrong star? To re-zero on "
                    "it deliberately use the action skyaxis:sync.rezero")
        m.slews.target = (ra_h, dec_deg)
        self.since_connect += 1
        when = m.status_utc
        _, _, ha, dec = m.astro.apparent_to_observed(math.radians(ra_h * 15), math.radians(dec_deg), when)
        if ps.wants_rezero() or rezero:
            # the star's place at the instant of this status's counters against the axes' angles
            # then: a shift of the zero constants, right however late it runs (a "the axis points
            # at ... now" would be off by the tracking over the command's delay)
            now_ha, now_dec = axis_rad(s.ra), axis_rad(s.dec)
            ha_axis, dec_axis = m.sky.demand_axes(ha, dec, m.sky.side_of(now_dec))
            m.command(b.shift_zero, board_mas(ha_axis - now_ha), board_mas(dec_axis - now_dec))
            s = m.refresh()
            ps.to_frame((s.ra.zero_mas, s.dec.zero_mas), ours=True)
            first_point = not ps.points and ps.sync_mode == "model"
            ps.needs_rezero = False
            if first_point:
                return asdict(self._add(Point(ha, dec, ha_axis, dec_axis, when.isoformat(), "first Sync")))
            return None
        # a model point: the star's observed place at the instant the axes were read
        return asdict(self._add(Point(ha, dec, axis_rad(s.ra), axis_rad(s.dec), when.isoformat())))

    def _add(self, p: Point):
        """Add a Sync point and refit; a point the refit refuses is not kept (the model stays as it was)."""
        try:
            return self.m.pstate.add(p)
        except ValueError as e:
            raise E.InvalidValue(f"Sync point not added: {e}") from None
