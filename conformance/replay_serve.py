"""``replay --serve``: play a script's vision side to a robot client under test, and note divergences.

The k-th connection the client opens is answered with the k-th recorded connection's responses, in
order, whatever it sends; where its requests differ from the recorded ones (or it stops early, or
sends more) that is a finding. Built like ``server.VisionServer`` (asyncio, trace sink) but with
no vision model. It neither checks rules nor writes reports (replay.py does).
"""
from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from dataclasses import dataclass, field
from typing import Callable

from .codec import Framer, Oversized
from .findings import FAIL, Finding
from .replay_compare import compare_request, shown
from .replay_script import RecordedConnection, ReplayScript
from .server import TraceSink, format_address
from .trace_format import TOPIC_CONNECTION, TOPIC_REQUEST

log = logging.getLogger("arcsmm.replay")

# The rule a divergence from the recording is reported under. Not in rules.md yet: the catalogue
# judges a robot against the protocol, and a divergence from a recording is not a protocol
# violation; docs/replay.md asks for it to be catalogued as a group of its own.
DIVERGENCE_RULE = "RPL-001"
DIVERGENCE_LEVEL = "MUST"
POLL_S = 0.5          # reads wake up this often to notice the end of the run (bounded waits)
FLUSH_INTERVAL_S = 0.5
READ_CHUNK = 65536


@dataclass
class ServeOptions:
    host: str
    port: int
    tolerance: float | None = None
    idle_timeout: float | None = None
    convention: str = "sxyz"


@dataclass
class ServeOutcome:
    findings: list[Finding] = field(default_factory=list)
    connections: int = 0
    requests: int = 0
    ended_by: str = ""          # "done" | "idle" | "signal"
    notes: list[str] = field(default_factory=list)


