"""Issue 13 goal: PEC learned from 5 worm periods of guiding on the simulated mount (default
error sources: 1" at 55 s, the worm's 1.2" + 0.3") leaves <= 0.1" RMS periodic error in
unguided tracking; learned from a bridge's view (pulses only) it takes a second pass."""

import datetime as dt
from fractions import Fraction

import pytest

from host.link.client import pec_period_words
from host.pec.learn import learn
from host.pec.model import PecModel
from host.pec.parts import chain_parts
from sim.board import Board
from sim.pec_run import detrended_rms, guide_and_record, unguided_error

WORM_S = 86164.0905 / 338


def _tracking_board(seed):
    b = Board(seed=seed)
    b.calibrate()
    b.set_time(dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC))
    b.mount.set_tracking(True)
    b.run(5)
    return b


def _play(b, model):
    ax = b.mount.ra
    shift, terms = model.firmware_terms()
    ax.pec_clear()
    for slot, (per, a, c) in enumerate(terms):
        pn, pd = pec_period_words(per)
        assert ax.pec_term(slot, pn, pd, a, c, 0) == 0
    assert ax.pec_config(shift, 1) == 0
    b.run(10)


def _learn(b, with_offsets, cycles=5.0):
    ax = b.mount.ra
    ppr = Fraction(ax.cfg.ppr_num, ax.cfg.ppr_den)
    parts = chain_parts(ax.cfg.profile)
    t, m, y = guide_and_record(b, cycles * WORM_S, with_offsets=with_offsets)
    got = learn(t, m, y, parts, ppr)
    return PecModel.from_learned("ra", ppr, 100.0, got), got


def test_five_guided_worm_periods_bring_unguided_pe_below_a_tenth_arcsec():
    b = _tracking_board(seed=2)
    t0, e0 = unguided_error(b, 2 * WORM_S)
    before = detrended_rms(t0, e0)
    model, got = _learn(b, with_offsets=True)
    comps = {(c.part, c.harmonic): c for c in model.components}
    asp = model.arcsec_per_pulse
    # the diagnosis of seed 000 §5.1, automated: the worm's two harmonics by name, and the 55 s
    # error as a period no declared part has
    assert set(comps) == {("worm", 1), ("worm", 2), ("unknown", 1)}
    assert abs(comps[("worm", 1)].amplitude_pulses * asp - 1.2) < 0.08
    assert abs(comps[("worm", 2)].amplitude_pulses * asp - 0.3) < 0.08
    assert abs(comps[("unknown", 1)].amplitude_pulses * asp - 1.0) < 0.08
    assert abs(float(comps[("unknown", 1)].period_pulses) / 100.0 - 55.0) < 0.1
    _play(b, model)
    t1, e1 = unguided_error(b, 3 * WORM_S)
    after = detrended_rms(t1, e1)
    print(f"unguided periodic error {before:.3f}\" RMS without PEC, {after:.3f}\" with it")
    assert before > 0.9
    assert after <= 0.1
    assert b.mount.ra.pec.applied and b.mount.ra.mode == 4


@pytest.mark.parametrize("seed", [3])
def test_pulses_only_needs_a_second_pass_while_playing(seed):
    """What a bridge sees (the pulses, not the star offsets) carries the guider's lag: the first
    model is close, the second, learned while the first plays, is the residual and refines it."""
    b = _tracking_board(seed)
    model, _ = _learn(b, with_offsets=False)
    _play(b, model)
    t1, e1 = unguided_error(b, WORM_S)
    first = detrended_rms(t1, e1)
    residual, _ = _learn(b, with_offsets=False)
    model = model.refined(residual)
    _play(b, model)
    t2, e2 = unguided_error(b, WORM_S)
    second = detrended_rms(t2, e2)
    print(f"pulses only: {first:.3f}\" after one pass, {second:.3f}\" after two")
    assert first <= 0.35
    assert second <= 0.1 and second < first
