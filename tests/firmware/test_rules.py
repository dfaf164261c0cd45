# lane: cpython
"""The firmware's rules, enforced on every file in firmware/ (CPython lane).

- integer only: no float literal, no true division `/` or `/=`, no `math`;
- MicroPython-safe imports: only time, gc, struct, array, micropython, the
  firmware's own modules, and machine/rp2 in the board HAL and main.py alone;
- time differences only through ticks_diff: a subtraction involving a
  ticks_us()/ticks_ms() call or a time-stamp name is refused;
- every file compiles with mpy-cross (MicroPython's own compiler).
"""

import ast
import os
import re
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FW = os.path.join(ROOT, "firmware")
ALLOWED = {"time", "gc", "struct", "array", "micropython", "sys"}
BOARD_ONLY = {"machine", "rp2", "os"}   # os: the board HAL's urandom (boot id) only
BOARD_FILES = re.compile(r"(^main\.py$|^hal_rp2.*\.py$)")
BOARD_HAL = {"hal_rp2"}           # the RP2040 HAL module, imported by main.py only
STAMP = re.compile(r"(^|_)(now|last|start|t0|stamp)(_us|_ms)?$")


def firmware_files():
    out = []
    for d, _, files in os.walk(FW):
        for f in files:
            if f.endswith(".py"):
                out.append(os.path.relpath(os.path.join(d, f), FW))
    return sorted(out)


def own_modules():
    mods = set()
    for rel in firmware_files():
        mods.add(rel.split(os.sep)[0].removesuffix(".py"))
    return mods


def _is_stamp(node):
    if isinstance(node, ast.Call):
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
        return name in ("ticks_us", "ticks_ms", "ticks_cpu")
    if isinstance(node, ast.Name):
        return bool(STAMP.search(node.id))
    if isinstance(node, ast.Attribute):
        return bool(STAMP.search(node.attr))
    return False


def violations(rel, src):
    tree = ast.parse(src, rel)
    own = own_modules()
    bad = []
    for node in ast.walk(tree):
        line = getattr(node, "lineno", 0)
        if isinstance(node, ast.Constant) and isinstance(node.value, (float, complex)):
            bad.append(f"{rel}:{line}: float literal {node.value!r}")
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
            bad.append(f"{rel}:{line}: true division '/' (use // with a named scale)")
        elif isinstance(node, ast.AugAssign) and isinstance(node.op, ast.Div):
            bad.append(f"{rel}:{line}: '/='")
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Sub):
            if _is_stamp(node.left) or _is_stamp(node.right):
                bad.append(f"{rel}:{line}: time-stamp subtraction (use ticks_diff)")
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            for n in names:
                top = n.split(".")[0]
                if top in BOARD_ONLY:
                    if not BOARD_FILES.search(os.path.basename(rel)):
                        bad.append(f"{rel}:{line}: '{top}' imported outside the board HAL")
                elif top in BOARD_HAL and os.path.basename(rel) == "main.py":
                    pass
                elif top == "math":
                    bad.append(f"{rel}:{line}: 'math' is not integer-only")
                elif top not in ALLOWED and top not in own:
                    bad.append(f"{rel}:{line}: '{n}' is not a MicroPython module")
    return bad


@pytest.mark.parametrize("rel", firmware_files())
def test_firmware_file_follows_rules(rel):
    with open(os.path.join(FW, rel)) as f:
        src = f.read()
    assert violations(rel, src) == []


@pytest.mark.parametrize("snippet, what", [
    ("x = 1.5\n", "float literal"),
    ("x = a / b\n", "true division"),
    ("x /= 2\n", "'/='"),
    ("import math\n", "'math'"),
    ("import dataclasses\n", "not a MicroPython module"),
    ("from machine import Pin\n", "outside the board HAL"),
    ("dt = time.ticks_us() - t0\n", "time-stamp subtraction"),
    ("dt = now_us - last_us\n", "time-stamp subtraction"),
])
def test_rules_catch_each_violation(snippet, what):
    found = violations("axis/example.py", snippet)
    assert any(what in v for v in found), found


def _mpy_cross():
    beside = os.path.join(os.path.dirname(sys.executable), "mpy-cross")
    exe = beside if os.path.exists(beside) else shutil.which("mpy-cross")
    assert exe, "mpy-cross not installed (pip install mpy-cross; `make venv` does it)"
    return exe


@pytest.mark.parametrize("rel", firmware_files())
def test_compiles_with_mpy_cross(rel, tmp_path):
    out = tmp_path / "out.mpy"
    r = subprocess.run([_mpy_cross(), "-o", str(out), os.path.join(FW, rel)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 0


def test_mpy_cross_rejects_what_micropython_cannot_run(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f(a, /):\n    return a\n")
    r = subprocess.run([_mpy_cross(), "-o", str(tmp_path / "bad.mpy"), str(bad)],
                       capture_output=True, text=True)
    assert r.returncode != 0
