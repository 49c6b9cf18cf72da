"""Job specs: load YAML / JSON, validate against the published schema and the cross-field rules,
apply the schema's defaults, and return a frozen :class:`JobSpec`.

An invalid spec raises one :class:`JobSpecError` with every problem found, each naming the field as
a JSON path (`vision.project_id`, `robot.capture_jps_deg[2]`) and, for a file, where it was written:
``job.yaml:12:16: vision.project_id: must be at most 99, got 100``
(conformance/protocol/schema_errors.py, shared with scenes). The schema (job_schema.json) holds every
rule it can express, the `kind`-dependent ones included, so an editor reports what this module
refuses; the few it cannot are in :func:`_python_problems`. This module renders nothing, knows no Lua.
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import orjson
import yaml

from arcsmm.errors import UsageError
from arcsmm.conformance.protocol.bounded_data import (
    DataLimitError,
    Position,
    Positions,
    check_depth,
    load_json_with_positions,
    load_yaml_with_positions,
    plain_copy,
)
from arcsmm.conformance.protocol.document_schema import document_validator
from arcsmm.conformance.protocol.schema_errors import (
    DocumentError,
    Problem,
    located,
    schema_problems,
    syntax_position,
    syntax_problem,
    type_name,
)

from .lua_names import reserved_names

VISION_KINDS = ("vision_pick", "vision_custom", "vision_path", "vision_plan")
VIZ_KINDS = ("viz_path", "viz_plan")
PICK_KINDS = ("vision_pick", "vision_custom")
PATH_KINDS = ("vision_path", "vision_plan", "viz_path", "viz_plan")
KINDS = VISION_KINDS + VIZ_KINDS + ("calibration",)

# Wire codes of the job's choices (protocol.md §4, §8).
VISION_SEND_POSE = {"none": 0, "current_position": 1, "current_flange_pose": 2, "predefined_jps": 3}
VIZ_SEND_POSE = {"none": 0, "current_position": 1, "predefined_jps": 2}
PATH_POSE = {"joints": 1, "tool_pose": 2}
CALIB_MOVE_TYPE = {"linear": 1, "joint": 2}


class JobSpecError(DocumentError):
    """A job spec is not valid: ``problems`` holds every problem found; ``field`` and ``message``
    are the first one's (the field as a JSON path, "spec" for the whole document)."""

    root = "spec"

    def __init__(self, problems: Sequence[Problem], source: str | None = None) -> None:
        super().__init__(problems, source)
        self.field = self.problems[0].field or self.root
        self.message = self.problems[0].message

    @classmethod
    def about(cls, message: str, source: str | None = None, position: Position | None = None) -> "JobSpecError":
        """One problem with the whole document (unreadable, not YAML, not a mapping)."""
        return cls([Problem((), message, position)], source)


# ----------------------------------------------------------------------------- model
@dataclass(frozen=True)
class VisionEndpoint:
    """Where the program finds the vision system, and how long it waits for each reply."""
    host: str
    port: int
    timeout_s: float


@dataclass(frozen=True)
class DoListFetch:
    """The program fetches the DO list (106 / 206); ``block_num`` is the block it names where the
    profile carries one (2.x)."""
    block_num: int


@dataclass(frozen=True)
class VisionConfig:
    project_id: int
    recipe_id: int | None
    box_size_mm: tuple[float, float, float] | None
    expected_points: int
    send_pose: str
    predefined_jps_deg: tuple[float, ...] | None
    path_pose: str | None
    notify: bool
    do_list: DoListFetch | None

    @property
    def send_pose_type(self) -> int:
        return VISION_SEND_POSE[self.send_pose]

    @property
    def path_pose_type(self) -> int | None:
        return PATH_POSE[self.path_pose] if self.path_pose else None


@dataclass(frozen=True)
class StepIndex:
    step_id: int
    index: int


@dataclass(frozen=True)
class Branch:
    step_id: int
    exit: int


