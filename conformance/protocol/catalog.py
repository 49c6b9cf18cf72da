"""The command catalogue of protocol.md §4 and the profiles of §7, as data.

Every command's request and response layout is declared here once, in a small layout
language (fields, vectors, counted items, conditional parts); the codec interprets it to
parse and to format, the checker to judge field counts, the docs to print tables. Success
codes, fetch families, batching and per-profile differences live here too. No I/O.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Literal, Union

from . import messages as m

Kind = Literal["int", "float", "num", "text", "raw"]   # raw: any text, even empty

DEFAULT_PROFILE = "2.2"
DEFAULT_MAX_PER_REPLY = 20
MAX_PER_REPLY_LIMIT = 30
MAX_LINE_BYTES = 4096          # request line without its \r (protocol.md §1 decision)
BATCH_FETCH_CAP = 50           # replies per fetch for 102 / 105 / 205 (protocol.md §8)
SINGLE_FETCH_CAP = 1000        # replies per fetch for 110 / 111 / 210
PLAN_DATA_LEN = 21
DO_LIST_LEN = 64


# ------------------------------------------------------------------------------ profiles
@dataclass(frozen=True)
class Profile:
    name: str
    eighth: Literal["speed", "tool_id"]          # the last per-point value of 102/105/205
    vision_pose_types: frozenset[int]            # 101 pose types
    viz_pose_types: frozenset[int]               # 201 pose types
    current_position_len: int                    # values sent with 101 pose type 1
    do_list_block: bool                          # 106 / 206 carry blockNum
    system_status_code: int                      # 901 success code
    commands: frozenset[int]

    def defines(self, cmd: int) -> bool:
        return cmd in self.commands


_CORE = frozenset({101, 102, 103, 105, 106, 110, 111, 501, 201, 202, 203, 204, 205, 206, 207, 208,
                   210, 601, 701, 901})
_ONE_SHOT_2X = frozenset({100, 104, 200, 503, 504, 505, 506, 507})

PROFILES: dict[str, Profile] = {
    # 1.6: pose type 1 sends six current joints only; the command set of 1.8 [decision].
    "1.6": Profile(name="1.6", eighth="speed",
                   vision_pose_types=frozenset({0, 1, 2}), viz_pose_types=frozenset({0, 1, 2}),
                   current_position_len=6, do_list_block=False, system_status_code=1101,
                   commands=_CORE | {502}),
    "1.8": Profile(name="1.8", eighth="speed",
                   vision_pose_types=frozenset({0, 1, 2, 3}), viz_pose_types=frozenset({0, 1, 2}),
                   current_position_len=12, do_list_block=False, system_status_code=1101,
                   commands=_CORE | {502}),
    "2.1": Profile(name="2.1", eighth="tool_id",
                   vision_pose_types=frozenset({0, 1, 2, 3}), viz_pose_types=frozenset({0, 1, 2}),
                   current_position_len=12, do_list_block=True, system_status_code=9100,
                   commands=_CORE | _ONE_SHOT_2X),
    "2.2": Profile(name="2.2", eighth="tool_id",
                   vision_pose_types=frozenset({0, 1, 2, 3}), viz_pose_types=frozenset({0, 1, 2}),
                   current_position_len=12, do_list_block=True, system_status_code=9100,
                   commands=_CORE | _ONE_SHOT_2X),
}


def get_profile(name: str | Profile | None) -> Profile:
    if isinstance(name, Profile):
        return name
    key = DEFAULT_PROFILE if name is None else str(name)
    try:
        return PROFILES[key]
    except KeyError:
        raise ValueError(f"unknown profile {key!r} (known: {', '.join(PROFILES)})") from None


# ------------------------------------------------------------------------ layout language
@dataclass(slots=True)
class LayoutContext:
    """What a layout may depend on besides its own earlier fields. Not frozen: the reader makes
    one per condition it tests (a frozen dataclass costs twice as much to make), and no layout
    changes one."""
    profile: Profile
    request: Any = None              # the request a response answers, when known
    status: int | None = None        # the response's status field
    remaining: int | None = None     # tokens left while parsing (None while formatting)


Test = Callable[[dict, LayoutContext], bool]


@dataclass(frozen=True)
class Field:
    name: str
    kind: Kind = "int"
    optional_at_end: bool = False    # may be absent when nothing follows (then `default`)
    default: Any = None


@dataclass(frozen=True)
class Count:
    """An integer field that counts a later Items/Rest element; derived when formatting."""
    name: str
    of: str
    optional_at_end: bool = False


@dataclass(frozen=True)
class Vector:
    """A fixed run of values, e.g. a pose P6. ``length`` may depend on earlier fields;
    a length of None takes every remaining field (used for out-of-range pose types)."""
    name: str
    length: Union[int, Callable[[dict, LayoutContext], int | None]]
    kind: Kind = "float"


@dataclass(frozen=True)
class Items:
    """``count`` repetitions of ``item``, each built into ``factory``."""
    name: str
    count: str
    item: tuple
    factory: type


@dataclass(frozen=True)
class Rest:
    """Trailing values: ``count`` of them (a Count field) or, without it, all that remain."""
    name: str
    kind: Kind = "num"
    count: str | None = None


@dataclass(frozen=True)
class When:
    test: Test
    body: tuple
    otherwise: dict = field(default_factory=dict)   # attribute values when the test fails
    # The test reads the frame's context (profile, request, status), never the values read: the
    # reader may then decide it once for a whole batch of items (codec._flat_item).
    context_only: bool = False


Element = Union[Field, Count, Vector, Items, Rest, When]
P6 = 6


def _start_vision_pose_len(v: dict, ctx: LayoutContext) -> int | None:
    t = v["pose_type"]
    if t not in ctx.profile.vision_pose_types:
        return None
    return ctx.profile.current_position_len if t == 1 else P6


def _start_viz_pose_len(v: dict, ctx: LayoutContext) -> int | None:
    t = v["pose_type"]
    if t not in ctx.profile.viz_pose_types:
        return None
    return 12 if t == 1 else P6


def _do_list_block(v: dict, ctx: LayoutContext) -> bool:
    return ctx.profile.do_list_block


def _is_vision_move(v: dict, ctx: LayoutContext) -> bool:
    return v.get("is_vision_move") == 1


def viz_reply_has_plan(request: m.Request | None, values_after_speed: int) -> bool:
    """Whether a 210 Vision Move waypoint carries plan data: formats 3/4 do (messages.viz_plan_format);
    without a format 1-4 to go by, its shape says: PLAN_DATA_LEN values or more after its speed.
    The codec's layout and IDX-008 both read a reply by this."""
    shape = m.viz_plan_format(request)
    return shape[1] if shape is not None else values_after_speed >= PLAN_DATA_LEN


