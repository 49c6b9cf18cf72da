"""The simulated vision system's TCP shell: asyncio around a sans-IO ``handle_frame``.

Each connection owns only its framing buffer; every request goes to one shared vision
system, so state is shared across connections (protocol.md §1). Frames and connection
events go to an optional trace writer, flushed on a timer. No protocol logic here.

Each connection is an asyncio protocol (:class:`_Connection`), not a stream task: a request is
one read callback that frames, answers, records and writes, instead of a task's wake-up, read,
write and drain (most of what serving a request cost, bench/bench_server.py).
"""
from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import os
import logging
import signal
import socket
import threading
from dataclasses import dataclass
from typing import Any, Awaitable, Callable, Protocol, cast

from ..protocol.clock import Clock, WallClock
from ..protocol.codec import Framer, Oversized
from ..protocol.framing import FrameSink
from .tcp_service import (
    FRAMES_PER_TURN,
    PausedReading,
    READ_CHUNK,
    ServiceThread,
    TcpService,
    allow_backlog,
    format_address,
    over_backlog,
    reset_pending,
)

log = logging.getLogger("arcsmm.server")

# At most this many connections are open (and closing) at once: past it, a new one closes the one
# that has been silent longest, so a peer that holds hundreds of silent connections cannot use up
# the process's file descriptors and lock every robot out (asyncio's accept loop, out of them,
# retries and logs a traceback each time). 512, or fewer where the descriptor limit is lower
# (64 kept for the trace, the listener and the rest of the process).
MAX_CONNECTIONS = 512
_SPARE_DESCRIPTORS = 64


def connection_cap() -> int:
    """How many connections a service keeps open at most (MAX_CONNECTIONS, or the descriptor limit less spares)."""
    try:
        import resource
        soft, _ = resource.getrlimit(resource.RLIMIT_NOFILE)
    except (ImportError, OSError, ValueError):
        return MAX_CONNECTIONS
    if soft == resource.RLIM_INFINITY:
        return MAX_CONNECTIONS
    return max(8, min(MAX_CONNECTIONS, soft - _SPARE_DESCRIPTORS))


# A connection the server closes waits this long for the peer to read what is still queued for it,
# then is dropped: a peer that never reads must not keep a socket and its backlog forever.
CLOSE_GRACE_S = 2.0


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
        self.max_connections = connection_cap()
        self.closing: set[asyncio.Transport] = set()   # closed by the server, their backlog draining
        self._lock = threading.Lock()   # trace + handler are shared with other threads

    # ------------------------------------------------------------------ lifecycle
    async def start(self) -> tuple[str, int]:
        bound = await super().start()
        self.start_flusher()
        return bound

    def flush_trace(self) -> None:
        with self._lock:
            self.trace.flush()

    async def _create_server(self) -> asyncio.Server:
        loop = asyncio.get_running_loop()
        return await loop.create_server(lambda: _Connection(self), *self._listen, reuse_address=True)

    # ----------------------------------------------------------------- connections
    def make_room(self) -> None:
        """Before a new connection joins: past ``max_connections`` open or closing, drop a closing
        one, else close the open one silent longest."""
        while len(self.connections) + len(self.closing) >= self.max_connections:
            if self.closing:
                self.closing.pop().abort()
            else:
                self.close_silent_longest(log)

    def _record_frame(self, conn: int, direction: str, data: bytes, partial: bool = False) -> None:
        if self.trace is not None:
            self.trace.frame(conn, direction, data, self.clock.now_ns(), partial)

    def _record_connection(self, conn: int, event: str, peer: str) -> None:
        if self.trace is not None:
            self.trace.connection(conn, event, peer, self.clock.now_ns())   # the timer flushes it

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


