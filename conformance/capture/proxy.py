"""The recording proxy: a transparent asyncio TCP relay between a robot and a vision system.

Forwards every chunk unchanged the moment it arrives (TCP_NODELAY, no buffering of its own) and,
beside that, splits each direction at ``\\r`` to record frames and connection events in a trace.
It never parses, answers or alters the protocol; the command-line glue is ``arcsmm/commands/record.py``.
"""
from __future__ import annotations

import asyncio
import contextlib
import logging
import socket
from dataclasses import dataclass, field
from typing import Any

from ..protocol.clock import Clock, WallClock
from ..protocol.framing import FrameSplitter
from ..net.server import LiveTraceSink, format_address
from ..net.tcp_service import (
    FRAMES_PER_TURN,
    READ_CHUNK,
    ServiceThread,
    TcpService,
    next_turn,
    peer_gone,
    reset,
)

log = logging.getLogger("arcsmm.record")

CONNECT_TIMEOUT_S = 5.0


@dataclass
class ProxyStats:
    """Counters tests and logs read; the proxy itself never decides anything from them."""
    connections: int = 0
    open_connections: int = 0
    upstream_failures: int = 0
    record_errors: int = 0


@dataclass
class _Leg:
    """One direction of one connection: where bytes come from, where they go, how they split."""
    direction: str            # "request" (robot -> vision) or "response" (vision -> robot)
    reader: asyncio.StreamReader
    writer: asyncio.StreamWriter
    splitter: FrameSplitter = field(default_factory=FrameSplitter)


