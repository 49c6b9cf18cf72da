-- mm_arcs.lua: the robot-side Mech-Mind Standard Interface library for AUBO ARCS (Lua 5.3).
--
-- It implements every function of protocol.md section 8 over the ARCS API of arcs-api.md and nothing
-- else: it never moves the robot except inside mm_auto_calib, never halts, never raises for a
-- status. Load it with require("mm_arcs") (it returns a small module table of helpers) or paste
-- it into a program (docs/mm-library.md shows both).
--
-- Decisions where protocol.md section 8 is silent (docs/mm-library.md explains each):
--  * Environment: the robot API is not a plain global (arcs-api.md section 1), so the library binds the
--    robot environment itself. Its functions, g_mm_status and g_mm_last_error are published in the
--    environment it was loaded in (the plain globals under require, the program's own when pasted)
--    and in the robot environment, so a program finds them whichever table select_robot gives it.
--  * Profile: mm_init_socket(ip, port, timeout_s, profile). `profile` is optional; without it the
--    global MM_PROFILE (a string such as "2.2") is used, else "2.2". It decides 101 pose type 1
--    (1.6: six joints), 106/206 (<= 2.0: no blockNum) and the 8th per-point value (<= 2.0 speed,
--    >= 2.1 tool ID). It is read at every command.
--  * Controller API, only as documented (arcs-api.md section 2-3): socketOpen / socketSendString
--    document no return value, so success is never inferred from one; a -1, a Lua error from
--    socketOpen, or socketHasConnected() == false (where the controller has it) are failures
--    seen at once, anything else shows as silence and ends at the receive timeout. Replies are
--    read with socketReadString into the named variable "mm_reply" (cleared before every read),
--    with prefix "" and suffix "": controllers differ in what a suffix does (arcs-api.md section 3.6:
--    dropped, kept, or a partial message stored), so the library keeps what it read and cuts
--    each reply at its "\r" itself. The socket name is closed before it is opened: an earlier
--    program may have left it open (arcs-api.md section 3.8).
--  * Receive timeout: the library polls every MM_POLL_S seconds (global, default 0.01) with
--    sched.sleep. The time waited is the controller's clock, getControlSystemTime() (ns,
--    arcs-api.md section 2), where the controller has it, and never less than the time it slept (the
--    fallback where it has not): calls themselves take time. The timeout given to mm_init_socket
--    (default 10 s) bounds every receive.
--  * g_mm_last_error: nil, or the cause of the last call's local communication failure:
--    "connect" (open failed, send failed, peer gone, or no connection after mm_close_socket),
--    "timeout" (no complete reply in time), "echo" (reply echoes another command), "parse"
--    (unparseable or ill-shaped reply, fetch reply cap reached, or a request value that is not a
--    finite number). Reset at the start of every mm_* call.
--  * After mm_close_socket, commands fail with 3099 / "connect" until mm_open_socket is called;
--    after a failure-induced close, or a close by the vision system seen before a send, the
--    next command reconnects by itself.
--  * One store holds the points of the last mm_get_*_data fetch; every mm_get_pos-family function
--    reads it. Missing fields read as: label 0, tool_id -1, move_type 0, speed 0, custom {}, plan {}.

-- The standard library, taken before the environment changes (it stays reachable either way).
local string, math, table = string, math, table
local tonumber, tostring, type, ipairs, pcall = tonumber, tostring, type, ipairs, pcall

-- Where this file runs: the plain globals when required, the program's environment when pasted.
local G = _ENV
local scheduler = G.require("aubo").sched
local robot = scheduler.select_robot(1)
local _ENV = robot

local M = { VERSION = "0.2.0" }

local SOCKET_NAME = "mm_socket"
local READ_VARIABLE = "mm_reply"
local FRAME_END = "\r"
local DEFAULT_TIMEOUT_S = 10
local DEFAULT_PROFILE = "2.2"
local DEFAULT_POLL_S = 0.01
local MAX_FRAME_BYTES = 65536   -- a reply longer than this without its \r is not a reply
local BATCH_REPLY_CAP = 50      -- 102 / 105 / 205
local SINGLE_REPLY_CAP = 1000   -- 110 / 111 / 210, one point per reply
local CALIB_REPLY_CAP = 1000    -- 701 loop

local ST_COMM_FAILURE = 3099
local ST_INDEX_RANGE = 3098
local ST_UNKNOWN_OPTION = 3097

local RAD2DEG = 180.0 / math.pi
local M2MM = 1000.0

-- Published values: in the loading environment, and in the robot environment when that differs.
local function publish(name, value)
  G[name] = value
  if robot ~= G then robot[name] = value end
end

