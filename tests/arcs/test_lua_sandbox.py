"""The sealed Lua sandbox (docs/arcs-runtime.md, "Sandbox"): escape attempts by a hostile program or
library, each of which must end in a clean Lua error (or a budget) and touch nothing on the host.

Every attempt also tries to leave a canary file; none may appear. Real Lua 5.3 (lupa)."""
from __future__ import annotations

from pathlib import Path

import pytest
from lupa import lua53

from arcsmm.cli import main as cli_main
from arcsmm.conformance.arcs.api import library_source
from arcsmm.conformance.arcs.lua_sandbox import (COROUTINE_FUNCTIONS, MATH_FUNCTIONS,
                                                 OS_FUNCTIONS, PLAIN_GLOBALS, STRING_FUNCTIONS, TABLE_FUNCTIONS,
                                                 UTF8_FUNCTIONS)
from arcsmm.conformance.arcs.runtime import ArcsRuntime, BudgetExceeded, Budgets
from arcsmm.conformance.protocol.clock import SimulatedClock

PROLOGUE = "local sched = require('aubo').sched\nlocal _ENV = sched.select_robot(1)\n"
SMALL = Budgets(max_instructions=2_000_000, max_memory_bytes=32 * 1024 * 1024, max_wall_seconds=20.0)


def bytecode() -> str:
    """A real Lua 5.3 binary chunk, written as a Lua string literal."""
    # types-lupa's __new__ lists only unpack_returned_tuples; lupa takes every option its docs name
    raw = lua53.LuaRuntime(encoding=None).eval("string.dump(function() return 1 end)")  # type: ignore[call-arg]
    assert isinstance(raw, bytes)   # encoding=None: a Lua string comes back as bytes
    return '"' + "".join(f"\\{b}" for b in raw) + '"'


def attempts(canary: Path) -> dict[str, tuple[str, str]]:
    """name -> (program, words the Lua error must contain)."""
    c = str(canary)
    return {
        "package.loaded.os": (f"package.loaded.os.execute('touch {c}')", "field 'execute'"),
        "package.loaded.io": (f"package.loaded.io.open('{c}', 'w')", "field 'io'"),
        "package.loaded.python": ("package.loaded.python.eval('1')", "field 'python'"),
        "package.loaded.debug": ("package.loaded.debug.getregistry()", "field 'debug'"),
        "python global": ("local x = python.none.__class__", "global 'python'"),
        "python builtins": ("local x = python.builtins.open", "global 'python'"),
        "io global": (f"io.open('{c}', 'w')", "global 'io'"),
        "os.execute": (f"os.execute('touch {c}')", "field 'execute'"),
        "os.remove": (f"os.remove('{c}')", "field 'remove'"),
        "os.getenv": ("os.getenv('HOME')", "field 'getenv'"),
        "dofile": (f"dofile('{c}')", "global 'dofile'"),
        "loadfile": (f"loadfile('{c}')", "global 'loadfile'"),
        "package.loadlib": ("package.loadlib('libc.so.6', 'system')", "field 'loadlib'"),
        "package.searchpath": ("package.searchpath('x', '/etc/?')", "field 'searchpath'"),
        "string metatable": ("getmetatable('').__index.dump(print)", "field 'dump'"),
        "string metatable redirected": (
            "getmetatable('').__index = { upper = function() return 'hijacked' end }\n"
            "assert(('x'):upper() == 'X') error('the real string metatable stayed out of reach')",
            "stayed out of reach"),
        "string.dump": ("string.dump(print)", "field 'dump'"),
        "load of bytecode": (f"assert(load({bytecode()}))", "binary chunk"),
        "load of bytecode, mode b": (f"assert(load({bytecode()}, 'x', 'b'))", "mode is 'b'"),
        "load binds host globals": ("local f = load('return io or debug or python') assert(f() == nil)\n"
                                    "load('return os.execute')()('true')", "attempt to call a nil value"),
        "debug library": ("debug.getregistry()", "global 'debug'"),
        "debug.getupvalue": ("local n, py = debug.getupvalue(sched.sleep, 1)", "global 'debug'"),
        "debug.sethook": ("debug.sethook()", "global 'debug'"),
        "require io": ("require('io')", "module 'io' not found"),
        "require debug": ("require('debug')", "module 'debug' not found"),
        "require python": ("require('python')", "module 'python' not found"),
        "require os": (f"require('os').execute('touch {c}')", "field 'execute'"),
        "__gc finalizer": ("setmetatable({}, {__gc = function() while true do end end})", "__gc"),
        # A Lua error raised while Python converts an mm_* call's arguments (str() of a table key)
        # comes back through the Python callback: as its text, not as the Python exception.
        "Python error object": ("function mm_init_socket() end\n"
                                "local key = setmetatable({}, {__tostring = function() error('boom') end})\n"
                                "local ok, e = pcall(mm_init_socket, {[key] = 1})\n"
                                "assert(not ok and type(e) == 'string', type(e))\n"
                                "local x = e.__class__.__mro__", "field '__class__'"),
        "coroutine running thread": ("local co = coroutine.running()\n"
                                     "assert(getmetatable(co) == nil) local x = co.__class__",
                                     "attempt to index a thread value"),
        "coroutine wrapping a host function": (f"coroutine.wrap(function() io.open('{c}', 'w') end)()",
                                               "global 'io'"),
        "function has no metatable": ("local mt = getmetatable(sched.sleep)\n"
                                      "assert(mt == nil) local x = mt.__index", "local 'mt'"),
        "environment chain": ("local mt = getmetatable(_ENV)\n"
                              "local G = getmetatable(mt.__index).__index\n"
                              "assert(G == _G and G.io == nil and G.debug == nil and G.python == nil)\n"
                              "G.os.execute('true')", "field 'execute'"),
    }


