"""The bridge's poller and the board's restarts, stops and configuration (issue 23), in virtual time.

The mount model runs on the in-process board through the fault relay (tests/host/vstack.py): the
poller is driven by the test, so what it does at each virtual instant is the same every run.
"""

import pytest

import regmap as R
from axis import codes as C
from host.ascom_bridge import errors as E
from host.ascom_bridge.alpaca import Params
from host.ascom_bridge.telescope import TelescopeDevice
from sim.faulty_line import FaultMix
from vstack import vstack


def alpaca(dev, method, member, client="7", **params):
    p = Params([("ClientID", client)] + [(k, str(v)) for k, v in params.items()])
    return dev.handle(method, member, p)


def test_the_poller_survives_a_bug_and_a_dead_line_and_resumes_within_one_period(tmp_path):
    st = vstack(tmp_path)
    m = st.mount
    st.poll(1.0)
    assert m.health.state == "ok" and m.health.polls >= 9
    # a bug in a status consumer: counted, reported, survived
    calls = []

    def broken(*a):
        calls.append(a)
        raise ZeroDivisionError("a bug in a status consumer")
    real = m.pec.on_status
    m.pec.on_status = broken
    m.poll_once()
    m.pec.on_status = real
    assert calls and m.health.poll_errors == 1 and "ZeroDivisionError" in m.health.last_error
    st.poll(0.3)
    assert m.health.state == "ok"
    # the line goes dead (every reply lost)
    st.line.mix = FaultMix(**{**vars(FaultMix.none()), "rep_drop": 1.0})
    st.poll(4.0)
    h = m.link_health()
    assert h["state"] == "down" and h["consecutive_errors"] >= 2 and "silent" in h["last_error"]
    # a client is told at once, not handed the last position as new, nor kept waiting
    t0 = st.clock.monotonic()
    with pytest.raises(E.DriverError, match="board unreachable since"):
        m.fresh()
    assert st.clock.monotonic() - t0 < 0.01
    dev = TelescopeDevice(m)
    with pytest.raises(E.DriverError, match="unreachable"):
        alpaca(dev, "GET", "rightascension")
    assert alpaca(dev, "PUT", "action", Action="skyaxis:link", Parameters="")["state"] == "down"
    # answers return: the next poll is good
    st.line.mix = FaultMix.none()
    m.poll_once()
    assert m.health.state == "ok" and m.health.consecutive_errors == 0
    assert 0 <= alpaca(dev, "GET", "rightascension") < 24
    assert m.health.longest_gap_s >= 4.0


def test_a_warm_restart_is_seen_the_state_restored_and_the_interrupted_goto_reported_not_replayed(tmp_path):
    st = vstack(tmp_path)
    m = st.mount
    dev = TelescopeDevice(m)
    m.set_tracking(True)
    st.poll(2.0)
    m.set_park()
    park = (st.board.ra.park_x, st.board.dec.park_x)
    alpaca(dev, "PUT", "slewtocoordinatesasync", RightAscension=(alpaca(dev, "GET", "siderealtime") + 2) % 24,
           Declination=40)
    st.poll(2.0)
    assert alpaca(dev, "GET", "slewing") is True
    boot0 = m.status.boot_id
    nb = st.power_cycle()
    # the board comes back on its own with time and calibration set (a warm restart)
    nb.calibrate()
    nb.set_time(m.clock.utc())
    st.poll(3.0)
    assert m.status.boot_id != boot0 and m.board_restarts == 1 and m.recovering is None
    # park, clock and limits re-established on the new board
    assert (nb.ra.park_x, nb.dec.park_x) == park
    assert abs(m.time_offset_ms) <= 0.5
    # the goto is not replayed
    assert nb.ra.mode != C.MODE_SLEWING and nb.dec.mode != C.MODE_SLEWING
    # the client that asked for it is told once; another client just sees no slew
    assert alpaca(dev, "GET", "slewing", client="8") is False
    with pytest.raises(E.DriverError, match="interrupted: the board restarted"):
        alpaca(dev, "GET", "slewing", client="7")
    assert alpaca(dev, "GET", "slewing", client="7") is False
    assert m.link_health()["restarts"] == 1


def test_a_watchdog_stop_ends_slewing_and_is_reported_not_reissued(tmp_path):
    st = vstack(tmp_path)
    m = st.mount
    dev = TelescopeDevice(m)
    st.link.watchdog_ms(1000)
    m.set_tracking(True)
    st.poll(2.0)
    alpaca(dev, "PUT", "slewtocoordinatesasync", RightAscension=(alpaca(dev, "GET", "siderealtime") + 3) % 24,
           Declination=30)
    st.poll(1.0)
    st.clock.sleep(2.5)                     # the host falls silent (the poller stalled)
    assert st.board.ra.reason == C.REASON_COMM_TIMEOUT
    st.poll(2.0)
    assert m.goto_pending is None and m.health.watchdog_stops == 1
    with pytest.raises(E.DriverError, match="watchdog"):
        alpaca(dev, "GET", "slewing")
    assert alpaca(dev, "GET", "slewing") is False
    assert st.board.ra.mode == C.MODE_TRACKING          # stopped where it was, tracking; not slewing again


def test_staged_configuration_is_not_taken_for_the_active_one(tmp_path):
    st = vstack(tmp_path)
    link = st.link
    ra, dec = link.read_config()
    link.write_holding(R.HR_UNLOCK, [R.UNLOCK_1])
    link.write_holding(R.HR_UNLOCK, [R.UNLOCK_2])
    i = [f[0] for f in __import__("profiles").FIELDS].index("slew_mdeg_s")
    link.write_holding(R.HR_CONFIG_RA + 2 * i, [0, 5000])      # staged, never committed
    assert link.read_config(staged=True)[0]["slew_mdeg_s"] == 5000
    assert link.read_config()[0]["slew_mdeg_s"] == ra["slew_mdeg_s"]
    st.mount.disconnect()
    st.mount.connect(poller=False)                              # connecting is not stopped by it
    assert st.mount.max_rate_deg_s() == ra["slew_mdeg_s"] / 1000
    dev = TelescopeDevice(st.mount)
    from alpaca.telescope import TelescopeAxes  # noqa: F401  (the enum the rates answer for)
    assert alpaca(dev, "GET", "axisrates", Axis=0)[0]["Maximum"] == ra["slew_mdeg_s"] / 1000
