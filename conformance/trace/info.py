"""`arcsmm info`: what a trace holds — the file (start, end and duration as dates, channels with
their schema, encoding, message count and rate, compression, chunks, attachments, metadata, as `mcap
info` shows them), and beside that the protocol: connections, frames per command and per status.

One streamed pass over the trace, counters only, so memory does not grow with its length; the
connections table lists at most MAX_CONNECTION_ROWS (a trace of 50,000 connections renders as
fast as its JSON). It judges no rules (that is `check`) and prints only from :func:`info_main`.
"""
from __future__ import annotations

import datetime
import io
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from rich import box
from rich.console import Console, JustifyMethod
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


MAX_CONNECTION_ROWS = 50


@dataclass
class ChannelInfo:
    topic: str
    schema: str | None
    schema_encoding: str | None
    message_encoding: str | None
    messages: int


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
    channels: list[ChannelInfo] = field(default_factory=list)
    damaged: bool = False       # truncated because a record is broken, not because the footer is missing
    compression: dict[str, int] | None = None   # chunks per compression; None: unknown (no summary)
    chunks: int | None = None
    metadata_records: list[str] | None = None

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
    per_topic: Counter[str] = Counter()
    for record in trace.records(views=True):
        per_topic[getattr(record, "channel", None) or getattr(record, "topic", "?")] += 1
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
    mcap = trace.mcap_summary
    channels: list[ChannelInfo] = []
    compression = chunks = metadata_records = None
    if mcap is not None:
        for channel in sorted(mcap.channels.values(), key=lambda c: c.id):
            schema = mcap.schemas.get(channel.schema_id)
            channels.append(ChannelInfo(channel.topic, schema.name if schema else None,
                                        schema.encoding if schema else None, channel.message_encoding,
                                        per_topic.get(channel.topic, 0)))
        compression = dict(Counter(index.compression or "none" for index in mcap.chunk_indexes))
        chunks = len(mcap.chunk_indexes)
        metadata_records = [index.name for index in mcap.metadata_indexes]
    else:   # no summary: what the pass saw
        channels = [ChannelInfo(topic, None, None, None, n) for topic, n in sorted(per_topic.items())]
    return InfoSummary(
        path=trace.path, library=trace.library, metadata=trace.metadata.to_dict(),
        truncated=trace.truncated, connections=dict(sorted(connections.items())), frames=frames,
        program_events=events, findings=findings, first_log_time=first, last_log_time=last,
        attachments=attachments,
        problems=[f"{p.rule}: {p.message}" for p in trace.problems],
        channels=channels, compression=compression, chunks=chunks, metadata_records=metadata_records,
        damaged=trace.damaged,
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
            "start": _date(summary.first_log_time),
            "end": _date(summary.last_log_time),
        },
        "channels": [{"topic": c.topic, "schema": c.schema, "schema_encoding": c.schema_encoding,
                      "message_encoding": c.message_encoding, "messages": c.messages,
                      "rate_hz": _rate(c.messages, summary.duration_s)} for c in summary.channels],
        "compression": summary.compression,
        "chunks": summary.chunks,
        "metadata_records": summary.metadata_records,
        "attachments": summary.attachments,
        "problems": summary.problems,
    }


