"""Typed protocol events: one frozen dataclass per request and response family, and a NamedTuple
per item a batch carries (a vision point, a waypoint).

The codec builds these from bytes and writes them back; the reference vision system and
the checker consume them. Field names here are the names used by the command layouts in
``catalog.py``. Pure data: no parsing, no I/O. Nothing changes one once made.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple, Union, overload

Pose = tuple[float, ...]
Num = Union[int, float]


# --------------------------------------------------------------------------- requests
@dataclass(frozen=True)
class StartVision:
    """101: run a Mech-Vision project; the robot pose sent depends on ``pose_type``."""
    CMD: ClassVar[int] = 101
    project: int
    expected: int
    pose_type: int
    pose: Pose = (0.0,) * 6


@dataclass(frozen=True)
class GetVisionResult:
    CMD: ClassVar[int] = 102
    project: int


@dataclass(frozen=True)
class SwitchRecipe:
    CMD: ClassVar[int] = 103
    project: int
    recipe: int


@dataclass(frozen=True)
class GetVisionPath:
    CMD: ClassVar[int] = 105
    project: int
    pose_type: int


@dataclass(frozen=True)
class GetVisionDoList:
    """106; ``block_num`` is None in profiles <= 2.0, which send only the project."""
    CMD: ClassVar[int] = 106
    project: int
    block_num: int | None = None


@dataclass(frozen=True)
class GetCustomData:
    CMD: ClassVar[int] = 110
    project: int


@dataclass(frozen=True)
class GetVisionPlanPath:
    CMD: ClassVar[int] = 111
    project: int
    pose_type: int


@dataclass(frozen=True)
class SetBoxSize:
    CMD: ClassVar[int] = 501
    project: int
    length: float
    width: float
    height: float


@dataclass(frozen=True)
class StartViz:
    CMD: ClassVar[int] = 201
    pose_type: int
    pose: Pose = (0.0,) * 6


@dataclass(frozen=True)
class StopViz:
    CMD: ClassVar[int] = 202


@dataclass(frozen=True)
class SetBranch:
    """203: exit ``exit`` (1-based) selects port exit-1 of the Branch-by-Msg step."""
    CMD: ClassVar[int] = 203
    step: int
    exit: int


@dataclass(frozen=True)
class SetIndex:
    """204: ``index`` (1-based) sets the step's current index to index-1."""
    CMD: ClassVar[int] = 204
    step: int
    index: int


@dataclass(frozen=True)
class GetVizPath:
    CMD: ClassVar[int] = 205
    pose_type: int


@dataclass(frozen=True)
class GetVizDoList:
    CMD: ClassVar[int] = 206
    block_num: int | None = None


@dataclass(frozen=True)
class ReadProperty:
    CMD: ClassVar[int] = 207
    config_id: int


@dataclass(frozen=True)
class SetProperty:
    CMD: ClassVar[int] = 208
    config_id: int


@dataclass(frozen=True)
class GetVizPlanData:
    """210; format 1 joints+custom, 2 TCP+custom, 3 joints+plan+custom, 4 TCP+plan+custom."""
    CMD: ClassVar[int] = 210
    format: int


VIZ_PLAN_FORMATS = {1: (True, False), 2: (False, False), 3: (True, True), 4: (False, True)}  # joints?, plan?
JOINT_WAYPOINTS = 1      # wpPoseType of 105 / 111 / 205: 1 joints, 2 TCP


@dataclass(frozen=True)
class GetNotify:
    """601; extra request fields are ignored (protocol.md §4 decision)."""
    CMD: ClassVar[int] = 601
    ignored: tuple[str, ...] = ()


@dataclass(frozen=True)
class AutoCalibrate:
    CMD: ClassVar[int] = 701
    calib_status: int
    flange: Pose
    joints: Pose


@dataclass(frozen=True)
class GetSystemStatus:
    CMD: ClassVar[int] = 901


@dataclass(frozen=True)
class OtherRequest:
    """A catalogued command whose layout is not modelled (100, 104, 200, 502-507)."""
    cmd: int
    fields: tuple[str, ...] = ()


