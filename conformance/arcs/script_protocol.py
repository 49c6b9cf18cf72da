"""AUBO's script protocol and the script shape of its guide (docs/spec/arcs-api.md §4). Pure: no I/O.

A client sends a script to the controller's TCP port 30002 as the script's text followed by
``\\r\\n\\r\\n``, so the text itself must not contain ``\\r\\n\\r\\n`` (AUBO's Python SDK refuses such a
script; a file saved with CRLF line ends and a blank line has it). The guide's example script is a
chunk that returns the program as a function::

    return function(api)
      local _ENV = require('aubo').sched.select_robot(1)
      -- the program
    end

Generated programs are a plain chunk (what an AUBOScope script node or file takes); ``script_shape``
wraps one into the guide's shape. What the controller passes as ``api`` is not documented: the
project's programs never use it.
"""
from __future__ import annotations

import re

SCRIPT_PORT = 30002
SCRIPT_END = b"\r\n\r\n"
MAX_SCRIPT_BYTES = 8 * 1024 * 1024   # what the simulated controller buffers for one script

# The guide's shape: comments and blank lines, then `return function(`.
_SHAPED = re.compile(r"\A(?:\s|--\[(=*)\[.*?\]\1\]|--[^\n]*\n)*return\s+function\s*\(", re.S)


_HEADER = re.compile(r"(?:[ \t]*--(?!\[=*\[)[^\n]*\n|[ \t]*\n)*")


class ScriptError(ValueError):
    """A text that cannot go over the script protocol as it is (the message says why, in one line)."""


def has_script_shape(text: str) -> bool:
    """True when the chunk is ``return function(...) ... end`` (comments before it allowed)."""
    return _SHAPED.match(text) is not None


def script_shape(program: str) -> str:
    """The program in the guide's shape: unchanged when it has it, else its text as the body of
    ``return function(api) ... end`` (a plain chunk runs the same as a function body; a leading
    ``#!`` line is dropped, since Lua accepts it only at the start of a chunk)."""
    if has_script_shape(program):
        return program
    body = program
    if body.startswith("#"):
        body = body.split("\n", 1)[1] if "\n" in body else ""
    # The leading comment lines (a generated program's header) stay in front, where a reader looks.
    header = _HEADER.match(body)
    assert header is not None   # _HEADER is a starred group: it matches every text, if only ""
    head = header.group(0)
    body = body[len(head):]
    if not body.endswith("\n"):
        body += "\n"
    return head + "return function(api)\n" + body + "end\n"


def normalise_line_ends(text: str) -> str:
    """CRLF and lone CR as LF: what Lua reads the same (it reads any of them as one line end)."""
    return text.replace("\r\n", "\n").replace("\r", "\n")


def frame_script(text: str) -> bytes:
    """The bytes to send for one script: its text with line ends normalised, then ``\\r\\n\\r\\n``.
    Raises ScriptError when the text would still contain the terminator."""
    data = normalise_line_ends(text).encode("utf-8")
    at = data.find(SCRIPT_END)
    if at >= 0:   # cannot happen after normalising; kept so that no broken script is ever sent
        raise ScriptError(f"the script contains \\r\\n\\r\\n at byte {at}, which would end it early")
    return data + SCRIPT_END


class ScriptFramer:
    """Cuts a stream into scripts at each ``\\r\\n\\r\\n``, holding at most MAX_SCRIPT_BYTES."""

    def __init__(self, limit: int = MAX_SCRIPT_BYTES) -> None:
        self._buffer = bytearray()
        self._limit = limit

    def feed(self, data: bytes) -> list[bytes]:
        """The scripts completed by ``data``; raises ScriptError when one grows past the limit."""
        self._buffer.extend(data)
        scripts = []
        while True:
            end = self._buffer.find(SCRIPT_END)
            if end < 0:
                break
            scripts.append(bytes(self._buffer[:end]))
            del self._buffer[: end + len(SCRIPT_END)]
        if len(self._buffer) > self._limit:
            self._buffer.clear()
            raise ScriptError(f"a script longer than {self._limit} bytes without its \\r\\n\\r\\n")
        return scripts

    @property
    def pending(self) -> int:
        """Bytes of a script not yet ended."""
        return len(self._buffer)
