"""LX200 protocol face on the shared mount model (Meade LX200 command set, as INDI,
Stellarium and SkySafari speak it).

Two layers, kept apart:

* ``Framer`` turns a byte stream into protocol items: the ACK byte 0x06, or the
  text of one ``:…#`` command.  It knows nothing of the mount.  Noise between
  commands is dropped, binary bytes abandon the command they interrupt, and a
  command longer than ``MAX_CMD`` characters is discarded up to its '#', so no
  input can make it grow or stall.
* ``Lx200Session`` dispatches each command through the table ``COMMANDS``
  (built by the ``@cmd`` decorator; ``docs/lx200.md`` is generated from it)
  onto ``MountModel``.  One session per connection keeps what a handset keeps:
  the target, the precision (:U#), the selected move rate (:RG/:RC/:RM/:RS),
  the custom tracking frequency and the local-time offset.

Replies follow Meade's rules: values end with '#'; the setters answer one
character without '#' ('1' accepted, '0' refused — and a refused value changes
nothing); motion commands answer nothing; ACK answers 'G' (German equatorial).
Every query gets an answer even when the mount cannot give one (INDI's drivers
block 2–5 s on a missing reply), an unknown ``:G…#`` query answers ``0#`` and an
unknown ``:S…#`` setter answers ``0``.  Longitudes are west-positive as Meade
defines them; ``:SG`` is the number of hours *added to local time to give UTC*.
"""

from __future__ import annotations

import datetime as dt
import logging
import math
import re
from collections.abc import Callable
from dataclasses import dataclass

from host.mount import errors as E
from host.mount.model import PIER_WEST, MountModel
from host.units import DRIVE_RATES, SIDEREAL_ARCSEC_S

log = logging.getLogger("skyaxis.lx200")

# Meade's tracking "frequency" is a 60 Hz synchronous-motor rate: sidereal = 60.1 on its
# display (INDI's default).  The other drive rates scale it by their speed ratio.
SIDEREAL_FREQ_HZ = 60.1
RATE_ARCSEC_S = DRIVE_RATES                     # ASCOM DriveRates (host/units.py)
OWNER = "lx200"                   # the motion intents' owner for this face
MAX_CMD = 40                      # longest command text accepted (Meade's longest is ~25)


# ---------------------------------------------------------------- text formats

def hms(hours: float, high: bool) -> str:
    h = hours % 24
    if high:
        s = int(round(h * 3600)) % 86400
        return f"{s // 3600:02d}:{s // 60 % 60:02d}:{s % 60:02d}"
    t = int(round(h * 600)) % 14400                     # tenths of a minute
    return f"{t // 600:02d}:{t // 10 % 60:02d}.{t % 10}"


def dms(deg: float, high: bool, sign: bool = True, deg_digits: int = 2) -> str:
    sg = "-" if deg < 0 else "+"
    a = abs(deg)
    if high:
        s = int(round(a * 3600))
        body = f"{s // 3600:0{deg_digits}d}*{s // 60 % 60:02d}'{s % 60:02d}"
    else:
        m = int(round(a * 60))
        body = f"{m // 60:0{deg_digits}d}*{m % 60:02d}"
    return (sg if sign else "") + body


def ascii_number(text: str) -> float | None:
    """A decimal number as handsets write it: ASCII digits, optional sign and '.'; else None
    (no other scripts' digits, no '1_2', no exponent, no NaN)."""
    if not re.fullmatch(r" *[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+) *", text):
        return None
    return float(text)


def parse_hms(text: str) -> float | None:
    m = re.fullmatch(r" *([0-9]{1,2}):([0-9]{1,2})(?::([0-9]{1,2}(?:\.[0-9]+)?)|\.([0-9]))? *", text)
    if not m:
        return None
    h, mi = int(m.group(1)), int(m.group(2))
    sec = float(m.group(3)) if m.group(3) is not None else int(m.group(4) or 0) * 6.0
    if h > 23 or mi > 59 or sec >= 60:
        return None
    return h + mi / 60 + sec / 3600


