"""Limits through every face: a horizon profile, an overhead limit and the meridian limit;
gotos refused with the reason, tracking stopped before the limit and latched, recovery only by
moving away (the virtual board and the bridge in virtual time: sim/vstack.py, the Alpaca telescope
driven member by member, and the LX200 session)."""

import datetime as dt
import json
import math

import pytest
from hostutil import fast_board, vobservatory

from host.lx200.session import Lx200Session, dms, hms
from host.mount import errors as E
from host.mount.limits import Horizon, Limits
from host.pointing.geometry import PIER_WEST

UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)


def test_horizon_profile_parsing_and_interpolation(tmp_path):
    h = Horizon.parse("# az alt\n0 5\n90, 10\n180 10\n270 30  # a hill\n")
    assert h.alt_at(45) == pytest.approx(7.5) and h.alt_at(225) == pytest.approx(20)
    assert h.alt_at(315) == pytest.approx(17.5) and h.alt_at(360) == pytest.approx(5)   # wraps at north
    assert Horizon.parse("120 12").alt_at(300) == 12
    for bad, msg in (("", "no 'azimuth altitude'"), ("10", "expected"), ("400 5", "0..360"),
                     ("10 5 7", "two numbers"), ("10 5\n10 6", "given twice"), ("10 95", "-10..90")):
        with pytest.raises(ValueError, match=msg):
            Horizon.parse(bad, "hz.txt")
    with pytest.raises(ValueError, match="overhead limit"):
        Limits(min_alt_deg=10, max_alt_deg=5).validate()
    with pytest.raises(ValueError, match="meridian past"):
        Limits(meridian_past_deg=90).validate()


def _radec_of(mount, az_deg, alt_deg, later_s=0.0):
    when = mount.clock.now() + dt.timedelta(seconds=later_s)
    ha, dec = mount.astro.altaz_to_observed_hd(math.radians(az_deg), math.radians(alt_deg))
    ra, d = mount.astro.observed_hd_to_apparent(ha, dec, when)
    return (math.degrees(ra) / 15) % 24, math.degrees(d)


def _slewed(vs, T, timeout_s=1200):
    return vs.until(lambda: not T.Slewing, timeout_s)


