"""One telescope axis: counters, modes, positioning with braking, limits, calibration.

Owns the machine coordinate X (the pulse engine's exact count plus the
calibrated offset), the object counter X_t (an exact NCO at the object's
rate), their distance X_d = X_t - X (seed 000 §4.1), and the control law run
once per tick:

  relative frame: the command is v = v_t + u, u an integer pulses/s, so that
  once locked (u = 0) the output is exactly the object's rate, fraction and all.
  zones by |X_d| (seed 000 §4.2 with the physically correct braking law of
  seed 002 eqs 16-17; docs/motion.md):
    |X_d| > K           u -> min(v_max, sqrt(2a(|X_d|-K) + v_min^2) - a*T)
    K >= |X_d|          u -> min(v_min, |X_d| / (fine_ticks * T))   (capture)
    tracking, |X_d| <= deadband   u -> 0
  every change of u is limited to a*T per tick; the software limits cap the
  speed so that the axis can always stop before them.

Encoder watch: once an encoder calibration has succeeded, the absolute encoder
is read every ENC_CHECK_TICKS ticks while the axis holds or tracks; if its code
disagrees with X by more than two codes ENC_BAD_CHECKS times in a row (a slipped
coupling, missed pulses or a dead encoder: X can no longer be trusted, and the
software limits rest on X), the axis latches REASON_ENCODER and stops; only a
new calibration clears it.

Corrections that are not pointing motion (docs/pec.md, docs/backlash.md): the
pulse train also carries the periodic-error correction (pec.py, while
tracking) and the backlash take-up (lash.py, on every reversal).  Both are
exact NCO counts, and X excludes them:
    M = count + x_offset                 motor coordinate: the parts' phases
    X = M + x_bias - L - P               L take-up state, P correction in the train
so the position loop, the limits and the host see only the pointing.

Hardware arrives through one duck-typed ``hal`` object: set_rate(hz, frac,
den), count(), limit_pos(), limit_neg(), abs_code(), drive_alarm(),
torque_mnm(), and optionally index() (a PEC index sensor's latched edge).
The tick allocates nothing (tests/mpy checks it).
"""

from axis import codes as C
from axis.calibration import Calibrator
from axis.config import AxisConfig
from axis.follow import Follow
from axis.lash import Lash
from axis.nco import Nco, rate_valid
from axis.pec import Pec
from guide.pulse import GuideEngine
from regmap import REV_MAS

try:
    from micropython import const
except ImportError:  # CPython (simulator, tests)
    def const(x):
        return x

# the codes the tick compares against, as compile-time constants (axis/codes.py's values:
# a module attribute lookup per comparison cost ~8 us each on the RP2040; tests/firmware/axis/
# test_axis_codes.py checks they are the same numbers)
_MODE_CALIBRATING = const(1)
_MODE_FAULT = const(7)
_MODE_IDLE = const(2)
_MODE_LIMIT = const(8)
_MODE_PARKED = const(5)
_MODE_SLEWING = const(3)
_MODE_STOPPING = const(6)
_MODE_TRACKING = const(4)
_MODE_UNCALIBRATED = const(0)
_REASON_CALIB_FAILED = const(6)
_REASON_COMM_TIMEOUT = const(8)
_REASON_DRIVE_ALARM = const(5)
_REASON_ENCODER = const(7)
_REASON_ESTOP = const(9)
_REASON_NONE = const(0)
_REASON_SOFT_MAX = const(3)
_REASON_SOFT_MIN = const(4)
_REASON_SWITCH_NEG = const(2)
_REASON_SWITCH_POS = const(1)

ENC_CHECK_TICKS = const(100)     # 1 s at 10 ms ticks
ENC_BAD_CHECKS = const(3)


