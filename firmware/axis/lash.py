"""Backlash take-up of one axis: extra pulses that cross the gear's dead zone on reversal.

Owns the backlash B (pulses), the take-up rate and the take-up state L, the
pulses already spent inside the dead zone (0: engaged on the negative flank,
B: on the positive flank).  Whenever the commanded motion (slew, MoveAxis,
tracking, guide pulse) reverses, L is driven to the other flank at the
take-up rate by an NCO whose pulses go out with the motion's own; the axis
subtracts L from X, so the take-up never shows as pointing motion
(docs/backlash.md).  While the motion does not reverse, L does not move.

The rate for each tick is whole pulses: d * 1000 // tick_ms moves exactly d
pulses in a nominal tick, clamped to the take-up rate.  No allocation.
"""

from axis.nco import Nco


class Lash:
    def __init__(self, tick_ms):
        self.tick_ms = tick_ms
        self.nco = Nco()             # count = L, the take-up state, pulses
        self.pulses = 0              # B
        self.rate_hz = 0
        self.dir = 0                 # +1/-1: flank of the last commanded motion, 0 unknown
        self.taking_up = False

    def configure(self, pulses, rate_hz):
        """Set B and the rate (outside the tick).  Returns the change of L the caller
        must fold into its offset so that X does not move (nothing moved physically)."""
        if pulses < 0 or pulses > 65535 or rate_hz < 0 or rate_hz > 65535:
            return None
        if pulses and rate_hz < 1:
            return None
        old = self.nco.count
        self.pulses = pulses
        self.rate_hz = rate_hz
        # the gear is engaged on the flank of the last motion: start there, no take-up
        new = pulses if self.dir > 0 else 0
        self.nco.reset(new)
        self.nco.set_rate(0, 0, 1)
        self.taking_up = False
        return new - old

    def update(self, motion_dir):
        """Set the take-up rate for the next tick from the sign of the commanded motion."""
        if motion_dir:
            self.dir = motion_dir
        if self.pulses == 0:
            return 0                    # no backlash set: configure() left L = 0 at rate 0, it stays
        nco = self.nco
        goal = self.pulses if self.dir > 0 else 0      # B = 0: always 0 (configure reset it)
        d = goal - nco.count
        if d == 0:
            nco.set_rate(0, 0, 1)
            self.taking_up = False
            return 0
        hz = d * 1000 // self.tick_ms
        r = self.rate_hz                               # >= 1 whenever B > 0 (configure)
        if hz > r:
            hz = r
        elif hz < -r:
            hz = -r
        if hz == 0:
            hz = 1 if d > 0 else -1
        nco.set_rate(hz, 0, 1)
        self.taking_up = True
        return hz
