"""Checks of a Lua program: compile with a real Lua 5.3 (lupa), then luacheck when installed.

Compiling never runs the program (`load(src, name, "t")` only). luacheck runs with `--std lua53`,
the ARCS functions as read-only globals and the mm_* library's globals as settable ones (both
from templates/arcs_lua/arcs_api.json). This module fixes nothing and prints nothing.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from .lua_names import api_names

LUACHECK_TIMEOUT_S = 60
_LUA_ERROR_RE = re.compile(r"^(?P<name>.*?):(?P<line>\d+): (?P<message>.*)$", re.S)
_LUACHECK_RE = re.compile(r"^(?P<name>.*?):(?P<line>\d+):(?P<col>\d+): (?P<message>.*)$")


@dataclass(frozen=True)
class Finding:
    file: str
    line: int
    message: str
    column: int | None = None
    tool: str = "lua"  # "lua" (compile error) or "luacheck"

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


@lru_cache(maxsize=1)
def _lua_load():
    from lupa import lua53  # imported lazily: only lint needs a Lua

    runtime = lua53.LuaRuntime(unpack_returned_tuples=True, register_eval=False)
    return runtime.eval("function(src, name) local f, err = load(src, name, 't'); return f ~= nil, err end")


def compile_lua(source: bytes | str, name: str) -> Finding | None:
    """Compile without running; the first syntax error as a Finding, or None."""
    data = source.encode("utf-8") if isinstance(source, str) else source
    # "=name" makes Lua report errors as "name:line:" instead of '[string "..."]:line:'.
    ok, err = _lua_load()(data, ("=" + name).encode("utf-8"))
    if ok:
        return None
    text = err.decode("utf-8", "replace") if isinstance(err, bytes) else str(err)
    m = _LUA_ERROR_RE.match(text)
    if m:
        return Finding(name, int(m.group("line")), m.group("message"), None, "lua")
    return Finding(name, 1, text, None, "lua")


def luacheck_path() -> str | None:
    return shutil.which("luacheck")


def luacheck_args(name: str) -> list[str]:
    api = api_names()
    # Line length is style, not correctness: a long description string must not fail a program.
    return ["--std", "lua53", "--codes", "--no-color", "--no-config", "--formatter", "plain",
            "--no-max-line-length", "--filename", name,
            "--globals", *sorted(api.mm), "--read-globals", *sorted(api.arcs), "--", "-"]


def run_luacheck(source: bytes | str, name: str) -> tuple[Finding, ...] | None:
    """luacheck findings, or None when luacheck is not installed."""
    exe = luacheck_path()
    if exe is None:
        return None
    data = source.encode("utf-8") if isinstance(source, str) else source
    proc = subprocess.run([exe, *luacheck_args(name)], input=data, capture_output=True,
                          timeout=LUACHECK_TIMEOUT_S, check=False)
    if proc.returncode > 2:  # 3+: luacheck itself failed; say so rather than pass silently
        msg = (proc.stderr or proc.stdout).decode("utf-8", "replace").strip().splitlines()
        return (Finding(name, 1, f"luacheck failed: {msg[0] if msg else proc.returncode}", None, "luacheck"),)
    out: list[Finding] = []
    for line in proc.stdout.decode("utf-8", "replace").splitlines():
        m = _LUACHECK_RE.match(line)
        if m:
            out.append(Finding(name, int(m.group("line")), m.group("message"), int(m.group("col")), "luacheck"))
    return tuple(out)


def lint_source(text: bytes | str, name: str = "program.lua", use_luacheck: bool = True) -> LintResult:
    error = compile_lua(text, name)
    if error is not None:
        # A file that does not compile gets no luacheck pass: its syntax error says it all.
        return LintResult(name, (error,), compiled=False)
    if not use_luacheck:
        return LintResult(name, (), notes=("luacheck skipped",))
    found = run_luacheck(text, name)
    if found is None:
        return LintResult(name, (), notes=("luacheck not installed: compiled only",))
    return LintResult(name, found, luacheck_ran=True)


def lint_file(path: str | Path, use_luacheck: bool = True) -> LintResult:
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise LintInputError(f"{p}: cannot read: {exc.strerror or exc}") from None
    return lint_source(data, str(p), use_luacheck)
