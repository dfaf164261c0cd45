"""An alt-azimuth mount end to end: the same firmware on azimuth/altitude axes, tracking only by the
rates the bridge streams every second along the refracted path (seed 002 P2-7), against the true sky.

Virtual time (sim/vstack.py): the board, the bridge's poller and its Alpaca telescope run on one
clock, in-process, the same figures every run however loaded the machine is (a wall-paced run over
a pty measures the loaded machine, not the mount)."""

import json
import math
import os

import erfa
from alpaca.telescope import GuideDirections
from valpaca import VAlpaca

from host.ascom_bridge.telescope import TelescopeDevice
from host.astro.astrometry import Site
from host.lx200.session import Lx200Session
from sim.board import Board, altaz_axes
from sim.pointing_session import separation_arcsec
from sim.sky import MountErrors, Sky, board_axes
from sim.vstack import vstack

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def altaz_board():
    az, alt = altaz_axes()
    for a in (az, alt):
        a.profile["slew_mdeg_s"] = 2500
        a.profile["accel_mdeg_s2"] = 3000
        a.mech.backlash_arcsec = 0.0
        a.mech.pe = []
    return Board(az, alt, link=True, seed=9)


def test_altaz_goto_and_tracking_follow_the_sky(tmp_path):
    site = Site()
    sky = Sky(site, MountErrors.none(), mount="altaz")
    vs = vstack(tmp_path, board=altaz_board(), mount_type="altaz", track_correction="full", time_check_s=0)
    mount = vs.mount
    t = VAlpaca(TelescopeDevice(mount))
    assert t.Connected
    assert t.AlignmentMode == 0                       # algAltAz, truthfully
    assert not t.CanSetPierSide
    assert Lx200Session(mount).feed(b":GW#") == b"AN1#"            # LX200: alt-az, not tracking
    t.Tracking = True
    assert Lx200Session(mount).feed(b":GW#") == b"AT1#"
    lat = math.radians(site.latitude_deg)

    def star(az_deg, alt_deg):
        ha, dec = erfa.ae2hd(math.radians(az_deg), math.radians(alt_deg), lat)
        return mount.astro.observed_hd_to_apparent(float(ha), float(dec), mount.clock.now())

    def tube():
        return sky.tube_apparent(*board_axes(vs.board), mount.clock.now())

    def error(ra, dec):
        return separation_arcsec(ra, dec, *tube())

    def goto(ra, dec):
        t.SlewToCoordinatesAsync(math.degrees(ra) / 15, math.degrees(dec))
        assert vs.until(lambda: not t.Slewing, 60)

    # the power-on calibration knows the axes to ~10" (12-bit absolute encoders): Sync once
    ra, dec = star(150, 40)
    goto(ra, dec)
    tr, td = tube()                                   # a noise-free plate solve
    t.SyncToCoordinates(math.degrees(tr) / 15, math.degrees(td))
    assert json.loads(t.Action("skyaxis:pointing", ""))["points"] == 1
    figures = []
    for az, alt, hold_s in ((120, 50, 120), (185, 80, 60)):      # the second one: azimuth rate 4x
        ra, dec = star(az, alt)
        goto(ra, dec)
        landed = error(ra, dec)
        t0 = vs.sim_s()
        worst = 0.0
        while vs.sim_s() - t0 < hold_s:
            worst = max(worst, error(ra, dec))
            vs.poll(1.0)
        figures.append({"az_deg": az, "alt_deg": alt, "landed_arcsec": landed, "worst_tracking_arcsec": worst,
                        "held_s": hold_s})
        assert landed < 1.0 and worst < 1.5, (az, alt, landed, worst)
        assert t.SideOfPier == -1                      # pierUnknown
    out = os.path.join(ROOT, "build", "artifacts")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "altaz_tracking.json"), "w") as f:
        json.dump(figures, f, indent=1)
    print("alt-az figures:", figures)
    rot = json.loads(t.Action("skyaxis:fieldrotation", ""))
    assert rot["field_rotates"] and abs(rot["rate_deg_s"]) > 0
    # guide pulses in sky directions move both axes so that the sky moves N/S/E/W; tested where the
    # parallactic angle is large (about 40 deg), so that "north = up in altitude" would fail
    assert t.CanPulseGuide
    ra, dec = star(120, 50)
    goto(ra, dec)
    assert abs(json.loads(t.Action("skyaxis:fieldrotation", ""))["parallactic_angle_deg"]) > 25
    rate = t.GuideRateDeclination * 3600                # arcsec/s (0.5x sidereal by default)
    for direction, d_ra, d_dec in ((GuideDirections.guideNorth, 0, 1), (GuideDirections.guideEast, 1, 0),
                                   (GuideDirections.guideSouth, 0, -1), (GuideDirections.guideWest, -1, 0)):
        r0, d0 = tube()
        t.PulseGuide(direction, 2000)
        vs.poll(3.0)
        assert vs.until(lambda: not t.IsPulseGuiding, 5)
        r1, d1 = tube()
        moved_ra = (r1 - r0) * math.cos(d0) * 206264.806
        moved_dec = (d1 - d0) * 206264.806
        want = 2.0 * rate
        assert abs(moved_ra - d_ra * want) < 0.1 * want and abs(moved_dec - d_dec * want) < 0.1 * want, \
            (direction, moved_ra, moved_dec, want)
    # a guider's RA and Dec pulses overlapping in time: each runs on its own guide
    # channel of both axes and both displacements arrive in full
    r0, d0 = tube()
    t.PulseGuide(GuideDirections.guideNorth, 3000)
    t.PulseGuide(GuideDirections.guideWest, 2000)        # starts while north still runs
    assert t.IsPulseGuiding
    vs.poll(4.0)
    assert vs.until(lambda: not t.IsPulseGuiding, 5)
    r1, d1 = tube()
    moved_ra = (r1 - r0) * math.cos(d0) * 206264.806
    moved_dec = (d1 - d0) * 206264.806
    assert abs(moved_dec - 3.0 * rate) < 0.1 * rate and abs(moved_ra + 2.0 * rate) < 0.1 * rate, \
        (moved_ra, moved_dec, rate)
