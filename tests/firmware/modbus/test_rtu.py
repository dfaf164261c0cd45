"""Modbus RTU slave: framing, functions, exceptions, broadcast, noise (both lanes)."""

import gc

import regmap as R
from axis import codes as C
from fw_fakes import make_link
from modbus.crc import crc16


def frame(*parts):
    b = bytearray()
    for p in parts:
        if isinstance(p, int):
            b.append(p)
        else:
            b.extend(p)
    c = crc16(b, len(b))
    b.append(c & 0xFF)
    b.append(c >> 8)
    return bytes(b)


def w16(v):
    return bytes(((v >> 8) & 0xFF, v & 0xFF))


def exchange(link, uart, clock, req, gap_us=2000):
    """Send req, let 3.5 character times of silence pass, return what the board answered."""
    uart.sent = []
    uart.feed(req)
    link.poll()
    clock.advance(gap_us)
    link.poll()
    return uart.sent


def check(resp):
    assert len(resp) == 1, resp
    r = resp[0]
    assert crc16(r, len(r)) == 0, r
    return r


def test_read_status_block_in_one_request():
    m, link, uart, clock, hals = make_link()
    r = check(exchange(link, uart, clock, frame(1, 4, w16(0), w16(R.STATUS_COUNT))))
    assert r[0] == 1 and r[1] == 4 and r[2] == 2 * R.STATUS_COUNT
    assert (r[3] << 8 | r[4]) == R.PROTOCOL_VERSION
    mode_at = 3 + 2 * (R.IN_AXIS_RA + R.AX_MODE)
    assert (r[mode_at] << 8 | r[mode_at + 1]) == C.MODE_IDLE


def test_write_multiple_executes_a_command_and_reports_refusal():
    m, link, uart, clock, hals = make_link()
    # tracking on: FC16 of CMD + one arg
    req = frame(1, 16, w16(R.HR_CMD), w16(2), 4, w16(R.CMD_TRACKING), w16(1))
    r = check(exchange(link, uart, clock, req))
    assert r[1] == 16 and r[2:6] == req[2:6]
    assert m.ra.track_on
    # goto to hour angle 18h (the reference point): out of limits -> exception 03
    ha = -324000000 & 0xFFFFFFFF
    req = frame(1, 16, w16(R.HR_CMD), w16(6), 12, w16(R.CMD_GOTO_HADEC),
                w16(ha >> 16), w16(ha & 0xFFFF), w16(0), w16(0), w16(0))
    r = check(exchange(link, uart, clock, req))
    assert r[1] == 0x90 and r[2] == 3
    assert link.bank.last_result == C.ERR_LIMIT
    # a state refusal -> exception 04, the reason in last_result
    m.ra.mode = C.MODE_PARKED
    r = check(exchange(link, uart, clock, frame(1, 6, w16(R.HR_CMD), w16(R.CMD_CALIBRATE))))
    assert r[1] == 0x86 and r[2] == 4 and link.bank.last_result == C.ERR_BUSY


def test_exceptions_01_to_03():
    m, link, uart, clock, hals = make_link()
    r = check(exchange(link, uart, clock, frame(1, 5, w16(0), w16(0xFF00))))
    assert r[1] == 0x85 and r[2] == 1                   # coils: not supported
    r = check(exchange(link, uart, clock, frame(1, 4, w16(R.STATUS_COUNT - 10), w16(20))))
    assert r[1] == 0x84 and r[2] == 2                   # past the status block
    r = check(exchange(link, uart, clock, frame(1, 3, w16(0), w16(1))))
    assert r[1] == 0x83 and r[2] == 2                   # unmapped holding address
    r = check(exchange(link, uart, clock, frame(1, 4, w16(0), w16(126))))
    assert r[1] == 0x84 and r[2] == 3                   # quantity > 125
    r = check(exchange(link, uart, clock, frame(1, 16, w16(R.HR_ARG0), w16(2), 3, w16(1), w16(2))))
    assert r[1] == 0x90 and r[2] == 3                   # byte count disagrees with quantity
    r = check(exchange(link, uart, clock, frame(1, 6, w16(R.HR_UNIT_ID), w16(9))))
    assert r[1] == 0x86 and r[2] == 2                   # read-only register


