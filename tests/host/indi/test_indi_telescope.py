"""The native INDI face (host/indi/) end to end with INDI's own tools (Debian indi-bin): indi_getprop
and indi_setprop talk to the bridge's INDI server on the simulated mount in real time, as KStars/
Ekos or PHD2's INDI mount would, and indiserver chains it as a remote driver (skyaxis@HOST:PORT)
in a private network namespace (indiserver listens on every interface).

Asserts on the simulated mount: a goto is Busy then Ok and lands within 1"; a Sync during a slew
is refused with the domain's words and Alert; a timed guide pulse moves the guide counter by guide
rate x duration within one pulse; tracking, park and the pier side follow the mount."""

import math
import os
import subprocess

import netns
import pytest
from axis import codes as C
from hostutil import alpaca_stack, goto_miss_arcsec, wait
from indi_tools import IndiTools as Tools
from indi_tools import indi_mark

from host.indi.server import IndiServer

DEV = "skyaxis"


pytestmark = indi_mark("indi_getprop", "indi_setprop", "indiserver")


@pytest.fixture(scope="module")
def indi(tmp_path_factory):
    home = tmp_path_factory.mktemp("indi-home")
    with alpaca_stack(tmp_path_factory.mktemp("bridge"), seed=37) as (b, srv, mount, server, T):
        face = IndiServer(mount, port=0).start()
        tools = Tools(face.port, home)
        try:
            yield b, srv, mount, face, tools
        finally:
            face.stop()


def _connect(t):
    t.set(f"{DEV}.CONNECTION.CONNECT=On")
    assert wait(lambda: t.get(f"{DEV}.CONNECTION.CONNECT") == "On", 20, 0.2), "never connected"


def _settled(b, srv):
    with srv.lock:
        busy = (C.MODE_SLEWING, C.MODE_STOPPING)
        return b.mount.ra.mode not in busy and b.mount.dec.mode not in busy


def _lst_h(mount):
    return math.degrees(mount.astro.last_rad(mount.clock.utc())) / 15


def test_the_standard_telescope_vectors_are_offered_and_connect_works(indi):
    b, srv, mount, face, t = indi
    props = t.all(f"{DEV}.*.*")
    for name in ("CONNECTION.CONNECT", "EQUATORIAL_EOD_COORD.RA", "ON_COORD_SET.SYNC", "TELESCOPE_ABORT_MOTION.ABORT",
                 "TELESCOPE_TRACK_STATE.TRACK_ON", "TELESCOPE_TRACK_MODE.TRACK_KING",
                 "TELESCOPE_TRACK_RATE.TRACK_RATE_RA",
                 "TELESCOPE_MOTION_NS.MOTION_NORTH", "TELESCOPE_MOTION_WE.MOTION_EAST", "TELESCOPE_SLEW_RATE.SLEW_MAX",
                 "TELESCOPE_TIMED_GUIDE_NS.TIMED_GUIDE_N", "TELESCOPE_TIMED_GUIDE_WE.TIMED_GUIDE_W",
                 "GUIDE_RATE.GUIDE_RATE_WE", "TELESCOPE_PARK.PARK", "TELESCOPE_PARK_OPTION.PARK_CURRENT",
                 "TELESCOPE_PIER_SIDE.PIER_EAST", "HORIZONTAL_COORD.ALT", "TARGET_EOD_COORD.DEC", "TIME_UTC.UTC",
                 "GEOGRAPHIC_COORD.LAT", "TELESCOPE_INFO.TELESCOPE_APERTURE", "DRIVER_INFO.DRIVER_INTERFACE",
                 "SKYAXIS_STATUS.FAULTS", "SKYAXIS_HEALTH.ESTOP", "SKYAXIS_PAD_RATE.SLEW",
                 "TELESCOPE_PARK_POSITION.PARK_HA", "TELESCOPE_PARK_OPTION.PARK_DEFAULT", "SKYAXIS_PEC.LEARN",
                 "SKYAXIS_PEC_STATUS.MODEL", "SKYAXIS_POINTING.RMS", "SKYAXIS_POINTING_TERMS.TERMS",
                 "SKYAXIS_SYNC_MODE.ZERO", "SKYAXIS_POINTING_CLEAR.CLEAR", "SKYAXIS_LIMITS.MERIDIAN_PAST"):
        assert f"{DEV}.{name}" in props, name
    assert props[f"{DEV}.DRIVER_INFO.DRIVER_INTERFACE"] == "5"           # telescope | guider
    _connect(t)
    site = mount.astro.site
    assert abs(t.number(f"{DEV}.GEOGRAPHIC_COORD.LAT") - site.latitude_deg) < 1e-6
    assert abs(t.number(f"{DEV}.GEOGRAPHIC_COORD.LONG") - site.longitude_deg % 360) < 1e-6
    p = mount.pointing()
    ra = t.number(f"{DEV}.EQUATORIAL_EOD_COORD.RA")
    assert abs((ra - math.degrees(p.ra_app) / 15 + 12) % 24 - 12) * 54000 < 30     # a poll apart (15"/s)


