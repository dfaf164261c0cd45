"""The web console's HTTP side, served by the Alpaca server on the same port (loopback default).

    /                       -> redirect to /console/
    /console/               the page (static/index.html) and /console/static/<file>
    /console/vendor/three/  three.js from the project's node_modules (npm ci), never a CDN
    /console/api/config     mount type, site, the Alpaca telescope's path, update rate
    /console/api/stars      bright stars of date (?mag=5.0)
    /console/api/resolve    ?q=Vega|HIP 91262|18 36 56 +38 47&equinox=J2000|JNow -> the place to slew to
    /console/api/ephemeris  the followed moving object's path
    /console/events         server-sent events: one frame per update (stream.py)

Controls are not here: the page sends them to the Alpaca telescope itself
(/api/v1/telescope/0/...), so a goto, sync, park, rate or pulse is validated, refused and
explained exactly as for any Alpaca client.
"""

from __future__ import annotations

import json
import mimetypes
from pathlib import Path
from urllib.parse import parse_qsl

from host.ascom_bridge.alpaca import send_whole
from host.console import catalog
from host.console.snapshot import ephemeris_path
from host.console.stream import Publisher

ROOT = Path(__file__).resolve().parents[2]
STATIC = Path(__file__).resolve().parent / "static"
THREE = ROOT / "node_modules" / "three"


class ConsoleApp:
    def __init__(self, mount, telescope_number: int = 0, hz: float = 10.0, three_dir: Path = THREE):
        self.mount = mount
        self.telescope = f"/api/v1/telescope/{telescope_number}"
        self.hz = hz
        self.publisher = Publisher(mount, hz)
        self.vendor = {"build": three_dir / "build", "addons": three_dir / "examples" / "jsm"}
        self._stars = {}

    def stop(self) -> None:
        self.publisher.stop()

    def handles(self, path: str) -> bool:
        return path in ("", "/", "/favicon.ico", "/console") or path.startswith("/console/")

    def handle(self, h, method: str, path: str, query: str) -> None:
        if method != "GET":
            return self._send(h, 405, b"the console's own paths are GET only; controls go to the Alpaca API",
                              "text/plain; charset=utf-8")
        if path == "/favicon.ico":
            return self._file(h, STATIC, "favicon.svg")
        if path in ("", "/", "/console"):
            h.send_response(302)
            h.send_header("Location", "/console/")
            h.send_header("Content-Length", "0")
            h.end_headers()
            return
        rest = path[len("/console/"):]
        q = dict(parse_qsl(query, keep_blank_values=True))
        if rest in ("", "index.html"):
            return self._file(h, STATIC, "index.html")
        if rest.startswith("static/"):
            return self._file(h, STATIC, rest[len("static/"):])
        if rest.startswith("vendor/three/"):
            kind, _, sub = rest[len("vendor/three/"):].partition("/")
            if kind not in self.vendor:
                return self._not_found(h, path)
            if not self.vendor[kind].is_dir():
                return self._send(h, 503, b"three.js is not installed: run `make venv` (npm ci) in the "
                                          b"skyaxis checkout", "text/plain; charset=utf-8")
            return self._file(h, self.vendor[kind], sub)
        if rest == "events":
            return self._events(h)
        if rest.startswith("api/"):
            return self._api(h, rest[4:], q)
        return self._not_found(h, path)

    # ---- the API ----

    def _api(self, h, name: str, q: dict) -> None:
        m = self.mount
        if name == "config":
            site = m.astro.site
            return self._json(h, {"mount_type": "altaz" if m.altaz else "german", "telescope": self.telescope,
                                  "latitude_deg": site.latitude_deg, "longitude_deg": site.longitude_deg,
                                  "elevation_m": site.elevation_m, "hz": self.hz})
        if name == "stars":
            try:
                mag = float(q.get("mag", "5.0"))
            except ValueError:
                return self._json(h, {"error": f"mag {q.get('mag')!r} is not a number"}, 400)
            if not -2.0 <= mag <= 8.0:
                return self._json(h, {"error": f"mag {mag} out of range -2..8 (Hipparcos is complete to ~8)"}, 400)
            key = round(mag, 1)
            if key not in self._stars:      # of date: precession over a night is far below a pixel
                self._stars[key] = catalog.bright_stars(m.clock.now(), key)
            return self._json(h, {"mag_limit": key, "stars": self._stars[key]})
        if name == "resolve":
            try:
                return self._json(h, catalog.resolve(q.get("q", ""), m.clock.now(), q.get("equinox", catalog.J2000)))
            except ValueError as e:
                return self._json(h, {"error": str(e)}, 400)
        if name == "ephemeris":
            return self._json(h, ephemeris_path(m))
        return self._json(h, {"error": f"unknown console API {name!r}: config, stars, resolve, ephemeris"}, 404)

    def _events(self, h) -> None:
        h.close_connection = True
        h.send_response(200)
        h.send_header("Content-Type", "text/event-stream")
        h.send_header("Cache-Control", "no-cache")
        h.send_header("Connection", "close")
        h.end_headers()
        self.publisher.serve(h.wfile)

    # ---- plumbing ----

    def _file(self, h, base: Path, sub: str) -> None:
        p = (base / sub).resolve()
        if not p.is_relative_to(base.resolve()) or not p.is_file():
            return self._not_found(h, sub)
        ctype = mimetypes.guess_type(p.name)[0] or "application/octet-stream"
        if p.suffix in (".js", ".mjs"):
            ctype = "text/javascript"
        self._send(h, 200, p.read_bytes(), ctype + ("; charset=utf-8" if ctype.startswith("text") else ""))

    def _not_found(self, h, what: str) -> None:
        self._send(h, 404, f"not found: {what}".encode(), "text/plain; charset=utf-8")

    def _json(self, h, body: dict, code: int = 200) -> None:
        self._send(h, code, json.dumps(body).encode(), "application/json")

    @staticmethod
    def _send(h, code: int, data: bytes, ctype: str) -> None:
        send_whole(h, code, data, ctype, (("Cache-Control", "no-store"),))


def console_url(server) -> str:
    return f"http://{'127.0.0.1' if server.host in ('0.0.0.0', '') else server.host}:{server.port}/console/"
