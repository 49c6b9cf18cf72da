"""Scenes: the simulated vision system's world, loaded from YAML/JSON and validated.

A scene is checked against the published JSON Schema (``data/scene_schema.json``) and then
against the rules a schema cannot say (one Vision Move per path, output kind vs results,
property_config syntax, error rules a command may use). Every problem is reported at once (the
later rules check each item on its own, when the schema found nothing); each names the field as a
path and, for a scene parsed from text, where it was written (``FILE:LINE:COL: field: message``,
conformance/protocol/schema_errors.py).
Pure: it reads no file but the package's own data (the schema, the built-in scenes);
``conformance/scene_files.py`` reads a user's scene file and hands its text to :func:`parse_scene`.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from types import MappingProxyType
from typing import Any, Iterable, Literal, Mapping, Sequence

import yaml

from ..protocol import catalog as cat
from ..protocol import status as st
from ..protocol.bounded_data import (
    DataLimitError,
    Positions,
    check_depth,
    load_json_with_positions,
    load_yaml_with_positions,
)
from ..protocol.document_schema import DocumentValidator, document_validator
from ..protocol.schema_errors import DocumentError, Problem, located, schema_problems, syntax_position, syntax_problem
from ..protocol.numbers import NumberFormatError, is_float_text, parse_int, parse_number
from ..protocol.poses import DEFAULT_CONVENTION

BUILTIN_SCENES = {"demo": "scene_demo.yaml", "certification": "scene_certification.yaml"}
SCHEMA_FILE = "scene_schema.json"
DATA_PACKAGE = "arcsmm.conformance.data"
QUATERNION_NORM_TOLERANCE = 0.01     # hand-typed quaternions (0.7071) are close to unit, typos are not

Num = int | float
Pose6 = tuple[float, float, float, float, float, float]


class SceneError(DocumentError):
    """A scene that cannot be used: every problem found (``problems``), each naming the field
    (``projects.1.recipes[0]``) and, for a scene read from text, where it was written; ``path`` and
    ``problem`` are the first one's. ``SceneError(path, problem)`` makes one problem."""

    root = "(top level)"

    def __init__(self, path: str | Sequence[Problem], problem: str | None = None, source: str | None = None) -> None:
        problems = [Problem(_parts(path), problem or "")] if isinstance(path, str) else list(path)
        super().__init__(problems, source)
        self.path = self.problems[0].field
        self.problem = self.problems[0].message


def _parts(path: str) -> tuple[str | int, ...]:
    """``projects.1.runs[0].path`` → ("projects", "1", "runs", 0, "path") (path_text's inverse)."""
    parts: list[str | int] = []
    for name in path.split(".") if path else ():
        head, *indexes = name.split("[")
        if head:
            parts.append(head)
        parts += [int(i.rstrip("]")) if i.rstrip("]").isdigit() else i for i in indexes]
    return tuple(parts)


# ------------------------------------------------------------------------------ values
def concat_ports(ports: Mapping[str, tuple[Num, ...]]) -> tuple[Num, ...]:
    """Custom ports concatenated in alphabetical order of port name (protocol.md §4)."""
    return tuple(v for name in sorted(ports) for v in ports[name])


@dataclass(frozen=True)
class VisionObject:
    """A vision point as Mech-Vision holds it: quaternion pose ``[x, y, z, qw, qx, qy, qz]`` (mm)."""
    pose: tuple[float, ...]
    label: int = 0
    tool_id: int = 0
    speed: Num = 100                  # percent: a number (12.5), not only an integer
    ports: Mapping[str, tuple[Num, ...]] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def custom(self) -> tuple[Num, ...]:
        return concat_ports(self.ports)


@dataclass(frozen=True)
class PathWaypoint:
    """A planned waypoint: a robot pose in both forms (joints, TCP), no flip."""
    joints: Pose6
    tcp: Pose6
    motion_type: int = 1
    tool_id: int = 0
    speed: Num = 100                  # percent: a number (12.5), not only an integer
    label: int = 0
    vision_move: bool = False
    plan: tuple[Num, ...] | None = None          # 21 values on the Vision Move waypoint
    ports: Mapping[str, tuple[Num, ...]] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def custom(self) -> tuple[Num, ...]:
        return concat_ports(self.ports)

    def pose(self, joints: bool) -> Pose6:
        return self.joints if joints else self.tcp


