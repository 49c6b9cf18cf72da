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
    version: tuple[int, int]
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
    "1.6": Profile("1.6", (1, 6), "speed", frozenset({0, 1, 2}), frozenset({0, 1, 2}), 6, False, 1101,
                   _CORE | {502}),
    "1.8": Profile("1.8", (1, 8), "speed", frozenset({0, 1, 2, 3}), frozenset({0, 1, 2}), 12, False, 1101,
                   _CORE | {502}),
    "2.1": Profile("2.1", (2, 1), "tool_id", frozenset({0, 1, 2, 3}), frozenset({0, 1, 2}), 12, True, 9100,
                   _CORE | _ONE_SHOT_2X),
    "2.2": Profile("2.2", (2, 2), "tool_id", frozenset({0, 1, 2, 3}), frozenset({0, 1, 2}), 12, True, 9100,
                   _CORE | _ONE_SHOT_2X),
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
@dataclass(frozen=True)
class LayoutContext:
    """What a layout may depend on besides its own earlier fields."""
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


def _viz_plan_has_plan(v: dict, ctx: LayoutContext) -> bool:
    """210 carries plan data for formats 3/4; without the request, infer it from the shape."""
    if isinstance(ctx.request, m.GetVizPlanData):
        return ctx.request.format in (3, 4)
    if ctx.remaining is None:                     # formatting: the message says
        return v.get("plan") is not None
    return ctx.remaining >= PLAN_DATA_LEN         # parsing a reply to an unknown request


def _extended_status(v: dict, ctx: LayoutContext) -> bool:
    return ctx.status == 9100


def _eighth_is_speed(v: dict, ctx: LayoutContext) -> bool:
    return ctx.profile.eighth == "speed"


def _eighth_is_tool_id(v: dict, ctx: LayoutContext) -> bool:
    return ctx.profile.eighth == "tool_id"


# The 8th per-point value: a speed is a number (a percentage scaled by the global speed, `12.5`),
# a tool ID an integer (protocol.md §4 "8th").
_POINT_ITEM = (Vector("pose", P6), Field("label"),
               When(_eighth_is_speed, (Field("eighth", "num"),)),
               When(_eighth_is_tool_id, (Field("eighth", "int"),)))

_PLAN_TAIL = (Count("n_custom", of="custom", optional_at_end=True), Rest("custom", "num", count="n_custom"))


# ------------------------------------------------------------------------------ commands
@dataclass(frozen=True)
class Command:
    code: int
    name: str
    system: Literal["vision", "viz", "shared", "calibration", "system"]
    request: type | None
    request_layout: tuple | None                  # None: catalogued, layout not modelled
    response: type | None
    response_layout: tuple | None
    success: tuple[int, ...] = ()                 # success code(s); 901 depends on the profile
    fetch: str | None = None                      # fetch family name for 102/105/110/111/205/210
    per_reply: Literal["batch", "single"] | None = None
    no_result: tuple[int, ...] = ()               # "nothing (left) to deliver" codes
    feature: str | None = None                    # optional feature (certify --without)
    one_shot: bool = False
    status_field: bool = True                     # False only for 601

    def success_code(self, profile: Profile) -> int | None:
        if self.code == 901:
            return profile.system_status_code
        return self.success[0] if self.success else None

    @property
    def modelled(self) -> bool:
        return self.request_layout is not None


def _cmd(*args, **kw) -> Command:
    return Command(*args, **kw)


