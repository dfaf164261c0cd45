"""Who may move the telescope, across every network face, in network namespaces.

The bridge (python -m sim, the virtual board and the bridge in one process) runs in its own namespace,
joined by a veth link each to three others: the control room (10.78.1.0/24: may control, with the
bridge's token for HTTP), the visitor centre (10.78.2.0/24: may only read) and a third network
(10.78.3.0/24: refused). Each client speaks from inside its namespace: Alpaca and the console over
HTTP, LX200 over TCP, EPICS over Channel Access, Alpaca discovery over UDP. A reader's every attempt
to move is refused with the face's own failure and leaves the board's counters exactly as they were;
the log names the refused clients without flooding.
"""

import base64
import json
import os
import subprocess
import sys
import time
from urllib.parse import urlencode

import netns
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOKEN = "observatory-night-7f3a91c2"
NETS = {"control": ("10.78.1.1", "10.78.1.2"), "read": ("10.78.2.1", "10.78.2.2"),
        "refused": ("10.78.3.1", "10.78.3.2")}

pytestmark = pytest.mark.skipif(not netns.available() and not os.environ.get("SKYAXIS_REQUIRE_INDI"),
                                reason="network namespaces need root (CI runs as root)")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The bridge's namespace and the three client namespaces, linked; the bridge running."""
    obs = netns.PrivateNet()
    nets, bridge = [obs], None
    try:
        clients = {}
        for k, (name, (here, there)) in enumerate(NETS.items()):
            c = netns.PrivateNet()
            nets.append(c)
            a, b = f"ska{k}", f"skb{k}"
            subprocess.run(["ip", "link", "add", a, "netns", str(obs.holder.pid), "type", "veth", "peer", "name", b,
                            "netns", str(c.holder.pid)], check=True)
            obs.run(["ip", "addr", "add", here + "/24", "dev", a])
            obs.run(["ip", "link", "set", a, "up"])
            c.run(["ip", "addr", "add", there + "/24", "dev", b])
            c.run(["ip", "link", "set", b, "up"])
            clients[name] = c
        tmp = tmp_path_factory.mktemp("access")
        (tmp / "token").write_text(TOKEN + "\n")
        log = open(tmp / "bridge.log", "w+")
        env = dict(os.environ, EPICS_CAS_INTF_ADDR_LIST="0.0.0.0", EPICS_CAS_AUTO_BEACON_ADDR_LIST="NO",
                   EPICS_CAS_BEACON_ADDR_LIST="10.78.1.255", PYTHONUNBUFFERED="1")
        bridge = obs.popen([sys.executable, "-m", "sim", "--lan", "--config-dir", str(tmp / "board"),
                            "--control", "10.78.1.0/24", "--read", "10.78.2.0/24", "--token-file", str(tmp / "token"),
                            "--epics", "TEL:", "--state", str(tmp / "b.json"), "--pointing-model", str(tmp / "p.json"),
                            "--pec-model", str(tmp / "pec.json"), "--every", "3600"],
                           cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, env=env)
        t_end = time.monotonic() + 90
        while "LX200 over TCP" not in open(tmp / "bridge.log").read():
            assert bridge.poll() is None, open(tmp / "bridge.log").read()
            assert time.monotonic() < t_end, open(tmp / "bridge.log").read()
            time.sleep(0.2)
        time.sleep(1.0)
        yield obs, clients, tmp
    finally:
        if bridge is not None:
            bridge.terminate()
            try:
                bridge.wait(10)
            except subprocess.TimeoutExpired:
                bridge.kill()
        for n in nets:
            n.holder.kill()
            n.holder.wait()


def http(net, method, path, params=None, auth=None, timeout=10.0):
    """One HTTP request from inside a client namespace: (status line, headers, body) or None when the
    connection is refused or closed before an answer."""
    s = net.socket()
    s.settimeout(timeout)
    try:
        s.connect((BRIDGE_IP[id(net)], 11111))
        body = urlencode(params or {}).encode()
        q = ""
        if method == "GET" and params:
            q, body = "?" + body.decode(), b""
        head = f"{method} {path}{q} HTTP/1.1\r\nHost: bridge\r\nConnection: close\r\n"
        if auth:
            head += f"Authorization: {auth}\r\n"
        if method == "PUT":
            head += f"Content-Type: application/x-www-form-urlencoded\r\nContent-Length: {len(body)}\r\n"
        s.sendall(head.encode() + b"\r\n" + body)
        out = b""
        while True:
            try:
                chunk = s.recv(65536)
            except (TimeoutError, ConnectionResetError):
                break
            if not chunk:
                break
            out += chunk
        if not out:
            return None
        head, _, body = out.partition(b"\r\n\r\n")
        return head.split(b"\r\n")[0].decode(), head, body
    except (ConnectionRefusedError, ConnectionResetError):
        return None
    finally:
        s.close()


