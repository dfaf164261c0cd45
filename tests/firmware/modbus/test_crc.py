"""CRC-16/MODBUS known-answer vectors (both lanes)."""

from modbus.crc import crc16

VECTORS = (
    (b"123456789", 0x4B37),                           # the CRC catalogue's check value
    (b"", 0xFFFF),
    (b"\x01\x03\x00\x00\x00\x0a", 0xCDC5),            # read 10 holding registers from unit 1
    (b"\x11\x03\x00\x6b\x00\x03", 0x8776),            # Modbus over Serial Line spec example
    (b"\x01\x04\x00\x00\x00\x01", 0xCA31),
)


def test_known_answers():
    for data, want in VECTORS:
        assert crc16(data, len(data)) == want, (data, hex(crc16(data, len(data))))


def test_appended_crc_checks_to_zero():
    data = bytearray(b"\x01\x10\x01\x00\x00\x02\x04\x00\x05\x00\x00")
    c = crc16(data, len(data))
    data.append(c & 0xFF)
    data.append(c >> 8)
    assert crc16(data, len(data)) == 0
