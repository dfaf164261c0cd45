"""One serial bus, many boards: an asyncio pymodbus client polling every board on it in turn.

An RS-485 bus carries one transaction at a time, so a bus is one coroutine: it reads each
board's whole status (one function-4 read, as the one-board bridge does), a board's profiles at
first contact, and runs the commands queued for its boards between polls.  Buses are
independent coroutines on one event loop: they poll concurrently.

Isolation: a board that does not answer twice running is marked offline and asked again after
a growing pause (0.5 s doubling to 8 s) — its silence costs the others one timeout at a time,
not one per period; a bus whose port fails is marked down with the reason, its boards offline,
and reopened every second, while the other buses go on.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from dataclasses import dataclass, field

import regmap as R
from axis import codes as C
from pymodbus.client import AsyncModbusSerialClient, AsyncModbusTcpClient
from pymodbus.exceptions import ModbusException
from pymodbus.framer import FramerType
from pymodbus.pdu import ExceptionResponse

from host.link.client import Status, command_words
from host.link.errors import CommandRefused, LinkDown
from host.observatory.plant import BoardSpec, BusSpec

log = logging.getLogger("skyaxis.observatory")


@dataclass
class BoardState:
    spec: BoardSpec
    bus: str
    status: Status | None = None
    profiles: tuple[dict, dict] | None = None
    online: bool = False
    error: str = "not polled yet"
    fails: int = 0
    polls: int = 0
    last_ok: float = 0.0                     # the event loop's time() of the last answer
    next_try: float = 0.0
    backoff_s: float = 0.0
    next_cmd_id: int = 0                     # 0: not seeded yet (from the board's last command id)


@dataclass
class _Job:
    unit: int
    code: int
    args: tuple
    future: asyncio.Future = field(default=None)


class AsyncBus:
    def __init__(self, spec: BusSpec, period_s: float = 0.2, timeout_s: float = 0.15,
                 on_status: Callable[[BoardState], None] | None = None):
        self.spec = spec
        self.period_s, self.timeout_s = period_s, timeout_s
        self.boards = {b.unit: BoardState(b, spec.name) for b in spec.boards}
        self.up = False
        self.error = "not opened yet"
        self.cycles = 0
        self.busy_s = 0.0                    # time spent in transactions (utilisation)
        self.on_status = on_status
        self._jobs: asyncio.Queue = asyncio.Queue()
        self._client = None

    # ---- the link ----

    def _make(self):
        s = self.spec
        if s.port:
            return AsyncModbusSerialClient(s.port, framer=FramerType.RTU, baudrate=s.baud,
                                           timeout=self.timeout_s, retries=0, reconnect_delay=0)
        return AsyncModbusTcpClient(s.tcp[0], port=s.tcp[1], framer=FramerType.RTU,
                                    timeout=self.timeout_s, retries=0, reconnect_delay=0)

    async def _open(self) -> bool:
        try:
            self._client = self._make()
            ok = await self._client.connect()
        except (OSError, ModbusException) as e:
            ok, self.error = False, f"bus {self.spec.name}: cannot open {self.spec.where}: {e}"
        if not ok:
            if "cannot open" not in self.error:
                self.error = f"bus {self.spec.name}: cannot open {self.spec.where}"
            self._close()
            return False
        self.up, self.error = True, ""
        return True

    def _close(self) -> None:
        if self._client is not None:
            try:
                self._client.close()
            except Exception:                # closing a port that vanished
                pass
        self._client = None

    async def _io(self, unit: int, method: str, **kw):
        """One transaction; raise LinkDown (no answer) or ModbusException-derived errors."""
        if self._client is None or not self._client.connected:
            raise LinkDown(f"bus {self.spec.name} ({self.spec.where}) is closed")
        clock = asyncio.get_running_loop()      # the loop's clock: a virtual-time loop runs this unchanged
        t0 = clock.time()
        try:
            rr = await getattr(self._client, method)(device_id=unit, **kw)
        except (TimeoutError, ModbusException, OSError) as e:
            raise LinkDown(f"board {unit} on {self.spec.name} silent ({e})") from None
        finally:
            self.busy_s += clock.time() - t0
        if isinstance(rr, ExceptionResponse):
            return rr
        if rr.isError():
            raise LinkDown(f"board {unit} on {self.spec.name}: {rr}")
        return rr

    # ---- commands (from any face, through the host's loop) ----

    async def command(self, unit: int, code: int, *args: int) -> None:
        """Queue a command for a board on this bus; returns when the board has taken it."""
        if unit not in self.boards:
            raise ValueError(f"no board with unit {unit} on bus {self.spec.name}")
        command_words(code, *args)           # bad arguments fail here, at once
        job = _Job(unit, code, args, asyncio.get_running_loop().create_future())
        await self._jobs.put(job)
        return await job.future

    async def _run_job(self, job: _Job) -> None:
        """The command with its id, written and acknowledged in one FC23 (firmware/registers.py):
        the board runs an id once, so the bus's retry after a lost reply cannot run it twice."""
        name, words = command_words(job.code, *job.args)
        st = self.boards[job.unit]
        try:
            if not st.next_cmd_id:
                rr = await self._io(job.unit, "read_input_registers", address=R.IN_LAST_CMD_ID, count=1)
                if isinstance(rr, ExceptionResponse):
                    raise LinkDown(f"board {job.unit} refused the command-id read (exception {rr.exception_code})")
                st.next_cmd_id = rr.registers[0] % 65535 + 1
            cid = st.next_cmd_id
            st.next_cmd_id = cid % 65535 + 1
            for _ in range(3):
                rr = await self._io(job.unit, "readwrite_registers", read_address=R.HR_ACK, read_count=R.ACK_COUNT,
                                    write_address=R.HR_CMD_ID, values=[cid] + words)
                if isinstance(rr, ExceptionResponse):
                    raise LinkDown(f"board {job.unit} refused command {name} (exception {rr.exception_code})")
                if rr.registers[0] == cid:
                    break                    # this command's own acknowledgement
            else:
                raise LinkDown(f"board {job.unit}: no acknowledgement of command {name} (id {cid})")
            err = rr.registers[1]
            if err != C.OK:
                reason = C.ERR_NAMES[err] if err < len(C.ERR_NAMES) else f"error {err}"
                raise CommandRefused(name, err, reason, f"command id {cid}")
            job.future.set_result(None)
        except Exception as e:               # to the caller, whatever it was
            if not job.future.done():
                job.future.set_exception(e)

    # ---- polling ----

    async def _poll(self, st: BoardState) -> None:
        now = asyncio.get_running_loop().time()
        if now < st.next_try:
            return
        try:
            rr = await self._io(st.spec.unit, "read_input_registers", address=0, count=R.STATUS_COUNT)
            if isinstance(rr, ExceptionResponse):
                raise LinkDown(f"board {st.spec.unit} refused the status read (exception {rr.exception_code})")
            st.status = Status.decode(rr.registers)
            if st.profiles is None:
                st.profiles = await self._read_profiles(st.spec.unit)
        except LinkDown as e:
            st.fails += 1
            if st.fails >= 2:
                if st.online:
                    log.warning("%s (bus %s unit %d) offline: %s", st.spec.name, self.spec.name, st.spec.unit, e)
                st.online, st.error = False, str(e)
                st.backoff_s = min(8.0, max(0.5, 2 * st.backoff_s))
                st.next_try = asyncio.get_running_loop().time() + st.backoff_s
            if self.on_status:
                self.on_status(st)
            return
        if not st.online:
            log.info("%s (bus %s unit %d) online", st.spec.name, self.spec.name, st.spec.unit)
        st.online, st.error, st.fails, st.backoff_s = True, "", 0, 0.0
        st.polls += 1
        st.last_ok = asyncio.get_running_loop().time()
        if self.on_status:
            self.on_status(st)

    async def _read_profiles(self, unit: int) -> tuple[dict, dict]:
        from host.link.client import config_words_span, decode_profile, profile_words
        off, n = config_words_span()
        rr = await self._io(unit, "read_holding_registers", address=R.HR_ACTIVE_RA, count=n)
        if isinstance(rr, ExceptionResponse):
            raise LinkDown(f"board {unit} refused the profile read (exception {rr.exception_code})")
        w = rr.registers                      # the profiles the board runs, both in one read
        return decode_profile(w[:profile_words()]), decode_profile(w[off:off + profile_words()])

    def _all_offline(self, why: str) -> None:
        for st in self.boards.values():
            st.online, st.error = False, why
            if self.on_status:
                self.on_status(st)

    async def run(self, stop: asyncio.Event) -> None:
        while not stop.is_set():
            if not self.up and not await self._open():
                self._all_offline(self.error)
                await _wait(stop, 1.0)
                continue
            t0 = asyncio.get_running_loop().time()
            for st in self.boards.values():
                while not self._jobs.empty():            # commands first: a guide pulse waits for no poll
                    await self._run_job(self._jobs.get_nowait())
                await self._poll(st)
                if self._client is None or not self._client.connected:
                    break
            if self._client is None or not self._client.connected:
                self.up, self.error = False, f"bus {self.spec.name} ({self.spec.where}) lost"
                log.warning("%s", self.error)
                self._close()
                self._all_offline(self.error)
                continue
            self.cycles += 1
            rest = self.period_s - (asyncio.get_running_loop().time() - t0)
            if rest > 0:
                try:                                      # a command wakes the bus at once
                    job = await asyncio.wait_for(self._jobs.get(), rest)
                    await self._run_job(job)
                except TimeoutError:
                    pass
        self._close()


async def _wait(stop: asyncio.Event, seconds: float) -> None:
    try:
        await asyncio.wait_for(stop.wait(), seconds)
    except TimeoutError:
        pass
