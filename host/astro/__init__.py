"""Astrometry (ERFA): the site, sidereal time, apparent <-> observed places, ICRS <-> apparent."""