COMMANDS: dict[int, Command] = {c.code: c for c in [
    # Mech-Vision
    _cmd(101, "start Mech-Vision project", "vision", m.StartVision,
         (Field("project"), Field("expected"), Field("pose_type"), Vector("pose", _start_vision_pose_len)),
         m.Ack, (), (1102,)),
    _cmd(102, "get vision result", "vision", m.GetVisionResult, (Field("project"),),
         m.VisionPoints, (Field("all_sent"), Count("n", of="points"), Field("reserved", default=0),
                          Items("points", "n", _POINT_ITEM, m.VisionPoint)),
         (1100,), fetch="vision_points", per_reply="batch", no_result=(1002, 1020)),
    _cmd(103, "switch recipe", "vision", m.SwitchRecipe, (Field("project"), Field("recipe")),
         m.Ack, (), (1107,)),
    _cmd(105, "get planned path", "vision", m.GetVisionPath, (Field("project"), Field("pose_type")),
         m.PathBatch, (Field("all_sent"), Count("n", of="waypoints"), Field("vision_move_pos"),
                       Items("waypoints", "n", _POINT_ITEM, m.Waypoint)),
         (1103,), fetch="vision_path", per_reply="batch", no_result=(1002, 1020)),
    _cmd(106, "get DO list", "vision", m.GetVisionDoList,
         (Field("project"), When(_do_list_block, (Field("block_num"),), {"block_num": None})),
         m.DoList, (Rest("entries", "int"),), (1106,), feature="106"),
    _cmd(110, "get custom data", "vision", m.GetCustomData, (Field("project"),),
         m.CustomPoint, (Field("all_sent"), Count("n_custom", of="custom"), Vector("pose", P6), Field("label"),
                         Rest("custom", "num", count="n_custom")),
         (1100,), fetch="vision_custom", per_reply="single", no_result=(1002, 1020)),
    _cmd(111, "get path with Vision Move data", "vision", m.GetVisionPlanPath,
         (Field("project"), Field("pose_type")),
         m.PlanWaypoint, (Field("all_sent"), Field("is_vision_move"), Vector("pose", P6), Field("move_type"),
                          Field("tool_id"), Field("speed", "num"),
                          When(_is_vision_move, (Vector("plan", PLAN_DATA_LEN, "num"),) + _PLAN_TAIL,
                               {"plan": None, "custom": ()})),
         (1103,), fetch="vision_plan", per_reply="single", no_result=(1002, 1020), feature="111"),
    _cmd(501, "set object dimensions", "vision", m.SetBoxSize,
         (Field("project"), Field("length", "float"), Field("width", "float"), Field("height", "float")),
         m.Ack, (), (1108,), feature="501"),
    _cmd(100, "trigger and fetch (one-shot)", "vision", None, None, None, None, (1100,), one_shot=True),
    _cmd(104, "switch solution", "vision", None, None, None, None, (1104,), one_shot=True),
    # Mech-Viz
    _cmd(201, "start Mech-Viz project", "viz", m.StartViz,
         (Field("pose_type"), Vector("pose", _start_viz_pose_len)), m.Ack, (), (2103,)),
    _cmd(202, "stop Mech-Viz project", "viz", m.StopViz, (), m.Ack, (), (2104,)),
    _cmd(203, "set branch", "viz", m.SetBranch, (Field("step"), Field("exit")), m.Ack, (), (2105,)),
    _cmd(204, "set index", "viz", m.SetIndex, (Field("step"), Field("index")), m.Ack, (), (2106,)),
    _cmd(205, "get planned path", "viz", m.GetVizPath, (Field("pose_type"),),
         m.PathBatch, (Field("all_sent"), Count("n", of="waypoints"), Field("vision_move_pos"),
                       Items("waypoints", "n", _POINT_ITEM, m.Waypoint)),
         (2100,), fetch="viz_path", per_reply="batch", no_result=(2022,)),
    _cmd(206, "get DO list", "viz", m.GetVizDoList,
         (When(_do_list_block, (Field("block_num"),), {"block_num": None}),),
         m.DoList, (Rest("entries", "int"),), (2102,), feature="206"),
    _cmd(207, "read step property", "viz", m.ReadProperty, (Field("config_id"),),
         m.PropertyValue, (Field("value", "num"),), (2109,)),
    _cmd(208, "set step property", "viz", m.SetProperty, (Field("config_id"),), m.Ack, (), (2108,)),
    _cmd(210, "get waypoint with plan/custom data", "viz", m.GetVizPlanData, (Field("format"),),
         m.PlanWaypoint, (Field("all_sent"), Field("is_vision_move"), Vector("pose", P6), Field("move_type"),
                          Field("tool_id"), Field("speed", "num"),
                          When(_is_vision_move,
                               (When(_viz_plan_has_plan, (Vector("plan", PLAN_DATA_LEN, "num"),), {"plan": None}),)
                               + _PLAN_TAIL,
                               {"plan": None, "custom": ()})),
         (2100,), fetch="viz_plan", per_reply="single", no_result=(2022,), feature="210"),
    _cmd(200, "trigger Mech-Viz and fetch path (one-shot)", "viz", None, None, None, None, (2100,), one_shot=True),
    _cmd(502, "set Mech-Viz external TCP", "viz", None, None, None, None, (2107,)),
    *[_cmd(c, "set poses / global variables (one-shot)", "vision", None, None, None, None, (), one_shot=True)
      for c in (503, 504, 505, 506, 507)],
    # Shared
    _cmd(601, "get notify", "shared", m.GetNotify, (Rest("ignored", "raw"),),
         m.NotifyMessage, (Field("message"),), (), feature="601", status_field=False),
    _cmd(701, "auto calibration", "calibration", m.AutoCalibrate,
         (Field("calib_status"), Vector("flange", P6), Vector("joints", P6)),
         m.CalibrationStep, (Field("calib_state"), Vector("flange", P6), Vector("joints", P6)),
         (7101,), feature="701"),
    _cmd(901, "system status", "system", m.GetSystemStatus, (),
         m.SystemStatus, (When(_extended_status, (Field("vision_open"), Field("viz_open"), Field("cameras_ok")),
                               {"vision_open": None, "viz_open": None, "cameras_ok": None}),),
         (1101, 9100)),
]}

FETCH_COMMANDS = frozenset(c.code for c in COMMANDS.values() if c.fetch)
VISION_FETCHES = frozenset({102, 105, 110, 111})
VIZ_FETCHES = frozenset({205, 210})
OPTIONAL_FEATURES = tuple(sorted({c.feature for c in COMMANDS.values() if c.feature}))


def command(cmd: int) -> Command:
    return COMMANDS[cmd]


def success_code(cmd: int, profile: Profile | str | None = None) -> int | None:
    return COMMANDS[cmd].success_code(get_profile(profile))


def request_class_command(cls: type) -> Command:
    return COMMANDS[cls.CMD]
