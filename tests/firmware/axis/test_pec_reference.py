# lane: cpython
"""The firmware's integer PEC against floating point: the sine table, the evaluated
correction and the modulated rate (CPython: math is the reference)."""

import math

from axis.pec import Pec
from axis.sine import _Q, cos_q14, sin_q14


def test_sine_table_is_the_rounded_quarter_wave():
    assert len(_Q) == 257
    for i, v in enumerate(_Q):
        assert v == round(16384 * math.sin(math.pi / 2 * i / 256))


def test_interpolated_sine_within_one_unit_everywhere():
    worst = 0.0
    for q in range(-16384, 2 * 16384):
        a = 2 * math.pi * q / 16384
        worst = max(worst, abs(sin_q14(q) - 16384 * math.sin(a)), abs(cos_q14(q) - 16384 * math.cos(a)))
    assert worst <= 1.0


def test_evaluated_correction_matches_the_float_model():
    pec = Pec(10)
    pec.set_shift(10)
    terms = ((5152000, 2021, 3000, -2000), (5152000, 2 * 2021, 700, 400), (51520000, 2021, -9000, 5000),
             (550000, 100, 1024, 0))
    x0 = 3_456_789
    for k, (pn, pd, a, b) in enumerate(terms):
        assert pec.set_term(k, pn, pd, a, b, 0, x0)
    x = x0
    worst = 0.0
    for dx in (0, 1, 7, 100, 1000, 4095, 5000, -300, -20000, 123456):
        pec.advance(dx)
        x += dx
        want = sum(a * math.cos(2 * math.pi * x * pd / pn) + b * math.sin(2 * math.pi * x * pd / pn)
                   for pn, pd, a, b in terms)
        worst = max(worst, abs(pec.evaluate(0) - want))
    # the phase is resolved to 1/16384 cycle and the sine to one unit in 16384; each
    # product rounds to half a unit: amp * (2 pi + 1) / 16384 + 1 per term, in 1/1024 pulse
    bound = sum(math.hypot(a, b) * (2 * math.pi + 1) / 16384 + 1 for _, _, a, b in terms)
    assert worst <= bound and bound < 12


def test_the_modulated_nco_follows_the_correction_to_a_fraction_of_a_pulse():
    pec = Pec(10)
    pec.set_shift(8)
    pec.set_term(0, 5152000, 2021, 6 * 256, 0, 0, 0)
    worst = 0.0
    x = 0
    for i in range(6000):
        pec.update(True, 1, 65536)
        pec.nco.advance(10000)
        pec.advance(1)                    # 100 pulses/s
        x += 1
        if i > 100:
            pos = pec.nco.count + pec.nco._acc_up / 1e6
            want = 6 * math.cos(2 * math.pi * x * 2021 / 5152000)
            worst = max(worst, abs(pos - want))
    assert worst < 0.05                    # pulses
