"""The mount's axes: German equatorial or alt-azimuth, one strategy object each.

Everything the model does differently for the two kinds lives here, behind one interface,
instead of `if altaz` branches through the model: the geometry (observed HA/Dec <-> ideal axis
angles), which pier side a target takes, how tracking runs (the board's sidereal rate with the
host's corrections every 10 s, or nothing but the host's streamed position-and-rate segments every
second: seed 002 P2-7), how a goto goes to the board, how a guide rate and a guide pulse are
applied, what MoveAxis adds to, and what is refused.

German equatorial on the MTM-500's 360-degree RA axis (host/pointing/geometry.py):
  normal   (ASCOM pierEast, looking west): axis HA = HA,       Dec axis = Dec
  flipped  (ASCOM pierWest, looking east): axis HA = HA + 12h, Dec axis = 180 deg - Dec
Alt-az: azimuth and altitude; the azimuth nearest the middle of its travel (seed 002 P2-3
step 6, against the cable-wrap reference azimuth); no pier side.
"""

from __future__ import annotations

import math
from fractions import Fraction

import erfa
from axis import codes as C

from host.mount import altaz_stream
from host.mount.rates import pulses_per_deg
from host.mount.sky import PIER_EAST, PIER_UNKNOWN, PIER_WEST, axis_rad, board_mas
from host.pointing import geometry as G
from host.units import MAS_PER_RAD, REV_MAS, SIDEREAL_ARCSEC_S, SIDEREAL_PER_SOLAR


class EquatorialAxes:
    """A German equatorial mount: the board tracks at the sidereal rate by itself."""

    name = "german"
    frame = "equatorial"               # the pointing model's frame (host/mount/pointing_state.py)
    axis_names = ("RA", "Dec")
    has_pier_side = True
    track_update_s = 10.0              # corrected rates change slowly
    offsets_refusal = None             # offset moves (host/mount/offsets.py) are allowed
    no_side_message = ("target outside the mount's limits on both pier sides "
                       "(RA axis HA 18h30m..17h30m through 0h; Dec axis -95..+255 deg)")

    def check_tracking_mode(self, track_correction: str) -> None:
        pass

    def ideal_axes(self, m, ha: float, dec: float, side: int) -> tuple[float, float]:
        return G.axes_for(ha, dec, side)

    def sky_of_ideal(self, m, i1: float, i2: float) -> tuple[float, float, int]:
        return G.sky_from_axes(i1, i2)

    def path_ideal(self, m):
        """The ideal-axes function host/mount/tracking.py differentiates (None: its equatorial one)."""
        return None

    def destination_side(self, m, s, ha: float, dec: float) -> int:
        """West of the meridian the normal side, east the flipped one (what users expect of a GEM
        after a flip); the other side if that one is outside the limits."""
        prefer = PIER_WEST if G.wrap_pi(ha) < 0 else PIER_EAST
        for side in (prefer, 1 - prefer):
            if m.sky.within(s, *m.sky.demand_axes(ha, dec, side)):
                return side
        return PIER_UNKNOWN

    def ra_axis_window(self, m):
        return m.limits.ra_axis_window_rad()

    def before_sky_slew(self, m, s, ra: float, dec_app: float, ha: float, dec: float, alt_deg: float,
                        side, when) -> None:
        pass

    def goto_at(self, m, b, s, ha_axis: float, dec_axis: float, track: bool, when) -> None:
        """A tracking goto goes as the axis's right ascension in the board's own sidereal time
        (CMD_GOTO_RADEC: the board takes HA = its LST - RA at the tick it runs it), so the target
        is right however late the command arrives - a loaded host, a slow line; the board's LST
        at ``when`` comes from the dated status.  Otherwise an hour-angle goto."""
        if track and when is not None and s.time_set:
            # S (lst_ms) is the board's sidereal time at its last tick, for the whole UT1 ms of that
            # tick; the tick's UT1 is past that ms by its microseconds - from there on, at K_st
            past_ms_s = (s.counters_ut1.microsecond % 1000) / 1e6
            lst_mas = s.lst_ms * 15 + ((when - m.status_utc).total_seconds() + past_ms_s) \
                * SIDEREAL_PER_SOLAR * 15000
            ra_axis = int(round(lst_mas - ha_axis * MAS_PER_RAD)) % REV_MAS
            m.command(b.goto_radec, ra_axis, board_mas(dec_axis))
        else:
            m.command(b.goto_hadec, board_mas(ha_axis), board_mas(dec_axis), track)

    def before_tracking_on(self, m, s) -> None:
        pass

    def corrected_rates_apply(self, m, s) -> bool:
        """Refraction/model-corrected rates apply: correction on, sidereal rate, tracking, no slew
        or MoveAxis."""
        return (m.rates.correction != "off" and m.rates.tracking_rate == 0 and s.ra.mode == C.MODE_TRACKING
                and s.dec.mode == C.MODE_TRACKING and not m.motion.live())

    def stream(self, m, s) -> bool:
        """Send what tracking needs now if this kind streams it; True if it did (the equatorial board
        tracks by its rates: nothing to stream)."""
        return False

    def set_guide_rate(self, m, b, s, axis: int, deg_s: float) -> None:
        """The board's guide engine rate, pulses/s: RA as a fraction of its sidereal rate."""
        st = s.ra if axis == 0 else s.dec
        if axis == 0:
            hz = m.rates.sidereal_hz() * Fraction(deg_s) * 3600 / Fraction(SIDEREAL_ARCSEC_S)
        else:
            hz = Fraction(deg_s) * pulses_per_deg(st)
        m.command(b.set_guide_rate, axis, hz)

    def pulse(self, m, b, s, direction: int, duration_ms: int) -> None:
        d = direction
        if d in (0, 1) and G.side_of(axis_rad(s.dec)) == PIER_WEST:
            d = 1 - d                  # flipped: sky north is Dec-axis minus
        m.command(b.pulse_guide, d, duration_ms)
        m.pec.on_pulse(m.clock.utc().timestamp(), d, duration_ms)

    def move_base_hz(self, m, s, axis: int) -> Fraction:
        """What MoveAxis adds to on a tracking axis: the axis's tracking rate."""
        return m.rates.ra_track_hz() if axis == 0 else m.rates.dec_track_hz(s)


