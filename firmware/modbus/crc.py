"""CRC-16/MODBUS (poly 0xA001 reflected, init 0xFFFF), table-driven, no allocation per call.

Known answer: crc16(b"123456789") == 0x4B37 (tests/firmware/modbus/test_crc.py).
On the board crc16 is the same loop compiled to viper machine code at import (below).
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


# The board's crc16: the same loop as viper machine code, compiled by the board's own compiler
# at import (the bytecode loop costs ~32 us a byte on the RP2040: a 179-byte status reply 5.8 ms,
# more than half a control tick; viper ~0.8 us a byte).  Kept as source text so that every
# firmware file compiles with a plain mpy-cross for any board; a port without the native
# emitter (the WebAssembly lane) refuses it with a SyntaxError and keeps the loop above.
# Checked against pymodbus's CRC on every frame of the emulated-RP2040 lane (tests/rp2).
_VIPER = """
@micropython.viper
def crc16(buf, n: int) -> int:
    p = ptr8(buf)
    t = ptr16(_TABLE)
    c = 0xFFFF
    for i in range(n):
        c = (c >> 8) ^ t[(c ^ p[i]) & 0xFF]
    return c
"""

if sys.implementation.name == "micropython":
    try:
        import micropython
        _g = {"micropython": micropython, "_TABLE": _TABLE}
        exec(_VIPER, _g)
        crc16 = _g["crc16"]
        del _g
    except SyntaxError:
        pass
