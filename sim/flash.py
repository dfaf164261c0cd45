"""Simulated board flash for the configuration store, with power-cut injection."""

from __future__ import annotations


class PowerCut(BaseException):
    """The simulated supply failed in the middle of a flash write.

    A BaseException, like SystemExit: the firmware's guards (``except Exception``)
    must not be able to "handle" a power cut; it ends the simulated board.
    """


class SimFlash:
    """The ``fs`` interface of firmware/config_store.py: read(name), write(name, data).

    ``cut_after_bytes``: the next write stops after that many bytes and raises
    PowerCut (what survives is what a real flash page would hold: the prefix).
    """

    def __init__(self) -> None:
        self.files: dict[str, bytes] = {}
        self.cut_after_bytes: int | None = None
        self.writes = 0

    def read(self, name: str) -> bytes | None:
        return self.files.get(name)

    def write(self, name: str, data: bytes) -> None:
        self.writes += 1
        if self.cut_after_bytes is not None:
            n = self.cut_after_bytes
            self.cut_after_bytes = None
            self.files[name] = bytes(data[:n])
            raise PowerCut(f"power cut after {n} of {len(data)} bytes of {name}")
        self.files[name] = bytes(data)
