"""The console's live updates: one publisher thread, many server-sent-event clients.

The publisher makes each frame once (``snapshot``) and hands the same encoded bytes to every
client, so N pages cost N socket writes, not N frame builds.  A client keeps only the newest
frame: a slow page skips frames instead of queueing them (no memory grows, the bridge never
waits on a browser).  With no page open the publisher sleeps and builds nothing.
"""

from __future__ import annotations

import json
import logging
import threading

from host.console.snapshot import snapshot

log = logging.getLogger("skyaxis.console")


class Publisher:
    def __init__(self, mount, hz: float = 10.0):
        if not 1.0 <= hz <= 50.0:
            raise ValueError(f"console update rate {hz} Hz: 1 to 50 Hz")
        self.mount, self.period_s = mount, 1.0 / hz
        self.clock = mount.clock              # the bridge's injected clock (host/wiring.py)
        self.cond = threading.Condition()
        self.frame = b""
        self.seq = 0
        self.clients = 0
        self._listeners: list = []      # the pages' wake-up calls
        self.build_s = 0.0            # the last frame's build time (bench/console_load.py reports it)
        self.stopped = threading.Event()
        self._thread = threading.Thread(target=self._run, name="console-publisher", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self.stopped.set()
        with self.cond:
            self.cond.notify_all()

    def _run(self) -> None:
        next_t = self.clock.monotonic()
        while not self.stopped.is_set():
            with self.cond:
                while self.clients == 0 and not self.stopped.is_set():
                    self.cond.wait()
            t0 = self.clock.monotonic()
            try:
                frame = snapshot(self.mount, self.seq + 1)
            except Exception as e:        # never kill the stream; say what failed, once a frame
                log.exception("console frame failed")
                frame = {"seq": self.seq + 1, "connected": False, "error": f"console frame failed: {e}"}
            data = f"id: {frame['seq']}\ndata: {json.dumps(frame)}\n\n".encode()
            self.build_s = self.clock.monotonic() - t0
            with self.cond:
                self.seq, self.frame = frame["seq"], data
                self.cond.notify_all()
                listeners = list(self._listeners)
            for wake in listeners:
                wake()
            next_t = max(next_t + self.period_s, self.clock.monotonic())   # no burst after a stall
            self.clock.wait(self.stopped, next_t - self.clock.monotonic())

    def event_stream(self):
        """This publisher as the HTTP stack's server-sent-event source (host/httpserver.py):
        each page is a subscriber woken when a new frame is in; it takes the newest frame."""
        from host.httpserver import EventStream

        def subscribe(notify):
            with self.cond:
                self.clients += 1
                self._listeners.append(notify)
                self.cond.notify_all()

            def unsubscribe():
                with self.cond:
                    self.clients -= 1
                    if notify in self._listeners:
                        self._listeners.remove(notify)
            return unsubscribe

        def latest():
            with self.cond:
                return self.seq, self.frame
        return EventStream(subscribe, latest, stopped=self.stopped.is_set)
