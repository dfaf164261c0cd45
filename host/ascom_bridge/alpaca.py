"""ASCOM Alpaca HTTP server: routing, parameters, transaction ids, errors, management API, discovery.

Owns the protocol edge (mount errors become Alpaca error
numbers only here).  Every device request runs the same steps: parse the
URL (lower-case, /api/v1/<type>/<number>/<member>) -> match form/query
parameters case-insensitively -> call the device's member -> answer JSON
{"Value", "ClientTransactionID", "ServerTransactionID", "ErrorNumber",
"ErrorMessage"}.  Per the Alpaca API: a malformed request (unknown device
or member, missing or non-numeric parameter) is answered HTTP 400 with a
plain-text reason; a well-formed request whose value is refused is HTTP 200
with the ASCOM error number (0x401 invalid value, 0x407 not connected,
0x40B invalid operation, ...).  Loopback only unless told otherwise.  The HTTP framing,
limits and timeouts are host/httpserver.py's (aiohttp); discovery is discovery.py's.
"""

from __future__ import annotations

import json
import logging
import math
import re
import threading
import uuid
from urllib.parse import parse_qsl

from host.mount import errors as E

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


_FLOAT = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_INT = re.compile(r"[+-]?[0-9]+\Z")
# digits an integer parameter can need: every Alpaca integer fits in 32 bits (10 digits), so 18
# leaves room for leading zeros; a longer one is out of range, refused before Python's int()
# (whose 4300-digit limit would otherwise raise, and answer 0x500 with a traceback)
INT_DIGITS_MAX = 18


class Params:
    """Alpaca parameters: names case-insensitive, values strings until asked for a type.

    Numbers are read as the Alpaca API defines them (invariant culture): ASCII digits, an
    optional sign, a '.' decimal point and an exponent - no spaces, no digit separators
    ('1_2'), no other scripts' digits (full-width or Arabic-Indic), no 'NaN'/'Infinity'.
    Anything else is a malformed request (HTTP 400), never silently read as a number."""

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
        if not _FLOAT.match(v):
            raise E.BadRequest(f"parameter {name} = {v!r} is not a number (ASCII digits, '.' decimal point)")
        f = float(v)
        if not math.isfinite(f):
            raise E.InvalidValue(f"{name} = {v} is not a finite number")
        return f

    def int_(self, name: str) -> int:
        v = self.raw(name)
        if not _INT.match(v):
            raise E.BadRequest(f"parameter {name} = {v!r} is not an integer (ASCII digits)")
        if len(v.lstrip("+-")) > INT_DIGITS_MAX:
            raise E.InvalidValue(f"{name} = {v[:12]}... ({len(v)} characters) is out of range")
        return int(v)

    def bool_(self, name: str) -> bool:
        v = self.raw(name).lower()
        if v in ("true", "false"):
            return v == "true"
        raise E.BadRequest(f"parameter {name} = {v!r} is not True or False")

    def uint32(self, name: str) -> int:
        """ClientID, ClientTransactionID: a uint32, else 0 (the API says such a value is ignored)."""
        v = self._d.get(name.lower(), "0")
        if not _INT.match(v) or v.startswith(("+", "-")) or len(v) > INT_DIGITS_MAX:
            return 0
        v = int(v)
        return v if 0 <= v <= 0xFFFFFFFF else 0


