"""`arcsmm lint` and `arcsmm generate` as functions: findings, exit codes, one-line errors."""
from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import pytest

from arcsmm.generator import lint as lint_module
from arcsmm.commands.generate import generate, generate_main, lint_main
from arcsmm.conformance.arcs.api import load_api
from arcsmm.generator.jobspec import JobSpecError, parse_jobspec
from arcsmm.generator.lint import compile_lua, lint_file, lint_source, luacheck_path, neutralise_env
from arcsmm.generator.lua_calls import check_calls
from arcsmm.generator.lua_names import reserved_names
from arcsmm.generator.lua_tokens import tokenize

EXAMPLES = Path(__file__).resolve().parents[2] / "generator" / "examples"
PICK = EXAMPLES / "vision_pick.yaml"
needs_luacheck = pytest.mark.skipif(luacheck_path() is None, reason="luacheck not installed (apt-get install lua-check)")


def run(main, argv):
    out, err = io.StringIO(), io.StringIO()
    code = main(argv, stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def test_syntax_error_is_reported_as_file_line_message():
    finding = compile_lua("local a = 1\nlocal b = = 2\n", "prog.lua")
    assert (finding.file, finding.line) == ("prog.lua", 2)
    assert str(finding).startswith("prog.lua:2: ") and "=" in finding.message


def test_compiling_never_runs_the_program(tmp_path):
    marker = tmp_path / "ran"
    result = lint_source(f'io.open("{marker}", "w"):close()\n', "p.lua", use_luacheck=False)
    assert result.ok and not marker.exists()


def test_a_lua_5_4_only_construct_does_not_compile_as_5_3():
    assert compile_lua("local x <const> = 1\n", "p.lua") is not None


@needs_luacheck
def test_luacheck_findings_carry_codes_and_positions():
    result = lint_source("local unused = 1\nprint(undefined_thing)\n", "w.lua")
    assert result.luacheck_ran and not result.ok
    lines = result.report().splitlines()
    assert lines[0].startswith("w.lua:1:7: (W211)")
    assert any("(W113)" in line and "undefined_thing" in line for line in lines)


@needs_luacheck
def test_arcs_and_mm_globals_are_known_to_luacheck():
    src = ('mm_init_socket("h", 50000)\nmoveJoint({0,0,0,0,0,0}, 1, 1, 0, 0)\n'
           'if g_mm_status ~= 1102 then textmsg("x") end\n')
    assert lint_source(src, "g.lua").ok
    assert not lint_source("moveJoint = nil\n", "g.lua").ok  # ARCS functions are read-only


# ------------------------------------------------------------------ the ARCS API (issue 9)
PROLOGUE = "local aubo = require('aubo')\nlocal sched = aubo.sched\nlocal _ENV = sched.select_robot(1)\n"
GOOD = PROLOGUE + """
function waitForMotionComplete()
  while getQueueSize() > 0 or not isSteady() do
    sched.sync()
  end
end

moveJoint({0, 0, 0, 0, 0, 0}, 1.0, 1.0, 0, 0)
waitForMotionComplete()
sched.sleep(0.1)
socketReadString("v", "s", "", "\\r", false)
textmsg(getString("v", ""))
"""


def cli_lint(tmp_path, text: str, name: str = "program.lua", *options: str) -> tuple[int, str, str]:
    """(exit status, the findings on stdout, stderr); the closing luacheck-style total line is
    checked against the findings and left off."""
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "arcsmm", "lint", *options, str(path)], capture_output=True,
                          text=True, timeout=60)
    out = proc.stdout.replace(str(path), name)
    findings, _, total = out.rpartition("\n\nTotal: ") if "\n\nTotal: " in out else ("", "", out.removeprefix("\nTotal: "))
    count = len(findings.splitlines()) if findings else 0
    assert total.startswith(f"{count} warning"), out
    return proc.returncode, findings + ("\n" if findings else ""), proc.stderr


@needs_luacheck
def test_a_correct_program_with_the_prologue_lints_clean_through_the_cli(tmp_path):
    assert cli_lint(tmp_path, GOOD) == (0, "", "")


