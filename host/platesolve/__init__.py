"""Plate solving: a solver interface, astrometry.net's solve-field behind it, FITS frames, workflows."""
