"""The emulated-RP2040 lane (make test-rp2): one board for the whole module, flashed with the
project's own flash path, then driven through its real interfaces only."""

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from emu import Rp2040, flash


@pytest.fixture(scope="module")
def rp2(tmp_path_factory):
    """A fresh emulated Pico (MicroPython v1.27 only), the firmware flashed onto it by
    host.tools.flash over the emulated USB REPL."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        pytest.fail("tests/rp2 share one emulated board per module, in order: run them in one process "
                    "(make test-rp2, or pytest tests/rp2 -p no:xdist)")
    work = str(tmp_path_factory.mktemp("rp2040"))
    board = Rp2040(work)
    try:
        board.wait_until(lambda: board.ctl("time")["cdcConnected"], 5, what="the USB REPL enumerating")
        board.run_for(0.3)
        board.work = work
        board.flash_result = flash(board, os.path.join(work, "build"))
        board.ports = []
        yield board
    finally:
        board.close()

