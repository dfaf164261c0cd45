"""The mount as an INDI telescope device, with the names and meanings of INDI's telescope and
guider base classes (libindi inditelescope.cpp, indiguiderinterface.cpp) and skyaxis's own
vectors (docs/indi.md lists them).

No logic of its own: every value comes from the domain's published state (``refresh``), every
client write is a call of the domain (``handle``), refused with the domain's own reason - the
vector goes Alert with it, as Alpaca answers with the same text. What a coordinate write means
(ON_COORD_SET: track, slew or sync) and the chosen slew rate are the INDI protocol's state, kept
here as INDI drivers keep them.
"""

from __future__ import annotations

import math

import regmap as R
from version import VERSION

from host.indi.device import IndiDevice, base_vectors
from host.indi.vectors import ALERT, BUSY, IDLE, OK, lights, numbers, switches, texts
from host.mount import errors as E
from host.mount.sky import PIER_EAST, PIER_WEST
from host.units import DRIVE_RATES, SIDEREAL_ARCSEC_S, SIDEREAL_PER_SOLAR

OWNER = "indi"
MAIN, MOTION, SITE, GUIDE, STATUS, OPTIONS = "Main Control", "Motion Control", "Site Management", "Guide", \
    "Status", "Options"
PEC_TAB, POINTING_TAB, LIMITS_TAB = "PEC", "Pointing Model", "Limits"
TRACK_MODES = (("TRACK_SIDEREAL", "Sidereal", 0), ("TRACK_SOLAR", "Solar", 2), ("TRACK_LUNAR", "Lunar", 1),
               ("TRACK_KING", "King", 3), ("TRACK_CUSTOM", "Custom", None))
# INDI's slew rates -> the rate of a motion key (deg/s from the mount) and the hand pad's rate
SLEW_RATES = (("SLEW_GUIDE", "Guide", "guide"), ("SLEW_CENTERING", "Centering", "centre"),
              ("SLEW_FIND", "Find", "centre"), ("SLEW_MAX", "Max", "slew"))
DRIVER_INTERFACE = 1 | 4           # INDI::BaseDevice TELESCOPE_INTERFACE | GUIDER_INTERFACE


