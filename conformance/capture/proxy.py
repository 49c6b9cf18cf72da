"""The recording proxy: a transparent asyncio TCP relay between a robot and a vision system.

Forwards every chunk unchanged the moment it arrives (TCP_NODELAY, no buffering of its own) and,
beside that, splits each direction at ``\\r`` to record frames and connection events in a trace.
It never parses, answers or alters the protocol; the command-line glue is ``arcsmm/commands/record.py``.

Each connection is two asyncio protocols, one per socket (:class:`_Side`), not stream tasks: a
relayed chunk is one callback (read, write, record) instead of a task's wake-up, read, write and
drain, which was most of what recording a round trip cost (bench/bench_record_throughput.py).
"""
from __future__ import annotations

import asyncio
import contextlib
import logging
from dataclasses import dataclass
from typing import Any, cast

from ..protocol.clock import Clock, WallClock
from ..protocol.framing import MAX_RECORDED_FRAME, FrameSplitter
from ..net.server import LiveTraceSink, connection_cap, format_address
from ..net.tcp_service import (
    FRAMES_PER_TURN,
    PausedReading,
    ServiceThread,
    TcpService,
    no_delay,
    reset_pending,
    reset_transport,
)

log = logging.getLogger("arcsmm.record")

CONNECT_TIMEOUT_S = 5.0


