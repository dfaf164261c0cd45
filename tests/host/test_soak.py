"""A short soak: 20 Alpaca clients at 10 Hz, PHD2-style guiding and an LX200 client
on the virtual board (its own process) at 8x real time for 4 simulated minutes: no error, the object
counter exact, memory steady.  bench/soak.py runs the 12-hour version and prints figures."""

import pytest

from sim import soak


@pytest.mark.serial
@pytest.mark.soak
def test_short_soak(tmp_path):
    r = soak.run(sim_hours=4 / 60, speed=8, clients=20, poll_hz=10, tmp_state=str(tmp_path / "b.json"))
    print(
        f"\nsoak: {r.sim_s:.0f} s simulated in {r.wall_s:.0f} s; {r.alpaca_requests} Alpaca reads, "
        f"{r.lx200_requests} LX200 reads, {r.guide_pulses} guide pulses; object counter error "
        f"{r.obj_counter_error} pulses; RSS {r.rss_mb[0][1]:.0f} -> {r.rss_mb[-1][1]:.0f} MB; "
        f"clients {min(r.client_hz):.1f}..{max(r.client_hz):.1f} Hz; "
        f"Python heap {r.py_heap_mb[1][1]:.1f} -> {r.py_heap_mb[-1][1]:.1f} MB"
    )
    assert r.sim_s >= 240
    assert not r.alpaca_errors, r.alpaca_errors[:5]
    assert not r.lx200_errors, r.lx200_errors[:5]
    assert not r.guide_errors, r.guide_errors[:5]
    assert len(r.client_hz) == 20 and min(r.client_hz) >= 9.0     # every client kept its 10 Hz
    assert r.guide_pulses >= 40 and r.lx200_requests >= 40        # ~12 a simulated minute each
    assert r.obj_counter_error == 0                   # exact: not one pulse gained or lost
    assert abs(r.xd_end) <= 2 and "RA tracking" in r.board_mode
    # memory steady: the traced Python heap does not grow from the first sample to the last
    assert r.py_heap_mb[-1][1] - r.py_heap_mb[1][1] < 5.0
