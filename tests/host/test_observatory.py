"""Observatory scale: many boards on several RS-485 buses served by one host process
(asyncio pymodbus, one client per bus), a failing board or bus isolated and reported, and the
EPICS face read and written by Channel Access clients (pyepics on EPICS base's libca, and
caproto's client)."""

import datetime as dt
import os
import socket
import time

import pytest
from hostutil import wait

from host.mount import errors as E
from host.observatory.host import ObservatoryHost
from host.observatory.plant import parse_plant
from host.wiring import WallClock
from sim.board import Board, default_dec, default_ra
from sim.bus import VirtualBus

UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)


def _free_port() -> int:
    """A port free for both TCP and UDP (Channel Access uses both)."""
    while True:
        t, u = socket.socket(), socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            t.bind(("127.0.0.1", 0))
            port = t.getsockname()[1]
            u.bind(("127.0.0.1", port))
            return port
        except OSError:
            continue
        finally:
            t.close()
            u.close()


# Channel Access on loopback, on ports of this run's own (set before pyepics starts libca)
CA_PORT, REPEATER_PORT = _free_port(), _free_port()
os.environ.update(EPICS_CA_SERVER_PORT=str(CA_PORT), EPICS_CA_REPEATER_PORT=str(REPEATER_PORT),
                  EPICS_CA_ADDR_LIST="127.0.0.1", EPICS_CA_AUTO_ADDR_LIST="NO",
                  EPICS_CAS_INTF_ADDR_LIST="127.0.0.1", EPICS_CAS_BEACON_ADDR_LIST="127.0.0.1",
                  EPICS_CAS_AUTO_BEACON_ADDR_LIST="NO", EPICS_CAS_BEACON_PORT=str(REPEATER_PORT))


def _board(unit, slew_mdeg_s=None):
    ra, dec = default_ra(), default_dec()
    if slew_mdeg_s:
        ra.profile["slew_mdeg_s"] = dec.profile["slew_mdeg_s"] = slew_mdeg_s
    b = Board(ra, dec, link=True, unit_id=unit, seed=unit)
    b.calibrate()
    b.set_time(UTC0)
    return b


def _plant(*buses):
    return parse_plant({"buses": [{"name": n, "port": bus.path,
                                   "boards": [{"unit": u, "name": f"T{u}"} for u in bus.boards]}
                                  for n, bus in buses]})


@pytest.mark.parametrize("plant, message", [
    ({}, "at least one bus"),
    ({"buses": [{"name": "a", "boards": [{"unit": 1}]}]}, "exactly one of"),
    ({"buses": [{"name": "a", "port": "/dev/x", "boards": [{"unit": 0}]}]}, "1..247"),
    ({"buses": [{"name": "a", "port": "/dev/x", "boards": [{"unit": 3}, {"unit": 3}]}]}, "unique on the bus"),
    ({"buses": [{"name": "a", "port": "/dev/x", "boards": [{"unit": 1, "name": "T"}]},
                {"name": "b", "port": "/dev/y", "boards": [{"unit": 1, "name": "T"}]}]}, "unique in the plant"),
    ({"buses": [{"name": "a b", "port": "/dev/x", "boards": [{"unit": 1}]}]}, "A-Z a-z 0-9"),
    ({"buses": [{"name": "a", "port": "/dev/x", "baud": 12345, "boards": [{"unit": 1}]}]}, "standard rate"),
    ({"buses": [{"name": "a", "tcp": "host", "boards": [{"unit": 1}]}]}, "HOST:PORT"),
    ({"buses": [{"name": "a", "port": "/dev/x", "boards": []}]}, "no boards"),
])
def test_a_bad_plant_says_what_is_wrong(plant, message):
    with pytest.raises(ValueError, match=message):
        parse_plant(plant)


