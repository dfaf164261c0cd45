"""Offset moves: the axes moved by a number of pulses, or the pointing by a small sky offset.

Seed 000 runs three procedures on this primitive: P0-5 "with tracking on, move by dX" (the
K_x calibration against plate solves), P0-7's "lower the tube by one minute in RA" with the
Dec axis clamped, and §5.4's "move the telescope by the measured error".  The board does the
move (CMD_OFFSET_AXES): a tracking axis's target is the tracked sky's object counter plus dx,
so the sky position changes by exactly dx pulses however long the move takes, and an axis
given dx = 0 is not commanded at all (clamped).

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
from host.pointing.geometry import wrap_pi
from host.units import MAS_PER_RAD

AS2R = math.pi / 648000


def _check(m, s) -> None:
    if m.axes.offsets_refusal:
        raise E.InvalidOperation(m.axes.offsets_refusal)
    m._check_not_parked(s)
    if m.goto_pending is not None or C.MODE_SLEWING in (s.ra.mode, s.dec.mode) or any(m.moving):
        raise E.InvalidOperation("an offset is taken while the mount stands or tracks, not during a slew "
                                 "or MoveAxis (wait for Slewing = false)")


def _pulses(axis_status, d_rad: float) -> int:
    return int(round(d_rad / (2 * math.pi) * axis_status.ppr))


def offset_pulses(m, dx_ra: int, dx_dec: int) -> dict:
    """Move the RA and Dec axes by dx pulses each (machine sense); 0 leaves an axis clamped."""
    for name, v in (("dX_ra", dx_ra), ("dX_dec", dx_dec)):
        if not isinstance(v, int) or isinstance(v, bool) or not -(1 << 31) <= v < (1 << 31):
            raise E.InvalidValue(f"{name} {v!r} invalid: whole pulses -2147483648..2147483647")
    with m.lock:
        b = m._need()
        s = m.fresh()
        _check(m, s)
        # where the pointing would end: the horizon and altitude limits are the host's to keep
        ha_axis = float(s.ra.angle_mas()) / MAS_PER_RAD + dx_ra * 2 * math.pi / float(s.ra.ppr)
        dec_axis = float(s.dec.angle_mas()) / MAS_PER_RAD + dx_dec * 2 * math.pi / float(s.dec.ppr)
        ha, dec, _ = m._sky_of_axes(ha_axis, dec_axis)
        az, alt = m.astro.observed_hd_to_altaz(ha, dec)
        m.limits.check_altaz(math.degrees(az), math.degrees(alt))
        if dx_ra or dx_dec:
            m._cmd(b.offset_axes, dx_ra, dx_dec)
            m.at_home = False
        m.refresh()
    return {"dx_ra_pulses": dx_ra, "dx_dec_pulses": dx_dec}


def offset_sky(m, d_ra_arcsec: float, d_dec_arcsec: float) -> dict:
    """Move the pointing by a change of right ascension (arcseconds *of RA*: 15" is one second of
    time) and of declination (arcsec), keeping the pier side and tracking: both places are
    reduced to the axes for the same instant (refraction, pointing model), the axis difference
    is sent as pulses."""
    for name, v in (("dRA", d_ra_arcsec), ("dDec", d_dec_arcsec)):
        if not math.isfinite(v) or abs(v) > 36000:
            raise E.InvalidValue(f"{name} {v!r} arcsec invalid: an offset move is at most 10 degrees (36000\")")
    with m.lock:
        s = m.fresh()
        _check(m, s)
        pt = m.pointing(s)
        when = m.clock.utc() + dt.timedelta(seconds=m.command_delay_s)
        here = _axes_of(m, pt.ra_app, pt.dec_app, pt.side, when)
        dec_to = pt.dec_app + d_dec_arcsec * AS2R
        if abs(dec_to) > math.pi / 2:
            raise E.InvalidValue(f"dDec {d_dec_arcsec}\" would pass the pole")
        there = _axes_of(m, pt.ra_app + d_ra_arcsec * AS2R, dec_to, pt.side, when)
        dx_ra = _pulses(s.ra, wrap_pi(there[0] - here[0]))
        dx_dec = _pulses(s.dec, wrap_pi(there[1] - here[1]))
        out = offset_pulses(m, dx_ra, dx_dec)          # under the same lock (an RLock): one pointing
    out.update(d_ra_arcsec=d_ra_arcsec, d_dec_arcsec=d_dec_arcsec)
    return out


def _axes_of(m, ra_app: float, dec_app: float, side: int, when) -> tuple[float, float]:
    _, _, ha, dec = m.astro.apparent_to_observed(ra_app, dec_app, when)
    return m.demand_axes(ha, dec, side)
