"""The one streaming rule checker: trace records in file order in, findings out (spec/rules.md).

It pairs requests with responses per connection, keeps the vision system's state across
connections and calls the ``rules/`` modules in precedence order. Memory holds per-connection
and per-project state only, never the trace. Pure: no files, no sockets (see ``check_trace``).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Iterable

from ..protocol import catalog as cat
from .rules import (
    framing as rules_framing,
    index as rules_index,
    sequence as rules_sequence,
    status as rules_status,
    trace as rules_trace,
    values as rules_values,
)
from .context import Exchange, RuleContext
from .findings import ERROR, FAIL, INAPPLICABLE, NON_STRICT, PASS, TRUNCATED, Finding
from ..protocol.library_calls import resolve
from .reference_replay import ReferenceReplay
from ..vision.scene import Scene
from ..trace.records import ConnectionRecord, FindingRecord, FrameRecord, ProgramEventRecord, TraceProblem, TraceRecord

# How a connection event reads in a finding: "none before connection 1 was closed".
_ENDED = {"close": "closed", "reset": "reset"}


@dataclass
class ConnState:
    """What belongs to a connection: its request/response pairing."""
    pending: deque[Exchange] = field(default_factory=deque)


class Checker:
    """Feed trace records in file order; collect findings; :meth:`finish` once at the end.

    ``scene`` (a :class:`~arcsmm.conformance.vision.scene.Scene`) enables STS-004 / VAL-005 by replaying
    the requests to the reference vision model. ``--strict`` changes no verdict here (a SHOULD
    violation stays NON_STRICT); the exit status applies it.
    """

    def __init__(self, profile: str | cat.Profile | None = None, max_per_reply: int = cat.DEFAULT_MAX_PER_REPLY,
                 scene: Scene | None = None) -> None:
        prof = cat.get_profile(profile)
        replay = ReferenceReplay(scene, prof, max_per_reply) if scene is not None else None
        self.ctx = RuleContext(prof, int(max_per_reply), replay)
        self.conns: dict[int, ConnState] = {}
        self.frames = 0
        self.finished = False

    # --- public --------------------------------------------------------------------------------
    def feed(self, record: TraceRecord) -> list[Finding]:
        """Judge one record (a ``trace.records`` record); returns the findings it produced."""
        ctx = self.ctx
        try:
            if isinstance(record, FrameRecord):
                # Each frame is read once; the trace rules (first, in precedence order) and the
                # framing rules judge the same fields.
                fields, cmd, clean = rules_framing.read_frame(record)
                rules_trace.on_frame(ctx, record, fields, cmd)
                self.frames += 1
                self._frame(record, fields, cmd, clean)
                ctx.index += 1
                if not ctx.out:
                    return []
                return self._drain()
            rules_trace.on_record(ctx, record)
            if isinstance(record, ConnectionRecord):
                self._connection(record)
            elif isinstance(record, ProgramEventRecord):
                self._event(record)
            elif isinstance(record, FindingRecord):
                pass  # findings a previous `check --annotate` wrote: not part of the conversation
        except Exception as exc:  # noqa: BLE001 - a checker bug is an ERROR finding, not a crash
            self._harness_error(record, exc)
        ctx.index += 1
        return self._drain()

    def finish(self, complete: bool, problems: Iterable[TraceProblem] = ()) -> list[Finding]:
        """End of the trace. ``complete`` False (truncated) skips end-of-recording judgements."""
        if self.finished:
            return []
        self.finished = True
        ctx = self.ctx
        try:
            rules_trace.on_problems(ctx, problems)
            if complete:
                for conn, state in sorted(self.conns.items()):
                    for ex in state.pending:
                        rules_framing.unanswered(ctx, ex, "the trace ended")
                    state.pending.clear()
                rules_sequence.on_finish(ctx)
            rules_trace.on_finish(ctx, complete)
        except Exception as exc:  # noqa: BLE001
            self._harness_error(None, exc)
        return self._drain()

    def rule_results(self) -> dict[str, str]:
        return dict(self.ctx.results)

    # --- records -------------------------------------------------------------------------------
    def _conn(self, conn: int) -> ConnState:
        state = self.conns.get(conn)
        if state is None:
            state = self.conns[conn] = ConnState()
        return state

    def _frame(self, rec: FrameRecord, fields: list[str], cmd: int | None, clean: bool) -> None:
        ctx = self.ctx
        rules_framing.judge_frame(ctx, rec, fields, cmd, clean)
        if not clean and rules_framing.is_empty_frame(rec, fields):
            return
        state = self.conns.get(rec.conn) or self._conn(rec.conn)
        if rec.partial:
            # A frame cut off by a close is FRM-001 alone (precedence 6): its content is not read.
            # A cut response still answered its request (FRM-003 is for "nothing at all").
            if rec.direction == "response" and state.pending:
                state.pending.popleft()
            return
        if rec.direction == "request":
            ex = Exchange(rec.conn, rec, ctx.index, fields, cmd)
            rules_framing.on_request(ctx, ex, state.pending)
            state.pending.append(ex)
            if ex.request is not None:
                rules_index.on_request(ctx, ex)
                rules_values.on_request(ctx, ex)
                rules_status.on_request(ctx, ex)
                rules_sequence.on_request(ctx, ex)
            if ctx.replay is not None:
                ctx.replay.on_request(ex, rec.log_time)
            ctx.vision.note_request(ex.request, ex.cmd, rec)
            return
        if not state.pending:
            rules_framing.unsolicited(ctx, rec)
            return
        ex = state.pending.popleft()
        ex.answer(rec, ctx.index, fields, cmd)
        if not rules_framing.on_response(ctx, ex):
            return  # wrong echo: the pairing itself is broken, nothing more to read here
        rules_index.on_response_shape(ctx, ex)
        rules_framing.parse_response(ctx, ex)
        if ex.response is None:
            return
        rules_status.on_response(ctx, ex)
        if ex.request is not None:
            rules_index.on_response(ctx, ex)
            rules_values.on_response(ctx, ex)
        ctx.vision.note_response(ex.request, ex.response)
        if ex.request is not None:
            rules_index.after_response(ctx, ex)
            rules_values.after_response(ctx, ex)
            ctx.vision.end_fetch(ex.request)
            ctx.program.note_exchange(ex.request, ex.response, ex.status)

    def _connection(self, rec: ConnectionRecord) -> None:
        if rec.event == "open":
            self._conn(rec.conn)
            return
        self.ctx.vision.note_close(rec.conn)
        state = self.conns.pop(rec.conn, None)
        if state is not None:
            for ex in state.pending:
                rules_framing.unanswered(self.ctx, ex, f"connection {rec.conn} was {_ENDED[rec.event]}")

    def _event(self, rec: ProgramEventRecord) -> None:
        ctx = self.ctx
        # An mm_* call is resolved once (aliases, dispatchers) for every rule that reads it.
        call = resolve(rec.name, rec.args, rec.result, rec.g_mm_status, rec.error) if rec.kind == "call" else None
        rules_status.on_event(ctx, rec, call)
        rules_index.on_event(ctx, rec, call)
        rules_values.on_event(ctx, rec, call)
        ctx.program.note_event(rec, call)

    # --- internals -----------------------------------------------------------------------------
    def _harness_error(self, record: TraceRecord | None, exc: Exception) -> None:
        # The rule that crashed is unknown here; TRC-001 stands for "reading the trace" and the
        # ERROR verdict says the harness, not the implementation, failed.
        self.ctx.report("TRC-001", record, "the checker to judge this record",
                        f"internal error: {type(exc).__name__}: {exc}", side="trace", verdict=ERROR)

    def _drain(self) -> list[Finding]:
        out, self.ctx.out = self.ctx.out, []
        return out


__all__ = ["Checker", "RuleContext", "Exchange", "PASS", "FAIL", "NON_STRICT", "INAPPLICABLE", "TRUNCATED", "ERROR"]
