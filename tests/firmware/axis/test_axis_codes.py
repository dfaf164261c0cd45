"""axis.py's compile-time copies of the mode and reason codes are codes.py's numbers (both lanes)."""

from axis import codes as C


def test_axis_constants_are_the_codes():
    import axis.axis as A
    names = [n for n in dir(A) if n.startswith("_MODE_") or n.startswith("_REASON_")]
    if not names:                      # MicroPython folds _NAME = const() away: nothing to compare
        return
    assert len(names) >= 10
    for n in names:
        assert getattr(A, n) == getattr(C, n[1:]), n
