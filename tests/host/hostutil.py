"""Shared helpers for the host tests: waiting on a condition, the virtual-board + bridge stack."""

import contextlib
import time

from alpaca.telescope import Telescope

from host import wiring
from host.ascom_bridge.alpaca import AlpacaServer
from host.ascom_bridge.telescope import TelescopeDevice
from host.mount.model import MountModel
from sim.board import Board
from sim.serve import VirtualBoardServer


def wait(pred, timeout_s, step_s=0.02):
    """Poll pred() until true (True) or timeout_s passes (False)."""
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if pred():
            return True
        time.sleep(step_s)
    return False


def wait_camera(srv, cam, t_s, step_s=0.002):
    """Wait until the simulated guide camera has sampled up to t_s (simulated seconds)."""
    while True:
        with srv.lock:
            last = cam.samples[-1][0] if cam.samples else -1
        if last >= t_s:
            return
        time.sleep(step_s)


def pty_mount(path, clock=None, **kw):
    """A bridge's mount model on a pty (the wall clock unless another is given)."""
    clock = clock or wiring.WallClock()
    return MountModel(wiring.board_client(path, clock=clock), clock, **kw)


def fast_board(seed=4, clean_mechanics=True):
    """A board whose axes slew at 2.5 deg/s (the pulse output allows 2.7) and accelerate at 3 deg/s^2, for
    tests where the slew
    itself is not the subject; clean_mechanics: no backlash and no periodic error (pointing
    tests: they are not pointing-model terms)."""
    from sim.board import default_dec, default_ra
    ra, dec = default_ra(), default_dec()
    for a in (ra, dec):
        a.profile["slew_mdeg_s"] = 2500
        a.profile["accel_mdeg_s2"] = 3000
        if clean_mechanics:
            a.mech.backlash_arcsec = 0.0
            a.mech.pe = []
    return Board(ra, dec, link=True, seed=seed)


def vobservatory(tmp_path, board, sky=None, utc0=None, seed=11, **mount_kw):
    """The virtual observatory in virtual time (sim/vstack.py): the calibrated board, the bridge's
    mount on the in-process port, its Alpaca telescope and (with a sky) cameras 0 guide and 1 finder,
    driven in-process member by member (VAlpaca), and the clock for the actors beside it (a guider,
    a plate-solving run), which runs the bridge's poller while they wait. Returns (vs, telescope,
    cameras, clock)."""
    from valpaca import VAlpaca

    from host.ascom_bridge.camera import CameraDevice
    from sim.vstack import UTC0, vstack
    vs = vstack(tmp_path, board=board, seed=seed, utc0=utc0 or UTC0, **mount_kw)
    t = VAlpaca(TelescopeDevice(vs.mount))
    cams = [VAlpaca(CameraDevice(c, c.name)) for c in vs.cameras(sky)] if sky is not None else []
    return vs, t, cams, vs.polled_clock()


@contextlib.contextmanager
def alpaca_stack(tmp_path, seed=11, speed=1.0, board=None, utc0=None, cameras=None, console_hz=None, **mount_kw):
    """A calibrated virtual board on a pty, the bridge on it, and an alpyca Telescope (not connected).

    utc0: run the bridge on the simulation's clock (SimUtcClock from this UTC), as a
    faster-than-real-time run needs.  cameras: a sim.sky.Sky -- serve the simulated guide
    camera (Alpaca camera 0) and finder (camera 1) seeing that sky; srv.cameras lists them.
    console_hz: serve the web console (host/console) with this update rate."""
    b = board or Board(link=True, seed=seed)
    b.calibrate()                          # faster than real time, before the clock is paced
    srv = VirtualBoardServer(b, pty=True, speed=speed).start()
    clock = wiring.WallClock()
    if utc0 is not None:
        from sim.serve import SimUtcClock
        clock = SimUtcClock(srv, utc0)
        mount_kw.update(time_check_s=0)
    mount = MountModel(wiring.board_client(srv.pty_path, clock=clock), clock,
                       state_path=str(tmp_path / "bridge.json"), **mount_kw)
    devices = {("telescope", 0): TelescopeDevice(mount)}
    srv.cameras = []
    if cameras is not None:
        from host.ascom_bridge.camera import CameraDevice
        from sim.camera import sim_cameras
        cams = sim_cameras(srv, cameras, mount.clock.now, st4=cameras.mount == "equatorial")
        srv.cameras = [c.driver for c in cams]
        devices.update({("camera", i): CameraDevice(c, c.name) for i, c in enumerate(cams)})
    web = None
    if console_hz is not None:
        from host.console.app import ConsoleApp
        web = ConsoleApp(mount, hz=console_hz)
    server = AlpacaServer(devices, port=0, discovery_port=0, web=web).start()
    try:
        yield b, srv, mount, server, Telescope(f"127.0.0.1:{server.port}", 0)
    finally:
        server.stop()
        mount.disconnect()
        srv.stop()


def goto_miss_arcsec(mount, ra_h: float, dec_deg: float) -> tuple:
    """How far the mount's pointing is from a goto's target: (RA on the sky, Dec), arcsec."""
    import math
    p = mount.pointing()
    d_ra = ((math.degrees(p.ra_app) / 15 - ra_h + 12) % 24 - 12) * 54000 * math.cos(math.radians(dec_deg))
    return d_ra, (math.degrees(p.dec_app) - dec_deg) * 3600
