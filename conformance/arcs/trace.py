"""Trace sinks of the simulated ARCS runtime: in memory, a fan-out, and the viewing channels.

Tests and callers that want the records without an MCAP file use MemoryTrace; the MCAP
TraceWriter satisfies the same interface. ViewChannels derives the Foxglove-native topics
(``/arcs/log``, ``/arcs/tcp_pose``, ``/mm/targets``) from the program events as they pass, for
every trace the runtime writes. Nothing here touches files or sockets.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from ..check.observed_program import FETCH_FUNCTIONS, JOINT_READERS, STORE_READERS, resolve
from ..trace.format import TOPIC_LOG, TOPIC_TARGETS, TOPIC_TCP_POSE
from ..trace import views
from .sockets import TraceSink


@dataclass(frozen=True)
class TraceRecord:
    """One record in causal order: kind is ``frame``, ``connection`` or ``event`` (in ``records``),
    or ``view`` (in ``viewed``, apart: readers of ``records`` see the three kinds of the wire and
    the program only, as before the viewing channels existed)."""

    kind: str
    log_time_ns: int
    conn: int | None = None
    direction: str | None = None
    data: bytes | None = None
    event: str | None = None
    peer: str | None = None
    program_event: dict[str, Any] | None = None
    partial: bool = False
    topic: str | None = None            # a ``view`` record's channel and Foxglove message
    message: dict[str, Any] | None = None
    after: int = 0                      # a ``view`` record: how many ``records`` preceded it


@dataclass
class MemoryTrace:
    records: list[TraceRecord] = field(default_factory=list)
    viewed: list[TraceRecord] = field(default_factory=list)

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False) -> None:
        self.records.append(TraceRecord("frame", log_time_ns, conn=conn, direction=direction, data=data,
                                        partial=partial))

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> None:
        self.records.append(TraceRecord("connection", log_time_ns, conn=conn, event=event, peer=peer))

    def program_event(self, event: dict, log_time_ns: int) -> None:
        self.records.append(TraceRecord("event", log_time_ns, program_event=event))

    def view(self, topic: str, message: dict, log_time_ns: int) -> None:
        self.viewed.append(TraceRecord("view", log_time_ns, topic=topic, message=message, after=len(self.records)))

    # -- views for tests and reports -----------------------------------------------------------
    def frames(self, direction: str | None = None) -> list[bytes]:
        return [r.data for r in self.records
                if r.kind == "frame" and (direction is None or r.direction == direction) and r.data is not None]

    def events(self, kind: str | None = None) -> list[dict[str, Any]]:
        return [r.program_event for r in self.records
                if r.kind == "event" and r.program_event is not None
                and (kind is None or r.program_event.get("kind") == kind)]

    def views(self, topic: str) -> list[dict[str, Any]]:
        return [r.message for r in self.viewed if r.topic == topic and r.message is not None]


@dataclass
class FanOut:
    """Write every record to each sink in order (e.g. the MCAP writer and a MemoryTrace)."""

    sinks: list[TraceSink]

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False) -> None:
        for sink in self.sinks:
            sink.frame(conn, direction, data, log_time_ns, partial=partial)

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> None:
        for sink in self.sinks:
            sink.connection(conn, event, peer, log_time_ns)

    def program_event(self, event: dict, log_time_ns: int) -> None:
        for sink in self.sinks:
            sink.program_event(event, log_time_ns)

    def view(self, topic: str, message: dict, log_time_ns: int) -> None:
        for sink in self.sinks:
            write_view(sink, topic, message, log_time_ns)


def write_view(sink: Any, topic: str, message: dict, log_time_ns: int) -> None:
    """Pass a viewing-channel message on to a sink that takes them (a bare TraceSink may not)."""
    view = getattr(sink, "view", None)
    if view is not None:
        view(topic, message, log_time_ns)


# Which argument of a fetch (after the dispatcher's option) is its waypoints' pose type.
POSE_TYPE_ARG = {"mm_get_vis_path": 1, "mm_get_plan_data": 1, "mm_get_viz_data": 0}
# Log levels of the program's own lines: textmsg is information, a popup asks for attention.
LOG_LEVEL_BY_CALL = {"textmsg": "INFO", "popup": "WARNING"}


@dataclass
class ViewChannels:
    """Passes every record on to ``inner`` and, after each program event, writes what Foxglove
    shows of it: a ``log`` event (or a halt) as a foxglove.Log on /arcs/log; a ``motion`` as
    the TCP pose it ends at on /arcs/tcp_pose (``tcp_after_motion``: ARCS pose, m / rad); each
    Cartesian pose the program read from the store on /mm/targets, the poses read since the
    last fetch in one foxglove.PosesInFrame (the panel shows the latest, so the whole result)."""

    inner: Any
    tcp_after_motion: Callable[[], Sequence[float]]
    program: str = ""
    euler: str = "sxyz"
    _targets: list[dict[str, Any]] = field(default_factory=list, init=False)
    _store_is_joints: bool = field(default=False, init=False)

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False) -> None:
        self.inner.frame(conn, direction, data, log_time_ns, partial=partial)

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> None:
        self.inner.connection(conn, event, peer, log_time_ns)

    def program_event(self, event: dict, log_time_ns: int) -> None:
        self.inner.program_event(event, log_time_ns)   # the event first: file order is causal order
        kind = event.get("kind")
        if kind == "log":
            args = event.get("args") or [""]
            self._view(TOPIC_LOG, views.log_message(
                str(args[0]), log_time_ns, level=LOG_LEVEL_BY_CALL.get(event.get("name"), "INFO"),
                name=str(event.get("name")), file=self.program), log_time_ns)
        elif kind == "halt":
            self._view(TOPIC_LOG, views.log_message("the program halted (sched.halt)", log_time_ns,
                                                    level="ERROR", name="halt", file=self.program), log_time_ns)
        elif kind == "motion":
            pose = views.arcs_pose(self.tcp_after_motion())
            self._view(TOPIC_TCP_POSE, views.pose_in_frame(pose, log_time_ns), log_time_ns)
        elif kind == "call":
            self._call(event, log_time_ns)

    def _call(self, event: dict, log_time_ns: int) -> None:
        call = resolve(str(event.get("name")), list(event.get("args") or []), event.get("result"),
                       event.get("g_mm_status"), event.get("error"))
        if call.name in FETCH_FUNCTIONS:
            # A fetch empties the store; path and plan fetches name their waypoints' pose type,
            # joints for 1 and 3 (105/111/205 type 1, 210 formats 1 and 3), TCP poses otherwise.
            index = POSE_TYPE_ARG.get(call.name)
            pose_type = call.args[index] if index is not None and len(call.args) > index else None
            self._targets = []
            self._store_is_joints = pose_type in (1, 3)
        elif call.name in STORE_READERS and call.name not in JOINT_READERS and not self._store_is_joints:
            if call.result and views.is_pose(call.result[0]):
                self._targets.append(views.mech_mind_pose(call.result[0], self.euler))
                self._view(TOPIC_TARGETS, views.poses_in_frame(self._targets, log_time_ns), log_time_ns)

    def _view(self, topic: str, message: dict, log_time_ns: int) -> None:
        write_view(self.inner, topic, message, log_time_ns)
