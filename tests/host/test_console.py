"""The web console's server side: what a typed target means, frames made without the link, the
event stream's rate, and the console's paths (the page itself: test_console_browser.py)."""

import datetime as dt
import http.client
import json
import math
import time

import pytest
from hostutil import alpaca_stack, wait

from host.console import catalog
from host.console.snapshot import snapshot

WHEN = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)
VEGA_J2000 = "18 36 56.33635 +38 47 01.2802"        # Hipparcos (ICRS) at J2000
VEGA_PM_MAS_YR = (200.94, 286.23)                    # mu_alpha* and mu_delta


def test_names_numbers_and_coordinates_resolve_to_the_apparent_place_of_date():
    vega = catalog.resolve("Vega", WHEN)
    assert catalog.resolve(" vEgA ", WHEN) == vega
    assert catalog.resolve("HIP 91262", WHEN)["ra_h"] == vega["ra_h"]
    # typed J2000 catalogue place: the same star without its 27 years of proper motion
    typed = catalog.resolve(VEGA_J2000, WHEN)
    years = (WHEN - dt.datetime(2000, 1, 1, 12, tzinfo=dt.UTC)).days / 365.25
    d_dec = (vega["dec_deg"] - typed["dec_deg"]) * 3600
    d_ra = (vega["ra_h"] - typed["ra_h"]) * 15 * 3600 * math.cos(math.radians(vega["dec_deg"]))
    assert d_dec == pytest.approx(VEGA_PM_MAS_YR[1] / 1000 * years, abs=0.3)
    assert d_ra == pytest.approx(VEGA_PM_MAS_YR[0] / 1000 * years, abs=0.3)
    # J2000 -> of date is precession-nutation-aberration: compare with astropy's apparent (TETE) frame
    from astropy.coordinates import TETE, SkyCoord
    from astropy.time import Time
    c = SkyCoord("18h36m56.33635s", "+38d47m01.2802s", frame="icrs").transform_to(TETE(obstime=Time(WHEN)))
    assert typed["ra_h"] * 15 == pytest.approx(c.ra.deg, abs=0.05 / 3600)
    assert typed["dec_deg"] == pytest.approx(c.dec.deg, abs=0.05 / 3600)
    # every spelling of one place is that place
    for text in ("18h36m56.33635s +38d47m01.2802s", "18:36:56.33635, 38:47:01.2802", "18.6156489861 38.7836889444"):
        r = catalog.resolve(text, WHEN)
        assert r["ra_h"] == pytest.approx(typed["ra_h"], abs=1e-7) and r["dec_deg"] == pytest.approx(
            typed["dec_deg"], abs=1e-6
        )
    # JNow is taken as given; out-of-range numbers pass to the telescope unchanged, for it to refuse
    assert catalog.resolve("12 30 00 -05 30", WHEN, "JNow")["dec_deg"] == pytest.approx(-5.5)
    assert catalog.resolve("12 00 00 +95 00 00", WHEN)["dec_deg"] == 95.0


@pytest.mark.parametrize("text, message", [
    ("Vgea", "did you mean Vega"),
    ("", "no target"),
    ("Betelgeuze Prime", "no star named"),
    ("18 36 56 38 47", "cannot tell RA from Dec"),
    ("18 61 00 +10", "below 60"),
    ("18h36m +3x", "is not a number"),
    ("HIP 999999", "not in the Hipparcos catalogue"),
])
def test_a_target_that_means_nothing_says_why(text, message):
    with pytest.raises(ValueError, match=message):
        catalog.resolve(text, WHEN)


def test_bright_stars_of_date():
    stars = catalog.bright_stars(WHEN, 5.0)
    assert 1300 < len(stars) < 1700 and all(s[2] <= 5.0 for s in stars)       # (rounded to 0.01)
    assert stars[0][3] == "Sirius" and [s[2] for s in stars] == sorted(s[2] for s in stars)
    vega = next(s for s in stars if s[3] == "Vega")
    r = catalog.resolve("Vega", WHEN)
    assert vega[0] == pytest.approx(r["ra_h"], abs=1e-5) and vega[1] == pytest.approx(r["dec_deg"], abs=1e-4)


def _get(port, path, method="GET"):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    c.request(method, path)
    r = c.getresponse()
    body = r.read()
    c.close()
    return r.status, r.getheader("Content-Type"), body


