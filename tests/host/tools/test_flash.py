"""make flash: every firmware module compiled by mpy-cross (main.py as source), one mpremote command."""

import os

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
        assert f":{board.replace(os.sep, '/')}" in text
    assert "mpremote connect /dev/ttyACM9 exec" in text and text.rstrip().endswith("+ reset")
    assert ":axis" in text and "fs mkdir" in text


def test_source_mode_copies_py(tmp_path):
    out = tmp_path / "src"
    pairs = flash.build(str(out), source=True)
    assert all(board.endswith(".py") for _, board in pairs)
    assert len(pairs) == len(flash.firmware_files())


def test_board_clean_script_keeps_configuration(tmp_path, monkeypatch):
    """The script mpremote runs on the board first (MicroPython's os.ilistdir), on a copy of a board's files."""
    import types
    for name in ("main.py", "boot.py", "mount.mpy", "cfg_a.bin", "cfg_b.bin", "axis/axis.py", "axis/nco.mpy"):
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"x")
    monkeypatch.chdir(tmp_path)

    def ilistdir(d):
        for e in os.scandir(d or "."):
            yield (e.name, 0x4000 if e.is_dir() else 0x8000, 0)

    fake_os = types.SimpleNamespace(ilistdir=ilistdir, remove=os.remove, rmdir=os.rmdir)
    code = flash.CLEAN.replace("import os\n", "")
    exec(code, {"os": fake_os})
    left = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    assert left == ["boot.py", "cfg_a.bin", "cfg_b.bin"]
