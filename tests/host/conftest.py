import datetime as dt

import pytest

from sim.board import Board
from sim.serve import VirtualBoardServer


@pytest.fixture
def virtual_board():
    """A calibrated virtual board serving Modbus RTU on a pty and TCP, in real time."""
    b = Board(link=True, seed=5)
    b.calibrate()
    b.set_time(dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC))
    srv = VirtualBoardServer(b, pty=True, tcp_port=0, speed=1.0).start()
    yield b, srv
    srv.stop()
