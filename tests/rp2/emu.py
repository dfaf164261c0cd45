"""The emulated RP2040 running the real MicroPython rp2 port, as a test fixture.

``Rp2040`` starts ``runner/runner.mjs`` (rp2040js, npm) on the MicroPython v1.27
``RPI_PICO`` build kept beside this file, puts the board's USB CDC (its REPL) on a
pseudo-terminal for mpremote - the project's own ``host.tools.flash`` copies the
firmware through it exactly as onto a real Pico - and speaks the runner's JSON-lines
control port: STEP/DIR edge counts with emulated timestamps, the SSI encoder
model, limit and alarm inputs, GPIO function selects, UART frames with the
RS-485 DE edges timed.

``EmuClock`` and ``EmuPort`` put the host's own ``BoardClient`` on that board in
*emulated* time: a Modbus request is fed to UART0's RX pin at 115200 baud in
emulated time and its reply collected from the TX pin, so every timeout, the
3.5-character silence and the board's comms watchdog are measured on the board's
clock, and the emulator's 0.05-0.2x real-time pace changes no result.
"""

from __future__ import annotations

import datetime as dt
import errno
import json
import os
import shutil
import socket
import subprocess
import termios
import threading
import time
import tty

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
UF2 = os.path.join(HERE, "micropython-v1.27.0-RPI_PICO.uf2")
RUNNER = os.path.join(HERE, "runner", "runner.mjs")

# RP2040 GPIO function select values (datasheet 2.19.2, IO_BANK0 GPIOx_CTRL.FUNCSEL)
UTC0 = dt.datetime(2026, 12, 16, 20, 0, tzinfo=dt.UTC)   # the emulated host clock's start

