# lane: cpython
"""CPython lane: the firmware's integer GMST/LMST against live pyerfa."""

import importlib.util
import math
import os
import random

import erfa
from axis import sidereal as S

_spec = importlib.util.spec_from_file_location(
    "fw_sidereal_vectors", os.path.join(os.path.dirname(__file__), "test_sidereal.py"))
_vec = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_vec)


def erfa_gmst_ms(day, ms, tt_minus_ut1_s=69.184):
    jd1 = 2451544.5 + day
    jd2 = ms / 86400000
    g = erfa.gmst06(jd1, jd2, jd1, jd2 + tt_minus_ut1_s / 86400)
    return g / (2 * math.pi) * 86400000


def wrap_ms(d):
    return (d + 43200000) % 86400000 - 43200000


def test_vectors_are_erfas():
    for day, ms, ref_us in _vec.VECTORS:
        assert abs(erfa_gmst_ms(day, ms) * 1000 - ref_us) < 1


def test_1000_random_instants_2000_2100_within_1ms():
    rng = random.Random(20261213)
    worst = 0.0
    for _ in range(1000):
        day = rng.randint(0, 36524)
        ms = rng.randint(0, 86399999)
        lon_mas = rng.randint(-648000000 + 1, 648000000)
        got = S.lmst_u(day, ms, lon_mas) / 1e9
        ref = erfa_gmst_ms(day, ms) + lon_mas / 15
        worst = max(worst, abs(wrap_ms(got - ref)))
    print(f"worst |LMST - ERFA gmst06| over 1000 instants: {worst * 1000:.1f} us")
    assert worst <= 1.0
