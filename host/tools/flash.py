"""Put the firmware on a board: compile with mpy-cross, copy with mpremote, reset.

    python -m host.tools.flash --port /dev/ttyACM0     (make flash PORT=/dev/ttyACM0)

Every firmware module except ``main.py`` is compiled to ``.mpy`` (bytecode:
faster import, less RAM on the board) into ``build/flash``; ``main.py`` is
copied as source because MicroPython runs ``main.py`` at boot.  The running
firmware is stopped by mpremote's Ctrl-C (main.py brakes the axes to rest and
keeps the watchdog fed from a timer, so the board is not reset mid-copy); the
new files go into ``/.new`` first (mpremote's transport, 1 KB per raw-REPL step as
base64), every staged file's sha256 is compared with the build, and only then are
they swapped into place in one step, ``main.py`` last, then stale modules (``.py``
shadows ``.mpy`` on import) are removed - a copy cut short or corrupted leaves the
old firmware whole and bootable.  The
board's configuration files (``cfg_*.bin``) are kept.  The
``.mpy`` format of mpy-cross 1.29 needs MicroPython >= 1.23 on the board;
``--source`` copies the ``.py`` files instead (any MicroPython version).  The control tick's
modules (``NATIVE``) are compiled to ARMv6-M machine code for the RP2040 (``-X emit=native``:
the same source without the bytecode dispatch); ``--no-native`` keeps them bytecode (another
board's CPU).
``--dry-run`` builds and prints what would be copied without touching a board.
"""

from __future__ import annotations

import argparse
import binascii
import hashlib
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIRMWARE = os.path.join(ROOT, "firmware")
ENTRY = "main.py"
# the control tick's hot path, compiled to ARMv6-M machine code (mpy-cross -X emit=native) for the
# RP2040's Cortex-M0+: the same source, the bytecode interpreter's dispatch gone (docs/rp2.md:
# tracking both axes 4.4 ms in bytecode, 1.9 ms with this set; native code is loaded into RAM,
# 74 KB of heap stay free)
NATIVE = ("axis/axis.py", "axis/nco.py", "axis/brake.py", "axis/follow.py", "axis/lash.py", "axis/pec.py",
          "axis/sine.py", "axis/sidereal.py", "guide/pulse.py", "guide/inputs.py", "mount.py", "runloop.py",
          "hal_rp2_axis.py")
NATIVE_ARCH = "armv6m"


def default_build_dir() -> str:
    """build/flash in a source checkout; a temporary directory for an installed package (never
    inside site-packages)."""
    if os.path.exists(os.path.join(ROOT, "Makefile")):
        return os.path.join(ROOT, "build", "flash")
    import tempfile
    return os.path.join(tempfile.gettempdir(), "skyaxis-flash")


def firmware_files() -> list[str]:
    out = []
    for d, _, files in os.walk(FIRMWARE):
        for f in sorted(files):
            if f.endswith(".py"):
                out.append(os.path.relpath(os.path.join(d, f), FIRMWARE))
    return sorted(out)


def _mpy_cross() -> list[str]:
    """The mpy-cross binary the mpy-cross package of this interpreter's environment ships (no console
    script on PATH needed, as in a pipx install, whose dependencies' scripts stay inside its venv)."""
    import mpy_cross
    return [mpy_cross.mpy_cross]


def build(out_dir: str, source: bool, native=True) -> list[tuple[str, str]]:
    """Compile (or copy) the firmware into out_dir; returns (local path, board path) pairs.
    native: True for the NATIVE modules as RP2040 machine code, False for none (bytecode like the
    rest), or the firmware-relative paths to compile natively."""
    native = NATIVE if native is True else () if native is False else tuple(native)
    pairs = []
    for rel in firmware_files():
        src = os.path.join(FIRMWARE, rel)
        if rel == ENTRY or source:
            dst_rel = rel
            os.makedirs(os.path.dirname(os.path.join(out_dir, dst_rel)) or out_dir, exist_ok=True)
            shutil.copyfile(src, os.path.join(out_dir, dst_rel))
        else:
            dst_rel = rel[:-3] + ".mpy"
            dst = os.path.join(out_dir, dst_rel)
            os.makedirs(os.path.dirname(dst), exist_ok=True)
            extra = ["-march=" + NATIVE_ARCH, "-X", "emit=native"] if rel.replace(os.sep, "/") in native else []
            r = subprocess.run([*_mpy_cross(), *extra, "-o", dst, rel], cwd=FIRMWARE, capture_output=True,
                               text=True)
            if r.returncode != 0:
                raise SystemExit(f"mpy-cross failed on firmware/{rel}:\n{r.stderr}")
        pairs.append((os.path.join(out_dir, dst_rel), dst_rel.replace(os.sep, "/")))
    return pairs


STAGE = ".new"          # the new firmware is copied here first; the old one runs until the swap