def test_frames_come_from_the_last_read_without_the_link_and_stream_at_the_rate(tmp_path):
    with alpaca_stack(tmp_path, speed=1.0, console_hz=10) as (b, srv, mount, server, T):
        assert snapshot(mount)["connected"] is False
        T.Connected = True
        T.Tracking = True
        assert wait(lambda: mount.fresh().ra.mode_name == "tracking", 5)
        # a frame never touches the board nor waits for the domain: every link call would be
        # counted here, and the domain's lock is held by another thread meanwhile
        import threading
        held, release = threading.Event(), threading.Event()

        def hold():
            with mount.lock:
                held.set()
                release.wait(10)
        holder = threading.Thread(target=hold)
        holder.start()
        assert held.wait(5)                # the poller is held off from here: only frames could call
        calls = []
        real = mount.link.t.transact
        mount.link.t.transact = lambda *a, **k: calls.append(a[0]) or real(*a, **k)
        try:
            frames = [snapshot(mount, k) for k in range(20)]
        finally:
            mount.link.t.transact = real
            release.set()
            holder.join(5)
        assert calls == []
        f = frames[-1]
        ra, dec = T.RightAscension, T.Declination
        assert f["ra_h"] == pytest.approx(ra, abs=1.0 / 54000) and f["dec_deg"] == pytest.approx(dec, abs=1 / 3600)
        assert f["axes"][0]["mode"] == "tracking" and f["pier_side"] in ("east", "west")
        assert f["lst_h"] == pytest.approx(T.SiderealTime, abs=2 / 3600)
        assert f["time_offset_ms"] is not None and f["faults"] == []
        # three pages at once: each gets every frame at 10 Hz (>= 5 Hz asked), numbered in order
        conns = []
        for _ in range(3):
            c = http.client.HTTPConnection("127.0.0.1", server.port, timeout=5)
            c.request("GET", "/console/events")
            r = c.getresponse()
            assert r.status == 200 and r.getheader("Content-Type") == "text/event-stream"
            conns.append(r)
        seqs = [[] for _ in conns]
        t_end = time.monotonic() + 3.0
        import threading

        def read(r, out):
            while time.monotonic() < t_end:
                line = r.fp.readline()
                if line.startswith(b"data: "):
                    out.append(json.loads(line[6:])["seq"])
        th = [threading.Thread(target=read, args=(r, s)) for r, s in zip(conns, seqs)]
        for t in th:
            t.start()
        for t in th:
            t.join(10)
        for s in seqs:
            assert len(s) >= 15, len(s)
            assert s == sorted(s) and len(set(s)) == len(s)
        for r in conns:
            r.close()
        assert wait(lambda: server.web.publisher.clients == 0, 5)     # closed pages are let go


def test_console_paths_and_refusals(tmp_path):
    with alpaca_stack(tmp_path, speed=1.0, console_hz=5) as (b, srv, mount, server, T):
        p = server.port
        st, ct, body = _get(p, "/")
        assert st == 302
        st, ct, body = _get(p, "/console/")
        assert st == 200 and ct.startswith("text/html") and b"importmap" in body
        st, ct, body = _get(p, "/console/static/console.js")
        assert st == 200 and ct.startswith("text/javascript")
        st, ct, body = _get(p, "/console/vendor/three/build/three.module.js")
        assert st == 200 and b"three.core.js" in body
        st, ct, body = _get(p, "/console/vendor/three/addons/controls/OrbitControls.js")
        assert st == 200 and b"OrbitControls" in body
        for bad in ("/console/static/../app.py", "/console/static/../../mount/model.py",
                    "/console/vendor/three/build/../package.json", "/console/vendor/elsewhere/x.js",
                    "/console/nothing"):
            assert _get(p, bad)[0] == 404, bad
        assert _get(p, "/console/", "PUT")[0] == 405
        st, ct, body = _get(p, "/console/api/resolve?q=Vgea")
        assert st == 400 and "did you mean Vega" in json.loads(body)["error"]
        st, ct, body = _get(p, "/console/api/resolve?q=Vega&equinox=B1950")
        assert st == 400 and "J2000 or JNow" in json.loads(body)["error"]
        st, ct, body = _get(p, "/console/api/stars?mag=11")
        assert st == 400 and "out of range" in json.loads(body)["error"]
        st, ct, body = _get(p, "/console/api/stars?mag=2")
        assert st == 200 and 40 < len(json.loads(body)["stars"]) < 60
        st, ct, body = _get(p, "/console/api/nothing")
        assert st == 404 and "config, stars, resolve, ephemeris" in json.loads(body)["error"]
        st, ct, body = _get(p, "/console/api/config")
        assert json.loads(body)["telescope"] == "/api/v1/telescope/0"
        # the Alpaca face is unchanged beside it
        assert _get(p, "/management/apiversions")[0] == 200 and _get(p, "/api/v1/telescope/0/nothing")[0] == 400