BRIDGE_IP = {}


def alpaca(net, method, member, auth=None, **params):
    params.setdefault("ClientID", "5")
    r = http(net, method, f"/api/v1/telescope/0/{member}", params, auth)
    assert r is not None and r[0].endswith("200 OK"), (member, r)
    return json.loads(r[2])


def lx200(net, text: bytes, wait_s: float = 0.6) -> bytes:
    s = net.socket()
    s.settimeout(5)
    try:
        s.connect((BRIDGE_IP[id(net)], 4030))
        s.sendall(text)
        out, t_end = b"", time.monotonic() + wait_s
        s.settimeout(0.1)
        while time.monotonic() < t_end:
            try:
                chunk = s.recv(4096)
                if not chunk:
                    break
                out += chunk
            except TimeoutError:
                continue
        return out
    finally:
        s.close()


CA = """
import os, sys, json
from caproto import ChannelType
from caproto.sync.client import read, write
os.environ.update(EPICS_CA_ADDR_LIST={ip!r}, EPICS_CA_AUTO_ADDR_LIST="NO")
out = {{}}
try:
    out["ra"] = float(read("TEL:RA", timeout=3, repeater=False).data[0])
    out["track_put"] = write("TEL:TRACK", [{track}], notify=True, timeout=3, repeater=False).status.name
    out["msg"] = bytes(read("TEL:MSG", data_type=ChannelType.CHAR, timeout=3,
                            repeater=False).data).rstrip(b"\\0").decode()
except Exception as e:
    out["error"] = type(e).__name__ + ": " + str(e)
print(json.dumps(out))
"""


def epics(net, track: int) -> dict:
    ip = BRIDGE_IP[id(net)]
    r = net.run([sys.executable, "-c", CA.format(ip=ip, track=track)], cwd=ROOT, timeout=60,
                env=dict(os.environ, EPICS_CA_ADDR_LIST=ip, EPICS_CA_AUTO_ADDR_LIST="NO"))
    return json.loads(r.stdout.decode().strip().splitlines()[-1])


def indi(net, *specs, set_=False) -> str:
    """indi_getprop (or indi_setprop) from a network against the bridge's INDI face."""
    tool = ["indi_setprop", "-t", "5"] if set_ else ["indi_getprop", "-1", "-t", "3"]
    r = net.run(["timeout", "10"] + tool + ["-h", BRIDGE_IP[id(net)], "-p", "7624", *specs], check=False,
                timeout=30)
    return r.stdout.decode().strip()


def discover(net) -> list:
    r = net.run([sys.executable, "-c", "from alpaca import discovery; print(sorted(discovery.search_ipv4("
                 "numquery=1, timeout=1)))"], cwd=ROOT, timeout=60)
    return eval(r.stdout.decode().strip().splitlines()[-1])


def counters(net) -> tuple:
    v = alpaca(net, "PUT", "action", auth=f"Bearer {TOKEN}", Action="skyaxis:status", Parameters="")["Value"]
    return v["ra_x"], v["dec_x"], v["ra_mode"], v["dec_mode"]


