"""The web console in a real browser: Debian's chromium driven by Playwright against the virtual
board.  Load the page, see the live stream, press Goto, watch the axes move and the position
converge, check the 3D tube points where the mount does, see refused inputs explained, and keep a
screenshot (build/artifacts/console-*.png)."""

import datetime as dt
import math
import os
import shutil
from pathlib import Path

import pytest
from alpaca.exceptions import InvalidValueException
from hostutil import alpaca_stack, fast_board, wait

from host.console import catalog

CHROMIUM = os.environ.get("SKYAXIS_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
ARTIFACTS = Path(__file__).resolve().parents[2] / "build" / "artifacts"
UTC0 = dt.datetime(2026, 12, 13, 20, 0, tzinfo=dt.UTC)

if not CHROMIUM and os.environ.get("SKYAXIS_REQUIRE_BROWSER"):
    raise RuntimeError("SKYAXIS_REQUIRE_BROWSER is set but no chromium is installed (apt install chromium)")
pytestmark = pytest.mark.skipif(not CHROMIUM, reason="no chromium (apt install chromium)")


@pytest.fixture
def browser():
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=[
            "--no-sandbox",                          # CI runs as root
            "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])   # WebGL without a GPU
        yield b
        b.close()


def _frame(page):
    return page.evaluate("window.skyaxis.last")


def _tube_vs_sky(page) -> float:
    """Angle (deg) between the 3D tube's direction and the frame's Alt/Az (x east, y up, z south)."""
    r = page.evaluate("""() => { const v = window.skyaxis.view, f = v.frame;
        return {d: [v.tubeDirection.x, v.tubeDirection.y, v.tubeDirection.z], az: f.az_deg, alt: f.alt_deg}; }""")
    az, alt = math.radians(r["az"]), math.radians(r["alt"])
    want = (math.sin(az) * math.cos(alt), math.sin(alt), -math.cos(az) * math.cos(alt))
    return math.degrees(math.acos(max(-1.0, min(1.0, sum(a * b for a, b in zip(r["d"], want))))))


def _open_console(browser, server, T):
    """Connect the telescope with tracking on, open the console and wait for its live frames;
    returns the page and the list its JavaScript errors go to."""
    T.Connected = True
    T.Tracking = True
    page = browser.new_page(viewport={"width": 1280, "height": 1000})
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(f"http://127.0.0.1:{server.port}/console/")
    page.wait_for_function("window.skyaxis && window.skyaxis.events > 3 && window.skyaxis.last.connected",
                           timeout=20000)
    return page, errors


@pytest.mark.serial
def test_goto_from_the_page_moves_the_axes_and_converges(tmp_path, browser):
    with alpaca_stack(tmp_path, speed=4.0, utc0=UTC0, console_hz=10, board=fast_board()) as (b, srv, mount, server, T):
        page, errors = _open_console(browser, server, T)
        assert page.evaluate("window.skyaxis.webgl"), page.text_content("#view3d")
        page.wait_for_function("window.skyaxis.rateHz > 0", timeout=10000)
        assert page.evaluate("window.skyaxis.rateHz") >= 5.0
        assert page.text_content("#link") == "connected"
        assert _tube_vs_sky(page) < 0.5                 # the model's tube points where the mount does
        a0 = [a["angle_deg"] for a in _frame(page)["axes"]]

        page.fill("#target-input", "Mirfak")          # 57 deg up, 1.5 h east of where it starts
        page.click("#btn-goto")
        page.wait_for_function("document.querySelector('#message').textContent.includes('Mirfak')", timeout=10000)
        assert page.get_attribute("#message", "class") == "ok", page.text_content("#message")
        # the axes move ... (moving and shown slewing in one of the frames the page was given: the
        # slew lasts about a second of wall time, and a loaded machine may let the test look again
        # only after it has ended)
        page.wait_for_function(f"""() => window.skyaxis.recent.some(f => f.slewing && f.axes &&
            (Math.abs(f.axes[0].angle_deg - {a0[0]}) > 2 || Math.abs(f.axes[1].angle_deg - {a0[1]}) > 2))""",
                               timeout=20000)
        assert _tube_vs_sky(page) < 0.5                 # ... the 3D mount with them
        # ... and the position converges on the target and stays (tracking)
        page.wait_for_function("!window.skyaxis.last.slewing", timeout=120000)
        want = catalog.resolve("Mirfak", mount.clock.now())
        def off_arcsec():
            f = _frame(page)
            return (abs(f["ra_h"] - want["ra_h"]) * 15 * math.cos(math.radians(want["dec_deg"])) * 3600,
                    abs(f["dec_deg"] - want["dec_deg"]) * 3600)

        assert wait(lambda: max(off_arcsec()) < 2.0, 10), (
            off_arcsec(),
            {k: _frame(page)[k] for k in ("ra_h", "dec_deg", "target", "slewing", "axes")},
            want,
            T.RightAscension,
            T.Declination,
        )
        f = _frame(page)
        assert f["tracking"] and f["target"]["ra_h"] == pytest.approx(want["ra_h"], abs=1e-6)
        assert _tube_vs_sky(page) < 0.5
        import re  # the panel shows what the frame says
        d, m, sec = map(int, re.match(r"^\+(\d+)°(\d+)'(\d+)\"$", page.text_content("#pos-dec")).groups())
        assert d + m / 60 + sec / 3600 == pytest.approx(_frame(page)["dec_deg"], abs=1.5 / 3600)
        assert page.text_content("#pos-side") in ("east", "west")
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "console-goto.png"))

        # refused inputs: the console's own (a name it does not know) and the telescope's, whose
        # message is the Alpaca face's word for word
        page.fill("#target-input", "Vgea")
        page.click("#btn-goto")
        page.wait_for_function("document.querySelector('#message').textContent.includes('did you mean')", timeout=5000)
        assert page.get_attribute("#message", "class") == "error"
        with pytest.raises(InvalidValueException) as alpaca_says:
            T.SlewToCoordinatesAsync(12.0, 95.0)
        page.fill("#target-input", "12 00 00 +95 00 00")
        page.select_option("#equinox", "JNow")
        page.click("#btn-goto")
        page.wait_for_function("document.querySelector('#message').textContent.includes('0x401')", timeout=5000)
        msg = page.text_content("#message")
        assert str(alpaca_says.value.message) in msg and page.get_attribute("#message", "class") == "error"
        page.fill("#guide-ms", "70000")
        page.click("button.guide[data-dir='0']")
        page.wait_for_function("document.querySelector('#message').textContent.includes('PulseGuide')", timeout=5000)
        assert "65535" in page.text_content("#message")
        assert not _frame(page)["slewing"] and T.Declination == pytest.approx(want["dec_deg"], abs=2 / 3600)
        page.screenshot(path=str(ARTIFACTS / "console-refused.png"))
        print("Alpaca's refusal, shown by the page:", msg)
        # east of the meridian: the flipped (west) pier side, the 3D tube still where the mount points
        page.fill("#target-input", "Capella")
        page.click("#btn-goto")
        page.wait_for_function("window.skyaxis.last.slewing", timeout=10000)
        page.wait_for_function("!window.skyaxis.last.slewing", timeout=120000)
        assert page.text_content("#pos-side") == "west" and _frame(page)["ha_h"] < 0
        assert _tube_vs_sky(page) < 0.5
        assert errors == []


