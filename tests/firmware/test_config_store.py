"""Configuration persistence: A/B slots survive a power cut in the middle of a write (both lanes)."""

import profiles
from config_store import ConfigStore, decode, encode
from fw_fakes import MemFs


def test_round_trip_and_defaults():
    fs = MemFs()
    st = ConfigStore(fs)
    ra, dec = st.load()
    assert st.defaults and ra == profiles.RA_DEFAULT
    ra2 = dict(ra)
    ra2["track_hz"] = 150
    st.save(ra2, dec)
    st2 = ConfigStore(fs)
    ra3, dec3 = st2.load()
    assert not st2.defaults and ra3["track_hz"] == 150 and dec3 == dec


def test_power_cut_mid_write_keeps_previous_configuration():
    fs = MemFs()
    st = ConfigStore(fs)
    ra, dec = st.load()
    for hz in (110, 120, 130):
        r = dict(ra)
        r["track_hz"] = hz
        st.save(r, dec)
    for cut in (0, 1, 5, 12, 50, 150, len(encode(1, ra, dec)) - 1):
        r = dict(ra)
        r["track_hz"] = 199
        fs.fail_after = cut
        try:
            st.save(r, dec)
            assert False, "the write should have failed"
        except OSError:
            pass
        after = ConfigStore(fs)
        got, _ = after.load()
        assert got["track_hz"] == 130, (cut, got["track_hz"])
        st = after


def test_corrupt_or_foreign_records_are_refused():
    ra, dec = dict(profiles.RA_DEFAULT), dict(profiles.DEC_DEFAULT)
    rec = bytearray(encode(3, ra, dec))
    assert decode(bytes(rec))[0] == 3
    rec[20] ^= 1
    assert decode(bytes(rec)) is None
    assert decode(b"SKYC") is None and decode(None) is None


def _old_record(seq, ra, dec, drop=0):
    """A record as the firmware wrote it before the LEGACY fields existed (fewer fields)."""
    import struct

    from modbus.crc import crc16
    names = [f[0] for f in profiles.FIELDS][:len(profiles.FIELDS) - len(profiles.LEGACY) - drop]
    n = 2 * len(names)
    buf = bytearray(12 + 4 * n + 2)
    struct.pack_into(">4sHIH", buf, 0, b"SKYC", 1, seq, n)
    off = 12
    for p in (ra, dec):
        for name in names:
            struct.pack_into(">i", buf, off, p[name])
            off += 4
    c = crc16(buf, off)
    buf[off] = c & 0xFF
    buf[off + 1] = c >> 8
    return bytes(buf)


def test_a_record_from_before_the_newest_fields_loads_with_their_legacy_values():
    ra = dict(profiles.RA_DEFAULT)
    ra["track_hz"] = 140
    fs = MemFs()
    fs.files["cfg_a.bin"] = _old_record(3, ra, profiles.DEC_DEFAULT)
    st = ConfigStore(fs)
    ra2, dec2 = st.load()
    assert not st.defaults and ra2["track_hz"] == 140
    for name, v in profiles.LEGACY:
        assert ra2[name] == v and dec2[name] == v
    # a record missing more than the LEGACY fields is not ours
    assert decode(_old_record(3, ra, profiles.DEC_DEFAULT, drop=1)) is None
