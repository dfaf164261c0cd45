"""The simulated guide camera as an INDI CCD device (host/indi/ccd.py) on the camera domain, in real
time: INDI's tools read and set its vectors; a raw INDI client (as PHD2's INDI camera and Ekos do
it) enables BLOBs, exposes, and gets the frame as a FITS BLOB with INDI's header cards, binned and
cut as CCD_BINNING and CCD_FRAME say; its ST-4 guide vectors press the board's ST-4 pins."""

import base64
import io
import re
import socket
import time

import numpy as np
import pytest
from hostutil import alpaca_stack, wait
from indi_tools import IndiTools, indi_mark

from host.indi.server import IndiServer

pytestmark = indi_mark("indi_getprop", "indi_setprop")
CAM = "skyaxis guide camera"


@pytest.fixture(scope="module")
def ccd(tmp_path_factory):
    from host.astro.astrometry import Site
    from sim.sky import MountErrors, Sky
    sky = Sky(Site(), MountErrors.none())
    with alpaca_stack(tmp_path_factory.mktemp("ccd"), seed=52, cameras=sky) as (b, srv, mount, server, T):
        T.Connected = True
        T.Tracking = True
        cam = server.devices[("camera", 0)].c
        face = IndiServer(mount, port=0, cameras=[(CAM, cam)]).start()
        try:
            yield b, srv, mount, face, cam, IndiTools(face.port, tmp_path_factory.mktemp("home"))
        finally:
            face.stop()


def _frame(port, seconds: float, timeout_s: float = 60.0):
    """One exposure through a raw INDI client: (FITS HDU, the setBLOBVector's attributes)."""
    from astropy.io import fits
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout_s)
    q = f'"{CAM}"'
    s.sendall(f"<getProperties version='1.7' device={q}/><enableBLOB device={q}>Also</enableBLOB>"
              f"<newSwitchVector device={q} name='CONNECTION'><oneSwitch "
              f"name='CONNECT'>On</oneSwitch></newSwitchVector>"
              f"<newNumberVector device={q} name='CCD_EXPOSURE'><oneNumber name='CCD_EXPOSURE_VALUE'>{seconds}"
              f"</oneNumber></newNumberVector>".encode())
    got = b""
    t_end = time.monotonic() + timeout_s
    while b"</setBLOBVector>" not in got and time.monotonic() < t_end:
        chunk = s.recv(1 << 20)
        if not chunk:
            break
        got += chunk
    s.close()
    m = re.search(rb"<setBLOBVector[^>]*>\s*<oneBLOB ([^>]*)>([^<]*)</oneBLOB>", got)
    assert m, got[-2000:]
    attrs = dict(re.findall(rb'(\w+)="([^"]*)"', m.group(1)))
    data = base64.b64decode(m.group(2))
    assert int(attrs[b"size"]) == len(data) and attrs[b"format"] == b".fits"
    return fits.open(io.BytesIO(data))[0], got


def test_the_ccd_vectors_through_indis_tools(ccd):
    b, srv, mount, face, cam, t = ccd
    props = t.all(f"{CAM}.*.*")
    for name in ("CCD_EXPOSURE.CCD_EXPOSURE_VALUE", "CCD_ABORT_EXPOSURE.ABORT", "CCD_FRAME.WIDTH",
                 "CCD_BINNING.HOR_BIN",
                 "CCD_INFO.CCD_PIXEL_SIZE", "CCD_TEMPERATURE.CCD_TEMPERATURE_VALUE", "CCD_COOLER.COOLER_ON",
                 "CCD_FRAME_TYPE.FRAME_DARK", "CCD_CONTROLS.Gain", "UPLOAD_MODE.UPLOAD_CLIENT",
                 "TELESCOPE_TIMED_GUIDE_WE.TIMED_GUIDE_W", "DRIVER_INFO.DRIVER_INTERFACE"):
        assert f"{CAM}.{name}" in props, name
    m = cam.model
    assert float(props[f"{CAM}.CCD_INFO.CCD_MAX_X"]) == m.width and props[f"{CAM}.DRIVER_INFO.DRIVER_INTERFACE"] == "6"
    t.set(f"{CAM}.CONNECTION.CONNECT=On")
    t.set(f"{CAM}.CCD_BINNING.HOR_BIN;VER_BIN=2;2")
    assert wait(lambda: cam.bin == 2, 5, 0.1)
    t.set(f"{CAM}.CCD_CONTROLS.Gain=500")                       # out of range: refused, Alert
    assert wait(lambda: t.get(f"{CAM}.CCD_CONTROLS._STATE") == "Alert", 5, 0.1) and cam.gain == 0
    t.set(f"{CAM}.CCD_BINNING.HOR_BIN;VER_BIN=1;1")
    assert wait(lambda: cam.bin == 1, 5, 0.1)


