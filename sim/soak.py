"""Soak and load on the virtual observatory: the virtual board faster than
real time, the bridge on it, N Alpaca clients polling, a PHD2-style guider and an
LX200 client, for a given simulated time.  Counts every error, checks that the
object counter stayed exact (against an independent exact integral of the
tracking rate plus the guide pulses), and samples the process's memory.

The board runs in its own process (as a real board is apart from its host), each
Alpaca client in its own process too; the bridge, the guider and the LX200 client
share this one.  Used by ``bench/soak.py`` (the 12-hour figures) and by a short test
in ``tests/host/test_soak.py``.
"""

from __future__ import annotations

import gc
import os
import resource
import socket
import threading
import time
import tracemalloc
from dataclasses import dataclass, field
from fractions import Fraction

from alpaca.telescope import GuideDirections, Telescope
from axis import codes as C

from sim.board import Board
from sim.serve import VirtualBoardServer


@dataclass
class SoakResult:
    sim_s: float = 0.0
    wall_s: float = 0.0
    alpaca_requests: int = 0
    alpaca_errors: list = field(default_factory=list)
    client_hz: list = field(default_factory=list)   # each client's achieved poll rate
    lx200_requests: int = 0
    lx200_errors: list = field(default_factory=list)
    guide_pulses: int = 0
    guide_errors: list = field(default_factory=list)
    obj_counter_error: int = 0          # RA object counter minus the exact integral, pulses
    xd_end: int = 0                     # RA X_d = X_t - X at the end: still locked
    rss_mb: list = field(default_factory=list)     # (sim hours, peak RSS MB) samples
    py_heap_mb: list = field(default_factory=list)  # (sim hours, traced Python heap MB)
    board_mode: str = ""
    board_rss_mb: float = 0.0           # the board process's peak RSS


MEMBERS = ("RightAscension", "Declination", "Slewing", "Tracking", "Altitude", "Azimuth",
           "SideOfPier", "IsPulseGuiding", "SiderealTime", "AtPark")


def _poll_process(port: int, poll_hz: float, k: int, stop, out) -> None:
    """One Alpaca client in its own process (as PHD2, N.I.N.A. and the rest are):
    one request per poll, rotating over the members a client UI shows."""
    t = Telescope(f"127.0.0.1:{port}", 0)
    period = 1.0 / poll_hz
    n, errors = 0, []
    _ = t.Connected                             # the first request: imports and connection done
    out.put("ready")
    t_start = time.monotonic()
    t_next = t_start
    while not stop.is_set():
        # a 10 Hz timer, as a client UI's: a wake-up late by the machine's load is made up on the
        # next period; more than a period behind, the missed ticks are skipped, never fired in a burst
        t_next += period
        try:
            getattr(t, MEMBERS[(n + k) % len(MEMBERS)])
            n += 1
        except Exception as e:                  # every error counts; the soak must have none
            errors.append(f"client {k}: {type(e).__name__}: {e}")
        now = time.monotonic()
        if now < t_next:
            time.sleep(t_next - now)
        elif now - t_next > period:
            t_next = now
    out.put((n, errors[:20], len(errors), time.monotonic() - t_start))


