"""The mount model shared by the Alpaca and LX200 faces: sky <-> axes, pier side, rates, guiding, time.

Is handed its board link (host/link, on a port the wiring chose) and its
clock, and owns a status poller that never dies (every failure is caught,
counted and reported as the link's health), and every
decision that needs astronomy or state: which pier side a slew uses, the
observed (refracted) place the axes must point at, Sync as the firmware's
eq (12) constants, tracking-rate fractions, guide-pulse direction mapping,
park persistence and the board clock.  Both protocol faces call only this.

Axis geometry (German equatorial on the MTM-500's 360-degree RA axis):
  normal   (ASCOM pierEast, looking west): axis HA = HA,       Dec axis = Dec
  flipped  (ASCOM pierWest, looking east): axis HA = HA + 12h, Dec axis = 180 deg - Dec
A slew to a target east of the meridian uses the flipped state and one to the
west the normal state (the usual GEM convention, so the camera's orientation
is what users expect after a meridian flip); if that side is outside the
limits the other side is used.  Tracking never flips by itself.
"""

from __future__ import annotations

import datetime as dt
import json
import logging
import math
import os
import threading
from collections import deque
from dataclasses import asdict, dataclass, field
from fractions import Fraction
from typing import Optional

import regmap as R
from axis import codes as C

from host.mount import guiding, offsets
from host.mount import poller as polling
from host.mount import park as parking
from host.mount import errors as E
from host.astro.astrometry import Astrometry, Site
from host.mount.pointing_state import PointingState
from host.pointing import geometry as G
from host.pointing.model import Point
from host.link import BoardClient, CommandRefused, LinkError
from host.link.client import Status
from host.link.rtu import BITS_PER_CHAR
from host.link.timesync import BoardClockFilter

log = logging.getLogger("skyaxis.mount")
from host.units import DRIVE_NAMES, DRIVE_RATES, MAS_PER_RAD, REV_MAS, SIDEREAL_ARCSEC_S, SIDEREAL_PER_SOLAR  # noqa: E402,F401,E501
PIER_EAST, PIER_WEST, PIER_UNKNOWN = G.PIER_EAST, G.PIER_WEST, G.PIER_UNKNOWN
wrap_pi = G.wrap_pi


SHIFT_CLOCK_MAX_MS = 10_000.0      # a larger clock error is set anew (set_utc), a smaller one shifted


def _mas(axis_rad: float) -> int:
    """An axis angle for the board: milliarcseconds in (-180, 180] deg (a flipped Dec axis at
    180 deg - Dec exceeds 180 deg for southern targets; the board takes it modulo a turn)."""
    return int(round(wrap_pi(axis_rad) * MAS_PER_RAD))


@dataclass
class BridgeState:
    """What the bridge keeps across restarts (a JSON file, replaced atomically)."""
    park_ha_axis_mas: Optional[int] = None
    park_dec_axis_mas: Optional[int] = None
    site: dict = field(default_factory=dict)

    @classmethod
    def load(cls, path: Optional[str]) -> "BridgeState":
        if not path or not os.path.exists(path):
            return cls()
        try:
            with open(path, encoding="utf-8") as f:
                d = json.load(f)
            return cls(d.get("park_ha_axis_mas"), d.get("park_dec_axis_mas"), d.get("site", {}))
        except (OSError, ValueError) as e:
            log.warning("bridge state %s unreadable (%s): starting fresh", path, e)
            return cls()

    def save(self, path: Optional[str]) -> None:
        if not path:
            return
        tmp = path + ".new"
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump({"park_ha_axis_mas": self.park_ha_axis_mas,
                       "park_dec_axis_mas": self.park_dec_axis_mas, "site": self.site}, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)           # atomic: a crash leaves the old file or the new one


@dataclass
class Pointing:
    """The mount's position at one status read."""
    when: dt.datetime
    ha_axis: float                  # rad, RA axis angle expressed as an hour angle
    dec_axis: float                 # rad, Dec axis angle
    side: int
    ha: float                       # observed HA, rad
    dec: float                      # observed Dec, rad
    ra_app: float                   # apparent RA, rad
    dec_app: float
    az: float
    alt: float


def _separation_deg(ra1: float, dec1: float, ra2: float, dec2: float) -> float:
    """Angle between two places (radians in), degrees: the haversine form, exact at small angles."""
    h = math.sin((dec2 - dec1) / 2) ** 2 + math.cos(dec1) * math.cos(dec2) * math.sin((ra2 - ra1) / 2) ** 2
    return math.degrees(2 * math.asin(min(1.0, math.sqrt(h))))


