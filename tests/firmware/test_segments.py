"""Position-and-rate segments with a lead time, and guide pulses on two channels (both lanes).

Seed 002 P2-7 streamed: the host schedules "at board time t the object counter is x, then it
moves at r"; the board starts it on time whatever the link's latency, as if set exactly at t
(ms and sub-tick), keeps guide pulses the host's x could not contain, and refuses what it must."""

from axis import codes as C
from fw_fakes import make_mount, step, tracking_mount


def _ahead(m, ms):
    return (m.clock.ms + ms) % 86400000


def test_segment_starts_at_its_time_with_its_position_and_rate():
    m, clock, hals = tracking_mount(altaz=True)
    az = m.ra
    step(m, clock, hals, 100)
    t = _ahead(m, 305)                      # mid-tick: the board's ticks are 10 ms
    x = az.obj.count + 37
    assert m.segment(0, t, x, 0, 200, 0, 1, az.guide_count()) == C.OK
    before = az.obj.hz
    step(m, clock, hals, 30)
    assert az.seg_pending and az.obj.hz == before       # not yet: 300 ms
    step(m, clock, hals, 1)
    assert not az.seg_pending and az.obj.hz == 200
    # X_t = x + 200 pulses/s * (time since t): the tick ran (310 - 305) ms after t
    assert az.obj.count == x + 1
    step(m, clock, hals, 50)                             # + 0.5 s
    assert az.obj.count == x + 101


def test_a_late_segment_starts_at_once_as_if_on_time():
    m, clock, hals = tracking_mount(altaz=True)
    alt = m.dec
    t = _ahead(m, -500)
    x = alt.obj.count - 5
    assert m.segment(1, t, x, 0, -64, 0, 1, alt.guide_count()) == C.OK
    step(m, clock, hals, 1)
    assert alt.obj.count == x - 33          # 64 pulses/s * 0.51 s = 32.6 -> floor
    assert alt.obj.hz == -64 and alt.track_hz == -64


def test_segment_keeps_guide_pulses_after_the_hosts_read():
    m, clock, hals = tracking_mount(altaz=True)
    az = m.ra
    g_read = az.guide_count()               # the host read X_t and this in one status
    x_read = az.obj.count
    assert az.guide.set_rate(100, 0, 1)
    assert az.pulse_guide(1, 200, 0) == C.OK  # 20 pulses the host's x does not contain
    assert m.segment(0, _ahead(m, 400), x_read, 0, 0, 0, 1, g_read) == C.OK
    step(m, clock, hals, 41)
    assert not az.seg_pending
    assert az.obj.count == x_read + 20


def test_segment_refusals():
    m, clock, hals = tracking_mount(altaz=True)
    az = m.ra
    g = az.guide_count()
    assert m.segment(0, _ahead(m, 10500), az.x, 0, 0, 0, 1, g) == C.ERR_RANGE    # lead over 10 s
    assert m.segment(0, _ahead(m, -1500), az.x, 0, 0, 0, 1, g) == C.ERR_RANGE    # over 1 s late
    assert m.segment(2, _ahead(m, 100), az.x, 0, 0, 0, 1, g) == C.ERR_RANGE      # no such axis
    assert m.segment(0, 86400000, az.x, 0, 0, 0, 1, g) == C.ERR_RANGE
    assert m.segment(0, _ahead(m, 100), az.cfg.x_max + 1, 0, 0, 0, 1, g) == C.ERR_LIMIT
    assert m.segment(0, _ahead(m, 100), az.x, 0, 0, 5, 3, g) == C.ERR_RANGE      # frac >= den
    assert not az.seg_pending
    az.abort()
    assert m.segment(0, _ahead(m, 100), az.x, 0, 0, 0, 1, g) == C.ERR_NOT_TRACKING
    m2, _, _ = make_mount(altaz=True)
    assert m2.segment(0, 1000, m2.ra.x, 0, 0, 0, 1, 0) == C.ERR_NO_TIME


def test_segment_pending_when_tracking_stops_is_dropped():
    m, clock, hals = tracking_mount(altaz=True)
    az = m.ra
    assert m.segment(0, _ahead(m, 200), az.obj.count + 50, 0, 300, 0, 1, az.guide_count()) == C.OK
    assert m.abort() == C.OK
    step(m, clock, hals, 100)
    assert not az.seg_pending and az.obj.hz == 0 and az.mode in (C.MODE_STOPPING, C.MODE_IDLE)


def test_a_segment_across_midnight():
    m, clock, hals = tracking_mount(altaz=True)
    m.set_ut1(9843, 86400000 - 100, 122457600)
    step(m, clock, hals, 1)
    az = m.ra
    x = az.obj.count
    assert m.clock.ms == 86400000 - 90
    assert m.segment(0, 100, x, 0, 10, 0, 1, az.guide_count()) == C.OK     # 190 ms ahead, next day
    step(m, clock, hals, 18)
    assert az.seg_pending
    step(m, clock, hals, 1)
    assert not az.seg_pending and az.obj.hz == 10


def test_two_guide_channels_overlap_and_add_exactly():
    m, clock, hals = tracking_mount(altaz=True)
    az = m.ra
    assert az.guide.set_rate(40, 0, 1) and az.guide2.set_rate(30, 1, 2)
    x0 = az.obj.count
    assert m.pulse_axis(0, 0, 1, 1000) == C.OK
    step(m, clock, hals, 20)
    assert m.pulse_axis(0, 1, -1, 500) == C.OK     # starts 0.2 s into the other
    step(m, clock, hals, 120)
    assert not az.guiding()
    assert az.obj.count - x0 == 40 - 15 - 1         # 40 - 15.25 (floor)
    assert az.guide_count() == 40 - 16
    assert m.pulse_axis(0, 2, 1, 100) == C.ERR_RANGE
    assert m.pulse_axis(3, 0, 1, 100) == C.ERR_RANGE
    assert m.pulse_axis(0, 0, 0, 100) == C.ERR_RANGE


def test_a_second_pulse_on_the_same_channel_replaces_the_first():
    m, clock, hals = tracking_mount(altaz=True)
    az = m.ra
    assert az.guide.set_rate(100, 0, 1)
    x0 = az.obj.count
    assert m.pulse_axis(0, 0, 1, 1000) == C.OK
    step(m, clock, hals, 30)
    assert m.pulse_axis(0, 0, 1, 200) == C.OK
    step(m, clock, hals, 100)
    assert az.obj.count - x0 == 50


def test_segment_sets_the_sub_pulse_phase_exactly():
    """A segment a second for an hour must not lose half a pulse each time: X_t takes the phase."""
    m, clock, hals = tracking_mount(altaz=True)
    az = m.ra
    x = az.obj.count + 10
    assert m.segment(0, _ahead(m, 100), x, 49152, 0, 0, 1, az.guide_count()) == C.OK   # x + 0.75
    step(m, clock, hals, 11)
    assert az.obj.count == x and az.obj.phase16() == 49152
    assert m.segment(0, _ahead(m, 100), x, 65536, 0, 0, 1, az.guide_count()) == C.ERR_RANGE
    # rate 0.25 pulses/s from x + 0.75: the next whole pulse after 1 s
    assert m.segment(0, _ahead(m, 100), x, 49152, 0, 1, 4, az.guide_count()) == C.OK
    step(m, clock, hals, 10)
    step(m, clock, hals, 99)
    assert az.obj.count == x
    step(m, clock, hals, 2)
    assert az.obj.count == x + 1
