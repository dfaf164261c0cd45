"""The in-process, virtual-time stack the host tests run on: sim/vstack.py (also used by the
whole-stack scenario and bench)."""

from sim.vstack import UTC0, VStack, vstack  # noqa: F401  (re-exported: imported from here)
