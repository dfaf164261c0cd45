"""Offset moves through the Alpaca face (skyaxis:offset.pulses / .sky): seed 000 P0-5's "with tracking
on, move by dX", P0-7's RA step with Dec clamped, §5.4's "move by the measured error"; the board's
counters are the judge.  In virtual time on the in-process board (tests/host/vstack.py)."""

import json
import math

import pytest
from test_link_health import alpaca
from vstack import vstack

from host.ascom_bridge.telescope import TelescopeDevice
from host.mount import errors as E


@pytest.fixture
def st(tmp_path):
    st = vstack(tmp_path)
    st.mount.set_tracking(True)
    st.poll(1.0)
    return st


def _settle(st, dev, most_s=60.0):
    t = 0.0
    while alpaca(dev, "GET", "slewing") and t < most_s:
        st.poll(0.5)
        t += 0.5
    st.poll(1.0)


def _where(dev):
    return alpaca(dev, "GET", "rightascension"), alpaca(dev, "GET", "declination")


def _ra_diff_arcsec(a_h, b_h):
    return ((a_h - b_h + 12) % 24 - 12) * 54000


def test_a_pulse_offset_moves_the_tracked_sky_by_dx_and_leaves_dec_clamped(st):
    dev = TelescopeDevice(st.mount)
    fw_ra, fw_dec = st.board.mount.ra, st.board.mount.dec
    ppr = float(st.mount.refresh().ra.ppr)
    ra0, dec0 = _where(dev)
    obj0, dec_x0, dec_obj0 = fw_ra.obj.count, fw_dec.x, fw_dec.obj.count
    dx = -int(ppr // 1440)                             # one minute of time on the RA axis
    out = json.loads(json.dumps(alpaca(dev, "PUT", "action", Action="skyaxis:offset.pulses",
                                       Parameters=f"{dx} 0")))
    assert out == {"dx_ra_pulses": dx, "dx_dec_pulses": 0}
    assert alpaca(dev, "GET", "slewing")
    _settle(st, dev)
    ra1, dec1 = _where(dev)
    # tracking on: the object counter moved by dx on top of the tracking it kept up meanwhile
    track_hz = fw_ra.obj.hz + fw_ra.obj.frac / fw_ra.obj.den
    assert fw_ra.mode == 4 and alpaca(dev, "GET", "tracking")
    assert abs(_ra_diff_arcsec(ra1, ra0) - abs(dx) * 1296000 / ppr) < 0.5 and track_hz > 0
    assert fw_dec.x == dec_x0 and fw_dec.obj.count == dec_obj0     # Dec clamped to the pulse
    assert abs(dec1 - dec0) * 3600 < 0.05
    assert abs((fw_ra.obj.count - obj0) - dx) <= track_hz * 40    # dx plus < 40 s of tracking


def test_a_sky_offset_moves_the_pointing_by_the_asked_ra_and_dec(st):
    dev = TelescopeDevice(st.mount)
    ra0, dec0 = _where(dev)
    alpaca(dev, "PUT", "action", Action="skyaxis:offset.sky", Parameters="45 -30")   # 3 s of RA, -30"
    _settle(st, dev)
    ra1, dec1 = _where(dev)
    assert abs(_ra_diff_arcsec(ra1, ra0) - 45) < 0.3
    assert abs((dec1 - dec0) * 3600 + 30) < 0.3


def test_offsets_are_refused_with_the_reason_and_nothing_moves(st):
    dev = TelescopeDevice(st.mount)
    fw = st.board.mount
    for bad in ("1.5 0", "1", "a b", "1 2 3"):
        with pytest.raises(E.InvalidValue, match="dX_ra dX_dec"):
            alpaca(dev, "PUT", "action", Action="skyaxis:offset.pulses", Parameters=bad)
    with pytest.raises(E.InvalidValue, match="10 degrees"):
        alpaca(dev, "PUT", "action", Action="skyaxis:offset.sky", Parameters="0 40000")
    # mid-slew: refused (the slew's landing would overwrite it)
    ra, dec = _where(dev)
    alpaca(dev, "PUT", "slewtocoordinatesasync", RightAscension=(ra + 0.1) % 24, Declination=dec)
    st.poll(0.3)
    assert alpaca(dev, "GET", "slewing")
    obj = fw.ra.obj.count
    with pytest.raises(E.InvalidOperation, match="not during a slew"):
        alpaca(dev, "PUT", "action", Action="skyaxis:offset.pulses", Parameters="1000 0")
    assert fw.ra.obj.count == obj
    _settle(st, dev, 400)
    # below the horizon: the host's limits refuse before the board is asked
    ppr = float(st.mount.refresh().dec.ppr)
    x = fw.dec.x
    with pytest.raises(E.InvalidValue):
        alpaca(dev, "PUT", "action", Action="skyaxis:offset.pulses", Parameters=f"0 {int(ppr * 0.45)}")
    st.poll(0.5)
    assert fw.dec.x == x and not alpaca(dev, "GET", "slewing")
    assert not math.isnan(_where(dev)[0])
