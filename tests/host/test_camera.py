"""Simulated cameras as Alpaca Camera devices whose images follow the simulated mount.

Through alpyca (the reference Alpaca client): an exposure's image by ImageBytes and by JSON,
value for value; a guide pulse -- through the mount and through the camera's own ST-4 port --
moves the stars by pixel scale x guide rate x duration in the direction it asks; subframes and
binning give the right geometry; bad inputs give the right Alpaca errors."""

import datetime as dt
import json
import math
import time
import urllib.request

import numpy as np
import pytest
from alpaca.camera import Camera
from alpaca.exceptions import InvalidOperationException, InvalidValueException, NotConnectedException
from alpaca.telescope import GuideDirections as GD
from hostutil import alpaca_stack, fast_board, wait

from host.astro.astrometry import Site
from host.guiding.stars import centroid, detect
from sim.sky import MountErrors, Sky

UTC0 = dt.datetime(2026, 12, 13, 19, 0, tzinfo=dt.UTC)
SIDEREAL = 15.041067178669


def _expose(cam, seconds, timeout=30):
    cam.StartExposure(seconds, True)
    assert wait(lambda: cam.ImageReady, timeout)
    return np.array(cam.ImageArray, dtype=np.int64)


def _json_image(port, n):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/v1/camera/{n}/imagearray?ClientTransactionID=7") as r:
        assert "json" in r.headers["Content-Type"]
        body = json.loads(r.read())
    assert body["ErrorNumber"] == 0 and body["Type"] == 2 and body["Rank"] == 2
    return np.array(body["Value"], dtype=np.int64)


@pytest.fixture(scope="module")
def stack(tmp_path_factory):
    sky = Sky(Site(), MountErrors.none())
    with alpaca_stack(tmp_path_factory.mktemp("cam"), board=fast_board(), speed=4.0, utc0=UTC0,
                      cameras=sky) as st:
        b, srv, mount, server, t = st
        t.Connected = True
        t.Tracking = True
        # a field near the meridian, east of the pier (north up on the guide camera)
        ra = (mount.astro.last_rad(mount.clock.now()) * 12 / math.pi - 0.5) % 24
        t.SlewToCoordinatesAsync(ra, 20.0)
        assert wait(lambda: not t.Slewing, 60)
        time.sleep(0.5)
        cam = Camera(f"127.0.0.1:{server.port}", 0)
        cam.Connected = True
        yield st, cam


def test_management_lists_the_cameras_beside_the_telescope(stack):
    (b, srv, mount, server, t), cam = stack
    with urllib.request.urlopen(f"http://127.0.0.1:{server.port}/management/v1/configureddevices") as r:
        devs = json.loads(r.read())["Value"]
    kinds = {(d["DeviceType"], d["DeviceNumber"]) for d in devs}
    assert {("Telescope", 0), ("Camera", 0), ("Camera", 1)} <= kinds
    assert cam.InterfaceVersion == 3 and cam.CameraXSize == 1280 and cam.CameraYSize == 960
    assert cam.PixelSizeX == 3.75 and cam.MaxBinX == 4 and cam.SensorType == 0 and not cam.HasShutter
    assert cam.CanPulseGuide and cam.CanAbortExposure and cam.CanStopExposure


def test_imagebytes_and_json_carry_the_same_image(stack):
    (b, srv, mount, server, t), cam = stack
    cam.BinX = 1
    cam.StartX, cam.StartY, cam.NumX, cam.NumY = 100, 200, 160, 120
    try:
        cam.StartExposure(1.0, True)
        assert wait(lambda: cam.ImageReady, 20)
        via_bytes = np.array(cam.ImageArray, dtype=np.int64)      # alpyca asks for ImageBytes
        assert cam.ImageArrayInfo.TransmissionElementType == 8     # UInt16 on the wire
        via_json = _json_image(server.port, 0)
    finally:
        cam.StartX, cam.StartY, cam.NumX, cam.NumY = 0, 0, 1280, 960
    assert via_bytes.shape == (160, 120) and np.array_equal(via_bytes, via_json)
    assert via_bytes.min() > 0 and via_bytes.max() > via_bytes.min() + 50
    assert cam.LastExposureDuration == pytest.approx(1.0, abs=0.011)


def _guide_star(img):
    good = [
        s
        for s in detect(img, saturation=54000)
        if not s.saturated and s.snr > 50 and 60 < s.x < 1220 and 60 < s.y < 900
    ]
    assert good, "no unsaturated guide star in the field"
    return good[0]


