"""The dome: slit geometry (against ERFA), the simulated dome's motor and shutter, and a night of
slaving with start/stops counted and the light path never obstructed."""

import math

import erfa
import pytest

from host.dome.geometry import DomeGeometry
from host.pointing.geometry import PIER_EAST, PIER_WEST
from sim.dome import SHUTTER_CLOSED, SHUTTER_CLOSING, SHUTTER_ERROR, SHUTTER_OPEN, SHUTTER_OPENING, SimDome
from sim.dome_night import run_night


def test_slit_geometry():
    centred = DomeGeometry(dec_offset_m=0.0)
    phi = math.radians(centred.latitude_deg)
    for ha, dec in ((0.3, 0.2), (-1.0, 0.7), (2.0, -0.1), (-2.8, 1.2)):
        az, alt = erfa.hd2ae(ha, dec, phi)
        got = centred.slit(ha, dec, PIER_EAST)
        assert abs(got[0] - math.degrees(az)) < 1e-9 and abs(got[1] - math.degrees(alt)) < 1e-9
    g = DomeGeometry()                          # 0.6 m Dec-axis offset in a 3.5 m dome
    # at the meridian, on the normal side the tube is east of the polar axis: the slit moves east
    # of the south point, on the flipped side west of it
    e, w = g.slit(0.0, 0.3, PIER_EAST), g.slit(0.0, 0.3, PIER_WEST)
    assert e[0] < 180 < w[0] and abs((180 - e[0]) - (w[0] - 180)) < 1e-6
    # clearance grows with altitude and is 10.7 deg at the horizon for this slit and aperture
    assert abs(math.degrees(math.asin(0.65 / 3.5)) - 10.70) < 0.01
    assert g.slit(0.0, 0.7, PIER_EAST)[2] > g.slit(0.0, -0.5, PIER_EAST)[2]
    for bad in (dict(aperture_m=2.0), dict(radius_m=0.1), dict(dec_offset_m=3.0)):
        with pytest.raises(ValueError):
            DomeGeometry(**bad).validate()


def test_simulated_dome_motor_and_shutter():
    d = SimDome(speed_deg_s=2.0, shutter_s=10.0, az_unwrapped_deg=359.0)
    d.run(1, 3.0)
    for _ in range(5):
        d.step(1.0)
    assert abs(d.az_unwrapped_deg - 365.0) < 1e-9 and abs(d.azimuth_deg - 5.0) < 1e-9
    assert d.start_stops == 1 and not d.slewing
    d.run(1, 1.0)
    d.run(-1, 1.0)                            # a reversal is a new start
    assert d.start_stops == 3
    with pytest.raises(ValueError):
        d.run(2, 1.0)
    states = []
    d.open_shutter()
    for _ in range(12):
        states.append(d.shutter)
        d.step(1.0)
    assert states[0] == SHUTTER_OPENING and d.shutter == SHUTTER_OPEN
    d.close_shutter()
    assert d.shutter == SHUTTER_CLOSING
    for _ in range(11):
        d.step(1.0)
    assert d.shutter == SHUTTER_CLOSED
    d.shutter_jammed = True
    d.open_shutter()
    for _ in range(25):
        d.step(1.0)
    assert d.shutter == SHUTTER_ERROR        # a jammed shutter is reported, not left "opening"


def test_a_night_of_slaving_never_obstructs_the_light_path():
    fixed = run_night("levels", track_limit=False)
    track = run_night("levels", track_limit=True)
    print(f"dome, 8 h night, 4 targets and a flip: {track['start_stops']} start/stops with the "
          f"track's clearance, {fixed['start_stops']} with the horizon's; obstructed "
          f"{track['obstructed_s']} s and {fixed['obstructed_s']} s of {track['observed_s']} s observed")
    for r in (fixed, track):
        assert r["obstructed_s"] == 0 and r["observed_s"] > 0.95 * 4 * 7200
        assert r["planner_violations"] == 0
    assert track["start_stops"] < fixed["start_stops"]
    assert track["start_stops"] <= 100                 # about one start every 5 minutes
