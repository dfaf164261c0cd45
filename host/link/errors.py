"""Errors of the host link: one root, translated to Alpaca/LX200 errors only at those edges."""

from __future__ import annotations

EXCEPTION_NAMES = {
    1: "illegal function",
    2: "illegal data address",
    3: "illegal data value",
    4: "server device failure",
    5: "acknowledge",
    6: "server device busy",
}


class LinkError(Exception):
    """Root of every host-link error."""


class LinkDown(LinkError):
    """The board does not answer (port gone, cable pulled, board off) after the retries."""


class ModbusExceptionError(LinkError):
    """The board answered a request with a Modbus exception."""

    def __init__(self, code: int, what: str):
        self.code = code
        super().__init__(f"Modbus exception {code:02d} ({EXCEPTION_NAMES.get(code, 'unknown')}) {what}")


class CommandRefused(LinkError):
    """The board refused a command; ``err`` is its codes.ERR_* value."""

    def __init__(self, command: str, err: int, reason: str, detail: str = ""):
        self.command = command
        self.err = err
        self.reason = reason
        msg = f"{command} refused by the board: {reason}"
        if detail:
            msg += f" ({detail})"
        super().__init__(msg)
