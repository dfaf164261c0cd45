"""A simulated board: the unchanged firmware Mount wired to simulated hardware.

``Board`` owns the virtual clock, both axes' pulse engines, servo models,
encoders and limit switches, and steps them with the firmware's control tick,
as fast as the host allows.  Scenario helpers (calibrate, run_until, set the
time) keep tests short.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Callable
from dataclasses import dataclass

import profiles as fw_profile  # firmware/profiles.py
from axis import codes as C
from mount import Mount

import sim  # noqa: F401  (puts firmware/ on sys.path)
from sim.clock import TICKS_PERIOD, VirtualClock
from sim.hal import SimAxisHal, SimOperatorIo, SimSafety
from sim.pulse_engine import SimPulseEngine
from sim.sensors import AbsoluteEncoder, LimitSwitches
from sim.servo import Mechanics, ServoAxis
from sim.uart import SimUart

J2000_DATE = _dt.datetime(2000, 1, 1, tzinfo=_dt.UTC)


@dataclass
class AxisSim:
    profile: dict
    mech: Mechanics
    switch_neg_deg: float
    switch_pos_deg: float
    edge_noise_counts: float = 0.25
    encoder_zero_arcsec: float = 0.0


def default_ra() -> AxisSim:
    return AxisSim(dict(fw_profile.RA_DEFAULT), Mechanics(start_arcsec=90 * 3600.0), 5.0, 355.0)


def default_dec() -> AxisSim:
    return AxisSim(dict(fw_profile.DEC_DEFAULT),
                   Mechanics(start_arcsec=145 * 3600.0, unbalance_worm_nm=0.2, pe=[]), 3.0, 357.0)


def altaz_axes() -> tuple[AxisSim, AxisSim]:
    """An alt-azimuth fork on the same drive trains: azimuth (the cable-wrap reference point, never
    crossed, at north; travel 7.5..352.5 deg) and altitude (-5..90 deg); both axes track only at the
    rates the host streams (tracks_sidereal = 0), following them by seed 002's law (firmware
    profiles AZ_DEFAULT / ALT_DEFAULT)."""
    az = dict(fw_profile.AZ_DEFAULT)
    alt = dict(fw_profile.ALT_DEFAULT)
    return (AxisSim(az, Mechanics(start_arcsec=180 * 3600.0, unbalance_worm_nm=0.0), 5.0, 355.0),
            AxisSim(alt, Mechanics(start_arcsec=55 * 3600.0, unbalance_worm_nm=0.2, pe=[],
                                   balance_angle_arcsec=100 * 3600.0), 3.0, 103.0))


@dataclass
class SimAxisParts:
    engine: SimPulseEngine
    servo: ServoAxis
    encoder: AbsoluteEncoder
    switches: LimitSwitches
    hal: SimAxisHal


class Board:
    def __init__(self, ra: AxisSim | None = None, dec: AxisSim | None = None,
                 seed: int | None = None, start_us: int = TICKS_PERIOD - 30_000_000,
                 link: bool = False, unit_id: int = 1, baud: int = 115200,
                 config_dir: str | None = None, flash=None):
        # seed: the simulated hardware's noise (encoder edges) and the boot id's; without one the
        # hardware is seed 1's and the boot id's noise fresh in every process, as a board's ROSC
        self._seed = 1 if seed is None else seed
        self._seeded = seed is not None
        seed = self._seed
        self.unit_id, self.baud = unit_id, baud
        self.ra_sim = ra or default_ra()
        self.dec_sim = dec or default_dec()
        self.clock = VirtualClock(start_us)
        self.t0_us = start_us
        self.store = None
        self.flash = None
        if link:
            # as on the board: the stored configuration (if valid) decides the profiles; with
            # none stored, the profiles this board was built with (its firmware defaults)
            self._open_store(config_dir, flash)
            stored = self.store.load()
            if not self.store.defaults:
                self.ra_sim.profile, self.dec_sim.profile = stored
        self.parts = {}
        for i, (name, a) in enumerate((("ra", self.ra_sim), ("dec", self.dec_sim))):
            fw_profile.validate(a.profile, name)
            engine = SimPulseEngine(self.clock, a.profile["pulse_max_hz"])
            servo = ServoAxis(a.mech)
            enc = AbsoluteEncoder(a.profile["abs_encoder_bits"], a.encoder_zero_arcsec,
                                  a.edge_noise_counts, seed * 7919 + i)
            sw = LimitSwitches(a.switch_neg_deg * 3600.0, a.switch_pos_deg * 3600.0)
            self.parts[name] = SimAxisParts(engine, servo, enc, sw, SimAxisHal(engine, servo, enc, sw))
        # the emergency-stop loop (self.safety.opened) and the drives' enable outputs
        self.safety = SimSafety(self.clock, [(self.parts[n].servo, self.parts[n].engine) for n in ("ra", "dec")])
        # the ST-4 guide port and the hand pad (the simulated guide camera drives the ST-4 pins)
        self.operator_io = SimOperatorIo(self.clock)
        self.mount = Mount(self.ra_sim.profile, self.dec_sim.profile,
                           self.parts["ra"].hal, self.parts["dec"].hal, VirtualClock.ticks_diff,
                           self.clock.ticks_us, self.safety, self.operator_io)
        self.tick_us = self.ra_sim.profile["tick_ms"] * 1000
        self.ticks = 0
        self.observers: list[Callable[[Board], None]] = []
        self.link = None
        self.uart: SimUart | None = None
        self.link_poll_us = 500          # the board's main loop polls the UART this often
        from regmap import HR_WATCHDOG_MS
        self._hr_watchdog = HR_WATCHDOG_MS
        if link:
            self._build_link(unit_id, baud)
        self.mount.tick(self.clock.ticks_us())
        self._last_tick_us = self.clock.t_us
        for p in self.parts.values():
            p.servo.step(0.0, p.engine.position())

    def _open_store(self, config_dir: str | None, flash) -> None:
        from config_store import ConfigStore, FileFs

        from sim.flash import SimFlash
        if flash is not None:
            fs = flash
        elif config_dir:
            fs = FileFs(config_dir.rstrip("/") + "/")
        else:
            fs = SimFlash()
        self.flash = fs
        self.store = ConfigStore(fs)

    def _build_link(self, unit_id: int, baud: int) -> None:
        from link import Link
        self.uart = SimUart(self.clock, baud)
        import os
        import random

        from bootcount import next_boot_id
        # as the board does (hal_rp2.boot_id): a power-up counter in its flash mixed with noise -
        # fresh from os.urandom in every process, or drawn from the seed where a test asked for one
        noise = (random.Random(self._seed * 1_000_003 + self.clock.t_us).randbytes(4) if self._seeded
                 else os.urandom(4))
        boot_id = next_boot_id(self.flash, noise)
        self.link = Link(self.mount, self.uart, self.store, self.ra_sim.profile, self.dec_sim.profile,
                         unit_id, baud, self.clock.ticks_us, VirtualClock.ticks_diff, boot_id)

    # ---- stepping ----

    def step(self, n: int = 1, tick_us: int | None = None) -> None:
        """Run n control ticks of tick_us (default: the profile's tick)."""
        dt = tick_us or self.tick_us
        for _ in range(n):
            self._tick_after(dt)

    def _tick_after(self, dt: int) -> None:
        """Advance dt us (polling the link on the way, as the board's loop does), then tick."""
        link = self.link
        if link is not None:
            sub = self.link_poll_us
            done = 0
            end = self.clock.t_us + dt
            while done + sub < dt and not self.link_quiet(end):
                self.clock.advance(sub)
                done += sub
                link.poll()
                self.uart.flush_due()
            self.clock.advance(dt - done)
        else:
            self.clock.advance(dt)
        dt_s = (self.clock.t_us - self._last_tick_us) / 1e6    # physics since the last tick
        for p in self.parts.values():
            p.servo.step(dt_s, p.engine.position())
        self.mount.tick(self.clock.ticks_us())
        if link is not None:
            link.poll()
            self.uart.flush_due()
        self.ticks += 1
        self._last_tick_us = self.clock.t_us
        for cb in self.observers:
            cb(self)

    def link_quiet(self, until_us: int | None = None) -> bool:
        """Nothing for the firmware's link to do until the host sends, up to until_us (default
        now): no byte on its way in, no frame half read, no reply on the wire, and the
        host-silence watchdog (a slew stopped after HR_WATCHDOG_MS of silence) unable to trip
        before until_us.  A poll then changes nothing (link.py), so the loop's polls between ticks
        are skipped - only feeding the UART ends quiet, and that happens between advances - and a
        run is the same to the microsecond, only faster."""
        u = self.uart
        slave = self.link.slave
        if u._queue or u._outbox or slave.n:
            return False
        m = self.mount
        if m.ra.mode != C.MODE_SLEWING and m.dec.mode != C.MODE_SLEWING:
            return True
        timeout_ms = self.link.bank.hold[self._hr_watchdog]
        if timeout_ms == 0 or not slave.valid_seen:
            return True
        end = self.clock.t_us if until_us is None else until_us
        silent_us = VirtualClock.ticks_diff(end % TICKS_PERIOD, slave.last_valid_us)
        return silent_us <= timeout_ms * 1000

    def advance_to(self, t_us: int) -> None:
        """Real-time pacing: run every tick due by t_us, and poll the link up to t_us."""
        while self.clock.t_us < t_us:
            due = self._last_tick_us + self.tick_us
            if due <= t_us:
                self._tick_after(due - self.clock.t_us)
            elif self.link is None or self.link_quiet(t_us):
                self.clock.advance(t_us - self.clock.t_us)
            else:
                step = min(self.link_poll_us, t_us - self.clock.t_us)
                self.clock.advance(step)
                self.link.poll()
                self.uart.flush_due()

    def run(self, seconds: float, tick_us: int | None = None) -> None:
        dt = tick_us or self.tick_us
        self.step(int(round(seconds * 1e6 / dt)), dt)

    def run_until(self, pred: Callable[[Board], bool], timeout_s: float) -> float:
        """Step until pred(board) holds; return the simulated seconds taken."""
        t0 = self.clock.t_us
        limit = t0 + int(timeout_s * 1e6)
        while not pred(self):
            if self.clock.t_us >= limit:
                raise TimeoutError(f"condition not reached within {timeout_s} s simulated")
            self.step()
        return (self.clock.t_us - t0) / 1e6

    # ---- scenario helpers ----

    @property
    def elapsed_s(self) -> float:
        return (self.clock.t_us - self.t0_us) / 1e6

    @property
    def ra(self):
        return self.mount.ra

    @property
    def dec(self):
        return self.mount.dec

    def calibrate(self, timeout_s: float = 600.0) -> float:
        err = self.mount.calibrate()
        if err:
            raise RuntimeError(f"calibrate refused: {C.ERR_NAMES[err]}")
        return self.run_until(lambda b: b.ra.mode != C.MODE_CALIBRATING
                              and b.dec.mode != C.MODE_CALIBRATING
                              and b.ra.mode != C.MODE_STOPPING and b.dec.mode != C.MODE_STOPPING,
                              timeout_s)

    def set_time(self, when: _dt.datetime, longitude_deg: float = 34.0160) -> int:
        """Set the board's UT1 (DUT1 taken as 0) and site longitude (east +)."""
        d = when.astimezone(_dt.UTC) - J2000_DATE
        day = d.days
        ms = d.seconds * 1000 + d.microseconds // 1000
        return self.mount.set_ut1(day, ms, int(round(longitude_deg * 3_600_000)))

    def power_cycled(self) -> Board:
        """The same telescope after its board lost power and came back: the axes stand
        where they stood, the flash keeps what was written, everything in RAM is gone
        (calibration, time, Sync, park position, guide pulses).  The clock goes on."""
        import dataclasses
        axes = []
        for name, a in (("ra", self.ra_sim), ("dec", self.dec_sim)):
            mech = dataclasses.replace(a.mech, start_arcsec=self.parts[name].servo.axis_arcsec)
            axes.append(dataclasses.replace(a, mech=mech, profile=dict(a.profile)))
        return Board(axes[0], axes[1], seed=self._seed + 1 if self._seeded else None, start_us=self.clock.t_us,
                     link=self.link is not None, unit_id=self.unit_id, baud=self.baud, flash=self.flash)

    def true_angle_arcsec(self, axis: str) -> float:
        return self.parts[axis].servo.axis_arcsec

    def machine_arcsec(self, axis: str) -> float:
        ax = getattr(self.mount, axis)
        return ax.x * 1_296_000.0 * ax.cfg.ppr_den / ax.cfg.ppr_num
