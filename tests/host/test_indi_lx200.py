"""End to end with INDI's own LX200 driver (Debian indi-bin): indiserver runs
indi_lx200generic ("Standard LX200") in a private network namespace (indiserver
listens on all interfaces), the bridge's LX200 server listens inside that
namespace, and indi_setprop / indi_getprop drive it exactly as KStars/Ekos or
PHD2-through-INDI would.  Asserts on the simulated mount: a goto lands within
1", a sync moves the reported position by what was asked, an abort stops the
axes, and a timed guide pulse (with the driver's pulse-command switch set off
then on, so ``:Mg`` is really used) moves the axis by guide rate x duration
within one pulse.  The same driver also connects over a serial pseudo-terminal.
"""

import datetime as dt
import math
import os
import subprocess
import time

import netns
import pytest
from axis import codes as C
from hostutil import alpaca_stack, goto_miss_arcsec, wait
from indi_tools import IndiTools, indi_mark

from host.lx200.server import Lx200SerialServer, Lx200Server

DEV = "Standard LX200"


pytestmark = indi_mark("indiserver", "indi_lx200generic", "indi_getprop", "indi_setprop", need_netns=True)


def Indi(net, port, home):
    return IndiTools(port, home, run=net.run)


def start_indiserver(net, port, home, driver="indi_lx200generic"):
    log = open(home / f"indiserver-{port}.log", "w")
    proc = net.popen(["indiserver", "-p", str(port), driver], env=dict(os.environ, HOME=str(home)),
                     stdout=log, stderr=subprocess.STDOUT)
    indi = Indi(net, port, home)
    assert wait(lambda: indi.get(f"{DEV}.CONNECTION.CONNECT") is not None, 20, 0.2), \
        "indiserver did not offer the driver"
    return proc, indi


@pytest.fixture(scope="module")
def indi_tcp(tmp_path_factory):
    home = tmp_path_factory.mktemp("indi-home")
    with alpaca_stack(tmp_path_factory.mktemp("bridge"), seed=61) as (b, srv, mount, server, T):
        net = netns.PrivateNet()
        lxs = Lx200Server(mount, host="127.0.0.1", port=4030, sock=net.socket()).start()
        proc, indi = start_indiserver(net, 7624, home)
        try:
            indi.set(f"{DEV}.CONNECTION_MODE.CONNECTION_TCP=On")
            indi.set(f"{DEV}.DEVICE_ADDRESS.ADDRESS=127.0.0.1;PORT=4030")
            indi.set(f"{DEV}.CONNECTION.CONNECT=On")
            assert wait(lambda: indi.get(f"{DEV}.CONNECTION.CONNECT") == "On"
                        and (indi.number(f"{DEV}.EQUATORIAL_EOD_COORD.DEC") or 0) != 0, 20, 0.2)
            yield b, srv, mount, indi
        finally:
            proc.kill()
            proc.wait()
            lxs.stop()
            net.close()


def _lst_h(mount):
    return math.degrees(mount.astro.last_rad(dt.datetime.now(dt.UTC))) / 15


def _settled(b, srv):
    with srv.lock:
        busy = (C.MODE_SLEWING, C.MODE_STOPPING)
        return b.mount.ra.mode not in busy and b.mount.dec.mode not in busy


def _goto(indi, ra_h, dec_deg, timeout_s=60):
    indi.set(f"{DEV}.ON_COORD_SET.TRACK=On")
    indi.set(f"{DEV}.EQUATORIAL_EOD_COORD.RA={ra_h!r};DEC={dec_deg!r}")
    assert wait(lambda: indi.get(f"{DEV}.EQUATORIAL_EOD_COORD._STATE") == "Ok", timeout_s, 0.3), \
        "INDI never reported the goto done"