@pytest.mark.serial
def test_altaz_mount_in_the_page(tmp_path, browser):
    """An alt-az mount: its axes named and drawn as azimuth and altitude, the tube where it points."""
    from sim.board import Board, altaz_axes
    az, alt = altaz_axes()
    for a in (az, alt):
        a.profile["slew_mdeg_s"] = 2500
        a.profile["accel_mdeg_s2"] = 3000
    with alpaca_stack(tmp_path, board=Board(az, alt, link=True, seed=9), speed=4.0, utc0=UTC0,
                      mount_type="altaz", track_correction="full", console_hz=10) as (b, srv, mount, server, T):
        page, _ = _open_console(browser, server, T)
        assert page.text_content("#axis1-name") == "Az axis" and page.text_content("#pos-side") == "(alt-az)"
        page.fill("#target-input", "Capella")
        page.click("#btn-goto")
        page.wait_for_function("window.skyaxis.last.slewing", timeout=10000)
        page.wait_for_function("!window.skyaxis.last.slewing", timeout=120000)
        f = _frame(page)
        assert f["axes"][1]["angle_deg"] == pytest.approx(f["alt_deg"], abs=0.05)
        assert _tube_vs_sky(page) < 0.5
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "console-altaz.png"))


@pytest.mark.serial
def test_panels_and_the_other_controls(tmp_path, browser):
    """A moving object's path from its ephemeris (chart and 3D), a Sync from the page feeding the
    pointing panel, the tracking-rate control, park (and a goto refused while parked), unpark."""
    import json
    table = str(Path(__file__).parent / "data" / "aurora_seed002.txt")
    utc0 = dt.datetime(2005, 3, 10, 22, 0, tzinfo=dt.UTC)
    with alpaca_stack(tmp_path, board=fast_board(seed=7), speed=8.0, utc0=utc0, track_correction="full",
                      console_hz=10) as (b, srv, mount, server, T):
        page, errors = _open_console(browser, server, T)
        json.loads(T.Action("skyaxis:ephemeris", table))           # goto 94 Aurora and follow it
        assert wait(lambda: not T.Slewing, 60)
        page.wait_for_function("window.skyaxis.path && window.skyaxis.view.path", timeout=15000)
        assert "94 Aurora" in page.text_content("#target")
        path = page.evaluate("window.skyaxis.path")
        f = _frame(page)
        now = min(path, key=lambda p: abs(p[0] - f["t"]))           # the path passes through the object now
        assert abs(now[0] - f["t"]) < 600
        assert abs(now[2] - f["dec_deg"]) * 3600 < 20 and abs(now[1] - f["ra_h"]) * 54000 < 20, (
            now,
            f["ra_h"],
            f["dec_deg"],
            f["t"],
        )

        # Sync 30" north of where it points: one point in the model, shown in the pointing panel
        page.select_option("#equinox", "JNow")
        page.fill("#target-input", f"{f['ra_h']:.7f} {f['dec_deg'] + 30 / 3600:+.7f}")
        page.click("#btn-sync")
        page.wait_for_function("document.querySelector('#message').textContent.startsWith('synced')", timeout=5000)
        page.wait_for_function("window.skyaxis.pointing && window.skyaxis.pointing.points === 1", timeout=15000)
        rep = T.Action("skyaxis:pointing", "")
        assert json.loads(rep)["points"] == 1 and "NaN" not in rep       # strict JSON for every client

        # while it follows the object (rate offsets), lunar tracking is refused in Alpaca's words
        page.select_option("#track-rate", "1")
        page.wait_for_function("document.querySelector('#message').className === 'error'", timeout=5000)
        assert "set RightAscensionRate = 0 first (0x40B)" in page.text_content("#message")
        page.wait_for_function("document.querySelector('#track-rate').value === '0'", timeout=5000)
        T.Action("skyaxis:ephemeris", "")                           # stop following: now it is taken
        assert wait(lambda: T.RightAscensionRate == 0.0, 5)
        page.select_option("#track-rate", "1")
        assert wait(lambda: "lunar" in page.text_content("#message"), 10), page.text_content("#message")
        assert T.TrackingRate == 1 and page.get_attribute("#message", "class") == "ok"
        page.select_option("#track-rate", "0")
        assert wait(lambda: T.TrackingRate == 0, 5)

        # the board's hand-pad rate, from the page (the Alpaca action underneath), shown back by the frames
        page.select_option("#pad-rate", "slew")
        assert wait(lambda: "hand-pad rate slew" in page.text_content("#message"), 10), page.text_content("#message")
        assert json.loads(T.Action("skyaxis:padrate", ""))["rate"] == "slew"
        page.wait_for_function("document.querySelector('#state').textContent.includes('hand pad: slew rate')",
                               timeout=5000)

        page.click("#btn-park")
        page.wait_for_function("window.skyaxis.last.parked", timeout=60000)
        assert "parked" in page.text_content("#state") and T.AtPark
        page.fill("#target-input", "Capella")
        page.click("#btn-goto")
        page.wait_for_function("document.querySelector('#message').className === 'error'", timeout=5000)
        assert "Unpark" in page.text_content("#message")
        page.click("#btn-unpark")
        page.wait_for_function("!window.skyaxis.last.parked", timeout=10000)
        assert not T.AtPark
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "console-panels.png"))
        assert errors == []
