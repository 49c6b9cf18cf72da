"""``replay --serve``: play a script's vision side to a robot client under test, and note divergences.

The k-th connection the client opens is answered from the k-th recorded connection, request by
request; where its requests differ from the recorded ones (or it stops early, or sends more) that
is a finding (docs/replay.md, "Decisions"):

- same command as recorded, other fields differ: the recorded response all the same (the client
  goes on, so later divergences show too), and the recorded exchange is used up;
- another command than recorded: ``<cmd>,3001`` (the recording has no answer to it; the recorded
  response would carry the wrong echo), and the recorded exchange stays next, so a client that
  inserted a command is back in step with its next request;
- a request after the last recorded one of its connection, or a connection beyond the recorded
  ones: the connection is closed (the recording has nothing more to say).

What the client did not reach is a FAIL when it stopped by itself (close, reset, idle timeout) and
TRUNCATED when the operator ended the replay (SIGINT/SIGTERM). Built like ``server.VisionServer``
(asyncio, trace sink) but with no vision model. It neither checks rules nor writes reports
(replay.py does).
"""
from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from dataclasses import dataclass, field
from typing import Callable

from ..protocol import codec
from ..protocol.codec import Framer, Oversized, frame_annotation
from ..check.findings import FAIL, TRUNCATED, Finding
from ..protocol.framing import show_frame
from .compare import compare_request
from .script import RecordedConnection, ReplayScript
from ..net.server import LiveTraceSink, run_until_signalled
from ..net.tcp_service import (
    FRAMES_PER_TURN,
    READ_CHUNK,
    WRITE_BACKLOG_LIMIT,
    TcpService,
    allow_backlog,
    next_turn,
    over_backlog,
    peer_gone,
)
from ..trace.format import TOPIC_CONNECTION, TOPIC_REQUEST

log = logging.getLogger("arcsmm.replay")

# The rule a divergence from the recording is reported under. Not in rules.md yet: the catalogue
# judges a robot against the protocol, and a divergence from a recording is not a protocol
# violation; docs/replay.md asks for it to be catalogued as a group of its own.
DIVERGENCE_RULE = "RPL-001"
DIVERGENCE_LEVEL = "MUST"
POLL_S = 0.5          # reads wake up this often to notice the end of the run (bounded waits)
UNRECORDED_STATUS = 3001   # protocol.md §6 "unknown command": the recording knows no such request here
# A client that sends this many commands in a row that the recording does not have at that point is
# answered no more: the connection is closed with one last divergence. Each such command is a
# finding, so a client repeating one (400,000 times in 1.6 MB) grew the report without bound.
UNRECORDED_IN_A_ROW = 100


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


