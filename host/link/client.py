"""Typed host client for a skyaxis board over Modbus RTU.

``BoardClient`` talks to one board through a byte port it is handed (a
serial line, RTU over TCP - ``host/link/ports.py`` - or the simulator's
in-process port) on an injected clock; the transactions (``rtu.py``: pymodbus
frames, every reply checked against its request, late replies discarded,
bounded retries, reconnection) are the same for all of them.  Every command
carries a host-chosen command id and is written with the FC23 request that
reads the board's acknowledgement back, so a retry after a lost reply is
answered from the board's kept result instead of running again, and no
reply can be taken for another command's.  Every Modbus exception becomes
an error naming the registers, every refused command one naming the
board's reason.

Units are the board's (regmap.py): angles in mas, rates in pulses/s as exact
fractions, time as UT1 day/ms.  Astronomy lives above this layer.
"""

from __future__ import annotations

import datetime as dt
import logging
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from fractions import Fraction

from host.units import REV_MAS

_FW = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "firmware")
if _FW not in sys.path:
    sys.path.insert(0, _FW)

import regmap as R  # noqa: E402  (firmware/regmap.py: the one register map)
from axis import codes as C  # noqa: E402  (after the sys.path set-up above)

from host.link.errors import CommandRefused, LinkDown, ModbusExceptionError  # noqa: E402  (after the sys.path set-up above)
from host.link.rtu import RtuTransport  # noqa: E402  (after the sys.path set-up above)

log = logging.getLogger("skyaxis.link")
J2000 = dt.datetime(2000, 1, 1, tzinfo=dt.UTC)
_CMD_BY_CODE = {c[0]: c for c in R.COMMANDS}


def _u32(w: Sequence[int], i: int) -> int:
    return (w[i] << 16) | w[i + 1]


def _s32(w: Sequence[int], i: int) -> int:
    v = _u32(w, i)
    return v - (1 << 32) if v & 0x80000000 else v


def _s16(v: int) -> int:
    return v - 0x10000 if v & 0x8000 else v


@dataclass(frozen=True)
class AxisStatus:
    mode: int
    reason: int
    flags: int
    torque_mnm: int
    x: int
    xt: int
    xd: int
    rate_hz: Fraction
    obj_rate_hz: Fraction
    zero_mas: int
    calib_sigma_mas: int
    guide_ms: int
    guide_dir: int
    ppr: Fraction
    m_minus_x: int = 0
    xt_frac: int = 0           # X_t's sub-pulse phase, 1/65536 pulse

    @property
    def xt_exact(self) -> Fraction:
        """X_t with its sub-pulse phase, pulses."""
        return self.xt + Fraction(self.xt_frac, 65536)

    @property
    def mode_name(self) -> str:
        return C.MODE_NAMES[self.mode] if self.mode < len(C.MODE_NAMES) else f"mode {self.mode}"

    @property
    def reason_name(self) -> str:
        return C.REASON_NAMES[self.reason] if self.reason < len(C.REASON_NAMES) else f"reason {self.reason}"

    calibrated = property(lambda s: bool(s.flags & R.AXF_CALIBRATED))
    motor = property(lambda s: s.x + s.m_minus_x, doc="motor coordinate M, pulses: the PEC phase reference")
    tracking = property(lambda s: bool(s.flags & R.AXF_TRACKING))
    limit_pos = property(lambda s: bool(s.flags & R.AXF_LIMIT_POS))
    limit_neg = property(lambda s: bool(s.flags & R.AXF_LIMIT_NEG))
    drive_alarm = property(lambda s: bool(s.flags & R.AXF_DRIVE_ALARM))
    guiding = property(lambda s: bool(s.flags & R.AXF_GUIDING))
    pec_playing = property(lambda s: bool(s.flags & R.AXF_PEC_PLAYING))
    pec_applied = property(lambda s: bool(s.flags & R.AXF_PEC_APPLIED))
    backlash_set = property(lambda s: bool(s.flags & R.AXF_BACKLASH))
    taking_up = property(lambda s: bool(s.flags & R.AXF_TAKING_UP))
    drive_on = property(lambda s: bool(s.flags & R.AXF_DRIVE_ON), doc="the axis's drive is enabled (servo on)")

    def angle_mas(self, x: int | None = None) -> Fraction:
        """Axis angle of machine coordinate x (default: X now), exact: zero + x * 360 deg / ppr."""
        return self.zero_mas + Fraction(self.x if x is None else x) * REV_MAS / self.ppr

    @classmethod
    def decode(cls, w: Sequence[int], b: int) -> AxisStatus:
        return cls(
            mode=w[b + R.AX_MODE], reason=w[b + R.AX_REASON], flags=w[b + R.AX_FLAGS],
            torque_mnm=_s16(w[b + R.AX_TORQUE_MNM]),
            x=_s32(w, b + R.AX_X), xt=_s32(w, b + R.AX_XT), xd=_s32(w, b + R.AX_XD),
            rate_hz=_s32(w, b + R.AX_RATE_HZ) + Fraction(w[b + R.AX_RATE_FRAC], w[b + R.AX_RATE_DEN_M1] + 1),
            obj_rate_hz=_s32(w, b + R.AX_OBJ_HZ) + Fraction(w[b + R.AX_OBJ_FRAC], w[b + R.AX_OBJ_DEN_M1] + 1),
            zero_mas=_s32(w, b + R.AX_ZERO_MAS), calib_sigma_mas=_u32(w, b + R.AX_CALIB_SIGMA_MAS),
            guide_ms=w[b + R.AX_GUIDE_MS], guide_dir=_s16(w[b + R.AX_GUIDE_DIR]),
            ppr=Fraction((_u32(w, b + R.AX_PPR_NUM) << 32) | _u32(w, b + R.AX_PPR_NUM + 2),
                         max(1, _u32(w, b + R.AX_PPR_DEN))),
            m_minus_x=_s16(w[b + R.AX_M_MINUS_X]),
        )


