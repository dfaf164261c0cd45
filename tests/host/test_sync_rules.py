"""Sync in every state, from Alpaca and LX200 alike: refused while the mount moves,
guides or is parked; a Sync far from the model's idea refused with the distance unless it is the
first after connecting or an explicit re-zero; a point the refit refuses is not kept; a bad point
removed by index.  The board's zero constants and counters are the judge of "nothing changed".

In virtual time on the in-process board (tests/host/vstack.py)."""

import json

import pytest
from test_link_health import alpaca
from vstack import vstack

from host.ascom_bridge.telescope import TelescopeDevice
from host.lx200.session import Lx200Session
from host.lx200.session import dms as format_dms
from host.lx200.session import hms as format_hms
from host.mount import errors as E


def zeros(st):
    return st.board.mount.ha_zero_mas, st.board.mount.dec_zero_mas


def where(dev):
    return alpaca(dev, "GET", "rightascension"), alpaca(dev, "GET", "declination")


@pytest.fixture
def st(tmp_path):
    st = vstack(tmp_path)
    st.mount.set_tracking(True)
    st.poll(2.0)
    return st


def test_the_first_sync_rezeroes_at_any_distance_and_later_far_ones_are_refused(st):
    dev = TelescopeDevice(st.mount)
    ra, dec = where(dev)
    # the first Sync since connecting: the board's power-on calibration may be far off; it re-zeroes
    alpaca(dev, "PUT", "synctocoordinates", RightAscension=(ra + 0.2) % 24, Declination=dec)
    st.poll(0.5)
    ra1, dec1 = where(dev)
    assert abs(((ra1 - ra - 0.2) + 12) % 24 - 12) < 1e-3
    z = zeros(st)
    # a wrong star 49.5 deg away: refused with the distance, nothing changes
    with pytest.raises(E.InvalidValue, match=r"49\.50 deg from where the mount points.*skyaxis:sync.rezero"):
        alpaca(dev, "PUT", "synctocoordinates", RightAscension=ra1, Declination=dec1 - 49.5)
    assert zeros(st) == z and st.mount.pstate.report()["points"] == 1
    # a near one adds a point
    alpaca(dev, "PUT", "synctocoordinates", RightAscension=ra1, Declination=dec1 + 0.01)
    assert st.mount.pstate.report()["points"] == 2 and zeros(st) == z
    # a deliberate re-zero takes the far one
    out = json.loads(alpaca(dev, "PUT", "action", Action="skyaxis:sync.rezero", Parameters=f"{ra1} {dec1 - 10}"))
    assert zeros(st) != z and out["points"] == 2
    st.poll(0.5)
    assert abs(where(dev)[1] - (dec1 - 10)) < 1e-3
    with pytest.raises(E.InvalidValue, match="RA_hours Dec_degrees"):
        alpaca(dev, "PUT", "action", Action="skyaxis:sync.rezero", Parameters="1_2 30")


def test_sync_is_refused_while_slewing_moving_guiding_or_parked_from_both_faces(st):
    m = st.mount
    dev = TelescopeDevice(m)
    lx = Lx200Session(m)
    ra, dec = where(dev)
    alpaca(dev, "PUT", "synctocoordinates", RightAscension=ra, Declination=dec)   # the first: taken

    def refused(match):
        z, x = zeros(st), (st.board.ra.x, st.board.dec.x)
        with pytest.raises(E.InvalidOperation, match=match):
            alpaca(dev, "PUT", "synctocoordinates", RightAscension=ra, Declination=dec)
        lx.feed(f":Sr{format_hms(ra, True)}#:Sd{format_dms(dec, True)}#".encode())
        reply = lx.feed(b":CM#").decode()
        assert "Sync refused" in reply and "matched" not in reply
        assert zeros(st) == z
        return x

    # slewing
    alpaca(dev, "PUT", "slewtocoordinatesasync", RightAscension=(ra + 2) % 24, Declination=30)
    st.poll(1.0)
    refused("slewing")
    alpaca(dev, "PUT", "abortslew")
    st.poll(8.0)
    alpaca(dev, "PUT", "tracking", Tracking="true")
    st.poll(3.0)
    ra, dec = where(dev)
    # a MoveAxis
    alpaca(dev, "PUT", "moveaxis", Axis=1, Rate=0.5)
    st.poll(0.5)
    refused("slewing")
    alpaca(dev, "PUT", "moveaxis", Axis=1, Rate=0)
    st.poll(5.0)
    ra, dec = where(dev)
    # a guide pulse running
    alpaca(dev, "PUT", "pulseguide", Direction=0, Duration=3000)
    st.poll(0.3)
    refused("guide pulse")
    st.poll(3.0)
    # parked
    alpaca(dev, "PUT", "park")
    st.poll(120.0)
    assert alpaca(dev, "GET", "atpark") is True
    refused("parked")
    alpaca(dev, "PUT", "unpark")
    st.poll(0.5)
    # and at rest, tracking: taken (LX200 too)
    alpaca(dev, "PUT", "tracking", Tracking="true")
    st.poll(3.0)
    ra, dec = where(dev)
    lx.feed(f":Sr{format_hms(ra, True)}#:Sd{format_dms(dec, True)}#".encode())
    assert "matched" in lx.feed(b":CM#").decode()


