"""The whole stack in virtual time: board, bridge and a guider, as fast as the CPU allows, identical every run.

    python -m sim.scenarios whole-stack [--seconds 600] [--seed 1] [--host-delay-ms 300] [--json]

The firmware on simulated drives -> the World's one time line -> the in-process port (the wire's
timing: bytes x 10 / baud, the 3.5-character silence) -> BoardClient -> MountModel, every part on
one VirtualHostClock (sim/vstack.py).  The bridge polls every 0.1 s; a goto lands on a star;
then a deliberate tracking error (RA rate +0.02 s of RA per sidereal second, Dec +0.1"/s)
drifts the mount off the star and a guider pulses it back every 2 s from the mount's own
reading (0.7 gain, the board's 0.5x sidereal guide rate).

host_delay_ms: before every request the host stalls a random 0..host_delay_ms (seeded): a loaded
telescope computer.  The goto is sent as the board's own sidereal-time RA and a Sync as a zero
shift dated by the board's tick, and the board's clock is corrected by relative shifts, so where
the mount lands and tracks does not depend on it: `tests/sim/scenarios/test_whole_stack.py`
compares the physical axis angles with and without, averaged over every board tick (landed: 2 s;
guided: the second half) as a camera integrates them. The board has no periodic error or
backlash here: they would show the different instants of two runs, not the host.
The digest is a SHA-256 of every second's board state (tick, counters, guide displacement) and
the bridge's readings: two runs of the same arguments give the same digest.
"""

from __future__ import annotations

import hashlib
import json
import math
import random
import statistics
import tempfile
import time

from host.units import AS_PER_RAD, SIDEREAL_ARCSEC_S
from sim.vstack import UTC0, vstack


class StallingPort:
    """A port that stalls the host a random 0..max_s (virtual) before every request it writes."""

    def __init__(self, inner, clock, max_s: float, seed: int):
        self.inner, self.clock, self.max_s = inner, clock, max_s
        self.rng = random.Random(seed)
        self.baudrate = inner.baudrate
        self.where = f"{inner.where}, the host stalling up to {max_s * 1000:.0f} ms before each request"

    def write(self, data: bytes) -> None:
        if self.max_s > 0:
            self.clock.sleep(self.rng.uniform(0.0, self.max_s))
        self.inner.write(data)

    def __getattr__(self, name):
        return getattr(self.inner, name)