@pytest.mark.serial
def test_many_boards_on_two_buses_concurrently_and_a_failure_stays_where_it_is(tmp_path):
    # the buses by stable names, as udev's by-id links: bus B's vanishes when its adapter is pulled
    a = VirtualBus({1: _board(1), 2: _board(2, slew_mdeg_s=600), 3: _board(3)}, name="A", link=tmp_path / "A").start()
    b = VirtualBus({5: _board(5), 7: _board(7)}, name="B", link=tmp_path / "B").start()
    host = ObservatoryHost(_plant(("A", a), ("B", b)), period_s=0.2, clock=WallClock()).start()
    try:
        st = {n: s for n, (_, s) in host.by_name.items()}
        assert wait(lambda: all(s.online for s in st.values()), 10), host.report()
        # each board's own profile, read from it
        assert st["T2"].profiles[0]["slew_mdeg_s"] == 600 and st["T1"].profiles[0]["slew_mdeg_s"] != 600
        # both buses polled at the same time: each keeps its 0.2 s period
        c0 = {n: bus.cycles for n, bus in host.buses.items()}
        time.sleep(2.0)
        for n, bus in host.buses.items():
            assert bus.cycles - c0[n] >= 7, (n, bus.cycles - c0[n])
        # a command reaches its board and no other
        host.call(host.tracking("T5", True))
        assert wait(lambda: st["T5"].status.ra.tracking, 3) and not st["T7"].status.ra.tracking
        host.call(host.goto("T2", 30.0, 20.0))
        assert wait(lambda: st["T2"].status.ra.mode_name == "slewing", 3)
        assert st["T1"].status.ra.mode_name == "idle" and st["T3"].status.ra.mode_name == "idle"
        # the Alpaca face's checks and messages
        with pytest.raises(E.InvalidValue, match=r"Declination = 95.0 degrees out of range \[-90, 90\] degrees"):
            host.call(host.goto("T1", 0.0, 95.0))
        with pytest.raises(E.InvalidValue, match="PulseGuide duration 70000 ms out of range 0..65535 ms"):
            host.call(host.pulse("T5", 0, 70000))
        with pytest.raises(E.InvalidOperation, match=r"PulseGuide refused: the mount is slewing \(RA axis slewing"):
            host.call(host.pulse("T2", 0, 500))
        with pytest.raises(E.InvalidValue, match="no board named 'T9'"):
            host.call(host.abort("T9"))
        assert wait(lambda: st["T5"].status.dec.mode_name == "tracking", 10)
        g0 = st["T5"].status.guide_dec
        host.call(host.pulse("T5", 0, 400))
        assert wait(lambda: st["T5"].status.guide_dec != g0, 3)

        # one board goes silent: it is reported, the others on its bus and the other bus go on
        a.silence(3)
        assert wait(lambda: not st["T3"].online, 5) and "silent" in st["T3"].error
        p0 = {n: s.polls for n, s in st.items()}
        time.sleep(2.0)
        for n in ("T1", "T2", "T5", "T7"):
            assert st[n].online and st[n].polls - p0[n] >= 6, (n, st[n].polls - p0[n])
        with pytest.raises(E.NotConnected, match="T3 .*offline"):
            host.call(host.abort("T3"))
        a.restore(3)
        assert wait(lambda: st["T3"].online, 12)

        # a whole bus goes (its adapter pulled): its boards offline with the reason, bus A goes on
        b.stop()
        assert wait(lambda: not host.buses["B"].up and not st["T5"].online and not st["T7"].online, 10)
        assert "bus B" in st["T5"].error
        p0 = {n: st[n].polls for n in ("T1", "T2", "T3")}
        time.sleep(1.5)
        assert all(st[n].online and st[n].polls > p0[n] + 4 for n in p0)
        r = host.report()
        assert r["buses"]["A"]["up"] and not r["buses"]["B"]["up"] and not r["buses"]["B"]["boards"]["T7"]["online"]
    finally:
        host.stop()
        a.stop()
        b.stop()


