"""Pier side across a meridian flip, Park kept across a bridge restart, MoveAxis, SlewToAltAz, FindHome.

Over HTTP with alpyca, the virtual board ten times faster than real time; the flip, the
restart and MoveAxis (whose distance a late request under load would change) in virtual time (sim/vstack.py:
the same Alpaca device driven member by member).
Positions that do not move with the sky (Dec, Alt/Az with tracking off, axis angles) are checked.
"""


import pytest
from alpaca.telescope import PierSide, TelescopeAxes
from hostutil import alpaca_stack, fast_board, vobservatory, wait
from valpaca import VAlpaca

from host.ascom_bridge.telescope import TelescopeDevice
from host.link.client import BoardClient
from host.mount import errors as E
from host.mount.model import MountModel

SPEED = 10


@pytest.fixture
def fast(tmp_path):
    # the slews are not the subject: the fast-slewing board (2.5 deg/s), its mechanics kept
    with alpaca_stack(tmp_path, seed=41, speed=SPEED, board=fast_board(seed=41, clean_mechanics=False)) as st:
        st[4].Connected = True
        yield st


@pytest.fixture
def vfast(tmp_path):
    vs, T, _, _ = vobservatory(tmp_path, fast_board(seed=41, clean_mechanics=False), seed=41)
    T.Connected = True
    return vs, T


def test_side_of_pier_before_and_after_a_meridian_flip(vfast):
    vs, T = vfast
    b = vs.board

    def wait(cond, s):
        return vs.until(cond, 10 * s)
    T.Tracking = True
    east = ((T.SiderealTime + 1.0) % 24, 35.0)      # HA -1 h: east of the meridian
    west = ((T.SiderealTime - 1.0) % 24, 35.0)      # HA +1 h: west of it
    assert T.DestinationSideOfPier(*east) == PierSide.pierWest
    assert T.DestinationSideOfPier(*west) == PierSide.pierEast
    T.SlewToCoordinatesAsync(*east)
    assert wait(lambda: not T.Slewing, 60)
    assert T.SideOfPier == PierSide.pierWest
    assert abs(T.Declination - 35.0) * 3600 < 1.0
    assert b.true_angle_arcsec("dec") / 3600 - 100 > 90      # Dec axis past the pole
    T.SlewToCoordinatesAsync(*west)                 # the flip
    assert wait(lambda: not T.Slewing, 60)
    assert T.SideOfPier == PierSide.pierEast
    assert abs(T.Declination - 35.0) * 3600 < 1.0
    assert b.true_angle_arcsec("dec") / 3600 - 100 < 90
    # writing SideOfPier flips at once and keeps pointing at the same declination
    T.SideOfPier = PierSide.pierWest
    assert wait(lambda: not T.Slewing, 60)
    assert T.SideOfPier == PierSide.pierWest and abs(T.Declination - 35.0) * 3600 < 1.5


def test_park_position_survives_a_bridge_restart(vfast, tmp_path):
    vs, T = vfast
    b = vs.board
    T.Tracking = False
    T.SlewToAltAzAsync(120.0, 40.0)
    assert vs.until(lambda: not T.Slewing, 600)
    T.SetPark()
    park = (b.ra.x, b.dec.x)
    T.SlewToAltAzAsync(200.0, 60.0)
    assert vs.until(lambda: not T.Slewing, 600)
    T.Connected = False
    vs.mount.disconnect()
    # a new bridge process: its own link on the same line, the same state file
    link2 = BoardClient(vs.line, vs.clock, timeout_s=0.25, retries=2, reconnect_s=0.5)
    m2 = MountModel(link2, vs.clock, state_path=str(tmp_path / "bridge.json"),
                    pointing_path=str(tmp_path / "pointing.json"), pec_path=str(tmp_path / "pec.json"))
    vs.mount = m2
    T2 = VAlpaca(TelescopeDevice(m2))
    T2.Connected = True
    T2.Park()                                   # V4: returns at once
    assert vs.until(lambda: T2.AtPark, 600)
    assert not T2.Slewing
    assert abs(b.ra.x - park[0]) <= 1 and abs(b.dec.x - park[1]) <= 1
    with pytest.raises(E.Parked):
        T2.SlewToAltAzAsync(100.0, 30.0)
    T2.Unpark()
    assert not T2.AtPark


def test_slew_to_altaz_with_tracking_off(fast):
    b, srv, mount, server, T = fast
    T.Tracking = False
    T.SlewToAltAzAsync(250.0, 55.0)
    assert wait(lambda: not T.Slewing, 60)
    assert abs(T.Altitude - 55.0) * 3600 < 1.0
    assert abs(((T.Azimuth - 250.0 + 180) % 360) - 180) * 3600 < 2.0
    from alpaca import exceptions as AE
    T.Tracking = True
    with pytest.raises(AE.InvalidOperationException):
        T.SlewToAltAzAsync(250.0, 40.0)             # ASCOM: alt/az slews need tracking off


def test_move_axis_and_resume_tracking(vfast):
    vs, T = vfast
    b = vs.board
    T.Tracking = True
    vs.poll(2.0)
    x0, t0 = b.ra.x, b.clock.t_us
    T.MoveAxis(TelescopeAxes.axisPrimary, 0.5)
    assert T.Slewing
    vs.poll(10.0)
    T.MoveAxis(TelescopeAxes.axisPrimary, 0.0)
    vs.poll(5.0)
    x1, t1 = b.ra.x, b.clock.t_us
    rate = b.ra.obj.hz
    ppd = b.ra.cfg.ppr_num / b.ra.cfg.ppr_den / 360
    moved_deg = (x1 - x0 - 100 * (t1 - t0) / 1e6) / ppd
    assert 4.0 < moved_deg < 6.0                    # about 0.5 deg/s for ~10 s, with ramps
    assert rate == 100 and not T.Slewing and T.Tracking


def test_find_home_runs_the_calibration(fast):
    b, srv, mount, server, T = fast
    assert not T.AtHome
    T.FindHome()                                    # V4: returns at once, Slewing meanwhile
    assert T.Slewing
    assert wait(lambda: T.AtHome, 60)
    with srv.lock:
        assert b.ra.calibrated and b.dec.calibrated