class _Connection(PausedReading, asyncio.BufferedProtocol):
    """One client of a :class:`VisionServer`: reads at most ``READ_CHUNK`` bytes at a time, answers
    their complete frames in order, ``FRAMES_PER_TURN`` per loop turn (the socket is not read while
    a read's later turns wait: every other ready connection goes first), and ends once, by
    :meth:`end`: ``close`` at the client's EOF, after an oversized request, an idle timeout or on
    shutdown; ``reset`` when the connection is lost, or reset for leaving too much unread (its
    other requests are dropped, not answered).

    ``bytes_received`` counts a read once its last frame is answered, each turn under the lock, so
    a thread asking :meth:`VisionServer.quiescent` never sees bytes counted but not yet answered."""

    def __init__(self, server: VisionServer) -> None:
        self.server = server
        self.conn = 0
        self.peer = "?"
        self.transport: asyncio.Transport | None = None
        self.framer = Framer()
        self._buffer = bytearray(READ_CHUNK)
        self._view = memoryview(self._buffer)
        self._frames: list = []        # the frames of the last read, answered from _next on
        self._next = 0
        self._read = 0                 # its length, counted in bytes_received once answered
        self._turn: asyncio.Handle | None = None
        self._sock: Any = None
        self._idle: asyncio.TimerHandle | None = None    # the idle timeout's timer, when there is one
        self._clock: Callable[[], float] = float
        self.last_read = 0.0           # the loop's time of the last read (or of the connect)
        self.ended = False

    # ------------------------------------------------------------------ protocol callbacks
    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        server = self.server
        # The listener is loop.create_server's (_create_server): a stream's protocol gets a
        # read-write Transport, however asyncio's callback signature names it.
        self.transport = cast(asyncio.Transport, transport)
        self._sock = transport.get_extra_info("socket")
        loop = asyncio.get_running_loop()
        self._clock = loop.time
        self.last_read = loop.time()
        server.make_room()
        self.conn = server.take_conn_number()
        peername = transport.get_extra_info("peername") or ("?", 0)
        self.peer = format_address(peername[0], peername[1])
        server.connections.add(self)
        server.stats.connections += 1
        server.stats.open_connections += 1
        with server._lock:
            server._record_connection(self.conn, "open", self.peer)
        log.info("conn %d: open from %s", self.conn, self.peer)
        allow_backlog(transport)
        if server.idle_timeout:
            self._idle = loop.call_later(server.idle_timeout, self._check_idle)

    def get_buffer(self, sizehint: int) -> memoryview:
        return self._view

    def buffer_updated(self, nbytes: int) -> None:
        if self.ended:
            return
        data = bytes(self._view[:nbytes])
        self.last_read = self._clock()
        self._frames, self._next, self._read = self.framer.feed(data), 0, len(data)
        self._answer_turn()

    def eof_received(self) -> bool:
        self.end("close")
        return False

    def connection_lost(self, exc: Exception | None) -> None:
        self.end("reset" if exc is not None else "close")

    # pause_writing comes past WRITE_BACKLOG_LIMIT (allow_backlog): the turn's backlog check then
    # resets the connection (over_backlog), so there is no resume_writing to wait for.

    # ------------------------------------------------------------------------ answering
    def _answer_turn(self, whole: bool = False) -> None:
        """Answer the next FRAMES_PER_TURN frames of the last read (all of them when ``whole``);
        the rest waits for the next loop turn."""
        self._turn = None
        if self.ended:
            return
        server = self.server
        stats = server.stats
        transport = self.transport
        assert transport is not None   # a turn answers a read, and reads come after connection_made
        frames, start = self._frames, self._next
        if start and not whole and reset_pending(self._sock):
            self.end("reset")          # reset meanwhile: the rest of its requests are dropped
            return
        stop = len(frames) if whole else start + FRAMES_PER_TURN
        last = stop >= len(frames)
        ending = None
        with server._lock:
            for frame in frames[start:stop]:
                if transport.is_closing():
                    ending = "reset"       # lost: its other requests are dropped, not answered
                    break
                if isinstance(frame, Oversized):
                    reply = frame.reply()
                    log.warning("conn %d: request longer than the line limit, answering %r and closing",
                                self.conn, reply)
                    server._record_frame(self.conn, "response", reply)
                    stats.bytes_sent += len(reply)
                    transport.write(reply)
                    ending = "close"
                    break
                server._record_frame(self.conn, "request", frame)
                stats.requests += 1
                reply = server._handle(self.conn, frame)
                server._record_frame(self.conn, "response", reply)
                stats.responses += 1
                stats.bytes_sent += len(reply)
                if server.verbose:
                    log.info("conn %d: %r -> %r", self.conn, frame, reply)
                transport.write(reply)
            if last or ending:
                stats.bytes_received += self._read
        if ending:
            self.end(ending)   # outside the lock: end() records under it
            return
        if over_backlog(transport, self.conn, log):
            if not last:
                stats.bytes_received += self._read
            self.end("reset")
            return
        if last:
            self._frames = []
            self._resume()
        else:
            self._next = stop
            self.pause()
            self._turn = asyncio.get_running_loop().call_soon(self._answer_turn)

    def _resume(self) -> None:
        """Read again once the last read is answered (and the connection goes on)."""
        if not self._frames and not self.ended:
            self._resume_reading()

    def _check_idle(self) -> None:
        self._idle = None
        if self.ended:
            return
        timeout = self.server.idle_timeout
        assert timeout
        loop = asyncio.get_running_loop()
        idle_for = loop.time() - self.last_read
        if idle_for >= timeout and not self._frames:
            log.info("conn %d: idle for %.1f s, closing", self.conn, timeout)
            self.end("close")
        else:
            self._idle = loop.call_later(max(timeout - idle_for, 0.01), self._check_idle)

    # ------------------------------------------------------------------------ the end
    def shutdown(self) -> None:
        """The server closes: answer what was read and waits for its turn, then close."""
        if not self.ended and self._frames:
            if self._turn is not None:
                self._turn.cancel()
            self._answer_turn(whole=True)
        self.end("close")

    def end(self, ending: str) -> None:
        """Record the partial request and the end, close the socket; once."""
        if self.ended:
            return
        self.ended = True
        server = self.server
        for handle in (self._turn, self._idle):
            if handle is not None:
                handle.cancel()
        self._turn = self._idle = None
        self._frames = []
        pending = self.framer.pending
        with server._lock:
            if pending:
                server._record_frame(self.conn, "request", pending, partial=True)
            server._record_connection(self.conn, ending, self.peer)
        server.stats.open_connections -= 1
        server.connections.discard(self)
        log.info("conn %d: %s", self.conn, ending)
        transport = self.transport
        if transport is not None:
            with contextlib.suppress(Exception):
                transport.close()
            if transport.get_write_buffer_size():
                # asyncio closes once the peer has read the backlog, which one that never reads
                # never does: drop it after the grace (and count it towards the cap meanwhile).
                server.closing.add(transport)
                asyncio.get_running_loop().call_later(CLOSE_GRACE_S, self._drop, transport)

    def _drop(self, transport: asyncio.Transport) -> None:
        self.server.closing.discard(transport)
        transport.abort()      # a no-op once the backlog was read and the socket closed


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
    if isinstance(exc, socket.gaierror):      # its errno is getaddrinfo's (-2), which strerror does not know
        reason = f"no such host ({exc.strerror or exc})"
    else:
        reason = os.strerror(exc.errno) if exc.errno else exc.strerror or str(exc)
    return f"cannot listen on {format_address(host, port)}: {reason}"


