"""Scenes: the published schema, the built-ins, and errors that name the field."""
from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.protocol import poses
from arcsmm.conformance.vision.scene import SceneError, parse_scene, scene_from_document, schema
from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.vision.system import VisionSystem

DATA = Path(__file__).resolve().parents[2] / "conformance" / "data"
from arcsmm.conformance.protocol.clock import WallClock

Z6 = ",".join(["0"] * 6)
WP = {"joints": [0] * 6, "tcp": [0, 0, 0, 180, 0, 0]}


def _walk_objects(node, path="$"):
    if isinstance(node, dict):
        if node.get("type") == "object" or "properties" in node:
            yield path, node
        for k, v in node.items():
            yield from _walk_objects(v, f"{path}.{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _walk_objects(v, f"{path}[{i}]")


def test_schema_is_valid_draft_2020_12():
    s = schema()
    assert s["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(s)


def test_every_schema_property_has_a_description_and_objects_are_closed():
    for path, node in _walk_objects(schema()):
        for name, prop in node.get("properties", {}).items():
            assert prop.get("description"), f"{path}.properties.{name} has no description"
        if "properties" in node:
            assert node.get("additionalProperties") is False, f"{path} allows unknown keys"


def test_schema_limits_agree_with_the_catalogue_and_poses():
    s = schema()
    assert s["properties"]["max_per_reply"]["maximum"] == cat.MAX_PER_REPLY_LIMIT
    assert set(s["properties"]["euler"]["enum"]) == set(poses.CONVENTIONS)
    assert s["$defs"]["do_list"]["maxItems"] == cat.DO_LIST_LEN
    assert s["$defs"]["waypoint"]["properties"]["plan"]["minItems"] == cat.PLAN_DATA_LEN


@pytest.mark.parametrize("name", ["demo", "certification"])
def test_builtin_scenes_load_from_package_data(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)            # not read from the source tree's working directory
    scene = load_scene(name)
    assert scene.name == name
    jsonschema.validate(json.loads(scene.to_json()), schema())


def test_demo_scene_is_a_small_cell():
    demo = load_scene("demo")
    assert len(demo.projects[1].runs[0].objects) == 7 and demo.projects[1].recipes
    assert len({o.pose[3:] for o in demo.projects[1].runs[0].objects}) > 3     # varied orientations
    path = demo.viz.runs[0].path
    assert 5 <= len(path) <= 8 and sum(w.vision_move for w in path) == 1
    assert demo.viz.branch_steps and demo.viz.index_steps and demo.viz.property_config.reads
    assert demo.calibration and demo.projects[1].notify


def test_scene_loads_from_yaml_and_json_paths(tmp_path):
    doc = {"name": "x", "projects": {"5": {"output": "vision_points", "results": {"objects": []}}}}
    (tmp_path / "s.json").write_text(json.dumps(doc))
    (tmp_path / "s.yaml").write_text("projects:\n  5: {output: vision_points, results: {objects: []}}\n")
    assert set(load_scene(tmp_path / "s.json").projects) == {5}
    assert set(load_scene(str(tmp_path / "s.yaml")).projects) == {5}


def test_missing_file_is_a_scene_error(tmp_path):
    with pytest.raises(SceneError, match="scene file not found"):
        load_scene(tmp_path / "nope.yaml")


def test_invalid_yaml_is_a_scene_error():
    with pytest.raises(SceneError, match="not valid YAML"):
        parse_scene("projects: [1, 2\n")


def _err(doc) -> SceneError:
    with pytest.raises(SceneError) as info:
        scene_from_document(doc)
    return info.value


@pytest.mark.parametrize("doc,path,words", [
    ({"bogus": 1}, "bogus", "unknown key"),
    ({"max_per_reply": 31}, "max_per_reply", "at most 30, got 31"),
    ({"projects": {100: {"output": "vision_points", "results": {}}}}, "projects.100", "not a valid key"),
    ({"projects": {1: {"output": "vision_points", "recipes": [0], "results": {}}}}, "projects.1.recipes[0]", "at least 1"),
    ({"projects": {1: {"output": "points", "results": {}}}}, "projects.1.output", "did you mean 'vision_points'"),
    ({"projects": {1: {"output": "vision_points", "results": {"objects": [{"pose": [0, 0, 0, 1]}]}}}},
     "projects.1.results.objects[0].pose", "exactly 7 values, got 4"),
    ({"projects": {1: {"output": "vision_points", "results": {"objects": [{"pose": [0, 0, 0, 0, 0, 0, 0]}]}}}},
     "projects.1.results.objects[0].pose", "norm"),
    ({"projects": {1: {"output": "vision_points"}}}, "projects.1", "needs 'results'"),
    ({"projects": {1: {"output": "vision_points", "results": {}, "runs": [{}]}}}, "projects.1.runs", "not both"),
    ({"projects": {1: {"output": "vision_points", "results": {"path": [WP]}}}}, "projects.1.results.path",
     "no Path Planning"),
    ({"projects": {1: {"output": "path_planning", "results": {"path": [dict(WP, vision_move=True)] * 2}}}},
     "projects.1.results.path[1].vision_move", "at most one"),
    ({"viz": {"results": {"path": [dict(WP, plan=[0] * 21)]}}}, "viz.results.path[0].plan", "Vision Move"),
    ({"viz": {"results": {"path": [dict(WP, joints=[0, 0, 400, 0, 0, 0])]}}}, "viz.results.path[0].joints[2]", "360"),
    ({"viz": {"results": {"do_list": [1000]}}}, "viz.results.do_list[0]", "at most 999"),
    ({"viz": {"branch_steps": {"x": 2}}}, "viz.branch_steps.x", "not a valid key"),
    ({"viz": {"property_config": "# ok\nwrite,1,3,speed\n"}}, "viz.property_config line 2", "5 fields"),
    ({"viz": {"property_config": "read,1,3,a\nread,1,3,b\n"}}, "viz.property_config line 2", "unique"),
    ({"viz": {"property_config": "write,1,3,a,1\nread,1,3,a\n"}}, "viz.property_config line 2", "write ID"),
    ({"viz": {"property_config": "set,1,3,a,1\n"}}, "viz.property_config line 1", "'write' or 'read'"),
    ({"viz": {"property_config": "write,0,3,a,1\n"}}, "viz.property_config line 1", "positive integer"),
    ({"viz": {"property_config": "read,1_0,3,a\n"}}, "viz.property_config line 1", "are integers"),
    ({"errors": [{"command": 601, "status": 3006}]}, "errors[0].command", "never answers"),
    ({"errors": [{"command": 101, "status": 1102}]}, "errors[0].status", "not an error code"),
    ({"errors": [{"command": 205, "status": 1023}]}, "errors[0].status", "2001"),
    # 3097-3099 are robot-local (protocol.md §6): no scene may send one, on any command.
    ({"errors": [{"command": 205, "status": 3097}]}, "errors[0].status", "not an error code"),
    ({"errors": [{"command": 102, "status": 3097}]}, "errors[0].status", "not an error code"),
    ({"errors": [{"command": 701, "status": 3099}]}, "errors[0].status", "not an error code"),
    ({"errors": [{"command": 205, "project": 1, "status": 2004}]}, "errors[0].project", "no project"),
    ({"errors": [{"command": 102, "run": 1, "status": 1002}]}, "errors[0].run", "give 'project'"),
    ({"errors": [{"command": 101}]}, "errors[0].status", "is required"),
])
def test_scene_errors_name_the_field(doc, path, words):
    err = _err(doc)
    assert err.path == path, str(err)
    assert words in str(err), str(err)


def test_custom_ports_concatenate_in_alphabetical_order():
    scene = scene_from_document({"projects": {1: {"output": "vision_points", "results": {"objects": [
        {"pose": [0, 0, 0, 1, 0, 0, 0], "custom": {"zeta": [1], "alpha": [2, 3], "Mid": [4]}}]}}}})
    assert scene.projects[1].runs[0].objects[0].custom == (4, 2, 3, 1)    # "Mid" < "alpha" < "zeta"


def test_runs_list_gives_each_run_its_result_and_cycles():
    runs = [{"objects": [{"pose": [0, 0, 0, 1, 0, 0, 0], "label": n}] * n} for n in (1, 2)]
    vs = VisionSystem(scene_from_document({"projects": {1: {"output": "vision_points", "runs": runs}}}), clock=WallClock())
    counts = []
    for _ in range(3):
        vs.handle_frame(f"101,1,0,0,{Z6}\r".encode())
        counts.append(vs.handle_frame(b"102,1\r").split(b",")[3])
    assert counts == [b"1", b"2", b"1"]


def test_empty_scene_has_defaults():
    scene = scene_from_document({})
    assert scene.max_per_reply == cat.DEFAULT_MAX_PER_REPLY and scene.euler == "sxyz"
    assert not scene.viz.auto_load and scene.projects == {} and scene.errors == ()


def test_error_rule_nth_defaults_to_once_and_plain_rule_to_every_time():
    scene = scene_from_document({"errors": [{"command": 901, "status": 3006, "nth": 3},
                                            {"command": 901, "status": 3006}]})
    once, always = scene.errors
    assert [once.fires_on(i) for i in (1, 2, 3, 4)] == [False, False, True, False]
    assert all(always.fires_on(i) for i in (1, 2, 100))


def test_property_config_comments_are_whole_lines_and_a_hash_inside_a_value_is_kept():
    # The vendor's page: "lines starting with '#' are comments"; a '#' after the start is data.
    text = "# a comment\n   # an indented comment\nwrite,1,3,bin,tray#2\nwrite,1,3,speed,50\nread,2,3,speed\n"
    config = scene_from_document({"viz": {"property_config": text}}).viz.property_config
    assert [value for _, key, value in config.writes[1] if key == "bin"] == ["tray#2"]
    assert config.reads == {2: (3, "speed")}


def test_property_config_values_are_numbers_and_a_read_value_must_be_one():
    text = "write,1,3,speed,50\nwrite,1,3,scale,0.5\nwrite,1,4,mode,fast\nread,2,3,speed\nread,3,3,scale\n"
    config = scene_from_document({"viz": {"property_config": text}}).viz.property_config
    assert config.writes[1] == ((3, "speed", 50), (3, "scale", 0.5), (4, "mode", "fast"))   # 208 may set text
    err = _err({"viz": {"property_config": "write,1,4,mode,fast\nread,2,4,mode\n"}})
    assert err.path == "viz.property_config line 1" and "207 answers numbers" in str(err), str(err)


def test_a_speed_may_be_a_number_not_only_an_integer():
    scene = scene_from_document({"projects": {1: {"output": "vision_points", "results": {"objects": [
        {"pose": [0, 0, 0, 1, 0, 0, 0], "speed": 12.5}]}}}, "viz": {"results": {"path": [dict(WP, speed=37.5)]}}})
    assert scene.projects[1].runs[0].objects[0].speed == 12.5 and scene.viz.runs[0].path[0].speed == 37.5
    assert _err({"viz": {"results": {"path": [dict(WP, speed=100.5)]}}}).path == "viz.results.path[0].speed"


BAD_SCENE = """\
name: cell
max_per_reply: 31
projects:
  1:
    output: vision_point
    results: {objects: []}
  2:
    output: vision_points
    recipes: [0]
    results: {objects: []}
viz:
  auto_laod: true
"""


@pytest.mark.parametrize("command", ["serve", "run"])
def test_a_scene_file_gets_every_schema_problem_as_file_line_col(command, tmp_path, capsys):
    from arcsmm.cli import main
    path = tmp_path / "scene.yaml"
    path.write_text(BAD_SCENE)
    job = Path(__file__).resolve().parents[2] / "generator" / "examples" / "vision_pick.yaml"
    args = {"serve": ["--port", "0"], "run": [str(job), "--trace", str(tmp_path / "t.mcap")]}[command]
    assert main([command, *args, "--scene", str(path)]) == 2
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    assert captured.err.splitlines() == [
        f"{path}:2:16: max_per_reply: must be at most 30, got 31",
        f"{path}:5:13: projects.1.output: must be one of 'vision_points', 'path_planning', got 'vision_point' "
        "(did you mean 'vision_points'?)",
        f"{path}:9:15: projects.2.recipes[0]: must be at least 1, got 0",
        f"{path}:12:3: viz.auto_laod: unknown key (did you mean 'auto_load'?)",
    ]


def test_a_rule_past_the_schema_is_placed_too_and_json_scenes_get_positions():
    text = '{"projects": {"1": {"output": "vision_points",\n  "results": {"path": [%s]}}}}' % json.dumps(WP)
    with pytest.raises(SceneError) as info:
        parse_scene(text, "s.json", fmt="json")
    assert info.value.lines() == ["s.json:2:23: projects.1.results.path: project 1 has no Path Planning step "
                                  "(output: vision_points); give 'objects'"]
    with pytest.raises(SceneError) as info:
        parse_scene("name: x\nviz:\n  property_config: |\n    write,1,3,a\n", "s.yaml")
    assert info.value.lines() == ["s.yaml:3:20: viz.property_config line 1: expected write,configId,stepId,key,value "
                                  "(5 fields), got 4"]
    with pytest.raises(SceneError) as info:
        parse_scene("projects: {1: [x\n", "s.yaml")
    assert info.value.lines()[0].startswith("s.yaml:2:1: not valid YAML: ")


PAST_THE_SCHEMA = """\
name: cell
projects:
  1:
    output: vision_points
    results:
      objects:
        - {pose: [650, 0, 310, 1, 0, 0, 0]}
        - {pose: [650, 0, 310, 0, 0, 0, 0]}
        - {pose: [650, 0, 310, 2, 0, 0, 0]}
      path: [{joints: [0, 0, 0, 0, 0, 0], tcp: [0, 0, 0, 180, 0, 0]}]
viz:
  property_config: |
    write,1,3,speed,80
    wirte,2,3,acc,50
    read,1,3,speed
errors:
  - {command: 601, status: 1001}
"""


def test_every_problem_past_the_schema_is_reported_in_one_run():
    with pytest.raises(SceneError) as info:
        parse_scene(PAST_THE_SCHEMA, "s.yaml")
    assert info.value.lines() == [
        "s.yaml:8:18: projects.1.results.objects[1].pose: quaternion (qw, qx, qy, qz) = (0, 0, 0, 0) has norm "
        "0.0000, expected unit length (is qw first?)",
        "s.yaml:9:18: projects.1.results.objects[2].pose: quaternion (qw, qx, qy, qz) = (2, 0, 0, 0) has norm "
        "2.0000, expected unit length (is qw first?)",
        "s.yaml:10:13: projects.1.results.path: project 1 has no Path Planning step (output: vision_points); "
        "give 'objects'",
        "s.yaml:12:20: viz.property_config line 2: 'wirte': a line starts with 'write' or 'read'",
        "s.yaml:12:20: viz.property_config line 3: config ID 1 is already a write ID",
        "s.yaml:17:15: errors[0].command: 601 never answers an error (protocol.md §4)",
    ]


@pytest.mark.parametrize("old, new, words", [
    ("speed: 50, label: 0}", "speed: .nan, label: 0}", "path[0].speed: must be a finite number within +-1e+09, got nan"),
    ("0.92388, 0, 0, -0.382683]", "1.0e+300, 0, 0, -0.382683]", "objects[0].pose[3]: must be a finite number"),
    ("max_per_reply: 20", "max_per_reply: 20\nmax_per_reply: 10", "key 'max_per_reply' appears twice"),
])
def test_scene_numbers_are_finite_and_bounded_and_keys_said_once(old, new, words):
    """NaN passes every minimum and maximum of a schema, 1e300 overflows the pose maths: both are
    refused at load with their place, as is a key written twice (YAML would keep the last)."""
    text = (DATA / "scene_certification.yaml").read_text(encoding="utf-8")
    assert text.count(old) >= 1
    with pytest.raises(SceneError) as info:
        parse_scene(text.replace(old, new, 1), "s.yaml")
    lines = info.value.lines()
    assert any(words in line and line.startswith("s.yaml:") for line in lines), lines


def test_a_property_config_of_100000_digits_is_one_bounded_line():
    text = (DATA / "scene_certification.yaml").read_text(encoding="utf-8")
    text = text.replace("property_config: |\n", "property_config: |\n    a.b=" + "9" * 100_000 + "\n", 1)
    with pytest.raises(SceneError) as info:
        parse_scene(text, "s.yaml")
    assert all(len(line) < 500 for line in info.value.lines())
