"""Steady tracking allocates nothing: 1000 control ticks, 0 bytes (MicroPython lane),
with the periodic-error correction playing and backlash take-up configured.

Under CPython the same ticks run and the lock is checked; the heap check
needs MicroPython's gc.mem_alloc / micropython.heap_lock.
"""

import gc

from axis import codes as C
from fw_fakes import step, tracking_mount


def test_tracking_ticks_allocate_nothing():
    m, clock, hals = tracking_mount()
    ra_hal, dec_hal = hals
    # periodic-error correction playing (three terms) and backlash set on both axes
    for k, pn in enumerate((5152000, 2576000, 51520000)):
        assert m.ra.pec_term(k, pn, 2021, 900, -700, 0) == C.OK
    assert m.ra.pec_config(8, 1) == C.OK
    assert m.ra.set_backlash(27, 2000) == C.OK and m.dec.set_backlash(27, 2000) == C.OK
    step(m, clock, hals, 50)
    assert m.ra.pec.applied
    # the Dec axis's encoder watch armed, its encoder agreeing: the watch runs 10 times below
    dec = m.dec
    dec.enc_watch = True
    x = dec_hal.count() + dec.x_offset
    code = 0
    while dec.calib.code_to_x_small(code + 1) <= x:
        code += 1
    dec_hal.code = code
    if not hasattr(gc, "mem_alloc"):
        step(m, clock, hals, 1000)
        assert m.ra.mode == C.MODE_TRACKING and -1 <= m.ra.xd <= 1
        assert dec.mode != C.MODE_FAULT and dec.enc_bad == 0
        return
    import micropython
    gc.collect()
    before = gc.mem_alloc()
    step(m, clock, hals, 1000)
    grown = gc.mem_alloc() - before
    assert grown == 0, "1000 tracking ticks allocated %d bytes" % grown
    # and the hard check: with the heap locked any allocation raises
    micropython.heap_lock()
    try:
        step(m, clock, hals, 1000)
    finally:
        micropython.heap_unlock()
    assert m.ra.mode == C.MODE_TRACKING and -1 <= m.ra.xd <= 1
    assert dec.mode != C.MODE_FAULT and dec.enc_bad == 0


def test_altaz_following_with_segments_and_overlapping_pulses_allocates_nothing():
    """Seed 002's following law, a segment starting inside the locked ticks, and guide pulses on
    both channels of both axes at once."""
    m, clock, hals = tracking_mount(altaz=True)
    az, alt = m.ra, m.dec
    assert az.set_track_rate(150, 1, 3) == C.OK and alt.set_track_rate(-40, 5, 7) == C.OK
    step(m, clock, hals, 300)
    t = (m.clock.ms + 3000) % 86400000
    assert m.segment(0, t, az.obj.count + 450 + 7, 0, 150, 2, 3, az.guide_count()) == C.OK
    assert m.segment(1, t, alt.obj.count - 120 - 3, 0, -40, 1, 7, alt.guide_count()) == C.OK
    for ax in (az, alt):
        assert ax.pulse_guide(1, 4000, 0) == C.OK and ax.pulse_guide(-1, 2500, 1) == C.OK
    if not hasattr(gc, "mem_alloc"):
        step(m, clock, hals, 1000)
    else:
        import micropython
        micropython.heap_lock()
        try:
            step(m, clock, hals, 1000)
        finally:
            micropython.heap_unlock()
    assert not az.seg_pending and not alt.seg_pending
    assert az.mode == C.MODE_TRACKING and alt.mode == C.MODE_TRACKING
    assert abs(az.xd) <= 3 and abs(alt.xd) <= 3


class _Inputs:
    """The operator inputs' HAL (hal_rp2.OperatorIo): the pressed bits, as regmap.INP_*."""

    def __init__(self):
        self.bits = 0

    def read(self):
        return self.bits


def test_st4_presses_and_hand_pad_moves_in_the_tick_allocate_nothing():
    """The inputs act inside the control tick: an ST-4 press and release on each axis, a hand-pad
    press, reversal and release, the rate key, an unreachable expander - under the heap lock."""
    m, clock, hals = tracking_mount()
    io = _Inputs()
    m.inputs = io
    # pressed bits, one per 30 ticks: ST-4 RA+, both RA lines, Dec-, released; pad W, E, rate key,
    # released; the expander silent (-1); all released
    script = (1, 3, 8, 0, 16, 32, 256, 0, -1, 0)

    def run():
        for bits in script:
            io.bits = bits
            step(m, clock, hals, 30)
    if not hasattr(gc, "mem_alloc"):
        run()
    else:
        import micropython
        gc.collect()
        micropython.heap_lock()
        try:
            run()
        finally:
            micropython.heap_unlock()
    op = m.operator
    assert op.refused == 0 and op.pad_rate == 2          # the rate key: centre -> slew
    assert m.ra.mode == C.MODE_TRACKING or m.ra.mode == C.MODE_STOPPING or m.ra.mode == C.MODE_SLEWING
    step(m, clock, hals, 500)
    assert m.ra.mode == C.MODE_TRACKING and not m.ra.pad_moving() and not m.ra.guide.held
