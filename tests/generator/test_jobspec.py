"""Job specs: the examples validate, defaults apply, and every invalid spec names its field."""
from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml
from hypothesis import given, settings

from arcsmm.cli import main
from arcsmm.conformance.protocol import catalog
from arcsmm.generator.jobspec import (
    KINDS,
    VISION_SEND_POSE,
    VIZ_SEND_POSE,
    JobSpecError,
    job_schema,
    load_jobspec,
    parse_jobspec,
    validate_jobspec,
)

from ..support.jobspec_strategies import job_specs

EXAMPLES = Path(__file__).resolve().parents[2] / "generator" / "examples"

BASE: dict[str, Any] = {
    "arcsmm": 1, "name": "pick_parts", "kind": "vision_pick",
    "vision_system": {"host": "192.168.10.20"},
    "vision": {"project_id": 1},
    "robot": {"capture_jps_deg": [0, -15, 90, 15, 90, 0], "place_jps_deg": [90, -10, 85, 5, 90, 0],
              "gripper": {"do": 0}},
}


def spec_with(**changes) -> dict:
    """BASE with dotted-path changes; a value of None deletes the key."""
    d = copy.deepcopy(BASE)
    for path, value in changes.items():
        *parents, last = path.split("__")
        node = d
        for p in parents:
            node = node.setdefault(p, {})
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
    return d


def test_there_is_an_example_for_every_kind():
    kinds = {load_jobspec(p).kind for p in EXAMPLES.glob("*.yaml")}
    assert kinds == set(KINDS)


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.yaml")), ids=lambda p: p.stem)
def test_example_is_valid_and_named_for_its_kind(path):
    spec = load_jobspec(path)
    assert spec.kind == path.stem


def test_defaults_come_from_the_schema():
    spec = validate_jobspec(copy.deepcopy(BASE))
    assert spec.profile == "2.2"
    assert spec.cycles == 1
    assert spec.vision_system.port == 50000 and spec.vision_system.timeout_s == 10.0
    assert spec.vision.expected_points == 0 and spec.vision.send_pose == "current_position"
    assert spec.robot.speed.joint_deg_s == 60.0 and spec.robot.approach_mm == 50.0
    assert spec.robot.gripper.settle_s == 0.5
    assert (spec.on_error.policy, spec.on_error.retries) == ("halt", 3)
    assert spec.on_empty.policy == "end" and spec.on_empty.retries is None
    assert spec.log_prefix == "pick_parts"


def test_model_is_frozen() -> None:
    spec = validate_jobspec(copy.deepcopy(BASE))
    with pytest.raises(AttributeError):
        spec.name = "other"  # type: ignore[misc]


def test_yaml_profile_written_as_a_number_is_accepted():
    text = yaml.safe_dump(BASE) + "profile: 1.8\n"
    assert parse_jobspec(text).profile == "1.8"


def test_same_spec_in_yaml_and_json_with_10_or_10_0_hashes_the_same():
    a = parse_jobspec(yaml.safe_dump(spec_with(vision_system__timeout_s=10)))
    b = parse_jobspec(json.dumps(spec_with(vision_system__timeout_s=10.0)), fmt="json")
    c = validate_jobspec(spec_with(vision_system__timeout_s=11))
    assert a.sha256 == b.sha256 != c.sha256
    assert len(a.sha256) == 64


def test_schema_profiles_are_the_catalogue_profiles():
    # Text, and the numbers YAML reads from an unquoted 2.2 (accepted too).
    enum = job_schema()["properties"]["profile"]["enum"]
    assert [p for p in enum if isinstance(p, str)] == list(catalog.PROFILES)
    assert [p for p in enum if isinstance(p, float)] == [float(p) for p in catalog.PROFILES]


def _walk_properties(node, path=""):
    for key, sub in node.get("properties", {}).items():
        yield f"{path}{key}", sub
        yield from _walk_properties(sub, f"{path}{key}.")
        if isinstance(sub.get("items"), dict):
            yield from _walk_properties(sub["items"], f"{path}{key}[].")
    for key, sub in node.get("$defs", {}).items():
        yield from _walk_properties(sub, f"$defs.{key}.")


def _subschema(sub):
    # A property's schema on its own, with the root's $defs for its $refs.
    return {"$defs": job_schema()["$defs"], **sub}


