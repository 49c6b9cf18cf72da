"""Job specs: load YAML / JSON, validate against the published schema and the cross-field rules,
apply the schema's defaults, and return a frozen :class:`JobSpec`.

Every problem is a :class:`JobSpecError` naming the field as a JSON path (`vision.project_id`,
`robot.capture_jps_deg[2]`). This module renders nothing and knows no Lua.
"""
from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import re
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import jsonschema
import yaml

from arcsmm.errors import BadInput
from arcsmm.conformance.protocol import catalog
from arcsmm.conformance.protocol.bounded_data import (
    DataLimitError,
    check_depth,
    document_validator,
    load_json,
    load_yaml,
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
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


MIN_BLEND_MM = 1.0   # docs/spec/arcs-api.md §2: moveLine's blend radius is 0.001-1 m (or 0)
# The program writes numbers with at most 6 decimals (conformance/protocol/numbers.py): a duration below
# 1 ms would reach the controller as something else, so a wait is 0 or at least this.
MIN_DURATION_S = 0.001


class JobSpecError(BadInput, ValueError):
    """A job spec is not valid; `field` is the JSON path of the offending value."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


# ----------------------------------------------------------------------------- model
@dataclass(frozen=True)
class VisionSystem:
    host: str
    port: int
    timeout_s: float


@dataclass(frozen=True)
class DoList:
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
    do_list: DoList | None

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
    do_list: DoList | None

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
    vision_system: VisionSystem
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
            return 1 if self.viz.plan_format in (1, 3) else 2
        section = self.vision if self.kind in VISION_KINDS else self.viz
        return section.path_pose_type if section else None


# ------------------------------------------------------------------------ schema access
@lru_cache(maxsize=1)
def job_schema() -> dict[str, Any]:
    """The published JSON Schema (package data), parsed."""
    return json.loads(schema_text())


def schema_text() -> str:
    return (resources.files("arcsmm.generator") / "job_schema.json").read_text("utf-8")


# ------------------------------------------------------------------------------ loading
def load_jobspec(path: str | Path) -> JobSpec:
    """Read a .yaml / .yml / .json file and validate it."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise JobSpecError(str(p), f"cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise JobSpecError(str(p), "not UTF-8 text") from None
    return parse_jobspec(text, fmt="json" if p.suffix.lower() == ".json" else "yaml", source=str(p))


def parse_jobspec(text: str, fmt: str = "yaml", source: str = "spec") -> JobSpec:
    try:
        # A job spec is data: YAML tags that build objects, aliases, deep nesting and huge
        # integers are refused (conformance/protocol/bounded_data.py).
        doc = load_json(text) if fmt == "json" else load_yaml(text)
    except (yaml.YAMLError, json.JSONDecodeError) as exc:
        where = _parse_error_location(exc)
        raise JobSpecError(source, f"not valid {fmt.upper()}{where}: {_first_line(exc)}") from None
    except DataLimitError as exc:
        raise JobSpecError(source, f"refused: {exc}") from None
    return validate_jobspec(doc)


def validate_jobspec(doc: Any) -> JobSpec:
    """Validate a parsed document (dict) and build the model; raises JobSpecError."""
    if not isinstance(doc, dict):
        raise JobSpecError("spec", f"must be a mapping of keys, got {_type_name(doc)}")
    try:
        check_depth(doc)    # before anything walks it recursively
    except DataLimitError as exc:
        raise JobSpecError("spec", f"refused: {exc}") from None
    doc = _normalise(copy.deepcopy(doc))
    _check_plain_data(doc, "")
    _schema_check(doc)
    _apply_defaults(job_schema(), doc, job_schema())
    if "log_prefix" not in doc:
        doc["log_prefix"] = doc["name"]
    _cross_check(doc)
    canonical = json.dumps(_canonical_numbers(doc), sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                           allow_nan=False)
    return _build(doc, canonical)


# ------------------------------------------------------------------------- normalising
def _canonical_numbers(value: Any) -> Any:
    # `10` and `10.0` mean the same spec, so they must hash the same.
    if isinstance(value, dict):
        return {k: _canonical_numbers(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_canonical_numbers(v) for v in value]
    if isinstance(value, float) and value.is_integer() and abs(value) < 2**53:
        return int(value)
    return value



def _normalise(doc: dict) -> dict:
    # YAML reads `profile: 2.2` as a float; the profile is a name, so accept the number.
    prof = doc.get("profile")
    if isinstance(prof, float) and not isinstance(prof, bool) and math.isfinite(prof):
        doc["profile"] = f"{prof}"
    return doc


def _check_plain_data(value: Any, path: str) -> None:
    """Only JSON data: string keys, finite numbers, UTF-8-encodable strings."""
    if isinstance(value, dict):
        for k, v in value.items():
            if not isinstance(k, str):
                raise JobSpecError(_join(path, str(k)), f"keys must be text, got {_type_name(k)}")
            _check_plain_data(v, _join(path, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _check_plain_data(v, f"{path}[{i}]")
    elif isinstance(value, float):
        if not math.isfinite(value):
            raise JobSpecError(path or "spec", "must be a finite number")
    elif isinstance(value, str):
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            raise JobSpecError(path or "spec", "contains characters that are not valid Unicode text") from None
    elif value is None or isinstance(value, (bool, int)):
        pass
    else:
        raise JobSpecError(path or "spec", f"unsupported value of type {_type_name(value)}")


# ---------------------------------------------------------------------------- the schema
def _schema_check(doc: dict) -> None:
    validator = document_validator(job_schema())
    errors = list(validator.iter_errors(doc))
    if not errors:
        return
    # Deterministic and most useful first: the deepest path, then schema order.
    errors.sort(key=lambda e: (-len(e.absolute_path), [str(p) for p in e.absolute_path], e.validator))
    err = errors[0]
    raise JobSpecError(*_describe(err))


def _describe(err: jsonschema.ValidationError) -> tuple[str, str]:
    path = _path_text(err.absolute_path)
    v = err.validator
    inst = err.instance
    if v == "required":
        missing = [k for k in err.validator_value if isinstance(inst, dict) and k not in inst]
        return _join(path, missing[0]), "is required"
    if v == "additionalProperties":
        allowed = list(err.schema.get("properties", {}))
        extra = sorted(k for k in inst if k not in allowed)
        key = extra[0]
        hint = difflib.get_close_matches(key, allowed, n=1)
        tip = f" (did you mean {hint[0]!r}?)" if hint else f" (known keys: {', '.join(allowed)})"
        return _join(path, key), f"unknown key{tip}"
    field = path or "spec"
    if v == "type":
        if err.validator_value == "integer" and isinstance(inst, float) and inst.is_integer():
            return field, f"must be an integer, got {_show(inst)} (write it without the decimal point)"
        return field, f"must be {_article(err.validator_value)}, got {_type_name(inst)}"
    if v == "enum":
        return field, f"must be one of {', '.join(_show(x) for x in err.validator_value)}, got {_show(inst)}"
    if v == "const":
        return field, f"must be {_show(err.validator_value)}, got {_show(inst)}"
    if v in ("minItems", "maxItems") and isinstance(inst, list):
        lo = err.schema.get("minItems")
        hi = err.schema.get("maxItems")
        want = f"exactly {lo}" if lo == hi else (f"at least {lo}" if v == "minItems" else f"at most {hi}")
        what = "joint values" if field.endswith("jps_deg") else "values"
        return field, f"needs {want} {what}, got {len(inst)}"
    if v == "minimum":
        return field, f"must be at least {err.validator_value}, got {_show(inst)}"
    if v == "maximum":
        return field, f"must be at most {err.validator_value}, got {_show(inst)}"
    if v == "exclusiveMinimum":
        return field, f"must be greater than {err.validator_value}, got {_show(inst)}"
    if v == "pattern" and field == "name":
        return field, f"must be a Lua identifier (letters, digits, _; not starting with a digit), got {_show(inst)}"
    if v == "uniqueItems":
        return field, "must not repeat a value"
    if v in ("minLength", "maxLength"):
        return field, f"length must be {'at least' if v == 'minLength' else 'at most'} {err.validator_value}"
    return field, err.message


def _apply_defaults(schema: dict, inst: Any, root: dict) -> None:
    """Fill in every `default` the schema declares (the one place defaults live)."""
    schema = _resolve(schema, root)
    if not isinstance(inst, dict):
        return
    for key, sub in schema.get("properties", {}).items():
        sub_r = _resolve(sub, root)
        if key not in inst and "default" in sub:
            inst[key] = copy.deepcopy(sub["default"])
        elif key not in inst and "default" in sub_r:
            inst[key] = copy.deepcopy(sub_r["default"])
        if key in inst:
            _apply_defaults(sub_r, inst[key], root)
            if isinstance(inst[key], list) and "items" in sub_r:
                for item in inst[key]:
                    _apply_defaults(sub_r["items"], item, root)


def _resolve(schema: dict, root: dict) -> dict:
    ref = schema.get("$ref")
    if not ref:
        return schema
    node: Any = root
    for part in ref.lstrip("#/").split("/"):
        node = node[part]
    return node


# ------------------------------------------------------------------------ cross-field
def _cross_check(doc: dict) -> None:
    kind = doc["kind"]
    name = doc["name"]
    # The schema's pattern is searched with Python's `re`, where `$` also matches before a final
    # newline; a name is written into Lua code and comments, so check it exactly.
    if not _IDENTIFIER.fullmatch(name):
        raise JobSpecError("name", f"must be a Lua identifier (letters, digits, _; not starting with a digit), got {_show(name)}")
    if name in reserved_names():
        raise JobSpecError("name", f"{name!r} is a Lua keyword or a name the program or the ARCS / mm_* API uses")
    if name.startswith(("mm_", "g_mm", "MM_")):
        raise JobSpecError("name", f"{name!r}: names starting with mm_, g_mm or MM_ belong to the mm_* library")

    needs = {"vision": kind in VISION_KINDS, "viz": kind in VIZ_KINDS, "calibration": kind == "calibration",
             "robot": kind != "calibration"}
    for section, needed in needs.items():
        if needed and section not in doc:
            raise JobSpecError(section, f"is required for kind {kind}")
        if not needed and section in doc and section != "robot":
            raise JobSpecError(section, f"is not used by kind {kind}; remove it")

    profile = catalog.PROFILES[doc["profile"]]
    if kind in VISION_KINDS:
        _check_start_pose(doc["vision"], "vision", VISION_SEND_POSE, profile.vision_pose_types, doc["profile"])
        vis = doc["vision"]
        if kind in ("vision_path", "vision_plan"):
            if "path_pose" not in vis:
                raise JobSpecError("vision.path_pose", f"is required for kind {kind} (joints or tool_pose)")
        else:
            for key in ("path_pose", "do_list"):
                if key in vis:
                    raise JobSpecError(f"vision.{key}", f"is only used by path kinds (vision_path, vision_plan), not {kind}")
    if kind in VIZ_KINDS:
        viz = doc["viz"]
        _check_start_pose(viz, "viz", VIZ_SEND_POSE, profile.viz_pose_types, doc["profile"])
        if kind == "viz_path":
            if "path_pose" not in viz:
                raise JobSpecError("viz.path_pose", "is required for kind viz_path (joints or tool_pose)")
            if "plan_format" in viz:
                raise JobSpecError("viz.plan_format", "is only used by kind viz_plan")
        else:
            if "plan_format" not in viz:
                raise JobSpecError("viz.plan_format", "is required for kind viz_plan (1-4)")
            form = "joints" if viz["plan_format"] in (1, 3) else "tool_pose"
            if "path_pose" in viz and viz["path_pose"] != form:
                raise JobSpecError("viz.path_pose", f"plan_format {viz['plan_format']} delivers {form}, not {viz['path_pose']}")
        both = sorted(set(viz["set_properties"]) & set(viz["read_properties"]))
        if both:
            raise JobSpecError("viz.read_properties", f"config ID {both[0]} is also in set_properties; an ID is either a write or a read")
    if kind != "calibration":
        robot = doc["robot"]
        if "capture_jps_deg" not in robot:
            raise JobSpecError("robot.capture_jps_deg", f"is required for kind {kind}")
        if kind in PICK_KINDS:
            for key in ("place_jps_deg", "gripper"):
                if key not in robot:
                    raise JobSpecError(f"robot.{key}", f"is required for kind {kind}")
        blend = robot.get("blend_mm", 0)
        if 0 < blend < MIN_BLEND_MM:
            # ARCS documents blend radii of 0.001-1 m; 0 (no blend) is what every program writes.
            raise JobSpecError("robot.blend_mm", f"must be 0 (no blend) or at least {MIN_BLEND_MM:g} mm, "
                                                 f"the controller's documented minimum, got {blend:g}")
    _check_durations(doc, "")
    labels = [ln["label"] for ln in doc["label_names"]]
    for i, lab in enumerate(labels):
        if lab in labels[:i]:
            raise JobSpecError(f"label_names[{i}].label", f"label {lab} is named twice")
    if doc["on_empty"]["policy"] != "retry" and "retries" in doc["on_empty"]:
        raise JobSpecError("on_empty.retries", "is only used with policy retry")


def _check_durations(value: Any, path: str) -> None:
    """Every duration (a key ending in _s) is 0 or at least MIN_DURATION_S."""
    if isinstance(value, dict):
        for key, item in value.items():
            where = _join(path, key)
            if key.endswith("_s") and not key.endswith(("deg_s", "mm_s")) and isinstance(item, (int, float)) \
                    and not isinstance(item, bool) and 0 < item < MIN_DURATION_S:
                raise JobSpecError(where, f"must be 0 or at least {MIN_DURATION_S:g} s (1 ms), got {item!r}: a "
                                          "shorter duration does not survive the program's number format")
            _check_durations(item, where)


def _check_start_pose(section: dict, prefix: str, codes: dict[str, int], allowed: frozenset[int], profile: str) -> None:
    send = section["send_pose"]
    if codes[send] not in allowed:
        raise JobSpecError(f"{prefix}.send_pose",
                           f"{send} (pose type {codes[send]}) does not exist in profile {profile}")
    if send == "predefined_jps" and "predefined_jps_deg" not in section:
        raise JobSpecError(f"{prefix}.predefined_jps_deg", "is required with send_pose predefined_jps (six joint values, deg)")
    if send != "predefined_jps" and "predefined_jps_deg" in section:
        raise JobSpecError(f"{prefix}.predefined_jps_deg", f"is only used with send_pose predefined_jps, not {send}")


# --------------------------------------------------------------------------- building
def _tuple(v: list | None) -> tuple | None:
    return None if v is None else tuple(float(x) for x in v)


def _do_list(d: dict | None) -> DoList | None:
    return DoList(d["block_num"]) if d else None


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
        vision_system=VisionSystem(vs["host"], vs["port"], float(vs["timeout_s"])),
        vision=vision, viz=viz, robot=robot, calibration=calib,
        on_error=ErrorPolicy(oe["policy"], oe["retries"], float(oe["delay_s"])),
        on_empty=EmptyPolicy(om["policy"], om.get("retries"), float(om["delay_s"])),
        canonical_json=canonical,
    )


# ------------------------------------------------------------------------------ text
def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _path_text(parts) -> str:
    out = ""
    for p in parts:
        out = f"{out}[{p}]" if isinstance(p, int) else _join(out, str(p))
    return out


def _type_name(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, int):
        return "an integer"
    if isinstance(v, float):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, list):
        return "a list"
    if isinstance(v, dict):
        return "a mapping"
    return type(v).__name__


def _article(t: Any) -> str:
    names = {"integer": "an integer", "number": "a number", "string": "a string", "boolean": "true or false",
             "array": "a list", "object": "a mapping", "null": "null"}
    if isinstance(t, list):
        return " or ".join(names.get(x, x) for x in t)
    return names.get(t, str(t))


def _show(v: Any) -> str:
    text = json.dumps(v, ensure_ascii=False) if not isinstance(v, str) else repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__


def _parse_error_location(exc: Exception) -> str:
    mark = getattr(exc, "problem_mark", None)
    if mark is not None:
        return f" (line {mark.line + 1})"
    if isinstance(exc, json.JSONDecodeError):
        return f" (line {exc.lineno})"
    return ""


def as_mapping(spec: JobSpec) -> Mapping[str, Any]:
    """The validated spec with defaults applied, as plain data (what the hash covers)."""
    return json.loads(spec.canonical_json)
