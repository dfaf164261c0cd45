"""ASCOM Alpaca HTTP server: routing, parameters, transaction ids, errors, management API, discovery.

Owns the protocol edge (house rule 7: mount errors become Alpaca error
numbers only here).  Every device request runs the same steps: parse the
URL (lower-case, /api/v1/<type>/<number>/<member>) -> match form/query
parameters case-insensitively -> call the device's member -> answer JSON
{"Value", "ClientTransactionID", "ServerTransactionID", "ErrorNumber",
"ErrorMessage"}.  Per the Alpaca API: a malformed request (unknown device
or member, missing or non-numeric parameter) is answered HTTP 400 with a
plain-text reason; a well-formed request whose value is refused is HTTP 200
with the ASCOM error number (0x401 invalid value, 0x407 not connected,
0x40B invalid operation, ...).  Loopback only unless told otherwise.
"""

from __future__ import annotations

import json
import logging
import math
import socket
import threading
import uuid
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Optional
from urllib.parse import parse_qsl, urlsplit

from host.ascom_bridge import errors as E

log = logging.getLogger("skyaxis.alpaca")
DISCOVERY_PORT = 32227


def member_function(device, method: str, member: str, kind: str, not_implemented=()):
    """The device's handler for GET/PUT member: ``get_<member>``/``put_<member>``.  A member that
    exists only the other way, or is listed as not implemented, is an ASCOM not-implemented error
    (0x400); an unknown one is a malformed request (HTTP 400)."""
    fn = getattr(device, f"{method.lower()}_{member}", None)
    if fn is None:
        other = "put" if method == "GET" else "get"
        if getattr(device, f"{other}_{member}", None) is not None or member in not_implemented:
            raise E.NotImplementedMember(f"{method} {member} is not implemented by this {kind}")
        raise E.BadRequest(f"unknown {kind} member {member!r}")
    return fn


class DeviceCommon:
    """The members every Alpaca device of this bridge answers the same way (a device class sets
    ``device_type`` and ``name`` and adds its own members)."""
    device_type = ""
    interface_version = 3

    def info(self, dev_type: str, number: int) -> dict:
        return {"DeviceName": self.name, "DeviceType": self.device_type, "DeviceNumber": number,
                "UniqueID": unique_id(f"{dev_type}/{number}/{self.name}")}

    def get_connecting(self, p):
        return False

    def get_driverversion(self, p):
        from version import VERSION
        return VERSION

    def get_interfaceversion(self, p):
        return self.interface_version

    def get_name(self, p):
        return self.name


class ImageValue:
    """An image (int32 numpy array indexed [x, y]) as a member's value: sent as Alpaca ImageBytes
    when the client accepts application/imagebytes, else as JSON {"Type": 2, "Rank": 2, "Value"}."""

    def __init__(self, array):
        self.a = array

    def imagebytes(self, ctid: int, stid: int) -> bytes:
        """The ImageBytes form: a 44-byte little-endian header (metadata version 1, error 0,
        transaction ids, data start 44, image element type Int32 = 2, transmission type UInt16 = 8
        when every value fits, else Int32, rank 2, NumX, NumY, 0), then the values x-major."""
        import struct
        import numpy as np
        a = self.a
        fits16 = a.size == 0 or (int(a.min()) >= 0 and int(a.max()) <= 65535)
        data = np.ascontiguousarray(a, dtype="<u2" if fits16 else "<i4").tobytes()
        head = struct.pack("<11i", 1, 0, ctid, stid, 44, 2, 8 if fits16 else 2, 2, a.shape[0], a.shape[1], 0)
        return head + data

    def json_value(self) -> dict:
        return {"Type": 2, "Rank": 2, "Value": self.a.tolist()}


