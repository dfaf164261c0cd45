"""The Alpaca HTTP edge against hostile and confused clients: framing, sizes, slow and
idle connections, the connection cap, gone clients, bad encodings and numbers.

A recording device stands in for the telescope, so every test sees exactly which requests were
executed; the real mount's own refusals are in test_sync_rules.py."""

import http.client
import json
import os
import socket
import threading
import time
from urllib.parse import quote

import pytest

from host.ascom_bridge.alpaca import AlpacaServer, DeviceCommon, member_function
from host.httpserver import HttpLimits


class Recorder(DeviceCommon):
    device_type = "Telescope"
    name = "recorder"

    def __init__(self):
        self.calls = []
        self.gate = threading.Event()
        self.gate.set()

    def handle(self, method, member, p):
        return member_function(self, method, member, "telescope")(p)

    def get_rightascension(self, p):
        self.calls.append(("GET", "rightascension"))
        return 12.5

    def put_tracking(self, p):
        self.calls.append(("PUT", "tracking", p.bool_("Tracking")))

    def put_declination(self, p):          # a stand-in for a member taking a number
        self.calls.append(("PUT", "declination", p.float_("Declination")))

    def put_pulseguide(self, p):           # integer parameters
        self.calls.append(("PUT", "pulseguide", p.int_("Direction"), p.int_("Duration")))

    def put_slow(self, p):
        self.gate.wait(10)
        self.calls.append(("PUT", "slow"))


@pytest.fixture
def server():
    dev = Recorder()
    srv = AlpacaServer({("telescope", 0): dev}, port=0, discovery_port=None,
                       limits=HttpLimits(head_timeout_s=1.0, body_timeout_s=1.0, max_connections=64, workers=2)).start()
    srv.dev = dev
    yield srv
    dev.gate.set()
    srv.stop()


def raw(srv, data: bytes, half_close=False, wait_s=3.0) -> bytes:
    s = socket.create_connection(("127.0.0.1", srv.port), timeout=wait_s)
    try:
        s.sendall(data)
        if half_close:
            s.shutdown(socket.SHUT_WR)
        out = b""
        t_end = time.monotonic() + wait_s
        while time.monotonic() < t_end:
            try:
                chunk = s.recv(65536)
            except (TimeoutError, ConnectionResetError):
                break
            if not chunk:
                break
            out += chunk
            if b"\r\n\r\n" in out:
                head, _, body = out.partition(b"\r\n\r\n")
                n = [int(x.split(b":")[1]) for x in head.split(b"\r\n") if x.lower().startswith(b"content-length")]
                if n and len(body) >= n[0]:
                    break
        return out
    finally:
        s.close()


def put(path, body: bytes, extra=b""):
    return (b"PUT " + path + b" HTTP/1.1\r\nHost: x\r\nContent-Type: application/x-www-form-urlencoded\r\n"
            + extra + b"Content-Length: %d\r\n\r\n" % len(body) + body)


def test_a_truncated_body_is_never_executed(server):
    head = (b"PUT /api/v1/telescope/0/tracking HTTP/1.1\r\nHost: x\r\nContent-Type: "
            b"application/x-www-form-urlencoded\r\nContent-Length: 40\r\n\r\nTracking=true")
    out = raw(server, head, half_close=True)
    assert b" 200 " not in out.split(b"\r\n")[0] if out else True
    time.sleep(0.2)
    assert server.dev.calls == []


def test_a_body_that_never_finishes_times_out_unexecuted(server):
    head = (b"PUT /api/v1/telescope/0/tracking HTTP/1.1\r\nHost: x\r\nContent-Length: 40\r\n\r\nTracking=")
    out = raw(server, head, wait_s=4.0)
    assert out.startswith(b"HTTP/1.1 408") and b"not executed" in out
    assert server.dev.calls == []


def test_malformed_framing_gets_a_400_not_silence(server):
    out = raw(server, b"PUT /api/v1/telescope/0/tracking HTTP/1.1\r\nHost: x\r\nContent-Length: forty\r\n\r\n")
    assert out.startswith((b"HTTP/1.1 400", b"HTTP/1.0 400")) and b"Content-Length" in out
    out = raw(server, b"GET /api/v1/telescope/0/rightascension HTTP/1.1\r\nHost: x\r\nX: " + b"a" * 20000 + b"\r\n\r\n")
    assert out.split(b" ")[1] in (b"400", b"431")
    assert server.dev.calls == []


