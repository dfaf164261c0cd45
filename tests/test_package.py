"""The installable application (issue 26): `make wheel` builds it, a fresh virtual environment installs
it from the wheel alone (its dependencies from PyPI), and every entry point works from there: the
firmware ships inside (skyaxis-flash builds the board's files from the installed package), the
console's three.js too, and skyaxis-sim runs a short simulated night with its bridge."""

import os
import socket
import subprocess
import venv

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENTRY = ("skyaxis-sim", "skyaxis-bridge", "skyaxis-tools", "skyaxis-flash", "skyaxis-observatory")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_wheel_installs_into_a_fresh_venv_and_every_entry_point_runs(tmp_path):
    r = subprocess.run(["make", "--no-print-directory", "wheel"], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    wheel = [f for f in os.listdir(os.path.join(ROOT, "dist")) if f.endswith(".whl")]
    assert len(wheel) == 1, wheel
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    bin_dir = env_dir / "bin"
    r = subprocess.run([str(bin_dir / "pip"), "install", "-q", os.path.join(ROOT, "dist", wheel[0])],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    away = tmp_path / "elsewhere"                   # not the checkout: only the installed package
    away.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["HOME"] = str(tmp_path / "home")
    for name in ENTRY:
        r = subprocess.run([str(bin_dir / name), "--help"], cwd=away, env=env, capture_output=True, text=True,
                           timeout=120)
        assert r.returncode == 0 and "usage:" in r.stdout, (name, r.stderr[-1000:])
    r = subprocess.run([str(bin_dir / "skyaxis-flash"), "--dry-run", "--build-dir", str(tmp_path / "fw")], cwd=away,
                       env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "built" in r.stdout, r.stderr[-1000:]
    assert (tmp_path / "fw" / "main.py").exists() and (tmp_path / "fw" / "regmap.mpy").exists()
    r = subprocess.run([str(bin_dir / "skyaxis-sim"), "--seconds", "2", "--alpaca-port", str(free_port()),
                        "--lx200-port", str(free_port())], cwd=away, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "ASCOM Alpaca telescope at" in r.stdout and "RA tracking" in r.stdout
    site = subprocess.run([str(bin_dir / "python"), "-c", "import host.console.app as a; print(a.THREE.is_dir(), "
                           "a.THREE.as_posix())"], cwd=away, env=env, capture_output=True, text=True).stdout
    assert site.startswith("True") and "site-packages" in site          # the console's three.js is inside
