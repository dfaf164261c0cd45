"""One wiring, one configuration: host/bridge.py composes the bridge of skyaxis-bridge and of
python -m sim from the same options, on the mount host/wiring.py builds."""

import os
import subprocess
import sys

import pytest

from host import wiring
from host.bridge import bridge_options, build

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _link():
    return wiring.board_client(tcp=("127.0.0.1", 9))       # never opened: building connects nothing


def test_the_options_reach_the_mount_and_the_server(tmp_path):
    horizon = tmp_path / "horizon.txt"
    horizon.write_text("0 20\n180 10\n")
    args = bridge_options(
        [
            "--min-alt",
            "12",
            "--horizon",
            str(horizon),
            "--max-alt",
            "85",
            "--lat",
            "40.5",
            "--sync-radius",
            "1.5",
            "--time-check",
            "0",
            "--no-console",
            "--alpaca-port",
            "0",
            "--no-discovery",
            "--state",
            str(tmp_path / "s.json"),
            "--pointing-model",
            str(tmp_path / "p.json"),
            "--pec-model",
            str(tmp_path / "pec.json"),
        ]
    )
    b = build(args, _link(), wiring.WallClock())
    mount, server = b.mount, b.alpaca
    assert mount.limits.min_alt_deg == 12 and mount.limits.max_alt_deg == 85 and mount.limits.horizon is not None
    assert mount.astro.site.latitude_deg == 40.5 and mount.board_clock.check_s == 0
    assert server.web is None and ("telescope", 0) in server.devices


def test_a_bad_value_is_refused_before_anything_runs(tmp_path):
    args = bridge_options(["--lat", "95", "--no-discovery", "--alpaca-port", "0", "--state", str(tmp_path / "s.json")])
    with pytest.raises(ValueError, match="latitude"):
        build(args, _link(), wiring.WallClock())


def test_the_simulator_takes_the_bridges_options():
    """python -m sim lists the bridge's limits, site and air options (once its bridge was wired by hand,
    without limits or horizon) and refuses a mount type its board does not have."""
    env = dict(os.environ, PYTHONPATH=ROOT)
    r = subprocess.run([sys.executable, "-m", "sim", "--help"], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0
    for opt in ("--horizon", "--min-alt", "--meridian-past", "--sync-radius", "--pressure", "--lx200-port",
                "--config"):
        assert opt in r.stdout, opt
    r = subprocess.run([sys.executable, "-m", "sim", "--mount-type", "altaz", "--seconds", "1"], capture_output=True,
                       text=True, env=env, timeout=60)
    assert r.returncode == 2 and "--altaz" in r.stderr
