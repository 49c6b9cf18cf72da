"""``check --annotate``: a copy of a trace with its findings on ``/arcsmm/finding`` (foxglove.Log).

Each finding is written right after the record it is about, at that record's log time, so it
sits on the Foxglove timeline at the offending frame. Frames keep their bytes and annotations, and
the viewing channels (/arcs/log, /arcs/tcp_pose, /mm/targets) their messages; sequence numbers are
renumbered by the writer. Findings of an earlier annotation are dropped.
"""
from __future__ import annotations

import os
from typing import Iterable

from arcsmm.output_files import replacing

from ..check.findings import ERROR, FAIL, Finding
from ..trace.reader import open_trace
from ..trace.records import ConnectionRecord, FindingRecord, FrameRecord, ProgramEventRecord, ViewRecord
from ..trace.writer import TraceWriter

_LEVEL = {FAIL: "ERROR", ERROR: "FATAL"}


def finding_message(f: Finding) -> str:
    return f"{f.rule} {f.verdict} [{f.side}] expected: {f.expected}; observed: {f.observed}"


def write_annotated(source: str | os.PathLike[str], findings: Iterable[Finding],
                    out: str | os.PathLike[str]) -> int:
    """Write ``out``; returns how many findings were written.

    The copy is written next to ``out`` and moved into place at the end (a device is written in
    place: arcsmm.output_files), so ``out`` may be the source itself (annotate in place) and a
    failed run leaves no half-written file."""
    with replacing(out) as path:
        return _write(source, findings, path)


def _write(source: str | os.PathLike[str], findings: Iterable[Finding], out: str) -> int:
    trace = open_trace(source)
    by_index: dict[int, list[Finding]] = {}
    tail: list[Finding] = []
    for f in findings:
        (by_index.setdefault(f.index, []) if f.index is not None else tail).append(f)
    written = 0
    last_time = 0
    with TraceWriter(out, trace.metadata) as writer:
        for attachment in trace.attachments:
            if attachment.damaged:
                continue   # a fresh CRC would pass the damage off as sound; the TRC-001 finding says it
            writer.attach(attachment.name, attachment.media_type, attachment.data, attachment.log_time)

        def emit(items: list[Finding], log_time: int) -> None:
            nonlocal written
            for f in items:
                writer.finding(finding_message(f), f.log_time if f.log_time is not None else log_time,
                               level=_LEVEL.get(f.verdict, "WARNING"), name=f"arcsmm/{f.rule}", file=f.rule)
                written += 1

        index = -1          # counts the records the checker saw (its findings' indexes), not the views
        for record in trace.records(views=True):
            last_time = record.log_time
            if isinstance(record, ViewRecord):
                writer.view(record.topic, record.message, record.log_time)
                continue
            index += 1
            if isinstance(record, FrameRecord):
                # The source frame's own cmd / status, even if wrong (TRC-005 judges the copy alike).
                writer.frame(record.conn, record.direction, record.data, record.log_time, partial=record.partial,
                             annotation=(record.cmd, record.status))
            elif isinstance(record, ConnectionRecord):
                writer.connection(record.conn, record.event, record.peer, record.log_time)
            elif isinstance(record, ProgramEventRecord):
                writer.program_event(dict(record.raw, conn=record.conn, kind=record.kind, name=record.name),
                                     record.log_time)
            elif isinstance(record, FindingRecord):
                pass
            emit(by_index.pop(index, []), record.log_time)
        for items in by_index.values():      # indexes past the cut (should not happen)
            emit(items, last_time)
        emit(tail, last_time)
    return written
