"""CRC-16/MODBUS (poly 0xA001 reflected, init 0xFFFF), table-driven, no allocation per call.

Known answer: crc16(b"123456789") == 0x4B37 (tests/firmware/modbus/test_crc.py).
"""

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
