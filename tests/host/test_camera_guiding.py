"""A PHD2-style guiding run without PHD2: frames from the Alpaca guide camera, pulses to the Alpaca
mount, centroids from real pixels, and its PHD2-format log read by guidelog - in
virtual time (sim/vstack.py: board, bridge poller, camera and guider on one clock, in-process; the
Alpaca HTTP path of the camera is tested in tests/host/test_camera.py)."""

import datetime as dt
import math

import pytest
from hostutil import fast_board
from valpaca import VAlpaca

from host.ascom_bridge.camera import CameraDevice
from host.ascom_bridge.telescope import TelescopeDevice
from host.astro.astrometry import Site
from host.guiding.loop import AlpacaGuider, GuideSettings
from host.tools import guidelog, phd2log
from sim.sky import MountErrors, Sky
from sim.vstack import vstack

# 20:00: the field where two hot pixels 6 px apart passed for a star until auto-select looked for
# peaks in the 3x3 median, as PHD2 does (tests/host/test_guide_star_select.py)
UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)


def _on_a_star(vs):
    """The mount tracking an hour east of the meridian at Dec +35, the guide camera connected."""
    t = VAlpaca(TelescopeDevice(vs.mount))
    t.Tracking = True
    ra = (vs.mount.astro.last_rad(vs.mount.clock.now()) * 12 / math.pi + 1.0) % 24
    t.SlewToCoordinatesAsync(ra, 35.0)
    assert vs.until(lambda: not t.Slewing, 120)
    cam = VAlpaca(CameraDevice(vs.cameras(Sky(Site(), MountErrors.none()))[0], "guide camera"))
    cam.Connected = True
    return t, cam


def _calibrated(g, t):
    """Calibrate: each axis's rate on the sensor is the guide rate's, within 10 %."""
    cal = g.calibrate()
    # 0.5x sidereal; an hour-angle rate moves the sky cos(Dec) times as fast
    ra_px_s = t.GuideRateRightAscension * 3600 * math.cos(math.radians(t.Declination)) / g.scale
    dec_px_s = t.GuideRateDeclination * 3600 / g.scale
    ra_s, dec_s = 1000 * math.hypot(*cal.ra_px_per_ms), 1000 * math.hypot(*cal.dec_px_per_ms)
    # the periodic error (up to 0.11"/s against the 7.5"/s guide rate) and the servo's settling run
    # on during the ~30 s of each axis's calibration, as at a real mount: within 10 %
    assert ra_s == pytest.approx(ra_px_s, rel=0.1) and dec_s == pytest.approx(dec_px_s, rel=0.1), (ra_s, dec_s)
    return cal


def test_guiding_from_camera_frames_calibrates_and_holds_the_star(tmp_path):
    # the default mechanics: periodic error 1" at 55 s plus the worm's, Dec backlash 4"
    vs = vstack(tmp_path, board=fast_board(seed=21, clean_mechanics=False), seed=21, utc0=UTC0)
    b = vs.board
    t, cam = _on_a_star(vs)
    g = AlpacaGuider(cam, t, GuideSettings(exposure_s=2.0), clock=vs.polled_clock())
    cal = _calibrated(g, t)
    between = (cal.angle_deg("dec") - cal.angle_deg("ra")) % 360
    assert min(abs(between - 90), abs(between - 270)) < 5
    # a drift the guider must take out, as from a polar misalignment: 0.05"/s in Dec and in RA
    t.DeclinationRate = 0.05
    t.RightAscensionRate = 0.05 / 15 / math.cos(math.radians(t.Declination)) / 1.00273790935
    s0 = b.clock.t_us
    res = g.guide(24)
    drift_s = (b.clock.t_us - s0) / 1e6
    log_text = g.phd2_log()
    print("guided:", res, f"over {drift_s:.0f} s")
    # unguided, the star would have run off by 0.05"/s per axis x the run (>= 3.4"); guided, it is held to
    # the seeing (0.3" a 2 s frame), the periodic error the loop leaves and the proportional
    # guider's lag behind a drift (0.25" a 5 s cycle / 0.7)
    # 24 exposures of 2 s at least (and each frame's pulses): 3.4" of drift unguided
    assert res["frames"] == 24 and drift_s >= 48
    assert res["ra_rms_arcsec"] < 1.5 and res["dec_rms_arcsec"] < 1.5, res      # unguided: about 3.5"
    late = g.rows[-10:]
    for k in ("ra_px", "dec_px"):
        assert abs(sum(r[k] for r in late) / len(late)) * g.scale < 0.8, (k, res)
    path = tmp_path / "guide.txt"
    path.write_text(log_text)
    logs = phd2log.parse(log_text)
    assert len(logs) == 1 and len(logs[0].sections) == 1 and len(logs[0].sections[0].rows) == 24
    import argparse
    p = argparse.ArgumentParser()
    guidelog.add_arguments(p)
    # --section 1: the guiding section (the log's times are the guider's clock: simulated seconds)
    sec = guidelog.run(p.parse_args([str(path), "--section", "1"]))["sections"][0]
    assert sec["ra_rms_arcsec"] == pytest.approx(res["ra_rms_arcsec"], rel=0.02)
    assert sec["dec_rms_arcsec"] == pytest.approx(res["dec_rms_arcsec"], rel=0.02)


