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
