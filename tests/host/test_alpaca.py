"""The Alpaca bridge driven by alpyca (the ASCOM Initiative's client) over the real Modbus link.

The virtual board runs in real time in this process, its link on a
pseudo-terminal; the bridge talks Modbus RTU to it exactly as to a board.  The slews and Sync
run the same telescope device in virtual time (sim/vstack.py's VAlpaca), member by member.
"""

import datetime as dt
import json
import math
import socket
import time

import pytest
import requests
from alpaca import exceptions as AE
from alpaca.management import apiversions, configureddevices, description
from alpaca.telescope import DriveRates, GuideDirections, TelescopeAxes
from hostutil import alpaca_stack, vobservatory, wait

from sim.board import Board


@pytest.fixture
def stack(tmp_path):
    with alpaca_stack(tmp_path, seed=11) as st:
        yield st


def sky_sep_arcsec(ra1_h, dec1, ra2_h, dec2):
    d_ra = ((ra1_h - ra2_h + 12) % 24 - 12) * 15 * math.cos(math.radians(dec2))
    return math.hypot(d_ra, dec1 - dec2) * 3600


def test_management_api_and_discovery(stack):
    b, srv, mount, server, T = stack
    addr = f"127.0.0.1:{server.port}"
    assert apiversions(addr) == [1]
    d = description(addr)
    assert d["ServerName"] and d["ManufacturerVersion"]
    devs = configureddevices(addr)
    assert devs[0]["DeviceType"] == "Telescope" and devs[0]["DeviceNumber"] == 0 and devs[0]["UniqueID"]
    u = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    u.settimeout(2)
    u.sendto(b"alpacadiscovery1", ("127.0.0.1", server.discovery_port))
    data, _ = u.recvfrom(200)
    assert json.loads(data) == {"AlpacaPort": server.port}


def test_transaction_ids_and_case_insensitive_parameters(stack):
    b, srv, mount, server, T = stack
    base = f"http://127.0.0.1:{server.port}/api/v1/telescope/0"
    r1 = requests.get(f"{base}/name", params={"clienttransactionid": "77", "ClientID": "3"}).json()
    r2 = requests.get(f"{base}/name", params={"ClientTransactionID": "78"}).json()
    assert r1["ClientTransactionID"] == 77 and r2["ClientTransactionID"] == 78
    assert r2["ServerTransactionID"] > r1["ServerTransactionID"] > 0
    r = requests.put(f"{base}/connected", data={"CONNECTED": "True", "ClientTransactionID": "5"}).json()
    assert r["ErrorNumber"] == 0 and r["ClientTransactionID"] == 5 and "Value" not in r
    assert T.Connected


def test_not_connected_and_bad_requests(stack):
    b, srv, mount, server, T = stack
    with pytest.raises(AE.NotConnectedException):
        T.RightAscension
    assert T.CanPulseGuide and not T.CanSyncAltAz       # capabilities readable unconnected
    base = f"http://127.0.0.1:{server.port}/api/v1/telescope"
    assert requests.get(f"{base}/7/name").status_code == 400            # unknown device number
    assert requests.get(f"{base}/0/nosuchmember").status_code == 400
    T.Connected = True
    r = requests.put(f"{base}/0/pulseguide", data={"Direction": "0"})   # missing Duration
    assert r.status_code == 400 and "Duration" in r.text
    r = requests.put(f"{base}/0/slewtocoordinatesasync", data={"RightAscension": "abc", "Declination": "0"})
    assert r.status_code == 400 and "not a number" in r.text
    with pytest.raises(AE.NotImplementedException):
        T.SyncToAltAz(180, 45)


