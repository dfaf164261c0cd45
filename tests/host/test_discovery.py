"""Alpaca discovery as ASCOM clients use it: alpyca's own ``discovery.search_ipv4()``,
which broadcasts on every interface, loopback included, against the bridge's responder.

In private network namespaces (root, as CI runs): one with loopback only, and a pair joined by a
veth link standing for this machine and another one on the observatory LAN.  A loopback-only
server is found from this machine (at 127.0.0.1, the address that works) and not from the other;
a --lan server is found from both."""

import os
import subprocess
import sys
import time

import netns
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
pytestmark = pytest.mark.skipif(not netns.available(), reason="needs root and iproute2 for network namespaces")

SERVER = """
import sys, threading
sys.path.insert(0, {root!r})
from host.ascom_bridge.alpaca import AlpacaServer, DeviceCommon, member_function
class Dev(DeviceCommon):
    device_type = "Telescope"
    name = "discovery probe"
    def handle(self, method, member, p):
        return member_function(self, method, member, "telescope")(p)
AlpacaServer({{("telescope", 0): Dev()}}, host={host!r}, port=11111, discovery_port=32227).start()
print("up", flush=True)
threading.Event().wait()
"""

SEARCH = "from alpaca import discovery; print(sorted(discovery.search_ipv4(numquery=1, timeout=1)))"


def serve(net, host):
    p = net.popen([sys.executable, "-c", SERVER.format(root=ROOT, host=host)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "up"
    time.sleep(0.2)
    return p


def search(net):
    r = net.run([sys.executable, "-c", SEARCH], cwd=ROOT, timeout=60)
    return eval(r.stdout.decode().strip().splitlines()[-1])


def lan_pair():
    """Two namespaces joined by a veth link: 10.77.0.1 (this machine) and 10.77.0.2 (another)."""
    a, b = netns.PrivateNet(), netns.PrivateNet()
    subprocess.run(["ip", "link", "add", "skx0", "netns", str(a.holder.pid), "type", "veth", "peer", "name", "skx1",
                    "netns", str(b.holder.pid)], check=True)
    for net, dev, ip in ((a, "skx0", "10.77.0.1/24"), (b, "skx1", "10.77.0.2/24")):
        net.run(["ip", "addr", "add", ip, "dev", dev])
        net.run(["ip", "link", "set", dev, "up"])
    time.sleep(0.5)
    return a, b


def close(*things):
    for t in things:
        if isinstance(t, subprocess.Popen):
            t.kill()
            t.wait()
        else:
            t.holder.kill()
            t.holder.wait()


def test_a_loopback_only_server_is_found_by_a_broadcast_on_a_loopback_only_machine():
    net = netns.PrivateNet()
    p = serve(net, "127.0.0.1")
    try:
        assert search(net) == ["127.0.0.1:11111"]
    finally:
        close(p, net)


def test_loopback_only_answers_this_machine_only_and_lan_answers_everyone():
    a, b = lan_pair()
    p = serve(a, "127.0.0.1")
    try:
        assert search(a) == ["127.0.0.1:11111"]              # this machine: at the address that works
        assert search(b) == []                               # another machine: not told of it
    finally:
        close(p)
    p = serve(a, "0.0.0.0")
    try:
        assert "10.77.0.1:11111" in search(b)                # --lan: the LAN finds it
        assert "127.0.0.1:11111" in search(a)
    finally:
        close(p, a, b)