def test_connect_reads_site_and_position(indi_tcp):
    b, srv, mount, indi = indi_tcp
    site = mount.astro.site
    lat = indi.number(f"{DEV}.GEOGRAPHIC_COORD.LAT")
    lon = indi.number(f"{DEV}.GEOGRAPHIC_COORD.LONG")
    assert abs(lat - site.latitude_deg) <= 1 / 60              # :Gt# has 1' resolution
    print(f"\nINDI site: lat {lat:.4f}, long {lon:.4f} (bridge: {site.latitude_deg:.4f}, {site.longitude_deg:.4f})")
    assert abs(lon - site.longitude_deg) <= 1 / 60   # +34.02 east, not -325.98: :Gg# is signed west-positive
    ra = indi.number(f"{DEV}.EQUATORIAL_EOD_COORD.RA")
    p = mount.pointing()
    assert abs((ra - math.degrees(p.ra_app) / 15 + 12) % 24 - 12) * 3600 <= 2.0   # 1 s display + poll


def test_goto_lands_within_one_arcsec(indi_tcp):
    b, srv, mount, indi = indi_tcp
    # A target INDI's :Sr/:Sd formats carry exactly (whole seconds of RA, whole arcseconds).
    ra = round((_lst_h(mount) - 0.4) * 16) / 16 % 24           # a multiple of 3m45s
    dec = 42.25
    _goto(indi, ra, dec)
    assert wait(lambda: _settled(b, srv), 10)
    d_ra, d_dec = goto_miss_arcsec(mount, ra, dec)
    print(f"\nINDI goto landed {d_ra:+.3f}\" in RA (on the sky), {d_dec:+.3f}\" in Dec")
    assert abs(d_ra) <= 1.0 and abs(d_dec) <= 1.0


def test_sync_shifts_the_reported_position(indi_tcp):
    b, srv, mount, indi = indi_tcp
    ra = round((_lst_h(mount) - 0.6) * 16) / 16 % 24
    _goto(indi, ra, 40.0)
    assert wait(lambda: _settled(b, srv), 10)
    with srv.lock:
        x_before = b.mount.dec.x
    indi.set(f"{DEV}.ON_COORD_SET.SYNC=On")
    indi.set(f"{DEV}.EQUATORIAL_EOD_COORD.RA={ra!r};DEC={40.0 + 30 / 3600!r}")   # "we are 30\" further north"
    assert wait(lambda: abs(math.degrees(mount.pointing(mount.refresh()).dec_app) - (40 + 30 / 3600))
                * 3600 <= 1.0, 10)
    with srv.lock:
        assert abs(b.mount.dec.x - x_before) <= 2          # a sync moves the model, not the telescope
    dec_indi = indi.number(f"{DEV}.EQUATORIAL_EOD_COORD.DEC")
    assert wait(lambda: abs(indi.number(f"{DEV}.EQUATORIAL_EOD_COORD.DEC") - (40 + 30 / 3600)) * 3600 <= 1.5,
                5, 0.3), dec_indi
    indi.set(f"{DEV}.ON_COORD_SET.TRACK=On")


def test_abort_stops_a_slew(indi_tcp):
    b, srv, mount, indi = indi_tcp
    ra = round((_lst_h(mount) - 1.0) * 16) / 16 % 24
    indi.set(f"{DEV}.ON_COORD_SET.TRACK=On")
    start_dec = math.degrees(mount.pointing().dec_app)
    target_dec = 10.0 if start_dec > 30 else 60.0
    indi.set(f"{DEV}.EQUATORIAL_EOD_COORD.RA={ra!r};DEC={target_dec!r}")
    assert wait(lambda: not _settled(b, srv), 5)
    time.sleep(1.0)
    indi.set(f"{DEV}.TELESCOPE_ABORT_MOTION.ABORT=On")
    assert wait(lambda: _settled(b, srv), 10), "the axes did not stop after ABORT"
    with srv.lock:
        assert b.mount.ra.mode == C.MODE_TRACKING     # an abort stops the slew, not the tracking
    assert abs(math.degrees(mount.pointing().dec_app) - target_dec) > 5
    assert wait(lambda: indi.get(f"{DEV}.EQUATORIAL_EOD_COORD._STATE") in ("Idle", "Ok", "Alert"), 5, 0.3)


