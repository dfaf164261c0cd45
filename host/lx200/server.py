"""LX200 transports: TCP (127.0.0.1:4030 by default) and a serial line (a real port
through pyserial, or a pseudo-terminal that INDI's serial connection opens like
/dev/ttyUSB0).  Each TCP connection and each serial line gets its own
``Lx200Session`` on the one shared mount model, so Stellarium, an INDI driver
and the Alpaca clients can all be connected at once.
"""

from __future__ import annotations

import logging
import os
import select
import socket
import threading
import tty

from host.lx200.session import Lx200Session
from host.mount.model import MountModel

log = logging.getLogger("skyaxis.lx200")


def _answer(mount: MountModel, session: Lx200Session, data: bytes) -> bytes:
    if not mount.connected:
        try:
            mount.connect()
        except Exception as e:            # the board is not there: the session still answers
            log.warning("LX200: board not connected: %s", e)
    reply = session.feed(data)
    log.debug("LX200 %r -> %r", data, reply)
    return reply


class Lx200Server:
    """LX200 over TCP: one session per connection.

    Limits (docs/lx200.md): at most ``max_clients`` connections at once (32); a connection
    silent for ``idle_timeout_s`` (120 s; INDI, Stellarium and SkySafari poll every second or
    two) is closed; when the limit is reached the connection idle longest is closed to make room
    if it has been idle at least ``evict_idle_s`` (2 s), otherwise the newcomer is refused - so
    idle connections can never lock a working client out."""

    def __init__(self, mount: MountModel, host: str = "127.0.0.1", port: int = 4030,
                 sock: socket.socket | None = None, max_clients: int = 32, idle_timeout_s: float = 120.0,
                 evict_idle_s: float = 2.0, backlog: int = 64, access=None):
        if max_clients < 1:
            raise ValueError(f"LX200 max_clients {max_clients}: at least 1")
        if not 1.0 <= idle_timeout_s <= 86400:
            raise ValueError(f"LX200 idle timeout {idle_timeout_s} s: 1..86400 s")
        self.mount = mount
        self.access = access                 # who may control, who may only read (host/access.py)
        self.sock = sock or socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind((host, port))
        self.sock.listen(backlog)
        self.host, self.port = self.sock.getsockname()[:2]
        self.max_clients = max_clients
        self.idle_timeout_s = idle_timeout_s
        self.evict_idle_s = evict_idle_s
        self.accepted = self.refused = self.evicted = self.timed_out = 0
        self._active: dict = {}              # connection -> monotonic time of its last byte
        self._stop = threading.Event()
        self._count_lock = threading.Lock()

    @property
    def clients(self) -> int:
        # under the lock: an admission evicts one connection and adds another, and a reader
        # between the two would count one short
        with self._count_lock:
            return len(self._active)

    def start(self) -> Lx200Server:
        threading.Thread(target=self._accept, name="lx200-accept", daemon=True).start()
        return self

    def stop(self) -> None:
        self._stop.set()
        try:
            self.sock.close()
        except OSError:
            pass
        with self._count_lock:
            conns = list(self._active)
        for c in conns:
            _hang_up(c)

    def _accept(self) -> None:
        while not self._stop.is_set():
            try:
                conn, peer = self.sock.accept()
            except OSError:
                return
            if self.access is not None and not self.access.admits(peer):
                self.access.refuse(peer[0], "an LX200 connection", "the network is refused")
                _hang_up(conn)
                continue
            with self._count_lock:
                now = self._now()        # read before the count shows: a reader of it sees this moment
                self.accepted += 1
                if len(self._active) >= self.max_clients:
                    oldest = min(self._active, key=self._active.get)
                    if now - self._active[oldest] >= self.evict_idle_s:
                        del self._active[oldest]
                        self.evicted += 1
                        _hang_up(oldest)
                        log.info("LX200: closed an idle connection to make room for %s", peer)
                    else:
                        self.refused += 1
                        log.warning("LX200: refusing %s: %d clients already, all active", peer, self.max_clients)
                        _hang_up(conn)
                        continue
                self._active[conn] = now
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            conn.settimeout(self.idle_timeout_s)
            threading.Thread(target=self._serve, args=(conn, peer), name="lx200-client", daemon=True).start()

    def _now(self) -> float:
        return self.mount.clock.monotonic()

    def _serve(self, conn: socket.socket, peer=None) -> None:
        session = Lx200Session(self.mount, access=self.access, peer=peer[0] if peer else "")
        try:
            with conn:
                while not self._stop.is_set():
                    try:
                        data = conn.recv(256)
                    except TimeoutError:
                        self.timed_out += 1
                        return
                    except OSError:
                        return
                    if not data:
                        return
                    with self._count_lock:
                        if conn not in self._active:
                            return           # evicted meanwhile
                        self._active[conn] = self._now()
                    reply = _answer(self.mount, session, data)
                    if reply:
                        try:
                            conn.sendall(reply)
                        except OSError:
                            return
        finally:
            with self._count_lock:
                self._active.pop(conn, None)


