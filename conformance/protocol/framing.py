"""Split one direction of a recorded byte stream into frames at ``\\r``, losing no byte.

For recorders (the proxy, the pcap importer): unlike ``codec.Framer`` it drops nothing (no
``\\n`` after ``\\r``, no empty frame) and has no line limit, so the frames of a direction
concatenate to exactly the bytes that passed. It does no I/O and judges nothing.
"""
from __future__ import annotations

class FrameSplitter:
    """Feed chunks as they arrive; get back every frame they complete, each ending in ``\\r``."""

    def __init__(self) -> None:
        self._buffer = bytearray()

    @property
    def pending(self) -> bytes:
        """Bytes after the last ``\\r`` (what a close would cut off: a partial frame)."""
        return bytes(self._buffer)

    def feed(self, data: bytes) -> list[bytes]:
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
