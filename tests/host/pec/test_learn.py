"""PEC learning on synthetic records: parts' harmonics, unknown periods, outliers, term
selection, refusals; the model's firmware form, refinement and files."""

import json
import math
from fractions import Fraction

import numpy as np
import pytest

from host.pec.learn import learn
from host.pec.model import PecModel
from host.pec.parts import chain_parts, parse_extra

PROFILE = {"worm_ratio": 338, "gearbox_ratio": 10}
PPR = Fraction(112000 * 46 * 3380, 2021)            # the MTM-500 RA axis
TRACK_HZ = 100.0
ASP = 1296000 / float(PPR)                           # arcsec per pulse


def synthetic(seconds=5 * 255, frame_s=2.0, noise_arcsec=0.3, comps=(), outliers=0, seed=1, drift=0.002):
    rng = np.random.default_rng(seed)
    t = np.arange(0, seconds, frame_s)
    m = 2_000_000 + TRACK_HZ * t
    y = drift * t / ASP + rng.normal(0, noise_arcsec / ASP, len(t))
    for period_pulses, amp_arcsec, phase in comps:
        y += amp_arcsec / ASP * np.cos(2 * math.pi * m / period_pulses - phase)
    if outliers:
        idx = rng.choice(len(t), outliers, replace=False)
        y[idx] += 40 / ASP                           # a 40" jump: a lost star
    return t, m, y


def by_part(got):
    return {(c.part, c.harmonic): c for c in got.components}


def test_parts_harmonics_and_an_unknown_period_recovered():
    parts = chain_parts(PROFILE)
    worm = float(parts[0].period_pulses(PPR))
    motor = float(parts[1].period_pulses(PPR))
    t, m, y = synthetic(comps=((worm, 1.2, 0.7), (worm / 2, 0.3, 2.1), (motor, 0.25, -1.0), (5500.0, 1.0, 0.3)),
                        outliers=6)
    got = learn(t, m, y, parts, PPR)
    c = by_part(got)
    assert set(c) == {("worm", 1), ("worm", 2), ("motor", 1), ("unknown", 1)}    # no spurious terms
    for key, amp in ((("worm", 1), 1.2), (("worm", 2), 0.3), (("motor", 1), 0.25), (("unknown", 1), 1.0)):
        x = c[key]
        assert abs(x.amplitude_pulses * ASP - amp) < 4 * x.sigma_pulses * ASP + 0.01, key
    assert abs(float(c[("unknown", 1)].period_pulses) / 5500.0 - 1) < 1e-3        # 55.0 s +- 0.05 s
    assert got.rejected >= 6                                                         # the lost-star frames
    assert got.rms_out_pulses * ASP < 0.35 and got.rms_in_pulses * ASP > 1.0
    assert got.warnings == []


def test_a_declared_part_names_the_period():
    parts = chain_parts(PROFILE, "stage:1566.62")          # 86164.09 / 55 turns per axis turn
    t, m, y = synthetic(comps=((float(PPR) / 1566.62, 1.0, 0.3),))
    got = learn(t, m, y, parts, PPR)
    assert [(x.part, x.harmonic) for x in got.components] == [("stage", 1)]


def test_weak_terms_dropped_and_short_records_warned():
    parts = chain_parts(PROFILE)
    worm = float(parts[0].period_pulses(PPR))
    t, m, y = synthetic(seconds=3 * 255, comps=((worm, 1.0, 0.0),))
    got = learn(t, m, y, parts, PPR)
    assert [(x.part, x.harmonic) for x in got.components] == [("worm", 1)]
    assert any("3.0 cycles" in w for w in got.warnings)


def test_refusals():
    parts = chain_parts(PROFILE)
    with pytest.raises(ValueError, match="at least 30"):
        learn([0, 1], [0, 1], [0, 0], parts, PPR)
    with pytest.raises(ValueError, match="did not move"):
        learn(np.arange(40.0), np.zeros(40), np.zeros(40), parts, PPR)
    with pytest.raises(ValueError, match="NaN"):
        learn(np.arange(40.0), np.arange(40.0), np.full(40, np.nan), parts, PPR)
    with pytest.raises(ValueError, match="name:turns"):
        parse_extra("stage")
    with pytest.raises(ValueError, match="unique"):
        chain_parts(PROFILE, "worm:5")


def test_firmware_form_files_and_refinement(tmp_path):
    parts = chain_parts(PROFILE)
    worm = parts[0].period_pulses(PPR)
    t, m, y = synthetic(comps=((float(worm), 1.2, 0.7),), noise_arcsec=0.1)
    model = PecModel.from_learned("ra", PPR, TRACK_HZ, learn(t, m, y, parts, PPR))
    shift, terms = model.firmware_terms()
    (per, a, b), = terms
    assert per == worm                                    # exact: 2549.23... x 10 pulses
    assert max(abs(a), abs(b)) <= 32767 < 2 * max(abs(a), abs(b))     # the finest unit that fits
    x = model.components[0]
    assert abs(a / 2 ** shift - x.a_pulses) <= 2 ** -shift and abs(b / 2 ** shift - x.b_pulses) <= 2 ** -shift
    # the model reproduces the correction it was fitted to
    want = 1.2 / ASP * np.cos(2 * math.pi * m / float(worm) - 0.7)
    assert np.max(np.abs(model.correction_pulses(m) - want)) * ASP < 0.03
    p = tmp_path / "pec.json"
    model.save(str(p))
    back = PecModel.load(str(p))
    assert back.components[0].period_pulses == worm and back.ppr == PPR
    # a residual learned while the model played adds term by term
    both = back.refined(back)
    assert abs(both.components[0].amplitude_pulses - 2 * x.amplitude_pulses) < 1e-9
    with pytest.raises(ValueError, match="learn it again"):
        back.check_board(PPR * 2)
    d = json.loads(p.read_text())
    d["components"][0]["period_pulses"] = "x"
    p.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="damaged"):
        PecModel.load(str(p))
    p.write_text("{")
    with pytest.raises(ValueError, match="not JSON"):
        PecModel.load(str(p))
