"""Modbus register map: the single source of truth for the board and the host.

Imported by the firmware (registers.py) and by the host link (host/link);
docs/registers.md is generated from ``INPUTS``, ``HOLDINGS`` and ``COMMANDS``
(`python -m host.tools.docgen`), and a test fails when the document is stale.

Conventions (documented in docs/registers.md):
  - addresses are PDU addresses (0-based), as pymodbus takes them;
  - 32-bit values occupy two registers, high word first ("big-endian word order"),
    s32/s16 are two's complement;
  - rates are exact fractions: hz (s32) + frac (u16) / (den_m1 + 1) pulses/s;
  - angles are milliarcseconds (mas) of arc: 24 h of HA or RA = 1 296 000 000 mas.
"""

try:
    from micropython import const
except ImportError:
    def const(x):
        return x

PROTOCOL_VERSION = const(1)

# the board's units, for the host as for the firmware
REV_MAS = 1296000000               # one turn of an axis (24 h of hour angle), mas
SHIFT_CLOCK_MAX_US = const(10000000)   # CMD_SHIFT_CLOCK's range, |d|: a larger error is set anew (set_utc)

# ---- input registers (FC 04): the status block, readable in one request ----
IN_PROTOCOL = const(0)        # u16
IN_FIRMWARE = const(1)        # u16 major*10000+minor*100+patch
IN_TICK_SEQ = const(2)        # u16 control ticks, wraps
IN_FLAGS = const(3)           # u16 board flags (FLAG_*)
IN_LAST_CMD = const(4)        # u16 last command code
IN_LAST_RESULT = const(5)     # u16 its result (codes.ERR_*)
IN_UT1_DAY = const(6)         # s32 days since 2000-01-01 (UT1)
IN_UT1_MS = const(8)          # u32 ms of day
IN_UT1_US = const(10)         # u16 microseconds within IN_UT1_MS (0..999), at the moment of the read
IN_LST_MS = const(11)         # u32 local sidereal time, ms
IN_RT_MS = const(13)          # u32 R_t: ms since the time was set (seed 000 eq 10)
IN_CMD_SEQ = const(15)        # u16 commands executed, wraps
IN_FRAMES_OK = const(79)      # u16 valid frames addressed to this unit, wraps
IN_GUIDE_RA = const(80)       # s32 guide displacement of the RA/azimuth object counter, all pulses so far
IN_GUIDE_DEC = const(82)      # s32 the same for the Dec/altitude axis
IN_XT_FRAC_RA = const(84)     # u16 sub-pulse phase of the RA object counter X_t, 1/65536 pulse
IN_XT_FRAC_DEC = const(85)    # u16 the same for Dec
IN_TICK_AGE_US = const(86)    # u16 time from the last control tick (when X, X_t were taken) to this read, us
IN_LAST_CMD_ID = const(87)    # u16 host-chosen id of the last command executed (0: sent without one)
IN_BOOT_ID = const(88)        # u32 drawn at power-up: a change means the board restarted
IN_WATCHDOG_TRIPS = const(90) # u16 slews the comms watchdog stopped since power-up, wraps
IN_DUP_CMDS = const(91)       # u16 repeated commands answered without running them again, wraps
IN_TICK_OVERRUNS = const(92)  # u16 control ticks that started a whole period late, wraps
IN_TICK_LATE_MAX_US = const(93)  # u16 the latest a control tick has started, us (65535: or later)
IN_GUIDING = const(94)        # u16 bit 0: the RA guide engine runs a pulse, bit 1: Dec (a 1-register read)
IN_UPTIME_TICKS = const(95)   # u32 control ticks since power-up, wraps at 2**30 (124 days at 100 Hz)
IN_INPUTS = const(97)         # u16 the operator inputs now (INP_*): ST-4 and hand pad, 1 = pressed
IN_INPUT_STATE = const(98)    # u16 bits 0-1 hand-pad rate (PAD_RATE_*), INS_* flags
IN_INPUT_REFUSED = const(99)  # u16 presses refused since power-up (slewing, parked, fault, off...), wraps
IN_INPUT_LAST = const(100)    # u16 the last refusal: input bit number << 8 | codes.ERR_*
IN_AXIS_RA = const(16)        # first register of the RA axis block
IN_AXIS_DEC = const(48)       # first register of the Dec axis block
AXIS_BLOCK = const(32)
STATUS_COUNT = const(101)     # registers 0..100: the whole status in one read

