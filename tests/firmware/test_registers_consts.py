"""registers.py's compile-time copies of register offsets and flags are regmap's numbers (both lanes)."""

import regmap as R


def test_status_fill_constants_are_the_register_map():
    import registers as B
    names = [n for n in dir(B) if n[:1] == "_" and n[1:2].isupper() and hasattr(R, n[1:])]
    if not names:                      # MicroPython folds _NAME = const() away: nothing to compare
        return
    assert len(names) >= 50
    for n in names:
        assert getattr(B, n) == getattr(R, n[1:]), n
