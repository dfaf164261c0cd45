"""Put the firmware on a board: compile with mpy-cross, copy with mpremote, reset.

    python -m host.tools.flash --port /dev/ttyACM0     (make flash PORT=/dev/ttyACM0)

Every firmware module except ``main.py`` is compiled to ``.mpy`` (bytecode:
faster import, less RAM on the board) into ``build/flash``; ``main.py`` is
copied as source because MicroPython runs ``main.py`` at boot.  Stale copies
of the same modules (``.py`` shadows ``.mpy`` on import) are removed from the
board first; the board's configuration files (``cfg_*.bin``) are kept.  The
``.mpy`` format of mpy-cross 1.29 needs MicroPython >= 1.23 on the board;
``--source`` copies the ``.py`` files instead (any MicroPython version).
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


def build(out_dir: str, source: bool) -> list[tuple[str, str]]:
    """Compile (or copy) the firmware into out_dir; returns (local path, board path) pairs."""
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
            r = subprocess.run([_tool("mpy-cross"), "-o", dst, rel], cwd=FIRMWARE, capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"mpy-cross failed on firmware/{rel}:\n{r.stderr}")
        pairs.append((os.path.join(out_dir, dst_rel), dst_rel.replace(os.sep, "/")))
    return pairs


CLEAN = """
import os
keep = ('boot.py',)
def walk(d):
    for name, kind, *_ in os.ilistdir(d):
        p = d + '/' + name if d else name
        if kind == 0x4000:
            walk(p)
            try:
                os.rmdir(p)
            except OSError:
                pass
        elif (name.endswith('.py') or name.endswith('.mpy')) and p not in keep:
            os.remove(p)
walk('')
"""


def mpremote_argv(port: str, pairs: list[tuple[str, str]]) -> list[str]:
    argv = [_tool("mpremote"), "connect", port, "exec", CLEAN]
    dirs = sorted({os.path.dirname(b) for _, b in pairs if os.path.dirname(b)})
    for d in dirs:
        argv += ["+", "fs", "mkdir", ":" + d]
    for local, board in pairs:
        argv += ["+", "fs", "cp", local, ":" + board]
    argv += ["+", "reset"]
    return argv


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m host.tools.flash", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--port", default="auto",
                    help="the board's USB serial port, e.g. /dev/ttyACM0 (default: mpremote's auto-detection)")
    ap.add_argument("--source", action="store_true", help="copy .py sources instead of compiled .mpy")
    ap.add_argument("--build-dir", default=os.path.join(ROOT, "build", "flash"), help="where to build (default build/flash)")
    ap.add_argument("--dry-run", action="store_true", help="build and print the mpremote command, touch no board")
    args = ap.parse_args(argv)
    if os.path.isdir(args.build_dir):
        shutil.rmtree(args.build_dir)
    pairs = build(args.build_dir, args.source)
    kind = "source" if args.source else ".mpy (needs MicroPython >= 1.23 on the board)"
    print(f"built {len(pairs)} files into {os.path.relpath(args.build_dir, ROOT)}: {kind}")
    cmd = mpremote_argv(args.port, pairs)
    if args.dry_run:
        print(" ".join(c if " " not in c and "\n" not in c else repr(c) for c in cmd))
        return 0
    print(f"copying to the board on {args.port} with mpremote ...", flush=True)
    r = subprocess.run(cmd)
    if r.returncode != 0:
        print("mpremote failed: is the board connected, and the port right? (make repl PORT=... to check)",
              file=sys.stderr)
        return r.returncode
    print("done: the board resets and prints its banner (make repl PORT=... to watch it)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
