"""Periodic-error correction on the host: the drive train's parts, learning from guide
corrections, the model that the firmware plays (docs/pec.md)."""
