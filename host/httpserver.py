"""The faces' HTTP stack: aiohttp's server on its own event loop, with the limits a network needs.

Why aiohttp (docs/alpaca.md, "The HTTP server"): a maintained HTTP/1.1 implementation whose
parser rejects malformed framing (a non-numeric Content-Length, an oversized header line) with a
400 of its own, reads a declared body whole before the handler sees it (a truncated one is never
handed on), keeps connections alive, answers in one write with TCP_NODELAY, and serves
server-sent events from the same loop - at a cost of one event loop thread instead of one
thread per connection.  What it does not do itself is done here:

  connection cap    at ``max_connections`` an idle connection (one waiting for, or still
                    trickling in, its next request head: a slow or idle client) is closed to
                    make room; if none is idle the newcomer gets ``503`` and the reason, and
                    is closed - idle connections can never lock a working client out
  read timeouts     a request head must be complete within ``head_timeout_s`` of the
                    connection or the previous response (aiohttp's keep-alive timer); a body
                    within ``body_timeout_s`` (408 otherwise, nothing executed)
  size limits       request line and each header field 8 KiB, 64 headers, body
                    ``max_body_bytes`` (413)
  backlog           ``backlog`` pending connections (the kernel caps it at somaxconn)
  gone clients      a request whose client has disconnected by the time a worker takes it is
                    not executed

The device code is synchronous (it may wait for the board), so a request is handed to a small
pool of worker threads (``workers``); the loop itself never blocks.  ``app(request)`` is the
application: it returns a ``Response`` or an ``EventStream`` (server-sent events).
"""

from __future__ import annotations

import asyncio
import logging
import socket
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

from aiohttp import web
from aiohttp.web_protocol import RequestHandler

log = logging.getLogger("skyaxis.http")


