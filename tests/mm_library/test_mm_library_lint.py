"""The mm_* library and every shipped template use only the ARCS API of arcs_api.json: the library
compiles as Lua 5.3 and lints clean, and so does every example job rendered with the renderer
(issue 9: a call of a function the controller does not have stops the robot cell)."""
from __future__ import annotations

from pathlib import Path

import pytest
from lupa import lua53

from arcsmm.conformance.arcs.api import library_source, load_api
from arcsmm.conformance.arcs.runtime import ArcsRuntime, to_python
from arcsmm.generator.jobspec import load_jobspec
from arcsmm.generator.lint import lint_source, luacheck_path
from arcsmm.generator.render import LIBRARY_MODES, render_program

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "generator" / "examples").glob("*.yaml"))
HAVE_LUACHECK = luacheck_path() is not None
needs_luacheck = pytest.mark.skipif(not HAVE_LUACHECK, reason="luacheck not installed (apt-get install lua-check)")


def api_findings(result) -> list[str]:
    """Findings about ARCS API names: undefined or replaced globals, argument counts, sched fields."""
    return [str(f) for f in result.findings
            if f.tool == "arcs" or (f.tool == "luacheck" and f.message.startswith(("(W113)", "(W121)", "(W122)")))]


def test_library_compiles_as_lua_53():
    lua = lua53.LuaRuntime()
    compile_error = lua.eval("function(s) local f, err = load(s, '@mm_arcs.lua', 't') return err end")
    assert compile_error(library_source()) is None
    assert compile_error("local = 1") is not None


def test_library_calls_only_the_arcs_api_with_its_documented_arguments():
    result = lint_source(library_source(), "mm_arcs.lua", use_luacheck=False)
    assert result.findings == (), result.report()


@needs_luacheck
def test_library_lints_clean():
    result = lint_source(library_source(), "mm_arcs.lua")
    assert result.luacheck_ran and result.ok, result.report()


@pytest.mark.parametrize("mode", LIBRARY_MODES)
@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_every_rendered_example_uses_only_the_arcs_api(path, mode):
    text = render_program(load_jobspec(path), mode)
    result = lint_source(text, f"{path.stem}.lua")
    assert result.compiled, result.report()
    assert result.luacheck_ran == HAVE_LUACHECK
    assert api_findings(result) == []


@pytest.mark.parametrize("controller", ["strict", "codes"])   # a new environment per select_robot / one
def test_library_defines_no_unlisted_globals(controller):
    # In the strict runtime: what require("mm_arcs") adds to the plain globals and to the robot
    # environment it selects (the same table as the program's under "codes").
    program = """
      local function keys(t) local out = {} for k in pairs(t) do out[k] = true end return out end
      local env = require("aubo").sched.select_robot(1)
      local before, before_env = keys(_G), keys(env)
      require("mm_arcs")
      local added = {}
      for k in pairs(_G) do if not before[k] then added[#added + 1] = k end end
      for k in pairs(env) do if not before_env[k] then added[#added + 1] = k end end
      rawset(_G, "ADDED", added)
    """
    runtime = ArcsRuntime(controller=controller)
    outcome = runtime.run(program)
    assert outcome.status == "completed", outcome.message
    added = set(to_python(runtime.lua_eval("ADDED")))
    api = load_api()
    allowed = set(api.mm_functions) | set(api.mm_aliases) | set(api.mm_variables)
    assert added - allowed == set()
    assert set(api.mm_functions) | set(api.mm_aliases) <= added
