"""Driving a reflector's actuator boards (seed 001's nodes) over many buses from one host.

Each control period every board gets one Modbus function-23 transaction: the host writes its
node's reference one period and 1.5 periods on (and the period's number), the board's planner
decides the period's motion at once, and the same transaction reads back the new state
(firmware/actuator/bank.py).  Buses run concurrently (one asyncio pymodbus client each); on a
bus the boards go in turn.  A bus that has not finished a period's boards when the next period
is due marks the late boards' period as missed (they are not sent stale references).

Node trajectories: eq (7) with eq (10) (host/tools/fast_nodes.py), node j at polar angle
w0_j from the vertex at t = 0, in the planner's 0.1 um quantum.
"""

from __future__ import annotations

import asyncio
import os
from dataclasses import dataclass, field

from actuator import bank as A
from pymodbus.client import AsyncModbusSerialClient
from pymodbus.framer import FramerType

from host.tools.fast_nodes import Q_PER_MM, radius_mm

STATE_AT = A.STATE_AS_HOLDING   # the state as holding registers (function 23 reads holding registers)
STATE_N = A.STATE_COUNT


@dataclass
class NodeState:
    unit: int
    w0_deg: float
    r0_mm: float
    seq: int = 0
    p_q: int = 0
    break_n: int = 0
    k0: int = 0
    k1: int = 0
    kn: int = 0
    missed_board: int = 0          # periods the board saw skipped
    late: int = 0                  # periods the host could not send in time
    errors: int = 0

    def q(self, t_s: float) -> int:
        return int(round((radius_mm(t_s, self.w0_deg) - self.r0_mm) * Q_PER_MM))


@dataclass
class BusRun:
    pty: str
    nodes: list
    cycles_s: list = field(default_factory=list)     # time each period's transactions took
    transactions: int = 0
    timeout_s: float = 0.5


def _words(v: int) -> list[int]:
    v &= 0xFFFFFFFF
    return [v >> 16, v & 0xFFFF]


def _u32(w, i):
    return (w[i] << 16) | w[i + 1]


async def _reset(client, node: NodeState, T_s: float) -> None:
    p = node.q(T_s)
    await client.write_registers(address=8, values=_words(p), device_id=node.unit)


async def _open(run: BusRun, T_s: float, timeout_s: float):
    """Connect to a bus and start every node on it at its reference one period on."""
    client = AsyncModbusSerialClient(run.pty, framer=FramerType.RTU, baudrate=115200, timeout=timeout_s,
                                     retries=1, reconnect_delay=0)
    if not await client.connect():
        raise ConnectionError(f"cannot open {run.pty}")
    for n in run.nodes:
        # bounded whatever the client library does with a board that never answers
        await asyncio.wait_for(_reset(client, n, T_s), 4 * timeout_s)
    return client


async def _bus(run: BusRun, client, T_s: float, periods: int, t0: float, paced: bool) -> None:
    clock = asyncio.get_running_loop()      # the loop's clock (asyncio.sleep runs on it)
    try:
        for i in range(1, periods + 1):
            due = t0 + (i - 1) * T_s
            if paced:
                delay = due - clock.time()
                if delay > 0:
                    await asyncio.sleep(delay)
            c0 = clock.time()
            for n in run.nodes:
                if paced and clock.time() > due + T_s:
                    n.late += 1                       # the next period is due: this one is lost
                    continue
                t = i * T_s
                values = _words(n.q(t + T_s)) + _words(n.q(t + 1.5 * T_s)) + [i & 0xFFFF]
                try:
                    rr = await asyncio.wait_for(
                        client.readwrite_registers(read_address=STATE_AT, read_count=STATE_N,
                                                   write_address=A.HR_R_NEXT, values=values, device_id=n.unit),
                        4 * run.timeout_s)
                except Exception:                     # a lost answer: counted, the bus goes on
                    n.errors += 1
                    continue
                run.transactions += 1
                if rr.isError():
                    n.errors += 1
                    continue
                w = rr.registers
                n.seq = w[0]
                p = _u32(w, 1)
                n.p_q = p - (1 << 32) if p & 0x80000000 else p
                n.break_n, n.k0, n.k1, n.kn = _u32(w, 6), _u32(w, 8), _u32(w, 10), _u32(w, 12)
                n.missed_board = w[14]
            run.cycles_s.append(clock.time() - c0)
    finally:
        client.close()


def _cpu_s() -> float:
    """This process's CPU seconds (user + system): what the host spent, not a clock."""
    t = os.times()
    return t.user + t.system


def spread_nodes(n: int, w_span_deg: float = 30.0) -> list[float]:
    """Polar angles of n nodes across the illuminated aperture: node 0 at the vertex (the
    paper's node), the others spread up to w_span_deg on either side."""
    return [0.0] + [-w_span_deg / 2 + w_span_deg * k / max(1, n - 2) for k in range(n - 1)]


def drive(buses: list[tuple[str, list[int]]], periods: int, T_s: float = 1.0, paced: bool = True,
          timeout_s: float = 0.5) -> dict:
    """Drive every board on every bus for `periods` control periods; figures for the report."""
    angles = spread_nodes(sum(len(u) for _, u in buses))
    runs, k = [], 0
    for pty, units in buses:
        nodes = []
        for u in units:
            nodes.append(NodeState(u, angles[k], radius_mm(0.0, angles[k])))
            k += 1
        runs.append(BusRun(pty, nodes, timeout_s=timeout_s))

    took = {}

    async def main():
        clients = await asyncio.gather(*[_open(r, T_s, timeout_s) for r in runs])
        loop = asyncio.get_running_loop()
        t0 = loop.time() + 0.1                       # every bus starts period 1 together
        cpu0 = _cpu_s()
        await asyncio.gather(*[_bus(r, c, T_s, periods, t0, paced) for r, c in zip(runs, clients)])
        took["cpu"], took["wall"] = _cpu_s() - cpu0, loop.time() - t0
    asyncio.run(main())
    cpu, wall = took["cpu"], took["wall"]
    nodes = [n for r in runs for n in r.nodes]
    return {"boards": len(nodes), "buses": len(runs), "periods": periods, "T_s": T_s, "wall_s": wall,
            "host_cpu_s": cpu, "runs": runs, "nodes": nodes,
            "late": sum(n.late for n in nodes), "errors": sum(n.errors for n in nodes),
            "worst_cycle_s": max((c for r in runs for c in r.cycles_s), default=0.0)}
