"""Simulated actuator boards on RS-485 buses at the wire's pace, for the FAST-scale study.

Each actuator board is the firmware's own RTU slave (modbus/rtu.py) over the firmware's
actuator bank (actuator/bank.py, the speed-level planner inside) with a motor that runs at the
planned level for the planned time (``SimMotor``).  A board keeps its own virtual clock and is
stepped only when a frame reaches it (event-driven: 2300 boards cannot each be ticked every
200 us), at the instants the wire would deliver it: its bytes one character time (11 bits at
the bus's baud) apart, then 3.5 characters of silence, then the board's answer, whose bytes
take their own wire time before the host may have them.  So one transaction costs on the pty
what it costs on a real 115200-baud line, and a bus's utilisation is its real one.

A frame is handed only to the board it addresses (every other board would drop it on its unit
id; broadcasts go to all): a shortcut for the simulator's speed, not a change of behaviour.

Run as ``python -m sim.actuator_bus --buses K --boards N`` it serves K buses with N boards in
all (unit ids 1.. on each bus) and prints one JSON line: {"buses": [{"pty": ..., "units": [...]}]}.
"""

from __future__ import annotations

import heapq
import json
import os
import select
import sys
import threading
import time
import tty

from sim.clock import VirtualClock
from sim.uart import SimUart


class SimMotor:
    """The actuator's motor: position in q, moved at the driven level for the driven time."""

    def __init__(self):
        self.p_q = 0
        self.runs = 0

    def drive(self, level_q_s: int, direction: int, run_ms: int) -> None:
        if level_q_s and run_ms:
            self.p_q += direction * level_q_s * run_ms // 1000
            self.runs += 1


class ActuatorBoard:
    def __init__(self, unit_id: int, levels_q_s, limit_q: int, period_ms: int = 1000,
                 overshoot: bool = False, baud: int = 115200):
        from actuator.bank import ActuatorBank
        from modbus.rtu import RtuSlave
        from planner.levels import LevelPlanner

        import host  # noqa: F401  (firmware/ on sys.path)
        self.unit_id, self.baud = unit_id, baud
        self.clock = VirtualClock()
        self.uart = SimUart(self.clock, baud)
        self.motor = SimMotor()
        self.bank = ActuatorBank(LevelPlanner(tuple(levels_q_s), limit_q, period_ms, overshoot), self.motor)
        self.slave = RtuSlave(self.uart, self.bank, unit_id, baud, self.clock.ticks_us, VirtualClock.ticks_diff)
        self.char_us = 11_000_000 / baud
        self.t35_us = self.slave.t35_us

    def frame(self, data: bytes, t_us: int) -> tuple[list, int]:
        """A request arriving at t_us (its first byte): run the board through it; return
        [(t_us when the host has it, bytes)] and the instant the line is free again."""
        if t_us > self.clock.t_us:
            self.clock.advance(t_us - self.clock.t_us)
        out = []
        self.uart.on_tx = lambda b: out.append((self.clock.t_us, b))
        self.uart.feed(data)
        end_rx = self.clock.t_us + int(len(data) * self.char_us) + 1
        self.clock.advance(end_rx - self.clock.t_us)
        self.slave.poll()                                   # the bytes are in
        self.clock.advance(self.t35_us + 1)
        self.slave.poll()                                   # the silence ends the frame: answer
        free = self.clock.t_us
        if self.uart._outbox:
            done = self.uart._outbox[-1][0]
            self.clock.advance(max(0, int(done + 1) - self.clock.t_us))
            self.uart.flush_due()
            free = self.clock.t_us
        return out, free


class ActuatorBus:
    """One pty, many actuator boards, the wire's timing."""

    def __init__(self, boards: dict[int, ActuatorBoard], name: str = "bus"):
        self.name, self.boards = name, boards
        self.master_fd, self.slave_fd = os.openpty()
        tty.setraw(self.slave_fd)
        tty.setraw(self.master_fd)
        os.set_blocking(self.master_fd, False)
        self.pty_path = os.ttyname(self.slave_fd)
        self.buf = bytearray()
        self.frames = 0
        self.busy_us = 0
        self.line_free_us = 0

    def wall_us(self) -> int:
        return int(time.monotonic() * 1e6)

    def on_bytes(self, data: bytes, pending: list) -> None:
        """Host bytes: cut them into RTU requests by their function's length, run each."""
        self.buf += data
        while True:
            n = _request_len(self.buf)
            if n is None or len(self.buf) < n:
                return
            req, self.buf = bytes(self.buf[:n]), self.buf[n:]
            now = max(self.wall_us(), self.line_free_us)
            unit = req[0]
            targets = list(self.boards.values()) if unit == 0 else ([self.boards[unit]] if unit in self.boards else [])
            free = now + int(len(req) * 11_000_000 / 115200) + 1750
            for b in targets:
                out, f = b.frame(req, now)
                free = max(free, f)
                for t, data_out in out:
                    heapq.heappush(pending, (t, id(data_out), self.master_fd, data_out))
            self.busy_us += free - now
            self.line_free_us = free
            self.frames += 1