CLEAR_STAGE = f"""
import os
def rm(d):
    for name, kind, *_ in os.ilistdir(d):
        p = d + '/' + name
        if kind == 0x4000:
            rm(p)
        else:
            os.remove(p)
    os.rmdir(d)
try:
    rm('{STAGE}')
except OSError:
    pass
"""

SWAP = f"""
import os
S = '{STAGE}'
keep = ('boot.py',)
new = []
def collect(d):
    for name, kind, *_ in os.ilistdir(S + ('/' + d if d else '')):
        p = d + '/' + name if d else name
        if kind == 0x4000:
            try:
                os.mkdir(p)
            except OSError:
                pass
            collect(p)
        else:
            new.append(p)
collect('')
new.sort(key=lambda p: p == 'main.py')          # main.py last: until then the old one boots
for p in new:
    try:
        os.remove(p)
    except OSError:
        pass
    os.rename(S + '/' + p, p)
def prune(d):
    for name, kind, *_ in os.ilistdir(d):
        p = d + '/' + name if d else name
        if p == S:
            continue
        if kind == 0x4000:
            prune(p)
            try:
                os.rmdir(p)
            except OSError:
                pass
        elif (name.endswith('.py') or name.endswith('.mpy')) and p not in new and p not in keep:
            os.remove(p)                        # a stale module (.py shadows .mpy on import)
prune('')
def rm(d):
    for name, kind, *_ in os.ilistdir(d):
        q = d + '/' + name
        rm(q) if kind == 0x4000 else os.remove(q)
    os.rmdir(d)
rm(S)
print('skyaxis firmware swapped in:', len(new), 'files')
"""


# mpremote's `fs cp` sends a file 256 bytes per exec as a Python bytes literal (about 4 characters
# per byte of .mpy): ~500 round trips for the firmware, each compiled by the board (22 s of board
# time on the emulated RP2040, as on a Pico).  Here each exec carries 1 KB as base64 (1.33
# characters per byte): one exec for most files, half the board time.  Larger steps were not
# faster, and at 3 KB per step the board's watchdog reset it mid-copy on the emulated RP2040 while
# the firmware's feeding timer should have run (docs/rp2.md); 1 KB has run flash after flash.
CHUNK_BYTES = 1024

HELPERS = """
import os
from binascii import a2b_base64 as _a
import hashlib
def _h(p):
    h = hashlib.sha256()
    b = bytearray(512)
    with open(p, 'rb') as f:
        while True:
            n = f.readinto(b)
            if not n:
                break
            h.update(b[:n])
    return h.digest()
"""

RESET = "import time, machine; time.sleep_ms(100); machine.reset()"       # mpremote's own `reset`


def stage_path(board: str) -> str:
    return f"{STAGE}/{board}"


def copy_steps(pairs: list[tuple[str, str]]):
    """What the board runs to stage the new firmware, in order: (file or None, code), code a
    statement block for the raw REPL; a file's name comes with its last step.  Files are written
    under STAGE, CHUNK_BYTES per step as base64."""
    yield None, CLEAR_STAGE
    dirs = sorted({os.path.dirname(b) for _, b in pairs if os.path.dirname(b)})
    mk = "".join(f"os.mkdir({stage_path(d)!r})\n" for d in dirs)
    yield None, HELPERS + f"os.mkdir({STAGE!r})\n" + mk
    for local, board in pairs:
        with open(local, "rb") as f:
            data = f.read()
        chunks = [data[i:i + CHUNK_BYTES] for i in range(0, len(data), CHUNK_BYTES)] or [b""]
        for k, c in enumerate(chunks):
            code = f"_f=open({stage_path(board)!r},'wb')\n" if k == 0 else ""
            code += f"_f.write(_a({binascii.b2a_base64(c, newline=False).decode()!r}))\n" if c else ""
            last = k == len(chunks) - 1
            yield (board if last else None), code + ("_f.close()\n" if last else "")


def verify_expr(pairs: list[tuple[str, str]]) -> str:
    """The board's sha256 of every staged file, as one list."""
    return f"[_h(p) for p in {[stage_path(b) for _, b in pairs]!r}]"


def sha256s(pairs: list[tuple[str, str]]) -> list[bytes]:
    out = []
    for local, _ in pairs:
        with open(local, "rb") as f:
            out.append(hashlib.sha256(f.read()).digest())
    return out


class FlashError(Exception):
    pass


def connect(port: str):
    """mpremote's transport on the port (mpremote's own `connect`: "auto" is the first USB serial
    port), in the raw REPL without a soft reset: mpremote's Ctrl-C stops the firmware (main.py's
    maintenance stop), and a soft reset would delete every soft timer - the one feeding the
    watchdog too - and 2 s later the watchdog would reset the board mid-copy (found on the
    emulated RP2040)."""
    from mpremote.commands import do_connect
    from mpremote.main import State
    from mpremote.transport import TransportError
    state = State()
    try:
        do_connect(state, argparse.Namespace(device=[port]))
        state.transport.enter_raw_repl(soft_reset=False)
    except TransportError as e:
        raise FlashError(f"no MicroPython REPL on {port}: {e.args[0] if e.args else e}") from None
    return state.transport