-- A setting the program may write (MM_PROFILE, MM_POLL_S): the robot environment first (a program
-- that selected the same one), then the loading environment.
local function setting(name)
  local v = robot[name]
  if v == nil then v = G[name] end
  return v
end

local function set_status(code)
  publish("g_mm_status", code)
end

local function set_error(cause)
  publish("g_mm_last_error", cause)
end

if G.g_mm_status == nil then set_status(0) end
set_error(nil)

local cfg = { ip = nil, port = nil, timeout_s = DEFAULT_TIMEOUT_S, profile = nil }
local conn = { open = false, wanted = false, unread = "" }   -- unread: read past the last reply's \r
local store = { points = {}, vis_index = 0 }

-- Numbers ------------------------------------------------------------------------------------

-- The one float formatter (protocol.md section 1 decision): at most six decimals, trailing zeros
-- trimmed, at least one decimal, -0 -> 0.0, never an exponent. "%.6f" gives correctly rounded
-- digits; the pattern takes the digits apart so a locale's decimal separator never leaks out.
-- Returns nil for nan / inf.
local function format_float(v)
  v = tonumber(v)
  if v == nil or v ~= v or v == math.huge or v == -math.huge then
    return nil
  end
  local text = string.format("%.6f", v)
  local sign, whole, frac = string.match(text, "^(%-?)(%d+)%D+(%d+)$")
  if whole == nil then
    return nil
  end
  frac = string.gsub(frac, "0+$", "")
  if frac == "" then
    frac = "0"
  end
  if whole == "0" and frac == "0" then
    sign = ""
  end
  return sign .. whole .. "." .. frac
end

-- Integer fields: bare digits. A float with an integral value is written as an integer; other
-- values are rounded half away from zero (an id is never sent with a decimal point).
local function format_int(v)
  v = tonumber(v)
  if v == nil or v ~= v or v == math.huge or v == -math.huge then
    return nil
  end
  local i = math.tointeger(v)
  if i == nil then
    if v >= 0 then i = math.floor(v + 0.5) else i = math.ceil(v - 0.5) end
    i = math.tointeger(i)
  end
  if i == nil then
    return nil
  end
  return string.format("%d", i)
end

local function trim(s)
  return (string.gsub(s, "^%s+", ""):gsub("%s+$", ""))
end

-- Tolerant reading (protocol.md section 1): spaces around a field, a leading +, -0, "180" for a float.
local function parse_int(field)
  if field == nil then return nil end
  local s = trim(field)
  if not string.match(s, "^[+-]?%d+$") then
    return nil
  end
  return math.tointeger(tonumber((string.gsub(s, "^%+", ""))))
end

local function parse_float(field)
  if field == nil then return nil end
  local s = trim(field)
  if not (string.match(s, "^[+-]?%d+%.?%d*$") or string.match(s, "^[+-]?%.%d+$")) then
    return nil
  end
  local v = tonumber((string.gsub(s, "^%+", "")))
  if v == nil then return nil end
  v = v + 0.0
  if v == 0 then v = 0.0 end  -- folds -0.0
  return v
end

-- A value field that may be an integer (label, tool ID) or a float (speed): integers stay integers.
local function parse_number(field)
  local i = parse_int(field)
  if i ~= nil then return i end
  return parse_float(field)
end

local function profile_number()
  local p = cfg.profile or setting("MM_PROFILE") or DEFAULT_PROFILE
  local major, minor = string.match(tostring(p), "^(%d+)%.?(%d*)")
  major = tonumber(major) or 2
  minor = tonumber(minor) or 0
  return major * 100 + minor
end

-- 8th per-point value: speed up to 2.0, tool ID from 2.1.
local function eighth_is_tool_id()
  return profile_number() >= 201
end

-- Units (the one place on the robot side): ARCS m / rad -> Mech-Mind mm / deg. RPY with
-- R = Rz*Ry*Rx is the same rotation as static X-Y-Z, so the angles carry over unchanged.
local function current_joints_deg()
  local q = getJointPositions()
  local out = {}
  for i = 1, 6 do out[i] = (q[i] or 0) * RAD2DEG end
  return out
end

local function current_flange_mm_deg()
  local p = getToolPose()
  local out = {}
  for i = 1, 3 do out[i] = (p[i] or 0) * M2MM end
  for i = 4, 6 do out[i] = (p[i] or 0) * RAD2DEG end
  return out
end

local function mm_deg_to_arcs(pose)
  local out = {}
  for i = 1, 3 do out[i] = pose[i] / M2MM end
  for i = 4, 6 do out[i] = pose[i] / RAD2DEG end
  return out
end

