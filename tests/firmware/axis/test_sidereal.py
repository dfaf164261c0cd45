"""Integer sidereal time against ERFA known answers, and the running clock (both lanes).

VECTORS: (UT1 day since 2000-01-01, ms of day, ERFA gmst06 in microseconds of
sidereal time).  They were produced by pyerfa; tests/firmware/axis/
test_sidereal_erfa.py recomputes them with pyerfa so they cannot go stale,
and checks 1000 more random instants.
"""

from axis import sidereal as S

VECTORS = (
    (29390, 6658065, 71030873984),
    (31095, 34099051, 69873899515),
    (11843, 77123699, 51652354331),
    (9107, 53673378, 72122339271),
    (12314, 19601264, 18990006957),
    (35026, 82811989, 11819376471),
    (22061, 46146330, 18512940341),
    (34254, 56844384, 62359927165),
    (2032, 27701716, 14050339342),
    (859, 81107674, 49323071811),
    (29017, 26013035, 2203682582),
    (4408, 4475278, 34415863479),
    (14768, 64725177, 39944341375),
    (7407, 78177733, 40149658433),
    (14366, 71209060, 37750718148),
    (8036, 37934109, 62189177811),
    (29710, 56152244, 23558282447),
    (3459, 45517461, 23879372069),
    (33566, 23981482, 39456953497),
    (12896, 52758773, 17113523062),
    (30678, 82770324, 20034840051),
    (2825, 7714139, 8796444788),
    (18551, 14390872, 20361189269),
    (19669, 76137124, 1145400642),
)

DAY_US = 86400000000


def wrap_us(d):
    d = d % DAY_US
    return d - DAY_US if d > DAY_US // 2 else d


def test_gmst_matches_erfa_vectors_within_1ms():
    for day, ms, ref_us in VECTORS:
        got_us = S.gmst_u(day, ms) // 1000000
        assert abs(wrap_us(got_us - ref_us)) <= 1000, (day, ms, got_us, ref_us)


def test_longitude_shifts_lmst():
    day, ms = 9496, 43200000
    g = S.gmst_u(day, ms)
    # 15 deg east = 1 h of sidereal time; 54 000 000 mas = 15 deg
    lm = S.lmst_u(day, ms, 54000000)
    assert (lm - g) % (86400000 * 1000000000) == 3600000 * 1000000000


def test_running_clock_eq10_tracks_absolute_over_24h():
    c = S.SiderealClock()
    day, ms, lon = 9843, 64800000, 122457600     # 2026-12-13 18:00 UT1, 34.016 deg E
    c.set_ut1(day, ms, lon)
    for _i in range(86400):                 # 24 h in 1 s ticks
        c.tick(1000000)
    assert c.day == day + 1 and c.ms == ms and c.rt_ms == 86400000
    ref_ms = S.lmst_u(day + 1, ms, lon) // 1000000000
    assert abs((c.lst_ms - ref_ms + 43200000) % 86400000 - 43200000) <= 1


def test_running_clock_carries_sub_ms_ticks():
    c = S.SiderealClock()
    c.set_ut1(0, 0, 0)
    s0 = c.lst_ms
    for _i in range(1000):
        c.tick(999)                        # 999 us steps: ms carried, not lost
    assert c.rt_ms == 999
    assert c.ms == 999
    assert 0 <= (c.lst_ms - s0) - 1001 <= 1   # 999 ms * 1.0027379 = 1001.73


def test_a_clock_shift_is_a_setting_moved_by_d_and_the_clock_runs_on():
    day, ms, lon = 9843, 86399990, 122457600   # 10 ms before midnight: a shift carries the day
    for d_us in (1580, -2500, 12345678 // 10, -86399990 * 1000 // 100):
        c = S.SiderealClock()
        c.set_ut1(day, ms, lon)
        c.tick(4321)                        # a sub-ms carry under way
        rt = c.rt_ms
        c.shift_us(d_us)
        total = ms * 1000 + 4321 + d_us     # UT1 in us of the day
        want = S.SiderealClock()
        want.set_ut1(day + total // 86400000000, (total % 86400000000) // 1000, lon)
        assert (c.day, c.ms, c._us) == (want.day, want.ms, total % 1000)
        assert c.lst_ms == want.lst_ms and c._s_acc == want._s_acc
        assert c.rt_ms == rt                # R_t runs on: not a new setting
        for _i in range(250):
            c.tick(10000)
            want.tick(10000)
        # the shifted clock is the setting plus its sub-ms part, ticking alike
        assert c.ms * 1000 + c._us == want.ms * 1000 + want._us + total % 1000
        assert abs(c.lst_ms - want.lst_ms) <= 1


def test_the_mount_refuses_a_shift_before_the_time_is_set_or_beyond_10_s():
    from axis import codes as C
    from fw_fakes import make_mount
    m = make_mount()[0]
    assert m.shift_clock(1000) == C.ERR_NO_TIME
    m.set_utc(9843, 64800000, 0, 0)
    assert m.shift_clock(10000001) == C.ERR_RANGE and m.shift_clock(-10000001) == C.ERR_RANGE
    ms = m.clock.ms
    assert m.shift_clock(-10000000) == C.OK and m.clock.ms == ms - 10000
