"""The bridge's mount model on a simulated board in virtual time, in-process (no pty, no threads).

Board -> World (one time line) -> InProcessPort -> FaultyLine (off unless asked) -> BoardClient ->
MountModel, all on one VirtualHostClock: a test runs ``poll_once`` and sleeps on the clock, and
every run is identical whatever else the machine is doing.
"""

import datetime as dt
from dataclasses import dataclass

from host.link.client import BoardClient
from host.mount.model import MountModel
from sim.board import Board
from sim.faulty_line import FaultMix, FaultyLine
from sim.inproc import InProcessPort, VirtualHostClock
from sim.world import World

UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)


@dataclass
class VStack:
    board: Board
    world: World
    clock: VirtualHostClock
    port: InProcessPort
    line: FaultyLine
    link: BoardClient
    mount: MountModel

    def poll(self, seconds: float, period_s: float = 0.1) -> None:
        """Run the bridge's poller for this many virtual seconds."""
        t_end = self.clock.monotonic() + seconds
        while self.clock.monotonic() < t_end:
            self.mount.poll_once()
            self.clock.sleep(period_s)

    def until(self, cond, timeout_s: float, period_s: float = 0.1) -> bool:
        """Run the poller until ``cond()`` holds (True) or ``timeout_s`` virtual seconds pass (False)."""
        t_end = self.clock.monotonic() + timeout_s
        while not cond():
            if self.clock.monotonic() >= t_end:
                return False
            self.mount.poll_once()
            self.clock.sleep(period_s)
        return True

    def sim_s(self) -> float:
        """The board's own time, s."""
        return self.board.clock.t_us / 1e6

    def polled_clock(self, period_s: float = 0.1) -> "PolledClock":
        """The clock for the actors beside the bridge (a guider, a client script): while one sleeps,
        the bridge's poller runs every ``period_s``, as its thread would."""
        return PolledClock(self, period_s)

    def cameras(self, sky, st4: bool = True) -> list:
        """The observatory's cameras (0 guide, 1 finder: sim/camera.py), as host.camera domains, on
        this board and clock."""
        import threading
        from types import SimpleNamespace

        from sim.camera import sim_cameras
        server = SimpleNamespace(board=self.board, lock=threading.RLock())
        return sim_cameras(server, sky, self.clock.now, st4=st4)

    def power_cycle(self, off_s: float = 0.0) -> Board:
        """The board's power cut and restored: a fresh firmware instance on the same flash, time line and
        line. off_s: how long it is off first (its link dead: every frame to or from it lost, as a
        board that takes longer to boot than any frame can sit on a line)."""
        if off_s > 0:
            self.port.powered = False
            self.world.advance_to(self.world.t_us + int(off_s * 1e6))
            self.port.powered = True
        nb = self.board.power_cycled()
        self.world.replace_board(nb)
        self.port.attach(nb)
        self.board = nb
        return nb


class PolledClock:
    """A VStack's virtual clock whose sleep() runs the bridge's poller on its period meanwhile."""

    speed = 1.0
    runs_threads = False

    def __init__(self, vs: "VStack", period_s: float):
        self.vs = vs
        self.period_s = period_s
        self._next = vs.clock.monotonic() + period_s

    def monotonic(self) -> float:
        return self.vs.clock.monotonic()

    def utc(self) -> dt.datetime:
        return self.vs.clock.utc()

    now = utc

    def sleep(self, seconds: float) -> None:
        c = self.vs.clock
        t_end = c.monotonic() + max(seconds, 0.0)
        while True:
            t = c.monotonic()
            if t >= self._next:
                self.vs.mount.poll_once()
                self._next = max(self._next + self.period_s, c.monotonic())
                continue
            if t >= t_end:
                return
            c.sleep(min(self._next, t_end) - t)


def vstack(tmp_path, board=None, seed=11, mix=None, timeout_s=0.25, utc0: dt.datetime = UTC0,
           **mount_kw) -> VStack:
    b = board or Board(link=True, seed=seed)
    b.calibrate()
    w = World(b)
    clock = VirtualHostClock(w, utc0)
    port = InProcessPort(w)
    line = FaultyLine(port, w, seed=seed, mix=FaultMix.none())     # connected on a clean line ...
    link = BoardClient(line, clock, timeout_s=timeout_s, retries=2, reconnect_s=0.5)
    mount_kw.setdefault("state_path", str(tmp_path / "bridge.json"))
    mount_kw.setdefault("pointing_path", str(tmp_path / "pointing.json"))
    mount_kw.setdefault("pec_path", str(tmp_path / "pec.json"))
    m = MountModel(link, clock, **mount_kw)
    m.connect(poller=False)
    line.mix = mix or FaultMix.none()                                # ... then the faults, if asked
    return VStack(b, w, clock, port, line, link, m)
