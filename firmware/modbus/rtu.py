"""Modbus RTU slave: framing by 3.5 character times of silence, CRC, dispatch, exceptions.

Owns the receive and transmit buffers (allocated once) and the frame rules of
the Modbus over Serial Line specification V1.02:

  frame end      silence >= 3.5 character times (11 bits a character);
                 fixed 1750 us above 19200 baud (spec §2.5.1.1)
  unit id        1..247 answered; 0 = broadcast, executed for writes, never answered;
                 any other id: another unit's traffic, ignored
  functions      03 read holding, 04 read input, 06 write single,
                 16 write multiple, 23 read/write multiple (write first, then read;
                 a command written this way reports its result in the data read)
  exceptions     01 illegal function, 02 illegal data address,
                 03 illegal data value (quantity, byte count, frame length, or an
                    argument out of range), 04 server device failure (the command
                    was refused by the mount's state; its ERR_* code is in the
                    last-result input register)
  dropped        wrong CRC, shorter than 4 bytes, longer than 256 bytes (counted)

Frame layout (big-endian fields, CRC low byte first):
  request 03/04   | unit | fc | addr hi lo | qty hi lo | crc lo hi |
  request 06      | unit | 06 | addr hi lo | value hi lo | crc |
  request 16      | unit | 10 | addr | qty | bytes | values... | crc |
  request 23      | unit | 17 | raddr | rqty | waddr | wqty | bytes | values... | crc |
  exception       | unit | fc+0x80 | code | crc |

Nothing here allocates after __init__ (tests/firmware/modbus/test_rtu.py
checks it under MicroPython); nothing raises out of poll().
"""

from modbus.crc import crc16

_MAX = 256


class RtuSlave:
    def __init__(self, uart, bank, unit_id, baud, ticks_us, ticks_diff):
        self.uart = uart
        self.bank = bank
        self.unit_id = unit_id
        self.ticks_us = ticks_us
        self.ticks_diff = ticks_diff
        self.rx = bytearray(_MAX)
        self.tx = bytearray(_MAX)
        self.chunk = bytearray(32)
        txv = memoryview(self.tx)
        self.tx_views = [txv[:n] for n in range(_MAX + 1)]    # no slicing per frame
        self.n = 0
        self.overflow = False
        self.last_rx_us = 0
        # 3.5 characters of 11 bits; fixed 1750 us above 19200 baud
        self.t35_us = 1750 if baud > 19200 else 38500000 // baud + 1
        self.last_valid_us = ticks_us()
        self.valid_seen = False
        self.frames_ok = 0
        self.crc_errors = 0
        self.dropped = 0
        self.exceptions = 0
        self.other_units = 0

    def poll(self, may_answer=True):
        """Read what the UART holds; process a frame once 3.5 characters of silence followed it
        and ``may_answer`` (the main loop's word that there is time for it now; a frame that
        must wait keeps its bytes and is answered on a later pass)."""
        now = self.ticks_us()
        if self.n and may_answer and self.ticks_diff(now, self.last_rx_us) >= self.t35_us:
            if self.overflow:
                self.dropped += 1
            else:
                self._frame(now)
            self.n = 0
            self.overflow = False
        uart = self.uart
        while uart.any():
            k = uart.readinto(self.chunk)
            if not k:
                break
            rx = self.rx
            ch = self.chunk
            n = self.n
            for i in range(k):
                if n < _MAX:
                    rx[n] = ch[i]
                    n += 1
                else:
                    self.overflow = True
            self.n = n
            self.last_rx_us = now

    # ---- one complete frame in rx[0:n] ----

    def _frame(self, now):
        rx = self.rx
        n = self.n
        if n < 4:
            self.dropped += 1
            return
        if crc16(rx, n - 2) != (rx[n - 2] | (rx[n - 1] << 8)):
            self.crc_errors += 1
            return
        unit = rx[0]
        if unit != self.unit_id and unit != 0:
            self.other_units += 1
            return
        self.frames_ok += 1
        self.last_valid_us = now
        self.valid_seen = True
        fc = rx[1]
        tx = self.tx
        tx[0] = unit
        tx[1] = fc
        length = 0
        exc = 0
        if fc == 3 or fc == 4:
            if unit == 0:
                return                       # reads are never broadcast
            if n != 8:
                exc = 3
            else:
                addr = (rx[2] << 8) | rx[3]
                qty = (rx[4] << 8) | rx[5]
                if qty < 1 or qty > 125:
                    exc = 3
                else:
                    exc = self.bank.read_regs(fc == 4, addr, qty, tx, 3)
                    tx[2] = qty * 2
                    length = 3 + qty * 2
        elif fc == 6:
            if n != 8:
                exc = 3
            else:
                addr = (rx[2] << 8) | rx[3]
                exc = self.bank.write_regs(addr, 1, rx, 4)
                for i in range(2, 6):
                    tx[i] = rx[i]
                length = 6
        elif fc == 16:
            qty = (rx[4] << 8) | rx[5] if n >= 7 else 0
            if n < 9 or qty < 1 or qty > 123 or rx[6] != qty * 2 or n != 9 + qty * 2:
                exc = 3
            else:
                addr = (rx[2] << 8) | rx[3]
                exc = self.bank.write_regs(addr, qty, rx, 7)
                for i in range(2, 6):
                    tx[i] = rx[i]
                length = 6
        elif fc == 23:
            rqty = (rx[4] << 8) | rx[5] if n >= 11 else 0
            wqty = (rx[8] << 8) | rx[9] if n >= 11 else 0
            if unit == 0:
                return
            if n < 13 or rqty < 1 or rqty > 125 or wqty < 1 or wqty > 121 \
                    or rx[10] != wqty * 2 or n != 13 + wqty * 2:
                exc = 3
            else:
                exc = self.bank.write_regs((rx[6] << 8) | rx[7], wqty, rx, 11, True)
                if not exc:
                    exc = self.bank.read_regs(False, (rx[2] << 8) | rx[3], rqty, tx, 3)
                    tx[2] = rqty * 2
                    length = 3 + rqty * 2
        else:
            exc = 1
        if unit == 0:
            return                           # broadcast: executed, never answered
        if exc:
            self.exceptions += 1
            tx[1] = fc | 0x80
            tx[2] = exc
            length = 3
        c = crc16(tx, length)
        tx[length] = c & 0xFF
        tx[length + 1] = c >> 8
        self.uart.write(self.tx_views[length + 2])
