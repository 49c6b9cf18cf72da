"""Checks of a Lua program: compile with a real Lua 5.3 (lupa), then check its use of the ARCS API
(lua_calls.py: argument counts, `sched` fields; lua_globals.py: every global it reads is defined by
it, standard Lua, an ARCS global or an mm_* name, with a "did you mean" from the catalogue) and run
luacheck when installed, for its own warnings on top. The global check is ours and needs no
luacheck, so lint never quietly weakens where luacheck is missing; where both run, luacheck's
"accessing undefined variable" for a name ours reported on the same line is left out.

Compiling never runs the program (`load(src, name, "t")` only). luacheck runs with `--std lua53`,
`--allow-defined` (a global the program defines itself, e.g. `function waitForMotionComplete()`,
is fine), the ARCS globals as read-only globals and the mm_* library's globals as settable ones
(both from templates/arcs_lua/arcs_api.json), so any other global is reported. A program binds
the robot environment with `local _ENV = sched.select_robot(1)`; after such a binding luacheck
would see every global as a field of a local and report none, so each binding of `_ENV` is
renamed `_` (same length: lines and columns stay) in the text luacheck gets. The argument check
is ours and runs without luacheck. This module fixes nothing and prints nothing.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from ..conformance.arcs.api import load_api
from ..conformance.arcs.lua_compile import compile_error
from ..conformance.arcs.lua_sandbox import PLAIN_GLOBALS
from ..conformance.arcs.variants import HAS_CONNECTED
from .lua_calls import check_calls
from .lua_globals import undefined_globals
from .lua_names import LUA53_GLOBALS, api_names
from .lua_tokens import LuaTokenError, Token, tokenize

LUACHECK_TIMEOUT_S = 60
_LUACHECK_RE = re.compile(r"^(?P<name>.*?):(?P<line>\d+):(?P<col>\d+): (?P<message>.*)$")


@dataclass(frozen=True)
class Finding:
    file: str
    line: int
    message: str
    column: int | None = None
    tool: str = "lua"  # "lua" (compile error), "arcs" (use of the ARCS API) or "luacheck"

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" + (f":{self.column}" if self.column is not None else "")
        return f"{where}: {self.message}"


@dataclass(frozen=True)
class LintResult:
    name: str
    findings: tuple[Finding, ...] = ()
    compiled: bool = True
    luacheck_ran: bool = False
    notes: tuple[str, ...] = field(default=())  # e.g. "luacheck not installed"

    @property
    def ok(self) -> bool:
        return not self.findings

    def report(self) -> str:
        return "".join(f"{f}\n" for f in self.findings)


class LintInputError(ValueError):
    """The file cannot be read (exit 2), as opposed to findings in it (exit 1)."""



def compile_lua(source: bytes | str, name: str) -> Finding | None:
    """Compile without running; the first syntax error as a Finding, or None."""
    error = compile_error(source, name)
    return None if error is None else Finding(name, error.line, error.message, None, "lua")


def luacheck_path() -> str | None:
    return shutil.which("luacheck")


def luacheck_args(name: str) -> list[str]:
    api = api_names()
    # Line length is style, not correctness: a long description string must not fail a program.
    return ["--std", "lua53", "--codes", "--no-color", "--no-config", "--formatter", "plain",
            "--no-max-line-length", "--allow-defined", "--filename", name,
            "--globals", *sorted(api.mm), "--read-globals", *sorted(api.arcs), "--", "-"]


def _as_bytes(source: bytes | str) -> bytes:
    return source.encode("utf-8") if isinstance(source, str) else source


def _binds(tokens: list[Token], i: int) -> bool:
    """Whether the name at i is being bound: in a `local` or `for` name list or a parameter list."""
    j = i - 1
    while j >= 1 and tokens[j].is_op(",") and tokens[j - 1].kind == "name":
        j -= 2
    if j < 0:
        return False
    if tokens[j].is_keyword("local", "for"):
        return True
    if not tokens[j].is_op("("):
        return False
    k = j - 1  # function [a.b:c](params)
    while k >= 2 and tokens[k].kind == "name" and tokens[k - 1].is_op(".", ":"):
        k -= 2
    if k >= 0 and tokens[k].kind == "name":
        k -= 1
    return k >= 0 and tokens[k].is_keyword("function")


def neutralise_env(source: bytes | str) -> bytes:
    """The program with every binding of `_ENV` renamed `_   `, for luacheck (see the module doc).

    Uses of `_ENV` (`_ENV[k] = v`) stay: luacheck then takes them as the chunk's environment.
    """
    data = _as_bytes(source)
    text = data.decode("latin-1")  # one character per byte: offsets are byte offsets
    out = list(text)
    tokens = tokenize(text)
    for i, tok in enumerate(tokens):
        if tok.kind == "name" and tok.text == "_ENV" and _binds(tokens, i):
            out[tok.start:tok.end] = list("_   ")
    return "".join(out).encode("latin-1")


def run_luacheck(source: bytes | str, name: str) -> tuple[Finding, ...] | None:
    """luacheck findings, or None when luacheck is not installed."""
    exe = luacheck_path()
    if exe is None:
        return None
    try:
        data = neutralise_env(source)
    except LuaTokenError:  # already a finding of check_api_use; luacheck still gets the program
        data = _as_bytes(source)
    proc = subprocess.run([exe, *luacheck_args(name)], input=data, capture_output=True,
                          timeout=LUACHECK_TIMEOUT_S, check=False)
    if proc.returncode > 2:  # 3+: luacheck itself failed; say so rather than pass silently
        msg = (proc.stderr or proc.stdout).decode("utf-8", "replace").strip().splitlines()
        return (Finding(name, 1, f"luacheck failed: {msg[0] if msg else proc.returncode}", None, "luacheck"),)
    out: list[Finding] = []
    for line in proc.stdout.decode("utf-8", "replace").splitlines():
        m = _LUACHECK_RE.match(line)
        if m and not _mm_handover(m.group("message")):
            out.append(Finding(name, int(m.group("line")), _explained(m.group("message")),
                               int(m.group("col")), "luacheck"))
    return tuple(out)


_UNDEFINED_RE = re.compile(r"^\(W113\) accessing undefined variable '(?P<name>[A-Za-z_][A-Za-z_0-9]*)'$")
_UNUSED_RE = re.compile(r"^\(W131\) unused global variable '(?P<name>[A-Za-z_][A-Za-z_0-9]*)'$")


def _mm_handover(message: str) -> bool:
    """An mm_* global set and not read here (MM_PROFILE by a program, g_mm_last_error by the
    library): the other side reads it. --allow-defined would call it unused."""
    m = _UNUSED_RE.match(message)
    return m is not None and m.group("name") in api_names().mm


# Names programs reach for that no controller has, and what AUBOScope programs do instead.
_NOT_ARCS = {
    "waitForMotionComplete": "no ARCS function: define it as AUBOScope programs do, "
                             "while getQueueSize() > 0 or not isSteady() do sched.sync() end",
}


def _explained(message: str) -> str:
    """luacheck's message, plus where the name really is when it is a `sched` field."""
    m = _UNDEFINED_RE.match(message)
    if m and m.group("name") in api_names().sched:
        return f"{message} (it is sched.{m.group('name')}: a field of require('aubo').sched, no global)"
    if m and m.group("name") in _NOT_ARCS:
        return f"{message} ({_NOT_ARCS[m.group('name')]})"
    return message


