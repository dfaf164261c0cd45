"""The one place that builds what the host runs on: its clock and its ports to boards.

Every other host module is handed a clock (``monotonic()``, ``sleep()``,
``wait(event, s)``, ``utc()``) and a board link (``host.link.BoardClient`` on a port) and never
reads the wall clock or opens a line itself, so the whole stack runs as well
on the simulator's virtual clock in-process (``sim/inproc.py``) as on a real
serial line, and a fault can be put in anywhere between.
"""

from __future__ import annotations

import datetime as dt
import time
from typing import Optional

from host.link.client import BoardClient
from host.link.ports import SerialPort, TcpPort


class WallClock:
    """The host computer's clocks: monotonic for intervals, UTC (NTP-disciplined) for the sky."""
    speed = 1.0

    @staticmethod
    def monotonic() -> float:
        return time.monotonic()

    @staticmethod
    def sleep(seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)

    @staticmethod
    def wait(event, seconds: float) -> bool:
        """Sleep up to `seconds` or until `event` is set (a stop); True if it was set."""
        return event.wait(max(0.0, seconds))

    @staticmethod
    def utc() -> dt.datetime:
        return dt.datetime.now(dt.timezone.utc)

    now = utc

    @staticmethod
    def at_wall(t_s: float) -> dt.datetime:
        """The UTC of a time.time() stamp."""
        return dt.datetime.fromtimestamp(t_s, dt.timezone.utc)


def board_port(path: Optional[str] = None, tcp: Optional[tuple[str, int]] = None, baudrate: int = 115200):
    """A serial line (path) or RTU over TCP ((host, port)): exactly one."""
    if (path is None) == (tcp is None):
        raise ValueError("give exactly one of a serial device path or tcp=(host, port)")
    if path is not None:
        return SerialPort(path, baudrate)
    return TcpPort(*tcp)


def board_client(path: Optional[str] = None, tcp: Optional[tuple[str, int]] = None, *, clock=None,
                 unit_id: int = 1, baudrate: int = 115200, **kw) -> BoardClient:
    """A board link on a serial line or TCP, on the wall clock unless told otherwise."""
    return BoardClient(board_port(path, tcp, baudrate), clock or WallClock(), unit_id=unit_id, **kw)
