"""Rendering: every kind compiles (and lints clean), output is deterministic, user strings and
numbers survive the trip into Lua literals byte for byte."""
from __future__ import annotations

import copy
import math
import re
from pathlib import Path

import jinja2
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lupa import lua53

from arcsmm import __version__
from arcsmm.commands.generate import generate
from arcsmm.conformance.arcs.runtime import ArcsRuntime
from arcsmm.generator.jobspec import load_jobspec, validate_jobspec
from arcsmm.generator.lint import lint_source, luacheck_path
from arcsmm.generator.lua_names import PROGRAM_LOCALS
from arcsmm.generator.render import environment, library_text, lua_int, lua_num, lua_str, render_program

from ..support.jobspec_strategies import free_text, job_specs

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "generator" / "examples").glob("*.yaml"))
HAVE_LUACHECK = luacheck_path() is not None


def bytes_lua() -> lua53.LuaRuntime:
    # encoding=None: Lua strings come back as bytes, so the comparison is byte for byte.
    # types-lupa's __new__ lists only unpack_returned_tuples; lupa takes every option its docs name
    return lua53.LuaRuntime(encoding=None, register_eval=False)  # type: ignore[call-arg]


def assert_clean(text: str, name: str) -> None:
    result = lint_source(text, name)
    assert result.compiled, result.report()
    assert result.ok, result.report()
    assert result.luacheck_ran == HAVE_LUACHECK


@pytest.mark.parametrize("mode", ["embed", "external"])
@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_every_example_compiles_and_lints_clean(path, mode):
    text = generate(path, mode)
    assert_clean(text, f"{path.stem}.lua")


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_same_spec_gives_the_same_bytes(path):
    assert generate(path) == generate(load_jobspec(path))
    assert generate(path, "external") == generate(path, "external")


def test_header_names_version_profile_and_hash_and_no_time():
    spec = load_jobspec(EXAMPLES[0])
    text = render_program(spec)
    header = text.split("\n", 6)[:5]
    assert any(f"arcsmm {__version__}" in line for line in header)
    assert any(f"profile: {spec.profile}" in line for line in header)
    assert any(spec.sha256 in line for line in header)
    assert not re.search(r"\d{4}-\d{2}-\d{2}|\d{2}:\d{2}:\d{2}", "\n".join(header))


def test_embed_carries_the_library_and_external_requires_it():
    spec = load_jobspec(EXAMPLES[0])
    embedded = render_program(spec, "embed")
    external = render_program(spec, "external")
    assert library_text() in embedded
    assert 'require("mm_arcs")' in external and "local function mm_start_vision" not in external
    with pytest.raises(ValueError):
        render_program(spec, "inline")


def test_programs_follow_arcs_structure():
    text = generate(next(p for p in EXAMPLES if p.stem == "vision_pick"), "external")
    init = text.index("mm_init_socket(VISION_HOST")
    # Before Start runs before the one program function call, which is the last line.
    assert text.rstrip().splitlines()[-1] == "pick_parts()"
    assert init < text.rindex("pick_parts()")
    # The prologue selects the robot before anything calls the API (arcs-api.md §1).
    assert text.index('local _ENV = sched.select_robot(1)') < text.index('= require("mm_arcs")') < init
    # capture move and wait come before 101 (the robot pose sent is the one reached)
    assert text.index("move_joints_deg(CAPTURE_JPS_DEG, 0.0)\n  wait_at_target()") < text.index(
        "mm_start_vision(")
    # waitForMotionComplete is the program's own, as AUBOScope writes it; sleep and halt are sched's.
    assert "local function waitForMotionComplete()\n  while getQueueSize() > 0 or not isSteady() do\n" \
           "    sched.sync()" in text
    assert not re.search(r"(?<![.\w])(sleep|halt|sync)\(", text)
    # 103 and 501 before 101; 601 right after 101's check; then 102
    order = [text.index(s) for s in ("mm_set_model(", "mm_set_boxsize(", "mm_start_vision(", "mm_get_notify()",
                                     "mm_get_vis_data(")]
    assert order == sorted(order)
    assert "setTcpOffset(to_arcs_pose({ 0.0, 0.0, 150.0, 0.0, 0.0, 0.0 }))" in text


def test_viz_program_orders_properties_index_branch_and_stop():
    text = generate(next(p for p in EXAMPLES if p.stem == "viz_path"), "external")
    order = [text.index(s) for s in ("mm_set_property(1)", "mm_get_property(2)", "mm_start_viz(",
                                     "mm_set_index(3, 5)", "mm_set_branch(1, 2)", "mm_get_viz_data(1)",
                                     "mm_get_dolist(0, DO_BLOCK_NUM)", "mm_stop_viz()")]
    assert order == sorted(order)


def test_unit_conversion_lives_in_one_place():
    text = generate(next(p for p in EXAMPLES if p.stem == "vision_pick"), "external")
    assert text.count("/ 1000.0") == 1 and text.count("math.pi / 180.0") == 1


def test_every_chunk_level_local_is_reserved_from_job_names():
    # External mode: the embedded library's locals live inside its own function, out of reach.
    seen: set[str] = set()
    for path in EXAMPLES:
        for line in generate(path, "external").splitlines():
            m = re.match(r"local function ([A-Za-z_]\w*)|local ([A-Za-z_][\w, ]*?) =", line)
            if m:
                seen |= {n.strip() for n in (m.group(1) or m.group(2)).split(",")}
    program_names = {load_jobspec(p).name for p in EXAMPLES}
    assert seen - program_names <= PROGRAM_LOCALS, sorted(seen - program_names - PROGRAM_LOCALS)