@dataclass(frozen=True)
class Status:
    protocol: int
    firmware: int
    tick_seq: int
    flags: int
    last_cmd: int
    last_result: int
    ut1_day: int
    ut1_ms: int
    lst_ms: int
    rt_ms: int
    cmd_seq: int
    frames_ok: int
    ra: AxisStatus
    dec: AxisStatus
    guide_ra: int = 0          # guide displacement of each object counter so far, pulses
    guide_dec: int = 0
    ut1_us: int = 0            # us within ut1_ms at the read
    tick_age_us: int = 0       # the counters were taken this long before the read (the last tick)
    last_cmd_id: int = 0       # the id of the last command the board ran
    boot_id: int = 0           # changes at every power-up
    watchdog_trips: int = 0    # slews the comms watchdog stopped since power-up (wraps at 65536)
    dup_cmds: int = 0          # repeated command ids answered without running again
    tick_overruns: int = 0     # control ticks a whole period late
    tick_late_max_us: int = 0
    uptime_ticks: int = 0      # control ticks since power-up (wraps at 2**30): goes back at a restart
    inputs: int = 0            # the operator inputs pressed now (regmap.INP_*)
    input_state: int = 0       # the pad's rate and what the inputs do now (regmap.INS_*)
    input_refused: int = 0     # presses refused since power-up (wraps at 65536)
    input_last: int = 0        # the last refusal: input bit << 8 | codes.ERR_*
    tx_s: float = 0.0          # host clock (monotonic) when the request went out ...
    rx_s: float = 0.0          # ... and when the reply's last byte came in
    wire_reply_s: float = 0.0  # the reply's own wire time

    @property
    def read_ut1(self) -> dt.datetime:
        """The board's UT1 when it answered this read (its own clock, to the microsecond)."""
        return J2000 + dt.timedelta(days=self.ut1_day, milliseconds=self.ut1_ms, microseconds=self.ut1_us)

    @property
    def counters_ut1(self) -> dt.datetime:
        """The board's UT1 at the control tick whose counters this status holds: the instant
        every position and rate in it describes, whenever the host happened to receive it."""
        return self.read_ut1 - dt.timedelta(microseconds=self.tick_age_us)

    time_set = property(lambda s: bool(s.flags & R.FLAG_TIME_SET))
    config_pending = property(lambda s: bool(s.flags & R.FLAG_CONFIG_PENDING))
    config_defaults = property(lambda s: bool(s.flags & R.FLAG_CONFIG_DEFAULTS))
    comm_timeout = property(lambda s: bool(s.flags & R.FLAG_COMM_TIMEOUT))
    estop = property(lambda s: bool(s.flags & R.FLAG_ESTOP), doc="the emergency stop is latched")
    estop_open = property(lambda s: bool(s.flags & R.FLAG_ESTOP_OPEN), doc="the E-stop loop is open now")
    # the operator inputs (ST-4 port, hand pad: firmware/guide/inputs.py)
    pad_rate = property(lambda s: s.input_state & 3, doc="the hand pad's rate: regmap.PAD_RATE_*")
    pad_moving = property(lambda s: bool(s.input_state & (R.INS_PAD_RA | R.INS_PAD_DEC)),
                          doc="the hand pad moves an axis (or brakes after its release)")
    st4_guiding = property(lambda s: bool(s.input_state & (R.INS_ST4_RA | R.INS_ST4_DEC)),
                           doc="an ST-4 press guides an axis now")
    inputs_unreachable = property(lambda s: bool(s.inputs & R.INP_UNREACHABLE),
                                  doc="the I/O expander of the ST-4 port and hand pad does not answer")

    @property
    def last_input_refusal(self) -> str:
        """The last ST-4 or hand-pad press the board refused, in words ("" if none)."""
        if not self.input_refused:
            return ""
        bit, err = self.input_last >> 8, self.input_last & 0xFF
        name = R.INPUT_BIT_NAMES[bit] if bit < len(R.INPUT_BIT_NAMES) else f"input {bit}"
        why = C.ERR_NAMES[err] if err < len(C.ERR_NAMES) else f"error {err}"
        return f"{name} refused: {why}"

    @classmethod
    def decode(cls, w: Sequence[int]) -> Status:
        if len(w) < R.STATUS_COUNT:
            raise ValueError(f"status needs {R.STATUS_COUNT} registers, got {len(w)}")
        return cls(
            protocol=w[R.IN_PROTOCOL], firmware=w[R.IN_FIRMWARE], tick_seq=w[R.IN_TICK_SEQ],
            flags=w[R.IN_FLAGS], last_cmd=w[R.IN_LAST_CMD], last_result=w[R.IN_LAST_RESULT],
            ut1_day=_s32(w, R.IN_UT1_DAY), ut1_ms=_u32(w, R.IN_UT1_MS), lst_ms=_u32(w, R.IN_LST_MS),
            rt_ms=_u32(w, R.IN_RT_MS), cmd_seq=w[R.IN_CMD_SEQ], frames_ok=w[R.IN_FRAMES_OK],
            ra=replace(AxisStatus.decode(w, R.IN_AXIS_RA), xt_frac=w[R.IN_XT_FRAC_RA]),
            dec=replace(AxisStatus.decode(w, R.IN_AXIS_DEC), xt_frac=w[R.IN_XT_FRAC_DEC]),
            guide_ra=_s32(w, R.IN_GUIDE_RA), guide_dec=_s32(w, R.IN_GUIDE_DEC),
            ut1_us=w[R.IN_UT1_US], tick_age_us=w[R.IN_TICK_AGE_US],
            last_cmd_id=w[R.IN_LAST_CMD_ID], boot_id=_u32(w, R.IN_BOOT_ID),
            watchdog_trips=w[R.IN_WATCHDOG_TRIPS], dup_cmds=w[R.IN_DUP_CMDS],
            tick_overruns=w[R.IN_TICK_OVERRUNS], tick_late_max_us=w[R.IN_TICK_LATE_MAX_US],
            uptime_ticks=_u32(w, R.IN_UPTIME_TICKS),
            inputs=w[R.IN_INPUTS], input_state=w[R.IN_INPUT_STATE], input_refused=w[R.IN_INPUT_REFUSED],
            input_last=w[R.IN_INPUT_LAST],
        )