def flash_board(transport, pairs: list[tuple[str, str]], deadline_s: float, now, out=print) -> None:
    """Stage, verify, swap, reset.  A step that fails or runs past the deadline (s on the clock
    now(), host.wiring's in the tool) stops the flash before the swap: the old firmware stays whole
    and bootable."""
    from mpremote.transport import TransportError
    done, shown = 0, None
    try:
        for board, code in copy_steps(pairs):
            if now() > deadline_s:
                raise FlashError(f"not finished in time (after {done} of {len(pairs)} files): the board reset "
                                 "or stopped answering?")
            transport.exec(code)
            if board is not None:
                done += 1
                if shown is None or now() - shown >= 1.0 or done == len(pairs):
                    out(f"  copied {done}/{len(pairs)} files", flush=True)
                    shown = now()
        got = transport.eval(verify_expr(pairs))
        bad = [b for (_, b), want, have in zip(pairs, sha256s(pairs), got) if want != have]
        if bad:
            raise FlashError(f"the copy of {', '.join(bad)} differs from the build (sha256): nothing swapped")
        ret, err = transport.exec_raw(SWAP, timeout=60)
        if err:
            raise FlashError(f"the swap failed: {err.decode(errors='replace').strip()}")
        out(ret.decode(errors="replace").strip(), flush=True)
        transport.exec_raw_no_follow(RESET)
    except TransportError as e:
        raise FlashError(f"the board stopped answering mid-copy: {e}; the old firmware stays whole until the "
                         "swap step, run make flash again") from None
    finally:
        try:
            transport.close()
        except Exception:
            pass


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m host.tools.flash", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--port", default="auto",
                    help="the board's USB serial port, e.g. /dev/ttyACM0 (default: mpremote's auto-detection)")
    ap.add_argument("--source", action="store_true", help="copy .py sources instead of compiled .mpy")
    ap.add_argument("--no-native", action="store_true",
                    help="compile the control tick's modules to bytecode too (default: RP2040 machine code, "
                         "{})".format(", ".join(NATIVE)))
    ap.add_argument("--native", metavar="MODULES",
                    help="compile these firmware modules (comma-separated paths under firmware/, e.g. "
                         "axis/axis.py,mount.py) to machine code instead of the default set")
    ap.add_argument("--build-dir", default=default_build_dir(),
                    help="where to build (default build/flash in a checkout, else a temporary directory)")
    ap.add_argument("--dry-run", action="store_true", help="build and print what would be copied, touch no board")
    ap.add_argument("--timeout-s", type=float, default=600.0,
                    help="give up after this many seconds, before the swap (default 600; a Pico takes ~10 s)")
    args = ap.parse_args(argv)
    if os.path.isdir(args.build_dir):
        shutil.rmtree(args.build_dir)
    native = not args.no_native
    if args.native is not None:
        if args.no_native:
            ap.error("--native and --no-native exclude each other")
        native = tuple(m.strip() for m in args.native.split(",") if m.strip())
        known = set(firmware_files()) - {ENTRY}
        bad = [m for m in native if m not in known]
        if bad:
            ap.error(f"--native: not a compiled firmware module: {', '.join(bad)} (e.g. axis/axis.py; "
                     f"{ENTRY} stays source)")
    pairs = build(args.build_dir, args.source, native=native)
    kind = "source" if args.source else ".mpy (needs MicroPython >= 1.23 on the board)"
    print(f"built {len(pairs)} files into {args.build_dir}: {kind}")
    steps = sum(1 for _ in copy_steps(pairs))
    size_b = sum(os.path.getsize(local) for local, _ in pairs)
    if args.dry_run:
        print(f"would connect to {args.port} (mpremote, raw REPL without a soft reset), clear :{STAGE}, "
              f"write {len(pairs)} files ({size_b} bytes) in {steps} steps:")
        for _, board in pairs:
            print(f"  :{stage_path(board)}")
        print("then compare every staged file's sha256 with the build, swap them into place (main.py last), reset")
        return 0
    from host.wiring import WallClock
    clock = WallClock()
    print(f"copying {len(pairs)} files ({size_b} bytes) to the board on {args.port} with mpremote ...", flush=True)
    try:
        flash_board(connect(args.port), pairs, clock.monotonic() + args.timeout_s, now=clock.monotonic)
    except FlashError as e:
        print(f"make flash failed: {e}", file=sys.stderr)
        print("is the board connected, and the port right? (make repl PORT=... to check)", file=sys.stderr)
        return 3
    print("done: the board resets and prints its banner (make repl PORT=... to watch it)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