class Axis:
    def __init__(self, profile, hal, name="axis"):
        self.cfg = AxisConfig(profile, name)
        self.hal = hal
        self.name = name
        self.obj = Nco()                 # object counter X_t (raw pulses + offset)
        self.mode = _MODE_UNCALIBRATED
        self.reason = _REASON_NONE
        self.inputs = 0                  # limit +, limit -, drive alarm (bits 0..2) at the last tick
        self.calibrated = False
        self.x_offset = 0                # motor coordinate M = hal.count() + x_offset
        self.x_bias = 0                  # X = M + x_bias - L - P
        self.x = 0
        self.count_prev = hal.count()
        self.pec = Pec(self.cfg.tick_ms)
        self.lash = Lash(self.cfg.tick_ms)
        self.has_index = hasattr(hal, "index")
        self.out_hz = 0                  # the rate at the Step pin: motion + PEC + take-up
        self.out_frac = 0
        self.out_den = 1
        self.xd = 0
        self.u_hz = 0                    # relative command, pulses/s
        self.v_hz = 0                    # commanded rate = v_hz + v_frac/v_den
        self.v_frac = 0
        self.v_den = 1
        self.after = _MODE_IDLE         # mode entered when the current move settles
        self.stop_goal_hz = 0
        self.settled = 0
        self.capture = True              # after a disturbance, close to X_d = 0 once before the deadband
        self.track_on = False
        self.pad_dir = 0                 # +1/-1 while the hand pad moves this axis (guide/handpad.py)
        self.pad_braking = False         # braking after the pad's key was released
        self.estop = False               # the emergency stop is latched (mount.py): no motion at all
        self.drive_on = True             # the drive's enable output (mount.py switches it)
        self.drive_was_on = False        # it has been on since power-up (a re-enable then re-syncs)
        self.track_hz = self.cfg.track_hz
        self.track_frac = 0
        self.track_den = 1
        self.calib = Calibrator(self.cfg)
        self.park_x = (self.cfg.x_min + self.cfg.x_max) // 2
        self.torque_mnm = 0
        self.calib_sigma_mas = 0
        self.enc_watch = False           # armed by a successful encoder calibration
        self.enc_ticks = 0
        self.enc_bad = 0
        # default guide rate: half the tracking rate (0.5x sidereal on the RA axis)
        th = self.cfg.track_hz
        self.guide = GuideEngine(th >> 1, th & 1, 2)
        # a second channel: on an alt-az mount RA-sky and Dec-sky pulses both move this axis and
        # may overlap in time; each runs on its own channel and their motions add
        self.guide2 = GuideEngine(th >> 1, th & 1, 2)
        self.follow = Follow(self.cfg)   # seed 002 eqs 18-20 while tracking (profile follow_k_milli)
        # the next position-and-rate segment (seed 002 P2-7 streamed with a lead time)
        self.seg_pending = False
        self.seg_t_ms = 0                # board UT1 ms of day at which it starts
        self.seg_x = 0                   # X_t at that moment, pulses
        self.seg_xf = 0                  # and its sub-pulse phase, 1/65536 pulse
        self.seg_hz = 0
        self.seg_frac = 0
        self.seg_den = 1
        self.seg_g = 0                   # guide displacement the host's position already contains
        hal.set_rate(0, 0, 1)

    # ---- commands (outside the tick; may allocate; return C.OK or C.ERR_*) ----

    def _can_move(self):
        if self.estop:
            return C.ERR_ESTOP
        if self.mode == _MODE_FAULT:
            return C.ERR_FAULT
        if not self.calibrated:
            return C.ERR_NOT_CALIBRATED
        if self.mode == _MODE_CALIBRATING:
            return C.ERR_BUSY
        if self.mode == _MODE_PARKED:
            return C.ERR_PARKED
        return C.OK

    def goto(self, x_target, hz, frac, den, after, phase16=0):
        """Slew onto a target at X = x_target + phase16/65536 now, moving at hz + frac/den."""
        err = self._can_move()
        if err:
            return err
        if not rate_valid(hz, frac, den):
            return C.ERR_RANGE
        if x_target < self.cfg.x_min or x_target > self.cfg.x_max:
            return C.ERR_LIMIT
        # after a limit switch, recovery only away from it
        toward_pos = x_target > self.x
        if (self.reason == _REASON_SWITCH_POS and toward_pos) or \
           (self.reason == _REASON_SWITCH_NEG and not toward_pos):
            return C.ERR_TOWARD_LIMIT
        base_old = self.v_hz
        self.pad_dir = 0                 # a command takes the axis from the hand pad
        self.pad_braking = False
        self.follow.reset()
        self.seg_pending = False
        self.obj.reset_phase(x_target, phase16)
        self.obj.set_rate(hz, frac, den)
        self.u_hz = base_old - hz        # keep the commanded speed continuous
        self.capture = True
        self.after = after
        self.settled = 0
        self.mode = _MODE_SLEWING
        if self.reason == _REASON_SOFT_MAX or self.reason == _REASON_SOFT_MIN \
                or self.reason == _REASON_COMM_TIMEOUT:
            self.reason = _REASON_NONE
        return C.OK

    def goto_tracking(self, x_target, phase16=0):
        self.track_on = True
        return self.goto(x_target, self.track_hz, self.track_frac, self.track_den, _MODE_TRACKING, phase16)

    def goto_fixed(self, x_target):
        return self.goto(x_target, 0, 0, 1, _MODE_IDLE)

    def _offset_tracks(self):
        return self.mode == _MODE_TRACKING or (self.mode == _MODE_SLEWING and self.after == _MODE_TRACKING)

    def offset_error(self, dx):
        """Why offset(dx) would be refused (C.ERR_*), or C.OK: checked on both axes before either moves."""
        err = self._can_move()
        if err:
            return err
        if self._offset_tracks():
            x = self.obj.count + dx
        elif self.mode == _MODE_IDLE or self.mode == _MODE_LIMIT:
            x = self.x + dx
        else:
            return C.ERR_BUSY            # a slew to a fixed place, a move at a rate, braking: not now
        if x < self.cfg.x_min or x > self.cfg.x_max:
            return C.ERR_LIMIT
        return C.OK

    def offset(self, dx):
        """Move by dx pulses with braking (seed 000 P0-5 "with tracking on, move by dX", §5.4 "move
        by the measured error").  Tracking: the target is the tracked sky's object counter + dx
        with its rate and sub-pulse phase kept, so the sky position changes by exactly dx pulses
        whatever the move takes; at rest: X + dx, fixed."""
        err = self.offset_error(dx)
        if err:
            return err
        if self._offset_tracks():
            obj = self.obj
            phase = obj.phase16()
            err = self.goto(obj.count + dx, obj.hz, obj.frac, obj.den, _MODE_TRACKING)
            if err == C.OK:
                obj.reset_phase(obj.count, phase)
            return err
        return self.goto_fixed(self.x + dx)

    def set_tracking(self, on):
        """Tracking on: lock onto the sky at the current position; off: stop (always allowed)."""
        if on:
            err = self._can_move()
            if err:
                return err
            self.track_on = True
            if self.mode in (_MODE_SLEWING, _MODE_STOPPING, _MODE_TRACKING):
                return C.OK   # a slew in progress locks on when it ends
            return self.goto(self.x, self.track_hz, self.track_frac, self.track_den, _MODE_TRACKING)
        self.track_on = False
        if self.mode == _MODE_TRACKING:
            self._stop(0, _MODE_IDLE)
        return C.OK

    def set_track_rate(self, hz, frac, den):
        if not rate_valid(hz, frac, den):
            return C.ERR_RANGE
        self.track_hz, self.track_frac, self.track_den = hz, frac, den
        if self.mode == _MODE_TRACKING and not self.pad_dir:   # the pad's move keeps its rate
            self.u_hz += self.obj.hz - hz
            self.obj.set_rate(hz, frac, den)
        return C.OK

    def move(self, hz, frac, den):
        """Lock onto the current position and move at hz + frac/den (ASCOM MoveAxis)."""
        if self.mode == _MODE_SLEWING and self.after != _MODE_TRACKING:
            return C.ERR_BUSY
        return self.goto(self.x, hz, frac, den, _MODE_TRACKING)

    def _guide_error(self):
        """Why a guide pulse would be refused now (C.ERR_*), or C.OK: it needs the position loop
        locked on the sky (tracking), no slew or hand-pad move, no fault, no E-stop."""
        if self.estop:
            return C.ERR_ESTOP
        if self.mode == _MODE_FAULT:
            return C.ERR_FAULT
        if self.mode != _MODE_TRACKING or self.pad_dir:
            return C.ERR_BUSY if self.mode in (_MODE_SLEWING, _MODE_STOPPING) or self.pad_dir \
                else C.ERR_NOT_TRACKING
        return C.OK

    def pulse_guide(self, direction, duration_ms, channel=0):
        """Seed 000 §4.4: move the target by guide rate x duration (direction +1/-1) on guide
        channel 0 or 1 (pulses on different channels run at the same time and add)."""
        err = self._guide_error()
        if err:
            return err
        g = self.guide if channel == 0 else (self.guide2 if channel == 1 else None)
        if g is None or not g.start(direction, duration_ms):
            return C.ERR_RANGE
        self.capture = True
        return C.OK

    def guide_hold(self, direction):
        """An ST-4 input asserted (guide/inputs.py): guide on channel 0 until it is released,
        refused as a Modbus pulse would be."""
        err = self._guide_error()
        if err:
            return err
        if not self.guide.hold(direction):
            return C.ERR_RANGE
        self.capture = True
        return C.OK

    def pad_hz(self, rate):
        """The hand pad's speed, pulses/s: 0 the guide rate, 1 centring (16x it: 8x sidereal at
        the default 0.5x guide rate, LX200's centring rate), 2 the slewing speed."""
        g = self.guide
        if rate == 0:
            return g.rate_hz
        if rate == 1:
            return 16 * g.rate_hz + 16 * g.rate_frac // g.rate_den
        return self.cfg.slew_hz

    def pad_move(self, direction, rate):
        """A hand-pad key pressed: move at pad_hz(rate) in direction (+1/-1), on top of the sky's
        rate when tracking, as a MoveAxis would - limits and the reference point respected by the
        position loop.  Refused while a commanded slew runs (the host's move is not taken over)."""
        err = self._can_move()
        if err:
            return err
        mode = self.mode
        if (mode == _MODE_SLEWING or mode == _MODE_STOPPING) and not self.pad_moving():
            return C.ERR_BUSY
        hz = direction * self.pad_hz(rate)
        frac, den = 0, 1
        if self.track_on:
            hz += self.track_hz
            frac, den = self.track_frac, self.track_den
        self.guide.stop()
        self.guide2.stop()
        err = self.goto(self.x, hz, frac, den, _MODE_TRACKING)
        if err == C.OK:
            self.pad_dir = direction
        return err

    def pad_release(self):
        """The key released: brake to the sky's rate (tracking on) or to rest, no return to where
        it was released (the operator steers by eye)."""
        if not self.pad_dir:
            return
        self.pad_dir = 0
        if self.mode == _MODE_SLEWING or self.mode == _MODE_TRACKING:
            self.pad_braking = True
            if self.track_on:
                self._stop(self.track_hz, _MODE_TRACKING)
            else:
                self._stop(0, _MODE_IDLE)

    def pad_moving(self):
        """The hand pad moves this axis, or it brakes after the pad's key was released."""
        return self.pad_dir != 0 or (self.pad_braking and self.mode == _MODE_STOPPING)

    def guide_channel(self, channel):
        return self.guide if channel == 0 else (self.guide2 if channel == 1 else None)

    def guide_count(self):
        """Every guide pulse's displacement of the object counter so far, both channels, pulses."""
        return self.guide.nco.count + self.guide2.nco.count

    def guiding(self):
        return self.guide.remaining_us > 0 or self.guide2.remaining_us > 0

    def set_segment(self, t_ms, x, xf, hz, frac, den, g_ref):
        """Schedule the next segment: X_t = x + xf/65536 at board time t_ms (UT1 ms of day), then the rate
        hz + frac/den; guide pulses after the host read g_ref (guide_count) are kept on top.
        Replaces a segment not yet started.  Only while tracking (or slewing onto a tracked target)."""
        if self.estop:
            return C.ERR_ESTOP
        if self.mode == _MODE_FAULT:
            return C.ERR_FAULT
        if not (self.mode == _MODE_TRACKING or
                (self.mode == _MODE_SLEWING and self.after == _MODE_TRACKING)):
            return C.ERR_NOT_TRACKING
        if self.pad_dir:
            return C.ERR_BUSY                # the hand pad steers this axis now
        if not rate_valid(hz, frac, den) or xf < 0 or xf > 65535:
            return C.ERR_RANGE
        if x < self.cfg.x_min or x > self.cfg.x_max:
            return C.ERR_LIMIT
        self.seg_t_ms, self.seg_x, self.seg_xf, self.seg_g = t_ms, x, xf, g_ref
        self.seg_hz, self.seg_frac, self.seg_den = hz, frac, den
        self.seg_pending = True
        return C.OK

    def start_segment(self, late_us):
        """The pending segment's time came late_us ago (0 <= late_us, within a tick): X_t and the
        object rate from it, as if set exactly then.  Dropped if the axis stopped tracking."""
        self.seg_pending = False
        if not (self.mode == _MODE_TRACKING or
                (self.mode == _MODE_SLEWING and self.after == _MODE_TRACKING)):
            return
        obj = self.obj
        base_old = obj.hz
        obj.reset_phase(self.seg_x + self.guide_count() - self.seg_g, self.seg_xf)
        obj.set_rate(self.seg_hz, self.seg_frac, self.seg_den)
        obj.advance(late_us)
        self.track_hz, self.track_frac, self.track_den = self.seg_hz, self.seg_frac, self.seg_den
        self.u_hz += base_old - self.seg_hz      # the commanded speed stays continuous

    def abort(self):
        """Stop any motion with normal braking; tracking off."""
        self.track_on = False
        self.pad_dir = 0
        if self.mode in (_MODE_SLEWING, _MODE_TRACKING, _MODE_STOPPING, _MODE_CALIBRATING):
            if self.mode == _MODE_CALIBRATING:
                self.calib.phase = 0
                self._stop(0, _MODE_UNCALIBRATED)
            else:
                self._stop(0, _MODE_IDLE)
        return C.OK

    def emergency_stop(self):
        """The E-stop loop opened (mount.py): a controlled stop - braked to rest at the normal
        deceleration, tracking off, a calibration abandoned - and every motion refused until the
        loop is closed and the stop cleared (IEC 60204-1 stop category 1: the drives' power goes
        only once they stand, docs/safety.md)."""
        self.estop = True
        self.track_on = False
        self.seg_pending = False
        mode = self.mode
        if mode == _MODE_FAULT:
            return                          # already stopped, its own reason kept
        if mode != _MODE_LIMIT:             # a limit keeps its switch's reason (motion away, later)
            self.reason = _REASON_ESTOP
        if mode == _MODE_CALIBRATING:
            self.calib.phase = 0
            self._stop(0, _MODE_UNCALIBRATED)
        elif mode == _MODE_SLEWING or mode == _MODE_TRACKING or mode == _MODE_STOPPING:
            self._stop(0, _MODE_IDLE if self.calibrated else _MODE_UNCALIBRATED)

    def clear_estop(self):
        self.estop = False
        if self.reason == _REASON_ESTOP:
            self.reason = _REASON_NONE

    def drives_lost(self):
        """The drive was disabled (servo off) and is on again: anyone may have turned the axis by
        hand meanwhile, so X is no longer the axis angle - the calibration is gone."""
        self.calibrated = False
        self.enc_watch = False
        if self.mode != _MODE_FAULT and self.mode != _MODE_CALIBRATING:
            self.mode = _MODE_UNCALIBRATED
        self.obj.reset(self.x)
        self.obj.set_rate(0, 0, 1)

    def stop_slew(self, reason):
        """Stop a slew but keep tracking (comm watchdog: not the hand pad's move - the operator
        at the telescope steers it, with or without a host)."""
        if self.mode == _MODE_SLEWING and not (self.pad_dir and reason == _REASON_COMM_TIMEOUT):
            self.reason = reason
            if self.track_on:
                self._stop(self.track_hz, _MODE_TRACKING)
            else:
                self._stop(0, _MODE_IDLE)
        return C.OK

    def park(self):
        err = self._can_move()
        if err:
            return err
        self.track_on = False
        return self.goto(self.park_x, 0, 0, 1, _MODE_PARKED)

    def unpark(self):
        if self.mode == _MODE_PARKED:
            self.mode = _MODE_IDLE
        return C.OK

    def clear_fault(self):
        if self.mode == _MODE_FAULT and not self.hal.drive_alarm():
            if self.reason == _REASON_ENCODER:
                self.calibrated = False          # X is not trusted: calibrate again
                self.enc_watch = False
            self.mode = _MODE_IDLE if self.calibrated else _MODE_UNCALIBRATED
            self.reason = _REASON_NONE
            return C.OK
        return C.ERR_FAULT if self.mode == _MODE_FAULT else C.OK

    def pec_term(self, slot, pn, pd, a, b, flags):
        """Load one PEC term (period pn/pd pulses of the motor coordinate, amplitudes
        a cos + b sin in 2**-shift pulses); pn = 0 empties the slot."""
        if not self.pec.set_term(slot, pn, pd, a, b, flags, self.hal.count() + self.x_offset):
            return C.ERR_RANGE
        return C.OK

    def pec_config(self, shift, play):
        """Units of the amplitudes (2**-shift pulses) and play on/off."""
        if play not in (0, 1) or not self.pec.set_shift(shift):
            return C.ERR_RANGE
        if play and not self.pec.terms():
            return C.ERR_RANGE
        self.pec.playing = play == 1
        return C.OK

    def pec_clear(self):
        """Remove every term and stop playing; a correction still in the pulse
        train stays accounted (X does not move)."""
        self.pec.clear()
        return C.OK

    def set_backlash(self, pulses, rate_hz):
        """Backlash B and its take-up rate; X does not move (nothing moves physically)."""
        d = self.lash.configure(pulses, rate_hz)
        if d is None:
            return C.ERR_RANGE
        self.x_bias += d
        return C.OK

    def set_limits(self, lo, hi):
        """Narrow the software limits at run time (a meridian limit, an obstruction) to lo..hi
        pulses, inside the profile's; the axis must stand inside the new window (no command
        makes it move by itself).  lo = hi = 0 restores the profile's limits."""
        cfg = self.cfg
        if lo == 0 and hi == 0:
            lo, hi = cfg.x_min_profile, cfg.x_max_profile
        if lo < cfg.x_min_profile or hi > cfg.x_max_profile or lo >= hi:
            return C.ERR_RANGE
        if self.calibrated and (self.x < lo or self.x > hi or
                                (self.mode in (_MODE_SLEWING, _MODE_STOPPING) and
                                 (self.obj.count < lo or self.obj.count > hi))):
            return C.ERR_LIMIT
        cfg.x_min, cfg.x_max = lo, hi
        return C.OK

    def motor_minus_x(self):
        """M - X: what the host adds to X for the motor coordinate (the PEC phase reference)."""
        return self.lash.nco.count + self.pec.nco.count - self.x_bias

    def calibrate(self):
        if self.estop:
            return C.ERR_ESTOP
        if self.mode == _MODE_FAULT:
            return C.ERR_FAULT
        if self.mode not in (_MODE_UNCALIBRATED, _MODE_IDLE, _MODE_LIMIT):
            return C.ERR_BUSY
        count = self.hal.count()
        code = self.hal.abs_code()
        self.x_offset = self.calib.estimate_offset(code, count)
        x_est = count + self.x_offset
        direction = 1
        if x_est + 2 * self.calib.travel_pulses > self.cfg.x_max or self.hal.limit_pos():
            direction = -1
        self.calib.start(count, direction)
        self.calibrated = False
        self.mode = _MODE_CALIBRATING
        return C.OK

    # ---- the control tick: no allocation, small ints only ----

    def tick(self, dt_us):
        hal = self.hal
        self.obj.advance(dt_us)
        if self.guide.remaining_us > 0:
            if self.mode == _MODE_TRACKING:
                self.obj.count += self.guide.advance(dt_us)
            else:
                self.guide.stop()
        if self.guide2.remaining_us > 0:
            if self.mode == _MODE_TRACKING:
                self.obj.count += self.guide2.advance(dt_us)
            else:
                self.guide2.stop()
        self.pec.nco.advance(dt_us)
        self.lash.nco.advance(dt_us)
        count = hal.count()
        dx = count - self.count_prev
        self.count_prev = count
        pec = self.pec
        if pec.n:
            pec.advance(dx)
        if self.has_index and hal.index():
            pec.on_index()
        x = count + self.x_offset + self.x_bias - self.lash.nco.count - pec.nco.count
        self.x = x
        self.torque_mnm = hal.torque_mnm()
        # each input read once a tick (a debounced read is the tick's dearest call on the
        # RP2040); the status reports these same levels (registers.py)
        lim_pos = hal.limit_pos()
        lim_neg = hal.limit_neg()
        alarm = hal.drive_alarm()
        self.inputs = (1 if lim_pos else 0) | (2 if lim_neg else 0) | (4 if alarm else 0)
        mode = self.mode
        if alarm and mode != _MODE_FAULT:
            self._latch_fault(_REASON_DRIVE_ALARM)
            return
        if mode == _MODE_FAULT:
            return
        reason = self.reason
        if reason == _REASON_SWITCH_POS and not lim_pos and self.v_hz <= 0:
            self.reason = _REASON_NONE      # moved off the switch: recovered
        elif reason == _REASON_SWITCH_NEG and not lim_neg and self.v_hz >= 0:
            self.reason = _REASON_NONE
        if lim_pos and self.v_hz > 0 and self.reason != _REASON_SWITCH_POS:
            self.reason = _REASON_SWITCH_POS
            self._stop(0, _MODE_LIMIT)
        elif lim_neg and self.v_hz < 0 and self.reason != _REASON_SWITCH_NEG:
            self.reason = _REASON_SWITCH_NEG
            self._stop(0, _MODE_LIMIT)
        mode = self.mode
        if self.enc_watch and (mode == _MODE_TRACKING or mode == _MODE_IDLE or mode == _MODE_PARKED):
            self.enc_ticks += 1
            if self.enc_ticks >= ENC_CHECK_TICKS:
                self.enc_ticks = 0
                if self._encoder_agrees(x):
                    self.enc_bad = 0
                else:
                    self.enc_bad += 1
                    if self.enc_bad >= ENC_BAD_CHECKS:
                        self._latch_fault(_REASON_ENCODER)
                        return
        if mode == _MODE_SLEWING or mode == _MODE_TRACKING:
            self._position(x)
        elif mode == _MODE_STOPPING:
            self._ramp(x)
        elif mode == _MODE_CALIBRATING:
            self._calibrate_tick(count)
        else:
            self._set_int(self._toward(0))
        if self.calibrated:
            self._cap_at_limits(x)
        self._output()

    def _output(self):
        """Step-pin rate = pointing motion + PEC (tracking only) + backlash take-up."""
        pec = self.pec
        nco = pec.nco
        mode = self.mode
        den = self.v_den
        if pec.n or pec.applied or nco.hz or nco.frac:     # no PEC loaded and at rest: nothing to do
            pec.update(pec.playing and mode == _MODE_TRACKING, self.v_hz * self.cfg.tick_ms // 1000, den)
        h = self.v_hz + nco.hz
        f = self.v_frac + nco.frac
        if f >= den:
            f -= den
            h += 1
        if mode == _MODE_CALIBRATING:
            self.lash.nco.set_rate(0, 0, 1)       # calibration averages both flanks itself
        else:
            h += self.lash.update(1 if h > 0 or (h == 0 and f > 0) else (-1 if h < 0 else 0))
        self.out_hz = h
        self.out_frac = f
        self.out_den = den
        self.hal.set_rate(h, f, den)

    def _encoder_agrees(self, x):
        """Is X within the span of the code the absolute encoder reads, give or take two codes
        (edge noise and the calibration's own error; a slip of more than ~3 codes is caught)?"""
        lo = self.calib.code_to_x_small(self.hal.abs_code())
        d = (x - lo) % self.cfg.x_rev
        cp = self.calib.code_pulses
        return d < 3 * cp or d > self.cfg.x_rev - 2 * cp

    def _latch_fault(self, reason):
        self.mode = _MODE_FAULT
        self.reason = reason
        self.track_on = False
        self.v_hz, self.v_frac, self.v_den = 0, 0, 1
        self.u_hz = 0
        self.pec.nco.set_rate(0, 0, 1)
        self.lash.nco.set_rate(0, 0, 1)
        self.out_hz, self.out_frac, self.out_den = 0, 0, 1
        self.hal.set_rate(0, 0, 1)

    def _toward(self, goal_hz):
        dv = self.cfg.dv_tick_hz
        v = self.v_hz
        if goal_hz > v + dv:
            return v + dv
        if goal_hz < v - dv:
            return v - dv
        return goal_hz

    def _set_int(self, v_hz):
        self.v_hz = v_hz
        self.v_frac = 0
        self.v_den = 1

    def _stop(self, goal_hz, after):
        self._set_int(self.v_hz)
        self.stop_goal_hz = goal_hz
        self.after = after
        self.mode = _MODE_STOPPING

    def _ramp(self, x):
        v = self._toward(self.stop_goal_hz)
        self._set_int(v)
        if v == self.stop_goal_hz:
            after = self.after
            if after == _MODE_TRACKING:
                self.obj.reset(x)
                self.obj.set_rate(self.track_hz, self.track_frac, self.track_den)
                self.u_hz = v - self.track_hz
                self.settled = 0
                self.mode = _MODE_TRACKING
            else:
                self.obj.reset(x)
                self.obj.set_rate(0, 0, 1)
                self.u_hz = 0
                self.mode = after

    def _position(self, x):
        cfg = self.cfg
        obj = self.obj
        # a tracked target that reaches a software limit stops there (seed 000 §4.1)
        if obj.count > cfg.x_max:
            self._target_at_limit(cfg.x_max, _REASON_SOFT_MAX)
        elif obj.count < cfg.x_min:
            self._target_at_limit(cfg.x_min, _REASON_SOFT_MIN)
        e = obj.count - x
        self.xd = e
        ae = e if e >= 0 else -e
        base = obj.hz
        fol = self.follow
        if fol.on and self.mode == _MODE_TRACKING:
            if ae > cfg.fine_pulses:
                # seed 002 P2-7 step 5: the mismatch outgrew the following phase: slew onto the object
                self.mode = _MODE_SLEWING
                self.after = _MODE_TRACKING
                self.settled = 0
                fol.reset()
            else:
                # eq (18): the guide rate is part of the object's base speed (fed forward, whole
                # pulses/s); V_mism + V_corr work off the rest
                ff = 0
                if self.guide.remaining_us > 0:
                    ff += self.guide.nco.hz
                if self.guide2.remaining_us > 0:
                    ff += self.guide2.nco.hz
                self._command(ff + fol.step(e, base + ff), base, ae)
                return
        if self.capture and ae == 0 and self.guide.remaining_us <= 0 and self.guide2.remaining_us <= 0:
            self.capture = False         # reached the target with no guide pulse still moving it
        if self.mode == _MODE_TRACKING and not self.capture and ae <= cfg.deadband_pulses:
            want = 0
        elif ae <= cfg.fine_pulses:
            want = ae * 1000 // cfg.fine_gain_den
            if want > cfg.fine_hz:
                want = cfg.fine_hz
        else:
            want = cfg.brake_speed(ae - cfg.fine_pulses)
            if want < cfg.vrel_max_hz:
                want -= cfg.dv_tick_hz      # one tick of command delay (seed 002 eq 17: tau*a)
                if want < cfg.fine_hz:
                    want = cfg.fine_hz
        self._command(want if e >= 0 else -want, base, ae)

    def _command(self, want, base, ae):
        """Relative command u -> want (signed), within the slew speed and a*T per tick; settle."""
        cfg = self.cfg
        obj = self.obj
        lo = -cfg.slew_hz - base
        hi = cfg.slew_hz - base
        if want < lo:
            want = lo
        elif want > hi:
            want = hi
        u = self.u_hz
        dv = cfg.dv_tick_hz
        if want > u + dv:
            u += dv
        elif want < u - dv:
            u -= dv
        else:
            u = want
        self.u_hz = u
        self.v_hz = base + u
        self.v_frac = obj.frac
        self.v_den = obj.den
        if self.mode == _MODE_SLEWING:
            if ae <= 1 and -dv <= u <= dv:
                self.settled += 1
                if self.settled >= cfg.settle_ticks:
                    self._settle()
            else:
                self.settled = 0

    def _settle(self):
        after = self.after
        if after == _MODE_TRACKING or after == _MODE_SLEWING:
            self.mode = _MODE_TRACKING
        elif after == _MODE_LIMIT:
            self.mode = _MODE_LIMIT
        elif after == _MODE_IDLE and self.track_on:
            base = self.obj.hz
            self.obj.set_rate(self.track_hz, self.track_frac, self.track_den)
            self.u_hz += base - self.track_hz
            self.mode = _MODE_TRACKING
        else:
            self.mode = after

    def _target_at_limit(self, x_lim, reason):
        base = self.obj.hz
        self.obj.reset(x_lim)
        self.obj.set_rate(0, 0, 1)
        self.u_hz += base
        self.reason = reason
        self.track_on = False
        self.after = _MODE_LIMIT
        self.settled = 0
        self.mode = _MODE_SLEWING

    def _cap_at_limits(self, x):
        # only the limit the axis moves toward can need braking for (stop_speed >= 0)
        v = self.v_hz
        cfg = self.cfg
        if v > 0:
            cap = cfg.stop_speed(cfg.x_max - x)
            if v >= cap:
                self._clip(cap)
        elif v < 0:
            cap = cfg.stop_speed(x - cfg.x_min)
            if v < -cap:
                self._clip(-cap)

    def _clip(self, v_hz):
        if self.mode == _MODE_SLEWING or self.mode == _MODE_TRACKING:
            self.u_hz = v_hz - self.obj.hz
        self._set_int(v_hz)

    def _calibrate_tick(self, count):
        d = self.calib.sample(count, self.hal.abs_code())
        if d == 0:
            self._set_int(self._toward(0))
            if self.v_hz == 0:
                if self.calib.solve():
                    self.x_offset = self.calib.offset_pulses
                    # the gear rests on the flank of the return pass; the calibration
                    # found the centre of the dead zone (both flanks averaged)
                    lash = self.lash
                    lash.dir = -self.calib.direction
                    lash.nco.reset(lash.pulses if lash.dir > 0 else 0)
                    self.x_bias = lash.pulses // 2
                    self.pec.nco.reset(0)     # M was measured anew: no correction in it yet
                    self.pec.reseed(count + self.x_offset)
                    self.calibrated = True
                    self.enc_watch = True
                    self.enc_ticks = 0
                    self.enc_bad = 0
                    cfg = self.cfg
                    self.calib_sigma_mas = self.calib.sigma_pulses * REV_MAS * cfg.ppr_den // cfg.ppr_num
                    x = count + self.x_offset + self.x_bias - lash.nco.count - self.pec.nco.count
                    self.x = x
                    self.obj.reset(x)
                    self.obj.set_rate(0, 0, 1)
                    self.u_hz = 0
                    self.mode = _MODE_IDLE
                else:
                    self._latch_fault(_REASON_CALIB_FAILED)
            return
        self._set_int(self._toward(d * self.cfg.calib_hz))
