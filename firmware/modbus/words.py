"""16-bit registers into a Modbus reply: big-endian, no allocation per call.

On the board the same loop is viper machine code compiled at import (below), as modbus/crc.py
does: in bytecode a full status read's copy of 101 registers cost 1.9 ms on the RP2040 with the
flash timed through the XIP cache (bench/rp2_tick.py) - more than the fill itself.
"""

import sys


def put_words(src, i0, n, dst, off):
    """src[i0:i0 + n] (16-bit words) into dst from byte off, high byte first."""
    for i in range(n):
        v = src[i0 + i]
        dst[off] = v >> 8
        dst[off + 1] = v & 0xFF
        off += 2


# Kept as source text so that every firmware file compiles with a plain mpy-cross; a port
# without the native emitter (the WebAssembly lane) refuses it with a SyntaxError and keeps the
# loop above. src must be an array('H') there (ptr16), dst a bytearray (ptr8).
_VIPER = """
@micropython.viper
def put_words(src, i0: int, n: int, dst, off: int):
    s = ptr16(src)
    d = ptr8(dst)
    i = 0
    while i < n:
        v = s[i0 + i]
        d[off] = v >> 8
        d[off + 1] = v & 0xFF
        off += 2
        i += 1
"""

if sys.implementation.name == "micropython":
    try:
        import micropython
        _g = {"micropython": micropython}
        exec(_VIPER, _g)
        put_words = _g["put_words"]
        del _g
    except SyntaxError:
        pass
