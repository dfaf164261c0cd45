"""LX200 over TCP (127.0.0.1:4030 by default): one Lx200Session per connection on the shared mount model."""

from __future__ import annotations

import socket
import threading

from host.ascom_bridge.lx200 import Lx200Session
from host.ascom_bridge.mount import MountModel


class Lx200Server:
    def __init__(self, mount: MountModel, host: str = "127.0.0.1", port: int = 4030):
        self.mount = mount
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind((host, port))
        self.sock.listen(8)
        self.host, self.port = self.sock.getsockname()[:2]
        self._stop = threading.Event()

    def start(self) -> "Lx200Server":
        threading.Thread(target=self._accept, name="lx200-accept", daemon=True).start()
        return self

    def stop(self) -> None:
        self._stop.set()
        try:
            self.sock.close()
        except OSError:
            pass

    def _accept(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            threading.Thread(target=self._serve, args=(conn,), name="lx200-client", daemon=True).start()

    def _serve(self, conn: socket.socket) -> None:
        session = Lx200Session(self.mount)
        with conn:
            while not self._stop.is_set():
                try:
                    data = conn.recv(256)
                except OSError:
                    return
                if not data:
                    return
                if not self.mount.connected:
                    try:
                        self.mount.connect()
                    except Exception:
                        return
                reply = session.feed(data)
                if reply:
                    try:
                        conn.sendall(reply)
                    except OSError:
                        return