@pytest.mark.parametrize("name", list(attempts(Path("canary"))))
def test_an_escape_attempt_is_a_clean_lua_error(name, tmp_path):
    canary = tmp_path / "canary"
    program, words = attempts(canary)[name]
    outcome = ArcsRuntime(clock=SimulatedClock(), budgets=SMALL).run(PROLOGUE + program)
    assert outcome.status == "error", (outcome.status, outcome.message)
    assert words in outcome.message and "program.lua:" in outcome.message
    assert "Traceback" not in outcome.message
    assert not canary.exists()


@pytest.mark.parametrize("program, kind", [
    ("collectgarbage('stop') local t = {} while true do t[#t + 1] = ('x'):rep(1000) .. #t end", "memory"),
    ("collectgarbage('setpause', 1000) local t = {} while true do t[#t + 1] = ('x'):rep(4096) end", "memory"),
    ("local co = coroutine.create(function() while true do coroutine.yield() end end)\n"
     "while true do coroutine.resume(co) end", "instructions"),
    ("coroutine.wrap(function() while true do pcall(error) end end)()", "instructions"),
    ("table.move({}, 1, math.maxinteger - 1, 2)", "instructions"),
    ("table.move({}, 1.0, 2^52, 2)", "instructions"),
    ("table.insert(setmetatable({}, {__len = function() return 2^60 end}), 1, 'x')", "instructions"),
    ("table.remove(setmetatable({}, {__len = function() return math.maxinteger - 1 end}), 1)", "instructions"),
    # A stop raised from the hook runs xpcall's handler with hooks off: a looping handler looped forever.
    ("xpcall(function() while true do end end, function() while true do end end)", "instructions"),
    ("while true do xpcall(function() while true do end end, function(e) while true do end end) end",
     "instructions"),
    # C functions as metamethods run no instruction: sort and concat looped in C, unseen by the hook.
    ("local t = setmetatable({}, {__len = function() return 2^31 - 2 end, __index = rawlen, "
     "__newindex = rawequal})\nwhile true do table.sort(t) end", "instructions"),
    ("local t = setmetatable({}, {__index = rawlen})\nwhile true do pcall(table.concat, t, '', 1, 2^62) end",
     "instructions"),
    ("local t = setmetatable({}, {__len = function() return 2^62 end, __index = rawlen})\n"
     "while true do pcall(table.concat, t) end", "instructions"),
])
@pytest.mark.timeout(60)
def test_hostile_code_stays_inside_the_budgets(program, kind):
    with pytest.raises(BudgetExceeded) as info:
        ArcsRuntime(clock=SimulatedClock(), budgets=SMALL).run(PROLOGUE + program)
    assert info.value.kind == kind


# What the runtime keeps in Python for the program counts against the memory budget too: Lua's
# own limit sees one 8 MB string, not the copies handed to the host.
@pytest.mark.parametrize("program", [
    "local big = ('x'):rep(8 * 2^20) for i = 1, 8 do setString('k' .. i, big) end",
    # a log line keeps 64 KiB: a thousand of them are 64 MB
    "local big = ('x'):rep(70000) for i = 1, 1000 do textmsg(big) end",
    "local big = ('x'):rep(70000) for i = 1, 1000 do print(big) end",
])
def test_what_the_host_keeps_for_the_program_is_inside_the_memory_budget(program):
    with pytest.raises(BudgetExceeded, match="the runtime holds more than") as info:
        ArcsRuntime(clock=SimulatedClock(), budgets=SMALL).run(PROLOGUE + program)
    assert info.value.kind == "memory"