@needs_luacheck
@pytest.mark.parametrize("prologue", [PROLOGUE, "local _ENV = require('aubo').sched.select_robot(1)\n"],
                         ids=["aubo-sched-locals", "one-line"])
@pytest.mark.parametrize("statement,expected", [
    ("sleep(1)", "(W113) accessing undefined variable 'sleep'"),
    ("waitForMotionComplete()", "(W113) accessing undefined variable 'waitForMotionComplete' (no ARCS function: "
                                "define it as AUBOScope programs do"),
    ("halt()", "(W113) accessing undefined variable 'halt'"),
    ('socketReadString("mm_socket")',
     "socketReadString takes 5 arguments (variable, socket_name, prefix, suffix, interpret_escape), got 1"),
    ("teleportRobot(1, 2)", "(W113) accessing undefined variable 'teleportRobot'"),
], ids=["sleep", "waitForMotionComplete", "halt", "socketReadString", "unknown"])
def test_each_misuse_is_reported_with_its_line_and_exit_1(tmp_path, prologue, statement, expected):
    text = prologue + 'textmsg("before")\n' + statement + '\ntextmsg("after")\n'
    line = prologue.count("\n") + 2
    code, out, _ = cli_lint(tmp_path, text)
    assert code == 1
    assert out.splitlines() and all(f.startswith(f"program.lua:{line}:") for f in out.splitlines()), out
    assert expected in out


@needs_luacheck
def test_a_sched_name_used_as_a_global_says_where_it_is():
    out = lint_source(PROLOGUE + "sync()\n", "p.lua").report()
    assert "sched.sync: a field of require('aubo').sched" in out


@needs_luacheck
def test_globals_after_a_local_ENV_binding_are_still_checked():
    text = "local function body()\n  local _ENV = require('aubo').sched.select_robot(1)\n  nosuch()\nend\nbody()\n"
    result = lint_source(text, "p.lua")
    assert [(f.line, f.message) for f in result.findings] == [(3, "(W113) accessing undefined variable 'nosuch'")]


def test_neutralising_ENV_keeps_every_byte_offset_and_renames_only_bindings():
    text = (PROLOGUE + "local a, _ENV = 1, {}\nfunction f(x, _ENV) return _ENV.y end\n"
            "for _ENV in pairs({}) do end\n_ENV.z = 1\nlocal s = '_ENV'\n")
    out = neutralise_env(text).decode("latin-1")
    assert len(out) == len(text) and out.count("\n") == text.count("\n")
    assert "local _    = sched.select_robot(1)" in out
    assert "local a, _    = 1, {}" in out and "function f(x, _   ) return _ENV.y end" in out
    assert "for _    in pairs" in out and "\n_ENV.z = 1" in out and "'_ENV'" in out


@needs_luacheck
def test_a_global_the_program_defines_itself_is_fine_but_an_arcs_one_is_not_replaced():
    assert lint_source("function helper() return 1 end\nhelper()\n", "p.lua").ok
    for text in ("textmsg = print\ntextmsg('x')\n", "function textmsg(m) end\ntextmsg('x')\n"):
        result = lint_source(text, "p.lua")
        assert any(f.tool == "arcs" and "textmsg, an ARCS function" in f.message and f.line == 1
                   for f in result.findings), result.report()


@needs_luacheck
def test_an_mm_global_set_for_the_other_side_is_not_unused():
    assert lint_source('MM_PROFILE = "2.2"\ng_mm_last_error = nil\n', "p.lua").ok
    assert not lint_source("function helper() end\n", "p.lua").ok  # W131: defined, never used


def test_the_argument_check_runs_without_luacheck(monkeypatch):
    monkeypatch.setattr(lint_module, "luacheck_path", lambda: None)
    result = lint_source(PROLOGUE + 'socketReadString("mm_socket")\n', "p.lua")
    assert not result.luacheck_ran and len(result.notes) == 1
    assert result.notes[0].startswith("luacheck not installed: compiled, ARCS calls and globals checked; "
                                      "luacheck's own warnings")
    assert [str(f) for f in result.findings] == [
        "p.lua:4: socketReadString takes 5 arguments (variable, socket_name, prefix, suffix, interpret_escape), got 1"]
    assert lint_source(GOOD, "p.lua").ok