# offsets inside an axis block
AX_MODE = const(0)            # u16 codes.MODE_*
AX_REASON = const(1)          # u16 codes.REASON_*
AX_FLAGS = const(2)           # u16 AXF_*
AX_TORQUE_MNM = const(3)      # s16 motor torque, mN*m
AX_X = const(4)               # s32 machine coordinate X, pulses
AX_XT = const(6)              # s32 object counter X_t, pulses
AX_XD = const(8)              # s32 X_d = X_t - X, pulses
AX_RATE_HZ = const(10)        # s32 commanded rate, whole pulses/s
AX_RATE_FRAC = const(12)      # u16 ... + frac/(den_m1+1)
AX_RATE_DEN_M1 = const(13)    # u16
AX_OBJ_HZ = const(14)         # s32 object rate, whole pulses/s
AX_OBJ_FRAC = const(16)       # u16
AX_OBJ_DEN_M1 = const(17)     # u16
AX_ZERO_MAS = const(18)       # s32 axis angle of X = 0 (RA: hour angle, set by Sync), mas
AX_CALIB_SIGMA_MAS = const(20)  # u32 calibration uncertainty, mas
AX_GUIDE_MS = const(22)       # u16 guide pulse time remaining, ms
AX_GUIDE_DIR = const(23)      # s16 +1/-1 while a guide pulse runs
AX_PPR_NUM = const(24)        # u64 pulses per axis revolution (K_x) = ppr_num / ppr_den
AX_PPR_DEN = const(28)        # u32
AX_M_MINUS_X = const(30)      # s16 motor coordinate M minus X: backlash take-up + PEC correction - bias, pulses

FLAG_TIME_SET = const(1)
FLAG_CONFIG_PENDING = const(2)    # a new configuration is stored, active after restart
FLAG_CONFIG_UNLOCKED = const(4)
FLAG_CONFIG_DEFAULTS = const(8)   # no valid stored configuration: defaults in use
FLAG_COMM_TIMEOUT = const(16)     # the watchdog stopped a slew since the last status read
FLAG_ESTOP = const(32)            # the emergency stop is latched (until its loop is closed and cleared)
FLAG_ESTOP_OPEN = const(64)       # the emergency-stop loop is open now

# IN_INPUTS bits (docs/wiring.md: the I/O expander's pins)
INP_ST4_RA_POS = const(1)         # ST-4 RA+ (west: +RA axis)
INP_ST4_RA_NEG = const(2)         # ST-4 RA- (east)
INP_ST4_DEC_POS = const(4)        # ST-4 Dec+ (+Dec axis)
INP_ST4_DEC_NEG = const(8)        # ST-4 Dec-
INP_PAD_RA_POS = const(16)        # hand pad W (+RA axis)
INP_PAD_RA_NEG = const(32)        # hand pad E
INP_PAD_DEC_POS = const(64)       # hand pad N (+Dec axis)
INP_PAD_DEC_NEG = const(128)      # hand pad S
INP_PAD_RATE = const(256)         # hand pad rate key
INP_UNREACHABLE = const(0x8000)   # the I/O expander does not answer: all inputs read released

PAD_RATE_GUIDE = const(0)
PAD_RATE_CENTRE = const(1)
PAD_RATE_SLEW = const(2)
PAD_RATE_NAMES = ("guide", "centre", "slew")
# IN_INPUT_STATE bits above the rate
INS_ST4_ON = const(4)             # the ST-4 port is switched on
INS_PAD_ON = const(8)             # the hand pad is switched on
INS_PAD_RA = const(16)            # the hand pad moves the RA axis (or brakes after the release)
INS_PAD_DEC = const(32)
INS_ST4_RA = const(64)            # an ST-4 press guides the RA axis now
INS_ST4_DEC = const(128)
INS_FITTED = const(256)           # the board has the operator inputs (an expander was configured)
INPUT_BIT_NAMES = ("ST-4 RA+", "ST-4 RA-", "ST-4 Dec+", "ST-4 Dec-", "hand pad W", "hand pad E",
                   "hand pad N", "hand pad S", "hand pad rate key")

