"""Put the firmware on a board: compile with mpy-cross, copy with mpremote, reset.

    python -m host.tools.flash --port /dev/ttyACM0     (make flash PORT=/dev/ttyACM0)

Every firmware module except ``main.py`` is compiled to ``.mpy`` (bytecode:
faster import, less RAM on the board) into ``build/flash``; ``main.py`` is
copied as source because MicroPython runs ``main.py`` at boot.  The running
firmware is stopped by mpremote's Ctrl-C (main.py brakes the axes to rest and
keeps the watchdog fed from a timer, so the board is not reset mid-copy); the
new files go into ``/.new`` first and are swapped into place in one step,
``main.py`` last, then stale modules (``.py`` shadows ``.mpy`` on import) are
removed - a copy cut short leaves the old firmware whole and bootable.  The
board's configuration files (``cfg_*.bin``) are kept.  The
``.mpy`` format of mpy-cross 1.29 needs MicroPython >= 1.23 on the board;
``--source`` copies the ``.py`` files instead (any MicroPython version).  The control tick's
modules (``NATIVE``) are compiled to ARMv6-M machine code for the RP2040 (``-X emit=native``:
the same source without the bytecode dispatch); ``--no-native`` keeps them bytecode (another
board's CPU).
``--dry-run`` builds and prints the mpremote command without touching a board.
"""

from __future__ import annotations

import argparse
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
          "axis/sine.py", "axis/sidereal.py", "guide/pulse.py", "mount.py", "runloop.py", "hal_rp2_axis.py")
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


def _tool(name: str) -> str:
    here = os.path.join(os.path.dirname(sys.executable), name)
    return here if os.path.exists(here) else (shutil.which(name) or name)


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
            r = subprocess.run([_tool("mpy-cross"), *extra, "-o", dst, rel], cwd=FIRMWARE, capture_output=True,
                               text=True)
            if r.returncode != 0:
                raise SystemExit(f"mpy-cross failed on firmware/{rel}:\n{r.stderr}")
        pairs.append((os.path.join(out_dir, dst_rel), dst_rel.replace(os.sep, "/")))
    return pairs


STAGE = ".new"          # the new firmware is copied here first; the old one runs until the swap

CLEAR_STAGE = """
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
    rm('%s')
except OSError:
    pass
""" % STAGE

SWAP = """
import os
S = '%s'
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
""" % STAGE


def mpremote_argv(port: str, pairs: list[tuple[str, str]]) -> list[str]:
    """mpremote: stop the firmware (its Ctrl-C maintenance stop keeps the watchdog fed; no soft
    reset, which would end that), copy the
    new files into a staging directory, swap them into place in one step (main.py last), reset.
    A copy that fails part-way leaves the old firmware whole and bootable."""
    # "resume": no soft reset before the commands (mpremote <= 1.29 does one by default).  A soft
    # reset deletes every soft timer - the one feeding the watchdog too - and 2 s later the
    # watchdog reset the board in the middle of the copy (found on the emulated RP2040).
    argv = [_tool("mpremote"), "connect", port, "resume", "exec", CLEAR_STAGE, "+", "fs", "mkdir", ":" + STAGE]
    dirs = sorted({os.path.dirname(b) for _, b in pairs if os.path.dirname(b)})
    for d in dirs:
        argv += ["+", "fs", "mkdir", f":{STAGE}/{d}"]
    for local, board in pairs:
        argv += ["+", "fs", "cp", local, f":{STAGE}/{board}"]
    argv += ["+", "exec", SWAP, "+", "reset"]
    return argv


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m host.tools.flash", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--port", default="auto",
                    help="the board's USB serial port, e.g. /dev/ttyACM0 (default: mpremote's auto-detection)")
    ap.add_argument("--source", action="store_true", help="copy .py sources instead of compiled .mpy")
    ap.add_argument("--no-native", action="store_true",
                    help="compile the control tick's modules to bytecode too (default: RP2040 machine code, "
                         "%s)" % ", ".join(NATIVE))
    ap.add_argument("--native", metavar="MODULES",
                    help="compile these firmware modules (comma-separated paths under firmware/, e.g. "
                         "axis/axis.py,mount.py) to machine code instead of the default set")
    ap.add_argument("--build-dir", default=default_build_dir(),
                    help="where to build (default build/flash in a checkout, else a temporary directory)")
    ap.add_argument("--dry-run", action="store_true", help="build and print the mpremote command, touch no board")
    ap.add_argument("--timeout-s", type=float, default=600.0,
                    help="give up on mpremote after this many seconds (default 600; a Pico takes ~20 s)")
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
    cmd = mpremote_argv(args.port, pairs)
    if args.dry_run:
        print(" ".join(c if " " not in c and "\n" not in c else repr(c) for c in cmd))
        return 0
    print(f"copying to the board on {args.port} with mpremote ...", flush=True)
    try:
        r = subprocess.run(cmd, timeout=args.timeout_s)
    except subprocess.TimeoutExpired:
        print(f"mpremote did not finish within {args.timeout_s:.0f} s (the board reset or stopped answering "
              "mid-copy?). The old firmware stays whole until the swap step; run make flash again.",
              file=sys.stderr)
        return 3
    if r.returncode != 0:
        print("mpremote failed: is the board connected, and the port right? (make repl PORT=... to check)",
              file=sys.stderr)
        return r.returncode
    print("done: the board resets and prints its banner (make repl PORT=... to watch it)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