class MountModel:
    def __init__(self, link: BoardClient, clock, site: Optional[Site] = None, state_path: Optional[str] = None,
                 auto_calibrate: bool = True, min_altitude_deg: float = 0.0, poll_hz: float = 10.0,
                 time_check_s: float = 60.0, pointing_path: Optional[str] = None,
                 track_correction: str = "off", track_update_s: Optional[float] = None,
                 mount_type: str = "german", pec_path: Optional[str] = None,
                 backlash_arcsec: tuple[float, float] = (0.0, 0.0), backlash_rate_arcsec_s: float = 150.0,
                 pec_parts: str = "", limits=None, sync_radius_deg: float = 2.0):
        self.link = link
        # the clock (monotonic(), sleep(), utc()/now()): the wall clock, a paced simulation's or
        # a virtual one; its .speed converts wall-clock delays (wire times) into its own seconds
        self.clock = clock
        self.speed = getattr(clock, "speed", 1.0)
        self.state_path = state_path
        self.state = BridgeState.load(state_path)
        site = site or Site()
        for k, v in self.state.site.items():
            if hasattr(site, k):
                setattr(site, k, v)
        self.astro = Astrometry(site)
        from host.mount import axes
        self.axes = axes.for_mount_type(mount_type)     # German equatorial or alt-az (host/mount/axes.py)
        self.pstate = PointingState(site.latitude_deg, pointing_path, self.axes.frame)
        from host.mount.pec_state import PecState
        self.pec = PecState(self, pec_path, backlash_arcsec, backlash_rate_arcsec_s, pec_parts)
        from host.mount import tracking
        if track_correction not in tracking.MODES:
            raise ValueError(f"track_correction {track_correction!r}: one of {', '.join(tracking.MODES)}")
        self.axes.check_tracking_mode(track_correction)
        self.track_correction = track_correction
        # seed 002 P2-7: alt-az rates from a lead of one second; equatorial rates change slowly
        self.track_update_s = track_update_s or self.axes.track_update_s
        self.reference_az = math.pi          # centre of the azimuth axis's travel (cable wrap)
        self.track_rates_rad_s: Optional[tuple[float, float]] = None   # what the last update set
        self.ephemeris = None              # a moving object being followed (host/ephemeris)
        self.rates_hz: Optional[tuple[Fraction, Fraction]] = None   # the path rates last sent
        self.auto_calibrate = auto_calibrate
        self.min_altitude_deg = min_altitude_deg
        from host.mount.limits import Limits
        self.limits = limits if limits is not None else Limits(min_alt_deg=min_altitude_deg)
        self.limits.validate()
        self.limit_latched: Optional[str] = None   # why tracking was stopped at a limit
        self._window_zero: Optional[int] = None    # RA zero the board's meridian window was computed for
        self.poll_s = 1.0 / poll_hz
        self.time_check_s = time_check_s   # re-check the board's clock this often (0: never; a faster-
                                           # than-real-time simulation must not be "corrected")
        self.board: Optional[BoardClient] = None
        self.lock = threading.RLock()
        self.status: Optional[Status] = None
        self.status_time = -1e9            # clock.monotonic() of the last good status read
        self.health = polling.LinkHealth()
        self._req_delays = deque(maxlen=512)  # (host monotonic, request -> board read, UTC s)
        self.down_after_s = 2.0            # no good read for this long: the link is down, say so at once
        self.timefilter = BoardClockFilter()
        self.interrupted: Optional[str] = None   # a slew the board did not finish (restart, watchdog) ...
        self.interrupted_owner: Optional[str] = None   # ... and who asked for it (a face's client)
        if not 0 < sync_radius_deg <= 180:
            raise ValueError(f"sync radius {sync_radius_deg} deg: more than 0, at most 180 deg")
        self.sync_radius_deg = sync_radius_deg     # a Sync farther from the model's idea is refused
        self.syncs_since_connect = 0
        self.slew_owner: Optional[str] = None          # the client of the slew running now
        self._poller: Optional[threading.Thread] = None
        self._stop = threading.Event()
        self.tracking_rate = 0
        self.ra_rate = 0.0                 # s of RA per sidereal s
        self.dec_rate = 0.0                # arcsec per SI s
        self.guide_rate_ra_deg_s = 0.5 * SIDEREAL_ARCSEC_S / 3600
        self.guide_rate_dec_deg_s = 0.5 * SIDEREAL_ARCSEC_S / 3600
        self.moving = [0.0, 0.0]           # MoveAxis rates, deg/s
        self.guide_confirm_after = 0.0
        self.pulse_end_s = -1e9            # clock.monotonic() by which the acknowledged pulses end
        self.target: tuple[Optional[float], Optional[float]] = (None, None)   # hours, degrees
        self.slew_settle_s = 0
        self.time_offset_ms: Optional[float] = None
        self.time_uncertainty_ms: Optional[float] = None
        self.at_home = False
        self.homing = False
        self.cfg = None                    # the board's AxisConfig pair, read at connect
        self.status_utc = self.clock.utc()
        self.goto_pending = None           # (ra_h, dec_deg, side, touch-ups so far) until landed
        self.landing_arcsec = 0.3          # a slew has landed when within this of the target
        self.recovering: Optional[str] = None   # after a board restart: "time", "calibrating", "park"
        self.board_restarts = 0
        self.last_read: Optional[tuple[Status, dt.datetime]] = None   # (status, its counters' UTC)
        self.guide_log: deque = deque(maxlen=200)   # (UTC s, direction 0 N 1 S 2 E 3 W, ms) as asked

    @property
    def altaz(self) -> bool:
        """An alt-azimuth mount (else German equatorial): for the faces' answers (AlignmentMode...)."""
        return self.axes.name == "altaz"

    # ---- connection ----

    @property
    def connected(self) -> bool:
        return self.board is not None

    def connect(self, poller: bool = True) -> None:
        """Open the link, read the board's profiles, set its clock, calibrate it if asked, restore
        park/PEC/limits, then poll it (poller=False: the caller runs poll_once, as a virtual-time
        test or an event loop does)."""
        with self.lock:
            if self.board is not None:
                return
            b = self.link
            try:
                b.connect()
                s = b.read_status()
            except LinkError as e:
                b.close()
                raise E.DriverError(f"board not answering on {b.where()}: {e}") from None
            if s.protocol != R.PROTOCOL_VERSION:
                b.close()
                raise E.DriverError(f"board speaks protocol {s.protocol}, this bridge {R.PROTOCOL_VERSION}")
            from axis.config import AxisConfig
            try:
                ra_p, dec_p = b.read_config()          # the profiles the board runs, not staged ones
                self.cfg = (AxisConfig(ra_p, "ra"), AxisConfig(dec_p, "dec"))
            except (LinkError, ValueError) as e:
                b.close()
                raise E.DriverError(f"cannot read the board's configuration: {e}") from None
            self.board = b
            self.status = None
            self.syncs_since_connect = 0
            self.health = polling.LinkHealth(since_utc=self.clock.utc().isoformat())
            self.refresh()
            self.sync_time()
            if self.auto_calibrate and not (s.ra.calibrated and s.dec.calibrated):
                log.info("board uncalibrated: running the power-on calibration (seed 000 P0-2)")
                self._cmd(b.calibrate)
                self._wait_calibrated(300)
            if self.state.park_ha_axis_mas is not None and self.status.ra.calibrated:
                self._send_park()
            self.pec.apply()
            self._arm_meridian_window(self.status)
        self._stop.clear()
        if poller:
            self._poller = threading.Thread(target=self._poll_loop, name="status-poller", daemon=True)
            self._poller.start()

    def disconnect(self) -> None:
        self._stop.set()
        if self._poller is not None:
            self._poller.join(timeout=5)
            self._poller = None
        with self.lock:
            if self.board is not None:
                self.board.close()
            self.board = None

    def _poll_loop(self) -> None:
        while not self._stop.wait(self.poll_s):
            self.poll_once()

    def poll_once(self) -> None:
        """One poll (host/mount/poller.py): never raises; every failure is counted and reported."""
        polling.poll_once(self)

    _last_rates: Optional[float] = None
    _last_time_check: Optional[float] = None

    def link_health(self) -> dict:
        """The link as the poller sees it, for clients (Alpaca skyaxis:link, the console, EPICS)."""
        return polling.link_health(self)

    def _need(self) -> BoardClient:
        if self.board is None:
            raise E.NotConnected("not connected: set Connected = true first")
        return self.board

    def refresh(self) -> Status:
        with self.lock:
            b = self._need()
            try:
                s = b.read_status()
            except LinkError as e:
                raise E.DriverError(f"board not answering: {e}") from None
            prev = self.status
            gap = s.rx_s - self.status_time
            if prev is not None and gap > self.health.longest_gap_s:
                self.health.longest_gap_s = gap
            self.status, self.status_time = s, s.rx_s
            polling.poll_ok(self)
            self.pstate.to_frame((s.ra.zero_mas, s.dec.zero_mas))
            self._date(s)
            if prev is not None and prev.boot_id != s.boot_id:
                polling.board_restarted(self, prev, s)
            elif prev is not None and s.watchdog_trips != prev.watchdog_trips:
                polling.watchdog_stopped(self, s)
            self.last_read = (s, self.status_utc)      # one assignment: readers without the lock
            self.pec.on_status(self.status_utc.timestamp(), s)
            if self.goto_pending is not None and s.ra.mode == C.MODE_TRACKING \
                    and s.dec.mode == C.MODE_TRACKING:
                self._land(s)
            elif self.goto_pending is not None and (s.ra.mode in (C.MODE_LIMIT, C.MODE_FAULT, C.MODE_IDLE)
                                                    or s.dec.mode in (C.MODE_LIMIT, C.MODE_FAULT)):
                # the slew ended short: its moving target ran into a limit (or a fault, an abort)
                log.warning("goto ended before landing: RA %s (%s), Dec %s (%s)", s.ra.mode_name,
                            s.ra.reason_name, s.dec.mode_name, s.dec.reason_name)
                self.goto_pending = None
            return s

    @property
    def command_delay_s(self) -> float:
        """How long after the host writes it a command runs on the board, in UTC seconds.

        Measured on the way there only: for every status read, the board's own UT1 at its read
        (less the filtered offset) against the host's clock when the request left - the request's
        wire time, the silence, the adapter's and the board loop's latency, in the board's time,
        however fast a simulation runs.  The least of the last 30 s (a host delayed in sending
        makes a sample late, never early), plus the command request's extra bytes over the
        status request's.  Never the round trip: a host slow to read its replies inflates that."""
        b = self.board
        extra = 0.0 if b is None else b.t.char_s * (13 + 2 * 10 - 8)
        now = self.clock.monotonic()
        recent = [d for t, d in self._req_delays if now - t <= 30.0]
        if recent:
            return max(0.0, min(recent)) + extra
        if b is None or not b.baudrate:
            return 0.002 * self.speed
        return b.t.wire_s(13 + 2 * 10) + b.t.t35_s + 0.0005

    _req_delays: deque

    def _date(self, s: Status) -> None:
        """Date the status by the board's clock: the UTC of the tick whose counters it holds.

        The board's own UT1 at that tick, less DUT1, less the filtered board-host offset (0 when the
        board's clock is set to within a millisecond); never the host's receive time, which a
        loaded host or a slow line makes late.  Before the board's clock is set: the host's clock
        at the reply's arrival, less the reply's wire time and the tick's age."""
        dut1 = dt.timedelta(seconds=self.astro.site.dut1_s)
        host_rx = self.clock.utc() - dt.timedelta(seconds=(self.clock.monotonic() - s.rx_s) * self.speed)
        b = self.board
        if s.time_set:
            slack = (s.rx_s - s.tx_s) - (b.t.wire_s(8) + b.t.t35_s + s.wire_reply_s)
            self.timefilter.add(s.read_ut1 - dut1, host_rx - dt.timedelta(seconds=s.wire_reply_s * self.speed),
                                slack, s.rx_s)
            est = self.timefilter.estimate(s.rx_s)
            off_ms = est[0] if est else 0.0
            self.status_utc = s.counters_ut1 - dut1 - dt.timedelta(milliseconds=off_ms)
            host_tx = self.clock.utc() - dt.timedelta(seconds=(self.clock.monotonic() - s.tx_s) * self.speed)
            self._req_delays.append((s.rx_s, (s.read_ut1 - dut1 - dt.timedelta(milliseconds=off_ms)
                                              - host_tx).total_seconds()))
        else:
            self.status_utc = host_rx - dt.timedelta(seconds=s.wire_reply_s * self.speed,
                                                     microseconds=s.tick_age_us)

    def take_interrupted(self, owner: Optional[str] = None) -> Optional[str]:
        """The interrupted slew's report, once, to the client that asked for the slew (any client
        if it is not known); other clients simply see the mount not slewing."""
        if self.interrupted is None or self.interrupted_owner not in (None, owner):
            return None
        why, self.interrupted = self.interrupted, None
        return why

    def fresh(self, max_age_s: float = 0.25) -> Status:
        """A status at most max_age_s old; a new read if the last is older.  While the link is
        down (the poller has had no answer for down_after_s) this fails at once with the reason,
        rather than waiting out another read or handing out the last position as if it were new."""
        age = self.clock.monotonic() - self.status_time
        if self.status is not None and age <= max_age_s:
            return self.status
        if self.health.state == "down" and self.health.consecutive_errors:
            raise E.DriverError(f"board unreachable since {self.health.since_utc} (no status for {age:.1f} s): "
                                f"{self.health.last_error}")
        return self.refresh()

    def _cmd(self, fn, *args):
        """Run a board command; translate refusals into Alpaca-numbered errors."""
        try:
            return fn(*args)
        except CommandRefused as e:
            if e.err in (C.ERR_RANGE, C.ERR_LIMIT):
                raise E.InvalidValue(str(e)) from None
            if e.err == C.ERR_PARKED:
                raise E.Parked(str(e)) from None
            raise E.InvalidOperation(str(e)) from None
        except LinkError as e:
            raise E.DriverError(f"board not answering: {e}") from None

    def _wait_calibrated(self, timeout_s: float) -> None:
        t_end = self.clock.monotonic() + timeout_s
        while self.clock.monotonic() < t_end:
            s = self.refresh()
            if s.ra.calibrated and s.dec.calibrated:
                return
            if s.ra.mode == C.MODE_FAULT or s.dec.mode == C.MODE_FAULT:
                raise E.DriverError(f"calibration failed: RA {s.ra.reason_name}, Dec {s.dec.reason_name}")
            self.clock.sleep(0.1)
        raise E.DriverError("calibration did not finish")

    # ---- time: keep the board's UTC within 1 ms (item 5) ----

    def _wire_s(self, nbytes: int) -> float:
        """nbytes' time on the line, in the clock's seconds."""
        return nbytes * BITS_PER_CHAR / self._need().baudrate * self.speed if self._need().baudrate else 0.0

    def measure_time_offset(self, samples: int = 9) -> tuple[float, float]:
        """(board UTC - host UTC, uncertainty), ms, from the status reads (host/link/timesync.py):
        the least-slack of the recent reads and of ``samples`` more taken now."""
        with self.lock:
            return self._measure_time_offset(samples)

    def _measure_time_offset(self, samples: int, good_ms: float = 0.5, most: int = 60) -> tuple[float, float]:
        """Read the status at least ``samples`` times, and on until the filter holds a sample whose
        slack is within good_ms (a loaded host makes most of them late) or ``most`` reads."""
        est = None
        for n in range(1, most + 1):
            self.refresh()
            if n >= samples:
                est = self.timefilter.estimate(self.status_time)
                if est is not None and est[1] <= good_ms:
                    break
        if est is None:
            raise E.DriverError("the board's clock is not set: no offset to measure")
        return est

    def sync_time(self) -> None:
        """Set the board's clock if it is off by more than 0.5 ms, compensating the link delay."""
        with self.lock:
            self._sync_time()

    def _sync_time(self) -> None:
        b = self._need()
        s = self.refresh()
        off = unc = None
        if s.time_set:
            off, unc = self._measure_time_offset(9)
        if off is None or abs(off) > SHIFT_CLOCK_MAX_MS:
            off, unc = self._set_clock(b)
        tries = 0
        while abs(off) > 0.5 and tries < 6:
            if abs(off) > SHIFT_CLOCK_MAX_MS:
                # too far for a shift: the setting left after a host stall of seconds (or the
                # clock jumped) - set it again
                off, unc = self._set_clock(b)
            else:
                # a relative correction by the offset measured from dated reads: right however
                # late the request leaves the host (CMD_SHIFT_CLOCK), unlike a second absolute setting
                self._cmd(b.shift_clock, -int(round(off * 1000)))
                off, unc = self._remeasure_time_offset()
            tries += 1
        self.time_offset_ms, self.time_uncertainty_ms = off, unc
        log.info("board clock offset %.3f ms (+- %.3f ms)", off, unc)

    def _set_clock(self, b) -> tuple[float, float]:
        """Set the board's clock absolutely; returns the offset then measured (ms, +- ms).  The
        set_utc request is executed after its wire time and the silence, and the board takes whole
        milliseconds - so send when the instant it will run at is one, not truncate a random 0-1 ms
        off it.  What the host's own send path adds (a stall before the bytes leave) this cannot
        know: the shifts after it take it out."""
        delay = self._wire_s(13 + 2 * (2 + 7)) + b.t.t35_s * self.speed    # FC23, 7 words
        target = self.clock.utc() + dt.timedelta(seconds=delay)
        when = target + dt.timedelta(microseconds=(1000 - target.microsecond % 1000) % 1000)
        self.clock.sleep((when - target).total_seconds() / self.speed)
        self._cmd(b.set_utc, when, self.astro.site.dut1_s, self.astro.site.longitude_deg)
        return self._remeasure_time_offset()

    def _remeasure_time_offset(self) -> tuple[float, float]:
        self.timefilter.clear()                # the old samples describe the old clock
        self._req_delays.clear()
        return self._measure_time_offset(9)

    # ---- geometry ----

    side_of = staticmethod(G.side_of)
    axes_for = staticmethod(G.axes_for)
    sky_from_axes = staticmethod(G.sky_from_axes)

    def ideal_axes(self, ha: float, dec: float, side: int = PIER_EAST) -> tuple[float, float]:
        """Observed HA/Dec -> ideal axis angles: German (pier side) or alt-az (the azimuth nearest
        the middle of the axis's travel: seed 002 P2-3 step 6 against a reference azimuth)."""
        return self.axes.ideal_axes(self, ha, dec, side)

    def demand_axes(self, ha: float, dec: float, side: int) -> tuple[float, float]:
        """Observed HA/Dec -> the axis angles to drive to: ideal geometry, then the pointing model."""
        return self.pstate.model.demand(*self.ideal_axes(ha, dec, side))

    def _sky_of_axes(self, a1: float, a2: float) -> tuple[float, float, int]:
        """Axis angles -> observed HA, Dec and pier side (alt-az: PIER_UNKNOWN), through the model."""
        i1, i2 = self.pstate.model.ideal_from_axis(a1, a2)
        return self.axes.sky_of_ideal(self, i1, i2)

    def pointing(self, s: Optional[Status] = None, when: Optional[dt.datetime] = None) -> Pointing:
        """Where the mount points, at the instant of the status read (its counters' time)."""
        s = s or self.fresh()
        when = when or self.status_utc
        # the same status asked again (RightAscension, Declination, Altitude, ... of one poll):
        # the ERFA work once; the key changes with the status, the instant, the model and the site
        key = (id(s), when, id(self.pstate.model.fit_result), len(self.pstate.points), self.site_version)
        hit = self._pt_cache
        if hit is not None and hit[0] == key and hit[1] is s:
            return hit[2]
        pt = self._pointing(s, when)
        self._pt_cache = (key, s, pt)
        return pt

    _pt_cache = None
    site_version = 0

    def _pointing(self, s: Status, when: dt.datetime) -> Pointing:
        ha_axis = float(s.ra.angle_mas()) / MAS_PER_RAD
        dec_axis = float(s.dec.angle_mas()) / MAS_PER_RAD
        ha, dec, side = self._sky_of_axes(ha_axis, dec_axis)
        ra_app, dec_app = self.astro.observed_hd_to_apparent(ha, dec, when)
        az, alt = self.astro.observed_hd_to_altaz(ha, dec)
        return Pointing(when, ha_axis, dec_axis, side, ha, dec, ra_app, dec_app, az, alt)

    def _x_of(self, axis_status, angle_mas: float) -> int:
        a = (Fraction(angle_mas) - axis_status.zero_mas) % REV_MAS
        return int(a * axis_status.ppr / REV_MAS)

    def _within(self, s: Status, ha_axis: float, dec_axis: float) -> bool:
        """Would the board accept these axis angles?  (Its limits, from its own configuration.)"""
        ok = True
        for st, cfg, ang in ((s.ra, self.cfg[0], ha_axis), (s.dec, self.cfg[1], dec_axis)):
            x = self._x_of(st, ang * MAS_PER_RAD)
            ok = ok and cfg.x_min <= x <= cfg.x_max
        return ok

    def destination_side(self, ha: float, dec: float, s: Optional[Status] = None) -> int:
        s = s or self.fresh()
        return self.axes.destination_side(self, s, ha, dec)

    # ---- commands ----

    def _check_not_parked(self, s: Status) -> None:
        if s.ra.mode == C.MODE_PARKED or s.dec.mode == C.MODE_PARKED:
            raise E.Parked("the mount is parked: Unpark first")

    def slew_to_apparent(self, ra_h: float, dec_deg: float, side: Optional[int] = None) -> None:
        """SlewToCoordinatesAsync: topocentric apparent RA (hours) and Dec (degrees).

        side: force a pier side (writing SideOfPier); default: DestinationSideOfPier.
        """
        with self.lock:
            b = self._need()
            s = self.fresh()
            self._check_not_parked(s)
            at_limit = s.ra.mode == C.MODE_LIMIT or s.dec.mode == C.MODE_LIMIT
            if not s.ra.tracking and not at_limit:      # at a limit tracking cannot run: a goto is the way out
                raise E.InvalidOperation("SlewToCoordinates needs Tracking = true (use SlewToAltAz with tracking off)")
            when = self.clock.utc() + dt.timedelta(seconds=self.command_delay_s)
            az, zd, ha, dec = self.astro.apparent_to_observed(math.radians(ra_h * 15), math.radians(dec_deg), when)
            self.axes.before_sky_slew(self, s, math.radians(ra_h * 15), math.radians(dec_deg), ha, dec,
                                      90 - math.degrees(zd), side, when)
            side = self._slew_observed(b, s, ha, dec, 90 - math.degrees(zd), track=True, side=side, when=when)
            self.target = (ra_h, dec_deg)
            self.goto_pending = [ra_h, dec_deg, side, 0]

    def check_apparent_target(self, ra_h: float, dec_deg: float) -> int:
        """Raise what SlewToCoordinates would refuse for this target, without moving; return the pier side."""
        with self.lock:
            s = self.fresh()
            self._check_not_parked(s)
            when = self.clock.utc()
            az, zd, ha, dec = self.astro.apparent_to_observed(math.radians(ra_h * 15), math.radians(dec_deg), when)
            return self._check_observed(s, ha, dec, 90 - math.degrees(zd))

    def slew_to_altaz(self, az_deg: float, alt_deg: float) -> None:
        with self.lock:
            b = self._need()
            s = self.fresh()
            self._check_not_parked(s)
            if s.ra.tracking:
                raise E.InvalidOperation("SlewToAltAz needs Tracking = false")
            ha, dec = self.astro.altaz_to_observed_hd(math.radians(az_deg), math.radians(alt_deg))
            self._slew_observed(b, s, ha, dec, alt_deg, track=False)

    # ---- limits (docs/limits.md) ----

    def _arm_meridian_window(self, s: Status) -> None:
        """Send the meridian limits to the board as RA run-time limits; again after a Sync or
        restart (the machine coordinate of the meridian moves with the zero)."""
        w = self.axes.ra_axis_window(self)
        if w is None or s is None or not s.ra.calibrated or self._window_zero == s.ra.zero_mas:
            return
        lo_rad, hi_rad = w
        cfg = self.cfg[0]
        lo = cfg.x_min_profile if lo_rad is None else max(cfg.x_min_profile, self._x_of(s.ra, lo_rad * MAS_PER_RAD))
        hi = cfg.x_max_profile if hi_rad is None else min(cfg.x_max_profile, self._x_of(s.ra, hi_rad * MAS_PER_RAD))
        try:
            self._cmd(self._need().set_axis_limits, 0, lo, hi)
        except E.MountError as e:
            if self._window_zero != -1:
                log.warning("meridian limits not armed (%s): the RA axis stands outside them; slew inside", e)
            self._window_zero = -1
            return
        cfg.x_min, cfg.x_max = lo, hi
        self._window_zero = s.ra.zero_mas
        log.info("meridian limits armed: RA axis %d..%d pulses", lo, hi)

    def _watch_limits(self, s: Status) -> None:
        """While tracking, stop before the pointing crosses the horizon or the overhead limit:
        checked now and lead_s ahead (the pointing's own motion), latched and reported."""
        if s.ra.mode != C.MODE_TRACKING and s.dec.mode != C.MODE_TRACKING:
            return
        why = self._limit_ahead(self.pointing(s))
        if why is not None:
            self._cmd(self._need().abort)
            self.goto_pending = None
            self.moving = [0.0, 0.0]
            self.limit_latched = f"tracking stopped: {why}"
            log.error("limit: %s", self.limit_latched)

    def _limit_ahead(self, pt) -> Optional[str]:
        """The limit the pointing violates now, or would within lead_s of tracking."""
        why = self.limits.violation(math.degrees(pt.az), math.degrees(pt.alt))
        if why is None:
            later = pt.when + dt.timedelta(seconds=self.limits.lead_s)
            az, zd, _, _ = self.astro.apparent_to_observed(pt.ra_app, pt.dec_app, later)
            why = self.limits.violation(math.degrees(az), 90 - math.degrees(zd))
            if why is not None:
                why = f"within {self.limits.lead_s:g} s of tracking " + why
        return why

    def limit_report(self) -> dict:
        s = self.fresh()
        pt = self.pointing(s)
        board = {n: st.reason_name for n, st in (("ra", s.ra), ("dec", s.dec))
                 if st.reason in (C.REASON_SOFT_MAX, C.REASON_SOFT_MIN, C.REASON_SWITCH_POS, C.REASON_SWITCH_NEG)}
        meridian = None
        if s.ra.reason == C.REASON_SOFT_MAX and self._window_zero not in (None, -1):
            meridian = "the RA axis stopped at the meridian limit: slew to the target again (it flips)"
        return dict(self.limits.report(), latched=self.limit_latched, board_limits=board, meridian=meridian,
                    meridian_armed=self._window_zero not in (None, -1),
                    pointing_violates=self.limits.violation(math.degrees(pt.az), math.degrees(pt.alt)))

    def _check_observed(self, s, ha, dec, alt_deg, side=None) -> int:
        az, _ = self.astro.observed_hd_to_altaz(ha, dec)
        self.limits.check_altaz(math.degrees(az), alt_deg)
        if side is not None:
            if not self._within(s, *self.demand_axes(ha, dec, side)):
                raise E.InvalidValue("the requested pier side is outside the mount's limits for this target")
        else:
            side = self.destination_side(ha, dec, s)
        if side == PIER_UNKNOWN:
            raise E.InvalidValue(self.axes.no_side_message)
        return side

    def _slew_observed(self, b, s, ha, dec, alt_deg, track, side=None, when=None):
        side = self._check_observed(s, ha, dec, alt_deg, side)
        ha_axis, dec_axis = self.demand_axes(ha, dec, side)
        self.moving = [0.0, 0.0]
        self.goto_pending = None
        self._goto_axes_at(b, s, ha_axis, dec_axis, track, when)
        self.limit_latched = None              # a legal target: moving away from the limit
        self.at_home = False
        self.refresh()
        return side

    def _land(self, s: Status) -> None:
        """After a sky slew: touch up to the target's observed place *now*.

        The board lands on the place computed for the moment the slew began and
        tracks at the sidereal rate; the refraction of a moving target changes
        meanwhile (up to a few arcsec over a long slew), so the last approach is
        repeated from a fresh ERFA computation until within ``landing_arcsec``.
        """
        ra_h, dec_deg, side, n = self.goto_pending
        ra, de = math.radians(ra_h * 15), math.radians(dec_deg)
        # judged against the target at the instant the status describes (its board tick), not at
        # when a new command would arrive: the hour angle moves 15"/s, so comparing the axes then
        # with the target later called every landing 0.3-2" off and touched up for nothing
        _, _, ha, dec = self.astro.apparent_to_observed(ra, de, self.status_utc)
        ha_then, dec_then = self.demand_axes(ha, dec, side)
        now_ha = float(s.ra.angle_mas()) / MAS_PER_RAD
        now_dec = float(s.dec.angle_mas()) / MAS_PER_RAD
        err = math.hypot(wrap_pi(ha_then - now_ha) * math.cos(dec), wrap_pi(dec_then - now_dec)) * 206264.806
        if err <= self.landing_arcsec or n >= 3:
            self.goto_pending = None
            if self._corrected_rates_apply(s):
                self._apply_rates(s)          # from the landing on, follow the refracted path
            return
        self.goto_pending[3] = n + 1
        when = self.clock.utc() + dt.timedelta(seconds=self.command_delay_s)
        _, _, ha, dec = self.astro.apparent_to_observed(ra, de, when)
        ha_axis, dec_axis = self.demand_axes(ha, dec, side)
        self._goto_axes_at(self._need(), s, ha_axis, dec_axis, True, when)

    def _goto_axes_at(self, b, s: Status, ha_axis: float, dec_axis: float, track: bool, when) -> None:
        """Send a goto for axis angles computed for the instant ``when`` (host/mount/axes.py: on an
        equatorial mount a tracking goto goes in the board's own sidereal time)."""
        self.axes.goto_at(self, b, s, ha_axis, dec_axis, track, when)

    def sync_refusal(self, s: Status) -> Optional[str]:
        """Why a Sync is refused in this state, or None: not while the axes move (a slew, its
        stop, a MoveAxis, the lock-on to tracking, a calibration), a guide pulse runs, or parked
        - the board's zero would be set from a position that is not where the mount rests."""
        moving = (C.MODE_SLEWING, C.MODE_STOPPING, C.MODE_CALIBRATING)
        busy = [f"{n} axis {st.mode_name}" for n, st in (("RA", s.ra), ("Dec", s.dec)) if st.mode in moving]
        if busy or self.goto_pending is not None or any(self.moving):
            return "Sync refused: the mount is slewing (" + (", ".join(busy) or "a goto or MoveAxis runs") + \
                "); Sync once it has stopped"
        if s.ra.mode == C.MODE_PARKED or s.dec.mode == C.MODE_PARKED:
            return "Sync refused: the mount is parked; Unpark first"
        if s.ra.guiding or s.dec.guiding:
            return "Sync refused: a guide pulse is running; Sync between pulses"
        return None

    def sync_to_apparent(self, ra_h: float, dec_deg: float, rezero: bool = False) -> Optional[dict]:
        """Seed 000 P0-3: the mount now points at this apparent place.

        Refused (InvalidOperation, with the reason) while the mount moves, guides or is parked.
        Re-zeroes the board (its eq (12) constants) on the first Sync since the bridge connected,
        in sync mode "zero", after a board restart, or when asked (rezero: the action
        skyaxis:sync.rezero); otherwise adds a pointing-model point and refits
        (host/mount/pointing_state.py).  A Sync farther than ``sync_radius_deg`` from
        where the model says the mount points is refused with the distance, unless it re-zeroes
        as the first Sync or by request: one wrong star must not poison the model.  Returns the
        fit, if any."""
        with self.lock:
            b = self._need()
            s = self.refresh()
            why = self.sync_refusal(s)
            if why is not None:
                raise E.InvalidOperation(why)
            ps = self.pstate
            first = self.syncs_since_connect == 0
            if not (first or rezero):
                pt = self.pointing(s)
                sep = _separation_deg(pt.ra_app, pt.dec_app, math.radians(ra_h * 15), math.radians(dec_deg))
                if sep > self.sync_radius_deg:
                    raise E.InvalidValue(
                        f"Sync refused: the target is {sep:.2f} deg from where the mount points "
                        f"(RA {math.degrees(pt.ra_app) / 15:.4f} h, Dec {math.degrees(pt.dec_app):+.3f} deg); "
                        f"the plausibility radius is {self.sync_radius_deg:g} deg - a wrong star? To re-zero on "
                        "it deliberately use the action skyaxis:sync.rezero")
            self.target = (ra_h, dec_deg)
            self.syncs_since_connect += 1
            if ps.wants_rezero() or rezero:
                # the star's place at the instant of this status's counters against the axes'
                # angles then: a shift of the zero constants, right however late it runs (a
                # "the axis points at ... now" would be off by the tracking over the command's delay)
                when = self.status_utc
                _, _, ha, dec = self.astro.apparent_to_observed(math.radians(ra_h * 15), math.radians(dec_deg),
                                                                when)
                now_ha = float(s.ra.angle_mas()) / MAS_PER_RAD
                now_dec = float(s.dec.angle_mas()) / MAS_PER_RAD
                ha_axis, dec_axis = self.demand_axes(ha, dec, self.side_of(now_dec))
                self._cmd(b.shift_zero, _mas(ha_axis - now_ha), _mas(dec_axis - now_dec))
                s = self.refresh()
                ps.to_frame((s.ra.zero_mas, s.dec.zero_mas), ours=True)
                first_point = not ps.points and ps.sync_mode == "model"
                ps.needs_rezero = False
                if first_point:
                    return asdict(self._add_point(Point(ha, dec, ha_axis, dec_axis, when.isoformat(), "first Sync")))
                return None
            # a model point: the star's observed place at the instant the axes were read
            _, _, ha, dec = self.astro.apparent_to_observed(math.radians(ra_h * 15), math.radians(dec_deg),
                                                            self.status_utc)
            p = Point(ha, dec, float(s.ra.angle_mas()) / MAS_PER_RAD, float(s.dec.angle_mas()) / MAS_PER_RAD,
                      self.status_utc.isoformat())
            return asdict(self._add_point(p))

    def _add_point(self, p: Point):
        """Add a Sync point and refit; a point the refit refuses is not kept (the model stays as it was)."""
        try:
            return self.pstate.add(p)
        except ValueError as e:
            raise E.InvalidValue(f"Sync point not added: {e}") from None

    def abort_slew(self) -> None:
        with self.lock:
            b = self._need()
            s = self.fresh()
            self._check_not_parked(s)
            self.moving = [0.0, 0.0]
            self.goto_pending = None
            self._cmd(b.stop_slew)
            self.refresh()

    def set_tracking(self, on: bool) -> None:
        with self.lock:
            b = self._need()
            s = self.fresh()
            self._check_not_parked(s)
            if on:
                why = self._limit_ahead(self.pointing(s))
                if why is not None:
                    raise E.InvalidOperation(f"tracking refused: {why}; slew away from the limit first")
            if on:
                self.axes.before_tracking_on(self, s)
            self._cmd(b.set_tracking, on)
            if on:
                self._apply_rates()
            self.refresh()

    def offset_pulses(self, dx_ra: int, dx_dec: int) -> dict:
        """Move the axes by pulses, tracking kept (host/mount/offsets.py: seed 000 P0-5, P0-7)."""
        return offsets.offset_pulses(self, dx_ra, dx_dec)

    def offset_sky(self, d_ra_arcsec: float, d_dec_arcsec: float) -> dict:
        """Move the pointing by dRA (arcsec of RA), dDec (arcsec), tracking kept (seed 000 §5.4)."""
        return offsets.offset_sky(self, d_ra_arcsec, d_dec_arcsec)

    # ---- rates ----

    def _pulses_per_deg(self, axis_status) -> Fraction:
        return axis_status.ppr / 360

    def _sidereal_hz(self, s: Status) -> Fraction:
        """The board's sidereal tracking rate: its F (seed 000 §5.1), matched by the drive's gear."""
        return Fraction(self.cfg[0].track_hz)

    def _ra_track_hz(self, s: Status) -> Fraction:
        ratio = Fraction(DRIVE_RATES[self.tracking_rate]) / Fraction(DRIVE_RATES[0])
        return self._sidereal_hz(s) * ratio * (1 - Fraction(self.ra_rate))

    def _dec_track_hz(self, s: Status) -> Fraction:
        sign = -1 if self.side_of(float(s.dec.angle_mas()) / MAS_PER_RAD) == PIER_WEST else 1
        return sign * Fraction(self.dec_rate) / 3600 * self._pulses_per_deg(s.dec)

    def _corrected_rates_apply(self, s: Status) -> bool:
        """Refraction/model-corrected rates apply: correction on, sidereal rate, tracking, no slew or MoveAxis
        (alt-az: whenever the axes are not slewing - its tracking is nothing but these rates)."""
        return self.axes.corrected_rates_apply(self, s)

    def _path_hz(self, ra: float, dec: float, when: dt.datetime, side: int) -> tuple[Fraction, Fraction]:
        """Axis rates (pulses/s) along the refracted, model-corrected path of an apparent place over the
        next segment (host/mount/tracking.py); RightAscensionRate/DeclinationRate move the place."""
        from host.mount import tracking
        s = self.status
        ra_dot = self.ra_rate * 15 * 1.00273790935 / 206264.806   # s of RA per sidereal s -> rad/s
        dec_dot = self.dec_rate / 206264.806
        ideal = self.axes.path_ideal(self)
        r1, r2 = tracking.axis_rates_rad_s(self.astro, self.pstate.model, ra, dec, ra_dot, dec_dot, when, side,
                                           self.track_correction, self.track_update_s, ideal)
        self.track_rates_rad_s = (r1, r2)
        return (Fraction(r1 / (2 * math.pi)) * s.ra.ppr, Fraction(r2 / (2 * math.pi)) * s.dec.ppr)

    def _corrected_hz(self, s: Status) -> tuple[Fraction, Fraction]:
        """The path rates for where the mount points now."""
        pt = self.pointing(s)
        return self._path_hz(pt.ra_app, pt.dec_app, pt.when, pt.side)

    def _send_rates(self, hz: tuple[Fraction, Fraction]) -> None:
        b = self._need()
        self._cmd(b.set_track_rate, 0, hz[0])
        self._cmd(b.set_track_rate, 1, hz[1])
        self.rates_hz = hz

    def _apply_rates(self, s: Optional[Status] = None) -> None:
        b = self._need()
        s = s or self.fresh(0)
        if self.axes.stream(self, s):
            return
        if self._corrected_rates_apply(s):
            hz_ra, hz_dec = self._corrected_hz(s)
        else:
            hz_ra, hz_dec = self._ra_track_hz(s), self._dec_track_hz(s)
        self._cmd(b.set_track_rate, 0, hz_ra)
        self._cmd(b.set_track_rate, 1, hz_dec)

    def set_tracking_rate(self, rate: int) -> None:
        if rate not in DRIVE_RATES:
            raise E.InvalidValue(f"TrackingRate {rate} not supported: 0 sidereal, 1 lunar, 2 solar, 3 King")
        with self.lock:
            if rate != 0 and self.ra_rate != 0:
                raise E.InvalidOperation("RightAscensionRate offsets apply to the sidereal rate only: "
                                         "set RightAscensionRate = 0 first")
            self.tracking_rate = rate
            self._apply_rates()

    def set_ra_rate(self, s_per_sidereal_s: float) -> None:
        lim = self.max_rate_deg_s() * 3600 / 15 / 2       # half the slew speed, in s of RA per s
        if not -lim <= s_per_sidereal_s <= lim:
            raise E.InvalidValue(f"RightAscensionRate {s_per_sidereal_s} out of range -{lim:g}..{lim:g} "
                                 "s of RA per sidereal s (half the slew speed)")
        with self.lock:
            if self.tracking_rate != 0 and s_per_sidereal_s != 0:
                raise E.InvalidOperation("RightAscensionRate needs TrackingRate = sidereal (0)")
            self.ra_rate = s_per_sidereal_s
            self._apply_rates()

    # ---- moving objects (issue 7 item 7) ----

    def follow_ephemeris(self, path: str) -> dict:
        """Slew to a moving object's topocentric apparent place now and track it: the rates
        (RightAscensionRate / DeclinationRate) follow its ephemeris, refreshed every update."""
        from host.ephemeris.ephemeris import Ephemeris
        from host.ephemeris.formats import read
        eph = Ephemeris(read(path))
        with self.lock:
            now = self.clock.utc() + dt.timedelta(seconds=self.command_delay_s)
            ra, dec = eph.apparent(now, self.astro.site)      # refuses a time outside the table
            self.ephemeris = eph
            self._ephemeris_rates()
            self.slew_to_apparent(math.degrees(ra) / 15, math.degrees(dec))
            self._apply_rates()
            return {"object": eph.table.name, "ra_h": math.degrees(ra) / 15, "dec_deg": math.degrees(dec),
                    "ra_rate": self.ra_rate, "dec_rate": self.dec_rate}

    def stop_ephemeris(self) -> None:
        with self.lock:
            self.ephemeris = None
            self.ra_rate = self.dec_rate = 0.0
            if self.board is not None:
                self._apply_rates()

    def _ephemeris_rates(self) -> None:
        try:
            self.ra_rate, self.dec_rate = self.ephemeris.rates(self.clock.utc(), self.astro.site)
        except ValueError as e:                       # the table has run out: stop following, say so
            log.error("moving object: %s; back to sidereal tracking", e)
            self.ephemeris = None
            self.ra_rate = self.dec_rate = 0.0

    def set_dec_rate(self, arcsec_s: float) -> None:
        lim = self.max_rate_deg_s() * 3600 / 2
        if not -lim <= arcsec_s <= lim:
            raise E.InvalidValue(f"DeclinationRate {arcsec_s} out of range -{lim:g}..{lim:g} arcsec/s "
                                 "(half the slew speed)")
        with self.lock:
            self.dec_rate = arcsec_s
            self._apply_rates()

    # ---- guiding (host/mount/guiding.py) ----

    def set_guide_rate(self, axis: int, deg_s: float) -> None:
        guiding.set_guide_rate(self, axis, deg_s)

    def pulse_guide(self, direction: int, duration_ms: int) -> None:
        guiding.pulse_guide(self, direction, duration_ms)

    def is_pulse_guiding(self) -> bool:
        return guiding.is_pulse_guiding(self)

    # ---- move, park, home ----

    def max_rate_deg_s(self) -> float:
        return self.cfg[0].profile["slew_mdeg_s"] / 1000 if self.connected else 1.0

    def move_axis(self, axis: int, rate_deg_s: float) -> None:
        if axis not in (0, 1):
            raise E.InvalidValue(f"MoveAxis axis {axis} invalid: 0 primary (RA), 1 secondary (Dec)")
        vmax = self.max_rate_deg_s()
        if abs(rate_deg_s) > vmax:
            raise E.InvalidValue(f"MoveAxis rate {rate_deg_s} deg/s out of range -{vmax}..{vmax} deg/s")
        with self.lock:
            b = self._need()
            s = self.fresh()
            self._check_not_parked(s)
            st = s.ra if axis == 0 else s.dec
            base = Fraction(0)
            if st.tracking:               # MoveAxis adds to the tracking motion
                base = self.axes.move_base_hz(self, s, axis)
            hz = base + Fraction(rate_deg_s) * self._pulses_per_deg(st)
            hz = Fraction(hz).limit_denominator(65536)
            whole = hz.numerator // hz.denominator
            self._cmd(b.command, R.CMD_MOVE_AXIS, axis, whole, hz.numerator - whole * hz.denominator,
                      hz.denominator - 1)
            self.moving[axis] = rate_deg_s
            if rate_deg_s == 0 and not st.tracking:
                x = s.ra.x if axis == 0 else s.dec.x
                other = s.dec.x if axis == 0 else s.ra.x
                xr, xd = (x, other) if axis == 0 else (other, x)
                self._cmd(b.goto_axes, xr, xd, False)
            self.at_home = False
            self.refresh()

    # park and home: host/mount/park.py

    def park(self) -> None:
        parking.park(self)

    def unpark(self) -> None:
        parking.unpark(self)

    def set_park(self) -> None:
        parking.set_park(self)

    def _send_park(self) -> None:
        parking.send_park(self)

    def find_home(self) -> None:
        parking.find_home(self)

    def is_at_home(self) -> bool:
        return parking.is_at_home(self)

    # ---- site ----

    def set_site(self, **kw) -> None:
        with self.lock:
            site = self.astro.site
            old = {k: getattr(site, k) for k in kw}
            for k, v in kw.items():
                setattr(site, k, v)
            try:
                site.validate()
            except ValueError as e:
                for k, v in old.items():
                    setattr(site, k, v)
                raise E.InvalidValue(str(e)) from None
            self.state.site.update(kw)
            self.state.save(self.state_path)
            self.site_version += 1
            if self.board is not None and "longitude_deg" in kw:
                self.sync_time()
