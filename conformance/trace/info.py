"""`arcsmm info`: what a trace holds — connections, frames per command and status, time span.

One streamed pass over the trace, counters only, so memory does not grow with its length.
It judges no rules (that is `check`) and prints only from :func:`info_main`.
"""
from __future__ import annotations

import io
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from rich import box
from rich.console import Console
from rich.table import Table

from .reader import Trace
from .records import ConnectionRecord, FindingRecord, FrameRecord, ProgramEventRecord


@dataclass
class ConnectionInfo:
    conn: int
    peer: str | None = None
    opened: int | None = None  # log_time of the open event
    closed: int | None = None  # log_time of the close or reset event
    end: str | None = None  # "close" | "reset" | None while open


@dataclass
class DirectionCounts:
    total: int = 0
    partial: int = 0
    by_command: Counter[int | None] = field(default_factory=Counter)
    by_status: Counter[int | None] = field(default_factory=Counter)


@dataclass
class InfoSummary:
    path: str
    library: str
    metadata: dict[str, str]
    truncated: bool
    connections: dict[int, ConnectionInfo]
    frames: dict[str, DirectionCounts]  # "request" / "response"
    program_events: Counter[str]  # by kind
    findings: int
    first_log_time: int | None
    last_log_time: int | None
    attachments: list[str]
    problems: list[str]

    @property
    def duration_s(self) -> float | None:
        if self.first_log_time is None or self.last_log_time is None:
            return None
        return (self.last_log_time - self.first_log_time) / 1e9


def summarize(trace: Trace) -> InfoSummary:
    """Count what the trace holds in one pass over its records."""
    connections: dict[int, ConnectionInfo] = {}
    frames = {"request": DirectionCounts(), "response": DirectionCounts()}
    events: Counter[str] = Counter()
    findings = 0
    first: int | None = None
    last: int | None = None
    for record in trace.records():
        first = record.log_time if first is None else min(first, record.log_time)
        last = record.log_time if last is None else max(last, record.log_time)
        if isinstance(record, FrameRecord):
            counts = frames[record.direction]
            counts.total += 1
            counts.partial += record.partial
            counts.by_command[record.cmd] += 1
            if record.direction == "response":
                counts.by_status[record.status] += 1
            connections.setdefault(record.conn, ConnectionInfo(record.conn))
        elif isinstance(record, ConnectionRecord):
            info = connections.setdefault(record.conn, ConnectionInfo(record.conn))
            info.peer = info.peer or record.peer
            if record.event == "open":
                info.opened = record.log_time if info.opened is None else info.opened
            else:
                info.closed, info.end = record.log_time, record.event
        elif isinstance(record, ProgramEventRecord):
            events[record.kind] += 1
        elif isinstance(record, FindingRecord):
            findings += 1
    # problems and truncated are complete only after the pass above and the attachments' CRC check
    attachments = [a.name for a in trace.attachments]
    return InfoSummary(
        path=trace.path, library=trace.library, metadata=trace.metadata.to_dict(),
        truncated=trace.truncated, connections=dict(sorted(connections.items())), frames=frames,
        program_events=events, findings=findings, first_log_time=first, last_log_time=last,
        attachments=attachments,
        problems=[f"{p.rule}: {p.message}" for p in trace.problems],
    )


def to_json(summary: InfoSummary) -> dict[str, Any]:
    """The JSON form of ``arcsmm info --format json`` (counter keys as strings, null as "none")."""
    return {
        "path": summary.path,
        "library": summary.library,
        "metadata": summary.metadata,
        "truncated": summary.truncated,
        "connections": [
            {"conn": c.conn, "peer": c.peer, "opened": c.opened, "closed": c.closed, "end": c.end}
            for c in summary.connections.values()
        ],
        "frames": {
            direction: {
                "total": counts.total,
                "partial": counts.partial,
                "by_command": _keyed(counts.by_command),
                **({"by_status": _keyed(counts.by_status)} if direction == "response" else {}),
            }
            for direction, counts in summary.frames.items()
        },
        "program_events": dict(sorted(summary.program_events.items())),
        "findings": summary.findings,
        "time_span": {
            "first_log_time": summary.first_log_time,
            "last_log_time": summary.last_log_time,
            "duration_s": summary.duration_s,
        },
        "attachments": summary.attachments,
        "problems": summary.problems,
    }


def render_text(summary: InfoSummary) -> str:
    """A human-readable report: rich tables rendered to plain text (no colour codes)."""
    out = io.StringIO()
    # ASCII boxes: the report must print on any terminal encoding, never raise UnicodeEncodeError.
    console = Console(file=out, width=100, color_system=None, force_terminal=False, highlight=False,
                      soft_wrap=True, emoji=False, markup=False)
    meta = summary.metadata
    console.print(f"trace {summary.path}  ({summary.library})")
    console.print("  " + "  ".join(f"{key}={value}" for key, value in meta.items()))
    state = "TRUNCATED (footer missing or damaged; salvaged in file order)" if summary.truncated else "complete"
    console.print(f"  file: {state}")
    if summary.first_log_time is None:
        console.print("  time span: no messages")
    else:
        console.print(f"  time span: {summary.first_log_time} .. {summary.last_log_time} ns "
                      f"({summary.duration_s:.3f} s)")

    table = Table(box=box.ASCII, title="connections", title_justify="left")
    for column in ("conn", "peer", "opened", "closed", "end"):
        table.add_column(column)
    for c in summary.connections.values():
        table.add_row(str(c.conn), c.peer or "-", _opt(c.opened), _opt(c.closed), c.end or "open")
    console.print(table)

    table = Table(box=box.ASCII, title="frames per command", title_justify="left")
    table.add_column("cmd", justify="right")
    table.add_column("requests", justify="right")
    table.add_column("responses", justify="right")
    requests, responses = summary.frames["request"], summary.frames["response"]
    for cmd in _sorted_keys(set(requests.by_command) | set(responses.by_command)):
        table.add_row(_code(cmd), str(requests.by_command[cmd]), str(responses.by_command[cmd]))
    table.add_row("total", str(requests.total), str(responses.total))
    console.print(table)
    if requests.partial or responses.partial:
        console.print(f"  partial frames: {requests.partial} requests, {responses.partial} responses")

    table = Table(box=box.ASCII, title="responses per status", title_justify="left")
    table.add_column("status", justify="right")
    table.add_column("responses", justify="right")
    for status in _sorted_keys(responses.by_status):
        table.add_row(_code(status), str(responses.by_status[status]))
    console.print(table)

    if summary.program_events:
        console.print("  program events: " + ", ".join(
            f"{kind} {count}" for kind, count in sorted(summary.program_events.items())))
    if summary.findings:
        console.print(f"  findings: {summary.findings}")
    if summary.attachments:
        console.print("  attachments: " + ", ".join(summary.attachments))
    for problem in summary.problems:
        console.print(f"  problem: {problem}")
    return out.getvalue()


def _keyed(counter: Counter[int | None]) -> dict[str, int]:
    return {_code(key): counter[key] for key in _sorted_keys(counter)}


def _sorted_keys(keys: Any) -> list[int | None]:
    # None (a frame with no integer code) sorts last.
    return sorted(keys, key=lambda key: (key is None, key or 0))


def _code(key: int | None) -> str:
    return "none" if key is None else str(key)


def _opt(value: int | None) -> str:
    return "-" if value is None else str(value)
