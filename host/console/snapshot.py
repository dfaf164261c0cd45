"""One frame of the console's live view, built from the mount's published state.

Nothing here talks to the board or computes the mount's state: the status poller (10 Hz)
publishes a board-dated ``MountState`` after every read (host/mount/state.py) and a frame is made
from the newest one alone - the same slewing, parked, pier side and faults every other face
reports. So the console's updates, however many pages watch, add no Modbus transaction and never
wait for the link or the domain's lock: guiding and polling go on at their own pace.
"""

from __future__ import annotations

import math

from host.mount import errors as E


def _axis(name: str, st, angle_rad: float) -> dict:
    arcsec_per_pulse = 1296000.0 / float(st.ppr)
    return {"name": name, "mode": st.mode_name, "reason": st.reason_name if st.reason else "",
            "angle_deg": math.degrees(angle_rad), "x": st.x, "xt": st.xt, "xd": st.xd,
            "error_arcsec": st.xd * arcsec_per_pulse,          # X_t - X: the following error
            "rate_hz": float(st.rate_hz), "guiding": st.guiding, "calibrated": st.calibrated,
            "limit_pos": st.limit_pos, "limit_neg": st.limit_neg, "drive_alarm": st.drive_alarm,
            "torque_nm": st.torque_mnm / 1000, "arcsec_per_pulse": arcsec_per_pulse}


def snapshot(mount, seq: int = 0) -> dict | None:
    """The frame for the page (not connected, or the link down: what is known, with why)."""
    site = mount.astro.site
    head = {"seq": seq, "mount_type": "altaz" if mount.altaz else "german", "latitude_deg": site.latitude_deg}
    try:
        st = mount.state(max_age_s=float("inf"))    # the last state, whatever its age (shown with it)
    except E.MountError:
        return dict(head, connected=False)
    s, when, pt = st.status, st.when, st.pointing
    lst = mount.astro.last_rad(when)
    names = ("az", "alt") if mount.altaz else ("ha", "dec")
    axes = [_axis(names[0], s.ra, pt.ha_axis), _axis(names[1], s.dec, pt.dec_axis)]
    target = st.target
    pulses = [list(p) for p in list(mount.guiding.log)[-20:]]
    return dict(head, **{
        "connected": True, "longitude_deg": site.longitude_deg,
        "utc": when.isoformat(), "t": when.timestamp(),
        "age_s": round(st.age_s(mount.clock.monotonic()), 3),
        "ra_h": math.degrees(pt.ra_app) / 15 % 24, "dec_deg": math.degrees(pt.dec_app),
        "ha_h": (math.degrees(pt.ha) / 15 + 12) % 24 - 12, "obs_dec_deg": math.degrees(pt.dec),
        "az_deg": math.degrees(pt.az) % 360, "alt_deg": math.degrees(pt.alt),
        "pier_side": {0: "east", 1: "west"}.get(st.pier_side, "unknown"), "lst_h": math.degrees(lst) / 15 % 24,
        "axes": axes,
        "slewing": st.slewing, "moving": st.moving,
        "tracking": st.tracking, "parked": st.at_park, "at_home": st.at_home,
        "tracking_rate": st.tracking_rate,
        "target": None if target[0] is None else {"ra_h": target[0], "dec_deg": target[1]},
        "guide": {"ra_pulses": s.guide_ra, "dec_pulses": s.guide_dec,
                  "ra_arcsec": s.guide_ra * axes[0]["arcsec_per_pulse"],
                  "dec_arcsec": s.guide_dec * axes[1]["arcsec_per_pulse"],
                  "guiding": any(st.guiding),
                  "rate_ra_arcsec_s": st.guide_rate_ra_deg_s * 3600,
                  "rate_dec_arcsec_s": st.guide_rate_dec_deg_s * 3600, "recent": pulses},
        "pec_playing": s.ra.pec_playing,
        "time_offset_ms": st.time_offset_ms, "time_uncertainty_ms": st.time_uncertainty_ms,
        "hand_pad": {"rate": st.pad_rate, "moving": st.pad_moving, "st4_guiding": st.st4_guiding,
                     "last_refusal": st.inputs_note},
        "moving_object": st.moving_object, "link": st.link, "needs": st.needs,
        "faults": list(st.faults) + ([st.needs] if st.needs else []), "board_restarts": st.restarts,
    })


def ephemeris_path(mount, hours: float = 12.0, points: int = 97) -> dict:
    """The moving object being followed as [UTC s, RA h, Dec deg] (topocentric apparent) from
    `hours` before to `hours` after now, clipped to its table; {"object": None} when none."""
    import datetime as dt
    eph = mount.rates.ephemeris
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
