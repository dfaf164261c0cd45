"""INDI protocol 1.7 on the wire: a client's stream cut into its top-level elements, and the
server's elements written as text (docs/indi.md says why this is not indipyserver).

A client sends a sequence of XML elements with no document around them (getProperties,
new*Vector, enableBLOB). ``Reader`` feeds them to an incremental parser under a synthetic root and
hands back each complete element; what INDI never sends is refused before it is parsed: a DTD or
an entity declaration (``<!``: no entity expansion can be asked for), an element larger than
``MAX_ELEMENT_BYTES`` or nested deeper than ``MAX_DEPTH``.
"""

from __future__ import annotations

import datetime as dt
import xml.etree.ElementTree as ET
from xml.sax.saxutils import escape, quoteattr

MAX_ELEMENT_BYTES = 256 * 1024   # the largest new*Vector a client may send (no BLOB is taken in)
MAX_DEPTH = 4                    # root > newXVector > oneX: deeper is not INDI


class ProtocolError(ValueError):
    """The client's stream is not INDI; the connection is closed."""


class Reader:
    def __init__(self):
        self._parser = ET.XMLPullParser(events=("start", "end"))
        self._parser.feed(b"<skyaxis-indi-stream>")
        self._root = None
        self._depth = 0
        self._pending = 0                # bytes since the last complete element
        self._tail = b""                 # the previous chunk's last byte: "<" + "!" across chunks
        self._drain()

    def _drain(self) -> list:
        done = []
        for event, el in self._parser.read_events():
            if event == "start":
                self._depth += 1
                if self._root is None:
                    self._root = el
                elif self._depth > MAX_DEPTH:
                    raise ProtocolError(f"elements nested deeper than {MAX_DEPTH - 1} levels")
            else:
                self._depth -= 1
                if self._depth == 1:
                    self._root.remove(el)
                    done.append(el)
                    self._pending = 0
        return done

    def feed(self, data: bytes) -> list:
        """The complete elements this chunk finishes (ElementTree elements)."""
        if b"<!" in self._tail + data or b"<?" in self._tail + data:
            raise ProtocolError("a DTD, entity or processing instruction: INDI sends none")
        self._tail = data[-1:]
        self._pending += len(data)
        if self._pending > MAX_ELEMENT_BYTES:
            raise ProtocolError(f"an element larger than {MAX_ELEMENT_BYTES} bytes")
        try:
            self._parser.feed(data)
            return self._drain()
        except ET.ParseError as e:
            raise ProtocolError(f"not well-formed XML: {e}") from None


def timestamp(when: dt.datetime) -> str:
    """INDI's timestamp: UTC, ISO 8601 without a zone, to the millisecond."""
    return when.astimezone(dt.UTC).replace(tzinfo=None).isoformat(timespec="milliseconds")


def element(tag: str, attrs: dict, children: str = "", text: str = None) -> str:
    a = "".join(f" {k}={quoteattr(str(v))}" for k, v in attrs.items() if v is not None)
    body = children if text is None else escape(text)
    return f"<{tag}{a}>{body}</{tag}>" if body else f"<{tag}{a}/>"


def message(device: str, text: str, when: dt.datetime) -> str:
    return element("message", {"device": device, "timestamp": timestamp(when), "message": text}) + "\n"


def number_text(v: float) -> str:
    return f"{float(v):.10g}"
