"""CRC-16/MODBUS as viper machine code: the board's version of modbus/crc.py's crc16.

The bytecode table loop costs ~32 us a byte on the RP2040 (a 179-byte status reply:
5.8 ms, more than half a control tick, so every status read made the next tick late);
viper, with raw byte and halfword pointers, ~0.6 us a byte.  Same table, same result:
checked against the bytecode version and against pymodbus's CRC on the emulated RP2040
(tests/rp2/test_board.py).  Only the board imports this file (modbus/crc.py: a port
without the native emitter - the WebAssembly lane - refuses it with a SyntaxError and
keeps the bytecode loop); `make flash` compiles it with mpy-cross -march=armv6m.
"""

import micropython

from modbus.crc import _TABLE     # modbus/crc.py imports this file after building the table


@micropython.viper
def crc16(buf, n: int) -> int:
    p = ptr8(buf)       # noqa: F821 (viper built-in)
    t = ptr16(_TABLE)   # noqa: F821
    c = 0xFFFF
    for i in range(n):
        c = (c >> 8) ^ t[(c ^ p[i]) & 0xFF]
    return c