def simulate(seconds: float = 600.0, seed: int = 1, host_delay_ms: float = 0.0, work_dir: str | None = None) -> dict:
    work = work_dir or tempfile.mkdtemp(prefix="skyaxis-whole-stack-")
    import pathlib
    st = vstack(pathlib.Path(work), board=_board(seed), seed=seed)
    m, b, clock = st.mount, st.board, st.clock
    if host_delay_ms > 0:
        st.link.t.port = StallingPort(st.link.t.port, clock, host_delay_ms / 1000, seed + 1000)
    w0, v0 = time.perf_counter(), clock.monotonic()
    m.set_tracking(True)
    st.poll(2.0)
    # a star about two hours east at +30 deg: a fixed place (from the time line's start, not from
    # when this run, stalled or not, got here)
    ra0_h = (m.astro.last_rad(UTC0) * 12 / math.pi + 2.0) % 24
    dec0_deg = 30.0
    m.slew_to_apparent(ra0_h, dec0_deg)
    t_land = None
    while clock.monotonic() - v0 < 300:
        st.poll(0.5)
        s = m.refresh()
        if m.motion.live_intent() is None and s.ra.mode_name == "tracking" and s.dec.mode_name == "tracking":
            t_land = clock.monotonic() - v0
            break
    if t_land is None:
        raise RuntimeError("the goto did not land within 300 virtual seconds")
    st.poll(3.0)
    landed = _mean_axes(st, 2.0)            # the tube over 2 s, as a camera integrating sees it
    land_err = _reading_error(m, ra0_h, dec0_deg)
    # a deliberate tracking error, then the guider
    m.set_ra_rate(0.02)
    m.set_dec_rate(0.1)
    guide_rate = SIDEREAL_ARCSEC_S * 0.5                        # the board's default: 0.5x sidereal, arcsec/s
    digest = hashlib.sha256()
    errs, pulses, t_next = [], 0, clock.monotonic()
    t_end = v0 + t_land + 5.0 + seconds
    # where the guided tube points, as a camera integrating over the second half would see it: the
    # true axes every board tick (not at the guider's sampling instants, which a stalled host shifts
    # along the guiding sawtooth)
    half_us = int((t_end - seconds / 2) * 1e6) + (b.clock.t_us - int(clock.monotonic() * 1e6))
    sums = [0.0, 0.0, 0]

    def integrate(board):
        if board.clock.t_us >= half_us:
            a1, a2 = _true_axes(board)
            sums[0] += a1
            sums[1] += a2
            sums[2] += 1
    b.observers.append(integrate)
    while clock.monotonic() < t_end:
        m.poll_once()
        now = clock.monotonic()
        if now >= t_next:
            t_next += 2.0
            e_ra, e_dec = _reading_error(m, ra0_h, dec0_deg)
            errs.append(math.hypot(e_ra, e_dec))
            for e, plus, minus in ((e_ra, 3, 2), (e_dec, 1, 0)):    # W lowers the RA, S the Dec
                ms = int(round(abs(e) * 0.7 / guide_rate * 1000))
                if ms >= 5:
                    m.pulse_guide(plus if e > 0 else minus, min(ms, 1500))
                    pulses += 1
            s = m.status
            digest.update(json.dumps([s.tick_seq, s.ra.x, s.dec.x, s.guide_ra, s.guide_dec,
                                      round(e_ra, 6), round(e_dec, 6)]).encode())
        clock.sleep(0.1)
    b.observers.remove(integrate)
    wall = time.perf_counter() - w0
    sim_s = clock.monotonic() - v0
    settled = errs[len(errs) // 2:]
    guided_axes = [sums[0] / sums[2], sums[1] / sums[2]]
    return {"seconds_simulated": sim_s, "wall_s": wall, "sim_per_wall": sim_s / wall,
            "landed_after_s": t_land, "landing_reading_error_arcsec": list(land_err),
            "landed_true_axes_arcsec": list(landed), "guided_true_axes_arcsec": guided_axes,
            "guide_pulses": pulses, "guided_rms_arcsec": math.sqrt(statistics.fmean(e * e for e in settled)),
            "guided_max_arcsec": max(settled), "host_delay_ms": host_delay_ms,
            "digest": digest.hexdigest()}


def _board(seed: int):
    """The default board without periodic error and backlash: the run compares where a stalled and
    a prompt host put the drives, and a periodic error would show the different instants at which
    each landed (the worm's 1" at 55 s moves 0.1" in a second), not the host."""
    from sim.board import Board, default_dec, default_ra
    ra, dec = default_ra(), default_dec()
    for a in (ra, dec):
        a.mech.pe = []
        a.mech.backlash_arcsec = 0.0
    return Board(ra, dec, link=True, seed=seed)


def _mean_axes(st, seconds: float) -> tuple[float, float]:
    """The true axes averaged over every board tick of the next ``seconds`` (the bridge polling):
    the tube's mean place, free of the sub-pulse sawtooth of a tracking axis's steps."""
    sums = [0.0, 0.0, 0]

    def add(board):
        a1, a2 = _true_axes(board)
        sums[0] += a1
        sums[1] += a2
        sums[2] += 1
    st.board.observers.append(add)
    try:
        st.poll(seconds)
    finally:
        st.board.observers.remove(add)
    return sums[0] / sums[2], sums[1] / sums[2]


def _true_axes(b) -> tuple[float, float]:
    """The simulated drives' true axis angles, the RA axis's referred to the stars (less the sidereal
    turn since the start of the time line), arcsec: equal in two runs when they point alike,
    whenever each happened to be sampled."""
    return (b.true_angle_arcsec("ra") - SIDEREAL_ARCSEC_S * b.clock.t_us / 1e6, b.true_angle_arcsec("dec"))


def _reading_error(m, ra_h: float, dec_deg: float) -> tuple[float, float]:
    pt = m.pointing(m.status, m.status_utc)
    e_ra = math.remainder(pt.ra_app - math.radians(ra_h * 15), 2 * math.pi) * math.cos(pt.dec_app) * AS_PER_RAD
    return e_ra, (pt.dec_app - math.radians(dec_deg)) * AS_PER_RAD


def add_arguments(p) -> None:
    p.add_argument("--seconds", type=float, default=600.0, help="virtual seconds of guided tracking (default 600)")
    p.add_argument("--seed", type=int, default=1, help="the simulation's seed (default 1)")
    p.add_argument("--host-delay-ms", type=float, default=0.0,
                   help="stall the host a random 0..this many ms before every request (default 0)")


def run(a) -> dict:
    if not 10 <= a.seconds <= 86400 or not 0 <= a.host_delay_ms <= 5000:
        raise ValueError("--seconds 10..86400 virtual s, --host-delay-ms 0..5000 ms")
    return simulate(a.seconds, a.seed, a.host_delay_ms)


def report(r: dict) -> str:
    e = r["landing_reading_error_arcsec"]
    return "\n".join([
        f"{r['seconds_simulated']:.0f} virtual s in {r['wall_s']:.1f} wall s: {r['sim_per_wall']:.0f}x real time "
        f"(board + bridge + guider, the host stalling up to {r['host_delay_ms']:g} ms before each request)",
        f"goto landed after {r['landed_after_s']:.1f} s, the reading {e[0]:+.3f}\" / {e[1]:+.3f}\" from the star",
        f"guided: {r['guide_pulses']} pulses, {r['guided_rms_arcsec']:.3f}\" RMS, max {r['guided_max_arcsec']:.3f}\"",
        f"digest {r['digest']}"])
