"""The LX200 face over TCP on the shared mount model: formats, framing, every command's
reply, refusals that change nothing, noise and several clients at once.  (INDI's own
driver against it: test_indi_lx200.py.)"""

import socket
import time

import pytest
from hostutil import alpaca_stack, wait
from hypothesis import given, settings
from hypothesis import strategies as st

from host.lx200.server import Lx200Server
from host.lx200.session import dms, hms, parse_dms, parse_hms


def test_formats_round_trip():
    assert hms(5.5, True) == "05:30:00" and hms(5.5, False) == "05:30.0"
    assert dms(-11.1406, True) == "-11*08'26" and dms(44.99, False) == "+44*59"
    assert parse_hms("13:28:09") == pytest.approx(13 + 28 / 60 + 9 / 3600)
    assert parse_hms("13:28.5") == pytest.approx(13 + 28.5 / 60)
    assert parse_dms("-11*08:26") == pytest.approx(-(11 + 8 / 60 + 26 / 3600))
    assert parse_dms("+45*30") == pytest.approx(45.5)
    for bad in ("24:00:00", "12:60:00", "ab"):
        assert parse_hms(bad) is None
    for bad in ("+91*00", "+45*61", "x"):
        assert parse_dms(bad) is None


class Client:
    def __init__(self, port):
        self.s = socket.create_connection(("127.0.0.1", port), timeout=5)

    def ask(self, cmd: bytes, reply: str = "#") -> str:
        self.s.sendall(cmd)
        out = b""
        t_end = time.monotonic() + 5
        while time.monotonic() < t_end:
            out += self.s.recv(256)
            if reply == "#" and out.endswith(b"#"):
                break
            if reply == "1" and len(out) >= 1:
                break
        return out.decode("latin-1")

    def send(self, cmd: bytes) -> None:
        self.s.sendall(cmd)


@pytest.fixture
def lx(tmp_path):
    with alpaca_stack(tmp_path, seed=51) as (b, srv, mount, server, T):
        lxs = Lx200Server(mount, port=0).start()
        c = Client(lxs.port)
        yield b, srv, mount, c
        lxs.stop()


def test_ack_precision_and_site(lx):
    b, srv, mount, c = lx
    assert c.ask(b"\x06", "1") == "G"
    ra = c.ask(b":GR#")
    assert len(ra) == 9 and ra[2] == ":" and ra[5] == ":"
    c.send(b":U#")
    assert len(c.ask(b":GR#")) == 8                      # low precision: HH:MM.T#
    c.send(b":U#")
    assert c.ask(b":Sg326*00#", "1") == "1"              # 326 deg west = 34 deg east
    assert mount.astro.site.longitude_deg == pytest.approx(34.0)
    assert c.ask(b":Gg#") == "-034*00#"                  # Meade: west positive, so east is negative
    assert c.ask(b":Sg-034*30#", "1") == "1"             # signed form: 34.5 deg east
    assert mount.astro.site.longitude_deg == pytest.approx(34.5)
    assert c.ask(b":St+44*44#", "1") == "1" and c.ask(b":Gt#") == "+44*44#"
    assert c.ask(b":Sr25:00:00#", "1") == "0"            # refused, nothing changed
    assert c.ask(b":Sd+95*00:00#", "1") == "0"
    assert c.ask(b":GVP#") == "skyaxis#"


def test_goto_sync_and_guide_over_lx200(lx):
    b, srv, mount, c = lx
    lst = mount.astro.last_rad(__import__("datetime").datetime.now(__import__("datetime").timezone.utc))
    import math
    ra_h = (math.degrees(lst) / 15 - 0.3) % 24
    assert c.ask(f":Sr{hms(ra_h, True)}#".encode(), "1") == "1"
    assert c.ask(b":Sd+42*00:00#", "1") == "1"
    assert c.ask(b":MS#", "1") == "0"
    assert wait(lambda: c.ask(b":D#") == "#", 60)
    got_ra, got_dec = parse_hms(c.ask(b":GR#")[:-1]), parse_dms(c.ask(b":GD#")[:-1])
    assert abs(got_ra - float(hms(ra_h, True)[:2]) - int(hms(ra_h, True)[3:5]) / 60
               - int(hms(ra_h, True)[6:8]) / 3600) * 3600 <= 1.0     # within the display's 1 s
    assert abs(got_dec - 42.0) * 3600 <= 1.0
    assert c.ask(b":CM#").endswith("#")
    with srv.lock:
        x0 = b.ra.guide.nco.count
    c.send(b":Mgw1000#")
    time.sleep(1.5)
    with srv.lock:
        assert b.ra.guide.nco.count - x0 == 50            # 1 s at 0.5x sidereal = 50 pulses