def test_every_schema_property_has_a_title_description_and_valid_examples_and_objects_forbid_unknown_keys():
    schema = job_schema()
    for path, sub in _walk_properties(schema):
        assert sub.get("title") and sub.get("description"), f"{path} has no title or description"
        assert sub.get("examples"), f"{path} has no examples"
        validator = jsonschema.Draft202012Validator(_subschema(sub))
        for example in sub["examples"]:
            assert validator.is_valid(example), f"{path}: example {example!r} is not valid"
        if sub.get("type") == "object":
            assert sub.get("additionalProperties") is False, path
    assert schema["additionalProperties"] is False


INVALID: list[tuple[dict[str, Any], str, str]] = [
    # (changes, field, words in the message)
    ({"name": None}, "name", "required"),
    ({"vision__project_id": None}, "vision.project_id", "required"),
    ({"vision": None}, "vision", "required for kind vision_pick"),
    ({"kind": "vision_dance"}, "kind", "one of"),
    ({"name": "3pick"}, "name", "Lua identifier"),
    ({"name": "pick-parts"}, "name", "Lua identifier"),
    ({"name": "pick\n"}, "name", "Lua identifier"),
    ({"name": "end"}, "name", "keyword"),
    ({"name": "moveJoint"}, "name", "ARCS"),
    ({"name": "mm_pick"}, "name", "mm_"),
    ({"vision__project_id": 100}, "vision.project_id", "at most 99"),
    ({"vision__project_id": 0}, "vision.project_id", "at least 1"),
    ({"vision__project_id": "1"}, "vision.project_id", "must be an integer, got a string"),
    ({"vision__recipe_id": 1.5}, "vision.recipe_id", "integer"),
    ({"vision_system__port": 70000}, "vision_system.port", "at most 65535"),
    ({"vision_system__host": ""}, "vision_system.host", "length"),
    ({"cycles": -1}, "cycles", "at least 0"),
    ({"arcsmm": 2}, "arcsmm", "must be 1"),
    ({"vision__projetc_id": 1}, "vision.projetc_id", "did you mean 'project_id'"),
    # One mistake, one line: the typo's "did you mean" stands for the missing key's "is required".
    ({"vision__project_id": None, "vision__projetc_id": 1}, "vision.projetc_id", "did you mean 'project_id'"),
    ({"robot__capture_jps_deg": [0, 0, 0, 0, 0]}, "robot.capture_jps_deg", "exactly 6 joint values, got 5"),
    ({"robot__capture_jps_deg": [0, 0, 0, 0, 0, "x"]}, "robot.capture_jps_deg[5]", "number"),
    ({"robot__place_jps_deg": None}, "robot.place_jps_deg", "required"),
    ({"robot__gripper": None}, "robot.gripper", "required"),
    ({"robot__gripper__do": 16}, "robot.gripper.do", "at most 15"),
    ({"robot__blend_mm": 0.5}, "robot.blend_mm", "0 (no blend) or at least 1 mm"),
    ({"vision__send_pose": "predefined_jps"}, "vision.predefined_jps_deg", "required with send_pose predefined_jps"),
    ({"vision__send_pose": "predefined_jps", "vision__predefined_jps_deg": [0, 0, 0, 0, 0]},
     "vision.predefined_jps_deg", "exactly 6 joint values, got 5"),
    ({"vision__predefined_jps_deg": [0] * 6}, "vision.predefined_jps_deg", "only used with send_pose predefined_jps"),
    ({"profile": "1.6", "vision__send_pose": "predefined_jps", "vision__predefined_jps_deg": [0] * 6},
     "vision.send_pose", "does not exist in profile 1.6"),
    ({"profile": "3.0"}, "profile", "one of"),
    ({"vision__path_pose": "joints"}, "vision.path_pose", "only used by path kinds"),
    ({"viz": {"path_pose": "joints"}}, "viz", "not used by kind vision_pick"),
    ({"on_error__policy": "ignore"}, "on_error.policy", "one of"),
    ({"on_empty__retries": 2}, "on_empty.retries", "only used with policy retry"),
    ({"robot__approach_mm": float("inf")}, "robot.approach_mm", "finite"),
    ({"vision__box_size_mm": [10, 0, 5]}, "vision.box_size_mm[1]", "greater than 0"),
    ({"label_names": [{"label": 1, "name": "a"}, {"label": 1, "name": "b"}]}, "label_names[1].label", "named twice"),
    # The adversarial probe's (tests/test_hostile_input.py) that reach validation.
    ({"vision__project_id": 1.0}, "vision.project_id", "must be an integer, got 1.0"),
    ({"vision_system__timeout_s": 1e-7}, "vision_system.timeout_s", "must be at least 0.001"),
    ({"on_error": {"policy": "retry", "delay_s": 0.0004}}, "on_error.delay_s", "must be 0 or at least 0.001 s"),
    ({"robot__gripper__settle_s": 0.0009}, "robot.gripper.settle_s", "must be 0 or at least 0.001 s"),
    ({"name": "mm_pick_2"}, "name", "belong to the mm_* library"),
    ({"on_empty": {"policy": "retry", "retries": 0}}, "on_empty.retries", "at least 1"),
]