def _vectors() -> dict:
    vs = base_vectors() + [
        numbers("EQUATORIAL_EOD_COORD", "Eq. Coordinates", MAIN, "rw",
                (("RA", "RA (hh:mm:ss)", 0.0, "%010.6m", 0, 24, 0),
                 ("DEC", "DEC (dd:mm:ss)", 0.0, "%010.6m", -90, 90, 0))),
        switches("ON_COORD_SET", "On Set", MAIN, "rw", (("TRACK", "Track"), ("SLEW", "Slew"), ("SYNC", "Sync")),
                 on="TRACK"),
        numbers("TARGET_EOD_COORD", "Slew Target", MOTION, "ro",
                (("RA", "RA (hh:mm:ss)", 0.0, "%010.6m", 0, 24, 0),
                 ("DEC", "DEC (dd:mm:ss)", 0.0, "%010.6m", -90, 90, 0))),
        numbers("HORIZONTAL_COORD", "Horizontal Coordinates", MAIN, "rw",
                (("AZ", "Az D:M:S", 0.0, "%010.6m", 0, 360, 0), ("ALT", "Alt  D:M:S", 0.0, "%010.6m", -90, 90, 0))),
        switches("TELESCOPE_ABORT_MOTION", "Abort Motion", MAIN, "rw", (("ABORT", "Abort"),), rule="AtMostOne"),
        switches("TELESCOPE_TRACK_STATE", "Tracking", MAIN, "rw", (("TRACK_ON", "On"), ("TRACK_OFF", "Off")),
                 on="TRACK_OFF"),
        switches("TELESCOPE_TRACK_MODE", "Track Mode", MAIN, "rw", [(n, lab) for n, lab, _ in TRACK_MODES],
                 on="TRACK_SIDEREAL"),
        numbers("TELESCOPE_TRACK_RATE", "Track Rates", MAIN, "rw",
                (("TRACK_RATE_RA", "RA (arcsecs/s)", SIDEREAL_ARCSEC_S, "%.6f", -16384.0, 16384.0, 0.000001),
                 ("TRACK_RATE_DE", "DE (arcsecs/s)", 0.0, "%.6f", -16384.0, 16384.0, 0.000001))),
        switches("TELESCOPE_MOTION_NS", "Motion N/S", MOTION, "rw",
                 (("MOTION_NORTH", "North"), ("MOTION_SOUTH", "South")),
                 rule="AtMostOne"),
        switches("TELESCOPE_MOTION_WE", "Motion W/E", MOTION, "rw", (("MOTION_WEST", "West"), ("MOTION_EAST", "East")),
                 rule="AtMostOne"),
        switches("TELESCOPE_SLEW_RATE", "Slew Rate", MOTION, "rw", [(n, lab) for n, lab, _ in SLEW_RATES],
                 on="SLEW_CENTERING"),
        numbers("TELESCOPE_TIMED_GUIDE_NS", "Guide N/S", GUIDE, "rw",
                (("TIMED_GUIDE_N", "North (ms)", 0.0, "%.f", 0, 60000, 100),
                 ("TIMED_GUIDE_S", "South (ms)", 0.0, "%.f", 0, 60000, 100))),
        numbers("TELESCOPE_TIMED_GUIDE_WE", "Guide E/W", GUIDE, "rw",
                (("TIMED_GUIDE_W", "West (ms)", 0.0, "%.f", 0, 60000, 100),
                 ("TIMED_GUIDE_E", "East (ms)", 0.0, "%.f", 0, 60000, 100))),
        numbers("GUIDE_RATE", "Guiding Rate", MOTION, "rw",
                (("GUIDE_RATE_WE", "W/E Rate", 0.5, "%.2f", 0, 1, 0.1),
                 ("GUIDE_RATE_NS", "N/E Rate", 0.5, "%.2f", 0, 1, 0.1))),
        switches("TELESCOPE_PARK", "Parking", MAIN, "rw", (("PARK", "Park(ed)"), ("UNPARK", "UnPark(ed)"))),
        switches("TELESCOPE_PARK_OPTION", "Park Options", SITE, "rw",
                 (("PARK_CURRENT", "Current"), ("PARK_DEFAULT", "Default"), ("PARK_WRITE_DATA", "Write Data"),
                  ("PARK_PURGE_DATA", "Purge Data")), rule="AtMostOne"),
        switches("TELESCOPE_HOME", "Home", MAIN, "rw", (("FIND", "Find"),), rule="AtMostOne"),
        switches("PEC", "PEC Playback", MOTION, "rw", (("PEC OFF", "PEC OFF"), ("PEC ON", "PEC ON")), on="PEC OFF"),
        switches("TELESCOPE_PIER_SIDE", "Pier Side", MAIN, "ro", (("PIER_WEST", "West (pointing east)"),
                                                                  ("PIER_EAST", "East (pointing west)"))),
        switches("TELESCOPE_MOUNT_TYPE", "Mount Type", MOTION, "ro", (("ALTAZ", "ALTAZ"), ("EQ_GEM", "GEM"))),
        texts("TIME_UTC", "UTC", SITE, "rw", (("UTC", "UTC Time"), ("OFFSET", "UTC Offset"))),
        numbers("GEOGRAPHIC_COORD", "Scope Location", SITE, "rw",
                (("LAT", "Lat (dd:mm:ss.s)", 0.0, "%012.8m", -90, 90, 0),
                 ("LONG", "Lon (dd:mm:ss.s)", 0.0, "%012.8m", 0, 360, 0),
                 ("ELEV", "Elevation (m)", 0.0, "%g", -200, 10000, 0))),
        numbers("TELESCOPE_INFO", "Scope Properties", OPTIONS, "rw",
                (("TELESCOPE_APERTURE", "Aperture (mm)", 500.0, "%g", 10, 5000, 0),
                 ("TELESCOPE_FOCAL_LENGTH", "Focal Length (mm)", 6520.0, "%g", 10, 100000, 0),
                 ("GUIDER_APERTURE", "Guider Aperture (mm)", 60.0, "%g", 10, 5000, 0),
                 ("GUIDER_FOCAL_LENGTH", "Guider Focal Length (mm)", 240.0, "%g", 10, 100000, 0))),
        # skyaxis's own: what the board and the link say, and what only skyaxis does
        lights("SKYAXIS_HEALTH", "Health", STATUS, (("LINK", "Board link"), ("FAULTS", "Faults"),
                                                     ("ESTOP", "Emergency stop"), ("NEEDS", "Ready"))),
        texts("SKYAXIS_STATUS", "Status", STATUS, "ro",
              (("LINK", "Link"), ("MOVING", "Moving"), ("FAULTS", "Faults"), ("NEEDS", "Needs"),
               ("PAD", "Hand pad"), ("INPUTS", "Last refused press"), ("TIME_OFFSET_MS", "Board clock offset (ms)"))),
        switches("SKYAXIS_CLEAR", "Clear E-stop/faults", STATUS, "rw", (("CLEAR", "Clear"),), rule="AtMostOne"),
        switches("SKYAXIS_PAD_RATE", "Hand pad rate", MOTION, "rw",
                 [(n.upper(), n) for n in R.PAD_RATE_NAMES]),
        # periodic-error correction beyond INDI's PEC playback switch (docs/pec.md)
        switches("SKYAXIS_PEC", "PEC record/learn", PEC_TAB, "rw",
                 (("RECORD_START", "Record"), ("RECORD_STOP", "Stop recording"), ("LEARN", "Learn and play"),
                  ("CLEAR", "Clear model")), rule="AtMostOne"),
        texts("SKYAXIS_PEC_STATUS", "PEC", PEC_TAB, "ro",
              (("RECORDING", "Recording"), ("SAMPLES", "Record samples"), ("SPAN_S", "Record span (s)"),
               ("MODEL", "Model"), ("LEARNED", "Last learned (arcsec RMS in -> out)"))),
        # the pointing model (docs/pointing.md): every Sync adds a point in model mode
        texts("SKYAXIS_POINTING", "Pointing model", POINTING_TAB, "ro",
              (("POINTS", "Sync points"), ("RMS", "Fit RMS (arcsec)"), ("TERMS", "Fitted terms"),
               ("NEEDS_REZERO", "Needs a re-zeroing Sync"))),
        texts("SKYAXIS_POINTING_TERMS", "Terms to fit", POINTING_TAB, "rw", (("TERMS", "Terms (comma separated)"),)),
        switches("SKYAXIS_SYNC_MODE", "A Sync", POINTING_TAB, "rw",
                 (("MODEL", "adds a model point"), ("ZERO", "re-zeroes the board")), on="MODEL"),
        switches("SKYAXIS_POINTING_CLEAR", "Clear the model", POINTING_TAB, "rw", (("CLEAR", "Clear"),),
                 rule="AtMostOne"),
        # the limits in force (set by the bridge's options or TOML file: docs/limits.md)
        texts("SKYAXIS_LIMITS", "Limits", LIMITS_TAB, "ro",
              (("MIN_ALT", "Minimum altitude (deg)"), ("MAX_ALT", "Overhead limit (deg)"),
               ("MERIDIAN_PAST", "Past the meridian (deg of HA)"), ("MERIDIAN_BEFORE",
                                                                    "Before the meridian (deg of HA)"),
               ("HORIZON", "Horizon profile"), ("LATCHED", "Tracking stopped at"))),
    ]
    return {v.name: v for v in vs}


