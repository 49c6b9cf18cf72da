"""An in-memory trace sink for the simulated ARCS runtime, and a fan-out to several sinks.

Tests and callers that want the records without an MCAP file use MemoryTrace; the MCAP
TraceWriter satisfies the same three-method interface. Nothing here touches files or sockets.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .sockets import RunTraceSink


@dataclass(frozen=True)
class MemoryRecord:
    """One record in causal order: kind is ``frame``, ``connection`` or ``event``."""

    kind: str
    log_time_ns: int
    conn: int | None = None
    direction: str | None = None
    data: bytes | None = None
    event: str | None = None
    peer: str | None = None
    program_event: dict[str, Any] | None = None
    partial: bool = False


@dataclass
class MemoryTrace:
    records: list[MemoryRecord] = field(default_factory=list)

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False) -> None:
        self.records.append(MemoryRecord("frame", log_time_ns, conn=conn, direction=direction, data=data,
                                        partial=partial))

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> None:
        self.records.append(MemoryRecord("connection", log_time_ns, conn=conn, event=event, peer=peer))

    def program_event(self, event: dict, log_time_ns: int) -> None:
        self.records.append(MemoryRecord("event", log_time_ns, program_event=event))

    # -- views for tests and reports -----------------------------------------------------------
    def frames(self, direction: str | None = None) -> list[bytes]:
        return [r.data for r in self.records
                if r.kind == "frame" and (direction is None or r.direction == direction) and r.data is not None]

    def events(self, kind: str | None = None) -> list[dict[str, Any]]:
        return [r.program_event for r in self.records
                if r.kind == "event" and r.program_event is not None
                and (kind is None or r.program_event.get("kind") == kind)]


@dataclass
class FanOut:
    """Write every record to each sink in order (e.g. the MCAP writer and a MemoryTrace)."""

    sinks: list[RunTraceSink]

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False) -> None:
        for sink in self.sinks:
            sink.frame(conn, direction, data, log_time_ns, partial=partial)

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> None:
        for sink in self.sinks:
            sink.connection(conn, event, peer, log_time_ns)

    def program_event(self, event: dict, log_time_ns: int) -> None:
        for sink in self.sinks:
            sink.program_event(event, log_time_ns)