def test_control_read_and_refused_networks_on_every_face(site):
    obs, nets, tmp = site
    ctl, rd, far = nets["control"], nets["read"], nets["refused"]
    for name, net in nets.items():
        BRIDGE_IP[id(net)] = NETS[name][0]
    bearer, basic = f"Bearer {TOKEN}", "Basic " + base64.b64encode(f"nina:{TOKEN}".encode()).decode()
    outcome = {}
    # the control room: connects and commands, with the token (either form)
    assert alpaca(ctl, "PUT", "connected", auth=bearer, Connected="true")["ErrorNumber"] == 0
    assert alpaca(ctl, "PUT", "tracking", auth=basic, Tracking="false")["ErrorNumber"] == 0
    time.sleep(2.0)
    without = alpaca(ctl, "PUT", "tracking", Tracking="true")           # no token: read only
    assert without["ErrorNumber"] == 0x40B and "token" in without["ErrorMessage"]
    outcome["control, no token: PUT"] = "0x40B"
    before = counters(ctl)
    # the visitor centre: reads everything, moves nothing
    r = alpaca(rd, "GET", "rightascension")
    assert r["ErrorNumber"] == 0 and 0 <= r["Value"] < 24
    assert alpaca(rd, "GET", "slewing")["Value"] is False
    mg = http(rd, "GET", "/management/v1/configureddevices")
    assert mg and mg[0].endswith("200 OK") and b"Telescope" in mg[2]
    attempts = [("slewtocoordinatesasync", dict(RightAscension=3.0, Declination=40.0)),
                ("tracking", dict(Tracking="true")), ("park", {}), ("findhome", {}),
                ("pulseguide", dict(Direction=0, Duration=500)), ("moveaxis", dict(Axis=0, Rate=1.0)),
                ("synctocoordinates", dict(RightAscension=3.0, Declination=40.0)), ("abortslew", {}),
                ("sitelatitude", dict(SiteLatitude=10.0)), ("action", dict(Action="skyaxis:offset.pulses",
                                                                            Parameters="1000 1000"))]
    for _ in range(3):                       # a client that keeps trying
        for member, params in attempts:
            r = alpaca(rd, "PUT", member, **params)
            assert r["ErrorNumber"] == 0x40B and "may only read" in r["ErrorMessage"], (member, r)
    outcome["read: Alpaca GET"], outcome["read: Alpaca PUT (10 kinds x 3)"] = "answered", "0x40B, not executed"
    cfg = json.loads(http(rd, "GET", "/console/api/config")[2])
    assert cfg["access"]["control"] is False and "may only read" in cfg["access"]["why"]
    assert json.loads(http(ctl, "GET", "/console/api/config", auth=bearer)[2])["access"]["control"] is True
    outcome["read: console"] = "watch-only page (controls disabled, the rule shown)"
    assert lx200(rd, b":GR#").endswith(b"#") and b":" in lx200(rd, b":GR#")
    assert lx200(rd, b":GW#").startswith(b"PN")
    assert lx200(rd, b":Sr03:00:00#") == b"0"
    assert lx200(rd, b":MS#").startswith(b"2refused")
    assert lx200(rd, b":CM#").startswith(b"refused")
    assert lx200(rd, b":Mn#:Me#:Q#:hP#:TQ#") == b""
    outcome["read: LX200 queries"], outcome["read: LX200 motion/Sync/set"] = "answered", "failure replies"
    e = epics(rd, 1)
    assert "error" not in e and 0 <= e["ra"] < 24 and e["track_put"] == "ECA_NOWTACCESS", e
    assert "may only read" in e["msg"]
    outcome["read: EPICS caget"], outcome["read: EPICS caput"] = "answered", "ECA_NOWTACCESS"
    ra = indi(rd, "skyaxis.EQUATORIAL_EOD_COORD.RA")
    assert ra and 0 <= float(ra) < 24, ra
    for spec in ("skyaxis.TELESCOPE_TRACK_STATE.TRACK_ON=On", "skyaxis.TELESCOPE_PARK.PARK=On",
                 "skyaxis.TELESCOPE_TIMED_GUIDE_WE.TIMED_GUIDE_W;TIMED_GUIDE_E=900;0"):
        indi(rd, spec, set_=True)
    outcome["read: INDI getProperties"], outcome["read: INDI new*Vector"] = "answered", "Alert, not executed"
    assert discover(rd) == ["10.78.2.1:11111"]
    time.sleep(1.0)
    assert counters(ctl) == before, "a reader's attempt moved the mount"
    assert alpaca(rd, "GET", "tracking")["Value"] is False
    # the control room's own commands go on through every face
    assert lx200(ctl, b":GW#").startswith(b"PN")
    e = epics(ctl, 1)
    assert e.get("track_put") == "ECA_NORMAL", e
    time.sleep(1.5)
    assert alpaca(ctl, "GET", "tracking")["Value"] is True
    outcome["control: Alpaca, LX200, EPICS"] = "executed"
    # the third network: no connection at all
    assert http(far, "GET", "/api/v1/telescope/0/rightascension") is None
    assert http(far, "GET", "/console/api/config") is None
    assert lx200(far, b":GR#") == b""
    assert indi(far, "skyaxis.EQUATORIAL_EOD_COORD.RA") == ""
    e = epics(far, 1)
    assert "error" in e, e
    assert discover(far) == []
    outcome["refused: HTTP, LX200, EPICS, INDI, discovery"] = "closed / no answer"
    # the log names the refused clients, once a minute each, not once per attempt
    text = open(tmp / "bridge.log").read()
    reader_lines = [ln for ln in text.splitlines() if "refused" in ln and "10.78.2.2" in ln]
    far_lines = [ln for ln in text.splitlines() if "refused" in ln and "10.78.3.2" in ln]
    assert 1 <= len(reader_lines) <= 2 and 1 <= len(far_lines) <= 2, (reader_lines, far_lines)
    print("\n" + "\n".join(f"{k:45s} {v}" for k, v in outcome.items()))
