"""Guiding: guide rates, guide pulses and whether one still runs, for every face (Alpaca, LX200,
EPICS) through the mount model.

A pulse is checked the same way for every face (check_pulse, pulse_refusal), refused while an
axis slews or a MoveAxis runs (on the board's present state, not a cached one), and sent in the
board's terms: a sky-north pulse is Dec-axis minus on the flipped pier side; on an alt-az mount
each pulse is projected onto both axes' tracking segments (host/mount/altaz_stream.py). The board
runs an acknowledged pulse for exactly its duration from its execution, so until then
``is_pulse_guiding`` answers without asking; after it, one register read gives the board's word.
"""

from __future__ import annotations

from typing import Optional

from axis import codes as C
from host.link import LinkError
from host.link.client import Status
from host.mount import errors as E
from host.units import SIDEREAL_ARCSEC_S


def check_pulse(direction: int, duration_ms: int) -> None:
    """PulseGuide's argument checks, the same for every face (Alpaca, LX200, EPICS)."""
    if direction not in (0, 1, 2, 3):
        raise E.InvalidValue(f"PulseGuide direction {direction} invalid: 0 north, 1 south, 2 east, 3 west")
    if not 0 <= duration_ms <= 65535:
        raise E.InvalidValue(f"PulseGuide duration {duration_ms} ms out of range 0..65535 ms")


def pulse_refusal(s: Status, names=("RA", "Dec")) -> Optional[str]:
    """Why a guide pulse is refused in this status (an axis slewing or stopping), or None."""
    busy = (C.MODE_SLEWING, C.MODE_STOPPING)
    what = ", ".join(f"{n} axis {C.MODE_NAMES[st.mode]}" for n, st in zip(names, (s.ra, s.dec)) if st.mode in busy)
    return f"PulseGuide refused: the mount is slewing ({what})" if what else None


def set_guide_rate(m, axis: int, deg_s: float) -> None:
    """The guide rate of one axis (0 RA, 1 Dec), deg/s on the sky: on an equatorial mount the
    board's guide engine rate, on an alt-az mount the sky rate each pulse is projected with."""
    lo, hi = 0.1 * SIDEREAL_ARCSEC_S / 3600, SIDEREAL_ARCSEC_S / 3600
    if not lo <= deg_s <= hi:
        raise E.InvalidValue(f"guide rate {deg_s:.7f} deg/s out of range {lo:.7f}..{hi:.7f} deg/s "
                             "(0.1x to 1x sidereal)")
    with m.lock:
        b = m._need()
        s = m.fresh()
        m.axes.set_guide_rate(m, b, s, axis, deg_s)     # host/mount/axes.py
        if axis == 0:
            m.guide_rate_ra_deg_s = deg_s
        else:
            m.guide_rate_dec_deg_s = deg_s


def pulse_guide(m, direction: int, duration_ms: int) -> None:
    """A guide pulse in a sky direction (0 N, 1 S, 2 E, 3 W): mapped onto the Dec axis's sense on
    the flipped pier side, projected onto both axes on an alt-az mount."""
    check_pulse(direction, duration_ms)
    with m.lock:
        b = m._need()
        s = m.fresh()
        m._check_not_parked(s)
        busy = (C.MODE_SLEWING, C.MODE_STOPPING)
        if s.ra.mode in busy or s.dec.mode in busy:
            s = m.refresh()         # refuse only on the board's present state, not a cached one
        if s.ra.mode in busy or s.dec.mode in busy or any(m.moving):
            raise E.InvalidOperation(pulse_refusal(s) or "PulseGuide refused: the mount is slewing "
                                                          "(a MoveAxis is running)")
        if duration_ms == 0:
            return
        m.axes.pulse(m, b, s, direction, duration_ms)   # host/mount/axes.py
        m.guide_log.append((m.clock.utc().timestamp(), direction, duration_ms))
        pulse_sent(m, duration_ms)


def pulse_sent(m, duration_ms: int) -> None:
    """The board acknowledged a pulse: its guide engine runs it for exactly duration_ms from
    its execution, which came before this acknowledgement - so it ends by now + duration."""
    now = m.clock.monotonic()
    m.guide_confirm_after = now
    m.pulse_end_s = max(m.pulse_end_s, now + duration_ms / 1000 / m.speed)


def is_pulse_guiding(m) -> bool:
    """True while the board's guide engine still runs a pulse.

    Until the acknowledged pulses' end the answer is True without asking the board (it runs
    the pulse for exactly its duration); after it, a one-register read of the guide flags
    (~1.3 ms of wire at 115200 baud) gives the board's own word, so a guider sees
    False within a few ms of the pulse's end.  Without a pulse of ours: the last status."""
    now = m.clock.monotonic()
    if now < m.pulse_end_s:
        return True
    s = m.status
    counters_s = -1e9 if s is None else s.rx_s - s.wire_reply_s - s.tick_age_us / 1e6
    if counters_s <= m.pulse_end_s or m.status_time <= m.guide_confirm_after:
        with m.lock:
            try:
                ra, dec = m._need().read_guiding()
            except LinkError as e:
                raise E.DriverError(f"board not answering: {e}") from None
        if not (ra or dec):
            m.guide_confirm_after = m.pulse_end_s = min(m.pulse_end_s, now)
        return ra or dec
    s = m.fresh(0.25)
    return s.ra.guiding or s.dec.guiding
