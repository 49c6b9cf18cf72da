"""A trace read as a replay script: its connections in file order, each a list of recorded exchanges.

Both replay directions start here (``--against`` plays the requests, ``--serve`` the responses).
It pairs requests with responses per connection exactly as the recording has them and judges
nothing; a truncated trace yields what was salvaged, flagged ``truncated``. Never writes.
"""
from __future__ import annotations

import os
from collections import deque
from dataclasses import dataclass, field

from ..trace.format import ATTACHMENT_SCENE, TraceMetadata
from ..trace.reader import open_trace
from ..trace.records import ConnectionRecord, FrameRecord, TraceProblem


@dataclass
class RecordedExchange:
    """One recorded request and the response it got (None: none was recorded before the close)."""
    request: bytes
    request_time: int
    partial: bool = False                 # cut off by a connection close: no terminator
    response: bytes | None = None
    response_time: int | None = None


@dataclass
class RecordedConnection:
    conn: int
    first_time: int                       # log time of its first record (open event or frame)
    exchanges: list[RecordedExchange] = field(default_factory=list)
    end_time: int | None = None           # log time of its close / reset (None: the trace ended first)


@dataclass
class ReplayScript:
    path: str
    metadata: TraceMetadata
    connections: list[RecordedConnection]
    scene_json: bytes | None
    truncated: bool
    problems: list[TraceProblem]          # what is wrong with the recording (TRC-001)

    @property
    def profile(self) -> str:
        return self.metadata.interface_version

    @property
    def exchanges(self) -> int:
        return sum(len(c.exchanges) for c in self.connections)


def load_script(path: str | os.PathLike[str]) -> ReplayScript:
    """Read ``path`` into a script. Raises ``TraceRefused`` (TRC-001) for what is not a trace.

    Connections are ordered by their first record in the file (file order is causal order,
    trace-format.md); a response pairs with the oldest unanswered request of its connection."""
    trace = open_trace(path)
    conns: dict[int, RecordedConnection] = {}
    pending: dict[int, deque[RecordedExchange]] = {}

    def connection(conn: int, log_time: int) -> RecordedConnection:
        if conn not in conns:
            conns[conn] = RecordedConnection(conn, log_time)
            pending[conn] = deque()
        return conns[conn]

    for record in trace.records():
        if isinstance(record, FrameRecord):
            rc = connection(record.conn, record.log_time)
            if record.direction == "request":
                ex = RecordedExchange(record.data, record.log_time, record.partial)
                rc.exchanges.append(ex)
                if not record.partial:
                    pending[record.conn].append(ex)
            elif pending[record.conn]:
                ex = pending[record.conn].popleft()
                ex.response, ex.response_time = record.data, record.log_time
            # a response that answered no request stays out of the script
        elif isinstance(record, ConnectionRecord):
            rc = connection(record.conn, record.log_time)
            if record.event != "open":
                rc.end_time = record.log_time
    scene = trace.attachment(ATTACHMENT_SCENE)
    problems = list(trace.problems)
    # dict order is insertion order: the order of each connection's first record in the file
    return ReplayScript(os.fspath(path), trace.metadata, list(conns.values()), scene.data if scene else None,
                        trace.truncated, problems)
