"""The INDI server face: INDI protocol 1.7 over TCP (port 7624), for KStars/Ekos, PHD2's INDI
mount, INDI's own tools and ``indiserver`` chaining it as a remote driver (docs/indi.md).

Its own asyncio loop in one thread beside the bridge's. A client asks with getProperties and gets
every vector's definition; from then on it gets a vector's new values whenever they change (the
devices refresh from the published state every ``period_s``). A new*Vector is one domain call,
run off the loop; its answer - the new state, Ok, Busy or Alert with the domain's reason - goes to
every client. The access rule (host/access.py) applies per connection: a refused network is not
served, a read-only one gets every value but each write is answered Alert with the rule's words.
A client that does not read what it is sent (more than ``MAX_BACKLOG_BYTES`` queued) is dropped;
one that sends what INDI never sends (wire.py) is told so and dropped.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import logging
import threading

from host.indi.telescope import IndiTelescope
from host.indi.vectors import ALERT
from host.indi.wire import ProtocolError, Reader, message
from host.mount import errors as E

log = logging.getLogger("skyaxis.indi")
MAX_BACKLOG_BYTES = 8 << 20
CONTROL, READ, REFUSED = "control", "read", "refused"
NEW_TAGS = ("newNumberVector", "newSwitchVector", "newTextVector")


class _Client:
    def __init__(self, writer, cls: str, peer: str):
        self.writer, self.cls, self.peer = writer, cls, peer
        self.wants: set | None = None     # device names asked for (None: not yet; "*" in it: all)
        self.blobs: dict = {}                # device -> enableBLOB's Never (default), Also or Only

    def wanted(self, device: str) -> bool:
        return self.wants is not None and ("*" in self.wants or device in self.wants)


class IndiServer:
    def __init__(self, mount, host: str = "127.0.0.1", port: int = 7624, access=None, period_s: float = 0.1,
                 max_clients: int = 32, device: str = "skyaxis", sock=None, cameras=(), dome=None):
        self.m = mount
        self.sock = sock                     # a listening socket made elsewhere (e.g. in a network namespace)
        self.host, self.port = host, port
        self.access = access
        self.period_s = period_s
        self.max_clients = max_clients
        self.devices = {device: IndiTelescope(mount, device)}
        from host.indi.ccd import IndiCcd
        for name, camera in cameras:       # (INDI device name, host.camera.Camera)
            self.devices[name] = IndiCcd(camera, name, mount)
        if dome is not None:               # (INDI device name, host.dome.model.DomeModel)
            from host.indi.dome import IndiDome
            self.devices[dome[0]] = IndiDome(dome[1], dome[0])
        self.clients: set = set()
        self.loop: asyncio.AbstractEventLoop | None = None
        self.thread: threading.Thread | None = None
        self.ready = threading.Event()
        self.error: BaseException | None = None
        self._stopping: asyncio.Event | None = None
        # every client's write runs on this one thread, in the order the writes arrived from any
        # connection (as libindi's drivers take one message at a time): two clients, or two
        # indi_setprop runs, setting ON_COORD_SET and then the coordinates cannot overtake
        self._writes = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="indi-write")

    # ---- life ----

    def start(self) -> IndiServer:
        self.thread = threading.Thread(target=self._run, name="indi", daemon=True)
        self.thread.start()
        if not self.ready.wait(10):
            raise RuntimeError("the INDI server did not start")
        if self.error is not None:
            raise self.error
        return self

    def _run(self) -> None:
        try:
            asyncio.run(self._main())
        except OSError as e:
            self.error = e
            self.ready.set()

    def stop(self) -> None:
        if self.loop is not None and self._stopping is not None:
            self.loop.call_soon_threadsafe(self._stopping.set)
        if self.thread is not None:
            self.thread.join(5)
        self._writes.shutdown(wait=False)

    async def _main(self) -> None:
        self.loop = asyncio.get_running_loop()
        self._stopping = asyncio.Event()
        if self.sock is not None:
            import socket
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self.sock.bind((self.host, self.port))
            server = await asyncio.start_server(self._serve, sock=self.sock, limit=1 << 16)
        else:
            server = await asyncio.start_server(self._serve, self.host, self.port, limit=1 << 16)
        self.port = server.sockets[0].getsockname()[1]
        log.info("INDI server on %s:%d: device(s) %s", self.host, self.port, ", ".join(self.devices))
        self.ready.set()
        updater = asyncio.create_task(self._update_loop())
        await self._stopping.wait()
        updater.cancel()
        server.close()
        for c in list(self.clients):
            c.writer.close()

    # ---- the values, as they change ----

    async def _update_loop(self) -> None:
        while True:
            await self._refresh_all()
            await asyncio.sleep(self.period_s)

    async def _refresh_all(self) -> None:
        loop = asyncio.get_running_loop()
        for name, dev in self.devices.items():
            try:                                 # off the loop: a camera renders its frame here
                await loop.run_in_executor(None, dev.refresh, self.m.clock.monotonic())
            except Exception:                    # a face must go on whatever one refresh hits
                log.exception("INDI device %s: refresh failed", name)
                continue
            now = self.m.clock.utc()
            out = "".join(v.update(name, now) for v in dev.v.values() if v.sent is not None and v.changed())
            if out:
                self._broadcast(name, out)
            take = getattr(dev, "take_blob", None)
            data = take() if take is not None else None
            if data is not None:
                vec = dev.v["CCD1"]
                vec.state = "Ok"
                text = (await loop.run_in_executor(None, vec.blob, name, now, "CCD1", data, ".fits")).encode()
                for c in list(self.clients):
                    if c.blobs.get(name, "Never") != "Never" and c.wanted(name):
                        self._send(c, text)

    def _broadcast(self, device: str, text: str, only=None) -> None:
        data = text.encode()
        for c in list(self.clients) if only is None else [only]:
            if (c.wanted(device) and c.blobs.get(device) != "Only") or only is not None:
                self._send(c, data)

    def _send(self, c: _Client, data: bytes) -> None:
        w = c.writer
        if w.is_closing():
            return
        if w.transport.get_write_buffer_size() > MAX_BACKLOG_BYTES:
            log.warning("INDI client %s does not read what it is sent: dropped", c.peer)
            w.close()
            self.clients.discard(c)
            return
        w.write(data)

    # ---- one client ----

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        peer = writer.get_extra_info("peername")
        addr = peer[0] if peer else ""
        cls = CONTROL if self.access is None else self.access.address_class(peer)
        if cls == REFUSED:
            self.access.refuse(addr, "an INDI connection", "the network is refused")
            writer.close()
            return
        if len(self.clients) >= self.max_clients:
            log.warning("INDI: %d clients already; %s refused", len(self.clients), addr)
            writer.close()
            return
        c = _Client(writer, cls, addr)
        self.clients.add(c)
        rd = Reader()
        try:
            while True:
                data = await reader.read(65536)
                if not data:
                    break
                for el in rd.feed(data):
                    await self._dispatch(c, el)
        except ProtocolError as e:
            log.warning("INDI client %s: %s - dropped", addr, e)
            self._send(c, message("", f"not INDI: {e}; closing", self.m.clock.utc()).encode())
        except (ConnectionError, OSError):
            pass
        finally:
            self.clients.discard(c)
            writer.close()

    async def _dispatch(self, c: _Client, el) -> None:
        tag = el.tag
        if tag == "getProperties":
            device, name = el.get("device"), el.get("name")
            if c.wants is None:
                c.wants = set()
            c.wants.add(device or "*")
            now = self.m.clock.utc()
            for dname, dev in self.devices.items():
                if device not in (None, dname):
                    continue
                dev.refresh(self.m.clock.monotonic())
                text = "".join(v.definition(dname, now) for v in dev.v.values() if name in (None, v.name))
                self._send(c, text.encode())
        elif tag in NEW_TAGS:
            await self._new(c, el)
        elif tag == "newBLOBVector":
            self._send(
                c, message(el.get("device") or "", "no BLOB is taken in by skyaxis", self.m.clock.utc()).encode()
            )
        elif tag == "enableBLOB":
            policy = (el.text or "").strip()
            if policy in ("Never", "Also", "Only") and el.get("device"):
                c.blobs[el.get("device")] = policy
        # pingRequest/pingReply and the rest: nothing to do

    async def _new(self, c: _Client, el) -> None:
        dname, name = el.get("device"), el.get("name")
        dev = self.devices.get(dname)
        now = self.m.clock.utc()
        if dev is None or name not in dev.v:
            self._send(c, message(dname or "", f"no property {dname}.{name} here", now).encode())
            return
        vec = dev.v[name]
        if c.cls != CONTROL:
            why = self.access.why_not(c.peer, c.cls)
            self.access.refuse(c.peer, f"INDI {dname}.{name}", why)
            state = vec.state
            vec.state = ALERT
            self._send(c, vec.update(dname, now, f"refused: {why}").encode())
            vec.state = state
            vec.sent = None if vec.sent is None else (None,)   # everyone gets the true state next
            return
        values = {one.get("name"): (one.text or "").strip() for one in el if one.tag.startswith("one")}
        loop = asyncio.get_running_loop()
        try:
            msg = await loop.run_in_executor(self._writes, dev.handle, name, values)
        except E.MountError as e:
            msg = f"refused: {e}"
        except Exception as e:                   # a bug: reported, not a dead face
            log.exception("INDI %s.%s", dname, name)
            dev.alerts[name] = str(e)
            msg = f"failed: {e}"
        dev.refresh(self.m.clock.monotonic())
        self._broadcast(dname, vec.update(dname, self.m.clock.utc(), msg))


def add_indi_arguments(ap) -> None:
    g = ap.add_argument_group("INDI (KStars/Ekos, PHD2 on Linux: docs/indi.md)")
    g.add_argument("--indi-port", type=int, default=7624,
                   help="INDI server on the listen address (default 7624; -1: off); indiserver can chain it: "
                        "indiserver skyaxis@HOST:PORT")
    g.add_argument("--indi-device", default="skyaxis", help="the mount's INDI device name (default skyaxis)")
    g.add_argument("--indi-max-clients", type=int, default=32, help="INDI connections at once (default 32)")


def start_indi(mount, args, host: str, access=None, cameras=(), dome=None) -> list:
    """The INDI face unless --indi-port -1 (a list of what to stop: [] or [server])."""
    import sys
    port = getattr(args, "indi_port", 7624)
    if port < 0:
        return []
    try:
        srv = IndiServer(mount, host=host, port=port, access=access, device=getattr(args, "indi_device", "skyaxis"),
                         max_clients=getattr(args, "indi_max_clients", 32), cameras=cameras,
                         dome=dome).start()
    except OSError as e:
        print(f"INDI server not started on port {port}: {e}", file=sys.stderr)
        return []
    dev = next(iter(srv.devices))
    others = "".join(f", {n!r}" for n in list(srv.devices)[1:])
    print(f"INDI server at {srv.host}:{srv.port}: devices {dev!r}{others} (KStars/Ekos: add a remote INDI host; "
          f"indiserver chaining: indiserver {dev}@{srv.host}:{srv.port})", flush=True)
    return [srv]
