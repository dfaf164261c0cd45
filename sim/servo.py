"""Simulated PMSM servo drive train: electronic gear, motor, gearbox, worm, axis.

Models what seed 000 §3 describes of the MTM-500 RA axis: the servo turns
one motor revolution per C*k/j Step pulses (eq 13), follows the command with
a first-order lag (the following error), drives the worm through the
planetary gearbox; the worm pair has backlash and the drive train a periodic
error (default 1" at a 55 s period, seed 000 §6, plus a worm-period component).  The motor
torque comes from inertia, unbalance and friction (§3.2); above the peak
torque for longer than the overload time the drive raises an alarm and stops.

Angles are float arcseconds of axis angle counted from the reference point
(hour angle 18h for RA).  The firmware never sees these: only pulses in,
switches and encoder codes out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from host.units import SIDEREAL_DAY_S

ARCSEC_PER_REV = 1_296_000.0


@dataclass
class PeriodicTerm:
    amplitude_arcsec: float
    cycles_per_axis_rev: float
    phase_rad: float = 0.0


def default_pe() -> list[PeriodicTerm]:
    """Seed 000 §6's 1" at a 55 s period (a part the paper does not name: 55 s is neither the
    worm's 254.9 s nor the motor's 25.5 s, docs/pec.md), plus the worm's own error, locked to
    the worm (338 cycles per axis turn): 1.2" fundamental and 0.3" second harmonic."""
    return [PeriodicTerm(1.0, SIDEREAL_DAY_S / 55.0, 0.0),
            PeriodicTerm(1.2, 338.0, 0.7),
            PeriodicTerm(0.3, 676.0, 2.1)]


@dataclass
class Mechanics:
    egear_c: int = 112000
    egear_j: int = 2021
    egear_k: int = 46
    gearbox_ratio: float = 10.0          # true ratios: may differ from the profile's
    worm_ratio: float = 338.0
    servo_lag_s: float = 0.003
    motor_encoder_bits: int = 17
    backlash_arcsec: float = 4.0
    pe: list = field(default_factory=default_pe)
    unbalance_worm_nm: float = 0.8       # worm-shaft torque from the unbalance, at 90 deg off balance
    balance_angle_arcsec: float = 324000.0   # axis angle of zero unbalance torque (RA: HA 0h)
    coulomb_motor_nm: float = 0.085
    viscous_motor_nm_s: float = 8.5e-4   # per rad/s of motor speed
    inertia_motor_kgm2: float = 2.5e-5
    inertia_axis_kgm2: float = 400.0
    gear_efficiency: float = 0.98
    peak_torque_nm: float = 6.9          # 3x the 2.3 N*m rating of the HANPOSE 60SS40
    overload_s: float = 0.02
    start_arcsec: float = 324000.0       # axis angle at power-on (RA: HA 0h)

    @property
    def pulses_per_motor_rev(self) -> float:
        return self.egear_c * self.egear_k / self.egear_j

    @property
    def total_ratio(self) -> float:
        return self.gearbox_ratio * self.worm_ratio


class ServoAxis:
    def __init__(self, mech: Mechanics):
        self.m = mech
        self.motor_rev = 0.0             # actual motor angle, revolutions
        self.motor_rev_s = 0.0
        self.cmd_rev = 0.0
        self.worm_arcsec = mech.start_arcsec   # worm-side position in axis arcsec
        self.axis_arcsec = mech.start_arcsec   # true axis angle
        self.torque_nm = 0.0
        self.alarm = False
        self.enabled = True              # the drive's enable input (SON): off, the motor is free
        self._over_s = 0.0
        self._started = False
        self._rev_offset = 0.0           # motor revolutions not explained by the current gear

    def set_egear(self, j: int, k: int, pulses_now: float) -> None:
        """Reprogram the drive's electronic gear: later pulses use j/k, the motor does not jump."""
        cmd_now = self._rev_offset + pulses_now / self.m.pulses_per_motor_rev
        self.m.egear_j, self.m.egear_k = j, k
        self._rev_offset = cmd_now - pulses_now / self.m.pulses_per_motor_rev

    def set_enabled(self, on: bool, pulses_now: float) -> None:
        """The drive's enable input: off, the motor stops and ignores pulses; on again, the drive
        holds where the motor is and counts the pulses from there (no catch-up jump)."""
        if on and not self.enabled:
            self._rev_offset = self.motor_rev - pulses_now / self.m.pulses_per_motor_rev
            self.cmd_rev = self.motor_rev
        self.enabled = on

    def turn_by_hand(self, axis_arcsec: float) -> None:
        """Someone turns the axis while its drive is off (the motor and worm follow)."""
        if self.enabled:
            raise RuntimeError("a powered servo holds its axis: turn it by hand only with the drive off")
        d_rev = axis_arcsec / ARCSEC_PER_REV * self.m.total_ratio
        self.motor_rev += d_rev
        self.cmd_rev = self.motor_rev
        self.worm_arcsec += axis_arcsec
        self.axis_arcsec += axis_arcsec

    def pe_arcsec(self, worm_arcsec: float) -> float:
        a = 0.0
        for t in self.m.pe:
            a += t.amplitude_arcsec * math.sin(
                2 * math.pi * t.cycles_per_axis_rev * worm_arcsec / ARCSEC_PER_REV + t.phase_rad)
        return a

    def step(self, dt_s: float, pulses: float) -> None:
        """Advance dt_s with the pulse engine at phase ``pulses`` (end of step)."""
        m = self.m
        cmd = self._rev_offset + pulses / m.pulses_per_motor_rev
        if not self._started:
            self._started = True
            self.cmd_rev = self.motor_rev = cmd
            return
        if dt_s <= 0:
            return
        if self.alarm or not self.enabled:
            self.motor_rev_s = 0.0
            self.cmd_rev = cmd
            return
        v_cmd = (cmd - self.cmd_rev) / dt_s
        # exact first-order lag response to a ramp over the step
        tau = m.servo_lag_s
        decay = math.exp(-dt_s / tau)
        lag_old = self.cmd_rev - self.motor_rev
        lag_new = v_cmd * tau + (lag_old - v_cmd * tau) * decay
        new_rev = cmd - lag_new
        q = 1 << m.motor_encoder_bits
        new_rev = round(new_rev * q) / q          # the drive settles to encoder counts
        speed = (new_rev - self.motor_rev) / dt_s
        accel = (speed - self.motor_rev_s) / dt_s
        self.motor_rev = new_rev
        self.motor_rev_s = speed
        self.cmd_rev = cmd
        # worm side, in axis arcsec, plus the periodic error of the train
        worm = m.start_arcsec + new_rev / m.total_ratio * ARCSEC_PER_REV
        self.worm_arcsec = worm
        w = worm + self.pe_arcsec(worm)
        half = m.backlash_arcsec / 2
        if self.axis_arcsec < w - half:
            self.axis_arcsec = w - half
        elif self.axis_arcsec > w + half:
            self.axis_arcsec = w + half
        self._torque(speed, accel, dt_s)

    def _torque(self, speed_rev_s: float, accel_rev_s2: float, dt_s: float) -> None:
        m = self.m
        w = 2 * math.pi * speed_rev_s
        a = 2 * math.pi * accel_rev_s2
        ang = 2 * math.pi * (self.axis_arcsec - m.balance_angle_arcsec) / ARCSEC_PER_REV
        load = m.unbalance_worm_nm * math.sin(ang) / (m.gear_efficiency * m.gearbox_ratio)
        inertia = (m.inertia_motor_kgm2 + m.inertia_axis_kgm2 / (m.total_ratio ** 2)) * a
        friction = (m.coulomb_motor_nm * (1 if w > 1e-6 else -1 if w < -1e-6 else 0)
                    + m.viscous_motor_nm_s * w)
        self.torque_nm = load + inertia + friction
        if abs(self.torque_nm) > m.peak_torque_nm:
            self._over_s += dt_s
            if self._over_s >= m.overload_s:
                self.alarm = True
        else:
            self._over_s = 0.0