def test_a_point_the_refit_refuses_is_not_kept_and_a_bad_point_can_be_removed(st):
    m = st.mount
    dev = TelescopeDevice(m)
    ra, dec = where(dev)
    alpaca(dev, "PUT", "synctocoordinates", RightAscension=ra, Declination=dec)        # re-zero + point 0
    m.syncs.radius_deg = 60.0                      # let a wrong one through the plausibility check
    with pytest.raises(E.InvalidValue, match="Sync point not added"):
        alpaca(dev, "PUT", "synctocoordinates", RightAscension=ra, Declination=dec - 49.5)
    rep = json.loads(alpaca(dev, "PUT", "action", Action="skyaxis:pointing", Parameters=""))
    assert rep["points"] == 1
    # a later good Sync is taken (the model was not poisoned)
    alpaca(dev, "PUT", "synctocoordinates", RightAscension=ra, Declination=dec + 0.002)
    rep = json.loads(alpaca(dev, "PUT", "action", Action="skyaxis:pointing", Parameters=""))
    assert rep["points"] == 2 and [p["index"] for p in rep["point_list"]] == [0, 1]
    rep = json.loads(alpaca(dev, "PUT", "action", Action="skyaxis:pointing.remove", Parameters="1"))
    assert rep["points"] == 1
    with pytest.raises(E.InvalidValue, match=r"the model has 1 points \(0..0\)"):
        alpaca(dev, "PUT", "action", Action="skyaxis:pointing.remove", Parameters="5")
    with pytest.raises(E.InvalidValue, match="index"):
        alpaca(dev, "PUT", "action", Action="skyaxis:pointing.remove", Parameters="-1")


def test_a_refused_request_never_moves_the_mount(st):
    """Through the Alpaca edge itself (AlpacaServer.respond): malformed numbers and refused values
    leave the board's counters exactly where they were; a well-formed request moves it."""
    from host.ascom_bridge.alpaca import AlpacaServer
    from host.httpserver import Request
    m = st.mount
    srv = AlpacaServer({("telescope", 0): TelescopeDevice(m)}, port=0, discovery_port=None)
    try:
        def put(member, body):
            r = srv.respond(Request("PUT", f"/api/v1/telescope/0/{member}", "", body.encode(), {}))
            return r.status, (json.loads(r.body) if r.ctype == "application/json" else r.body.decode())
        put("tracking", "Tracking=false")
        st.poll(3.0)
        x0 = (st.board.ra.x, st.board.dec.x, st.board.ra.obj.count, st.board.dec.obj.count)
        for body in ("Azimuth=1_2&Altitude=40", "Azimuth=%EF%BC%91%EF%BC%92&Altitude=40", "Azimuth=+12&Altitude=40",
                     "Azimuth=12&Altitude=4%D9%A0", "Azimuth=NaN&Altitude=40", "Azimuth=12"):
            code, out = put("slewtoaltazasync", body)
            assert code == 400, (body, out)
        code, out = put("slewtoaltazasync", "Azimuth=400&Altitude=40")
        assert code == 200 and out["ErrorNumber"] == 0x401
        st.poll(2.0)
        assert (st.board.ra.x, st.board.dec.x, st.board.ra.obj.count, st.board.dec.obj.count) == x0
        code, out = put("slewtoaltazasync", "Azimuth=120&Altitude=40")
        assert code == 200 and out["ErrorNumber"] == 0
        st.poll(2.0)
        assert (st.board.ra.x, st.board.dec.x) != x0[:2]
    finally:
        srv.http.stop()
