"""mm_arcs.lua compiles as Lua 5.3 and is luacheck-clean with the globals arcs_api.json names."""
from __future__ import annotations

import shutil
import subprocess

import pytest
from lupa import lua53

from arcsmm.generator.arcs_api import library_source, load_api
from arcsmm.templates import arcs_lua


def test_library_compiles_as_lua_53():
    lua = lua53.LuaRuntime()
    compile_error = lua.eval("function(s) local f, err = load(s, '@mm_arcs.lua', 't') return err end")
    assert compile_error(library_source()) is None
    assert compile_error("local = 1") is not None


@pytest.mark.skipif(shutil.which("luacheck") is None, reason="luacheck not installed")
def test_library_is_luacheck_clean(tmp_path):
    api = load_api()
    read = [n for n in api.arcs_functions]
    path = tmp_path / "mm_arcs.lua"
    path.write_text(library_source(), encoding="utf-8")
    cmd = ["luacheck", "--std", "lua53", "--no-color", "--globals", *api.luacheck_globals(),
           "--read-globals", *read, "--", str(path)]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout


def test_library_defines_no_unlisted_globals():
    lua = lua53.LuaRuntime()
    before = set(lua.eval("(function() local t = {} for k in pairs(_G) do t[#t + 1] = k end return t end)()").values())
    lua.execute(library_source())
    after = set(lua.eval("(function() local t = {} for k in pairs(_G) do t[#t + 1] = k end return t end)()").values())
    api = load_api()
    allowed = set(api.mm_functions) | set(api.mm_aliases) | set(api.mm_variables)
    assert after - before <= allowed
    assert set(api.mm_functions) | set(api.mm_aliases) <= after
    assert arcs_lua.__name__ == "arcsmm.templates.arcs_lua"
