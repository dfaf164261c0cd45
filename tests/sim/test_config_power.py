"""Configuration over Modbus registers: unlock, commit, and a power cut in the middle of the write."""

import profiles
import pytest
import regmap as R

from sim.board import Board
from sim.flash import PowerCut, SimFlash

FIELD = [f[0] for f in profiles.FIELDS].index("slew_mdeg_s")


def words(*vals):
    b = bytearray()
    for v in vals:
        b += bytes(((v >> 8) & 0xFF, v & 0xFF))
    return b


def commit_slew(board, slew_mdeg_s):
    bank = board.link.bank
    assert bank.write_regs(R.HR_UNLOCK, 1, words(R.UNLOCK_1), 0) == 0
    assert bank.write_regs(R.HR_UNLOCK, 1, words(R.UNLOCK_2), 0) == 0
    assert bank.write_regs(R.HR_CONFIG_RA + 2 * FIELD, 2, words(0, slew_mdeg_s), 0) == 0
    return bank.write_regs(R.HR_CONFIG_CMD, 1, words(R.CFG_COMMIT), 0)


def test_committed_config_applies_at_next_start():
    flash = SimFlash()
    b = Board(link=True, flash=flash)
    assert b.store.defaults and b.ra.cfg.slew_hz == 23934
    assert commit_slew(b, 500) == 0
    assert b.link.bank.config_pending
    assert b.ra.cfg.slew_hz == 23934                 # not live: a moving axis keeps its profile
    b2 = Board(link=True, flash=flash)               # power cycle
    assert not b2.store.defaults and b2.ra.cfg.slew_hz == 11967


@pytest.mark.parametrize("cut", [0, 3, 12, 40, 100, 201])
def test_power_cut_during_config_write_keeps_the_previous(cut):
    flash = SimFlash()
    b = Board(link=True, flash=flash)
    assert commit_slew(b, 500) == 0
    b = Board(link=True, flash=flash)
    flash.cut_after_bytes = cut
    with pytest.raises(PowerCut):
        commit_slew(b, 800)                          # the supply fails mid-write
    after = Board(link=True, flash=flash)            # reboot
    assert after.ra.cfg.slew_hz == 11967             # the previous configuration survived
    assert after.ra.mode == 0                        # uncalibrated: no goto before calibration


def test_invalid_config_is_refused_and_nothing_is_written():
    flash = SimFlash()
    b = Board(link=True, flash=flash)
    booted = flash.writes                            # the power-up counter (firmware/bootcount.py)
    assert commit_slew(b, 9000) == 3                 # 215 kHz: above the 65535 Hz output
    assert flash.writes == booted and not b.link.bank.config_pending
