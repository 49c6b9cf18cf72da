"""Globals a Lua program reads that nothing defines: the check `arcsmm lint` makes with or without
luacheck (a misspelled ARCS name such as `movJ` stops the robot cell on a controller).

It works on the tokens (lua_tokens.py) with Lua's block structure: `function`, `do`, `then`,
`repeat` open a scope; `local`, `for` and parameter lists bind names in it; `end`, `else`,
`elseif`, `until` close it. A name is a global read when it is not bound in an enclosing scope,
not a field (after `.` or `:`), not a table constructor's key, not a `goto` label. As with luacheck's
`--allow-defined`, a global the program assigns anywhere (`x = ...`, `function f()`) is defined
everywhere. What a name may be without being defined: a standard Lua 5.3 global, an ARCS global or
an mm_* name (templates/arcs_lua/arcs_api.json). It errs towards silence: a name it cannot place
is not reported, so the only findings are names a controller would not have.
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass

from .lua_names import LUA53_GLOBALS, api_names
from .lua_tokens import Token, tokenize

_OPENERS = ("do", "then", "repeat")


@dataclass(frozen=True)
class UndefinedGlobal:
    line: int
    column: int
    name: str
    hint: str | None        # "did you mean moveJoint?", or where the name really lives


def _assigned_globals(tokens: list[Token]) -> set[str]:
    """Names assigned somewhere outside a table constructor: `a = `, `a, b = `, `function a(`."""
    out: set[str] = set()
    braces = 0
    for i, tok in enumerate(tokens):
        if tok.is_op("{"):
            braces += 1
        elif tok.is_op("}"):
            braces = max(0, braces - 1)
        elif tok.kind == "name" and braces == 0:
            before = tokens[i - 1] if i > 0 else None
            if before is not None and before.is_op(".", ":"):
                continue
            if before is not None and before.is_keyword("function"):
                if i + 1 < len(tokens) and tokens[i + 1].is_op("("):
                    out.add(tok.text)        # function f(): f is assigned; function M.f(): M is read
                continue
            if before is not None and before.is_keyword("local", "for"):
                continue
            j = i
            while j + 2 < len(tokens) and tokens[j + 1].is_op(",") and tokens[j + 2].kind == "name":
                j += 2
            if j + 1 < len(tokens) and tokens[j + 1].is_op("="):
                out.update(t.text for t in tokens[i:j + 1:2])
    return out


def undefined_globals(text: str, absent: frozenset[str] = frozenset()) -> list[UndefinedGlobal]:
    """Every read of a global that is neither defined by the program nor offered (see the module doc);
    ``absent``: standard globals to take as not offered (to find where a program uses them)."""
    tokens = tokenize(text)
    api = api_names()
    known = (LUA53_GLOBALS - absent) | api.arcs | api.mm | _assigned_globals(tokens)
    scopes: list[tuple[set[str], str]] = [(set(), "chunk")]     # (bound names, kind)
    pending: set[str] = set()        # for-loop names, bound when the loop's `do` opens its block
    brackets: list[str] = []         # "(", "[", "{" as nested
    out: list[UndefinedGlobal] = []
    line_starts = [0] + [i + 1 for i, c in enumerate(text) if c == "\n"]

    def column(tok: Token) -> int:
        lo, hi = 0, len(line_starts) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if line_starts[mid] <= tok.start:
                lo = mid
            else:
                hi = mid - 1
        return tok.start - line_starts[lo] + 1

    def bound(name: str) -> bool:
        return any(name in names for names, _ in scopes)

    def close() -> None:
        while len(scopes) > 1 and scopes[-1][1] == "repeat-closed":
            scopes.pop()
        if len(scopes) > 1:
            scopes.pop()

    i = 0
    while i < len(tokens):
        tok = tokens[i]
        before = tokens[i - 1] if i > 0 else None
        if tok.kind == "keyword":
            word = tok.text
            if word == "function":
                # [local] function NAME[.a.b][:m] (params) / function (params)
                j = i + 1
                method = False
                if j < len(tokens) and tokens[j].kind == "name":
                    first = tokens[j]
                    if before is not None and before.is_keyword("local"):
                        scopes[-1][0].add(first.text)
                    elif (j + 1 < len(tokens) and tokens[j + 1].is_op(".", ":") and not bound(first.text)
                          and first.text not in known):   # function M.f(): M must exist
                        out.append(UndefinedGlobal(first.line, column(first), first.text, _hint(first.text)))
                    j += 1
                    while j + 1 < len(tokens) and tokens[j].is_op(".", ":") and tokens[j + 1].kind == "name":
                        method = method or tokens[j].is_op(":")
                        j += 2
                params: set[str] = {"self"} if method else set()
                if j < len(tokens) and tokens[j].is_op("("):
                    j += 1
                    while j < len(tokens) and not tokens[j].is_op(")"):
                        if tokens[j].kind == "name":
                            params.add(tokens[j].text)
                        j += 1
                scopes.append((params, "function"))
                i = j + 1
                continue
            if word == "local":
                j = i + 1
                if j < len(tokens) and tokens[j].is_keyword("function"):
                    i = j            # handled as `function` above, with `local` before it
                    continue
                while j < len(tokens) and tokens[j].kind == "name":
                    scopes[-1][0].add(tokens[j].text)
                    if j + 1 < len(tokens) and tokens[j + 1].is_op(","):
                        j += 2
                    else:
                        j += 1
                        break
                i = j
                continue
            if word == "for":
                j = i + 1
                while j < len(tokens) and tokens[j].kind == "name":
                    pending.add(tokens[j].text)
                    j += 2 if j + 1 < len(tokens) and tokens[j + 1].is_op(",") else 1
                i = j
                continue
            if word in _OPENERS:
                scopes.append((set(pending), word))
                pending = set()
            elif word in ("end", "elseif"):
                close()
            elif word == "else":
                close()
                scopes.append((set(), "else"))
            elif word == "until":
                # The condition still sees the block's locals: the scope closes at the next closer.
                while len(scopes) > 1 and scopes[-1][1] == "repeat-closed":
                    scopes.pop()
                if len(scopes) > 1:
                    names, _ = scopes.pop()
                    scopes.append((names, "repeat-closed"))
            elif word == "goto" and i + 1 < len(tokens):
                i += 2
                continue
            i += 1
            continue
        if tok.kind == "op":
            if tok.text in ("(", "[", "{"):
                brackets.append(tok.text)
            elif tok.text in (")", "]", "}") and brackets:
                brackets.pop()
            elif tok.text == "::" and i + 2 < len(tokens):
                i += 3               # ::label::
                continue
            i += 1
            continue
        if tok.kind == "name":
            after = tokens[i + 1] if i + 1 < len(tokens) else None
            field = before is not None and before.is_op(".", ":")
            key = (brackets and brackets[-1] == "{" and after is not None and after.is_op("=")
                   and before is not None and before.is_op("{", ",", ";"))
            name = tok.text
            if not field and not key and not bound(name) and name not in known:
                out.append(UndefinedGlobal(tok.line, column(tok), name, _hint(name)))
        i += 1
    return out


def _hint(name: str) -> str | None:
    """Where the name really is (a `sched` field), or the closest name a program may use."""
    api = api_names()
    if name in api.sched:
        return f"it is sched.{name}: a field of require('aubo').sched, no global"
    if name == "waitForMotionComplete":
        return ("no ARCS function: define it as AUBOScope programs do, "
                "while getQueueSize() > 0 or not isSteady() do sched.sync() end")
    close = difflib.get_close_matches(name, sorted(api.arcs | api.mm | LUA53_GLOBALS), n=1, cutoff=0.6)
    if not close:
        lowered = {n.lower(): n for n in api.arcs | api.mm}
        close = [lowered[name.lower()]] if name.lower() in lowered else []
    return f"did you mean {close[0]}?" if close else None
