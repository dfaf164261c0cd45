"""Pulse guiding: guide rates, guide pulses and whether one still runs, for every face (Alpaca, LX200,
EPICS) through the mount model.

A pulse is checked the same way for every face (check_pulse, pulse_refusal), refused while an
axis slews or a motion intent runs (on the board's present state, not a cached one), and sent in
the board's terms: a sky-north pulse is Dec-axis minus on the flipped pier side; on an alt-az
mount each pulse is projected onto both axes' tracking segments (host/mount/altaz_stream.py).
The board runs an acknowledged pulse for exactly its duration from its execution, so until then
``is_guiding`` answers True without asking; after it, the first status dated past the pulse's
end gives the board's word - the poller is woken for it (no request waits for a read).
"""

from __future__ import annotations

from collections import deque

from axis import codes as C

from host.link.client import Status
from host.mount import errors as E
from host.units import SIDEREAL_ARCSEC_S

BUSY = (C.MODE_SLEWING, C.MODE_STOPPING)
CONFIRM_AFTER_S = 0.003            # a status this long past a pulse's end has the board's word on it


def check_pulse(direction: int, duration_ms: int) -> None:
    """PulseGuide's argument checks, the same for every face (Alpaca, LX200, EPICS)."""
    if direction not in (0, 1, 2, 3):
        raise E.InvalidValue(f"PulseGuide direction {direction} invalid: 0 north, 1 south, 2 east, 3 west")
    if not 0 <= duration_ms <= 65535:
        raise E.InvalidValue(f"PulseGuide duration {duration_ms} ms out of range 0..65535 ms")


def pulse_refusal(s: Status, names=("RA", "Dec")) -> str | None:
    """Why a guide pulse is refused in this status (an axis slewing or stopping), or None."""
    what = ", ".join(f"{n} axis {C.MODE_NAMES[st.mode]}" for n, st in zip(names, (s.ra, s.dec)) if st.mode in BUSY)
    return f"PulseGuide refused: the mount is slewing ({what})" if what else None


class PulseGuiding:
    def __init__(self, m):
        self.m = m
        self.rate_ra_deg_s = 0.5 * SIDEREAL_ARCSEC_S / 3600
        self.rate_dec_deg_s = 0.5 * SIDEREAL_ARCSEC_S / 3600
        self.pulse_end_s = -1e9            # clock.monotonic() by which the acknowledged pulses end
        self.log: deque = deque(maxlen=200)   # (UTC s, direction 0 N 1 S 2 E 3 W, ms) as asked

    def set_rate(self, axis: int, deg_s: float) -> None:
        """The guide rate of one axis (0 RA, 1 Dec), deg/s on the sky: on an equatorial mount the
        board's guide engine rate, on an alt-az mount the sky rate each pulse is projected with."""
        lo, hi = 0.1 * SIDEREAL_ARCSEC_S / 3600, SIDEREAL_ARCSEC_S / 3600
        if not lo <= deg_s <= hi:
            raise E.InvalidValue(f"guide rate {deg_s:.7f} deg/s out of range {lo:.7f}..{hi:.7f} deg/s "
                                 "(0.1x to 1x sidereal)")
        m = self.m
        b = m.board()
        s = m.fresh()
        m.axes.set_guide_rate(m, b, s, axis, deg_s)     # host/mount/axes.py
        if axis == 0:
            self.rate_ra_deg_s = deg_s
        else:
            self.rate_dec_deg_s = deg_s

    def pulse(self, direction: int, duration_ms: int) -> None:
        """A guide pulse in a sky direction (0 N, 1 S, 2 E, 3 W): mapped onto the Dec axis's sense on
        the flipped pier side, projected onto both axes on an alt-az mount."""
        check_pulse(direction, duration_ms)
        m = self.m
        b = m.board()
        s = m.fresh()
        m.check_not_parked(s)
        if s.ra.mode in BUSY or s.dec.mode in BUSY:
            s = m.refresh()         # refuse only on the board's present state, not a cached one
        it = m.motion.live_intent()
        if s.ra.mode in BUSY or s.dec.mode in BUSY or (it is not None and it.kind == "move"):
            raise E.InvalidOperation(pulse_refusal(s) or "PulseGuide refused: the mount is slewing "
                                                          "(a MoveAxis is running)")
        if duration_ms == 0:
            return
        m.axes.pulse(m, b, s, direction, duration_ms)   # host/mount/axes.py
        self.log.append((m.clock.utc().timestamp(), direction, duration_ms))
        self.sent(duration_ms)

    def sent(self, duration_ms: int) -> None:
        """The board acknowledged a pulse: its guide engine runs it for exactly duration_ms from
        its execution, which came before this acknowledgement - so it ends by now + duration."""
        m = self.m
        end = m.clock.monotonic() + duration_ms / 1000 / m.speed
        self.pulse_end_s = max(self.pulse_end_s, end)
        m.poller.wake_at(self.pulse_end_s + CONFIRM_AFTER_S)

    def is_guiding(self, s: Status | None, counters_s: float) -> bool:
        """True while the board's guide engine still runs a pulse: until the acknowledged pulses'
        end without asking; after it, the word of the first status whose counters are dated past
        that end (counters_s: their instant on the host's monotonic clock)."""
        if self.m.clock.monotonic() < self.pulse_end_s or counters_s <= self.pulse_end_s:
            return True
        return s is not None and (s.ra.guiding or s.dec.guiding)
