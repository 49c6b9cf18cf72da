"""The sandbox's pattern stand-ins (conformance/arcs/lua_patterns.py): the Lua copy of the matcher
answers exactly as Lua 5.3's C matcher does (results, captures, errors), and a pattern that would
backtrack for hours inside C is stopped by the budgets instead."""
from __future__ import annotations

import re
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lupa import lua53

from arcsmm.conformance.arcs.lua_patterns import PATTERNS_LUA
from arcsmm.conformance.arcs.runtime import ArcsRuntime, BudgetExceeded, Budgets
from arcsmm.conformance.protocol.clock import SimulatedClock

# Runs one call under C and under the Lua copy; each answer is one text: "ok" or "error", then
# every result (gmatch: every iteration) as type:value.
HARNESS = r"""
local engine_only, c = ...
local function show(...)
  local out = {}
  for i = 1, select("#", ...) do
    local v = select(i, ...)
    out[#out + 1] = type(v) .. ":" .. tostring(v)
  end
  return table.concat(out, "|")
end
local function answer(impl, fname, s, p, a, b)
  local call
  if fname == "gmatch" then
    call = function()
      local out, n = {}, 0
      for x, y in impl.gmatch(s, p) do
        n = n + 1
        out[#out + 1] = show(x, y)
        if n > 200 then break end
      end
      return table.concat(out, ";")
    end
  elseif fname == "gsub_table" then
    call = function() return impl.gsub(s, p, { a = "A", b = false, ["()"] = 1 }) end
  elseif fname == "gsub_function" then
    call = function() return impl.gsub(s, p, function(x, y) if x == "b" then return nil end
                                                           return "<" .. tostring(x) .. tostring(y) .. ">" end, a) end
  else
    call = function() return impl[fname](s, p, a, b) end
  end
  local r = table.pack(pcall(call))
  if not r[1] then return "error " .. tostring(r[2]):gsub("^[^:]*:%d+: ", "") end
  return "ok " .. show(table.unpack(r, 2, r.n))
end
return function(fname, s, p, a, b)
  return answer(c, fname, s, p, a, b), answer(engine_only, fname, s, p, a, b)
end
"""


def harness():
    lua = lua53.LuaRuntime(encoding=None)
    engine_only, _ = lua.execute(PATTERNS_LUA)(-1, lambda units: None)   # below every cost: always the copy
    c = lua.eval("{find = string.find, match = string.match, gmatch = string.gmatch, gsub = string.gsub}")
    return lua.execute(HARNESS, engine_only, c)


COMPARE = harness()

ATOMS = ["a", "b", "x", " ", ",", "(", ")", ".", "%a", "%d", "%s", "%w", "%p", "%x", "%u", "%l", "%c", "%g",
         "%A", "%S", "%.", "%%", "[ab]", "[^a]", "[a-c]", "[%a,]", "[]]", "[^%s]", "%b()", "%f[%a]", "%f[%A]",
         "()", "%1", "%2", "%0", "$", "\0", "[%]", "%"]
SUFFIXES = ["", "", "", "*", "+", "-", "?"]
subjects = st.text(alphabet="abx (),.%1\0\t", max_size=12).map(lambda t: t.encode())
patterns = st.builds(
    lambda anchor, items, end: (("^" if anchor else "") + "".join(items) + ("$" if end else "")).encode(),
    st.booleans(),
    st.lists(st.builds(lambda a, s: a + (s if not a.startswith("%b") and a not in ("(", ")", "()") else ""),
                       st.sampled_from(ATOMS), st.sampled_from(SUFFIXES)), max_size=5),
    st.booleans())


def both(fname, s, p, a=None, b=None):
    c, copy = COMPARE(fname, s, p, a, b)
    return c.decode("latin-1"), copy.decode("latin-1")


@settings(max_examples=400, deadline=None)
@given(subjects, patterns, st.sampled_from([None, 1, 2, -3, 0, 20]))
def test_find_and_match_answer_as_c_does(s, p, init):
    for fname in ("find", "match"):
        c, copy = both(fname, s, p, init)
        assert copy == c, (fname, s, p, init)


