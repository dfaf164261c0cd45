"""Pointing models (seed 002 eqs 10-11, TPOINT terms) and the mount geometry they sit on."""
