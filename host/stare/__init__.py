"""Stare (frame-series) astrometry of a moving object (seed 002 P2-8, P2-9).

plan.py    when to take the series: frames along the object's path from its ephemeris,
           the reference stars in each field (at least three), altitude, the revisit
refcat.py  a reference catalogue (ICRS CSV: ra_deg, dec_deg, mag) and the gnomonic projection
plate.py   one frame's plate constants from its reference stars (6-constant linear model)
movers.py  the object found by its motion against the stars across the frames
mpc.py     the measured positions as MPC 80-column astrometry
"""
