"""The bridge's poller and the board's restarts, stops and configuration, in virtual time.

The mount model runs on the in-process board through the fault relay (tests/host/vstack.py): the
poller is driven by the test, so what it does at each virtual instant is the same every run.
"""

import pytest
import regmap as R
from axis import codes as C
from vstack import vstack

from host.ascom_bridge.alpaca import Params
from host.ascom_bridge.telescope import TelescopeDevice
from host.mount import errors as E
from sim.faulty_line import FaultMix


def alpaca(dev, method, member, client="7", **params):
    p = Params([("ClientID", client)] + [(k, str(v)) for k, v in params.items()])
    return dev.handle(method, member, p)


def test_the_poller_survives_a_bug_and_a_dead_line_and_resumes_within_one_period(tmp_path):
    st = vstack(tmp_path)
    m = st.mount
    st.poll(1.0)
    assert m.poller.health.state == "ok" and m.poller.health.polls >= 9
    # a bug in a status consumer: counted, reported, survived
    calls = []

    def broken(*a):
        calls.append(a)
        raise ZeroDivisionError("a bug in a status consumer")
    real = m.pec.on_status
    m.pec.on_status = broken
    m.poll_once()
    m.pec.on_status = real
    assert calls and m.poller.health.poll_errors == 1 and "ZeroDivisionError" in m.poller.health.last_error
    st.poll(0.3)
    assert m.poller.health.state == "ok"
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
    assert m.poller.health.state == "ok" and m.poller.health.consecutive_errors == 0
    assert 0 <= alpaca(dev, "GET", "rightascension") < 24
    assert m.poller.health.longest_gap_s >= 4.0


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
    assert m.status.boot_id != boot0 and m.recovery.restarts == 1 and m.recovery.step is None
    # park, clock and limits re-established on the new board
    assert (nb.ra.park_x, nb.dec.park_x) == park
    assert abs(m.board_clock.offset_ms) <= 0.5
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
    assert m.motion.live_intent() is None and m.poller.health.watchdog_stops == 1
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


def test_the_poller_lives_through_a_night_of_line_faults_with_clients_guiding_and_slewing(tmp_path):
    """Five virtual minutes of polling at 10 Hz through the default fault mix (~20 % of frames),
    with a client guiding every 2 s and slewing twice: the poller never stops, every reply it takes
    is the board's own, and the longest gap between good reads stays within one retry cycle."""
    import random
    st = vstack(tmp_path, mix=FaultMix(), seed=5)
    m = st.mount
    dev = TelescopeDevice(m)
    rng = random.Random(5)
    for _ in range(5):                     # a client does what it was told failed again
        try:
            m.set_tracking(True)
            break
        except E.MountError:
            continue
    refused = 0
    t_end = st.clock.monotonic() + 300
    n = 0
    while st.clock.monotonic() < t_end:
        m.poll_once()
        n += 1
        if n % 20 == 0:
            try:
                alpaca(dev, "PUT", "pulseguide", Direction=rng.randint(0, 3), Duration=rng.randint(50, 800))
            except E.MountError:
                refused += 1               # slewing, or the link failed this once: the client was told
        if n in (300, 1800):
            try:
                alpaca(dev, "PUT", "slewtocoordinatesasync",
                       RightAscension=(alpaca(dev, "GET", "siderealtime") + rng.uniform(-3, 3)) % 24,
                       Declination=rng.uniform(0, 60))
            except E.MountError:
                refused += 1
        st.clock.sleep(0.1)
    h = m.link_health()
    print(f"\npolls {h['polls']} ok, {h['poll_errors']} failed, longest gap {h['longest_gap_s']:.2f} s, "
          f"retries {h['retries']}, frames discarded {h['frames_discarded']}, stale statuses {h['stale_statuses']}, "
          f"board duplicates {h['board_duplicates']}; line {dict(st.line.counts)}; client refusals {refused}")
    assert h["polls"] > 0.9 * n and h["state"] == "ok"
    assert h["longest_gap_s"] < 2.5 and sum(st.line.counts.values()) > 300     # the faults did happen
    # what the poller took is the board's own: its last status names the board's last command
    assert m.status.last_cmd_id == st.board.link.bank.last_cmd_id
