"""The mount's EPICS face (host/observatory/mount_epics.py) read and written by a Channel Access
client, beside Alpaca on the same bridge: the same state, the domain's refusals, in real time."""

import socket

import pytest
from hostutil import alpaca_stack, fast_board, wait

from sim.vstack import UTC0


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def ca_env(monkeypatch):
    port, beacons = _free_port(), _free_port()
    env = dict(EPICS_CA_SERVER_PORT=str(port), EPICS_CA_REPEATER_PORT=str(beacons), EPICS_CA_ADDR_LIST="127.0.0.1",
               EPICS_CA_AUTO_ADDR_LIST="NO", EPICS_CAS_INTF_ADDR_LIST="127.0.0.1",
               EPICS_CAS_BEACON_ADDR_LIST="127.0.0.1", EPICS_CAS_AUTO_BEACON_ADDR_LIST="NO",
               EPICS_CAS_BEACON_PORT=str(beacons))
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)        # where beacons go (no caRepeater)
    sink.bind(("127.0.0.1", beacons))
    yield env
    sink.close()


def test_the_mount_pvs_say_what_alpaca_says_and_take_commands(tmp_path, ca_env):
    from caproto import ChannelType
    from caproto.sync.client import read, write

    from host.observatory.mount_epics import MountEpicsFace

    def get(name, text=False):
        r = read("TEL:" + name, data_type=ChannelType.STRING if text else None, timeout=3)
        v = r.data[0]
        return v.decode() if isinstance(v, bytes) else v

    with alpaca_stack(tmp_path, speed=4.0, utc0=UTC0, board=fast_board()) as (b, srv, mount, server, T):
        T.Connected = True
        face = MountEpicsFace(mount, "TEL:", period_s=0.05).start()
        try:
            T.Tracking = True
            assert wait(lambda: get("TRACKING", True) == "on", 5)
            assert get("CONNECTED", True) == "yes" and get("LINK", True) == "ok"
            assert get("SLEWING", True) == ("yes" if T.Slewing else "no")
            assert get("PIERSIDE", True) == {0: "east", 1: "west"}[T.SideOfPier]
            assert abs(get("RA") - T.RightAscension) * 3600 < 4.0        # one update apart at most (4x)
            assert abs(get("DEC") - T.Declination) * 3600 < 1.0
            # commands through the domain: tracking off, a refused value (nothing changes)
            write("TEL:TRACK", [0], notify=True, timeout=3)
            assert wait(lambda: not T.Tracking and get("TRACKING", True) == "off", 5)
            assert write("TEL:TRACK", [7], notify=True, timeout=3).status.name == "ECA_PUTFAIL"   # refused
            msg = bytes(read("TEL:MSG", data_type=ChannelType.CHAR, timeout=3).data).rstrip(b"\0").decode()
            assert "TRACK 7" in msg and T.Tracking is False
            write("TEL:PARK", [1], notify=True, timeout=3)
            assert wait(lambda: get("SLEWING", True) == "yes" or T.AtPark, 5)
            assert wait(lambda: T.AtPark and get("ATPARK", True) == "yes" and get("SLEWING", True) == "no", 120)
            write("TEL:UNPARK", [1], notify=True, timeout=3)
            assert wait(lambda: not T.AtPark and get("ATPARK", True) == "no", 5)
        finally:
            face.stop()
