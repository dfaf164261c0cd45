"""Mount profile: one validated set of integer parameters per axis.

Owns the default profiles (seed 000's MTM-500 RA axis, and a Dec axis built
from the same parts), the table of every field with its unit and allowed
range, and ``validate()``, which refuses a bad value at start with the field's
name and range.  The host imports this module too (one source of truth).

Units are in the names: _mdeg (milli-degree), _mdeg_s (mdeg per second),
_hz (pulses per second at the Step input), _pulses, _ms, _counts.
"""

# (name, min, max, meaning).  Kept as a tuple of tuples: no allocation later.
FIELDS = (
    ("worm_ratio", 1, 2000, "main worm pair ratio i_wf (seed 000 §3.1: 338)"),
    ("gearbox_ratio", 1, 200, "servo planetary gearbox ratio i_g (seed 000: 10)"),
    ("egear_c", 1, 1000000, "servo electronic-gear coefficient C (seed 000 eq 13: 112000)"),
    ("egear_j", 1, 32765, "electronic gear numerator j (seed 000 eq 13)"),
    ("egear_k", 1, 32765, "electronic gear denominator k (seed 000 eq 13)"),
    ("motor_encoder_bits", 10, 24, "servo motor encoder resolution, bits (HANPOSE 60SS40: 17)"),
    ("motor_max_rpm", 1, 10000, "servo rated speed, rev/min (HANPOSE 60SS40: 3000)"),
    ("track_hz", 1, 65535, "sidereal tracking control frequency F, pulses/s (seed 000 §5.1: 50..200)"),
    ("pulse_max_hz", 1, 65535, "pulse output limit, pulses/s (seed 000 §5.1: 65535)"),
    ("slew_mdeg_s", 1, 10000, "slewing speed V_m, mdeg/s (seed 000 §3.1: 1 deg/s)"),
    ("accel_mdeg_s2", 1, 20000, "acceleration and braking deceleration, mdeg/s^2"),
    ("abs_encoder_bits", 8, 20, "absolute axis encoder resolution, bits (seed 000 §4.3: 12)"),
    ("abs_zero_mdeg", 0, 359999, "axis angle past the reference point where the absolute encoder reads 0, mdeg"),
    ("ref_angle_mdeg", -360000, 360000, "axis angle of the reference point X = 0 (RA: hour angle 18h = 270000), mdeg"),
    ("limit_min_mdeg", 1, 359999, "lower software limit, mdeg past the reference point"),
    ("limit_max_mdeg", 1, 359999, "upper software limit, mdeg past the reference point"),
    ("fine_zone_pulses", 1, 100000, "fine-positioning zone K (seed 000 eq 8 margin), pulses"),
    ("fine_hz", 1, 10000, "speed through the fine zone v_min (seed 002 eq 16), pulses/s"),
    ("fine_ticks", 2, 100, "fine-zone capture time constant, control ticks (>= 2: no overshoot)"),
    ("lock_deadband_pulses", 0, 10, "|X_d| treated as locked while tracking, pulses"),
    ("settle_ticks", 1, 1000, "ticks within the lock band before a slew is declared finished"),
    ("tick_ms", 1, 100, "control tick period, ms"),
    ("calib_mdeg_s", 1, 5000, "calibration rotation speed, mdeg/s"),
    ("calib_edges", 1, 16, "absolute-encoder edges measured per direction during calibration"),
    ("tracks_sidereal", 0, 1, "1 for the RA (hour-angle) axis, 0 for Dec"),
    ("follow_k_milli", 0, 10000, "seed 002 eq 19 working-off coefficient k while tracking, 1/1000 s^-1 "
                                 "(alt-az: A 750, Z 500); 0: seed 000's capture law"),
)

# Fields added after the first stored-record format, with the value that keeps the behaviour
# a board had before the field existed: a record written then loads with these (config_store).
LEGACY = (("follow_k_milli", 0),)

# seed 000: MTM-500 RA axis.  j/k = 2021/46 makes F*j/k = 4393.478 = W of
# eq (17) for i = 3380 and C = 112000 at F = 100 Hz (relative error 1.5e-7).
RA_DEFAULT = {
    "worm_ratio": 338,
    "gearbox_ratio": 10,
    "egear_c": 112000,
    "egear_j": 2021,
    "egear_k": 46,
    "motor_encoder_bits": 17,
    "motor_max_rpm": 3000,
    "track_hz": 100,
    "pulse_max_hz": 65535,
    "slew_mdeg_s": 1000,
    "accel_mdeg_s2": 500,
    "abs_encoder_bits": 12,
    "abs_zero_mdeg": 0,
    "ref_angle_mdeg": 270000,      # hour angle 18h
    "limit_min_mdeg": 7500,        # HA 18h30m
    "limit_max_mdeg": 352500,      # HA 17h30m
    "fine_zone_pulses": 200,
    "fine_hz": 400,
    "fine_ticks": 4,
    "lock_deadband_pulses": 1,
    "settle_ticks": 5,
    "tick_ms": 10,
    "calib_mdeg_s": 50,
    "calib_edges": 4,
    "tracks_sidereal": 1,
    "follow_k_milli": 0,
}

# Dec axis: same drive train; mechanical angle counted from -100 deg so the
# travel -95..+255 deg covers both pier sides without crossing X = 0.
DEC_DEFAULT = dict(RA_DEFAULT)
DEC_DEFAULT.update({
    "ref_angle_mdeg": -100000,
    "limit_min_mdeg": 5000,
    "limit_max_mdeg": 355000,
    "tracks_sidereal": 0,
})

# An alt-azimuth fork on the same drive trains: azimuth (the cable-wrap reference point, never
# crossed, at north; travel 7.5..352.5 deg) and altitude (-5..90 deg).  Both track only at the
# rates the host streams (tracks_sidereal = 0) and follow them by seed 002's law (P2-7, eq 19:
# k_A = 0.75 /s, k_Z = 0.5 /s).
AZ_DEFAULT = dict(RA_DEFAULT)
AZ_DEFAULT.update({"ref_angle_mdeg": 0, "limit_min_mdeg": 7500, "limit_max_mdeg": 352500,
                   "tracks_sidereal": 0, "follow_k_milli": 750})
ALT_DEFAULT = dict(DEC_DEFAULT)
ALT_DEFAULT.update({"ref_angle_mdeg": -10000, "limit_min_mdeg": 5000, "limit_max_mdeg": 100000,
                    "tracks_sidereal": 0, "follow_k_milli": 500})


def validate(profile, axis_name="axis"):
    """Raise ValueError naming the field and its range; return the profile."""
    for name, lo, hi, meaning in FIELDS:
        if name not in profile:
            raise ValueError("%s.%s missing (%s; allowed %d..%d)" % (axis_name, name, meaning, lo, hi))
        v = profile[name]
        if not isinstance(v, int) or isinstance(v, bool) or v < lo or v > hi:
            raise ValueError("%s.%s = %r out of range %d..%d (%s)" % (axis_name, name, v, lo, hi, meaning))
    for name in profile:
        known = False
        for f in FIELDS:
            if f[0] == name:
                known = True
        if not known:
            raise ValueError("%s.%s is not a profile field" % (axis_name, name))
    if profile["limit_min_mdeg"] >= profile["limit_max_mdeg"]:
        raise ValueError("%s.limit_min_mdeg (%d) must be below limit_max_mdeg (%d)"
                         % (axis_name, profile["limit_min_mdeg"], profile["limit_max_mdeg"]))
    return profile
