"""The Lua side of the simulated ARCS runtime's setup, as one chunk of source text.

It builds what a program on an ARCS controller starts with (docs/spec/arcs-api.md §1): the standard
Lua 5.3 library and ``require``; ``require('aubo')`` returns the ``aubo`` table whose ``sched`` field
holds sleep / halt / sync / select_robot / ...; ``sched.select_robot(1)`` returns the robot
environment, where the catalogue's global functions live and the plain globals stay visible behind
them. Nothing of the ARCS API is a plain global. Every simulated function checks its arguments as a
binding does (count and type, an error naming the function and the argument, raised at the
caller's line); every other catalogue name is a function that says it is not simulated.

It also installs the instruction-count hook, seals the program in (arcs/lua_sandbox.py builds the
plain globals from an allow-list; lupa's ``python`` module goes; every Python callback is reached
through a seal that turns a Python exception into its text), makes ``require("mm_arcs")`` resolve
to the library, and wraps every mm_* global when it is defined (in the plain globals or in a robot
environment) so each outermost call becomes one ``call`` event. It runs no user code.

Host code here takes every standard function it uses as a local before any program runs, and
never calls a method on a string, so nothing a program changes in its own tables reaches it.
"""
from __future__ import annotations

BOOT_LUA = r"""
return function(py_raw, cfg, build_sandbox, sandbox_names, make_patterns, pattern_c_limit)
  local sethook = debug.sethook
  local mtype, tointeger, select, type, error, format, concat = math.type, math.tointeger, select, type, error,
    string.format, table.concat
  local pcall, tostring, pack, unpack, next = pcall, tostring, table.pack, table.unpack, next
  local setmetatable, rawset, load = setmetatable, rawset, load

  -- lupa's bridge goes first: nothing the program can reach leads to a Python object.
  python = nil
  package.loaded.python = nil
  -- Every Python callback is called through a seal: a Python exception reaches Lua as its text,
  -- never as the exception object (whose attributes would lead back into Python).
  -- The results are checked too: a callback hands back plain values and Lua tables only, and a
  -- Python object (a userdata to Lua) among them is refused instead of handed on.
  local function seal(f)
    return function(...)
      local r = pack(pcall(f, ...))
      if not r[1] then error(tostring(r[2]), 0) end
      for i = 2, r.n do
        if type(r[i]) == "userdata" then
          error("arcsmm runtime: a Python object was about to reach the program; refused", 0)
        end
      end
      return unpack(r, 2, r.n)
    end
  end
  local py = {}
  for name, f in next, py_raw do py[name] = seal(f) end

  -- The budgets' hook (installed on the main thread at the end of the setup, which is not the
  -- program's, and by the sandbox on every coroutine).
  local count = cfg.interval
  local hook
  local stopping = false
  local function stop_now(stop)
    -- From now on every instruction errors, so a pcall loop cannot outlive the stop.
    stopping = true
    count = 1
    sethook(hook, "", 1)
    error(stop, 0)
  end
  hook = function()
    local stop = py.on_count(count)
    if stop then stop_now(stop) end
  end
  -- C work done on the program's behalf (lua_patterns.py), in instruction equivalents: counted
  -- with the instructions, and the budgets looked at once a hook interval's worth has gathered.
  local charged = 0
  local function charge(units)
    charged = charged + units
    if charged >= count then
      local stop = py.on_count(charged)
      charged = 0
      if stop then stop_now(stop) end
    end
  end
  local patterns = make_patterns(pattern_c_limit, charge)
  local S = build_sandbox(sandbox_names, function(co) sethook(co, hook, "", count) end, patterns,
                          function() return stopping end)

  -- print goes to the controller's log, not to our stdout.
  S.print = function(...)
    local parts = {}
    for i = 1, select("#", ...) do parts[i] = tostring((select(i, ...))) end
    py.log("print", concat(parts, "\t"))
  end

  -- Argument checks, as a binding makes them ------------------------------------------------------
  local function is_vector(v)
    if type(v) ~= "table" then return false end
    for i = 1, 6 do if type(v[i]) ~= "number" then return false end end
    return true
  end
  local checks = {
    any = function() return true end,
    string = function(v) return type(v) == "string" end,
    number = function(v) return type(v) == "number" end,
    -- An integral float is accepted where an integer is expected, as lua_tointegerx does: not an
    -- infinity, nor a float beyond the integers (math.tointeger gives nil for both).
    integer = function(v) return mtype(v) == "integer" or (mtype(v) == "float" and tointeger(v) ~= nil) end,
    boolean = function(v) return type(v) == "boolean" end,
    table = function(v) return type(v) == "table" end,
    vector6 = is_vector,
  }
  local wanted = { any = "a value", string = "a string", number = "a number", integer = "an integer",
                   boolean = "a boolean", table = "a table", vector6 = "a table of 6 numbers" }

  -- No function of the controller returns a lone nil: a C++ void function returns no value to
  -- Lua (sol2 pushes none), and AUBO's wrappers of instructions and moves end without a return
  -- statement (docs/arcs-runtime.md, "Results"). A simulated function's None is therefore no value
  -- at all, so that select("#", ...) or string.format("%s", ...) of it fails here as it fails there.
  local function results(...)
    if select("#", ...) == 1 and (...) == nil then return end
    return ...
  end
  local function no_lone_nil(impl)
    return function(...) return results(impl(...)) end
  end

  local function checked(entry, impl)
    local name, params, kinds, optional = entry.label, entry.params, entry.kinds, entry.optional or 0
    local n = #kinds
    local least = n - optional
    local signature = concat(params, ", ")
    return function(...)
      local got = select("#", ...)
      if got < least or got > n then
        local takes = (optional > 0) and format("%d to %d", least, n) or format("%d", n)
        error(format("%s takes %s argument%s (%s), got %d", name, takes, n == 1 and "" or "s",
                     signature, got), 2)
      end
      for i = 1, got do
        local v = select(i, ...)
        if not checks[kinds[i]](v) then
          error(format("%s: argument %d (%s) must be %s, got %s", name, i, params[i] or "?",
                       wanted[kinds[i]], type(v)), 2)
        end
      end
      return impl(...)   -- a tail call: an error raised at level 2 below names the program's line
    end
  end

  -- A simulated function whose failure is a Lua error (a variant's open failure, a move out of
  -- reach): Python leaves the message with take_error, and the error is raised at the caller.
  local take_error = py.take_error
  local function raising(impl)
    return function(...)
      local r = pack(impl(...))
      local message = take_error()
      if message ~= nil then error(message, 2) end
      return unpack(r, 1, r.n)
    end
  end

  local function not_simulated(label)
    return function()
      error(label .. " is an ARCS function that arcsmm's simulated runtime does not simulate", 2)
    end
  end

  local function build(entries)
    local t = {}
    for i = 1, #entries do
      local e = entries[i]
      local impl = py[e.impl or ""]
      if impl == nil then
        t[e.name] = not_simulated(e.label)
      else
        local f = no_lone_nil(impl)
        if e.raises then f = raising(f) end
        t[e.name] = checked(e, f)
      end
    end
    return t
  end

  -- mm_* wrapping: the outermost call emits one event; calls nested inside it (a dispatcher's
  -- inner function, an alias calling its full name) emit none. ``env`` is where it was defined:
  -- the status is read there (falling back to the plain globals, like any global read).
  local full_of = {}
  for i = 1, #cfg.mm_names do full_of[cfg.mm_names[i]] = cfg.mm_names[i] end
  for alias, full in pairs(cfg.mm_aliases) do full_of[alias] = full end
  local wrappers = setmetatable({}, { __mode = "k" })
  local depth = 0
  local function wrap(full, fn, env)
    local function wrapper(...)
      if depth > 0 then return fn(...) end
      local args = pack(...)
      depth = 1
      local res = pack(pcall(fn, ...))
      depth = 0
      if not res[1] then error(res[2], 0) end
      py.emit_call(full, args, res, env.g_mm_status, env.g_mm_last_error)
      return unpack(res, 2, res.n)
    end
    wrappers[wrapper] = full
    return wrapper
  end
  local function watch(t, k, v)
    if type(v) == "function" and wrappers[v] == nil and full_of[k] ~= nil then
      v = wrap(full_of[k], v, t)
    end
    rawset(t, k, v)
  end
  setmetatable(S, { __newindex = watch })

  -- The robot environment: the catalogue's globals, then the plain globals behind them.
  local robot_api = setmetatable(build(cfg.globals), { __index = S })
  local env_mt = { __index = robot_api, __newindex = watch }
  local shared_env = setmetatable({}, env_mt)

  local handed_out = {}   -- every environment select_robot returned, in order (for lua_eval)
  local sched = build(cfg.sched)
  local robot_exists = py.s_select_robot
  sched.select_robot = checked(cfg.select_robot, function(n, scope)
    if not robot_exists(n, scope) then
      error(format("sched.select_robot: no robot %s on this controller", tostring(n)), 2)
    end
    local env = shared_env
    if cfg.fresh_environment then env = setmetatable({}, env_mt) end
    if handed_out[#handed_out] ~= env then handed_out[#handed_out + 1] = env end
    return env
  end)

  -- aubo.api / realtime / variable are object APIs the simulation does not model: empty tables.
  local aubo = { sched = sched, math = build(cfg.math), api = {}, realtime = {}, variable = {} }
  for name, f in pairs(build(cfg.aubo_functions)) do aubo[name] = f end
  aubo.print_globals = not_simulated("aubo.print_globals")
  local preload = S.package.preload
  preload["aubo"] = function() return aubo end

  local library_source = cfg.library_source
  preload[cfg.library_module] = function(...)
    local chunk, err = load(library_source, "@" .. cfg.library_module .. ".lua", "t", S)
    if chunk == nil then error(err, 0) end
    return chunk(...)
  end

  sethook(hook, "", count)

  local function loader(source, name)
    return load(source, "@" .. name, "t", S)
  end
  -- Diagnostics: evaluate where the program's globals are: in the robot environments handed out
  -- (the program's own first, as it selects before it loads a library), then the plain globals.
  local view = setmetatable({}, { __index = function(_, k)
    for i = 1, #handed_out do
      local v = rawget(handed_out[i], k)
      if v ~= nil then return v end
    end
    return robot_api[k]
  end })
  local function evaluate(expression)
    local f = assert(load("return " .. expression, "=eval", "t", view))
    return f()
  end

  -- Certification's step runner (certify --library). It is handed to Python only, and by Python
  -- to the case program as its chunk's argument (a local there), so nothing the library under test
  -- can reach leads to it, and nothing it can replace (pcall, table.pack, tostring, textmsg, a
  -- results table) is what records a step: boot-time locals call the step and Python keeps the
  -- record. The step's status is read as the program reads it, from the plain globals.
  local cert = {}
  local function text_of(value)
    local ok, text = pcall(tostring, value)
    return ok and text or "(an error whose text cannot be read)"
  end
  cert.loaded = function(ok, err)
    if not ok then py.cert_load_failed(text_of(err)) end
  end
  cert.step = function(k, f)
    py.cert_mark(k, true)
    local before = S.g_mm_status
    local r = pack(pcall(f))
    local values = {}
    local err = nil
    if r[1] then
      for i = 2, r.n do values[i - 1] = r[i] end
    else
      err = text_of(r[2])
    end
    py.cert_record(k, r[1], r.n - 1, before, S.g_mm_status, values, err)
    py.cert_mark(k, false)
  end
  return loader, evaluate, cert
end
"""
