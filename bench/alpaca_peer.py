"""Benchmark: the bridge's Alpaca server beside a peer, on the same keep-alive workload.

The peer is ``alpaca-simulators`` (PyPI, FastAPI on uvicorn, run as it ships); skyaxis is the
bridge on the virtual board, the board (``python -m sim --no-bridge``, its own process, as a
board is its own hardware) polled over the real link (a pseudo-terminal at the wire's
115200-baud pace).  Each server runs in its own process, one after the other; the
clients (keep-alive ``http.client`` connections, one per client thread) run in this one.

Printed, for both and as ratios: sequential GET rightascension latency p50/p95/p99 on one
kept-alive connection; requests/s at 1, 10 and 50 clients with each client's share (min/max of
the per-client counts) and the p99; the PulseGuide round trip; the time from a pulse's end to
IsPulseGuiding false.  Figures only; the goals are in docs/alpaca.md.

    .venv/bin/python bench/alpaca_peer.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import http.client
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


# ---- the servers (child processes) ----

def serve_bridge(port: int) -> None:
    """The bridge on a calibrated virtual board that runs in its own process (as a board is its
    own hardware), polled over the pseudo-terminal; blocks."""
    import re

    from host import wiring
    from host.ascom_bridge.alpaca import AlpacaServer
    from host.ascom_bridge.telescope import TelescopeDevice
    from host.mount.model import MountModel
    board = subprocess.Popen([sys.executable, "-m", "sim", "--no-bridge", "--every", "0"], cwd=ROOT,
                             stdout=subprocess.PIPE, text=True)
    pty = None
    for line in board.stdout:
        m = re.search(r"pseudo-terminal (\S+)", line)
        if m:
            pty = m.group(1)
            break
    if pty is None:
        raise SystemExit("the virtual board did not start")
    tmp = tempfile.mkdtemp()
    clock = wiring.WallClock()
    mount = MountModel(wiring.board_client(pty, clock=clock), clock,
                       state_path=os.path.join(tmp, "bridge.json"), pointing_path=os.path.join(tmp, "p.json"),
                       pec_path=os.path.join(tmp, "pec.json"))
    AlpacaServer({("telescope", 0): TelescopeDevice(mount)}, port=port, discovery_port=None).start()
    print("ready", flush=True)
    try:
        threading.Event().wait()
    finally:
        board.terminate()


def start(kind: str, port: int) -> subprocess.Popen:
    if kind == "skyaxis":
        cmd = [sys.executable, os.path.abspath(__file__), "--serve-bridge", str(port)]
    else:
        cmd = [sys.executable, "-m", "alpaca_simulators.run_simulator", "--host", "127.0.0.1", "--port", str(port)]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tempfile.gettempdir(),
                         start_new_session=True)
    t_end = time.monotonic() + 60
    while time.monotonic() < t_end:
        try:
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=2)
            c.request("GET", "/api/v1/telescope/0/name")        # the peer lacks /management/apiversions
            if c.getresponse().status == 200:
                c.close()
                return p
        except OSError:
            time.sleep(0.2)
    p.kill()
    raise SystemExit(f"{kind} did not come up on port {port}")


# ---- the client side ----

class Client:
    def __init__(self, port: int):
        self.c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        self.tid = 0

    def call(self, method: str, member: str, **params) -> dict:
        import json
        from urllib.parse import urlencode
        self.tid += 1
        q = urlencode({"ClientID": 4242, "ClientTransactionID": self.tid, **params})
        if method == "GET":
            self.c.request("GET", f"/api/v1/telescope/0/{member}?{q}")
        else:
            self.c.request("PUT", f"/api/v1/telescope/0/{member}", body=q,
                           headers={"Content-Type": "application/x-www-form-urlencoded"})
        r = self.c.getresponse()
        out = json.loads(r.read())
        if out.get("ErrorNumber"):
            raise RuntimeError(f"{member}: {out['ErrorMessage']}")
        return out


def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def sequential(port: int, n: int) -> list[float]:
    c = Client(port)
    c.call("GET", "rightascension")
    lat = []
    for _ in range(n):
        t0 = time.perf_counter()
        c.call("GET", "rightascension")
        lat.append(time.perf_counter() - t0)
    return lat


def load(port: int, clients: int, seconds: float) -> tuple[float, int, int, float]:
    """(requests/s, min and max per-client count, p99 s) for this many kept-alive clients."""
    counts = [0] * clients
    lats: list[list[float]] = [[] for _ in range(clients)]
    go = threading.Event()
    t_end = [0.0]

    def run(i):
        c = Client(port)
        c.call("GET", "rightascension")
        go.wait()
        while time.perf_counter() < t_end[0]:
            t0 = time.perf_counter()
            c.call("GET", "rightascension")
            lats[i].append(time.perf_counter() - t0)
            counts[i] += 1
    th = [threading.Thread(target=run, args=(i,)) for i in range(clients)]
    for t in th:
        t.start()
    time.sleep(0.5)
    t_end[0] = time.perf_counter() + seconds
    go.set()
    for t in th:
        t.join()
    allv = [x for xs in lats for x in xs]
    return sum(counts) / seconds, min(counts), max(counts), pct(allv, 0.99)


def guiding(port: int, n: int = 40) -> tuple[list[float], list[float]]:
    """PulseGuide round trips, and pulse end -> IsPulseGuiding false (100 ms pulses)."""
    c = Client(port)
    for member, v in (("connected", {"Connected": "true"}), ("unpark", {}), ("tracking", {"Tracking": "true"})):
        try:
            c.call("PUT", member, **v)
        except RuntimeError:
            pass
    time.sleep(2.0)
    rtt, tail = [], []
    for i in range(n):
        t0 = time.perf_counter()
        c.call("PUT", "pulseguide", Direction=i % 4, Duration=100)
        t1 = time.perf_counter()
        rtt.append(t1 - t0)
        while c.call("GET", "ispulseguiding")["Value"]:
            time.sleep(0.001)
        tail.append(time.perf_counter() - (t1 + 0.100))      # the pulse ran from before t1
        time.sleep(0.05)
    return rtt, tail


def measure(kind: str, port: int, seconds: float) -> dict:
    p = start(kind, port)
    try:
        if kind == "skyaxis":
            Client(port).call("PUT", "connected", Connected="true")
            time.sleep(1.0)
        out = {"seq": sequential(port, 2000)}
        for n in (1, 10, 50):
            out[n] = load(port, n, seconds)
        out["rtt"], out["tail"] = guiding(port)
        return out
    finally:
        os.killpg(p.pid, signal.SIGTERM)            # the server and, for skyaxis, its board
        p.wait(10)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=5.0, help="seconds of load per client count (default 5)")
    ap.add_argument("--serve-bridge", type=int, metavar="PORT", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.serve_bridge:
        return serve_bridge(args.serve_bridge)
    res = {}
    for kind, port in (("skyaxis", 11901), ("peer", 11902)):
        print(f"measuring {kind} ...", flush=True)
        res[kind] = measure(kind, port, args.seconds)
    ms = lambda v: v * 1000          # noqa: E731  (a one-line local helper)
    print("\n| | skyaxis | alpaca-simulators 1.3.2 | ratio |\n|---|---|---|---|")
    for q in (0.5, 0.95, 0.99):
        a, b = pct(res["skyaxis"]["seq"], q), pct(res["peer"]["seq"], q)
        print(f"| sequential GET p{int(q * 100)} | {ms(a):.2f} ms | {ms(b):.2f} ms | {b / a:.1f}x faster |")
    for n in (1, 10, 50):
        a, b = res["skyaxis"][n], res["peer"][n]
        print(f"| {n} client{'s' if n > 1 else ''}: requests/s | {a[0]:.0f} | {b[0]:.0f} | {a[0] / b[0]:.1f}x |")
        if n > 1:
            mean_a, mean_b = a[0] * args.seconds / n, b[0] * args.seconds / n
            print(f"| {n} clients: per-client min/max of mean | {a[1] / mean_a:.2f}/{a[2] / mean_a:.2f} | "
                  f"{b[1] / mean_b:.2f}/{b[2] / mean_b:.2f} | |")
        print(f"| {n} client{'s' if n > 1 else ''}: p99 | {ms(a[3]):.1f} ms | {ms(b[3]):.1f} ms | |")
    for key, label in (("rtt", "PulseGuide round trip p50"), ("tail", "pulse end -> IsPulseGuiding false p50")):
        a, b = statistics.median(res["skyaxis"][key]), statistics.median(res["peer"][key])
        print(f"| {label} | {ms(a):.1f} ms | {ms(b):.1f} ms | |")
    a = max(res["skyaxis"]["tail"])
    print(
        f"\nskyaxis: pulse end -> IsPulseGuiding false at most {ms(a):.1f} ms over {len(res['skyaxis']['tail'])} pulses"
    )


if __name__ == "__main__":
    main()
