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