def test_site_precision_is_kept(lx):
    """:Sg/:St carry minutes: re-sending the same site must not round the stored one."""
    b, srv, mount, c = lx
    mount.set_site(longitude_deg=34.0160, latitude_deg=44.7277)
    assert c.ask(b":Sg325:59#", "1") == "1"              # 34 deg 01' E, as INDI sends it: same site
    assert c.ask(b":St+44:44:00#", "1") == "1"           # 44 deg 44' 00" vs 44 deg 43' 39.7": a real change
    assert mount.astro.site.longitude_deg == 34.0160     # kept to the metre
    assert mount.astro.site.latitude_deg == pytest.approx(44 + 44 / 60)   # a real change (to the second)
    assert c.ask(b":Sg326:30#", "1") == "1"              # a real change in longitude is applied
    assert mount.astro.site.longitude_deg == pytest.approx(33.5)


def test_every_query_is_answered(lx):
    """Each table query (and unknown ones) answers with a '#'-terminated reply."""
    from host.lx200.session import COMMANDS
    b, srv, mount, c = lx
    queries = [x.name for x in COMMANDS if not x.takes_arg and (x.name[0] == "G" or x.name == "D")]
    assert {"GR", "GD", "GT", "Gt", "Gg", "GG", "GL", "GC", "Gc", "GM", "GVP", "GVN", "GVD", "GVT", "D"} \
        <= set(queries)
    for q in queries:
        r = c.ask(f":{q}#".encode())
        assert r.endswith("#") and len(r) >= 1, (q, r)
    assert c.ask(b":GX#") == "0#"                       # unknown query: still an answer
    assert c.ask(b":SX12#", "1") == "0"                 # unknown setter: refused


def test_refused_values_change_nothing(lx):
    b, srv, mount, c = lx
    assert c.ask(b":Sr05:00:00#", "1") == "1" and c.ask(b":Sd+40*00:00#", "1") == "1"
    for bad in (b":Sr24:00:00#", b":Sr12:61:00#", b":Srxx#", b":Sd+91*00#", b":Sd+10*75#", b":Sd#"):
        assert c.ask(bad, "1") == "0", bad
    assert c.ask(b":Gr#") == "05:00:00#" and c.ask(b":Gd#") == "+40*00'00#"
    site = (mount.astro.site.latitude_deg, mount.astro.site.longitude_deg)
    for bad in (b":St+95*00#", b":Sg400*00#", b":Sg-200*00#", b":SG+30#", b":SGabc#", b":STfast#", b":ST99.0#",
                b":SL25:00:00#", b":SC13/40/26#"):
        assert c.ask(bad, "1") == "0", bad
    assert (mount.astro.site.latitude_deg, mount.astro.site.longitude_deg) == site
    assert c.ask(b":GG#") == "+00.0#"
    # a target below the horizon: '1<reason>#', and the mount does not move
    assert c.ask(b":Sd-80*00:00#", "1") == "1"
    with srv.lock:
        modes = (b.mount.ra.mode, b.mount.dec.mode)
    r = c.ask(b":MS#")
    assert r.startswith("1") and "below" in r
    with srv.lock:
        assert (b.mount.ra.mode, b.mount.dec.mode) == modes


def test_noise_never_moves_the_mount(lx):
    """Binary noise, partial and overlong commands, malformed pulses: no motion, no crash."""
    import random

    from axis import codes as C
    b, srv, mount, c = lx
    assert c.ask(b"\x06", "1") == "G"                   # the first bytes connect the bridge
    mount.refresh()
    with srv.lock:
        modes = (b.mount.ra.mode, b.mount.dec.mode)
        guides = (b.mount.ra.guide.pulses_total, b.mount.dec.guide.pulses_total)
    rnd = random.Random(5)
    noise = bytes(rnd.choice([x for x in range(256) if x not in (0x3A, 0x06)]) for _ in range(20000))
    c.send(noise)
    c.send(b":Sr" + b"1" * 500 + b"#")                  # overlong: dropped up to its '#'
    c.send(b":Mn")                                       # partial, then binary noise abandons it
    c.send(b"\x00\xff#")
    c.send(b":Mgx1000#:Mgn12345678#:Mgn#:Mg#")           # malformed guide pulses: ignored
    assert c.ask(b":GVP#") == "skyaxis#"                 # still answering, in step
    time.sleep(0.3)
    with srv.lock:
        assert (b.mount.ra.mode, b.mount.dec.mode) == modes
        assert (b.mount.ra.guide.pulses_total, b.mount.dec.guide.pulses_total) == guides
        assert b.mount.ra.mode != C.MODE_SLEWING and b.mount.dec.mode != C.MODE_SLEWING
    assert c.ask(b"junk\x06", "1") == "G"                # ACK answered even after junk


