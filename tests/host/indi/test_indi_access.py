"""The INDI face's access rule and its hostile-client guards, in-process on the virtual mount: a
read-only client gets every value and each write answered Alert with the rule's words, never run;
a refused one is not served; a client sending what INDI never sends is dropped, the others go on."""

import socket
import time

from host.indi.server import IndiServer
from sim.vstack import vstack


class Rule:
    """host/access.py's interface, with a class chosen by the test."""

    def __init__(self, cls):
        self.cls, self.refused = cls, []

    def address_class(self, peer):
        return self.cls

    def why_not(self, peer, c):
        return f"{peer} may only read (control from loopback and none: docs/safety.md)"

    def refuse(self, peer, what, why):
        self.refused.append((peer, what, why))


def _talk(port, data: bytes, until: bytes, timeout_s=5.0) -> bytes:
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout_s)
    s.sendall(data)
    got = b""
    t_end = time.monotonic() + timeout_s
    while until not in got and time.monotonic() < t_end:
        try:
            chunk = s.recv(65536)
        except (TimeoutError, ConnectionResetError):     # a refused or dropped client
            break
        if not chunk:
            break
        got += chunk
    s.close()
    return got


def test_a_read_only_client_reads_everything_and_moves_nothing(tmp_path):
    vs = vstack(tmp_path, seed=44)
    rule = Rule("read")
    face = IndiServer(vs.mount, port=0, access=rule).start()
    try:
        calls = []
        face.devices["skyaxis"].handle = lambda *a: calls.append(a)          # would run the domain
        out = _talk(face.port, b"<getProperties version='1.7'/><newSwitchVector device='skyaxis' "
                               b"name='TELESCOPE_TRACK_STATE'><oneSwitch name='TRACK_ON'>On</oneSwitch>"
                               b"</newSwitchVector>", b"may only read")
        assert b"defNumberVector device=\"skyaxis\" name=\"EQUATORIAL_EOD_COORD\"" in out
        i = out.index(b"setSwitchVector device=\"skyaxis\" name=\"TELESCOPE_TRACK_STATE\"")
        assert b'state="Alert"' in out[i:i + 300] and b"refused:" in out[i:i + 300]
        assert calls == [] and rule.refused and "TELESCOPE_TRACK_STATE" in rule.refused[0][1]
    finally:
        face.stop()


def test_a_refused_network_is_not_served_and_a_hostile_client_is_dropped(tmp_path):
    vs = vstack(tmp_path, seed=45)
    face = IndiServer(vs.mount, port=0, access=Rule("refused")).start()
    try:
        assert _talk(face.port, b"<getProperties version='1.7'/>", b"defNumberVector", 2.0) == b""
    finally:
        face.stop()
    face = IndiServer(vs.mount, port=0).start()
    try:
        bomb = b"<!DOCTYPE l [<!ENTITY a 'aaaaaaaaaa'><!ENTITY b '&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;'>]><x>&b;</x>"
        out = _talk(face.port, bomb, b"closing")
        assert b"not INDI" in out and b"DTD" in out
        quiet = socket.create_connection(("127.0.0.1", face.port), timeout=5)     # one that never reads
        quiet.sendall(b"<getProperties version='1.7'/>" * 50)
        out = _talk(face.port, b"<getProperties version='1.7' device='skyaxis' name='DRIVER_INFO'/>",
                    b"</defTextVector>")
        assert b'name="DRIVER_INFO"' in out and b"EQUATORIAL_EOD_COORD" not in out     # the others go on
        quiet.close()
    finally:
        face.stop()


def test_writes_from_every_connection_run_one_at_a_time(tmp_path):
    """Two clients writing at once: every write runs on the face's one write thread, never two at
    a time, so one client's ON_COORD_SET cannot be overtaken by another's coordinates."""
    import threading
    vs = vstack(tmp_path, seed=46)
    face = IndiServer(vs.mount, port=0).start()
    try:
        seen, active = [], [0]

        def handle(name, values):                          # stands in for the device's own
            active[0] += 1
            seen.append((threading.current_thread().name, active[0]))
            time.sleep(0.02)
            active[0] -= 1
        face.devices["skyaxis"].handle = handle
        write = (b"<newSwitchVector device='skyaxis' name='TELESCOPE_TRACK_STATE'>"
                 b"<oneSwitch name='TRACK_ON'>On</oneSwitch></newSwitchVector>")
        socks = [socket.create_connection(("127.0.0.1", face.port), timeout=5) for _ in range(3)]
        for s in socks:
            s.sendall(b"<getProperties version='1.7'/>" + write * 4)
        t_end = time.monotonic() + 10
        while len(seen) < 12 and time.monotonic() < t_end:
            time.sleep(0.02)
        for s in socks:
            s.close()
        assert len(seen) == 12
        assert {name.split("_")[0] for name, _ in seen} == {"indi-write"} and max(n for _, n in seen) == 1
    finally:
        face.stop()
