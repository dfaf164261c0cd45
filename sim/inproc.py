"""The host's board port in-process, on the simulator's virtual clock.

``InProcessPort`` hands the host link's request bytes to the unchanged
firmware's UART (``sim/uart.py``: each byte released one character time after
the previous one, so the firmware's 3.5-character framing works as on a wire)
and gives back what the firmware transmits once its last byte has left the
wire.  Waiting for a reply runs the board forward in virtual time: no thread,
no pty, no wall clock - the same run gives the same bytes at the same
simulated microseconds every time, however loaded the machine is.

``VirtualHostClock`` is the host's clock on the same time line (the
``monotonic()`` / ``sleep()`` / ``utc()`` interface the host link and the
mount take): sleeping runs the board, ``utc()`` is the simulated UTC.

Both implement the interfaces in ``host/link/ports.py`` and ``host/clock.py``;
the host never imports this module, the wiring hands the objects in.
"""

from __future__ import annotations

import datetime as dt

from sim.board import Board


def _world(w):
    from sim.world import World
    return w if isinstance(w, World) else World(w)


class VirtualHostClock:
    """The host's clock on a simulated world's time line (a World, or a Board for a world of one)."""

    speed = 1.0
    runs_threads = False     # one time line, one thread: the owner polls (a poller thread would race it)

    def __init__(self, world, utc0: dt.datetime):
        self.world = _world(world)
        self.utc0 = utc0
        self.t0_us = self.world.t_us

    def monotonic(self) -> float:
        return self.world.t_us / 1e6

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            self.world.advance_to(self.world.t_us + max(1, int(round(seconds * 1e6))))

    def wait(self, event, seconds: float) -> bool:
        """Advance up to `seconds` of virtual time unless `event` is already set."""
        if not event.is_set():
            self.sleep(seconds)
        return event.is_set()

    def utc(self) -> dt.datetime:
        return self.utc0 + dt.timedelta(microseconds=self.world.t_us - self.t0_us)

    now = utc        # the name the mount model's UTC clocks use

    def at_wall(self, t_s: float) -> dt.datetime:
        """The UTC of a monotonic() instant."""
        return self.utc0 + dt.timedelta(microseconds=t_s * 1e6 - self.t0_us)


class InProcessPort:
    """A byte port straight into a simulated board's UART, in virtual time."""

    def __init__(self, world, step_us: int = 200):
        self.world = _world(world)
        board = self.world.board
        if board.link is None:
            raise ValueError("the board has no link: build it with Board(link=True)")
        self.baudrate = board.baud
        self.where = f"in-process board (unit {board.unit_id})"
        self.step_us = step_us
        self._rx = bytearray()
        self.is_open = False
        self.powered = True              # False while the board is off: bytes to and from it are lost
        self.attach(board)

    @property
    def board(self) -> Board:
        return self.world.board

    def attach(self, board: Board) -> None:
        """Listen to this board's UART (again after a simulated power cycle)."""
        board.uart.on_tx = self._on_tx

    def _on_tx(self, data: bytes) -> None:
        if self.powered:
            self._rx += data

    def open(self) -> None:
        self.is_open = True

    def close(self) -> None:
        self.is_open = False

    def write(self, data: bytes) -> None:
        if not self.is_open:
            raise OSError(f"{self.where} is not open")
        if self.powered:
            self.board.uart.feed(bytes(data))

    def read(self, max_bytes: int, timeout_s: float) -> bytes:
        if not self.is_open:
            raise OSError(f"{self.where} is not open")
        w = self.world
        end = w.t_us + _wait_us(timeout_s)
        while not self._rx and w.t_us < end:
            # the host looks every step_us (a serial port's read returning what has come);
            # a quiet board sends nothing before the next scheduled event (a relay releasing
            # a frame): until then the steps are one jump, the same instants as stepping
            nxt = min(end, w.t_us + self.step_us)
            if self.board.link_quiet():
                ev = w.next_event_us()
                far = end if ev is None else min(end, max(ev, w.t_us + 1))
                n = max(1, (far - w.t_us) // self.step_us)
                nxt = min(end, w.t_us + n * self.step_us)
            w.advance_to(nxt)
        out = bytes(self._rx[:max_bytes])
        del self._rx[:max_bytes]
        return out

    def discard_input(self) -> int:
        n = len(self._rx)
        self._rx.clear()
        return n


def _wait_us(timeout_s: float) -> int:
    """A wait in whole virtual microseconds: at least one for any positive wait, so a caller
    waiting out a line always sees time pass."""
    return max(1, -int(-timeout_s * 1e6 // 1)) if timeout_s > 0 else 0
