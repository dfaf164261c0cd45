"""The actuator board's register bank (both lanes): a period per write of its number, the state
read back in the same transaction's registers, refusals of unmapped registers, and no
allocation per transaction (MicroPython lane: the heap is locked)."""

import gc

from actuator.bank import HOLD_COUNT, STATE_AS_HOLDING, STATE_COUNT, ActuatorBank
from fw_fakes import words
from planner.levels import LevelPlanner


class Motor:
    def __init__(self):
        self.p = 0

    def drive(self, level, direction, run_ms):
        self.p += direction * level * run_ms // 1000


def _state(bank):
    tx = bytearray(2 * STATE_COUNT)
    assert bank.read_regs(False, STATE_AS_HOLDING, STATE_COUNT, tx, 0) == 0
    return [(tx[2 * i] << 8) | tx[2 * i + 1] for i in range(STATE_COUNT)]


def test_a_period_per_number_and_the_state_read_back():
    m = Motor()
    bank = ActuatorBank(LevelPlanner((16000,), 7000, 1000), m)
    assert bank.write_regs(8, 2, words(0, 100), 0) == 0          # start at 100 q
    assert bank.pl.p_q == 100
    assert bank.write_regs(0, 5, words(0, 30100, 0, 40100, 1), 0) == 0
    s = _state(bank)
    assert s[0] == 1 and (s[1] << 16 | s[2]) == 16100 and s[3] == 16000 and s[4] == 1 and s[5] == 1000
    assert m.p == 16000
    neg = -5000 & 0xFFFFFFFF                                        # a negative reference
    assert bank.write_regs(0, 5, words(neg >> 16, neg & 0xFFFF, neg >> 16, neg & 0xFFFF, 2), 0) == 0
    s = _state(bank)                                                # 21100 q back: a whole period
    assert s[4] == 0xFFFF and (s[1] << 16 | s[2]) == 100 and m.p == 0   # dir -1
    assert bank.write_regs(0, 5, words(neg >> 16, neg & 0xFFFF, neg >> 16, neg & 0xFFFF, 3), 0) == 0
    s = _state(bank)                                                # below zero, stopped inside
    assert s[1] == 0xFFFF and (s[1] << 16 | s[2]) - (1 << 32) == -5000
    assert m.p == -5088              # 318 whole ms at 16 q/ms: short by under 1 ms of motion
    assert (s[6] << 16 | s[7]) == bank.pl.break_n == 1 and s[14] == 0 and s[15] == 3
    tx = bytearray(8)
    assert bank.read_regs(False, HOLD_COUNT - 1, 2, tx, 0) == 2      # beyond the holding map
    assert bank.read_regs(True, STATE_COUNT - 1, 2, tx, 0) == 2
    assert bank.write_regs(HOLD_COUNT - 1, 2, words(0, 0), 0) == 2


def test_a_transaction_allocates_nothing():
    bank = ActuatorBank(LevelPlanner((2500, 7000), 7000, 1000, True), Motor())
    bank.write_regs(8, 2, words(0, 0), 0)
    req = [words(0, (i * 900) & 0xFFFF, 0, (i * 900 + 450) & 0xFFFF, i + 1) for i in range(40)]
    tx = bytearray(2 * STATE_COUNT)
    locked = hasattr(gc, "mem_alloc")
    if locked:
        import micropython
        gc.collect()
        micropython.heap_lock()
    try:
        for i in range(40):
            bank.write_regs(0, 5, req[i], 0)
            bank.read_regs(False, STATE_AS_HOLDING, STATE_COUNT, tx, 0)
    finally:
        if locked:
            micropython.heap_unlock()
    assert bank.periods == 40 and bank.missed == 0
