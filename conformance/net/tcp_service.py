"""Asyncio TCP services: what they share (:class:`TcpService`) and how one runs in-process.

The simulated server, the recording proxy and replay's player listen, number their connections,
handle each (replay's player in a stream task of its own, the server and the proxy, on the hot
path, with an asyncio protocol) and close cleanly; :class:`TcpService` does that once. The demo,
``arcsmm run`` and the tests run a service beside synchronous code (the Lua runtime, a blocking
client) through :class:`ServiceThread`.
"""
from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import logging
import socket
import struct
import threading
from typing import Any, Callable, Collection, Self

# Fair serving: every service below answers (or relays) at most FRAMES_PER_TURN frames of one
# connection before the event loop gives the others their turn; the server and the player read at
# most READ_CHUNK bytes at a time and close a connection whose peer leaves more than
# WRITE_BACKLOG_LIMIT bytes of output unread (a robot has one request outstanding at a time,
# FRM-009: one reply is < 2 KiB).
FRAMES_PER_TURN = 4
READ_CHUNK = 1024
WRITE_BACKLOG_LIMIT = 256 * 1024


async def next_turn() -> None:
    """Let every other ready connection run before this one goes on."""
    await asyncio.sleep(0)


def _transport(peer: Any) -> Any:
    """A stream writer's transport, or the transport itself (the helpers below take either)."""
    return getattr(peer, "transport", peer)


def peer_gone(writer: asyncio.StreamWriter | asyncio.BaseTransport) -> bool:
    """True once the connection is closing or lost: nothing more is written to it (asyncio would
    log ``socket.send() raised exception.`` for every write to a lost transport)."""
    return _transport(writer).is_closing()


def allow_backlog(writer: asyncio.StreamWriter | asyncio.BaseTransport, limit: int = WRITE_BACKLOG_LIMIT) -> None:
    """Let ``drain()`` wait (a protocol be paused) only past ``limit``: below it, output is
    buffered, not throttled."""
    with contextlib.suppress(Exception):
        _transport(writer).set_write_buffer_limits(high=limit)


def over_backlog(writer: asyncio.StreamWriter | asyncio.BaseTransport, conn: int, log: logging.Logger,
                 limit: int = WRITE_BACKLOG_LIMIT) -> bool:
    """When the peer left more than ``limit`` bytes unread, log it once and reset the connection
    (SO_LINGER 0, then abort: what is buffered for it, here and in the kernel, is thrown away).
    True when it did."""
    transport = _transport(writer)
    try:
        backlog = transport.get_write_buffer_size()
    except Exception:  # noqa: BLE001 - a transport already gone has no backlog to judge
        return False
    if backlog <= limit:
        return False
    log.warning("conn %d: the peer does not read what it is sent (%d bytes waiting, limit %d): resetting",
                conn, backlog, limit)
    reset_transport(transport)
    return True


def reset(writer: asyncio.StreamWriter) -> None:
    """Close with an RST (SO_LINGER 0), so the peer sees a reset, not an orderly close."""
    reset_transport(writer.transport)


def reset_transport(transport: asyncio.WriteTransport) -> None:
    """:func:`reset` for a protocol's transport."""
    sock = transport.get_extra_info("socket")
    if sock is not None:
        with contextlib.suppress(OSError):
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    with contextlib.suppress(Exception):
        transport.abort()


class PausedReading:
    """For an asyncio protocol with a ``transport``: reading paused and resumed at most once each
    (``_paused`` says which), whatever the transport does meanwhile (one closing raises, and then
    there is nothing to pause or resume). The server and the recording proxy pause a connection
    while a read waits for its turns or its peer's backlog; each says when it may read again."""

    transport: Any = None
    _paused = False

    def pause(self) -> None:
        if not self._paused and self.transport is not None:
            self._paused = True
            with contextlib.suppress(Exception):
                self.transport.pause_reading()

    def _resume_reading(self) -> None:
        if self._paused and self.transport is not None:
            self._paused = False
            with contextlib.suppress(Exception):
                self.transport.resume_reading()


def reset_pending(sock: Any) -> bool:
    """True when ``sock`` (a transport's ``socket`` extra) was reset or failed meanwhile. A protocol
    that paused reading to finish a read in turns asks this between turns: a paused socket is not
    polled, so its peer's RST would only be seen after the last turn, and what the peer sent before
    resetting would all be worked through (a direct connection would drop it)."""
    try:
        return sock is not None and sock.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR) != 0
    except OSError:
        return True


def no_delay(transport: asyncio.BaseTransport) -> None:
    """TCP_NODELAY: a frame goes out the moment it is written (a relay must not add Nagle's wait)."""
    sock = transport.get_extra_info("socket")
    if sock is not None:
        with contextlib.suppress(OSError):
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)


def format_address(host: str, port: int) -> str:
    """``ip:port``, or ``[ipv6]:port``."""
    try:
        if ipaddress.ip_address(host).version == 6:
            return f"[{host}]:{port}"
    except ValueError:
        pass
    return f"{host}:{port}"