def test_a_goto_is_busy_then_ok_and_lands_within_one_arcsec(indi):
    b, srv, mount, face, t = indi
    _connect(t)
    ra, dec = (_lst_h(mount) - 1.5) % 24, 38.5          # 22 deg of RA: a slew of ~25 s
    t.set(f"{DEV}.ON_COORD_SET.TRACK=On")
    t.set(f"{DEV}.EQUATORIAL_EOD_COORD.RA={ra!r};DEC={dec!r}")
    assert wait(lambda: t.get(f"{DEV}.EQUATORIAL_EOD_COORD._STATE") == "Busy", 5, 0.1), "never Busy"
    # a Sync while it slews: refused with the domain's reason, the vector Alert (each
    # indi_setprop is its own connection: the switch is seen set before the place is sent, as a
    # client sees it, or the place could overtake it)
    t.set(f"{DEV}.ON_COORD_SET.SYNC=On")
    assert wait(lambda: t.get(f"{DEV}.ON_COORD_SET.SYNC") == "On", 5, 0.1)
    assert mount.state().slewing
    t.set(f"{DEV}.EQUATORIAL_EOD_COORD.RA={ra!r};DEC={dec!r}")
    assert wait(lambda: t.get(f"{DEV}.EQUATORIAL_EOD_COORD._STATE") == "Alert", 5, 0.1), "a Sync mid-slew accepted"
    assert mount.state().slewing                                    # still the goto's
    t.set(f"{DEV}.ON_COORD_SET.TRACK=On")
    assert wait(lambda: t.get(f"{DEV}.ON_COORD_SET.TRACK") == "On", 5, 0.1)
    t.set(f"{DEV}.EQUATORIAL_EOD_COORD.RA={ra!r};DEC={dec!r}")     # asked again: accepted, the Alert goes
    assert wait(lambda: t.get(f"{DEV}.EQUATORIAL_EOD_COORD._STATE") == "Ok", 90, 0.3), "never Ok"
    assert wait(lambda: _settled(b, srv), 10)
    d_ra, d_dec = goto_miss_arcsec(mount, ra, dec)
    print(f"\nINDI goto landed {d_ra:+.3f}\" in RA (on the sky), {d_dec:+.3f}\" in Dec")
    assert abs(d_ra) <= 1.0 and abs(d_dec) <= 1.0
    assert t.get(f"{DEV}.TELESCOPE_TRACK_STATE.TRACK_ON") == "On"
    assert abs(t.number(f"{DEV}.TARGET_EOD_COORD.DEC") - dec) < 1e-6
    side = "PIER_WEST" if mount.state().pier_side == 1 else "PIER_EAST"
    assert t.get(f"{DEV}.TELESCOPE_PIER_SIDE.{side}") == "On"


