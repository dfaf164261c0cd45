"""The EPICS face: every board's state and commands as Channel Access process variables.

A real Channel Access server (caproto's, on the host's own asyncio loop), so any EPICS client —
CSS/Phoebus panels, the archiver, alarm handler, pyepics, `caget`/`caput` — sees the plant.
Names, with PREFIX given (e.g. ``OBS:``), board B and axis A in RA, DEC (the board's two axes;
on an alt-az board the same registers carry azimuth and altitude):

    PREFIX B:ONLINE        enum offline|online     INVALID/COMM alarm while offline
    PREFIX B:ERROR         text (char waveform)    why it is offline ("" when online)
    PREFIX B:LST           float, h                the board's local sidereal time
    PREFIX B:TRACKING      enum off|on
    PREFIX B:A:POS         float, deg              axis angle (from the machine counter)
    PREFIX B:A:X, :XD      int, pulses             machine counter, following error X_t - X
    PREFIX B:A:RATE        float, pulses/s
    PREFIX B:A:MODE        enum (the firmware's modes)   MAJOR when fault, MINOR at a limit or uncalibrated
    PREFIX B:A:REASON      string                  the latched reason
    PREFIX B:A:LIMIT       enum clear|limit        MAJOR while a limit switch or soft limit holds it
    PREFIX B:A:GUIDING     enum no|yes
    PREFIX B:A:SLEW        float, deg/s            the slew speed of the board's own profile
    PREFIX BUS:N:UP        enum down|up            MAJOR/COMM while down;  BUS:N:ERROR text
    PREFIX BUS:N:UTIL      float, %                time the bus spent in transactions

Commands (output PVs: a refused write fails, and its reason goes to the text PV B:MSG; "ok"
after a command the board took):

    PREFIX B:GOTO_HA, B:GOTO_DEC   float, deg      setpoints; then write 1 to PREFIX B:GOTO
    PREFIX B:ABORT                 write 1
    PREFIX B:TRACK                 write 0 | 1
    PREFIX B:PULSE_N|S|E|W         int, ms         a guide pulse (0..65535; refused while slewing)

The checks and messages are the Alpaca face's (host/mount/pulse_guiding.py check_pulse,
pulse_refusal; Declination range; "parked: Unpark first").
"""

from __future__ import annotations

import asyncio
import logging

import caproto as ca
from axis import codes as C
from caproto import AlarmSeverity, AlarmStatus, ChannelChar, ChannelDouble, ChannelEnum, ChannelInteger, ChannelString

from host.mount import errors as E
from host.units import MAS_PER_DEG

log = logging.getLogger("skyaxis.epics")
TEXT = 255                # messages: char waveforms (a DBR_STRING holds only 39 characters)


def text_pv(value: str) -> ChannelChar:
    return ChannelChar(value=value, max_length=TEXT + 1, string_encoding="latin-1")


class _Command:
    """Mixin: a client's write runs the handler first; a refusal fails the write."""

    def __init__(self, handler, msg, access=None, what: str = "a command PV", **kw):
        super().__init__(**kw)
        self.handler, self.msg, self.access, self.what = handler, msg, access, what

    async def verify_value(self, value):
        await self.handler(value)
        await self.msg.write("ok", verify_value=False)
        return value

    async def auth_write(self, hostname, username, data, data_type, metadata, *, flags=0, user_address=None):
        """A refusal answers the client's put with ECA_PUTFAIL (as an IOC's record does), its
        reason in B:MSG, the PV's value unchanged. A client the access rule lets only read (by the
        address its circuit comes from, never the host name it claims: host/access.py) gets
        ECA_NOWTACCESS, as EPICS access security answers."""
        a = self.access
        if a is not None and a.address_class(user_address) != "control":
            why = a.why_not(user_address, a.address_class(user_address))
            a.refuse(user_address[0] if user_address else "?", f"caput {self.what}", why)
            await self.msg.write(f"refused: {why}"[:TEXT], verify_value=False)
            return ca.CAStatus.ECA_NOWTACCESS.value.code_with_severity
        try:
            return await super().auth_write(hostname, username, data, data_type, metadata, flags=flags,
                                            user_address=user_address)
        except E.MountError as e:
            log.info("refused %s: %s", username, e)
            await self.msg.write(str(e)[:TEXT], verify_value=False)
            return ca.CAStatus.ECA_PUTFAIL.value.code_with_severity


class _QuietRefusals(logging.Filter):
    """caproto logs a read our access rule refused as a failed command with its traceback; the
    refusal is already logged once a minute per client (host/access.py): drop the traceback."""

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        return not (exc is not None and type(exc).__name__ == "Forbidden")


