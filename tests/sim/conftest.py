import datetime as dt

import pytest

from sim.board import Board

NIGHT = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)


@pytest.fixture
def sim_board():
    """A calibrated simulated board with the time set, both axes idle."""
    b = Board(seed=3)
    b.calibrate()
    assert b.set_time(NIGHT) == 0
    return b