def _viz_plan_has_plan(v: dict, ctx: LayoutContext) -> bool:
    if ctx.remaining is None and m.viz_plan_format(ctx.request) is None:
        return v.get("plan") is not None          # formatting a reply to no known format: the message says
    return viz_reply_has_plan(ctx.request, ctx.remaining or 0)   # (remaining is read only by the shape)


def _extended_status(v: dict, ctx: LayoutContext) -> bool:
    return ctx.status == 9100


def _eighth_is_speed(v: dict, ctx: LayoutContext) -> bool:
    return ctx.profile.eighth == "speed"


def _eighth_is_tool_id(v: dict, ctx: LayoutContext) -> bool:
    return ctx.profile.eighth == "tool_id"


# The 8th per-point value: a speed is a number (a percentage scaled by the global speed, `12.5`),
# a tool ID an integer (protocol.md §4 "8th").
_POINT_ITEM = (Vector("pose", P6), Field("label"),
               When(_eighth_is_speed, (Field("eighth", "num"),), context_only=True),
               When(_eighth_is_tool_id, (Field("eighth", "int"),), context_only=True))

# 105 and 205 answer the same batch of waypoints.
_PATH_BATCH = (Field("all_sent"), Count("n", of="waypoints"), Field("vision_move_pos"),
               Items("waypoints", "n", _POINT_ITEM, m.Waypoint))

# After plan data the custom-data count may be absent (a waypoint that ends after its plan data:
# N = 0, protocol.md §4 111 decision); without plan data (210 formats 1/2) N is required.
_PLAN_TAIL = (Count("n_custom", of="custom", optional_at_end=True), Rest("custom", "num", count="n_custom"))
_CUSTOM_TAIL = (Count("n_custom", of="custom"), Rest("custom", "num", count="n_custom"))


def _no_plan_read(v: dict, ctx: LayoutContext) -> bool:
    return v.get("plan") is None


