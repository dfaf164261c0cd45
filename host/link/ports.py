"""Byte ports to a board: the serial line (pyserial) and RTU frames over TCP.

A port moves bytes and nothing else; the transaction discipline (framing a
reply, checking it against its request, waiting out a late line) lives in
``host/link/rtu.py`` above it, so every port - these two, the simulator's
in-process port (``sim/inproc.py``) and the tests' fault-injecting relay -
gets the same rules.  The interface, duck-typed:

  where: str                 what the port is, for messages
  baudrate: int | None       the line's rate (None: no wire timing, TCP)
  open() / close()
  write(data)                send bytes now
  read(max_bytes, timeout_s) what has arrived, waiting up to timeout_s for
                             the first byte; b"" when nothing came
  discard_input() -> int     drop what has arrived and not been read

A port raises OSError when the line is gone (the cable, the USB adapter, the
virtual board); the client then reopens it.
"""

from __future__ import annotations

import select
import socket


class SerialPort:
    """A serial device (/dev/ttyUSB0, a pseudo-terminal) at 8N1, through pyserial."""

    def __init__(self, path: str, baudrate: int = 115200):
        self.path = path
        self.baudrate = baudrate
        self.where = path
        self._s = None

    def open(self) -> None:
        import serial
        try:
            self._s = serial.Serial(self.path, self.baudrate, bytesize=8, parity="N", stopbits=1,
                                    timeout=0, write_timeout=1.0)
        except serial.SerialException as e:
            raise OSError(f"cannot open {self.path}: {e}") from None

    def close(self) -> None:
        if self._s is not None:
            try:
                self._s.close()
            finally:
                self._s = None

    def _need(self):
        if self._s is None:
            raise OSError(f"{self.path} is not open")
        return self._s

    def write(self, data: bytes) -> None:
        import serial
        try:
            self._need().write(data)
        except serial.SerialException as e:
            raise OSError(str(e)) from None

    def read(self, max_bytes: int, timeout_s: float) -> bytes:
        import serial
        s = self._need()
        try:
            if not s.in_waiting:
                r, _, _ = select.select([s.fileno()], [], [], max(0.0, timeout_s))
                if not r:
                    return b""
            return s.read(min(max_bytes, max(1, s.in_waiting)))
        except (serial.SerialException, ValueError, TypeError) as e:
            raise OSError(str(e)) from None

    def discard_input(self) -> int:
        import serial
        s = self._need()
        try:
            n = s.in_waiting
            s.reset_input_buffer()
            return n
        except serial.SerialException as e:
            raise OSError(str(e)) from None


class TcpPort:
    """RTU frames over a TCP stream (an RS-485-to-Ethernet gateway, the virtual board's --tcp)."""

    baudrate: int | None = None

    def __init__(self, host: str, port: int, connect_timeout_s: float = 2.0):
        self.host, self.port = host, port
        self.where = f"tcp://{host}:{port}"
        self.connect_timeout_s = connect_timeout_s
        self._s: socket.socket | None = None

    def open(self) -> None:
        s = socket.create_connection((self.host, self.port), timeout=self.connect_timeout_s)
        s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        s.setblocking(False)
        self._s = s

    def close(self) -> None:
        if self._s is not None:
            try:
                self._s.close()
            finally:
                self._s = None

    def _need(self) -> socket.socket:
        if self._s is None:
            raise OSError(f"{self.where} is not open")
        return self._s

    def write(self, data: bytes) -> None:
        s = self._need()
        s.setblocking(True)
        try:
            s.sendall(data)
        finally:
            s.setblocking(False)

    def read(self, max_bytes: int, timeout_s: float) -> bytes:
        s = self._need()
        r, _, _ = select.select([s], [], [], max(0.0, timeout_s))
        if not r:
            return b""
        try:
            data = s.recv(max_bytes)
        except BlockingIOError:
            return b""
        if not data:
            raise OSError(f"{self.where} closed by the other end")
        return data

    def discard_input(self) -> int:
        s = self._need()
        n = 0
        while True:
            try:
                data = s.recv(4096)
            except BlockingIOError:
                return n
            if not data:
                raise OSError(f"{self.where} closed by the other end")
            n += len(data)