def test_several_clients_at_once(lx):
    import threading
    b, srv, mount, c = lx
    port = c.s.getpeername()[1]
    bad = []

    def client(k):
        cl = Client(port)
        for _ in range(25):
            ra, dec = cl.ask(b":GR#"), cl.ask(b":GD#")
            if parse_hms(ra[:-1]) is None or parse_dms(dec[:-1]) is None:
                bad.append((k, ra, dec))
        cl.s.close()

    threads = [threading.Thread(target=client, args=(k,)) for k in range(5)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    assert not bad
    assert c.ask(b":GVP#") == "skyaxis#"


def test_framer_alone():
    from host.lx200.session import ACK, Framer
    f = Framer()
    assert f.feed(b"\x06") == [ACK]
    assert f.feed(b"#:GR#") == ["GR"]                   # Stellarium's leading '#'
    assert f.feed(b":Sr 12:34") == [] and f.feed(b":56#") == ["Sr 12:34:56"]   # split across reads
    assert f.feed(b"xx\x06yy:GD#") == [ACK, "GD"]
    assert f.feed(b":G\x01R#:GR#") == ["GR"]            # binary byte abandons the first
    assert f.feed(b":" + b"A" * 41 + b"#:GR#") == ["GR"]   # overlong dropped up to its '#'
    assert f.feed(b":Sd+45\xdf30#") == ["Sd+45\xdf30"]  # the degree sign some clients send


class _RecordingMount:
    """Stands in for MountModel: records every call, answers nothing useful."""

    def __init__(self):
        self.calls = []
        import datetime as dt
        import types
        utc = dt.datetime(2026, 12, 16, 22, 0, tzinfo=dt.UTC)
        self.clock = types.SimpleNamespace(now=lambda: utc)       # a mount is handed its clock

    def __getattr__(self, name):
        def call(*a, **k):
            self.calls.append(name)
            raise RuntimeError("stub")
        return call




@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=300))
def test_session_survives_any_bytes(data):
    from host.lx200.session import Lx200Session
    m = _RecordingMount()
    s = Lx200Session(m)
    out = s.feed(data)                                   # never raises, whatever arrives
    assert isinstance(out, bytes)
    if b":" not in data:                                 # no command opened: only ACKs are answered
        assert out == b"G" * data.count(0x06) and m.calls == []


def test_strict_fields_other_scripts_digits_and_separators_are_refused():
    assert parse_hms("\u0661\u0662:00:00") is None and parse_hms("１２:00:00") is None
    assert parse_dms("+\u0664\u0665*00") is None and parse_dms("+4_5*00") is None
    assert parse_hms(" 12:30:00") == pytest.approx(12.5)      # a handset's leading space is fine
    from host.lx200.session import ascii_number
    assert ascii_number("60.1") == 60.1 and ascii_number("-3.5") == -3.5
    for bad in ("6_0", "\u0666\u0660", "nan", "1e1", "60.1x", ""):
        assert ascii_number(bad) is None


def test_idle_connections_never_lock_a_working_client_out():
    """40 idle connections against a limit of 8: each newcomer closes the one idle longest; an idle
    connection is closed after the idle timeout; a full house of active clients refuses.

    Idle time is the mount clock's (here one the test moves, 30 ms a connection, once the server
    has accepted it), so which connection goes is exact however late a loaded machine accepts
    them; only the idle timeout is the socket's own, in real time."""
    from types import SimpleNamespace as NS

    from host import wiring
    from host.mount.model import MountModel  # noqa: F401  (the sessions' mount type)
    now = [1000.0]

    class Clock(wiring.WallClock):
        monotonic = staticmethod(lambda: now[0])
    mount = NS(connected=True, clock=Clock(), altaz=False)
    srv = Lx200Server(mount, port=0, max_clients=8, idle_timeout_s=3.0, evict_idle_s=0.2).start()
    try:
        idle = []
        for i in range(40):
            idle.append(socket.create_connection(("127.0.0.1", srv.port), timeout=5))
            assert wait(lambda: srv.accepted == i + 1, 5)
            now[0] += 0.03
        # from the 9th on, the oldest had been idle 8 x 30 ms >= 0.2 s: every newcomer evicted it
        assert (srv.clients, srv.evicted, srv.refused, srv.timed_out) == (8, 32, 0, 0)
        for k, sock in enumerate(idle):                                 # the first 32 went, the last 8 stay
            sock.settimeout(0.05)
            try:
                hung_up = sock.recv(1) == b""
            except TimeoutError:
                hung_up = False
            except OSError:
                hung_up = True
            assert hung_up == (k < 32), k
        c = Client(srv.port)
        assert c.ask(b"\x06", reply="1") in ("P", "A", "G", "L")     # the ACK query: a working client
        assert srv.evicted == 33
        t0 = time.monotonic()
        assert wait(lambda: srv.clients <= 1, 8)                       # idle ones time out
        assert srv.timed_out >= 7 and time.monotonic() - t0 >= 1.0     # after their timeout, not at once
        # a full house none of whom has been idle evict_idle_s: the newcomer is refused
        room = 8 - srv.clients
        for _ in range(room + 1):
            n = srv.accepted
            idle.append(socket.create_connection(("127.0.0.1", srv.port), timeout=5))
            assert wait(lambda: srv.accepted == n + 1, 5)
        assert (srv.refused, srv.clients, srv.evicted) == (1, 8, 33)
        for s in idle:
            s.close()
    finally:
        srv.stop()