def calls(text: str) -> list[tuple[int, str]]:
    return [(p.line, p.message) for p in check_calls(text, load_api())]


@pytest.mark.parametrize("call", [
    'getString("k", "")', 'getString(...)', 'getString(f())', 'getString("k", f())', 'getString("k", ...)',
    'getString("k", t:m())', 'getString("k", "", f())', 'getString("k", "", ...)', 'getString("k", f"x")', 'getString("k", g{1})', 'textmsg "x"', "textmsg [[x]]",
    "textmsg {1, 2}", "sched.sleep(0.1)", "aubo.sched.sleep(1)", "require('aubo').sched.sleep(1)",
    "sched.halt()", "sched.select_robot(1)", "sched.select_robot(1, 2)", "aubo.math.poseAdd(p, q)",
    "aubo.deepcopy(t)", "local x = aubo.api", "obj:textmsg(1, 2)", "t.textmsg(1, 2)",
    "pcall(textmsg, 1, 2)", "local t = {textmsg = 1}", "local textmsg = print; textmsg(1, 2)",
    "local function getQueueSize(a) end; getQueueSize(1)",
])
def test_calls_that_agree_with_the_catalog(call):
    assert calls(call + "\n") == []


@pytest.mark.parametrize("call,message", [
    ("getQueueSize(1)", "getQueueSize takes no arguments, got 1"),
    ('getString("k")', "getString takes 2 arguments (key, default_value), got 1"),
    ('getString("k", "", "")', "getString takes 2 arguments (key, default_value), got 3"),
    ('getString("k", "", "", f())', "getString takes 2 arguments (key, default_value), got at least 3"),
    ('getString((f()))', "getString takes 2 arguments (key, default_value), got 1"),
    ('getString(a .. f())', "getString takes 2 arguments (key, default_value), got 1"),
    ('getString(function(a, b) local c, d = 1, 2 end)', "getString takes 2 arguments (key, default_value), got 1"),
    ('getString {1, 2}', "getString takes 2 arguments (key, default_value), got 1"),
    ("sched.sleep()", "sched.sleep takes 1 argument (time), got 0"),
    ("aubo.sched.sleep(1, 2)", "aubo.sched.sleep takes 1 argument (time), got 2"),
    ("sched.select_robot()", "sched.select_robot takes 1 to 2 arguments (n, lua_runtime_scope), got 0"),
    ("aubo.math.poseAdd(p)", "aubo.math.poseAdd takes 2 arguments (p1, p2), got 1"),
    ("sched.wait(1)", "sched.wait is not a Scheduler function (arcs_api.json)"),
    ("local s = sched.sleeep", "sched.sleeep is not a Scheduler function (arcs_api.json)"),
    ("aubo.nothing()", "aubo.nothing is not a field of require('aubo') (arcs_api.json)"),
    ("local t = {}\nt[1] = textmsg(1, 2)", "textmsg takes 1 argument (msg), got 2"),
])
def test_calls_that_do_not(call, message):
    assert calls(call + "\n") == [(call.count("\n") + 1, message)]


def test_calls_in_strings_and_comments_are_no_calls():
    text = ("-- textmsg(1, 2)\n--[[ textmsg(1, 2)\n]] local s = 'textmsg(1, 2)' .. \"getString(1)\"\n"
            "local l = [==[ textmsg(1, 2) ]] ]==] --[=[ sleep(1) ]=]\ngetString(1)\n")
    assert calls(text) == [(5, "getString takes 2 arguments (key, default_value), got 1")]


def test_a_multiline_call_is_reported_on_the_line_of_its_name():
    assert calls('local x = 1\ntextmsg(\n  "a",\n  "b"\n)\n') == [(2, "textmsg takes 1 argument (msg), got 2")]


