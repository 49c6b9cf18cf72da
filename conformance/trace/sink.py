"""What a recorder writes trace records to: the interfaces the MCAP ``TraceWriter`` satisfies.

Three views of one writer, by what the caller needs of it: every recorder writes frames and
connection events (``FrameSink``); a serving loop also flushes on a timer (``LiveTraceSink``);
the simulated ARCS runtime also writes the program's events (``RunTraceSink``). Test doubles
(``arcs.trace.MemoryTrace``) implement the view they stand in for. Pure: no I/O.
"""
from __future__ import annotations

from typing import Protocol


class FrameSink(Protocol):
    """Frames and connection events, written as they happen on the wire."""

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False) -> None: ...

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> None: ...


class LiveTraceSink(FrameSink, Protocol):
    """What a serving loop (vision server, proxy, replay player) writes to and flushes on a timer."""

    def flush(self) -> None: ...


class RunTraceSink(FrameSink, Protocol):
    """What the simulated ARCS runtime writes to: the wire and the program's events."""

    def program_event(self, event: dict, log_time_ns: int) -> None: ...


__all__ = ["FrameSink", "LiveTraceSink", "RunTraceSink"]
