"""The mm_* library and every shipped template use only the ARCS API of arcs_api.json: the library
compiles as Lua 5.3 and lints clean, and so does every example job rendered with the renderer
(issue 9: a call of a function the controller does not have stops the robot cell)."""
from __future__ import annotations

from pathlib import Path

import pytest
from lupa import lua53

from arcsmm.generator.arcs_api import library_source, load_api
from arcsmm.generator.jobspec import load_jobspec
from arcsmm.generator.lint import lint_source, luacheck_path
from arcsmm.generator.render import LIBRARY_MODES, render_program

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "generator" / "examples").glob("*.yaml"))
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


def test_library_defines_no_unlisted_globals():
    # Plain Lua 5.3 with a stand-in for require('aubo'): the robot environment is its own table
    # (reading through to the plain globals, as AUBO's does), so both are looked at.
    lua = lua53.LuaRuntime()
    lua.execute("""
      ROBOT_ENV = setmetatable({}, {__index = _G})
      local sched = {select_robot = function() return ROBOT_ENV end,
                     sleep = function() end, sync = function() end}
      package.preload.aubo = function() return {sched = sched} end
    """)
    keys = "(function(t) local out = {} for k in pairs(t) do out[#out + 1] = k end return out end)"
    before = set(lua.eval(f"{keys}(_G)").values())
    lua.execute(library_source())
    after = set(lua.eval(f"{keys}(_G)").values()) | set(lua.eval(f"{keys}(ROBOT_ENV)").values())
    api = load_api()
    allowed = set(api.mm_functions) | set(api.mm_aliases) | set(api.mm_variables)
    assert after - before <= allowed
    assert set(api.mm_functions) | set(api.mm_aliases) <= after