def test_broadcast_other_units_noise_and_bad_crc_are_silent():
    m, link, uart, clock, hals = make_link(unit_id=7)
    assert exchange(link, uart, clock, frame(0, 6, w16(R.HR_WATCHDOG_MS), w16(1234))) == []
    assert link.bank.hold[R.HR_WATCHDOG_MS] == 1234      # broadcast write executed
    assert exchange(link, uart, clock, frame(0, 4, w16(0), w16(1))) == []
    assert exchange(link, uart, clock, frame(8, 4, w16(0), w16(1))) == []
    bad = bytearray(frame(7, 4, w16(0), w16(1)))
    bad[-1] ^= 0x55
    assert exchange(link, uart, clock, bytes(bad)) == []
    assert exchange(link, uart, clock, b"\xff" * 300) == []       # overlong: dropped
    assert exchange(link, uart, clock, b"\x07\x04") == []
    assert link.slave.crc_errors >= 1 and link.slave.dropped >= 2
    r = check(exchange(link, uart, clock, frame(7, 4, w16(0), w16(1))))
    assert r[0] == 7 and r[1] == 4                       # and the link still works


def test_frames_split_by_silence_not_by_reads():
    m, link, uart, clock, hals = make_link()
    req = frame(1, 4, w16(0), w16(2))
    uart.sent = []
    for b in req:                       # byte by byte, 90 us apart (115200 baud)
        uart.feed(bytes((b,)))
        link.poll()
        clock.advance(90)
    assert uart.sent == []              # no reply before the silence
    clock.advance(1750)
    link.poll()
    assert len(uart.sent) == 1 and uart.sent[0][1] == 4
    # two back-to-back requests with less than 3.5 characters between them are one bad frame
    uart.sent = []
    uart.feed(req)
    link.poll()
    clock.advance(500)
    uart.feed(req)
    link.poll()
    clock.advance(2000)
    link.poll()
    assert uart.sent == []


def test_fc23_writes_then_reads():
    m, link, uart, clock, hals = make_link()
    req = frame(1, 23, w16(R.HR_WATCHDOG_MS), w16(1), w16(R.HR_WATCHDOG_MS), w16(1), 2, w16(777))
    r = check(exchange(link, uart, clock, req))
    assert r[1] == 23 and r[2] == 2 and (r[3] << 8 | r[4]) == 777


def test_status_reads_allocate_nothing():
    m, link, uart, clock, hals = make_link()
    req = frame(1, 4, w16(0), w16(R.STATUS_COUNT))
    uart.feed(req)
    link.poll()
    clock.advance(2000)
    link.poll()
    if not hasattr(gc, "mem_alloc"):
        return
    import micropython

    class Sink:                          # an allocation-free UART: counts what is written
        def __init__(self):
            self.writes = 0
            self.nbytes = 0

        def write(self, buf):
            self.writes += 1
            self.nbytes += len(buf)

    sink = Sink()
    link.slave.uart = sink
    rx = link.slave.rx
    n = len(req)
    gc.collect()
    micropython.heap_lock()
    try:
        for _i in range(50):
            for k in range(n):
                rx[k] = req[k]
            link.slave.n = n
            link.slave._frame(clock.now)
    finally:
        micropython.heap_unlock()
    assert sink.writes == 50 and sink.nbytes == 50 * (5 + 2 * R.STATUS_COUNT)


class _Loop:
    """The run loop as the link sees it (runloop.py): overruns, lateness, after_tick."""
    overruns = 0
    max_late_us = 0
    after_tick = False


def test_a_frame_is_answered_only_on_the_pass_right_after_a_tick():
    """Filling and sending a reply between ticks could push the next tick late (on the RP2040
    a status reply cost more than half the 10 ms period): the link holds a whole frame until
    the loop says a tick has just run."""
    m, link, uart, clock, hals = make_link()
    loop = _Loop()
    link.bank.runloop = loop
    uart.sent = []
    uart.feed(frame(1, 4, w16(0), w16(4)))
    link.poll()
    clock.advance(3000)                       # the 3.5-character silence has passed
    link.poll()
    link.poll()
    assert uart.sent == []                    # held: no tick has just run
    loop.after_tick = True
    link.poll()
    r = check(uart.sent)
    assert r[1] == 4 and r[2] == 8
