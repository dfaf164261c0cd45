"""Park and home: the park position kept in the bridge's state (axis angles, so it survives a new
calibration and a bridge restart) and sent to the board as machine coordinates, park/unpark, and
home = the absolute position found by the encoder calibration (seed 000 P0-2)."""

from __future__ import annotations

import regmap as R
from axis import codes as C


def park(m) -> None:
    """Slew to the park position and stay (the board refuses motion until unparked)."""
    with m.lock:
        b = m._need()
        m.moving = [0.0, 0.0]
        m.goto_pending = None
        m._cmd(b.park)
        m.refresh()              # AtPark/Slewing answer from the board's new state


def unpark(m) -> None:
    with m.lock:
        m._cmd(m._need().unpark)
        m.refresh()


def set_park(m) -> None:
    """The present axis angles become the park position: kept in the bridge's state, sent to the board."""
    with m.lock:
        s = m.refresh()
        m.state.park_ha_axis_mas = int(s.ra.angle_mas())
        m.state.park_dec_axis_mas = int(s.dec.angle_mas())
        m.state.save(m.state_path)
        send_park(m)


def send_park(m) -> None:
    """Tell the board the park position kept in the bridge's state (axis angles -> its X now)."""
    s = m.refresh()
    xr = m._x_of(s.ra, m.state.park_ha_axis_mas)
    xd = m._x_of(s.dec, m.state.park_dec_axis_mas)
    m._cmd(m._need().command, R.CMD_SET_PARK, xr, xd)


def find_home(m) -> None:
    """Home = the absolute position found by the encoder calibration (seed 000 P0-2).

    ITelescopeV4: returns at once; Slewing is true while it runs, AtHome after.
    """
    with m.lock:
        b = m._need()
        s = m.fresh()
        m._check_not_parked(s)
        m.goto_pending = None
        m._cmd(b.calibrate)
        m.homing = True
        m.refresh()


def is_at_home(m) -> bool:
    if m.homing:
        s = m.fresh()
        if s.ra.mode == C.MODE_FAULT or s.dec.mode == C.MODE_FAULT:
            m.homing = False
        elif s.ra.calibrated and s.dec.calibrated and s.ra.mode == C.MODE_IDLE \
                and s.dec.mode == C.MODE_IDLE:
            m.homing = False
            m.at_home = True
    return m.at_home
