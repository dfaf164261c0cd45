"""PEC through the bridge: Alpaca actions record the pulses a guider sends, learn, play, save,
load, plot and clear; LX200 :$QZ commands; backlash through the action - in virtual time (sim/vstack.py:
board, bridge and guider on one clock, in-process; the pec tool reaches the bridge over real HTTP)."""

import datetime as dt
import json
import math
from fractions import Fraction

import pytest
from alpaca.telescope import GuideDirections
from hostutil import vobservatory

from host.ascom_bridge.alpaca import AlpacaServer
from host.mount import errors as E
from sim.board import Board, default_dec, default_ra
from sim.guide_camera import GuideCamera
from sim.servo import PeriodicTerm

UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)
MOTOR_TURNS = 3380                  # motor turns per axis turn: a 25.5 s period at sidereal


def _board():
    ra, dec = default_ra(), default_dec()
    ra.mech.pe = [PeriodicTerm(1.5, MOTOR_TURNS, 0.4)]      # 1.5" at the motor's period only
    ra.mech.backlash_arcsec = 0.0
    return Board(ra, dec, link=True, seed=21)


def _guide(vs, cam, T, t_from, seconds, frame_s=1.0, aggression=0.7):
    rate = T.GuideRateRightAscension * 3600                 # arcsec/s on the axis
    cosd = math.cos(math.radians(cam.dec_deg))
    n = int(seconds / frame_s)
    for i in range(n):
        t0, t1 = t_from + i * frame_s, t_from + (i + 1) * frame_s
        assert vs.until(lambda: cam.samples and cam.samples[-1][0] >= t1, 2 * frame_s, period_s=0.02)
        ra_off, _ = cam.expose(t0, t1)
        move = -aggression * ra_off / cosd
        ms = int(round(abs(move) / rate * 1000))
        if ms >= 5:
            T.PulseGuide(GuideDirections.guideWest if move > 0 else GuideDirections.guideEast, min(ms, 900))
    return t_from + n * frame_s


def _rms_detrended(samples, t_from, t_to, cosd):
    import numpy as np
    s = np.array([x for x in samples if t_from <= x[0] < t_to])
    e = s[:, 1] / cosd
    return float(np.std(e - np.polyval(np.polyfit(s[:, 0], e, 1), s[:, 0])))


def test_record_learn_play_through_alpaca(tmp_path):
    model_path = tmp_path / "pec.json"
    vs, T, _, _ = vobservatory(tmp_path, _board(), utc0=UTC0, seed=21, pec_path=str(model_path))
    mount = vs.mount

    def wait(cond, seconds):
        return vs.until(cond, seconds)
    with pytest.raises(E.InvalidOperation, match="tracking"):
        T.Action("skyaxis:pec.record", "start")           # not tracking: refused, named
    T.Tracking = True
    assert wait(lambda: mount.fresh().ra.mode_name == "tracking", 5)
    with pytest.raises(E.InvalidOperation, match="no PEC model"):
        T.Action("skyaxis:pec.play", "on")
    cam = GuideCamera(vs.board, 0.0, seeing_rms_arcsec=0.15)
    t = _guide(vs, cam, T, 0.0, 10.0)                    # settle the guider
    T.Action("skyaxis:pec.record", "start")
    t = _guide(vs, cam, T, t, 4 * 25.5)                  # 4 motor periods guided
    rec_path = tmp_path / "rec.csv"
    T.Action("skyaxis:pec.record", f"save {rec_path}")
    r = json.loads(T.Action("skyaxis:pec.learn", ""))
    motor = [c for c in r["model"]["components"] if c["part"] == "motor" and c["harmonic"] == 1]
    assert motor and abs(motor[0]["amplitude_arcsec"] - 1.5) < 0.3
    assert abs(motor[0]["period_s"] - 86164.0905 / MOTOR_TURNS) < 0.01
    assert wait(lambda: mount.fresh().ra.pec_playing, 3) and model_path.exists()
    # unguided: with the model playing against without
    t_now = cam.samples[-1][0]
    vs.poll(51.0)
    samples = list(cam.samples)
    with_pec = _rms_detrended(samples, t_now + 2, t_now + 50, 1.0)
    T.Action("skyaxis:pec.play", "off")
    assert wait(lambda: not mount.fresh().ra.pec_playing, 3)
    vs.poll(51.0)
    samples = list(cam.samples)
    without = _rms_detrended(samples, t_now + 54, t_now + 102, 1.0)
    print(f"bridge-learned PEC: unguided {without:.3f}\" RMS without, {with_pec:.3f}\" with")
    assert without > 0.9 and with_pec < 0.5 * without
    # files, plot, bad input
    png = tmp_path / "pec.png"
    T.Action("skyaxis:pec.plot", str(png))
    assert png.stat().st_size > 10000
    saved = tmp_path / "copy.json"
    T.Action("skyaxis:pec.save", str(saved))
    with pytest.raises(E.InvalidValue, match="cannot load"):
        T.Action("skyaxis:pec.load", str(tmp_path / "missing.json"))
    with pytest.raises(E.InvalidValue, match="'on' or 'off'"):
        T.Action("skyaxis:pec.play", "maybe")
    T.Action("skyaxis:pec.clear", "")
    assert wait(lambda: not mount.fresh().ra.pec_playing, 3)
    r = json.loads(T.Action("skyaxis:pec.load", str(saved)))
    assert r["model"] and wait(lambda: mount.fresh().ra.pec_playing, 3)
    # LX200 (OnStep's PEC commands) on the same bridge
    from host.lx200.session import Lx200Session
    lx = Lx200Session(mount)
    assert lx.feed(b":$QZ?#") == b"P#"
    assert lx.feed(b":$QZ-#") == b"" and lx.feed(b":$QZ?#") == b"I#"
    assert lx.feed(b":$QZ/#") == b"" and lx.feed(b":$QZ?#") == b"R#"
    assert lx.feed(b":$QZZ#") == b"" and lx.feed(b":$QZ?#") == b"I#"
    # backlash through the action: the board takes it up, in pulses
    r = json.loads(T.Action("skyaxis:backlash", "dec 4.0 300"))
    assert r["backlash_arcsec"]["dec"] == 4.0 and wait(lambda: mount.fresh().dec.backlash_set, 3)
    with pytest.raises(E.InvalidValue, match="ra\\|dec"):
        T.Action("skyaxis:backlash", "dec")
    with pytest.raises(E.InvalidValue, match="out of range"):
        T.Action("skyaxis:backlash", "ra 1000")
    # the tool learns from the saved record as the bridge did, and loads it through the bridge
    from host.tools.__main__ import main
    T.Action("skyaxis:pec.clear", "")
    assert wait(lambda: not mount.fresh().ra.pec_playing, 3)
    tool_model = tmp_path / "tool.json"
    # over real HTTP: the server's thread serves the tool while this one waits for it, so the
    # virtual time line has one driver at a time
    server = AlpacaServer({("telescope", 0): T._dev}, port=0, discovery_port=0).start()
    try:
        assert main(["pec", "--record", str(rec_path), "--save", str(tool_model),
                     "--bridge", f"127.0.0.1:{server.port}", "--json"]) == 0
        assert wait(lambda: mount.fresh().ra.pec_playing, 3)
        assert main(["pec", "--record", str(rec_path), "--bridge", f"127.0.0.1:{server.port}"]) == 2
    finally:
        server.stop()
    from host.pec.record import Recorder
    rec = Recorder.load(str(rec_path))
    assert rec.meta["worm_ratio"] == 338 and Fraction(rec.meta["ppr"]) > 0 and len(rec.pulses) > 20