def _limit_text(x) -> str:
    return "none" if x is None else f"{x:g}"


def _park_position(altaz: bool):
    """INDI's TELESCOPE_PARK_POSITION as its PARK_HA_DEC (German) or PARK_AZ_ALT (alt-az) type."""
    if altaz:
        members = (("PARK_AZ", "AZ D:M:S", 0.0, "%10.6m", 0, 360, 0),
                   ("PARK_ALT", "Alt  D:M:S", 0.0, "%10.6m", -90, 90, 0))
    else:
        members = (("PARK_HA", "HA (hh:mm:ss)", 0.0, "%010.6m", -12, 12, 0),
                   ("PARK_DEC", "DEC (dd:mm:ss)", 0.0, "%010.6m", -90, 90, 0))
    return numbers("TELESCOPE_PARK_POSITION", "Park Position", SITE, "rw", members)


class IndiTelescope(IndiDevice):
    def __init__(self, mount, name: str = "skyaxis"):
        super().__init__()
        self.m = mount
        self.name = name
        self.v = _vectors()
        self.v["DRIVER_INFO"].set(DRIVER_NAME="skyaxis", DRIVER_EXEC="skyaxis-bridge", DRIVER_VERSION=VERSION,
                                  DRIVER_INTERFACE=str(DRIVER_INTERFACE))
        self.v["TELESCOPE_MOUNT_TYPE"].select("ALTAZ" if mount.altaz else "EQ_GEM")
        pp = _park_position(mount.altaz)
        self.v[pp.name] = pp

    # ---- from the published state ----

    def refresh(self, now_s: float) -> None:
        v, m = self.v, self.m
        try:
            st = m.state()
        except E.MountError as e:          # not connected, or the board unreachable: say so
            v["CONNECTION"].select("CONNECT" if m.connected else "DISCONNECT")
            v["CONNECTION"].state = OK if not m.connected else ALERT
            v["EQUATORIAL_EOD_COORD"].state = ALERT if m.connected else IDLE
            v["SKYAXIS_STATUS"].set(ALERT if m.connected else IDLE, LINK=str(e))
            v["SKYAXIS_HEALTH"].set(ALERT if m.connected else IDLE, LINK=ALERT if m.connected else IDLE)
            return
        pt = st.pointing
        v["CONNECTION"].select("CONNECT")
        v["CONNECTION"].state = OK
        goto = st.intent is not None and st.intent.get("kind") in ("goto", "altaz-goto")
        eq = v["EQUATORIAL_EOD_COORD"]
        eq.set(RA=math.degrees(pt.ra_app) / 15 % 24, DEC=math.degrees(pt.dec_app))
        eq.state = self._state(eq.name, BUSY if st.slewing else OK, st)
        hz = v["HORIZONTAL_COORD"]
        hz.set(AZ=math.degrees(pt.az) % 360, ALT=math.degrees(pt.alt))
        hz.state = self._state(hz.name, BUSY if st.slewing and goto else OK, st)
        if st.target[0] is not None:
            v["TARGET_EOD_COORD"].set(OK, RA=st.target[0], DEC=st.target[1])
        ts = v["TELESCOPE_TRACK_STATE"]
        ts.select("TRACK_ON" if st.tracking else "TRACK_OFF")
        ts.state = self._state(ts.name, BUSY if st.tracking else IDLE, st)
        custom = st.ra_rate != 0.0 or st.dec_rate != 0.0
        v["TELESCOPE_TRACK_MODE"].select("TRACK_CUSTOM" if custom else
                                         next(n for n, _, r in TRACK_MODES if r == st.tracking_rate))
        v["TELESCOPE_TRACK_MODE"].state = self._state("TELESCOPE_TRACK_MODE", OK, st)
        base = DRIVE_RATES[st.tracking_rate]
        v["TELESCOPE_TRACK_RATE"].set(self._state("TELESCOPE_TRACK_RATE", OK, st),
                                      TRACK_RATE_RA=base + st.ra_rate * 15 * SIDEREAL_PER_SOLAR,
                                      TRACK_RATE_DE=st.dec_rate)
        for name, axis in (("TELESCOPE_MOTION_WE", 0), ("TELESCOPE_MOTION_NS", 1)):
            mv = v[name]
            moving = st.move_rates_deg_s[axis] != 0.0
            if not moving:
                mv.select(None)
            mv.state = self._state(name, BUSY if moving else IDLE, st)
        # a written pulse is Busy until the domain knows it ended (acknowledged pulses run their
        # whole duration; then the first status dated past their end: host/mount/pulse_guiding.py)
        self.guide_vectors_done(m.is_pulse_guiding())
        v["GUIDE_RATE"].set(self._state("GUIDE_RATE", OK, st),
                            GUIDE_RATE_WE=st.guide_rate_ra_deg_s * 3600 / SIDEREAL_ARCSEC_S,
                            GUIDE_RATE_NS=st.guide_rate_dec_deg_s * 3600 / SIDEREAL_ARCSEC_S)
        pk = v["TELESCOPE_PARK"]
        parking = st.intent is not None and st.intent.get("kind") == "park"
        pk.select("PARK" if st.at_park else "UNPARK")
        pk.state = self._state(pk.name, BUSY if parking else OK, st)
        home = v["TELESCOPE_HOME"]
        homing = st.intent is not None and st.intent.get("kind") == "home"
        home.select("FIND" if homing else None)
        home.state = self._state(home.name, BUSY if homing else (OK if st.at_home else IDLE), st)
        pec = v["PEC"]
        pec.select("PEC ON" if st.status.ra.pec_playing else "PEC OFF")
        pec.state = self._state(pec.name, OK if st.status.ra.pec_playing else IDLE, st)
        side = {PIER_WEST: "PIER_WEST", PIER_EAST: "PIER_EAST"}.get(st.pier_side)
        v["TELESCOPE_PIER_SIDE"].select(side)
        v["TELESCOPE_PIER_SIDE"].state = OK if side else IDLE
        site = m.astro.site
        v["GEOGRAPHIC_COORD"].set(self._state("GEOGRAPHIC_COORD", OK, st), LAT=site.latitude_deg,
                                  LONG=site.longitude_deg % 360, ELEV=site.elevation_m)
        if st.when is not None:
            v["TIME_UTC"].set(self._state("TIME_UTC", OK, st),
                              UTC=st.when.replace(tzinfo=None).isoformat(timespec="seconds"),
                              OFFSET="0")
        faults = "; ".join(st.faults)
        s = st.status
        v["SKYAXIS_STATUS"].set(ALERT if faults else (BUSY if st.needs else OK), LINK=st.link, MOVING=st.moving,
                                FAULTS=faults, NEEDS=st.needs or "",
                                PAD=st.pad_rate + (", moving" if st.pad_moving else ""), INPUTS=st.inputs_note,
                                TIME_OFFSET_MS="" if st.time_offset_ms is None else f"{st.time_offset_ms:+.2f}")
        v["SKYAXIS_HEALTH"].set(ALERT if faults else OK, LINK={"ok": OK, "degraded": BUSY}.get(st.link, ALERT),
                                FAULTS=ALERT if faults else OK, ESTOP=ALERT if s.estop or s.estop_open else OK,
                                NEEDS=BUSY if st.needs else OK)
        pr = v["SKYAXIS_PAD_RATE"]
        pr.select(st.pad_rate.upper() if st.pad_rate else None)
        pr.state = self._state(pr.name, OK, st)
        v["SKYAXIS_CLEAR"].state = self._state("SKYAXIS_CLEAR", IDLE, st)
        self._refresh_extras(st)

    def _refresh_extras(self, st) -> None:
        """Park position, PEC, the pointing model and the limits, from the published state."""
        v = self.v
        pp, pos = v["TELESCOPE_PARK_POSITION"], st.park_position
        if pos is None:
            pp.state = self._state(pp.name, IDLE, st)
        elif self.m.altaz:
            pp.set(self._state(pp.name, OK, st), PARK_AZ=pos["az_deg"], PARK_ALT=pos["alt_deg"])
        else:
            pp.set(self._state(pp.name, OK, st), PARK_HA=pos["ha_h"], PARK_DEC=pos["dec_deg"])
        v["TELESCOPE_PARK_OPTION"].state = self._state("TELESCOPE_PARK_OPTION", IDLE, st)
        pec = st.pec
        if pec:
            learned = ("" if pec["learned_rms_in_arcsec"] is None else
                       f"{pec['learned_rms_in_arcsec']:.2f} -> {pec['learned_rms_out_arcsec']:.2f}")
            model = f"{pec['components']} components" if pec["model"] else "none"
            v["SKYAXIS_PEC_STATUS"].set(BUSY if pec["recording"] else OK,
                                        RECORDING="yes" if pec["recording"] else "no",
                                        SAMPLES=str(pec["record_samples"]), SPAN_S=f"{pec['record_span_s']:.0f}",
                                        MODEL=model + (", playing" if pec["playing"] else ""), LEARNED=learned)
            sp = v["SKYAXIS_PEC"]
            sp.select("RECORD_START" if pec["recording"] else None)
            sp.state = self._state(sp.name, BUSY if pec["recording"] else IDLE, st)
        pm = st.pointing_model
        v["SKYAXIS_POINTING"].set(OK, POINTS=str(pm["points"]),
                                  RMS="" if pm["rms_arcsec"] is None else f"{pm['rms_arcsec']:.2f}",
                                  TERMS=",".join(pm["terms"]), NEEDS_REZERO="yes" if pm["needs_rezero"] else "no")
        terms = v["SKYAXIS_POINTING_TERMS"]
        terms.set(self._state(terms.name, OK, st), TERMS=",".join(pm["requested_terms"]))
        sm = v["SKYAXIS_SYNC_MODE"]
        sm.select(pm["sync_mode"].upper())
        sm.state = self._state(sm.name, OK, st)
        v["SKYAXIS_POINTING_CLEAR"].state = self._state("SKYAXIS_POINTING_CLEAR", IDLE, st)
        lim = st.limits
        if lim:
            fmt = _limit_text
            v["SKYAXIS_LIMITS"].set(ALERT if lim["latched"] else OK, MIN_ALT=fmt(lim["min_alt_deg"]),
                                    MAX_ALT=fmt(lim["max_alt_deg"]), MERIDIAN_PAST=fmt(lim["meridian_past_deg"]),
                                    MERIDIAN_BEFORE=fmt(lim["meridian_before_deg"]),
                                    HORIZON=lim["horizon"] or "none", LATCHED=lim["latched"] or "")

    def _state(self, name: str, state: str, st) -> str:
        """A refusal's Alert stays until the next accepted write of that vector."""
        return self.alert_state(name, state)

    # ---- a client's write: one domain call ----

    def _connection(self, vec, values):
        what = self._one_of(vec, values)
        if what == "CONNECT":
            self.m.connect()
        elif what == "DISCONNECT":
            return "the bridge keeps the board connected for its other clients (Alpaca, LX200, EPICS)"
        return None

    def _equatorial_eod_coord(self, vec, values):
        ra = self._num(vec, values, "RA")
        dec = self._num(vec, values, "DEC")
        if not (0 <= ra < 24 and -90 <= dec <= 90):
            raise E.InvalidValue(f"RA {ra} h must be 0..24 and DEC {dec} deg -90..90")
        mode = (self.v["ON_COORD_SET"].on() or ["TRACK"])[0]
        m = self.m
        if mode == "SYNC":
            m.sync_to_apparent(ra, dec)
            return f"synced on RA {ra:.5f} h, Dec {dec:+.4f} deg"
        m.check_apparent_target(ra, dec)
        # an RA/Dec slew onto the moving sky is a tracking slew here (a goto brakes onto the target
        # as it moves, seed 000 §3): SLEW as TRACK; HORIZONTAL_COORD goes to a fixed place
        m.set_tracking(True, owner=OWNER)
        m.slew_to_apparent(ra, dec, owner=OWNER)
        return f"slewing to RA {ra:.5f} h, Dec {dec:+.4f} deg" + ("" if mode == "TRACK" else ", tracking there")

    def _on_coord_set(self, vec, values):
        self._select(vec, values)
        return None

    def _horizontal_coord(self, vec, values):
        az = self._num(vec, values, "AZ") % 360
        alt = self._num(vec, values, "ALT")
        self.m.slew_to_altaz(az, alt, owner=OWNER)
        return f"slewing to Az {az:.4f}, Alt {alt:.4f} deg"

    def _telescope_abort_motion(self, vec, values):
        if self._one_of(vec, values) == "ABORT":
            m = self.m
            for axis, rate in enumerate(m.state().move_rates_deg_s):
                if rate:
                    m.move_axis(axis, 0.0, owner=OWNER)
            m.abort_slew()
            return "motion aborted"
        return None

    def _telescope_track_state(self, vec, values):
        what = self._one_of(vec, values)
        if what is not None:
            self.m.set_tracking(what == "TRACK_ON", owner=OWNER)
        return None

    def _telescope_track_mode(self, vec, values):
        what = self._one_of(vec, values)
        m = self.m
        for n, _, rate in TRACK_MODES:
            if n == what and rate is not None:
                m.set_ra_rate(0.0)
                m.set_dec_rate(0.0)
                m.set_tracking_rate(rate)
            elif n == what:
                r = self.v["TELESCOPE_TRACK_RATE"]
                self._custom(r.member("TRACK_RATE_RA").value, r.member("TRACK_RATE_DE").value)
        return None

    def _telescope_track_rate(self, vec, values):
        self._custom(self._num(vec, values, "TRACK_RATE_RA"), self._num(vec, values, "TRACK_RATE_DE"))
        return None

    def _custom(self, ra_arcsec_s: float, de_arcsec_s: float) -> None:
        """TRACK_CUSTOM: INDI's RA rate in arcsec/s (sidereal 15.041), the domain's in s of RA per
        sidereal s on top of sidereal (ASCOM's RightAscensionRate)."""
        m = self.m
        m.set_tracking_rate(0)
        m.set_ra_rate((ra_arcsec_s - SIDEREAL_ARCSEC_S) / 15 / SIDEREAL_PER_SOLAR)
        m.set_dec_rate(de_arcsec_s)

    def _motion(self, vec, values, axis: int, plus: str, minus: str):
        on = self._switch_on(vec, values)
        if len(on) > 1:
            raise E.InvalidValue(f"{vec.name}: {plus} or {minus}, not both")
        m = self.m
        if not on:
            vec.select(None)
            m.move_axis(axis, 0.0, owner=OWNER)
            return None
        sign = 1 if on[0] == plus else -1
        if axis == 1 and m.state().pier_side == PIER_WEST:
            sign = -sign                        # flipped: sky north is Dec-axis minus
        m.move_axis(axis, sign * self._rate_deg_s(), owner=OWNER)
        vec.select(on[0])
        return None

    def _rate_deg_s(self) -> float:
        m = self.m
        which = (self.v["TELESCOPE_SLEW_RATE"].on() or ["SLEW_CENTERING"])[0]
        vmax = m.max_rate_deg_s()
        return {"SLEW_GUIDE": m.state().guide_rate_ra_deg_s, "SLEW_CENTERING": 8 * SIDEREAL_ARCSEC_S / 3600,
                "SLEW_FIND": min(0.25, vmax), "SLEW_MAX": vmax}[which]

    def _telescope_motion_ns(self, vec, values):
        return self._motion(vec, values, 1, "MOTION_NORTH", "MOTION_SOUTH")

    def _telescope_motion_we(self, vec, values):
        return self._motion(vec, values, 0, "MOTION_WEST", "MOTION_EAST")

    def _telescope_slew_rate(self, vec, values):
        what = self._select(vec, values)
        if what is not None:
            self.m.set_pad_rate(dict((n, p) for n, _, p in SLEW_RATES)[what])   # the hand pad's too
        return None

    def pulse(self, direction: int, duration_ms: int) -> None:
        self.m.pulse_guide(direction, duration_ms)

    def _guide_rate(self, vec, values):
        for member, axis in (("GUIDE_RATE_WE", 0), ("GUIDE_RATE_NS", 1)):
            if member in values:
                x = self._num(vec, values, member)
                if not 0 < x <= 1:
                    raise E.InvalidValue(f"{member} {x}: 0..1 x sidereal")
                self.m.set_guide_rate(axis, x * SIDEREAL_ARCSEC_S / 3600)
        return None

    def _telescope_park(self, vec, values):
        what = self._one_of(vec, values)
        if what == "PARK":
            self.m.park(owner=OWNER)
        elif what == "UNPARK":
            self.m.unpark(owner=OWNER)
        return None

    def _telescope_park_option(self, vec, values):
        what = self._one_of(vec, values)
        vec.select(None)
        if what == "PARK_CURRENT":
            self.m.set_park()
            return "the present position is the park position"
        if what in ("PARK_DEFAULT", "PARK_PURGE_DATA"):
            self.m.default_park()
            return "the park position is the board's own again (the middle of each axis's travel)"
        if what == "PARK_WRITE_DATA":
            return "the park position is kept in the bridge's state file at every change"
        return None

    def _telescope_park_position(self, vec, values):
        if self.m.altaz:
            pos = self.m.set_park_at(az_deg=self._num(vec, values, "PARK_AZ") % 360,
                                     alt_deg=self._num(vec, values, "PARK_ALT"))
            return f"park position Az {pos['az_deg']:.4f}, Alt {pos['alt_deg']:.4f} deg"
        pos = self.m.set_park_at(ha_h=self._num(vec, values, "PARK_HA"), dec_deg=self._num(vec, values, "PARK_DEC"))
        return f"park position HA {pos['ha_h']:+.5f} h, Dec {pos['dec_deg']:+.4f} deg"

    def _skyaxis_pec(self, vec, values):
        """Record the guide corrections, learn a model from them (then it plays), clear it."""
        what = self._one_of(vec, values)
        pec = self.m.pec
        op = {"RECORD_START": (pec.record, True), "RECORD_STOP": (pec.record, False), "LEARN": (pec.learn,),
              "CLEAR": (pec.clear,)}.get(what)
        if op is None:
            return None
        r = self.m.call(*op)
        if what == "LEARN":
            ll = r.get("last_learned") or {}
            return f"learned: {ll.get('rms_in_arcsec', 0):.2f} -> {ll.get('rms_out_arcsec', 0):.2f} arcsec RMS; playing"
        return {"RECORD_START": "recording the guide corrections (guide for several worm periods)",
                "RECORD_STOP": "recording stopped", "CLEAR": "PEC model cleared"}[what]

    def _skyaxis_pointing_terms(self, vec, values):
        text = values.get("TERMS", "")
        names = text.replace(",", " ").split()
        if not names:
            raise E.InvalidValue("SKYAXIS_POINTING_TERMS: name the terms to fit (e.g. IH,ID,CH,NP,MA,ME)")
        self.m.call(self.m.pstate.set_terms_checked, names)
        return None

    def _skyaxis_sync_mode(self, vec, values):
        what = self._one_of(vec, values)
        if what is not None:
            self.m.call(self.m.pstate.set_sync_mode, what.lower())
        return None

    def _skyaxis_pointing_clear(self, vec, values):
        vec.select(None)
        if self._one_of(vec, values) == "CLEAR":
            self.m.call(self.m.pstate.clear)
            return "pointing model and its points cleared"
        return None

    def _telescope_home(self, vec, values):
        if self._one_of(vec, values) == "FIND":
            self.m.find_home(owner=OWNER)
        return None

    def _pec(self, vec, values):
        """PEC playback of the learned model (docs/pec.md; recording and learning: Alpaca's
        skyaxis:pec.* actions or python -m host.tools pec)."""
        what = self._one_of(vec, values)
        if what is not None:
            self.m.call(self.m.pec.set_play, what == "PEC ON")
        return None

    def _time_utc(self, vec, values):
        # the bridge keeps the board's clock from its own (measured, docs/time-and-coordinates.md)
        return "the mount's time comes from the bridge's clock (its offset is measured); not changed"

    def _geographic_coord(self, vec, values):
        lat = self._num(vec, values, "LAT")
        lon = self._num(vec, values, "LONG")
        elev = self._num(vec, values, "ELEV")
        lon = (lon + 180) % 360 - 180
        self.m.set_site(latitude_deg=lat, longitude_deg=lon, elevation_m=elev)
        return None

    def _telescope_info(self, vec, values):
        for k in values:
            x = self._num(vec, values, k)
            mm = vec.member(k)
            if not mm.lo <= x <= mm.hi:
                raise E.InvalidValue(f"{k} {x}: {mm.lo:g}..{mm.hi:g} mm")
            mm.value = x
        vec.state = OK
        return None

    def _skyaxis_clear(self, vec, values):
        if self._one_of(vec, values) == "CLEAR":
            self.m.clear_fault()
            st = self.m.state()
            return "cleared" + (f"; still: {st.needs}" if st.needs else "")
        return None

    def _skyaxis_pad_rate(self, vec, values):
        what = self._one_of(vec, values)
        if what is not None:
            self.m.set_pad_rate(what.lower())
        return None

