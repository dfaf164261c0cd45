"""The mount domain, protocol-neutral: what every face (Alpaca, LX200, EPICS, the console) drives.

model.py           MountModel: the board link, the poller, gotos, Sync, rates, guiding, park, limits
pointing_state.py  Sync points and the pointing model       pec_state.py   the PEC record and model
limits.py          horizon, overhead and meridian limits    tracking.py    refraction-corrected rates
altaz_stream.py    alt-az position-and-rate segments        errors.py      the domain's errors (ASCOM codes)
"""
