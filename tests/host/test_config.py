"""The bridge's TOML configuration file (docs/install.md): every option by its long name, sections
only grouping them, the command line overriding, every mistake named."""

import argparse
import os

import pytest

from host import config
from host.bridge import add_arguments

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def parser():
    ap = argparse.ArgumentParser(prog="skyaxis-bridge")
    add_arguments(ap)
    return ap


def test_the_packaged_example_is_valid_and_the_command_line_wins(tmp_path):
    path = os.path.join(ROOT, "packaging", "skyaxis.toml")
    a = config.parse(parser(), ["--config", path, "--lat", "10.5"])
    assert a.port == "/dev/ttyUSB0" and a.lon == pytest.approx(34.016) and a.lat == 10.5
    assert a.lan is True and a.lx200_max_clients == 32 and a.sync_radius == 2.0
    assert a.state == "/var/lib/skyaxis/bridge.json"


@pytest.mark.parametrize("text, words", [
    ("[site]\nlatt = 3\n", "unknown key [site] 'latt'; allowed:"),
    ("lat = 'north'\n", "lat = 'north' is not a valid float"),
    ("mount-type = 'dobson'\n", "allowed: german, altaz"),
    ("lan = 'yes'\n", "lan must be true or false"),
    ("lat = [1, 2]\n", "lat takes one value"),
    ("lat = \n", "not valid TOML"),
])
def test_every_mistake_is_named(tmp_path, capsys, text, words):
    p = tmp_path / "c.toml"
    p.write_text(text)
    with pytest.raises(SystemExit) as e:
        config.parse(parser(), ["--config", str(p)])
    assert e.value.code == 2 and words in capsys.readouterr().err


def test_a_missing_file_is_named(capsys):
    with pytest.raises(SystemExit):
        config.parse(parser(), ["--config", "/nonexistent/skyaxis.toml"])
    assert "/nonexistent/skyaxis.toml" in capsys.readouterr().err