Request = Union[
    StartVision, GetVisionResult, SwitchRecipe, GetVisionPath, GetVisionDoList, GetCustomData,
    GetVisionPlanPath, SetBoxSize, StartViz, StopViz, SetBranch, SetIndex, GetVizPath, GetVizDoList,
    ReadProperty, SetProperty, GetVizPlanData, GetNotify, AutoCalibrate, GetSystemStatus, OtherRequest,
]

# The requests addressed to one Mech-Vision project: each one's first field is its project ID.
ProjectRequest = Union[StartVision, GetVisionResult, SwitchRecipe, GetVisionPath, GetVisionDoList, GetCustomData,
                       GetVisionPlanPath, SetBoxSize]
# The same classes as a tuple: mypy narrows isinstance() only on one written out
# (tests/protocol/test_catalog.py holds the two equal).
PROJECT_REQUESTS = (StartVision, GetVisionResult, SwitchRecipe, GetVisionPath, GetVisionDoList, GetCustomData,
                    GetVisionPlanPath, SetBoxSize)


def project_of(request: Request | None) -> int:
    """The project ID of a Mech-Vision project request (101-111, 501). For a reader that chose the
    request by its command code: the codec builds each code's own class, so another is a bug."""
    if not isinstance(request, PROJECT_REQUESTS):
        raise TypeError(f"not a Mech-Vision project request: {request!r}")
    return request.project



# -------------------------------------------------------------------------- responses
@dataclass(frozen=True)
class Ack:
    """A success response that carries only its status (101, 103, 501, 201-204, 208)."""
    cmd: int
    status: int


@dataclass(frozen=True)
class ErrorReply:
    """``<cmd>,<code>``; ``extra`` holds any fields a non-conforming peer added (STS-003)."""
    cmd: int
    status: int
    extra: tuple[str, ...] = ()


# The items of a batch are NamedTuples, not frozen dataclasses: a reply carries up to hundreds of
# them, and a NamedTuple is made in a quarter of the time (a frozen dataclass's __init__ sets each
# field through object.__setattr__); it is as immutable, and compares and hashes by value too.
class VisionPoint(NamedTuple):
    """One vision point: pose (mm, deg), label, and the 8th value (speed <= 2.0, a number such as
    ``12.5``; tool ID >= 2.1, an integer)."""
    pose: Pose
    label: int
    eighth: Num


@dataclass(frozen=True)
class VisionPoints:
    """102: a batch of vision points."""
    CMD: ClassVar[int] = 102
    all_sent: int
    points: tuple[VisionPoint, ...]
    reserved: int = 0


class Waypoint(NamedTuple):
    """One 105 / 205 waypoint; ``eighth`` as in :class:`VisionPoint`."""
    pose: Pose
    label: int
    eighth: Num


@dataclass(frozen=True)
class PathBatch:
    """105 / 205: a batch of waypoints with the Vision Move position (0 = none)."""
    cmd: int
    all_sent: int
    vision_move_pos: int
    waypoints: tuple[Waypoint, ...]


@dataclass(frozen=True)
class CustomPoint:
    """110: one vision point with its custom data (one point per reply)."""
    CMD: ClassVar[int] = 110
    all_sent: int
    pose: Pose
    label: int
    custom: tuple[Num, ...] = ()


@dataclass(frozen=True)
class PlanWaypoint:
    """111 / 210: one waypoint per reply; plan/custom data only on the Vision Move waypoint.

    ``plan`` is None when the waypoint carries none (not Vision Move, or 210 formats 1/2).
    """
    cmd: int
    all_sent: int
    is_vision_move: int
    pose: Pose
    move_type: int
    tool_id: int
    speed: Num                       # percent, a number (``12.5``)
    plan: tuple[Num, ...] | None = None
    custom: tuple[Num, ...] = ()


@dataclass(frozen=True)
class DoList:
    """106 / 206: DO entries (64 on a conforming wire; the codec keeps whatever arrived)."""
    cmd: int
    entries: tuple[int, ...]


@dataclass(frozen=True)
class PropertyValue:
    """207: the value of a step property, a number (an int when the text has no decimal point, else
    a float), as Mech-Mind's own robot libraries return it."""
    CMD: ClassVar[int] = 207
    value: Num


