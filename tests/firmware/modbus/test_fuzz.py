# lane: cpython
"""Fuzz the firmware's RTU slave with 100 000 random and mutated frames.

Checks, frame by frame, against an independent reference model of the
Modbus rules: a well-formed request gets exactly the specified answer
(data or exception 01/02/03/04); a corrupt frame (bad CRC, truncated,
overlong, another unit's, garbage) gets no answer and changes no state;
nothing ever raises.  CRCs are cross-checked against pymodbus's own.
"""

import random

import regmap as R
from fw_fakes import make_link
from modbus.crc import crc16
from pymodbus.framer.rtu import FramerRTU

UNIT = 17


def crc_bytes(body):
    c = crc16(body, len(body))
    return bytes((c & 0xFF, c >> 8))


def holding_mapped(addr, end):
    """Readable: the command block with its ack, watchdog and unit id, unlock, the configuration."""
    return ((R.HR_CMD_ID <= addr and end <= R.HR_ACK + R.ACK_COUNT)
            or (R.HR_WATCHDOG_MS <= addr and end <= R.HR_UNIT_ID + 1)
            or (R.HR_UNLOCK <= addr and end <= R.HR_CONFIG_CMD + 1)
            or (R.HR_CONFIG_RA <= addr and end <= R.HOLDING_END))


def holding_writable(addr, end):
    """Writable: not the ack, the unit id, the active profiles or the refusal text."""
    return ((R.HR_CMD_ID <= addr and end <= R.HR_ARG0 + R.HR_ARGS)
            or (R.HR_WATCHDOG_MS <= addr and end <= R.HR_UNIT_ID)
            or (R.HR_UNLOCK <= addr and end <= R.HR_CONFIG_CMD + 1)
            or (R.HR_CONFIG_RA <= addr and end <= R.HR_ACTIVE_RA))


def expected(req, bank):
    """The reply a correct slave gives to a CRC-valid request addressed to UNIT (None: silence)."""
    fc = req[1]
    n = len(req) + 2
    if fc in (3, 4):
        if n != 8:
            return ("exc", 3)
        addr = req[2] << 8 | req[3]
        qty = req[4] << 8 | req[5]
        if not 1 <= qty <= 125:
            return ("exc", 3)
        if fc == 4:
            return ("exc", 2) if addr + qty > R.STATUS_COUNT else ("data", qty)
        if not holding_mapped(addr, addr + qty):
            return ("exc", 2)
        return ("data", qty)
    if fc in (6, 16):
        if fc == 6:
            if n != 8:
                return ("exc", 3)
            addr, qty = req[2] << 8 | req[3], 1
        else:
            qty = req[4] << 8 | req[5] if n >= 7 else 0
            if n < 9 or not 1 <= qty <= 123 or req[6] != 2 * qty or n != 9 + 2 * qty:
                return ("exc", 3)
            addr = req[2] << 8 | req[3]
        end = addr + qty
        if not holding_writable(addr, end):
            return ("exc", 2)
        if end > R.HR_CONFIG_RA:
            return ("exc", 4)                   # configuration locked in this run
        return ("echo", None)
    if fc == 23:
        return None                              # not generated well-formed here
    return ("exc", 1)


def valid_request(rng):
    kind = rng.random()
    if kind < 0.45:
        fc = rng.choice((3, 4, 4))
        addr = rng.choice((0, 0, rng.randint(0, 100), rng.randint(250, 700), rng.randint(0, 65535)))
        qty = rng.choice((1, 2, R.STATUS_COUNT, rng.randint(1, 130), 0, 125, 126))
        return bytes((UNIT, fc, addr >> 8 & 0xFF, addr & 0xFF, qty >> 8, qty & 0xFF))
    if kind < 0.6:
        # writes to harmless registers: arguments, watchdog, unlock, config (locked), unmapped
        addr = rng.choice((R.HR_ARG0 + rng.randint(0, 15), R.HR_WATCHDOG_MS, R.HR_UNIT_ID,
                           R.HR_CONFIG_RA + rng.randint(0, 100), rng.randint(0, 65535)))
        val = rng.randint(1, 65535) if addr != R.HR_WATCHDOG_MS else rng.randint(1000, 65535)
        if addr == R.HR_UNLOCK:
            val = 0
        return bytes((UNIT, 6, addr >> 8 & 0xFF, addr & 0xFF, val >> 8, val & 0xFF))
    if kind < 0.8:
        addr = rng.choice((R.HR_ARG0, R.HR_ARG0 + rng.randint(0, 20), rng.randint(0, 65535)))
        qty = rng.choice((1, rng.randint(1, 16), rng.randint(1, 130), 0))
        vals = bytes(rng.randint(0, 255) for _ in range(2 * qty))
        bc = 2 * qty if rng.random() < 0.9 else rng.randint(0, 255)
        return bytes((UNIT, 16, addr >> 8 & 0xFF, addr & 0xFF, qty >> 8 & 0xFF, qty & 0xFF, bc & 0xFF)) + vals
    fc = rng.choice((1, 2, 5, 7, 8, 15, 20, 21, 22, 24, 43, 99, 0x80 | 3, 255))
    return bytes((UNIT, fc)) + bytes(rng.randint(0, 255) for _ in range(rng.randint(0, 8)))