def test_an_exposure_comes_back_as_a_fits_blob_with_indis_header(ccd):
    b, srv, mount, face, cam, t = ccd
    t.set(f"{CAM}.CONNECTION.CONNECT=On")
    m = cam.model
    t.set(f"{CAM}.CCD_BINNING.HOR_BIN;VER_BIN=2;2")
    t.set(f"{CAM}.CCD_FRAME.X;Y;WIDTH;HEIGHT=200;100;800;600")        # unbinned pixels, as INDI has them
    assert wait(lambda: (cam.bin, cam.start_x, cam.num_x) == (2, 100, 400), 5, 0.1)
    hdu, raw = _frame(face.port, 1.0)
    h = hdu.header
    print(f"\nINDI CCD1 BLOB: {hdu.data.shape} {hdu.data.dtype}, max {hdu.data.max()}, "
          f"DATE-OBS {h['DATE-OBS']}, OBJCTRA {h['OBJCTRA']}, OBJCTDEC {h['OBJCTDEC']}")
    assert hdu.data.shape == (300, 400)                                # rows y, columns x, binned
    assert h["EXPTIME"] == pytest.approx(1.0) and h["XBINNING"] == 2 and h["YBINNING"] == 2
    assert h["PIXSIZE1"] == pytest.approx(2 * m.pixel_um) and h["FOCALLEN"] == pytest.approx(m.focal_mm)
    assert h["FRAME"] == "Light" and "OBJCTRA" in h and "OBJCTDEC" in h
    assert abs(h["DEC"] - mount.pointing().dec_app * 57.29578) < 0.1
    assert re.match(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}$", h["DATE-OBS"])
    assert np.percentile(hdu.data, 99.99) > 3 * np.median(hdu.data)   # stars on the frame
    assert b'name="CCD_EXPOSURE" state="Ok"' in raw
    t.set(f"{CAM}.CCD_BINNING.HOR_BIN;VER_BIN=1;1")
    t.set(f"{CAM}.CCD_FRAME.X;Y;WIDTH;HEIGHT=0;0;{m.width};{m.height}")


def test_the_cameras_st4_guide_vectors_press_the_boards_st4_pins(ccd):
    b, srv, mount, face, cam, t = ccd
    t.set(f"{CAM}.CONNECTION.CONNECT=On")
    with srv.lock:
        n0 = len(b.operator_io.edges)
    t.set(f"{CAM}.TELESCOPE_TIMED_GUIDE_WE.TIMED_GUIDE_W;TIMED_GUIDE_E=300;0")
    assert wait(lambda: t.get(f"{CAM}.TELESCOPE_TIMED_GUIDE_WE._STATE") == "Ok", 10, 0.1)
    with srv.lock:
        edges = b.operator_io.edges[n0:]
    assert [(bit, down) for _, bit, down in edges] == [(0, True), (0, False)]     # RA+ (west), 300 ms
    assert edges[1][0] - edges[0][0] == 300_000
