"""CPython simulator: virtual clock and simulated hardware that run firmware/ unchanged."""

import os
import sys

FIRMWARE_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "firmware")
if FIRMWARE_DIR not in sys.path:
    # firmware modules import each other as on the board: `from axis import ...`
    sys.path.insert(0, FIRMWARE_DIR)
