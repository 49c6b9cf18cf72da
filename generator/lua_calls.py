"""How a Lua program uses the ARCS API names of arcs_api.json: calls with the documented number of
arguments, fields of `sched` / `require('aubo')` that exist, no replaced ARCS global.

Works on tokens (lua_tokens.py), not a parse tree, so it judges only what tokens show:
- a call `NAME(...)`, `NAME "s"`, `NAME {...}` of an ARCS global (not after `.`, `:` or `function`),
  and `sched.NAME(...)`, `aubo.sched.NAME(...)`, `require('aubo').sched.NAME(...)`,
  `aubo.math.NAME(...)`, `aubo.NAME(...)`: the top-level arguments are counted; when the last one
  is a call or `...` it may stand for any number of values (none included), so the others are
  only a lower bound and a finding needs that bound to exceed the parameter count;
- every argument is required: the catalog gives no defaults (docs/arcs-api-list.md). An entry's
  `min_args` (taken from the catalog's own script shape) is the only exception; an entry without
  a parameter list (`params_listed` false) is not counted;
- `sched.NAME` / `aubo.NAME` / `aubo.math.NAME` for a NAME those tables do not have;
- an assignment `NAME = ...` or definition `function NAME(...)` of an ARCS global.
A name the program binds itself anywhere (`local NAME`, a parameter, a `for` variable; except the
caching idiom `local NAME = NAME`) is the program's own and is left alone. `sched` and `aubo` are
taken to be the prologue's `local aubo = require('aubo')` / `local sched = aubo.sched`.
Undefined globals are luacheck's job (lint.py), not this module's.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..conformance.arcs.api import ApiFunction, ArcsApi
from .lua_tokens import Token, tokenize

_BLOCK_OPEN = ("function", "if", "do", "repeat")
_BLOCK_CLOSE = ("end", "until")
_OPEN, _CLOSE = ("(", "{", "["), (")", "}", "]")
# Anything that makes an argument an operation, hence one value, even when it ends in a call.
_OPERATOR_OPS = frozenset("+ - * / // % ^ .. == ~= < > <= >= & | ~ << >> #".split())
_OPERATOR_WORDS = frozenset(("and", "or", "not"))


@dataclass(frozen=True)
class CallProblem:
    line: int
    column: int  # from 1
    message: str


@dataclass(frozen=True)
class _Args:
    count: int  # top-level arguments written
    open_ended: bool  # the last one is a call or `...`: it may stand for 0..n values
    end: int  # index of the last token of the argument list


def _column(text: str, tok: Token) -> int:
    return tok.start - (text.rfind("\n", 0, tok.start) + 1) + 1


def _prev(tokens: list[Token], i: int) -> Token | None:
    return tokens[i - 1] if i > 0 else None


def _after_dot_or_colon(tokens: list[Token], i: int) -> bool:
    prev = _prev(tokens, i)
    return prev is not None and prev.is_op(".", ":")


def _string_value(tok: Token) -> str:
    text = tok.text
    if text[0] in "\"'":
        return text[1:-1]
    level = text.index("[", 1) + 1  # [==[ ... ]==]
    return text[level:len(text) - level]


def bound_names(tokens: list[Token]) -> frozenset[str]:
    """Names the program binds as locals, parameters or `for` variables anywhere (not scope-aware)."""
    bound: set[str] = set()

    def namelist(j: int) -> int:
        while j < len(tokens) and tokens[j].kind == "name":
            bound.add(tokens[j].text)
            if j + 1 < len(tokens) and tokens[j + 1].is_op(","):
                j += 2
            else:
                return j + 1
        return j

    for i, tok in enumerate(tokens):
        if tok.is_keyword("local"):
            nxt = tokens[i + 1] if i + 1 < len(tokens) else None
            if nxt is not None and nxt.is_keyword("function"):
                if i + 2 < len(tokens) and tokens[i + 2].kind == "name":
                    bound.add(tokens[i + 2].text)
            elif not _caching_idiom(tokens, i):
                namelist(i + 1)
        elif tok.is_keyword("for"):
            namelist(i + 1)
        elif tok.is_keyword("function"):
            j = i + 1
            while j < len(tokens) and not tokens[j].is_op("("):
                j += 1
            namelist(j + 1)
    return frozenset(bound)


def _caching_idiom(tokens: list[Token], i: int) -> bool:
    """`local NAME = NAME` (the value it had: still the API function), ending there."""
    if i + 3 >= len(tokens):
        return False
    name, eq, value = tokens[i + 1], tokens[i + 2], tokens[i + 3]
    if not (name.kind == "name" and eq.is_op("=") and value.kind == "name" and value.text == name.text):
        return False
    after = tokens[i + 4] if i + 4 < len(tokens) else None
    return (after is None or after.is_op(";")
            or (after.kind in ("name", "keyword") and after.text not in _OPERATOR_WORDS))


def _arguments(tokens: list[Token], i: int) -> _Args | None:
    """The argument list starting at token i (`(`, a string or `{`), or None if i starts none."""
    if i >= len(tokens):
        return None
    tok = tokens[i]
    if tok.kind == "string":
        return _Args(1, False, i)
    if tok.is_op("{"):
        return _Args(1, False, _close(tokens, i))
    if not tok.is_op("("):
        return None
    end = _close(tokens, i)
    args: list[list[Token]] = [[]]
    depth = 0
    for t in tokens[i + 1:end]:
        if t.kind == "op" and t.text in _OPEN or t.is_keyword(*_BLOCK_OPEN):
            depth += 1
        elif t.kind == "op" and t.text in _CLOSE or t.is_keyword(*_BLOCK_CLOSE):
            depth -= 1
        elif depth == 0 and t.is_op(","):
            args.append([])
            continue
        args[-1].append(t)
    if args == [[]]:
        return _Args(0, False, end)
    return _Args(len(args), _multi_value(args[-1]), end)


def _close(tokens: list[Token], i: int) -> int:
    depth = 0
    for j in range(i, len(tokens)):
        t = tokens[j]
        if t.kind == "op" and t.text in _OPEN:
            depth += 1
        elif t.kind == "op" and t.text in _CLOSE:
            depth -= 1
            if depth == 0:
                return j
    return len(tokens) - 1


def _multi_value(arg: list[Token]) -> bool:
    """Whether an expression can stand for several values (or none): `...` or a call."""
    if len(arg) == 1:
        return arg[0].is_op("...")
    if not arg or arg[0].is_keyword("function"):
        return False
    depth = 0
    opener_of: dict[int, int] = {}
    stack: list[int] = []
    for k, t in enumerate(arg):
        if t.kind == "op" and t.text in _OPEN or t.is_keyword(*_BLOCK_OPEN):
            stack.append(k)
            depth += 1
        elif t.kind == "op" and t.text in _CLOSE or t.is_keyword(*_BLOCK_CLOSE):
            depth -= 1
            opener_of[k] = stack.pop() if stack else 0
        elif depth == 0 and (t.kind == "op" and t.text in _OPERATOR_OPS or t.is_keyword(*_OPERATOR_WORDS)):
            return False
    last = arg[-1]
    if last.kind == "string":
        return True  # f"x", a.b"x"
    if last.is_op(")", "}"):
        return opener_of.get(len(arg) - 1, 0) > 0  # `(x)` alone is a parenthesis: one value
    return False


def _judge(fn: ApiFunction, shown: str, args: _Args) -> str | None:
    if not fn.params_listed:
        return None
    most = len(fn.params)
    least = most if fn.min_args is None else fn.min_args
    if args.open_ended:
        known = args.count - 1  # the call or `...` at the end may give no value at all
        if known <= most:
            return None
        got = f"at least {known}"
    else:
        if least <= args.count <= most:
            return None
        got = str(args.count)
    if most == 0:
        takes = "takes no arguments"
    else:
        number = str(most) if least == most else f"{least} to {most}"
        takes = f"takes {number} argument{'s' if most != 1 else ''} ({', '.join(fn.params)})"
    return f"{shown} {takes}, got {got}"


class _Checker:
    def __init__(self, text: str, api: ArcsApi):
        self.text = text
        self.api = api
        self.tokens = tokenize(text)
        self.bound = bound_names(self.tokens)
        self.problems: list[CallProblem] = []

    def report(self, tok: Token, message: str) -> None:
        self.problems.append(CallProblem(tok.line, _column(self.text, tok), message))

    def call(self, fn: ApiFunction, shown: str, name_index: int) -> None:
        args = _arguments(self.tokens, name_index + 1)
        if args is not None:
            message = _judge(fn, shown, args)
            if message:
                self.report(self.tokens[name_index], message)

    def run(self) -> list[CallProblem]:
        tokens = self.tokens
        context: list[str] = []  # innermost last: "(", "{", "[" or "block"
        for i, tok in enumerate(tokens):
            if tok.kind == "op" and tok.text in _OPEN:
                context.append(tok.text)
            elif tok.kind == "op" and tok.text in _CLOSE or tok.is_keyword(*_BLOCK_CLOSE):
                if context:
                    context.pop()
            elif tok.is_keyword(*_BLOCK_OPEN):
                context.append("block")
            elif tok.kind == "name" and not _after_dot_or_colon(tokens, i):
                if tok.text in ("sched", "aubo", "require"):
                    self.chain(i)
                elif tok.text in self.api.globals and tok.text not in self.bound:
                    self.global_name(i, context[-1] if context else "block")
        return self.problems

    def global_name(self, i: int, context: str) -> None:
        tok, tokens = self.tokens[i], self.tokens
        prev = _prev(tokens, i)
        if prev is not None and prev.is_keyword("local"):
            return  # `local NAME = NAME`: the caching idiom (any other local binding is in self.bound)
        if prev is not None and prev.is_keyword("function"):
            self.report(tok, f"defines {tok.text}, an ARCS function: a program must not replace the robot API")
        elif i + 1 < len(tokens) and tokens[i + 1].is_op("=") and context != "{":
            self.report(tok, f"assigns {tok.text}, an ARCS function: a program must not replace the robot API")
        else:
            self.call(self.api.globals[tok.text], tok.text, i)

    def chain(self, i: int) -> None:
        """`sched.X`, `aubo.X`, `aubo.sched.X`, `aubo.math.X`, `require('aubo').X...`."""
        tokens = self.tokens
        tok = tokens[i]
        if tok.text == "require":
            j = i + 1
            if j + 2 < len(tokens) and tokens[j].is_op("(") and tokens[j + 1].kind == "string" \
                    and tokens[j + 2].is_op(")"):
                module, j = tokens[j + 1], j + 3
            elif j < len(tokens) and tokens[j].kind == "string":
                module, j = tokens[j], j + 1
            else:
                return
            if _string_value(module) != "aubo":
                return
            kind, shown = "aubo", "require('aubo')"
        else:
            kind, shown, j = tok.text, tok.text, i + 1
        while j + 1 < len(tokens) and tokens[j].is_op(".") and tokens[j + 1].kind == "name":
            field = tokens[j + 1]
            if kind == "aubo" and field.text in ("sched", "math"):
                kind, shown, j = field.text, f"{shown}.{field.text}", j + 2
                continue
            self.field(kind, shown, j + 1)
            return

    def field(self, kind: str, shown: str, k: int) -> None:
        field = self.tokens[k]
        name = f"{shown}.{field.text}"
        if kind == "aubo":
            if field.text in self.api.aubo_properties:
                return
            table, what = self.api.aubo_functions, "a field of require('aubo')"
        elif kind == "sched":
            table, what = self.api.sched, "a Scheduler function"
        else:
            table, what = self.api.math, "a Math function"
        fn = table.get(field.text)
        if fn is None:
            self.report(field, f"{name} is not {what} (arcs_api.json)")
        else:
            self.call(fn, name, k)


def check_calls(text: str, api: ArcsApi) -> list[CallProblem]:
    """The problems in how `text` (valid Lua 5.3) uses the ARCS API, in the order they occur."""
    return _Checker(text, api).run()