@pytest.mark.parametrize("changes,field,words", INVALID, ids=[f for _, f, _ in INVALID])
def test_invalid_spec_names_the_field(changes, field, words):
    with pytest.raises(JobSpecError) as info:
        validate_jobspec(spec_with(**changes))
    assert [p.field for p in info.value.problems] == [field]     # one mistake, one problem
    assert words in info.value.message
    assert str(info.value) == f"{field}: {info.value.message}"


VIZ: dict[str, Any] = {"arcsmm": 1, "name": "v", "kind": "viz_path", "vision_system": {"host": "h"},
       "viz": {"path_pose": "joints"}, "robot": {"capture_jps_deg": [0] * 6}}


VIZ_INVALID: list[tuple[dict[str, Any], str, str]] = [
    ({"path_pose": None}, "viz.path_pose", "required for kind viz_path"),
    ({"plan_format": 2}, "viz.plan_format", "only used by kind viz_plan"),
    ({"send_pose": "current_flange_pose"}, "viz.send_pose", "one of"),
    ({"set_properties": [1], "read_properties": [2, 1]}, "viz.read_properties[1]", "either a write or a read"),
    ({"set_properties": [1, 1]}, "viz.set_properties", "repeat"),
    ({"index": {"step_id": 3}}, "viz.index.index", "required"),
    ({"branch": {"step_id": 1, "exit": 0}}, "viz.branch.exit", "at least 1"),
    ({"send_pose": "predefined_jps"}, "viz.predefined_jps_deg", "required with send_pose predefined_jps"),
]


def viz_with(viz: dict) -> dict:
    d = copy.deepcopy(VIZ)
    for k, v in viz.items():
        if v is None:
            d["viz"].pop(k, None)
        else:
            d["viz"][k] = v
    return d


@pytest.mark.parametrize("viz,field,words", VIZ_INVALID, ids=[f for _, f, _ in VIZ_INVALID])
def test_invalid_viz_section_names_the_field(viz, field, words):
    with pytest.raises(JobSpecError) as info:
        validate_jobspec(viz_with(viz))
    assert [p.field for p in info.value.problems] == [field]
    assert (info.value.field, words in info.value.message) == (field, True), info.value.message


def test_viz_plan_needs_plan_format_and_a_matching_path_pose():
    d = copy.deepcopy(VIZ) | {"kind": "viz_plan"}
    with pytest.raises(JobSpecError) as info:
        validate_jobspec(d)
    assert info.value.field == "viz.plan_format"
    d["viz"] = {"plan_format": 3, "path_pose": "tool_pose"}
    with pytest.raises(JobSpecError) as info:
        validate_jobspec(d)
    assert info.value.field == "viz.path_pose" and "joints" in info.value.message
    d["viz"] = {"plan_format": 4}
    assert validate_jobspec(d).path_pose_type == 2


def test_calibration_needs_its_section_and_no_robot():
    d = {"arcsmm": 1, "name": "cal", "kind": "calibration", "vision_system": {"host": "h"}}
    with pytest.raises(JobSpecError) as info:
        validate_jobspec(d)
    assert info.value.field == "calibration"
    spec = validate_jobspec(d | {"calibration": {}})
    assert spec.robot is None and spec.calibration.move_type_code == 2 and spec.calibration.wait_s == 2.0


def test_not_a_mapping_and_broken_yaml_are_spec_errors(tmp_path):
    with pytest.raises(JobSpecError) as info:
        parse_jobspec("- a\n- b\n")
    assert info.value.field == "spec" and "mapping" in info.value.message
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(JobSpecError) as info:
        load_jobspec(bad)
    assert info.value.lines() == [f"{bad}:2:1: not valid YAML: while parsing a flow sequence; expected ',' or "
                                  "']', but got '<stream end>'"]
    with pytest.raises(JobSpecError) as info:
        load_jobspec(tmp_path / "missing.yaml")
    assert info.value.message == "not found"


def test_yaml_object_tags_are_refused():
    with pytest.raises(JobSpecError):
        parse_jobspec("!!python/object/apply:os.system ['true']\n")


