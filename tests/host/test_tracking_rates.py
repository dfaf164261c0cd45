"""Refraction-compensated tracking (issue 7 item 6) on the virtual board against the true sky.

A star low in the west: its refraction grows as it sets, so an axis tracking at
the sidereal rate drifts off it by a few hundredths of an arcsecond per second.
With the corrected rates (host/ascom_bridge/tracking.py) the drift must vanish.
The drift is measured from the board's true axis angles at the simulated
instant (sim/sky.py), so the bridge's clock and the link's latency play no part.
"""

import datetime as dt
import math

import erfa
import pytest

from hostutil import wait
from sim.board import Board, default_dec, default_ra
from sim.serve import SimUtcClock, VirtualBoardServer
from sim.sky import AS2R, MountErrors, Sky, board_axes
from host.ascom_bridge.astro import Site
from host.ascom_bridge.mount import MountModel
from host.ascom_bridge import tracking
from host.pointing.model import PointingModel
from axis import codes as C

UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.timezone.utc)


def test_tracking_follows_the_refracted_path(tmp_path):
    ra_a, dec_a = default_ra(), default_dec()
    for a in (ra_a, dec_a):
        a.profile["slew_mdeg_s"] = 4000
        a.profile["accel_mdeg_s2"] = 3000
        a.mech.backlash_arcsec = 0.0
        a.mech.pe = []
    b = Board(ra_a, dec_a, link=True, seed=6)
    b.calibrate()
    srv = VirtualBoardServer(b, pty=True, speed=12.0).start()
    site = Site()
    sky = Sky(site, MountErrors.none())
    m = MountModel(port=srv.pty_path, site=Site(), clock=SimUtcClock(srv, UTC0), time_check_s=0,
                   state_path=str(tmp_path / "b.json"), track_correction="off")
    try:
        m.connect()
        m.set_tracking(True)
        lat = math.radians(site.latitude_deg)
        ha, dec = erfa.ae2hd(math.radians(250), math.radians(18), lat)
        ra, de = m.astro.observed_hd_to_apparent(float(ha), float(dec), m.clock.now())
        m.slew_to_apparent(math.degrees(ra) / 15, math.degrees(de))
        assert wait(lambda: m.goto_pending is None and m.fresh(0).ra.mode == C.MODE_TRACKING, 60)

        def error_vec():
            with srv.lock:
                a, t_s = board_axes(srv.board), srv.board.clock.t_us / 1e6
            tr, td = sky.tube_apparent(*a, m.clock.now())
            return ((tr - ra) * math.cos(de) / AS2R, (td - de) / AS2R), t_s

        def drift(seconds):
            (x0, y0), t0 = error_vec()
            assert wait(lambda: srv.board.clock.t_us / 1e6 - t0 >= seconds, seconds / 12 * 4 + 30)
            (x1, y1), t1 = error_vec()
            return math.hypot(x1 - x0, y1 - y0) / (t1 - t0)

        off = drift(120)
        with m.lock:
            m.track_correction = "refraction"
            m._apply_rates()
        assert m.track_rates_rad_s is not None
        on = drift(120)
        assert off > 0.01, off                  # arcsec/s: sidereal tracking leaves the setting star
        assert on < 0.1 * off, (on, off)
    finally:
        m.disconnect()
        srv.stop()


def test_corrected_rates_reproduce_king_high_up_and_depart_from_it_low_down():
    """King's constant rate (15.0369"/s) is the refraction-corrected rate high in the sky: ERFA's
    refraction gives it within 0.002"/s above 60 deg; near the horizon the rates depart from it
    in both axes, by more than 0.02"/s at 15 deg altitude in the west and east."""
    from host.ascom_bridge.astro import Astrometry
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
