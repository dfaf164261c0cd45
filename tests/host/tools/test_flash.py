"""make flash: every firmware module compiled by mpy-cross (main.py as source), copied over mpremote's
transport into a staging directory, verified, swapped in."""

import os

import pytest

from host.tools import flash


def test_dry_run_builds_every_module(tmp_path, capsys):
    out = tmp_path / "flash"
    assert flash.main(["--port", "/dev/ttyACM9", "--dry-run", "--build-dir", str(out)]) == 0
    text = capsys.readouterr().out
    files = flash.firmware_files()
    assert "main.py" in files and "hal_rp2.py" in files and os.path.join("axis", "axis.py") in files
    for rel in files:
        board = rel if rel == "main.py" else rel[:-3] + ".mpy"
        local = out / board
        assert local.exists(), board
        if board.endswith(".mpy"):
            assert local.read_bytes()[:1] == b"M"            # a MicroPython .mpy header
        assert f":{flash.STAGE}/{board.replace(os.sep, '/')}" in text     # staged, not over the running one
    assert "/dev/ttyACM9" in text and "without a soft reset" in text and "sha256" in text
    assert text.index("sha256") > text.rindex(f":{flash.STAGE}/")     # verified and swapped after every copy


def test_source_mode_copies_py(tmp_path):
    out = tmp_path / "src"
    pairs = flash.build(str(out), source=True)
    assert all(board.endswith(".py") for _, board in pairs)
    assert len(pairs) == len(flash.firmware_files())


def _board_fs(tmp_path, monkeypatch):
    """MicroPython's os on a directory standing for the board's flash (its root is "")."""
    import types
    monkeypatch.chdir(tmp_path)
    renamed = []

    def ilistdir(d):
        for e in os.scandir(d or "."):
            yield (e.name, 0x4000 if e.is_dir() else 0x8000, 0)

    def rename(a, b):
        renamed.append(b)
        os.rename(a, b)
    return types.SimpleNamespace(ilistdir=ilistdir, remove=os.remove, rmdir=os.rmdir, mkdir=os.mkdir,
                                 rename=rename), renamed


def _files(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


def test_the_swap_puts_the_new_firmware_in_place_main_last_and_keeps_the_configuration(tmp_path, monkeypatch):
    old = ("main.py", "boot.py", "mount.mpy", "stale.py", "cfg_a.bin", "cfg_b.bin", "axis/axis.py", "axis/nco.mpy")
    new = ("main.py", "mount.mpy", "axis/axis.mpy", "axis/nco.mpy", "guide/pulse.mpy")
    for name in old:
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"old")
    for name in new:
        p = tmp_path / flash.STAGE / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"new")
    fake_os, renamed = _board_fs(tmp_path, monkeypatch)
    exec(flash.SWAP.replace("import os\n", ""), {"os": fake_os, "print": lambda *a: None})
    assert _files(tmp_path) == sorted(("boot.py", "cfg_a.bin", "cfg_b.bin") + new)
    assert all((tmp_path / n).read_bytes() == b"new" for n in new)
    assert renamed[-1] == "main.py"                          # until the very end the old one boots
    assert not (tmp_path / flash.STAGE).exists()


def test_a_copy_cut_short_leaves_the_old_firmware_whole(tmp_path, monkeypatch):
    """mpremote fails half-way through the copies: nothing outside the staging directory was touched,
    and the next flash clears the half-filled stage first."""
    for name in ("main.py", "mount.mpy", "cfg_a.bin"):
        (tmp_path / name).write_bytes(b"old")
    (tmp_path / flash.STAGE).mkdir()
    (tmp_path / flash.STAGE / "mount.mpy").write_bytes(b"half")
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == ["cfg_a.bin", "main.py", "mount.mpy"]
    assert all((tmp_path / n).read_bytes() == b"old" for n in ("main.py", "mount.mpy"))
    fake_os, _ = _board_fs(tmp_path, monkeypatch)
    exec(flash.CLEAR_STAGE.replace("import os\n", ""), {"os": fake_os})
    assert not (tmp_path / flash.STAGE).exists() and (tmp_path / "main.py").read_bytes() == b"old"


def _arch(path) -> int:
    """The native architecture in a .mpy header (byte 2: arch << 2 | sub-version; 0: bytecode only)."""
    return path.read_bytes()[2] >> 2


def test_the_tick_modules_are_rp2040_machine_code_and_the_rest_bytecode(tmp_path):
    native = tmp_path / "native"
    flash.build(str(native), source=False)
    plain = tmp_path / "plain"
    flash.build(str(plain), source=False, native=False)
    for rel in flash.firmware_files():
        if rel == "main.py":
            continue
        mpy = rel[:-3] + ".mpy"
        want = 4 if rel.replace(os.sep, "/") in flash.NATIVE else 0     # MP_NATIVE_ARCH_ARMV6M: the Cortex-M0+
        assert _arch(native / mpy) == want, rel
        assert _arch(plain / mpy) == 0, rel
    assert set(flash.NATIVE) <= {r.replace(os.sep, "/") for r in flash.firmware_files()}