def test_tokens_keep_lines_across_long_strings_and_escapes():
    toks = tokenize('a = [[x\ny]] b = "p\\\nq" c = 0x1p4 d = 1e-3 --[==[\n]==] e = ...\n')
    assert [(t.text, t.line) for t in toks if t.kind == "name"] == [("a", 1), ("b", 2), ("c", 3), ("d", 3), ("e", 4)]
    assert [t.text for t in toks if t.kind == "number"] == ["0x1p4", "1e-3"]


@pytest.mark.parametrize("name", ["socketReadString", "textmsg", "sleep", "select_robot", "sched", "aubo"])
def test_a_job_named_like_an_arcs_name_is_refused(name):
    assert name in reserved_names()
    with pytest.raises(JobSpecError) as exc:
        parse_jobspec(f"arcsmm: 1\nname: {name}\nkind: vision_pick\nvision_system: {{host: h}}\n")
    assert "name" in [problem.field for problem in exc.value.problems]


def test_lint_main_exit_codes(tmp_path):
    good = tmp_path / "good.lua"
    good.write_text(GOOD)  # the rendered programs' cleanliness: tests/test_mm_library_lint.py
    bad = tmp_path / "bad.lua"
    bad.write_text("function (\n")
    assert run(lint_main, [str(good)])[0] == 0
    code, out, _ = run(lint_main, [str(bad)])
    assert code == 1 and out.startswith(f"{bad}:1: ")
    code, _, err = run(lint_main, [str(tmp_path / "missing.lua")])
    assert code == 2 and err.count("\n") == 1 and err.startswith("arcsmm: error: ")


def test_lint_file_reads_bytes_that_are_not_utf8(tmp_path):
    p = tmp_path / "latin1.lua"
    p.write_bytes(b'textmsg("caf\xe9")\n')
    assert lint_file(p, use_luacheck=False).ok


def test_generate_main_writes_the_same_bytes_as_stdout(tmp_path):
    code, out, err = run(generate_main, [str(PICK)])
    assert code == 0 and err == ""
    target = tmp_path / "pick.lua"
    assert run(generate_main, [str(PICK), "-o", str(target)])[0] == 0
    assert target.read_bytes() == out.encode("utf-8")
    code, ext, _ = run(generate_main, [str(PICK), "--library-mode", "external"])
    assert code == 0 and 'require("mm_arcs")' in ext and ext != out


@pytest.mark.parametrize("text,field", [
    ("arcsmm: 1\nname: pick\nkind: vision_pick\nvision_system: {host: h}\n", "vision"),
    ("arcsmm: 1\nname: 9lives\nkind: vision_pick\nvision_system: {host: h}\n", "name"),
    ("arcsmm: 1\nname: p\nkind: teleport\nvision_system: {host: h}\n", "kind"),
])
def test_generate_main_bad_spec_is_exit_2_with_a_line_per_problem_naming_the_field(tmp_path, text, field):
    spec = tmp_path / "job.yaml"
    spec.write_text(text)
    code, out, err = run(generate_main, [str(spec)])
    assert code == 2 and out == ""
    lines = err.splitlines()
    # FILE:LINE:COL: field: message, one line each (tests/test_jobspec.py checks the positions).
    assert err.endswith("\n") and all(line.startswith(f"{spec}:") for line in lines)
    assert any(f": {field}: " in line for line in lines), err


def test_generate_main_usage_errors_are_exit_2():
    assert run(generate_main, [])[0] == 2
    assert run(generate_main, [str(PICK), "--library-mode", "inline"])[0] == 2


def test_examples_ship_as_package_data_for_every_kind():
    from arcsmm.commands.generate import example_spec
    from arcsmm.generator.jobspec import KINDS, load_jobspec

    for kind in KINDS:
        assert example_spec(kind) == load_jobspec(EXAMPLES / f"{kind}.yaml")


