"""Motion only on a client's word: every motion the bridge commands belongs to one motion intent.

An intent is what a client asked for - a goto, a MoveAxis, a park, a calibration (FindHome,
Unpark of a board that lost its calibration), an offset - with an explicit lifecycle:

    requested -> running -> landed | aborted | interrupted

``requested`` while its first command is on its way, ``running`` once the board took it. Its
touch-ups (a goto's repeated last approach), its completion and its recovery are *steps of the
intent*, never new motion: a step is sent only while the intent is live (``Motion.live``). A board
restart, a lost calibration, a watchdog stop, an abort, a limit or a new client command ends it;
an ended intent never sends another command. An *interrupted* intent (the board restarted or its
watchdog stopped it) is reported once to the client that asked (``take_report``), and to anyone
who looks in the published state (``MountState.interrupted``) until then.

Tracking is a standing request, not a finite motion: ``Motion.tracking_owner`` says who turned it
on. The bridge's own rate updates (refraction and model corrections, an alt-az mount's streamed
segments) are steps of that request and stop with it; a board restart ends it, so a board that
comes back tracking by itself is never driven by the bridge until a client asks again.
"""

from __future__ import annotations

import logging
from collections import deque
from dataclasses import dataclass, field

from axis import codes as C

log = logging.getLogger("skyaxis.mount")

REQUESTED, RUNNING = "requested", "running"
LANDED, ABORTED, INTERRUPTED = "landed", "aborted", "interrupted"
LIVE = (REQUESTED, RUNNING)

# the kinds a client waits for (ASCOM Slewing is true while one of them is live)
GOTO, ALTAZ_GOTO, MOVE, PARK, HOME, OFFSET = "goto", "altaz-goto", "move", "park", "home", "offset"
KINDS = (GOTO, ALTAZ_GOTO, MOVE, PARK, HOME, OFFSET)
MOVING = (C.MODE_SLEWING, C.MODE_STOPPING, C.MODE_CALIBRATING)


@dataclass
class Intent:
    id: int
    kind: str
    owner: str | None                 # the client that asked ("alpaca:7", "lx200", "console", ...)
    started_s: float                     # the clock's monotonic()
    boot_id: int | None = None        # the board it runs on (a restart ends it)
    target: tuple = ()                   # a goto's (ra_h, dec_deg, side); a MoveAxis's rates
    phase: str = REQUESTED
    why: str = ""                        # how it ended
    touchups: int = 0
    rates_deg_s: list = field(default_factory=lambda: [0.0, 0.0])   # MoveAxis, per axis

    @property
    def live(self) -> bool:
        return self.phase in LIVE

    def report(self) -> dict:
        return {"id": self.id, "kind": self.kind, "owner": self.owner, "phase": self.phase,
                "why": self.why, "touchups": self.touchups}


class Motion:
    """The domain's one current intent, its end, and the reports owed to clients."""

    def __init__(self, clock):
        self.clock = clock
        self.current: Intent | None = None
        self.ids = 0
        self.history: deque = deque(maxlen=64)       # ended intents, newest last
        self.interrupted: str | None = None       # an interrupted intent's report, until taken
        self.interrupted_owner: str | None = None
        self.tracking_owner: str | None = None    # who asked for tracking (None: nobody since restart)

    # ---- lifecycle ----

    def begin(self, kind: str, owner: str | None, boot_id: int | None = None, target: tuple = ()) -> Intent:
        """A client's new motion: whatever ran is superseded (aborted), never resumed."""
        if kind not in KINDS:
            raise ValueError(f"intent kind {kind!r}: one of {', '.join(KINDS)}")
        self.end(ABORTED, f"superseded by a new {kind} command")
        self.ids += 1
        self.current = Intent(self.ids, kind, owner, self.clock.monotonic(), boot_id, tuple(target))
        return self.current

    def started(self, intent: Intent) -> None:
        """The board took the intent's first command."""
        if intent is self.current and intent.phase == REQUESTED:
            intent.phase = RUNNING

    def failed(self, intent: Intent, why: str) -> None:
        """Its first command was refused or not answered: the intent never ran."""
        if intent is self.current and intent.live:
            self.end(ABORTED, why)

    def end(self, outcome: str, why: str = "") -> Intent | None:
        """End the live intent (if any) with this outcome; an interrupted one is reported once."""
        it = self.current
        if it is None or not it.live:
            return None
        it.phase, it.why = outcome, why
        self.history.append(it)
        if outcome == INTERRUPTED:
            self.interrupted, self.interrupted_owner = why, it.owner
        log.info("motion %d (%s for %s) %s%s", it.id, it.kind, it.owner or "?", outcome, f": {why}" if why else "")
        return it

    def interrupt(self, why: str) -> Intent | None:
        """A restart, a lost calibration or a watchdog stop: the live intent ends, reported once; the
        tracking request ends too (a board that restarted tracking is not the client's tracking)."""
        self.tracking_owner = None
        return self.end(INTERRUPTED, why)

    def stopped_short(self, s, now_s: float, speed: float = 1.0) -> None:
        """A running intent the board is no longer carrying out ends - it never stays 'slewing' for
        ever: both axes at rest for a second of board time, not as the intent ends (its own part
        ends it first: a goto's landing, a park's PARKED), or a MoveAxis axis at a limit or fault."""
        it = self.live_intent()
        if it is None or it.phase != RUNNING:
            return
        modes = (s.ra.mode, s.dec.mode)
        where = f"RA {s.ra.mode_name} ({s.ra.reason_name}), Dec {s.dec.mode_name} ({s.dec.reason_name})"
        if it.kind == MOVE:
            if C.MODE_LIMIT in modes or C.MODE_FAULT in modes:
                self.end(ABORTED, f"MoveAxis stopped by the board: {where}")
            return
        if any(md in MOVING for md in modes) or now_s - it.started_s < 1.0 / speed:
            return
        if it.kind == GOTO and modes == (C.MODE_TRACKING, C.MODE_TRACKING):
            return                         # the landing decides (slews.py)
        self.end(ABORTED, f"the board stopped the {it.kind}: {where}")

    # ---- questions ----

    def live(self, intent: Intent | None = None, kind: str | None = None) -> bool:
        """Is this intent (default: the current one) still live, and of this kind if given?"""
        it = self.current if intent is None else intent
        return (it is not None and it is self.current and it.live
                and (kind is None or it.kind == kind))

    def live_intent(self) -> Intent | None:
        return self.current if self.current is not None and self.current.live else None

    def moving_rates(self) -> tuple[float, float]:
        """The MoveAxis rates in force, deg/s (zero unless a live MoveAxis intent)."""
        it = self.live_intent()
        return tuple(it.rates_deg_s) if it is not None and it.kind == MOVE else (0.0, 0.0)

    def take_report(self, owner: str | None = None) -> str | None:
        """The interrupted intent's report, once, to the client that asked for it (any client if it is
        not known); other clients simply see the mount not slewing."""
        if self.interrupted is None or self.interrupted_owner not in (None, owner):
            return None
        why, self.interrupted = self.interrupted, None
        return why