def guard_reads(pvdb: dict, access) -> None:
    """Reads from a network the access rule refuses fail (caproto's Forbidden: the circuit's request
    is refused), by the address of the client's circuit (host/access.py)."""
    from caproto._data import Forbidden  # caproto's own refusal (not re-exported elsewhere)
    if access is None:
        return
    circ = logging.getLogger("caproto.circ")
    if not any(isinstance(f, _QuietRefusals) for f in circ.filters):
        circ.addFilter(_QuietRefusals())
    for ch in pvdb.values():
        real = ch.auth_read

        async def auth_read(hostname, username, data_type, *, user_address=None, real=real):
            if not access.admits(user_address):
                access.refuse(user_address[0] if user_address else "?", "a Channel Access read",
                              "the network is refused")
                raise Forbidden(f"{user_address} is refused by the bridge's access rule")
            return await real(hostname, username, data_type, user_address=user_address)
        ch.auth_read = auth_read


class CommandDouble(_Command, ChannelDouble):
    pass


class CommandInteger(_Command, ChannelInteger):
    pass


class EpicsFace:
    def __init__(self, host, prefix: str, interfaces=("127.0.0.1",), period_s: float = 0.2, access=None):
        self.host, self.prefix = host, prefix
        self.access = access                 # who may write the command PVs (host/access.py)
        self.interfaces, self.period_s = list(interfaces), period_s
        self.pvdb: dict = {}

    def _add(self, name: str, chan):
        self.pvdb[self.prefix + name] = chan
        return chan

    def build(self) -> None:
        h = self.host
        for b in (bs.name for spec in h.specs for bs in spec.boards):
            self._add(f"{b}:ONLINE", ChannelEnum(value="offline", enum_strings=["offline", "online"]))
            self._add(f"{b}:ERROR", text_pv("not polled yet"))
            self._add(f"{b}:LST", ChannelDouble(value=0.0, precision=6, units="h"))
            self._add(f"{b}:TRACKING", ChannelEnum(value="off", enum_strings=["off", "on"]))
            msg = self._add(f"{b}:MSG", text_pv(""))
            for ax in ("RA", "DEC"):
                self._add(f"{b}:{ax}:POS", ChannelDouble(value=0.0, precision=6, units="deg"))
                self._add(f"{b}:{ax}:X", ChannelInteger(value=0, units="pulses"))
                self._add(f"{b}:{ax}:XD", ChannelInteger(value=0, units="pulses"))
                self._add(f"{b}:{ax}:RATE", ChannelDouble(value=0.0, precision=4, units="pulses/s"))
                self._add(f"{b}:{ax}:MODE", ChannelEnum(value=C.MODE_NAMES[0], enum_strings=list(C.MODE_NAMES)))
                self._add(f"{b}:{ax}:REASON", ChannelString(value=""))
                self._add(f"{b}:{ax}:LIMIT", ChannelEnum(value="clear", enum_strings=["clear", "limit"]))
                self._add(f"{b}:{ax}:GUIDING", ChannelEnum(value="no", enum_strings=["no", "yes"]))
                self._add(f"{b}:{ax}:SLEW", ChannelDouble(value=0.0, precision=3, units="deg/s"))
            sp = {"ha": self._add(f"{b}:GOTO_HA", ChannelDouble(value=0.0, precision=6, units="deg")),
                  "dec": self._add(f"{b}:GOTO_DEC", ChannelDouble(value=0.0, precision=6, units="deg"))}

            async def go(v, b=b, sp=sp):
                if int(v) == 1:
                    await h.goto(b, float(sp["ha"].value), float(sp["dec"].value))

            async def abort(v, b=b):
                if int(v) == 1:
                    await h.abort(b)

            async def track(v, b=b):
                if int(v) not in (0, 1):
                    raise E.InvalidValue(f"TRACK {v}: 0 (off) or 1 (on)")
                await h.tracking(b, bool(int(v)))
            acc = dict(access=self.access)
            self._add(f"{b}:GOTO", CommandInteger(go, msg, value=0, what=f"{b}:GOTO", **acc))
            self._add(f"{b}:ABORT", CommandInteger(abort, msg, value=0, what=f"{b}:ABORT", **acc))
            self._add(f"{b}:TRACK", CommandInteger(track, msg, value=0, what=f"{b}:TRACK", **acc))
            for d, letter in enumerate("NSEW"):
                async def pulse(v, b=b, d=d):
                    await h.pulse(b, d, int(v))
                self._add(f"{b}:PULSE_{letter}", CommandInteger(pulse, msg, value=0, units="ms",
                                                                what=f"{b}:PULSE_{letter}", **acc))
        for n in (spec.name for spec in h.specs):
            self._add(f"BUS:{n}:UP", ChannelEnum(value="down", enum_strings=["down", "up"]))
            self._add(f"BUS:{n}:ERROR", text_pv(""))
            self._add(f"BUS:{n}:UTIL", ChannelDouble(value=0.0, precision=1, units="%"))

    async def _set(self, name: str, value, severity=AlarmSeverity.NO_ALARM, status=AlarmStatus.NO_ALARM):
        await set_pv(self.pvdb[self.prefix + name], value, severity, status)

    async def _update(self) -> None:
        h = self.host
        up_s = max(1e-9, h.clock.monotonic() - h.t0)
        for bname, (_bus, st) in h.by_name.items():
            b = bname
            if not st.online:
                await self._set(f"{b}:ONLINE", "offline", AlarmSeverity.INVALID_ALARM, AlarmStatus.COMM)
                await self._set(f"{b}:ERROR", st.error)
                continue
            await self._set(f"{b}:ONLINE", "online")
            await self._set(f"{b}:ERROR", "")
            s = st.status
            await self._set(f"{b}:LST", s.lst_ms / 3_600_000)
            await self._set(f"{b}:TRACKING", "on" if s.ra.tracking else "off")
            for ax, a, prof in (("RA", s.ra, 0), ("DEC", s.dec, 1)):
                await self._set(f"{b}:{ax}:POS", float(a.angle_mas()) / MAS_PER_DEG)
                await self._set(f"{b}:{ax}:X", a.x)
                await self._set(f"{b}:{ax}:XD", a.xd)
                await self._set(f"{b}:{ax}:RATE", float(a.rate_hz))
                sev = {C.MODE_FAULT: AlarmSeverity.MAJOR_ALARM, C.MODE_LIMIT: AlarmSeverity.MINOR_ALARM,
                       C.MODE_UNCALIBRATED: AlarmSeverity.MINOR_ALARM}.get(a.mode, AlarmSeverity.NO_ALARM)
                await self._set(f"{b}:{ax}:MODE", a.mode_name, sev,
                                AlarmStatus.STATE if sev != AlarmSeverity.NO_ALARM else AlarmStatus.NO_ALARM)
                await self._set(f"{b}:{ax}:REASON", a.reason_name if a.reason else "")
                held = a.limit_pos or a.limit_neg or a.mode == C.MODE_LIMIT
                await self._set(f"{b}:{ax}:LIMIT", "limit" if held else "clear",
                                AlarmSeverity.MAJOR_ALARM if held else AlarmSeverity.NO_ALARM,
                                AlarmStatus.STATE if held else AlarmStatus.NO_ALARM)
                await self._set(f"{b}:{ax}:GUIDING", "yes" if a.guiding else "no")
                if st.profiles:
                    await self._set(f"{b}:{ax}:SLEW", st.profiles[prof].get("slew_mdeg_s", 0) / 1000)
        for n, bus in h.buses.items():
            await self._set(f"BUS:{n}:UP", "up" if bus.up else "down",
                            AlarmSeverity.NO_ALARM if bus.up else AlarmSeverity.MAJOR_ALARM,
                            AlarmStatus.NO_ALARM if bus.up else AlarmStatus.COMM)
            await self._set(f"BUS:{n}:ERROR", bus.error)
            await self._set(f"BUS:{n}:UTIL", round(100 * bus.busy_s / up_s, 1))

    async def run(self, host, stop: asyncio.Event) -> None:
        self.build()
        log.info("EPICS Channel Access: %d PVs under %r on %s", len(self.pvdb), self.prefix, self.interfaces)
        await serve(self.pvdb, self.interfaces, self.access, self._update, stop, self.period_s)