def test_faults_an_observer_must_see():
    """Latched faults and limits with their reasons, drive alarms, a limit that stopped tracking
    and a restart being recovered, named per axis (alt-az: azimuth and altitude)."""
    from types import SimpleNamespace as NS

    from axis import codes as C

    from host.mount.state import faults

    def axis(mode, reason=0, alarm=False):
        return NS(mode=mode, reason=reason, drive_alarm=alarm, mode_name=C.MODE_NAMES[mode],
                  reason_name=C.REASON_NAMES[reason])
    def mount(altaz=False, limit_latched=None, recovering=None, health=None, interrupted=None):
        return NS(
            axes=NS(axis_names=("azimuth", "altitude") if altaz else ("RA", "Dec")),
            limits_watch=NS(latched=limit_latched),
            recovery=NS(step=recovering),
            poller=NS(health=health or good),
            motion=NS(interrupted=interrupted),
        )
    good = NS(state="ok")
    io = dict(inputs_unreachable=False, input_state=0)   # the ST-4 port and hand pad answer
    quiet = mount()
    ok = NS(ra=axis(C.MODE_TRACKING), dec=axis(C.MODE_TRACKING), estop=False, estop_open=False, **io)
    assert faults(quiet, ok) == ()
    bad = NS(ra=axis(C.MODE_FAULT, C.REASON_DRIVE_ALARM, alarm=True), dec=axis(C.MODE_LIMIT, C.REASON_SWITCH_POS),
             estop=False, estop_open=False, **io)
    out = faults(mount(limit_latched="horizon at az 120", recovering="calibrating"), bad)
    assert out[0] == f"RA axis fault: {C.REASON_NAMES[C.REASON_DRIVE_ALARM]}" and out[1] == "RA drive alarm"
    assert out[2] == f"Dec axis limit: {C.REASON_NAMES[C.REASON_SWITCH_POS]}"
    assert "horizon at az 120" in out[3] and "calibrating" in out[4] and len(out) == 5
    assert faults(mount(altaz=True), bad)[0].startswith("azimuth axis fault")
    # the emergency stop comes first, and says what the operator must do next
    stopped = NS(
        ra=axis(C.MODE_LIMIT, C.REASON_ESTOP), dec=axis(C.MODE_LIMIT, C.REASON_ESTOP), estop=True, estop_open=True, **io
    )
    out = faults(quiet, stopped)
    assert out[0] == "EMERGENCY STOP latched - the loop is open" and "emergency stop" in out[1].lower()
    stopped.estop_open = False
    assert "clear it" in faults(quiet, stopped)[0]
    assert faults(quiet, NS(ra=ok.ra, dec=ok.dec, estop=False, estop_open=True, **io)) == ("EMERGENCY STOP loop open",)
    # the operator inputs' expander silent: named, only where one is fitted
    lost = NS(ra=ok.ra, dec=ok.dec, estop=False, estop_open=False, inputs_unreachable=True, input_state=256)
    assert faults(quiet, lost) == ("the ST-4 port and hand pad do not answer (their I/O expander on I2C1: "
                                   "docs/wiring.md)",)
    lost.input_state = 0
    assert faults(quiet, lost) == ()
    down = NS(state="down", since_utc="2026-12-13T20:00:00", last_error="LinkDown: board 1 silent")
    out = faults(mount(health=down, interrupted="the slew was interrupted: the board restarted"), ok)
    assert out[0].startswith("board link down since 2026-12-13T20:00:00: LinkDown") and "interrupted" in out[1]