class AlpacaServer:
    """The Alpaca devices (and the console's paths) on the HTTP stack of host/httpserver.py,
    with UDP discovery beside it."""

    def __init__(self, devices: dict, host: str = "127.0.0.1", port: int = 11111,
                 discovery_port: int | None = DISCOVERY_PORT, server_name: str = "skyaxis bridge",
                 web=None, limits=None, access=None):
        """devices: {(device_type_lower, number): device}; each device has handle() and info().
        web: an app answering the paths it ``handles`` (the console, host/console/app.py).
        access: who may control and who may only read (host/access.py; None: everyone controls)."""
        from host.httpserver import HttpServer
        self.devices = devices
        self.web = web
        self.server_name = server_name
        self.access = access
        self._stid = 0
        self._stid_lock = threading.Lock()
        admit = on_refused = None
        if access is not None:
            admit = access.admits
            on_refused = lambda peer: access.refuse(peer, "an HTTP connection", "the network is refused")  # noqa: E731  (a one-line local helper)
        self.http = HttpServer(self.respond, host, port, limits, name="alpaca", admit=admit, on_refused=on_refused)
        self.host, self.port = self.http.host, self.http.port
        self.udp = None
        self.discovery = None
        if discovery_port is not None:
            from host.ascom_bridge.discovery import DiscoveryResponder
            try:
                self.discovery = DiscoveryResponder(self.port, discovery_port,
                                                    lan=host not in ("127.0.0.1", "localhost", "::1"), admit=admit)
            except OSError:
                self.http.stop()
                raise
            self.udp = self.discovery.sock
            self.discovery_port = self.discovery.port

    # ---- lifecycle ----

    def start(self) -> AlpacaServer:
        self.http.start()
        if self.discovery is not None:
            self.discovery.start()
        return self

    def stop(self) -> None:
        if self.web is not None:
            self.web.stop()
        self.http.stop()
        if self.discovery is not None:
            self.discovery.stop()

    # ---- one request ----

    def _next_stid(self) -> int:
        with self._stid_lock:
            self._stid = (self._stid + 1) & 0xFFFFFFFF or 1
            return self._stid

    def respond(self, req):
        """One request, read whole, to its answer (http.Response) or the console's event stream."""
        from host.httpserver import Response
        a = self.access
        if a is not None:
            req.access = a.http_class(req.peer, req.headers.get("authorization", ""))
            if req.access != "control":
                req.access_why = a.why_not(req.peer, req.access)
        if self.web is not None and self.web.handles(req.path):
            return self.web.handle(req)
        try:
            pairs = parse_qsl(req.query, keep_blank_values=True, strict_parsing=False, errors="strict")
            if req.method == "PUT" and req.body:
                pairs += parse_qsl(req.body.decode("utf-8"), keep_blank_values=True, errors="strict")
        except UnicodeDecodeError as e:
            return Response(400, f"parameters are not valid UTF-8: {e}\n".encode(), "text/plain; charset=utf-8")
        p = Params(pairs)
        ctid = p.uint32("ClientTransactionID")
        parts = [x for x in req.path.split("/") if x]
        try:
            if req.method not in ("GET", "PUT"):
                raise E.BadRequest(f"method {req.method} not allowed: Alpaca is GET and PUT")
            if parts[:1] == ["management"]:
                value = self._management(parts, req.method)
            elif len(parts) == 5 and parts[0] == "api" and parts[1] == "v1":
                dev_type, num, member = parts[2], parts[3], parts[4]
                if not (num.isascii() and num.isdigit() and len(num) <= INT_DIGITS_MAX) \
                        or (dev_type, int(num)) not in self.devices:
                    raise E.BadRequest(f"no {dev_type} device number {num[:12]} on this server "
                                       f"(configured: {', '.join(f'{t} {n}' for t, n in self.devices)})")
                if member != member.lower():
                    raise E.BadRequest(f"member names are lower case: {member!r}")
                if req.method == "PUT" and req.access != "control":
                    a.refuse(req.peer, f"PUT {dev_type}/{num}/{member}", req.access_why)
                    raise E.InvalidOperation(f"{member} refused: {req.access_why}")
                value = self.devices[(dev_type, int(num))].handle(req.method, member, p)
            else:
                raise E.BadRequest(f"not an Alpaca path: {req.path}")
        except E.BadRequest as e:
            return Response(400, str(e).encode(), "text/plain; charset=utf-8")
        except E.MountError as e:
            return self._json({"ErrorNumber": e.number, "ErrorMessage": str(e)}, ctid)
        except Exception as e:                 # a bug must not kill the server; report it
            log.exception("internal error in %s %s", req.method, req.path)
            return self._json({"ErrorNumber": 0x500, "ErrorMessage": f"internal error: {e}"}, ctid)
        if isinstance(value, ImageValue):
            if "application/imagebytes" in req.headers.get("accept", "").lower():
                return Response(200, value.imagebytes(ctid, self._next_stid()), "application/imagebytes")
            out = value.json_value()
            out.update({"ErrorNumber": 0, "ErrorMessage": ""})
            return self._json(out, ctid)
        out = {"ErrorNumber": 0, "ErrorMessage": ""}
        if req.method == "GET" or value is not None:
            out["Value"] = value
        return self._json(out, ctid)

    def _json(self, body: dict, ctid: int):
        from host.httpserver import Response
        body["ClientTransactionID"] = ctid
        body["ServerTransactionID"] = self._next_stid()
        return Response(200, json.dumps(body).encode(), "application/json")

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


def _version() -> str:
    from version import VERSION
    return VERSION


def unique_id(name: str) -> str:
    return str(uuid.uuid5(uuid.NAMESPACE_URL, "skyaxis/" + name))