def test_every_member_answers(stack):
    b, srv, mount, server, T = stack
    T.Connected = True
    assert T.InterfaceVersion == 4 and T.AlignmentMode == 2 and T.EquatorialSystem == 1
    for name in ("Altitude", "ApertureArea", "ApertureDiameter", "AtHome", "AtPark", "Azimuth",
                 "Declination", "DeclinationRate", "DoesRefraction", "FocalLength", "GuideRateDeclination",
                 "GuideRateRightAscension", "IsPulseGuiding", "RightAscension", "RightAscensionRate",
                 "SideOfPier", "SiderealTime", "SiteElevation", "SiteLatitude", "SiteLongitude", "Slewing",
                 "SlewSettleTime", "Tracking", "TrackingRate", "TrackingRates", "UTCDate", "Description",
                 "DriverInfo", "DriverVersion", "Name", "SupportedActions", "DeviceState", "Connecting"):
        getattr(T, name)
    P, S, TT = TelescopeAxes.axisPrimary, TelescopeAxes.axisSecondary, TelescopeAxes.axisTertiary
    assert T.CanMoveAxis(P) and T.CanMoveAxis(S) and not T.CanMoveAxis(TT)
    assert T.AxisRates(P)[0].Maximum == 1.0 and list(T.AxisRates(TT)) == []
    lst = T.SiderealTime
    assert 0 <= lst < 24
    assert abs((T.UTCDate - dt.datetime.now(dt.UTC)).total_seconds()) < 2
    with pytest.raises(AE.ValueNotSetException):
        T.TargetRightAscension
    off = T.Action("skyaxis:timeoffset", "")
    assert abs(off["offset_ms"]) <= 1.0


def test_slews_land_within_1_arcsec_and_sync_shifts_later_gotos(tmp_path):
    vs, T, _, _ = vobservatory(tmp_path, Board(link=True, seed=11))
    b, mount = vs.board, vs.mount
    T.Connected = True
    T.Tracking = True
    targets = [((T.SiderealTime - 0.4) % 24, 41.0), ((T.SiderealTime - 0.2) % 24, 48.5)]
    dec_x_first = None
    for ra, dec in targets:
        T.SlewToCoordinatesAsync(ra, dec)
        assert T.Slewing
        assert vs.until(lambda: not T.Slewing, 60), "slew did not finish"
        sep = sky_sep_arcsec(T.RightAscension, T.Declination, ra, dec)
        assert sep <= 1.0, f"landed {sep:.2f} arcsec from the target"
        assert T.SideOfPier == 0           # west of the meridian: normal pointing state
        if dec_x_first is None:
            dec_x_first = b.dec.x
            t_first = vs.clock.utc()
    # Sync: the telescope "really" points 20" north of what it reports
    ra0, dec0 = T.RightAscension, T.Declination
    T.SyncToCoordinates(ra0, dec0 + 20 / 3600)
    assert sky_sep_arcsec(T.RightAscension, T.Declination, ra0, dec0 + 20 / 3600) <= 0.5
    # SlewToTarget goes back to the first target, through the synced frame
    T.TargetRightAscension, T.TargetDeclination = targets[0]
    T.SlewToTargetAsync()
    assert vs.until(lambda: not T.Slewing, 60)
    assert sky_sep_arcsec(T.RightAscension, T.Declination, *targets[0]) <= 1.0
    ppd = b.dec.cfg.ppr_num / b.dec.cfg.ppr_den / 1_296_000
    shift_arcsec = (b.dec.x - dec_x_first) / ppd
    t_second = vs.clock.utc()
    # the target's observed (refracted) Dec moved a little between the two landings
    ra_t, dec_t = (math.radians(targets[0][0] * 15), math.radians(targets[0][1]))
    d1 = mount.astro.apparent_to_observed(ra_t, dec_t, t_first)[3]
    d2 = mount.astro.apparent_to_observed(ra_t, dec_t, t_second)[3]
    expected = -20.0 + math.degrees(d2 - d1) * 3600
    # the same declination is now reached 20" lower on the Dec axis (to within two pulses)
    assert abs(shift_arcsec - expected) <= 0.31, (shift_arcsec, expected)


