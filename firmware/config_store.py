"""Persistent configuration: both axes' profiles in two A/B slots, a power cut never loses both.

Owns the record format and the slot choice.  A record is
    b"SKYC" | u16 format | u32 sequence | u16 n | n x s32 (RA fields, Dec fields) | u16 CRC-16/MODBUS
Saving writes the *older* slot with sequence+1; loading takes the valid slot
(magic, length, CRC) with the higher sequence.  A power cut in the middle of
a save leaves a slot that fails its CRC, so the previous configuration is
loaded at the next start.  A record written before the newest profile fields
existed (fewer fields) loads with those fields at their LEGACY values
(profiles.py), so a firmware update keeps the stored configuration.  Storage arrives injected: ``fs.read(name)`` ->
bytes or None, ``fs.write(name, data)``; ``FileFs`` is the board's (plain
files on the flash filesystem), the simulator injects faults into its own.
Runs on configuration commands only, never in a tick.
"""

import struct

import profiles
from modbus.crc import crc16

_MAGIC = b"SKYC"
_FORMAT = 1
_SLOTS = ("cfg_a.bin", "cfg_b.bin")
_HEAD = ">4sHIH"
_HEAD_LEN = 12


def field_names():
    return [f[0] for f in profiles.FIELDS]


def encode(seq, ra, dec):
    names = field_names()
    n = 2 * len(names)
    buf = bytearray(_HEAD_LEN + 4 * n + 2)
    struct.pack_into(_HEAD, buf, 0, _MAGIC, _FORMAT, seq, n)
    off = _HEAD_LEN
    for p in (ra, dec):
        for name in names:
            struct.pack_into(">i", buf, off, p[name])
            off += 4
    c = crc16(buf, off)
    buf[off] = c & 0xFF
    buf[off + 1] = c >> 8
    return bytes(buf)


def decode(data):
    """(seq, ra, dec) from a record, or None if it is not a complete valid record."""
    names = field_names()
    if data is None or len(data) < _HEAD_LEN + 2:
        return None
    # a record from before the newest fields holds fewer; they load with their LEGACY values
    n = (len(data) - _HEAD_LEN - 2) // 4
    if n % 2 or n > 2 * len(names) or n < 2 * (len(names) - len(profiles.LEGACY)) or \
            len(data) != _HEAD_LEN + 4 * n + 2:
        return None
    c = crc16(data, len(data) - 2)
    if c != (data[-2] | (data[-1] << 8)):
        return None
    magic, fmt, seq, count = struct.unpack_from(_HEAD, data, 0)
    if magic != _MAGIC or fmt != _FORMAT or count != n:
        return None
    ra = {}
    dec = {}
    off = _HEAD_LEN
    for p in (ra, dec):
        for name in names[:n // 2]:
            p[name] = struct.unpack_from(">i", data, off)[0]
            off += 4
        for name, v in profiles.LEGACY:
            if name not in p:
                p[name] = v
    return seq, ra, dec


class FileFs:
    """Plain files in a directory of the board's flash filesystem."""

    def __init__(self, prefix=""):
        self.prefix = prefix

    def read(self, name):
        try:
            with open(self.prefix + name, "rb") as f:
                return f.read()
        except OSError:
            return None

    def write(self, name, data):
        with open(self.prefix + name, "wb") as f:
            f.write(data)


class ConfigStore:
    def __init__(self, fs):
        self.fs = fs
        self.seq = 0
        self.slot = -1              # slot the active record came from, -1: none
        self.defaults = True

    def load(self):
        """Return (ra, dec) profiles: the newest valid record, else the defaults."""
        best = None
        for i in range(2):
            rec = decode(self.fs.read(_SLOTS[i]))
            if rec is not None and (best is None or rec[0] > best[0][0]):
                best = (rec, i)
        if best is None:
            self.defaults = True
            self.seq = 0
            self.slot = -1
            return dict(profiles.RA_DEFAULT), dict(profiles.DEC_DEFAULT)
        (seq, ra, dec), slot = best
        try:
            profiles.validate(ra, "ra")
            profiles.validate(dec, "dec")
        except ValueError:
            self.defaults = True
            return dict(profiles.RA_DEFAULT), dict(profiles.DEC_DEFAULT)
        self.defaults = False
        self.seq = seq
        self.slot = slot
        return ra, dec

    def save(self, ra, dec):
        """Write the older slot; the newer one stays intact until this completes."""
        slot = 0 if self.slot != 0 else 1
        self.fs.write(_SLOTS[slot], encode(self.seq + 1, ra, dec))
        self.seq += 1
        self.slot = slot
        self.defaults = False
