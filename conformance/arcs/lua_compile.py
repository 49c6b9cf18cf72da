"""Compile Lua 5.3 source without running it: the syntax check a controller does when it loads a file.

``load(src, name, "t")`` in a real Lua 5.3 (lupa); one interpreter per process, made on first use.
Shared by ``arcsmm lint`` (generator/lint.py) and ``certify --library``, so both refuse the same files.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

_LUA_ERROR_RE = re.compile(r"^(?P<name>.*?):(?P<line>\d+): (?P<message>.*)$", re.S)


@dataclass(frozen=True)
class CompileError:
    name: str
    line: int
    message: str

    def __str__(self) -> str:
        return f"{self.name}:{self.line}: {self.message}"


@lru_cache(maxsize=1)
def _lua_load():
    from lupa import lua53  # imported lazily: only compiling needs a Lua

    runtime = lua53.LuaRuntime(unpack_returned_tuples=True, register_eval=False)
    return runtime.eval("function(src, name) local f, err = load(src, name, 't'); return f ~= nil, err end")


def compile_error(source: bytes | str, name: str) -> CompileError | None:
    """The first syntax error of ``source`` (reported under ``name``), or None when it compiles."""
    data = source.encode("utf-8") if isinstance(source, str) else source
    # "=name" makes Lua report errors as "name:line:" instead of '[string "..."]:line:'.
    ok, err = _lua_load()(data, ("=" + name).encode("utf-8", "surrogateescape"))   # a name that is not UTF-8
    if ok:
        return None
    text = err.decode("utf-8", "replace") if isinstance(err, bytes) else str(err)
    m = _LUA_ERROR_RE.match(text)
    if m:
        return CompileError(name, int(m.group("line")), m.group("message"))
    return CompileError(name, 1, text)