def test_environment_is_strict_and_uses_lua_safe_delimiters():
    env = environment()
    assert (env.block_start_string, env.variable_start_string) == ("<%", "<@")
    with pytest.raises(jinja2.UndefinedError):
        env.from_string("<@ nothing.here @>").render()
    assert env.from_string("local t = {{1}}").render() == "local t = {{1}}"


# ----------------------------------------------------------------------------- filters
@settings(max_examples=200, deadline=None)
@given(st.text(st.characters(blacklist_categories=["Cs"])))
def test_lua_str_round_trips_any_text_byte_for_byte(text):
    literal = lua_str(text)
    assert "\n" not in literal and "\r" not in literal and literal.isascii()
    assert bytes_lua().execute("return " + literal) == text.encode("utf-8")


def test_lua_str_escapes_cannot_merge_with_following_digits():
    assert lua_str("\x01" + "2") == '"\\0012"'
    assert bytes_lua().execute("return " + lua_str("\n1\"]]--")) == b'\n1"]]--'


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=-1e9, max_value=1e9, allow_nan=False))
def test_lua_num_round_trips_within_1e_6(value):
    literal = lua_num(value)
    assert "e" not in literal.lower()
    back = bytes_lua().execute("return " + literal)
    assert math.isclose(back, value, abs_tol=1e-6)
    assert bytes_lua().execute("return math.type(" + literal + ")") == b"float"


def test_lua_num_and_lua_int_refuse_what_they_cannot_write():
    with pytest.raises(ValueError):
        lua_num(float("nan"))
    with pytest.raises(TypeError):
        lua_int(1.5)
    with pytest.raises(TypeError):
        lua_num(True)
    assert lua_int(-3) == "(-3)" and lua_num(-0.0) == "0.0"


# ------------------------------------------------------------------- random job specs
@settings(max_examples=30, deadline=None)
@given(job_specs())
def test_random_valid_specs_generate_programs_that_compile_and_lint_clean(doc):
    spec = validate_jobspec(doc)
    text = render_program(spec, "embed" if spec.cycles % 2 else "external")
    assert_clean(text, f"{spec.name}.lua")


# A stand-in library for running a program's start only: capture what reaches mm_init_socket, then
# stop at mm_open_socket. The program's literals are the thing under test.
_STUB_LIBRARY = """
captured = {}
function mm_init_socket(ip, port) captured.host = ip; captured.port = port end
function mm_open_socket() error("stop here") end
return { format_int = function(v) return string.format("%d", v) end, format_float = function(v) return "f" end }
"""


@settings(max_examples=30, deadline=None)
@given(free_text.filter(bool), free_text, free_text)
def test_random_user_strings_reach_the_program_unchanged(host, description, prefix):
    doc = copy.deepcopy({"arcsmm": 1, "name": "job", "kind": "vision_pick", "vision_system": {"host": host},
                         "description": description or "x", "log_prefix": prefix,
                         "vision": {"project_id": 1},
                         "label_names": [{"label": 1, "name": description}],
                         "robot": {"capture_jps_deg": [0] * 6, "place_jps_deg": [0] * 6, "gripper": {"do": 0}}})
    text = render_program(validate_jobspec(doc), "external")
    assert lint_source(text, "job.lua", use_luacheck=False).ok
    runtime = ArcsRuntime(library=_STUB_LIBRARY)
    outcome = runtime.run(text, name="job.lua")
    assert outcome.status == "error" and "stop here" in outcome.message  # after Before Start and the start line
    # Lua strings reach Python as UTF-8 text: equal text is equal bytes.
    assert runtime.lua_eval("_G.captured.host") == host
    logged = [e["args"][0] for e in outcome.events if e["kind"] == "log"]
    assert logged == [prefix + ": start: " + (description or "x")]


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(-360 * 10**6, 360 * 10**6).map(lambda n: n / 10**6), min_size=6, max_size=6))
def test_joint_values_round_trip_through_the_program(joints):
    doc = {"arcsmm": 1, "name": "job", "kind": "vision_pick", "vision_system": {"host": "h"},
           "vision": {"project_id": 1},
           "robot": {"capture_jps_deg": joints, "place_jps_deg": [0] * 6, "gripper": {"do": 0}}}
    text = render_program(validate_jobspec(doc), "external")
    literal = re.search(r"^local CAPTURE_JPS_DEG = (.*)$", text, re.M).group(1)
    values = bytes_lua().execute("return " + literal)
    assert [values[i] for i in range(1, 7)] == pytest.approx(joints, abs=1e-6)


def test_every_generated_program_and_every_template_is_pure_ascii():
    """docs/job-spec.md: generated programs are ASCII (a controller's editor need not guess an
    encoding); so is every template and the library they embed."""
    from importlib import resources

    from arcsmm.commands.generate import SHAPES, example_spec, generate
    from arcsmm.generator.jobspec import KINDS
    from arcsmm.generator.render import LIBRARY_MODES

    examples = [k for k in KINDS if resources.files("arcsmm.generator.examples").joinpath(f"{k}.yaml").is_file()]
    assert examples
    for kind in examples:
        for mode in LIBRARY_MODES:
            for shape in SHAPES:
                text = generate(example_spec(kind), mode, shape)
                bad = [(n, line) for n, line in enumerate(text.splitlines(), 1) if not line.isascii()]
                assert not bad, (kind, mode, shape, bad[:3])
    for path in resources.files("arcsmm.templates.arcs_lua").iterdir():
        if path.name.endswith((".lua", ".j2")):
            assert path.read_bytes().isascii(), path.name