def test_a_timed_guide_pulse_moves_guide_rate_times_duration(indi):
    b, srv, mount, face, t = indi
    _connect(t)
    assert wait(lambda: _settled(b, srv), 90)
    if not mount.fresh().ra.tracking:
        t.set(f"{DEV}.TELESCOPE_TRACK_STATE.TRACK_ON=On")
        assert wait(lambda: _settled(b, srv) and mount.fresh(0).ra.mode == C.MODE_TRACKING, 30)
    # each direction: its axis's guide counter moves by guide rate x duration, the sign its own
    # (W: RA axis plus, E: minus; N: Dec axis plus, S: minus - the pier side as the mount stands)
    flip = -1 if mount.state().pier_side == 1 else 1
    for vec, member, ms, axis, sign in (("WE", "W", 800, "ra", 1), ("WE", "E", 600, "ra", -1),
                                        ("NS", "N", 700, "dec", flip), ("NS", "S", 500, "dec", -flip)):
        other = {"W": "E", "E": "W", "N": "S", "S": "N"}[member]
        with srv.lock:
            ax = getattr(b.mount, axis)
            g = ax.guide
            g0, rate = ax.guide_count(), g.rate_hz + g.rate_frac / g.rate_den
        t.set(f"{DEV}.TELESCOPE_TIMED_GUIDE_{vec}.TIMED_GUIDE_{member};TIMED_GUIDE_{other}={ms};0")
        assert wait(lambda: t.get(f"{DEV}.TELESCOPE_TIMED_GUIDE_{vec}._STATE") == "Ok", 10, 0.1)
        assert wait(lambda: not mount.is_pulse_guiding(), 5, 0.05)
        with srv.lock:
            moved = getattr(b.mount, axis).guide_count() - g0
        print(f"\nINDI TIMED_GUIDE_{member} {ms} ms: {axis} guide counter {moved:+d} pulses "
              f"(want {sign * rate * ms / 1000:+.2f})")
        assert abs(moved - sign * rate * ms / 1000) <= 1.0, member
    # a bad one: both directions at once, refused with the reason
    t.set(f"{DEV}.TELESCOPE_TIMED_GUIDE_WE.TIMED_GUIDE_W;TIMED_GUIDE_E=100;100")
    assert wait(lambda: t.get(f"{DEV}.TELESCOPE_TIMED_GUIDE_WE._STATE") == "Alert", 5, 0.1)


def test_tracking_park_and_the_hand_pad_rate_follow_the_mount(indi):
    b, srv, mount, face, t = indi
    _connect(t)
    assert wait(lambda: _settled(b, srv), 90)
    t.set(f"{DEV}.TELESCOPE_SLEW_RATE.SLEW_MAX=On")                  # the hand pad's rate too
    assert wait(lambda: mount.state().pad_rate == "slew", 5, 0.1)
    assert wait(lambda: t.get(f"{DEV}.SKYAXIS_PAD_RATE.SLEW") == "On", 5, 0.2)
    t.set(f"{DEV}.TELESCOPE_TRACK_MODE.TRACK_LUNAR=On")
    assert wait(lambda: mount.state().tracking_rate == 1, 5, 0.1)
    t.set(f"{DEV}.TELESCOPE_TRACK_MODE.TRACK_SIDEREAL=On")
    # PEC playback with no model learned: refused with the domain's words, Alert
    t.set(f"{DEV}.PEC.PEC ON=On")
    assert wait(lambda: t.get(f"{DEV}.PEC._STATE") == "Alert", 5, 0.1) and t.get(f"{DEV}.PEC.PEC OFF") == "On"
    # a park position near where it points (a short park), as Ekos's mount tab writes it
    pt = mount.pointing()
    ha_h = ((math.degrees(pt.ha) + 180) % 360 - 180) / 15 + 0.2
    dec = math.degrees(pt.dec) + 3.0
    t.set(f"{DEV}.TELESCOPE_PARK_POSITION.PARK_HA;PARK_DEC={ha_h!r};{dec!r}")
    assert wait(lambda: abs(t.number(f"{DEV}.TELESCOPE_PARK_POSITION.PARK_DEC") - dec) < 1e-5, 5, 0.1)
    t.set(f"{DEV}.TELESCOPE_PARK.PARK=On")
    assert wait(lambda: t.get(f"{DEV}.TELESCOPE_PARK._STATE") == "Busy", 5, 0.1)
    assert wait(lambda: t.get(f"{DEV}.TELESCOPE_PARK.PARK") == "On" and
                t.get(f"{DEV}.TELESCOPE_PARK._STATE") == "Ok", 180, 0.5), "never parked"
    assert mount.state().at_park
    pt = mount.pointing()
    miss_ha = (((math.degrees(pt.ha) + 180) % 360 - 180) / 15 - ha_h) * 54000 * math.cos(pt.dec)
    miss_dec = (math.degrees(pt.dec) - dec) * 3600
    print(f"\nINDI park position: parked {miss_ha:+.3f}\" (HA, on the sky), {miss_dec:+.3f}\" (Dec) from it")
    assert abs(miss_ha) < 1.0 and abs(miss_dec) < 1.0
    t.set(f"{DEV}.EQUATORIAL_EOD_COORD.RA=3;DEC=20")                 # parked: refused, the reason shown
    assert wait(lambda: t.get(f"{DEV}.EQUATORIAL_EOD_COORD._STATE") == "Alert", 5, 0.1)
    t.set(f"{DEV}.TELESCOPE_PARK.UNPARK=On")
    assert wait(lambda: t.get(f"{DEV}.TELESCOPE_PARK.UNPARK") == "On", 30, 0.3)
    # PEC recording (refused until it tracks), the pointing model's Sync mode and the limits over the wire
    if not mount.state().tracking:
        t.set(f"{DEV}.SKYAXIS_PEC.RECORD_START=On")
        assert wait(lambda: t.get(f"{DEV}.SKYAXIS_PEC._STATE") == "Alert", 5, 0.1)
        t.set(f"{DEV}.TELESCOPE_TRACK_STATE.TRACK_ON=On")
        assert wait(lambda: mount.state().tracking, 20, 0.1)
    t.set(f"{DEV}.SKYAXIS_PEC.RECORD_START=On")
    assert wait(lambda: t.get(f"{DEV}.SKYAXIS_PEC_STATUS.RECORDING") == "yes", 5,
                0.1) and mount.state().pec["recording"]
    t.set(f"{DEV}.SKYAXIS_PEC.RECORD_STOP=On")
    assert wait(lambda: t.get(f"{DEV}.SKYAXIS_PEC_STATUS.RECORDING") == "no", 5, 0.1)
    t.set(f"{DEV}.SKYAXIS_SYNC_MODE.ZERO=On")
    assert wait(lambda: mount.state().pointing_model["sync_mode"] == "zero", 5, 0.1)
    t.set(f"{DEV}.SKYAXIS_SYNC_MODE.MODEL=On")
    assert wait(lambda: mount.state().pointing_model["sync_mode"] == "model", 5, 0.1)
    assert t.get(f"{DEV}.SKYAXIS_LIMITS.MIN_ALT") == f"{mount.limits.min_alt_deg:g}"