class ServePlayer(TcpService):
    """Listen, answer from the script, record the new conversation, collect divergences."""

    def __init__(self, script: ReplayScript, options: ServeOptions, trace: LiveTraceSink | None,
                 now_ns: Callable[[], int] = time.time_ns) -> None:
        super().__init__(options.host, options.port, trace)   # trace: may be set once bound (it names the address)
        self.script = script
        self.options = options
        self.now_ns = now_ns
        self.recorded = [c for c in script.connections if c.exchanges]
        self.outcome = ServeOutcome()
        self._closed_recorded = 0   # recorded connections the client opened and closed again
        self._seq = {TOPIC_REQUEST: 0, TOPIC_CONNECTION: 0}
        self._last_activity = time.monotonic()
        self._stop: asyncio.Event | None = None

    # ------------------------------------------------------------------------ lifecycle
    async def start(self) -> tuple[str, int]:
        self._stop = asyncio.Event()
        bound = await super().start()
        if not self.recorded:
            self.stop("done")   # a recording without requests: nothing to wait for
        return bound

    def stop(self, why: str) -> None:
        if self._stop is not None and not self._stop.is_set():
            self.outcome.ended_by = why
            self._stop.set()

    async def wait(self) -> None:
        """Until every recorded connection was opened and closed, the idle timeout, or :meth:`stop`."""
        assert self._stop is not None
        self.start_flusher()          # the trace is open by now (it named the bound address)
        while not self._stop.is_set():
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(self._stop.wait(), POLL_S)
            idle = self.options.idle_timeout
            if idle and time.monotonic() - self._last_activity >= idle:
                self.stop("idle")

    async def close(self, grace: float = 2 * POLL_S) -> None:
        # Open connections notice the stop within POLL_S and report what they still expected.
        await super().close(grace=grace)     # ... and flushes the trace
        if self.trace is None:
            return   # never got as far as opening its trace (e.g. the trace file could not be created)
        never = self.recorded[self._next_conn - 1:]
        if never:
            first = never[0].exchanges[0].request
            self._divergence(None, None, None, f"{len(self.recorded)} connection(s), the next starting "
                             f"with {show_frame(first)}", f"{self._next_conn - 1} opened before the replay ended "
                             f"({self._why_ended()})", verdict=self._unreached_verdict())

    def _why_ended(self) -> str:
        why = self.outcome.ended_by
        if why == "idle" and self.options.idle_timeout is not None:
            return f"idle timeout {self.options.idle_timeout:g} s"
        return {"signal": "stopped by a signal"}.get(why, why or "stopped")

    def _unreached_verdict(self) -> str:
        """What the client did not reach: its divergence, unless the operator cut the replay short."""
        return TRUNCATED if self.outcome.ended_by == "signal" else FAIL

    # ---------------------------------------------------------------------- connections
    async def serve_connection(self, conn: int, peer: str, reader: asyncio.StreamReader,
                               writer: asyncio.StreamWriter) -> None:
        self.outcome.connections += 1
        self._last_activity = time.monotonic()
        self._connection(conn, "open", peer)
        recorded = self.recorded[conn - 1] if conn <= len(self.recorded) else None
        state = _ConnState()
        allow_backlog(writer)
        try:
            if recorded is None:
                self._divergence(conn, TOPIC_CONNECTION, self._seq[TOPIC_CONNECTION],
                                 f"{len(self.recorded)} connection(s), as recorded", f"connection {conn}")
            else:
                await self._serve(conn, recorded, reader, writer, state)
        except (ConnectionError, OSError):
            state.ending = "reset"
        except asyncio.CancelledError:
            pass
        finally:
            if state.pending:
                self._frame(conn, "request", state.pending, partial=True)
            self._connection(conn, state.ending, peer)
            if recorded is not None and state.missing:
                # Where the client stopped short: the close (or reset) event of this connection.
                how = (f"the replay ended ({self._why_ended()})" if self._stop is not None and self._stop.is_set()
                       and state.ending == "close" and not state.client_closed else
                       f"the client {'reset' if state.ending == 'reset' else 'closed'} the connection")
                self._divergence(conn, TOPIC_CONNECTION, self._seq[TOPIC_CONNECTION],
                                 f"{state.missing} more request(s), the next {show_frame(state.next_request)}",
                                 f"{how} after {state.position} of {state.expected} recorded request(s)",
                                 verdict=FAIL if state.client_closed or state.ending == "reset"
                                 else self._unreached_verdict())
            with contextlib.suppress(Exception):
                writer.close()
            if recorded is not None:
                self._closed_recorded += 1
            # Done once every recorded connection was opened and closed again (an extra connection
            # closing does not end a recorded one that is still open).
            if self._closed_recorded >= len(self.recorded):
                self.stop("done")

    async def _serve(self, conn: int, recorded: RecordedConnection, reader: asyncio.StreamReader,
                     writer: asyncio.StreamWriter, state: "_ConnState") -> None:
        """Answer one connection from its recording; ``state`` says how far it got and how it ended."""
        framer = Framer()
        expected = [ex for ex in recorded.exchanges if not ex.partial]
        state.expected = len(expected)
        state.note_position(expected)
        assert self._stop is not None
        while not self._stop.is_set():
            try:
                data = await asyncio.wait_for(reader.read(READ_CHUNK), POLL_S)
            except asyncio.TimeoutError:
                continue
            if not data:
                state.client_closed = True
                break
            self._last_activity = time.monotonic()
            for index, frame in enumerate(framer.feed(data)):
                if index and index % FRAMES_PER_TURN == 0:
                    await next_turn()        # a bounded turn: the other connections go next
                if peer_gone(writer):
                    state.ending = "reset"   # lost: the rest of its requests are dropped, not answered
                    state.pending = b""
                    return
                if isinstance(frame, Oversized):
                    self._divergence(conn, TOPIC_REQUEST, self._seq[TOPIC_REQUEST] + 1, "a recorded request",
                                     "a request longer than the line limit")
                    state.missing = 0      # that divergence says it all; the connection ends here
                    return
                seq = self._frame(conn, "request", frame)
                self.outcome.requests += 1
                if state.position >= len(expected):
                    self._divergence(conn, TOPIC_REQUEST, seq, f"{len(expected)} request(s) on this "
                                     "connection, as recorded", f"one more: {show_frame(frame)}")
                    return           # the recording has no answer to give it: close
                ex = expected[state.position]
                recorded_cmd = frame_annotation(ex.request, "request")[0]
                observed_cmd = frame_annotation(frame, "request")[0]
                if recorded_cmd != observed_cmd:
                    # Another command than recorded: the recorded answer would echo the wrong one.
                    state.unrecorded += 1
                    if state.unrecorded > UNRECORDED_IN_A_ROW:
                        self._divergence(conn, TOPIC_REQUEST, seq, f"command {recorded_cmd} (recorded)",
                                         f"{UNRECORDED_IN_A_ROW} other commands in a row; connection closed")
                        state.missing = 0      # that divergence says it all; the connection ends here
                        return
                    reply = _unrecorded_reply(observed_cmd)
                    self._divergence(conn, TOPIC_REQUEST, seq, f"command {recorded_cmd} ({show_frame(ex.request)}) "
                                     "(recorded)",
                                     f"command {observed_cmd} ({show_frame(frame)}); answered {show_frame(reply)}")
                    self._frame(conn, "response", reply)
                    writer.write(reply)
                    continue         # the recorded exchange stays next
                state.position += 1
                state.unrecorded = 0
                state.note_position(expected)
                diff = compare_request(ex.request, frame, self.script.profile, self.options.tolerance,
                                       self.options.convention)
                if diff is not None:
                    self._divergence(conn, TOPIC_REQUEST, seq, f"{diff.expected} (recorded)", diff.observed)
                if ex.response is None:
                    continue         # the recording has no answer either: reproduce the silence
                self._frame(conn, "response", ex.response)
                writer.write(ex.response)
            if over_backlog(writer, conn, log):
                self._divergence(conn, TOPIC_REQUEST, self._seq[TOPIC_REQUEST], "a client that reads its answers",
                                 f"more than {WRITE_BACKLOG_LIMIT} bytes of answers left unread; connection reset")
                state.missing = 0      # that divergence says it all; the connection ends here
                state.ending = "reset"
                return
            await writer.drain()
            await next_turn()
        state.pending = framer.pending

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
                    expected: str, observed: str, verdict: str = FAIL) -> None:
        self.outcome.findings.append(Finding(
            rule=DIVERGENCE_RULE, verdict=verdict, level=DIVERGENCE_LEVEL, side="robot", conn=conn,
            channel=channel, sequence=sequence, log_time=self.now_ns(), expected=expected, observed=observed))
        log.info("conn %s: diverges: expected %s, observed %s", conn, expected, observed)