@dataclass(frozen=True)
class VizConfig:
    send_pose: str
    predefined_jps_deg: tuple[float, ...] | None
    set_properties: tuple[int, ...]
    read_properties: tuple[int, ...]
    index: StepIndex | None
    branch: Branch | None
    path_pose: str | None
    plan_format: int | None
    stop_before: bool
    stop_after: bool
    notify: bool
    do_list: DoListFetch | None

    @property
    def send_pose_type(self) -> int:
        return VIZ_SEND_POSE[self.send_pose]

    @property
    def path_pose_type(self) -> int | None:
        return PATH_POSE[self.path_pose] if self.path_pose else None


@dataclass(frozen=True)
class Speed:
    joint_deg_s: float
    joint_deg_s2: float
    linear_mm_s: float
    linear_mm_s2: float


@dataclass(frozen=True)
class Gripper:
    do_index: int  # spec key `do` (a Python keyword)
    settle_s: float


@dataclass(frozen=True)
class RobotConfig:
    capture_jps_deg: tuple[float, ...] | None
    place_jps_deg: tuple[float, ...] | None
    approach_mm: float
    tcp_offset_mm_deg: tuple[float, ...] | None
    speed: Speed
    blend_mm: float
    gripper: Gripper | None


@dataclass(frozen=True)
class CalibrationConfig:
    move_type: str
    wait_s: float

    @property
    def move_type_code(self) -> int:
        return CALIB_MOVE_TYPE[self.move_type]


@dataclass(frozen=True)
class ErrorPolicy:
    policy: str
    retries: int
    delay_s: float


@dataclass(frozen=True)
class EmptyPolicy:
    policy: str
    retries: int | None  # None: retry without limit
    delay_s: float


@dataclass(frozen=True)
class LabelName:
    label: int
    name: str


@dataclass(frozen=True)
class JobSpec:
    arcsmm: int
    name: str
    kind: str
    profile: str
    cycles: int
    description: str
    log_prefix: str
    label_names: tuple[LabelName, ...]
    vision_system: VisionEndpoint
    vision: VisionConfig | None
    viz: VizConfig | None
    robot: RobotConfig | None
    calibration: CalibrationConfig | None
    on_error: ErrorPolicy
    on_empty: EmptyPolicy
    canonical_json: str  # the validated spec with defaults applied, sorted keys, no spaces

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self.canonical_json.encode("utf-8")).hexdigest()

    @property
    def path_pose_type(self) -> int | None:
        """Waypoint pose form of a path kind: 1 joints, 2 tool pose (viz_plan: from plan_format)."""
        if self.kind == "viz_plan":
            assert self.viz is not None   # the schema requires viz for kind viz_plan
            return 1 if self.viz.plan_format in (1, 3) else 2
        section = self.vision if self.kind in VISION_KINDS else self.viz
        return section.path_pose_type if section else None


# ------------------------------------------------------------------------ schema access
@lru_cache(maxsize=1)
def job_schema() -> dict[str, Any]:
    """The published JSON Schema (package data), parsed."""
    return json.loads(schema_text())


@lru_cache(maxsize=1)
def _job_validator() -> Any:
    # Built once: a validator resolves the schema's $refs as it goes and keeps what it resolved.
    return document_validator(job_schema())


def schema_text() -> str:
    return (resources.files("arcsmm.generator") / "job_schema.json").read_text("utf-8")


# ------------------------------------------------------------------------------ loading
def load_jobspec(path: str | Path) -> JobSpec:
    """Read a .yaml / .yml / .json file and validate it."""
    from arcsmm.input_files import printable, read_input   # the one opener: regular files only, bounded

    p = Path(path)
    try:
        raw = read_input(p, "job spec", ("spec", "other"), "a job spec (YAML or JSON)")
    except UsageError as exc:    # as a spec error of the file, as every other problem of it is
        message = str(exc)
        shown = printable(p)
        raise JobSpecError.about(message[len(shown):].lstrip(": ") if message.startswith(shown) else message,
                                 shown) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise JobSpecError.about("not UTF-8 text", str(p)) from None
    return parse_jobspec(text, fmt="json" if p.suffix.lower() == ".json" else "yaml", source=str(p))


