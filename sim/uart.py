"""Simulated UART: bytes reach the firmware at the wire's pace, in virtual time.

The firmware's RTU slave finds frame ends by 3.5 character times of silence,
so the simulated line must deliver bytes no faster than the baud rate allows:
each byte fed at virtual time t is released one character time (11 bits)
after the previous one.  What the firmware writes goes to ``on_tx``.
Implements the board UART's methods the firmware uses: any(), readinto(), write().
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

from sim.clock import VirtualClock


class SimUart:
    def __init__(self, clock: VirtualClock, baud: int = 115200,
                 on_tx: Callable[[bytes], None] | None = None):
        self.clock = clock
        self.baud = baud
        self.char_us = 11_000_000 / baud
        self._queue: deque[tuple[float, int]] = deque()    # (release time us, byte)
        self._next_free_us = 0.0
        self._tx_free_us = 0.0
        self._outbox: deque[tuple[float, bytes]] = deque()   # (time the last byte is on the wire, data)
        self.on_tx = on_tx
        self.bytes_in = 0
        self.bytes_out = 0

    def feed(self, data: bytes) -> None:
        """Bytes from the host, arriving now (virtual time)."""
        t = max(float(self.clock.t_us), self._next_free_us)
        for b in data:
            t += self.char_us
            self._queue.append((t, b))
        self._next_free_us = t
        self.bytes_in += len(data)

    def _ready(self) -> int:
        now = self.clock.t_us
        n = 0
        for t, _ in self._queue:
            if t > now:
                break
            n += 1
        return n

    # ---- the firmware's side ----

    def any(self) -> int:
        return self._ready()

    def readinto(self, buf) -> int:
        k = min(len(buf), self._ready())
        for i in range(k):
            buf[i] = self._queue.popleft()[1]
        return k

    def write(self, buf) -> int:
        """The board transmits: the bytes reach the host after their wire time."""
        data = bytes(buf)
        self.bytes_out += len(data)
        t = max(float(self.clock.t_us), self._tx_free_us) + len(data) * self.char_us
        self._tx_free_us = t
        self._outbox.append((t, data))
        self.flush_due()
        return len(data)

    def next_tx_due_us(self):
        """When the first transmission still on the wire will have left it (us), or None."""
        return self._outbox[0][0] if self._outbox else None

    def flush_due(self) -> None:
        """Hand the host every transmission whose last byte has left the wire by now."""
        now = self.clock.t_us
        while self._outbox and self._outbox[0][0] <= now:
            _, data = self._outbox.popleft()
            if self.on_tx is not None:
                self.on_tx(data)