@pytest.mark.serial
def test_epics_face_read_and_written_with_channel_access_clients():
    import epics  # pyepics: EPICS base's libca
    from caproto import ChannelType
    from caproto.threading.client import Context

    from host.observatory.epics import EpicsFace
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)   # where beacons go (no caRepeater here)
    sink.bind(("127.0.0.1", REPEATER_PORT))
    a = VirtualBus({1: _board(1), 2: _board(2)}, name="A").start()
    host = ObservatoryHost(_plant(("A", a)), period_s=0.2, clock=WallClock())
    face = EpicsFace(host, "TST:", period_s=0.1)
    host.start(faces=[face.run])
    ctx = Context()
    try:
        st = {n: s for n, (_, s) in host.by_name.items()}
        assert wait(lambda: all(s.online for s in st.values()), 10)
        assert wait(lambda: epics.caget("TST:T1:ONLINE", as_string=True, timeout=2) == "online", 10)
        # state: positions from the machine counters, modes, profile, the bus
        pos = epics.caget("TST:T2:DEC:POS", timeout=2)
        assert pos == pytest.approx(float(st["T2"].status.dec.angle_mas()) / 3.6e6, abs=1e-5)
        assert epics.caget("TST:T2:DEC:X", timeout=2) == st["T2"].status.dec.x
        assert epics.caget("TST:T1:RA:MODE", as_string=True) == "idle"
        assert epics.caget("TST:T1:RA:SLEW") == pytest.approx(st["T1"].profiles[0]["slew_mdeg_s"] / 1000)
        assert epics.caget("TST:BUS:A:UP", as_string=True) == "up" and 0 < epics.caget("TST:BUS:A:UTIL") < 100
        # commands: tracking on, a refused pulse (the write fails, MSG says why), a pulse, a goto, abort
        track, pulse, msg = ctx.get_pvs("TST:T1:TRACK", "TST:T1:PULSE_N", "TST:T1:MSG")
        track.write([1], wait=True, timeout=3)
        assert wait(lambda: epics.caget("TST:T1:TRACKING", as_string=True) == "on", 3)
        assert pulse.write([70000], wait=True, timeout=3).status.name == "ECA_PUTFAIL"   # refused
        text = lambda: bytes(msg.read(data_type=ChannelType.CHAR).data).rstrip(b"\0").decode()   # noqa: E731  (a one-line local helper)
        assert text() == "PulseGuide duration 70000 ms out of range 0..65535 ms"
        assert wait(lambda: st["T1"].status.dec.mode_name == "tracking", 10)   # locked on: pulses taken
        guiding = []
        epics.camonitor("TST:T1:DEC:GUIDING", callback=lambda **kw: guiding.append(kw["char_value"]))
        assert pulse.write([600], wait=True, timeout=3).status.name == "ECA_NORMAL" and text() == "ok"
        assert wait(lambda: "yes" in guiding, 3)
        ha, dec, go = ctx.get_pvs("TST:T2:GOTO_HA", "TST:T2:GOTO_DEC", "TST:T2:GOTO")
        ctx.get_pvs("TST:T2:TRACK")[0].write([1], wait=True, timeout=3)
        assert wait(lambda: st["T2"].status.ra.mode_name == "tracking"
                    and st["T2"].status.dec.mode_name == "tracking", 10)   # locked on first
        ha.write([20.0], wait=True)
        dec.write([95.0], wait=True)
        assert go.write([1], wait=True, timeout=3).status.name == "ECA_PUTFAIL"   # Dec 95: refused
        assert "Declination = 95.0 degrees out of range" in bytes(
            ctx.get_pvs("TST:T2:MSG")[0].read(data_type=ChannelType.CHAR).data).decode()
        dec.write([10.0], wait=True)
        t2msg = ctx.get_pvs("TST:T2:MSG")[0]
        assert go.write([1], wait=True, timeout=3).status.name == "ECA_NORMAL", bytes(
            t2msg.read(data_type=ChannelType.CHAR).data).decode()
        assert wait(lambda: epics.caget("TST:T2:RA:MODE", as_string=True) == "slewing", 3)
        ctx.get_pvs("TST:T2:ABORT")[0].write([1], wait=True, timeout=3)
        assert wait(lambda: epics.caget("TST:T2:RA:MODE", as_string=True) in ("stopping", "idle"), 3)
        # alarms: a drive alarm latches a fault (MODE in MAJOR alarm, its reason named); a tripped
        # limit switch holds the other board's Dec axis (LIMIT in MAJOR alarm)
        with a.lock:
            a.boards[1].parts["ra"].servo.alarm = True
            a.boards[2].parts["dec"].switches.forced_pos = True
        mode = epics.PV("TST:T1:RA:MODE", form="time")
        assert wait(lambda: mode.get(as_string=True, use_monitor=False) == "fault" and mode.severity == 2, 5)
        assert "alarm" in epics.caget("TST:T1:RA:REASON")
        lim = epics.PV("TST:T2:DEC:LIMIT", form="time")
        assert wait(lambda: lim.get(as_string=True, use_monitor=False) == "limit" and lim.severity == 2, 5)
        assert epics.PV("TST:T1:DEC:LIMIT", form="time").get(as_string=True) == "clear"
        # a silent board is INVALID/COMM, its error says why; back online: no alarm
        a.silence(2)
        pv = epics.PV("TST:T2:ONLINE", form="time")
        assert wait(lambda: pv.get(as_string=True, use_monitor=False) == "offline" and pv.severity == 3, 6)
        assert "silent" in epics.caget("TST:T2:ERROR", as_string=True)
        a.restore(2)
        assert wait(lambda: pv.get(as_string=True, use_monitor=False) == "online" and pv.severity == 0, 12)
    finally:
        epics.camonitor_clear("TST:T1:DEC:GUIDING")
        epics.ca.finalize_libca(maxtime=5.0)       # libca's threads down before the interpreter goes
        ctx.disconnect()
        host.stop()
        a.stop()
        sink.close()