def stop_signals() -> tuple[Any, ...]:
    """The signals that end a serving command cleanly (its trace closed): SIGINT, SIGTERM, and
    SIGHUP where there is one (the terminal closed, an SSH session dropped)."""
    return tuple(s for s in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)) if s is not None)


def run_until_signalled(service: Any, on_ready: Callable[[tuple[str, int]], None], *,
                        until: Callable[[], Awaitable[Any]] | None = None,
                        on_signal: Callable[[], None] | None = None) -> None:
    """Run an asyncio service (``async start() -> address``, ``async close()``: the server, the
    recording proxy, replay's player) until SIGINT/SIGTERM/SIGHUP (SIGHUP: the terminal closed, an
    SSH session dropped), or until ``until()`` returns (then ``on_signal`` must make it return), and
    close it cleanly; the caller closes the trace.

    The handlers are in place before ``on_ready`` prints the ready line: a supervisor may signal
    as soon as it has read it, and that must still close the trace."""

    async def main() -> None:
        bound = await service.start()
        stop = asyncio.Event()

        def signalled() -> None:
            if on_signal is not None:
                on_signal()
            stop.set()
        loop = asyncio.get_running_loop()
        for sig in stop_signals():
            loop.add_signal_handler(sig, signalled)
        try:
            on_ready(bound)
            await (until() if until is not None else stop.wait())
        finally:
            await service.close()

    asyncio.run(main())