AXF_CALIBRATED = const(1)
AXF_TRACKING = const(2)
AXF_LIMIT_POS = const(4)
AXF_LIMIT_NEG = const(8)
AXF_DRIVE_ALARM = const(16)
AXF_GUIDING = const(32)
AXF_PEC_PLAYING = const(64)       # PEC play on (applied while tracking)
AXF_PEC_APPLIED = const(128)      # PEC modulating the rate now
AXF_BACKLASH = const(256)         # backlash take-up configured
AXF_TAKING_UP = const(512)        # crossing the dead zone now
AXF_DRIVE_ON = const(1024)        # the axis's drive enable output (servo on) is on

# ---- holding registers (FC 03, 06, 16, 23) ----
HR_CMD_ID = const(255)        # u16 host-chosen command id, written with the command (1..65535; 0 = none)
HR_CMD = const(256)           # u16 command code; written last (or in the same FC16 as its args)
HR_ARG0 = const(257)          # arguments, layout per command (COMMANDS)
HR_ARGS = const(16)
HR_ACK = const(273)           # read only: id, result (codes.ERR_*), cmd_seq of the last command; an
ACK_COUNT = const(3)          # FC23 command writes its block from HR_CMD_ID and reads these back
HR_WATCHDOG_MS = const(384)   # u16 host silence that stops a slew, ms (0 = off); default 5000
HR_UNIT_ID = const(385)       # u16 read-only here: this board's unit id
HR_UNLOCK = const(512)        # u16 write UNLOCK_1 then UNLOCK_2 within 2 s to unlock config writes
HR_CONFIG_CMD = const(513)    # u16 CFG_COMMIT / CFG_REVERT
HR_CONFIG_RA = const(528)     # s32 per profile field, in profiles.FIELDS order
HR_CONFIG_DEC = const(592)
CONFIG_BLOCK = const(64)
HR_ACTIVE_RA = const(656)     # read only: the profiles the board runs now (staged ones above may differ)
HR_ACTIVE_DEC = const(720)
HR_CFG_ERROR = const(784)     # read only: why the last commit was refused, ASCII, 2 characters a register
CFG_ERROR_REGS = const(32)
HOLDING_END = const(816)      # one past the last holding register

UNLOCK_1 = const(0x5AFE)
UNLOCK_2 = const(0xC0DE)
CFG_COMMIT = const(1)
CFG_REVERT = const(2)

# ---- commands (HR_CMD), arguments from HR_ARG0 ----
CMD_NONE = const(0)
CMD_GOTO_RADEC = const(1)     # ra_mas u32, dec_mas s32
CMD_GOTO_HADEC = const(2)     # ha_mas s32, dec_mas s32, track u16
CMD_SYNC_RA = const(3)        # ra_mas u32
CMD_SYNC_HA = const(4)        # ha_mas s32
CMD_ABORT = const(5)
CMD_TRACKING = const(6)       # on u16
CMD_TRACK_RATE = const(7)     # axis u16 (0 RA, 1 Dec), hz s32, frac u16, den_m1 u16
CMD_PULSE_GUIDE = const(8)    # direction u16 (GUIDE_*), duration_ms u16
CMD_PARK = const(9)
CMD_UNPARK = const(10)
CMD_CALIBRATE = const(11)
CMD_SET_UTC = const(12)       # day s32, ms u32, dut1_ms s16, longitude_mas s32
CMD_CLEAR_FAULT = const(13)
CMD_SET_KX = const(14)        # ppr_num u64 (4 registers), ppr_den u32
CMD_STOP_SLEW = const(15)     # stop a slew, keep tracking
CMD_GUIDE_RATE = const(16)    # axis u16, hz u16, frac u16, den_m1 u16
CMD_GOTO_AXES = const(17)     # x_ra s32, x_dec s32, track u16: machine coordinates
CMD_SYNC_DEC = const(18)      # dec_mas s32: the Dec axis now points at this axis angle
CMD_SET_PARK = const(19)      # x_ra s32, x_dec s32: park position, machine coordinates
CMD_MOVE_AXIS = const(20)     # axis u16, hz s32, frac u16, den_m1 u16: lock on here and move at this rate
CMD_PEC_TERM = const(21)      # axis u16, slot u16, period_num u32, period_den u16, a s16, b s16, flags u16
CMD_PEC_CONFIG = const(22)    # axis u16, shift u16, play u16
CMD_PEC_CLEAR = const(23)     # axis u16
CMD_BACKLASH = const(24)      # axis u16, pulses u16, rate_hz u16
CMD_AXIS_LIMITS = const(25)   # axis u16, x_lo s32, x_hi s32: run-time software limits (0, 0: the profile's)
CMD_PULSE_AXIS = const(26)    # axis u16, channel u16, direction s16, duration_ms u16: one axis, one channel
CMD_SEGMENT = const(27)       # axis u16, t_ms u32, x s32, x_frac u16, hz s32, frac u16, den_m1 u16, g_ref s32
CMD_OFFSET_AXES = const(28)   # dx_ra s32, dx_dec s32: move by pulses (tracking: against the tracked sky)
CMD_SHIFT_ZERO = const(29)    # d_ha_mas s32, d_dec_mas s32: add to the zero constants (a dated Sync)
CMD_SHIFT_CLOCK = const(30)   # d_us s32: move the board's UT1 clock by d (|d| <= 10 s), S with it
CMD_SET_INPUTS = const(31)    # st4 u16, pad u16, pad_rate u16: the operator inputs on/off, the pad's rate

