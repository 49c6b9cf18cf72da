"""Named TCP client connections behind the simulated ARCS socket API (socketOpen & co).

Every socketOpen goes to the injected target, whatever address the program names (the given
address is logged), and every frame sent or received is reported to the trace sink as it
happens. Reads never block; only ``wait_for_reply`` waits, and only for a bounded wall time.
It knows nothing about the Mech-Mind protocol beyond "a frame ends with \\r" (for the trace),
and nothing about what a program sees of a failure: that is the controller variant's, in the
runtime.
"""
from __future__ import annotations

import logging
import select
import socket
from dataclasses import dataclass, field
from typing import Callable, Protocol

from ..protocol.framing import FrameSink

log = logging.getLogger(__name__)

FRAME_END = b"\r"
REQUEST = "request"
RESPONSE = "response"


class RunTraceSink(FrameSink, Protocol):
    """What the simulated runtime writes to: the wire and the program's events (the MCAP
    TraceWriter, or MemoryTrace in tests)."""

    def program_event(self, event: dict, log_time_ns: int) -> object: ...


@dataclass(frozen=True)
class SocketOpen:
    """One socketOpen as the program asked for it, and where it really went."""

    name: str
    given_address: str
    target: str | None
    conn: int | None
    ok: bool


@dataclass
class _Connection:
    conn: int
    name: str
    sock: socket.socket
    peer: str
    rx: bytearray = field(default_factory=bytearray)  # received, not yet read by the program
    rx_frame: bytearray = field(default_factory=bytearray)  # received, not yet a whole frame
    tx_frame: bytearray = field(default_factory=bytearray)  # sent, not yet a whole frame
    requests: int = 0
    responses: int = 0
    peer_closed: bool = False
    grace_left_s: float = 0.0

    @property
    def pending(self) -> bool:
        """A request is out and its reply has not arrived (and still can)."""
        return self.requests > self.responses and not self.peer_closed