class ServiceThread:
    """Runs ``service`` on a private event loop; ``start()`` returns once it listens."""

    def __init__(self, service: Any, name: str) -> None:
        self.service = service
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self.address: tuple[str, int] | None = None

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self.address = self._loop.run_until_complete(self.service.start())
        except BaseException as exc:  # reported to the starting thread
            self._error = exc
            self._ready.set()
            return
        self._ready.set()
        self._loop.run_forever()
        self._loop.run_until_complete(self.service.close())
        self._loop.close()

    def start(self) -> tuple[str, int]:
        self._thread.start()
        self._ready.wait(10)
        if self._error is not None:
            raise self._error
        assert self.address is not None
        return self.address

    def call(self, action: Callable[[], None]) -> None:
        """Run ``action`` on the service's loop and wait until it has run (state the loop owns)."""
        done = threading.Event()

        def run() -> None:
            try:
                action()
            finally:
                done.set()
        self._loop.call_soon_threadsafe(run)
        done.wait(10)

    def stop(self) -> None:
        """Close the service (it records what it must) and end the thread."""
        if self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(10)

    def __enter__(self) -> Self:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


async def close_listener(server: asyncio.AbstractServer | None, tasks: Collection[asyncio.Task],
                         grace: float = 0.0, connections: Collection[Any] = ()) -> None:
    """Stop accepting, give the connection tasks ``grace`` seconds to end by themselves (the set
    is read again after it: tasks remove themselves), then cancel the rest and wait for each to
    finish its own cleanup (recording partial frames and the close), whatever it ends with.
    ``connections`` are served by protocols, not tasks: each one's ``shutdown()`` does that cleanup."""
    if server is not None:
        server.close()
    if grace > 0 and tasks:
        await asyncio.wait(list(tasks), timeout=grace)
    for connection in list(connections):
        connection.shutdown()
    pending = list(tasks)
    for task in pending:
        task.cancel()
    for task in pending:
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await task
    if server is not None:
        with contextlib.suppress(Exception):
            await server.wait_closed()


# The trace format promises that a SIGKILL loses at most one second: flush twice as often, so
# the promise holds even when the timer fires late.
FLUSH_INTERVAL_S = 0.5


class TcpService:
    """A listening socket whose connections are numbered from 1 in accept order, each served by
    :meth:`serve_connection` in a task of its own, all ended by :meth:`close`; and the trace, when
    there is one, flushed on a timer (:meth:`start_flusher`) and on close."""

    def __init__(self, host: str, port: int, trace: Any = None) -> None:
        self._listen = (host, port)
        self.trace = trace
        self.bound: tuple[str, int] | None = None
        self._server: asyncio.Server | None = None
        self._tasks: set[asyncio.Task] = set()
        # Open connections of a service served by protocols (:meth:`_create_server` overridden):
        # each adds itself on connect, removes itself when it ended, and has ``shutdown()``.
        self.connections: set[Any] = set()
        self._next_conn = 1
        self._flusher: asyncio.Task | None = None

    async def start(self) -> tuple[str, int]:
        self._server = await self._create_server()
        addr = self._server.sockets[0].getsockname()
        self.bound = (addr[0], addr[1])
        return self.bound

    async def _create_server(self) -> asyncio.Server:
        """The listener: by default streams, each connection a task running :meth:`serve_connection`.
        A service on the hot path overrides this with ``loop.create_server(protocol factory)``
        (a protocol's callbacks cost a fraction of a stream task's turns per frame)."""
        return await asyncio.start_server(self._accept, *self._listen, reuse_address=True)

    def close_silent_longest(self, log: logging.Logger) -> None:
        """Close the open connection read from longest ago (each has ``last_read``, ``conn`` and
        ``end()``), to make room for a new one at the service's cap: the peer holding many idle
        sockets loses them first, and a robot between cycles has read more recently than a socket
        that never sent."""
        quietest = min(self.connections, key=lambda c: c.last_read)
        log.warning("conn %d: %d connections open, closing the one silent longest", quietest.conn,
                    len(self.connections))
        quietest.end("close")

    def take_conn_number(self) -> int:
        """The next connection number (1, 2, ... in accept order)."""
        conn = self._next_conn
        self._next_conn += 1
        return conn

    async def close(self, grace: float = 0.0) -> None:
        """End every connection (each records its own end), stop the timer, flush. The caller
        closes the trace."""
        await close_listener(self._server, self._tasks, grace, self.connections)
        if self._flusher is not None:
            self._flusher.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._flusher
            self._flusher = None
        if self.trace is not None:
            self.flush_trace()

    def flush_trace(self) -> None:
        """Flush the trace; a subclass adds its lock or its error policy."""
        self.trace.flush()

    def start_flusher(self) -> None:
        """Flush the trace on a timer (call inside the loop; idempotent)."""
        if self._flusher is None and self.trace is not None:
            self._flusher = asyncio.get_running_loop().create_task(self._flush_periodically())

    async def _flush_periodically(self) -> None:
        while True:
            await asyncio.sleep(FLUSH_INTERVAL_S)
            self.flush_trace()

    async def serve_connection(self, conn: int, peer: str, reader: asyncio.StreamReader,
                               writer: asyncio.StreamWriter) -> None:
        raise NotImplementedError

    async def _accept(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        assert task is not None
        self._tasks.add(task)
        conn = self.take_conn_number()
        peername = writer.get_extra_info("peername") or ("?", 0)
        try:
            await self.serve_connection(conn, format_address(peername[0], peername[1]), reader, writer)
        finally:
            self._tasks.discard(task)