@dataclass(frozen=True)
class RunResult:
    """What one run produces: vision points or a path, and a DO list (≤ 64 entries)."""
    objects: tuple[VisionObject, ...] = ()
    path: tuple[PathWaypoint, ...] = ()
    do_list: tuple[int, ...] = ()

    def do_list_64(self) -> tuple[int, ...]:
        return self.do_list + (-1,) * (cat.DO_LIST_LEN - len(self.do_list))


def _result_for_run(runs: tuple[RunResult, ...], run: int) -> RunResult:
    return runs[(run - 1) % len(runs)] if runs else RunResult()


@dataclass(frozen=True)
class VisionProject:
    id: int
    output: Literal["vision_points", "path_planning"]
    runs: tuple[RunResult, ...]
    name: str = ""
    recipes: tuple[int, ...] = ()
    read_object_dimensions: bool = False
    notify: int | None = None

    @property
    def path_planning(self) -> bool:
        return self.output == "path_planning"

    def result_for_run(self, run: int) -> RunResult:
        """Run ``run`` (1-based) uses entry (run − 1) modulo the number of runs listed."""
        return _result_for_run(self.runs, run)


PropertyValue = int | float | str


def property_value(text: str) -> PropertyValue:
    """A write line's value: a number when the text is one (an int without a decimal point, else
    a float: what 207 answers), otherwise the text (a property only 208 sets)."""
    return parse_number(text) if is_float_text(text) else text


@dataclass(frozen=True)
class PropertyConfig:
    """The property_config file behind 207/208: write IDs set (step, key) = value, read IDs read one.
    Every (step, key) a read ID reads is written, if at all, with numbers only (207 answers a number)."""
    writes: Mapping[int, tuple[tuple[int, str, PropertyValue], ...]] = field(default_factory=lambda: MappingProxyType({}))
    reads: Mapping[int, tuple[int, str]] = field(default_factory=lambda: MappingProxyType({}))
    text: str = ""

    def initial_values(self) -> dict[tuple[int, str], PropertyValue]:
        """Each (step, key) starts at the value of its last write line in the file, so a read
        answers "as written in the file" even before any 208 (certification.md)."""
        values: dict[tuple[int, str], PropertyValue] = {}
        for lines in self.writes.values():
            for step, key, value in lines:
                values[(step, key)] = value
        return values


@dataclass(frozen=True)
class VizProject:
    auto_load: bool = False
    runs: tuple[RunResult, ...] = ()
    branch_steps: Mapping[int, int] = field(default_factory=lambda: MappingProxyType({}))
    index_steps: Mapping[int, int] = field(default_factory=lambda: MappingProxyType({}))
    property_config: PropertyConfig = field(default_factory=PropertyConfig)
    notify: int | None = None

    def result_for_run(self, run: int) -> RunResult:
        return _result_for_run(self.runs, run)


@dataclass(frozen=True)
class CalibrationPoint:
    flange: Pose6
    joints: Pose6


@dataclass(frozen=True)
class SystemStatusFlags:
    vision_open: bool = True
    viz_open: bool = True
    cameras_ok: bool = True


@dataclass(frozen=True)
class ErrorRule:
    """Answer ``<command>,<status>`` on matching requests (see docs/scenes.md, "Error injection")."""
    command: int
    status: int
    project: int | None = None
    run: int | None = None
    nth: int = 1
    times: int | None = None         # None = unlimited
    description: str = ""

    def fires_on(self, match_number: int) -> bool:
        """Whether the ``match_number``-th (1-based) matching request gets the error."""
        if match_number < self.nth:
            return False
        return self.times is None or match_number < self.nth + self.times


@dataclass(frozen=True)
class Scene:
    name: str
    max_per_reply: int
    projects: Mapping[int, VisionProject]
    viz: VizProject
    calibration: tuple[CalibrationPoint, ...]
    system_status: SystemStatusFlags
    errors: tuple[ErrorRule, ...]
    euler: str = DEFAULT_CONVENTION
    description: str = ""
    document: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}), compare=False)
    # protocol.md §5: what later 105/205 replies of a fetch count the Vision Move position over.
    vm_position: Literal["remaining", "absolute"] = "remaining"

    def to_json(self) -> str:
        """The validated document as JSON (the trace's ``scene.json`` attachment)."""
        return json.dumps(_thaw(self.document), indent=2, sort_keys=True)


# ---------------------------------------------------------------------------- loading
def schema() -> dict:
    """The published scene JSON Schema (draft 2020-12)."""
    return json.loads(resources.files(DATA_PACKAGE).joinpath(SCHEMA_FILE).read_text(encoding="utf-8"))


