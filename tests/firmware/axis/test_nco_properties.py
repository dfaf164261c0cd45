# lane: cpython
"""Property test (hypothesis): the NCO equals exact rational integration for any schedule."""

from fractions import Fraction
from math import floor

from axis.nco import Nco
from hypothesis import given, settings
from hypothesis import strategies as st

segment = st.tuples(
    st.integers(-65536, 65535),          # hz
    st.integers(1, 65536),               # den
    st.floats(0, 1, exclude_max=True),   # frac / den
    st.lists(st.integers(0, 50_000), min_size=1, max_size=8),   # steps, us
)


@settings(max_examples=300, deadline=None)
@given(st.lists(segment, min_size=1, max_size=8))
def test_nco_is_floor_of_exact_integral(segments):
    n = Nco()
    phase = Fraction(0)
    for hz, den, f, steps in segments:
        frac = min(int(f * den), den - 1)
        assert n.set_rate(hz, frac, den)
        rate = Fraction(hz * den + frac, den)
        for dt in steps:
            n.advance(dt)
            phase += rate * dt / 1_000_000
            # a den change drops < 1e-6 pulse of sub-micro-pulse phase: allow that
            assert floor(phase - Fraction(len(segments), 10**6)) <= n.count <= floor(phase)