@pytest.mark.serial
def test_a_guide_pulse_moves_the_stars_by_scale_rate_and_duration(stack):
    (b, srv, mount, server, t), cam = stack
    scale = cam.PixelSizeX * 1e-3 / 240.0 * 206264.806              # 3.22"/px
    rate = t.GuideRateRightAscension * 3600                          # "/s of axis (0.5x sidereal)
    # on the sky an hour-angle step shrinks by cos(Dec); Dec steps do not (both rates are equal here)
    want_ra = rate * 2.0 * math.cos(math.radians(t.Declination)) / scale
    want_dec = t.GuideRateDeclination * 3600 * 2.0 / scale
    model = srv.cameras[0].model
    jitter, model.jitter_arcsec_2s = model.jitter_arcsec_2s, 0.0    # the geometry alone (seeing: below)
    moves = {}
    img = _expose(cam, 1.0)
    star = _guide_star(img)
    x, y = star.x, star.y
    for name, send in (("west", lambda: t.PulseGuide(GD.guideWest, 2000)),
                       ("north", lambda: t.PulseGuide(GD.guideNorth, 2000)),
                       ("east by ST-4", lambda: cam.PulseGuide(GD.guideEast, 2000)),
                       ("south by ST-4", lambda: cam.PulseGuide(GD.guideSouth, 2000))):
        send()
        assert wait(lambda: not t.IsPulseGuiding and not cam.IsPulseGuiding, 10)
        time.sleep(0.3)
        s = centroid(_expose(cam, 1.0), x, y, radius=12)
        assert s is not None, name
        moves[name] = (s.x - x, s.y - y)
        x, y = s.x, s.y
    model.jitter_arcsec_2s = jitter
    for name, (dx, dy) in moves.items():
        want = want_ra if "west" in name or "east" in name else want_dec
        assert math.hypot(dx, dy) == pytest.approx(want, rel=0.03), (name, dx, dy, want)
    # north up, west at +x on this side of the pier: the mount moving west shifts the stars east (-x),
    # moving north shifts them south (+y, rows count downward)
    assert moves["west"][0] < -0.97 * want_ra and abs(moves["west"][1]) < 0.05 * want_ra
    assert moves["north"][1] > 0.97 * want_dec and abs(moves["north"][0]) < 0.05 * want_dec
    assert moves["east by ST-4"][0] > 0.97 * want_ra and moves["south by ST-4"][1] < -0.97 * want_dec


def test_binning_and_subframes_keep_the_geometry(stack):
    (b, srv, mount, server, t), cam = stack
    full = _expose(cam, 1.0)
    star = _guide_star(full)
    cam.BinX = 2
    assert cam.BinY == 2                                     # symmetric binning
    sx, sy = int(star.x / 2) - 20, int(star.y / 2) - 15
    cam.StartX, cam.StartY, cam.NumX, cam.NumY = sx, sy, 40, 30
    try:
        sub = _expose(cam, 1.0)
    finally:
        cam.BinX = 1
        cam.StartX, cam.StartY, cam.NumX, cam.NumY = 0, 0, 1280, 960
    assert sub.shape == (40, 30)
    s = centroid(sub, star.x / 2 - sx, star.y / 2 - sy, radius=6)
    # a binned pixel k spans unbinned 2k-0.5 .. 2k+1.5: its centre is at unbinned 2k + 0.5
    assert s is not None and abs((2 * (s.x + sx) + 0.5) - star.x) < 0.6 and abs((2 * (s.y + sy) + 0.5) - star.y) < 0.6


def test_bad_inputs_give_the_alpaca_errors(stack):
    (b, srv, mount, server, t), cam = stack
    for d in (-1.0, 0.0, 4000.0):
        with pytest.raises(InvalidValueException):
            cam.StartExposure(d, True)
    with pytest.raises(InvalidValueException):
        cam.BinX = 5
    cam.StartX, cam.NumX = 1200, 200                         # beyond the 1280-pixel sensor
    try:
        with pytest.raises(InvalidValueException):
            cam.StartExposure(1.0, True)
    finally:
        cam.StartX, cam.NumX = 0, 1280
    with pytest.raises(InvalidValueException):
        cam.SetCCDTemperature = -60
    cam.StartExposure(3.0, True)
    with pytest.raises(InvalidOperationException):
        cam.ImageArray                                       # before ImageReady
    with pytest.raises(InvalidOperationException):
        cam.StartExposure(1.0, True)                         # one is running
    cam.AbortExposure()
    assert cam.CameraState == 0 and not cam.ImageReady
    finder = Camera(f"127.0.0.1:{server.port}", 1)
    with pytest.raises(NotConnectedException):
        finder.StartExposure(1.0, True)
    finder.Connected = True
    assert not finder.CanPulseGuide
    with pytest.raises(InvalidOperationException):
        finder.PulseGuide(GD.guideNorth, 100)
