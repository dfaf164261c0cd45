"""Tracking rates that follow the refracted, model-corrected path of the target.

A star's apparent place is fixed, but the axes must follow its *observed*
place through the pointing model: refraction changes with altitude (the
observed hour angle does not advance at exactly the sidereal rate and the
observed declination drifts), and the model's correction changes along the
path.  Every ``update_s`` the bridge evaluates the axis demand now and one
segment ahead and sets each axis's tracking rate to the secant slope:

    rate = (demand(t + T) - demand(t)) / T        (rad/s -> pulses/s by P_rev)

The rates are open-loop derivatives, never pulled toward the axes' present
position, so they do not undo guide pulses or a user's offsets; secant slopes
make each segment end on the demanded path, so nothing accumulates.
RightAscensionRate / DeclinationRate (and an ephemeris) move the apparent
place during the segment.  Modes: "off" (the board's sidereal rate F and the
offsets, as before), "refraction" (ERFA refraction, ideal geometry), "full"
(refraction and the pointing model).

The King rate (ASCOM DriveRates.driveKing, 15.0369"/s) is the classical
constant approximation of the refraction correction near the pole; here it
stays available as a TrackingRate, and the computed rate of the current
pointing is reported beside it (``king_comparison``).
"""

from __future__ import annotations

import datetime as dt
import math

from host.pointing import geometry as G
from host.units import SIDEREAL_ARCSEC_S

MODES = ("off", "refraction", "full")
KING_ARCSEC_S = 15.0369


def axis_path(astro, model, ra: float, dec: float, ra_dot: float, dec_dot: float,
              when: dt.datetime, offsets_s, side: int, mode: str, ideal_axes=None) -> list[tuple[float, float]]:
    """Demanded axis angles (rad) at when + each offset for an apparent place moving at
    (ra_dot, dec_dot) rad/s: ERFA's observed place (refraction), ideal geometry, and in mode
    "full" the pointing model.  ideal_axes(ha, dec) -> ideal axis angles (default: German
    equatorial on this pier side; an alt-az mount passes its own)."""
    if mode not in MODES[1:]:
        raise ValueError(f"tracking correction {mode!r}: one of {', '.join(MODES[1:])}")
    ideal_axes = ideal_axes or (lambda h, d: G.axes_for(h, d, side))
    out = []
    for k in offsets_s:
        t = when + dt.timedelta(seconds=k)
        _, _, ha, d = astro.apparent_to_observed(ra + ra_dot * k, dec + dec_dot * k, t)
        a = ideal_axes(ha, d)
        out.append(model.demand(*a) if mode == "full" else a)
    return out


def axis_rates_rad_s(astro, model, ra: float, dec: float, ra_dot: float, dec_dot: float,
                     when: dt.datetime, side: int, mode: str, seg_s: float = 10.0,
                     ideal_axes=None) -> tuple[float, float]:
    """Axis rates (rad/s) over the next segment: the secant of axis_path over seg_s."""
    out = axis_path(astro, model, ra, dec, ra_dot, dec_dot, when, (0.0, seg_s), side, mode, ideal_axes)
    return G.wrap_pi(out[1][0] - out[0][0]) / seg_s, (out[1][1] - out[0][1]) / seg_s


def king_comparison(astro, ra: float, dec: float, when: dt.datetime, side: int, model) -> dict:
    """The refraction-corrected RA-axis rate at this place, against sidereal and King's constant."""
    r1, r2 = axis_rates_rad_s(astro, model, ra, dec, 0.0, 0.0, when, side, "refraction", 60.0)
    return {"ra_axis_arcsec_s": math.degrees(r1) * 3600, "dec_axis_arcsec_s": math.degrees(r2) * 3600,
            "sidereal_arcsec_s": SIDEREAL_ARCSEC_S, "king_arcsec_s": KING_ARCSEC_S}