GUIDE_NORTH = const(0)        # + Dec axis
GUIDE_SOUTH = const(1)        # - Dec axis
GUIDE_EAST = const(2)         # - RA axis (hour angle decreases)
GUIDE_WEST = const(3)         # + RA axis (hour angle increases)

# argument layouts: (name, type) with types u16 s16 u32 s32 u64
COMMANDS = (
    (CMD_GOTO_RADEC, "goto_radec", (("ra_mas", "u32"), ("dec_mas", "s32")),
     "slew onto RA/Dec-axis angle now and track (RA from the board's LST)"),
    (CMD_GOTO_HADEC, "goto_hadec", (("ha_mas", "s32"), ("dec_mas", "s32"), ("track", "u16")),
     "slew to hour angle/Dec-axis angle; track=1 follows the sky from there"),
    (CMD_SYNC_RA, "sync_ra", (("ra_mas", "u32"),), "seed 000 eq (12): the current X now points at RA"),
    (CMD_SYNC_HA, "sync_ha", (("ha_mas", "s32"),), "the current X now points at this hour angle"),
    (CMD_ABORT, "abort", (), "brake both axes to rest; tracking off"),
    (CMD_TRACKING, "tracking", (("on", "u16"),), "sidereal tracking on (1) or off (0)"),
    (CMD_TRACK_RATE, "track_rate", (("axis", "u16"), ("hz", "s32"), ("frac", "u16"), ("den_m1", "u16")),
     "object rate of an axis while tracking, pulses/s = hz + frac/(den_m1+1)"),
    (CMD_PULSE_GUIDE, "pulse_guide", (("direction", "u16"), ("duration_ms", "u16")),
     "guide pulse: 0 N (+Dec axis), 1 S, 2 E (-RA axis), 3 W (+RA axis); 1..65535 ms"),
    (CMD_PARK, "park", (), "slew to the park position and stop"),
    (CMD_UNPARK, "unpark", (), "leave park"),
    (CMD_CALIBRATE, "calibrate", (), "power-on calibration from the absolute encoders (seed 000 P0-2)"),
    (CMD_SET_UTC, "set_utc", (("day", "s32"), ("ms", "u32"), ("dut1_ms", "s16"), ("longitude_mas", "s32")),
     "UTC (days since 2000-01-01, ms of day), DUT1 = UT1-UTC, site longitude east +"),
    (CMD_CLEAR_FAULT, "clear_fault", (), "clear a latched fault once its cause is gone, and the emergency "
     "stop once its loop is closed"),
    (CMD_SET_KX, "set_kx", (("ppr_num", "u64"), ("ppr_den", "u32")),
     "K_x: RA pulses per revolution as ppr_num/ppr_den (seed 000 eq 19)"),
    (CMD_STOP_SLEW, "stop_slew", (), "stop a slew with normal braking, keep tracking"),
    (CMD_GUIDE_RATE, "guide_rate", (("axis", "u16"), ("hz", "u16"), ("frac", "u16"), ("den_m1", "u16"),
                                    ("channel", "u16")),
     "guide rate of an axis's guide channel 0 or 1, pulses/s"),
    (CMD_GOTO_AXES, "goto_axes", (("x_ra", "s32"), ("x_dec", "s32"), ("track", "u16")),
     "slew to machine coordinates (pulses)"),
    (CMD_SYNC_DEC, "sync_dec", (("dec_mas", "s32"),), "the current Dec-axis X now points at this axis angle"),
    (CMD_SET_PARK, "set_park", (("x_ra", "s32"), ("x_dec", "s32")),
     "park position (machine coordinates, within the limits)"),
    (CMD_MOVE_AXIS, "move_axis", (("axis", "u16"), ("hz", "s32"), ("frac", "u16"), ("den_m1", "u16")),
     "lock the axis on its position and move it at this rate (pulses/s); ends with another command"),
    (CMD_PEC_TERM, "pec_term", (("axis", "u16"), ("slot", "u16"), ("period_num", "u32"), ("period_den", "u16"),
                                ("a", "s16"), ("b", "s16"), ("flags", "u16")),
     "PEC term in slot 0..11: period period_num/period_den pulses of the motor coordinate, "
     "a*cos + b*sin in 2**-shift pulses; flags 1 = phase from the index sensor; period_num 0 empties the slot"),
    (CMD_PEC_CONFIG, "pec_config", (("axis", "u16"), ("shift", "u16"), ("play", "u16")),
     "PEC amplitude unit 2**-shift pulses (0..12) and play (1, applied while tracking) or not (0)"),
    (CMD_PEC_CLEAR, "pec_clear", (("axis", "u16"),), "remove every PEC term and stop playing"),
    (CMD_BACKLASH, "backlash", (("axis", "u16"), ("pulses", "u16"), ("rate_hz", "u16")),
     "backlash taken up on every reversal at rate_hz pulses/s, not counted as motion; 0 pulses = off"),
    (CMD_AXIS_LIMITS, "axis_limits", (("axis", "u16"), ("x_lo", "s32"), ("x_hi", "s32")),
     "narrow the axis's software limits to x_lo..x_hi pulses inside the profile's (meridian and axis "
     "limits; refused unless the axis stands inside); 0, 0 restores the profile's"),
    (CMD_PULSE_AXIS, "pulse_axis", (("axis", "u16"), ("channel", "u16"), ("direction", "s16"),
                                    ("duration_ms", "u16")),
     "guide pulse on one axis and guide channel (0, 1: pulses on different channels overlap and add), "
     "direction +1/-1 in machine sense, 1..65535 ms"),
    (CMD_SEGMENT, "segment", (("axis", "u16"), ("t_ms", "u32"), ("x", "s32"), ("x_frac", "u16"), ("hz", "s32"),
                              ("frac", "u16"), ("den_m1", "u16"), ("g_ref", "s32")),
     "seed 002 P2-7 streamed tracking: at board UT1 t_ms (ms of day, -1 s..+10 s from now) the object "
     "counter becomes x + x_frac/65536 plus the guide displacement since the host read g_ref "
     "(guide_ra/guide_dec), then "
     "moves at hz + frac/(den_m1+1) pulses/s; replaces a segment not yet started; tracking axes only"),
    (CMD_OFFSET_AXES, "offset_axes", (("dx_ra", "s32"), ("dx_dec", "s32")),
     "move each axis by dx pulses with braking (seed 000 P0-5 'with tracking on, move by dX', P0-7's 1-minute "
     "step, §5.4 'move by the measured error'): a tracking axis moves against the tracked sky and tracks on "
     "(object counter + dx, phase kept), a resting axis moves from X; dx = 0 leaves that axis untouched (clamped)"),
    (CMD_SHIFT_ZERO, "shift_zero", (("d_ha_mas", "s32"), ("d_dec_mas", "s32")),
     "add to the RA and Dec zero constants of eq (12) (|d| < 180 deg): a Sync the host computed from a "
     "status dated by the board's tick (the axes' angles then against the star's place then), so it is "
     "right however late it runs; nothing moves"),
    (CMD_SHIFT_CLOCK, "shift_clock", (("d_us", "s32"),),
     "move the board's UT1 clock and its sidereal time S by d_us (|d| <= 10 s; the time must be set): the "
     "host's correction of an offset it measured from dated status reads, right however late the request "
     "leaves a stalled host (set_utc is not: its instant is the one the frame arrives at); nothing moves"),
    (CMD_SET_INPUTS, "set_inputs", (("st4", "u16"), ("pad", "u16"), ("pad_rate", "u16")),
     "switch the ST-4 guide port (st4) and the hand pad (pad) on (1) or off (0) and set the pad's rate "
     "(0 guide, 1 centre: 16x the guide rate, 2 slew); a press held now runs on until released; nothing moves"),
)