@pytest.mark.parametrize("options", [("--no-luacheck",), ()], ids=["without-luacheck", "with-luacheck-if-installed"])
def test_a_misspelled_arcs_name_is_reported_with_or_without_luacheck(tmp_path, options):
    """The global check is arcsmm's own (generator/lua_globals.py): it never weakens without
    luacheck, and each unknown name gets the catalogue's closest name."""
    text = PROLOGUE + "movJ({0, 0, 0, 0, 0, 0}, 1, 1, 0, 0)\nsocketopen('h', 1, 's')\n"
    code, out, err = cli_lint(tmp_path, text, "program.lua", *options)
    assert code == 1
    line = PROLOGUE.count("\n") + 1
    assert f"program.lua:{line}:1: (W113) accessing undefined variable 'movJ' (did you mean moveJoint?)" in out
    assert "'socketopen' (did you mean socketOpen?)" in out
    assert out.count("movJ") == 1                          # luacheck's own W113 is not repeated
    if options:
        assert "luacheck skipped: compiled, ARCS calls and globals checked" in err


def test_the_total_line_counts_every_file(tmp_path):
    good, bad = tmp_path / "good.lua", tmp_path / "bad.lua"
    good.write_text(PROLOGUE + "textmsg('x')\n", encoding="utf-8")
    bad.write_text("local x = = 1\n", encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "arcsmm", "lint", "--no-luacheck", str(good), str(bad)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and proc.stdout.endswith("\nTotal: 0 warnings / 1 error in 2 files\n")


def test_the_project_library_and_every_generated_program_read_no_undefined_global():
    from arcsmm.commands.generate import example_spec
    from arcsmm.conformance.arcs.api import library_source
    from arcsmm.generator.lua_globals import undefined_globals
    assert undefined_globals(library_source()) == []
    for kind in ("vision_pick", "vision_path", "viz_path"):
        for mode in ("embed", "external"):
            assert undefined_globals(generate(example_spec(kind), mode)) == [], (kind, mode)


@pytest.mark.parametrize("use_luacheck", [False, True])
def test_standard_lua_the_runtime_does_not_offer_is_a_note_not_a_finding(use_luacheck):
    # A controller has io and debug (standard Lua 5.3); arcsmm's sandbox does not: lint passes the
    # program, and says `arcsmm run` cannot prove it. A local of the same name is no use of it.
    source = ('local _ENV = require("aubo").sched.select_robot(1)\n'
              'textmsg(tostring(io.open))\nlocal debug = 1\ntextmsg(tostring(debug))\nprint(dofile)\n')
    result = lint_source(source, "p.lua", use_luacheck=use_luacheck)
    assert result.findings == ()
    notes = [n for n in result.notes if "standard Lua a controller has" in n]
    assert [n.split(":")[0] for n in notes] == ["line 2", "line 5"]
    assert "io is standard Lua" in notes[0] and "dofile is standard Lua" in notes[1]


@pytest.mark.parametrize("body, noted", [
    ('if socketHasConnected("mm") then textmsg("up") end\n', ["line 2"]),   # a call: a note at its line
    ('local up = socketHasConnected and socketHasConnected("mm")\n', []),   # tested first: no note
    ('local x = {socketHasConnected = print}\nx.socketHasConnected("mm")\n', []),   # a field, not the global
])
def test_an_untested_call_of_socket_has_connected_is_a_note(body, noted):
    source = 'local _ENV = require("aubo").sched.select_robot(1)\n' + body
    result = lint_source(source, "p.lua", use_luacheck=False)
    notes = [n for n in result.notes if "socketHasConnected is called without a test" in n]
    assert [n.split(":")[0] for n in notes] == noted and result.findings == ()


def test_no_generated_program_gets_a_note_about_the_runtime():
    for kind in ("vision_pick", "viz_path", "calibration"):
        result = lint_source(generate(Path(__file__).resolve().parents[2] / "generator" / "examples" / f"{kind}.yaml"),
                             f"{kind}.lua", use_luacheck=False)
        assert not [n for n in result.notes if "standard Lua a controller has" in n or "without a test" in n], kind
