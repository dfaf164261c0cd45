"""A fault-injecting relay on the board link, in virtual time (seeded: every run the same faults).

``FaultyLine`` sits between the host's link and a port to the board (the
in-process port) and does to chosen frames what a late, noisy RS-485 line
and a loaded USB adapter do:

  requests (host -> board)  lost; a byte corrupted; cut short; delivered late;
                            delivered twice (the copy after the 3.5-character gap)
  replies  (board -> host)  lost; held past the host's timeout and delivered
                            late (into the next transaction); delivered twice;
                            cut short; a byte corrupted; preceded by noise

Each fault is drawn per frame with the probabilities of a ``FaultMix`` and
counted in ``counts`` (and logged in ``log``: virtual us, direction, kind),
so a test can hold what the host saw against what the line did.  Delays are
events on the ``World``'s time line, released at their exact microsecond.
"""

from __future__ import annotations

import random
from collections import Counter
from dataclasses import dataclass


@dataclass
class FaultMix:
    req_drop: float = 0.02
    req_corrupt: float = 0.02
    req_truncate: float = 0.01
    req_delay: float = 0.02
    req_duplicate: float = 0.03
    rep_drop: float = 0.02
    rep_delay: float = 0.04
    rep_duplicate: float = 0.03
    rep_truncate: float = 0.01
    rep_corrupt: float = 0.02
    rep_noise: float = 0.02
    delay_s: tuple[float, float] = (0.05, 1.0)    # how late a delayed frame arrives

    @classmethod
    def none(cls) -> FaultMix:
        return cls(**{k: 0.0 for k in cls.__dataclass_fields__ if k != "delay_s"})


class FaultyLine:
    """A port (``host/link/ports.py`` interface) that relays to ``inner`` through faults."""

    def __init__(self, inner, world, seed: int = 1, mix: FaultMix | None = None):
        self.inner = inner
        self.world = world
        self.rng = random.Random(seed)
        self.mix = mix if mix is not None else FaultMix()
        self.baudrate = inner.baudrate
        self.where = f"{inner.where} through a faulty line"
        self.enabled = True
        self.counts: Counter = Counter()
        self.log: list[tuple[int, str, str]] = []
        self._rx = bytearray()
        self.char_us = 11e6 / inner.baudrate if inner.baudrate else 100.0
        self._forced: dict[str, list[tuple[str, float]]] = {"req": [], "rep": []}

    def force(self, direction: str, kind: str, delay_s: float = 0.0) -> None:
        """Do this to the next frame that way ("req" or "rep"), whatever the mix says: a probe's
        exact fault (a reply held 0.7 s past a 0.5 s timeout)."""
        if direction not in self._forced:
            raise ValueError(f"direction {direction!r}: 'req' or 'rep'")
        self._forced[direction].append((kind, delay_s))

    # ---- the port interface ----

    def open(self) -> None:
        self.inner.open()

    def close(self) -> None:
        self.inner.close()

    def write(self, data: bytes) -> None:
        data = bytes(data)
        kind, forced_s = self._next("req")
        if kind == "drop":
            return
        data = self._mangle(kind, data)
        if kind == "delay":
            self.world.after(forced_s or self._delay_us(), lambda: self._to_board(data))
            return
        elif kind == "duplicate":
            gap = int(self.char_us * (len(data) + 5))          # the copy starts after a silence
            self.world.after(gap, lambda: self._to_board(data))
        self._to_board(data)

    def read(self, max_bytes: int, timeout_s: float) -> bytes:
        w = self.world
        end = w.t_us + _wait_us(timeout_s)
        self._pull(0.0)
        while not self._rx and w.t_us < end:
            # in short steps: a delayed frame released meanwhile must arrive at its own time
            self._pull(min(0.001, (end - w.t_us) / 1e6), wait=True)
        out = bytes(self._rx[:max_bytes])
        del self._rx[:max_bytes]
        return out

    def discard_input(self) -> int:
        self._pull(0.0)
        n = len(self._rx)
        self._rx.clear()
        return n

    # ---- the relay ----

    def _to_board(self, data: bytes) -> None:
        if self.inner.is_open:
            self.inner.write(data)

    def _pull(self, timeout_s: float, wait: bool = False) -> None:
        """Take what the board sent (waiting up to timeout_s if wait) and pass it through the faults."""
        if wait:
            chunk = self.inner.read(4096, timeout_s)
        else:
            chunk = self.inner.read(4096, 0.0) if self.inner.is_open else b""
        if chunk:
            self._reply(chunk)

    def _reply(self, data: bytes) -> None:
        kind, forced_s = self._next("rep")
        if kind == "drop":
            return
        data = self._mangle(kind, data)
        if kind == "delay":
            self.world.after(forced_s or self._delay_us(), lambda: self._rx.extend(data))
            return
        elif kind == "duplicate":
            self.world.after(int(self.char_us * 4), lambda: self._rx.extend(data))
        self._rx += data

    def _next(self, direction: str) -> tuple[str, int]:
        """The fault for the next frame this way, and a forced delay in us (0: drawn)."""
        if self._forced[direction]:
            kind, delay_s = self._forced[direction].pop(0)
            self.counts[f"{direction} {kind}"] += 1
            self.log.append((self.world.t_us, direction, kind))
            return kind, int(delay_s * 1e6)
        return self._draw(direction), 0

    def _draw(self, direction: str) -> str:
        if not self.enabled:
            return "pass"
        r = self.rng.random()
        acc = 0.0
        for name, p in vars(self.mix).items():
            if not name.startswith(direction + "_"):
                continue
            acc += p
            if r < acc:
                kind = name[len(direction) + 1:]
                self.counts[f"{direction} {kind}"] += 1
                self.log.append((self.world.t_us, direction, kind))
                return kind
        return "pass"

    def _mangle(self, kind: str, data: bytes) -> bytes:
        """The frame's bytes after a corrupting, cutting or noise-adding fault (others: unchanged)."""
        if kind == "corrupt":
            return self._corrupt(data)
        if kind == "truncate":
            return data[:self.rng.randrange(1, len(data))]
        if kind == "noise":
            return bytes(self.rng.randrange(256) for _ in range(self.rng.randint(1, 6))) + data
        return data

    def _corrupt(self, data: bytes) -> bytes:
        b = bytearray(data)
        i = self.rng.randrange(len(b))
        b[i] ^= 1 << self.rng.randrange(8)
        return bytes(b)

    def _delay_us(self) -> int:
        lo, hi = self.mix.delay_s
        return int(self.rng.uniform(lo, hi) * 1e6)


def _wait_us(timeout_s: float) -> int:
    """A wait in whole virtual microseconds: at least one for any positive wait, so a caller
    waiting out a line always sees time pass."""
    return max(1, -int(-timeout_s * 1e6 // 1)) if timeout_s > 0 else 0