@pytest.mark.serial
def test_the_observatory_command_reports_its_buses(tmp_path):
    import json
    import subprocess
    import sys
    a = VirtualBus({1: _board(1), 4: _board(4)}, name="A").start()
    plant = tmp_path / "plant.json"
    plant.write_text(json.dumps({"buses": [{"name": "pier", "port": a.pty_path,
                                            "boards": [{"unit": 1, "name": "T1"}, {"unit": 4, "name": "T4"}]}]}))
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    p = subprocess.Popen([sys.executable, "-m", "host.observatory", "--plant", str(plant), "--report", "1"],
                         cwd=root, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        lines = []
        t_end = time.monotonic() + 20
        while time.monotonic() < t_end:
            line = p.stdout.readline()
            lines.append(line)
            if "2/2 boards online" in line:
                break
        assert "2/2 boards online" in lines[-1], lines
        a.silence(4)
        while time.monotonic() < t_end:
            line = p.stdout.readline()
            lines.append(line)
            if "1/2 boards online" in line:
                break
        assert "offline: T4: board 4 on pier silent" in lines[-1], lines
    finally:
        p.terminate()
        try:
            assert p.wait(10) == 0, "the observatory did not stop cleanly on SIGTERM"
        finally:
            if p.poll() is None:              # never leave it running: it would hold the next test's pty
                p.kill()
                p.wait(5)
            a.stop()
    bad = tmp_path / "bad.json"
    bad.write_text('{"buses": [{"name": "x", "port": "/dev/null", "boards": [{"unit": 300}]}]}')
    r = subprocess.run([sys.executable, "-m", "host.observatory", "--plant", str(bad)], cwd=root,
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "1..247" in r.stderr