@settings(max_examples=60, deadline=None)
@given(job_specs())
def test_random_valid_specs_validate(doc):
    spec = validate_jobspec(doc)
    assert spec.kind == doc["kind"] and spec.name == doc["name"]


def test_docs_describe_every_schema_key():
    doc = (Path(__file__).resolve().parents[2] / "docs" / "job-spec.md").read_text("utf-8")
    for path, _ in _walk_properties(job_schema()):
        if not path.startswith("$defs"):
            assert f"`{path}`" in doc, f"docs/job-spec.md does not describe {path}"


def test_a_json_file_loads_like_its_yaml_twin(tmp_path):
    yaml_path = EXAMPLES / "viz_plan.yaml"
    json_path = tmp_path / "viz_plan.json"
    json_path.write_text(json.dumps(yaml.safe_load(yaml_path.read_text())))
    assert load_jobspec(json_path) == load_jobspec(yaml_path)


# ------------------------------------------------------------------ feedback like an editor's
FIVE_MISTAKES = """\
arcsmm: 1
name: 3pick
kind: vision_pick
vision_system:
  host: 192.168.10.20
  port: 70000
vision:
  project_id: 1
  send_pose: current_positon
robot:
  capture_jps_deg: [0, -15, 90, 15, 90]
  place_jps_deg: [90, -10, 85, 5, 90, 0]
  gripper: {do: 0, settle: 0.5}
"""


