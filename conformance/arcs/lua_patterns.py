"""Lua string patterns inside the budgets: ``string.find / match / gmatch / gsub`` for the sandbox.

Lua matches patterns in C (lstrlib.c), where the instruction hook never fires, and its matcher
backtracks: ``("a"):rep(40):find(("a*"):rep(20) .. "b")`` runs for hours inside one call, beyond
every budget. The stand-ins below keep the standard functions' meaning exactly and choose, per call,
who does the work:

- the C functions, when the matcher's worst case for this subject and pattern is small
  (``PATTERN_C_LIMIT`` steps: at most milliseconds);
- otherwise ``engine``, a line-by-line Lua copy of Lua 5.3.6's matcher (lstrlib.c: ``match``,
  ``max_expand``, ``min_expand``, captures, ``%b``, ``%f``, back-references, the same error
  messages), which the hook counts like any Lua code, so the instruction and wall-time budgets
  stop it.

The worst case of one match attempt is bounded by the pattern's items: each single-character item
with ``*``, ``+`` or ``-`` tries at most n + 1 lengths, each ``?`` two, everything else one; every
try costs at most n steps. Unanchored searches multiply by the n + 1 start positions. A plain
``find`` costs at most (n + 1) times the needle's length. A test holds the copy equal to the C
matcher on random subjects and patterns, errors included.

``charge(units)`` (from the boot) adds C work done for the program to its instruction count: the
copy's plain search compares whole needles in C, so each comparison is charged by its length.
"""
from __future__ import annotations

PATTERN_C_LIMIT = 4_000_000