class SocketTable:
    """The runtime's connections by ARCS socket name."""

    def __init__(
        self,
        target: tuple[str, int] | None,
        sink: FrameSink | None,
        now_ns: Callable[[], int],
        *,
        record_wire: bool = True,
        reply_grace_s: float = 2.0,
        connect_timeout_s: float = 2.0,
    ) -> None:
        self._target = target
        self._sink = sink if record_wire else None
        self._conn_sink = sink if record_wire else None
        self._now_ns = now_ns
        self._reply_grace_s = reply_grace_s
        self._connect_timeout_s = connect_timeout_s
        self._by_name: dict[str, _Connection] = {}
        self._next_conn = 1
        self.opens: list[SocketOpen] = []
        self.last_conn: int | None = None

    # -- ARCS functions ------------------------------------------------------------------------
    def open(self, address: str, port: int, name: str) -> bool:
        """Connect ``name`` to the target; False when that failed (the caller decides what the
        program sees of it: the controller variant)."""
        self.close(name)
        given = f"{address}:{port}"
        if self._target is None:
            log.warning("socketOpen(%s) as %r: no target configured", given, name)
            self.opens.append(SocketOpen(name, given, None, None, False))
            return False
        host, tport = self._target
        target = _format_hostport(host, tport)
        try:
            sock = socket.create_connection((host, tport), timeout=self._connect_timeout_s)
        except OSError as exc:
            log.info("socketOpen(%s) as %r -> %s failed: %s", given, name, target, exc)
            self.opens.append(SocketOpen(name, given, target, None, False))
            return False
        sock.setblocking(False)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn = _Connection(self._next_conn, name, sock, target)
        self._next_conn += 1
        self._by_name[name] = conn
        self.last_conn = conn.conn
        log.info("socketOpen(%s) as %r -> %s (conn %d)", given, name, target, conn.conn)
        self.opens.append(SocketOpen(name, given, target, conn.conn, True))
        if self._conn_sink is not None:
            self._conn_sink.connection(conn.conn, "open", target, self._now_ns())
        return True

    def close(self, name: str) -> None:
        conn = self._by_name.pop(name, None)
        if conn is None:
            return
        self.last_conn = conn.conn
        self._pump(conn)
        if conn.rx_frame and self._sink is not None:  # a reply cut off by the close
            self._sink.frame(conn.conn, RESPONSE, bytes(conn.rx_frame), self._now_ns(), partial=True)
        try:
            conn.sock.close()
        finally:
            if self._conn_sink is not None:
                self._conn_sink.connection(conn.conn, "close", conn.peer, self._now_ns())

    def send(self, data: bytes, name: str) -> bool:
        """Send the bytes as they are; False when the name is not connected or the send failed."""
        conn = self._by_name.get(name)
        if conn is None:
            return False
        self.last_conn = conn.conn
        try:
            conn.sock.setblocking(True)
            conn.sock.settimeout(self._connect_timeout_s)
            conn.sock.sendall(data)
        except OSError as exc:
            log.info("socketSendString on conn %d failed: %s", conn.conn, exc)
            return False
        finally:
            conn.sock.setblocking(False)
        conn.tx_frame.extend(data)
        for frame in _split_frames(conn.tx_frame):
            conn.requests += 1
            conn.grace_left_s = self._reply_grace_s
            if self._sink is not None:
                self._sink.frame(conn.conn, REQUEST, frame, self._now_ns())
        return True

    def read(self, name: str, prefix: bytes = b"", suffix: bytes = b"", suffix_read: str = "partial") -> bytes | None:
        """Take what is pending, never waiting; None when nothing is taken.

        ``prefix``: everything up to and including it is discarded (nothing is taken while it has
        not arrived). ``suffix`` (arcs-api.md §3.6, the variant's ``suffix_read``): "dropped" takes
        the text before it and drops it, nothing until it has arrived; "kept" takes the text with
        it, nothing until it has arrived; "partial" takes up to and including it, or all that is
        there before it arrives. The rest stays buffered. Without a suffix, all that is pending.
        """
        conn = self._by_name.get(name)
        if conn is None:
            return None
        self.last_conn = conn.conn
        self._pump(conn)
        buffer = conn.rx
        if prefix:
            at = buffer.find(prefix)
            if at < 0:
                return None
            del buffer[: at + len(prefix)]
        if suffix:
            end = buffer.find(suffix)
            if end >= 0:
                data = bytes(buffer[: end + (0 if suffix_read == "dropped" else len(suffix))])
                del buffer[: end + len(suffix)]
                return data
            if suffix_read != "partial":
                return None
        if not buffer:
            return None
        data = bytes(buffer)
        buffer.clear()
        return data

    def open_names(self) -> set[str]:
        return set(self._by_name)

    def is_open(self, name: str) -> bool:
        """Opened by the program and not closed by it."""
        return name in self._by_name

    def peer_has_closed(self, name: str) -> bool:
        conn = self._by_name.get(name)
        if conn is None:
            return False
        self._pump(conn)
        return conn.peer_closed

    # -- clock support -------------------------------------------------------------------------
    def any_pending(self) -> bool:
        return any(c.pending for c in self._by_name.values())

    def wait_for_reply(self, monotonic: Callable[[], float]) -> None:
        """Before simulated time jumps: give unanswered requests their remaining wall-time grace."""
        while True:
            pending = [c for c in self._by_name.values() if c.pending and c.grace_left_s > 0]
            if not pending:
                return
            budget = min(c.grace_left_s for c in pending)
            start = monotonic()
            readable = self._select(pending, budget)
            spent = monotonic() - start
            for c in pending:
                c.grace_left_s = max(0.0, c.grace_left_s - spent)
            for c in readable:
                self._pump(c)

    def wait_readable(self, seconds: float) -> None:
        """Up to ``seconds`` for any connection with an unanswered request to have bytes, taken in."""
        pending = [c for c in self._by_name.values() if c.pending and not c.peer_closed]
        if pending:
            for c in self._select(pending, seconds):
                self._pump(c)

    @staticmethod
    def _select(conns: list[_Connection], seconds: float) -> list[_Connection]:
        """Those of ``conns`` whose socket has bytes (or an end) within ``seconds``."""
        readable, _, _ = select.select([c.sock for c in conns], [], [], seconds)
        return [c for c in conns if c.sock in readable]

    def pump_all(self) -> None:
        for conn in list(self._by_name.values()):
            self._pump(conn)

    def close_all(self) -> None:
        for name in list(self._by_name):
            self.close(name)

    # -- internals -----------------------------------------------------------------------------
    def _pump(self, conn: _Connection) -> None:
        """Move whatever the OS holds into the connection's buffer, reporting whole frames."""
        if conn.peer_closed:
            return
        while True:
            try:
                chunk = conn.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                conn.peer_closed = True
                return
            if not chunk:
                conn.peer_closed = True
                return
            conn.rx.extend(chunk)
            conn.rx_frame.extend(chunk)
            for frame in _split_frames(conn.rx_frame):
                conn.responses += 1
                if self._sink is not None:
                    self._sink.frame(conn.conn, RESPONSE, frame, self._now_ns())


def _split_frames(buffer: bytearray) -> list[bytes]:
    """Take every whole frame (with its \\r) off the front of buffer."""
    frames: list[bytes] = []
    while True:
        end = buffer.find(FRAME_END)
        if end < 0:
            return frames
        frames.append(bytes(buffer[: end + 1]))
        del buffer[: end + 1]


def _format_hostport(host: str, port: int) -> str:
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
