"""Frames as bytes: split a recorded byte stream at ``\\r`` losing no byte, show a frame, and
``FrameSink``, what every recorder writes frames and connection events to.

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

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False) -> None: ...

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> None: ...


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


class FrameSplitter:
    """Feed chunks as they arrive; get back every frame they complete, each ending in ``\\r``."""

    def __init__(self) -> None:
        self._buffer = bytearray()

    @property
    def pending(self) -> bytes:
        """Bytes after the last ``\\r`` (what a close would cut off: a partial frame)."""
        return bytes(self._buffer)

    def feed(self, data: bytes) -> list[bytes]:
        if not self._buffer and data[-1:] == b"\r" and data.find(b"\r") == len(data) - 1:
            return [data]       # the usual piece on a live connection: exactly one whole frame
        frames: list[bytes] = []
        start = 0
        while True:
            end = data.find(b"\r", start)
            if end < 0:
                break
            if self._buffer:
                self._buffer += data[start:end + 1]
                frames.append(bytes(self._buffer))
                self._buffer.clear()
            else:
                frames.append(bytes(data[start:end + 1]))
            start = end + 1
        if start < len(data):
            self._buffer += data[start:]
        return frames

    def take_pending(self) -> bytes:
        """The partial frame, emptied (call once, when the direction ends)."""
        pending = bytes(self._buffer)
        self._buffer.clear()
        return pending