def _guide_pulses(axis, ms):
    g = axis.guide
    return (g.rate_hz * g.rate_den + g.rate_frac) * ms / (1000 * g.rate_den)


@pytest.mark.parametrize("direction,prop,axis_name,sign", [
    ("N", "TELESCOPE_TIMED_GUIDE_NS.TIMED_GUIDE_N", "dec", 1),
    ("S", "TELESCOPE_TIMED_GUIDE_NS.TIMED_GUIDE_S", "dec", -1),
    ("W", "TELESCOPE_TIMED_GUIDE_WE.TIMED_GUIDE_W", "ra", 1),
    ("E", "TELESCOPE_TIMED_GUIDE_WE.TIMED_GUIDE_E", "ra", -1),
])
def test_timed_guide_pulses_use_mg(indi_tcp, direction, prop, axis_name, sign):
    b, srv, mount, indi = indi_tcp
    assert wait(lambda: _settled(b, srv), 30)
    if not mount.fresh().ra.tracking:          # on its own (a worker's fresh stack): guiding needs tracking
        mount.set_tracking(True)
        assert wait(lambda: _settled(b, srv) and mount.fresh(0).ra.mode == C.MODE_TRACKING, 30)
    indi.set(f"{DEV}.Use Pulse Cmd.Off=On")
    indi.set(f"{DEV}.Use Pulse Cmd.On=On")
    assert indi.get(f"{DEV}.Use Pulse Cmd.On") == "On"
    with srv.lock:
        ax = getattr(b.mount, axis_name)
        g0, p0, x0 = ax.guide.nco.count, ax.guide.pulses_total, ax.x
    if axis_name == "dec" and mount.pointing().side == 1:
        sign = -sign                           # pier west: sky north is Dec-axis minus
    ms = 1000
    indi.set(f"{DEV}.{prop}={ms}")
    assert wait(lambda: ax.guide.remaining_us == 0 and ax.guide.pulses_total > p0, 5)
    time.sleep(0.5)
    with srv.lock:
        dg, n, dx = ax.guide.nco.count - g0, ax.guide.pulses_total - p0, ax.x - x0
    expect = sign * _guide_pulses(ax, ms)
    print(f"\nINDI guide {direction} {ms} ms: {dg} pulses of {expect:+.2f} expected; axis moved {dx}")
    assert n == 1                              # one :Mg pulse, not a :Mn/:Qn move
    assert abs(dg - expect) <= 1
    if axis_name == "dec":                     # Dec does not track: the machine counter follows exactly
        assert abs(dx - expect) <= 1


def test_serial_pty_connection(tmp_path_factory):
    home = tmp_path_factory.mktemp("indi-serial-home")
    with alpaca_stack(tmp_path_factory.mktemp("bridge-serial"), seed=62) as (b, srv, mount, server, T):
        mount.connect()
        net = netns.PrivateNet()
        line = Lx200SerialServer(mount).start()
        proc, indi = start_indiserver(net, 7625, home)
        try:
            indi.set(f"{DEV}.DEVICE_AUTO_SEARCH.INDI_DISABLED=On")
            indi.set(f"{DEV}.DEVICE_PORT.PORT={line.path}")
            indi.set(f"{DEV}.CONNECTION.CONNECT=On")
            assert wait(lambda: indi.get(f"{DEV}.CONNECTION.CONNECT") == "On", 20, 0.3)
            assert wait(lambda: (indi.number(f"{DEV}.EQUATORIAL_EOD_COORD.DEC") or 0) != 0, 10, 0.3)
            dec = indi.number(f"{DEV}.EQUATORIAL_EOD_COORD.DEC")
            assert abs(dec - math.degrees(mount.pointing().dec_app)) * 3600 <= 1.5
        finally:
            proc.kill()
            proc.wait()
            line.stop()
            net.close()