def check_api_use(source: bytes | str, name: str) -> tuple[Finding, ...]:
    """The ARCS API checks of lua_calls.py (argument counts, `sched` / `aubo` fields) and of
    lua_globals.py (globals read that nothing defines) as findings."""
    text = _as_bytes(source).decode("latin-1")
    try:
        problems = check_calls(text, load_api())
        unknown = undefined_globals(text)
    except LuaTokenError as exc:  # compiled, yet not tokenizable: say so rather than pass silently
        return (Finding(name, exc.line, f"cannot check the ARCS API use: {exc}", None, "arcs"),)
    found = [Finding(name, p.line, p.message, None, "arcs") for p in problems]
    found += [Finding(name, u.line, f"(W113) accessing undefined variable '{u.name}'"
                      + (f" ({u.hint})" if u.hint else ""), u.column, "arcs") for u in unknown]
    return tuple(found)


def _not_reported_twice(ours: tuple[Finding, ...], theirs: tuple[Finding, ...]) -> tuple[Finding, ...]:
    """luacheck's undefined-variable findings for a name our check reported on the same line go."""
    def key(f: Finding) -> tuple[int, str] | None:
        m = _UNDEFINED_RE.match(_undefined_head(f.message))
        return (f.line, m.group("name")) if m else None

    reported = {key(f) for f in ours} - {None}
    return tuple(f for f in theirs if key(f) not in reported)