def parse_jobspec(text: str, fmt: str = "yaml", source: str | None = None) -> JobSpec:
    """Validate a spec given as text; errors say ``source:LINE:COL``."""
    try:
        # A job spec is data: YAML tags that build objects, aliases, deep nesting and huge
        # integers are refused (conformance/protocol/bounded_data.py).
        doc, positions = load_json_with_positions(text) if fmt == "json" else load_yaml_with_positions(text)
    except (yaml.YAMLError, json.JSONDecodeError) as exc:
        raise JobSpecError.about(f"not valid {fmt.upper()}: {syntax_problem(exc)}", source,
                                 syntax_position(exc)) from None
    except DataLimitError as exc:
        raise JobSpecError.about(f"refused: {exc}", source, exc.position) from None
    # The loaders checked the bounds already, and give a tree of their own, which defaults can fill.
    return _validated(doc, positions, source)


def validate_jobspec(doc: Any, positions: Positions | None = None, source: str | None = None) -> JobSpec:
    """Validate a parsed document (dict) and build the model; raises JobSpecError with every problem.
    The caller's document is not changed."""
    if isinstance(doc, dict):
        try:
            check_depth(doc)    # before anything walks it recursively
        except DataLimitError as exc:
            raise JobSpecError.about(f"refused: {exc}", source) from None
        # A copy, and a tree: a YAML alias (one dict at two places) must not carry the defaults of
        # one field into the other.
        doc = plain_copy(doc)
    return _validated(doc, positions, source)


def _validated(doc: Any, positions: Positions | None, source: str | None) -> JobSpec:
    """``doc`` is a tree that is ours to fill in (no container in it reached twice)."""
    if not isinstance(doc, dict):
        raise JobSpecError.about(f"must be a mapping of keys, got {type_name(doc)}", source)
    doc = _normalise(doc)
    problems = list(_plain_data_problems(doc, ()))
    if not any(p.message.startswith("keys must be text") for p in problems):   # the schema needs text keys
        problems += schema_problems(_job_validator(), doc, positions, skip=[p.path for p in problems])
        problems += _python_problems(doc, {p.path for p in problems})
    if problems:
        raise JobSpecError(located(problems, positions), source)
    _apply_defaults(_defaults_plan(), doc)
    if "log_prefix" not in doc:
        doc["log_prefix"] = doc["name"]
    return _build(doc, canonical_json(doc))


# ------------------------------------------------------------------------- normalising
def canonical_json(doc: dict) -> str:
    """``doc`` as the hash covers it: json.dumps with sorted keys, no spaces, UTF-8 text, and
    `10.0` written `10` (the same spec must hash the same whichever way a number was written).

    The bytes are json.dumps's: every program carries their hash. orjson writes the same bytes
    seven times faster except where the two part, so those documents go to json: floats below 1e-4
    (json writes `9.999e-05`, orjson `0.00009999`) or from 2**53 up, integers beyond 64 bits
    (orjson refuses them), and whatever else orjson refuses (tests/generator/test_canonical_json.py
    holds the two equal)."""
    only_json = False

    def canonical(value: Any) -> Any:
        nonlocal only_json
        kind: type | None = type(value)
        if kind is str or kind is bool or value is None:
            return value
        if kind not in _CANONICAL_KINDS:    # a subclass (of str, dict, float, ...): json writes it
            only_json = True
            kind = next((base for base in _CANONICAL_KINDS if isinstance(value, base)), None)
        if kind is dict:
            return {k: canonical(v) for k, v in value.items()}
        if kind is list:
            return [canonical(v) for v in value]
        if kind is float:
            if value.is_integer() and abs(value) < 2**53:
                return int(value)
            only_json = only_json or not 1e-4 <= abs(value) < 2**53
        elif kind is int:
            only_json = only_json or not -2**63 <= value < 2**64
        return value

    tree = canonical(doc)
    if not only_json:
        try:
            return orjson.dumps(tree, option=orjson.OPT_SORT_KEYS).decode("utf-8")
        except TypeError:       # orjson.JSONEncodeError is one
            pass
    return json.dumps(tree, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False)


_CANONICAL_KINDS = (dict, list, float, int)


def _normalise(doc: dict) -> dict:
    # YAML reads `profile: 2.2` as a float; the profile is a name, so accept the number.
    prof = doc.get("profile")
    if isinstance(prof, float) and not isinstance(prof, bool) and math.isfinite(prof):
        doc["profile"] = f"{prof}"
    return doc


