"""Park and home: the park position kept in the bridge's state (axis angles, so it survives a new
calibration, a board restart and a bridge restart) and sent to the board as machine coordinates;
park/unpark; home = the absolute position found by the encoder calibration (seed 000 P0-2).

The calibration moves the axes, so it is a client's motion intent like a goto: FindHome asks for
it, and so does Unpark of a board that lost its calibration (a restart, a power cut) - it then
calibrates, and the park position, PEC and limits follow once it is done (restarts.Recovery).
"""

from __future__ import annotations

import logging
import math

import regmap as R
from axis import codes as C

from host.mount import errors as E
from host.mount import intent as I
from host.mount.sky import axis_rad, x_of
from host.units import MAS_PER_RAD

log = logging.getLogger("skyaxis.mount")
RESTING = (C.MODE_IDLE, C.MODE_UNCALIBRATED, C.MODE_LIMIT)     # where the board takes a calibration


class ParkHome:
    def __init__(self, m):
        self.m = m
        self.at_home = False

    def park(self, owner: str | None = None) -> None:
        """Slew to the park position and stay (the board refuses motion until unparked)."""
        m = self.m
        b = m.board()
        s = m.fresh()
        m.check_calibrated(s, "Park")
        it = m.motion.begin(I.PARK, owner, s.boot_id)
        try:
            m.command(b.park)
        except E.MountError as e:
            m.motion.failed(it, str(e))
            raise
        m.motion.started(it)
        m.motion.tracking_owner = None
        self.at_home = False
        m.refresh()              # AtPark/Slewing answer from the board's new state

    def unpark(self, owner: str | None = None) -> None:
        """Unpark; a board that lost its calibration is calibrated first (the axes move: the
        client asked), and unparked by the calibration's end."""
        m = self.m
        s = m.fresh()
        if not (s.ra.calibrated and s.dec.calibrated):
            if C.MODE_CALIBRATING not in (s.ra.mode, s.dec.mode):
                self.calibrate(owner)
            return
        m.command(m.board().unpark)
        m.refresh()

    def set_park(self) -> None:
        """The present axis angles become the park position: kept in the bridge's state, sent to the board."""
        m = self.m
        s = m.refresh()
        m.check_calibrated(s, "SetPark")
        m.bridge_state.park_ha_axis_mas = int(s.ra.angle_mas())
        m.bridge_state.park_dec_axis_mas = int(s.dec.angle_mas())
        m.bridge_state.save(m.state_path)
        self.send_park()

    def axes_rad(self, s) -> tuple[float, float, bool]:
        """The park position as axis angles (radians) and whether it is the board's own default
        (the middle of each axis's travel, firmware/axis/axis.py) rather than one a client set."""
        st = self.m.bridge_state
        if st.has_park:
            return st.park_ha_axis_mas / MAS_PER_RAD, st.park_dec_axis_mas / MAS_PER_RAD, False
        (c1, c2) = self.m.cfg
        return axis_rad(s.ra, (c1.x_min + c1.x_max) // 2), axis_rad(s.dec, (c2.x_min + c2.x_max) // 2), True

    def position(self, s) -> dict | None:
        """Where the mount parks, as the sky place its axis angles point at on an ideal mount (no
        pointing model: a park is a mechanical position), with its pier side; None uncalibrated."""
        m = self.m
        if m.cfg is None or not (s.ra.calibrated and s.dec.calibrated):
            return None
        a1, a2, default = self.axes_rad(s)
        ha, dec, side = m.axes.sky_of_ideal(m, a1, a2)
        az, alt = m.astro.observed_hd_to_altaz(ha, dec)
        return {"ha_h": ((math.degrees(ha) + 180) % 360 - 180) / 15, "dec_deg": math.degrees(dec), "side": side,
                "az_deg": math.degrees(az) % 360, "alt_deg": math.degrees(alt),
                "ha_axis_deg": math.degrees(a1), "dec_axis_deg": math.degrees(a2), "default": default}

    def set_park_at(self, ha_h: float | None = None, dec_deg: float | None = None,
                    az_deg: float | None = None, alt_deg: float | None = None) -> dict:
        """A park position given as a sky place (HA/Dec, or Az/Alt on either kind of mount), kept on
        the pier side the park position has now; refused while the mount moves or is parked (it
        would no longer stand at its park position) and outside the board's limits."""
        m = self.m
        s = m.fresh()
        m.check_calibrated(s, "the park position")
        if s.ra.mode == C.MODE_PARKED or s.dec.mode == C.MODE_PARKED:
            raise E.InvalidOperation("parked: unpark before changing the park position")
        if m.state().slewing:
            raise E.InvalidOperation("the mount is moving: change the park position once it stands")
        if az_deg is not None and alt_deg is not None:
            if not (0 <= az_deg < 360 and -90 <= alt_deg <= 90):
                raise E.InvalidValue(f"park Az {az_deg} deg must be 0..360 and Alt {alt_deg} deg -90..90")
            ha, dec = m.astro.altaz_to_observed_hd(math.radians(az_deg), math.radians(alt_deg))
        elif ha_h is not None and dec_deg is not None:
            if not (-12 <= ha_h <= 12 and -90 <= dec_deg <= 90):
                raise E.InvalidValue(f"park HA {ha_h} h must be -12..12 and Dec {dec_deg} deg -90..90")
            ha, dec = math.radians(ha_h * 15), math.radians(dec_deg)
        else:
            raise E.InvalidValue("a park position needs HA and Dec, or Az and Alt")
        side = self.position(s)["side"]
        a1, a2 = m.axes.ideal_axes(m, float(ha), float(dec), side)
        if not m.sky.within(s, a1, a2):
            raise E.InvalidValue("that park position is outside the mount's limits on its pier side")
        st = m.bridge_state
        st.park_ha_axis_mas, st.park_dec_axis_mas = int(round(a1 * MAS_PER_RAD)), int(round(a2 * MAS_PER_RAD))
        st.save(m.state_path)
        self.send_park()
        return self.position(m.refresh())

    def default_park(self) -> dict:
        """Back to the board's own park position (mid-travel): the client-set one forgotten."""
        m = self.m
        s = m.fresh()
        m.check_calibrated(s, "the park position")
        if s.ra.mode == C.MODE_PARKED or s.dec.mode == C.MODE_PARKED:
            raise E.InvalidOperation("parked: unpark before changing the park position")
        st = m.bridge_state
        st.park_ha_axis_mas = st.park_dec_axis_mas = None
        st.save(m.state_path)
        (c1, c2) = m.cfg
        m.command(m.board().command, R.CMD_SET_PARK, (c1.x_min + c1.x_max) // 2, (c2.x_min + c2.x_max) // 2)
        return self.position(m.refresh())

    def send_park(self) -> None:
        """Tell the board the park position kept in the bridge's state (axis angles -> its X now);
        not a motion (the board only stores it)."""
        m = self.m
        if not m.bridge_state.has_park:
            return
        s = m.refresh()
        if not s.ra.calibrated:
            return
        st = m.bridge_state
        m.command(m.board().command, R.CMD_SET_PARK, x_of(s.ra, st.park_ha_axis_mas),
                  x_of(s.dec, st.park_dec_axis_mas))

    def find_home(self, owner: str | None = None) -> None:
        """Home = the absolute position found by the encoder calibration (seed 000 P0-2).

        ITelescopeV4: returns at once; Slewing is true while it runs, AtHome after."""
        s = self.m.fresh()
        self.m.check_not_parked(s)
        self.calibrate(owner)

    def calibrate(self, owner: str | None) -> None:
        """The power-on calibration as a client's intent; a tracking mount stops tracking first and
        the calibration starts once both axes stand (a step of the same intent)."""
        m = self.m
        s = m.fresh()
        if any(st.mode in (C.MODE_SLEWING, C.MODE_STOPPING) for st in (s.ra, s.dec)):
            raise E.InvalidOperation("FindHome refused: the mount is slewing; AbortSlew first")
        if C.MODE_CALIBRATING in (s.ra.mode, s.dec.mode):
            # the board calibrates already - a FindHome whose answer the line lost, asked again:
            # this one joins it (the board would refuse a second start as busy)
            live = m.motion.live_intent()
            if live is None or live.kind != I.HOME:
                m.motion.started(m.motion.begin(I.HOME, owner, s.boot_id))
            return
        it = m.motion.begin(I.HOME, owner, s.boot_id)
        m.motion.tracking_owner = None
        self.at_home = False
        if C.MODE_TRACKING in (s.ra.mode, s.dec.mode):
            m.command(m.board().set_tracking, False)     # the calibration follows once it stands
        else:
            self._start(it)
        m.refresh()

    def _start(self, it) -> None:
        m = self.m
        try:
            m.command(m.board().calibrate)
        except E.MountError as e:
            m.motion.failed(it, str(e))
            raise
        m.motion.started(it)

    def on_status(self, s) -> None:
        """A calibration's or a park's end, from each status."""
        m = self.m
        it = m.motion.live_intent()
        if it is not None and it.kind == I.HOME and it.phase == I.REQUESTED:
            if s.ra.mode in RESTING and s.dec.mode in RESTING:
                self._start(it)                # tracking stopped: the calibration's own step
            return
        if it is None or it.phase != I.RUNNING:
            return
        if it.kind == I.HOME:
            if C.MODE_FAULT in (s.ra.mode, s.dec.mode):
                m.motion.end(I.ABORTED, f"calibration failed: RA {s.ra.reason_name}, Dec {s.dec.reason_name}")
            elif s.ra.calibrated and s.dec.calibrated and s.ra.mode == C.MODE_IDLE and s.dec.mode == C.MODE_IDLE:
                m.motion.end(I.LANDED, "calibrated")
                self.at_home = True
                m.recovery.restore(s)          # what a calibrated board needs: park position, PEC, limits
        elif it.kind == I.PARK:
            if s.ra.mode == C.MODE_PARKED and s.dec.mode == C.MODE_PARKED:
                m.motion.end(I.LANDED, "parked")
            elif C.MODE_FAULT in (s.ra.mode, s.dec.mode) or C.MODE_LIMIT in (s.ra.mode, s.dec.mode):
                m.motion.end(I.ABORTED, f"park ended short: RA {s.ra.mode_name}, Dec {s.dec.mode_name}")

    def clear_fault(self) -> None:
        """Clear the emergency stop once its loop is closed, and the axes' latched faults (the
        board refuses with the reason while the cause is still there); not a motion."""
        m = self.m
        m.command(m.board().clear_fault)
        m.refresh()

    def report(self) -> dict:
        st = self.m.bridge_state
        return {"park_ha_axis_mas": st.park_ha_axis_mas, "park_dec_axis_mas": st.park_dec_axis_mas,
                "at_home": self.at_home}
