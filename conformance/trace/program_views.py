"""The viewing channels of a trace written from a robot program's events (docs/traces.md).

``ViewChannels`` wraps a trace writer: it passes every record on and, after each program event,
writes what Foxglove shows of it on ``/arcs/log``, ``/arcs/tcp_pose`` and ``/mm/targets`` (the
messages are built by ``views``). The runtime's caller wraps its writer in it (``arcsmm run``),
so every trace the simulated runtime writes carries them. No I/O of its own.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from ..protocol.library_calls import FETCH_FUNCTIONS, JOINT_READERS, STORE_READERS, resolve
from . import views
from .format import TOPIC_LOG, TOPIC_TARGETS, TOPIC_TCP_POSE

# Which argument of a fetch (after the dispatcher's option) is its waypoints' pose type.
POSE_TYPE_ARG = {"mm_get_vis_path": 1, "mm_get_plan_data": 1, "mm_get_viz_data": 0}
# Log levels of the program's own lines: textmsg is information, a popup asks for attention.
LOG_LEVEL_BY_CALL = {"textmsg": "INFO", "popup": "WARNING"}


@dataclass
class ViewChannels:
    """Passes every record on to ``inner`` and, after each program event, writes what Foxglove
    shows of it: a ``log`` event (or a halt) as a foxglove.Log on /arcs/log; a ``motion`` as
    the TCP pose it ends at on /arcs/tcp_pose (``tcp_after_motion()``: ARCS pose, m / rad); each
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
            call = event.get("name")
            level = LOG_LEVEL_BY_CALL.get(call, "INFO") if isinstance(call, str) else "INFO"
            self._view(TOPIC_LOG, views.log_message(
                str(args[0]), log_time_ns, level=level,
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
        self.inner.view(topic, message, log_time_ns)