def _board_process(seed: int, speed: float, cmd, out) -> None:
    """The virtual board in its own process (as a real board is apart from its host): serves
    its pty, and on request samples its counters for the exactness check."""
    b = Board(link=True, seed=seed)
    b.calibrate()
    srv = VirtualBoardServer(b, pty=True, speed=speed).start()
    out.put(srv.pty_path)
    ref = None
    while True:
        what = cmd.get()
        with srv.lock:
            ra = b.mount.ra
            if what == "mark":
                # the counters stand at the last control tick, not at the clock's present instant
                ref = (b._last_tick_us, ra.obj.count, ra.guide.nco.count,
                       Fraction(ra.obj.hz * ra.obj.den + ra.obj.frac, ra.obj.den),
                       # the NCO's sub-pulse phase (micro-pulses, and a fraction of one)
                       Fraction(ra.obj._acc_up * ra.obj.den + ra.obj._acc_frac, ra.obj.den * 1_000_000))
                out.put("marked")
            elif what == "time":
                out.put((b.clock.t_us - ref[0]) / 1e6 if ref else 0.0)
            elif what == "check":
                t0_us, obj0, guide0, rate, phase0 = ref
                dt_us = b._last_tick_us - t0_us
                exact = obj0 + (phase0 + rate * dt_us / 1_000_000).__floor__() + (ra.guide.nco.count - guide0)
                out.put(((b.clock.t_us - t0_us) / 1e6, ra.obj.count - exact, ra.xd,
                         f"RA {C.MODE_NAMES[ra.mode]}, Dec {C.MODE_NAMES[b.mount.dec.mode]}",
                         resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024))
                break
    srv.stop()


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run(sim_hours: float, speed: float, clients: int = 20, poll_hz: float = 10.0, guide_every_s: float = 2.0,
        tmp_state: str | None = None, progress=None, seed: int = 7) -> SoakResult:
    import multiprocessing as mp
    ctx = mp.get_context("spawn")              # no fork of a process with running threads
    res = SoakResult()
    bcmd, bout = ctx.Queue(), ctx.Queue()
    board = ctx.Process(target=_board_process, args=(seed, speed, bcmd, bout), daemon=True)
    board.start()
    pty_path = bout.get(timeout=600)
    import tempfile

    from host import wiring
    from host.bridge import bridge_options, build
    files = tempfile.mkdtemp(prefix="skyaxis-soak-")
    args = bridge_options(["--state", tmp_state or os.path.join(files, "bridge.json"),
                           "--pointing-model", os.path.join(files, "pointing.json"),
                           "--pec-model", os.path.join(files, "pec.json"), "--alpaca-port", "0",
                           "--discovery-port", "0", "--no-console", "--time-check", "0",
                           "--track-correction", "off",      # the exact reference is the sidereal rate
                           "--lx200-port", "0", "--indi-port", "-1"])
    clock = wiring.WallClock()
    bridge = build(args, wiring.board_client(pty_path, clock=clock), clock).start()
    server, lx = bridge.alpaca, bridge.lx200[0]
    stop = threading.Event()
    T = Telescope(f"127.0.0.1:{server.port}", 0)
    T.Connected = True
    T.Tracking = True
    while not T.Tracking:
        time.sleep(0.05)
    # the exact reference: from now on the RA object counter must advance by the
    # tracking rate's exact integral plus the guide pulses, nothing else
    bcmd.put("mark")
    assert bout.get(timeout=60) == "marked"

    def guider() -> None:
        t = Telescope(f"127.0.0.1:{server.port}", 0)
        dirs = (GuideDirections.guideWest, GuideDirections.guideNorth, GuideDirections.guideEast,
                GuideDirections.guideSouth)
        k = 0
        while not stop.is_set():
            time.sleep(guide_every_s / speed)
            try:
                if not t.IsPulseGuiding:
                    t.PulseGuide(dirs[k % 4], 100 + 50 * (k % 5))
                    res.guide_pulses += 1
                    k += 1
            except Exception as e:
                res.guide_errors.append(f"{type(e).__name__}: {e}")

    def lx200_client() -> None:
        s = socket.create_connection(("127.0.0.1", lx.port), timeout=10)
        buf = b""
        while not stop.is_set():
            try:
                for cmd in (b":GR#", b":GD#"):
                    s.sendall(cmd)
                    buf = b""
                    while not buf.endswith(b"#"):
                        chunk = s.recv(64)
                        if not chunk:
                            raise ConnectionError("closed")
                        buf += chunk
                    res.lx200_requests += 1
            except Exception as e:
                res.lx200_errors.append(f"{type(e).__name__}: {e}")
                break
            time.sleep(1.0)
        s.close()

    pstop, pout = ctx.Event(), ctx.Queue()
    procs = [ctx.Process(target=_poll_process, args=(server.port, poll_hz, k, pstop, pout), daemon=True)
             for k in range(clients)]
    for p in procs:
        p.start()
    for _ in procs:                            # every client polling before the clock starts
        pout.get(timeout=120)
    threads = [threading.Thread(target=guider, daemon=True), threading.Thread(target=lx200_client, daemon=True)]
    tracemalloc.start()
    wall0 = time.monotonic()
    for th in threads:
        th.start()
    target_s = sim_hours * 3600
    next_sample = 0.0
    try:
        while True:
            bcmd.put("time")
            sim_s = bout.get(timeout=60)
            if sim_s >= next_sample:
                gc.collect()
                res.rss_mb.append((sim_s / 3600, _rss_mb()))
                res.py_heap_mb.append((sim_s / 3600, tracemalloc.get_traced_memory()[0] / 2**20))
                next_sample += target_s / 12
                if progress:
                    progress(sim_s, target_s, res)
            if sim_s >= target_s:
                break
            time.sleep(0.2)
    finally:
        stop.set()
        pstop.set()
        for _ in procs:
            try:
                n, errs, n_err, active_s = pout.get(timeout=30)
            except Exception as e:
                res.alpaca_errors.append(f"a client process did not report: {e}")
                continue
            res.alpaca_requests += n
            res.client_hz.append(n / active_s)
            res.alpaca_errors += errs + [f"... {n_err - len(errs)} more"] * (n_err > len(errs))
        for p in procs:
            p.join(timeout=10)
        for th in threads:
            th.join(timeout=10)
        res.wall_s = time.monotonic() - wall0
        gc.collect()
        res.rss_mb.append((res.sim_s / 3600, _rss_mb()))
        res.py_heap_mb.append((res.sim_s / 3600, tracemalloc.get_traced_memory()[0] / 2**20))
        tracemalloc.stop()
        bridge.stop()                          # the bridge goes first: the board keeps tracking
        import shutil
        shutil.rmtree(files, ignore_errors=True)
        bcmd.put("check")
        res.sim_s, res.obj_counter_error, res.xd_end, res.board_mode, res.board_rss_mb = bout.get(timeout=120)
        board.join(timeout=30)
        res.rss_mb[-1] = (res.sim_s / 3600, res.rss_mb[-1][1])
        res.py_heap_mb[-1] = (res.sim_s / 3600, res.py_heap_mb[-1][1])
    return res
