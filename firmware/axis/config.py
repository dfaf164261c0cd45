"""Derived integer constants of one axis, computed once at start from its profile.

Owns the conversion of a validated profile (mdeg, mdeg/s, gear ratios) into
the pulse-domain constants the control tick uses, and the checks that only
make sense on derived values (motor speed, braking room before the reference
point, small-int budgets).  Long integers are allowed here (set-up only);
every attribute this produces is a small int.
"""

from axis import brake
from regmap import REV_MAS

_MDEG_PER_REV = 360000
_SMALL = 1 << 29


def _gcd(a, b):
    while b:
        a, b = b, a % b
    return a


class AxisConfig:
    def __init__(self, profile, name):
        p = profile
        self.name = name
        self.profile = p
        # pulses per axis revolution as an exact fraction: the servo turns one
        # motor revolution per C*k/j pulses (seed 000 eq 13), then i_g * i_wf.
        num = p["egear_c"] * p["egear_k"] * p["gearbox_ratio"] * p["worm_ratio"]
        den = p["egear_j"]
        g = _gcd(num, den)
        self.ppr_num = num // g          # pulses per revolution = ppr_num / ppr_den
        self.ppr_den = den // g
        if self.ppr_num // self.ppr_den >= (1 << 30):
            self._bad("pulses per axis revolution %d exceeds 2**30; lower C*k/j" % (self.ppr_num // self.ppr_den))
        self.tick_ms = p["tick_ms"]
        self.tick_us = p["tick_ms"] * 1000
        self.track_hz = p["track_hz"] if p["tracks_sidereal"] else 0
        self.slew_hz = self.mdeg_to_pulses(p["slew_mdeg_s"])
        self.accel_hz_s = self.mdeg_to_pulses(p["accel_mdeg_s2"])
        self.calib_hz = self.mdeg_to_pulses(p["calib_mdeg_s"])
        if self.slew_hz > p["pulse_max_hz"]:
            self._bad("slew_mdeg_s = %d needs %d pulses/s, above pulse_max_hz = %d"
                      % (p["slew_mdeg_s"], self.slew_hz, p["pulse_max_hz"]))
        rpm = 60 * self.slew_hz * p["egear_j"] // (p["egear_c"] * p["egear_k"])
        if rpm > p["motor_max_rpm"]:
            self._bad("slew_mdeg_s = %d turns the motor at %d rpm, above motor_max_rpm = %d"
                      % (p["slew_mdeg_s"], rpm, p["motor_max_rpm"]))
        self.dv_tick_hz = self.accel_hz_s * self.tick_ms // 1000
        if self.dv_tick_hz < 1:
            self._bad("accel_mdeg_s2 = %d is below one pulse/s per tick" % p["accel_mdeg_s2"])
        if self.calib_hz < 1 or self.calib_hz > self.slew_hz:
            self._bad("calib_mdeg_s = %d must give 1..%d pulses/s" % (p["calib_mdeg_s"], self.slew_hz))
        self.fine_pulses = p["fine_zone_pulses"]
        self.fine_hz = p["fine_hz"]
        # fine-zone capture: |u| = |X_d| * gain, gain = 1 / (fine_ticks ticks)
        self.fine_gain_den = self.tick_ms * p["fine_ticks"]        # u_hz = X_d*1000 // den
        if self.fine_hz * 1000 // self.fine_gain_den > self.dv_tick_hz * 1000 // self.tick_ms:
            self._bad("fine_hz = %d with fine_ticks = %d needs more than the available deceleration"
                      % (self.fine_hz, p["fine_ticks"]))
        if self.fine_hz >= self.slew_hz:
            self._bad("fine_hz = %d must be below the slew speed (%d pulses/s)" % (self.fine_hz, self.slew_hz))
        self.deadband_pulses = p["lock_deadband_pulses"]
        self.settle_ticks = p["settle_ticks"]
        # relative speed cap: slewing towards a target moving at track_hz
        self.vrel_max_hz = self.slew_hz + self.track_hz
        shift = 0
        while (self.vrel_max_hz >> shift) * (self.vrel_max_hz >> shift) >= _SMALL:
            shift += 1
        self.sq_shift = shift
        # the braking curve must use exactly the deceleration the per-tick rate
        # limiter delivers (a*T floored): a curve even 0.5 % steeper than the
        # limiter runs away from it (behind the curve, |X_d| shrinks faster).
        self.brake_hz_s = self.dv_tick_hz * 1000 // self.tick_ms
        self.two_a = 2 * self.brake_hz_s
        v = self.vrel_max_hz
        self.cruise_pulses = (v * v - self.fine_hz * self.fine_hz) // self.two_a + 1
        self.brake_max_pulses = (self.slew_hz * self.slew_hz) // self.two_a + self.slew_hz
        # software limits in machine coordinates (pulses past the reference point)
        self.x_min = self.mdeg_to_pulses(p["limit_min_mdeg"])
        self.x_max = self.mdeg_to_pulses(p["limit_max_mdeg"])
        self.x_min_profile = self.x_min  # the run-time window (meridian, axis limits) stays inside these
        self.x_max_profile = self.x_max
        self.x_rev = self.ppr_num // self.ppr_den
        room = self.brake_max_pulses + self.fine_pulses
        if self.x_min < room or self.x_rev - self.x_max < room:
            self._bad("software limits %d..%d mdeg leave less than the braking distance from the "
                      "reference point (%d pulses = %d mdeg needed each side)"
                      % (p["limit_min_mdeg"], p["limit_max_mdeg"], room, self.pulses_to_mdeg(room)))
        # seed 002 P2-7 following law (axis/follow.py): k, and a/k of eq (19) in pulses/s
        self.follow_k_milli = p["follow_k_milli"]
        if self.follow_k_milli:
            a = self.brake_hz_s
            self.follow_c_hz = a * 1000 // self.follow_k_milli
            if self.follow_c_hz >= (1 << 18) or 2 * a * self.fine_pulses >= _SMALL:
                self._bad("follow_k_milli = %d: a/k = %d pulses/s and 2a*K = %d pulses^2/s^2 must stay below "
                          "2**18 and 2**29 (raise k or lower the acceleration or the fine zone)"
                          % (self.follow_k_milli, self.follow_c_hz, 2 * a * self.fine_pulses))
            # eq (20)'s step (seed 002 eq 15: 0.01"/s), the 0.35" change limit, in mHz and pulses
            self.follow_step_mhz = max(1, 10000 * self.ppr_num // (REV_MAS * self.ppr_den))
            self.follow_change_pulses = max(1, 350 * self.ppr_num // (REV_MAS * self.ppr_den))
        else:
            self.follow_c_hz = 0
            self.follow_step_mhz = 0
            self.follow_change_pulses = 0
        self.abs_bits = p["abs_encoder_bits"]
        self.abs_codes = 1 << self.abs_bits
        self.abs_zero_pulses = self.mdeg_to_pulses(p["abs_zero_mdeg"])
        self.calib_edges = p["calib_edges"]
        self.ref_angle_mdeg = p["ref_angle_mdeg"]

    def _bad(self, text):
        raise ValueError("%s: %s" % (self.name, text))

    def mdeg_to_pulses(self, mdeg):
        return mdeg * self.ppr_num // (_MDEG_PER_REV * self.ppr_den)

    def pulses_to_mdeg(self, pulses):
        return pulses * _MDEG_PER_REV * self.ppr_den // self.ppr_num

    def brake_speed(self, dist_pulses):
        return brake.brake_speed_hz(dist_pulses, self.two_a, self.fine_hz, self.vrel_max_hz,
                                    self.cruise_pulses, self.sq_shift)

    def stop_speed(self, dist_pulses):
        """Largest speed that still stops (to 0) within dist: for limits."""
        if dist_pulses <= 0:
            return 0
        if dist_pulses >= self.cruise_pulses:
            return self.vrel_max_hz
        v = brake.brake_speed_hz(dist_pulses, self.two_a, 0, self.vrel_max_hz,
                                 self.cruise_pulses, self.sq_shift)
        if dist_pulses < 1000000:                       # keeps the product small
            step = dist_pulses * 1000 // self.tick_ms   # never step past in one tick
            if step < v:
                return step
        return v