async def set_pv(ch, value, severity=AlarmSeverity.NO_ALARM, status=AlarmStatus.NO_ALARM) -> None:
    """Write a PV's value and alarm if either changed (a string to its type's length)."""
    if isinstance(ch, ChannelString):
        value = str(value)[:39]                 # DBR_STRING: 40 bytes with its NUL
    elif isinstance(ch, ChannelChar):
        value = str(value)[:TEXT]
    if ch.value != value or ch.alarm.severity != severity:
        await ch.write(value, verify_value=False, severity=severity, status=status)


async def serve(pvdb: dict, interfaces, access, update, stop: asyncio.Event, period_s: float, ready=None) -> None:
    """A Channel Access server (caproto's, on this loop) for pvdb, its reads guarded by the access
    rule, ``update()`` every period_s until stop is set; ready() once it serves."""
    from caproto.asyncio.server import Context
    guard_reads(pvdb, access)
    ctx = Context(pvdb, interfaces=interfaces)
    server = asyncio.create_task(ctx.run())
    if ready is not None:
        ready()
    try:
        while not stop.is_set():
            try:
                await update()
            except Exception:                  # a bad value must not stop the face; say so
                log.exception("EPICS update failed")
            try:
                await asyncio.wait_for(stop.wait(), period_s)
            except TimeoutError:
                pass
    finally:
        server.cancel()
        try:
            await server
        except (asyncio.CancelledError, Exception):
            pass