@dataclass(frozen=True)
class NotifyMessage:
    """601: no status field; 0 when no message is pending."""
    CMD: ClassVar[int] = 601
    message: int


@dataclass(frozen=True)
class CalibrationStep:
    """701: calib_state 0 = move to the next point, 1 = finished."""
    CMD: ClassVar[int] = 701
    calib_state: int
    flange: Pose
    joints: Pose


@dataclass(frozen=True)
class SystemStatus:
    """901: ``901,1101`` (<= 1.8) or ``901,9100,visionOpen,vizOpen,camerasOk`` (>= 2.1)."""
    CMD: ClassVar[int] = 901
    status: int
    vision_open: int | None = None
    viz_open: int | None = None
    cameras_ok: int | None = None


@dataclass(frozen=True)
class OtherResponse:
    cmd: int
    fields: tuple[str, ...] = field(default_factory=tuple)


Response = Union[
    Ack, ErrorReply, VisionPoints, PathBatch, CustomPoint, PlanWaypoint, DoList, PropertyValue,
    NotifyMessage, CalibrationStep, SystemStatus, OtherResponse,
]


def field_names(value: object) -> tuple[str, ...] | None:
    """The fields of a message, of a message class or of an item of a batch (a NamedTuple), in
    layout order; None for any other value (a pose, a number)."""
    cls = value if isinstance(value, type) else type(value)
    if issubclass(cls, tuple):
        return getattr(cls, "_fields", None)      # an item (a pose is a plain tuple: None)
    if dataclasses.is_dataclass(cls):
        return tuple(f.name for f in dataclasses.fields(cls))
    return None


def command_of(message: Request | Response) -> int:
    """The command code of any request or response: its class's ``CMD``, or its ``cmd`` field for the
    classes one family of commands shares (a class has one or the other, never both). The class is
    asked first: one lookup instead of two for most messages (the checker asks several times per frame)."""
    cmd = getattr(type(message), "CMD", None)
    if cmd is None:
        cmd = message.cmd  # type: ignore[union-attr]  # a class without CMD has cmd (the docstring)
    return int(cmd)


# The replies that carry fetched points / waypoints: the success reply of every fetch command
# (catalog.FETCH_COMMANDS), each with its all-sent flag. The tuple for isinstance (tests/protocol/
# test_catalog.py holds the two equal).
FetchResult = Union[VisionPoints, PathBatch, CustomPoint, PlanWaypoint]
FETCH_RESULTS = (VisionPoints, PathBatch, CustomPoint, PlanWaypoint)


@overload
def items_in(response: FetchResult) -> int: ...
@overload
def items_in(response: Response) -> int | None: ...
def items_in(response: Response) -> int | None:
    """How many points / waypoints a fetch reply carries (one for the one-per-reply 110 / 111 /
    210); None for a reply that is not a fetch result."""
    if isinstance(response, VisionPoints):
        return len(response.points)
    if isinstance(response, PathBatch):
        return len(response.waypoints)
    if isinstance(response, (CustomPoint, PlanWaypoint)):
        return 1
    return None


def viz_plan_format(request: Request | None) -> tuple[bool, bool] | None:
    """(joints?, plan data?) of the 210 format ``request`` asks for (VIZ_PLAN_FORMATS); None for
    any other request and for a format outside 1-4 (IDX-009's), whose reply is read by its shape."""
    return VIZ_PLAN_FORMATS.get(request.format) if isinstance(request, GetVizPlanData) else None


def waypoints_are_joints(request: Request | None) -> bool:
    """Whether the waypoints a path or plan request asked for are joint values (deg) rather than
    TCP poses (mm, deg): wpPoseType 1 of 105 / 111 / 205, formats 1 and 3 of 210."""
    if isinstance(request, GetVizPlanData):
        shape = viz_plan_format(request)
        return shape is not None and shape[0]
    if isinstance(request, (GetVisionPath, GetVisionPlanPath, GetVizPath)):
        return request.pose_type == JOINT_WAYPOINTS
    return False