def test_on_camera_guiding_sends_its_pulses_through_the_boards_st4_pins(tmp_path):
    """PHD2's "On-camera" mount: the guider pulses the camera's ST-4 port, whose relays pull the
    board's ST-4 input pins low (sim/hal.py SimOperatorIo); the firmware samples them each tick.
    Nothing reaches the board as a Modbus guide pulse."""
    vs = vstack(tmp_path, board=fast_board(seed=22), seed=22, utc0=UTC0)
    b = vs.board
    modbus_pulses = []
    for name in ("pulse_guide", "pulse_axis"):
        real = getattr(b.mount, name)
        setattr(b.mount, name, lambda *a, _real=real, _n=name: modbus_pulses.append(_n) or _real(*a))
    t, cam = _on_a_star(vs)
    g0 = (b.ra.guide_count(), b.dec.guide_count())
    g = AlpacaGuider(cam, t, GuideSettings(exposure_s=2.0), clock=vs.polled_clock(), on_camera=True)
    _calibrated(g, t)
    t.DeclinationRate = 0.05                          # a drift to take out
    res = g.guide(10)
    print("on-camera guided:", res)
    assert res["frames"] == 10 and res["ra_rms_arcsec"] < 1.5 and res["dec_rms_arcsec"] < 1.5, res
    assert modbus_pulses == []                        # every pulse came in on the pins
    # the pin edges: each press a pair (pressed, released) on one ST-4 line, as long as the pulse
    edges = b.operator_io.edges
    presses = {}
    widths = {bit: [] for bit in range(4)}
    for t_us, bit, down in edges:
        if down:
            presses[bit] = t_us
        else:
            widths[bit].append(t_us - presses.pop(bit))
    # calibration: west then east, north (and back south if the guider needs it)
    assert not presses and widths[0] and widths[1] and (widths[2] or widths[3]), widths
    print("ST-4 pin edges:", len(edges), "first:", edges[:4],
          "press widths ms:", {bit: sorted(set(w // 1000 for w in ws))[:6] for bit, ws in widths.items()})
    # the guide counters moved by the guide rate x the time each line was held: to a pulse a press
    for axis, (pos, neg), g_start in ((b.ra, (0, 1), g0[0]), (b.dec, (2, 3), g0[1])):
        gd = axis.guide
        rate = gd.rate_hz + gd.rate_frac / gd.rate_den
        want = rate * (sum(widths[pos]) - sum(widths[neg])) / 1e6
        n = len(widths[pos]) + len(widths[neg])
        assert abs((axis.guide_count() - g_start) - want) <= max(1.0, 0.5 * n ** 0.5 + 1), (axis.name, want)
