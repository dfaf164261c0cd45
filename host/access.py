"""Who may move the telescope: one rule for every network face (Alpaca, the console, LX200, EPICS).

A client is placed by the address its connection comes from (never by what it says of itself: an
Alpaca ClientID, an EPICS host name) in one of three classes:

  control   may command the mount, dome and cameras: loopback always, and the ``--control``
            networks (CIDR); if a token is configured (``--token-file``), an HTTP client must also
            send it (``Authorization: Bearer TOKEN``, or basic auth with the token as password)
  read      may only watch: the ``--read`` networks, and a control-network HTTP client without
            the token
  refused   anyone else, when ``--others refuse``: the connection is closed at once

``--others`` says what a client in neither list is: ``refuse`` (the default once a list is
given), ``read`` or ``control``. With no list at all the bridge behaves as it always has (loopback
only, unless ``--lan``; with ``--lan`` everyone controls) and says so at start. docs/safety.md
has the model and a worked example for an observatory network.
"""

from __future__ import annotations

import base64
import hmac
import ipaddress
import logging
import threading
from dataclasses import dataclass, field

log = logging.getLogger("skyaxis.access")

CONTROL, READ, REFUSED = "control", "read", "refused"
OTHERS = ("refuse", READ, CONTROL)         # --others: what a client in neither list is
LOOPBACK = (ipaddress.ip_network("127.0.0.0/8"), ipaddress.ip_network("::1/128"))


def parse_networks(items, what: str) -> tuple:
    """CIDR strings (a bare address is a /32 or /128) -> networks; a bad one is refused by name."""
    out = []
    for item in items or ():
        for text in str(item).replace(",", " ").split():
            try:
                out.append(ipaddress.ip_network(text, strict=False))
            except ValueError:
                raise ValueError(f"--{what} {text!r}: not a network (CIDR such as 192.168.1.0/24, or an "
                                 "address)") from None
    return tuple(out)


def _address(peer: str):
    """The IP address of a peer ("10.0.0.5", "10.0.0.5:4321", "::ffff:10.0.0.5", ("10.0.0.5", 4321))."""
    if isinstance(peer, (tuple, list)):
        peer = peer[0]
    text = str(peer or "").strip()
    if text.startswith("[") and "]" in text:
        text = text[1:text.index("]")]
    elif text.count(":") == 1:
        text = text.split(":")[0]
    try:
        ip = ipaddress.ip_address(text)
    except ValueError:
        return None
    if isinstance(ip, ipaddress.IPv6Address) and ip.ipv4_mapped is not None:
        ip = ip.ipv4_mapped
    return ip


class RateLimitedLog:
    """One line per client every ``every_s`` at most, with the count of the refusals it stands
    for: a client hammering the bridge cannot flood the log."""

    def __init__(self, clock, every_s: float = 60.0):
        self.clock, self.every_s = clock, every_s
        self.last: dict = {}
        self.lock = threading.Lock()

    def refused(self, peer, what: str, why: str) -> None:
        now = self.clock.monotonic()
        key = str(_address(peer) or peer)          # the client, whatever port it came from
        with self.lock:
            t, n = self.last.get(key, (None, 0))
            if t is not None and now - t < self.every_s:
                self.last[key] = (t, n + 1)
                return
            self.last[key] = (now, 0)
        more = f" (and {n} more refusals in the last {self.every_s:g} s)" if n else ""
        log.warning("refused %s from %s: %s%s", what, key, why, more)