@lru_cache(maxsize=1)
def _scene_validator() -> DocumentValidator:
    # Built once: compiling the schema costs more than checking a scene.
    return document_validator(schema())


def builtin_scene(name: str) -> Scene:
    """A scene shipped with arcsmm (``demo``, ``certification``), read from the package's data."""
    text = resources.files(DATA_PACKAGE).joinpath(BUILTIN_SCENES[name]).read_text(encoding="utf-8")
    return parse_scene(text, name, fmt="yaml", default_name=name)


def parse_scene(text: str, source: str = "<scene>", fmt: Literal["yaml", "json"] = "yaml",
                default_name: str = "scene") -> Scene:
    """A scene from its text; every error says ``source:LINE:COL: field: message``."""
    try:
        doc, positions = load_json_with_positions(text) if fmt == "json" else load_yaml_with_positions(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        raise SceneError([Problem((), f"not valid {fmt.upper()}: {syntax_problem(exc)}", syntax_position(exc))],
                         source=source) from None
    except DataLimitError as exc:
        raise SceneError([Problem((), f"refused: {exc}", exc.position)], source=source) from None
    return scene_from_document(doc, source, default_name, positions)


def scene_from_document(doc: Any, source: str = "<scene>", default_name: str = "scene",
                        positions: Positions | None = None) -> Scene:
    """A parsed document (dict) → a validated :class:`Scene`; ``positions`` place its errors."""
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise SceneError("", f"a scene is a mapping, got {type(doc).__name__}", source)
    if "arcsmm" in doc and "kind" in doc:     # keys no scene has (conformance/data/scene_schema.json)
        # A job spec where a scene was asked for: say that, not every key a scene does not have.
        raise SceneError("", "this is a job spec, not a scene: `arcsmm run` takes it as the program, and makes "
                             "its scene from the job's project IDs unless --scene names one", source)
    try:
        check_depth(doc)    # a scene from a trace attachment has not been through load_json's bounds
    except DataLimitError as exc:
        raise SceneError("", f"refused: {exc}", source) from None
    try:
        doc = _normalize_keys(doc, source)
    except SceneError as exc:
        raise SceneError(located(exc.problems, positions), source=source) from None
    unbounded = _unbounded_numbers(doc)
    if unbounded:
        raise SceneError(located(unbounded, positions), source=source)
    problems = schema_problems(_scene_validator(), doc, positions)
    if problems:
        raise SceneError(located(problems, positions), source=source)
    try:
        return _build(doc, default_name)
    except SceneError as exc:       # the rules a schema cannot say: every problem, as the schema's
        raise SceneError(located([_placed(p, positions) for p in exc.problems], positions), source=source) from None


# No quantity a scene describes comes near this (poses are mm, speeds %, times s): a larger number,
# or one that is not finite (.nan, .inf), is a typing slip, and would overflow the pose maths.
MAX_SCENE_MAGNITUDE = 1e9


def _unbounded_numbers(doc: Any) -> list[Problem]:
    """Every number of the document that is not finite or beyond MAX_SCENE_MAGNITUDE (a schema's
    minimum / maximum let NaN through: every comparison with it is false)."""
    problems: list[Problem] = []
    todo: list[tuple[tuple[Any, ...], Any]] = [((), doc)]
    while todo and len(problems) < 50:
        path, value = todo.pop()
        if isinstance(value, dict):
            todo.extend((path + (k,), v) for k, v in value.items())
        elif isinstance(value, list):
            todo.extend((path + (i,), v) for i, v in enumerate(value))
        elif isinstance(value, float) and not (math.isfinite(value) and abs(value) <= MAX_SCENE_MAGNITUDE):
            problems.append(Problem(path, f"must be a finite number within +-{MAX_SCENE_MAGNITUDE:g}, got {value!r}"))
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) > MAX_SCENE_MAGNITUDE:
            problems.append(Problem(path, f"must be within +-{MAX_SCENE_MAGNITUDE:g}, got {value}"))
    return sorted(problems, key=lambda p: tuple(str(x) for x in p.path))


def _placed(problem: Problem, positions: Positions | None) -> Problem:
    """A property_config problem ("viz.property_config line 4") is placed at the text block."""
    if positions is None or problem.position is not None:
        return problem
    path = tuple(part.split(" line ")[0] if isinstance(part, str) else part for part in problem.path)
    return Problem(problem.path, problem.message, positions.value(path))


_INT_KEYED = ("projects",)
_VIZ_INT_KEYED = ("branch_steps", "index_steps")