def test_horizon_and_overhead_limits_through_alpaca_and_lx200(tmp_path):
    lim = Limits(min_alt_deg=0.0, horizon=Horizon.parse("0 5\n230 5\n240 20\n300 20\n310 5", "hz"), max_alt_deg=80)
    vs, T, _, _ = vobservatory(tmp_path, fast_board(seed=3), utc0=UTC0, limits=lim)
    mount = vs.mount
    T.Connected = True
    # the simulated mount starts near the zenith, above this overhead limit: tracking there is
    # refused, a slew away is the way out
    with pytest.raises(E.InvalidOperation, match="overhead limit"):
        T.Tracking = True
    T.SlewToAltAzAsync(150, 50)
    assert _slewed(vs, T)
    T.Tracking = True
    assert _slewed(vs, T)                           # tracking on: the axes catch up with the sky first
    lx = Lx200Session(mount)
    # below the profile in the west (but above the flat minimum): refused, named, nothing moves
    ra, dec = _radec_of(mount, 270, 15)
    with pytest.raises(E.InvalidValue, match="horizon profile"):
        T.SlewToCoordinatesAsync(ra, dec)
    lx.feed(f":Sr{hms(ra, True)}#:Sd{dms(dec, True)}#".encode())
    reply = lx.feed(b":MS#").decode()
    assert reply.startswith("1") and "below the horizon profile" in reply
    # above the overhead limit
    ra, dec = _radec_of(mount, 100, 85)
    with pytest.raises(E.InvalidValue, match="overhead limit 80"):
        T.SlewToCoordinatesAsync(ra, dec)
    lx.feed(f":Sr{hms(ra, True)}#:Sd{dms(dec, True)}#".encode())
    assert lx.feed(b":MS#").decode().startswith("2")
    assert not T.Slewing
    # a setting star just above the hill: tracking stops before it crosses, latched
    ra, dec = _radec_of(mount, 268, 20.3, later_s=15)
    T.SlewToCoordinatesAsync(ra, dec)
    assert _slewed(vs, T)
    assert vs.until(lambda: not T.Tracking, 400), "tracking never stopped at the horizon"
    vs.poll(6.0)
    pt = mount.pointing()
    floor = lim.floor_deg(math.degrees(pt.az))
    assert math.degrees(pt.alt) >= floor - 0.005         # stopped at it, not beyond (refraction incl.)
    assert math.degrees(pt.alt) < floor + 0.05
    rep = json.loads(T.Action("skyaxis:limits", ""))
    assert rep["latched"] and "horizon profile" in rep["latched"]
    with pytest.raises(E.InvalidOperation, match="slew away from the limit"):
        T.Tracking = True
    # recovery only by moving away: a goto to a legal place clears the latch
    ra, dec = _radec_of(mount, 200, 45)
    T.Tracking = False
    T.SlewToAltAzAsync(200, 45)
    assert _slewed(vs, T)
    T.Tracking = True
    assert T.Tracking and json.loads(T.Action("skyaxis:limits", ""))["latched"] is None
    # a rising star just under the overhead limit: tracking stops before it passes 80 deg
    ra, dec = _radec_of(mount, 100, 79.85, later_s=20)
    T.SlewToCoordinatesAsync(ra, dec)
    assert _slewed(vs, T)
    assert vs.until(lambda: not T.Tracking, 400), "tracking never stopped at the overhead limit"
    vs.poll(6.0)
    assert math.degrees(mount.pointing().alt) <= 80.005
    assert "overhead limit" in json.loads(T.Action("skyaxis:limits", ""))["latched"]


def test_meridian_limit_stops_tracking_on_the_board(tmp_path):
    lim = Limits(meridian_past_deg=1.0, meridian_before_deg=1.0)
    vs, T, _, _ = vobservatory(tmp_path, fast_board(seed=5), utc0=UTC0, limits=lim)
    mount = vs.mount
    T.Connected = True
    T.Tracking = True
    assert vs.until(lambda: json.loads(T.Action("skyaxis:limits", ""))["meridian_armed"], 60)
    lst_h = T.SiderealTime
    dec = 30.0
    # flipped side (looking east), 0.5 deg past the meridian when it lands: allowed, then it
    # tracks into the limit (the flip from the zenith takes ~70 s: the target moves 0.3 deg)
    mount.slew_to_apparent((lst_h - 0.2 / 15) % 24, dec, side=PIER_WEST)
    assert _slewed(vs, T)
    assert T.SideOfPier == PIER_WEST
    assert vs.until(lambda: mount.fresh().ra.mode_name == "limit", 120), "the board never stopped"
    s = mount.fresh()
    assert s.ra.reason_name == "upper software limit"
    assert float(s.ra.angle_mas()) / 3.6e6 <= 181.0 + 0.001          # axis HA <= 12h + 1 deg
    rep = json.loads(T.Action("skyaxis:limits", ""))
    assert rep["meridian"] and "flips" in rep["meridian"]
    assert not T.Tracking
    # tracking cannot run into it again; beyond the limit on that side a goto is refused; the
    # same star on the normal side is the way out (the flip)
    T.Tracking = True                  # the board locks on (a few ticks of slewing) and stops again
    assert vs.until(lambda: not T.Tracking and not T.Slewing, 40)
    with pytest.raises(E.InvalidValue, match="pier side is outside"):
        mount.slew_to_apparent((T.SiderealTime - 1.5 / 15) % 24, dec, side=PIER_WEST)
    T.SlewToCoordinatesAsync((T.SiderealTime - 1.5 / 15) % 24, dec)
    assert _slewed(vs, T) and T.SideOfPier == 0 and T.Tracking
