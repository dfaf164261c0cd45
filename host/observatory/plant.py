"""The plant: which boards sit on which serial bus (RS-485 multi-drop), from a JSON file.

    {"buses": [
       {"name": "pier", "port": "/dev/ttyUSB0", "baud": 115200,
        "boards": [{"unit": 1, "name": "T1"}, {"unit": 2, "name": "T2"}]},
       {"name": "dome", "tcp": "10.0.0.7:502", "boards": [{"unit": 1, "name": "D1"}]}]}

Unit ids are 1..247 and unique on their bus; board names are unique in the plant and safe as
EPICS record names (letters, digits, _ and -).  Each board's profile and axes come from the
board itself at first contact.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field

NAME = re.compile(r"^[A-Za-z0-9_-]{1,24}$")


@dataclass
class BoardSpec:
    unit: int
    name: str


@dataclass
class BusSpec:
    name: str
    port: str | None = None
    tcp: tuple[str, int] | None = None
    baud: int = 115200
    boards: list[BoardSpec] = field(default_factory=list)

    @property
    def where(self) -> str:
        return self.port if self.port else f"tcp://{self.tcp[0]}:{self.tcp[1]}"


def parse_plant(d: dict, source: str = "plant") -> list[BusSpec]:
    """Validate a plant description; ValueError naming the entry and what is wrong."""
    if not isinstance(d, dict) or not isinstance(d.get("buses"), list) or not d["buses"]:
        raise ValueError(f"{source}: expected {{\"buses\": [...]}} with at least one bus")
    buses, names, bus_names = [], set(), set()
    for i, b in enumerate(d["buses"]):
        where = f"{source}: bus {i + 1}"
        if not isinstance(b, dict):
            raise ValueError(f"{where}: not an object")
        name = str(b.get("name", f"bus{i + 1}"))
        if not NAME.match(name) or name in bus_names:
            raise ValueError(f"{where}: name {name!r} must be unique, 1-24 of A-Z a-z 0-9 _ -")
        bus_names.add(name)
        port, tcp = b.get("port"), b.get("tcp")
        if (port is None) == (tcp is None):
            raise ValueError(f"{where} ({name}): give exactly one of \"port\" (serial device) or \"tcp\" (HOST:PORT)")
        if tcp is not None:
            host, _, p = str(tcp).rpartition(":")
            if not p.isdigit():
                raise ValueError(f"{where} ({name}): tcp {tcp!r} is not HOST:PORT")
            tcp = (host or "127.0.0.1", int(p))
        baud = b.get("baud", 115200)
        if baud not in (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600):
            raise ValueError(f"{where} ({name}): baud {baud!r} is not a standard rate 9600..921600")
        boards, units = [], set()
        for j, x in enumerate(b.get("boards") or []):
            bw = f"{where} ({name}) board {j + 1}"
            unit = x.get("unit") if isinstance(x, dict) else None
            if not isinstance(unit, int) or not 1 <= unit <= 247 or unit in units:
                raise ValueError(f"{bw}: unit {unit!r} must be an integer 1..247, unique on the bus")
            bname = str(x.get("name", f"{name}-{unit}"))
            if not NAME.match(bname) or bname in names:
                raise ValueError(f"{bw}: name {bname!r} must be unique in the plant, 1-24 of A-Z a-z 0-9 _ -")
            units.add(unit)
            names.add(bname)
            boards.append(BoardSpec(unit, bname))
        if not boards:
            raise ValueError(f"{where} ({name}): no boards")
        buses.append(BusSpec(name, port, tcp, baud, boards))
    return buses


def load_plant(path: str) -> list[BusSpec]:
    try:
        with open(path) as f:
            d = json.load(f)
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not JSON ({e})") from None
    return parse_plant(d, path)