def _normalize_keys(doc: dict, source: str) -> dict:
    """YAML lets integer keys through as ints; JSON Schema validates object keys as strings."""
    doc = dict(doc)

    def stringify(mapping: Any, path: str) -> Any:
        if not isinstance(mapping, dict):
            return mapping
        out = {}
        for k, v in mapping.items():
            if isinstance(k, bool) or not isinstance(k, (int, str)):
                raise SceneError(f"{path}.{k}", "keys must be integer IDs", source)
            out[str(k)] = v
        return out

    for key in _INT_KEYED:
        if key in doc:
            doc[key] = stringify(doc[key], key)
    if isinstance(doc.get("viz"), dict):
        viz = dict(doc["viz"])
        for key in _VIZ_INT_KEYED:
            if key in viz:
                viz[key] = stringify(viz[key], f"viz.{key}")
        doc["viz"] = viz
    return doc


# ------------------------------------------------------------------------- building
class _Problems:
    """The problems of the rules past the schema, gathered so a scene gets all of them in one run:
    each item (an object, a waypoint, a project, an error rule, a property_config line) is checked on
    its own, and one that is wrong is left out of what is built while the others are still checked."""

    def __init__(self) -> None:
        self.found: list[Problem] = []

    def attempt(self, make: Any, *args: Any) -> Any:
        """``make(*args)``, or None (its problems kept) when it raises a SceneError."""
        try:
            return make(*args)
        except SceneError as exc:
            self.found.extend(exc.problems)
            return None

    def add(self, path: str, problem: str) -> None:
        self.found.extend(SceneError(path, problem).problems)

    def raise_any(self) -> None:
        if self.found:
            raise SceneError(self.found)


def _ports(raw: Mapping[str, list] | None) -> Mapping[str, tuple[Num, ...]]:
    return MappingProxyType({k: tuple(v) for k, v in (raw or {}).items()})


def _finite(values: list, path: str) -> tuple:
    for i, v in enumerate(values):
        if not math.isfinite(v):
            raise SceneError(f"{path}[{i}]", f"{v!r} is not a finite number")
    return tuple(values)


def _object(raw: dict, path: str) -> VisionObject:
    pose = _finite(raw["pose"], f"{path}.pose")
    norm = math.sqrt(sum(float(v) ** 2 for v in pose[3:]))
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise SceneError(f"{path}.pose", f"quaternion (qw, qx, qy, qz) = {pose[3:]} has norm {norm:.4f}, "
                                         "expected unit length (is qw first?)")
    for name, values in (raw.get("custom") or {}).items():
        _finite(values, f"{path}.custom.{name}")
    return VisionObject(tuple(float(v) for v in pose), raw.get("label", 0), raw.get("tool_id", 0),
                        raw.get("speed", 100), _ports(raw.get("custom")))


def _waypoint(raw: dict, path: str) -> PathWaypoint:
    joints = _finite(raw["joints"], f"{path}.joints")
    tcp = _finite(raw["tcp"], f"{path}.tcp")
    for i, v in enumerate(joints):
        if abs(v) > 360:
            raise SceneError(f"{path}.joints[{i}]", f"{v} is outside ±360° (VAL-001)")
    for i, v in enumerate(tcp[3:], start=3):
        if abs(v) > 360:
            raise SceneError(f"{path}.tcp[{i}]", f"{v} is outside ±360° (VAL-001)")
    vm = bool(raw.get("vision_move", False))
    plan = raw.get("plan")
    if plan is not None and not vm:
        raise SceneError(f"{path}.plan", "plan data belongs to the Vision Move waypoint only (set vision_move: true)")
    if vm:
        plan = tuple(plan) if plan is not None else (0,) * cat.PLAN_DATA_LEN
        _finite(list(plan), f"{path}.plan")
        for i, v in enumerate(plan[:10]):
            if not float(v).is_integer():
                raise SceneError(f"{path}.plan[{i}]", f"{v} must be an integer (the first 10 plan values are labels)")
        plan = tuple(int(v) if i < 10 else v for i, v in enumerate(plan))
    for name, values in (raw.get("custom") or {}).items():
        _finite(values, f"{path}.custom.{name}")
    return PathWaypoint(_pose6(joints), _pose6(tcp), raw.get("motion_type", 1),
                        raw.get("tool_id", 0), raw.get("speed", 100), raw.get("label", 0), vm, plan,
                        _ports(raw.get("custom")))


