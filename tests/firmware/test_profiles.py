"""Profile validation names the field and its range (runs in both lanes)."""

import profiles as profile
from axis.config import AxisConfig


def refused(p, name):
    try:
        profile.validate(p, "ra")
        AxisConfig(p, "ra")
    except ValueError as e:
        return str(e)
    raise AssertionError("accepted a bad profile: " + name)


def test_defaults_are_valid():
    profile.validate(dict(profile.RA_DEFAULT), "ra")
    profile.validate(dict(profile.DEC_DEFAULT), "dec")
    cfg = AxisConfig(profile.RA_DEFAULT, "ra")
    # seed 000: i = 3380, C = 112000, j/k = 2021/46 -> 8 616 407.7 pulses per revolution
    assert cfg.ppr_num // cfg.ppr_den == 8616407
    assert cfg.slew_hz == 23934           # 1 deg/s
    assert cfg.x_min > 0 and cfg.x_max < cfg.x_rev


def test_out_of_range_value_names_field_and_range():
    for name, bad in (("worm_ratio", 0), ("egear_j", 32766), ("tick_ms", 0), ("track_hz", 70000)):
        p = dict(profile.RA_DEFAULT)
        p[name] = bad
        msg = refused(p, name)
        assert name in msg and ".." in msg, msg


def test_wrong_type_and_unknown_field_refused():
    p = dict(profile.RA_DEFAULT)
    p["slew_mdeg_s"] = "1000"
    assert "slew_mdeg_s" in refused(p, "type")
    p = dict(profile.RA_DEFAULT)
    p["wrom_ratio"] = 338
    assert "wrom_ratio" in refused(p, "unknown")


def test_derived_checks():
    p = dict(profile.RA_DEFAULT)
    p["slew_mdeg_s"] = 3000              # 71 802 Hz: above the 65535 Hz output
    assert "pulse_max_hz" in refused(p, "slew too fast")
    p = dict(profile.RA_DEFAULT)
    p["limit_min_mdeg"] = 500            # 0.5 deg from the reference point: no braking room
    assert "braking distance" in refused(p, "limit too close")
    p = dict(profile.RA_DEFAULT)
    p["limit_min_mdeg"] = 200000
    p["limit_max_mdeg"] = 100000
    assert "limit_min_mdeg" in refused(p, "limits swapped")
