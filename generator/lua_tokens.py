"""A Lua 5.3 tokenizer: names, keywords, numbers, strings (short and long brackets), operators.

Comments (`--` and `--[[ ]]` / `--[==[ ]==]`) and white space are skipped. Every token keeps its
line and its offsets in the text, so a caller can report a line or rewrite a token in place. It
understands nothing beyond tokens (lua_calls.py finds calls; lint.py compiles with a real Lua
first, so the text it tokenizes is valid Lua).
"""
from __future__ import annotations

import re
from dataclasses import dataclass

KEYWORDS = frozenset("""
and break do else elseif end false for function goto if in local nil not or repeat return then
true until while
""".split())

# Longest first, so `...` wins over `..` and `..` over `.`.
_OPERATORS = ("...", "..", "==", "~=", "<=", ">=", "<<", ">>", "//", "::",
              "+", "-", "*", "/", "%", "^", "#", "&", "~", "|", "<", ">", "=",
              "(", ")", "{", "}", "[", "]", ";", ":", ",", ".")
_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")
_NUMBER_RE = re.compile(
    r"0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)(?:[pP][+-]?[0-9]+)?"
    r"|(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_LONG_OPEN_RE = re.compile(r"\[(=*)\[")
_SPACE_RE = re.compile(r"[ \t\r\n\f\v]+")
_LINE_BREAK_RE = re.compile(r"\r\n|\n\r|\r|\n")  # Lua's line breaks: a pair counts once
_LINE_END_RE = re.compile(r"[\r\n]")


def _breaks(text: str, start: int, end: int) -> int:
    return len(_LINE_BREAK_RE.findall(text, start, end))


class LuaTokenError(ValueError):
    def __init__(self, line: int, message: str):
        super().__init__(f"line {line}: {message}")
        self.line = line


@dataclass(frozen=True)
class Token:
    kind: str  # "name", "keyword", "number", "string", "op"
    text: str  # the source text of the token (a string token keeps its quotes or brackets)
    line: int  # line of its first character, from 1
    start: int  # offset of its first character in the text
    end: int  # offset just past it

    def is_op(self, *ops: str) -> bool:
        return self.kind == "op" and self.text in ops

    def is_keyword(self, *words: str) -> bool:
        return self.kind == "keyword" and self.text in words


def _long_bracket_end(text: str, pos: int, level: int, line: int) -> int:
    """Offset just past the `]=*]` closing a long bracket whose content starts at pos."""
    close = "]" + "=" * level + "]"
    end = text.find(close, pos)
    if end < 0:
        raise LuaTokenError(line, "unfinished long string or comment")
    return end + len(close)


def _short_string_end(text: str, pos: int, line: int) -> int:
    """Offset just past the closing quote of the string whose opening quote is at pos."""
    quote = text[pos]
    i = pos + 1
    n = len(text)
    while i < n:
        c = text[i]
        if c == "\\":
            nxt = text[i + 1:i + 2]
            if nxt in ("\r", "\n"):  # an escaped line break: \n, \r, \r\n or \n\r
                i += 3 if text[i + 2:i + 3] in ("\r", "\n") and text[i + 2] != nxt else 2
            elif nxt == "z":  # \z skips the white space that follows, line breaks included
                m = _SPACE_RE.match(text, i + 2)
                i = m.end() if m else i + 2
            else:  # one escaped character; \x.., \ddd, \u{..} continue as plain characters
                i += 2
            continue
        if c == quote:
            return i + 1
        if c == "\n":
            break
        i += 1
    raise LuaTokenError(line, "unfinished string")


def tokenize(text: str) -> list[Token]:
    tokens: list[Token] = []
    i, line, n = 0, 1, len(text)
    while i < n:
        m = _SPACE_RE.match(text, i)
        if m:
            line += _breaks(text, i, m.end())
            i = m.end()
            continue
        c = text[i]
        if text.startswith("--", i):
            long = _LONG_OPEN_RE.match(text, i + 2)
            if long:
                end = _long_bracket_end(text, long.end(), len(long.group(1)), line)
            else:
                m = _LINE_END_RE.search(text, i)
                end = m.start() if m else n
            line += _breaks(text, i, end)
            i = end
            continue
        start, start_line = i, line
        if c == "[":
            long = _LONG_OPEN_RE.match(text, i)
            if long:
                end = _long_bracket_end(text, long.end(), len(long.group(1)), line)
                tokens.append(Token("string", text[i:end], start_line, start, end))
                line += _breaks(text, i, end)
                i = end
                continue
        if c in "\"'":
            end = _short_string_end(text, i, line)
            tokens.append(Token("string", text[i:end], start_line, start, end))
            line += _breaks(text, i, end)  # escaped newlines
            i = end
            continue
        if c.isdigit() or (c == "." and i + 1 < n and text[i + 1].isdigit()):
            m = _NUMBER_RE.match(text, i)
            assert m is not None   # it matches at a digit, and at "." before one
            tokens.append(Token("number", m.group(), line, start, m.end()))
            i = m.end()
            continue
        m = _NAME_RE.match(text, i)
        if m:
            word = m.group()
            tokens.append(Token("keyword" if word in KEYWORDS else "name", word, line, start, m.end()))
            i = m.end()
            continue
        for op in _OPERATORS:
            if text.startswith(op, i):
                tokens.append(Token("op", op, line, start, i + len(op)))
                i += len(op)
                break
        else:
            raise LuaTokenError(line, f"unexpected character {c!r}")
    return tokens


def matching_close(tokens: list[Token], index: int) -> int:
    """The index of the bracket closing the `(`, `{` or `[` at index (len(tokens) if none)."""
    pairs = {"(": ")", "{": "}", "[": "]"}
    stack = [pairs[tokens[index].text]]
    i = index + 1
    while i < len(tokens):
        tok = tokens[i]
        if tok.kind == "op":
            if tok.text in pairs:
                stack.append(pairs[tok.text])
            elif tok.text in (")", "}", "]"):
                stack.pop()
                if not stack:
                    return i
        i += 1
    return len(tokens)
