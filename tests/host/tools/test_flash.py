"""make flash: every firmware module compiled by mpy-cross (main.py as source), one mpremote command."""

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
    # resume: no soft reset first (it would delete the timer that feeds the watchdog)
    assert "mpremote connect /dev/ttyACM9 resume exec" in text and text.rstrip().endswith("+ reset")
    assert f":{flash.STAGE}/axis" in text and "fs mkdir" in text
    assert text.index("fs cp") < text.rindex("exec")     # the swap runs after every copy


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