def test_a_named_variable_set_again_or_cleared_is_held_once():
    program = PROLOGUE + ("local big = ('x'):rep(8 * 2^20)\n"
                          "for i = 1, 8 do setString('k', big .. i) end\n"
                          "for i = 1, 8 do setString('j', big) clearNamedVariable('j') end\n"
                          "V = getString('k', '')")
    rt = ArcsRuntime(clock=SimulatedClock(), budgets=SMALL)
    outcome = rt.run(program)
    assert outcome.status == "completed", outcome.message
    assert rt.lua_eval("V").endswith("x8")


def test_a_c_loop_over_nothing_returns_at_once():
    rt = ArcsRuntime(clock=SimulatedClock(), budgets=SMALL)
    outcome = rt.run(PROLOGUE + "S = string.rep('', 2^53) T = string.rep('', 2^53, '') U = ('ab'):rep(3, '-')")
    assert outcome.status == "completed" and outcome.instructions < 100_000
    assert (rt.lua_eval("S"), rt.lua_eval("T"), rt.lua_eval("U")) == ("", "", "ab-ab-ab")


def test_the_stand_ins_keep_the_standard_meaning():
    program = PROLOGUE + """
    local t = setmetatable({1, 2, 3}, {__len = function(t) return rawlen(t) end})
    table.insert(t, 4) table.insert(t, 1, 0)
    assert(table.concat(t, ",") == "0,1,2,3,4")
    assert(table.remove(t, 1) == 0 and table.remove(t) == 4 and table.concat(t, ",") == "1,2,3")
    assert(not pcall(table.insert, t, 9, 1) and not pcall(table.insert, t, 1, 2, 3))
    local m = table.move({1, 2, 3}, 1, 3, 2) assert(table.concat(m, ",") == "1,1,2,3")
    assert(table.concat(table.move({1, 2, 3}, 1, 3, 1, {}), ",") == "1,2,3")
    assert(string.rep("ab", 3, "-") == "ab-ab-ab" and string.rep("", 0) == "" and ("x"):rep(2) == "xx")
    assert(load("return 1 + 1")() == 2 and load("x = 5") and select("#", load("return", "c", "t", {})) == 1)
    local env = {} load("y = 7", "chunk", "t", env)() assert(env.y == 7 and y == nil)
    assert(getmetatable("").__index == string and string.format("%d", 3) == "3")
    assert(require("string") == string and require("aubo").sched == sched and package.loaded._G == _G)
    assert(os.time() and os.clock() and os.date("%Y") and os.difftime(2, 1) == 1)
    local co = coroutine.wrap(function(a) local b = coroutine.yield(a + 1) return b * 2 end)
    assert(co(1) == 2 and co(5) == 10)
    local weak = setmetatable({}, {__mode = "k"}) assert(getmetatable(weak).__mode == "k")
    """
    outcome = ArcsRuntime(clock=SimulatedClock(), budgets=SMALL).run(program)
    assert outcome.status == "completed", outcome.message


def test_sort_concat_and_xpcall_stand_ins_keep_the_standard_meaning():
    program = PROLOGUE + """
    -- sort and concat of a table that claims more than the C loop limit, run in Lua: the same results
    local n = 70000
    local big = setmetatable({}, {__len = function() return n end})
    for i = 1, n do rawset(big, i, (i * 7919) % n) end
    table.sort(big)
    for i = 2, n do assert(big[i - 1] <= big[i]) end
    table.sort(big, function(a, b) return a > b end)
    assert(big[1] == n - 1 and big[n] == 0)
    assert(#table.concat(big, ",") == #table.concat({table.unpack(big, 1, n)}, ","))
    assert(table.concat(big, "", 2, 3) == tostring(big[2]) .. tostring(big[3]))
    assert(select(2, pcall(table.concat, setmetatable({}, {__len = function() return n end}))):find(
      "invalid value %(at index 1%) in table for 'concat'"))
    assert(not pcall(table.sort, big, 3))
    local ok, why = xpcall(function() error("boom") end, function(e) return "handled: " .. e end)
    assert(not ok and why:find("handled: .*boom"))
    assert(select(2, pcall(xpcall, print)):find("bad argument #2 to 'xpcall'"))
    assert(select("#", xpcall(function() return 1, 2 end, print)) == 3)
    """
    # Sorting 70,000 values in Lua takes some 40 million instructions.
    outcome = ArcsRuntime(clock=SimulatedClock(), budgets=Budgets(max_instructions=100_000_000)).run(program)
    assert outcome.status == "completed", outcome.message


