"""Benchmark: Modbus round trips through the virtual board's pty and TCP, against the wire time.

Prints figures, asserts nothing.  The virtual board runs in real time; the
pseudo-terminal has no baud rate, so these round trips are the software
cost (pymodbus + firmware slave + simulator); a real RS-485 line adds the
wire time printed beside them.
"""

import os
import statistics
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import regmap as R  # noqa: E402  (after the sys.path set-up above)

from host.link import BoardClient  # noqa: E402  (after the sys.path set-up above)
from host.wiring import board_client  # noqa: E402  (after the sys.path set-up above)
from sim.board import Board  # noqa: E402  (after the sys.path set-up above)
from sim.serve import VirtualBoardServer  # noqa: E402  (after the sys.path set-up above)


def measure(client: BoardClient, seconds: float = 3.0) -> list[float]:
    lat = []
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end:
        t0 = time.perf_counter()
        client.read_input(0, R.STATUS_COUNT)
        lat.append(time.perf_counter() - t0)
    return lat


def wire_ms(baud: int, request_bytes: int, response_bytes: int) -> float:
    char_s = 11 / baud                     # 8 data bits, parity or 2 stop bits, start bit
    gap_s = 3.5 * char_s if baud <= 19200 else 0.00175
    return ((request_bytes + response_bytes) * char_s + 2 * gap_s) * 1000


def main() -> None:
    b = Board(link=True)
    srv = VirtualBoardServer(b, pty=True, tcp_port=0).start()
    try:
        for name, client in (("pty", board_client(srv.pty_path)),
                             ("tcp", board_client(tcp=("127.0.0.1", srv.tcp_port)))):
            with client as c:
                lat = measure(c)
            lat.sort()
            print(f"{name}: {len(lat) / sum(lat):6.0f} status reads/s, latency p50 "
                  f"{statistics.median(lat) * 1000:.2f} ms, p99 {lat[int(len(lat) * 0.99)] * 1000:.2f} ms "
                  f"({R.STATUS_COUNT} registers)")
    finally:
        srv.stop()
    req, resp = 8, 5 + 2 * R.STATUS_COUNT
    for baud in (115200, 38400, 19200):
        w = wire_ms(baud, req, resp)
        print(f"wire time of the status read at {baud} baud: {w:.1f} ms -> at most {1000 / w:.0f} reads/s")


if __name__ == "__main__":
    main()
