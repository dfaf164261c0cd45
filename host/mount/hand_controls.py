"""The board's operator inputs as the bridge sets and reports them: the ST-4 guide port and the
hand pad (firmware/guide/inputs.py, docs/wiring.md).

The bridge decides two things the board cannot know: the ST-4 port is switched off on an alt-az
mount (an RA or Dec press has no single machine axis there), and the hand pad's rate is whatever a
client chose last (Alpaca ``skyaxis:padrate``, LX200 ``:RG# :RC# :RM# :RS#``, EPICS ``PADRATE``) or
the pad's own rate key. Both are written at connect and again after a board restart (the board
forgets them), and neither moves anything. What the inputs do is the board's to report; the
published state carries it (host/mount/state.py): Slewing while the pad moves an axis.
"""

from __future__ import annotations

import logging

import regmap as R

from host.mount import errors as E

log = logging.getLogger("skyaxis.mount")

RATES = {name: i for i, name in enumerate(R.PAD_RATE_NAMES)}      # guide 0, centre 1, slew 2


def rate_number(rate) -> int:
    """A pad rate given as its name (guide, centre/center, slew) or number (0, 1, 2)."""
    if isinstance(rate, str):
        key = rate.strip().lower().replace("center", "centre")
        if key in RATES:
            return RATES[key]
        if key.isdigit():
            rate = int(key)
        else:
            raise E.InvalidValue(f"hand-pad rate {rate!r}: one of {', '.join(RATES)} (or 0, 1, 2)")
    if isinstance(rate, bool) or not isinstance(rate, int) or rate not in RATES.values():
        raise E.InvalidValue(f"hand-pad rate {rate!r}: one of {', '.join(RATES)} (or 0, 1, 2)")
    return rate


class HandControls:
    def __init__(self, m):
        self.m = m
        self.pad_on = True
        self.rate: int | None = None          # a client's choice; None: the board's own

    @property
    def st4_on(self) -> bool:
        return not self.m.altaz

    def apply(self, board_rate: int | None = None) -> None:
        """Write the switches and the rate (connect, after a restart); moves nothing."""
        rate = self.rate if self.rate is not None else (board_rate if board_rate is not None
                                                         else R.PAD_RATE_CENTRE)
        m = self.m
        m.command(m.board().set_inputs, self.st4_on, self.pad_on, rate)

    def set_rate(self, rate) -> str:
        """A client's hand-pad rate (name or number); the board's rate key may change it after."""
        n = rate_number(rate)
        self.rate = n
        self.apply()
        self.m.refresh()                         # the state every face reads says so at once
        log.info("hand-pad rate %s", R.PAD_RATE_NAMES[n])
        return R.PAD_RATE_NAMES[n]

    def remember(self, s) -> None:
        """The rate the board had (its rate key may have changed it) outlives a restart."""
        self.rate = s.pad_rate
