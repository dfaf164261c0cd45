"""The one published state of the mount: an immutable, board-dated snapshot every face reads.

The domain builds a ``MountState`` after every status read and every command (``compose``), and
publishes it with one assignment; Alpaca, LX200, the console, EPICS and the actions read the
newest one (``MountModel.state()``) and never compute a state from board modes themselves, never
take the domain's lock and never wait for the link. So every face answers the same question the
same way at the same instant, and answers at once whatever the link does: while the state is
fresh from it, and with ``board unreachable since ...`` once it is older than the link's limit.

Slewing is ASCOM's: any motion a client must wait for - a goto and its touch-ups, MoveAxis, a
calibration, a park, an offset, an axis braking or slewing, the lock-on to tracking.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field

import regmap as R
from axis import codes as C

from host.link.client import Status
from host.mount.sky import PIER_UNKNOWN, Pointing

MOVING_MODES = (C.MODE_SLEWING, C.MODE_STOPPING, C.MODE_CALIBRATING)
MOTION_NAMES = {"goto": "a goto", "altaz-goto": "an alt-az goto", "move": "MoveAxis", "park": "a park",
                "home": "the calibration (home)", "offset": "an offset move"}


@dataclass(frozen=True)
class MountState:
    seq: int                              # publication number, from 1
    connected: bool
    mount_type: str                       # "german" or "altaz"
    status: Status | None = None       # the board's own read this state is built on
    when: dt.datetime | None = None    # UTC of the status's counters (the board's clock)
    read_s: float = -1e9                  # host monotonic() of the status's arrival
    counters_s: float = -1e9              # host monotonic() of the counters' tick
    pointing: Pointing | None = None
    slewing: bool = False
    moving: str = ""                      # what moves, in words ("" when nothing)
    intent: dict | None = None         # the live motion intent (host/mount/intent.py)
    move_rates_deg_s: tuple = (0.0, 0.0)  # MoveAxis rates in force
    tracking: bool = False
    tracking_rate: int = 0
    ra_rate: float = 0.0                  # s of RA per sidereal s
    dec_rate: float = 0.0                 # arcsec per SI s
    guide_rate_ra_deg_s: float = 0.0
    guide_rate_dec_deg_s: float = 0.0
    guiding: tuple = (False, False)       # the board's guide engines (RA, Dec) at the counters' tick
    at_park: bool = False
    at_home: bool = False
    pier_side: int = PIER_UNKNOWN
    calibrated: bool = False
    link: str = "ok"                      # "ok", "degraded", "down"
    link_since: str | None = None
    link_error: str = ""
    faults: tuple = ()                    # what an observer must see in red
    needs: str | None = None           # what the mount needs before it can move
    interrupted: str | None = None     # an interrupted motion's report, until its client took it
    restarts: int = 0
    recovering: str | None = None
    limit_latched: str | None = None
    target: tuple = (None, None)          # RA h, Dec deg of the last goto or Sync
    time_offset_ms: float | None = None
    time_uncertainty_ms: float | None = None
    moving_object: str | None = None
    settle_s: int = 0
    pad_rate: str = ""                    # the hand pad's rate: guide, centre, slew
    pad_moving: bool = False              # the hand pad moves an axis (Slewing then)
    st4_guiding: bool = False             # an ST-4 press guides an axis now
    inputs_note: str = ""                 # the last ST-4 / hand-pad press the board refused
    park_position: dict | None = None  # where it parks (host/mount/park.py position), None uncalibrated
    pec: dict = field(default_factory=dict)             # record, model, playback (pec_state.summary)
    pointing_model: dict = field(default_factory=dict)  # points, fit, Sync mode (pointing_state.summary)
    limits: dict = field(default_factory=dict)          # the configured limits and a latched stop
    extra: dict = field(default_factory=dict)

    def age_s(self, now_s: float) -> float:
        return now_s - self.read_s


def _moving(s: Status, intent) -> str:
    busy = [f"{n} axis {st.mode_name}" for n, st in (("RA", s.ra), ("Dec", s.dec)) if st.mode in MOVING_MODES]
    if s.pad_moving:                      # the hand pad (its move may be locked on: mode tracking)
        busy.insert(0, f"the hand pad ({R.PAD_RATE_NAMES[s.pad_rate]} rate)")
    if intent is not None:
        busy.insert(0, MOTION_NAMES.get(intent.kind, intent.kind))
    return ", ".join(busy)


def faults(m, s: Status) -> tuple:
    """Latched faults and limits, drive alarms, a restart being recovered from, the link's health
    when it is not ok (docs/link.md), a slew the board did not finish."""
    out = []
    if s.estop:
        out.append("EMERGENCY STOP latched" + (" - the loop is open" if s.estop_open else
                                               " - the loop is closed: clear it (skyaxis:clear)"))
    elif s.estop_open:
        out.append("EMERGENCY STOP loop open")
    names = m.axes.axis_names
    for n, st in zip(names, (s.ra, s.dec)):
        if st.mode in (C.MODE_FAULT, C.MODE_LIMIT):
            out.append(f"{n} axis {st.mode_name}: {st.reason_name}")
        if st.drive_alarm:
            out.append(f"{n} drive alarm")
    if s.inputs_unreachable and s.input_state & R.INS_FITTED:
        out.append("the ST-4 port and hand pad do not answer (their I/O expander on I2C1: docs/wiring.md)")
    if m.limits_watch.latched:
        out.append(f"tracking stopped at a limit: {m.limits_watch.latched}")
    if m.recovery.step:
        out.append(f"recovering from a board restart ({m.recovery.step})")
    h = m.poller.health
    if h.state != "ok":
        out.append(f"board link {h.state} since {h.since_utc}: {h.last_error} (the position shown is the last read)")
    if m.motion.interrupted:
        out.append(m.motion.interrupted)
    return tuple(out)


def compose(m, seq: int) -> MountState:
    """The state of the mount now, from the domain's parts and the last status read."""
    h = m.poller.health
    base = dict(seq=seq, connected=m.connected, mount_type=m.axes.name, link=h.state, link_since=h.since_utc,
                link_error=h.last_error, restarts=m.recovery.restarts, recovering=m.recovery.step,
                interrupted=m.motion.interrupted, limit_latched=m.limits_watch.latched, target=m.slews.target,
                time_offset_ms=m.board_clock.offset_ms, time_uncertainty_ms=m.board_clock.uncertainty_ms,
                tracking_rate=m.rates.tracking_rate, ra_rate=m.rates.ra_rate, dec_rate=m.rates.dec_rate,
                guide_rate_ra_deg_s=m.guiding.rate_ra_deg_s, guide_rate_dec_deg_s=m.guiding.rate_dec_deg_s,
                moving_object=None if m.rates.ephemeris is None else m.rates.ephemeris.table.name,
                at_home=m.park_home.at_home, settle_s=m.slews.settle_s, pointing_model=m.pstate.summary(),
                limits=_limits(m))
    s = m.status
    if s is None or not m.connected:
        return MountState(**base)
    it = m.motion.live_intent()
    moving = _moving(s, it)
    when = m.status_utc
    pt = m.sky.pointing(s, when)
    return MountState(
        **base, status=s, when=when, read_s=s.rx_s,
        counters_s=s.rx_s - s.wire_reply_s - s.tick_age_us / 1e6 / m.speed,
        pointing=pt, slewing=bool(moving), moving=moving, intent=None if it is None else it.report(),
        move_rates_deg_s=m.motion.moving_rates(),
        tracking=s.ra.tracking, guiding=(s.ra.guiding, s.dec.guiding),
        at_park=s.ra.mode == C.MODE_PARKED and s.dec.mode == C.MODE_PARKED,
        pier_side=pt.side, calibrated=s.ra.calibrated and s.dec.calibrated,
        faults=faults(m, s), needs=m.recovery.needs(s),
        pad_rate=R.PAD_RATE_NAMES[s.pad_rate] if s.pad_rate < len(R.PAD_RATE_NAMES) else "",
        pad_moving=s.pad_moving, st4_guiding=s.st4_guiding, inputs_note=s.last_input_refusal,
        park_position=m.park_home.position(s), pec=m.pec.summary(s))


def _limits(m) -> dict:
    lim = m.limits
    return {"min_alt_deg": lim.min_alt_deg, "max_alt_deg": lim.max_alt_deg,
            "meridian_past_deg": lim.meridian_past_deg, "meridian_before_deg": lim.meridian_before_deg,
            "horizon": lim.horizon.source if lim.horizon else "", "latched": m.limits_watch.latched}
