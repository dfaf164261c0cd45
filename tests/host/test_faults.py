"""Fault injection with the bridge on the virtual board: the board's power cut
at a random moment (in virtual time: sim/vstack.py), and the host (bridge) restarted in the middle
of a guide pulse (over HTTP with alpyca, in real time)."""

import random
import time

import pytest
from alpaca.telescope import GuideDirections, Telescope
from axis import codes as C
from hostutil import alpaca_stack, pty_mount, vobservatory, wait

from host.ascom_bridge.alpaca import AlpacaServer
from host.ascom_bridge.telescope import TelescopeDevice
from host.mount import errors as E
from sim.board import Board

SPEED = 10


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_power_cut_at_a_random_moment(tmp_path, seed):
    rng = random.Random(seed)
    vs, T, _, _ = vobservatory(tmp_path, Board(link=True, seed=70 + seed), seed=70 + seed)
    mount, b = vs.mount, vs.board
    T.Connected = True
    # a committed configuration (slower slews) and a park position: both must survive
    ra_p, dec_p = mount.link.read_config()
    ra_p = dict(ra_p, slew_mdeg_s=800)
    mount.link.write_config(ra_p, dec_p)
    T.Tracking = False
    T.SlewToAltAzAsync(150.0, 45.0)
    assert vs.until(lambda: not T.Slewing, 600)
    T.SetPark()
    park = (b.ra.x, b.dec.x)
    park_true = (b.true_angle_arcsec("ra"), b.true_angle_arcsec("dec"))
    T.Tracking = True
    T.SlewToCoordinatesAsync((T.SiderealTime + 2.0) % 24, 20.0)
    vs.poll(rng.uniform(0.5, 15.0))                # cut somewhere in the slew
    b = vs.power_cycle()
    assert b.ra.cfg.profile["slew_mdeg_s"] == 800        # the committed profile is in force
    assert b.mount.goto_axes(park[0], park[1], False) == C.ERR_NOT_CALIBRATED
    # the bridge notices and restores the clock by itself - but moves nothing: calibration waits
    assert vs.until(lambda: mount.recovery.restarts == 1 and mount.recovery.step is None, 100)
    s = mount.refresh()
    assert s.time_set and mount.board_clock.offset_ms is not None
    vs.poll(30.0)                                        # however long nobody asks
    assert b.ra.mode == C.MODE_UNCALIBRATED and b.dec.mode == C.MODE_UNCALIBRATED
    with pytest.raises(E.DriverError, match="goto was interrupted: the board restarted"):
        T.Slewing                                        # told once, to the client that asked
    assert T.Slewing is False and T.AtPark is False
    assert "FindHome or Unpark" in mount.state().needs
    with pytest.raises(E.InvalidOperation, match="not calibrated"):
        T.SlewToAltAzAsync(100.0, 30.0)                  # no goto before calibration
    # a client asks: the calibration runs (Slewing meanwhile), then the park position is restored
    T.FindHome()
    assert T.Slewing is True
    assert vs.until(lambda: not T.Slewing, 1200), "the calibration did not finish"
    assert T.AtHome and mount.state().needs is None
    s = mount.refresh()
    assert s.ra.calibrated and s.dec.calibrated
    T.Park()
    assert vs.until(lambda: T.AtPark, 1200)
    # the same physical park position, within the new calibration's error (~30")
    assert abs(b.true_angle_arcsec("ra") - park_true[0]) < 120
    assert abs(b.true_angle_arcsec("dec") - park_true[1]) < 120
    T.Unpark()


def test_host_restarted_mid_guiding(tmp_path):
    with alpaca_stack(tmp_path, seed=75, speed=1.0) as (b, srv, mount, server, T):
        T.Connected = True
        T.Tracking = True
        assert wait(lambda: T.Tracking, 5)
        with srv.lock:
            g0 = b.ra.guide.nco.count
            rate = b.ra.guide.rate_hz + b.ra.guide.rate_frac / b.ra.guide.rate_den
        T.PulseGuide(GuideDirections.guideWest, 2000)
        time.sleep(0.5)
        # the bridge process dies mid-pulse
        server.stop()
        mount.disconnect()
        time.sleep(2.0)
        with srv.lock:
            assert b.ra.guide.remaining_us == 0
            assert abs(b.ra.guide.nco.count - g0 - rate * 2.0) <= 1      # the board finished it exactly
            assert b.ra.mode == C.MODE_TRACKING                          # and kept tracking
        # a new bridge: no recalibration, guiding goes on
        m2 = pty_mount(srv.pty_path, state_path=str(tmp_path / "bridge.json"))
        s2 = AlpacaServer({("telescope", 0): TelescopeDevice(m2)}, port=0, discovery_port=0).start()
        try:
            T2 = Telescope(f"127.0.0.1:{s2.port}", 0)
            T2.Connected = True
            assert m2.recovery.restarts == 0 and T2.Tracking
            with srv.lock:
                g1 = b.ra.guide.nco.count
            T2.PulseGuide(GuideDirections.guideEast, 1000)
            assert wait(lambda: not T2.IsPulseGuiding, 5)
            with srv.lock:
                assert abs(b.ra.guide.nco.count - g1 + rate * 1.0) <= 1
        finally:
            s2.stop()
            m2.disconnect()