PATTERNS_LUA = r"""
return function(c_limit, charge)
  local byte, sub, len = string.byte, string.sub, string.len
  local c_find, c_match, c_gmatch, c_gsub = string.find, string.match, string.gmatch, string.gsub
  local type, tostring, tonumber, error, select, pcall = type, tostring, tonumber, error, select, pcall
  local tointeger, setmetatable, concat, format = math.tointeger, setmetatable, table.concat, string.format
  local unpack, getmetatable = table.unpack, getmetatable

  local L_ESC, CAP_UNFINISHED, CAP_POSITION = 37, -1, -2
  local MAXCCALLS, MAXCAPTURES = 200, 32
  local BYTES_PER_INSTRUCTION = 64   -- C copies and compares about this many bytes in one VM instruction's time

  -- ctype classes of the C locale, as lstrlib.c's match_class asks them.
  local function isalpha(c) return (c >= 65 and c <= 90) or (c >= 97 and c <= 122) end
  local function isdigit(c) return c >= 48 and c <= 57 end
  local function islower(c) return c >= 97 and c <= 122 end
  local function isupper(c) return c >= 65 and c <= 90 end
  local function iscntrl(c) return c < 32 or c == 127 end
  local function isspace(c) return c == 32 or (c >= 9 and c <= 13) end
  local function ispunct(c) return (c >= 33 and c <= 47) or (c >= 58 and c <= 64) or (c >= 91 and c <= 96)
                                   or (c >= 123 and c <= 126) end
  local function isxdigit(c) return isdigit(c) or (c >= 97 and c <= 102) or (c >= 65 and c <= 70) end
  local function tolower(c) if isupper(c) then return c + 32 end return c end

  -- A raised pattern error: caught by the front ends and raised again at the caller's line.
  local Failure = {}
  local function fail(message) error(setmetatable({ message = message }, Failure), 0) end

  -- MatchState: src (string), src_end (one past the last byte), p (pattern), p_end (one past).
  -- Bytes past the end read as 0, as C reads the terminating NUL.
  local function at(str, i) return byte(str, i) or 0 end

  local function match_class(c, cl)
    local res
    local l = tolower(cl)
    if l == 97 then res = isalpha(c)
    elseif l == 99 then res = iscntrl(c)
    elseif l == 100 then res = isdigit(c)
    elseif l == 103 then res = c >= 33 and c <= 126
    elseif l == 108 then res = islower(c)
    elseif l == 112 then res = ispunct(c)
    elseif l == 115 then res = isspace(c)
    elseif l == 117 then res = isupper(c)
    elseif l == 119 then res = isalpha(c) or isdigit(c)
    elseif l == 120 then res = isxdigit(c)
    elseif l == 122 then res = c == 0
    else return cl == c end
    if islower(cl) then return res end
    return not res
  end

  local function class_end(ms, p)
    local c = at(ms.p, p)
    p = p + 1
    if c == L_ESC then
      if p >= ms.p_end then fail("malformed pattern (ends with '%')") end
      return p + 1
    elseif c == 91 then   -- [
      if at(ms.p, p) == 94 then p = p + 1 end
      repeat
        if p >= ms.p_end then fail("malformed pattern (missing ']')") end
        local d = at(ms.p, p)
        p = p + 1
        if d == L_ESC and p < ms.p_end then p = p + 1 end
      until at(ms.p, p) == 93
      return p + 1
    end
    return p
  end

  local function match_bracket_class(ms, c, p, ec)
    local sig = true
    local pat = ms.p
    if at(pat, p + 1) == 94 then sig = false; p = p + 1 end
    p = p + 1
    while p < ec do
      local d = at(pat, p)
      if d == L_ESC then
        p = p + 1
        if match_class(c, at(pat, p)) then return sig end
      elseif at(pat, p + 1) == 45 and p + 2 < ec then   -- a-z
        p = p + 2
        if d <= c and c <= at(pat, p) then return sig end
      elseif d == c then
        return sig
      end
      p = p + 1
    end
    return not sig
  end

  local function single_match(ms, s, p, ep)
    if s >= ms.src_end then return false end
    local c = at(ms.src, s)
    local d = at(ms.p, p)
    if d == 46 then return true
    elseif d == L_ESC then return match_class(c, at(ms.p, p + 1))
    elseif d == 91 then return match_bracket_class(ms, c, p, ep - 1)
    end
    return d == c
  end

  local match

  local function match_balance(ms, s, p)
    if p >= ms.p_end - 1 then fail("malformed pattern (missing arguments to '%b')") end
    if at(ms.src, s) ~= at(ms.p, p) then return nil end
    local b, e, cont = at(ms.p, p), at(ms.p, p + 1), 1
    s = s + 1
    while s < ms.src_end do
      local c = at(ms.src, s)
      if c == e then
        cont = cont - 1
        if cont == 0 then return s + 1 end
      elseif c == b then
        cont = cont + 1
      end
      s = s + 1
    end
    return nil
  end

  local function max_expand(ms, s, p, ep)
    local i = 0
    while single_match(ms, s + i, p, ep) do i = i + 1 end
    while i >= 0 do
      local res = match(ms, s + i, ep + 1)
      if res then return res end
      i = i - 1
    end
    return nil
  end

  local function min_expand(ms, s, p, ep)
    while true do
      local res = match(ms, s, ep + 1)
      if res ~= nil then return res
      elseif single_match(ms, s, p, ep) then s = s + 1
      else return nil end
    end
  end

  local function start_capture(ms, s, p, what)
    local level = ms.level
    if level >= MAXCAPTURES then fail("too many captures") end
    ms.init[level] = s
    ms.len[level] = what
    ms.level = level + 1
    local res = match(ms, s, p)
    if res == nil then ms.level = ms.level - 1 end
    return res
  end

  local function capture_to_close(ms)
    local level = ms.level - 1
    while level >= 0 do
      if ms.len[level] == CAP_UNFINISHED then return level end
      level = level - 1
    end
    fail("invalid pattern capture")
  end

  local function end_capture(ms, s, p)
    local l = capture_to_close(ms)
    ms.len[l] = s - ms.init[l]
    local res = match(ms, s, p)
    if res == nil then ms.len[l] = CAP_UNFINISHED end
    return res
  end

  local function check_capture(ms, l)
    l = l - 49   -- '1'
    if l < 0 or l >= ms.level or ms.len[l] == CAP_UNFINISHED then
      fail(format("invalid capture index %%%d", l + 1))
    end
    return l
  end

  local function match_capture(ms, s, l)
    l = check_capture(ms, l)
    local n = ms.len[l]
    if n < 0 then return nil end   -- a position capture: C compares its length as a size_t
    if ms.src_end - s >= n and sub(ms.src, ms.init[l], ms.init[l] + n - 1) == sub(ms.src, s, s + n - 1) then
      return s + n
    end
    return nil
  end

  match = function(ms, s, p)
    if ms.matchdepth == 0 then fail("pattern too complex") end
    ms.matchdepth = ms.matchdepth - 1
    local pat = ms.p
    while true do   -- "goto init" of lstrlib.c
      if p == ms.p_end then break end
      local c = at(pat, p)
      local default = false
      if c == 40 then   -- (
        if at(pat, p + 1) == 41 then s = start_capture(ms, s, p + 2, CAP_POSITION)
        else s = start_capture(ms, s, p + 1, CAP_UNFINISHED) end
        break
      elseif c == 41 then   -- )
        s = end_capture(ms, s, p + 1)
        break
      elseif c == 36 and p + 1 == ms.p_end then   -- $ at the end
        if s ~= ms.src_end then s = nil end
        break
      elseif c == L_ESC then
        local d = at(pat, p + 1)
        if d == 98 then   -- %b
          s = match_balance(ms, s, p + 2)
          if s == nil then break end
          p = p + 4
        elseif d == 102 then   -- %f
          p = p + 2
          if at(pat, p) ~= 91 then fail("missing '[' after '%f' in pattern") end
          local ep = class_end(ms, p)
          local previous = (s == ms.src_init) and 0 or at(ms.src, s - 1)
          if not match_bracket_class(ms, previous, p, ep - 1)
             and match_bracket_class(ms, at(ms.src, s), p, ep - 1) then
            p = ep
          else
            s = nil
            break
          end
        elseif d >= 48 and d <= 57 then   -- %0-%9
          s = match_capture(ms, s, d)
          if s == nil then break end
          p = p + 2
        else
          default = true
        end
      else
        default = true
      end
      if default then
        local ep = class_end(ms, p)
        local e = at(pat, ep)
        if not single_match(ms, s, p, ep) then
          if e == 42 or e == 63 or e == 45 then   -- * ? -: accept empty
            p = ep + 1
          else
            s = nil
            break
          end
        elseif e == 63 then   -- ?
          local res = match(ms, s + 1, ep + 1)
          if res ~= nil then s = res; break end
          p = ep + 1
        elseif e == 43 then   -- +
          s = max_expand(ms, s + 1, p, ep)
          break
        elseif e == 42 then   -- *
          s = max_expand(ms, s, p, ep)
          break
        elseif e == 45 then   -- -
          s = min_expand(ms, s, p, ep)
          break
        else
          s = s + 1
          p = ep
        end
      end
    end
    ms.matchdepth = ms.matchdepth + 1
    return s
  end

  local function new_state(src, pat, p_start)
    return { src = src, src_init = 1, src_end = len(src) + 1, p = pat, p_end = len(pat) + 1,
             level = 0, init = {}, len = {}, matchdepth = MAXCCALLS, p_start = p_start }
  end
  local function reprep(ms) ms.level = 0; ms.matchdepth = MAXCCALLS end

  local function one_capture(ms, i, s, e)
    if i >= ms.level then
      if i == 0 then return sub(ms.src, s, e - 1) end
      fail(format("invalid capture index %%%d", i + 1))
    end
    local l = ms.len[i]
    if l == CAP_UNFINISHED then fail("unfinished capture") end
    if l == CAP_POSITION then return ms.init[i] - ms.src_init + 1 end
    return sub(ms.src, ms.init[i], ms.init[i] + l - 1)
  end

  local function captures(ms, s, e, whole)
    local n = (ms.level == 0 and whole) and 1 or ms.level
    local out = {}
    for i = 0, n - 1 do out[i + 1] = one_capture(ms, i, s, e) end
    return out, n
  end

  -- Errors: a pattern error is raised again at the caller's line, anything else (a replacement
  -- function's own error) as it was.
  local function protect(ok, ...)
    if ok then return ... end
    local err = ...
    if type(err) == "table" and getmetatable(err) == Failure then error(err.message, 2) end
    error(err, 0)
  end

  local engine = {}
  -- str_find_aux of lstrlib.c, after the arguments are checked and the plain case is done.
  function engine.find_aux(s, p, init, find)
    local ls = len(s)
    local anchor = at(p, 1) == 94
    local ms = new_state(s, p, anchor and 2 or 1)
    local s1 = init
    repeat
      reprep(ms)
      local res = match(ms, s1, ms.p_start)
      if res ~= nil then
        if find then
          local caps, n = captures(ms, nil, nil, false)
          return s1, res - 1, unpack(caps, 1, n)
        end
        local caps, n = captures(ms, s1, res, true)
        return unpack(caps, 1, n)
      end
      s1 = s1 + 1
    until s1 > ms.src_end or anchor
    return nil
  end

  -- Each comparison copies and compares lp bytes in C: charged to the instruction budget.
  function engine.plain_find(s, p, init)
    local lp = len(p)
    if lp == 0 then return init, init - 1 end
    local last = len(s) - lp + 1
    local first = byte(p, 1)
    local units = lp // BYTES_PER_INSTRUCTION
    local i = init
    while i <= last do
      if byte(s, i) == first then
        charge(units)
        if sub(s, i, i + lp - 1) == p then return i, i + lp - 1 end
      end
      i = i + 1
    end
    return nil
  end

  function engine.gmatch(s, p)
    local ms = new_state(s, p, 1)
    local src, lastmatch = 1, nil
    return function()
      while src <= ms.src_end do
        reprep(ms)
        local e = match(ms, src, 1)
        if e ~= nil and e ~= lastmatch then
          local from = src
          src, lastmatch = e, e
          local caps, n = captures(ms, from, e, true)
          return unpack(caps, 1, n)
        end
        src = src + 1
      end
      return nil
    end
  end

  local function add_s(ms, out, s, e, news)
    local l, i = len(news), 1
    while i <= l do
      local c = byte(news, i)
      if c ~= L_ESC then
        out[#out + 1] = sub(news, i, i)
      else
        i = i + 1
        local d = at(news, i)
        if not isdigit(d) then
          if d ~= L_ESC then fail("invalid use of '%' in replacement string") end
          out[#out + 1] = "%"
        elseif d == 48 then
          out[#out + 1] = sub(ms.src, s, e - 1)
        else
          local v = one_capture(ms, d - 49, s, e)
          out[#out + 1] = tostring(v)
        end
      end
      i = i + 1
    end
  end

  function engine.gsub(src, p, repl, max_s)
    local tr = type(repl)
    local anchor = at(p, 1) == 94
    local ms = new_state(src, p, anchor and 2 or 1)
    local out, n, pos, lastmatch = {}, 0, 1, nil
    while n < max_s do
      reprep(ms)
      local e = match(ms, pos, ms.p_start)
      if e ~= nil and e ~= lastmatch then
        n = n + 1
        if tr == "function" then
          local caps, k = captures(ms, pos, e, true)
          local v = repl(unpack(caps, 1, k))
          if not v then v = sub(src, pos, e - 1)
          elseif type(v) ~= "string" and type(v) ~= "number" then
            fail(format("invalid replacement value (a %s)", type(v)))
          end
          out[#out + 1] = tostring(v)
        elseif tr == "table" then
          local v = repl[one_capture(ms, 0, pos, e)]
          if not v then v = sub(src, pos, e - 1)
          elseif type(v) ~= "string" and type(v) ~= "number" then
            fail(format("invalid replacement value (a %s)", type(v)))
          end
          out[#out + 1] = tostring(v)
        else
          add_s(ms, out, pos, e, tostring(repl))
        end
        pos, lastmatch = e, e
      elseif pos < ms.src_end then
        out[#out + 1] = sub(src, pos, pos)
        pos = pos + 1
      else
        break
      end
      if anchor then break end
    end
    out[#out + 1] = sub(src, pos)
    return concat(out), n
  end

  -- The worst case of the C matcher, in steps. ----------------------------------------------------
  local cost_cache = setmetatable({}, { __mode = "k" })
  local function shape(p)
    -- items, quantified (* + -), optional (?): counted as class_end reads the pattern; a malformed
    -- rest counts as nothing (the matcher stops there with its error).
    local i, lp = 1, len(p)
    if byte(p, 1) == 94 then i = 2 end
    local items, q, r = 0, 0, 0
    while i <= lp do
      local c = byte(p, i)
      items = items + 1
      local ep
      if c == 40 or c == 41 then
        i = i + 1
      elseif c == L_ESC and byte(p, i + 1) == 98 then
        i = i + 4
      elseif c == L_ESC and byte(p, i + 1) == 102 then
        local ok, e = pcall(class_end, { p = p, p_end = lp + 1 }, i + 2)
        if not ok then break end
        i = e
      elseif c == L_ESC and isdigit(byte(p, i + 1) or 0) then
        i = i + 2
      else
        local ok, e = pcall(class_end, { p = p, p_end = lp + 1 }, i)
        if not ok then break end
        local suffix = byte(p, e)
        if suffix == 42 or suffix == 43 or suffix == 45 then q = q + 1; e = e + 1
        elseif suffix == 63 then r = r + 1; e = e + 1 end
        i = e
      end
    end
    return items, q, r
  end
  local function worst(n, p, starts)
    local items, q, r = shape(p)
    return starts * (items + 1) * (n + 1) ^ (q + 1) * 2 ^ r
  end

  -- Front ends: the C function's argument checks stay the C function's (the call is delegated
  -- whenever an argument is one the fast path would not see the same way).
  local function as_string(v)
    local t = type(v)
    if t == "string" then return v end
    if t == "number" then return tostring(v) end
    return nil
  end
  local function start_of(init, ls)
    if init == nil then return 1 end
    local k = tointeger(tonumber(init))
    if k == nil then return nil end
    if k < 0 then k = ls + k + 1 elseif k == 0 then k = 1 end   -- posrelat
    if k < 1 then k = 1 end
    return k
  end
  local function nospecials(p) return c_find(p, "[%^%$%*%+%?%.%(%[%%%-]") == nil end

  local stand_ins = {}
  stand_ins.find = function(s, p, init, plain, ...)
    local ss, ps = as_string(s), as_string(p)
    local ls = ss and len(ss)
    local k = ss and ps and start_of(init, ls)
    if k == nil or k > ls + 1 then return c_find(s, p, init, plain, ...) end
    if plain or nospecials(ps) then
      if (ls - k + 2) * (len(ps) + 1) <= c_limit then return c_find(s, p, init, plain, ...) end
      return engine.plain_find(ss, ps, k)
    end
    if worst(ls - k + 1, ps, byte(ps, 1) == 94 and 1 or ls - k + 2) <= c_limit then
      return c_find(s, p, init, plain, ...)
    end
    return protect(pcall(engine.find_aux, ss, ps, k, true))
  end
  stand_ins.match = function(s, p, init, ...)
    local ss, ps = as_string(s), as_string(p)
    local ls = ss and len(ss)
    local k = ss and ps and start_of(init, ls)
    if k == nil or k > ls + 1 or worst(ls - k + 1, ps, byte(ps, 1) == 94 and 1 or ls - k + 2) <= c_limit then
      return c_match(s, p, init, ...)
    end
    return protect(pcall(engine.find_aux, ss, ps, k, false))
  end
  stand_ins.gmatch = function(s, p, ...)
    local ss, ps = as_string(s), as_string(p)
    if ss == nil or ps == nil or worst(len(ss), ps, 2 * (len(ss) + 1)) <= c_limit then
      return c_gmatch(s, p, ...)
    end
    local it = engine.gmatch(ss, ps)
    return function() return protect(pcall(it)) end
  end
  stand_ins.gsub = function(s, p, repl, n, ...)
    local ss, ps = as_string(s), as_string(p)
    local tr = type(repl)
    local max_s = n == nil and (ss and len(ss) + 1) or tointeger(tonumber(n))
    if ss == nil or ps == nil or max_s == nil
       or not (tr == "string" or tr == "number" or tr == "function" or tr == "table")
       or worst(len(ss), ps, byte(ps, 1) == 94 and 1 or len(ss) + 1) <= c_limit then
      return c_gsub(s, p, repl, n, ...)
    end
    return protect(pcall(engine.gsub, ss, ps, repl, max_s))
  end
  return stand_ins, engine
end
"""
