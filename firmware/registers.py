"""Register bank: the Modbus face of the mount (status image, commands, configuration).

Owns the holding-register array, the status image and the mapping of both
onto the mount, as laid out in regmap.py.  Reading registers and writing
plain registers allocate nothing; a command runs the mount's command code,
which may allocate (long-int angle conversions), outside the control tick.
Command results map onto Modbus exceptions: ERR_RANGE and ERR_LIMIT -> 03
(illegal data value), every other refusal -> 04 (server device failure);
the exact code is in the last-result input register either way.

Exactly once: a command written with a host-chosen id (HR_CMD_ID, in the
same request) runs once; a repeat of the same id and the same words - the
host retrying after a lost or late reply - is answered with the kept
result and not run again (counted in IN_DUP_CMDS).  An FC23 request that
writes the command from HR_CMD_ID and reads HR_ACK gets the id, the result
and cmd_seq back in its own reply, refusals included, so a reply can never
be taken for another command's.
"""

from array import array

try:
    from micropython import const
except ImportError:  # CPython (simulator, tests)
    def const(x):
        return x

import profiles
import regmap as R
from modbus.words import put_words
from axis import codes as C
from axis.config import AxisConfig

_NFIELDS = len(profiles.FIELDS)
_HIST = 8                      # command ids whose results the bank keeps for the host's retries



# the register offsets and flag bits the status fill writes, as compile-time constants
# (regmap.py's values: a module attribute lookup each cost the RP2040 ~8 us, some 150 a fill;
# tests/firmware/test_registers_consts.py checks they are regmap's numbers)
_AXF_BACKLASH = const(256)
_AXF_CALIBRATED = const(1)
_AXF_DRIVE_ALARM = const(16)
_AXF_DRIVE_ON = const(1024)
_AXF_GUIDING = const(32)
_AXF_LIMIT_NEG = const(8)
_AXF_LIMIT_POS = const(4)
_AXF_PEC_APPLIED = const(128)
_AXF_PEC_PLAYING = const(64)
_AXF_TAKING_UP = const(512)
_AXF_TRACKING = const(2)
_AX_CALIB_SIGMA_MAS = const(20)
_AX_FLAGS = const(2)
_AX_GUIDE_DIR = const(23)
_AX_GUIDE_MS = const(22)
_AX_MODE = const(0)
_AX_M_MINUS_X = const(30)
_AX_OBJ_DEN_M1 = const(17)
_AX_OBJ_FRAC = const(16)
_AX_OBJ_HZ = const(14)
_AX_PPR_NUM = const(24)
_AX_RATE_DEN_M1 = const(13)
_AX_RATE_FRAC = const(12)
_AX_RATE_HZ = const(10)
_AX_REASON = const(1)
_AX_TORQUE_MNM = const(3)
_AX_X = const(4)
_AX_XD = const(8)
_AX_XT = const(6)
_AX_ZERO_MAS = const(18)
_FLAG_COMM_TIMEOUT = const(16)
_FLAG_ESTOP = const(32)
_FLAG_ESTOP_OPEN = const(64)
_FLAG_CONFIG_DEFAULTS = const(8)
_FLAG_CONFIG_PENDING = const(2)
_FLAG_CONFIG_UNLOCKED = const(4)
_FLAG_TIME_SET = const(1)
_IN_AXIS_DEC = const(48)
_IN_AXIS_RA = const(16)
_IN_BOOT_ID = const(88)
_IN_CMD_SEQ = const(15)
_IN_DUP_CMDS = const(91)
_IN_FIRMWARE = const(1)
_IN_FLAGS = const(3)
_IN_FRAMES_OK = const(79)
_IN_GUIDE_DEC = const(82)
_IN_GUIDE_RA = const(80)
_IN_GUIDING = const(94)
_IN_LAST_CMD = const(4)
_IN_LAST_CMD_ID = const(87)
_IN_LAST_RESULT = const(5)
_IN_LST_MS = const(11)
_IN_PROTOCOL = const(0)
_IN_RT_MS = const(13)
_IN_TICK_AGE_US = const(86)
_IN_TICK_LATE_MAX_US = const(93)
_IN_TICK_OVERRUNS = const(92)
_IN_TICK_SEQ = const(2)
_IN_UPTIME_TICKS = const(95)
_IN_UT1_DAY = const(6)
_IN_UT1_MS = const(8)
_IN_UT1_US = const(10)
_IN_WATCHDOG_TRIPS = const(90)
_IN_XT_FRAC_DEC = const(85)
_IN_XT_FRAC_RA = const(84)
_IN_INPUTS = const(97)
_IN_INPUT_STATE = const(98)
_IN_INPUT_REFUSED = const(99)
_IN_INPUT_LAST = const(100)
_INS_ST4_ON = const(4)
_INS_PAD_ON = const(8)
_INS_PAD_RA = const(16)
_INS_PAD_DEC = const(32)
_INS_ST4_RA = const(64)
_INS_ST4_DEC = const(128)
_INS_FITTED = const(256)
_PROTOCOL_VERSION = const(1)