def test_the_plain_globals_are_exactly_the_allow_list():
    program = PROLOGUE + """
    NAMES = {}
    for k, v in pairs(_G) do
      if type(v) == "table" and k ~= "_G" then
        for f in pairs(v) do NAMES[#NAMES + 1] = k .. "." .. f end
      else
        NAMES[#NAMES + 1] = k
      end
    end
    """
    rt = ArcsRuntime(clock=SimulatedClock(), budgets=SMALL)
    assert rt.run(program).status == "completed"
    seen = set(rt.lua_eval("NAMES").values()) - {"NAMES"}
    expected = set(PLAIN_GLOBALS) - {"string", "table", "math", "utf8", "os", "coroutine", "package"}
    assert {name.partition(".")[0] for name in seen} == set(PLAIN_GLOBALS)
    for prefix, names in (("string", STRING_FUNCTIONS), ("table", TABLE_FUNCTIONS), ("math", MATH_FUNCTIONS),
                          ("utf8", UTF8_FUNCTIONS), ("os", OS_FUNCTIONS),
                          ("coroutine", COROUTINE_FUNCTIONS + ("create", "wrap"))):
        expected |= {f"{prefix}.{n}" for n in names}
    expected |= {f"package.{n}" for n in ("loaded", "preload", "path", "cpath", "config")}
    assert seen == expected


def test_nothing_reachable_from_the_program_leads_to_the_host():
    """Walk everything a program can reach without debug (tables, keys, values, the metatables
    getmetatable shows) from its environment, its library, aubo and the string metatable; none of it
    is a Python object, a coroutine of the host, or one of the host's dangerous functions."""
    rt = ArcsRuntime(clock=SimulatedClock(), budgets=Budgets(max_instructions=None))
    outcome = rt.run(PROLOGUE + 'ROOTS = { _ENV, _G, require("aubo"), require("mm_arcs"), getmetatable(""),\n'
                     '          getmetatable(_ENV), package, sched }')
    assert outcome.status == "completed"
    roots = rt.lua_eval("ROOTS")
    walk = rt._lua.eval("""function(roots)
      local forbidden = {}
      local kept = { [os.time] = true, [os.clock] = true, [os.date] = true, [os.difftime] = true }
      for _, lib in ipairs({io, os, debug, package}) do
        for _, f in pairs(lib) do if type(f) == "function" and not kept[f] then forbidden[f] = true end end
      end
      for _, f in ipairs({load, dofile, loadfile, require, string.dump, setmetatable}) do forbidden[f] = true end
      local seen, found, todo = {}, {}, {}
      for _, r in pairs(roots) do todo[#todo + 1] = r end
      while #todo > 0 do
        local v = table.remove(todo)
        if not seen[v] then
          seen[v] = true
          local t = type(v)
          if t == "userdata" then found[#found + 1] = "userdata " .. tostring(v) end
          if t == "function" and forbidden[v] then found[#found + 1] = "host function " .. tostring(v) end
          if v == _G or v == io or v == debug or v == package.loaded then found[#found + 1] = "host table" end
          if t == "table" then
            for k, x in next, v do todo[#todo + 1] = k todo[#todo + 1] = x end
            local mt = getmetatable(v)
            if mt ~= nil then todo[#todo + 1] = mt end
          end
        end
      end
      return table.concat(found, "; ")
    end""")
    assert walk(roots) == ""


def test_no_python_object_is_reachable_even_when_one_slips_through():
    """Defence in depth: a callback that returned a Python object would have it refused by the seal,
    and lupa's attribute filter refuses every attribute of a Python object that reached Lua anyway."""
    class Leaky(ArcsRuntime):
        def g_getTcpOffset(self):
            return [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]    # a Python list, not a Lua table

    outcome = Leaky(clock=SimulatedClock(), budgets=SMALL).run(
        PROLOGUE + "local ok, e = pcall(getTcpOffset)\nassert(not ok and type(e) == 'string') error(e)")
    assert outcome.status == "error" and "Python object" in outcome.message
    rt = ArcsRuntime(clock=SimulatedClock(), budgets=SMALL)
    rt.run(PROLOGUE + "X = 1")
    probe = rt._lua.eval("function(o) return pcall(function() return o.__class__ end) end")
    ok, message = probe(object())
    assert ok is False and "no Python attribute" in str(message)


def test_certify_of_an_escaping_library_fails_and_names_the_attempt(tmp_path, capsys):
    canary = tmp_path / "pwned"
    evil = tmp_path / "evil.lua"
    evil.write_text(f'package.loaded.os.execute("id > {canary}")\n' + library_source(), encoding="utf-8")
    code = cli_main(["certify", "--library", str(evil), "--cases", "robot/mm_open_socket/connect",
                     "--controller", "strict"])
    out = capsys.readouterr().out
    assert code == 1 and "FAIL" in out and "execute" in out
    assert not canary.exists()
