"""The Alpaca Dome device: its members and refusals through alpyca over HTTP; shutter states,
azimuth slews and sync, park and home, and slaving to the telescope on the virtual board in
virtual time (sim/vstack.py: the same Dome device driven member by member, the dome's control
tick run beside the bridge's poller)."""

import datetime as dt
import json

import pytest
from alpaca.dome import Dome
from alpaca.exceptions import InvalidOperationException, InvalidValueException, NotImplementedException
from hostutil import alpaca_stack, fast_board, vobservatory
from valpaca import VAlpaca

from host.ascom_bridge.alpaca import AlpacaServer
from host.ascom_bridge.dome import DomeDevice
from host.ascom_bridge.telescope import TelescopeDevice
from host.dome.model import DomeModel
from host.mount import errors as E
from sim.dome import SimDome

UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)


def test_dome_members_and_refusals_over_http(tmp_path):
    with alpaca_stack(tmp_path, speed=20, board=fast_board(seed=8), utc0=UTC0) as (b, srv, mount, server, T):
        dm = DomeModel(mount, SimDome())
        dsrv = AlpacaServer({("telescope", 0): TelescopeDevice(mount), ("dome", 0): DomeDevice(dm)},
                            port=0, discovery_port=0).start()
        try:
            D = Dome(f"127.0.0.1:{dsrv.port}", 0)
            assert D.CanSlave and D.CanSetAzimuth and D.CanSetShutter and D.CanPark and D.CanFindHome
            assert D.CanSyncAzimuth and D.CanSetPark and not D.CanSetAltitude
            D.Connected = True
            with pytest.raises(NotImplementedException):
                D.Altitude
            with pytest.raises(NotImplementedException):
                D.SlewToAltitude(30)
            assert D.ShutterStatus.value == 1                  # closed
            with pytest.raises(InvalidValueException, match="0 <= Azimuth < 360"):
                D.SlewToAzimuth(400.0)
            with pytest.raises(InvalidOperationException, match="telescope connected"):
                D.Slaved = True                                # nothing to follow yet
            T.Connected = True
            D.Slaved = True
            with pytest.raises(InvalidOperationException, match="slaved"):
                D.SlewToAzimuth(10.0)
            D.Slaved = False
            states = {s["Name"]: s["Value"] for s in D.DeviceState}
            assert set(states) >= {"Azimuth", "ShutterStatus", "Slewing", "AtPark", "AtHome"}
            D.Connected = False
        finally:
            dsrv.stop()
            dm.disconnect()


def test_dome_motion_and_slaving(tmp_path):
    vs, T, _, clock = vobservatory(tmp_path, fast_board(seed=8), utc0=UTC0)
    dm = DomeModel(vs.mount, SimDome(), thread=False)
    D = VAlpaca(DomeDevice(dm))

    def wait(cond, timeout_s):
        """The bridge's poller and the dome's control tick, every 0.1 s of virtual time."""
        end = vs.clock.monotonic() + timeout_s
        while not cond():
            if vs.clock.monotonic() >= end:
                return False
            dm.tick()
            clock.sleep(0.1)
        return True

    D.Connected = True
    # the shutter: closed -> opening -> open
    assert D.ShutterStatus == 1
    D.OpenShutter()
    assert D.ShutterStatus == 2
    assert wait(lambda: D.ShutterStatus == 0, 60)
    # azimuth slews, the short way round
    D.SlewToAzimuth(90.0)
    assert D.Slewing
    assert wait(lambda: not D.Slewing, 200) and abs(D.Azimuth - 90.0) < 0.1
    D.SyncToAzimuth(100.0)
    assert abs(D.Azimuth - 100.0) < 1e-6
    D.Park()
    assert wait(lambda: D.AtPark, 200) and abs(D.Azimuth - 180.0) < 0.1
    D.FindHome()
    assert wait(lambda: D.AtHome, 200)
    # slaved: the telescope slews, the dome follows to the slit the mount geometry needs
    T.Connected = True
    T.Tracking = True
    D.Slaved = True
    with pytest.raises(E.InvalidOperation, match="slaved"):
        D.SlewToAzimuth(10.0)
    T.SlewToCoordinatesAsync((T.SiderealTime + 2.0) % 24, 30.0)     # east, HA -2 h
    assert wait(lambda: not T.Slewing, 600)

    def aligned():
        r = json.loads(D.Action("skyaxis:dome", ""))
        return abs(r["error_deg"]) < r["clearance_deg"] and not D.Slewing
    assert wait(aligned, 300), json.loads(D.Action("skyaxis:dome", ""))
    r = json.loads(D.Action("skyaxis:dome", ""))
    star_az = T.Azimuth
    assert 60 < star_az < 140                          # the target is in the east...
    # ...and the slit near it, off by the 0.6 m Dec-axis offset seen from the 3.5 m dome
    assert 2 < abs(r["slit_azimuth_deg"] - star_az) < 20
    # tracking on for a while: the light path stays clear
    worst = 0.0
    t_end = vs.clock.monotonic() + 120                 # 2 minutes
    while vs.clock.monotonic() < t_end:
        r = json.loads(D.Action("skyaxis:dome", ""))
        worst = max(worst, abs(r["error_deg"]) / r["clearance_deg"])
        wait(lambda: False, 1.0)
    assert worst < 1.0
    D.Slaved = False
    D.CloseShutter()
    assert wait(lambda: D.ShutterStatus == 1, 60)
    D.Connected = False
