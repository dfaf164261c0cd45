"""Render docs/registers.md from firmware/regmap.py and firmware/axis/codes.py."""

from __future__ import annotations

import os
import sys

_FW = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "firmware")
if _FW not in sys.path:
    sys.path.insert(0, _FW)

import regmap as R  # noqa: E402  (after the sys.path set-up above)
from axis import codes as C  # noqa: E402  (after the sys.path set-up above)

_WORDS = {"u16": 1, "s16": 1, "u32": 2, "s32": 2, "u64": 4}


def _span(addr: int, kind: str) -> str:
    n = _WORDS.get(kind, 1)
    return str(addr) if n == 1 else f"{addr}–{addr + n - 1}"


def _table(rows, prefix=""):
    out = ["| address | name | type | unit | meaning |", "|---|---|---|---|---|"]
    for name, addr, kind, unit, meaning in rows:
        out.append(f"| {_span(addr, kind)} | `{prefix}{name}` | {kind} | {unit} | {meaning} |")
    return out


def render_registers() -> str:
    L = [
        "# Modbus register map",
        "",
        "Generated from `firmware/regmap.py` by `python -m host.tools.docgen`; a test fails when this",
        "file is stale. The board is a Modbus RTU server (slave); the host is the client.",
        "",
        "## Conventions",
        "",
        "- Addresses are PDU addresses, 0-based (as pymodbus takes them; add 1 for \"register numbers\").",
        "- 32-bit values occupy two registers, **high word first**; 64-bit values four, high word first.",
        "  `s16`/`s32` are two's complement.",
        "- Rates are exact fractions: `hz + frac / (den_m1 + 1)` pulses per second.",
        "- Angles are milliarcseconds of arc (mas): 24 h of hour angle or RA = 1 296 000 000 mas.",
        "- Time: UT1 as days since 2000-01-01 0h and ms of day.",
        f"- Protocol version (input register {R.IN_PROTOCOL}): {R.PROTOCOL_VERSION}.",
        "",
        "## Frame rules",
        "",
        "Modbus over Serial Line V1.02: a frame ends after 3.5 character times of silence (1750 µs",
        "above 19200 baud); unit ids 1–247 are answered, unit 0 (broadcast) is executed for writes",
        "and never answered; function codes 03, 04, 06, 16 and 23 (write first, then read).",
        "Exceptions: 01 illegal function; 02 illegal data address (unmapped, past the end, or a",
        "read-only register); 03 illegal data value (quantity, byte count or frame length wrong, or",
        "a command argument out of range: `ERR_RANGE`, `ERR_LIMIT`); 04 server device failure (the",
        "command was refused by the mount's state). After 03 or 04 the input register",
        f"`last_result` ({R.IN_LAST_RESULT}) holds the board's exact code (below).",
        "Frames with a wrong CRC, shorter than 4 bytes or longer than 256 bytes are dropped.",
        "",
        f"## Input registers (function 04): status, {R.STATUS_COUNT} registers in one read",
        "",
    ]
    L += _table(R.INPUTS)
    for axis, base in (("RA", R.IN_AXIS_RA), ("Dec", R.IN_AXIS_DEC)):
        L += ["", f"### {axis} axis block (from {base}, {R.AXIS_BLOCK} registers)", ""]
        L += _table([(n, base + off, k, u, m) for n, off, k, u, m in R.AXIS_INPUTS], axis.lower() + ".")
    L += ["", "### After the axis blocks", ""]
    L += _table(R.AFTER_AXES)
    L += ["", "## Holding registers (functions 03, 06, 16, 23)", ""]
    L += ["| address | name | type | unit | meaning |", "|---|---|---|---|---|"]
    for name, addr, kind, unit, meaning in R.HOLDINGS:
        L.append(f"| {addr} | `{name}` | {kind} | {unit} | {meaning} |")
    L += ["", "## Commands", "",
          f"Write the command code to `cmd` ({R.HR_CMD}) and its arguments from {R.HR_ARG0} in **one**",
          "function-16 request; the command runs when the request has been stored. Arguments are",
          "packed in order, each taking one (16-bit), two (32-bit) or four (64-bit) registers.", "",
          "| code | command | arguments | meaning |", "|---:|---|---|---|"]
    for code, name, layout, meaning in R.COMMANDS:
        args = ", ".join(f"`{a}` {k}" for a, k in layout) or "—"
        L.append(f"| {code} | `{name}` | {args} | {meaning} |")
    L += ["", "## Result codes (`last_result`)", "", "| code | meaning |", "|---:|---|"]
    L += [f"| {i} | {n} |" for i, n in enumerate(C.ERR_NAMES)]
    L += ["", "## Modes and reasons", "", "| mode | name |", "|---:|---|"]
    L += [f"| {i} | {n} |" for i, n in enumerate(C.MODE_NAMES)]
    L += ["", "| reason | name |", "|---:|---|"]
    L += [f"| {i} | {n} |" for i, n in enumerate(C.REASON_NAMES)]
    L += ["", "## Configuration", "",
          f"Profile fields are staged in holding registers from {R.HR_CONFIG_RA} (RA) and {R.HR_CONFIG_DEC} (Dec),",
          "one s32 per field in `docs/profile.md` order. Writing them needs the unlock sequence: write",
          f"0x{R.UNLOCK_1:04X} then 0x{R.UNLOCK_2:04X} to `unlock` ({R.HR_UNLOCK}) as two separate writes within 2 s;",
          "writes are then accepted for 30 s after the last one. `config_cmd` = 1 validates both profiles",
          "(the same checks as at start) and stores them in the A/B slots of the board's flash (a power",
          "cut during the write leaves the previous configuration intact); the new profiles take effect",
          "at the next start (`flags` bit 2 until then). `config_cmd` = 2 reverts the staged values.",
          ""]
    return "\n".join(L)