@dataclass
class AccessPolicy:
    control: tuple = ()                  # networks that may control (loopback always does)
    read: tuple = ()                     # networks that may only read
    others: str = CONTROL                # a client in neither: refused, read or control
    token: str | None = None          # HTTP clients must send it to control
    configured: bool = False             # an access section or option was given
    clock: object = None
    journal: RateLimitedLog | None = field(default=None, repr=False)

    @classmethod
    def from_args(cls, args, clock) -> AccessPolicy:
        control = parse_networks(getattr(args, "control", None), "control")
        read = parse_networks(getattr(args, "read", None), "read")
        configured = bool(control or read or getattr(args, "others", None))
        others = getattr(args, "others", None) or ("refuse" if (control or read) else CONTROL)
        if others not in OTHERS:
            raise ValueError(f"--others {others!r}: one of {', '.join(OTHERS)}")
        others = REFUSED if others == "refuse" else others
        token = None
        path = getattr(args, "token_file", None)
        if path:
            try:
                with open(path, encoding="utf-8") as f:
                    token = f.readline().strip()
            except OSError as e:
                raise ValueError(f"--token-file {path}: {e.strerror or e}") from None
            if len(token) < 16:
                raise ValueError(f"--token-file {path}: the token is {len(token)} characters; at least 16")
            configured = True
        return cls(control, read, others, token, configured, clock, RateLimitedLog(clock))

    # ---- the rule ----

    def address_class(self, peer) -> str:
        """control, read or refused for a connection from this address (no credentials)."""
        ip = _address(peer)
        if ip is None:
            return CONTROL if peer in ("", None, "local") else self.others   # a serial line, a pty
        if any(ip in n for n in LOOPBACK):
            return CONTROL
        if any(ip in n for n in self.control):
            return CONTROL
        if any(ip in n for n in self.read):
            return READ
        return self.others

    def http_class(self, peer, authorization: str = "") -> str:
        """An HTTP client's class: its address's, and without the token (if one is set) read only."""
        c = self.address_class(peer)
        if c == CONTROL and self.token is not None and not self.token_ok(authorization):
            ip = _address(peer)
            if ip is None or not any(ip in n for n in LOOPBACK):
                return READ
        return c

    def token_ok(self, authorization: str) -> bool:
        a = (authorization or "").strip()
        if a[:7].lower() == "bearer ":
            given = a[7:].strip()
        elif a[:6].lower() == "basic ":
            try:
                given = base64.b64decode(a[6:].strip(), validate=True).decode("utf-8").partition(":")[2]
            except (ValueError, UnicodeDecodeError):
                return False
        else:
            return False
        return hmac.compare_digest(given.encode(), self.token.encode())

    def admits(self, peer) -> bool:
        """May a connection from here be taken at all?"""
        return self.address_class(peer) != REFUSED

    def why_not(self, peer, c: str) -> str:
        """The rule that makes this client read-only, in words for the refusal."""
        if c == READ and self.token is not None and self.address_class(peer) == CONTROL:
            return "control needs the bridge's token (Authorization: Bearer ...)"
        nets = ", ".join(str(n) for n in self.control) or "none"
        return f"{_address(peer) or peer} may only read (control from loopback and {nets}: docs/safety.md)"

    def refuse(self, peer, what: str, why: str) -> None:
        if self.journal is not None:
            self.journal.refused(peer, what, why)

    def describe(self, lan: bool) -> str:
        """Who may do what, for the start-up message."""
        if not lan and not self.configured:
            return "access: listening on loopback only - this computer controls"
        ctl = ", ".join(["loopback"] + [str(n) for n in self.control])
        rd = ", ".join(str(n) for n in self.read) or "none"
        tail = {REFUSED: "everyone else is refused", READ: "everyone else may only read",
                CONTROL: "everyone else may CONTROL the mount"}[self.others]
        msg = f"access: control from {ctl}; read only from {rd}; {tail}"
        if self.token is not None:
            msg += "; HTTP control needs the token"
        if lan and not self.configured:
            msg += (" (no [access] section: every network may move the telescope - narrow it with "
                    "--control CIDR --read CIDR, docs/safety.md)")
        return msg


def add_access_arguments(ap) -> None:
    g = ap.add_argument_group("access: who may move the telescope (docs/safety.md)")
    g.add_argument("--control", nargs="+", metavar="CIDR",
                   help="networks whose clients may control the mount, dome and cameras (loopback always may)")
    g.add_argument("--read", nargs="+", metavar="CIDR", help="networks whose clients may only watch")
    g.add_argument("--others", choices=OTHERS,
                   help="clients in neither list: refused at connect, read only, or control (default: refused "
                        "once --control or --read is given, else control as before)")
    g.add_argument("--token-file", metavar="PATH",
                   help="a file whose first line (16+ characters) HTTP clients must send to control "
                        "(Authorization: Bearer TOKEN, or basic auth with it as password): a complement to a "
                        "firewall for networks that cannot be trusted, not a replacement")
