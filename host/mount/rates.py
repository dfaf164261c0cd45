"""Tracking and its rates: on/off, the drive rate (sidereal, lunar, solar, King), RightAscensionRate and
DeclinationRate offsets, a moving object's ephemeris, and the rates along the refracted, model-
corrected path (host/mount/tracking.py) sent every update while a client's tracking runs.

The board tracks at its own sidereal rate F (seed 000 section 5.1, an exact fraction); the host
sends each axis's rate as an exact fraction of pulses per second (CMD_TRACK_RATE). The periodic
updates are steps of the client's tracking request (host/mount/intent.py): after a board restart
nothing is sent until a client turns tracking on again.
"""

from __future__ import annotations

import datetime as dt
import logging
import math
from fractions import Fraction

from axis import codes as C

from host.link.client import Status
from host.mount import errors as E
from host.mount import tracking
from host.mount.sky import PIER_WEST, axis_rad
from host.units import AS_PER_RAD, DRIVE_RATES, SIDEREAL_PER_SOLAR

log = logging.getLogger("skyaxis.mount")


def pulses_per_deg(axis_status) -> Fraction:
    return axis_status.ppr / 360


class Rates:
    def __init__(self, m, correction: str, update_s: float | None):
        if correction not in tracking.MODES:
            raise ValueError(f"track_correction {correction!r}: one of {', '.join(tracking.MODES)}")
        m.axes.check_tracking_mode(correction)
        self.m = m
        self.correction = correction
        # seed 002 P2-7: alt-az rates from a lead of one second; equatorial rates change slowly
        self.update_s = update_s or m.axes.track_update_s
        self.tracking_rate = 0
        self.ra_rate = 0.0                 # s of RA per sidereal s
        self.dec_rate = 0.0                # arcsec per SI s
        self.ephemeris = None              # a moving object being followed (host/ephemeris)
        self.rates_hz: tuple[Fraction, Fraction] | None = None   # the path rates last sent
        self.last_update_s: float | None = None

    # ---- the rates ----

    def sidereal_hz(self) -> Fraction:
        """The board's sidereal tracking rate: its F (seed 000 section 5.1), matched by the drive's gear."""
        return Fraction(self.m.cfg[0].track_hz)

    def ra_track_hz(self) -> Fraction:
        ratio = Fraction(DRIVE_RATES[self.tracking_rate]) / Fraction(DRIVE_RATES[0])
        return self.sidereal_hz() * ratio * (1 - Fraction(self.ra_rate))

    def dec_track_hz(self, s: Status) -> Fraction:
        sign = -1 if self.m.sky.side_of(axis_rad(s.dec)) == PIER_WEST else 1
        return sign * Fraction(self.dec_rate) / 3600 * pulses_per_deg(s.dec)

    def corrected_apply(self, s: Status) -> bool:
        """Refraction/model-corrected rates apply now (host/mount/axes.py says when for each kind)."""
        return self.m.axes.corrected_rates_apply(self.m, s)

    def path_hz(self, ra: float, dec: float, when: dt.datetime, side: int) -> tuple[Fraction, Fraction]:
        """Axis rates (pulses/s) along the refracted, model-corrected path of an apparent place over the
        next segment; RightAscensionRate/DeclinationRate move the place."""
        m = self.m
        s = m.status
        ra_dot = self.ra_rate * 15 * SIDEREAL_PER_SOLAR / AS_PER_RAD   # s of RA per sidereal s -> rad/s
        dec_dot = self.dec_rate / AS_PER_RAD
        r1, r2 = tracking.axis_rates_rad_s(m.astro, m.pstate.model, ra, dec, ra_dot, dec_dot, when, side,
                                           self.correction, self.update_s, m.axes.path_ideal(m))
        return Fraction(r1 / (2 * math.pi)) * s.ra.ppr, Fraction(r2 / (2 * math.pi)) * s.dec.ppr

    def corrected_hz(self, s: Status) -> tuple[Fraction, Fraction]:
        """The path rates for where the mount points now."""
        pt = self.m.pointing(s)
        return self.path_hz(pt.ra_app, pt.dec_app, pt.when, pt.side)

    def send(self, hz: tuple[Fraction, Fraction]) -> None:
        b = self.m.board()
        self.m.command(b.set_track_rate, 0, hz[0])
        self.m.command(b.set_track_rate, 1, hz[1])
        self.rates_hz = hz

    def apply(self, s: Status | None = None) -> None:
        """Send what tracking needs now: the alt-az stream, the corrected rates or the plain ones."""
        m = self.m
        s = s or m.fresh(0)
        if m.axes.stream(m, s):
            return
        if self.corrected_apply(s):
            hz = self.corrected_hz(s)
        else:
            hz = (self.ra_track_hz(), self.dec_track_hz(s))
        b = m.board()
        m.command(b.set_track_rate, 0, hz[0])
        m.command(b.set_track_rate, 1, hz[1])

    def poll(self, s: Status) -> None:
        """The periodic update, while a client's tracking runs (never after a restart on its own)."""
        m = self.m
        if m.motion.tracking_owner is None or not s.ra.tracking:
            return
        if self.correction == "off" and self.ephemeris is None:
            return
        now = m.clock.monotonic()
        if self.last_update_s is not None and now - self.last_update_s <= self.update_s / m.speed:
            return
        self.last_update_s = now
        if self.ephemeris is not None:
            self.ephemeris_rates()
        if self.corrected_apply(s) or self.ephemeris is not None:
            self.apply()

    # ---- client requests ----

    def set_tracking(self, on: bool, owner: str | None = None) -> None:
        m = self.m
        b = m.board()
        s = m.fresh()
        m.check_not_parked(s)
        if on:
            why = m.limits_watch.ahead(m.pointing(s))
            if why is not None:
                raise E.InvalidOperation(f"tracking refused: {why}; slew away from the limit first")
            m.axes.before_tracking_on(m, s)
        m.command(b.set_tracking, on)
        m.motion.tracking_owner = (owner or "a client") if on else None
        if on:
            self.apply()
        m.refresh()

    def set_tracking_rate(self, rate: int) -> None:
        if rate not in DRIVE_RATES:
            raise E.InvalidValue(f"TrackingRate {rate} not supported: 0 sidereal, 1 lunar, 2 solar, 3 King")
        if rate != 0 and self.ra_rate != 0:
            raise E.InvalidOperation("RightAscensionRate offsets apply to the sidereal rate only: "
                                     "set RightAscensionRate = 0 first")
        self.tracking_rate = rate
        self.apply()

    def set_ra_rate(self, s_per_sidereal_s: float) -> None:
        lim = self.m.max_rate_deg_s() * 3600 / 15 / 2       # half the slew speed, in s of RA per s
        if not -lim <= s_per_sidereal_s <= lim:
            raise E.InvalidValue(f"RightAscensionRate {s_per_sidereal_s} out of range -{lim:g}..{lim:g} "
                                 "s of RA per sidereal s (half the slew speed)")
        if self.tracking_rate != 0 and s_per_sidereal_s != 0:
            raise E.InvalidOperation("RightAscensionRate needs TrackingRate = sidereal (0)")
        self.ra_rate = s_per_sidereal_s
        self.apply()

    def set_dec_rate(self, arcsec_s: float) -> None:
        lim = self.m.max_rate_deg_s() * 3600 / 2
        if not -lim <= arcsec_s <= lim:
            raise E.InvalidValue(f"DeclinationRate {arcsec_s} out of range -{lim:g}..{lim:g} arcsec/s "
                                 "(half the slew speed)")
        self.dec_rate = arcsec_s
        self.apply()

    # ---- moving objects ----

    def follow_ephemeris(self, path: str, owner: str | None = None) -> dict:
        """Slew to a moving object's topocentric apparent place now and track it: the rates
        (RightAscensionRate / DeclinationRate) follow its ephemeris, refreshed every update."""
        from host.ephemeris.ephemeris import Ephemeris
        from host.ephemeris.formats import read
        m = self.m
        eph = Ephemeris(read(path))
        now = m.clock.utc() + dt.timedelta(seconds=m.board_clock.command_delay_s)
        ra, dec = eph.apparent(now, m.astro.site)      # refuses a time outside the table
        self.ephemeris = eph
        self.ephemeris_rates()
        m.slews.slew_to_apparent(math.degrees(ra) / 15, math.degrees(dec), owner=owner)
        self.apply()
        return {"object": eph.table.name, "ra_h": math.degrees(ra) / 15, "dec_deg": math.degrees(dec),
                "ra_rate": self.ra_rate, "dec_rate": self.dec_rate}

    def stop_ephemeris(self) -> None:
        self.ephemeris = None
        self.ra_rate = self.dec_rate = 0.0
        if self.m.connected:
            self.apply()

    def ephemeris_rates(self) -> None:
        try:
            self.ra_rate, self.dec_rate = self.ephemeris.rates(self.m.clock.utc(), self.m.astro.site)
        except ValueError as e:                       # the table has run out: stop following, say so
            log.error("moving object: %s; back to sidereal tracking", e)
            self.ephemeris = None
            self.ra_rate = self.dec_rate = 0.0

    def report(self) -> dict:
        return {"tracking_rate": self.tracking_rate, "ra_rate": self.ra_rate, "dec_rate": self.dec_rate,
                "moving_object": None if self.ephemeris is None else self.ephemeris.table.name}


def board_tracking(s: Status) -> bool:
    """The board tracks (its RA axis's tracking flag; the Dec axis follows it)."""
    return s.ra.tracking and s.ra.mode != C.MODE_PARKED