def _plain_data_problems(value: Any, path: tuple) -> Iterator[Problem]:
    """Only JSON data: string keys, finite numbers, UTF-8-encodable strings (JSON Schema cannot say
    this: JSON has neither NaN nor other keys). A scalar inside a container is judged in the loop and
    its path made only for a problem: a spec is mostly scalars, and nearly every spec has none."""
    if isinstance(value, dict):
        items: Any = value.items()
    elif isinstance(value, list):
        items = enumerate(value)
    else:
        problem = _scalar_problem(value)
        if problem is not None:
            yield Problem(path, problem)
        return
    keyed = isinstance(value, dict)
    for k, v in items:
        if keyed and not isinstance(k, str):
            yield Problem(path + (str(k),), f"keys must be text, got {type_name(k)}")
        elif isinstance(v, (dict, list)):
            yield from _plain_data_problems(v, path + (k,))
        else:
            problem = _scalar_problem(v)
            if problem is not None:
                yield Problem(path + (k,), problem)


def _scalar_problem(value: Any) -> str | None:
    if isinstance(value, str):
        if not value.isascii():
            try:
                value.encode("utf-8")
            except UnicodeEncodeError:
                return "contains characters that are not valid Unicode text"
        return None
    if isinstance(value, float):
        return None if math.isfinite(value) else "must be a finite number"
    if value is None or isinstance(value, (bool, int)):
        return None
    return f"unsupported value of type {type_name(value)}"


# ------------------------------------------------------------------------ the schema
@dataclass
class _DefaultsPlan:
    """What one object of the schema fills in: per property, its default (when it has one), the plan
    for its value and the plan for each of its items (a list's)."""
    fields: list[tuple[str, bool, Any, "_DefaultsPlan", "_DefaultsPlan | None"]]


@lru_cache(maxsize=1)
def _defaults_plan() -> _DefaultsPlan:
    # Worked out once from the schema: walking the schema and its $refs for every spec cost more
    # than checking the spec against it.
    root = job_schema()
    made: dict[int, _DefaultsPlan] = {}

    def plan(schema: dict) -> _DefaultsPlan:
        schema = _resolve(schema, root)
        if id(schema) in made:          # a $ref met twice (or a schema that refers to itself)
            return made[id(schema)]
        out = made[id(schema)] = _DefaultsPlan([])
        for key, sub in schema.get("properties", {}).items():
            sub_r = _resolve(sub, root)
            has_default = "default" in sub or "default" in sub_r
            default = sub["default"] if "default" in sub else sub_r.get("default")
            items = plan(sub_r["items"]) if "items" in sub_r else None
            out.fields.append((key, has_default, default, plan(sub_r), items))
        return out

    return plan(root)


def _apply_defaults(plan: _DefaultsPlan, inst: Any) -> None:
    """Fill in every `default` the schema declares (the one place defaults live)."""
    if not isinstance(inst, dict):
        return
    for key, has_default, default, value_plan, items_plan in plan.fields:
        if key not in inst:
            if not has_default:
                continue
            # A list or mapping default is copied, so no two specs share one; the rest is immutable.
            inst[key] = copy.deepcopy(default) if isinstance(default, (dict, list)) else default
        value = inst[key]
        if value_plan.fields:
            _apply_defaults(value_plan, value)
        if items_plan is not None and items_plan.fields and isinstance(value, list):
            for item in value:
                _apply_defaults(items_plan, item)


def _resolve(schema: dict, root: dict) -> dict:
    ref = schema.get("$ref")
    if not ref:
        return schema
    node: Any = root
    for part in ref.lstrip("#/").split("/"):
        node = node[part]
    return node


