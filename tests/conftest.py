"""Test set-up shared by both lanes' CPython side: firmware/ is importable as on the board."""

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for p in (os.path.join(ROOT, "firmware"), os.path.join(ROOT, "tests", "firmware"),
          os.path.join(ROOT, "tests", "host"), ROOT):
    if p not in sys.path:
        sys.path.insert(0, p)
