"""Serve a simulated board's Modbus RTU link on a pseudo-terminal and/or a TCP port.

``VirtualBoardServer`` paces the board against the wall clock (``speed``
simulated seconds per second) and moves bytes between the host's transports
and the simulated UART: a pseudo-terminal (a host opens its path exactly as
it would open /dev/ttyUSB0) and, optionally, TCP on 127.0.0.1 carrying the same
RTU frames.  Replies go back to the transport the last request came from.
"""

from __future__ import annotations

import os
import select
import socket
import threading
import time
import tty

from sim.board import Board


class VirtualBoardServer:
    def __init__(self, board: Board, pty: bool = True, tcp_port: int | None = None,
                 tcp_host: str = "127.0.0.1", speed: float = 1.0):
        if board.link is None:
            raise ValueError("the board has no link: build it with Board(link=True)")
        if speed <= 0:
            raise ValueError("speed must be positive")
        self.board = board
        self.speed = speed
        self.master_fd: int | None = None
        self.slave_fd: int | None = None
        self.pty_path: str | None = None
        if pty:
            self.master_fd, self.slave_fd = os.openpty()
            tty.setraw(self.slave_fd)
            tty.setraw(self.master_fd)
            os.set_blocking(self.master_fd, False)
            self.pty_path = os.ttyname(self.slave_fd)
        self.listener: socket.socket | None = None
        self.tcp_port: int | None = None
        if tcp_port is not None:
            self.listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self.listener.bind((tcp_host, tcp_port))
            self.listener.listen(4)
            self.listener.setblocking(False)
            self.tcp_port = self.listener.getsockname()[1]
        self.clients: list[socket.socket] = []
        self._reply_to = None            # "pty" or a client socket
        self._stop = threading.Event()
        self._wall0 = time.monotonic()
        self._sim0 = board.clock.t_us
        self._thread: threading.Thread | None = None
        self.lock = threading.Lock()     # held while the board steps: tests may inspect it
        board.uart.on_tx = self._send
        board.link_poll_us = 200          # the board's loop polls its UART this often
        self._scale_watchdog(board)
        self.on_second = None            # optional callback(board), once per simulated second

    def _scale_watchdog(self, board: Board) -> None:
        """The comms watchdog counts board time: faster than real time, a host that pauses for a
        fraction of a wall-clock second would look silent for seconds; keep its wall-clock span."""
        if self.speed > 1:
            import regmap as R
            hold = board.link.bank.hold
            hold[R.HR_WATCHDOG_MS] = min(65535, int(hold[R.HR_WATCHDOG_MS] * self.speed))

    # ---- transports ----

    def _send(self, data: bytes) -> None:
        dest = self._reply_to
        try:
            if dest == "pty" and self.master_fd is not None:
                os.write(self.master_fd, data)
            elif isinstance(dest, socket.socket):
                dest.sendall(data)
        except OSError:
            pass                          # the host went away: like a cable pulled

    def _pump(self, timeout_s: float) -> None:
        fds = []
        if self.master_fd is not None:
            fds.append(self.master_fd)
        if self.listener is not None:
            fds.append(self.listener)
        fds.extend(self.clients)
        try:
            readable, _, _ = select.select(fds, [], [], timeout_s)
        except (OSError, ValueError):
            return
        for r in readable:
            if r is self.listener:
                try:
                    c, _ = self.listener.accept()
                    c.setblocking(False)
                    c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                    self.clients.append(c)
                except OSError:
                    pass
            elif r == self.master_fd:
                try:
                    data = os.read(self.master_fd, 4096)
                except (BlockingIOError, OSError):
                    data = b""
                if data:
                    self._reply_to = "pty"
                    self._arrive(data)
            else:
                try:
                    data = r.recv(4096)
                except (BlockingIOError, OSError):
                    data = b""
                if data:
                    self._reply_to = r
                    self._arrive(data)
                else:
                    self.clients.remove(r)
                    r.close()

    def _arrive(self, data: bytes) -> None:
        """Bytes from the host: bring the board's clock up to now first, so they arrive at now."""
        self._catch_up()
        self.board.uart.feed(data)

    def power_cycle(self) -> Board:
        """Cut the simulated board's power and restore it at once: a new firmware
        instance on the same flash and the same pseudo-terminal (the host's port
        stays open, as a USB-RS-485 adapter does).  Bytes in flight are lost."""
        with self.lock:
            old = self.board
            self.board = old.power_cycled()
            self._scale_watchdog(self.board)
            self.board.uart.on_tx = self._send
            self.board.link_poll_us = old.link_poll_us
        return self.board

    # ---- pacing ----

    def wall_of(self, sim_us: float) -> float:
        """The wall-clock instant (time.monotonic()) the pacing assigns to a simulated instant: when the
        board would be there if the simulation never lagged (a loaded host makes it run late)."""
        return self._wall0 + (sim_us - self._sim0) / (self.speed * 1e6)

    def _target_us(self) -> int:
        return self._sim0 + int((time.monotonic() - self._wall0) * self.speed * 1e6)

    def _catch_up(self) -> None:
        b = self.board
        target_us = self._target_us()
        with self.lock:
            while b.clock.t_us < target_us:
                b.advance_to(min(target_us, b.clock.t_us + b.tick_us))

    def run(self, seconds: float | None = None) -> None:
        b = self.board
        self._wall0 = time.monotonic()
        self._sim0 = sim0 = b.clock.t_us
        next_second = 1.0
        while not self._stop.is_set():
            self._pump(0.0002)
            self._catch_up()
            elapsed = (b.clock.t_us - sim0) / 1e6
            if self.on_second is not None and elapsed >= next_second:
                next_second += 1.0
                self.on_second(b)
            if seconds is not None and elapsed >= seconds:
                break

    def start(self) -> VirtualBoardServer:
        self._thread = threading.Thread(target=self.run, name="virtual-board", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        for c in self.clients:
            c.close()
        if self.listener is not None:
            self.listener.close()
        close_fds(self.master_fd, self.slave_fd)


def close_fds(*fds) -> None:
    """Close a simulated line's file descriptors (None and already-closed ones skipped)."""
    for fd in fds:
        if fd is not None:
            try:
                os.close(fd)
            except OSError:
                pass


from host.wiring import WallClock  # noqa: E402  (intervals stay the wall's)


class SimUtcClock(WallClock):
    """UTC on a virtual board's time line, for a bridge running beside a faster-than-real-time
    simulation (intervals - monotonic(), sleep() - stay the wall clock's, as the link's timeouts
    and waits must): now() is the board's simulated instant mapped to UTC; at_wall() maps a
    time.time() stamp (taken a moment ago) onto it; speed converts wall-clock delays."""

    def __init__(self, server: VirtualBoardServer, utc0):
        self.server = server
        self.speed = server.speed
        self.utc0 = utc0
        self.t0_us = server.board.clock.t_us

    def now(self):
        import datetime as dt
        return self.utc0 + dt.timedelta(microseconds=self.server.board.clock.t_us - self.t0_us)

    utc = now

    def at_wall(self, t_s: float):
        """The simulated UTC the server's pacing assigns to a wall-clock instant (what the
        board's clock reads then, if the simulation keeps up)."""
        import datetime as dt
        srv = self.server
        mono = time.monotonic() - (time.time() - t_s)
        sim_us = srv._sim0 + (mono - srv._wall0) * srv.speed * 1e6
        return self.utc0 + dt.timedelta(microseconds=sim_us - self.t0_us)
