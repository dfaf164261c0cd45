"""A tracking goto starts the object counter on the place to 2**-16 pulse, not on the pulse below it
(CMD_GOTO_RADEC / CMD_GOTO_HADEC with tracking): the same sky position whenever the command runs
(both lanes)."""

from axis import codes as C
from fw_fakes import tracking_mount

REV_UAS = 1296000000 * 1000
# the phase is kept to 2**-16 pulse, stored in the NCO's 1e-6 pulse units and read back: three units of
# 2**-16 pulse (~7 uas) is the whole round trip; the pulse floor this replaces was up to 150 000 uas
ROUND_TRIP_Q16 = 3


def _ha_of_object_uas(m):
    """The hour angle (uas) the RA object counter stands for, count and sub-pulse phase together."""
    cfg = m.ra.cfg
    q = m.ra.obj.count * 65536 + m.ra.obj.phase16()
    return (q * REV_UAS * cfg.ppr_den // (cfg.ppr_num * 65536) + m.ha_zero_mas * 1000) % REV_UAS


def _diff(a, b):
    d = (a - b) % REV_UAS
    return d - REV_UAS if d > REV_UAS // 2 else d


def test_goto_radec_lands_the_object_counter_on_the_place_to_a_fraction_of_a_pulse():
    m = tracking_mount()[0]
    tol_uas = ROUND_TRIP_Q16 * (REV_UAS * m.ra.cfg.ppr_den // (m.ra.cfg.ppr_num * 65536) + 1)
    lst = m.lst_uas()
    base = (lst // 1000 - 15 * 3600000 * 2) % 1296000000          # two hours east
    for k in range(7):
        ra_mas = base + k * 23                                   # steps of 0.15 pulse
        assert m.goto_ra_dec(ra_mas, 30 * 3600000) == C.OK
        want = (lst - ra_mas * 1000) % REV_UAS
        assert abs(_diff(_ha_of_object_uas(m), want)) <= tol_uas, k


def test_goto_hadec_tracking_keeps_the_fraction_and_a_fixed_goto_does_not_track():
    m = tracking_mount()[0]
    tol_uas = ROUND_TRIP_Q16 * (REV_UAS * m.ra.cfg.ppr_den // (m.ra.cfg.ppr_num * 65536) + 1)
    for ha_mas in (-3600000 * 15 * 2 + 7, -3600000 * 15 * 2 + 80):
        assert m.goto_ha_dec(ha_mas, 30 * 3600000, True) == C.OK
        assert abs(_diff(_ha_of_object_uas(m), ha_mas * 1000)) <= tol_uas
    assert m.goto_ha_dec(-3600000 * 15, 30 * 3600000, False) == C.OK
    assert m.ra.obj.phase16() == 0 and m.ra.obj.hz == 0