def test_native_chooses_the_machine_code_modules_and_names_a_wrong_one(tmp_path, capsys):
    out = tmp_path / "sel"
    flash.build(str(out), source=False, native=("mount.py",))
    assert _arch(out / "mount.mpy") == 4 and _arch(out / "axis" / "axis.mpy") == 0
    for bad in ("main.py", "nope.py", "axis/axis.py,axis/nope.py"):
        with pytest.raises(SystemExit):
            flash.main(["--native", bad, "--dry-run", "--build-dir", str(tmp_path / "b")])
        assert "not a compiled firmware module" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        flash.main(["--native", "mount.py", "--no-native", "--dry-run", "--build-dir", str(tmp_path / "b")])
    assert flash.main(["--native", "mount.py,axis/nco.py", "--dry-run", "--build-dir", str(tmp_path / "b")]) == 0
    assert _arch(tmp_path / "b" / "axis" / "nco.mpy") == 4 and _arch(tmp_path / "b" / "axis" / "axis.mpy") == 0


class _FakeBoard:
    """mpremote's transport to a board whose flash is a directory: each raw-REPL block runs in one
    namespace (as the board's REPL keeps its globals), with MicroPython's os.ilistdir.  corrupt: a
    file whose first write lands with one byte changed; fail_at: the exec number that raises
    mpremote's TransportError."""

    def __init__(self, fake_os, corrupt=None, fail_at=None):
        self.ns = {"os": fake_os, "print": self._print}
        self.fake_os = fake_os
        self.corrupt, self.fail_at = corrupt, fail_at
        self.execs, self.printed, self.closed, self.reset = 0, [], False, False

    def _print(self, *a):
        self.printed.append(" ".join(str(x) for x in a))

    def _run(self, code):
        from mpremote.transport import TransportError
        self.execs += 1
        if self.fail_at == self.execs:
            raise TransportError("timeout waiting for first EOF reception")
        code = code.replace("import os\n", "")
        if self.corrupt and f"open('{flash.STAGE}/{self.corrupt}','wb')" in code:
            code = code.replace("_f.write(_a(", "_f.write(b'X'+_a(", 1)
        exec(code, self.ns)

    def exec(self, code):
        self._run(code)
        return b""

    def eval(self, expr):
        return eval(expr, self.ns)

    def exec_raw(self, code, timeout=10):
        self._run(code)
        return "\n".join(self.printed).encode(), b""

    def exec_raw_no_follow(self, code):
        assert "machine.reset()" in code
        self.reset = True

    def close(self):
        self.closed = True


def _old_firmware(root):
    for name in ("main.py", "mount.mpy", "cfg_a.bin"):
        (root / name).write_bytes(b"old")


def test_the_copy_stages_verifies_swaps_and_resets(tmp_path, monkeypatch):
    pairs = flash.build(str(tmp_path / "build"), source=False)
    board = tmp_path / "board"
    board.mkdir()
    _old_firmware(board)
    fake_os, _ = _board_fs(board, monkeypatch)
    fb = _FakeBoard(fake_os)
    lines = []
    flash.flash_board(fb, pairs, deadline_s=10.0, now=lambda: 0.0, out=lambda *a, **k: lines.append(a[0]))
    for local, name in pairs:
        assert (board / name).read_bytes() == open(local, "rb").read(), name
    assert (board / "cfg_a.bin").read_bytes() == b"old" and not (board / flash.STAGE).exists()
    assert fb.reset and fb.closed
    # CHUNK_BYTES per step: at most a step per file and per CHUNK_BYTES, far fewer than 256 bytes per step
    size_b = sum(os.path.getsize(p) for p, _ in pairs)
    assert fb.execs <= len(pairs) + size_b // flash.CHUNK_BYTES + 4 < size_b // 256
    assert lines[-2] == f"  copied {len(pairs)}/{len(pairs)} files" and "swapped in" in lines[-1]


@pytest.mark.parametrize("fault", ["corrupt", "cut", "late"])
def test_a_bad_copy_never_swaps_and_says_why(tmp_path, monkeypatch, fault):
    pairs = flash.build(str(tmp_path / "build"), source=False)
    board = tmp_path / "board"
    board.mkdir()
    _old_firmware(board)
    fake_os, _ = _board_fs(board, monkeypatch)
    fb = _FakeBoard(fake_os, corrupt="axis/axis.mpy" if fault == "corrupt" else None,
                    fail_at=9 if fault == "cut" else None)
    t = iter(range(10 ** 6))
    with pytest.raises(flash.FlashError) as e:
        flash.flash_board(fb, pairs, deadline_s=5 if fault == "late" else 10 ** 9, now=lambda: next(t),
                          out=lambda *a, **k: None)
    want = {"corrupt": "axis/axis.mpy differs from the build", "cut": "stopped answering mid-copy",
            "late": "not finished in time"}[fault]
    assert want in str(e.value)
    assert sorted(p.name for p in board.iterdir() if p.is_file()) == ["cfg_a.bin", "main.py", "mount.mpy"]
    assert all((board / n).read_bytes() == b"old" for n in ("main.py", "mount.mpy"))
    assert not fb.reset and fb.closed
