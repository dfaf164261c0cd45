"""Bounded answers while the board is silent: a 10 Hz Alpaca client through a 20 s board pause
(SIGSTOP) and a kill -9 + restart of the board under a running bridge, and the poller's rate.

Real processes on this machine: the virtual board (python -m sim --no-bridge, RTU over TCP), the bridge
(python -m host.bridge) on it, and a client here asking GET slewing, rightascension and
ispulseguiding ten times a second over one keep-alive connection. Prints, per phase, the worst and
the 99th-percentile answer time and how the answers went (ok, 0x500 "board unreachable"), and the
bridge's poll rate.

    .venv/bin/python bench/silent_board.py [--pause 20]
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = sys.executable


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_board(tcp: int, config_dir: str) -> subprocess.Popen:
    p = subprocess.Popen([PY, "-m", "sim", "--no-bridge", "--no-pty", "--tcp", str(tcp), "--config-dir", config_dir,
                          "--every", "3600"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in p.stdout:
        if "TCP" in line or "tracking" in line.lower():
            break
    return p


def wait_port(port: int, timeout_s: float = 30.0) -> None:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return
        except OSError:
            time.sleep(0.1)
    raise RuntimeError(f"nothing listens on {port}")


class Client:
    def __init__(self, port: int):
        self.port = port
        self.c = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        self.tid = 0

    def call(self, method: str, member: str, **params) -> tuple[float, dict]:
        self.tid += 1
        q = "&".join([f"{k}={v}" for k, v in params.items()] + ["ClientID=9", f"ClientTransactionID={self.tid}"])
        path = f"/api/v1/telescope/0/{member}"
        t0 = time.perf_counter()
        if method == "GET":
            self.c.request("GET", f"{path}?{q}")
        else:
            self.c.request("PUT", path, body=q, headers={"Content-Type": "application/x-www-form-urlencoded"})
        r = self.c.getresponse()
        body = json.loads(r.read())
        return time.perf_counter() - t0, body


def run(pause_s: float) -> dict:
    work = tempfile.mkdtemp(prefix="skyaxis-silent-")
    tcp, alpaca = free_port(), free_port()
    board = start_board(tcp, os.path.join(work, "board"))
    wait_port(tcp)
    bridge = subprocess.Popen([PY, "-m", "host.bridge", "--tcp", f"127.0.0.1:{tcp}", "--alpaca-port", str(alpaca),
                               "--no-discovery", "--no-console", "--lx200-port", "-1",
                               "--state", os.path.join(work, "b.json"),
                               "--pointing-model", os.path.join(work, "p.json"),
                               "--pec-model", os.path.join(work, "pec.json")],
                              cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    phases: dict[str, list] = {}
    try:
        wait_port(alpaca)
        cl = Client(alpaca)
        cl.call("PUT", "connected", Connected="true")

        def link() -> dict:
            return cl.call("PUT", "action", Action="skyaxis:link", Parameters="")[1]["Value"]

        def client(name: str, seconds: float) -> None:
            out = phases.setdefault(name, [])
            t_next = time.monotonic()
            t_end = t_next + seconds
            members = ("slewing", "rightascension", "ispulseguiding")
            k = 0
            while time.monotonic() < t_end:
                dt_s, body = cl.call("GET", members[k % 3])
                out.append((dt_s, body["ErrorNumber"]))
                k += 1
                t_next += 0.1
                time.sleep(max(0.0, t_next - time.monotonic()))

        h0, t0 = link(), time.monotonic()
        client("board running", 10.0)
        h1, t1 = link(), time.monotonic()
        poll_hz = (h1["polls"] - h0["polls"]) / (t1 - t0)
        os.kill(board.pid, signal.SIGSTOP)
        client(f"board paused {pause_s:g} s (SIGSTOP)", pause_s)
        os.kill(board.pid, signal.SIGCONT)
        client("board resumed", 8.0)
        board.kill()                                   # kill -9
        board.wait()
        client("board killed (kill -9)", 3.0)
        board = start_board(tcp, os.path.join(work, "board"))
        client("board restarted (warm, same config)", 12.0)
        h2 = link()
    finally:
        bridge.terminate()
        bridge.wait(10)
        board.kill()
    return {"phases": phases, "poll_hz": poll_hz, "restarts": h2["board_restarts"], "period_s": h2.get("poll_period_s")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pause", type=float, default=20.0, help="how long the board is paused, s (default 20)")
    args = ap.parse_args()
    r = run(args.pause)
    print(f"{'phase':40s} {'answers':>8s} {'ok':>5s} {'0x500':>6s} {'worst ms':>9s} {'p99 ms':>7s}")
    worst = 0.0
    for name, rows in r["phases"].items():
        lat = sorted(d for d, _ in rows)
        ok = sum(1 for _, e in rows if e == 0)
        bad = sum(1 for _, e in rows if e == 0x500)
        worst = max(worst, lat[-1])
        print(f"{name:40s} {len(rows):8d} {ok:5d} {bad:6d} {lat[-1] * 1000:9.1f} "
              f"{lat[int(0.99 * (len(lat) - 1))] * 1000:7.1f}")
    print(f"worst answer {worst * 1000:.1f} ms; bridge polls at {r['poll_hz']:.2f} Hz (period {r['period_s']} s); "
          f"restarts seen {r['restarts']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
