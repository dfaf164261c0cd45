"""CRC-16/MODBUS (poly 0xA001 reflected, init 0xFFFF), table-driven, no allocation per call.

Known answer: crc16(b"123456789") == 0x4B37 (tests/firmware/modbus/test_crc.py).
On the board crc16 is the same loop compiled to machine code (modbus/crc_viper.py).
"""

import sys
from array import array

_TABLE = array("H", [0] * 256)


def _build():
    for i in range(256):
        c = i
        for _ in range(8):
            c = (c >> 1) ^ 0xA001 if c & 1 else c >> 1
        _TABLE[i] = c


_build()


def crc16(buf, n):
    """CRC of the first n bytes of buf (bytes, bytearray or memoryview)."""
    c = 0xFFFF
    t = _TABLE
    for i in range(n):
        c = (c >> 8) ^ t[(c ^ buf[i]) & 0xFF]
    return c


if sys.implementation.name == "micropython":
    try:                                        # the board: the same loop as viper machine code
        from modbus.crc_viper import crc16      # noqa: F811
    except (SyntaxError, ValueError, ImportError):
        # SyntaxError: no native emitter here (the WebAssembly port); ValueError: a .mpy compiled
        # for another architecture (make flash targets the RP2040's armv6m); ImportError: not copied
        pass