def _undefined_head(message: str) -> str:
    """``(W113) accessing undefined variable 'x'`` without what a finding adds after it."""
    end = message.find("'", message.find("'") + 1)
    return message[:end + 1] if message.startswith("(W113)") and end > 0 else message


def _in_order(findings: tuple[Finding, ...]) -> tuple[Finding, ...]:
    return tuple(sorted(findings, key=lambda f: (f.line, f.column or 0)))


def lint_source(text: bytes | str, name: str = "program.lua", use_luacheck: bool = True) -> LintResult:
    error = compile_lua(text, name)
    if error is not None:
        # A file that does not compile gets no other pass: its syntax error says it all.
        return LintResult(name, (error,), compiled=False)
    api_findings = _in_order(check_api_use(text, name))
    unproven = unprovable_uses(text) + unguarded_calls(text)
    if not use_luacheck:
        return LintResult(name, api_findings, notes=("luacheck skipped: compiled, ARCS calls and globals checked; "
                                                     "luacheck's own warnings (unused and shadowed variables, "
                                                     "unreachable code) not", *unproven))
    found = run_luacheck(text, name)
    if found is None:
        return LintResult(name, api_findings,
                          notes=("luacheck not installed: compiled, ARCS calls and globals checked; luacheck's "
                                 "own warnings (unused and shadowed variables, unreachable code) not checked "
                                 "(Debian package lua-check)", *unproven))
    return LintResult(name, _in_order(api_findings + _not_reported_twice(api_findings, found)), luacheck_ran=True,
                      notes=unproven)


# Standard Lua 5.3 globals a controller has and the simulated runtime does not offer (its sandbox).
_NOT_IN_THE_RUNTIME = frozenset(LUA53_GLOBALS - PLAIN_GLOBALS - {"_ENV"})


def unprovable_uses(source: bytes | str) -> tuple[str, ...]:
    """Notes, not findings: a program may use io or debug on a controller (standard Lua), but `arcsmm
    run` and certification cannot run it, since the simulated runtime's sandbox offers neither."""
    try:
        uses = undefined_globals(_as_bytes(source).decode("latin-1"), absent=_NOT_IN_THE_RUNTIME)
    except LuaTokenError:
        return ()
    return tuple(f"line {u.line}: {u.name} is standard Lua a controller has, but arcsmm's simulated "
                 "runtime does not offer it (a sealed sandbox): `arcsmm run` cannot run this program"
                 for u in uses if u.name in _NOT_IN_THE_RUNTIME)


def unguarded_calls(source: bytes | str) -> tuple[str, ...]:
    """Notes, not findings: calls of socketHasConnected in a program that never tests the name
    itself (``if socketHasConnected then``, ``local probe = socketHasConnected``). Some controllers
    lack the function (SDK 0.25, docs/spec/arcs-api.md §3 point 4), and there a call of it stops
    the program; a program meant for controllers that have it may call it as it is."""
    try:
        tokens = tokenize(_as_bytes(source).decode("latin-1"))
    except LuaTokenError:
        return ()
    calls, tested = [], False
    for before, token, after in zip([None, *tokens], tokens, [*tokens[1:], None]):
        if token.kind != "name" or token.text != HAS_CONNECTED or (before is not None and before.is_op(".", ":")):
            continue
        if after is not None and (after.is_op("(", "{") or after.kind == "string"):   # f(x), f{...}, f"x"
            calls.append(token.line)
        else:
            tested = True
    if tested or not calls:
        return ()
    return (f"line {calls[0]}: {HAS_CONNECTED} is called without a test that it exists: it is absent on some "
            f"controllers (SDK 0.25), where the call stops the program; `if {HAS_CONNECTED} then ... end` "
            "runs on both",)


def lint_file(path: str | Path, use_luacheck: bool = True) -> LintResult:
    from arcsmm.input_files import read_input   # the one opener: regular files only, bounded

    p = Path(path)
    data = read_input(p, "program", ("program", "other"), "a Lua program")
    return lint_source(data, str(p), use_luacheck)
