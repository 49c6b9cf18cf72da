"""The records of a trace (spec/trace-format.md), one per message: what the checker judges.

Plain values with no I/O, frozen but for ``FrameRecord`` (see there): ``trace.reader`` makes them
from an MCAP file, ``FrameRecord.of`` makes one from bytes that were never written (tests, the
certification judges). Nothing changes a record once made.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Union

from .format import DIRECTION_TOPIC
from ..protocol.codec import frame_annotation


@dataclass(frozen=True)
class TraceProblem:
    """A structural problem for a TRC-001 finding: a missing or malformed schema/channel/message."""

    rule: str
    message: str
    channel: str | None = None
    sequence: int | None = None
    log_time: int | None = None


@dataclass(frozen=True, slots=True)
class FrameRecord:
    """One frame as the trace holds it; nothing changes a record once made (frozen, as every other
    record is: an assignment raises, and a frame hashes). A frozen dataclass costs about 1.5 µs more
    to build, a few per cent of checking a frame: a verdict's inputs that cannot change are worth it."""
    conn: int
    direction: str  # "request" | "response"
    channel: str
    sequence: int
    log_time: int
    text: str | None  # None when the frame was stored as b64 (not ASCII)
    data: bytes
    partial: bool
    cmd: int | None
    status: int | None
    raw: dict[str, Any] = field(compare=False)   # the message as decoded: not part of equality or hash
    publish_time: int = 0

    @classmethod
    def of(cls, conn: int, direction: str, sequence: int, log_time: int, data: bytes,
           partial: bool = False) -> "FrameRecord":
        """The record a trace would hold for these bytes (its channel and annotations derived),
        for feeding the checker a conversation that was never written to a file."""
        cmd, status = frame_annotation(data, direction)
        return cls(conn, direction, DIRECTION_TOPIC[direction], sequence, log_time, data.decode("latin-1"), data,
                   partial, cmd, status, {})


@dataclass(frozen=True, slots=True)
class ConnectionRecord:
    conn: int
    event: str  # "open" | "close" | "reset"
    peer: str
    channel: str
    sequence: int
    log_time: int
    raw: dict[str, Any] = field(compare=False)   # the message as decoded: not part of equality or hash


@dataclass(frozen=True, slots=True)
class ProgramEventRecord:
    conn: int | None
    kind: str
    name: str
    args: list[Any]
    result: Any
    g_mm_status: int | None
    error: str | None
    channel: str
    sequence: int
    log_time: int
    raw: dict[str, Any] = field(compare=False)   # the message as decoded: not part of equality or hash


@dataclass(frozen=True, slots=True)
class FindingRecord:
    level: int
    message: str
    name: str
    file: str
    line: int
    timestamp_ns: int
    channel: str
    sequence: int
    log_time: int
    raw: dict[str, Any] = field(compare=False)   # the message as decoded: not part of equality or hash


TraceRecord = Union[FrameRecord, ConnectionRecord, ProgramEventRecord, FindingRecord]


@dataclass(frozen=True, slots=True)
class ViewRecord:
    """A message on a viewing channel (``/arcs/log``, ``/arcs/tcp_pose``, ``/mm/targets``): there for
    Foxglove, never judged, and read only when asked for (``check --annotate`` copies them)."""
    topic: str
    message: dict[str, Any]
    sequence: int
    log_time: int


@dataclass(frozen=True)
class AttachmentRecord:
    name: str
    media_type: str
    log_time: int
    create_time: int
    data: bytes
    damaged: bool = False     # its CRC does not match its data (a TRC-001 problem): never used
