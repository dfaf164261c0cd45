"""One host process for the plant: every bus polled concurrently on one asyncio loop (a thread
of its own), board commands with the same checks and messages as the Alpaca face, a report.

Commands here are board-level — goto an hour angle and declination of the board's axes,
abort, tracking on/off, a guide pulse — because that is what a control system sequences; sky
coordinates, refraction and pointing models stay in the per-telescope bridge
(host/bridge.py), which talks to its board through its own link (docs/scale.md).
"""

from __future__ import annotations

import asyncio
import math
import threading

import regmap as R
from axis import codes as C

from host.mount import errors as E
from host.mount.pulse_guiding import check_pulse, pulse_refusal
from host.observatory.bus import AsyncBus, BoardState
from host.observatory.plant import BusSpec
from host.pointing import geometry as G
from host.units import MAS_PER_DEG


class ObservatoryHost:
    def __init__(self, buses: list[BusSpec], period_s: float = 0.2, timeout_s: float = 0.15, *, clock):
        self.specs = buses
        self.period_s, self.timeout_s = period_s, timeout_s
        self.buses: dict[str, AsyncBus] = {}
        self.by_name: dict[str, tuple[AsyncBus, BoardState]] = {}
        self.loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self.faces = []                      # coroutines factories run on the loop (the EPICS face)
        self.clock = clock                   # monotonic(): handed in by host/wiring.py
        self.t0 = clock.monotonic()

    # ---- lifecycle ----

    def start(self, faces=()) -> ObservatoryHost:
        self.faces = list(faces)
        self._thread = threading.Thread(target=self._main, name="observatory", daemon=True)
        self._thread.start()
        if not self._ready.wait(10):
            raise RuntimeError("the observatory loop did not start")
        return self

    def _main(self) -> None:
        asyncio.run(self._amain())

    async def _amain(self) -> None:
        self.loop = asyncio.get_running_loop()
        self._stop = asyncio.Event()
        for spec in self.specs:
            bus = AsyncBus(spec, self.period_s, self.timeout_s)
            self.buses[spec.name] = bus
            for st in bus.boards.values():
                self.by_name[st.spec.name] = (bus, st)
        tasks = [asyncio.create_task(b.run(self._stop), name=f"bus-{n}") for n, b in self.buses.items()]
        tasks += [asyncio.create_task(f(self, self._stop)) for f in self.faces]
        self._ready.set()
        await asyncio.gather(*tasks, return_exceptions=True)

    def stop(self, timeout_s: float = 5.0) -> bool:
        """Stop the buses and faces; True if the loop ended within timeout_s."""
        if self.loop is not None and self._stop is not None:
            self.loop.call_soon_threadsafe(self._stop.set)
        if self._thread is not None:
            self._thread.join(timeout=timeout_s)
            return not self._thread.is_alive()
        return True

    def call(self, coro, timeout_s: float = 10.0):
        """Run a coroutine on the host's loop from another thread and return its result."""
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(timeout_s)

    # ---- board commands (checks as the Alpaca face) ----

    def _board(self, name: str) -> tuple[AsyncBus, BoardState]:
        if name not in self.by_name:
            raise E.InvalidValue(f"no board named {name!r}: {', '.join(self.by_name)}")
        bus, st = self.by_name[name]
        if not st.online or st.status is None:
            raise E.NotConnected(f"board {name} (bus {bus.spec.name}, unit {st.spec.unit}) is offline: {st.error}")
        return bus, st

    async def _run(self, bus: AsyncBus, st: BoardState, code: int, *args: int) -> None:
        from host.link.errors import CommandRefused, LinkDown
        try:
            await bus.command(st.spec.unit, code, *args)
        except CommandRefused as e:
            raise E.InvalidOperation(f"board {st.spec.name} refused {e.command}: {e.reason}") from None
        except LinkDown as e:
            raise E.DriverError(f"board {st.spec.name}: {e}") from None

    async def goto(self, name: str, ha_deg: float, dec_deg: float, track: bool = True) -> None:
        """Slew the board's axes to this hour angle and declination (degrees) and track there."""
        from host.mount.errors import check_value
        for what, v, lo, hi in (("HourAngle", ha_deg, -180, 180), ("Declination", dec_deg, -90, 90)):
            if not math.isfinite(v):
                raise E.InvalidValue(f"{what} = {v} is not a finite number")
            check_value(what, v, lo, hi, "degrees")
        bus, st = self._board(name)
        self._not_parked(st)
        await self._run(bus, st, R.CMD_GOTO_HADEC, round(ha_deg * MAS_PER_DEG), round(dec_deg * MAS_PER_DEG),
                        int(bool(track)))

    async def abort(self, name: str) -> None:
        bus, st = self._board(name)
        await self._run(bus, st, R.CMD_ABORT)

    async def tracking(self, name: str, on: bool) -> None:
        bus, st = self._board(name)
        self._not_parked(st)
        await self._run(bus, st, R.CMD_TRACKING, int(bool(on)))

    async def pulse(self, name: str, direction: int, duration_ms: int) -> None:
        check_pulse(direction, duration_ms)
        bus, st = self._board(name)
        s = st.status
        self._not_parked(st)
        why = pulse_refusal(s)
        if why:
            raise E.InvalidOperation(why)
        if duration_ms == 0:
            return
        d = direction
        if d in (0, 1) and G.side_of(float(s.dec.angle_mas()) * math.pi / (180 * MAS_PER_DEG)) == G.PIER_WEST:
            d = 1 - d                              # flipped: sky north is Dec-axis minus (as the bridge)
        await self._run(bus, st, R.CMD_PULSE_GUIDE, d, duration_ms)

    @staticmethod
    def _not_parked(st: BoardState) -> None:
        s = st.status
        if s.ra.mode == C.MODE_PARKED or s.dec.mode == C.MODE_PARKED:
            raise E.Parked("the mount is parked: Unpark first")

    # ---- report ----

    def report(self) -> dict:
        up_s = max(1e-9, self.clock.monotonic() - self.t0)
        out = {"buses": {}}
        for n, bus in self.buses.items():
            out["buses"][n] = {
                "where": bus.spec.where, "up": bus.up, "error": bus.error, "cycles": bus.cycles,
                "utilisation": bus.busy_s / up_s,
                "boards": {st.spec.name: {"unit": u, "online": st.online, "error": st.error, "polls": st.polls,
                                          "ra_mode": st.status.ra.mode_name if st.status else None,
                                          "dec_mode": st.status.dec.mode_name if st.status else None}
                           for u, st in bus.boards.items()}}
        return out
