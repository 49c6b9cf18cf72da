"""Frames as bytes: split a recorded byte stream at ``\\r`` losing no byte, show a frame, clip a
long text as a report line shows it, and ``FrameSink``, what every recorder writes frames and
connection events to.

``FrameSplitter`` is for recorders (the proxy, the pcap importer): unlike ``codec.Framer`` it
drops nothing (no ``\\n`` after ``\\r``, no empty frame) and has no line limit, so the frames of
a direction concatenate to exactly the bytes that passed. ``show_frame`` is the one way a frame
is written in a finding, a note or a report's wire view. It does no I/O and judges nothing.
"""
from __future__ import annotations

from typing import Protocol


class FrameSink(Protocol):
    """Frames and connection events, written as they happen on the wire (the MCAP ``TraceWriter``;
    test doubles). ``net.server.LiveTraceSink`` and ``arcs.sockets.RunTraceSink`` extend it."""

    # -> object: a sink may return what it wrote (the MCAP writer: a sequence number); no caller reads it.
    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False) -> object: ...

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> object: ...


# Printable ASCII stands for itself; every other byte (control characters, DEL, non-ASCII) is
# written \xNN, so a finding shows exactly which byte arrived (the golden traces pin this form).
_ESCAPES = {b: f"\\x{b:02x}" for b in (*range(0x20), *range(0x7F, 0x100))}


def show_frame(data: bytes | str | None, *, terminator: bool = False) -> str:
    """A frame as one printable line: printable ASCII as it is, every other byte as ``\\xNN``.

    The final ``\\r`` is dropped (findings say in words when it is missing), or with
    ``terminator`` shown as ``\\r`` (the reports' wire views, where a partial frame is the line
    without it). A str is taken as the latin-1 text of the bytes; None shows as nothing."""
    if data is None:
        return ""
    if isinstance(data, str):
        data = data.encode("latin-1", "replace")
    ended = data.endswith(b"\r")
    text = (data[:-1] if ended else data).decode("latin-1").translate(_ESCAPES)
    return text + "\\r" if terminator and ended else text


def clipped(text: str | None, limit: int) -> str | None:
    """``text`` as a finding or a document's problem shows it: at most ``limit`` characters, then
    how many more there were (a 64 KB frame or a megabyte value is not copied whole into a report)."""
    if text is None or len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text) - limit} more characters)"


class Overlong(bytes):
    """The first ``max_frame`` bytes of a frame longer than that (a recorder keeps no more of one):
    recorded as a partial frame marked ``overlong`` (docs/record.md); the rest is relayed, not kept."""


# Bytes of one frame a recording keeps (record and import-pcap, docs/record.md): the rest of a longer
# one is counted, not kept, so that no peer can make a recorder hold more, nor a trace a chunk no
# reader accepts.
MAX_RECORDED_FRAME = 64 * 1024


class FrameSplitter:
    """Feed chunks as they arrive; get back every frame they complete, each ending in ``\\r``.

    With ``max_frame``, a frame longer than that is returned once, as an :class:`Overlong` of its
    first ``max_frame`` bytes, as soon as that many have arrived; the rest of it, up to and with its
    ``\\r``, is counted and dropped. So what the splitter holds never exceeds ``max_frame`` bytes,
    whatever a peer sends without a terminator."""

    def __init__(self, max_frame: int | None = None) -> None:
        self._buffer = bytearray()
        self._max = max_frame
        self._dropping = False       # inside an overlong frame, after its head was returned
        self.dropped = 0             # bytes of overlong frames not kept, in all

    @property
    def pending(self) -> bytes:
        """Bytes after the last ``\\r`` (what a close would cut off: a partial frame)."""
        return bytes(self._buffer)

    def feed(self, data: bytes) -> list[bytes]:
        limit = self._max
        if (not self._buffer and not self._dropping and data[-1:] == b"\r" and data.find(b"\r") == len(data) - 1
                and (limit is None or len(data) <= limit)):
            return [data]       # the usual piece on a live connection: exactly one whole frame
        frames: list[bytes] = []
        start = 0
        while start < len(data):
            end = data.find(b"\r", start)
            if self._dropping:
                stop = len(data) if end < 0 else end + 1
                self.dropped += stop - start
                start = stop
                if end >= 0:
                    self._dropping = False
                continue
            piece = data[start:] if end < 0 else data[start:end + 1]
            if limit is not None and len(self._buffer) + len(piece) > limit:
                head = bytes(self._buffer) + piece[:limit - len(self._buffer)]
                self.dropped += len(self._buffer) + len(piece) - limit
                self._buffer.clear()
                frames.append(Overlong(head))
                self._dropping = end < 0          # the frame goes on: drop up to its \r
                start = len(data) if end < 0 else end + 1
                continue
            if end < 0:
                self._buffer += piece
                break
            if self._buffer:
                self._buffer += piece
                frames.append(bytes(self._buffer))
                self._buffer.clear()
            else:
                frames.append(bytes(piece))
            start = end + 1
        return frames

    def take_pending(self) -> bytes:
        """The partial frame, emptied (call once, when the direction ends)."""
        pending = bytes(self._buffer)
        self._buffer.clear()
        return pending
