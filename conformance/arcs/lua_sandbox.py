"""The sealed environment a robot program runs in, built from an allow-list (docs/arcs-runtime.md, "Sandbox").

The chunk below runs once per Lua state, before any program, with the host's full standard library
in reach. It returns a new table ``S`` that becomes the program's plain globals: every name in it is
either a standard Lua 5.3 function copied by name from the list below, or one of the sandbox's own
stand-ins. Nothing in ``S`` leads back to the host's tables: not the host ``_G`` nor its
``package.loaded`` (so neither ``io``, ``os``, ``debug`` nor lupa's ``python`` module), not
``package.loadlib`` / ``searchers`` / ``searchpath`` (files), not ``string.dump``, not the real string
metatable. What is replaced, and why:

- ``load`` compiles text only (mode "t"; bytecode can break the VM's invariants) and, given no
  environment, binds the sandbox's globals rather than the host's (standard ``load`` binds the
  registry's globals, which are the host's here).
- ``require`` and ``package``: a module comes only from ``package.preload`` (the runtime puts
  ``aubo`` and ``mm_arcs`` there) or ``package.loaded``; both tables are the sandbox's own.
- ``setmetatable`` refuses a metatable with a ``__gc`` field: Lua runs finalizers with hooks off,
  so a finalizer would run outside every budget.
- ``xpcall`` hands a budget's stop to no message handler: the stop is raised from the hook, and Lua
  runs the handler right there, with hooks off, where a handler that loops would loop unbudgeted.
- ``string.rep``, ``table.insert``, ``table.remove``, ``table.move``, ``table.sort`` and
  ``table.concat`` keep their meaning, but a call whose C loop would not be bounded by memory (an
  empty string repeated 2^50 times, a ``__len`` that claims 2^60 elements, a move of 2^60 nils, a
  concat of 2^60 values an ``__index`` makes up) runs its loop in Lua, where the instruction hook
  counts it. (A C function as a metamethod runs no instruction at all, so such a loop in C is
  invisible to every budget.)
- ``coroutine.create`` / ``wrap`` put the budgets' hook on every new coroutine.
- ``getmetatable("")`` answers ``{__index = string}`` (the sandbox's string table); the real string
  metatable stays out of reach, so host code's string methods cannot be redirected.

Lua string patterns are matched in C, where no hook reaches: ``lua_patterns.py`` bounds them.
This is a Lua-level seal, not an operating-system sandbox (docs/arcs-runtime.md says what that
means for certifying untrusted code).
"""
from __future__ import annotations

# The standard Lua 5.3 base functions a program keeps as they are (arcs-api.md §1: the standard
# globals stay visible). Absent on purpose: dofile, loadfile (files), and the replaced ones above.
BASE_FUNCTIONS = ("assert", "collectgarbage", "error", "getmetatable", "ipairs", "next", "pairs", "pcall",
                  "rawequal", "rawget", "rawlen", "rawset", "select", "tonumber", "tostring", "type", "xpcall")
STRING_FUNCTIONS = ("byte", "char", "find", "format", "gmatch", "gsub", "len", "lower", "match", "pack",
                    "packsize", "rep", "reverse", "sub", "unpack", "upper")
TABLE_FUNCTIONS = ("concat", "insert", "move", "pack", "remove", "sort", "unpack")
MATH_FUNCTIONS = ("abs", "acos", "asin", "atan", "ceil", "cos", "deg", "exp", "floor", "fmod", "huge", "log",
                  "max", "maxinteger", "min", "mininteger", "modf", "pi", "rad", "random", "randomseed", "sin",
                  "sqrt", "tan", "tointeger", "type", "ult")
UTF8_FUNCTIONS = ("char", "charpattern", "codepoint", "codes", "len", "offset")
COROUTINE_FUNCTIONS = ("isyieldable", "resume", "running", "status", "yield")   # create, wrap: hooked below
OS_FUNCTIONS = ("clock", "date", "difftime", "time")                            # no files, processes, env
# Every plain global a program finds (the libraries as tables of the functions above): the standard
# Lua 5.3 globals that are not here (io, debug, dofile, loadfile) a controller has and this runtime
# does not offer (lint says so: generator/lint.py).
PLAIN_GLOBALS = frozenset(BASE_FUNCTIONS) | {"_G", "_VERSION", "print", "load", "require", "setmetatable", "string",
                                             "table", "math", "utf8", "os", "coroutine", "package"}

# How many iterations a C loop of the standard library may run before the stand-in runs it in Lua.
C_LOOP_LIMIT = 1 << 16