def _result(raw: dict, path: str, allow_objects: bool, allow_path: bool, what: str) -> RunResult:
    found = _Problems()
    if raw.get("objects") and not allow_objects:
        found.add(f"{path}.objects", f"{what} has no vision-point output; give 'path' instead")
    if raw.get("path") and not allow_path:
        found.add(f"{path}.path", f"{what} has no Path Planning step (output: vision_points); give 'objects'")
    objects = [found.attempt(_object, o, f"{path}.objects[{i}]") for i, o in enumerate(raw.get("objects") or ())]
    waypoints = [found.attempt(_waypoint, w, f"{path}.path[{i}]") for i, w in enumerate(raw.get("path") or ())]
    vms = [i for i, w in enumerate(waypoints) if w is not None and w.vision_move]
    if len(vms) > 1:
        found.add(f"{path}.path[{vms[1]}].vision_move", f"a path has at most one Vision Move waypoint "
                                                        f"(already at path[{vms[0]}])")
    found.raise_any()
    return RunResult(tuple(objects), tuple(waypoints), tuple(raw.get("do_list") or ()))


def _runs(raw: dict, path: str, allow_objects: bool, allow_path: bool, what: str,
          required: bool = True) -> tuple[RunResult, ...]:
    if "results" in raw and "runs" in raw:
        raise SceneError(f"{path}.runs", "give either 'results' (every run) or 'runs' (one per run), not both")
    if "results" in raw:
        return (_result(raw["results"], f"{path}.results", allow_objects, allow_path, what),)
    if "runs" in raw:
        found = _Problems()
        runs = tuple(found.attempt(_result, r, f"{path}.runs[{i}]", allow_objects, allow_path, what)
                     for i, r in enumerate(raw["runs"]))
        found.raise_any()
        return runs
    if required:
        raise SceneError(path, f"{what} needs 'results' (every run) or 'runs' (one per run)")
    return ()


def parse_property_config(text: str, path: str = "viz.property_config") -> PropertyConfig:
    """``write,configId,stepId,key,value`` / ``read,configId,stepId,key`` lines. A line that starts
    with ``#`` (after leading whitespace) is a comment, as the vendor's page says; a ``#`` anywhere
    else is part of the line (a value may contain one). Every wrong line is reported."""
    writes: dict[int, list[tuple[int, str, PropertyValue]]] = {}
    reads: dict[int, tuple[int, str]] = {}
    read_lines: dict[tuple[int, str], int] = {}        # (step, key) -> the line that reads it
    text_values: dict[tuple[int, str], tuple[int, str]] = {}   # (step, key) -> a line writing text

    def line(lineno: int, body: str) -> None:
        where = f"{path} line {lineno}"
        parts = [p.strip() for p in body.split(",")]
        kind = parts[0].lower()
        expected = {"write": 5, "read": 4}.get(kind)
        if expected is None:
            raise SceneError(where, f"{parts[0]!r}: a line starts with 'write' or 'read'")
        if len(parts) != expected:
            layout = "write,configId,stepId,key,value" if kind == "write" else "read,configId,stepId,key"
            raise SceneError(where, f"expected {layout} ({expected} fields), got {len(parts)}")
        try:
            config_id, step = parse_int(parts[1]), parse_int(parts[2])
        except NumberFormatError:
            raise SceneError(where, "configId and stepId are integers") from None
        if config_id < 1:
            raise SceneError(where, f"config ID {config_id}: a config ID is a positive integer")
        if not parts[3]:
            raise SceneError(where, "empty property key")
        if kind == "write":
            if config_id in reads:
                raise SceneError(where, f"config ID {config_id} is already a read ID")
            if not parts[4]:
                raise SceneError(where, "empty value")
            value = property_value(parts[4])
            if isinstance(value, str):
                text_values.setdefault((step, parts[3]), (lineno, value))
            writes.setdefault(config_id, []).append((step, parts[3], value))
        else:
            if config_id in reads:
                raise SceneError(where, f"read IDs are unique; {config_id} is already used")
            if config_id in writes:
                raise SceneError(where, f"config ID {config_id} is already a write ID")
            reads[config_id] = (step, parts[3])
            read_lines.setdefault((step, parts[3]), lineno)

    found = _Problems()
    for lineno, raw_line in enumerate(text.splitlines(), start=1):
        body = raw_line.strip()
        if body and not body.startswith("#"):
            found.attempt(line, lineno, body)       # a wrong line changes nothing; the next is read
    for target, lineno in read_lines.items():
        if target in text_values:
            at, value = text_values[target]
            found.add(f"{path} line {at}", f"{value!r} is not a decimal number, but read line {lineno} "
                                           f"reads step {target[0]} / {target[1]!r}: 207 answers numbers")
    found.raise_any()
    return PropertyConfig(MappingProxyType({k: tuple(v) for k, v in writes.items()}), MappingProxyType(reads), text)


