"""The documented entry points start from a fresh interpreter (outside the source tree's cwd)."""

import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(*args):
    env = dict(os.environ, PYTHONPATH=ROOT)
    return subprocess.run([sys.executable, "-m", *args], cwd="/", env=env, capture_output=True, text=True,
                          timeout=60)


def test_bridge_help_names_the_pointing_model_file():
    r = run("host.bridge", "--help")
    assert r.returncode == 0, r.stderr
    assert "--pointing-model" in r.stdout and r.stdout.startswith("usage: skyaxis-bridge")


def test_pointing_model_tool_fits_simulated_points_and_refuses_bad_input(tmp_path):
    pts = tmp_path / "points.csv"
    r = run("sim.scenarios", "pointing-points", "20", "--out", str(pts), "--save",
            str(tmp_path / "m.json"), "--plot", str(tmp_path / "r.png"), "--json")
    assert r.returncode == 0, r.stderr
    import json
    res = json.loads(r.stdout)
    assert res["points"] == 20 and res["rms_arcsec"] < 1.0 and "MA" in res["terms"]
    assert (tmp_path / "r.png").stat().st_size > 10000
    again = run("host.tools", "pointing-model", str(pts), "--json")
    assert abs(json.loads(again.stdout)["rms_arcsec"] - res["rms_arcsec"]) < 1e-4, (
        again.stderr
    )  # the file holds the points
    wrong = run("host.tools", "pointing-model", str(pts), "--mount", "altaz")
    assert wrong.returncode == 2 and "wrong mount type" in wrong.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("when_utc,ha_deg,dec_deg,axis1_deg,axis2_deg\n2026-12-13,1,2,x,4\n")
    r = run("host.tools", "pointing-model", str(bad))
    assert r.returncode == 2 and "row 2" in r.stderr
    r = run("host.tools", "pointing-model", str(pts), "--terms", "IH,XX")
    assert r.returncode == 2 and "unknown pointing term 'XX'" in r.stderr


def test_ctrl_c_stops_the_bridge_before_the_board_and_says_nothing_after_stopped(tmp_path):
    """make sim with a client connected, then Ctrl-C: the bridge stops while the board still answers,
    so no "board not answering" and no traceback follow "stopped"."""
    import signal
    import socket
    import time
    import urllib.request

    def free_port():
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            return s.getsockname()[1]
    port, lx = free_port(), free_port()
    # the sim's state files go to HOME; faulthandler: a SIGABRT dumps every thread's stack (below)
    env = dict(os.environ, PYTHONPATH=ROOT, HOME=str(tmp_path), PYTHONFAULTHANDLER="1")
    # Ctrl-C as a terminal's foreground job gets it: a test run started in the background by a
    # non-interactive shell (make test & in a script) hands its children SIGINT ignored, and a
    # Python started so installs no KeyboardInterrupt handler (found by the load runs: the sim then
    # never saw the Ctrl-C - its main thread still waiting on the board thread 30 s later)
    p = subprocess.Popen([sys.executable, "-m", "sim", "--alpaca-port", str(port), "--lx200-port", str(lx),
                          "--every", "0"], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        t_end = time.monotonic() + 60
        up = False
        while time.monotonic() < t_end and not up:
            try:
                req = urllib.request.Request(f"http://127.0.0.1:{port}/api/v1/telescope/0/connected",
                                             data=b"Connected=true", method="PUT")
                up = b'"ErrorNumber": 0' in urllib.request.urlopen(req, timeout=30).read()
            except OSError:
                time.sleep(0.5)
        assert up, "the bridge did not come up"
        time.sleep(2.0)                                  # the poller runs
        p.send_signal(signal.SIGINT)
        try:
            out, _ = p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            p.send_signal(signal.SIGABRT)            # where each thread is: the failure says why
            out, _ = p.communicate(timeout=30)
            raise AssertionError("no exit 30 s after Ctrl-C; the threads then:\n" + out[-8000:]) from None
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, out[-2000:]
    tail = out.split("\nstopped", 1)
    assert len(tail) == 2, out[-2000:]
    assert tail[1].strip() == "", tail[1]
    assert "Traceback" not in out and "not answering" not in out
