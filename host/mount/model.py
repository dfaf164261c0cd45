"""The mount domain shared by every face (Alpaca, LX200, the console, EPICS): the composition of its parts.

Is handed its board link (host/link, on a port the wiring chose) and its clock, and composes the
parts that own the mount's truth, each with its own state behind a small internal API
(``board()``, ``command()``, ``refresh()``, ``fresh()``, ``state()``):

  poller.py       the status poller that never dies, the link's health
  board_clock.py  every status dated by the board's clock; the board kept within 0.5 ms of UTC
  state.py        the one published, board-dated ``MountState`` every face reads
  intent.py       motion only on a client's word: one motion intent, its lifecycle and reports
  restarts.py     a restart seen by more than one number; what is restored without moving
  sky.py          sky <-> axes, pier side (German equatorial geometry: axes.py)
  slews.py        gotos and their landing, MoveAxis, abort      sync.py    Sync (seed 000 P0-3)
  rates.py        tracking, drive rates, offsets, ephemerides  pulse_guiding.py  guide rates, pulses
  park.py         park position, park/unpark, home (calibration) offsets.py  moves by pulses / sky offsets
  limit_watch.py  the meridian window, tracking stopped before the horizon
  pointing_state.py, pec_state.py, limits.py, tracking.py, altaz_stream.py

A face reads ``state()`` (never the link: the answer is at once, from the newest state, or
``board unreachable since ...`` once it is older than the link's limit) and calls the commands
below; a command fails at once while the link is down, else runs under the domain's lock and
publishes the state it leaves.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import threading

import regmap as R
from axis import codes as C

from host.astro.astrometry import Astrometry, Site
from host.link import BoardClient, CommandRefused, LinkError
from host.link.client import Status
from host.mount import errors as E
from host.mount.board_clock import BoardClock
from host.mount.bridge_state import BridgeState
from host.mount.hand_controls import HandControls
from host.mount.intent import Motion
from host.mount.limit_watch import LimitWatch
from host.mount.offsets import Offsets
from host.mount.park import ParkHome
from host.mount.poller import Poller
from host.mount.pulse_guiding import PulseGuiding
from host.mount.rates import Rates
from host.mount.restarts import Recovery, restart_signs
from host.mount.sky import PIER_EAST, PIER_UNKNOWN, PIER_WEST, Pointing, Sky  # noqa: F401  (the faces' names)
from host.mount.slews import Slews
from host.mount.state import MountState, compose
from host.mount.sync import Syncs
from host.units import DRIVE_RATES  # noqa: F401  (the faces' name)

log = logging.getLogger("skyaxis.mount")
LOCK_SLICE_S = 0.05                # a command waiting for the domain looks at the link this often


def client_command(fn):
    """A client's command: refused at once while the link is down, else run alone (the domain's
    lock) and the state it leaves published."""
    @functools.wraps(fn)
    def run(self, *args, **kw):
        with self.exclusive():
            return fn(self, *args, **kw)
    return run


class MountModel:
    def __init__(self, link: BoardClient, clock, site: Site | None = None, state_path: str | None = None,
                 auto_calibrate: bool = False, min_altitude_deg: float = 0.0, poll_hz: float = 10.0,
                 time_check_s: float = 60.0, pointing_path: str | None = None,
                 track_correction: str = "off", track_update_s: float | None = None,
                 mount_type: str = "german", pec_path: str | None = None,
                 backlash_arcsec: tuple[float, float] = (0.0, 0.0), backlash_rate_arcsec_s: float = 150.0,
                 pec_parts: str = "", limits=None, sync_radius_deg: float = 2.0):
        from host.mount import axes
        from host.mount.limits import Limits
        from host.mount.pec_state import PecState
        from host.mount.pointing_state import PointingState
        self.link = link
        # the clock (monotonic(), sleep(), utc()/now()): the wall clock, a paced simulation's or
        # a virtual one; its .speed converts wall-clock delays (wire times) into its own seconds
        self.clock = clock
        self.speed = getattr(clock, "speed", 1.0)
        self.state_path = state_path
        self.bridge_state = BridgeState.load(state_path)
        site = site or Site()
        for k, v in self.bridge_state.site.items():
            if hasattr(site, k):
                setattr(site, k, v)
        self.astro = Astrometry(site)
        self.axes = axes.for_mount_type(mount_type)     # German equatorial or alt-az (host/mount/axes.py)
        self.pstate = PointingState(site.latitude_deg, pointing_path, self.axes.frame)
        self.limits = limits if limits is not None else Limits(min_alt_deg=min_altitude_deg)
        self.limits.validate()
        self.lock = threading.RLock()
        self.cfg = None                    # the board's AxisConfig pair, read at connect
        self.connected = False
        self.status: Status | None = None
        self.status_time = -1e9            # clock.monotonic() of the last good status read
        self.status_utc = clock.utc()      # the UTC of its counters (board_clock.date)
        self.motion = Motion(clock)
        self.poller = Poller(self, 1.0 / poll_hz)
        self.board_clock = BoardClock(self, time_check_s)
        self.recovery = Recovery(self, auto_calibrate)
        self.sky = Sky(self)
        self.rates = Rates(self, track_correction, track_update_s)
        self.slews = Slews(self)
        self.syncs = Syncs(self, sync_radius_deg)
        self.guiding = PulseGuiding(self)
        self.park_home = ParkHome(self)
        self.offsets = Offsets(self)
        self.limits_watch = LimitWatch(self)
        self.hand_controls = HandControls(self)
        self.pec = PecState(self, pec_path, backlash_arcsec, backlash_rate_arcsec_s, pec_parts)
        self.reference_az = math.pi          # centre of the azimuth axis's travel (cable wrap)
        self.seq = 0
        self.published = compose(self, 0)

    @property
    def altaz(self) -> bool:
        """An alt-azimuth mount (else German equatorial): for the faces' answers (AlignmentMode...)."""
        return self.axes.name == "altaz"

    # ---- connection ----

    def connect(self, poller: bool = True) -> None:
        """Open the link, read the board's profiles, set its clock, restore park/PEC/limits, then poll
        it (poller=False: the caller runs poll_once, as a virtual-time test or an event loop does).
        An uncalibrated board is calibrated only if the configuration opts in (auto_calibrate): a
        calibration moves the axes, so it otherwise waits for a client's FindHome or Unpark."""
        with self.lock:
            if self.connected:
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
            self.connected = True
            self.status = None
            self.syncs.since_connect = 0
            self.poller.health = type(self.poller.health)(since_utc=self.clock.utc().isoformat())
            s = self.refresh()
            self.hand_controls.apply(s.pad_rate)        # the ST-4 port (off on alt-az), the pad's rate
            self.board_clock.sync()
            if s.ra.tracking:
                self.motion.tracking_owner = "connect"     # a client connected to a tracking mount
            if self.recovery.auto_calibrate and not (s.ra.calibrated and s.dec.calibrated):
                log.info("board uncalibrated: running the power-on calibration (auto_calibrate, seed 000 P0-2)")
                self.park_home.calibrate(owner="auto-calibrate")
            elif s.ra.calibrated and s.dec.calibrated:
                self.recovery.restore(s)
            self.publish()
        if poller and getattr(self.clock, "runs_threads", True):
            self.poller.start()             # a virtual clock's owner polls (runs_threads False)

    def disconnect(self) -> None:
        self.poller.stop()
        with self.lock:
            if self.connected:
                self.link.close()
            self.connected = False
            self.publish()

    def poll_once(self) -> None:
        """One poll (host/mount/poller.py): never raises; every failure is counted and reported."""
        self.poller.poll_once()

    # ---- the internal API of the parts ----

    def board(self) -> BoardClient:
        if not self.connected:
            raise E.NotConnected("not connected: set Connected = true first")
        return self.link

    def command(self, fn, *args):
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

    def refresh(self) -> Status:
        """Read the status now: dated, checked for a restart, the motion's steps taken, published."""
        with self.lock:
            b = self.board()
            try:
                s = b.read_status()
            except LinkError as e:
                raise E.DriverError(f"board not answering: {e}") from None
            prev = self.status
            self.poller.ok(s.rx_s - self.status_time if prev is not None else 0.0)
            self.status, self.status_time = s, s.rx_s
            self.pstate.to_frame((s.ra.zero_mas, s.dec.zero_mas))
            self.status_utc = self.board_clock.date(s)
            if prev is not None:
                signs = restart_signs(prev, s, self.motion.live(kind="home"),
                                      self.cfg[0].profile["tick_ms"] / 1000, self.speed)
                if s.estop and not prev.estop:
                    self.motion.end("aborted", "the emergency stop opened")
                    self.motion.tracking_owner = None
                    log.error("EMERGENCY STOP: both axes braked to rest, the drives off; close the loop, "
                              "then clear it")
                if signs:
                    self.recovery.restarted(prev, s, signs)
                elif s.watchdog_trips != prev.watchdog_trips:
                    self.recovery.watchdog_stopped(s)
            self.pec.on_status(self.status_utc.timestamp(), s)
            self.slews.on_status(s)
            self.park_home.on_status(s)
            self.offsets.on_status(s)
            self.motion.stopped_short(s, self.clock.monotonic(), self.speed)
            self.publish()
            return s

    def fresh(self, max_age_s: float = 0.25) -> Status:
        """A status at most max_age_s old for a command; a new read if the last is older."""
        age = self.clock.monotonic() - self.status_time
        if self.status is not None and age <= max_age_s:
            return self.status
        self.fail_if_down()
        return self.refresh()

    def publish(self) -> MountState:
        """Build and publish the state (one assignment: readers never see half of it)."""
        self.seq += 1
        self.published = compose(self, self.seq)
        return self.published

    def state(self, max_age_s: float | None = None) -> MountState:
        """The newest published state, for the faces: never waits for the link or the lock. Refused
        with ``board unreachable since ...`` once it is older than the link's limit (max_age_s,
        default the poller's down_after_s) - a position is never handed out as new."""
        st = self.published
        if not st.connected:
            raise E.NotConnected("not connected: set Connected = true first")
        limit = self.poller.down_after_s if max_age_s is None else max_age_s
        age = st.age_s(self.clock.monotonic())
        if st.status is None or age > limit:
            h = self.poller.health
            raise E.DriverError(f"board unreachable since {h.since_utc or st.when} (no status for {age:.1f} s): "
                                f"{h.last_error or 'no answer'}")
        return st

    def fail_if_down(self) -> None:
        if self.connected and self.status is not None:
            age = self.clock.monotonic() - self.status_time
            if age > self.poller.down_after_s:
                h = self.poller.health
                raise E.DriverError(f"board unreachable since {h.since_utc} (no status for {age:.1f} s): "
                                    f"{h.last_error or 'no answer'}")

    @contextlib.contextmanager
    def exclusive(self):
        """The domain alone, for one command: while another holds it, the link is watched and the
        wait given up once the board is unreachable (a request never waits out a dead link)."""
        self.fail_if_down()
        while not self.lock.acquire(timeout=LOCK_SLICE_S):
            self.fail_if_down()
        try:
            yield
        finally:
            try:
                self.publish()
            finally:
                self.lock.release()

    def call(self, fn, *args, **kw):
        """Run a domain operation alone (the pointing model's and PEC's actions); the state it
        leaves on the board is read and published."""
        with self.exclusive():
            out = fn(*args, **kw)
            if self.connected:
                self.refresh()
            return out

    def on_board_lost(self) -> None:
        """The board restarted: forget what it forgot (parts' caches of its state)."""
        self.park_home.at_home = False
        self.limits_watch.forget()
        self.board_clock.forget()

    # ---- checks the parts share ----

    def check_not_parked(self, s: Status) -> None:
        if s.ra.mode == C.MODE_PARKED or s.dec.mode == C.MODE_PARKED:
            raise E.Parked("the mount is parked: Unpark first")

    def check_calibrated(self, s: Status, what: str = "motion") -> None:
        why = self.recovery.needs(s)
        if why is not None:
            raise E.InvalidOperation(f"{what} refused: {why}")

    def pointing(self, s: Status | None = None, when=None) -> Pointing:
        """Where the mount points at a status's instant (default: the newest status)."""
        s = s or self.fresh()
        return self.sky.pointing(s, when or self.status_utc)

    def max_rate_deg_s(self) -> float:
        return self.cfg[0].profile["slew_mdeg_s"] / 1000 if self.connected else 1.0

    # ---- the faces' questions (from the published state, no read) ----

    def is_pulse_guiding(self) -> bool:
        """From the published state and the acknowledged pulses (pulse_guiding.py)."""
        st = self.state()
        return self.guiding.is_guiding(st.status, st.counters_s)

    def destination_side_of(self, ra_h: float, dec_deg: float) -> int:
        """The pier side a goto to this apparent place would take now."""
        st = self.state()
        if not self.axes.has_pier_side:
            return PIER_UNKNOWN
        _, _, ha, dec = self.astro.apparent_to_observed(math.radians(ra_h * 15), math.radians(dec_deg),
                                                        self.clock.now())
        return self.sky.destination_side(st.status, ha, dec)

    def take_interrupted(self, owner: str | None = None) -> str | None:
        """The interrupted motion's report, once, to the client that asked for it."""
        return self.motion.take_report(owner)

    def wait_motion(self, owner: str | None, timeout_s: float = 400) -> None:
        """A synchronous slew's wait (slews.py): until nothing moves, then the settle time."""
        self.slews.wait(owner, timeout_s)

    def sync_refusal(self, s: Status) -> str | None:
        return self.syncs.refusal(s)

    def link_health(self) -> dict:
        return self.poller.report()