class RecordingProxy(TcpService):
    """Listen on ``listen``; relay each connection to ``upstream``; record into ``trace``."""

    def __init__(self, listen_host: str, listen_port: int, upstream_host: str, upstream_port: int,
                 trace: LiveTraceSink | None = None, clock: Clock | None = None,
                 connect_timeout: float = CONNECT_TIMEOUT_S) -> None:
        self.upstream_host = upstream_host
        self.upstream_port = upstream_port
        super().__init__(listen_host, listen_port, trace)
        self.clock = clock or WallClock()
        self.connect_timeout = connect_timeout
        self.stats = ProxyStats()

    @property
    def upstream(self) -> str:
        return format_address(self.upstream_host, self.upstream_port)

    # ------------------------------------------------------------------ lifecycle
    async def start(self) -> tuple[str, int]:
        bound = await super().start()
        self.start_flusher()
        return bound

    def flush_trace(self) -> None:
        self._safely(self.trace.flush)

    # ----------------------------------------------------------------- recording
    def _frame(self, conn: int, direction: str, data: bytes, now: int, partial: bool = False) -> None:
        if self.trace is not None:
            self._safely(self.trace.frame, conn, direction, data, now, partial)

    def _event(self, conn: int, event: str, peer: str) -> None:
        # A close is written by the next timed flush (<= 0.5 s): flushes are coalesced (trace-format.md).
        if self.trace is not None:
            self._safely(self.trace.connection, conn, event, peer, self.clock.now_ns())

    def _safely(self, write: Any, *args: Any) -> None:
        """A trace that cannot be written (disk full) must not stop the cell: log it, keep relaying."""
        try:
            write(*args)
        except Exception as exc:  # noqa: BLE001
            self.stats.record_errors += 1
            if self.stats.record_errors == 1:
                log.error("cannot record to the trace (relaying goes on, frames are lost): %s", exc)

    # --------------------------------------------------------------- connections
    async def serve_connection(self, conn: int, peer: str, robot_reader: asyncio.StreamReader,
                               robot_writer: asyncio.StreamWriter) -> None:
        _no_delay(robot_writer)
        self.stats.connections += 1
        self.stats.open_connections += 1
        self._event(conn, "open", peer)
        log.info("conn %d: open from %s", conn, peer)
        ending = "close"
        legs: list[_Leg] = []
        try:
            try:
                up_reader, up_writer = await asyncio.wait_for(
                    asyncio.open_connection(self.upstream_host, self.upstream_port), self.connect_timeout)
            except (OSError, asyncio.TimeoutError) as exc:
                self.stats.upstream_failures += 1
                reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else (str(exc) or "timed out")
                log.warning("conn %d: cannot connect to upstream %s: %s; resetting the robot side",
                            conn, self.upstream, reason)
                # The robot would have seen the refusal had it connected directly: reset it.
                reset(robot_writer)
                ending = "reset"
                return
            _no_delay(up_writer)
            legs = [_Leg("request", robot_reader, up_writer), _Leg("response", up_reader, robot_writer)]
            ending = await self._relay(conn, legs)
        except asyncio.CancelledError:
            ending = "close"  # shutdown: what passed is recorded below, nothing is lost
        finally:
            now = self.clock.now_ns()
            for leg in legs:
                pending = leg.splitter.take_pending()
                if pending:
                    self._frame(conn, leg.direction, pending, now, partial=True)
            for leg in legs:
                if ending == "reset":
                    reset(leg.writer)
                else:
                    with contextlib.suppress(Exception):
                        leg.writer.close()
            if not legs:
                with contextlib.suppress(Exception):
                    robot_writer.close()
            self._event(conn, ending, peer)
            self.stats.open_connections -= 1
            log.info("conn %d: %s", conn, ending)

    async def _relay(self, conn: int, legs: list[_Leg]) -> str:
        """Run both directions until both ended; ``reset`` as soon as either side resets."""
        pumps = [asyncio.ensure_future(self._pump(conn, leg)) for leg in legs]
        try:
            pending: set[asyncio.Future] = set(pumps)
            while pending:
                done, pending = await asyncio.wait(pending, return_when=asyncio.FIRST_COMPLETED)
                if any(pump.result() == "reset" for pump in done):
                    return "reset"
            return "close"
        finally:
            for pump in pumps:
                pump.cancel()
            for pump in pumps:
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await pump

    async def _pump(self, conn: int, leg: _Leg) -> str:
        """Relay one direction: forward each piece first, then record the frames it completes.
        A piece holds at most ``FRAMES_PER_TURN`` frame ends; the other connections get their turn
        after each. Returns ``eof`` (the source half-closed; passed on) or ``reset`` (either side
        was reset or lost: what the lost side can no longer take is dropped, not relayed)."""
        while True:
            try:
                data = await leg.reader.read(READ_CHUNK)
            except (ConnectionError, OSError):
                return "reset"
            if not data:
                with contextlib.suppress(Exception):
                    if not peer_gone(leg.writer) and leg.writer.can_write_eof():
                        leg.writer.write_eof()  # pass the half-close on, like the peer would see it
                return "eof"
            # A read shorter than READ_CHUNK emptied the reader's buffer: after its last piece the
            # next read waits for the socket, which gives the others their turn without one more
            # loop turn of our own (one saved per relayed frame).
            filled = len(data) >= READ_CHUNK
            while data:
                if peer_gone(leg.writer):
                    return "reset"
                cut = _turn_length(data)
                piece, data = data[:cut], data[cut:]
                now = self.clock.now_ns()
                leg.writer.write(piece)  # into the socket now; recording comes after, off the data path
                # No await between the write and the recording: a reply cannot be recorded before
                # the request that caused it, so file order stays causal order.
                for frame in leg.splitter.feed(piece):
                    self._frame(conn, leg.direction, frame, now)
                if data or filled:
                    await next_turn()
            try:
                await leg.writer.drain()  # back-pressure: a side that does not read stops this one
            except (ConnectionError, OSError):
                return "reset"


def _turn_length(data: bytes, frames: int = FRAMES_PER_TURN) -> int:
    """Length of the longest prefix of ``data`` with at most ``frames`` frame ends (``\\r``)."""
    end = 0
    for _ in range(frames):
        end = data.find(b"\r", end)
        if end < 0:
            return len(data)
        end += 1
    return end


def _no_delay(writer: asyncio.StreamWriter) -> None:
    sock = writer.get_extra_info("socket")
    if sock is not None:
        with contextlib.suppress(OSError):
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)


class ProxyThread(ServiceThread):
    """A :class:`RecordingProxy` on its own event loop in a daemon thread (tests, in-process use).
    ``stop()`` closes every connection (recorded); the caller closes the trace."""

    def __init__(self, upstream: tuple[str, int], trace: LiveTraceSink | None = None,
                 listen: tuple[str, int] = ("127.0.0.1", 0), **kwargs: Any) -> None:
        self.proxy = RecordingProxy(listen[0], listen[1], upstream[0], upstream[1], trace, **kwargs)
        super().__init__(self.proxy, "arcsmm-proxy")
