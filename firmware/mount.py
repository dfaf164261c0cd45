"""The mount: RA (hour-angle) and Dec axes, the sidereal clock, Sync and sky commands.

Owns the sky <-> machine relation of seed 000 eq (12),
    R_t*K_st + S_add = Ra + X/K_x,
split as LST = S (sidereal.py) and HA(X) = ha_zero + X * 360deg / P_rev, where
P_rev = K_x (pulses per revolution, an exact fraction: nominal from the
gear train, replaceable by the eq (19) calibration) and ha_zero the constant
that Sync solves (seed 000 P0-3).  Angles are milliarcseconds (mas): HA and RA
in mas of arc (1 ms of time = 15 mas), so 24 h = 1 296 000 000 mas.

Every command returns codes.OK or a codes.ERR_* value; a refused command
changes nothing.  RA/Dec gotos check both axes before moving either.
"""

try:
    from micropython import const
except ImportError:  # CPython (simulator, tests)
    def const(x):
        return x

from axis import codes as C
from axis.axis import Axis
from axis.sidereal import K_ST_DEN, K_ST_NUM, SiderealClock
from guide.inputs import OperatorInputs
from regmap import REV_MAS, SHIFT_CLOCK_MAX_US

_MODE_FAULT = const(7)            # codes.MODE_FAULT / MODE_STOPPING as compile-time constants (tick path)
_MODE_STOPPING = const(6)
_MAS_PER_MDEG = 3600