class ServePlayer:
    """Listen, answer from the script, record the new conversation, collect divergences."""

    def __init__(self, script: ReplayScript, options: ServeOptions, trace: TraceSink | None,
                 now_ns: Callable[[], int] = time.time_ns) -> None:
        self.script = script
        self.options = options
        self.trace = trace          # may be set once bound (the trace names the bound address)
        self.now_ns = now_ns
        self.recorded = [c for c in script.connections if c.exchanges]
        self.outcome = ServeOutcome()
        self.bound: tuple[str, int] | None = None
        self._server: asyncio.base_events.Server | None = None
        self._next_conn = 1
        self._closed = 0
        self._seq = {TOPIC_REQUEST: 0, TOPIC_CONNECTION: 0}
        self._last_activity = time.monotonic()
        self._stop: asyncio.Event | None = None
        self._tasks: set[asyncio.Task] = set()

    # ------------------------------------------------------------------------ lifecycle
    async def start(self) -> tuple[str, int]:
        self._stop = asyncio.Event()
        self._server = await asyncio.start_server(self._on_connection, self.options.host, self.options.port,
                                                  reuse_address=True)
        addr = self._server.sockets[0].getsockname()
        self.bound = (addr[0], addr[1])
        if not self.recorded:
            self.stop("done")   # a recording without requests: nothing to wait for
        return self.bound

    def stop(self, why: str) -> None:
        if self._stop is not None and not self._stop.is_set():
            self.outcome.ended_by = why
            self._stop.set()

    async def wait(self) -> None:
        """Until every recorded connection was opened and closed, the idle timeout, or :meth:`stop`."""
        assert self._stop is not None
        while not self._stop.is_set():
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(self._stop.wait(), POLL_S)
            idle = self.options.idle_timeout
            if idle and time.monotonic() - self._last_activity >= idle:
                self.stop("idle")
            self.trace.flush()

    async def close(self) -> None:
        if self._server is not None:
            self._server.close()
        if self._tasks:
            # Open connections notice the stop within POLL_S and report what they still expected.
            await asyncio.wait(list(self._tasks), timeout=2 * POLL_S)
        for task in list(self._tasks):
            task.cancel()
        for task in list(self._tasks):
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await task
        if self._server is not None:
            with contextlib.suppress(Exception):
                await self._server.wait_closed()
        never = self.recorded[self._next_conn - 1:]
        if never:
            first = never[0].exchanges[0].request
            self._divergence(None, None, None, f"{len(self.recorded)} connection(s), the next starting "
                             f"with {shown(first)}", f"{self._next_conn - 1} opened before the replay ended "
                             f"({self.outcome.ended_by or 'stopped'})")
        self.trace.flush()

    # ---------------------------------------------------------------------- connections
    async def _on_connection(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        self._tasks.add(task)
        conn = self._next_conn
        self._next_conn += 1
        self.outcome.connections += 1
        self._last_activity = time.monotonic()
        peername = writer.get_extra_info("peername") or ("?", 0)
        peer = format_address(peername[0], peername[1])
        self._connection(conn, "open", peer)
        recorded = self.recorded[conn - 1] if conn <= len(self.recorded) else None
        ending = "close"
        try:
            if recorded is None:
                self._divergence(conn, TOPIC_CONNECTION, self._seq[TOPIC_CONNECTION],
                                 f"{len(self.recorded)} connection(s), as recorded", f"connection {conn}")
            else:
                ending = await self._serve(conn, recorded, reader, writer)
        except (ConnectionResetError, BrokenPipeError):
            ending = "reset"
        except asyncio.CancelledError:
            ending = "close"
        finally:
            self._connection(conn, ending, peer)
            with contextlib.suppress(Exception):
                writer.close()
            self._tasks.discard(task)
            self._closed += 1
            if self._closed >= len(self.recorded) and self._next_conn > len(self.recorded):
                self.stop("done")

    async def _serve(self, conn: int, recorded: RecordedConnection, reader: asyncio.StreamReader,
                     writer: asyncio.StreamWriter) -> str:
        """Answer one connection from its recording; returns how it ended."""
        framer = Framer()
        position = 0
        expected = [ex for ex in recorded.exchanges if not ex.partial]
        assert self._stop is not None
        while not self._stop.is_set():
            try:
                data = await asyncio.wait_for(reader.read(READ_CHUNK), POLL_S)
            except asyncio.TimeoutError:
                continue
            if not data:
                break
            self._last_activity = time.monotonic()
            for frame in framer.feed(data):
                if isinstance(frame, Oversized):
                    self._divergence(conn, TOPIC_REQUEST, self._seq[TOPIC_REQUEST], "a recorded request",
                                     "a request longer than the line limit")
                    return "close"
                seq = self._frame(conn, "request", frame)
                self.outcome.requests += 1
                if position >= len(expected):
                    self._divergence(conn, TOPIC_REQUEST, seq, f"{len(expected)} request(s) on this "
                                     "connection, as recorded", f"one more: {shown(frame)}")
                    return "close"   # the recording has no answer to give it
                ex = expected[position]
                position += 1
                diff = compare_request(ex.request, frame, self.script.profile, self.options.tolerance,
                                       self.options.convention)
                if diff is not None:
                    self._divergence(conn, TOPIC_REQUEST, seq, f"{diff.expected} (recorded)", diff.observed)
                if ex.response is None:
                    continue         # the recording has no answer either: reproduce the silence
                self._frame(conn, "response", ex.response)
                writer.write(ex.response)
            await writer.drain()
        pending = framer.pending
        if pending:
            self._frame(conn, "request", pending, partial=True)
        if position < len(expected):
            self._divergence(conn, TOPIC_REQUEST, self._seq[TOPIC_REQUEST] or None,
                             f"{len(expected) - position} more request(s), the next {shown(expected[position].request)}",
                             f"the connection ended after {position} request(s)")
        return "close"

    # -------------------------------------------------------------------------- helpers
    def _frame(self, conn: int, direction: str, data: bytes, partial: bool = False) -> int:
        self.trace.frame(conn, direction, data, self.now_ns(), partial)
        if direction == "request":
            self._seq[TOPIC_REQUEST] += 1
            return self._seq[TOPIC_REQUEST]
        return 0

    def _connection(self, conn: int, event: str, peer: str) -> None:
        self.trace.connection(conn, event, peer, self.now_ns())
        self._seq[TOPIC_CONNECTION] += 1

    def _divergence(self, conn: int | None, channel: str | None, sequence: int | None,
                    expected: str, observed: str) -> None:
        self.outcome.findings.append(Finding(
            rule=DIVERGENCE_RULE, verdict=FAIL, level=DIVERGENCE_LEVEL, side="robot", conn=conn,
            channel=channel, sequence=sequence, log_time=self.now_ns(), expected=expected, observed=observed))
        log.info("conn %s: diverges: expected %s, observed %s", conn, expected, observed)


def serve_script(player: ServePlayer, on_ready: Callable[[tuple[str, int]], None],
                 handle_signals: bool = True) -> ServeOutcome:
    """Run ``player`` to its end (done, idle, SIGINT/SIGTERM). OSError when it cannot listen."""
    import signal

    async def main() -> None:
        bound = await player.start()
        on_ready(bound)
        if handle_signals:
            loop = asyncio.get_running_loop()
            for sig in (signal.SIGINT, signal.SIGTERM):
                loop.add_signal_handler(sig, player.stop, "signal")
        try:
            await player.wait()
        finally:
            await player.close()

    asyncio.run(main())
    return player.outcome
