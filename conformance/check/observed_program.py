"""The robot program as the checker observes it: its mm_* calls, the store, state reads, motions.

Fed with program events (``/arcs/event``) and with the exchanges the library made between two
call events; the program-event rules (STS-007/008, IDX-006/011, VAL-003/004) read it. It judges
nothing. Bounded: the store holds one fetch (at most the library's reply cap of points).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

from ..protocol import catalog as cat
from ..protocol import messages as m
from ..protocol.library_calls import FETCH_FUNCTIONS, JOINT_READERS, STORE_READERS, Call

START_CALLS = frozenset({"mm_start_vision", "mm_start_viz"})   # the calls that send 101 / 201
MAX_STORE = cat.BATCH_FETCH_CAP * cat.MAX_PER_REPLY_LIMIT     # the most one fetch can deliver


class ReadPoint(NamedTuple):
    """The point a store reader returned (VAL-004, STS-008)."""
    pose: tuple[float, ...]
    joints: bool                         # joint values (deg, a joint reader) rather than a TCP pose (mm, deg)


def _poses(response: m.Response) -> list[tuple[float, ...]]:
    """The poses a fetch reply adds to the library's store, in order (IDX-006 compares them)."""
    if isinstance(response, m.VisionPoints):
        return [p.pose for p in response.points]
    if isinstance(response, m.PathBatch):
        return [w.pose for w in response.waypoints]
    if isinstance(response, (m.CustomPoint, m.PlanWaypoint)):
        return [response.pose]
    return []


@dataclass
class ObservedProgram:
    # since the last call event (set afresh, here and at each call event, by _since_call)
    last_status: int | None = field(init=False)      # last reply status (601 excluded)
    fetch_points: list[tuple[float, ...]] = field(init=False)
    fetch_last_all_sent: int | None = field(init=False)
    fetch_error: bool = field(init=False)
    # program state
    status: int | None = None               # g_mm_status after the last call event
    store: list[tuple[float, ...]] = field(default_factory=list)
    fetched: bool = False                    # a fetch call has been seen
    store_failed: bool = False               # the last fetch failed (STS-008)
    last_joints: tuple[float, ...] | None = None      # getJointPositions (rad)
    last_tool_pose: tuple[float, ...] | None = None   # getToolPose (m, rad)
    pending_start: tuple[int, tuple[float, ...]] | None = None   # VAL-003: predefined joints sent
    point: ReadPoint | None = None         # the last point a store reader returned (VAL-004)
    stale_point: ReadPoint | None = None   # a point from before a failed fetch (STS-008)
    motion: tuple[str, list[Any], Any] | None = None   # the last motion since that point (name, args, record)

    def __post_init__(self) -> None:
        self._since_call()

    def _since_call(self) -> None:
        """Nothing exchanged since the last call event (or the trace's start)."""
        self.last_status = None
        self.fetch_points = []
        self.fetch_last_all_sent = None
        self.fetch_error = False

    def stored_position(self, index: Any) -> int | None:
        """The 1-based position a store read of ``index`` selects: a whole number within
        1..pose_num, else None. A Lua float with an integral value is that integer (Lua 5.3+ keys
        ``t[2.0]`` as ``t[2]``), and an event records a Lua float as a JSON float."""
        if isinstance(index, bool) or not isinstance(index, (int, float)):
            return None
        if isinstance(index, float):
            if not index.is_integer():
                return None
            index = int(index)
        return index if 1 <= index <= len(self.store) else None

    def note_exchange(self, request: m.Request, response: m.Response, status: int | None) -> None:
        """A request the library sent and the reply it got (between two call events)."""
        cmd = m.command_of(request)
        if cmd != 601:
            self.last_status = status
        if cmd in cat.FETCH_COMMANDS:
            if isinstance(response, m.ErrorReply):
                self.fetch_error = True
                self.fetch_points = []
            else:
                if self.fetch_last_all_sent == 1 or self.fetch_error:
                    self.fetch_points = []   # a new fetch without a call event between
                self.fetch_error = False
                assert isinstance(response, m.FETCH_RESULTS)   # a fetch's success reply (the codec's class)
                self.fetch_last_all_sent = response.all_sent
                self.fetch_points.extend(_poses(response)[:MAX_STORE - len(self.fetch_points)])
        if isinstance(request, m.StartVision) and request.pose_type == 3 or \
                isinstance(request, m.StartViz) and request.pose_type == 2:
            self.pending_start = (cmd, tuple(request.pose))

    def note_event(self, rec: Any, call: Call | None) -> None:
        """``call``: the resolved mm_* call of a ``call`` event (see :func:`resolve`), else None."""
        if call is not None:
            self._call(call)
        elif rec.kind == "state":
            values = _six(rec.result)
            if values is not None and rec.name == "getJointPositions":
                self.last_joints = values
            elif values is not None and rec.name == "getToolPose":
                self.last_tool_pose = values
        elif rec.kind == "motion":
            if self.point is not None or self.stale_point is not None:
                self.motion = (rec.name, list(rec.args), rec)
        elif rec.kind == "io" and _switches_on(rec.args):
            self.point = None
            self.motion = None

    def _call(self, call: Call) -> None:
        if call.name in FETCH_FUNCTIONS:
            self.fetched = True
            ok = call.error is None and not self.fetch_error and self.fetch_last_all_sent == 1
            if ok:
                self.store = self.fetch_points
                self.store_failed = False
                self.stale_point = None
            else:
                self.store = []
                self.store_failed = True
                if self.point is not None:
                    self.stale_point = self.point
                self.point = None
        elif call.name in STORE_READERS and not call.unknown_option:
            pose = _six(call.result[0]) if call.result else None
            if pose is not None:
                joints = call.name in JOINT_READERS
                self.point = ReadPoint(pose, joints)
                self.motion = None
        if call.name in START_CALLS:
            self.pending_start = None
        self.status = call.g_mm_status
        self._since_call()


