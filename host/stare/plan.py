"""Planning a frame series for a moving object (seed 002 P2-9, items 4-5).

Along the object's path (its ephemeris, topocentric) the night is cut into uniformly spaced
slots, one exposure plus the read-out each.  For each slot: the field the camera would see
centred on the object at mid-exposure, the reference stars in it (the catalogue's, to the
reduction's magnitude limit) and the object's altitude.  A series is ``frames`` consecutive
slots (the paper: 2 to 10 frames, compared pairwise for the motion); it is usable if every
frame has at least 3 reference stars (the 6 plate constants need 3) and the object is above
``min_alt_deg``.  Of the usable series the one whose poorest field has the most reference
stars is chosen ("the maxima of the reference-star distribution over uniformly spaced
fields"), the earliest on ties.  The series must show the motion: its span times the rate
must reach ``detect_arcsec``; if a night's series cannot, the frames are spread (a gap between
them) up to the hour the paper allows for main-belt objects, and past that the plan says to
revisit the field after the interval that shows it (a day or more for slow objects).
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass

from host.stare.refcat import RefCat


@dataclass
class Slot:
    start: dt.datetime
    mid: dt.datetime
    ra: float                # the object's astrometric (ICRS) place at mid-exposure, rad
    dec: float
    alt_deg: float
    ref_stars: int


def _icrs_and_alt(eph, astro, when: dt.datetime):
    from host.astro.astrometry import icrs_of_apparent
    ra_app, dec_app = eph.apparent(when, astro.site)
    az, zd, _, _ = astro.apparent_to_observed(ra_app, dec_app, when)[:4]
    r, d = icrs_of_apparent(ra_app, dec_app, when)
    return r, d, 90.0 - math.degrees(zd)


def plan_series(eph, astro, refcat: RefCat, start: dt.datetime, end: dt.datetime, frames: int, exposure_s: float,
                readout_s: float, fov_arcmin: float, mag_limit: float = 99.0, min_alt_deg: float = 25.0,
                detect_arcsec: float = 6.0) -> dict:
    if not 2 <= frames <= 10:
        raise ValueError(f"{frames} frames: seed 002's series are 2 to 10 frames")
    if exposure_s <= 0 or readout_s < 0 or fov_arcmin <= 0:
        raise ValueError("the exposure and field must be positive, the read-out not negative")
    if end <= start:
        raise ValueError("the night ends before it starts")
    lo, hi = eph.span_utc()
    start, end = max(start, lo), min(end, hi)
    step = dt.timedelta(seconds=exposure_s + readout_s)
    half = math.radians(fov_arcmin / 60) / 2
    slots: list[Slot] = []
    t = start
    while t + dt.timedelta(seconds=exposure_s) <= end:
        mid = t + dt.timedelta(seconds=exposure_s / 2)
        r, d, alt = _icrs_and_alt(eph, astro, mid)
        slots.append(Slot(t, mid, r, d, alt, len(refcat.near(r, d, half, mag_limit))))
        t += step
    if len(slots) < frames:
        raise ValueError(f"the night ({start:%H:%M}..{end:%H:%M} UTC) holds {len(slots)} exposures of "
                         f"{exposure_s:g} s, fewer than {frames}")
    # the object's rate (arcsec/h) over the night, from the first and last slot
    a, b = slots[0], slots[-1]
    hours = (b.mid - a.mid).total_seconds() / 3600 or 1.0
    rate = math.degrees(math.acos(min(1.0, math.sin(a.dec) * math.sin(b.dec) + math.cos(a.dec) * math.cos(b.dec)
                                      * math.cos(a.ra - b.ra)))) * 3600 / hours
    # frames spread so that the series shows the motion (gap in slots), up to an hour's span
    gap = 1
    need_s = detect_arcsec / rate * 3600 if rate > 0 else float("inf")
    while (frames - 1) * gap * step.total_seconds() < need_s and (frames - 1) * (
        gap + 1
    ) * step.total_seconds() <= 3600:
        gap += 1
    best = None
    for i in range(len(slots) - (frames - 1) * gap):
        s = [slots[i + k * gap] for k in range(frames)]
        if min(x.ref_stars for x in s) < 3 or min(x.alt_deg for x in s) < min_alt_deg:
            continue
        key = min(x.ref_stars for x in s)
        if best is None or key > best[0]:
            best = (key, s)
    span_s = (frames - 1) * gap * step.total_seconds()
    out = {"object": eph.table.name, "rate_arcsec_h": rate, "exposure_s": exposure_s, "readout_s": readout_s,
           "fov_arcmin": fov_arcmin, "slots": len(slots), "gap_slots": gap, "span_s": span_s,
           "motion_arcsec": rate * span_s / 3600, "detect_arcsec": detect_arcsec,
           "fields": [{"start": x.start.isoformat(), "alt_deg": x.alt_deg, "ref_stars": x.ref_stars} for x in slots]}
    if rate * span_s / 3600 < detect_arcsec:
        out["revisit_h"] = need_s / 3600
        out["revisit"] = (f"the object moves {rate:.1f}\"/h: a series within the hour shows "
                          f"{rate * span_s / 3600:.1f}\" of motion, less than {detect_arcsec:g}\"; revisit the field "
                          f"after {need_s / 3600:.1f} h" + (" (a day or more, as seed 002 says of slow objects)"
                                                             if need_s > 86400 / 2 else ""))
    else:
        out["revisit"] = "none needed: the series itself shows the motion (main-belt case: within one hour)"
    if best is None:
        out["series"] = []
        out["why"] = (f"no {frames} frames {gap} slot(s) apart with at least 3 reference stars each and the object "
                      f"above {min_alt_deg:g} deg")
        return out
    out["series"] = [{"start": x.start.isoformat(), "mid": x.mid.isoformat(), "ra_deg": math.degrees(x.ra) % 360,
                      "dec_deg": math.degrees(x.dec), "alt_deg": x.alt_deg, "ref_stars": x.ref_stars}
                     for x in best[1]]
    out["poorest_field_stars"] = best[0]
    return out
