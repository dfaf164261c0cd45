"""Modbus RTU transactions over a byte port: one discipline for every exchange.

pymodbus builds the request frames (its PDU classes and RTU framer) and
decodes the replies; this layer owns what a late, lossy line needs and a
generic client does not do (pymodbus's sync client takes the first frame
that arrives as the answer, and a reply held past the timeout is then read
as the answer to the next request):

  before a request   what is buffered is dropped (a late reply to an earlier
                     request), and the line has been silent for 3.5
                     characters since the last byte received (the RTU
                     inter-frame gap, so an RS-485 board's driver is off)
  a reply            is cut from the stream by the shape its request implies
                     (unit, function code, byte count or echo, CRC); bytes
                     that start no such frame are dropped one at a time
                     (hunting), and a whole valid frame that does not match
                     the request - wrong count, wrong echo, a stale command
                     acknowledgement - is discarded and the wait goes on
  after a timeout    the line is waited out (read and dropped until it has
                     been quiet), then the request is sent again, at most
                     ``retries`` times; a port that fails is reopened until
                     ``reconnect_s`` has passed, then ``LinkDown``

Only requests that are safe to repeat are retried: reads, writes of values,
and commands written with their command id (the board runs an id once,
``firmware/registers.py``).  Every figure is counted in ``LinkStats``.

Time is the injected clock's (``monotonic()``, ``sleep()``), never the
host's own, so the same code runs on a virtual clock in-process.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pymodbus.framer import FramerRTU
from pymodbus.pdu import DecodePDU, ExceptionResponse
from pymodbus.pdu.register_message import (
    ReadHoldingRegistersRequest,
    ReadInputRegistersRequest,
    ReadWriteMultipleRegistersRequest,
    WriteMultipleRegistersRequest,
    WriteSingleRegisterRequest,
)

from host.link.errors import LinkDown, ModbusExceptionError

BITS_PER_CHAR = 11          # start + 8 data + parity or 2nd stop + stop: the spec's worst case


@dataclass
class LinkStats:
    requests: int = 0            # transactions asked for
    sent: int = 0                # request frames written (requests + retries)
    retries: int = 0
    timeouts: int = 0            # attempts that got no matching reply in time
    bytes_dropped: int = 0       # bytes that began no frame of the expected shape (noise, truncation)
    frames_discarded: int = 0    # whole valid frames that were not this request's answer
    stale_dropped: int = 0       # bytes buffered before a request (late replies), dropped
    reconnects: int = 0
    link_down: int = 0           # transactions given up
    last_error: str = ""


class RtuTransport:
    """Request/reply exchanges with one unit on one port, on an injected clock."""

    def __init__(self, port, clock, unit_id: int = 1, timeout_s: float = 0.5, retries: int = 2,
                 reconnect_s: float = 5.0, quiet_s: float = 0.02, quiet_max_s: float = 0.5):
        self.port = port
        self.clock = clock
        self.unit_id = unit_id
        self.timeout_s = timeout_s
        self.retries = retries
        self.reconnect_s = reconnect_s
        self.quiet_s = quiet_s
        self.quiet_max_s = quiet_max_s
        self.stats = LinkStats()
        self.is_open = False
        self._decoder = DecodePDU(is_server=False)
        self._framer = FramerRTU(DecodePDU(is_server=True))
        self._last_rx = -1e9             # clock.monotonic() of the last byte received
        baud = port.baudrate
        self.char_s = BITS_PER_CHAR / baud if baud else 0.0
        # the inter-frame silence: 3.5 characters, fixed 1.75 ms above 19200 baud (spec 2.5.1.1)
        self.t35_s = 0.0 if not baud else (0.00175 if baud > 19200 else 3.5 * self.char_s)
        self.last_rx_s = 0.0             # clock.monotonic() when the last accepted reply's last byte came
        self.last_tx_s = 0.0             # ... and when its request was sent

    # ---- the port ----

    def open(self) -> None:
        try:
            self.port.open()
        except OSError as e:
            raise LinkDown(f"cannot open {self.port.where}: {e}") from None
        self.is_open = True

    def close(self) -> None:
        self.is_open = False
        self.port.close()

    def wire_s(self, nbytes: int) -> float:
        """Time nbytes take on the line (0 without wire timing)."""
        return nbytes * self.char_s

    # ---- requests ----

    def read_input(self, address: int, count: int, what: str = "") -> list[int]:
        req = ReadInputRegistersRequest(address=address, count=count, dev_id=self.unit_id)
        return self._registers(req, 2 * count, what or f"reading input registers {address}..{address + count - 1}")

    def read_holding(self, address: int, count: int, what: str = "") -> list[int]:
        req = ReadHoldingRegistersRequest(address=address, count=count, dev_id=self.unit_id)
        return self._registers(req, 2 * count, what or f"reading holding registers {address}..{address + count - 1}")

    def write_holding(self, address: int, values, what: str = "") -> None:
        values = [int(v) & 0xFFFF for v in values]
        what = what or f"writing holding registers {address}..{address + len(values) - 1}"
        if len(values) == 1:
            req = WriteSingleRegisterRequest(address=address, registers=values, dev_id=self.unit_id)
            echo = bytes((address >> 8, address & 0xFF, values[0] >> 8, values[0] & 0xFF))
        else:
            req = WriteMultipleRegistersRequest(address=address, registers=values, dev_id=self.unit_id)
            echo = bytes((address >> 8, address & 0xFF, len(values) >> 8, len(values) & 0xFF))
        self.transact(req, lambda f: f[2:6] == echo, what)

    def write_read(self, w_address: int, values, r_address: int, r_count: int,
                   accept: Callable[[list[int]], bool], what: str) -> list[int]:
        """FC23: write, then read in the same transaction; accept(registers) says the reply is
        this request's (a command's echoed id)."""
        req = ReadWriteMultipleRegistersRequest(read_address=r_address, read_count=r_count,
                                                write_address=w_address,
                                                write_registers=[int(v) & 0xFFFF for v in values],
                                                dev_id=self.unit_id)
        nbytes = 2 * r_count

        def ok(f: bytes) -> bool:
            return f[2] == nbytes and accept(_regs(f))
        return list(self.transact(req, ok, what).registers)

    def _registers(self, req, nbytes: int, what: str) -> list[int]:
        return list(self.transact(req, lambda f: f[2] == nbytes, what).registers)

    # ---- one transaction ----

    def transact(self, req, matches: Callable[[bytes], bool], what: str):
        """Send req until a reply that matches it arrives; its decoded PDU (never an exception PDU:
        that raises ModbusExceptionError).  LinkDown once the retries and the reconnect time are spent."""
        frame = self._framer.buildFrame(req)
        fc = req.function_code
        self.stats.requests += 1
        give_up = self.clock.monotonic() + self.reconnect_s
        attempt = 0
        while True:
            try:
                if not self.is_open:
                    self.open()
                    self.stats.reconnects += 1
                got = self._attempt(frame, fc, matches)
            except (OSError, LinkDown) as e:
                self.stats.last_error = str(e)
                got = None
                self.is_open = False
                try:
                    self.port.close()
                except OSError:
                    pass
            if got is not None:
                pdu = self._decoder.decode(got[1:-2])
                if pdu is None:
                    raise LinkDown(f"board {self.unit_id}: undecodable reply {got.hex()} {what}")
                if isinstance(pdu, ExceptionResponse):
                    raise ModbusExceptionError(pdu.exception_code, what)
                return pdu
            attempt += 1
            if attempt > self.retries and self.clock.monotonic() >= give_up:
                self.stats.link_down += 1
                raise LinkDown(f"board {self.unit_id} on {self.port.where} silent: {what}"
                               + (f" ({self.stats.last_error})" if self.stats.last_error else ""))
            if attempt > self.retries:
                self.clock.sleep(0.05)       # the port may be coming back: try again shortly
            self.stats.retries += 1

    def _attempt(self, frame: bytes, fc: int, matches) -> bytes | None:
        port, clock = self.port, self.clock
        dropped = port.discard_input()
        if dropped:
            self.stats.stale_dropped += dropped
            self._last_rx = clock.monotonic()
        gap = self.t35_s - (clock.monotonic() - self._last_rx)
        if gap > 0:
            clock.sleep(gap)                 # the inter-frame silence before a new request
        port.write(frame)
        # when write() returned: the request is on its way then (a host stalled inside the call,
        # a blocking adapter, must not eat the reply's time and read as a dead line)
        t_tx = clock.monotonic()
        self.stats.sent += 1
        # the request's wire time, the board's turnaround, the longest reply's wire time
        deadline = t_tx + self.timeout_s + self.wire_s(len(frame) + 256)
        buf = bytearray()
        while True:
            left = deadline - clock.monotonic()
            if left <= 0:
                self.stats.timeouts += 1
                self.stats.bytes_dropped += len(buf)
                self._quiet()
                return None
            chunk = port.read(512, left)
            if chunk:
                buf += chunk
                self._last_rx = clock.monotonic()
            got = self._cut(buf, fc, matches)
            if got is not None:
                if buf:                      # whatever followed the answer is nobody's
                    self.stats.bytes_dropped += len(buf)
                self.last_tx_s, self.last_rx_s = t_tx, self._last_rx
                return got

    def _cut(self, buf: bytearray, fc: int, matches) -> bytes | None:
        """The first frame in buf that answers this request, removed from buf with what preceded it."""
        unit = self.unit_id
        while buf:
            if buf[0] != unit:
                del buf[0]
                self.stats.bytes_dropped += 1
                continue
            if len(buf) < 3:
                return None
            f = buf[1]
            if f == fc | 0x80:
                n = 5
            elif f == fc:
                n = 5 + buf[2] if fc in (3, 4, 23) else 8
            else:
                del buf[0]
                self.stats.bytes_dropped += 1
                continue
            if len(buf) < n:
                return None
            cand = bytes(buf[:n])
            crc = FramerRTU.compute_CRC(cand[:-2])
            if (crc >> 8, crc & 0xFF) != (cand[-2], cand[-1]):
                del buf[0]                   # not a frame start after all: hunt on
                self.stats.bytes_dropped += 1
                continue
            del buf[:n]
            if f == fc | 0x80 or matches(cand):
                return cand
            self.stats.frames_discarded += 1     # valid, but another request's answer
        return None

    def _quiet(self) -> None:
        """Wait out the line: read and drop until it has been silent for quiet_s (at most quiet_max_s)."""
        clock, port = self.clock, self.port
        end = clock.monotonic() + self.quiet_max_s
        quiet_since = clock.monotonic()
        while True:
            now = clock.monotonic()
            if now - quiet_since >= self.quiet_s or now >= end:
                return
            data = port.read(512, min(self.quiet_s - (now - quiet_since), end - now))
            if data:
                self.stats.bytes_dropped += len(data)
                quiet_since = self._last_rx = clock.monotonic()


def _regs(frame: bytes) -> list[int]:
    n = frame[2] // 2
    return [frame[3 + 2 * i] << 8 | frame[4 + 2 * i] for i in range(n)]
