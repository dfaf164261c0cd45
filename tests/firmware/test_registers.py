"""Commands, configuration unlock/commit and the comms watchdog through the register bank (both lanes)."""

import regmap as R
from axis import codes as C
from fw_fakes import cmd, make_link, step, words


def test_pulse_guide_moves_the_target_by_rate_times_duration():
    m, link, uart, clock, hals = make_link()
    assert cmd(link, R.CMD_TRACKING, 1) == (0, C.OK)
    step(m, clock, hals, 50)
    x0 = m.ra.obj.count
    assert cmd(link, R.CMD_PULSE_GUIDE, R.GUIDE_WEST, 1234) == (0, C.OK)
    step(m, clock, hals, 300)
    # 3 s of sidereal (100 Hz) plus 1.234 s of +50 Hz guide rate = 300 + 61.7 pulses
    moved = m.ra.obj.count - x0
    assert moved in (361, 362), moved
    assert -1 <= m.ra.xd <= 1
    d0 = m.dec.obj.count
    assert cmd(link, R.CMD_PULSE_GUIDE, R.GUIDE_SOUTH, 1000) == (0, C.OK)
    step(m, clock, hals, 200)
    assert m.dec.obj.count - d0 == -50
    assert cmd(link, R.CMD_PULSE_GUIDE, 7, 100) == (3, C.ERR_RANGE)


def unlock(bank, k1=R.UNLOCK_1, k2=R.UNLOCK_2):
    assert bank.write_regs(R.HR_UNLOCK, 1, words(k1), 0) == 0
    assert bank.write_regs(R.HR_UNLOCK, 1, words(k2), 0) == 0


def test_config_needs_unlock_and_commit_validates():
    m, link, uart, clock, hals = make_link()
    bank = link.bank
    i = [f[0] for f in __import__("profiles").FIELDS].index("track_hz")
    reg = R.HR_CONFIG_RA + 2 * i
    assert bank.write_regs(reg, 2, words(0, 150), 0) == 4 and bank.last_result == C.ERR_LOCKED
    assert bank.write_regs(R.HR_UNLOCK, 1, words(R.UNLOCK_1), 0) == 0
    assert bank.write_regs(R.HR_UNLOCK, 1, words(R.UNLOCK_2), 0) == 0
    assert bank.write_regs(reg, 2, words(0, 150), 0) == 0
    assert bank.write_regs(R.HR_CONFIG_CMD, 1, words(R.CFG_COMMIT), 0) == 0
    assert bank.config_pending and bank.store.seq == 1
    # a bad value: refused at commit, nothing stored
    unlock(bank)
    assert bank.write_regs(reg, 2, words(0, 0), 0) == 0
    assert bank.write_regs(R.HR_CONFIG_CMD, 1, words(R.CFG_COMMIT), 0) == 3
    assert bank.last_result == C.ERR_RANGE and bank.store.seq == 1
    # the board says which field and which range, in its refusal-text registers
    text = bytes(b for r in bank.hold[R.HR_CFG_ERROR:R.HR_CFG_ERROR + R.CFG_ERROR_REGS]
                 for b in (r >> 8, r & 0xFF)).rstrip(b"\0").decode()
    assert text.startswith("ra.track_hz = 0 out of range"), text
    # the active profile is what runs, whatever is staged
    assert bank.hold[R.HR_ACTIVE_RA + 2 * i + 1] == 100 and bank.hold[reg + 1] == 0
    assert bank.write_regs(R.HR_CONFIG_CMD, 1, words(R.CFG_REVERT), 0) == 0
    assert bank.hold[reg + 1] == 100               # staged values back to the active ones
    # the active profiles cannot be written
    assert bank.write_regs(R.HR_ACTIVE_RA + 2 * i, 2, words(0, 150), 0) == 2
    # wrong key order stays locked (once the open window has expired)
    clock.advance(31000000)
    unlock(bank, R.UNLOCK_2, R.UNLOCK_1)
    assert bank.write_regs(reg, 2, words(0, 120), 0) == 4


def test_a_repeated_unlock_key_keeps_the_lock_open():
    """A host retrying a key write whose reply was lost must not lock itself out."""
    m, link, uart, clock, hals = make_link()
    bank = link.bank
    unlock(bank)
    assert bank.write_regs(R.HR_UNLOCK, 1, words(R.UNLOCK_2), 0) == 0     # the retry of key 2
    assert bank.write_regs(R.HR_UNLOCK, 1, words(R.UNLOCK_1), 0) == 0     # or of key 1
    assert bank.write_regs(R.HR_CONFIG_RA, 2, words(0, 338), 0) == 0


def test_unlock_expires():
    m, link, uart, clock, hals = make_link()
    bank = link.bank
    unlock(bank)
    clock.advance(31000000)
    assert bank.write_regs(R.HR_CONFIG_RA, 2, words(0, 338), 0) == 4


def test_silent_host_stops_a_slew_but_keeps_tracking():
    m, link, uart, clock, hals = make_link()
    bank = link.bank
    bank.hold[R.HR_WATCHDOG_MS] = 2000
    assert cmd(link, R.CMD_GOTO_AXES, 0x0040, 0, 0x0030, 0, 1) == (0, C.OK)   # X = 4 194 304, 3 145 728
    link.slave.last_valid_us = clock.now
    link.slave.valid_seen = True                # as after the host's first frame
    for _i in range(150):                        # 1.5 s: still slewing, watchdog quiet
        step(m, clock, hals, 1)
        link.poll()
    assert m.ra.mode == C.MODE_SLEWING
    for _i in range(700):                        # host silent past 2 s
        step(m, clock, hals, 1)
        link.poll()
    assert link.watchdog_trips >= 1
    assert m.ra.mode == C.MODE_TRACKING and m.ra.reason == C.REASON_COMM_TIMEOUT
    assert m.ra.v_hz == m.ra.cfg.track_hz
    assert bank.comm_timeout


def test_a_command_that_raises_is_reported_not_fatal():
    m, link, uart, clock, hals = make_link()

    def broken(*a):
        raise ZeroDivisionError("bug")

    m.abort = broken
    assert cmd(link, R.CMD_ABORT) == (4, C.ERR_INTERNAL)
    assert link.bank.internal_errors == 1
    assert cmd(link, R.CMD_TRACKING, 1) == (0, C.OK)      # the board goes on