class Mount:
    def __init__(self, ra_profile, dec_profile, ra_hal, dec_hal, ticks_diff, ticks_us=None, safety=None,
                 inputs=None):
        self.ra = Axis(ra_profile, ra_hal, "ra")
        self.dec = Axis(dec_profile, dec_hal, "dec")
        # the board's safety I/O (hal_rp2.Safety; None: a board without them): the emergency-stop
        # loop (estop_open(), debounced) and each axis's drive enable output (drive(axis, on))
        self.safety = safety
        self.estop = False               # latched when the loop opened, until closed and cleared
        self.estop_open = False          # the loop's state at the last tick
        if safety is not None:           # the drives off from power-up until the first tick decides
            self.ra.drive_on = self.dec.drive_on = False
        self.held = False                # the maintenance stop (make flash): drives off for good
        # the ST-4 port and the hand pad (hal_rp2.OperatorIo: read() -> bits; None: not fitted)
        self.inputs = inputs
        self.operator = OperatorInputs()
        self.clock = SiderealClock()
        self.ticks_diff = ticks_diff
        self.ticks_us = ticks_us           # lets a clock setting between ticks be exact
        self.last_us = None
        # HA of X = 0 and Dec-axis angle of X = 0, from the reference points
        self.ha_zero_mas = self._wrap(ra_profile["ref_angle_mdeg"] * _MAS_PER_MDEG)
        self.dec_zero_mas = dec_profile["ref_angle_mdeg"] * _MAS_PER_MDEG
        self.ticks = 0                   # control ticks run since power-up, mod 2**30 (a small int)
        # Dec guide rate: the same angular rate as RA's default (0.5x sidereal)
        ra_c, dec_c = self.ra.cfg, self.dec.cfg
        num = ra_c.track_hz * dec_c.ppr_num * ra_c.ppr_den
        den = 2 * ra_c.ppr_num * dec_c.ppr_den
        hz = num // den
        self.dec.guide.set_rate(hz, (num - hz * den) * 65536 // den, 65536)
        self.dec.guide2.set_rate(hz, (num - hz * den) * 65536 // den, 65536)

    @staticmethod
    def _wrap(ha_mas):
        """Hour angle into (-12h, +12h]: keeps it a small int."""
        a = ha_mas % REV_MAS
        return a - REV_MAS if a > REV_MAS // 2 else a

    # ---- time ----

    def set_ut1(self, day, ms, longitude_mas):
        if day < -36525 or day > 73050 or ms < 0 or ms >= 86400000:
            return C.ERR_RANGE
        if longitude_mas <= -REV_MAS // 2 or longitude_mas > REV_MAS // 2:
            return C.ERR_RANGE
        since = 0
        if self.ticks_us is not None and self.last_us is not None:
            since = self.ticks_diff(self.ticks_us(), self.last_us)
            if since < 0 or since > 1000000:
                since = 0
        self.clock.set_ut1(day, ms, longitude_mas, since)
        return C.OK

    def set_utc(self, day, ms, dut1_ms, longitude_mas):
        """Set the clock from UTC and DUT1 = UT1 - UTC (|DUT1| < 0.9 s, from IERS)."""
        if dut1_ms < -1000 or dut1_ms > 1000 or ms < 0 or ms >= 86400000:
            return C.ERR_RANGE
        ms += dut1_ms
        if ms < 0:
            ms += 86400000
            day -= 1
        elif ms >= 86400000:
            ms -= 86400000
            day += 1
        return self.set_ut1(day, ms, longitude_mas)

    def shift_clock(self, d_us):
        """Move the UT1 clock (and S with it) by d_us: the host's correction of an offset it measured
        from dated status reads, the same whenever the command runs."""
        if not self.clock.time_set:
            return C.ERR_NO_TIME
        if d_us < -SHIFT_CLOCK_MAX_US or d_us > SHIFT_CLOCK_MAX_US:
            return C.ERR_RANGE
        self.clock.shift_us(d_us)
        return C.OK

    def lst_mas(self):
        return self.clock.lst_ms * 15

    # ---- machine <-> sky (long ints allowed: commands only) ----

    @staticmethod
    def angle_to_x(axis, angle_mas, zero_mas):
        cfg = axis.cfg
        a = (angle_mas - zero_mas) % REV_MAS
        return a * cfg.ppr_num // (REV_MAS * cfg.ppr_den)

    @staticmethod
    def x_to_angle(axis, x, zero_mas):
        cfg = axis.cfg
        return zero_mas + x * REV_MAS * cfg.ppr_den // cfg.ppr_num

    def ha_to_x(self, ha_mas):
        return self.angle_to_x(self.ra, ha_mas, self.ha_zero_mas)

    def x_to_ha(self, x):
        a = self.x_to_angle(self.ra, x, self.ha_zero_mas) % REV_MAS
        return a - REV_MAS if a > REV_MAS // 2 else a

    def dec_to_x(self, dec_mas):
        return self.angle_to_x(self.dec, dec_mas, self.dec_zero_mas)

    def x_to_dec(self, x):
        return self.x_to_angle(self.dec, x, self.dec_zero_mas)

    def set_kx(self, ppr_num, ppr_den):
        """Replace K_x (pulses per RA-axis revolution) by a calibrated fraction (eq 19)."""
        if ppr_num <= 0 or ppr_den <= 0 or ppr_num // ppr_den >= (1 << 30):
            return C.ERR_RANGE
        ha_mas = self.x_to_ha(self.ra.x)
        self.ra.cfg.ppr_num = ppr_num
        self.ra.cfg.ppr_den = ppr_den
        # keep the current pointing: re-solve ha_zero for the same X
        self.ha_zero_mas = self._wrap(ha_mas - self.ra.x * REV_MAS * ppr_den // ppr_num)
        return C.OK

    # ---- commands ----

    def goto_ha_dec(self, ha_mas, dec_axis_mas, track):
        """Slew to a fixed hour angle (track=False) or to that HA now, then track."""
        if ha_mas <= -REV_MAS or ha_mas >= REV_MAS:
            return C.ERR_RANGE
        xd = self.dec_to_x(dec_axis_mas)
        if not track:
            return self._goto(self.ha_to_x(ha_mas), xd, False)
        return self._goto_tracking_q16(self.ha_uas_to_x_q16(ha_mas * 1000), xd)

    def goto_ra_dec(self, ra_mas, dec_axis_mas):
        """Slew onto the moving sky position (RA, Dec-axis angle) and track it: the object counter
        starts on the place to 2**-16 pulse at the sidereal time of the last tick (to the microsecond),
        not on the pulse below it - the same sky position whenever the command runs."""
        if not self.clock.time_set:
            return C.ERR_NO_TIME
        if ra_mas < 0 or ra_mas >= REV_MAS:
            return C.ERR_RANGE
        ha_uas = self.lst_uas() - ra_mas * 1000
        return self._goto_tracking_q16(self.ha_uas_to_x_q16(ha_uas), self.dec_to_x(dec_axis_mas))

    def _goto_tracking_q16(self, xr_q16, xd):
        return self._goto(xr_q16 >> 16, xd, True, xr_q16 & 0xFFFF)

    def lst_uas(self):
        """The sidereal time at the last tick in micro-arcseconds (long ints: commands only): S with
        its K_st remainder and the UT1 clock's sub-ms carry."""
        c = self.clock
        return (c.lst_ms * 15000 + c._s_acc * 15000 // K_ST_DEN
                + c._us * 15 * K_ST_NUM // K_ST_DEN) % (REV_MAS * 1000)

    def ha_uas_to_x_q16(self, ha_uas):
        """Hour angle (uas) -> RA machine coordinate in 1/65536 pulse (eq 12, exact fractions)."""
        cfg = self.ra.cfg
        rev = REV_MAS * 1000
        a = (ha_uas - self.ha_zero_mas * 1000) % rev
        return a * cfg.ppr_num * 65536 // (rev * cfg.ppr_den)

    def goto_axes(self, xr, xd, track):
        """Slew to machine coordinates (pulses); track=True follows the sky from there."""
        return self._goto(xr, xd, track)

    def _goto(self, xr, xd, track, ra_phase16=0):
        ra, dec = self.ra, self.dec
        for ax, x in ((ra, xr), (dec, xd)):
            err = ax._can_move()
            if err:
                return err
            if x < ax.cfg.x_min or x > ax.cfg.x_max:
                return C.ERR_LIMIT
        err = ra.goto_tracking(xr, ra_phase16) if track else ra.goto_fixed(xr)
        if err:
            return err
        # tracking: Dec holds its position in a closed loop (guide pulses act on it)
        return dec.goto_tracking(xd) if track else dec.goto_fixed(xd)

    def offset_axes(self, dx_ra, dx_dec):
        """Move the axes by pulses (Axis.offset); an axis with dx = 0 is not touched (the paper's
        "Dec clamped"); refused as a whole if either axis would refuse."""
        for ax, dx in ((self.ra, dx_ra), (self.dec, dx_dec)):
            if dx:
                err = ax.offset_error(dx)
                if err:
                    return err
        if dx_ra:
            err = self.ra.offset(dx_ra)
            if err:
                return err
        return self.dec.offset(dx_dec) if dx_dec else C.OK

    def sync_ra(self, ra_mas):
        """Seed 000 P0-3 / eq (12): the current X now points at ra_mas."""
        if not self.clock.time_set:
            return C.ERR_NO_TIME
        if ra_mas < 0 or ra_mas >= REV_MAS:
            return C.ERR_RANGE
        if not self.ra.calibrated:
            return C.ERR_NOT_CALIBRATED
        return self.sync_ha(self.lst_mas() - ra_mas)

    def sync_ha(self, ha_mas):
        cfg = self.ra.cfg
        self.ha_zero_mas = self._wrap(ha_mas - self.ra.x * REV_MAS * cfg.ppr_den // cfg.ppr_num)
        return C.OK

    def sync_dec(self, dec_axis_mas):
        """The Dec axis's current X now points at this axis angle."""
        if dec_axis_mas <= -REV_MAS // 2 or dec_axis_mas > REV_MAS // 2:
            return C.ERR_RANGE
        cfg = self.dec.cfg
        self.dec_zero_mas = dec_axis_mas - self.dec.x * REV_MAS * cfg.ppr_den // cfg.ppr_num
        return C.OK

    def shift_zero(self, d_ha_mas, d_dec_mas):
        """Add to the zero constants (eq 12): a Sync computed by the host from a dated status -
        the axes' angles at that tick against the star's place at that instant - is the same
        whenever it runs (sync_ha, "the current X points at ...", is not: the axis tracks on)."""
        half = REV_MAS // 2
        if d_ha_mas <= -half or d_ha_mas > half or d_dec_mas <= -half or d_dec_mas > half:
            return C.ERR_RANGE
        if not (self.ra.calibrated and self.dec.calibrated):
            return C.ERR_NOT_CALIBRATED
        self.ha_zero_mas = self._wrap(self.ha_zero_mas + d_ha_mas)
        self.dec_zero_mas += d_dec_mas
        return C.OK

    def set_park(self, xr, xd):
        for ax, x in ((self.ra, xr), (self.dec, xd)):
            if x < ax.cfg.x_min or x > ax.cfg.x_max:
                return C.ERR_LIMIT
        self.ra.park_x = xr
        self.dec.park_x = xd
        return C.OK

    def pulse_guide(self, direction, duration_ms):
        """regmap.GUIDE_*: 0 N (+Dec axis), 1 S, 2 E (-RA axis), 3 W (+RA axis)."""
        if direction == 0:
            return self.dec.pulse_guide(1, duration_ms)
        if direction == 1:
            return self.dec.pulse_guide(-1, duration_ms)
        if direction == 2:
            return self.ra.pulse_guide(-1, duration_ms)
        if direction == 3:
            return self.ra.pulse_guide(1, duration_ms)
        return C.ERR_RANGE

    def pulse_axis(self, axis, channel, direction, duration_ms):
        """A guide pulse on one machine axis and channel (alt-az sky pulses; machine sense +1/-1)."""
        ax = self.ra if axis == 0 else (self.dec if axis == 1 else None)
        if ax is None or channel < 0 or channel > 1:
            return C.ERR_RANGE
        return ax.pulse_guide(direction, duration_ms, channel)

    def segment(self, axis, t_ms, x, xf, hz, frac, den, g_ref):
        """Seed 002 P2-7 streamed: at board UT1 t_ms (ms of day) X_t = x + xf/65536 pulses, then
        the rate hz + frac/den (the sub-pulse phase too: a segment a second must not lose it).
        The lead time: t_ms at most 1 s in the past (applied at once, as if on time) and at
        most 10 s ahead."""
        ax = self.ra if axis == 0 else (self.dec if axis == 1 else None)
        if ax is None or t_ms < 0 or t_ms >= 86400000:
            return C.ERR_RANGE
        if not self.clock.time_set:
            return C.ERR_NO_TIME
        ahead = self._ms_after(t_ms, self.clock.ms)
        if ahead < -1000 or ahead > 10000:
            return C.ERR_RANGE
        return ax.set_segment(t_ms, x, xf, hz, frac, den, g_ref)

    @staticmethod
    def _ms_after(a_ms, b_ms):
        """a - b for two ms-of-day values, across midnight: in -43200000..43199999."""
        d = a_ms - b_ms
        if d >= 43200000:
            d -= 86400000
        elif d < -43200000:
            d += 86400000
        return d

    def abort(self):
        self.ra.abort()
        self.dec.abort()
        return C.OK

    def set_tracking(self, on):
        err = self.ra.set_tracking(on)
        if err:
            return err
        return self.dec.set_tracking(on)

    def park(self):
        err = self.ra.park()
        if err:
            return err
        return self.dec.park()

    def unpark(self):
        self.ra.unpark()
        self.dec.unpark()
        return C.OK

    def calibrate(self):
        err = self.ra.calibrate()
        if err:
            return err
        return self.dec.calibrate()

    def clear_fault(self):
        """Clear the emergency stop once its loop is closed, and the axes' latched faults."""
        if self.estop:
            if self.estop_open:
                return C.ERR_ESTOP          # the loop is still open: nothing cleared
            self.estop = False
            self.ra.clear_estop()
            self.dec.clear_estop()
        err = self.ra.clear_fault()
        err2 = self.dec.clear_fault()
        if self.safety is not None:
            self._drives()                  # re-enabled now: the axes re-sync before any command
        return err if err else err2

    def set_inputs(self, st4_on, pad_on, pad_rate):
        """Switch the ST-4 port and the hand pad on or off, and set the pad's rate (0 guide,
        1 centre, 2 slew); a press held now is not affected until it is released."""
        return self.operator.set(st4_on, pad_on, pad_rate)

    def hold_drives_off(self):
        """The maintenance stop: the drives stay off (both axes brake to rest first, main.py)."""
        self.held = True
        self._drive(self.ra, 0, False)
        self._drive(self.dec, 1, False)

    # ---- safety I/O: the emergency stop and the drives' enable (docs/safety.md) ----

    def _safety_tick(self):
        s = self.safety
        ra, dec = self.ra, self.dec
        opened = s.estop_open()
        self.estop_open = opened
        if opened and not self.estop:
            self.estop = True
            ra.emergency_stop()
            dec.emergency_stop()
        self._drives()

    def _drives(self):
        ra, dec = self.ra, self.dec
        # each axis's drive enabled while it may move: off for a latched E-stop once both axes
        # stand (stop category 1), for its own latched drive or encoder fault (the other axis
        # goes on), and in the maintenance stop
        standing = ra.mode != _MODE_STOPPING and dec.mode != _MODE_STOPPING
        off = self.held or (self.estop and standing)
        self._drive(ra, 0, not off and ra.mode != _MODE_FAULT)
        self._drive(dec, 1, not off and dec.mode != _MODE_FAULT)

    def _drive(self, ax, axis, on):
        if on == ax.drive_on:
            return
        if on and ax.drive_was_on:
            ax.drives_lost()                # the servo was off: the axis may have been turned
        ax.drive_on = on
        if on:
            ax.drive_was_on = True
        if self.safety is not None:
            self.safety.drive(axis, on)

    # ---- the control tick ----

    def tick(self, now_us):
        last = self.last_us
        self.last_us = now_us
        if last is None:
            return
        dt = self.ticks_diff(now_us, last)
        if dt <= 0:
            return
        self.ticks = (self.ticks + 1) & 0x3FFFFFFF
        self.clock.tick(dt)
        if self.safety is not None:
            self._safety_tick()
        if self.inputs is not None:       # after the E-stop: a press during a stop is refused
            self.operator.sample(self.inputs.read(), self.ra, self.dec)
        self.ra.tick(dt)
        self.dec.tick(dt)
        if self.ra.seg_pending:
            self._segment_due(self.ra)
        if self.dec.seg_pending:
            self._segment_due(self.dec)

    def _segment_due(self, ax):
        clock = self.clock
        late = self._ms_after(clock.ms, ax.seg_t_ms)
        if late >= 0:
            ax.start_segment(late * 1000 + clock._us)
