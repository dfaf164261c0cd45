"""Registers into a Modbus reply (modbus/words.py), against struct's big-endian packing."""

import struct
from array import array

from modbus.words import put_words


def test_words_go_out_high_byte_first_at_the_offset():
    src = array("H", [(i * 40503 + 7) & 0xFFFF for i in range(130)])
    for i0, n, off in ((0, 101, 3), (17, 1, 3), (5, 125, 0), (129, 1, 9)):
        dst = bytearray(b"\xAA" * (off + 2 * n + 4))
        put_words(src, i0, n, dst, off)
        want = struct.pack(">%dH" % n, *[src[i0 + k] for k in range(n)])
        assert bytes(dst[off:off + 2 * n]) == want
        assert dst[:off] == b"\xAA" * off and dst[off + 2 * n:] == b"\xAA" * 4    # nothing else touched


def test_zero_words_write_nothing():
    dst = bytearray(4)
    put_words(array("H", [1, 2]), 0, 0, dst, 1)
    assert dst == bytearray(4)
