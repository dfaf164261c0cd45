"""Host side (CPython): Modbus link, the mount domain, its faces (Alpaca, LX200, INDI, EPICS, console), tools.

The host imports the firmware's single sources of truth (register map, codes,
profiles, AxisConfig), so firmware/ goes on the import path here, once, for
every entry point (`python -m host.bridge`, `python -m host.tools`).
"""

import os as _os
import sys as _sys

_FW = _os.path.join(_os.path.dirname(_os.path.dirname(_os.path.abspath(__file__))), "firmware")
if _FW not in _sys.path:
    _sys.path.insert(0, _FW)
