"""Mode, result and reason codes shared by the firmware, the register map and the host.

Owns the small integers that the firmware returns instead of raising (house
rule 7): a command returns OK or an ERR_* code; a latched fault or limit
carries a REASON_* code.  The Modbus layer maps ERR_* one-to-one onto its
exception codes and status bits; the host names them with ``NAMES``.
"""

try:
    from micropython import const
except ImportError:
    def const(x):
        return x

# axis modes
MODE_UNCALIBRATED = const(0)
MODE_CALIBRATING = const(1)
MODE_IDLE = const(2)
MODE_SLEWING = const(3)
MODE_TRACKING = const(4)
MODE_PARKED = const(5)
MODE_STOPPING = const(6)
MODE_FAULT = const(7)
MODE_LIMIT = const(8)

# command results
OK = const(0)
ERR_RANGE = const(1)           # a value outside its allowed range
ERR_LIMIT = const(2)           # target outside the software limits: refused, never clipped
ERR_NOT_CALIBRATED = const(3)  # no goto before power-on calibration
ERR_PARKED = const(4)          # unpark first
ERR_FAULT = const(5)           # a latched fault: clear it first
ERR_BUSY = const(6)            # e.g. calibrating
ERR_TOWARD_LIMIT = const(7)    # after a limit switch, only motion away is allowed
ERR_NO_TIME = const(8)         # RA command before the host set UTC
ERR_NOT_TRACKING = const(9)    # guide pulses need the axis tracking (position loop closed)
ERR_LOCKED = const(10)         # configuration writes need the unlock sequence
ERR_UNKNOWN_CMD = const(11)    # no such command code
ERR_INTERNAL = const(12)       # the command raised: a firmware bug, counted and reported
ERR_STALE_ID = const(13)       # a command id older than the last one run: a late frame, not run
ERR_ESTOP = const(14)          # the emergency stop is latched: close its loop, then clear it
ERR_INPUT_OFF = const(15)      # an ST-4 or hand-pad press while that input is switched off

# reasons of a latched fault or limit state
REASON_NONE = const(0)
REASON_SWITCH_POS = const(1)
REASON_SWITCH_NEG = const(2)
REASON_SOFT_MAX = const(3)
REASON_SOFT_MIN = const(4)
REASON_DRIVE_ALARM = const(5)      # servo driver reports overload/alarm (seed 000 §3.2)
REASON_CALIB_FAILED = const(6)     # no encoder edge found within the search travel
REASON_ENCODER = const(7)          # absolute encoder disagrees with the counter
REASON_COMM_TIMEOUT = const(8)     # host silent during a slew (stopped, tracking kept)
REASON_ESTOP = const(9)            # the emergency-stop loop opened: braked to rest, latched

MODE_NAMES = ("uncalibrated", "calibrating", "idle", "slewing", "tracking",
              "parked", "stopping", "fault", "limit")
ERR_NAMES = ("ok", "value out of range", "target outside the software limits",
             "not calibrated", "parked", "fault latched", "busy",
             "motion toward the tripped limit", "UTC not set", "axis not tracking",
             "configuration locked", "unknown command", "internal error (firmware bug)",
             "stale command id (a late copy of an earlier request): not run",
             "emergency stop latched (close the E-stop loop, then clear it)",
             "input switched off (set_inputs)")
REASON_NAMES = ("none", "positive limit switch", "negative limit switch",
                "upper software limit", "lower software limit", "drive alarm",
                "calibration failed", "encoder fault", "host silent during slew", "emergency stop")
