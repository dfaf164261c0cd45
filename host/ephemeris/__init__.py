"""Ephemerides of moving objects: table formats, interpolation, topocentric apparent place."""