def test_the_body_of_a_get_is_not_a_second_request(server):
    inner = put(b"/api/v1/telescope/0/tracking", b"Tracking=true")
    out = raw(server, b"GET /api/v1/telescope/0/rightascension HTTP/1.1\r\nHost: x\r\nContent-Length: %d\r\n\r\n"
              % len(inner) + inner)
    assert out.startswith(b"HTTP/1.1 200") and out.count(b"HTTP/1.1") == 1
    time.sleep(0.2)
    assert server.dev.calls == [("GET", "rightascension")]


def test_an_oversized_body_is_refused_unread_and_unexecuted(server):
    big = b"Tracking=true&x=" + b"y" * (2 * 1024 * 1024)
    t0 = time.monotonic()
    out = raw(server, put(b"/api/v1/telescope/0/tracking", big), wait_s=5.0)
    assert out.startswith(b"HTTP/1.1 413") and time.monotonic() - t0 < 3.0
    assert server.dev.calls == []


def test_a_silent_connection_is_closed_after_the_head_timeout(server):
    s = socket.create_connection(("127.0.0.1", server.port), timeout=5)
    t0 = time.monotonic()
    assert s.recv(10) == b""                            # closed by the server, unprompted
    assert 0.8 <= time.monotonic() - t0 < 3.0
    s.close()


def test_strict_numbers_and_encodings(server):
    base = b"/api/v1/telescope/0/declination"
    for bad in ("1_2", " 12", "12 ", "\uff11\uff12", "\u0661\u0662", "NaN", "0x12", "1,5", "", "12e"):
        out = raw(server, put(base, b"Declination=" + quote(bad).encode()))
        assert out.startswith(b"HTTP/1.1 400"), (bad, out[:80])
    out = raw(server, put(base, b"Declination=%FF"))
    assert out.startswith(b"HTTP/1.1 400")
    out = raw(server, b"GET /api/v1/telescope/0/rightascension?ClientID=%C3%28 HTTP/1.1\r\nHost: x\r\n\r\n")
    assert out.startswith(b"HTTP/1.1 400")
    assert server.dev.calls == []
    for good, v in (("12", 12.0), ("-12.5", -12.5), ("+1e1", 10.0), (".5", 0.5)):
        out = raw(server, put(base, b"Declination=" + quote(good).encode()))
        assert json.loads(out.partition(b"\r\n\r\n")[2])["ErrorNumber"] == 0
        assert server.dev.calls[-1] == ("PUT", "declination", v)
    out = raw(server, put(base, b"Declination=1e400"))
    assert json.loads(out.partition(b"\r\n\r\n")[2])["ErrorNumber"] == 0x401      # a number, not finite


def test_a_request_line_without_a_version_is_refused_and_never_executed(server):
    """HTTP/0.9-style lines (no version, no headers) are refused with 400, whatever follows."""
    for line in (b"PUT /api/v1/telescope/0/tracking?Tracking=false\r\n\r\n",
                 b"PUT /api/v1/abortslew\r\n\r\n", b"GET /api/v1/telescope/0/rightascension\r\n\r\n"):
        out = raw(server, line)
        assert out.split(b"\r\n")[0].endswith(b" 400 Bad Request"), (line, out[:120])
        assert b"not executed" in out
        raw(server, line, half_close=True)         # the client gone at once: nothing either
    # a line never ended by the blank one: closed at the head timeout, nothing answered or run
    out = raw(server, b"PUT /api/v1/telescope/0/tracking?Tracking=false\r\n", wait_s=2.0)
    assert out == b"" or b" 400 " in out.split(b"\r\n")[0]
    time.sleep(0.2)
    assert server.dev.calls == []


def test_an_over_long_number_is_an_invalid_value_never_a_500(server):
    """Digits beyond what any parameter's range can need (Python's int() refuses 4300+ of them)."""
    long = b"1" * 5000
    base = b"/api/v1/telescope/0/pulseguide"
    for body in (b"Direction=" + long + b"&Duration=100", b"Direction=1&Duration=" + long,
                 b"Direction=1&Duration=-" + long):
        out = raw(server, put(base, body))
        assert out.startswith(b"HTTP/1.1 200"), out[:80]
        reply = json.loads(out.partition(b"\r\n\r\n")[2])
        assert reply["ErrorNumber"] == 0x401 and "out of range" in reply["ErrorMessage"], reply
    # the device number: no such device (HTTP 400), not an internal error
    out = raw(server, b"GET /api/v1/telescope/" + long + b"/rightascension HTTP/1.1\r\nHost: x\r\n\r\n")
    assert out.startswith(b"HTTP/1.1 400"), out[:80]
    # an over-long ClientTransactionID is ignored as the Alpaca API says of an invalid one (0)
    out = raw(server, put(base, b"Direction=1&Duration=100&ClientTransactionID=" + long))
    reply = json.loads(out.partition(b"\r\n\r\n")[2])
    assert reply["ErrorNumber"] == 0 and reply["ClientTransactionID"] == 0
    assert server.dev.calls == [("PUT", "pulseguide", 1, 100)]
    # a number with leading zeros is still read (the digits cap is not the range)
    raw(server, put(base, b"Direction=0000000000000003&Duration=100"))
    assert server.dev.calls[-1] == ("PUT", "pulseguide", 3, 100)