local function zeros6()
  return { 0.0, 0.0, 0.0, 0.0, 0.0, 0.0 }
end

local function copy(t)
  local out = {}
  for i = 1, #t do out[i] = t[i] end
  return out
end

-- Requests -----------------------------------------------------------------------------------

-- A request field list: integers and floats kept apart so each is written by its formatter.
local function new_request(cmd)
  return { cmd = cmd, fields = {}, bad = false }
end

local function add_int(req, v)
  local s = format_int(v)
  if s == nil then req.bad = true; s = "0" end
  req.fields[#req.fields + 1] = s
end

local function add_floats(req, values, count)
  for i = 1, count do
    local s = format_float(values and values[i] or 0.0)
    if s == nil then req.bad = true; s = "0.0" end
    req.fields[#req.fields + 1] = s
  end
end

local function request_text(req)
  if #req.fields == 0 then
    return tostring(req.cmd) .. "\r"
  end
  return tostring(req.cmd) .. "," .. table.concat(req.fields, ",") .. "\r"
end

-- Connection ---------------------------------------------------------------------------------

-- socketHasConnected exists on some controllers only (arcs-api.md section 3): nil where it is absent.
local function peer_connected()
  local probe = socketHasConnected
  if probe == nil then return nil end
  return probe(SOCKET_NAME) == true
end

local function close_connection()
  if conn.open then
    socketClose(SOCKET_NAME)
  end
  conn.open = false
end

-- Open the connection. False only where the controller shows the failure (a Lua error, a -1, or
-- socketHasConnected false); otherwise a failed connect is seen as silence at the first receive.
local function connect()
  local port = math.tointeger(tonumber(cfg.port))
  if cfg.ip == nil or port == nil then
    return false
  end
  -- An earlier program may have left the name open, and then socketOpen would not connect anew
  -- (arcs-api.md section 3.8; AUBO's example_tcp_socket_client.lua closes first too).
  pcall(socketClose, SOCKET_NAME)
  local ok, rc = pcall(socketOpen, tostring(cfg.ip), port, SOCKET_NAME)
  if not ok or (type(rc) == "number" and rc < 0) then
    conn.open = false
    return false
  end
  conn.open = true
  if peer_connected() == false then
    close_connection()
    return false
  end
  return true
end

-- A local communication failure (protocol.md section 8): 3099, the cause, and the connection closed so
-- that a late reply is never read as the answer to a newer request.
local function comm_failure(cause)
  set_status(ST_COMM_FAILURE)
  set_error(cause)
  close_connection()
  return nil
end

-- All that is pending, or "" (never waits). No suffix: what a controller does with one differs
-- (arcs-api.md section 3.6), so replies are cut at their \r here. The variable is cleared first: a
-- controller may leave the old text in it when nothing is pending.
local function read_pending()
  setString(READ_VARIABLE, "")
  socketReadString(READ_VARIABLE, SOCKET_NAME, "", "", false)
  return getString(READ_VARIABLE, "")
end

-- Drop anything left unread (a late reply, a stray \n) before a send.
local function discard_unread()
  conn.unread = ""
  for _ = 1, 1000 do
    setString(READ_VARIABLE, "")
    socketReadAllString(READ_VARIABLE, SOCKET_NAME)
    if getString(READ_VARIABLE, "") == "" then return end
  end
end

local function poll_interval()
  local p = tonumber(setting("MM_POLL_S"))
  if p == nil or p <= 0 then p = DEFAULT_POLL_S end
  return p
end

-- The controller's clock (getControlSystemTime: arcs-api.md section 2), in its own ticks, or nil
-- where the controller has no such function or it gives no number.
local function controller_ticks()
  local clock = getControlSystemTime
  if type(clock) ~= "function" then return nil end
  local ok, ticks = pcall(clock)
  if ok and type(ticks) == "number" then return ticks end
  return nil
end

-- Seconds on the controller's clock over ``ticks``, given that at least ``slept`` seconds have
-- passed: the SDK documents ns, an early header us. No clock runs slower than the sleeps it
-- spans, so ticks that read as less than half of them in ns are us.
local function clock_seconds(ticks, slept)
  local seconds = ticks / 1e9
  if seconds < slept / 2 then seconds = ticks / 1e6 end
  return seconds
end

-- Wait for one complete frame (up to its \r). Returns the frame text or nil and a cause. What
-- was read past the \r stays in conn.unread for the next receive.
local function receive_frame()
  local buffer = conn.unread
  conn.unread = ""
  local waited = 0.0      -- slept; the controller's clock, where it has one, counts the calls too
  local started = controller_ticks()
  local step = poll_interval()
  local limit = tonumber(cfg.timeout_s) or DEFAULT_TIMEOUT_S
  while true do
    -- Asked before the read: a reply that arrives together with the peer's close (sent, then
    -- closed) is then read below before the close counts as a failure.
    local closed = peer_connected() == false
    buffer = buffer .. read_pending()
    local cr = string.find(buffer, FRAME_END, 1, true)
    if cr ~= nil then
      conn.unread = string.sub(buffer, cr + 1)
      return string.sub(buffer, 1, cr - 1)
    end
    if #buffer > MAX_FRAME_BYTES then
      return nil, "parse"
    end
    if closed then
      return nil, "connect"
    end
    local now = started and controller_ticks()
    local elapsed = waited
    if now ~= nil then
      local on_clock = clock_seconds(now - started, waited)
      if on_clock > elapsed then elapsed = on_clock end
    end
    if elapsed >= limit then
      return nil, "timeout"
    end
    scheduler.sleep(step)
    waited = waited + step
  end
end

local function split_fields(text)
  text = string.gsub(text, "^\n+", "")
  local fields = {}
  for field in string.gmatch(text .. ",", "([^,]*),") do
    fields[#fields + 1] = field
  end
  -- "102,1100,1,0,0," style trailing separator: one empty last field is not a value.
  if #fields > 1 and trim(fields[#fields]) == "" then
    fields[#fields] = nil
  end
  return fields
end

-- Send one request and return the reply's fields (strings) or nil after a local failure.
-- The echo is checked here; the status field is left to the caller (601 has none).
local function transact(req)
  if req.bad then
    return comm_failure("parse")
  end
  if conn.open and peer_connected() == false then
    close_connection()   -- the vision system closed it (e.g. an idle timeout): reconnect first
  end
  if not conn.open then
    if not conn.wanted or not connect() then
      return comm_failure("connect")
    end
  end
  discard_unread()
  local rc = socketSendString(request_text(req), SOCKET_NAME)
  if type(rc) == "number" and rc < 0 then
    return comm_failure("connect")
  end
  local frame, cause = receive_frame()
  if frame == nil then
    return comm_failure(cause)
  end
  local fields = split_fields(frame)
  local echo = parse_int(fields[1])
  if echo == nil then
    return comm_failure("parse")
  end
  if echo ~= req.cmd then
    return comm_failure("echo")
  end
  return fields
end

-- Send and read the status. Returns (fields, status) on the success code, nil after an error
-- status (g_mm_status set) or a local failure (3099 set).
local function command(req, success_code)
  local fields = transact(req)
  if fields == nil then
    return nil
  end
  local status = parse_int(fields[2])
  if status == nil then
    return comm_failure("parse")
  end
  set_status(status)
  if status ~= success_code then
    return nil
  end
  return fields
end

-- Reply readers --------------------------------------------------------------------------------

-- A cursor over reply fields so layouts read top to bottom like protocol.md section 4.
local function cursor(fields, start)
  return { f = fields, i = start, ok = true }
end

local function take_int(c)
  local v = parse_int(c.f[c.i])
  if v == nil then c.ok = false; v = 0 end
  c.i = c.i + 1
  return v
end

local function take_number(c)
  local v = parse_number(c.f[c.i])
  if v == nil then c.ok = false; v = 0 end
  c.i = c.i + 1
  return v
end

local function take_floats(c, n)
  local out = {}
  for k = 1, n do
    local v = parse_float(c.f[c.i])
    if v == nil then c.ok = false; v = 0.0 end
    out[k] = v
    c.i = c.i + 1
  end
  return out
end

local function take_numbers(c, n)
  local out = {}
  for k = 1, n do out[k] = take_number(c) end
  return out
end

local function at_end(c)
  return c.ok and c.f[c.i] == nil
end

-- Batched point reply (102 / 105 / 205): status, allSent, n, visionMovePos, n x (P6, label, 8th).
local function read_batch(fields)
  local c = cursor(fields, 3)
  local all_sent = take_int(c)
  local n = take_int(c)
  local vm_pos = take_int(c)
  if not c.ok or n < 0 or (all_sent ~= 0 and all_sent ~= 1) then return nil end
  local points = {}
  local tool_id_profile = eighth_is_tool_id()
  for k = 1, n do
    local pose = take_floats(c, 6)
    local label = take_int(c)
    local p = { pose = pose, label = label, tool_id = -1, move_type = 0, speed = 0,
                custom = {}, plan = {} }
    -- The 8th value: a tool ID (an integer) from 2.1, a speed (a number: 12.5 is valid) before.
    if tool_id_profile then p.tool_id = take_int(c) else p.speed = take_number(c) end
    points[k] = p
  end
  if not at_end(c) then return nil end
  return points, all_sent, vm_pos
end

-- 110: status, allSent, N, P6, label, e1..eN (one point per reply).
local function read_custom(fields)
  local c = cursor(fields, 3)
  local all_sent = take_int(c)
  local n = take_int(c)
  if not c.ok or n < 0 or (all_sent ~= 0 and all_sent ~= 1) then return nil end
  local pose = take_floats(c, 6)
  local label = take_int(c)
  local custom = take_numbers(c, n)
  if not at_end(c) then return nil end
  return { { pose = pose, label = label, tool_id = -1, move_type = 0, speed = 0,
             custom = custom, plan = {} } }, all_sent, 0
end

-- 111 / 210: status, allSent, isVM, P6, moveType, toolId, speed, then when isVM = 1 the plan
-- data (111 and 210 formats 3/4) and N, e1..eN. A Vision Move waypoint may end after its plan
-- data (or, for 210 formats 1/2, after speed): N = 0.
local function read_plan(fields, with_plan)
  local c = cursor(fields, 3)
  local all_sent = take_int(c)
  local is_vm = take_int(c)
  if not c.ok or (all_sent ~= 0 and all_sent ~= 1) or (is_vm ~= 0 and is_vm ~= 1) then
    return nil
  end
  local p = { pose = take_floats(c, 6), label = 0 }
  p.move_type = take_int(c)
  p.tool_id = take_int(c)
  p.speed = take_number(c)
  p.plan = {}
  p.custom = {}
  if is_vm == 1 then
    if with_plan then p.plan = take_numbers(c, 21) end
    if c.ok and c.f[c.i] ~= nil then
      local n = take_int(c)
      if n < 0 then return nil end
      p.custom = take_numbers(c, n)
    end
  end
  if not at_end(c) then return nil end
  return { p }, all_sent, is_vm
end

-- Fetch loop (protocol.md section 3, section 8): repeat the same request while all-sent = 0, store every
-- point, at most `cap` replies. Returns pose_num, vis_pose_index; 0, 0 after any failure.
local function fetch(req, success_code, reader, cap, one_per_reply)
  store.points = {}
  store.vis_index = 0
  local points = {}
  local vis_index = 0
  for reply = 1, cap do
    local fields = command(req, success_code)
    if fields == nil then
      return 0, 0
    end
    local batch, all_sent, vm = reader(fields)
    if batch == nil then
      comm_failure("parse")
      return 0, 0
    end
    local offset = #points
    for k = 1, #batch do points[offset + k] = batch[k] end
    if one_per_reply then
      if vm == 1 and vis_index == 0 then vis_index = offset + 1 end
    elseif vm > 0 and vis_index == 0 then
      -- The first reply counts over the whole path, later ones over the remaining waypoints.
      if reply == 1 then vis_index = vm else vis_index = offset + vm end
    end
    if all_sent == 1 then
      store.points = points
      store.vis_index = vis_index
      return #points, vis_index
    end
  end
  comm_failure("parse")  -- the reply cap was reached without all-sent = 1
  return 0, 0
end

-- Public API: connection -----------------------------------------------------------------------

local function begin_call()
  set_error(nil)
end

local function mm_init_socket(ip, port, timeout_s, profile)
  begin_call()
  close_connection()
  conn.wanted = false
  cfg.ip = ip
  cfg.port = port
  cfg.timeout_s = tonumber(timeout_s) or DEFAULT_TIMEOUT_S
  cfg.profile = profile
end

local function mm_open_socket()
  begin_call()
  close_connection()
  conn.wanted = true
  if not connect() then
    comm_failure("connect")
  end
end

local function mm_close_socket()
  begin_call()
  conn.wanted = false
  close_connection()
end

-- Public API: Mech-Vision ------------------------------------------------------------------------

local function mm_start_vision(project_id, pos_num_need, send_pose_type, predefined_jps)
  begin_call()
  local req = new_request(101)
  add_int(req, project_id)
  add_int(req, pos_num_need or 0)
  local pose_type = tonumber(send_pose_type) or 0
  add_int(req, pose_type)
  if pose_type == 1 then
    add_floats(req, current_joints_deg(), 6)
    if profile_number() > 106 then   -- 1.6 sends the six joints only
      add_floats(req, current_flange_mm_deg(), 6)
    end
  elseif pose_type == 2 then
    add_floats(req, current_flange_mm_deg(), 6)
  elseif pose_type == 3 then
    add_floats(req, predefined_jps or zeros6(), 6)
  else
    add_floats(req, zeros6(), 6)
  end
  command(req, 1102)
end

local function mm_get_vis_data(project_id)
  begin_call()
  local req = new_request(102)
  add_int(req, project_id)
  local n = fetch(req, 1100, read_batch, BATCH_REPLY_CAP, false)
  return n
end

local function mm_get_dy_data(project_id)
  begin_call()
  local req = new_request(110)
  add_int(req, project_id)
  local n = fetch(req, 1100, read_custom, SINGLE_REPLY_CAP, true)
  return n
end

local function mm_get_vis_path(project_id, pose_type)
  begin_call()
  local req = new_request(105)
  add_int(req, project_id)
  add_int(req, pose_type)
  return fetch(req, 1103, read_batch, BATCH_REPLY_CAP, false)
end

local function mm_get_plan_data(project_id, pose_type)
  begin_call()
  local pid = tonumber(project_id) or 0
  if pid == 0 then
    local req = new_request(210)
    add_int(req, pose_type)
    local fmt = tonumber(pose_type) or 0
    local with_plan = (fmt == 3 or fmt == 4)
    return fetch(req, 2100, function(f) return read_plan(f, with_plan) end,
                 SINGLE_REPLY_CAP, true)
  end
  local req = new_request(111)
  add_int(req, pid)
  add_int(req, pose_type)
  return fetch(req, 1103, function(f) return read_plan(f, true) end, SINGLE_REPLY_CAP, true)
end

local function mm_get_viz_data(pose_type)
  begin_call()
  local req = new_request(205)
  add_int(req, pose_type)
  return fetch(req, 2100, read_batch, BATCH_REPLY_CAP, false)
end

-- Public API: reading the store --------------------------------------------------------------------

local function stored_point(index)
  local i = math.tointeger(tonumber(index))
  local p = i and store.points[i]
  if p == nil then
    set_status(ST_INDEX_RANGE)
    return nil
  end
  return p
end

local function mm_get_pos(index)
  begin_call()
  local p = stored_point(index)
  if p == nil then return nil end
  return copy(p.pose), p.tool_id, p.label
end

local function mm_get_jps(index)
  begin_call()
  local p = stored_point(index)
  if p == nil then return nil end
  return copy(p.pose), p.tool_id, p.label
end

local function mm_get_dypos(index)
  begin_call()
  local p = stored_point(index)
  if p == nil then return nil end
  return copy(p.pose), p.label, copy(p.custom)
end

local function mm_get_plan_pos(index)
  begin_call()
  local p = stored_point(index)
  if p == nil then return nil end
  return copy(p.pose), p.move_type, p.tool_id, p.speed, copy(p.custom), copy(p.plan)
end

local function mm_get_plan_jps(index)
  return mm_get_plan_pos(index)
end

-- Public API: Mech-Viz ---------------------------------------------------------------------------

local function mm_start_viz(send_pose_type, predefined_jps)
  begin_call()
  local req = new_request(201)
  local pose_type = tonumber(send_pose_type) or 0
  add_int(req, pose_type)
  if pose_type == 1 then
    add_floats(req, current_joints_deg(), 6)
    add_floats(req, current_flange_mm_deg(), 6)
  elseif pose_type == 2 then
    add_floats(req, predefined_jps or zeros6(), 6)
  else
    add_floats(req, zeros6(), 6)
  end
  command(req, 2103)
end

local function mm_stop_viz()
  begin_call()
  command(new_request(202), 2104)
end

-- Public API: additional functions ---------------------------------------------------------------

local function simple_command(cmd, success_code, ints, floats)
  local req = new_request(cmd)
  for _, v in ipairs(ints) do add_int(req, v) end
  if floats then add_floats(req, floats, #floats) end
  return command(req, success_code)
end

local function mm_set_branch(branch_id, branch_port)
  begin_call()
  simple_command(203, 2105, { branch_id, branch_port })
end

local function mm_set_index(skill_num, index_num)
  begin_call()
  simple_command(204, 2106, { skill_num, index_num })
end

local function mm_set_model(project_id, model_id)
  begin_call()
  simple_command(103, 1107, { project_id, model_id })
end

local function mm_set_boxsize(project_id, length, width, height)
  begin_call()
  simple_command(501, 1108, { project_id }, { length, width, height })
end

local function mm_set_property(config_id)
  begin_call()
  simple_command(208, 2108, { config_id })
end

local function mm_get_property(config_id)
  begin_call()
  local fields = simple_command(207, 2109, { config_id })
  if fields == nil then return nil end
  local value = parse_number(fields[3])
  if value == nil or fields[4] ~= nil then
    return comm_failure("parse")
  end
  return value
end

-- 601 carries no status: the message is returned and g_mm_status is left as it was.
local function mm_get_notify()
  begin_call()
  local fields = transact(new_request(601))
  if fields == nil then return nil end
  local message = parse_int(fields[2])
  if message == nil or fields[3] ~= nil then
    return comm_failure("parse")
  end
  return message
end

local function mm_get_dolist(project_id, block_num)
  begin_call()
  local pid = tonumber(project_id) or 0
  local with_block = profile_number() >= 201
  local fields
  if pid == 0 then
    fields = simple_command(206, 2102, with_block and { block_num or 1 } or {})
  else
    fields = simple_command(106, 1106, with_block and { pid, block_num or 1 } or { pid })
  end
  if fields == nil then return nil end
  local c = cursor(fields, 3)
  local list = {}
  for k = 1, 64 do list[k] = take_int(c) end
  if not at_end(c) then
    return comm_failure("parse")
  end
  return list
end

-- Public API: calibration ------------------------------------------------------------------------

local function calib_request(calib_status)
  local req = new_request(701)
  add_int(req, calib_status)
  add_floats(req, current_flange_mm_deg(), 6)
  add_floats(req, current_joints_deg(), 6)
  return req
end

-- Poses (m, rad, R = Rz * Ry * Rx) composed as the controller composes the TCP offset, so a
-- flange target becomes the TCP target moveLine takes.
local function rotation(rx, ry, rz)
  local cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
  return {
    { cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx },
    { sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx },
    { -sy, cy * sx, cy * cx },
  }
end

local function compose(a, b)
  local ra, rb = rotation(a[4], a[5], a[6]), rotation(b[4], b[5], b[6])
  local r = {}
  for i = 1, 3 do
    r[i] = {}
    for j = 1, 3 do r[i][j] = ra[i][1] * rb[1][j] + ra[i][2] * rb[2][j] + ra[i][3] * rb[3][j] end
  end
  local out = {}
  for i = 1, 3 do out[i] = a[i] + ra[i][1] * b[1] + ra[i][2] * b[2] + ra[i][3] * b[3] end
  out[5] = math.atan(-r[3][1], math.sqrt(r[1][1] * r[1][1] + r[2][1] * r[2][1]))
  if math.abs(math.cos(out[5])) < 1e-12 then      -- gimbal lock: fold the roll into the yaw
    out[4] = 0.0
    out[6] = math.atan(-r[1][2], r[2][2])
  else
    out[4] = math.atan(r[3][2], r[3][3])
    out[6] = math.atan(r[2][1], r[1][1])
  end
  return out
end

-- The controller queues moves; AUBOScope programs wait like this (waitForMotionComplete is no API).
local function wait_motion()
  while getQueueSize() > 0 or not isSteady() do
    scheduler.sync()
  end
end

local REACHED_MM = 1.0          -- a calibration point counts as reached within 1 mm / 0.1 deg
local REACHED_DEG = 0.1

local function reached(target, actual, tolerance_pos, tolerance_rot, first_rot)
  for i = 1, 6 do
    local tol = (i >= first_rot) and tolerance_rot or tolerance_pos
    local d = math.abs(target[i] - actual[i])
    if i >= first_rot then d = math.abs((d + 180.0) % 360.0 - 180.0) end
    if d > tol then return false end
  end
  return true
end

-- One calibration move: 1 reached, 2 failed to reach (the move was refused, or the robot is not
-- there afterwards). The 701 pose is the flange: a linear move goes to the TCP pose that puts the
-- flange there under the current TCP offset.
local function calib_move(move_type, flange_mm_deg, joints_deg)
  local ok
  if tonumber(move_type) == 2 then
    local q = {}
    for i = 1, 6 do q[i] = joints_deg[i] / RAD2DEG end
    ok = pcall(moveJoint, q, 1.0, 1.0, 0.0, 0.0)
  else
    local target = compose(mm_deg_to_arcs(flange_mm_deg), getTcpOffset())
    ok = pcall(moveLine, target, 1.2, 0.25, 0.0, 0.0)
  end
  if not ok then return 2 end
  wait_motion()
  if tonumber(move_type) == 2 then
    return reached(joints_deg, current_joints_deg(), REACHED_DEG, REACHED_DEG, 1) and 1 or 2
  end
  return reached(flange_mm_deg, current_flange_mm_deg(), REACHED_MM, REACHED_DEG, 4) and 1 or 2
end

-- 701 loop: send the current flange pose and joints, move to the point the vision system names
-- (move_type 1 linear, 2 joint), wait, report 1 (reached) or 2 (failed to reach), until
-- calibState = 1 (whose poses are the robot's last reported ones: never a target) or an error.
local function mm_auto_calib(move_type, wait_time_s)
  begin_call()
  local wait = tonumber(wait_time_s) or 2
  local calib_status = 0
  for _ = 1, CALIB_REPLY_CAP do
    local fields = command(calib_request(calib_status), 7101)
    if fields == nil then return end
    local c = cursor(fields, 3)
    local state = take_int(c)
    local flange = take_floats(c, 6)
    local joints = take_floats(c, 6)
    if not at_end(c) then
      comm_failure("parse")
      return
    end
    if state == 1 then return end
    calib_status = calib_move(move_type, flange, joints)
    scheduler.sleep(wait)
  end
  comm_failure("parse")
end

-- Dispatchers ------------------------------------------------------------------------------------

local data_options = {
  mm_get_vis_data = mm_get_vis_data,
  mm_get_dy_data = mm_get_dy_data,
  mm_get_vis_path = mm_get_vis_path,
  mm_get_plan_data = mm_get_plan_data,
  mm_get_viz_data = mm_get_viz_data,
}

local posjps_options = {
  mm_get_pos = mm_get_pos,
  mm_get_jps = mm_get_jps,
  mm_get_dypos = mm_get_dypos,
  mm_get_plan_pos = mm_get_plan_pos,
  mm_get_plan_jps = mm_get_plan_jps,
}

local additional_options = {
  mm_set_branch = mm_set_branch,
  mm_set_index = mm_set_index,
  mm_set_model = mm_set_model,
  mm_set_boxsize = mm_set_boxsize,
  mm_set_property = mm_set_property,
  mm_get_property = mm_get_property,
  mm_get_notify = mm_get_notify,
  mm_get_dolist = mm_get_dolist,
}

local function dispatch(options, option, ...)
  begin_call()
  -- The seed writes the option "None"; any spelling of it does nothing.
  if type(option) == "string" and string.lower(option) == "none" then
    return
  end
  local fn = options[option]
  if fn == nil then
    set_status(ST_UNKNOWN_OPTION)
    return nil
  end
  return fn(...)
end

local function mm_get_data(option, ...) return dispatch(data_options, option, ...) end
local function mm_get_posjps(option, ...) return dispatch(posjps_options, option, ...) end
local function mm_additional_function(option, ...)
  return dispatch(additional_options, option, ...)
end

-- Globals: full names, then the seed's short names as the same functions -------------------------

-- Published (see publish) in this order so a runtime that watches global definitions sees every
-- full name before its alias.
local exports = {
  { "mm_init_socket", mm_init_socket },
  { "mm_open_socket", mm_open_socket },
  { "mm_close_socket", mm_close_socket },
  { "mm_start_vision", mm_start_vision },
  { "mm_get_data", mm_get_data },
  { "mm_get_vis_data", mm_get_vis_data },
  { "mm_get_dy_data", mm_get_dy_data },
  { "mm_get_vis_path", mm_get_vis_path },
  { "mm_get_plan_data", mm_get_plan_data },
  { "mm_get_viz_data", mm_get_viz_data },
  { "mm_get_posjps", mm_get_posjps },
  { "mm_get_pos", mm_get_pos },
  { "mm_get_jps", mm_get_jps },
  { "mm_get_dypos", mm_get_dypos },
  { "mm_get_plan_pos", mm_get_plan_pos },
  { "mm_get_plan_jps", mm_get_plan_jps },
  { "mm_start_viz", mm_start_viz },
  { "mm_stop_viz", mm_stop_viz },
  { "mm_additional_function", mm_additional_function },
  { "mm_set_branch", mm_set_branch },
  { "mm_set_index", mm_set_index },
  { "mm_set_model", mm_set_model },
  { "mm_set_boxsize", mm_set_boxsize },
  { "mm_set_property", mm_set_property },
  { "mm_get_property", mm_get_property },
  { "mm_get_notify", mm_get_notify },
  { "mm_get_dolist", mm_get_dolist },
  { "mm_auto_calib", mm_auto_calib },
  { "initSocket", mm_init_socket },
  { "openSkt", mm_open_socket },
  { "closeSkt", mm_close_socket },
  { "startVis", mm_start_vision },
  { "getData", mm_get_data },
  { "getPosejps", mm_get_posjps },
  { "startViz", mm_start_viz },
  { "stopViz", mm_stop_viz },
  { "addFunc", mm_additional_function },
  { "autoCalib", mm_auto_calib },
}
for _, entry in ipairs(exports) do
  publish(entry[1], entry[2])
end

-- Helpers for programs and tests (not part of protocol.md section 8).
M.format_float = format_float
M.format_int = format_int
M.parse_float = parse_float
M.parse_int = parse_int
M.mm_deg_to_arcs = mm_deg_to_arcs

return M
