"""What every INDI device of the face shares: a client's write checked and dispatched to one method
(``_<vector name>``), its refusal kept as the vector's Alert until the next accepted write, the
number and switch parsing of INDI's clients, and the guider's timed pulses."""

from __future__ import annotations

import math

from host.indi.vectors import ALERT, BUSY, OFF, OK, ON, switches, texts
from host.mount import errors as E


def base_vectors() -> list:
    """What INDI's DefaultDevice gives every device: CONNECTION and DRIVER_INFO."""
    return [switches("CONNECTION", "Connection", "Main Control", "rw", (("CONNECT", "Connect"),
                                                                      ("DISCONNECT", "Disconnect")), on="DISCONNECT"),
            texts("DRIVER_INFO", "Driver Info", "Connection", "ro",
                  (("DRIVER_NAME", "Name"), ("DRIVER_EXEC", "Exec"), ("DRIVER_VERSION", "Version"),
                   ("DRIVER_INTERFACE", "Interface")))]


class IndiDevice:
    name: str
    v: dict

    def __init__(self):
        self.alerts: dict = {}             # vector -> the refusal's text, until the next write succeeds

    def handle(self, name: str, values: dict) -> str | None:
        """Run a client's new*Vector (member name -> text). Refusals raise the domain's errors."""
        v = self.v
        if name not in v or v[name].perm == "ro":
            raise E.InvalidOperation(f"{self.name}.{name} cannot be written")
        vec = v[name]
        unknown = [k for k in values if k not in {mm.name for mm in vec.members}]
        if unknown:
            raise E.InvalidValue(f"{name} has no member {', '.join(unknown)}")
        try:
            self.check_write(name)
            msg = getattr(self, "_" + name.lower())(vec, values)
        except E.MountError as e:
            self.alerts[name] = str(e)
            raise
        self.alerts.pop(name, None)
        return msg

    def check_write(self, name: str) -> None:
        """A device that cannot take this write now raises (the default takes every write)."""

    def alert_state(self, name: str, state: str) -> str:
        return ALERT if name in self.alerts else state

    # ---- INDI's number and switch texts ----

    @staticmethod
    def _num(vec, values, member) -> float:
        if member not in values:
            return vec.member(member).value
        text = values[member]
        try:
            x = float(sexagesimal(text))
        except ValueError:
            raise E.InvalidValue(f"{vec.name}.{member} = {text!r}: not a number") from None
        if not math.isfinite(x):
            raise E.InvalidValue(f"{vec.name}.{member} = {text!r}: not a finite number")
        return x

    @staticmethod
    def _switch_on(vec, values) -> list:
        bad = [f"{k}={t!r}" for k, t in values.items() if t not in (ON, OFF)]
        if bad:
            raise E.InvalidValue(f"{vec.name}: a switch is On or Off, not {', '.join(bad)}")
        return [k for k, t in values.items() if t == ON]

    def _one_of(self, vec, values) -> str | None:
        on = self._switch_on(vec, values)
        if len(on) > 1:
            raise E.InvalidValue(f"{vec.name}: one of {', '.join(mm.name for mm in vec.members)} at a time")
        return on[0] if on else None

    def _select(self, vec, values) -> str | None:
        """A switch of the protocol's own state (what a coordinate write means, a frame type): the
        member chosen is on, the vector Ok."""
        what = self._one_of(vec, values)
        if what is not None:
            vec.select(what)
        vec.state = OK
        return what

    # ---- the guider interface (libindi indiguiderinterface.cpp) ----

    def pulse(self, direction: int, duration_ms: int) -> None:
        """Send one guide pulse: 0 N, 1 S, 2 E, 3 W."""
        raise NotImplementedError

    def _guide(self, vec, values, plus, minus, d_plus, d_minus):
        a, b = self._num(vec, values, plus), self._num(vec, values, minus)
        if a < 0 or b < 0 or a > 60000 or b > 60000:
            raise E.InvalidValue(f"{vec.name}: pulse lengths 0..60000 ms")
        if a and b:
            raise E.InvalidValue(f"{vec.name}: one direction a pulse")
        if a or b:
            self.pulse(d_plus if a else d_minus, int(round(a or b)))
            vec.set(BUSY, **{plus: a, minus: b})
        return None

    def _telescope_timed_guide_ns(self, vec, values):
        return self._guide(vec, values, "TIMED_GUIDE_N", "TIMED_GUIDE_S", 0, 1)

    def _telescope_timed_guide_we(self, vec, values):
        return self._guide(vec, values, "TIMED_GUIDE_W", "TIMED_GUIDE_E", 3, 2)

    def guide_vectors_done(self, pulsing: bool) -> None:
        """A written pulse stays Busy until the pulse has ended (pulsing False), then Ok."""
        for name in ("TELESCOPE_TIMED_GUIDE_WE", "TELESCOPE_TIMED_GUIDE_NS"):
            g = self.v.get(name)
            if g is None:
                continue
            if g.state == BUSY and not pulsing:
                g.set(OK, **{mm.name: 0.0 for mm in g.members})
            if name in self.alerts:
                g.state = ALERT


def sexagesimal(text: str) -> float:
    """INDI numbers may come as "12:30:00" or "12 30 00" as well as "12.5" (libindi's f_scansexa)."""
    t = text.strip()
    if ":" not in t and " " not in t:
        return float(t)
    parts = t.replace(":", " ").split()
    if not 1 <= len(parts) <= 3:
        raise ValueError(text)
    sign = -1.0 if parts[0].startswith("-") else 1.0
    vals = [abs(float(parts[0]))] + [float(p) for p in parts[1:]]
    if any(v < 0 for v in vals[1:]):
        raise ValueError(text)
    return sign * sum(v / 60 ** i for i, v in enumerate(vals))
