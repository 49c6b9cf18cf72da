"""The certification harness's TCP connections to a vision system under test, and the case's wire log.

Every read is bounded by a timeout and reports what arrived: a whole frame, a partial frame (bytes
without ``\\r`` — FRM-001 material), nothing (FRM-003 material) or a closed connection. It judges
nothing and knows no protocol beyond "a frame ends with ``\\r``".
"""
from __future__ import annotations

import socket
import time
from dataclasses import dataclass, field
from typing import Literal

from ...net.client import READ_CHUNK, TargetUnreachable
from ...net.server import format_address


@dataclass
class WireEntry:
    """One frame of a case as docs/contracts.md's ``wire`` list shows it (text keeps its ``\\r``)."""
    dir: Literal["request", "response"]
    conn: int
    data: bytes
    log_time: int
    partial: bool = False

    def to_dict(self) -> dict:
        return {"dir": self.dir, "conn": self.conn, "text": self.data.decode("latin-1"), "log_time": self.log_time}


@dataclass
class Reply:
    """The outcome of waiting for one response frame."""
    kind: Literal["frame", "partial", "silent", "closed"]
    data: bytes = b""
    index: int | None = None          # position of the frame in the wire log


@dataclass
class WireLog:
    entries: list[WireEntry] = field(default_factory=list)

    def add(self, direction: Literal["request", "response"], conn: int, data: bytes, partial: bool = False) -> int:
        self.entries.append(WireEntry(direction, conn, data, time.time_ns(), partial))
        return len(self.entries) - 1


# What one reply may hold before it is cut: no reply layout comes near it (a 30-point batch is some
# 3 KB), and a target that streams digits without a \r must not grow a case's memory.
MAX_REPLY_BYTES = 1 << 20


class CaseConnection:
    """One TCP connection of a case. ``conn`` numbers connections within the case from 1.

    Not :class:`~arcsmm.conformance.net.client.FrameSocket`: a case logs the bytes exactly as they
    arrived (what a quiet listen hears, a stray ``\\n`` of a broken server), which a Framer drops."""

    def __init__(self, host: str, port: int, conn: int, log: WireLog, connect_timeout: float) -> None:
        self.conn = conn
        self.log = log
        self._buffer = bytearray()
        self.closed_by_peer = False
        try:
            self._sock = socket.create_connection((host, port), timeout=connect_timeout)
        except OSError as exc:
            raise TargetUnreachable(f"cannot connect to {format_address(host, port)}: {exc.strerror or exc}") from None
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def send(self, data: bytes, frames: list[bytes] | None = None) -> bool:
        """Send bytes; log them as the request frames given (default: the bytes as one entry)."""
        for frame in frames if frames is not None else [data]:
            self.log.add("request", self.conn, frame, partial=not frame.endswith(b"\r"))
        try:
            self._sock.sendall(data)
        except OSError:
            self.closed_by_peer = True
            return False
        return True

    def read_frame(self, timeout: float) -> Reply:
        """Wait at most ``timeout`` seconds for the next ``\\r``-terminated frame: the whole reply's
        budget, however slowly its bytes come. At most MAX_REPLY_BYTES are held: a target that
        streams digits without a ``\\r`` gets its first MAX_REPLY_BYTES back as a partial reply."""
        deadline = time.monotonic() + timeout
        while True:
            frame = self._take_frame()
            if frame is not None:
                return Reply("frame", frame, self.log.add("response", self.conn, frame))
            left = deadline - time.monotonic()
            if left <= 0 or self.closed_by_peer or len(self._buffer) >= MAX_REPLY_BYTES:
                break
            self._sock.settimeout(left)
            try:
                chunk = self._sock.recv(READ_CHUNK)
            except socket.timeout:
                break
            except OSError:
                self.closed_by_peer = True
                break
            if not chunk:
                self.closed_by_peer = True
                break
            self._buffer += chunk
        if self._buffer:
            data = bytes(self._buffer[:MAX_REPLY_BYTES])
            self._buffer.clear()
            return Reply("partial", data, self.log.add("response", self.conn, data, partial=True))
        return Reply("closed" if self.closed_by_peer else "silent")

    def listen(self, seconds: float) -> bytes:
        """Whatever arrives within ``seconds`` (unsolicited bytes), logged as response frames."""
        deadline = time.monotonic() + seconds
        while not self.closed_by_peer:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            self._sock.settimeout(left)
            try:
                chunk = self._sock.recv(READ_CHUNK)
            except (socket.timeout, OSError):
                break
            if not chunk:
                self.closed_by_peer = True
                break
            self._buffer += chunk
        data = bytes(self._buffer)
        self._buffer.clear()
        if data:
            self.log.add("response", self.conn, data, partial=not data.endswith(b"\r"))
        return data

    def _take_frame(self) -> bytes | None:
        # A \n right after \r belongs to no frame (protocol.md §1), nor do empty frames.
        while True:
            end = self._buffer.find(b"\r")
            if end < 0:
                return None
            frame = bytes(self._buffer[:end + 1])
            del self._buffer[:end + 1]
            if self._buffer[:1] == b"\n":
                del self._buffer[:1]
            if frame.lstrip(b"\n") != b"\r":
                return frame.lstrip(b"\n")

    def close(self) -> None:
        try:
            self._sock.close()
        except OSError:
            pass