FUNCSEL = {1: "SPI", 2: "UART", 3: "I2C", 5: "SIO", 6: "PIO0", 7: "PIO1", 31: "NULL"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Rp2040:
    """One emulated Pico: node runner, REPL pseudo-terminal, control connection."""

    def __init__(self, workdir: str, flash_image: str | None = None, xip: bool = True):
        """xip: flash timed through the XIP cache model (runner/xip.mjs); False: one cycle per
        flash access, as stock rp2040js."""
        self.workdir = workdir
        os.makedirs(workdir, exist_ok=True)
        self.log_path = os.path.join(workdir, "events.log")
        self.ctl_port = _free_port()
        node = shutil.which("node")
        if node is None:
            raise RuntimeError("node (Node.js) is needed for the emulated RP2040: make venv installs the npm part")
        # the wiring around the board: the emergency-stop loop closed (GPIO 28 held low)
        argv = [node, RUNNER, "--uf2", UF2, "--ctl-port", str(self.ctl_port), "--log", self.log_path,
                "--low", "28"]
        if flash_image:
            argv += ["--flash-image", flash_image]
        if not xip:
            argv.append("--no-xip")
        self.cdc_out = bytearray()         # everything the board printed on its USB CDC
        self._lock = threading.Lock()
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        os.set_blocking(self.master, False)
        self.tty = os.ttyname(self.slave)
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0, cwd=ROOT,
                                     stderr=open(os.path.join(workdir, "runner.err"), "ab"))
        self._stop = False
        self._pump = threading.Thread(target=self._bridge, name="rp2040-cdc", daemon=True)
        self._pump.start()
        self._sock = self._connect()
        self._f = self._sock.makefile("rw")

    # ---- the REPL on a pseudo-terminal ----

    def _bridge(self) -> None:
        import select
        out = self.proc.stdout.fileno()
        while not self._stop and self.proc.poll() is None:
            r, _, _ = select.select([self.master, out], [], [], 0.2)
            if self.master in r:
                try:
                    d = os.read(self.master, 4096)
                except OSError:
                    d = b""
                if d:
                    try:
                        self.proc.stdin.write(d)
                        self.proc.stdin.flush()
                    except OSError:
                        return
            if out in r:
                d = os.read(out, 4096)
                if not d:
                    return
                with self._lock:
                    self.cdc_out += d
                self._to_tty(d)

    def _to_tty(self, d: bytes) -> None:
        """Forward the board's output to the terminal; with nobody reading it (no mpremote
        connected) the terminal's buffer fills: drop what nobody will read rather than stall the
        emulator (a real USB CDC drops too when the host does not read)."""
        while d:
            try:
                n = os.write(self.master, d)
                d = d[n:]
            except OSError as e:
                if e.errno != errno.EAGAIN:
                    return
                termios.tcflush(self.slave, termios.TCIFLUSH)

    def printed(self) -> str:
        with self._lock:
            return self.cdc_out.decode("utf-8", "replace")

    # ---- control ----

    def _connect(self) -> socket.socket:
        end = time.monotonic() + 60
        while True:
            try:
                return socket.create_connection(("127.0.0.1", self.ctl_port), timeout=600)
            except OSError:
                if self.proc.poll() is not None or time.monotonic() > end:
                    raise RuntimeError(f"the rp2040js runner did not start: see {self.log_path}") from None
                time.sleep(0.1)

    def ctl(self, op: str, **kw) -> dict:
        kw["op"] = op
        self._f.write(json.dumps(kw) + "\n")
        self._f.flush()
        line = self._f.readline()
        if not line:
            raise OSError(f"the rp2040js runner closed its control port: see {self.log_path}")
        r = json.loads(line)
        if "error" in r:
            raise RuntimeError(f"runner op {op}: {r['error']}")
        return r

    def emu_s(self) -> float:
        """Emulated seconds since the first power-up (resets keep counting)."""
        return self.ctl("time")["ns"] / 1e9

    def boots(self) -> int:
        return self.ctl("time")["boots"]

    def run_for(self, seconds: float) -> None:
        self.ctl("wait", us=int(seconds * 1e6))

    def wait_until(self, cond, emu_s: float, step_s: float = 0.05, what: str = "") -> None:
        """Let the board run until cond() holds, at most emu_s emulated seconds."""
        end = self.emu_s() + emu_s
        while not cond():
            if self.emu_s() > end:
                raise AssertionError(f"not within {emu_s} emulated s: {what}")
            self.run_for(step_s)

    def steps(self, times: bool = False, reset: bool = False) -> dict:
        return self.ctl("steps", times=times, reset=reset)

    def set_input(self, pin: int, level: bool) -> dict:
        """Drive an input pin; answers the emulated ns and each axis's STEP net count at that instant."""
        return self.ctl("input", pin=pin, value=bool(level))

    def funcsel(self, pin: int) -> str:
        v = self.ctl("gpio", pin=pin)["funcsel"]
        return FUNCSEL.get(v, f"func {v}")

    def encoder(self, bus: int, axis: str, ppr: int, bits: int, x0: int) -> None:
        """The SSI absolute encoder on SPI bus `bus` reads axis `axis` ('ra'/'dec'): code =
        floor((steps + x0) * 2^bits / ppr)."""
        self.ctl("encoder", bus=bus, axis=axis, ppr_num=ppr, ppr_den=1, bits=bits, x0=x0)

    def save_flash(self, path: str) -> None:
        self.ctl("save_flash", path=path)

    def log(self) -> str:
        with open(self.log_path) as f:
            return f.read()

    def close(self) -> None:
        self._stop = True
        try:
            self.ctl("quit")
        except (OSError, RuntimeError, ValueError):
            pass
        try:
            self.proc.wait(5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._pump.join(2)
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass
        self._sock.close()


class EmuClock:
    """The host's clock interface (host/wiring.py) on the emulated board's time."""

    speed = 1.0

    def __init__(self, board: Rp2040, utc0: dt.datetime):
        self.board = board
        self.utc0 = utc0
        self.t0 = board.emu_s()

    def monotonic(self) -> float:
        return self.board.emu_s()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            self.board.run_for(seconds)

    def utc(self) -> dt.datetime:
        return self.utc0 + dt.timedelta(seconds=self.monotonic() - self.t0)

    now = utc


class EmuPort:
    """A byte port (host/link/ports.py's interface) to UART0 of the emulated board: the request
    is fed to the RX pin at the line's baud rate in emulated time, the reply is what the TX pin
    sent until 3 ms of silence.  ``last`` keeps the runner's timing of the last exchange (reply
    start and end, DE edges, in us after the request's last stop bit)."""

    baudrate = 115200

    def __init__(self, board: Rp2040, reply_timeout_us: int = 300_000):
        self.board = board
        self.reply_timeout_us = reply_timeout_us
        self.where = "emulated RP2040 UART0"
        self._rx = b""
        self.last: dict = {}
        self.exchanges: list[dict] = []
        self.is_open = False

    def open(self) -> None:
        self.is_open = True

    def close(self) -> None:
        self.is_open = False

    def write(self, data: bytes) -> None:
        if not self.is_open:
            raise OSError("emulated UART not open")
        r = self.board.ctl("uart", hex=bytes(data).hex(), timeout_us=self.reply_timeout_us)
        self.last = r
        self.exchanges.append({k: r[k] for k in ("de_edges_us", "reply_start_us", "reply_end_us")})
        self._rx += bytes.fromhex(r["reply"])

    def read(self, max_bytes: int, timeout_s: float) -> bytes:
        if not self._rx:
            if timeout_s > 0:
                self.board.run_for(min(timeout_s, 0.05))
            return b""
        d, self._rx = self._rx[:max_bytes], self._rx[max_bytes:]
        return d

    def discard_input(self) -> int:
        n = len(self._rx)
        self._rx = b""
        return n


def flash(board: Rp2040, build_dir: str, extra=()) -> subprocess.CompletedProcess:
    """`make flash PORT=<the emulated board's REPL>`: host.tools.flash, as a user runs it (extra: its
    further options, e.g. ("--native", "axis/axis.py,mount.py"))."""
    import sys
    return subprocess.run([sys.executable, "-m", "host.tools.flash", "--port", board.tty, "--build-dir", build_dir,
                           *extra],
                          cwd=ROOT, capture_output=True, text=True, timeout=900)


def client(board: Rp2040, utc0: dt.datetime, ports: list | None = None):
    """The host's own BoardClient on the board's UART pins, in emulated time (its port is
    appended to ports: the RS-485 timing of every exchange is checked at the end)."""
    from host.link.client import BoardClient
    port = EmuPort(board)
    if ports is not None:
        ports.append(port)
    return BoardClient(port, EmuClock(board, utc0)).connect()
