"""The simulator's console line names the axes the board drives: RA/Dec, or azimuth/altitude."""

from sim.__main__ import status
from sim.board import Board, altaz_axes


def test_console_labels_follow_the_mount_type():
    eq = status(Board())
    assert " RA " in f" {eq}" and "| Dec " in eq and "Az " not in eq
    b = Board(*altaz_axes())
    b.calibrate()
    line = status(b, altaz=True)
    assert "| Az " in line and "| Alt " in line and "RA " not in line
    # the azimuth axis starts at 180 deg (south) on the simulated alt-az fork
    assert "+179d" in line or "+180d" in line
