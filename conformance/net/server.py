"""The simulated vision system's TCP shell: asyncio around a sans-IO ``handle_frame``.

Each connection owns only its framing buffer; every request goes to one shared vision
system, so state is shared across connections (protocol.md §1). Frames and connection
events go to an optional trace writer, flushed on a timer. No protocol logic here.
"""
from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import os
import logging
import threading
from dataclasses import dataclass
from typing import Any, Awaitable, Callable, Protocol

from ..protocol.clock import Clock, WallClock
from ..protocol.codec import Framer, Oversized
from ..protocol.framing import FrameSink
from .tcp_service import (
    FRAMES_PER_TURN,
    READ_CHUNK,
    ServiceThread,
    TcpService,
    allow_backlog,
    format_address,
    next_turn,
    over_backlog,
    peer_gone,
)

log = logging.getLogger("arcsmm.server")


class FrameHandler(Protocol):
    def handle_frame(self, frame: bytes) -> bytes: ...


class LiveTraceSink(FrameSink, Protocol):
    """What a serving loop (vision server, proxy, replay player) writes to and flushes on a timer."""

    def flush(self) -> None: ...


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@dataclass
class ServerStats:
    """Counters a caller may poll, e.g. the simulated runtime asking "is the server done?"."""
    connections: int = 0
    open_connections: int = 0
    bytes_received: int = 0
    bytes_sent: int = 0
    requests: int = 0
    responses: int = 0


class VisionServer(TcpService):
    """Serve ``handler`` on ``host:port``; ``port=0`` picks a free one."""

    def __init__(self, handler: FrameHandler, host: str = "127.0.0.1", port: int = 50000,
                 trace: LiveTraceSink | None = None, idle_timeout: float | None = None,
                 clock: Clock | None = None, verbose: bool = False) -> None:
        super().__init__(host, port, trace)
        self.handler = handler
        self.idle_timeout = idle_timeout
        self.clock = clock or WallClock()
        self.verbose = verbose
        self.stats = ServerStats()
        self._lock = threading.Lock()   # trace + handler are shared with other threads

    # ------------------------------------------------------------------ lifecycle
    async def start(self) -> tuple[str, int]:
        bound = await super().start()
        self.start_flusher()
        return bound

    def flush_trace(self) -> None:
        with self._lock:
            self.trace.flush()

    # ----------------------------------------------------------------- connections
    def _record_frame(self, conn: int, direction: str, data: bytes, partial: bool = False) -> None:
        if self.trace is not None:
            self.trace.frame(conn, direction, data, self.clock.now_ns(), partial)

    def _record_connection(self, conn: int, event: str, peer: str) -> None:
        if self.trace is not None:
            self.trace.connection(conn, event, peer, self.clock.now_ns())   # the timer flushes it

    async def serve_connection(self, conn: int, peer: str, reader: asyncio.StreamReader,
                               writer: asyncio.StreamWriter) -> None:
        self.stats.connections += 1
        self.stats.open_connections += 1
        with self._lock:
            self._record_connection(conn, "open", peer)
        log.info("conn %d: open from %s", conn, peer)
        allow_backlog(writer)
        framer = Framer()
        ending = "close"
        try:
            while True:
                try:
                    if self.idle_timeout:
                        data = await asyncio.wait_for(reader.read(READ_CHUNK), self.idle_timeout)
                    else:
                        data = await reader.read(READ_CHUNK)
                except asyncio.TimeoutError:
                    log.info("conn %d: idle for %.1f s, closing", conn, self.idle_timeout)
                    break
                if not data:
                    break
                outcome = await self._answer(conn, framer, data, writer)
                if outcome == "gone":
                    ending = "reset"      # lost, or reset for not reading: its other requests are dropped
                    break
                if outcome == "close":
                    break
                await writer.drain()      # raises for a connection lost meanwhile
        except (ConnectionError, OSError):
            ending = "reset"
        except asyncio.CancelledError:
            ending = "close"
        finally:
            pending = framer.pending
            with self._lock:
                if pending:
                    self._record_frame(conn, "request", pending, partial=True)
                self._record_connection(conn, ending, peer)
            self.stats.open_connections -= 1
            log.info("conn %d: %s", conn, ending)
            with contextlib.suppress(Exception):
                writer.close()

    async def _answer(self, conn: int, framer: Framer, data: bytes, writer: asyncio.StreamWriter) -> str:
        """Frame ``data`` and answer its complete frames in order, ``FRAMES_PER_TURN`` at a time,
        giving the other connections their turn in between. ``open`` to go on reading, ``close``
        after an oversized request, ``gone`` when the connection was lost or reset because its
        peer does not read (the rest of its requests are dropped, not answered).

        ``bytes_received`` counts ``data`` once its last frame is answered, each turn under the
        lock, so a thread asking :meth:`quiescent` never sees bytes counted but not yet answered."""
        frames = framer.feed(data)
        for start in range(0, len(frames) or 1, FRAMES_PER_TURN):
            last = start + FRAMES_PER_TURN >= len(frames)
            with self._lock:
                for frame in frames[start:start + FRAMES_PER_TURN]:
                    if peer_gone(writer):
                        self.stats.bytes_received += len(data)
                        return "gone"
                    if isinstance(frame, Oversized):
                        reply = frame.reply()
                        log.warning("conn %d: request longer than the line limit, answering %r and closing",
                                    conn, reply)
                        self._record_frame(conn, "response", reply)
                        self.stats.bytes_received += len(data)
                        self.stats.bytes_sent += len(reply)
                        writer.write(reply)
                        return "close"
                    self._record_frame(conn, "request", frame)
                    self.stats.requests += 1
                    reply = self._handle(conn, frame)
                    self._record_frame(conn, "response", reply)
                    self.stats.responses += 1
                    self.stats.bytes_sent += len(reply)
                    if self.verbose:
                        log.info("conn %d: %r -> %r", conn, frame, reply)
                    writer.write(reply)
                if last:
                    self.stats.bytes_received += len(data)
            if over_backlog(writer, conn, log):
                if not last:
                    self.stats.bytes_received += len(data)
                return "gone"
            # After every turn, and after the last of a read that filled READ_CHUNK: the next read
            # may then return at once from the reader's buffer, so a client of big frames (one per
            # read) would otherwise never yield. A shorter read emptied that buffer: the next read
            # waits for the socket, which lets the others run anyway (one loop turn saved a request).
            if not last or len(data) >= READ_CHUNK:
                await next_turn()
        return "open"

    def quiescent(self, peer_sent: int, peer_received: int) -> bool:
        """True when the server has read all ``peer_sent`` bytes, answered every complete frame,
        and the peer has received all ``peer_received`` bytes of the replies: from now on the
        server says nothing more until it is sent something (the in-process "silence" test)."""
        with self._lock:
            return self.stats.bytes_received == peer_sent and self.stats.bytes_sent == peer_received


    def _handle(self, conn: int, frame: bytes) -> bytes:
        """The handler's reply; a handler bug answers 3006 (unknown error) instead of killing the
        connection, and is logged with its traceback."""
        try:
            return self.handler.handle_frame(frame)
        except Exception:  # noqa: BLE001 - one bad request must not take the connection down
            log.exception("conn %d: internal error answering %r", conn, frame)
            first = frame.split(b",", 1)[0].strip(b"\r ")
            echo = int(first) if first.isdigit() else 0
            return f"{echo},3006\r".encode("ascii")


