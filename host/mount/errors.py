"""Mount-model errors, each carrying its ASCOM Alpaca error number (translated only at the HTTP edge)."""


class MountError(Exception):
    number = 0x500                 # driver error unless a subclass says otherwise


class NotImplementedMember(MountError):
    number = 0x400


class InvalidValue(MountError):
    number = 0x401


class BelowHorizon(InvalidValue):
    """A target below the mount's minimum altitude (LX200 :MS# answers '1' for it)."""


class ValueNotSet(MountError):
    number = 0x402


class NotConnected(MountError):
    number = 0x407


class Parked(MountError):
    number = 0x408


class InvalidOperation(MountError):
    number = 0x40B


class DriverError(MountError):
    number = 0x500


class BadRequest(Exception):
    """Malformed request (missing or non-numeric parameter, unknown device): HTTP 400."""


def check_value(name, v, lo, hi, unit, lo_open=False, hi_open=False):
    """A value's range check, InvalidValue naming the value, its unit and the range (every face uses it)."""
    bad = v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi)
    if bad:
        lo_s = "(" if lo_open else "["
        hi_s = ")" if hi_open else "]"
        raise InvalidValue(f"{name} = {v} {unit} out of range {lo_s}{lo}, {hi}{hi_s} {unit}")
    return v