_VISION_PROJECT_COMMANDS = frozenset({101, 102, 103, 105, 106, 110, 111, 501})


def _error_rule(raw: dict, path: str) -> ErrorRule:
    cmd = raw["command"]
    spec = cat.COMMANDS.get(cmd)
    if spec is None:
        raise SceneError(f"{path}.command", f"{cmd} is not a catalogued command")
    if cmd == 601:
        raise SceneError(f"{path}.command", "601 never answers an error (protocol.md §4)")
    code = raw["status"]
    ranges = st.error_ranges(spec.system)
    if st.in_success_range(code) or not any(code in r for r in ranges):
        allowed = ", ".join(f"{r.start}–{r.stop - 1}" for r in ranges)
        raise SceneError(f"{path}.status", f"{code} is not an error code {cmd} may answer (allowed: {allowed})")
    if "project" in raw and cmd not in _VISION_PROJECT_COMMANDS:
        raise SceneError(f"{path}.project", f"{cmd} carries no project ID")
    if "run" in raw and spec.system not in ("vision", "viz"):
        raise SceneError(f"{path}.run", f"{cmd} belongs to no Mech-Vision / Mech-Viz run")
    if "run" in raw and spec.system == "vision" and "project" not in raw:
        raise SceneError(f"{path}.run", "a Mech-Vision run is counted per project; give 'project' too")
    nth = raw.get("nth", 1)
    times = raw.get("times", 1 if "nth" in raw else None)
    return ErrorRule(cmd, code, raw.get("project"), raw.get("run"), nth, times, raw.get("description", ""))


def _build(doc: dict, default_name: str) -> Scene:
    found = _Problems()
    projects: dict[int, VisionProject] = {}
    for key, raw in (doc.get("projects") or {}).items():
        pid = int(key)
        pp = raw["output"] == "path_planning"
        runs = found.attempt(_runs, raw, f"projects.{key}", not pp, pp, f"project {pid}")
        projects[pid] = VisionProject(
            pid, raw["output"], runs or (), raw.get("name", ""),
            tuple(raw.get("recipes") or ()), bool(raw.get("read_object_dimensions", False)), raw.get("notify"))
    viz = VizProject()
    if "viz" in doc:
        raw = doc["viz"]
        viz_runs = found.attempt(_runs, raw, "viz", False, True, "the Mech-Viz project", False)
        properties = found.attempt(parse_property_config, raw.get("property_config", ""))
        viz = VizProject(
            bool(raw.get("auto_load", True)), viz_runs or (),
            MappingProxyType({int(k): v for k, v in (raw.get("branch_steps") or {}).items()}),
            MappingProxyType({int(k): v for k, v in (raw.get("index_steps") or {}).items()}),
            properties or PropertyConfig(), raw.get("notify"))
    calib = tuple(found.attempt(_calibration_point, p, f"calibration.points[{i}]")
                  for i, p in enumerate((doc.get("calibration") or {}).get("points") or ()))
    flags = doc.get("system_status") or {}
    system = SystemStatusFlags(flags.get("vision_open", True), flags.get("viz_open", True), flags.get("cameras_ok", True))
    errors = tuple(found.attempt(_error_rule, r, f"errors[{i}]") for i, r in enumerate(doc.get("errors") or ()))
    found.raise_any()
    return Scene(doc.get("name", default_name), doc.get("max_per_reply", cat.DEFAULT_MAX_PER_REPLY),
                 MappingProxyType(projects), viz, calib, system, errors, doc.get("euler", DEFAULT_CONVENTION),
                 doc.get("description", ""), MappingProxyType(doc), doc.get("vm_position", "remaining"))


def _calibration_point(raw: dict, path: str) -> CalibrationPoint:
    return CalibrationPoint(_pose6(_finite(raw["flange"], f"{path}.flange")),
                            _pose6(_finite(raw["joints"], f"{path}.joints")))


def _pose6(values: Iterable[float]) -> Pose6:
    """Six floats (the schema holds these lists to six numbers before the scene is built)."""
    a, b, c, d, e, f = map(float, values)
    return a, b, c, d, e, f


def _thaw(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _thaw(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_thaw(v) for v in obj]
    return obj

