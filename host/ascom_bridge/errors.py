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
