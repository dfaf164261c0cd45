"""One frame of the console's live view, built from what the bridge already knows.

Nothing here talks to the board: the status poller (``MountModel._poll_loop``, 10 Hz) keeps the
last status read and the UTC instant of its counters in ``mount.last_read``, and a frame is made
from that pair alone.  So the console's updates, however many pages watch, add no Modbus
transaction and never wait for the link's lock: guiding and polling go on at their own pace.
"""

from __future__ import annotations

import math
from typing import Optional

from axis import codes as C

from host.units import MAS_PER_RAD  # noqa: E402
_BUSY = (C.MODE_SLEWING, C.MODE_STOPPING)


def _axis(name: str, st, angle_rad: float) -> dict:
    arcsec_per_pulse = 1296000.0 / float(st.ppr)
    return {"name": name, "mode": st.mode_name, "reason": st.reason_name if st.reason else "",
            "angle_deg": math.degrees(angle_rad), "x": st.x, "xt": st.xt, "xd": st.xd,
            "error_arcsec": st.xd * arcsec_per_pulse,          # X_t - X: the following error
            "rate_hz": float(st.rate_hz), "guiding": st.guiding, "calibrated": st.calibrated,
            "limit_pos": st.limit_pos, "limit_neg": st.limit_neg, "drive_alarm": st.drive_alarm,
            "torque_nm": st.torque_mnm / 1000, "arcsec_per_pulse": arcsec_per_pulse}


def faults(mount, s) -> list[str]:
    """What an observer must see in red: latched faults and limits, drive alarms, a restart, the link's
    health when it is not ok (docs/link.md), a slew the board did not finish."""
    out = []
    names = ("azimuth", "altitude") if mount.altaz else ("RA", "Dec")
    for n, st in zip(names, (s.ra, s.dec)):
        if st.mode in (C.MODE_FAULT, C.MODE_LIMIT):
            out.append(f"{n} axis {st.mode_name}: {st.reason_name}")
        if st.drive_alarm:
            out.append(f"{n} drive alarm")
    if mount.limit_latched:
        out.append(f"tracking stopped at a limit: {mount.limit_latched}")
    if mount.recovering:
        out.append(f"recovering from a board restart ({mount.recovering})")
    h = mount.health
    if h.state != "ok":
        out.append(f"board link {h.state} since {h.since_utc}: {h.last_error} (the position shown is the last read)")
    if mount.interrupted:
        out.append(mount.interrupted)
    return out


def snapshot(mount, seq: int = 0) -> Optional[dict]:
    """The frame for the page, or None before the first status read (not connected yet)."""
    last = mount.last_read
    if last is None or mount.board is None:
        return {"seq": seq, "connected": False, "mount_type": "altaz" if mount.altaz else "german",
                "latitude_deg": mount.astro.site.latitude_deg}
    s, when = last
    pt = mount.pointing(s, when)
    lst = mount.astro.last_rad(when)
    names = ("az", "alt") if mount.altaz else ("ha", "dec")
    axes = [_axis(names[0], s.ra, pt.ha_axis), _axis(names[1], s.dec, pt.dec_axis)]
    modes = (s.ra.mode, s.dec.mode)
    target = mount.target
    pulses = [list(p) for p in list(mount.guide_log)[-20:]]
    eph = mount.ephemeris
    return {
        "seq": seq, "connected": True, "mount_type": "altaz" if mount.altaz else "german",
        "latitude_deg": mount.astro.site.latitude_deg, "longitude_deg": mount.astro.site.longitude_deg,
        "utc": when.isoformat(), "t": when.timestamp(),
        "ra_h": math.degrees(pt.ra_app) / 15 % 24, "dec_deg": math.degrees(pt.dec_app),
        "ha_h": (math.degrees(pt.ha) / 15 + 12) % 24 - 12, "obs_dec_deg": math.degrees(pt.dec),
        "az_deg": math.degrees(pt.az) % 360, "alt_deg": math.degrees(pt.alt),
        "pier_side": {0: "east", 1: "west"}.get(pt.side, "unknown"), "lst_h": math.degrees(lst) / 15 % 24,
        "axes": axes,
        "slewing": any(m in _BUSY for m in modes) or mount.goto_pending is not None or any(mount.moving),
        "tracking": s.ra.tracking, "parked": all(m == C.MODE_PARKED for m in modes), "at_home": mount.at_home,
        "tracking_rate": mount.tracking_rate,
        "target": None if target[0] is None else {"ra_h": target[0], "dec_deg": target[1]},
        "guide": {"ra_pulses": s.guide_ra, "dec_pulses": s.guide_dec,
                  "ra_arcsec": s.guide_ra * axes[0]["arcsec_per_pulse"],
                  "dec_arcsec": s.guide_dec * axes[1]["arcsec_per_pulse"],
                  "guiding": s.ra.guiding or s.dec.guiding,
                  "rate_ra_arcsec_s": mount.guide_rate_ra_deg_s * 3600,
                  "rate_dec_arcsec_s": mount.guide_rate_dec_deg_s * 3600, "recent": pulses},
        "pec_playing": s.ra.pec_playing,
        "time_offset_ms": mount.time_offset_ms, "time_uncertainty_ms": mount.time_uncertainty_ms,
        "moving_object": None if eph is None else eph.table.name,
        "faults": faults(mount, s), "board_restarts": mount.board_restarts,
    }


def ephemeris_path(mount, hours: float = 12.0, points: int = 97) -> dict:
    """The moving object being followed as [UTC s, RA h, Dec deg] (topocentric apparent) from
    `hours` before to `hours` after now, clipped to its table; {"object": None} when none."""
    import datetime as dt
    eph = mount.ephemeris
    if eph is None:
        return {"object": None, "path": []}
    t0, t1 = eph.span_utc()
    now = mount.clock.now()
    a, b = max(t0, now - dt.timedelta(hours=hours)), min(t1, now + dt.timedelta(hours=hours))
    path = []
    for k in range(points):
        when = a + (b - a) * (k / (points - 1))
        try:
            ra, dec = eph.apparent(when, mount.astro.site)
        except ValueError:
            continue
        path.append([when.timestamp(), math.degrees(ra) / 15 % 24, math.degrees(dec)])
    return {"object": eph.table.name, "path": path}
