"""INDI's own command-line clients (Debian indi-bin) for the tests, and the rule that skips those
tests where INDI is not installed - or fails them where SKYAXIS_REQUIRE_INDI=1 says it must be."""

import os
import shutil
import subprocess

import pytest


def indi_mark(*programs, need_netns=False):
    """pytestmark for a module that needs these INDI programs (and a private network namespace)."""
    why = None
    if not all(shutil.which(p) for p in programs):
        why = "INDI (Debian indi-bin) is not installed"
    elif need_netns:
        import netns
        if not netns.available():
            why = "no private network namespace here (needs root, unshare, nsenter, ip)"
    if why and os.environ.get("SKYAXIS_REQUIRE_INDI") == "1":
        raise RuntimeError(f"SKYAXIS_REQUIRE_INDI=1 but {why}")
    return pytest.mark.skipif(why is not None, reason=why or "")


class IndiTools:
    """indi_setprop / indi_getprop on one INDI server, always under a timeout; run: subprocess.run
    or a network namespace's run."""

    def __init__(self, port, home, run=subprocess.run):
        self.port, self.run = str(port), run
        self.env = dict(os.environ, HOME=str(home))

    def _run(self, argv):
        kw = dict(check=False, env=self.env)
        if self.run is subprocess.run:
            kw.update(capture_output=True, timeout=20)
        return self.run(argv, **kw)

    def set(self, spec):
        r = self._run(["timeout", "15", "indi_setprop", "-h", "127.0.0.1", "-p", self.port, "-t", "10", spec])
        assert r.returncode == 0, f"indi_setprop {spec}: {r.stderr.decode()}"

    def get(self, spec, default=None):
        r = self._run(["timeout", "10", "indi_getprop", "-h", "127.0.0.1", "-p", self.port, "-1", "-t", "3", spec])
        out = r.stdout.decode().strip()
        return out if r.returncode == 0 and out else default

    def all(self, spec) -> dict:
        r = self._run(["timeout", "10", "indi_getprop", "-h", "127.0.0.1", "-p", self.port, "-t", "3", spec])
        return dict(line.split("=", 1) for line in r.stdout.decode().splitlines() if "=" in line)

    def number(self, spec):
        v = self.get(spec)
        return None if v is None else float(v)