# ------------------------------------------------------------------------------ commands
@dataclass(frozen=True)
class Command:
    code: int
    name: str
    system: Literal["vision", "viz", "shared", "calibration", "system"]
    request: type | None = None                   # None (and no layouts): catalogued, not modelled
    request_layout: tuple | None = None
    response: type | None = None
    response_layout: tuple | None = None
    success: tuple[int, ...] = ()                 # success code(s); 901 depends on the profile
    fetch: str | None = None                      # fetch family name for 102/105/110/111/205/210
    per_reply: Literal["batch", "single"] | None = None
    no_result: tuple[int, ...] = ()               # "nothing (left) to deliver" codes
    feature: str | None = None                    # optional feature (certify --without)
    status_field: bool = True                     # False only for 601

    def success_code(self, profile: Profile) -> int | None:
        if self.code == 901:
            return profile.system_status_code
        return self.success[0] if self.success else None

    @property
    def modelled(self) -> bool:
        return self.request_layout is not None


# Each field named where it is written. An entry without request/response types and layouts is
# catalogued but not modelled (``Command.modelled``).
COMMANDS: dict[int, Command] = {c.code: c for c in [
    # Mech-Vision
    Command(code=101, name="start Mech-Vision project", system="vision",
            request=m.StartVision,
            request_layout=(Field("project"), Field("expected"), Field("pose_type"),
                            Vector("pose", _start_vision_pose_len)),
            response=m.Ack, response_layout=(),
            success=(1102,)),
    Command(code=102, name="get vision result", system="vision",
            request=m.GetVisionResult, request_layout=(Field("project"),),
            response=m.VisionPoints,
            response_layout=(Field("all_sent"), Count("n", of="points"), Field("reserved"),
                             Items("points", "n", _POINT_ITEM, m.VisionPoint)),
            success=(1100,), fetch="vision_points", per_reply="batch", no_result=(1002, 1020)),
    Command(code=103, name="switch recipe", system="vision",
            request=m.SwitchRecipe, request_layout=(Field("project"), Field("recipe")),
            response=m.Ack, response_layout=(),
            success=(1107,)),
    Command(code=105, name="get planned path", system="vision",
            request=m.GetVisionPath, request_layout=(Field("project"), Field("pose_type")),
            response=m.PathBatch,
            response_layout=_PATH_BATCH,
            success=(1103,), fetch="vision_path", per_reply="batch", no_result=(1002, 1020)),
    Command(code=106, name="get DO list", system="vision",
            request=m.GetVisionDoList,
            request_layout=(Field("project"), When(_do_list_block, (Field("block_num"),), {"block_num": None})),
            response=m.DoList, response_layout=(Rest("entries", "int"),),
            success=(1106,), feature="106"),
    Command(code=110, name="get custom data", system="vision",
            request=m.GetCustomData, request_layout=(Field("project"),),
            response=m.CustomPoint,
            response_layout=(Field("all_sent"), Count("n_custom", of="custom"), Vector("pose", P6), Field("label"),
                             Rest("custom", "num", count="n_custom")),
            success=(1100,), fetch="vision_custom", per_reply="single", no_result=(1002, 1020)),
    Command(code=111, name="get path with Vision Move data", system="vision",
            request=m.GetVisionPlanPath, request_layout=(Field("project"), Field("pose_type")),
            response=m.PlanWaypoint,
            response_layout=(Field("all_sent"), Field("is_vision_move"), Vector("pose", P6), Field("move_type"),
                             Field("tool_id"), Field("speed", "num"),
                             When(_is_vision_move, (Vector("plan", PLAN_DATA_LEN, "num"),) + _PLAN_TAIL,
                                  {"plan": None, "custom": ()})),
            success=(1103,), fetch="vision_plan", per_reply="single", no_result=(1002, 1020), feature="111"),
    Command(code=501, name="set object dimensions", system="vision",
            request=m.SetBoxSize,
            request_layout=(Field("project"), Field("length", "float"), Field("width", "float"),
                            Field("height", "float")),
            response=m.Ack, response_layout=(),
            success=(1108,), feature="501"),
    # The 2.x one-shots (_ONE_SHOT_2X) are catalogued, not modelled (protocol.md §4): 100 and 200
    # succeed with the code of the fetch they stand for [decision], 104 with 1104 [doc].
    Command(code=100, name="trigger and fetch (one-shot)", system="vision", success=(1100,)),
    Command(code=104, name="switch solution", system="vision", success=(1104,)),
    # Mech-Viz
    Command(code=201, name="start Mech-Viz project", system="viz",
            request=m.StartViz, request_layout=(Field("pose_type"), Vector("pose", _start_viz_pose_len)),
            response=m.Ack, response_layout=(),
            success=(2103,)),
    Command(code=202, name="stop Mech-Viz project", system="viz",
            request=m.StopViz, request_layout=(),
            response=m.Ack, response_layout=(),
            success=(2104,)),
    Command(code=203, name="set branch", system="viz",
            request=m.SetBranch, request_layout=(Field("step"), Field("exit")),
            response=m.Ack, response_layout=(),
            success=(2105,)),
    Command(code=204, name="set index", system="viz",
            request=m.SetIndex, request_layout=(Field("step"), Field("index")),
            response=m.Ack, response_layout=(),
            success=(2106,)),
    Command(code=205, name="get planned path", system="viz",
            request=m.GetVizPath, request_layout=(Field("pose_type"),),
            response=m.PathBatch,
            response_layout=_PATH_BATCH,
            success=(2100,), fetch="viz_path", per_reply="batch", no_result=(2022,)),
    Command(code=206, name="get DO list", system="viz",
            request=m.GetVizDoList,
            request_layout=(When(_do_list_block, (Field("block_num"),), {"block_num": None}),),
            response=m.DoList, response_layout=(Rest("entries", "int"),),
            success=(2102,), feature="206"),
    Command(code=207, name="read step property", system="viz",
            request=m.ReadProperty, request_layout=(Field("config_id"),),
            response=m.PropertyValue, response_layout=(Field("value", "num"),),
            success=(2109,)),
    Command(code=208, name="set step property", system="viz",
            request=m.SetProperty, request_layout=(Field("config_id"),),
            response=m.Ack, response_layout=(),
            success=(2108,)),
    Command(code=210, name="get waypoint with plan/custom data", system="viz",
            request=m.GetVizPlanData, request_layout=(Field("format"),),
            response=m.PlanWaypoint,
            response_layout=(Field("all_sent"), Field("is_vision_move"), Vector("pose", P6), Field("move_type"),
                             Field("tool_id"), Field("speed", "num"),
                             When(_is_vision_move,
                                  (When(_viz_plan_has_plan, (Vector("plan", PLAN_DATA_LEN, "num"),) + _PLAN_TAIL,
                                        {"plan": None}),
                                   When(_no_plan_read, _CUSTOM_TAIL)),
                                  {"plan": None, "custom": ()})),
            success=(2100,), fetch="viz_plan", per_reply="single", no_result=(2022,), feature="210"),
    Command(code=200, name="trigger Mech-Viz and fetch path (one-shot)", system="viz", success=(2100,)),
    Command(code=502, name="set Mech-Viz external TCP", system="viz", success=(2107,)),
    *[Command(code=code, name="set poses / global variables (one-shot)", system="vision")
      for code in (503, 504, 505, 506, 507)],
    # Shared
    Command(code=601, name="get notify", system="shared",
            request=m.GetNotify, request_layout=(Rest("ignored", "raw"),),
            response=m.NotifyMessage, response_layout=(Field("message"),),
            feature="601", status_field=False),
    Command(code=701, name="auto calibration", system="calibration",
            request=m.AutoCalibrate,
            request_layout=(Field("calib_status"), Vector("flange", P6), Vector("joints", P6)),
            response=m.CalibrationStep,
            response_layout=(Field("calib_state"), Vector("flange", P6), Vector("joints", P6)),
            success=(7101,), feature="701"),
    Command(code=901, name="system status", system="system",
            request=m.GetSystemStatus, request_layout=(),
            response=m.SystemStatus,
            response_layout=(When(_extended_status, (Field("vision_open"), Field("viz_open"), Field("cameras_ok")),
                                  {"vision_open": None, "viz_open": None, "cameras_ok": None}),),
            success=(1101, 9100)),
]}

FETCH_COMMANDS = frozenset(c.code for c in COMMANDS.values() if c.fetch)
VISION_FETCHES = frozenset({102, 105, 110, 111})
VIZ_FETCHES = frozenset({205, 210})
OPTIONAL_FEATURES = tuple(sorted({c.feature for c in COMMANDS.values() if c.feature}))


def command(cmd: int) -> Command:
    return COMMANDS[cmd]


def success_code(cmd: int, profile: Profile | str | None = None) -> int | None:
    return COMMANDS[cmd].success_code(get_profile(profile))