def parse_dms(text: str, max_deg: float = 90, signed: bool = True) -> float | None:
    m = re.fullmatch(r" *([+-]?)([0-9]{1,3})[*:\xdf ]([0-9]{1,2})(?:[:']([0-9]{1,2}(?:\.[0-9]+)?))? *", text)
    if not m:
        return None
    if m.group(1) and not signed:
        return None
    d, mi = int(m.group(2)), int(m.group(3))
    sec = float(m.group(4)) if m.group(4) else 0.0
    if mi > 59 or sec >= 60:
        return None
    v = d + mi / 60 + sec / 3600
    v = -v if m.group(1) == "-" else v
    return v if -max_deg <= v <= max_deg else None


def west_positive(east_deg: float) -> float:
    """East-positive longitude -> Meade's west-positive, in (-180, 180]."""
    w = (-east_deg) % 360
    return w - 360 if w > 180 else w


# ---------------------------------------------------------------- framing

ACK = "\x06"


class Framer:
    """Bytes -> protocol items: ``ACK`` or a command's text without ':' and '#'."""

    def __init__(self, max_cmd: int = MAX_CMD):
        self.max_cmd = max_cmd
        self.cmd: list | None = None     # characters of the command being read; None: between commands
        self.skipping = False               # an overlong command: drop up to its '#'

    def feed(self, data: bytes) -> list:
        items = []
        for b in data:
            if b == 0x06:                   # ACK is answered wherever it arrives
                self.cmd, self.skipping = None, False
                items.append(ACK)
            elif self.skipping:
                if b == 0x23:
                    self.skipping = False
            elif self.cmd is None:
                if b == 0x3A:               # ':' opens a command; anything else between commands is noise
                    self.cmd = []
            elif b == 0x23:                 # '#' closes it
                items.append("".join(self.cmd))
                self.cmd = None
            elif 0x20 <= b <= 0x7E or b == 0xDF:   # printable (0xDF: the degree sign some clients send)
                self.cmd.append(chr(b))
                if len(self.cmd) > self.max_cmd:
                    self.cmd, self.skipping = None, True
            else:                           # binary noise inside a command: abandon it
                self.cmd = None
        return items


# ---------------------------------------------------------------- command table

@dataclass(frozen=True)
class Command:
    name: str            # the command's letters after ':' (a prefix when it takes an argument)
    takes_arg: bool
    reply: str           # what it answers, for docs/lx200.md
    doc: str
    fail: str            # reply when the mount refuses or cannot answer
    fn: Callable
    control: bool = True     # moves, syncs or sets something: refused to a read-only client (host/access.py)


READ_ONLY = ("D", "U", "$QZ?")   # besides every :G...# query: slew progress, the precision, PEC status


COMMANDS: list[Command] = []


def cmd(name: str, reply: str, doc: str, arg: bool = False, fail: str | None = None):
    def deco(fn):
        if fail is None:
            f = "0#" if name.startswith("G") else ("0" if name.startswith("S") else "")
        else:
            f = fail
        COMMANDS.append(Command(name, arg, reply, doc, f, fn, not (name.startswith("G") or name in READ_ONLY)))
        return fn
    return deco


