"""The EPICS face of one bridged mount: its published state as Channel Access PVs, and its commands.

The plant face (epics.py) shows many boards as their registers say; this one shows the mount the way
Alpaca, LX200 and the console report it - from the one published ``MountState`` (host/mount/
state.py), so a control room sees the same Slewing, AtPark, pier side and faults at the same
instant. Names, with PREFIX given (``--epics TEL:``):

    PREFIX CONNECTED  enum no|yes          PREFIX LINK      enum ok|degraded|down (MINOR / MAJOR+COMM)
    PREFIX AGE        float, s             the state's age (the board's last good read)
    PREFIX SLEWING    enum no|yes          PREFIX MOVING    text: what moves ("a goto, RA axis slewing")
    PREFIX TRACKING   enum off|on          PREFIX ATPARK    enum no|yes     PREFIX ATHOME enum no|yes
    PREFIX PIERSIDE   enum east|west|unknown
    PREFIX RA, DEC    float, h / deg       topocentric apparent place     PREFIX ALT, AZ  float, deg
    PREFIX GUIDING    enum no|yes          a guide engine runs
    PREFIX FAULTS     text                 latched faults, limits, link trouble (MAJOR while any)
    PREFIX NEEDS      text                 what the mount needs before it can move (MINOR while any)
    PREFIX RESTARTS   int                  board restarts seen
    PREFIX PAD        text                 the hand pad: its rate, "moving" while it moves an axis
    PREFIX INPUTS     text                 the last ST-4 / hand-pad press the board refused

Commands (a refused write fails with ECA_PUTFAIL, its reason in PREFIX MSG; the domain's own
checks, as every face): PREFIX ABORT (1), PREFIX TRACK (0|1), PREFIX PARK (1), PREFIX UNPARK (1),
PREFIX CLEAR (1: the emergency stop once its loop is closed, and latched faults), PREFIX PADRATE
(0 guide, 1 centre, 2 slew: the hand pad's rate). An emergency stop
shows in PREFIX FAULTS (MAJOR) and PREFIX NEEDS.
While the state is older than the link's limit every value PV carries an INVALID/COMM alarm.
"""

from __future__ import annotations

import asyncio
import logging
import math
import threading

from caproto import AlarmSeverity, AlarmStatus, ChannelDouble, ChannelEnum, ChannelInteger

from host.mount import errors as E
from host.observatory.epics import CommandInteger, serve, set_pv, text_pv

log = logging.getLogger("skyaxis.epics")
OWNER = "epics"
NO, YES = "no", "yes"
SIDES = {0: "east", 1: "west"}


def values(st) -> dict:
    """PV name (without the prefix) -> (value, severity, status), from one published state."""
    ok, none = AlarmSeverity.NO_ALARM, AlarmStatus.NO_ALARM
    pt = st.pointing
    link_sev = {"ok": ok, "degraded": AlarmSeverity.MINOR_ALARM}.get(st.link, AlarmSeverity.MAJOR_ALARM)
    faults = "; ".join(st.faults)
    return {
        "CONNECTED": (YES if st.connected else NO, ok, none),
        "LINK": (st.link, link_sev, none if link_sev == ok else AlarmStatus.COMM),
        "SLEWING": (YES if st.slewing else NO, ok, none),
        "MOVING": (st.moving, ok, none),
        "TRACKING": ("on" if st.tracking else "off", ok, none),
        "ATPARK": (YES if st.at_park else NO, ok, none),
        "ATHOME": (YES if st.at_home else NO, ok, none),
        "PIERSIDE": (SIDES.get(st.pier_side, "unknown"), ok, none),
        "RA": (math.degrees(pt.ra_app) / 15 % 24, ok, none),
        "DEC": (math.degrees(pt.dec_app), ok, none),
        "ALT": (math.degrees(pt.alt), ok, none),
        "AZ": (math.degrees(pt.az) % 360, ok, none),
        "GUIDING": (YES if any(st.guiding) else NO, ok, none),
        "FAULTS": (faults, AlarmSeverity.MAJOR_ALARM if faults else ok, AlarmStatus.STATE if faults else none),
        "NEEDS": (st.needs or "", AlarmSeverity.MINOR_ALARM if st.needs else ok,
                  AlarmStatus.STATE if st.needs else none),
        "RESTARTS": (st.restarts, ok, none),
        "PAD": (st.pad_rate + (", moving" if st.pad_moving else ""), ok, none),
        "INPUTS": (st.inputs_note, ok, none),
    }