def test_a_spec_with_five_mistakes_gets_five_lines_with_their_positions(tmp_path, capsys):
    path = tmp_path / "job.yaml"
    path.write_text(FIVE_MISTAKES)
    assert main(["generate", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "Traceback" not in captured.err
    assert captured.err.splitlines() == [
        f"{path}:2:7: name: must be a Lua identifier (letters, digits, _; not starting with a digit), got '3pick'",
        f"{path}:6:9: vision_system.port: must be at most 65535, got 70000",
        f"{path}:9:14: vision.send_pose: must be one of 'none', 'current_position', 'current_flange_pose', "
        "'predefined_jps', got 'current_positon' (did you mean 'current_position'?)",
        f"{path}:11:20: robot.capture_jps_deg: needs exactly 6 joint values, got 5",
        f"{path}:13:20: robot.gripper.settle: unknown key (did you mean 'settle_s'?)",
    ]


def test_an_unknown_kind_gets_a_suggestion():
    with pytest.raises(JobSpecError) as info:
        parse_jobspec(yaml.safe_dump(spec_with(kind="vision_pik"), sort_keys=False), source="job.yaml")
    assert info.value.lines() == ["job.yaml:3:7: kind: must be one of 'vision_pick', 'vision_custom', 'vision_path', "
                                  "'vision_plan', 'viz_path', 'viz_plan', 'calibration', got 'vision_pik' "
                                  "(did you mean 'vision_pick'?)"]


def test_a_json_spec_gets_positions_too():
    text = '{"arcsmm": 1, "name": "v", "kind": "viz_plan",\n "vision_system": {"host": "h"},\n' \
           ' "viz": {"plan_format": 3, "path_pose": "tool_pose"}, "robot": {}}\n'
    with pytest.raises(JobSpecError) as info:
        parse_jobspec(text, fmt="json", source="v.json")
    assert info.value.lines() == ["v.json:3:41: viz.path_pose: plan_format 1 and 3 deliver joints, got 'tool_pose'",
                                  "v.json:3:55: robot.capture_jps_deg: is required for kind viz_plan"]


def test_a_problem_behind_an_alias_points_at_the_anchor_and_the_bounds_still_hold():
    text = yaml.safe_dump(BASE, sort_keys=False).replace(
        "capture_jps_deg:\n  - 0\n  - -15\n  - 90\n  - 15\n  - 90\n  - 0\n", "capture_jps_deg: &home [0, 0, 0, 0, 0]\n")
    text = text.replace("place_jps_deg:\n  - 90\n  - -10\n  - 85\n  - 5\n  - 90\n  - 0\n", "place_jps_deg: *home\n")
    assert "*home" in text
    with pytest.raises(JobSpecError) as info:
        parse_jobspec(text, source="j.yaml")
    line = text.splitlines().index("  capture_jps_deg: &home [0, 0, 0, 0, 0]") + 1
    assert info.value.lines() == [f"j.yaml:{line}:20: robot.capture_jps_deg: needs exactly 6 joint values, got 5",
                                  f"j.yaml:{line}:20: robot.place_jps_deg: needs exactly 6 joint values, got 5"]


def test_the_schema_rule_on_profiles_agrees_with_the_catalogue():
    # The schema states which send_pose a profile lacks; the catalogue is where pose types live.
    validator = jsonschema.Draft202012Validator(job_schema())
    for profile, spec in catalog.PROFILES.items():
        for send, code in VISION_SEND_POSE.items():
            doc = spec_with(profile=profile, vision__send_pose=send, vision__predefined_jps_deg=[0] * 6
                            if send == "predefined_jps" else None)
            assert validator.is_valid(doc) == (code in spec.vision_pose_types), (profile, send)
        for send, code in VIZ_SEND_POSE.items():
            doc = viz_with({"send_pose": send, "predefined_jps_deg": [0] * 6 if send == "predefined_jps" else None})
            assert validator.is_valid(doc | {"profile": profile}) == (code in spec.viz_pose_types), (profile, send)


def _suite_specs() -> dict[str, dict]:
    """Every spec of this file: the examples, and every invalid one."""
    specs = {f"example {p.stem}": yaml.safe_load(p.read_text("utf-8")) for p in sorted(EXAMPLES.glob("*.yaml"))}
    cases = [(f"{field}: {words}", spec_with(**changes)) for changes, field, words in INVALID]
    cases += [(f"{field}: {words}", viz_with(viz)) for viz, field, words in VIZ_INVALID]
    for case, doc in cases:
        specs[case if case not in specs else f"{case} ({sum(k.startswith(case) for k in specs) + 1})"] = doc
    assert len(specs) == len(cases) + len(list(EXAMPLES.glob("*.yaml")))
    specs |= {
        "viz_plan without plan_format": copy.deepcopy(VIZ) | {"kind": "viz_plan"},
        "viz_plan 3 with tool_pose": copy.deepcopy(VIZ) | {"kind": "viz_plan", "viz": {"plan_format": 3,
                                                                                     "path_pose": "tool_pose"}},
        "calibration without its section": {"arcsmm": 1, "name": "cal", "kind": "calibration",
                                            "vision_system": {"host": "h"}},
        "five mistakes": yaml.safe_load(FIVE_MISTAKES),
        "profile written as a number": spec_with(profile=1.8),
    }
    return specs


# Where `generate` refuses and a schema cannot: keep this short, each with its reason.
EDITOR_IS_SILENT = {
    "name: keyword": "998 reserved names (Lua, ARCS API, the program's own) come from arcs_api.json; "
                     "the schema would hold a second copy of the API catalogue",
    "name: ARCS": "the same: a name of the ARCS API",
    "viz.read_properties[1]: either a write or a read": "an ID in two lists: JSON Schema compares no two arrays",
    "label_names[1].label: named twice": "uniqueItems compares whole items, not one key of them",
    "vision.project_id: must be an integer, got 1.0": "JSON Schema's integer is any number with a zero fraction",
}


def test_the_schema_alone_and_generate_agree_on_every_spec_of_the_suite(tmp_path, capsys):
    editor = jsonschema.Draft202012Validator(job_schema())      # what an editor does with the schema
    disagree = {}
    for i, (case, doc) in enumerate(_suite_specs().items()):
        path = tmp_path / f"spec{i}.yaml"
        path.write_text(yaml.safe_dump(doc), encoding="utf-8")
        accepted_by_generate = main(["generate", str(path), "-o", str(tmp_path / "out.lua")]) == 0
        capsys.readouterr()
        if editor.is_valid(yaml.safe_load(path.read_text("utf-8"))) != accepted_by_generate:
            disagree[case] = accepted_by_generate
    assert disagree == {case: False for case in EDITOR_IS_SILENT}


def test_many_problems_are_found_in_linear_time_and_the_first_50_are_printed():
    """Position lookup is indexed (no scan of a mapping per problem) and the output is capped: a spec
    with 50,000 unknown keys (20,000 took 70 s before) gives 50 lines and "and N more"."""
    import time

    from arcsmm.generator.jobspec import JobSpecError, parse_jobspec
    base = (EXAMPLES / "vision_pick.yaml").read_text(encoding="utf-8")
    text = base + "".join(f"unknown_key_{i}: 1\n" for i in range(50_000))
    started = time.monotonic()
    with pytest.raises(JobSpecError) as info:
        parse_jobspec(text, source="many.yaml")
    lines = info.value.lines()
    assert time.monotonic() - started < 20
    assert len(lines) == 51 and lines[-1] == ("many.yaml: and 49950 more problems (fix these first; the count "
                                              "is of the whole document)")
    assert lines[0].startswith("many.yaml:") and "unknown_key_0: unknown key" in lines[0]
    assert len(str(info.value)) < 2000