def _s16(v):
    return v - 0x10000 if v & 0x8000 else v


class RegisterBank:
    def __init__(self, mount, store, ra_profile, dec_profile, unit_id, ticks_us, ticks_diff, boot_id=0):
        self.m = mount
        self.store = store
        self.ticks_us = ticks_us
        self.ticks_diff = ticks_diff
        self.hold = array("H", [0] * R.HOLDING_END)
        self.status = array("H", [0] * R.STATUS_COUNT)
        self.hold[R.HR_WATCHDOG_MS] = 5000
        self.hold[R.HR_UNIT_ID] = unit_id
        self.last_cmd = 0
        self.last_result = 0
        self.last_cmd_id = 0
        self.hist_id = array("H", [0] * _HIST)     # the last commands run with an id ...
        self.hist_sig = array("H", [0] * _HIST)    # ... their words, folded: a repeat must match
        self.hist_err = array("H", [0] * _HIST)    # ... and their results
        self.hist_used = bytearray(_HIST)
        self.hist_next = 0
        self.dup_cmds = 0
        self.stale_cmds = 0
        self.watchdog_trips = 0
        self.boot_id = boot_id & 0x3FFFFFFF
        self.runloop = None            # main.py hands the run loop in: its overrun counts are reported
        self.cmd_seq = 0
        self.frames_ok = 0
        self.config_pending = False
        self.comm_timeout = False
        self.internal_errors = 0
        self.unlock_state = 0          # 0 locked, 1 first key seen, 2 unlocked
        self.unlock_us = 0
        self.active = (ra_profile, dec_profile)
        self._stage(ra_profile, dec_profile)
        self._stage(ra_profile, dec_profile, R.HR_ACTIVE_RA, R.HR_ACTIVE_DEC)
        self._cache_ppr()

    # ---- helpers ----

    def _stage(self, ra, dec, base_ra=R.HR_CONFIG_RA, base_dec=R.HR_CONFIG_DEC):
        h = self.hold
        for base, p in ((base_ra, ra), (base_dec, dec)):
            for i in range(_NFIELDS):
                v = p[profiles.FIELDS[i][0]] & 0xFFFFFFFF
                h[base + 2 * i] = v >> 16
                h[base + 2 * i + 1] = v & 0xFFFF

    def _staged(self, base):
        h = self.hold
        p = {}
        for i in range(_NFIELDS):
            v = (h[base + 2 * i] << 16) | h[base + 2 * i + 1]
            if v & 0x80000000:
                v -= 0x100000000
            p[profiles.FIELDS[i][0]] = v
        return p

    def _cache_ppr(self):
        """K_x of both axes, written into the status image when the configuration changes (the
        fill then skips these twelve registers: they change only here)."""
        s = self.status
        for ax, base in ((self.m.ra, _IN_AXIS_RA), (self.m.dec, _IN_AXIS_DEC)):
            num = ax.cfg.ppr_num
            den = ax.cfg.ppr_den
            b = base + _AX_PPR_NUM
            for j in range(4):
                s[b + j] = (num >> (16 * (3 - j))) & 0xFFFF
            s[b + 4] = (den >> 16) & 0xFFFF
            s[b + 5] = den & 0xFFFF

    def _u32(self, reg):
        h = self.hold
        return (h[reg] << 16) | h[reg + 1]

    def _s32(self, reg):
        v = self._u32(reg)
        return v - 0x100000000 if v & 0x80000000 else v

    # ---- status image (no allocation) ----

    def _fill_axis(self, base, ax, zero_mas):
        s = self.status
        s[base + _AX_MODE] = ax.mode
        s[base + _AX_REASON] = ax.reason
        f = 0
        if ax.calibrated:
            f |= _AXF_CALIBRATED
        if ax.track_on:
            f |= _AXF_TRACKING
        inputs = ax.inputs                   # the levels the last tick acted on
        if inputs & 1:
            f |= _AXF_LIMIT_POS
        if inputs & 2:
            f |= _AXF_LIMIT_NEG
        if inputs & 4:
            f |= _AXF_DRIVE_ALARM
        g = ax.guide
        g2 = ax.guide2
        r1 = g.remaining_us
        r2 = g2.remaining_us
        if r1 > 0 or r2 > 0:                 # Axis.guiding()
            f |= _AXF_GUIDING
        pec = ax.pec
        if pec.playing:
            f |= _AXF_PEC_PLAYING
        if pec.applied:
            f |= _AXF_PEC_APPLIED
        lash = ax.lash
        if lash.pulses:
            f |= _AXF_BACKLASH
        if lash.taking_up:
            f |= _AXF_TAKING_UP
        if ax.drive_on:
            f |= _AXF_DRIVE_ON
        s[base + _AX_FLAGS] = f
        s[base + _AX_TORQUE_MNM] = ax.torque_mnm & 0xFFFF
        x = ax.x
        obj = ax.obj
        xt = obj.count
        s[base + _AX_X] = (x >> 16) & 0xFFFF
        s[base + _AX_X + 1] = x & 0xFFFF
        s[base + _AX_XT] = (xt >> 16) & 0xFFFF
        s[base + _AX_XT + 1] = xt & 0xFFFF
        v = xt - x
        s[base + _AX_XD] = (v >> 16) & 0xFFFF
        s[base + _AX_XD + 1] = v & 0xFFFF
        v = ax.out_hz
        s[base + _AX_RATE_HZ] = (v >> 16) & 0xFFFF
        s[base + _AX_RATE_HZ + 1] = v & 0xFFFF
        s[base + _AX_RATE_FRAC] = ax.out_frac
        s[base + _AX_RATE_DEN_M1] = ax.out_den - 1
        v = obj.hz
        s[base + _AX_OBJ_HZ] = (v >> 16) & 0xFFFF
        s[base + _AX_OBJ_HZ + 1] = v & 0xFFFF
        s[base + _AX_OBJ_FRAC] = obj.frac
        s[base + _AX_OBJ_DEN_M1] = obj.den - 1
        v = zero_mas
        s[base + _AX_ZERO_MAS] = (v >> 16) & 0xFFFF
        s[base + _AX_ZERO_MAS + 1] = v & 0xFFFF
        v = ax.calib_sigma_mas
        s[base + _AX_CALIB_SIGMA_MAS] = (v >> 16) & 0xFFFF
        s[base + _AX_CALIB_SIGMA_MAS + 1] = v & 0xFFFF
        r = r1 if r1 > r2 else r2
        s[base + _AX_GUIDE_MS] = (r + 999) // 1000 if r > 0 else 0
        d = g.direction
        s[base + _AX_GUIDE_DIR] = (d if d else g2.direction) & 0xFFFF
        p = lash.nco.count + pec.nco.count - ax.x_bias      # Axis.motor_minus_x()
        if p > 32767:
            p = 32767
        elif p < -32768:
            p = -32768
        s[base + _AX_M_MINUS_X] = p & 0xFFFF

    def _fill_status(self):
        # the 32-bit registers are stored high word, low word, written out here and in _fill_axis
        # rather than through a helper: a method call costs the board more than the two stores
        # (bench/rp2_tick.py on the XIP cache model: the fill 2.4 -> 1.5 ms)
        s = self.status
        m = self.m
        clock = m.clock
        s[_IN_PROTOCOL] = _PROTOCOL_VERSION
        s[_IN_FIRMWARE] = self.firmware_code
        s[_IN_TICK_SEQ] = m.ticks & 0xFFFF
        f = 0
        if clock.time_set:
            f |= _FLAG_TIME_SET
        if self.config_pending:
            f |= _FLAG_CONFIG_PENDING
        if self.unlock_state == 2:
            f |= _FLAG_CONFIG_UNLOCKED
        if self.store is not None and self.store.defaults:
            f |= _FLAG_CONFIG_DEFAULTS
        if self.comm_timeout:
            f |= _FLAG_COMM_TIMEOUT
        if m.estop:
            f |= _FLAG_ESTOP
        if m.estop_open:
            f |= _FLAG_ESTOP_OPEN

        s[_IN_FLAGS] = f
        s[_IN_LAST_CMD] = self.last_cmd
        s[_IN_LAST_RESULT] = self.last_result
        # board time at this read, not at the last tick: the clock's ms count plus
        # its sub-ms carry plus the time since the tick, to the microsecond
        ms = clock.ms
        day = clock.day
        us = clock._us
        age = 0
        if m.last_us is not None:
            age = self.ticks_diff(self.ticks_us(), m.last_us)
            us += age
        s[_IN_TICK_AGE_US] = age if 0 <= age <= 65535 else 65535
        ms += us // 1000
        us = us % 1000
        if ms >= 86400000:
            ms -= 86400000
            day += 1
        elif ms < 0:
            ms += 86400000
            day -= 1
        v = day
        s[_IN_UT1_DAY] = (v >> 16) & 0xFFFF
        s[_IN_UT1_DAY + 1] = v & 0xFFFF
        v = ms
        s[_IN_UT1_MS] = (v >> 16) & 0xFFFF
        s[_IN_UT1_MS + 1] = v & 0xFFFF
        s[_IN_UT1_US] = us
        v = clock.lst_ms
        s[_IN_LST_MS] = (v >> 16) & 0xFFFF
        s[_IN_LST_MS + 1] = v & 0xFFFF
        v = clock.rt_ms
        s[_IN_RT_MS] = (v >> 16) & 0xFFFF
        s[_IN_RT_MS + 1] = v & 0xFFFF
        s[_IN_CMD_SEQ] = self.cmd_seq
        s[_IN_FRAMES_OK] = self.frames_ok & 0xFFFF
        s[_IN_LAST_CMD_ID] = self.last_cmd_id
        v = self.boot_id
        s[_IN_BOOT_ID] = (v >> 16) & 0xFFFF
        s[_IN_BOOT_ID + 1] = v & 0xFFFF
        v = m.ticks
        s[_IN_UPTIME_TICKS] = (v >> 16) & 0xFFFF
        s[_IN_UPTIME_TICKS + 1] = v & 0xFFFF
        s[_IN_WATCHDOG_TRIPS] = self.watchdog_trips & 0xFFFF
        s[_IN_DUP_CMDS] = self.dup_cmds & 0xFFFF
        loop = self.runloop
        if loop is not None:
            s[_IN_TICK_OVERRUNS] = loop.overruns & 0xFFFF
            late = loop.max_late_us
            s[_IN_TICK_LATE_MAX_US] = late if late < 65535 else 65535
        self._fill_axis(_IN_AXIS_RA, m.ra, m.ha_zero_mas)
        self._fill_axis(_IN_AXIS_DEC, m.dec, m.dec_zero_mas)
        v = m.ra.guide_count()
        s[_IN_GUIDE_RA] = (v >> 16) & 0xFFFF
        s[_IN_GUIDE_RA + 1] = v & 0xFFFF
        v = m.dec.guide_count()
        s[_IN_GUIDE_DEC] = (v >> 16) & 0xFFFF
        s[_IN_GUIDE_DEC + 1] = v & 0xFFFF
        s[_IN_GUIDING] = (1 if s[_IN_AXIS_RA + _AX_FLAGS] & _AXF_GUIDING else 0) | \
            (2 if s[_IN_AXIS_DEC + _AX_FLAGS] & _AXF_GUIDING else 0)
        s[_IN_XT_FRAC_RA] = m.ra.obj.phase16()
        op = m.operator
        s[_IN_INPUTS] = op.levels
        st = op.pad_rate
        if op.st4_on:
            st |= _INS_ST4_ON
        if op.pad_on:
            st |= _INS_PAD_ON
        if m.ra.pad_moving():
            st |= _INS_PAD_RA
        if m.dec.pad_moving():
            st |= _INS_PAD_DEC
        if m.ra.guide.held:
            st |= _INS_ST4_RA
        if m.dec.guide.held:
            st |= _INS_ST4_DEC
        if m.inputs is not None:
            st |= _INS_FITTED
        s[_IN_INPUT_STATE] = st
        s[_IN_INPUT_REFUSED] = op.refused
        s[_IN_INPUT_LAST] = op.last_refusal
        s[_IN_XT_FRAC_DEC] = m.dec.obj.phase16()

    firmware_code = 0

    # ---- the Modbus interface (modbus/rtu.py) ----

    def read_regs(self, is_input, addr, qty, tx, off):
        end = addr + qty
        if is_input:
            if end > R.STATUS_COUNT:
                return 2
            self._fill_status()
            src = self.status
        else:
            if not self._mapped(addr, end):
                return 2
            src = self.hold
        put_words(src, addr, qty, tx, off)
        if is_input and addr <= R.IN_FLAGS < end:
            self.comm_timeout = False      # reported once: the host has seen it
        return 0

    @staticmethod
    def _mapped(addr, end):
        """The holding registers a read may cover (writes: _writable)."""
        if addr >= R.HR_CMD_ID and end <= R.HR_ACK + R.ACK_COUNT:
            return True
        if addr >= R.HR_WATCHDOG_MS and end <= R.HR_UNIT_ID + 1:
            return True
        if addr >= R.HR_UNLOCK and end <= R.HR_CONFIG_CMD + 1:
            return True
        return addr >= R.HR_CONFIG_RA and end <= R.HOLDING_END

    @staticmethod
    def _writable(addr, end):
        if addr >= R.HR_CMD_ID and end <= R.HR_ARG0 + R.HR_ARGS:
            return True
        if addr >= R.HR_WATCHDOG_MS and end <= R.HR_UNIT_ID:
            return True
        if addr >= R.HR_UNLOCK and end <= R.HR_CONFIG_CMD + 1:
            return True
        return addr >= R.HR_CONFIG_RA and end <= R.HR_ACTIVE_RA

    def write_regs(self, addr, qty, buf, off, report=False):
        """Store the registers and run what they trigger; the Modbus exception code, 0 if none.
        report: the request reads the result back (FC23), so a command that ran - refused or
        not - is answered normally and its result travels in HR_ACK."""
        end = addr + qty
        if not self._writable(addr, end):
            return 2
        if addr < R.HOLDING_END and end > R.HR_CONFIG_RA:
            if not self._unlocked():
                self.last_result = C.ERR_LOCKED
                return 4
            self.unlock_us = self.ticks_us()     # each config write extends the window
        h = self.hold
        sig = 0
        for i in range(qty):
            v = (buf[off] << 8) | buf[off + 1]
            off += 2
            reg = addr + i
            if reg == R.HR_UNLOCK:
                self._unlock_key(v)
            h[reg] = v
            if reg >= R.HR_CMD:
                sig = ((sig << 3) ^ (sig >> 13) ^ v) & 0xFFFF
        if addr <= R.HR_CONFIG_CMD < end:
            code = h[R.HR_CONFIG_CMD]
            h[R.HR_CONFIG_CMD] = 0
            return self._exc(self._guarded(self._config_cmd, code))
        if addr <= R.HR_CMD < end:
            cid = h[R.HR_CMD_ID] if addr <= R.HR_CMD_ID else 0
            sig = ((sig << 3) ^ (sig >> 13) ^ qty) & 0xFFFF
            err = self._once(cid, sig)
            h[R.HR_ACK] = cid               # this request's own id and result, kept or fresh
            h[R.HR_ACK + 1] = err
            h[R.HR_ACK + 2] = self.cmd_seq
            return 0 if report else self._exc(err)
        return 0

    def _once(self, cid, sig):
        """Run the command just written unless its id says it already ran (or is a late copy).

        Ids come from the host in increasing order (mod 2**16).  An id ahead of the last one
        runs; a kept one (the last _HIST ids, same words) gets its kept result; any other id
        at or behind the last is a delayed copy of a request the host has given up on or
        retried since, and is refused without running (ERR_STALE_ID).  Id 0: no id, runs."""
        h = self.hold
        if cid:
            hi = self.hist_id
            for k in range(_HIST):
                if hi[k] == cid and self.hist_sig[k] == sig and self.hist_used[k]:
                    self.dup_cmds += 1
                    h[R.HR_CMD] = 0
                    return self.hist_err[k]
            if self.last_cmd_id and ((cid - self.last_cmd_id) & 0xFFFF) >= 0x8000 \
                    or cid == self.last_cmd_id:
                self.stale_cmds += 1
                h[R.HR_CMD] = 0
                return C.ERR_STALE_ID
        err = self._guarded(self.execute, h[R.HR_CMD])
        self.last_cmd_id = cid
        if cid:
            k = self.hist_next
            self.hist_id[k] = cid
            self.hist_sig[k] = sig
            self.hist_err[k] = err
            self.hist_used[k] = 1
            self.hist_next = (k + 1) % _HIST
        return err

    def _guarded(self, fn, code):
        """A command that raises must not take the link (and the tick) down with it:
        the error is counted and reported as ERR_INTERNAL, never swallowed silently."""
        try:
            return fn(code)
        except Exception:
            self.internal_errors += 1
            self.last_cmd = code
            self.last_result = C.ERR_INTERNAL
            self.hold[R.HR_CMD] = 0
            return C.ERR_INTERNAL

    @staticmethod
    def _exc(err):
        if err == C.OK:
            return 0
        if err == C.ERR_RANGE or err == C.ERR_LIMIT or err == C.ERR_UNKNOWN_CMD:
            return 3
        return 4

    # ---- configuration: unlock, commit ----

    def _unlocked(self):
        if self.unlock_state != 2:
            return False
        if self.ticks_diff(self.ticks_us(), self.unlock_us) > 30000000:
            self.unlock_state = 0
            return False
        return True

    def _unlock_key(self, v):
        now = self.ticks_us()
        if v == R.UNLOCK_1:
            if not self._unlocked():     # a repeated first key (a host's retry) keeps an open lock
                self.unlock_state = 1
                self.unlock_us = now
        elif v == R.UNLOCK_2 and (self._unlocked() or (
                self.unlock_state == 1 and self.ticks_diff(now, self.unlock_us) <= 2000000)):
            self.unlock_state = 2
            self.unlock_us = now
        else:
            self.unlock_state = 0

    def _config_cmd(self, code):
        self.last_cmd = 0x8000 | code
        if code == R.CFG_REVERT:
            self._stage(*self.active)
            self.last_result = C.OK
            return C.OK
        if code != R.CFG_COMMIT:
            self.last_result = C.ERR_RANGE
            return C.ERR_RANGE
        if not self._unlocked():
            self.last_result = C.ERR_LOCKED
            return C.ERR_LOCKED
        ra = self._staged(R.HR_CONFIG_RA)
        dec = self._staged(R.HR_CONFIG_DEC)
        try:
            for p, name in ((ra, "ra"), (dec, "dec")):
                profiles.validate(p, name)
                AxisConfig(p, name)
        except ValueError as e:
            self._config_error(str(e))
            self.last_result = C.ERR_RANGE
            return C.ERR_RANGE
        self._config_error("")
        self.store.save(ra, dec)
        self.config_pending = True
        self.unlock_state = 0
        self.last_result = C.OK
        return C.OK

    def _config_error(self, text):
        """The refusal's words (field, value, allowed range) where the host can read them."""
        h = self.hold
        n = len(text)
        for i in range(R.CFG_ERROR_REGS):
            hi = ord(text[2 * i]) & 0x7F if 2 * i < n else 0
            lo = ord(text[2 * i + 1]) & 0x7F if 2 * i + 1 < n else 0
            h[R.HR_CFG_ERROR + i] = (hi << 8) | lo

    # ---- commands ----

    def execute(self, cmd):
        m = self.m
        a = R.HR_ARG0
        h = self.hold
        if cmd == R.CMD_GOTO_RADEC:
            err = m.goto_ra_dec(self._u32(a), self._s32(a + 2))
        elif cmd == R.CMD_GOTO_HADEC:
            err = m.goto_ha_dec(self._s32(a), self._s32(a + 2), h[a + 4] != 0)
        elif cmd == R.CMD_SYNC_RA:
            err = m.sync_ra(self._u32(a))
        elif cmd == R.CMD_SYNC_HA:
            err = m.sync_ha(self._s32(a)) if m.ra.calibrated else C.ERR_NOT_CALIBRATED
        elif cmd == R.CMD_ABORT:
            err = m.abort()
        elif cmd == R.CMD_TRACKING:
            err = m.set_tracking(h[a] != 0)
        elif cmd == R.CMD_TRACK_RATE:
            ax = self._axis(h[a])
            err = C.ERR_RANGE if ax is None else ax.set_track_rate(self._s32(a + 1), h[a + 3], h[a + 4] + 1)
        elif cmd == R.CMD_PULSE_GUIDE:
            err = m.pulse_guide(h[a], h[a + 1])
        elif cmd == R.CMD_PARK:
            err = m.park()
        elif cmd == R.CMD_UNPARK:
            err = m.unpark()
        elif cmd == R.CMD_CALIBRATE:
            err = m.calibrate()
        elif cmd == R.CMD_SET_UTC:
            err = m.set_utc(self._s32(a), self._u32(a + 2), _s16(h[a + 4]), self._s32(a + 5))
        elif cmd == R.CMD_CLEAR_FAULT:
            err = m.clear_fault()           # the E-stop (once its loop is closed) and the faults
        elif cmd == R.CMD_SET_KX:
            num = (self._u32(a) << 32) | self._u32(a + 2)
            err = m.set_kx(num, self._u32(a + 4))
            self._cache_ppr()
        elif cmd == R.CMD_STOP_SLEW:
            m.ra.stop_slew(C.REASON_NONE)
            m.dec.stop_slew(C.REASON_NONE)
            err = C.OK
        elif cmd == R.CMD_GUIDE_RATE:
            ax = self._axis(h[a])
            g = None if ax is None else ax.guide_channel(h[a + 4])
            ok = g is not None and g.set_rate(h[a + 1], h[a + 2], h[a + 3] + 1)
            err = C.OK if ok else C.ERR_RANGE
        elif cmd == R.CMD_GOTO_AXES:
            err = m.goto_axes(self._s32(a), self._s32(a + 2), h[a + 4] != 0)
        elif cmd == R.CMD_SYNC_DEC:
            err = m.sync_dec(self._s32(a)) if m.dec.calibrated else C.ERR_NOT_CALIBRATED
        elif cmd == R.CMD_SET_PARK:
            err = m.set_park(self._s32(a), self._s32(a + 2))
        elif cmd == R.CMD_MOVE_AXIS:
            ax = self._axis(h[a])
            err = C.ERR_RANGE if ax is None else ax.move(self._s32(a + 1), h[a + 3], h[a + 4] + 1)
        elif cmd == R.CMD_PEC_TERM:
            ax = self._axis(h[a])
            err = C.ERR_RANGE if ax is None else ax.pec_term(h[a + 1], self._u32(a + 2), h[a + 4],
                                                              _s16(h[a + 5]), _s16(h[a + 6]), h[a + 7])
        elif cmd == R.CMD_PEC_CONFIG:
            ax = self._axis(h[a])
            err = C.ERR_RANGE if ax is None else ax.pec_config(h[a + 1], h[a + 2])
        elif cmd == R.CMD_PEC_CLEAR:
            ax = self._axis(h[a])
            err = C.ERR_RANGE if ax is None else ax.pec_clear()
        elif cmd == R.CMD_BACKLASH:
            ax = self._axis(h[a])
            err = C.ERR_RANGE if ax is None else ax.set_backlash(h[a + 1], h[a + 2])
        elif cmd == R.CMD_AXIS_LIMITS:
            ax = self._axis(h[a])
            err = C.ERR_RANGE if ax is None else ax.set_limits(self._s32(a + 1), self._s32(a + 3))
        elif cmd == R.CMD_PULSE_AXIS:
            err = m.pulse_axis(h[a], h[a + 1], _s16(h[a + 2]), h[a + 3])
        elif cmd == R.CMD_SEGMENT:
            err = m.segment(h[a], self._u32(a + 1), self._s32(a + 3), h[a + 5], self._s32(a + 6), h[a + 8],
                            h[a + 9] + 1, self._s32(a + 10))
        elif cmd == R.CMD_OFFSET_AXES:
            err = m.offset_axes(self._s32(a), self._s32(a + 2))
        elif cmd == R.CMD_SHIFT_ZERO:
            err = m.shift_zero(self._s32(a), self._s32(a + 2))
        elif cmd == R.CMD_SHIFT_CLOCK:
            err = m.shift_clock(self._s32(a))
        elif cmd == R.CMD_SET_INPUTS:
            err = m.set_inputs(h[a] != 0, h[a + 1] != 0, h[a + 2])
        elif cmd == R.CMD_NONE:
            err = C.OK
        else:
            err = C.ERR_UNKNOWN_CMD
        self.last_cmd = cmd
        self.last_result = err
        self.cmd_seq = (self.cmd_seq + 1) & 0xFFFF
        h[R.HR_CMD] = 0
        return err

    def _axis(self, i):
        if i == 0:
            return self.m.ra
        if i == 1:
            return self.m.dec
        return None
