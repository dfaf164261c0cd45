"""Alt-azimuth tracking and guiding on the board: streamed segments and sky-direction pulses.

Owns what the bridge sends an alt-az mount while it tracks (seed 002 P2-7):

  segments   every ``track_update_s`` (1 s of board time) one position-and-rate
             segment per axis, scheduled half a segment ahead on the board's UT1
             clock (the lead time: the board starts it exactly then, whatever the
             link's latency; one that arrives late starts at once as if on time).
             Position: the object counter X_t as read (with its sub-pulse phase:
             dropping it would lose half a pulse a segment), plus the demanded path's
             increment from the read to the segment's start (ERFA's observed place,
             refraction, the pointing model, the azimuth nearest the reference
             azimuth); rate: the path's secant over the segment (eq 13's base speed
             from a one-second lead).  Anchoring on X_t, not on the ideal path, keeps
             every guide pulse and every offset: the board adds the guide motion
             since the read (g_ref), and the host never pulls the axes back.
  pulses     a north/south/east/west pulse moves both axes at once at the rates
             that move the sky at the guide rate (the local Jacobian of hd -> ae);
             N/S pulses run on guide channel 1 and E/W on channel 0, so a guider's
             RA and Dec pulses overlap and add as on an equatorial mount.

The board follows X_t by seed 002's law (firmware axis/follow.py: eqs 18-20,
k_A = 0.75 /s, k_Z = 0.5 /s).
"""

from __future__ import annotations

import math
from fractions import Fraction

from host.mount import errors as E
from host.mount import tracking
from host.mount.rates import pulses_per_deg
from host.pointing.geometry import wrap_pi
from host.units import AS_PER_RAD, MAS_PER_RAD, SIDEREAL_PER_SOLAR

CHANNEL_EW = 0          # guide channel of east/west (RA) pulses
CHANNEL_NS = 1          # guide channel of north/south (Dec) pulses
ZENITH_GUARD_DEG = 88.0


def send_segments(m, s) -> tuple[Fraction, Fraction]:
    """One segment per axis from status s (read just now); returns the rates sent (pulses/s)."""
    b = m.board()
    # X_t (and the guide counts) are the last control tick's, tick_age_us before the read: the
    # instant the status is dated by (board_clock.date) - subtracting the age again put the sky
    # place up to a tick early
    when = m.status_utc
    a1 = float(s.ra.angle_mas(s.ra.xt_exact)) / MAS_PER_RAD
    a2 = float(s.dec.angle_mas(s.dec.xt_exact)) / MAS_PER_RAD
    ha, dec, _ = m.sky.sky_of_axes(a1, a2)
    ra_app, dec_app = m.astro.observed_hd_to_apparent(ha, dec, when)
    seg = m.rates.update_s
    t_ms = (s.ut1_ms + int(round(0.5 * seg * 1000))) % 86_400_000       # half a segment ahead
    # from the counters' instant to the segment's start, board time
    lead = 0.5 * seg - s.ut1_us / 1e6 + s.tick_age_us / 1e6
    ra_dot = m.rates.ra_rate * 15 * SIDEREAL_PER_SOLAR / AS_PER_RAD    # s of RA per sidereal s -> rad/s
    dec_dot = m.rates.dec_rate / AS_PER_RAD
    path = tracking.axis_path(m.astro, m.pstate.model, ra_app, dec_app, ra_dot, dec_dot, when,
                              (0.0, lead, lead + seg), 0, m.rates.correction, m.sky.ideal_axes)
    rates = []
    for axis, st, g, k in ((0, s.ra, s.guide_ra, 0), (1, s.dec, s.guide_dec, 1)):
        d_lead = path[1][k] - path[0][k]
        d_seg = path[2][k] - path[1][k]
        if k == 0:
            d_lead, d_seg = wrap_pi(d_lead), wrap_pi(d_seg)
        x = st.xt_exact + Fraction(d_lead / (2 * math.pi)) * st.ppr     # the sub-pulse phase kept
        hz = Fraction(d_seg / seg / (2 * math.pi)) * st.ppr
        m.command(b.segment, axis, t_ms, x, hz, g)
        rates.append(hz)
    m.rates.rates_hz = (rates[0], rates[1])
    return m.rates.rates_hz


def pulse_guide(m, b, s, direction: int, duration_ms: int) -> None:
    """A sky-direction pulse (0 N, 1 S, 2 E, 3 W) on both axes at once, for the same time, at the
    rates that move the sky at the guide rate there; N/S and E/W pulses use separate guide
    channels (they overlap and add); a later pulse in the same sky axis replaces the earlier."""
    import erfa
    pt = m.pointing(s)
    lat = math.radians(m.astro.site.latitude_deg)
    if math.degrees(pt.alt) > ZENITH_GUARD_DEG:
        raise E.InvalidOperation(f"PulseGuide refused within {90 - ZENITH_GUARD_DEG:g} deg of the zenith on an "
                                 "alt-az mount (the azimuth would need an unbounded rate)")
    eps = 1e-6
    sky_step = {0: (0.0, eps), 1: (0.0, -eps), 2: (-eps / math.cos(pt.dec), 0.0),
                3: (eps / math.cos(pt.dec), 0.0)}[direction]     # (dHA, dDec): east = HA decreasing
    a0 = erfa.hd2ae(pt.ha, pt.dec, lat)
    a1 = erfa.hd2ae(pt.ha + sky_step[0], pt.dec + sky_step[1], lat)
    ns = direction in (0, 1)
    rate_deg_s = m.guiding.rate_dec_deg_s if ns else m.guiding.rate_ra_deg_s
    channel = CHANNEL_NS if ns else CHANNEL_EW
    for axis, st, d_ang in ((0, s.ra, wrap_pi(a1[0] - a0[0])), (1, s.dec, a1[1] - a0[1])):
        hz = Fraction(abs(d_ang) / eps * rate_deg_s) * pulses_per_deg(st)
        if hz < Fraction(1, 16):               # this axis hardly moves for this direction
            continue
        m.command(b.set_guide_rate, axis, hz, channel)
        m.command(b.pulse_axis, axis, channel, 1 if d_ang > 0 else -1, duration_ms)
