"""The firmware's per-axis HAL interface, implemented on simulated hardware."""

from __future__ import annotations

from sim.pulse_engine import SimPulseEngine
from sim.sensors import AbsoluteEncoder, LimitSwitches
from sim.servo import ServoAxis


class SimAxisHal:
    """Duck-typed like the board HAL: the firmware cannot tell the difference."""

    def __init__(self, engine: SimPulseEngine, servo: ServoAxis,
                 encoder: AbsoluteEncoder, switches: LimitSwitches):
        self.engine = engine
        self.servo = servo
        self.encoder = encoder
        self.switches = switches

    def set_rate(self, hz: int, frac: int, den: int) -> None:
        self.engine.set_rate(hz, frac, den)

    def count(self) -> int:
        return self.engine.count()

    def limit_pos(self) -> bool:
        return self.switches.pos(self.servo.axis_arcsec)

    def limit_neg(self) -> bool:
        return self.switches.neg(self.servo.axis_arcsec)

    def abs_code(self) -> int:
        return self.encoder.read(self.servo.axis_arcsec)

    def drive_alarm(self) -> bool:
        return self.servo.alarm

    def torque_mnm(self) -> int:
        return int(round(self.servo.torque_nm * 1000))


class SimSafety:
    """The board's safety I/O on simulated hardware (firmware/hal_rp2.py's Safety): the
    emergency-stop loop a test or an operator opens (``opened``), and each axis's drive enable
    output, which powers that axis's simulated servo. ``log`` keeps (board us, axis, on)."""

    def __init__(self, clock, parts):
        self.clock = clock
        self.parts = parts                   # [(servo, engine)] for RA, Dec
        self.opened = False
        self.enabled = [False, False]
        self.log: list = []

    def estop_open(self) -> bool:
        return self.opened

    def drive(self, axis: int, on: bool) -> None:
        self.enabled[axis] = on
        self.log.append((self.clock.t_us, axis, on))
        servo, engine = self.parts[axis]
        servo.set_enabled(on, engine.position())


class SimOperatorIo:
    """The ST-4 guide port and the hand pad wired to the simulated board (hal_rp2.OperatorIo):
    each input is a pin held pressed from one board instant to another, which the firmware
    samples once a tick, as it samples the expander's pins on the Pico.  Bits as regmap.INP_*.
    ``edges`` keeps (board us, bit number, pressed) of every pin change; ``reachable`` False is
    an expander that does not answer."""

    def __init__(self, clock):
        self.clock = clock
        self.pressed = 0
        self.release_at: dict = {}          # bit number -> board us of a timed press's release
        self.reachable = True
        self.edges: list = []

    def press(self, bit: int, duration_us: int | None = None) -> None:
        """Pull input ``bit`` low now, for duration_us (None: until release())."""
        now = self.clock.t_us
        if not self.pressed & (1 << bit):
            self.pressed |= 1 << bit
            self.edges.append((now, bit, True))
        if duration_us is None:
            self.release_at.pop(bit, None)
        else:
            self.release_at[bit] = now + int(duration_us)

    def release(self, bit: int, at_us: int | None = None) -> None:
        if self.pressed & (1 << bit):
            self.pressed &= ~(1 << bit)
            self.edges.append((self.clock.t_us if at_us is None else at_us, bit, False))
        self.release_at.pop(bit, None)

    def is_pressed(self, bit: int) -> bool:
        self._expire()
        return bool(self.pressed & (1 << bit))

    def _expire(self) -> None:
        now = self.clock.t_us
        for bit, t in list(self.release_at.items()):
            if t <= now:
                self.release(bit, t)

    def read(self) -> int:
        self._expire()
        return self.pressed if self.reachable else -1
