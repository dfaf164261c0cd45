"""The bridge's mount model on a simulated board in virtual time, in-process (no pty, no threads).

Board -> World (one time line) -> InProcessPort -> FaultyLine (off unless asked) -> BoardClient ->
MountModel, all on one VirtualHostClock: a test runs ``poll_once`` and sleeps on the clock, and
every run is identical whatever else the machine is doing.
"""

import datetime as dt
from dataclasses import dataclass

from host.mount.model import MountModel
from host.link.client import BoardClient
from sim.board import Board
from sim.faulty_line import FaultMix, FaultyLine
from sim.inproc import InProcessPort, VirtualHostClock
from sim.world import World

UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.timezone.utc)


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

    def power_cycle(self) -> Board:
        """The board's power cut and restored: a fresh firmware instance on the same flash, time line and line."""
        nb = self.board.power_cycled()
        self.world.replace_board(nb)
        self.port.attach(nb)
        self.board = nb
        return nb


def vstack(tmp_path, board=None, seed=11, mix=None, timeout_s=0.25, **mount_kw) -> VStack:
    b = board or Board(link=True, seed=seed)
    b.calibrate()
    w = World(b)
    clock = VirtualHostClock(w, UTC0)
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
