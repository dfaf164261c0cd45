"""INDI property vectors as INDI's own base classes define them: a kind (Number, Switch, Text,
Light), a name, label, group, permission, a switch rule, members, a state (Idle, Ok, Busy, Alert).

A vector renders its definition (def*Vector, sent for getProperties) and its values (set*Vector,
sent when they change: ``changed()`` compares with what was last sent).
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field

from host.indi.wire import element, number_text, timestamp

IDLE, OK, BUSY, ALERT = "Idle", "Ok", "Busy", "Alert"
ON, OFF = "On", "Off"


@dataclass
class Member:
    name: str
    label: str
    value: object = None
    fmt: str = "%g"            # numbers: INDI's printf format ("%010.6m": sexagesimal)
    lo: float = 0.0
    hi: float = 0.0
    step: float = 0.0


@dataclass
class Vector:
    kind: str                  # Number, Switch, Text or Light
    name: str
    label: str
    group: str
    perm: str                  # ro, rw, wo
    members: list
    rule: str = "OneOfMany"    # switches: OneOfMany, AtMostOne, AnyOfMany
    state: str = IDLE
    timeout: int = 60
    sent: tuple | None = field(default=None, repr=False)

    def member(self, name: str) -> Member:
        for m in self.members:
            if m.name == name:
                return m
        raise KeyError(name)

    def set(self, state: str | None = None, **values) -> None:
        if state is not None:
            self.state = state
        for k, v in values.items():
            self.member(k).value = v

    def on(self) -> list:
        """A switch's members that are on."""
        return [m.name for m in self.members if m.value == ON]

    def select(self, name: str | None) -> None:
        """One member on (None: all off)."""
        for m in self.members:
            m.value = ON if m.name == name else OFF

    def blob(self, device: str, when: dt.datetime, member: str, data: bytes, fmt: str) -> str:
        """A setBLOBVector carrying data (base64) as member, format e.g. ".fits"."""
        import base64
        text = base64.b64encode(data).decode("ascii")
        one = element("oneBLOB", {"name": member, "size": len(data), "format": fmt}, text=text)
        return element("setBLOBVector", {"device": device, "name": self.name, "state": self.state,
                                         "timeout": self.timeout, "timestamp": timestamp(when)}, one) + "\n"

    def _text(self, m: Member) -> str:
        if self.kind == "Number":
            return number_text(m.value if m.value is not None else 0.0)
        if self.kind == "Switch":
            return m.value or OFF
        if self.kind == "BLOB":
            return ""
        if self.kind == "Light":
            return m.value or IDLE
        return "" if m.value is None else str(m.value)

    def definition(self, device: str, when: dt.datetime) -> str:
        attrs = {"device": device, "name": self.name, "label": self.label, "group": self.group,
                 "state": self.state, "timestamp": timestamp(when)}
        if self.kind != "Light":
            attrs["perm"] = self.perm
            attrs["timeout"] = self.timeout
        if self.kind == "Switch":
            attrs["rule"] = self.rule
        body = []
        for m in self.members:
            ma = {"name": m.name, "label": m.label}
            if self.kind == "Number":
                ma.update(format=m.fmt, min=number_text(m.lo), max=number_text(m.hi), step=number_text(m.step))
            body.append(element("def" + self.kind, ma, text=self._text(m)))
        self.sent = self._snapshot()
        return element(f"def{self.kind}Vector", attrs, "".join(body)) + "\n"

    def update(self, device: str, when: dt.datetime, message: str | None = None) -> str:
        attrs = {"device": device, "name": self.name, "state": self.state, "timestamp": timestamp(when),
                 "message": message}
        if self.kind != "Light":
            attrs["timeout"] = self.timeout
        body = "".join(element("one" + self.kind, {"name": m.name}, text=self._text(m)) for m in self.members)
        self.sent = self._snapshot()
        return element(f"set{self.kind}Vector", attrs, body) + "\n"

    def _snapshot(self) -> tuple:
        vals = tuple(round(m.value, 9) if self.kind == "Number" and m.value is not None else m.value
                     for m in self.members)
        return (self.state, vals)

    def changed(self) -> bool:
        return self.kind != "BLOB" and self.sent != self._snapshot()


def numbers(name, label, group, perm, members, state=IDLE) -> Vector:
    return Vector("Number", name, label, group, perm, [Member(*m) for m in members], state=state)


def switches(name, label, group, perm, members, rule="OneOfMany", on=None) -> Vector:
    v = Vector("Switch", name, label, group, perm, [Member(n, lab, OFF) for n, lab in members], rule=rule)
    if on is not None:
        v.select(on)
    return v


def texts(name, label, group, perm, members) -> Vector:
    return Vector("Text", name, label, group, perm, [Member(n, lab, "") for n, lab in members])


def lights(name, label, group, members) -> Vector:
    return Vector("Light", name, label, group, "ro", [Member(n, lab, IDLE) for n, lab in members])


def blobs(name, label, group, members) -> Vector:
    return Vector("BLOB", name, label, group, "ro", [Member(n, lab, None) for n, lab in members])
