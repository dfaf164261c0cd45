"""Alpaca discovery (API reference §4): answer ``alpacadiscovery1`` with ``{"AlpacaPort": N}``.

ASCOM clients (alpyca's ``discovery.search_ipv4``, PHD2, N.I.N.A.) *broadcast* the query on
every interface, loopback included (127.255.255.255).  On Linux a socket bound to 127.0.0.1
never receives a broadcast, so the responder listens on the wildcard address and decides by the
query's source:

  the HTTP server listens on every interface (--lan)   every query is answered, from the
                                                       address the client reached
  it listens on loopback only (the default)            only queries from this machine (their
                                                       source is one of its own addresses)
                                                       are answered, and the answer is sent
                                                       from 127.0.0.1 - the address the client
                                                       will then connect to, and the only one
                                                       that works
"""

from __future__ import annotations

import json
import logging
import socket
import threading

log = logging.getLogger("skyaxis.discovery")
QUERY = b"alpacadiscovery1"


def is_local_address(ip: str) -> bool:
    """Is ip one of this machine's own addresses?  (Only those can be bound.)"""
    if ip.startswith("127."):
        return True
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind((ip, 0))
        return True
    except OSError:
        return False
    finally:
        s.close()


class DiscoveryResponder:
    def __init__(self, alpaca_port: int, port: int = 32227, lan: bool = False, admit=None):
        self.alpaca_port = alpaca_port
        self.lan = lan
        self.admit = admit                   # admit(ip) -> bool: the access rule (host/access.py)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        self.sock.bind(("0.0.0.0", port))
        self.port = self.sock.getsockname()[1]
        self.reply_sock: socket.socket | None = None
        if not lan:                          # answers leave from loopback: where the server is
            self.reply_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.reply_sock.bind(("127.0.0.1", 0))
        self.answered = 0
        self.ignored = 0
        self._local: dict[str, bool] = {}
        self._thread: threading.Thread | None = None

    def start(self) -> DiscoveryResponder:
        self._thread = threading.Thread(target=self._run, name="alpaca-discovery", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        for s in (self.sock, self.reply_sock):
            if s is not None:
                try:
                    s.close()
                except OSError:
                    pass

    def _run(self) -> None:
        answer = json.dumps({"AlpacaPort": self.alpaca_port}).encode()
        while True:
            try:
                data, addr = self.sock.recvfrom(1024)
            except OSError:
                return
            if not data.startswith(QUERY):
                continue
            if self.admit is not None and not self.admit(addr[0]):
                self.ignored += 1            # a network the access rule refuses: not told of the bridge
                continue
            try:
                if self.lan:
                    self.sock.sendto(answer, addr)
                elif self._is_local(addr[0]):
                    self.reply_sock.sendto(answer, addr)
                else:
                    self.ignored += 1        # from another machine, to a loopback-only server
                    continue
                self.answered += 1
            except OSError as e:
                log.debug("discovery answer to %s failed: %s", addr, e)

    def _is_local(self, ip: str) -> bool:
        if ip not in self._local:
            self._local[ip] = is_local_address(ip)
        return self._local[ip]