def test_indiserver_chains_it_as_a_remote_driver(tmp_path_factory):
    """indiserver skyaxis@127.0.0.1:PORT: a client of indiserver sees the mount and moves it."""
    if not netns.available():
        pytest.skip("no private network namespace here (needs root, unshare, nsenter, ip)")
    home = tmp_path_factory.mktemp("indi-chain")
    with alpaca_stack(tmp_path_factory.mktemp("bridge-chain"), seed=38) as (b, srv, mount, server, T):
        net = netns.PrivateNet()
        face = IndiServer(mount, host="127.0.0.1", port=7625, sock=net.socket()).start()
        log = open(home / "indiserver.log", "w")
        proc = net.popen(["indiserver", "-p", "7624", f"{DEV}@127.0.0.1:7625"], env=dict(os.environ, HOME=str(home)),
                         stdout=log, stderr=subprocess.STDOUT)
        t = Tools(7624, home, run=net.run)
        try:
            assert wait(lambda: t.get(f"{DEV}.CONNECTION.CONNECT") is not None, 20, 0.3), \
                "indiserver did not offer the chained device"
            t.set(f"{DEV}.CONNECTION.CONNECT=On")
            assert wait(lambda: t.get(f"{DEV}.CONNECTION.CONNECT") == "On", 10, 0.2)
            t.set(f"{DEV}.TELESCOPE_TRACK_STATE.TRACK_ON=On")
            assert wait(lambda: mount.state().tracking, 10, 0.2)
            assert wait(lambda: t.get(f"{DEV}.TELESCOPE_TRACK_STATE.TRACK_ON") == "On", 10, 0.2)
            dec = t.number(f"{DEV}.EQUATORIAL_EOD_COORD.DEC")
            assert abs(dec - math.degrees(mount.pointing().dec_app)) < 0.01
        finally:
            proc.kill()
            proc.wait()
            face.stop()
            net.close()