def test_a_request_whose_client_left_before_its_turn_is_not_executed(server):
    server.dev.gate.clear()
    busy = [threading.Thread(target=raw, args=(server, put(b"/api/v1/telescope/0/slow", b"x=1")),
                             kwargs={"wait_s": 8}) for _ in range(2)]
    for t in busy:
        t.start()                                     # both workers held
    time.sleep(0.3)
    s = socket.create_connection(("127.0.0.1", server.port))
    s.sendall(put(b"/api/v1/telescope/0/tracking", b"Tracking=true"))
    time.sleep(0.3)
    s.close()                                         # the client gives up
    time.sleep(0.3)
    server.dev.gate.set()
    for t in busy:
        t.join(10)
    time.sleep(0.3)
    assert ("PUT", "tracking", True) not in server.dev.calls
    assert server.dev.calls.count(("PUT", "slow")) == 2


def test_the_connection_cap_refuses_clearly_and_idle_connections_make_room():
    dev = Recorder()
    srv = AlpacaServer({("telescope", 0): dev}, port=0, discovery_port=None,
                       limits=HttpLimits(max_connections=4, head_timeout_s=30, body_timeout_s=5)).start()
    try:
        # four connections each inside a request (its body still coming): none is idle
        held = []
        for _ in range(4):
            s = socket.create_connection(("127.0.0.1", srv.port))
            s.sendall(b"PUT /api/v1/telescope/0/tracking HTTP/1.1\r\nHost: x\r\nContent-Length: 30\r\n\r\nTrack")
            held.append(s)
        time.sleep(0.3)
        out = raw(srv, b"GET /api/v1/telescope/0/rightascension HTTP/1.1\r\nHost: x\r\n\r\n")
        assert out.startswith(b"HTTP/1.1 503") and b"too many connections" in out
        for s in held:
            s.close()
        time.sleep(0.3)
        # now four idle connections: a working client still gets in (an idle one is closed)
        idle = [socket.create_connection(("127.0.0.1", srv.port)) for _ in range(4)]
        time.sleep(0.3)
        out = raw(srv, b"GET /api/v1/telescope/0/rightascension HTTP/1.1\r\nHost: x\r\n\r\n")
        assert out.startswith(b"HTTP/1.1 200")
        assert srv.http.evicted >= 1 and srv.http.refused == 1
        for s in idle:
            s.close()
    finally:
        srv.stop()


def _rss_kb() -> int:
    with open(f"/proc/{os.getpid()}/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS"))


def test_200_idle_connections_leave_a_working_client_fast_and_the_server_bounded():
    dev = Recorder()
    srv = AlpacaServer({("telescope", 0): dev}, port=0, discovery_port=None).start()
    try:
        threads0, rss0 = threading.active_count(), _rss_kb()
        idle = [socket.create_connection(("127.0.0.1", srv.port)) for _ in range(200)]
        slow = []
        for _ in range(20):                         # and some trickling their heads in
            s = socket.create_connection(("127.0.0.1", srv.port))
            s.sendall(b"GET /api/v1/telescope/0/rightasc")
            slow.append(s)
        time.sleep(0.5)
        c = http.client.HTTPConnection("127.0.0.1", srv.port, timeout=5)
        lat = []
        for i in range(300):
            t0 = time.perf_counter()
            c.request("GET", f"/api/v1/telescope/0/rightascension?ClientTransactionID={i}")
            r = c.getresponse()
            assert r.status == 200 and json.loads(r.read())["ClientTransactionID"] == i
            lat.append(time.perf_counter() - t0)
        lat.sort()
        p95_ms = lat[int(0.95 * len(lat))] * 1000
        threads, rss = threading.active_count(), _rss_kb()
        print(f"\n220 hostile connections: normal client p95 {p95_ms:.2f} ms; threads {threads0} -> {threads}; "
              f"RSS +{(rss - rss0) / 1024:.1f} MiB; server connections {srv.http.connections}")
        assert p95_ms <= 20.0
        assert threads - threads0 <= 4                # no thread per connection
        assert rss - rss0 < 40 * 1024
        for s in idle + slow:
            s.close()
        c.close()
    finally:
        srv.stop()
