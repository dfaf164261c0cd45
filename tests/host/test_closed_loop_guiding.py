"""Closed-loop guiding: a simulated guide camera and a PHD2-style guider, pulses through Alpaca.

The camera measures the star's offset from the mount's *true* pointing (the
1", 55 s periodic error, backlash, servo lag; a Dec drift as from polar
misalignment; 0.3" RMS seeing noise), every 2 s exposure; the guider sends
PulseGuide through the Alpaca telescope, the bridge over Modbus to the board - all in virtual time
(sim/vstack.py: the board, the bridge's poller, the camera and the guider on one clock, in-process).
Reported: the RMS of the true RA pointing error while guided (goal <= 0.3")
and a guide graph (build/artifacts/guide_graph.png).
"""

import math
import os
import statistics

from alpaca.telescope import GuideDirections
from hostutil import fast_board
from valpaca import VAlpaca

from host.ascom_bridge.telescope import TelescopeDevice
from sim.guide_camera import GuideCamera
from sim.guider import Guider, PredictiveGuider
from sim.vstack import vstack

EXPOSURE_S = 2.0
GUIDED_S = 360.0
ART = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                   "build", "artifacts")


def run_guiding(tmp_path, predictive=False):
    # the slew is not the subject: the fast-slewing board, its mechanics (PE, backlash) kept
    vs = vstack(tmp_path, board=fast_board(seed=31, clean_mechanics=False), seed=31)
    T = VAlpaca(TelescopeDevice(vs.mount))
    T.Tracking = True
    dec = 30.0
    T.SlewToCoordinatesAsync((T.SiderealTime - 0.5) % 24, dec)
    assert vs.until(lambda: not T.Slewing, 60)
    vs.poll(10.0)                                     # settled
    cam = GuideCamera(vs.board, dec, side_sign=1 if T.SideOfPier == 0 else -1, dec_drift_arcsec_s=0.01)
    rate = T.GuideRateRightAscension * 3600
    g = PredictiveGuider(guide_rate_arcsec_s=rate) if predictive else Guider(guide_rate_arcsec_s=rate)
    frames = []
    n = int(GUIDED_S / EXPOSURE_S)
    for i in range(n):
        t0, t1 = i * EXPOSURE_S, (i + 1) * EXPOSURE_S
        assert vs.until(lambda: cam.samples and cam.samples[-1][0] >= t1, 2 * EXPOSURE_S, period_s=0.02)
        ra_off, dec_off = cam.expose(t0, t1)
        pulses = g.corrections(ra_off, dec_off)
        for d, ms in pulses:
            T.PulseGuide(GuideDirections(d), ms)
        frames.append((t1, ra_off, dec_off, pulses))
    return frames, list(cam.samples)


def plot(frames, samples, path, rms_ra, rms_dec):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
    t = [s[0] for s in samples]
    a1.plot(t, [s[1] for s in samples], lw=0.8, color="tab:blue", label="true RA error")
    a1.plot(t, [s[2] for s in samples], lw=0.8, color="tab:red", label="true Dec error")
    a1.plot([f[0] for f in frames], [f[1] for f in frames], ".", ms=3, color="tab:blue", alpha=0.5,
            label="measured RA (with 0.3\" seeing)")
    a1.plot([f[0] for f in frames], [f[2] for f in frames], ".", ms=3, color="tab:red", alpha=0.5,
            label="measured Dec")
    a1.set_ylabel("offset, arcsec")
    a1.set_title(f"guided: true RA RMS {rms_ra:.3f}\", Dec RMS {rms_dec:.3f}\" "
                 "(1\" 55 s periodic error, 0.01\"/s Dec drift, 2 s exposures)")
    a1.legend(fontsize=8, ncol=2)
    a1.grid(alpha=0.3)
    for f in frames:
        for d, ms in f[3]:
            sign = 1 if d in (0, 3) else -1
            a2.bar(f[0], sign * ms, width=1.2, color="tab:blue" if d >= 2 else "tab:red")
    a2.set_ylabel("pulse, ms (RA blue: +W, Dec red: +N)")
    a2.set_xlabel("time, s (simulated)")
    a2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def rms(samples, k, t_from):
    sel = [s[k] for s in samples if s[0] >= t_from]
    return math.sqrt(statistics.fmean(v * v for v in sel))


def test_closed_loop_guiding_rms(tmp_path):
    """PHD2's default Hysteresis guiding, and with Predictive PEC (period entered, as in PHD2)."""
    results = {}
    for name, predictive in (("hysteresis", False), ("predictive PEC", True)):
        frames, samples = run_guiding(tmp_path, predictive)
        t_from = 60 if not predictive else 120                 # PPEC learns over 1.5 periods first
        r_ra, r_dec = rms(samples, 1, t_from), rms(samples, 2, t_from)
        results[name] = (r_ra, r_dec)
        png = os.path.join(ART, f"guide_graph_{name.split()[0]}.png")
        plot(frames, samples, png, r_ra, r_dec)
        print(f"{name}: guided {GUIDED_S:.0f} s, true RA error RMS {r_ra:.3f}\", Dec {r_dec:.3f}\", "
              f"{sum(len(f[3]) for f in frames)} pulses; graph {png}")
    unguided = 0.866 / math.sqrt(2)        # 1" periodic error at Dec 30: 0.61" RMS unguided
    assert results["hysteresis"][0] < 0.7 * unguided            # guiding works, in the right sense
    assert results["predictive PEC"][0] <= 0.3                  # the goal
    assert max(r[1] for r in results.values()) <= 0.4
