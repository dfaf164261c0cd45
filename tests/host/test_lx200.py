"""The LX200 face over TCP on the shared mount model (the INDI-driver tests are issue 5's next step)."""

import socket
import time

import pytest

from host.ascom_bridge.lx200 import dms, hms, parse_dms, parse_hms
from host.ascom_bridge.lx200_server import Lx200Server
from hostutil import alpaca_stack, wait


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
    assert c.ask(b":Gg#") == "326*00#"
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