class ServerThread(ServiceThread):
    """A :class:`VisionServer` on its own event loop in a daemon thread (demo, tests, run)."""

    def __init__(self, handler: FrameHandler, host: str = "127.0.0.1", port: int = 0, **kwargs: Any) -> None:
        self.server = VisionServer(handler, host, port, **kwargs)
        super().__init__(self.server, "arcsmm-server")

    def attach_trace(self, trace: LiveTraceSink) -> None:
        """Start recording (the trace's metadata may need the bound address first)."""
        def attach() -> None:
            self.server.trace = trace
            self.server.start_flusher()
        self.call(attach)


def listen_error(host: str, port: int, exc: OSError) -> str:
    """One line for a bind that failed: ``Address already in use`` rather than asyncio's
    ``error while attempting to bind on address (...)``."""
    reason = os.strerror(exc.errno) if exc.errno else exc.strerror or str(exc)
    return f"cannot listen on {format_address(host, port)}: {reason}"


def run_until_signalled(service: Any, on_ready: Callable[[tuple[str, int]], None], *,
                        until: Callable[[], Awaitable[Any]] | None = None,
                        on_signal: Callable[[], None] | None = None) -> None:
    """Run an asyncio service (``async start() -> address``, ``async close()``: the server, the
    recording proxy, replay's player) until SIGINT/SIGTERM, or until ``until()`` returns (then
    ``on_signal`` must make it return), and close it cleanly; the caller closes the trace.

    The handlers are in place before ``on_ready`` prints the ready line: a supervisor may signal
    as soon as it has read it, and that must still close the trace."""
    import signal

    async def main() -> None:
        bound = await service.start()
        stop = asyncio.Event()

        def signalled() -> None:
            if on_signal is not None:
                on_signal()
            stop.set()
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, signalled)
        try:
            on_ready(bound)
            await (until() if until is not None else stop.wait())
        finally:
            await service.close()

    asyncio.run(main())