def serve_script(player: ServePlayer, on_ready: Callable[[tuple[str, int]], None]) -> ServeOutcome:
    """Run ``player`` to its end (done, idle, SIGINT/SIGTERM). OSError when it cannot listen."""
    run_until_signalled(player, on_ready, until=player.wait, on_signal=lambda: player.stop("signal"))
    return player.outcome


def _unrecorded_reply(cmd: int | None) -> bytes:
    """``<cmd>,3001`` (protocol.md §6: unknown command), ``0,3001`` when no command code parses."""
    return codec.format_response(codec.error_reply(cmd if cmd is not None else 0, UNRECORDED_STATUS))


@dataclass
class _ConnState:
    """How far one recorded connection got, for the finding when it ends short."""
    ending: str = "close"            # the connection event written at its end
    client_closed: bool = False      # the client closed it (EOF), not the replay
    expected: int = 0                # recorded complete requests on it
    position: int = 0                # recorded exchanges used up
    unrecorded: int = 0              # commands in a row the recording does not have there
    missing: int = 0
    next_request: bytes | None = None
    pending: bytes = b""             # bytes after the last \r when it ended

    def note_position(self, expected: list) -> None:
        self.missing = len(expected) - self.position
        self.next_request = expected[self.position].request if self.missing > 0 else None