# --------------------------------------------------- what the schema cannot express
def _python_problems(doc: dict, reported: set) -> list[Problem]:
    """The rules JSON Schema cannot state, checked on fields the schema found nothing wrong with
    (tests/generator/test_jobspec.py lists them as the cases where an editor stays silent)."""
    out: list[Problem] = []
    name = doc.get("name")
    if ("name",) not in reported and isinstance(name, str) and name in reserved_names():
        # 998 names from the ARCS API catalogue and the program: copying them into the schema
        # would make a second list of the API.
        out.append(Problem(("name",), f"{name!r} is a Lua keyword or a name the program or the ARCS / mm_* API uses"))
    viz = doc.get("viz")
    if doc.get("kind") in VIZ_KINDS and isinstance(viz, dict) and ("viz", "read_properties") not in reported:
        sets, reads = viz.get("set_properties", []), viz.get("read_properties", [])
        if isinstance(sets, list) and isinstance(reads, list):
            both = [x for x in reads if x in sets]
            if both:
                out.append(Problem(("viz", "read_properties", reads.index(both[0])),
                                   f"config ID {both[0]} is also in set_properties; an ID is either a write or a read"))
    labels = doc.get("label_names")
    if isinstance(labels, list):
        seen: list = []
        for i, entry in enumerate(labels):
            lab = entry.get("label") if isinstance(entry, dict) else None
            if isinstance(lab, int) and not isinstance(lab, bool):
                if lab in seen and ("label_names", i, "label") not in reported:
                    out.append(Problem(("label_names", i, "label"), f"label {lab} is named twice"))
                seen.append(lab)
    return out


# --------------------------------------------------------------------------- building
def _tuple(v: list | None) -> tuple | None:
    return None if v is None else tuple(float(x) for x in v)


def _do_list(d: dict | None) -> DoListFetch | None:
    return DoListFetch(d["block_num"]) if d else None


def _build(d: dict, canonical: str) -> JobSpec:
    vs = d["vision_system"]
    vision = viz = robot = calib = None
    if "vision" in d:
        v = d["vision"]
        vision = VisionConfig(v["project_id"], v.get("recipe_id"), _tuple(v.get("box_size_mm")), v["expected_points"],
                              v["send_pose"], _tuple(v.get("predefined_jps_deg")), v.get("path_pose"), v["notify"],
                              _do_list(v.get("do_list")))
    if "viz" in d:
        z = d["viz"]
        idx = StepIndex(z["index"]["step_id"], z["index"]["index"]) if "index" in z else None
        br = Branch(z["branch"]["step_id"], z["branch"]["exit"]) if "branch" in z else None
        viz = VizConfig(z["send_pose"], _tuple(z.get("predefined_jps_deg")), tuple(z["set_properties"]),
                        tuple(z["read_properties"]), idx, br, z.get("path_pose"), z.get("plan_format"),
                        z["stop_before"], z["stop_after"], z["notify"], _do_list(z.get("do_list")))
    if "robot" in d:
        r = d["robot"]
        s = r["speed"]
        g = r.get("gripper")
        robot = RobotConfig(_tuple(r.get("capture_jps_deg")), _tuple(r.get("place_jps_deg")), float(r["approach_mm"]),
                            _tuple(r.get("tcp_offset_mm_deg")),
                            Speed(float(s["joint_deg_s"]), float(s["joint_deg_s2"]), float(s["linear_mm_s"]),
                                  float(s["linear_mm_s2"])),
                            float(r["blend_mm"]), Gripper(g["do"], float(g["settle_s"])) if g else None)
    if "calibration" in d:
        c = d["calibration"]
        calib = CalibrationConfig(c["move_type"], float(c["wait_s"]))
    oe, om = d["on_error"], d["on_empty"]
    return JobSpec(
        arcsmm=d["arcsmm"], name=d["name"], kind=d["kind"], profile=d["profile"], cycles=d["cycles"],
        description=d["description"], log_prefix=d["log_prefix"],
        label_names=tuple(LabelName(x["label"], x["name"]) for x in d["label_names"]),
        vision_system=VisionEndpoint(vs["host"], vs["port"], float(vs["timeout_s"])),
        vision=vision, viz=viz, robot=robot, calibration=calib,
        on_error=ErrorPolicy(oe["policy"], oe["retries"], float(oe["delay_s"])),
        on_empty=EmptyPolicy(om["policy"], om.get("retries"), float(om["delay_s"])),
        canonical_json=canonical,
    )


def as_mapping(spec: JobSpec) -> Mapping[str, Any]:
    """The validated spec with defaults applied, as plain data (what the hash covers)."""
    return json.loads(spec.canonical_json)
