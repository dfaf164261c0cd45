"""One discrete-event time line for a simulated board and everything around it.

``World.advance_to(t_us)`` runs the board (its ticks and its link polls,
``Board.advance_to``) up to each scheduled event in turn and fires the event
at its exact virtual microsecond: a line relay releasing a delayed frame,
a camera's exposure ending, a host task's next period.  The host's clock and
its in-process port (``sim/inproc.py``) advance the world, never the board
directly, so nothing scheduled is ever passed over.  Events at the same
instant fire in the order they were scheduled: every run is identical.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable

from sim.board import Board


class World:
    def __init__(self, board: Board):
        self.board = board
        self._events: list[tuple[int, int, Callable[[], None]]] = []
        self._order = itertools.count()

    @property
    def t_us(self) -> int:
        return self.board.clock.t_us

    def at(self, t_us: int, fn: Callable[[], None]) -> None:
        """Run fn when virtual time reaches t_us (at once on the next advance if already past)."""
        heapq.heappush(self._events, (int(t_us), next(self._order), fn))

    def after(self, dt_us: int, fn: Callable[[], None]) -> None:
        self.at(self.t_us + int(dt_us), fn)

    def next_event_us(self):
        """The time of the next scheduled event (us), or None."""
        return self._events[0][0] if self._events else None

    def advance_to(self, t_us: int) -> None:
        ev = self._events
        while ev and ev[0][0] <= t_us:
            t, _, fn = heapq.heappop(ev)
            if t > self.board.clock.t_us:
                self.board.advance_to(t)
            fn()
        if t_us > self.board.clock.t_us:
            self.board.advance_to(t_us)

    def replace_board(self, board: Board) -> None:
        """After a simulated power cycle: the new firmware instance on the same time line."""
        self.board = board