@pytest.mark.serial            # compares the paced simulator's clock with the wall clock
def test_board_clock_within_1ms_of_the_host(stack):
    """The board's clock against the host's at one physical instant.  The simulated board's instant is
    its simulated time; the wall-clock instant that stands for is the pacing's (wall_of), not "now": a
    loaded host makes the simulation run a few ms late, which makes the board late, not its clock wrong
    (a real board's time is physical), and the bridge must not be judged by the simulator's lag."""
    b, srv, mount, server, T = stack
    T.Connected = True
    worst = 0.0
    for _ in range(5):
        time.sleep(0.3)
        with srv.lock:
            c = b.mount.clock
            sim_us = b.clock.t_us
            since = b.clock.ticks_diff(b.clock.ticks_us(), b.mount.last_us)
            board = (dt.datetime(2000, 1, 1, tzinfo=dt.UTC)
                     + dt.timedelta(days=c.day, milliseconds=c.ms, microseconds=c._us + since)).timestamp()
            host_then = time.time() - (time.monotonic() - srv.wall_of(sim_us))
            true_ms = (board - host_then) * 1000
        worst = max(worst, abs(true_ms))
    rep = T.Action("skyaxis:timeoffset", "")
    print(f"board clock: true offset within {worst:.3f} ms; reported {rep['offset_ms']:.3f} "
          f"+- {rep['uncertainty_ms']:.3f} ms")
    assert worst <= 1.0 and abs(rep["offset_ms"]) <= 1.0


def test_tracking_rates_become_exact_board_rates(stack):
    b, srv, mount, server, T = stack
    T.Connected = True
    T.Tracking = True
    from fractions import Fraction
    for rate, arcsec_s in ((DriveRates.driveLunar, 14.685), (DriveRates.driveSolar, 15.0),
                           (DriveRates.driveKing, 15.0369), (DriveRates.driveSidereal, 15.041067178669)):
        T.TrackingRate = rate
        assert T.TrackingRate == rate
        with srv.lock:
            got = Fraction(b.ra.obj.hz) + Fraction(b.ra.obj.frac, b.ra.obj.den)
        want = 100 * arcsec_s / 15.041067178669
        assert abs(float(got) - want) < 2e-5, (rate, float(got), want)


def test_bad_inputs_give_the_right_error_and_change_nothing(stack):
    b, srv, mount, server, T = stack
    T.Connected = True
    T.Tracking = True
    assert wait(lambda: not T.Slewing, 10)          # locked on to the sky: the baseline to compare with
    before = (T.RightAscension, T.Declination, T.Tracking)
    for ra, dec in ((24.0, 10), (-0.1, 10), (1.0, 90.5), (1.0, -91)):
        with pytest.raises(AE.InvalidValueException) as e:
            T.SlewToCoordinatesAsync(ra, dec)
        assert "out of range" in str(e.value)
    for direction, ms in ((GuideDirections.guideNorth, -5), (GuideDirections.guideWest, 10 ** 6)):
        with pytest.raises(AE.InvalidValueException):
            T.PulseGuide(direction, ms)
    base = f"http://127.0.0.1:{server.port}/api/v1/telescope/0"
    r = requests.put(f"{base}/pulseguide", data={"Direction": "7", "Duration": "100"}).json()
    assert r["ErrorNumber"] == 0x401 and "direction 7" in r["ErrorMessage"]
    r = requests.put(f"{base}/trackingrate", data={"TrackingRate": "9"}).json()
    assert r["ErrorNumber"] == 0x401 and "0 sidereal" in r["ErrorMessage"]
    with pytest.raises(AE.InvalidValueException):
        T.MoveAxis(TelescopeAxes.axisPrimary, 5.0)
    after = (T.RightAscension, T.Declination, T.Tracking)
    assert not T.Slewing and after[2] == before[2]
    assert sky_sep_arcsec(after[0], after[1], before[0], before[1]) < 1.0