@settings(max_examples=300, deadline=None)
@given(subjects, patterns)
def test_plain_find_answers_as_c_does(s, p):
    assert both("find", s, p, 1, True)[1] == both("find", s, p, 1, True)[0]
    assert both("find", s, re.sub(rb"[%^$*+?.(\[\-]", b"", p), 2)[1] == \
        both("find", s, re.sub(rb"[%^$*+?.(\[\-]", b"", p), 2)[0]


@settings(max_examples=300, deadline=None)
@given(subjects, patterns)
def test_gmatch_answers_as_c_does(s, p):
    c, copy = both("gmatch", s, p)
    assert copy == c, (s, p)


@settings(max_examples=300, deadline=None)
@given(subjects, patterns, st.sampled_from([b"[%0]", b"%1-%1", b"%%", b"%", b"%9", b"x", b""]),
       st.sampled_from([None, 0, 1, 2]))
def test_gsub_answers_as_c_does(s, p, repl, n):
    c, copy = both("gsub", s, p, repl, n)
    assert copy == c, (s, p, repl, n)
    for fname in ("gsub_table", "gsub_function"):
        c, copy = both(fname, s, p, n)
        assert copy == c, (fname, s, p, n)


@pytest.mark.parametrize("s, p", [
    (b"hello world", b"(o)(.-)%2"), (b"f(a(b)c)d", b"%b()"), (b"THE (quick) fox", b"%f[%a]%a+"),
    (b"key = value", b"(%w+)%s*=%s*(%w+)"), (b"abc", b"()b()"), (b"aaa", b"a-b"), (b"x", b"[a"),
    (b"x", b"%"), (b"x", b"(x"), (b"x", b"x)"), (b"x", b"%f"), (b"x", b"%b"), (b"x", b"%1"),
])
def test_documented_examples_and_malformed_patterns_answer_as_c_does(s, p):
    for fname in ("find", "match", "gmatch", "gsub"):
        c, copy = both(fname, s, p, b"<%0>" if fname == "gsub" else None)
        assert copy == c, fname


PROLOGUE = "local sched = require('aubo').sched\nlocal _ENV = sched.select_robot(1)\n"
BACKTRACKING = [
    "local s = ('a'):rep(40) return s:find(('a*'):rep(20) .. 'b')",
    "local s = ('a'):rep(60) return s:match(('.-'):rep(12) .. '$b')",
    "for x in (('a'):rep(60)):gmatch(('a?'):rep(30) .. 'b') do end",
    "return (('a'):rep(50)):gsub(('a*'):rep(10) .. 'c', '')",
    "local n = ('a'):rep(2^20) return (n .. n):find(n .. 'b', 1, true)",
]


@pytest.mark.parametrize("program", BACKTRACKING)
def test_a_backtracking_pattern_is_stopped_by_the_budgets(program):
    started = time.monotonic()
    with pytest.raises(BudgetExceeded) as info:
        ArcsRuntime(clock=SimulatedClock(), budgets=Budgets(max_instructions=5_000_000)).run(PROLOGUE + program)
    assert info.value.kind == "instructions" and time.monotonic() - started < 10


def test_the_wall_time_budget_stops_a_backtracking_pattern():
    with pytest.raises(BudgetExceeded) as info:
        ArcsRuntime(clock=SimulatedClock(), budgets=Budgets(max_instructions=None, max_wall_seconds=0.5)).run(
            PROLOGUE + BACKTRACKING[0])
    assert info.value.kind == "wall_time"


def test_ordinary_patterns_take_the_c_matcher_and_give_its_answers():
    rt = ArcsRuntime(clock=SimulatedClock())
    outcome = rt.run(PROLOGUE + """
    local fields = {}
    for f in ("102,1100,1,0,2,"):gmatch("([^,]*),") do fields[#fields + 1] = f end
    R = table.concat(fields, " ") .. "|" .. ("  x  "):gsub("^%s+", ""):gsub("%s+$", "")
    """)
    assert outcome.status == "completed" and rt.lua_eval("R") == "102 1100 1 0 2|x"
