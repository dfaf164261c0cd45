"""Benchmark: does the web console slow the bridge?  Prints figures, asserts nothing.

The virtual board runs in real time behind the bridge (Modbus RTU on a pty); the bridge serves
the console at 10 Hz.  For 0, 1, 4 and 16 open pages (server-sent-event clients reading every
frame) it measures over 8 s each: the status poller's reads per second (the bridge polls at
10 Hz), the Alpaca PulseGuide round trip a guider sees (PUT pulseguide, 100 ms pulses, one every
0.4 s), the frames per second each page receives, the time one frame takes to build, and the
process's CPU use.  Frames are built once per update for all pages from the poller's last read
(host/console/snapshot.py), so the poll rate and the guide round trip should not move with the
number of pages.
"""

import datetime as dt
import http.client
import os
import statistics
import sys
import tempfile
import threading
import time
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from host.ascom_bridge.alpaca import AlpacaServer  # noqa: E402  (after the sys.path set-up above)
from host.ascom_bridge.telescope import TelescopeDevice  # noqa: E402  (after the sys.path set-up above)
from host.console.app import ConsoleApp  # noqa: E402  (after the sys.path set-up above)
from host.mount.model import MountModel  # noqa: E402  (after the sys.path set-up above)
from sim.board import Board  # noqa: E402  (after the sys.path set-up above)
from sim.serve import VirtualBoardServer  # noqa: E402  (after the sys.path set-up above)

SECONDS = 8.0


def page(port: int, stop: threading.Event, counts: list) -> None:
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
    c.request("GET", "/console/events")
    r = c.getresponse()
    n = 0
    while not stop.is_set():
        line = r.fp.readline()
        if not line:
            break
        if line.startswith(b"data: "):
            n += 1
    counts.append(n)
    c.close()


def put(port: int, member: str, **params) -> float:
    body = "&".join(f"{k}={v}" for k, v in params.items()).encode()
    t0 = time.perf_counter()
    req = urllib.request.Request(f"http://127.0.0.1:{port}/api/v1/telescope/0/{member}", data=body, method="PUT")
    with urllib.request.urlopen(req, timeout=5) as r:
        r.read()
    return time.perf_counter() - t0


def run(mount, server, pages: int) -> dict:
    reads = [0]
    real = mount.link.read_status

    def counting():
        reads[0] += 1
        return real()
    mount.link.read_status = counting
    stop = threading.Event()
    counts: list = []
    threads = [threading.Thread(target=page, args=(server.port, stop, counts), daemon=True) for _ in range(pages)]
    for t in threads:
        t.start()
    time.sleep(0.5)
    reads[0] = 0
    cpu0, t0 = time.process_time(), time.perf_counter()
    rtt, builds = [], []
    while time.perf_counter() - t0 < SECONDS:
        rtt.append(put(server.port, "pulseguide", Direction=0, Duration=100))
        builds.append(server.web.publisher.build_s)
        time.sleep(0.4)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    polls = reads[0] / wall
    stop.set()
    for t in threads:
        t.join(3)
    mount.link.read_status = real
    rtt_ms = sorted(x * 1000 for x in rtt)
    return {"pages": pages, "polls_hz": polls, "rtt_med_ms": statistics.median(rtt_ms),
            "rtt_p95_ms": rtt_ms[int(0.95 * (len(rtt_ms) - 1))],
            "frames_hz": (statistics.mean(counts) / (wall + 0.5)) if counts else 0.0,
            "build_ms": statistics.median(builds) * 1000 if pages else 0.0, "cpu_pct": 100 * cpu / wall}


def main() -> None:
    b = Board(link=True, seed=3)
    b.calibrate()
    b.set_time(dt.datetime.now(dt.UTC))
    srv = VirtualBoardServer(b, pty=True, speed=1.0).start()
    tmp = tempfile.mkdtemp()
    from host import wiring
    clock = wiring.WallClock()
    mount = MountModel(wiring.board_client(srv.pty_path, clock=clock), clock,
                       state_path=os.path.join(tmp, "bridge.json"))
    server = AlpacaServer({("telescope", 0): TelescopeDevice(mount)}, port=0, discovery_port=0,
                          web=ConsoleApp(mount, hz=10.0)).start()
    try:
        put(server.port, "connected", Connected="True")
        put(server.port, "tracking", Tracking="True")
        print(f"web console load: virtual board in real time, bridge polling at 10 Hz, console at 10 Hz, "
              f"{SECONDS:.0f} s per row, PulseGuide 100 ms every 0.4 s")
        print(f"{'pages':>5} {'polls/s':>8} {'guide rtt med':>14} {'p95':>7} {'frames/s/page':>14} "
              f"{'frame build':>12} {'CPU':>6}")
        for n in (0, 1, 4, 16):
            r = run(mount, server, n)
            print(f"{r['pages']:>5} {r['polls_hz']:>8.2f} {r['rtt_med_ms']:>11.1f} ms {r['rtt_p95_ms']:>4.1f} ms "
                  f"{r['frames_hz']:>14.2f} {r['build_ms']:>9.2f} ms {r['cpu_pct']:>5.0f}%", flush=True)
    finally:
        server.stop()
        mount.disconnect()
        srv.stop()


if __name__ == "__main__":
    main()
