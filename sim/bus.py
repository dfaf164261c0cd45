"""A simulated RS-485 multi-drop bus: several virtual boards behind one pseudo-terminal.

Every byte the host writes reaches every board's UART (as on the twisted pair); each board's
firmware RTU slave answers only frames carrying its own unit id, so one reply comes back.  (The
boards do not hear each other's replies: a real transceiver hears them, and a slave ignores a
frame for another address either way.)  All boards are paced together against the wall clock.

Faults for the isolation tests: ``silence(unit)`` makes one board stop answering (power lost,
cable cut at its drop), ``restore(unit)`` brings it back; ``stop()`` closes the pty, as a
USB-RS-485 adapter pulled out takes the whole bus away.
"""

from __future__ import annotations

import os
import select
import threading
import time
import tty

from sim.board import Board


class VirtualBus:
    def __init__(self, boards: dict[int, Board], speed: float = 1.0, name: str = "bus", link=None):
        """link: a path made a symlink to the bus's pty and removed when the bus stops, as udev's
        /dev/serial/by-id name of a USB adapter vanishes when it is pulled (a bare /dev/pts/N is
        handed to the next process that opens a pty: reopening it would find another line)."""
        if not boards:
            raise ValueError("a bus needs at least one board")
        for unit, b in boards.items():
            if b.link is None or b.unit_id != unit:
                raise ValueError(f"board for unit {unit}: build it with Board(link=True, unit_id={unit})")
        if speed <= 0:
            raise ValueError("speed must be positive")
        self.name, self.boards, self.speed = name, dict(boards), speed
        self.silent: set[int] = set()
        self.master_fd, self.slave_fd = os.openpty()
        tty.setraw(self.slave_fd)
        tty.setraw(self.master_fd)
        os.set_blocking(self.master_fd, False)
        self.pty_path = os.ttyname(self.slave_fd)
        self.link = None if link is None else str(link)
        if self.link is not None:
            os.symlink(self.pty_path, self.link)
        self.path = self.link or self.pty_path          # the name a host opens
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.frames_in = 0
        for unit, b in self.boards.items():
            b.uart.on_tx = (lambda data, u=unit: self._send(u, data))
            b.link_poll_us = 200

    def _send(self, unit: int, data: bytes) -> None:
        if unit in self.silent or self.master_fd is None:
            return
        try:
            os.write(self.master_fd, data)
        except OSError:
            pass

    def silence(self, unit: int) -> None:
        self.silent.add(unit)

    def restore(self, unit: int) -> None:
        self.silent.discard(unit)

    def _catch_up(self, target_us: int) -> None:
        with self.lock:
            for b in self.boards.values():
                while b.clock.t_us < target_us:
                    b.advance_to(min(target_us, b.clock.t_us + b.tick_us))

    def run(self) -> None:
        wall0 = time.monotonic()
        sim0 = max(b.clock.t_us for b in self.boards.values())
        while not self._stop.is_set():
            try:
                r, _, _ = select.select([self.master_fd], [], [], 0.0005)
            except (OSError, ValueError):
                return
            target = sim0 + int((time.monotonic() - wall0) * self.speed * 1e6)
            self._catch_up(target)
            if r:
                try:
                    data = os.read(self.master_fd, 4096)
                except (BlockingIOError, OSError):
                    data = b""
                if data:
                    with self.lock:
                        for b in self.boards.values():
                            b.uart.feed(data)

    def start(self) -> VirtualBus:
        self._thread = threading.Thread(target=self.run, name=f"virtual-{self.name}", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        from sim.serve import close_fds
        if self.link is not None:
            try:
                os.unlink(self.link)
            except FileNotFoundError:
                pass
        close_fds(self.master_fd, self.slave_fd)
        self.master_fd = self.slave_fd = None
