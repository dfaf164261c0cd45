"""PEC learned on the simulated mount by guiding, played, and the unguided error before and after.

Default error sources of the simulated RA drive: 1" at 55 s (the motor) and the
worm's 1.2" + 0.3" harmonics.  The scenario measures the unguided error for three
worm periods, guides for --cycles worm periods recording what the bridge would
(the guide pulses and the motor coordinate), learns the model with the pec tool's
analysis (host/pec), loads it into the board as the bridge does, and measures the
unguided error again.  --save writes the model as python -m host.tools pec --save
does; --plot-dir the record and the before/after plots.
"""

from __future__ import annotations

import datetime as dt
import os
from fractions import Fraction

from host.link.client import pec_period_words
from host.pec.learn import learn
from host.pec.model import PecModel
from host.pec.parts import chain_parts
from host.tools import pec as tool


def add_arguments(p) -> None:
    p.add_argument("--cycles", type=float, default=5.0, help="guided worm periods to learn from (default 5)")
    p.add_argument("--harmonics", type=int, default=3, help="harmonics fitted per declared part (default 3)")
    p.add_argument("--parts", default="", help="extra rotating parts, name:turns_per_axis_turn, comma separated")
    p.add_argument("--save", help="write the learned model (JSON) here")
    p.add_argument("--plot-dir", help="write the record/model and before/after plots (PNG) here")


def run(a) -> dict:
    if not 1 <= a.cycles <= 50:
        raise ValueError(f"--cycles {a.cycles} out of range 1..50 worm periods")
    from sim.board import Board
    from sim.pec_run import detrended_rms, guide_and_record, unguided_error
    b = Board()
    b.calibrate()
    b.set_time(dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC))
    b.mount.set_tracking(True)
    b.run(5)
    ax = b.mount.ra
    ppr = Fraction(ax.cfg.ppr_num, ax.cfg.ppr_den)
    parts = chain_parts(ax.cfg.profile, a.parts)
    worm_s = parts[0].period_sidereal_s()
    t0, e0 = unguided_error(b, 3 * worm_s)
    t, m, y = guide_and_record(b, a.cycles * worm_s)
    got = learn(t, m, y, parts, ppr, harmonics=a.harmonics)
    model = PecModel.from_learned("ra", ppr, float(ax.cfg.track_hz), got, source="simulated guiding")
    shift, terms = model.firmware_terms()
    for slot, (per, ca, cb) in enumerate(terms):
        pn, pd = pec_period_words(per)
        ax.pec_term(slot, pn, pd, ca, cb, 0)
    ax.pec_config(shift, 1)
    b.run(10)
    t1, e1 = unguided_error(b, 3 * worm_s)
    out = tool.summary(model, got, parts)
    out.update(unguided_before_rms_arcsec=detrended_rms(t0, e0), unguided_after_rms_arcsec=detrended_rms(t1, e1),
               guided_cycles=a.cycles)
    if a.save:
        model.save(a.save)
        out["saved"] = a.save
    if a.plot_dir:
        from host.pec.plot import plot_before_after, plot_record
        os.makedirs(a.plot_dir, exist_ok=True)
        out["plots"] = [plot_record(t, m, y, model, os.path.join(a.plot_dir, "pec_record.png")),
                        plot_before_after(t0, e0, t1, e1, os.path.join(a.plot_dir, "pec_before_after.png"),
                                          "simulated mount: unguided RA tracking, PEC off and on")]
    return out


report = tool.report