def _hang_up(conn: socket.socket) -> None:
    try:
        conn.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass
    try:
        conn.close()
    except OSError:
        pass


class Lx200SerialServer:
    """LX200 on a serial line: ``device=None`` makes a pseudo-terminal (its path in
    ``self.path``; ``link`` also makes a stable symlink to it), otherwise the named
    port is opened with pyserial at ``baud`` (Meade's default 9600 8N1)."""

    def __init__(self, mount: MountModel, device: str | None = None, baud: int = 9600,
                 link: str | None = None):
        self.mount = mount
        self.serial = None
        self.master_fd = self.slave_fd = None
        self.link = None
        if device is None:
            self.master_fd, self.slave_fd = os.openpty()
            tty.setraw(self.master_fd)
            tty.setraw(self.slave_fd)        # no echo, no line editing: a clean 8-bit line
            self.path = os.ttyname(self.slave_fd)
            if link:
                if os.path.islink(link):
                    os.unlink(link)
                os.symlink(self.path, link)
                self.link = link
        else:
            import serial  # pyserial
            self.serial = serial.Serial(device, baudrate=baud, timeout=0.1)
            self.path = device
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> Lx200SerialServer:
        self._thread = threading.Thread(target=self._run, name="lx200-serial", daemon=True)
        self._thread.start()
        return self

    def _read(self) -> bytes:
        if self.serial is not None:
            return self.serial.read(256)
        r, _, _ = select.select([self.master_fd], [], [], 0.1)
        if not r:
            return b""
        try:
            return os.read(self.master_fd, 256)
        except OSError:
            return b""

    def _write(self, data: bytes) -> None:
        if self.serial is not None:
            self.serial.write(data)
        else:
            os.write(self.master_fd, data)

    def _run(self) -> None:
        session = Lx200Session(self.mount)
        while not self._stop.is_set():
            try:
                data = self._read()
            except Exception as e:           # a pulled USB adapter: report and stop this line
                log.error("LX200 serial %s: %s", self.path, e)
                return
            if not data:
                continue
            reply = _answer(self.mount, session, data)
            if reply:
                try:
                    self._write(reply)
                except OSError as e:
                    log.warning("LX200 serial %s: write failed: %s", self.path, e)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        if self.serial is not None:
            self.serial.close()
        for fd in (self.master_fd, self.slave_fd):
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
        if self.link and os.path.islink(self.link):
            os.unlink(self.link)


def add_lx200_arguments(ap) -> None:
    g = ap.add_argument_group("LX200 (INDI, Stellarium, SkySafari)")
    g.add_argument("--lx200-port", type=int, default=4030,
                   help="LX200 over TCP on the Alpaca listen address (default 4030; -1: off)")
    g.add_argument("--lx200-serial", metavar="DEVICE|pty",
                   help="also serve LX200 on a serial port (e.g. /dev/ttyUSB1, 9600 8N1) or, with 'pty', "
                        "on a new pseudo-terminal whose path is printed")
    g.add_argument("--lx200-link", metavar="PATH",
                   help="with --lx200-serial pty: a stable symlink to the pty (e.g. /tmp/skyaxis-lx200)")
    g.add_argument("--lx200-baud", type=int, default=9600, help="baud rate of --lx200-serial DEVICE (default 9600)")
    g.add_argument("--lx200-max-clients", type=int, default=32,
                   help="LX200 TCP connections at once (default 32; an idle one is closed to make room)")
    g.add_argument("--lx200-idle-timeout", type=float, default=120.0,
                   help="close an LX200 TCP connection silent this long, s (default 120)")


def start_lx200(mount: MountModel, args, host: str, access=None) -> list:
    """Start the LX200 servers the arguments ask for; print where they are.  Returns them.
    access: who may control over TCP (host/access.py); a serial line is a local cable: it controls."""
    import sys
    started = []
    if args.lx200_port >= 0:
        try:
            lx = Lx200Server(mount, host=host, port=args.lx200_port,
                             max_clients=getattr(args, "lx200_max_clients", 32),
                             idle_timeout_s=getattr(args, "lx200_idle_timeout", 120.0), access=access).start()
            started.append(lx)
            print(f"LX200 over TCP at {lx.host}:{lx.port} (INDI 'LX200 Generic' over the network, SkySafari)",
                  flush=True)
        except OSError as e:
            print(f"LX200 TCP server not started on port {args.lx200_port}: {e}", file=sys.stderr)
    if args.lx200_serial:
        device = None if args.lx200_serial == "pty" else args.lx200_serial
        try:
            line = Lx200SerialServer(mount, device=device, baud=args.lx200_baud, link=args.lx200_link).start()
            started.append(line)
            shown = f"{line.path}" + (f" (linked at {line.link})" if line.link else "")
            print(f"LX200 on serial line {shown} (INDI serial, Stellarium 'Meade LX200 (compatible)')", flush=True)
        except Exception as e:
            print(f"LX200 serial line {args.lx200_serial} not opened: {e}", file=sys.stderr)
    return started