class AltazAxes:
    """An alt-azimuth mount: the board tracks only by the host's streamed segments."""

    name = "altaz"
    frame = "altaz"
    axis_names = ("azimuth", "altitude")
    has_pier_side = False              # DestinationSideOfPier: pierUnknown
    track_update_s = 1.0               # seed 002 P2-7: rates from a lead of one second
    offsets_refusal = ("offset moves are for an equatorial mount: an alt-az mount's tracking "
                       "stream re-seats both axes every segment (slew to the new place instead)")
    no_side_message = ("target outside the alt-az mount's axis limits (the azimuth travel "
                       "around the cable-wrap point, the altitude range)")

    def check_tracking_mode(self, track_correction: str) -> None:
        if track_correction == "off":
            raise ValueError("an alt-az mount tracks only by the host's streamed rates: "
                             "track_correction 'refraction' or 'full'")

    def ideal_axes(self, m, ha: float, dec: float, side: int) -> tuple[float, float]:
        az, alt = erfa.hd2ae(ha, dec, math.radians(m.astro.site.latitude_deg))
        return G.near_azimuth(float(az), m.reference_az), float(alt)

    def sky_of_ideal(self, m, i1: float, i2: float) -> tuple[float, float, int]:
        ha, dec = erfa.ae2hd(i1, i2, math.radians(m.astro.site.latitude_deg))
        return float(ha), float(dec), PIER_UNKNOWN

    def path_ideal(self, m):
        return lambda h, d: self.ideal_axes(m, h, d, PIER_EAST)

    def destination_side(self, m, s, ha: float, dec: float) -> int:
        return PIER_EAST if m.sky.within(s, *m.sky.demand_axes(ha, dec, PIER_EAST)) else PIER_UNKNOWN

    def ra_axis_window(self, m):
        return None                    # no meridian: the azimuth travel is the board's own limit

    def before_sky_slew(self, m, s, ra: float, dec_app: float, ha: float, dec: float, alt_deg: float,
                        side, when) -> None:
        # the object counters move with the target during the slew: its rates first
        m.slews.check_observed(s, ha, dec, alt_deg, side)
        m.rates.send(m.rates.path_hz(ra, dec_app, when, PIER_EAST))

    def goto_at(self, m, b, s, ha_axis: float, dec_axis: float, track: bool, when) -> None:
        m.command(b.goto_hadec, board_mas(ha_axis), board_mas(dec_axis), track)

    def before_tracking_on(self, m, s) -> None:
        m.rates.send(m.rates.corrected_hz(s))      # never a moment at a wrong (sidereal) rate

    def corrected_rates_apply(self, m, s) -> bool:
        """Whenever the axes are not slewing: its tracking is nothing but these rates."""
        busy = (C.MODE_SLEWING, C.MODE_STOPPING, C.MODE_PARKED, C.MODE_CALIBRATING, C.MODE_FAULT,
                C.MODE_UNCALIBRATED)
        return s.ra.mode not in busy and s.dec.mode not in busy and not m.motion.live() and s.ra.tracking

    def stream(self, m, s) -> bool:
        if not self.corrected_rates_apply(m, s):
            return False
        altaz_stream.send_segments(m, s)       # position-and-rate segments (seed 002 P2-7)
        return True

    def set_guide_rate(self, m, b, s, axis: int, deg_s: float) -> None:
        pass                           # sky rates: each pulse is projected onto both axes

    def pulse(self, m, b, s, direction: int, duration_ms: int) -> None:
        altaz_stream.pulse_guide(m, b, s, direction, duration_ms)

    def move_base_hz(self, m, s, axis: int) -> Fraction:
        return m.rates.rates_hz[axis] if m.rates.rates_hz else Fraction(0)


def for_mount_type(mount_type: str):
    if mount_type == "german":
        return EquatorialAxes()
    if mount_type == "altaz":
        return AltazAxes()
    raise ValueError(f"mount type {mount_type!r}: 'german' (equatorial) or 'altaz'")
