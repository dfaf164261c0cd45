"""The guider's auto-select never takes hot pixels for a star (found at UTC 20:00 in the camera
guiding run: two hot pixels 6 px apart, a centroid window's "wide star" between them, picked;
calibration then 'moved' a star fixed on the chip and failed)."""

from types import SimpleNamespace as NS

import numpy as np

from host.guiding.loop import AlpacaGuider, GuideSettings
from host.guiding.stars import detect, median_3x3


def frame(seed=3, w=320, h=240):
    rng = np.random.default_rng(seed)
    img = rng.normal(100.0, 3.0, (w, h))
    gx, gy = np.mgrid[0:w, 0:h]
    # a real star, FWHM 2.5 px, peak ~250 ADU above the sky
    img += 250.0 * np.exp(-((gx - 200.3) ** 2 + (gy - 150.6) ** 2) / (2 * (2.5 / 2.3548) ** 2))
    # two hot pixels 6 px apart, far from it, together brighter than the star
    img[100, 77] += 1500.0
    img[100, 83] += 1500.0
    return np.rint(img).astype(np.int32)


def guider():
    cam = NS(PixelSizeX=3.75, BinX=1, CameraXSize=320, CameraYSize=240, MaxADU=65535,
             FullWellCapacity=20000.0, ElectronsPerADU=0.3, StartX=0, StartY=0, NumX=320, NumY=240)
    return AlpacaGuider(cam, None, GuideSettings(), clock=NS(sleep=lambda s: None, monotonic=lambda: 0.0))


def test_the_raw_frame_shows_the_hot_pair_as_a_candidate():
    # the hazard is real: found on the frame itself, the pair is a candidate as bright as the star
    stars = detect(frame(), edge=24)
    assert any(abs(s.x - 100) < 1 and abs(s.y - 80) < 2 for s in stars)


def test_auto_select_takes_the_star_not_the_hot_pixels():
    st = guider().select(frame())
    assert abs(st.x - 200.3) < 0.2 and abs(st.y - 150.6) < 0.2


def test_median_3x3_removes_hot_pixels_and_keeps_a_star_core():
    img = frame()
    m = median_3x3(img)
    assert m[100, 77] < 115 and m[100, 83] < 115          # a lone hot pixel: gone into the sky
    assert m[200, 151] > 200                               # the star's core: still far above it
    assert m.shape == img.shape
