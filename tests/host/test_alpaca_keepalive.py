"""Kept-alive Alpaca connections (PHD2, N.I.N.A.): every response leaves as one write on a
TCP_NODELAY socket, so its body never waits for the client's delayed ACK.

Structural, not timed: a timing test would pass or fail with the machine's load; the stall has
exactly one cause (headers and body in two sends with Nagle's algorithm on), and that is what
is checked here, on a real kept-alive connection."""

import asyncio.selector_events
import http.client
import json
import socket

from host.ascom_bridge.alpaca import AlpacaServer, DeviceCommon


class _Dev(DeviceCommon):
    device_type = "Telescope"
    name = "keep-alive probe"

    def handle(self, method, member, p):
        from host.ascom_bridge.alpaca import member_function
        return member_function(self, method, member, "telescope")(p)

    def get_rightascension(self, p):
        return 12.5

    def put_tracking(self, p):
        return None


def test_each_response_is_one_write_on_a_nodelay_socket(monkeypatch):
    writes = []
    nodelay = []
    transport = asyncio.selector_events._SelectorSocketTransport
    real_write = transport.write

    def spy(self, b):
        writes.append(bytes(b))
        nodelay.append(self.get_extra_info("socket").getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY))
        return real_write(self, b)

    monkeypatch.setattr(transport, "write", spy)
    srv = AlpacaServer({("telescope", 0): _Dev()}, port=0, discovery_port=None).start()
    try:
        c = http.client.HTTPConnection("127.0.0.1", srv.port, timeout=5)
        for i in range(20):
            if i % 2:
                c.request("PUT", "/api/v1/telescope/0/tracking", body=f"Tracking=true&ClientTransactionID={i}",
                          headers={"Content-Type": "application/x-www-form-urlencoded"})
            else:
                c.request("GET", f"/api/v1/telescope/0/rightascension?ClientTransactionID={i}")
            r = c.getresponse()
            body = json.loads(r.read())
            assert r.status == 200 and body["ClientTransactionID"] == i and body["ErrorNumber"] == 0
            assert not r.will_close                        # the connection stays alive
        c.close()
    finally:
        srv.stop()
    assert len(writes) == 20, f"{len(writes)} writes for 20 responses"
    for w in writes:
        head, sep, body = w.partition(b"\r\n\r\n")
        assert sep and head.startswith(b"HTTP/1.1 200") and json.loads(body)["ErrorNumber"] == 0
    assert all(nodelay)