class Params:
    """Alpaca parameters: names case-insensitive, values strings until asked for a type."""

    def __init__(self, pairs):
        self._d = {}
        for k, v in pairs:
            self._d.setdefault(k.lower(), v)

    def has(self, name: str) -> bool:
        return name.lower() in self._d

    def raw(self, name: str) -> str:
        v = self._d.get(name.lower())
        if v is None:
            raise E.BadRequest(f"missing parameter {name}")
        return v

    def opt(self, name: str, default: str = "") -> str:
        v = self._d.get(name.lower())
        return default if v is None else v

    def float_(self, name: str) -> float:
        v = self.raw(name)
        try:
            f = float(v)
        except ValueError:
            raise E.BadRequest(f"parameter {name} = {v!r} is not a number") from None
        if not math.isfinite(f):
            raise E.InvalidValue(f"{name} = {v} is not a finite number")
        return f

    def int_(self, name: str) -> int:
        v = self.raw(name)
        try:
            return int(v)
        except ValueError:
            raise E.BadRequest(f"parameter {name} = {v!r} is not an integer") from None

    def bool_(self, name: str) -> bool:
        v = self.raw(name).strip().lower()
        if v in ("true", "false"):
            return v == "true"
        raise E.BadRequest(f"parameter {name} = {v!r} is not True or False")

    def uint32(self, name: str) -> int:
        try:
            v = int(self._d.get(name.lower(), "0"))
        except ValueError:
            return 0
        return v if 0 <= v <= 0xFFFFFFFF else 0


