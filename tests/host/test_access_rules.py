"""The access rule itself (host/access.py): classes by address, the token, bad input, the log's limit."""

import base64
import logging
from types import SimpleNamespace as NS

import pytest

from host.access import CONTROL, READ, REFUSED, AccessPolicy, parse_networks


class Clock:
    def __init__(self):
        self.t = 0.0

    def monotonic(self):
        return self.t


def policy(tmp_path=None, token=None, **kw):
    args = NS(control=kw.get("control"), read=kw.get("read"), others=kw.get("others"), token_file=None)
    if token is not None:
        p = tmp_path / "token"
        p.write_text(token + "\n")
        args.token_file = str(p)
    return AccessPolicy.from_args(args, Clock())


def test_classes_by_address_and_the_defaults():
    p = policy(control=["10.0.1.0/24", "10.0.2.7"], read=["10.0.0.0/16"])
    assert p.address_class("127.0.0.1") == CONTROL and p.address_class("::1") == CONTROL
    assert p.address_class(("10.0.1.9", 40000)) == CONTROL and p.address_class("10.0.2.7") == CONTROL
    assert p.address_class("10.0.2.8") == READ and p.address_class("::ffff:10.0.3.4") == READ
    assert p.address_class("192.168.1.5") == REFUSED and not p.admits("192.168.1.5")
    assert p.address_class("") == CONTROL                   # a serial line or a pty: a local cable
    assert policy(read=["10.0.0.0/8"], others="read").address_class("8.8.8.8") == READ
    # no list at all: as before (everyone who can connect controls), and said so for --lan
    p = policy()
    assert p.address_class("192.168.1.5") == CONTROL and not p.configured
    assert "every network may move the telescope" in p.describe(lan=True)
    assert "loopback only" in p.describe(lan=False)


def test_bad_networks_and_tokens_are_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match="--control '10.0.1.0/33'"):
        parse_networks(["10.0.1.0/33"], "control")
    with pytest.raises(ValueError, match="not a network"):
        policy(read=["observatory"])
    with pytest.raises(ValueError, match="at least 16"):
        policy(tmp_path, token="short")
    args = NS(control=None, read=None, others=None, token_file=str(tmp_path / "missing"))
    with pytest.raises(ValueError, match="--token-file"):
        AccessPolicy.from_args(args, Clock())


def test_the_token_for_http_control(tmp_path):
    tok = "0123456789abcdef-night"
    p = policy(tmp_path, token=tok, control=["10.0.1.0/24"])
    assert p.http_class("10.0.1.5", "") == READ                         # the network, without the token
    assert "token" in p.why_not("10.0.1.5", READ)
    assert p.http_class("10.0.1.5", f"Bearer {tok}") == CONTROL
    basic = "Basic " + base64.b64encode(f"anyone:{tok}".encode()).decode()
    assert p.http_class("10.0.1.5", basic) == CONTROL
    assert p.http_class("10.0.1.5", "Bearer wrong-token-xxxxxxxx") == READ
    assert p.http_class("10.0.1.5", "Basic !!notbase64") == READ
    assert p.http_class("127.0.0.1", "") == CONTROL                     # loopback always controls
    assert p.http_class("10.9.9.9", f"Bearer {tok}") == REFUSED         # the token is no pass to the network


def test_refusals_are_logged_once_a_minute_per_client(caplog):
    p = policy(read=["10.0.0.0/8"])
    caplog.set_level(logging.WARNING, logger="skyaxis.access")
    for k in range(50):
        p.refuse(("10.0.0.5", 40000 + k), "PUT telescope/0/park", "may only read")
    p.refuse("10.0.0.6", "LX200 :MS", "may only read")
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 2 and "10.0.0.5" in lines[0] and "10.0.0.6" in lines[1]
    p.journal.clock.t = 61.0
    p.refuse("10.0.0.5", "PUT telescope/0/park", "may only read")
    assert "49 more refusals" in caplog.records[-1].getMessage()