UPTIME_WRAP = 1 << 30      # IN_UPTIME_TICKS wraps here
STALE_TICKS = 300          # a late reply is at most this old (3 s: the retries' timeouts); a board
                           # whose uptime went back further restarted
TICK_S_MIN = 0.001         # the shortest control tick a profile allows (profiles.py tick_ms >= 1)


def _check_range(name: str, value: int, lo: int, hi: int, unit: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool):
        raise TypeError(f"{name} must be an integer number of {unit}, got {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"{name} = {value} {unit} out of range {lo}..{hi} {unit}")
    return value


def _words(kind: str, v: int) -> list[int]:
    if kind == "u16" or kind == "s16":
        return [v & 0xFFFF]
    if kind == "u32" or kind == "s32":
        v &= 0xFFFFFFFF
        return [v >> 16, v & 0xFFFF]
    if kind == "u64":
        return [(v >> s) & 0xFFFF for s in (48, 32, 16, 0)]
    raise ValueError(kind)


def command_words(code: int, *args: int) -> tuple[str, list[int]]:
    """A command's name and the holding-register words that run it (code, then its arguments by
    the register map's layout); shared by the one-board client and the many-board buses."""
    spec = _CMD_BY_CODE.get(code)
    if spec is None:
        raise ValueError(f"unknown command code {code}")
    _, name, layout, _ = spec
    if len(args) != len(layout):
        raise TypeError(f"{name} takes {len(layout)} arguments ({', '.join(a for a, _ in layout)})")
    words = [code]
    for (_arg, kind), v in zip(layout, args):
        words += _words(kind, v)
    return name, words


def profile_words() -> int:
    """How many holding registers one axis's profile takes (two per s32 field)."""
    import profiles
    return 2 * len(profiles.FIELDS)


def config_words_span() -> tuple[int, int]:
    """(offset of the Dec profile, registers) of one read covering both axes' profiles."""
    return R.CONFIG_BLOCK, R.CONFIG_BLOCK + profile_words()


def decode_profile(w: Sequence[int]) -> dict:
    """One axis's profile from its holding registers (HR_CONFIG_RA or HR_CONFIG_DEC on)."""
    import profiles
    return {f[0]: _s32(w, 2 * i) for i, f in enumerate(profiles.FIELDS)}


def pec_period_words(period_pulses) -> tuple[int, int]:
    """A PEC period (pulses) as the firmware's pn/pd: pn < 2**29, pd <= 65535, closest fraction."""
    p = Fraction(period_pulses)
    if p < 2:
        raise ValueError(f"PEC period {float(p):.3f} pulses must be at least 2 pulses")
    if p >= (1 << 29) - 1:
        raise ValueError(f"PEC period {float(p):.0f} pulses exceeds 2**29 pulses")
    p = p.limit_denominator(min(65535, max(1, ((1 << 29) - 1) // (p.numerator // p.denominator + 1))))
    return p.numerator, p.denominator


class BoardClient:
    """One board (unit id) on one byte port, on an injected clock."""

    def __init__(self, port, clock, *, unit_id: int = 1, timeout_s: float = 0.5,
                 retries: int = 2, reconnect_s: float = 5.0):
        _check_range("unit_id", unit_id, 1, 247, "")
        self.port = port
        self.clock = clock
        self.clock_speed = getattr(clock, "speed", 1.0)    # board seconds per clock second
        self.unit_id = unit_id
        self.t = RtuTransport(port, clock, unit_id, timeout_s, retries, reconnect_s)
        self._next_id = 1
        self._ids_seeded = False
        # (boot id, uptime ticks, tick age, host arrival) of the last status taken
        self._last_seen: tuple[int, int, int, float] | None = None
        self.stale_statuses = 0          # status replies older than one already taken, dropped
        self.commands_sent = 0           # commands asked for (each once, whatever the retries)

    # ---- connection ----

    @property
    def baudrate(self) -> int | None:
        return self.port.baudrate

    @property
    def stats(self):
        return self.t.stats

    @property
    def reconnects(self) -> int:
        return self.t.stats.reconnects

    def where(self) -> str:
        return self.port.where

    def connect(self) -> BoardClient:
        if not self.t.is_open:
            self.t.open()
        return self

    def close(self) -> None:
        self.t.close()

    def __enter__(self) -> BoardClient:
        return self.connect()

    def __exit__(self, *exc) -> None:
        self.close()

    # ---- registers ----

    def read_input(self, address: int, count: int) -> list[int]:
        return self.t.read_input(address, count)

    def read_holding(self, address: int, count: int) -> list[int]:
        return self.t.read_holding(address, count)

    def write_holding(self, address: int, values: Sequence[int]) -> None:
        self.t.write_holding(address, values)

    def read_status(self) -> Status:
        """The whole status in one read, dated by the board's clock; a reply older than one
        already taken (a late answer to an earlier read: the same boot, at most STALE_TICKS
        behind) is dropped and the read repeated. A board whose uptime went back further than a
        late reply can be old restarted: its status is taken (the mount model sees the restart)."""
        for _ in range(self.t.retries + 1):
            w = self.read_input(0, R.STATUS_COUNT)
            s = Status.decode(w)
            rx = self.t.last_rx_s
            last = self._last_seen
            if last is not None and last[0] == s.boot_id:
                back = (last[1] - s.uptime_ticks) % UPTIME_WRAP
                if 0 < back <= STALE_TICKS or (back == 0 and s.tick_age_us < last[2]):
                    self.stale_statuses += 1
                    continue
            elif last is not None and s.uptime_ticks * TICK_S_MIN > (rx - last[3]) * self.clock_speed + 1.0:
                # another boot id, but up since before the last status taken: not a board that
                # restarted since, a late reply of the one before it (a line's buffer releasing it)
                self.stale_statuses += 1
                continue
            self._last_seen = (s.boot_id, s.uptime_ticks, s.tick_age_us, rx)
            if not self._ids_seeded or (last is not None and (last[0] != s.boot_id or s.uptime_ticks < last[1])):
                self._seed_ids(s.last_cmd_id)
            return replace(s, tx_s=self.t.last_tx_s, rx_s=self.t.last_rx_s,
                           wire_reply_s=self.t.wire_s(5 + 2 * R.STATUS_COUNT))
        raise LinkDown(f"board {self.unit_id} on {self.where()}: only stale status replies")

    def read_guiding(self) -> tuple[bool, bool]:
        """(RA, Dec) guide engines running now: one register (15 bytes on the wire both ways)."""
        v = self.read_input(R.IN_GUIDING, 1)[0]
        return bool(v & 1), bool(v & 2)

    # ---- commands ----

    def _seed_ids(self, board_last: int) -> None:
        """Command ids go on from the board's last one, so a new host never repeats it by chance."""
        self._next_id = board_last % 65535 + 1
        self._ids_seeded = True

    def _take_id(self) -> int:
        if not self._ids_seeded:
            self.read_status()
        cid = self._next_id
        self._next_id = cid % 65535 + 1
        return cid

    def command(self, code: int, *args: int) -> None:
        """Run a command exactly once: written with its id and read back acknowledged (FC23);
        raise CommandRefused on refusal, LinkDown when the board stays silent (then it may or may
        not have run: the status's last_cmd_id tells)."""
        name, words = command_words(code, *args)
        cid = self._take_id()
        self.commands_sent += 1
        ack = self.t.write_read(R.HR_CMD_ID, [cid] + words, R.HR_ACK, R.ACK_COUNT,
                                lambda r: r[0] == cid, f"running command {name} (id {cid})")
        err = ack[1]
        if err != C.OK:
            reason = C.ERR_NAMES[err] if err < len(C.ERR_NAMES) else f"error {err}"
            raise CommandRefused(name, err, reason, f"command id {cid}")

    def goto_radec(self, ra_mas: int, dec_mas: int) -> None:
        _check_range("ra_mas", ra_mas, 0, REV_MAS - 1, "mas")
        _check_range("dec_mas", dec_mas, -REV_MAS // 2, REV_MAS // 2, "mas")
        self.command(R.CMD_GOTO_RADEC, ra_mas, dec_mas)

    def goto_hadec(self, ha_mas: int, dec_mas: int, track: bool = True) -> None:
        _check_range("ha_mas", ha_mas, -REV_MAS + 1, REV_MAS - 1, "mas")
        _check_range("dec_mas", dec_mas, -REV_MAS // 2, REV_MAS // 2, "mas")
        self.command(R.CMD_GOTO_HADEC, ha_mas, dec_mas, int(bool(track)))

    def goto_axes(self, x_ra: int, x_dec: int, track: bool = False) -> None:
        _check_range("x_ra", x_ra, -(1 << 31), (1 << 31) - 1, "pulses")
        _check_range("x_dec", x_dec, -(1 << 31), (1 << 31) - 1, "pulses")
        self.command(R.CMD_GOTO_AXES, x_ra, x_dec, int(bool(track)))

    def offset_axes(self, dx_ra: int, dx_dec: int) -> None:
        """Move the axes by pulses (a tracking axis against the tracked sky); 0 leaves an axis alone."""
        _check_range("dx_ra", dx_ra, -(1 << 31), (1 << 31) - 1, "pulses")
        _check_range("dx_dec", dx_dec, -(1 << 31), (1 << 31) - 1, "pulses")
        self.command(R.CMD_OFFSET_AXES, dx_ra, dx_dec)

    def shift_zero(self, d_ha_mas: int, d_dec_mas: int) -> None:
        """Add to the axes' zero constants (a Sync computed from a dated status)."""
        _check_range("d_ha_mas", d_ha_mas, -REV_MAS // 2 + 1, REV_MAS // 2, "mas")
        _check_range("d_dec_mas", d_dec_mas, -REV_MAS // 2 + 1, REV_MAS // 2, "mas")
        self.command(R.CMD_SHIFT_ZERO, d_ha_mas, d_dec_mas)

    def sync_ra(self, ra_mas: int) -> None:
        _check_range("ra_mas", ra_mas, 0, REV_MAS - 1, "mas")
        self.command(R.CMD_SYNC_RA, ra_mas)

    def sync_ha(self, ha_mas: int) -> None:
        _check_range("ha_mas", ha_mas, -REV_MAS // 2, REV_MAS // 2, "mas")
        self.command(R.CMD_SYNC_HA, ha_mas)

    def abort(self) -> None:
        self.command(R.CMD_ABORT)

    def stop_slew(self) -> None:
        self.command(R.CMD_STOP_SLEW)

    def set_tracking(self, on: bool) -> None:
        self.command(R.CMD_TRACKING, int(bool(on)))

    def set_track_rate(self, axis: int, rate_hz: Fraction) -> None:
        hz, frac, den = self._rate_words("rate_hz", rate_hz, -65536, 65535)
        self.command(R.CMD_TRACK_RATE, _check_range("axis", axis, 0, 1, ""), hz, frac, den - 1)

    def set_guide_rate(self, axis: int, rate_hz: Fraction, channel: int = 0) -> None:
        hz, frac, den = self._rate_words("guide rate", rate_hz, 0, 65535)
        self.command(R.CMD_GUIDE_RATE, _check_range("axis", axis, 0, 1, ""), hz, frac, den - 1,
                     _check_range("channel", channel, 0, 1, ""))

    def pulse_axis(self, axis: int, channel: int, direction: int, duration_ms: int) -> None:
        """A guide pulse on one axis's guide channel; direction +1/-1 in machine sense."""
        _check_range("axis", axis, 0, 1, "")
        _check_range("channel", channel, 0, 1, "")
        if direction not in (1, -1):
            raise ValueError(f"direction {direction!r}: +1 or -1 (machine sense)")
        _check_range("duration_ms", duration_ms, 1, 65535, "ms")
        self.command(R.CMD_PULSE_AXIS, axis, channel, direction, duration_ms)

    def segment(self, axis: int, t_ms: int, x: Fraction, rate_hz: Fraction, g_ref: int) -> None:
        """Seed 002 P2-7 streamed: at board UT1 t_ms (ms of day) the axis's object counter is x
        (pulses, to 1/65536; plus the guide displacement since the status that gave g_ref), then
        moves at rate_hz."""
        _check_range("axis", axis, 0, 1, "")
        _check_range("t_ms", t_ms, 0, 86399999, "ms of day")
        x16 = math.floor(Fraction(x) * 65536)
        xi, xf = x16 >> 16, x16 & 0xFFFF
        _check_range("x", xi, -(1 << 31), (1 << 31) - 1, "pulses")
        _check_range("g_ref", g_ref, -(1 << 31), (1 << 31) - 1, "pulses")
        hz, frac, den = self._rate_words("segment rate", rate_hz, -65536, 65535)
        self.command(R.CMD_SEGMENT, axis, t_ms, xi, xf, hz, frac, den - 1, g_ref)

    @staticmethod
    def _rate_words(name: str, rate: Fraction, lo: int, hi: int) -> tuple[int, int, int]:
        r = Fraction(rate).limit_denominator(65536)
        hz = r.numerator // r.denominator
        if not lo <= hz <= hi:
            raise ValueError(f"{name} = {float(rate):.6f} pulses/s out of range {lo}..{hi} pulses/s")
        return hz, r.numerator - hz * r.denominator, r.denominator

    def pulse_guide(self, direction: int, duration_ms: int) -> None:
        _check_range("direction", direction, 0, 3, "(0 N, 1 S, 2 E, 3 W)")
        _check_range("duration_ms", duration_ms, 1, 65535, "ms")
        self.command(R.CMD_PULSE_GUIDE, direction, duration_ms)

    def pec_term(self, axis: int, slot: int, period_pulses: Fraction, a: int, b: int,
                 index: bool = False) -> None:
        """One PEC term: period in pulses of the motor coordinate (exact fraction, below 2**29
        pulses, denominator up to 65535), amplitudes a (cos), b (sin) in 2**-shift pulses."""
        _check_range("axis", axis, 0, 1, "")
        _check_range("slot", slot, 0, 11, "")
        _check_range("a", a, -32767, 32767, "units of 2**-shift pulses")
        _check_range("b", b, -32767, 32767, "units of 2**-shift pulses")
        pn, pd = pec_period_words(period_pulses)
        self.command(R.CMD_PEC_TERM, axis, slot, pn, pd, a, b, int(bool(index)))

    def pec_clear_slot(self, axis: int, slot: int) -> None:
        self.command(R.CMD_PEC_TERM, _check_range("axis", axis, 0, 1, ""), _check_range("slot", slot, 0, 11, ""),
                     0, 1, 0, 0, 0)

    def pec_config(self, axis: int, shift: int, play: bool) -> None:
        self.command(R.CMD_PEC_CONFIG, _check_range("axis", axis, 0, 1, ""),
                     _check_range("shift", shift, 0, 12, ""), int(bool(play)))

    def pec_clear(self, axis: int) -> None:
        self.command(R.CMD_PEC_CLEAR, _check_range("axis", axis, 0, 1, ""))

    def set_backlash(self, axis: int, pulses: int, rate_hz: int) -> None:
        """Backlash B (pulses, 0 = off) taken up at rate_hz pulses/s on every reversal."""
        self.command(R.CMD_BACKLASH, _check_range("axis", axis, 0, 1, ""),
                     _check_range("backlash", pulses, 0, 65535, "pulses"),
                     _check_range("take-up rate", rate_hz, 1 if pulses else 0, 65535, "pulses/s"))

    def set_axis_limits(self, axis: int, x_lo: int, x_hi: int) -> None:
        """Run-time software limits in machine coordinates (0, 0: the profile's)."""
        self.command(R.CMD_AXIS_LIMITS, _check_range("axis", axis, 0, 1, ""),
                     _check_range("x_lo", x_lo, -(1 << 31), (1 << 31) - 1, "pulses"),
                     _check_range("x_hi", x_hi, -(1 << 31), (1 << 31) - 1, "pulses"))

    def park(self) -> None:
        self.command(R.CMD_PARK)

    def unpark(self) -> None:
        self.command(R.CMD_UNPARK)

    def calibrate(self) -> None:
        self.command(R.CMD_CALIBRATE)

    def clear_fault(self) -> None:
        self.command(R.CMD_CLEAR_FAULT)

    def set_kx(self, ppr: Fraction) -> None:
        f = Fraction(ppr)
        if f <= 0 or f.denominator >= (1 << 32) or f.numerator >= (1 << 64):
            raise ValueError(f"pulses per revolution {ppr} must be a positive fraction with a 64-bit "
                             "numerator and a 32-bit denominator")
        self.command(R.CMD_SET_KX, f.numerator, f.denominator)

    def set_utc(self, when: dt.datetime, dut1_s: float = 0.0, longitude_deg: float = 0.0) -> None:
        """Set the board clock from a timezone-aware UTC instant, DUT1 (s) and longitude (deg E)."""
        if when.tzinfo is None:
            raise ValueError("set_utc needs a timezone-aware datetime (UTC)")
        if not -0.9 <= dut1_s <= 0.9:
            raise ValueError(f"dut1_s = {dut1_s} s out of range -0.9..0.9 s")
        if not -180.0 < longitude_deg <= 180.0:
            raise ValueError(f"longitude_deg = {longitude_deg} out of range -180..180 deg (east +)")
        d = when.astimezone(dt.UTC) - J2000
        ms = d.seconds * 1000 + d.microseconds // 1000
        self.command(R.CMD_SET_UTC, d.days, ms, int(round(dut1_s * 1000)),
                     int(round(longitude_deg * 3_600_000)))

    def shift_clock(self, d_us: int) -> None:
        """Move the board's UT1 clock (and its sidereal time) by d_us microseconds, |d| <= 10 s."""
        _check_range("d_us", d_us, -R.SHIFT_CLOCK_MAX_US, R.SHIFT_CLOCK_MAX_US, "us")
        self.command(R.CMD_SHIFT_CLOCK, d_us)

    def set_inputs(self, st4: bool, pad: bool, pad_rate: int) -> None:
        """Switch the board's ST-4 port and hand pad on or off and set the pad's rate
        (regmap.PAD_RATE_*: 0 guide, 1 centre, 2 slew)."""
        _check_range("pad_rate", pad_rate, R.PAD_RATE_GUIDE, R.PAD_RATE_SLEW, "")
        self.command(R.CMD_SET_INPUTS, 1 if st4 else 0, 1 if pad else 0, pad_rate)

    # ---- configuration (profile values, behind the unlock sequence) ----

    def read_config(self, staged: bool = False) -> tuple[dict, dict]:
        """The profiles the board runs now (both axes, one read); staged=True: the ones staged
        for the next commit instead."""
        off, n = config_words_span()
        w = self.read_holding(R.HR_CONFIG_RA if staged else R.HR_ACTIVE_RA, n)
        return decode_profile(w[:profile_words()]), decode_profile(w[off:off + profile_words()])

    def config_error(self) -> str:
        """The board's own words for its last refused commit (field, value, allowed range)."""
        w = self.read_holding(R.HR_CFG_ERROR, R.CFG_ERROR_REGS)
        return bytes(b for v in w for b in (v >> 8, v & 0xFF)).split(b"\0", 1)[0].decode("ascii", "replace")

    def write_config(self, ra: dict, dec: dict) -> None:
        """Validate on the host (same rules as the board), unlock, stage and commit.

        The board stores the profiles atomically; they take effect at its next start.
        """
        import profiles
        from axis.config import AxisConfig
        for p, name in ((ra, "ra"), (dec, "dec")):
            profiles.validate(dict(p), name)       # ValueError naming the field and range
            AxisConfig(p, name)
        self.write_holding(R.HR_UNLOCK, [R.UNLOCK_1])
        self.write_holding(R.HR_UNLOCK, [R.UNLOCK_2])
        for base, p in ((R.HR_CONFIG_RA, ra), (R.HR_CONFIG_DEC, dec)):
            words: list[int] = []
            for f in profiles.FIELDS:
                words += _words("s32", p[f[0]])
            self.write_holding(base, words)
        try:
            self.write_holding(R.HR_CONFIG_CMD, [R.CFG_COMMIT])
        except ModbusExceptionError as e:
            err = self.read_input(R.IN_LAST_RESULT, 1)[0]
            why = self.config_error() if err == C.ERR_RANGE else ""
            raise CommandRefused("config commit", err, C.ERR_NAMES[err],
                                 why or f"Modbus exception {e.code:02d}") from None

    def watchdog_ms(self, ms: int | None = None) -> int:
        if ms is not None:
            self.write_holding(R.HR_WATCHDOG_MS, [_check_range("watchdog_ms", ms, 0, 65535, "ms")])
        return self.read_holding(R.HR_WATCHDOG_MS, 1)[0]
