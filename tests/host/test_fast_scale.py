"""FAST-scale actuator plant (seed 001): actuator boards running the firmware's
speed-level planner behind its RTU slave on simulated 115200-baud buses, driven by the host's
per-period function-23 transactions.  Through the link the planner must do exactly what it does
when run directly; the wire's pace must be the real one; a late bus must count, not send stale
references.  (The figures at 10..2300 boards: bench/fast_scale.py.)"""

import pytest
from planner.levels import LevelPlanner

from host.observatory.actuators import drive, spread_nodes
from sim.actuator_bus import ActuatorBoard, build


def _direct(node, periods, levels=(16000,), limit=7000, overshoot=False):
    pl = LevelPlanner(levels, limit, 1000, overshoot)
    pl.reset(node.q(1.0))
    for i in range(1, periods + 1):
        pl.step(node.q(float(i)), node.q(i + 1.0), node.q(i + 1.5))
    return pl


@pytest.mark.serial
def test_through_the_link_the_planner_does_exactly_what_it_does_directly():
    plant = build(8, 2).start()
    try:
        periods = 240
        r = drive([(b.pty_path, sorted(b.boards)) for b in plant.buses], periods, paced=False)
        assert r["errors"] == 0 and r["late"] == 0 and len(r["nodes"]) == 8
        moved = 0
        for n in r["nodes"]:
            pl = _direct(n, periods)
            assert (n.break_n, n.k0, n.k1, n.kn, n.p_q) == (pl.break_n, pl.k0, pl.k1, pl.kn, pl.p_q), n
            assert n.k0 + n.k1 + n.kn == periods and n.missed_board == 0 and n.seq == periods
            moved += n.break_n > 0
        assert moved >= 6                         # the nodes really move (all but near the vertex)
        # the motor did what the planner planned, to the run time's whole milliseconds: a stop
        # inside a period runs floor(error / level) ms, short of the target by under one
        # millisecond of motion (16 q = 1.6 um at 1.6 mm/s) each time
        for bus in plant.buses:
            for b in bus.boards.values():
                planned = b.bank.pl.p_q - b.bank.p_set
                assert abs(planned - b.motor.p_q) < 16 * max(1, b.bank.pl.break_n), (planned, b.motor.p_q)
        # the wire's pace: a 21-byte request and a 37-byte answer at 115200 baud, 3.5 characters
        # of silence after each: >= 7.0 ms a transaction, so 4 boards a bus need >= 28 ms a period
        for run in r["runs"]:
            assert min(run.cycles_s) >= 4 * 0.0070
    finally:
        plant.stop()


def test_the_motor_follows_the_plan_and_a_skipped_period_is_counted():
    b = ActuatorBoard(3, (16000,), 7000)
    bank = b.bank

    def txn(words, addr=0):
        from modbus.crc import crc16
        body = bytes([3, 16, 0, addr, 0, len(words), 2 * len(words)]) + b"".join(w.to_bytes(2, "big") for w in words)
        c = crc16(body, len(body))
        out, _ = b.frame(body + bytes([c & 0xFF, c >> 8]), b.clock.t_us + 10_000)
        return out
    assert txn([0, 0], addr=8)                              # start at 0
    assert txn([0, 20000, 0, 30000, 1])                     # 2 mm away: it runs the whole period
    assert bank.pl.level == 16000 and bank.pl.run_ms == 1000 and b.motor.p_q == 16000 == bank.pl.p_q
    assert txn([0, 20000, 0, 20000, 3])                     # period 2 never came: counted
    assert bank.missed == 1 and bank.periods == 2 and b.motor.p_q == bank.pl.p_q == 20000
    assert txn([0, 20000, 0, 20000, 3])                     # the same period again (a retry): once
    assert bank.periods == 2


def test_node_spread_and_plant_shape():
    a = spread_nodes(5)
    assert a[0] == 0.0 and a[1] == -15.0 and a[-1] == 15.0 and len(a) == 5
    p = build(250, 2)
    try:
        assert [len(b.boards) for b in p.buses] == [125, 125]
    finally:
        p.stop()
    with pytest.raises(ValueError, match="1..247 boards a bus"):
        build(500, 2)
