"""PEC in simulation: guide the simulated mount to learn its periodic error, then track unguided.

``guide_and_record`` runs a proportional guider on the simulated guide camera (the
true pointing error plus seeing, sim/guide_camera.py) for a number of seconds and
returns the learning samples a real guider would give: the corrections it sent
(through the firmware's pulse-guide command) minus the offset it still measured,
at the middle of every exposure, with the board's motor coordinate there.
``unguided_error`` tracks without guiding and returns the true RA-axis error
per control tick (arcsec), for the before/after figures.
"""

from __future__ import annotations

import math

import numpy as np

from host.pec.record import Recorder, cumulative_pulses
from sim.guide_camera import GuideCamera


def motor_coordinate(board) -> int:
    ax = board.mount.ra
    return ax.x + ax.motor_minus_x()


def guide_and_record(board, seconds: float, dec_deg: float = 30.0, frame_s: float = 2.0,
                     aggression: float = 0.7, seeing_arcsec: float = 0.3, seed: int = 3,
                     with_offsets: bool = True):
    """Guided tracking; returns (t, M, y) with y the correction needed, pulses (+X): the pulses
    sent minus the offset still measured (with_offsets, as a PHD2 log has it) or the pulses
    alone (what a bridge sees)."""
    cam = GuideCamera(board, dec_deg, seeing_rms_arcsec=seeing_arcsec, seed=seed)
    ax = board.mount.ra
    cfg = ax.cfg
    k = float(cfg.ppr_num) / cfg.ppr_den / 1296000.0           # pulses per axis arcsec
    g = ax.guide
    rate_hz = g.rate_hz + g.rate_frac / g.rate_den              # guide rate, pulses/s
    cosd = math.cos(math.radians(dec_deg))
    rec = Recorder()
    rec.start()
    t, mm, r = [], [], []
    t_now = 0.0
    while t_now + frame_s <= seconds:
        m0 = motor_coordinate(board)
        board.run(frame_s)
        m1 = motor_coordinate(board)
        ra_sky, _ = cam.expose(t_now, t_now + frame_s)
        err_axis = ra_sky / cosd                                 # + = the mount points west (+X)
        mid = t_now + frame_s / 2
        t.append(mid)
        mm.append((m0 + m1) / 2)
        r.append(err_axis)
        t_now += frame_s
        move = -aggression * err_axis                            # arcsec of axis to move
        ms = int(round(abs(move) * k / rate_hz * 1000))
        if ms >= 5:
            ms = min(ms, int(frame_s * 900))
            direction = 3 if move > 0 else 2                     # W = +X, E = -X
            board.mount.pulse_guide(direction, ms)
            rec.pulse(t_now, rate_hz if move > 0 else -rate_hz, ms / 1000)
    board.observers.remove(cam._sample)
    y = [cumulative_pulses(rec.pulses, tt) - (ri * k if with_offsets else 0.0) for tt, ri in zip(t, r)]
    return np.array(t), np.array(mm), np.array(y)


def unguided_error(board, seconds: float, dec_deg: float = 30.0):
    """(t, true RA-axis pointing error in arcsec) per control tick of unguided tracking."""
    cam = GuideCamera(board, dec_deg, seeing_rms_arcsec=0.0)
    board.run(seconds)
    board.observers.remove(cam._sample)
    s = np.array(cam.samples)
    return s[:, 0], s[:, 1] / math.cos(math.radians(dec_deg))


def detrended_rms(t, e) -> float:
    """RMS about the best straight line: the periodic part (and pulse quantisation) of the error."""
    c = np.polyfit(t, e, 1)
    return float(np.std(e - np.polyval(c, t)))
