"""Virtual clock with MicroPython's ticks semantics; time moves only when stepped."""

TICKS_PERIOD = 1 << 30          # MicroPython's ticks wrap (most ports)
_HALF = TICKS_PERIOD // 2


class VirtualClock:
    """True time in integer microseconds; ticks_us() wraps like the board's."""

    def __init__(self, start_us: int = 0):
        self.t_us = start_us

    def advance(self, dt_us: int) -> None:
        if dt_us < 0:
            raise ValueError("time cannot go backwards")
        self.t_us += dt_us

    def ticks_us(self) -> int:
        return self.t_us % TICKS_PERIOD

    def ticks_ms(self) -> int:
        return (self.t_us // 1000) % TICKS_PERIOD

    @staticmethod
    def ticks_diff(a: int, b: int) -> int:
        d = (a - b) & (TICKS_PERIOD - 1)
        return d - TICKS_PERIOD if d >= _HALF else d

    @staticmethod
    def ticks_add(a: int, delta: int) -> int:
        return (a + delta) % TICKS_PERIOD

    @property
    def t_s(self) -> float:
        return self.t_us / 1e6