def _request_len(b: bytearray):
    """The length of the RTU request at the start of b, or None when not yet known."""
    if len(b) < 2:
        return None
    fc = b[1]
    if fc in (3, 4, 6):
        return 8
    if fc == 16:
        return 9 + b[6] if len(b) >= 7 else None
    if fc == 23:
        return 13 + b[10] if len(b) >= 11 else None
    return len(b)                                  # unknown: hand it on whole (answered 01)


class ActuatorPlant:
    """K buses served by one thread (select over their ptys, a heap of timed answers)."""

    def __init__(self, buses: list[ActuatorBus]):
        self.buses = buses
        self._stop = threading.Event()
        self._thread = None

    def run(self) -> None:
        pending: list = []
        by_fd = {b.master_fd: b for b in self.buses}
        while not self._stop.is_set():
            now = int(time.monotonic() * 1e6)
            while pending and pending[0][0] <= now:
                _, _, fd, data = heapq.heappop(pending)
                try:
                    os.write(fd, data)
                except OSError:
                    pass
            wait = 0.002 if not pending else max(0.0, min(0.002, (pending[0][0] - now) / 1e6))
            try:
                r, _, _ = select.select(list(by_fd), [], [], wait)
            except (OSError, ValueError):
                return
            for fd in r:
                try:
                    data = os.read(fd, 65536)
                except (BlockingIOError, OSError):
                    continue
                if data:
                    by_fd[fd].on_bytes(data, pending)

    def start(self) -> ActuatorPlant:
        self._thread = threading.Thread(target=self.run, name="actuator-plant", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5)
        from sim.serve import close_fds
        for b in self.buses:
            close_fds(b.master_fd, b.slave_fd)


def build(n_boards: int, n_buses: int, levels_q_s=(16000,), limit_q: int = 7000, period_ms: int = 1000,
          overshoot: bool = False) -> ActuatorPlant:
    """n_boards spread evenly over n_buses (unit ids 1.. on each, at most 247 a bus)."""
    if not 1 <= n_buses <= n_boards or -(-n_boards // n_buses) > 247:
        raise ValueError(f"{n_boards} boards on {n_buses} buses: 1..247 boards a bus")
    buses = []
    for k in range(n_buses):
        count = n_boards // n_buses + (1 if k < n_boards % n_buses else 0)
        buses.append(ActuatorBus({u: ActuatorBoard(u, levels_q_s, limit_q, period_ms, overshoot)
                                  for u in range(1, count + 1)}, name=f"bus{k}"))
    return ActuatorPlant(buses)


def main(argv=None) -> int:
    import argparse
    ap = argparse.ArgumentParser(prog="python -m sim.actuator_bus", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--boards", type=int, required=True, help="actuator boards in all")
    ap.add_argument("--buses", type=int, required=True, help="RS-485 buses (pseudo-terminals) to spread them over")
    ap.add_argument("--levels", default="1.6", help="speed levels, mm/s, comma separated (default 1.6)")
    ap.add_argument("--limit", type=float, default=0.7, help="error limit, mm (default 0.7)")
    ap.add_argument("--overshoot", action="store_true", help="strategy 3: aim half a period ahead")
    a = ap.parse_args(argv)
    try:
        plant = build(a.boards, a.buses, tuple(int(round(float(v) * 10000)) for v in a.levels.split(",")),
                      int(round(a.limit * 10000)), 1000, a.overshoot).start()
    except ValueError as e:
        print(f"cannot build the plant: {e}", file=sys.stderr)
        return 2
    print(json.dumps({"buses": [{"pty": b.pty_path, "units": sorted(b.boards)} for b in plant.buses]}), flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    plant.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
