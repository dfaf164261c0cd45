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

from host.console import catalog
from host.console.snapshot import ephemeris_path
from host.console.stream import Publisher
from host.httpserver import Response

ROOT = Path(__file__).resolve().parents[2]
STATIC = Path(__file__).resolve().parent / "static"
# three.js: the checkout's node_modules (npm ci), or the copy an installed wheel carries
# (host/console/vendor/three, put there by `make wheel`)
THREE = ROOT / "node_modules" / "three"
if not THREE.is_dir():
    THREE = Path(__file__).resolve().parent / "vendor" / "three"


class ConsoleApp:
    def __init__(self, mount, telescope_number: int = 0, hz: float = 10.0, three_dir: Path = THREE):
        self.mount = mount
        self.telescope = f"/api/v1/telescope/{telescope_number}"
        self.hz = hz
        self.publisher = Publisher(mount, hz)
        addons = three_dir / "examples" / "jsm"
        self.vendor = {"build": three_dir / "build", "addons": addons if addons.is_dir() else three_dir / "addons"}
        self._stars = {}

    def stop(self) -> None:
        self.publisher.stop()

    def handles(self, path: str) -> bool:
        return path in ("", "/", "/favicon.ico", "/console") or path.startswith("/console/")

    def handle(self, req):
        """A request (host/httpserver.py's Request) to its Response, or the event stream."""
        path = req.path
        if req.method != "GET":
            return _text(405, "the console's own paths are GET only; controls go to the Alpaca API")
        if path == "/favicon.ico":
            return self._file(STATIC, "favicon.svg")
        if path in ("", "/", "/console"):
            return Response(302, b"", "text/plain; charset=utf-8", {"Location": "/console/"})
        rest = path[len("/console/"):]
        try:
            q = dict(parse_qsl(req.query, keep_blank_values=True, errors="strict"))
        except UnicodeDecodeError:
            return _text(400, "query is not valid UTF-8")
        if rest in ("", "index.html"):
            return self._file(STATIC, "index.html")
        if rest.startswith("static/"):
            return self._file(STATIC, rest[len("static/"):])
        if rest.startswith("vendor/three/"):
            kind, _, sub = rest[len("vendor/three/"):].partition("/")
            if kind not in self.vendor:
                return self._not_found(path)
            if not self.vendor[kind].is_dir():
                return _text(503, "three.js is not installed: run `make venv` (npm ci) in the skyaxis checkout")
            return self._file(self.vendor[kind], sub)
        if rest == "events":
            return self.publisher.event_stream()
        if rest.startswith("api/"):
            return self._api(rest[4:], q, req)
        return self._not_found(path)

    # ---- the API ----

    def _api(self, name: str, q: dict, req=None):
        m = self.mount
        if name == "config":
            site = m.astro.site
            access = getattr(req, "access", "control")
            return self._json({"mount_type": "altaz" if m.altaz else "german", "telescope": self.telescope,
                               "latitude_deg": site.latitude_deg, "longitude_deg": site.longitude_deg,
                               "elevation_m": site.elevation_m, "hz": self.hz,
                               # this page's client: may it control, or only watch (and why)
                               "access": {"control": access == "control", "why": getattr(req, "access_why", "")}})
        if name == "stars":
            try:
                mag = float(q.get("mag", "5.0"))
            except ValueError:
                return self._json({"error": f"mag {q.get('mag')!r} is not a number"}, 400)
            if not -2.0 <= mag <= 8.0:
                return self._json({"error": f"mag {mag} out of range -2..8 (Hipparcos is complete to ~8)"}, 400)
            key = round(mag, 1)
            if key not in self._stars:      # of date: precession over a night is far below a pixel
                self._stars[key] = catalog.bright_stars(m.clock.utc(), key)
            return self._json({"mag_limit": key, "stars": self._stars[key]})
        if name == "resolve":
            try:
                return self._json(catalog.resolve(q.get("q", ""), m.clock.utc(), q.get("equinox", catalog.J2000)))
            except ValueError as e:
                return self._json({"error": str(e)}, 400)
        if name == "ephemeris":
            return self._json(ephemeris_path(m))
        return self._json({"error": f"unknown console API {name!r}: config, stars, resolve, ephemeris"}, 404)

    # ---- plumbing ----

    def _file(self, base: Path, sub: str):
        p = (base / sub).resolve()
        if not p.is_relative_to(base.resolve()) or not p.is_file():
            return self._not_found(sub)
        ctype = mimetypes.guess_type(p.name)[0] or "application/octet-stream"
        if p.suffix in (".js", ".mjs"):
            ctype = "text/javascript"
        return Response(200, p.read_bytes(), ctype + ("; charset=utf-8" if ctype.startswith("text") else ""),
                        {"Cache-Control": "no-store"})

    def _not_found(self, what: str):
        return _text(404, f"not found: {what}")

    def _json(self, body: dict, code: int = 200):
        return Response(code, json.dumps(body).encode(), "application/json", {"Cache-Control": "no-store"})


def _text(code: int, text: str):
    return Response(code, text.encode(), "text/plain; charset=utf-8", {"Cache-Control": "no-store"})


def console_url(server) -> str:
    return f"http://{'127.0.0.1' if server.host in ('0.0.0.0', '') else server.host}:{server.port}/console/"