# The faces' commands: each runs one part's method alone (client_command: refused at once while the
# link is down, the state it leaves published). ``owner`` names the client a motion belongs to.
COMMANDS = {
    "slew_to_apparent": "slews.slew_to_apparent",      # (ra_h, dec_deg, side=None, owner=None)
    "check_apparent_target": "slews.check_apparent_target",
    "slew_to_altaz": "slews.slew_to_altaz",            # (az_deg, alt_deg, owner=None)
    "abort_slew": "slews.abort",
    "move_axis": "slews.move_axis",                    # (axis, rate_deg_s, owner=None)
    "set_slew_settle": "slews.set_settle",
    "sync_to_apparent": "syncs.to_apparent",           # (ra_h, dec_deg, rezero=False)
    "set_tracking": "rates.set_tracking",              # (on, owner=None)
    "set_tracking_rate": "rates.set_tracking_rate",
    "set_ra_rate": "rates.set_ra_rate",                # s of RA per sidereal s
    "set_dec_rate": "rates.set_dec_rate",              # arcsec per SI s
    "follow_ephemeris": "rates.follow_ephemeris",      # (path, owner=None)
    "stop_ephemeris": "rates.stop_ephemeris",
    "set_guide_rate": "guiding.set_rate",              # (axis, deg_s)
    "pulse_guide": "guiding.pulse",                    # (direction 0 N 1 S 2 E 3 W, duration_ms)
    "park": "park_home.park", "unpark": "park_home.unpark", "set_park": "park_home.set_park",
    "set_park_at": "park_home.set_park_at",            # (ha_h, dec_deg) or (az_deg=, alt_deg=)
    "default_park": "park_home.default_park",          # the board's own park position (mid-travel)
    "find_home": "park_home.find_home",                # (owner=None)
    "offset_pulses": "offsets.pulses",                 # seed 000 P0-5, P0-7: (dx_ra, dx_dec, owner=None)
    "offset_sky": "offsets.sky",                       # seed 000 section 5.4: (d_ra_arcsec, d_dec_arcsec, owner)
    "set_site": "sky.set_site", "set_refraction": "sky.set_refraction",
    "limit_report": "limits_watch.report_now",
    "clear_fault": "park_home.clear_fault",            # the E-stop (its loop closed) and latched faults
    "set_pad_rate": "hand_controls.set_rate",          # the hand pad's rate: guide, centre, slew
}


def _delegate(name: str, path: str):
    part, method = path.split(".")

    def run(self, *args, **kw):
        return getattr(getattr(self, part), method)(*args, **kw)
    run.__name__ = name
    run.__doc__ = f"{path}, alone (client_command)."
    return client_command(run)


for _name, _path in COMMANDS.items():
    setattr(MountModel, _name, _delegate(_name, _path))