def render_text(summary: InfoSummary, width: int = 100) -> str:
    """A human-readable report: rich tables rendered to plain text (no colour codes), ``width``
    columns wide (the terminal's, where there is one)."""
    out = io.StringIO()
    # ASCII boxes: the report must print on any terminal encoding, never raise UnicodeEncodeError.
    console = Console(file=out, width=max(40, width), color_system=None, force_terminal=False, highlight=False,
                      soft_wrap=False, emoji=False, markup=False)
    meta = summary.metadata
    console.print(f"trace {summary.path}  ({summary.library})")
    if summary.damaged:
        state = "DAMAGED (a broken record in the data section; see problems)"
    elif summary.truncated:
        state = "TRUNCATED (footer missing or damaged; salvaged in file order)"
    else:
        state = "complete"
    console.print(f"  file:        {state}")
    if summary.first_log_time is None:
        console.print("  time span:   no messages")
    else:
        console.print(f"  start:       {_date(summary.first_log_time)}  ({summary.first_log_time} ns)")
        console.print(f"  end:         {_date(summary.last_log_time)}  ({summary.last_log_time} ns)")
        console.print(f"  duration:    {summary.duration_s:.3f} s")
    if summary.compression is None:
        console.print("  compression: unknown (no summary section)")
    else:
        kinds = ", ".join(f"{kind}: {n} chunk{'s' if n != 1 else ''}" for kind, n in sorted(summary.compression.items()))
        console.print(f"  compression: {kinds or 'no chunks'}  ({summary.chunks} chunk{'s' if summary.chunks != 1 else ''})")
    console.print(f"  attachments: {len(summary.attachments)}" + (f" ({', '.join(summary.attachments)})"
                                                                 if summary.attachments else ""))
    if summary.metadata_records is not None:
        console.print(f"  metadata:    {len(summary.metadata_records)} ({', '.join(summary.metadata_records)})")
    import textwrap
    console.print(textwrap.fill("  ".join(f"{key}={value}" for key, value in meta.items()), width=max(40, width),
                                initial_indent="  ", subsequent_indent="  ", break_on_hyphens=False))

    table = Table(box=box.ASCII, title="channels", title_justify="left")
    columns: tuple[tuple[str, JustifyMethod], ...] = (("topic", "left"), ("schema", "left"), ("encoding", "left"),
                                                      ("messages", "right"), ("rate", "right"))
    for column, justify in columns:
        table.add_column(column, justify=justify)
    for channel in summary.channels:
        encoding = "/".join(e for e in (channel.message_encoding, channel.schema_encoding) if e) or "-"
        rate = _rate(channel.messages, summary.duration_s)
        table.add_row(channel.topic, channel.schema or "-", encoding, str(channel.messages),
                      "-" if rate is None else f"{rate:.2f} Hz")
    console.print(table)

    table = Table(box=box.ASCII, title="connections", title_justify="left")
    for column in ("conn", "peer", "opened", "closed", "end"):
        table.add_column(column)
    rows = list(summary.connections.values())
    for conn in rows[:MAX_CONNECTION_ROWS]:
        table.add_row(str(conn.conn), conn.peer or "-", _at(conn.opened, summary.first_log_time),
                      _at(conn.closed, summary.first_log_time), conn.end or "open")
    if len(rows) > MAX_CONNECTION_ROWS:
        table.add_row("...", f"and {len(rows) - MAX_CONNECTION_ROWS} more (--format json lists every one)", "", "", "")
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
    for problem in summary.problems:
        console.print(f"  problem: {problem}", overflow="fold")
    return "".join(line.rstrip() + "\n" for line in out.getvalue().splitlines())


def _date(log_time: int | None) -> str | None:
    """A log time (ns since 1970) as an ISO 8601 UTC date with milliseconds."""
    if log_time is None:
        return None
    moment = datetime.datetime.fromtimestamp(log_time // 1_000_000_000, tz=datetime.timezone.utc)
    return moment.strftime("%Y-%m-%dT%H:%M:%S") + f".{log_time % 1_000_000_000 // 1_000_000:03d}Z"


def _rate(messages: int, duration_s: float | None) -> float | None:
    return messages / duration_s if duration_s and messages > 1 else None


def _at(log_time: int | None, start: int | None) -> str:
    """When, since the trace's start (+SECONDS s)."""
    if log_time is None:
        return "-"
    return f"+{(log_time - (start or log_time)) / 1e9:.3f} s"


def _keyed(counter: Counter[int | None]) -> dict[str, int]:
    return {_code(key): counter[key] for key in _sorted_keys(counter)}


def _sorted_keys(keys: Any) -> list[int | None]:
    # None (a frame with no integer code) sorts last.
    return sorted(keys, key=lambda key: (key is None, key or 0))


def _code(key: int | None) -> str:
    return "none" if key is None else str(key)


def _opt(value: int | None) -> str:
    return "-" if value is None else str(value)