def _six(value: Any) -> tuple[float, ...] | None:
    if isinstance(value, list) and len(value) >= 1 and isinstance(value[0], list):
        value = value[0]     # a reader returning (pose, ...) as a list of results
    if isinstance(value, (list, tuple)) and len(value) == 6 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        return tuple(float(v) for v in value)
    return None


def _switches_on(args: list[Any]) -> bool:
    """An IO event that switches an output on (the gripper, VAL-004): last argument truthy."""
    if not args:
        return False
    value = args[-1]
    return value is True or (isinstance(value, (int, float)) and not isinstance(value, bool) and value != 0)


POSITION_TOLERANCE_MM = 0.001        # VAL-004
ANGLE_TOLERANCE_DEG = 0.0001


def motion_difference(point: ReadPoint, name: str, args: list[Any]) -> str:
    """How a motion's target (m / rad) differs from ``point``, in the point's units (mm / deg):
    ``x off by 5.000 mm, rz off by 0.500 deg`` (only the values beyond the tolerances)."""
    import math

    target = _six(args[0]) if args else None
    if target is None:
        return "no target to compare"
    # (name, unit, tolerance, the target's value in the point's unit) of each axis
    if point.joints:
        axes = [(f"j{i}", "deg", ANGLE_TOLERANCE_DEG, math.degrees(v)) for i, v in enumerate(target, 1)]
    else:
        axes = [(n, "mm", POSITION_TOLERANCE_MM, v * 1000.0) for n, v in zip(("x", "y", "z"), target)] + \
            [(n, "deg", ANGLE_TOLERANCE_DEG, math.degrees(v)) for n, v in zip(("rx", "ry", "rz"), target[3:])]
    got = [g for _, _, _, g in axes]
    off = [f"{n} off by {g - p:+.3f} {u}" for (n, u, t, g), p in zip(axes, point.pose) if abs(g - p) > t]
    shown = ", ".join(f"{g:.3f}" for g in got)
    return f"{name} to [{shown}] ({'mm, deg' if not point.joints else 'deg'}): " + (", ".join(off) or
                                                                                   "the orientation differs")


def motion_matches(point: ReadPoint, name: str, args: list[Any]) -> bool | None:
    """Whether a motion (ARCS units, m / rad) goes to ``point`` (mm / deg); None when the two
    cannot be compared without kinematics (a joint move to a TCP pose, or the reverse)."""
    import math

    from ..protocol.poses import rotation_angle_deg  # lazy: poses loads scipy, needed only for a pose

    target = _six(args[0]) if args else None
    if target is None:
        return None
    if point.joints and name == "moveJoint":
        return all(abs(math.degrees(t) - p) <= ANGLE_TOLERANCE_DEG for t, p in zip(target, point.pose))
    if not point.joints and name in ("moveLine", "moveCircle"):
        position_ok = all(abs(t * 1000.0 - p) <= POSITION_TOLERANCE_MM for t, p in zip(target[:3], point.pose))
        angle = rotation_angle_deg([math.degrees(v) for v in target[3:]], point.pose[3:], "sxyz")
        return position_ok and angle <= ANGLE_TOLERANCE_DEG
    return None
