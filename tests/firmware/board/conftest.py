"""Fixtures for the board-HAL tests: an emulated RP2040 (pio_emu) behind fake
``machine``/``rp2`` modules, and the firmware's board files imported fresh on it."""

import os
import sys
import time
import types

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import fake_machine  # noqa: E402  (after the sys.path set-up above)
import fake_rp2  # noqa: E402  (after the sys.path set-up above)
import pio_emu  # noqa: E402  (after the sys.path set-up above)

BOARD_MODULES = ("hal_rp2", "hal_rp2_axis", "hal_rp2_pio", "main")


@pytest.fixture
def emu(monkeypatch):
    e = pio_emu.Emulator()
    fake_machine.reset()
    monkeypatch.setitem(sys.modules, "machine", fake_machine)
    monkeypatch.setitem(sys.modules, "rp2", fake_rp2)
    mp = types.ModuleType("micropython")
    mp.const = lambda x: x
    mp.alloc_emergency_exception_buf = lambda n: None
    mp.kbd_intr_calls = []
    mp.kbd_intr = mp.kbd_intr_calls.append
    monkeypatch.setitem(sys.modules, "micropython", mp)
    # MicroPython's time functions, on the emulator's clock.  With e.cpu_us_per_call > 0
    # every ticks_us() call also lets that much time pass (the CPU's own run time), so a
    # main loop that only polls the clock still advances (the boot-path test).
    e.cpu_us_per_call = 0

    def ticks_us():
        if e.cpu_us_per_call:
            e.run_us(e.cpu_us_per_call)
        return int(e.t * 1_000_000 // (e.sys_hz * 256))

    monkeypatch.setattr(time, "ticks_us", ticks_us, raising=False)
    monkeypatch.setattr(time, "ticks_ms", lambda: int(e.t * 1000 // (e.sys_hz * 256)), raising=False)
    monkeypatch.setattr(time, "ticks_diff", lambda a, b: a - b, raising=False)
    monkeypatch.setattr(time, "ticks_add", lambda a, b: a + b, raising=False)
    for m in BOARD_MODULES:
        monkeypatch.delitem(sys.modules, m, raising=False)
    yield e
    for m in BOARD_MODULES:
        sys.modules.pop(m, None)