class _QuietBadRequests(logging.Filter):
    """A malformed request is the client's fault and gets its 400: one debug line, no traceback."""

    def filter(self, record: logging.LogRecord) -> bool:
        from aiohttp.http_exceptions import HttpProcessingError
        exc = record.exc_info[1] if record.exc_info else None
        if isinstance(exc, HttpProcessingError):
            log.debug("malformed request: %s", str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
            return False
        return True


logging.getLogger("aiohttp.server").addFilter(_QuietBadRequests())


@dataclass
class HttpLimits:
    max_connections: int = 256
    backlog: int = 1024
    head_timeout_s: float = 30.0       # for a request head, after connecting or after a response
    body_timeout_s: float = 10.0
    max_body_bytes: int = 64 * 1024
    max_line_bytes: int = 8190
    max_field_bytes: int = 8190
    max_headers: int = 64
    workers: int = 8

    def validate(self) -> None:
        for name, lo in (("max_connections", 1), ("backlog", 1), ("max_body_bytes", 1024), ("workers", 1)):
            if getattr(self, name) < lo:
                raise ValueError(f"http {name} = {getattr(self, name)}: at least {lo}")
        for name in ("head_timeout_s", "body_timeout_s"):
            if not 0.1 <= getattr(self, name) <= 3600:
                raise ValueError(f"http {name} = {getattr(self, name)} s: 0.1..3600 s")


@dataclass
class Request:
    """One request as the application sees it: already read whole."""
    method: str
    path: str
    query: str
    body: bytes
    headers: dict                       # lower-case names
    peer: str = ""
    access: str = "control"             # the client's class (host/access.py), set by the application
    access_why: str = ""                # why it may only read


@dataclass
class Response:
    status: int
    body: bytes
    ctype: str
    headers: dict = field(default_factory=dict)


@dataclass
class EventStream:
    """Server-sent events: ``subscribe(notify)`` registers a callable the source calls (from any
    thread) when a new event is ready and returns an unsubscribe callable; ``latest()`` gives
    (seq, bytes) of the newest event; ``prelude`` goes out first."""
    subscribe: Callable[[Callable[[], None]], Callable[[], None]]
    latest: Callable[[], tuple[int, bytes]]
    prelude: bytes = b"retry: 1000\n\n"
    stopped: Callable[[], bool] = lambda: False


class _Refuse(asyncio.Protocol):
    """A connection over the cap: told why in a 503, then closed."""

    def connection_made(self, transport) -> None:
        body = b"server busy: too many connections (limit reached); retry shortly\n"
        transport.write(b"HTTP/1.1 503 Service Unavailable\r\nContent-Type: text/plain; charset=utf-8\r\n"
                        b"Retry-After: 1\r\nConnection: close\r\nContent-Length: %d\r\n\r\n" % len(body) + body)
        transport.close()


class _Gate(asyncio.Protocol):
    """A connection from a network the access rule refuses (host/access.py) is closed at once,
    before a byte is read; any other is handed to the HTTP handler."""

    def __init__(self, server: HttpServer):
        self.server = server
        self.inner = None

    def connection_made(self, transport) -> None:
        peer = transport.get_extra_info("peername")
        s = self.server
        if s.admit is not None and not s.admit(peer):
            s.access_refused += 1
            if s.on_refused is not None:
                s.on_refused(peer)
            transport.abort()
            return
        self.inner = s.handler()
        self.inner.connection_made(transport)

    def __getattr__(self, name):                 # data_received, eof_received, pause_writing, ...
        inner = self.__dict__.get("inner")
        if inner is None:
            raise AttributeError(name)
        return getattr(inner, name)

    def data_received(self, data) -> None:
        if self.inner is not None:
            self.inner.data_received(data)

    def eof_received(self):
        return self.inner.eof_received() if self.inner is not None else None

    def connection_lost(self, exc) -> None:
        if self.inner is not None:
            self.inner.connection_lost(exc)

    def pause_writing(self) -> None:
        if self.inner is not None:
            self.inner.pause_writing()

    def resume_writing(self) -> None:
        if self.inner is not None:
            self.inner.resume_writing()


class HttpServer:
    """Serve ``app`` on host:port from a background event loop thread."""

    def __init__(self, app: Callable[[Request], Response | EventStream], host: str = "127.0.0.1",
                 port: int = 0, limits: HttpLimits | None = None, name: str = "http", admit=None,
                 on_refused=None):
        self.app = app
        self.admit = admit                   # admit(peername) -> bool: the access rule
        self.on_refused = on_refused
        self.limits = limits or HttpLimits()
        self.limits.validate()
        self.name = name
        self.refused = 0
        self.access_refused = 0              # connections closed by the access rule
        self.evicted = 0
        self.pool = ThreadPoolExecutor(self.limits.workers, thread_name_prefix=f"{name}-worker")
        self.loop = asyncio.new_event_loop()
        self._server = None
        self._srv = web.Server(self._handle, loop=self.loop, handler_cancellation=True,
                               keepalive_timeout=self.limits.head_timeout_s,
                               max_line_size=self.limits.max_line_bytes,
                               max_field_size=self.limits.max_field_bytes, max_headers=self.limits.max_headers,
                               access_log=None)
        # bind now, so the port is known (and a clash reported) before start()
        self.sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.sock.bind((host, port))
        except OSError:
            self.sock.close()
            raise
        self.sock.listen(self.limits.backlog)
        self.sock.setblocking(False)
        self.host, self.port = self.sock.getsockname()[:2]
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()

    # ---- lifecycle ----

    def start(self) -> HttpServer:
        self._thread = threading.Thread(target=self._run, name=f"{self.name}-loop", daemon=True)
        self._thread.start()
        self._ready.wait(10)
        return self

    def _run(self) -> None:
        asyncio.set_event_loop(self.loop)

        async def up():
            self._server = await self.loop.create_server(self._factory, sock=self.sock,
                                                         backlog=self.limits.backlog)
        self.loop.run_until_complete(up())
        self._ready.set()
        self.loop.run_forever()

    def stop(self) -> None:
        """Stop serving (idempotent): close the listener and every connection, end the loop."""
        if self._thread is None or self.loop.is_closed():
            self.sock.close()
            return

        async def down():
            if self._server is not None:
                self._server.close()
            await self._srv.shutdown(1.0)
        try:
            asyncio.run_coroutine_threadsafe(down(), self.loop).result(5)
        except Exception as e:               # shutting down: report, go on
            log.debug("http shutdown: %s", e)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self._thread.join(5)
        self.pool.shutdown(wait=False, cancel_futures=True)
        self.loop.close()

    @property
    def connections(self) -> int:
        return len(self._srv.connections)

    # ---- connections ----

    def _factory(self):
        conns = self._srv.connections
        if len(conns) >= self.limits.max_connections:
            idle = next((c for c in conns if _idle(c)), None)
            if idle is None:
                self.refused += 1
                return _Refuse()
            self.evicted += 1
            idle.force_close()
        return _Gate(self) if self.admit is not None else self._srv()

    def handler(self):
        """A new HTTP request handler (aiohttp's) for an admitted connection."""
        return self._srv()

    # ---- requests ----

    async def _handle(self, request: web.BaseRequest) -> web.StreamResponse:
        lim = self.limits
        if request.version < (1, 0):
            # a request line without "HTTP/1.x" (HTTP/0.9): no headers, no Host, no length - a
            # probe or a mangled client; nothing so vague may move a telescope
            return _plain(400, "HTTP/1.0 or HTTP/1.1 required: the request line has no protocol version; "
                               "not executed")
        n = request.content_length
        if n is not None and n > lim.max_body_bytes:
            return _plain(413, f"request body of {n} bytes: at most {lim.max_body_bytes} bytes")
        try:
            body = await asyncio.wait_for(request.read(), lim.body_timeout_s) if request.body_exists else b""
        except TimeoutError:
            return _plain(408, f"request body not complete within {lim.body_timeout_s:g} s: not executed")
        except web.HTTPRequestEntityTooLarge:
            return _plain(413, f"request body over {lim.max_body_bytes} bytes")
        except Exception as e:               # cut short, malformed chunking: never executed
            return _plain(400, f"request body incomplete or malformed ({type(e).__name__}): not executed")
        if len(body) > lim.max_body_bytes:
            return _plain(413, f"request body over {lim.max_body_bytes} bytes")
        req = Request(request.method, request.path, request.query_string, body,
                      {k.lower(): v for k, v in request.headers.items()}, str(request.remote or ""))
        transport = request.transport

        def run():
            if transport is None or transport.is_closing():
                return None                  # the client left before its turn: do nothing
            return self.app(req)
        out = await self.loop.run_in_executor(self.pool, run)
        if out is None:
            return _plain(499, "client gone")
        if isinstance(out, EventStream):
            return await self._events(request, out)
        resp = web.Response(status=out.status, body=out.body, headers={"Content-Type": out.ctype, **out.headers})
        return resp

    async def _events(self, request: web.BaseRequest, es: EventStream) -> web.StreamResponse:
        resp = web.StreamResponse(status=200, headers={"Content-Type": "text/event-stream",
                                                        "Cache-Control": "no-cache", "Connection": "close"})
        resp.force_close()                   # the stream ends only with its connection
        await resp.prepare(request)
        wake = asyncio.Event()
        loop = self.loop
        unsubscribe = es.subscribe(lambda: loop.call_soon_threadsafe(wake.set))
        try:
            await resp.write(es.prelude)
            seen = -1
            while not es.stopped():
                seq, data = es.latest()
                if seq != seen and data:
                    seen = seq
                    await resp.write(data)
                wake.clear()
                if es.latest()[0] == seen:
                    try:
                        await asyncio.wait_for(wake.wait(), 1.0)
                    except TimeoutError:
                        pass
        except (ConnectionResetError, ConnectionError, asyncio.CancelledError):
            pass                             # the page closed
        finally:
            unsubscribe()
        return resp


def _idle(handler: RequestHandler) -> bool:
    """Waiting for (or still reading) its next request head, nothing in hand: safe to close."""
    waiter = getattr(handler, "_waiter", None)
    return waiter is not None and not waiter.done() and not getattr(handler, "_messages", None)


def _plain(status: int, text: str) -> web.Response:
    return web.Response(status=status, text=text + "\n", content_type="text/plain", charset="utf-8")