class Lx200Session:
    def __init__(self, mount: MountModel, clock: Callable[[], dt.datetime] = None, access=None, peer: str = ""):
        self.m = mount
        self.access, self.peer = access, peer        # who the client is (host/access.py): its class
        self.access_class = "control" if access is None else access.address_class(peer)
        self.clock = clock or mount.clock.now   # the mount's UTC clock (a simulation's, or the wall's)
        self.framer = Framer()
        self.high = True
        self.rate = "S"
        self.target_ra: float | None = None
        self.target_dec: float | None = None
        self.target_az: float | None = None
        self.target_alt: float | None = None
        self.utc_offset_h = 0.0                 # Meade :SG: hours to add to local time for UTC
        self.custom_freq_hz = SIDEREAL_FREQ_HZ  # :ST, applied by :TM
        self.custom = False
        self.exact = {c.name: c for c in COMMANDS if not c.takes_arg}
        self.prefixed = sorted((c for c in COMMANDS if c.takes_arg), key=lambda c: -len(c.name))

    def feed(self, data: bytes) -> bytes:
        out = []
        for item in self.framer.feed(data):
            out.append("G" if item == ACK else self.command(item))
        return "".join(out).encode("latin-1")

    def lookup(self, text: str):
        c = self.exact.get(text)
        if c is not None:
            return c, ""
        for c in self.prefixed:
            if text.startswith(c.name):
                return c, text[len(c.name):]
        return None, None

    def command(self, text: str) -> str:
        """One command's text (without ':' and '#') -> its reply."""
        c, arg = self.lookup(text)
        if c is None:
            return "0#" if text.startswith("G") else ("0" if text.startswith("S") else "")
        if c.control and self.access_class != "control":
            why = self.access.why_not(self.peer, self.access_class)
            self.access.refuse(self.peer, f"LX200 :{c.name}", why)
            return c.fail.replace("{msg}", f"refused: {why}")
        try:
            return c.fn(self, arg) if c.takes_arg else c.fn(self)
        except E.MountError as e:
            log.info("LX200 :%s# refused: %s", text, e)
            return c.fail.replace("{msg}", str(e))
        except Exception as e:                   # a lost link or a bug: answer, log, never die
            log.warning("LX200 :%s# failed: %s: %s", text, type(e).__name__, e)
            return c.fail.replace("{msg}", f"{type(e).__name__}: {e}")

    # ---- positions ----

    @cmd("GR", "HH:MM:SS# (high precision) or HH:MM.T# (low)", "telescope RA (topocentric apparent, JNow)")
    def _gr(self):
        return hms(math.degrees(self.m.state().pointing.ra_app) / 15, self.high) + "#"

    @cmd("GD", "sDD*MM'SS# (high) or sDD*MM# (low)", "telescope Dec (topocentric apparent)")
    def _gd(self):
        return dms(math.degrees(self.m.state().pointing.dec_app), self.high) + "#"

    @cmd("GA", "sDD*MM'SS# or sDD*MM#", "telescope altitude (refracted)")
    def _ga(self):
        return dms(math.degrees(self.m.state().pointing.alt), self.high) + "#"

    @cmd("GZ", "DDD*MM'SS# or DDD*MM#", "telescope azimuth, north through east")
    def _gz(self):
        return dms(math.degrees(self.m.state().pointing.az) % 360, self.high, sign=False, deg_digits=3) + "#"

    @cmd("GS", "HH:MM:SS#", "local apparent sidereal time")
    def _gs(self):
        return hms(math.degrees(self.m.astro.last_rad(self.clock())) / 15, True) + "#"

    @cmd("Gr", "HH:MM:SS# or HH:MM.T#", "target RA (the telescope's RA if none set)")
    def _gr_target(self):
        return self._gr() if self.target_ra is None else hms(self.target_ra, self.high) + "#"

    @cmd("Gd", "sDD*MM'SS# or sDD*MM#", "target Dec (the telescope's Dec if none set)")
    def _gd_target(self):
        return self._gd() if self.target_dec is None else dms(self.target_dec, self.high) + "#"

    @cmd("U", "nothing", "toggle high/low precision of positions")
    def _u(self):
        self.high = not self.high
        return ""

    # ---- target, goto, sync ----

    @cmd("Sr", "1 valid, 0 invalid", "set target RA: HH:MM:SS, HH:MM:SS.ss or HH:MM.T", arg=True)
    def _sr(self, a):
        v = parse_hms(a)
        if v is None:
            return "0"
        self.target_ra = v
        return "1"

    @cmd("Sd", "1 valid, 0 invalid", "set target Dec: sDD*MM:SS, sDD:MM:SS or sDD*MM", arg=True)
    def _sd(self, a):
        v = parse_dms(a)
        if v is None:
            return "0"
        self.target_dec = v
        return "1"

    @cmd("Sa", "1 valid, 0 invalid", "set target altitude sDD*MM[:SS] (for :MA#)", arg=True)
    def _sa(self, a):
        v = parse_dms(a)
        if v is None:
            return "0"
        self.target_alt = v
        return "1"

    @cmd("Sz", "1 valid, 0 invalid", "set target azimuth DDD*MM[:SS] (for :MA#)", arg=True)
    def _sz(self, a):
        v = parse_dms(a, max_deg=360, signed=False)
        if v is None or v >= 360:
            return "0"
        self.target_az = v
        return "1"

    @cmd("MS", "0 slewing; 1<msg># below the horizon limit; 2<msg># refused (overhead, meridian or axis "
               "limits, parked, no target)",
             "slew to the target RA/Dec (starts tracking if it was off)", fail="2{msg}#")
    def _ms(self):
        if self.target_ra is None or self.target_dec is None:
            return "2No target set#"
        try:
            self.m.check_apparent_target(self.target_ra, self.target_dec)   # a refusal changes nothing
        except E.BelowHorizon as e:
            return f"1{e}#"
        if not self.m.state().tracking:
            self.m.set_tracking(True, owner=OWNER)
        self.m.slew_to_apparent(self.target_ra, self.target_dec, owner=OWNER)
        return "0"

    @cmd("MA", "0 slewing; 1<msg># refused", "slew to the target alt/az and stop tracking",
             fail="1{msg}#")
    def _ma(self):
        if self.target_alt is None or self.target_az is None:
            return "1No target set#"
        if self.m.state().tracking:
            self.m.set_tracking(False, owner=OWNER)
        self.m.slew_to_altaz(self.target_az, self.target_alt, owner=OWNER)
        return "0"

    @cmd("CM", "Coordinates     matched.        # (or <msg># when refused)",
             "sync: the mount now points at the target RA/Dec", fail="{msg}#")
    def _cm(self):
        if self.target_ra is None or self.target_dec is None:
            return "No target set#"
        self.m.sync_to_apparent(self.target_ra, self.target_dec)
        return "Coordinates     matched.        #"

    @cmd("D", "|# while slewing, # when done", "slew progress (distance bars)", fail="#")
    def _d(self):
        return "|#" if self.m.state().slewing else "#"

    @cmd("Q", "nothing", "stop: abort the slew and every :M move (tracking goes on)")
    def _q(self):
        for axis, rate in enumerate(self.m.state().move_rates_deg_s):
            if rate:
                self.m.move_axis(axis, 0.0, owner=OWNER)
        self.m.abort_slew()
        return ""

    # ---- manual motion and guiding ----

    def _pad_rate(self, rate: str) -> str:
        """A Meade hand box's rate keys set its own keys' rate too: so does this the board's hand
        pad (guide, centre - find also -, slew); the :M moves keep the session's rate either way."""
        try:
            self.m.set_pad_rate(rate)
        except E.MountError as e:
            log.info("LX200 rate select: the hand pad's rate stays as it was: %s", e)
        return ""

    def _rate_deg_s(self) -> float:
        m = self.m
        vmax = m.max_rate_deg_s()
        return {"G": m.state().guide_rate_ra_deg_s, "C": 8 * SIDEREAL_ARCSEC_S / 3600,
                "M": min(0.25, vmax), "S": vmax}[self.rate]

    def _move(self, direction: str, on: bool):
        """Move at the selected rate (on) or stop (off) in a sky direction n/s/e/w."""
        m = self.m
        if direction in "ns":
            axis = 1
            sign = 1 if direction == "n" else -1
            if m.state().pier_side == PIER_WEST:
                sign = -sign                        # flipped: sky north is Dec-axis minus
        else:
            axis = 0
            sign = 1 if direction == "w" else -1    # west: hour angle (RA axis) increases
        m.move_axis(axis, sign * self._rate_deg_s() if on else 0.0, owner=OWNER)
        return ""

    @cmd("Mn", "nothing", "move north at the selected rate until :Qn# or :Q#")
    def _mn(self):
        return self._move("n", True)

    @cmd("Ms", "nothing", "move south")
    def _ms_south(self):
        return self._move("s", True)

    @cmd("Me", "nothing", "move east")
    def _me(self):
        return self._move("e", True)

    @cmd("Mw", "nothing", "move west")
    def _mw(self):
        return self._move("w", True)

    @cmd("Qn", "nothing", "stop moving north/south")
    def _qn(self):
        return self._move("n", False)

    @cmd("Qs", "nothing", "stop moving north/south")
    def _qs(self):
        return self._move("s", False)

    @cmd("Qe", "nothing", "stop moving east/west")
    def _qe(self):
        return self._move("e", False)

    @cmd("Qw", "nothing", "stop moving east/west")
    def _qw(self):
        return self._move("w", False)

    @cmd(
        "RG",
        "nothing",
        "select guide rate for :M moves and the hand pad (the mount's guide rate, 0.5x sidereal default)",
    )
    def _rg(self):
        self.rate = "G"
        return self._pad_rate("guide")

    @cmd("RC", "nothing", "select centering rate (8x sidereal; the hand pad: centre)")
    def _rc(self):
        self.rate = "C"
        return self._pad_rate("centre")

    @cmd("RM", "nothing", "select find rate (0.25 deg/s; the hand pad: centre)")
    def _rm(self):
        self.rate = "M"
        return self._pad_rate("centre")

    @cmd("RS", "nothing", "select slew rate (the profile's maximum, 1 deg/s on MTM-500; the hand pad: slew)")
    def _rs(self):
        self.rate = "S"
        return self._pad_rate("slew")

    @cmd("Mg", "nothing", "timed guide pulse: Mgn/Mgs/Mge/Mgw + DDDD milliseconds (0..9999) at the guide rate",
             arg=True)
    def _mg(self, a):
        d = {"n": 0, "s": 1, "e": 2, "w": 3}.get(a[:1])
        if d is None or not re.fullmatch(r"[0-9]{1,4}", a[1:]):
            return ""                               # malformed: ignored, as a handset does
        self.m.pulse_guide(d, int(a[1:]))
        return ""

    # ---- tracking ----

    def _freq_of(self, rate: int) -> float:
        return SIDEREAL_FREQ_HZ * RATE_ARCSEC_S[rate] / SIDEREAL_ARCSEC_S

    def _set_rate(self, rate: int):
        self.custom = False
        if self.m.state().ra_rate:
            self.m.set_ra_rate(0.0)
        self.m.set_tracking_rate(rate)
        return ""

    @cmd("TQ", "nothing", "sidereal tracking rate")
    def _tq(self):
        return self._set_rate(0)

    @cmd("TL", "nothing", "lunar tracking rate")
    def _tl(self):
        return self._set_rate(1)

    @cmd("TS", "nothing", "solar tracking rate")
    def _ts(self):
        return self._set_rate(2)

    @cmd("TM", "nothing", "custom tracking rate: the frequency set with :ST")
    def _tm(self):
        self.m.set_tracking_rate(0)
        # RA moves at (1 - f/f_sidereal) seconds of RA per sidereal second
        self.m.set_ra_rate(1.0 - self.custom_freq_hz / SIDEREAL_FREQ_HZ)
        self.custom = True
        return ""

    @cmd("ST", "1 valid, 0 invalid", "set the custom tracking frequency TT.T Hz (56.4..64.0; 60.1 = sidereal)",
             arg=True)
    def _st(self, a):
        f = ascii_number(a)
        if f is None or not 56.4 <= f <= 64.0:
            return "0"
        old = self.custom_freq_hz
        self.custom_freq_hz = f
        if self.custom:
            try:
                self._tm()
            except E.MountError:
                self.custom_freq_hz = old
                raise
        return "1"

    @cmd("GT", "TT.T#", "tracking frequency (60.1 sidereal, 58.7 lunar, 59.9 solar; custom as set)")
    def _gt(self):
        f = self.custom_freq_hz if self.custom else self._freq_of(self.m.state().tracking_rate)
        return f"{f:04.1f}#"

    @cmd("AP", "nothing", "polar (equatorial) alignment: accepted (the mount type is the bridge's "
                          "--mount-type, not switched by LX200)")
    def _ap(self):
        return ""

    @cmd("GW", "PT1# / PN1# (polar, tracking / not); AT1# / AN1# on an alt-az mount",
         "alignment and tracking status")
    def _gw(self):
        kind = "A" if getattr(self.m, "altaz", False) else "P"
        return kind + ("T1#" if self.m.state().tracking else "N1#")

    @cmd("GU", "flags then # (OnStep's letters): n not tracking, N not slewing, P parked / I parking / "
               "p not parked, H at home, G pulse guiding", "mount status, as INDI's OnStep driver reads it")
    def _gu(self):
        st = self.m.state()
        parking = st.intent is not None and st.intent["kind"] == "park"
        return ("" if st.tracking else "n") + ("" if st.slewing else "N") + \
            ("P" if st.at_park else "I" if parking else "p") + ("H" if st.at_home else "") + \
            ("G" if self.m.is_pulse_guiding() else "") + "#"

    @cmd("Gm", "E# / W# (pier side: the telescope east / west of the pier), N# none (alt-az)",
         "side of pier (OnStep)")
    def _gm(self):
        return {0: "E#", 1: "W#"}.get(self.m.state().pier_side, "N#")

    # ---- periodic-error correction (OnStep's :$QZ commands, docs/pec.md) ----

    @cmd("$QZ+", "nothing", "PEC play: learn from the record first if one is running, then play the RA model")
    def _pec_play(self):
        self.m.call(self.m.pec.play_or_learn)
        return ""

    @cmd("$QZ-", "nothing", "PEC stop playing (the model is kept)")
    def _pec_stop(self):
        self.m.call(self.m.pec.set_play, False)
        return ""

    @cmd("$QZ/", "nothing", "PEC record: start recording the guide corrections (guide for 5 worm periods)")
    def _pec_record(self):
        self.m.call(self.m.pec.record, True)
        return ""

    @cmd("$QZZ", "nothing", "PEC clear: forget the model and stop playing")
    def _pec_clear(self):
        self.m.call(self.m.pec.clear)
        return ""

    @cmd("$QZ!", "nothing", "PEC save: write the model to the bridge's --pec-model file")
    def _pec_save(self):
        self.m.call(self.m.pec.save, "")
        return ""

    @cmd("$QZ?", "I# idle, R# recording, P# playing", "PEC status (OnStep's letters)", fail="I#")
    def _pec_status(self):
        if self.m.pec.recorder.active:
            return "R#"
        return "P#" if self.m.state().status.ra.pec_playing else "I#"

    # ---- park ----

    @cmd("hP", "nothing", "park at the park position")
    def _hp(self):
        self.m.park(owner=OWNER)
        return ""

    @cmd("hR", "nothing", "unpark")
    def _hr(self):
        self.m.unpark(owner=OWNER)
        return ""

    # ---- site and time ----

    @cmd("Gt", "sDD*MM#", "site latitude")
    def _gt_lat(self):
        return dms(self.m.astro.site.latitude_deg, False) + "#"

    @cmd("St", "1 valid, 0 invalid", "set site latitude sDD*MM[:SS]; a value that matches the stored "
             "latitude within its own resolution keeps the stored (more precise) one", arg=True)
    def _st_lat(self, a):
        v = parse_dms(a)
        if v is None:
            return "0"
        res = 0.5 / 3600 if a.count(":") + a.count("'") >= 2 else 0.5 / 60
        if abs(v - self.m.astro.site.latitude_deg) > res:
            self.m.set_site(latitude_deg=v)
        return "1"

    @cmd("Gg", "sDDD*MM# (west positive, -180..180)", "site longitude")
    def _gg_long(self):
        return dms(west_positive(self.m.astro.site.longitude_deg), False, deg_digits=3) + "#"

    @cmd("Sg", "1 valid, 0 invalid", "set site longitude DDD*MM (west positive, 0..360, or signed); a value "
             "that matches the stored longitude within its resolution keeps the stored one", arg=True)
    def _sg_long(self, a):
        v = parse_dms(a, max_deg=360)
        if v is None or v < -180:
            return "0"
        east = -v % 360
        east = east - 360 if east > 180 else east
        res = 0.5 / 3600 if a.count(":") + a.count("'") >= 2 else 0.5 / 60
        d = (east - self.m.astro.site.longitude_deg + 180) % 360 - 180
        if abs(d) > res:
            self.m.set_site(longitude_deg=east)
        return "1"

    @cmd("GG", "sHH.H#", "hours added to local time to give UTC")
    def _gg(self):
        return f"{self.utc_offset_h:+05.1f}#"

    @cmd("SG", "1 valid, 0 invalid", "set the hours added to local time to give UTC (sHH[.H], -24..24)",
             arg=True)
    def _sg(self, a):
        v = ascii_number(a)
        if v is None or not -24 <= v <= 24:
            return "0"
        self.utc_offset_h = v
        return "1"

    def _local(self) -> dt.datetime:
        return self.clock() - dt.timedelta(hours=self.utc_offset_h)

    @cmd("GL", "HH:MM:SS#", "local time (24 h)")
    def _gl(self):
        return self._local().strftime("%H:%M:%S") + "#"

    @cmd("Ga", "HH:MM:SS#", "local time (12 h)")
    def _ga_12(self):
        return self._local().strftime("%I:%M:%S") + "#"

    @cmd("GC", "MM/DD/YY#", "local date")
    def _gc(self):
        return self._local().strftime("%m/%d/%y") + "#"

    @cmd("SL", "1 valid, 0 invalid", "set local time HH:MM:SS: checked, but the mount keeps its own UTC "
             "(the host clock, set on the board to 1 ms)", arg=True)
    def _sl(self, a):
        return "1" if parse_hms(a) is not None else "0"

    @cmd("SC", "1Updating Planetary Data#<32 spaces># valid, 0 invalid",
             "set local date MM/DD/YY: checked, the mount keeps its own UTC", arg=True)
    def _sc(self, a):
        try:
            dt.datetime.strptime(a.strip(), "%m/%d/%y")
        except ValueError:
            return "0"
        return "1Updating Planetary Data#" + " " * 32 + "#"

    @cmd("Gc", "24#", "clock format")
    def _gc_fmt(self):
        return "24#"

    @cmd("H", "nothing", "toggle 12/24 h clock: the clock stays 24 h")
    def _h(self):
        return ""

    @cmd("GM", "skyaxis#", "site 1 name")
    def _gm(self):
        return "skyaxis#"

    @cmd("GN", "skyaxis#", "site 2 name (one site)")
    def _gn(self):
        return "skyaxis#"

    @cmd("GO", "skyaxis#", "site 3 name (one site)")
    def _go(self):
        return "skyaxis#"

    @cmd("GP", "skyaxis#", "site 4 name (one site)")
    def _gp(self):
        return "skyaxis#"

    @cmd("SM", "1", "set site 1 name: accepted, the name stays skyaxis", arg=True)
    def _sm(self, a):
        return "1"

    @cmd("W", "nothing", "select site 1..4: one site", arg=True)
    def _w(self, a):
        return ""

    # ---- identity ----

    @cmd("GVP", "skyaxis#", "product name")
    def _gvp(self):
        return "skyaxis#"

    @cmd("GVN", "<version>#", "firmware version of this bridge")
    def _gvn(self):
        from version import VERSION
        return VERSION + "#"

    @cmd("GVD", "MMM DD YYYY#", "firmware date")
    def _gvd(self):
        from version import DATE
        return dt.date.fromisoformat(DATE).strftime("%b %d %Y") + "#"

    @cmd("GVT", "HH:MM:SS#", "firmware time")
    def _gvt(self):
        return "00:00:00#"
