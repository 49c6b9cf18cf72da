"""The Lua side of the simulated ARCS runtime's setup, as one chunk of source text.

It installs the instruction-count hook, trims host access, defines the ARCS globals over the
Python callbacks, makes require("mm_arcs") resolve to the library, and wraps every mm_* global
when it is defined so each outermost call becomes one `call` event. It runs no user code.
"""
from __future__ import annotations

BOOT_LUA = r"""
return function(py, mm_names, mm_aliases, library_source, interval)
  local sethook = debug.sethook
  local count = interval
  local hook
  hook = function()
    local stop = py.on_count()
    if stop then
      -- From now on every instruction errors, so a pcall loop cannot outlive the stop.
      count = 1
      sethook(hook, "", 1)
      error(stop, 0)
    end
  end
  sethook(hook, "", count)
  local co_create = coroutine.create
  coroutine.create = function(f)
    local co = co_create(f)
    sethook(co, hook, "", count)
    return co
  end
  coroutine.wrap = function(f)
    local co = coroutine.create(f)
    return function(...)
      local r = table.pack(coroutine.resume(co, ...))
      if not r[1] then error(r[2], 0) end
      return table.unpack(r, 2, r.n)
    end
  end

  -- Not a security sandbox: just no files, processes or host Python for robot programs.
  debug = { traceback = debug.traceback, getinfo = debug.getinfo }
  io = nil
  os = { time = os.time, clock = os.clock, date = os.date, difftime = os.difftime }
  loadfile = nil
  dofile = nil
  package.loadlib = nil
  package.cpath = ""
  package.path = ""
  python = nil

  local function as_text(...)
    local n = select("#", ...)
    local parts = {}
    for i = 1, n do parts[i] = tostring((select(i, ...))) end
    return table.concat(parts, " ")
  end

  -- Real Lua functions (not Python userdata), so type(moveLine) == "function" as on a controller.
  local function bind(f) return function(...) return f(...) end end
  socketOpen = function(address, port, name) return py.socketOpen(tostring(address), port, tostring(name)) end
  socketClose = function(name) return py.socketClose(tostring(name)) end
  socketSendString = function(text, name) return py.socketSendString(tostring(text), tostring(name)) end
  socketReadString = function(name) return py.socketReadString(tostring(name)) end
  moveJoint = bind(py.moveJoint)
  moveLine = bind(py.moveLine)
  moveCircle = bind(py.moveCircle)
  waitForMotionComplete = bind(py.waitForMotionComplete)
  getJointPositions = bind(py.getJointPositions)
  getTcpPose = bind(py.getTcpPose)
  getToolPose = bind(py.getToolPose)
  setTcpOffset = bind(py.setTcpOffset)
  getTcpOffset = bind(py.getTcpOffset)
  setStandardDigitalOutput = bind(py.setStandardDigitalOutput)
  getStandardDigitalOutput = bind(py.getStandardDigitalOutput)
  getStandardDigitalInput = bind(py.getStandardDigitalInput)
  setToolDigitalOutput = bind(py.setToolDigitalOutput)
  getToolDigitalOutput = bind(py.getToolDigitalOutput)
  getToolDigitalInput = bind(py.getToolDigitalInput)
  sleep = bind(py.sleep)
  textmsg = function(...) py.textmsg(as_text(...)) end
  popup = function(...) py.popup(as_text(...)) end
  halt = bind(py.halt)

  package.preload["mm_arcs"] = function(...)
    local chunk = assert(load(library_source, "@mm_arcs.lua", "t"))
    return chunk(...)
  end

  -- mm_* wrapping: the outermost call emits one event; calls nested inside it (a dispatcher's
  -- inner function, an alias calling its full name) emit none.
  local full_of = {}
  for i = 1, #mm_names do full_of[mm_names[i]] = mm_names[i] end
  for alias, full in pairs(mm_aliases) do full_of[alias] = full end
  local wrappers = setmetatable({}, { __mode = "k" })
  local depth = 0
  local function wrap(full, fn)
    local function wrapper(...)
      if depth > 0 then return fn(...) end
      local args = table.pack(...)
      depth = 1
      local res = table.pack(pcall(fn, ...))
      depth = 0
      if not res[1] then error(res[2], 0) end
      py.emit_call(full, args, res, g_mm_status, g_mm_last_error)
      return table.unpack(res, 2, res.n)
    end
    wrappers[wrapper] = full
    return wrapper
  end
  setmetatable(_G, { __newindex = function(t, k, v)
    if type(v) == "function" and wrappers[v] == nil and full_of[k] ~= nil then
      v = wrap(full_of[k], v)
    end
    rawset(t, k, v)
  end })

  return function(source, name)
    return load(source, "@" .. name, "t")
  end
end
"""
