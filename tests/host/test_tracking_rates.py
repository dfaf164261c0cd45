"""Refraction-compensated tracking on the virtual board against the true sky.

A star low in the west: its refraction grows as it sets, so an axis tracking at
the sidereal rate drifts off it by a few hundredths of an arcsecond per second.
With the corrected rates (host/mount/tracking.py) the drift must vanish.
The drift is measured from the board's true axis angles at the simulated
instant (sim/sky.py), so the bridge's clock and the link's latency play no part; the bridge and
the board run in virtual time (sim/vstack.py).
"""

import datetime as dt
import math

import erfa
import pytest
from axis import codes as C
from hostutil import fast_board

from host.astro.astrometry import Site
from host.mount import tracking
from host.pointing.model import PointingModel
from sim.sky import AS2R, MountErrors, Sky, board_axes
from sim.vstack import vstack

UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)


def test_tracking_follows_the_refracted_path(tmp_path):
    vs = vstack(tmp_path, board=fast_board(seed=6), utc0=UTC0, site=Site(), time_check_s=0,
                track_correction="off")
    m = vs.mount
    site = Site()
    sky = Sky(site, MountErrors.none())
    m.set_tracking(True)
    lat = math.radians(site.latitude_deg)
    ha, dec = erfa.ae2hd(math.radians(250), math.radians(18), lat)
    ra, de = m.astro.observed_hd_to_apparent(float(ha), float(dec), m.clock.now())
    m.slew_to_apparent(math.degrees(ra) / 15, math.degrees(de))
    assert vs.until(lambda: m.motion.live_intent() is None and m.fresh(0).ra.mode == C.MODE_TRACKING, 720)

    def error_vec():
        a, t_s = board_axes(vs.board), vs.sim_s()
        tr, td = sky.tube_apparent(*a, m.clock.now())
        return ((tr - ra) * math.cos(de) / AS2R, (td - de) / AS2R), t_s

    def drift(seconds):
        (x0, y0), t0 = error_vec()
        assert vs.until(lambda: vs.sim_s() - t0 >= seconds, seconds + 30)
        (x1, y1), t1 = error_vec()
        return math.hypot(x1 - x0, y1 - y0) / (t1 - t0)

    off = drift(80)
    with m.lock:
        m.rates.correction = "refraction"
        assert m.rates.corrected_apply(m.refresh())
        m.rates.apply()
    on = drift(80)
    import json
    import os
    out = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                       "build", "artifacts")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "tracking_rates.json"), "w") as f:
        json.dump({"star_alt_deg": 18, "drift_sidereal_arcsec_s": off, "drift_corrected_arcsec_s": on}, f)
    assert off > 0.01, off                  # arcsec/s: sidereal tracking leaves the setting star
    assert on < 0.1 * off, (on, off)


def test_corrected_rates_reproduce_king_high_up_and_depart_from_it_low_down():
    """King's constant rate (15.0369"/s) is the refraction-corrected rate high in the sky: ERFA's
    refraction gives it within 0.002"/s above 60 deg; near the horizon the rates depart from it
    in both axes, by more than 0.02"/s at 15 deg altitude in the west and east."""
    from host.astro.astrometry import Astrometry
    astro = Astrometry(Site())
    model = PointingModel()
    lat = math.radians(Site().latitude_deg)

    def rates(az, alt):
        ha, dec = erfa.ae2hd(math.radians(az), math.radians(alt), lat)
        ra, de = astro.observed_hd_to_apparent(float(ha), float(dec), UTC0)
        k = tracking.king_comparison(astro, ra, de, UTC0, 0, model)
        return k["ra_axis_arcsec_s"], k["dec_axis_arcsec_s"]

    for az, alt in ((180, 85), (180, 60), (250, 60), (90, 60)):
        r, d = rates(az, alt)
        assert r == pytest.approx(tracking.KING_ARCSEC_S, abs=0.002) and abs(d) < 0.002, (az, alt)
    for az, sign in ((250, 1), (90, -1)):
        r, d = rates(az, 15)
        assert tracking.KING_ARCSEC_S - r > 0.02 and sign * d > 0.02, (az, r, d)
    with pytest.raises(ValueError, match="tracking correction"):
        tracking.axis_rates_rad_s(astro, model, 0, 0, 0, 0, UTC0, 0, "bogus")


def test_following_a_moving_object_from_its_ephemeris(tmp_path):
    """(94) Aurora from seed 002's Table 1 on 2005-03-10: goto through the Alpaca action, then the
    true pointing stays on the object's topocentric place while it moves ~1" in 3 minutes (virtual
    time: board, bridge and its Alpaca telescope in-process on one clock)."""
    import json
    import os

    from hostutil import vobservatory

    from host.ephemeris.ephemeris import Ephemeris
    from host.ephemeris.formats import read
    table = os.path.join(os.path.dirname(__file__), "data", "aurora_seed002.txt")
    eph = Ephemeris(read(table))
    utc0 = dt.datetime(2005, 3, 10, 22, 0, tzinfo=dt.UTC)
    site = Site()
    sky = Sky(site, MountErrors.none())
    vs, t, _, _ = vobservatory(tmp_path, fast_board(seed=7), utc0=utc0, track_correction="full")
    t.Tracking = True
    r = json.loads(t.Action("skyaxis:ephemeris", table))
    assert r["object"] == "94 Aurora" and r["ra_rate"] < 0 < r["dec_rate"]
    assert vs.until(lambda: not t.Slewing, 600)           # a long way round: about 70 s
    assert t.RightAscensionRate == pytest.approx(r["ra_rate"], rel=0.05)

    def error():
        a, now = board_axes(vs.board), vs.clock.now()
        tr, td = sky.tube_apparent(*a, now)
        er, ed = eph.apparent(now, site)
        return ((tr - er) * math.cos(ed) / AS2R, (td - ed) / AS2R), now

    e0, n0 = error()
    vs.poll(180.0)
    e1, n1 = error()
    moved = float(erfa.seps(*eph.apparent(n0, site), *eph.apparent(n1, site))) / AS2R
    assert moved > 0.9                                    # the object moved on the sky ...
    assert math.hypot(e1[0] - e0[0], e1[1] - e0[1]) < 0.2, (e0, e1)   # ... and the mount with it
    # a time beyond the table is refused with a clear message and changes nothing
    f = tmp_path / "short.txt"
    f.write_text(open(table).read().split("2005 03 05.00")[0])
    from host.mount import errors as E
    with pytest.raises(E.InvalidValue, match="outside the ephemeris"):
        t.Action("skyaxis:ephemeris", str(f))
