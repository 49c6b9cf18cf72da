"""TRC rules: the recording itself (spec/trace-format.md) — structure, sequences, times, annotations.

TRC-001 comes from the reader's structural problems (a refused file never gets here: the reader
raises TraceRefused); TRC-003 from whether the file was complete. Judges no protocol content.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, NamedTuple

from ...protocol.codec import status_annotation
from ..findings import TRUNCATED
from ...trace.records import ConnectionRecord, FrameRecord, TraceProblem, TraceRecord
from ..context import RuleContext


# TRC-002 and TRC-005 judge every frame, TRC-004 every frame on a connection.
_FRAME_RULES = ("TRC-002", "TRC-005")
_CONNECTED_FRAME_RULES = (*_FRAME_RULES, "TRC-004")


@dataclass
class _TraceState:
    last_sequence: dict[str, int] = field(default_factory=dict)   # per channel (TRC-002)
    last_time: dict[int, int] = field(default_factory=dict)       # per open connection (TRC-004)
    last_record: TraceRecord | None = None


def _state(ctx: RuleContext) -> _TraceState:
    return ctx.state("trace", _TraceState)


def on_record(ctx: RuleContext, record: TraceRecord) -> None:
    """A record that is not a frame (frames: :func:`on_frame`)."""
    st = _state(ctx)
    st.last_record = record
    ctx.judged("TRC-002")
    _sequence(ctx, st, record)
    conn = getattr(record, "conn", None)
    if isinstance(record, ConnectionRecord) and conn is not None:
        ctx.judged("TRC-004")
        _log_time(ctx, st, record, conn)
        if record.event != "open":
            st.last_time.pop(conn, None)   # connection numbers are unique; keep memory flat


def on_frame(ctx: RuleContext, rec: FrameRecord, fields: list[str], cmd: int | None) -> None:
    """A frame, with its fields and command code as ``framing.read_frame`` read them (TRC-005 reads
    them too)."""
    st = _state(ctx)
    st.last_record = rec
    ctx.judged(*(_FRAME_RULES if rec.conn is None else _CONNECTED_FRAME_RULES))
    _sequence(ctx, st, rec)
    if rec.conn is not None:
        _log_time(ctx, st, rec, rec.conn)
    _annotation(ctx, rec, fields, cmd)


def _sequence(ctx: RuleContext, st: _TraceState, record: TraceRecord) -> None:
    # TRC-002: per channel, starting at 1, increasing by 1 (a gap means lost frames).
    # (the caller marks TRC-002 judged)
    channel, sequence = record.channel, record.sequence
    previous = st.last_sequence.get(channel, 0)
    if sequence != previous + 1:
        what = "lost frames" if sequence > previous + 1 else "a repeated or reordered sequence number"
        ctx.report("TRC-002", record, f"sequence {previous + 1} on {channel}",
                   f"sequence {sequence} ({what})", side="trace")
    st.last_sequence[channel] = sequence


def _log_time(ctx: RuleContext, st: _TraceState, record: FrameRecord | ConnectionRecord, conn: int) -> None:
    # TRC-004: log times do not go backwards within a connection (ties are fine). The caller marks
    # it judged.
    previous = st.last_time.get(conn)
    if previous is not None and record.log_time < previous:
        ctx.report("TRC-004", record, f"log time >= {previous} on connection {conn}",
                   f"log time {record.log_time} ({(previous - record.log_time) / 1e6:.3f} ms earlier)",
                   side="trace")
    st.last_time[conn] = max(record.log_time, previous or record.log_time)


def _annotation(ctx: RuleContext, rec: FrameRecord, fields: list[str], first: int | None) -> None:
    # TRC-005: cmd / status annotations agree with the text parsed as §1 allows. ``fields`` are the
    # text without its control characters, as frame_annotation reads it, ``first`` its first field
    # as an integer (fields_annotation's cmd); a frame that is not ASCII has neither annotation.
    # The caller marks TRC-005 judged.
    if rec.data.isascii():
        cmd, status = first, status_annotation(fields, rec.direction, first)
    else:
        cmd, status = None, None
    if rec.cmd != cmd or rec.status != status:
        ctx.report("TRC-005", rec, f"cmd={_null(cmd)} status={_null(status)}",
                   f"cmd={_null(rec.cmd)} status={_null(rec.status)} for {rec.data!r}", side="trace")


def _null(value: int | None) -> str:
    return "null" if value is None else str(value)


def on_problems(ctx: RuleContext, problems: Iterable[TraceProblem]) -> None:
    # TRC-001: a missing schema or channel, a malformed message, a broken record: FAIL findings.
    ctx.judged("TRC-001")
    for problem in problems:
        record = _ProblemRef(problem.channel, problem.sequence, problem.log_time)
        ctx.report("TRC-001", record, "a well-formed arcsmm trace (trace-format.md)", problem.message,
                   side="trace", conn=None, index=None)


class _ProblemRef(NamedTuple):
    """Where a trace problem points, in the shape ctx.report reads a record's place."""
    channel: str | None
    sequence: int | None
    log_time: int | None
    conn: None = None


def on_finish(ctx: RuleContext, complete: bool) -> None:
    # TRC-003: the recording is complete (footer present); a truncated one is salvaged.
    ctx.judged("TRC-003")
    if not complete:
        last = _state(ctx).last_record
        ctx.report("TRC-003", last, "a complete recording (footer present)",
                   "the file ends without its footer; findings are reported up to the cut",
                   side="trace", conn=None, verdict=TRUNCATED)
