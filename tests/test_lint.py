"""`arcsmm lint` and `arcsmm generate` as functions: findings, exit codes, one-line errors."""
from __future__ import annotations

import io
from pathlib import Path

import pytest

from arcsmm.generator.api import generate, generate_main, lint_main
from arcsmm.generator.lint import compile_lua, lint_file, lint_source, luacheck_path

EXAMPLES = Path(__file__).resolve().parents[1] / "generator" / "examples"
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


def test_lint_main_exit_codes(tmp_path):
    good = tmp_path / "good.lua"
    good.write_bytes(generate(PICK).encode())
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
def test_generate_main_bad_spec_is_exit_2_with_one_line_naming_the_field(tmp_path, text, field):
    spec = tmp_path / "job.yaml"
    spec.write_text(text)
    code, out, err = run(generate_main, [str(spec)])
    assert code == 2 and out == ""
    assert err.startswith(f"arcsmm: error: {field}: ") and err.count("\n") == 1


def test_generate_main_usage_errors_are_exit_2():
    assert run(generate_main, [])[0] == 2
    assert run(generate_main, [str(PICK), "--library-mode", "inline"])[0] == 2


def test_examples_ship_as_package_data_for_every_kind():
    from arcsmm.generator.api import example_spec
    from arcsmm.generator.jobspec import KINDS, load_jobspec

    for kind in KINDS:
        assert example_spec(kind) == load_jobspec(EXAMPLES / f"{kind}.yaml")