# documented inputs: (name, address, type, unit, meaning)
INPUTS = (
    ("protocol", IN_PROTOCOL, "u16", "", "protocol version (1)"),
    ("firmware", IN_FIRMWARE, "u16", "", "firmware version, major*10000+minor*100+patch"),
    ("tick_seq", IN_TICK_SEQ, "u16", "ticks", "control ticks run, wraps at 65536"),
    ("flags", IN_FLAGS, "u16", "bits",
     "1 time set, 2 config pending, 4 config unlocked, 8 defaults in use, 16 comm timeout, "
     "32 emergency stop latched, 64 emergency-stop loop open"),
    ("last_cmd", IN_LAST_CMD, "u16", "", "last command code"),
    ("last_result", IN_LAST_RESULT, "u16", "", "its result: codes.ERR_* (0 ok)"),
    ("ut1_day", IN_UT1_DAY, "s32", "day", "UT1 days since 2000-01-01"),
    ("ut1_ms", IN_UT1_MS, "u32", "ms", "UT1 ms of day, at the moment of the read"),
    ("ut1_us", IN_UT1_US, "u16", "us", "microseconds within ut1_ms (0..999), at the moment of the read"),
    ("lst_ms", IN_LST_MS, "u32", "ms", "local mean sidereal time (eq 10)"),
    ("rt_ms", IN_RT_MS, "u32", "ms", "R_t, ms since the time was set"),
    ("cmd_seq", IN_CMD_SEQ, "u16", "", "commands executed, wraps (a repeated command id is not executed again)"),
)
AFTER_AXES = (
    ("frames_ok", IN_FRAMES_OK, "u16", "", "valid frames to this unit, wraps"),
    ("guide_ra", IN_GUIDE_RA, "s32", "pulses",
     "guide displacement of the RA (azimuth) object counter so far, both channels"),
    ("guide_dec", IN_GUIDE_DEC, "s32", "pulses", "the same for the Dec (altitude) axis"),
    ("xt_frac_ra", IN_XT_FRAC_RA, "u16", "1/65536 pulse", "sub-pulse phase of the RA (azimuth) object counter X_t"),
    ("xt_frac_dec", IN_XT_FRAC_DEC, "u16", "1/65536 pulse", "the same for the Dec (altitude) axis"),
    ("tick_age_us", IN_TICK_AGE_US, "u16", "us",
     "time from the last control tick (the counters' instant) to this read"),
    ("last_cmd_id", IN_LAST_CMD_ID, "u16", "", "host-chosen id of the last command executed (0: written without one)"),
    ("boot_id", IN_BOOT_ID, "u32", "", "drawn at power-up: a new value means the board restarted"),
    ("watchdog_trips", IN_WATCHDOG_TRIPS, "u16", "", "slews stopped by the comms watchdog since power-up, wraps"),
    ("dup_cmds", IN_DUP_CMDS, "u16", "", "repeated command ids answered with the kept result, not run again, wraps"),
    ("tick_overruns", IN_TICK_OVERRUNS, "u16", "ticks", "control ticks that started a whole period late, wraps"),
    ("tick_late_max_us", IN_TICK_LATE_MAX_US, "u16", "us",
     "the latest a control tick started since power-up (65535: or later)"),
    ("guiding", IN_GUIDING, "u16", "bits", "1 RA guide pulse running, 2 Dec: IsPulseGuiding in a 1-register read"),
    ("uptime_ticks", IN_UPTIME_TICKS, "u32", "ticks", "control ticks since power-up, wraps at 2^30: a host sees a "
     "restart by it going back, even where the boot id repeats"),
    ("inputs", IN_INPUTS, "u16", "bits", "operator inputs pressed now: 1/2 ST-4 RA+/RA-, 4/8 ST-4 Dec+/Dec-, 16/32 pad "
     "W/E, 64/128 pad N/S, 256 pad rate key; 32768 the I/O expander does not answer"),
    ("input_state", IN_INPUT_STATE, "u16", "bits",
     "bits 0-1 pad rate (0 guide, 1 centre, 2 slew), 4 ST-4 on, 8 pad on, "
     "16/32 the pad moves RA/Dec, 64/128 an ST-4 press guides RA/Dec, 256 operator inputs fitted"),
    ("input_refused", IN_INPUT_REFUSED, "u16", "", "ST-4 and hand-pad presses refused since power-up, wraps"),
    ("input_last", IN_INPUT_LAST, "u16", "", "the last refusal: input bit number (0 ST-4 RA+ .. 8 rate key) << 8 | "
     "codes.ERR_*"),
)
AXIS_INPUTS = (
    ("mode", AX_MODE, "u16", "", "codes.MODE_*"),
    ("reason", AX_REASON, "u16", "", "codes.REASON_* of a latched fault/limit/stop"),
    ("flags", AX_FLAGS, "u16", "bits",
     "1 calibrated, 2 tracking on, 4 + limit switch, 8 - limit switch, 16 drive alarm, "
     "32 guiding, 64 PEC playing, 128 PEC applied now, 256 backlash set, 512 taking up backlash, 1024 drive enabled"),
    ("torque", AX_TORQUE_MNM, "s16", "mN*m", "motor torque reported by the drive"),
    ("x", AX_X, "s32", "pulses", "machine coordinate X"),
    ("xt", AX_XT, "s32", "pulses", "object counter X_t"),
    ("xd", AX_XD, "s32", "pulses", "X_d = X_t - X"),
    ("rate_hz", AX_RATE_HZ, "s32", "pulses/s", "rate at the Step pin (motion + PEC + backlash take-up), whole part"),
    ("rate_frac", AX_RATE_FRAC, "u16", "", "commanded rate, fraction numerator"),
    ("rate_den_m1", AX_RATE_DEN_M1, "u16", "", "fraction denominator - 1"),
    ("obj_hz", AX_OBJ_HZ, "s32", "pulses/s", "object rate, whole part"),
    ("obj_frac", AX_OBJ_FRAC, "u16", "", "object rate, fraction numerator"),
    ("obj_den_m1", AX_OBJ_DEN_M1, "u16", "", "fraction denominator - 1"),
    ("zero_mas", AX_ZERO_MAS, "s32", "mas", "axis angle at X = 0: angle = zero + X * 1296000000 * ppr_den / ppr_num"),
    ("calib_sigma_mas", AX_CALIB_SIGMA_MAS, "u32", "mas", "power-on calibration uncertainty"),
    ("guide_ms", AX_GUIDE_MS, "u16", "ms", "guide pulse time remaining"),
    ("guide_dir", AX_GUIDE_DIR, "s16", "", "+1/-1 while a guide pulse runs"),
    ("ppr_num", AX_PPR_NUM, "u64", "pulses", "pulses per axis revolution (K_x), numerator"),
    ("ppr_den", AX_PPR_DEN, "u32", "", "pulses per axis revolution, denominator"),
    ("m_minus_x", AX_M_MINUS_X, "s16", "pulses",
     "motor coordinate M - X: backlash take-up and PEC correction in the pulse "
     "train (neither is pointing); M is the PEC phase reference"),
)
HOLDINGS = (
    ("cmd_id", HR_CMD_ID, "u16", "", "host-chosen command id written with the command: the board runs an id once "
     "and answers a repeat with the kept result (0 = no id)"),
    ("cmd", HR_CMD, "u16", "", "command code (COMMANDS); executes when written"),
    ("args", HR_ARG0, "16 x u16", "", "command arguments, from register 257"),
    ("ack", HR_ACK, "3 x u16", "", "read only: id, result (codes.ERR_*) and cmd_seq of the last command; an FC23 "
     "writing the command from 255 reads these back in the same transaction"),
    ("watchdog_ms", HR_WATCHDOG_MS, "u16", "ms", "host silence that stops a slew (0 off; default 5000)"),
    ("unit_id", HR_UNIT_ID, "u16", "", "this board's unit id (read only)"),
    ("unlock", HR_UNLOCK, "u16", "", "write 0x5AFE then 0xC0DE within 2 s: config writes unlocked for 30 s"),
    ("config_cmd", HR_CONFIG_CMD, "u16", "", "1 commit staged config (validated, stored atomically), 2 revert"),
    ("config_ra", HR_CONFIG_RA, "25 x s32", "", "RA profile fields in profiles.FIELDS order (staged)"),
    ("config_dec", HR_CONFIG_DEC, "25 x s32", "", "Dec profile fields (staged)"),
    ("active_ra", HR_ACTIVE_RA, "25 x s32", "", "read only: the RA profile the board runs now"),
    ("active_dec", HR_ACTIVE_DEC, "25 x s32", "", "read only: the Dec profile the board runs now"),
    ("config_error", HR_CFG_ERROR, "32 x u16", "ASCII", "read only: why the last commit was refused (field, value, "
     "allowed range), 2 characters a register, high byte first, NUL-padded"),
)