SANDBOX_LUA = r"""
return function(names, hook_thread, patterns, stopping)
  local type, select, error, rawget, rawset, tostring, tonumber = type, select, error, rawget, rawset, tostring, tonumber
  local setmetatable, real_getmetatable, xpcall = setmetatable, debug.getmetatable, xpcall
  local load, format, find, tointeger = load, string.format, string.find, math.tointeger
  local maxinteger = math.maxinteger
  local rep, tinsert, tremove, tmove, tsort, tconcat = string.rep, table.insert, table.remove, table.move,
    table.sort, table.concat
  local co_create, co_resume, pack, unpack = coroutine.create, coroutine.resume, table.pack, table.unpack
  local LIMIT = names.c_loop_limit

  local function copy(from, list)
    local t = {}
    for i = 1, #list do t[list[i]] = from[list[i]] end
    return t
  end

  local S = copy(_G, names.base)
  S._VERSION = _VERSION
  S._G = S

  -- string ------------------------------------------------------------------------------------------
  local sstring = copy(string, names.string)
  -- string.rep's C loop runs n times even when every piece is empty; the result is "" then.
  sstring.rep = function(s, n, sep)
    if s == "" and (sep == nil or sep == "") then
      local k = tointeger(tonumber(n))
      if k ~= nil and k > LIMIT then return "" end
    end
    return rep(s, n, sep)
  end
  for name, f in pairs(patterns) do sstring[name] = f end
  S.string = sstring
  local string_mt = real_getmetatable("")
  string_mt.__index = sstring
  string_mt.__metatable = { __index = sstring }

  -- table -------------------------------------------------------------------------------------------
  local stable = copy(table, names.table)
  local function has_len(t)
    local mt = real_getmetatable(t)
    return mt ~= nil and rawget(mt, "__len") ~= nil
  end
  -- aux_getn of ltablib.c: the length, which a __len may make anything.
  local function length(t)
    local n = #t
    local k = tointeger(tonumber(n))
    if k == nil then error("object length is not an integer", 3) end
    return k
  end
  local function checkint(v, arg, fname)
    local k = tointeger(tonumber(v))
    if k == nil then
      if type(v) == "number" or tonumber(v) ~= nil then
        error(format("bad argument #%d to '%s' (number has no integer representation)", arg, fname), 3)
      end
      error(format("bad argument #%d to '%s' (number expected, got %s)", arg, fname,
                   v == nil and "no value" or type(v)), 3)
    end
    return k
  end
  -- A table with its own __len: ltablib.c's insert and remove, their loops in Lua.
  stable.insert = function(t, ...)
    if type(t) ~= "table" or not has_len(t) then return tinsert(t, ...) end
    local nargs = select("#", ...)
    local e = length(t) + 1
    local pos, v
    if nargs == 1 then
      pos, v = e, ...
    elseif nargs == 2 then
      pos, v = ...
      pos = checkint(pos, 2, "insert")
      if pos < 1 or pos > e then error("bad argument #2 to 'insert' (position out of bounds)", 2) end
      for i = e, pos + 1, -1 do t[i] = t[i - 1] end
    else
      error("wrong number of arguments to 'insert'", 2)
    end
    t[pos] = v
  end
  stable.remove = function(t, ...)
    if type(t) ~= "table" or not has_len(t) then return tremove(t, ...) end
    local size = length(t)
    local pos = size
    if select("#", ...) > 0 and (...) ~= nil then pos = checkint((...), 2, "remove") end
    if pos ~= size and (pos < 1 or pos > size + 1) then
      error("bad argument #1 to 'remove' (position out of bounds)", 2)
    end
    local result = t[pos]
    while pos < size do t[pos] = t[pos + 1]; pos = pos + 1 end
    t[pos] = nil
    return result
  end
  -- table.move's loop runs e - f + 1 times whatever the tables hold.
  stable.move = function(a1, f, e, t, a2)
    local fi, ei, ti = tointeger(tonumber(f)), tointeger(tonumber(e)), tointeger(tonumber(t))
    if fi == nil or ei == nil or ti == nil or ei < fi or ei - fi < LIMIT
       or not (fi > 0 or ei < maxinteger + fi) or ti > maxinteger - (ei - fi) then
      return tmove(a1, f, e, t, a2)       -- small, or refused by the C function's own checks
    end
    local dest = a2
    if dest == nil then dest = a1 end
    local n = ei - fi
    if ti > ei or ti <= fi or (a2 ~= nil and a2 ~= a1) then
      for i = 0, n do dest[ti + i] = a1[fi + i] end
    else
      for i = n, 0, -1 do dest[ti + i] = a1[fi + i] end
    end
    return dest
  end
  -- table.sort: ltablib.c's bound and comparisons, its loop (a heap sort) in Lua for a table whose
  -- __len claims more than LIMIT elements.
  local function less(a, b) return a < b end
  stable.sort = function(t, comp)
    if type(t) ~= "table" or not has_len(t) then return tsort(t, comp) end
    local n = length(t)
    if n <= LIMIT then return tsort(t, comp) end
    if n >= 0x7fffffff then error("bad argument #1 to 'sort' (array too big)", 2) end
    if comp ~= nil and type(comp) ~= "function" then
      error(format("bad argument #2 to 'sort' (function expected, got %s)", type(comp)), 2)
    end
    local lt = comp or less
    local function sift(root, stop)
      while true do
        local child = 2 * root
        if child > stop then return end
        if child < stop and lt(t[child], t[child + 1]) then child = child + 1 end
        if not lt(t[root], t[child]) then return end
        t[root], t[child] = t[child], t[root]
        root = child
      end
    end
    for start = n // 2, 1, -1 do sift(start, n) end
    for stop = n, 2, -1 do
      t[1], t[stop] = t[stop], t[1]
      sift(1, stop - 1)
    end
  end
  -- table.concat's loop runs j - i + 1 times, each value read through __index: in Lua when that is
  -- more than LIMIT values of a table with a metatable.
  stable.concat = function(t, sep, i, j)
    if type(t) ~= "table" or real_getmetatable(t) == nil then return tconcat(t, sep, i, j) end
    local first = 1
    if i ~= nil then first = checkint(i, 3, "concat") end
    local last
    if j ~= nil then last = checkint(j, 4, "concat") else last = length(t) end
    if last < first or last - first < LIMIT then return tconcat(t, sep, i, j) end
    local parts = {}
    for k = first, last do
      local v = t[k]
      if type(v) ~= "string" and type(v) ~= "number" then
        error(format("invalid value (at index %d) in table for 'concat'", k), 2)
      end
      parts[k - first + 1] = v
    end
    return tconcat(parts, sep)
  end
  S.table = stable

  -- math, utf8, os ----------------------------------------------------------------------------------
  S.math = copy(math, names.math)
  S.utf8 = copy(utf8, names.utf8)
  S.os = copy(os, names.os)

  -- coroutine: the budgets' hook on every coroutine --------------------------------------------------
  local scoroutine = copy(coroutine, names.coroutine)
  scoroutine.create = function(f)
    local co = co_create(f)
    hook_thread(co)
    return co
  end
  scoroutine.wrap = function(f)
    local co = scoroutine.create(f)
    return function(...)
      local r = pack(co_resume(co, ...))
      if not r[1] then error(r[2], 0) end
      return unpack(r, 2, r.n)
    end
  end
  S.coroutine = scoroutine

  -- xpcall: a budget's stop reaches no handler (it would run with hooks off) -----------------------------
  S.xpcall = function(f, handler, ...)
    if type(handler) ~= "function" then
      error(format("bad argument #2 to 'xpcall' (function expected, got %s)",
                   handler == nil and "no value" or type(handler)), 2)
    end
    return xpcall(f, function(e)
      if stopping() then return e end
      return handler(e)
    end, ...)
  end

  -- setmetatable: no finalizers -----------------------------------------------------------------------
  S.setmetatable = function(t, mt)
    if type(mt) == "table" and rawget(mt, "__gc") ~= nil then
      error("setmetatable: __gc finalizers are not offered (Lua runs them outside the instruction "
            .. "budget)", 2)
    end
    return setmetatable(t, mt)
  end

  -- load: text only, the sandbox's globals by default ---------------------------------------------------
  S.load = function(...)
    local chunk, chunkname, mode, env = ...
    if select("#", ...) < 4 then env = S end
    if type(mode) == "string" and not find(mode, "t", 1, true) then
      return nil, format("attempt to load a text chunk (mode is '%s')", mode)
    end
    return load(chunk, chunkname, "t", env)
  end

  -- package and require: modules from package.preload only ---------------------------------------------
  local loaded = { _G = S, string = sstring, table = stable, math = S.math, utf8 = S.utf8, os = S.os,
                   coroutine = scoroutine }
  local spackage = { loaded = loaded, preload = {}, path = "", cpath = "", config = package.config }
  loaded.package = spackage
  S.package = spackage
  S.require = function(name)
    if type(name) ~= "string" and type(name) ~= "number" then
      error(format("bad argument #1 to 'require' (string expected, got %s)",
                   name == nil and "no value" or type(name)), 2)
    end
    name = tostring(name)
    local v = loaded[name]
    if v ~= nil then return v end
    local preload = rawget(spackage, "preload")
    local loader = type(preload) == "table" and preload[name] or nil
    if loader == nil then
      error(format("module '%s' not found:\n\tno field package.preload['%s']", name, name), 2)
    end
    local r = loader(name, ":preload:")
    if r ~= nil then loaded[name] = r end
    if loaded[name] == nil then loaded[name] = true end
    return loaded[name]
  end

  return S
end
"""


def sandbox_names(c_loop_limit: int = C_LOOP_LIMIT) -> dict:
    """The allow-lists, as the chunk above reads them."""
    return {"base": list(BASE_FUNCTIONS), "string": list(STRING_FUNCTIONS), "table": list(TABLE_FUNCTIONS),
            "math": list(MATH_FUNCTIONS), "utf8": list(UTF8_FUNCTIONS), "coroutine": list(COROUTINE_FUNCTIONS),
            "os": list(OS_FUNCTIONS), "c_loop_limit": c_loop_limit}