@dataclass
class ProxyStats:
    """Counters tests and logs read; the proxy itself never decides anything from them."""
    connections: int = 0
    open_connections: int = 0
    upstream_failures: int = 0
    record_errors: int = 0        # records (frames, connection events) the trace could not take
    first_record_error: str = ""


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
        # Each relay holds two descriptors (robot and upstream): past this many, the relay silent
        # longest is closed for the new one, so that one peer holding idle sockets cannot lock every
        # robot out (as serve does: net/server.py make_room).
        self.max_relays = max(4, connection_cap() // 2)

    @property
    def upstream(self) -> str:
        return format_address(self.upstream_host, self.upstream_port)

    # ------------------------------------------------------------------ lifecycle
    async def start(self) -> tuple[str, int]:
        bound = await super().start()
        self.start_flusher()
        return bound

    async def _create_server(self) -> asyncio.Server:
        loop = asyncio.get_running_loop()
        return await loop.create_server(lambda: _Relay(self).robot, *self._listen, reuse_address=True)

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
            self._record_failed(exc)

    def make_room(self) -> None:
        """Before a new relay joins: at ``max_relays``, close the one silent longest (read from
        longest ago on either of its sockets)."""
        while len(self.connections) >= self.max_relays:
            self.close_silent_longest(log)

    def _record_failed(self, exc: Exception) -> None:
        self.stats.record_errors += 1
        if self.stats.record_errors == 1:
            self.stats.first_record_error = str(exc)
            log.error("cannot record to the trace (relaying goes on, frames are lost): %s", exc)


class _Relay:
    """One relayed connection: the robot's socket, the vision system's, and how it ends.

    Opened when the robot connects (reading it waits until the upstream connection is made); ended
    once, by :meth:`end`: ``close`` when both sides half-closed (or on shutdown), ``reset`` as soon
    as either side is reset or lost, or when the upstream cannot be reached."""

    def __init__(self, proxy: RecordingProxy) -> None:
        self.proxy = proxy
        self.conn = 0
        self.peer = "?"
        self.robot = _Side(self, "request")      # reads what the robot sends
        self.vision = _Side(self, "response")    # reads what the vision system answers
        self.robot.other, self.vision.other = self.vision, self.robot
        self.ended = False
        self._connecting: asyncio.Task | None = None
        self.last_read = 0.0        # the loop's time of the last read from either socket (or the connect)

    def opened(self, transport: asyncio.Transport) -> None:
        proxy = self.proxy
        proxy.make_room()
        self.last_read = asyncio.get_running_loop().time()
        self.conn = proxy.take_conn_number()
        peername = transport.get_extra_info("peername") or ("?", 0)
        self.peer = format_address(peername[0], peername[1])
        no_delay(transport)
        proxy.connections.add(self)
        proxy.stats.connections += 1
        proxy.stats.open_connections += 1
        proxy._event(self.conn, "open", self.peer)
        log.info("conn %d: open from %s", self.conn, self.peer)
        self.robot.pause()               # the robot's bytes wait in the kernel until upstream answers
        self._connecting = asyncio.get_running_loop().create_task(self._connect())

    async def _connect(self) -> None:
        proxy = self.proxy
        loop = asyncio.get_running_loop()
        try:
            transport, _ = await asyncio.wait_for(
                loop.create_connection(lambda: self.vision, proxy.upstream_host, proxy.upstream_port),
                proxy.connect_timeout)
        except Exception as exc:  # noqa: BLE001 - refused, unreachable, timed out, a bad address: the same end
            self._connecting = None
            proxy.stats.upstream_failures += 1
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else (str(exc) or "timed out")
            log.warning("conn %d: cannot connect to upstream %s: %s; resetting the robot side",
                        self.conn, proxy.upstream, reason)
            # The robot would have seen the refusal had it connected directly: reset it.
            self.end("reset")
            return
        self._connecting = None
        if self.ended:                   # shut down, or the robot was lost, meanwhile
            transport.close()
            return
        no_delay(transport)
        self.robot.release()

    def shutdown(self) -> None:
        """The proxy closes: pass on (and record) what was read and waits for its turn, then close."""
        if not self.ended:
            for side in (self.robot, self.vision):
                side.pass_rest()
        self.end("close")

    def end(self, ending: str) -> None:
        """Record the partial frames and the end, close (or reset) both sockets; once."""
        if self.ended:
            return
        self.ended = True
        proxy = self.proxy
        if self._connecting is not None:
            self._connecting.cancel()
        now = proxy.clock.now_ns()
        for side in (self.robot, self.vision):
            side.stop_turns()
            pending = side.splitter.take_pending()
            if pending:
                proxy._frame(self.conn, side.direction, pending, now, partial=True)
        for side in (self.robot, self.vision):
            if side.transport is None:
                continue
            if ending == "reset":
                reset_transport(side.transport)
            else:
                with contextlib.suppress(Exception):
                    side.transport.close()
        proxy._event(self.conn, ending, self.peer)
        proxy.stats.open_connections -= 1
        proxy.connections.discard(self)
        log.info("conn %d: %s", self.conn, ending)


class _Side(PausedReading, asyncio.Protocol):
    """One socket of a relayed connection: what it reads goes to ``other``'s socket first, then into
    the trace as ``direction`` frames.

    Bounded work per turn: a chunk is passed on at most ``FRAMES_PER_TURN`` frame ends at a time;
    while the rest waits for the next loop turn (every other ready connection goes first), this
    socket is not read. Back-pressure: while ``other``'s socket has more output waiting than
    asyncio's high-water mark, this one is not read either, as a direct connection would stall."""

    def __init__(self, relay: _Relay, direction: str) -> None:
        self.relay = relay
        self.direction = direction
        self.other: _Side = self
        self.transport: asyncio.Transport | None = None
        # A frame longer than MAX_RECORDED_FRAME is recorded as its head, marked overlong: memory
        # stays flat whatever a peer sends without \r (the bytes themselves are all relayed).
        self.splitter = FrameSplitter(MAX_RECORDED_FRAME)
        self.eof = False
        self._rest = b""               # read, not passed on yet: waits for its turn
        self._rest_at = 0
        self._turn: asyncio.Handle | None = None
        self._held = direction == "request"   # the robot is not read until upstream is connected
        self._backlogged = False
        self._sock: Any = None

    # ------------------------------------------------------------------ protocol callbacks
    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        # Both sides are stream connections (create_server, create_connection): each gets a
        # read-write Transport, however asyncio's callback signature names it.
        self.transport = cast(asyncio.Transport, transport)
        self._sock = transport.get_extra_info("socket")
        if self.direction == "request":
            self.relay.opened(self.transport)

    def data_received(self, data: bytes) -> None:
        self.relay.last_read = asyncio.get_running_loop().time()
        self._rest, self._rest_at = data, 0
        self._pass_turn()

    def eof_received(self) -> bool:
        """The peer half-closed: pass it on, as the other peer would have seen it."""
        self.eof = True
        relay = self.relay
        if relay.ended:
            return False
        target = self.other.transport
        if target is not None and not target.is_closing():
            with contextlib.suppress(Exception):
                target.write_eof()
        if self.other.eof:
            relay.end("close")
        return True    # keep the socket open: the other direction may still be talking

    def connection_lost(self, exc: Exception | None) -> None:
        if exc is not None:
            self.relay.end("reset")     # reset or lost: what it can no longer take is dropped
        elif not self.eof:
            self.eof = True             # closed under us: what comes for it later ends in a reset
            if self.other.eof:
                self.relay.end("close")

    def pause_writing(self) -> None:
        source = self.other
        source._backlogged = True
        source.pause()

    def resume_writing(self) -> None:
        source = self.other
        source._backlogged = False
        if source._rest:
            source._schedule_turn()
        else:
            source._resume()

    # ------------------------------------------------------------------------ relaying
    def release(self) -> None:
        """Start reading (the upstream connection is made)."""
        self._held = False
        self._resume()

    def _pass_turn(self) -> None:
        """Pass on the next piece of what was read (at most FRAMES_PER_TURN frame ends), then record
        the frames it completes; the rest waits for the next loop turn."""
        self._turn = None
        relay = self.relay
        if relay.ended:
            return
        target = self.other.transport
        if target is None or target.is_closing():
            relay.end("reset")          # the other side is lost: nothing more is written to it
            return
        data, start = self._rest, self._rest_at
        if start and reset_pending(self._sock):
            relay.end("reset")          # this side was reset meanwhile: the rest of its read is dropped
            return
        if start == 0 and len(data) <= _SHORT and data.count(b"\r") <= FRAMES_PER_TURN:
            cut, piece = len(data), data      # the usual read: a frame or a few, passed on whole
        else:
            cut = _turn_end(data, start)
            piece = data[start:cut]
        proxy = relay.proxy
        now = proxy.clock.now_ns()
        target.write(piece)             # into the socket now; recording comes after, off the data path
        # Nothing runs between the write and the recording: a reply cannot be recorded before the
        # request that caused it, so file order stays causal order.
        frames = self.splitter.feed(piece)
        trace = proxy.trace
        if trace is not None:
            for frame in frames:
                try:
                    trace.frame(relay.conn, self.direction, frame, now)
                except Exception as exc:  # noqa: BLE001 - the relay goes on (RecordingProxy._safely)
                    proxy._record_failed(exc)
        if cut < len(data):
            self._rest_at = cut
            self.pause()
            if not self._backlogged:
                self._schedule_turn()
        else:
            self._rest = b""
            self._resume()

    def pass_rest(self) -> None:
        """Pass on and record, now, all that was read and waits for its turn (on shutdown)."""
        while self._rest and not self.relay.ended:
            self.stop_turns()
            self._pass_turn()
        self.stop_turns()

    def stop_turns(self) -> None:
        if self._turn is not None:
            self._turn.cancel()
            self._turn = None

    def _schedule_turn(self) -> None:
        if self._turn is None:
            self._turn = asyncio.get_running_loop().call_soon(self._pass_turn)

    def _resume(self) -> None:
        """Read again once nothing holds it: upstream connected, no backlog, no turn waiting."""
        if not self._held and not self._backlogged and not self._rest and not self.eof and not self.relay.ended:
            self._resume_reading()


# A read this short is counted for frame ends in one call; a longer one is cut a turn at a time.
_SHORT = 4096


def _turn_end(data: bytes, start: int, frames: int = FRAMES_PER_TURN) -> int:
    """End of the longest piece of ``data`` from ``start`` with at most ``frames`` frame ends (``\\r``)."""
    end = start
    for _ in range(frames):
        end = data.find(b"\r", end)
        if end < 0:
            return len(data)
        end += 1
    return end


class ProxyThread(ServiceThread):
    """A :class:`RecordingProxy` on its own event loop in a daemon thread (tests, in-process use).
    ``stop()`` closes every connection (recorded); the caller closes the trace."""

    def __init__(self, upstream: tuple[str, int], trace: LiveTraceSink | None = None,
                 listen: tuple[str, int] = ("127.0.0.1", 0), **kwargs: Any) -> None:
        self.proxy = RecordingProxy(listen[0], listen[1], upstream[0], upstream[1], trace, **kwargs)
        super().__init__(self.proxy, "arcsmm-proxy")