class MountEpicsFace:
    def __init__(self, mount, prefix: str = "TEL:", interfaces=("127.0.0.1",), period_s: float = 0.1,
                 access=None):
        self.m, self.prefix = mount, prefix
        self.access = access                 # who may write the command PVs (host/access.py)
        self.interfaces, self.period_s = list(interfaces), period_s
        self.pvdb: dict = {}
        self.loop: asyncio.AbstractEventLoop | None = None
        self.thread: threading.Thread | None = None
        self.ready = threading.Event()
        self.stopping: asyncio.Event | None = None

    def _add(self, name: str, chan):
        self.pvdb[self.prefix + name] = chan
        return chan

    def build(self) -> None:
        enum = {"CONNECTED": [NO, YES], "LINK": ["ok", "degraded", "down"], "SLEWING": [NO, YES],
                "TRACKING": ["off", "on"], "ATPARK": [NO, YES], "ATHOME": [NO, YES],
                "PIERSIDE": ["east", "west", "unknown"], "GUIDING": [NO, YES]}
        for name, states in enum.items():
            self._add(name, ChannelEnum(value=states[0], enum_strings=states))
        for name, unit in (("RA", "h"), ("DEC", "deg"), ("ALT", "deg"), ("AZ", "deg"), ("AGE", "s")):
            self._add(name, ChannelDouble(value=0.0, precision=6, units=unit))
        for name in ("MOVING", "FAULTS", "NEEDS", "PAD", "INPUTS"):
            self._add(name, text_pv(""))
        self._add("RESTARTS", ChannelInteger(value=0))
        msg = self._add("MSG", text_pv(""))
        m = self.m

        async def run_blocking(fn, *args, **kw):      # the domain's calls wait for the board: not on the loop
            return await asyncio.get_running_loop().run_in_executor(None, lambda: fn(*args, **kw))

        async def abort(v):
            if int(v) == 1:
                await run_blocking(m.abort_slew)

        async def track(v):
            if int(v) not in (0, 1):
                raise E.InvalidValue(f"TRACK {v}: 0 (off) or 1 (on)")
            await run_blocking(m.set_tracking, bool(int(v)), owner=OWNER)

        async def park(v):
            if int(v) == 1:
                await run_blocking(m.park, owner=OWNER)

        async def unpark(v):
            if int(v) == 1:
                await run_blocking(m.unpark, owner=OWNER)

        async def clear(v):
            if int(v) == 1:
                await run_blocking(m.clear_fault)
        async def padrate(v):
            await run_blocking(m.set_pad_rate, int(v))
        for name, fn in (("ABORT", abort), ("TRACK", track), ("PARK", park), ("UNPARK", unpark),
                         ("CLEAR", clear), ("PADRATE", padrate)):
            self._add(name, CommandInteger(fn, msg, value=0, access=self.access, what=self.prefix + name))

    async def _set(self, name: str, value, severity=AlarmSeverity.NO_ALARM, status=AlarmStatus.NO_ALARM):
        await set_pv(self.pvdb[self.prefix + name], value, severity, status)

    async def update(self) -> None:
        m = self.m
        try:
            st = m.state()
        except E.MountError as e:
            await self._set("LINK", "down", AlarmSeverity.MAJOR_ALARM, AlarmStatus.COMM)
            await self._set("FAULTS", str(e), AlarmSeverity.MAJOR_ALARM, AlarmStatus.COMM)
            for name in ("SLEWING", "TRACKING", "ATPARK", "PIERSIDE", "RA", "DEC", "ALT", "AZ"):
                ch = self.pvdb[self.prefix + name]
                await self._set(name, ch.value, AlarmSeverity.INVALID_ALARM, AlarmStatus.COMM)
            await self._set("CONNECTED", YES if m.connected else NO)
            return
        for name, (v, sev, status) in values(st).items():
            await self._set(name, v, sev, status)
        await self._set("AGE", round(st.age_s(m.clock.monotonic()), 3))

    # ---- its own event loop, beside the bridge's threads ----

    def start(self) -> MountEpicsFace:
        self.thread = threading.Thread(target=lambda: asyncio.run(self._main()), name="epics-mount", daemon=True)
        self.thread.start()
        if not self.ready.wait(10):
            raise RuntimeError("the EPICS face did not start")
        return self

    def stop(self) -> None:
        if self.loop is not None and self.stopping is not None:
            self.loop.call_soon_threadsafe(self.stopping.set)
        if self.thread is not None:
            self.thread.join(5)

    async def _main(self) -> None:
        self.loop = asyncio.get_running_loop()
        self.stopping = asyncio.Event()
        self.build()
        log.info("EPICS Channel Access: %d PVs of the mount under %r on %s", len(self.pvdb), self.prefix,
                 self.interfaces)
        await serve(self.pvdb, self.interfaces, self.access, self.update, self.stopping, self.period_s,
                    ready=self.ready.set)


def add_epics_arguments(ap) -> None:
    g = ap.add_argument_group("EPICS (docs/mount-state.md)")
    g.add_argument("--epics", metavar="PREFIX",
                   help="also serve the mount as EPICS Channel Access PVs under PREFIX (e.g. TEL:), on the "
                        "listen address (default: off)")


def start_mount_epics(mount, args, host: str, access=None) -> list:
    """The mount's EPICS face if --epics PREFIX was given (a list of what to stop: [] or [face])."""
    prefix = getattr(args, "epics", None)
    if not prefix:
        return []
    face = MountEpicsFace(mount, prefix, interfaces=["0.0.0.0" if host in ("0.0.0.0", "") else host],
                          access=access).start()
    print(f"EPICS Channel Access: the mount's PVs under {prefix!r} ({prefix}SLEWING, {prefix}RA, ...)", flush=True)
    return [face]