class AlpacaServer:
    def __init__(self, devices: dict, host: str = "127.0.0.1", port: int = 11111,
                 discovery_port: Optional[int] = DISCOVERY_PORT, server_name: str = "skyaxis bridge",
                 web=None):
        """devices: {(device_type_lower, number): device}; each device has handle() and info().
        web: an app answering the paths it ``handles`` (the console, host/console/app.py)."""
        self.devices = devices
        self.web = web
        self.server_name = server_name
        self._stid = 0
        self._stid_lock = threading.Lock()
        outer = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def setup(self):
                super().setup()
                # a response goes out as one segment: with Nagle's algorithm on, a body sent after
                # its headers waits for the client's delayed ACK (40 ms on Linux) on a kept-alive
                # connection - every poll of PHD2 and N.I.N.A. would pay it
                self.connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

            def log_message(self, fmt, *args):
                log.debug("%s " + fmt, self.address_string(), *args)

            def do_GET(self):
                outer._serve(self, "GET")

            def do_PUT(self):
                outer._serve(self, "PUT")

        self.httpd = ThreadingHTTPServer((host, port), Handler)
        self.httpd.daemon_threads = True
        self.host, self.port = self.httpd.server_address[:2]
        self._threads: list[threading.Thread] = []
        self.udp: Optional[socket.socket] = None
        if discovery_port is not None:
            self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.udp.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self.udp.bind((host, discovery_port))
            self.discovery_port = self.udp.getsockname()[1]

    # ---- lifecycle ----

    def start(self) -> "AlpacaServer":
        t = threading.Thread(target=self.httpd.serve_forever, name="alpaca-http", daemon=True)
        t.start()
        self._threads.append(t)
        if self.udp is not None:
            u = threading.Thread(target=self._discovery, name="alpaca-discovery", daemon=True)
            u.start()
            self._threads.append(u)
        return self

    def stop(self) -> None:
        if self.web is not None:
            self.web.stop()
        self.httpd.shutdown()
        self.httpd.server_close()
        if self.udp is not None:
            self.udp.close()

    def _discovery(self) -> None:
        while True:
            try:
                data, addr = self.udp.recvfrom(1024)
            except OSError:
                return
            if data.startswith(b"alpacadiscovery1"):
                try:
                    self.udp.sendto(json.dumps({"AlpacaPort": self.port}).encode(), addr)
                except OSError:
                    pass

    # ---- one request ----

    def _next_stid(self) -> int:
        with self._stid_lock:
            self._stid = (self._stid + 1) & 0xFFFFFFFF or 1
            return self._stid

    def _serve(self, h: BaseHTTPRequestHandler, method: str) -> None:
        url = urlsplit(h.path)
        if self.web is not None and self.web.handles(url.path):
            if method != "GET":
                h.close_connection = True          # its body is not read
            self.web.handle(h, method, url.path, url.query)
            return
        pairs = parse_qsl(url.query, keep_blank_values=True)
        if method == "PUT":
            n = int(h.headers.get("Content-Length") or 0)
            body = h.rfile.read(n).decode("utf-8", "replace") if n > 0 else ""
            pairs += parse_qsl(body, keep_blank_values=True)
        p = Params(pairs)
        ctid = p.uint32("ClientTransactionID")
        parts = [x for x in url.path.split("/") if x]
        try:
            if parts[:1] == ["management"]:
                value = self._management(parts, method)
            elif len(parts) == 5 and parts[0] == "api" and parts[1] == "v1":
                dev_type, num, member = parts[2], parts[3], parts[4]
                if not num.isdigit() or (dev_type, int(num)) not in self.devices:
                    raise E.BadRequest(f"no {dev_type} device number {num} on this server "
                                       f"(configured: {', '.join(f'{t} {n}' for t, n in self.devices)})")
                if member != member.lower():
                    raise E.BadRequest(f"member names are lower case: {member!r}")
                value = self.devices[(dev_type, int(num))].handle(method, member, p)
            else:
                raise E.BadRequest(f"not an Alpaca path: {url.path}")
        except E.BadRequest as e:
            self._send(h, 400, str(e).encode(), "text/plain; charset=utf-8")
            return
        except E.MountError as e:
            self._json(h, {"ErrorNumber": e.number, "ErrorMessage": str(e)}, ctid)
            return
        except Exception as e:                 # a bug must not kill the server; report it
            log.exception("internal error in %s %s", method, url.path)
            self._json(h, {"ErrorNumber": 0x500, "ErrorMessage": f"internal error: {e}"}, ctid)
            return
        if isinstance(value, ImageValue):
            if "application/imagebytes" in (h.headers.get("Accept") or "").lower():
                self._send(h, 200, value.imagebytes(ctid, self._next_stid()), "application/imagebytes")
            else:
                out = value.json_value()
                out.update({"ErrorNumber": 0, "ErrorMessage": ""})
                self._json(h, out, ctid)
            return
        out = {"ErrorNumber": 0, "ErrorMessage": ""}
        if method == "GET" or value is not None:
            out["Value"] = value
        self._json(h, out, ctid)

    def _json(self, h, body: dict, ctid: int) -> None:
        body["ClientTransactionID"] = ctid
        body["ServerTransactionID"] = self._next_stid()
        self._send(h, 200, json.dumps(body).encode(), "application/json")

    @staticmethod
    def _send(h, code: int, data: bytes, ctype: str, extra: tuple = ()) -> None:
        send_whole(h, code, data, ctype, extra)

    def _management(self, parts, method):
        if method != "GET":
            raise E.BadRequest("management API is GET only")
        if parts == ["management", "apiversions"]:
            return [1]
        if parts == ["management", "v1", "description"]:
            return {"ServerName": self.server_name, "Manufacturer": "skyaxis project",
                    "ManufacturerVersion": _version(), "Location": "loopback"}
        if parts == ["management", "v1", "configureddevices"]:
            return [d.info(t, n) for (t, n), d in sorted(self.devices.items())]
        raise E.BadRequest(f"unknown management path /{'/'.join(parts)}")


def send_whole(h: BaseHTTPRequestHandler, code: int, data: bytes, ctype: str, extra: tuple = ()) -> None:
    """Status line, headers and body in one write (one TCP segment for a small answer)."""
    h.send_response(code)
    h.send_header("Content-Type", ctype)
    h.send_header("Content-Length", str(len(data)))
    for k, v in extra:
        h.send_header(k, v)
    head = b"".join(h._headers_buffer) + b"\r\n"
    h._headers_buffer = []
    h.wfile.write(head + data)


def _version() -> str:
    from version import VERSION
    return VERSION


def unique_id(name: str) -> str:
    return str(uuid.uuid5(uuid.NAMESPACE_URL, "skyaxis/" + name))