def snapshot(m, link):
    axes = tuple((a.mode, a.reason, a.x, a.obj.count, a.obj.hz, a.obj.frac, a.track_on)
                 for a in (m.ra, m.dec))
    return bytes(link.bank.hold), axes, link.bank.last_result, link.bank.unlock_state


def test_crc_matches_pymodbus():
    rng = random.Random(16)
    for _ in range(2000):
        data = bytes(rng.randint(0, 255) for _ in range(rng.randint(1, 250)))
        c = crc16(data, len(data))
        assert FramerRTU.compute_CRC(data) == ((c & 0xFF) << 8 | c >> 8)


def test_100k_random_and_mutated_frames():
    m, link, uart, clock, hals = make_link(unit_id=UNIT)
    rng = random.Random(100_000)
    stats = {"answered": 0, "exceptions": 0, "silent_corrupt": 0, "silent_other": 0}
    for _i in range(100_000):
        body = valid_request(rng)
        frame = body + crc_bytes(body)
        mutate = rng.random()
        if mutate < 0.45:
            f = bytearray(frame)
            how = rng.random()
            if how < 0.4:
                for _ in range(rng.randint(1, 3)):
                    f[rng.randrange(len(f))] ^= 1 << rng.randrange(8)
            elif how < 0.6:
                f = f[:rng.randint(0, len(f) - 1)]
            elif how < 0.7:
                f = f + bytes(rng.randint(0, 255) for _ in range(rng.randint(1, 300)))
            elif how < 0.85:
                u = rng.choice((0, UNIT + 1, 247, 255, 1))
                f[0] = u
                f[-2:] = crc_bytes(bytes(f[:-2]))
            else:
                f = bytearray(rng.randint(0, 255) for _ in range(rng.randint(1, 400)))
            frame = bytes(f)
        body_ok = len(frame) >= 4 and len(frame) <= 256 and crc16(frame, len(frame)) == 0
        before = snapshot(m, link)
        uart.sent = []
        uart.feed(frame)
        link.poll()
        clock.advance(2000)
        link.poll()
        if body_ok and frame[0] == UNIT:
            want = expected(frame[:-2], link.bank)
            if want is None:
                continue
            assert len(uart.sent) == 1, (frame.hex(), want)
            r = uart.sent[0]
            assert crc16(r, len(r)) == 0 and r[0] == UNIT
            if want[0] == "exc":
                assert r[1] == frame[1] | 0x80 and r[2] == want[1], (frame.hex(), r.hex(), want)
                stats["exceptions"] += 1
            elif want[0] == "data":
                assert r[1] == frame[1] and r[2] == 2 * want[1] and len(r) == 5 + 2 * want[1]
                stats["answered"] += 1
            else:
                assert r[:6] == frame[:6]
                stats["answered"] += 1
        elif body_ok and frame[0] == 0:
            assert uart.sent == []               # broadcast: never answered
            stats["silent_other"] += 1
        else:
            assert uart.sent == [], frame.hex()
            assert snapshot(m, link) == before, frame.hex()
            stats["silent_corrupt" if not body_ok else "silent_other"] += 1
    print("fuzz:", stats, "crc errors", link.slave.crc_errors, "dropped", link.slave.dropped)
    assert stats["silent_corrupt"] > 30_000 and stats["exceptions"] > 10_000 and stats["answered"] > 10_000
