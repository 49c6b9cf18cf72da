"""Bytes <-> typed protocol events, driven by the layouts in ``catalog.py``.

Parsing is tolerant where protocol.md §1 allows (spaces around fields, ``+``, ``-0``, an
integer where a float is expected); formatting is strict and always goes through
``numbers``. Malformed input raises :class:`FrameError` saying what is wrong and where,
with the status a server answers (3001 / 3002) and the command code it echoes. No I/O.
"""
from __future__ import annotations

import dataclasses
import itertools
import operator
import re
from dataclasses import dataclass
from typing import Any, Callable

from . import catalog as cat
from . import messages as m
from .catalog import Count, Field, Items, LayoutContext, Profile, Rest, Vector, When, get_profile
from .numbers import (
    NumberFormatError,
    format_float,
    format_int,
    format_number,
    is_int_text,
    is_plain_frame,
    parse_float,
    parse_int,
    parse_number,
)

CONTROL_CHARACTERS = re.compile("[\x00-\x1f\x7f]")        # C0 controls and DEL (FRM-001)
CONTROL_BYTES = re.compile(b"[\x00-\x1f\x7f]")

TERMINATOR = b"\r"


class FrameError(ValueError):
    """A frame the codec cannot turn into an event. ``code`` is what a server answers (each kind
    below says its own)."""

    code: int

    def __init__(self, message: str, echo: int, position: int | None = None) -> None:
        where = f" (field {position})" if position is not None else ""
        super().__init__(f"{message}{where}")
        self.echo = echo
        self.position = position

    def reply(self) -> bytes:
        """The error response a server sends for this frame: ``<cmd or 0>,<code>\\r``."""
        return f"{self.echo},{self.code}\r".encode("ascii")


class MalformedFrame(FrameError):
    code = 3002


class UnknownCommand(FrameError):
    code = 3001


# --------------------------------------------------------------------------- fields
def echo_of(first_field: str) -> int:
    """The command code a refused request is answered with (protocol.md §1): its first field where
    that is an integer, else 0."""
    return parse_int(first_field) if is_int_text(first_field) else 0


def _echo_of_bytes(frame: bytes) -> int:
    # "replace": a byte that is no ASCII becomes U+FFFD, never a digit (Latin-1's "²" is one to isdigit)
    return echo_of(frame.partition(b",")[0].decode("ascii", "replace"))


def _text_of(data: bytes | str, tolerant: bool) -> str:
    if isinstance(data, str):
        return data
    if tolerant:
        return data.decode("latin-1")     # a byte that is no ASCII stays a character no number reads
    try:
        return data.decode("ascii")
    except UnicodeDecodeError:
        raise MalformedFrame("frame is not ASCII", _echo_of_bytes(data)) from None


def split_fields(data: bytes | str, tolerant: bool) -> list[str]:
    """Split one frame into fields. The terminator, if present, is removed.

    ``tolerant`` drops other control characters and reads any byte (how later rules read a frame
    that broke FRM-001); otherwise they make the frame malformed.
    """
    text = _text_of(data, tolerant)
    if text.endswith("\r"):
        text = text[:-1]
    if CONTROL_CHARACTERS.search(text):
        if not tolerant:
            raise MalformedFrame("control character inside the frame", echo_of(text.partition(",")[0]))
        text = CONTROL_CHARACTERS.sub("", text)
    return text.split(",")


def split_frame(data: bytes | str, tolerant: bool) -> tuple[list[str], bool]:
    """:func:`split_fields`, and whether every field is a plain decimal number with no space and
    no control character (then the parse reads the tokens by _PLAIN_READERS, and the checker's
    framing rules have nothing to find): one pattern over the whole frame, whose ``\r`` is taken
    as given (a caller that needs one there tests it)."""
    frame = data.encode("latin-1", "replace") if isinstance(data, str) else data
    if not frame.endswith(b"\r"):
        frame += b"\r"
    if is_plain_frame(frame):
        return frame[:-1].decode("ascii").split(","), True
    return split_fields(data, tolerant), False


def _read_text(token: str) -> str:
    value = token.strip()
    if not value:
        raise NumberFormatError("empty field")
    return value


# A field's kind (catalog.Kind) -> how its token reads.
_READERS: dict[str, Callable[[str], Any]] = {
    "int": parse_int, "float": parse_float, "num": parse_number, "raw": lambda token: token, "text": _read_text,
}


def _plain_float(token: str) -> float:
    return float(token) + 0.0


def _plain_int(token: str) -> int:
    return int(token) if "." not in token else parse_int(token)   # parse_int names the mistake


def _plain_number(token: str) -> int | float:
    return int(token) if "." not in token else float(token) + 0.0


# The same readers for the tokens of a frame whose every field is a plain decimal number
# (split_frame: numbers.is_plain_frame, checked once per frame): such a token is _FLOAT_TEXT with no space,
# so parse_float's strip and pattern have nothing to refuse and float() reads it as parse_float
# would; without a "." it is _INT_RE's text exactly, which int() reads as parse_int would.
_PLAIN_READERS: dict[str, Callable[[str], Any]] = {
    **_READERS, "float": _plain_float, "int": _plain_int, "num": _plain_number}


def _column(kind: str, readers: dict[str, Callable[[str], Any]], tokens: list[str]) -> list[Any]:
    """The tokens of one kind, each read as ``readers[kind]`` reads it. Plain floats, most of a
    dense reply's tokens, are read in one pass of float() (the same values as _plain_float)."""
    if readers is _PLAIN_READERS and kind == "float":
        return list(map(operator.add, map(float, tokens), itertools.repeat(0.0)))   # + 0.0: no -0.0
    return list(map(readers[kind], tokens))


def _write(kind: str, value: Any) -> str:
    if kind == "int":
        return format_int(value)
    if kind == "float":
        return format_float(value)
    if kind == "num":
        return format_number(value)
    return str(value)


# ---------------------------------------------------------------------- layout reader
# The one reader of frames: the catalogue's layout interpreted element by element, every token
# validated, every error named.
class _Cursor:
    """The tokens of one frame and the position reached."""

    __slots__ = ("tokens", "pos", "offset", "echo", "_what", "readers")

    def __init__(self, tokens: list[str], pos: int, offset: int, echo: int, what: Any,
                 readers: dict[str, Callable[[str], Any]] = _READERS) -> None:
        self.tokens = tokens
        self.pos = pos
        self.offset = offset        # field number of tokens[0] within the frame (for messages)
        self.echo = echo
        self._what = what           # a str, or (parent cursor, item name, index): built only for an error
        self.readers = readers      # _PLAIN_READERS where every token is a plain decimal number

    @property
    def what(self) -> str:
        what = self._what
        if isinstance(what, tuple):
            parent, name, i = what
            what = self._what = f"{parent.what} {name}[{i}]"
        return what

    @property
    def remaining(self) -> int:
        return len(self.tokens) - self.pos

    def take(self, kind: str, name: str, index: int | None = None) -> Any:
        pos = self.pos
        if pos >= len(self.tokens):
            raise MalformedFrame(f"{self.what}: too few fields, {_name(name, index)} missing", self.echo,
                                 self.offset + pos)
        try:
            value = self.readers[kind](self.tokens[pos])
        except NumberFormatError as exc:
            raise MalformedFrame(f"{self.what}: {_name(name, index)}: {exc}", self.echo, self.offset + pos) from None
        self.pos = pos + 1
        return value

    def take_run(self, kind: str, name: str, count: int) -> tuple:
        """``count`` values of one kind (a vector, trailing values): read in one pass by the same
        per-token reader as :meth:`take`; where one of them fails, read again one at a time so
        that the error names the field."""
        run = self.tokens[self.pos:self.pos + count]
        if len(run) == count:
            try:
                values = tuple(map(self.readers[kind], run))
            except NumberFormatError:
                pass
            else:
                self.pos += count
                return values
        return tuple([self.take(kind, name, i) for i in range(count)])


def _name(name: str, index: int | None) -> str:
    return name if index is None else f"{name}[{index}]"


def _parse_elements(elements: tuple, cur: _Cursor, values: dict, attrs: dict, ctx: LayoutContext) -> None:
    for el in elements:
        kind = type(el)
        if kind is Field or kind is Count:
            if el.optional_at_end and cur.remaining == 0:
                value = el.default if kind is Field else 0
            else:
                value = cur.take(el.kind if kind is Field else "int", el.name)
            values[el.name] = value
            if kind is Field:
                attrs[el.name] = value
        elif kind is Vector:
            length = el.length(values, _live(ctx, cur)) if callable(el.length) else el.length
            if length is None:
                length = cur.remaining
            attrs[el.name] = values[el.name] = cur.take_run(el.kind, el.name, length)
        elif kind is Items:
            count = values[el.count]
            if count < 0:
                raise MalformedFrame(f"{cur.what}: negative count {el.count}={count}", cur.echo)
            batch = _read_flat_items(el, count, cur, ctx)
            if batch is None:
                items = []
                sub = _Cursor(cur.tokens, cur.pos, cur.offset, cur.echo, None, cur.readers)   # moved along
                for i in range(count):
                    item_values: dict = {}
                    item_attrs: dict = {}
                    sub._what = (cur, el.name, i)
                    _parse_elements(el.item, sub, item_values, item_attrs, ctx)
                    items.append(el.factory(**item_attrs))
                cur.pos = sub.pos
                batch = tuple(items)
            attrs[el.name] = values[el.name] = batch
        elif kind is Rest:
            count = cur.remaining if el.count is None else values[el.count]
            if count < 0:
                raise MalformedFrame(f"{cur.what}: negative count {el.count}={count}", cur.echo)
            if el.count is not None and count != cur.remaining:
                raise MalformedFrame(f"{cur.what}: {el.count}={count} but {cur.remaining} values follow",
                                     cur.echo, cur.offset + cur.pos)
            attrs[el.name] = values[el.name] = cur.take_run(el.kind, el.name, count)
        elif kind is When:
            if el.test(values, _live(ctx, cur)):
                _parse_elements(el.body, cur, values, attrs, ctx)
            else:
                attrs.update(el.otherwise)
        else:  # pragma: no cover - a catalogue bug
            raise TypeError(f"unknown layout element {el!r}")


def _flat_item(item: tuple, ctx: LayoutContext) -> tuple[list[tuple[str, str, int | None]], dict] | None:
    """An item layout as the fixed columns it reads in this frame's context, with the attributes
    its untaken conditions set: ``([(name, kind, length or None for a Field)], constants)``; None
    where an item's shape depends on its own values (a Count, Items, Rest, an optional field, a
    condition that reads the item)."""
    columns: list[tuple[str, str, int | None]] = []
    constants: dict = {}
    for el in item:
        kind = type(el)
        if kind is Field and not el.optional_at_end:
            columns.append((el.name, el.kind, None))
        elif kind is Vector and isinstance(el.length, int):
            columns.append((el.name, el.kind, el.length))
        elif kind is When and el.context_only:
            if el.test({}, ctx):
                inner = _flat_item(el.body, ctx)
                if inner is None:
                    return None
                columns += inner[0]
                constants.update(inner[1])
            else:
                constants.update(el.otherwise)
        else:
            return None
    return columns, constants


def _read_flat_items(el: Items, count: int, cur: _Cursor, ctx: LayoutContext) -> tuple | None:
    """``count`` items of a fixed shape (:func:`_flat_item`) read column by column: each column's
    tokens by the same reader the item-by-item read uses, the whole batch at once. None (read them
    item by item, which names the field at fault) where the shape is not fixed, the tokens run
    short or a token does not read."""
    flat = _flat_item(el.item, ctx)      # (a negative count was refused before: _parse_elements)
    if flat is None:
        return None
    columns, constants = flat
    width = sum(1 if length is None else length for _, _, length in columns)
    tokens = cur.tokens[cur.pos:cur.pos + count * width]
    if width == 0 or len(tokens) != count * width:
        return None
    readers = cur.readers
    read: list[list[Any]] = []
    offset = 0
    try:
        for _, kind, length in columns:
            if length is None:
                read.append(_column(kind, readers, tokens[offset::width]))
                offset += 1
            else:
                parts = [_column(kind, readers, tokens[offset + j::width]) for j in range(length)]
                read.append(list(zip(*parts)) if length else [()] * count)
                offset += length
    except NumberFormatError:
        return None
    cur.pos += count * width
    names = tuple(name for name, _, _ in columns)
    factory = el.factory
    if not constants and names == _field_names(factory):
        return tuple(map(factory, *read))          # the columns are its fields, in their order
    return tuple(factory(**dict(zip(names, row)), **constants) for row in zip(*read))


_FIELD_NAMES: dict[type, tuple[str, ...]] = {}


def _field_names(cls: type) -> tuple[str, ...]:
    names = _FIELD_NAMES.get(cls)
    if names is None:
        names = _FIELD_NAMES[cls] = m.field_names(cls) or ()
    return names


def _live(ctx: LayoutContext, cur: _Cursor) -> LayoutContext:
    """The context as a conditional element sees it while parsing: with the tokens left. Every
    parse makes its own context (``_parse_layout``'s callers), so it is brought up to date in place."""
    ctx.remaining = cur.remaining
    return ctx


def _parse_layout(layout: tuple, tokens: list[str], ctx: LayoutContext, echo: int, side: str,
                  plain: bool) -> dict:
    """The attributes ``layout`` reads from ``tokens`` (a frame's fields after its command code,
    and after its status for a response)."""
    what = f"{echo} {side}"
    readers = _PLAIN_READERS if plain else _READERS
    cur = _Cursor(tokens, 0, 1 if side == "request" else 2, echo, what, readers)
    values: dict = {}
    attrs: dict = {}
    _parse_elements(layout, cur, values, attrs, ctx)
    if cur.remaining:
        raise MalformedFrame(f"{what}: {cur.remaining} field(s) too many", echo, cur.offset + cur.pos)
    return attrs


def _format_elements(elements: tuple, attrs: dict, ctx: LayoutContext, out: list[str]) -> None:
    for el in elements:
        if isinstance(el, Field):
            value = attrs.get(el.name, el.default)
            if value is None and el.optional_at_end:
                continue
            out.append(_write(el.kind, value))
        elif isinstance(el, Count):
            out.append(format_int(len(attrs[el.of])))
        elif isinstance(el, Vector):
            values = tuple(attrs[el.name])
            if not callable(el.length) and len(values) != el.length:
                raise ValueError(f"{el.name} needs {el.length} values, got {len(values)}")
            out.extend(_write(el.kind, v) for v in values)
        elif isinstance(el, Items):
            for item in attrs[el.name]:
                _format_elements(el.item, _shallow(item), ctx, out)
        elif isinstance(el, Rest):
            out.extend(_write(el.kind, v) for v in attrs[el.name])
        elif isinstance(el, When):
            if el.test(attrs, ctx):
                _format_elements(el.body, attrs, ctx, out)


def _shallow(obj: Any) -> dict:
    return {name: getattr(obj, name) for name in m.field_names(obj) or ()}


def _first_field(fields: list[str]) -> int:
    """The command code a frame starts with; a non-integer first field is echoed as 0."""
    if not is_int_text(fields[0]):
        raise MalformedFrame(f"command code {fields[0].strip()!r} is not an integer", 0, 0)
    return parse_int(fields[0])


# -------------------------------------------------------------------------- requests
def parse_request(data: bytes | str, profile: Profile | str | None = None, tolerant: bool = False) -> m.Request:
    """One request frame (with or without its ``\\r``) → a typed request."""
    fields, plain = split_frame(data, tolerant)
    prof = get_profile(profile)
    cmd = _first_field(fields)
    spec = cat.COMMANDS.get(cmd)
    if spec is None or not prof.defines(cmd):
        raise UnknownCommand(f"command {cmd} is not defined in profile {prof.name}", cmd, 0)
    layout, cls = spec.request_layout, spec.request
    if layout is None:   # not spec.modelled
        return m.OtherRequest(cmd, tuple(f.strip() for f in fields[1:]))
    assert cls is not None   # a modelled command has both (tests/protocol/test_catalog.py)
    attrs = _parse_layout(layout, fields[1:], LayoutContext(prof), cmd, "request", plain)
    return cls(**attrs)


def format_request(request: m.Request, profile: Profile | str | None = None) -> bytes:
    prof = get_profile(profile)
    cmd = m.command_of(request)
    if isinstance(request, m.OtherRequest):
        return (",".join([str(cmd), *request.fields]) + "\r").encode("ascii")
    out = [format_int(cmd)]
    layout = cat.COMMANDS[cmd].request_layout
    assert layout is not None   # a typed request other than OtherRequest: a modelled command
    _format_elements(layout, _shallow(request), LayoutContext(prof), out)
    return (",".join(out) + "\r").encode("ascii")


# ------------------------------------------------------------------------- responses
def parse_response(data: bytes | str, profile: Profile | str | None = None, request: m.Request | None = None,
                   tolerant: bool = False) -> m.Response:
    """One response frame → a typed response. ``request`` (the one it answers) resolves
    layouts that depend on it (210's format); without it the shape decides."""
    fields, plain = split_frame(data, tolerant)
    prof = get_profile(profile)
    cmd = _first_field(fields)
    spec = cat.COMMANDS.get(cmd)
    if spec is None:
        return m.OtherResponse(cmd, tuple(f.strip() for f in fields[1:]))
    layout, cls = spec.response_layout, spec.response
    if not spec.status_field:
        assert layout is not None and cls is not None   # 601, modelled
        attrs = _parse_layout(layout, fields[1:], LayoutContext(prof, request), cmd, "response", plain)
        return cls(**attrs)
    if len(fields) < 2:
        raise MalformedFrame(f"{cmd} response has no status field", cmd, 1)
    try:
        status = parse_int(fields[1])
    except NumberFormatError as exc:
        raise MalformedFrame(f"{cmd} response: status: {exc}", cmd, 1) from None
    if status not in spec.success:
        return m.ErrorReply(cmd, status, tuple(f.strip() for f in fields[2:]))
    if not spec.modelled:
        return m.OtherResponse(cmd, tuple(f.strip() for f in fields[1:]))
    assert layout is not None and cls is not None   # modelled: both set (tests/protocol/test_catalog.py)
    attrs = _parse_layout(layout, fields[2:], LayoutContext(prof, request, status), cmd, "response", plain)
    takes_cmd, takes_status = _echoed_fields(cls)
    if takes_cmd:
        attrs["cmd"] = cmd
    if takes_status:
        attrs["status"] = status
    return cls(**attrs)


_ECHOED: dict[type, tuple[bool, bool]] = {}


def _echoed_fields(cls: type) -> tuple[bool, bool]:
    """Whether a response class holds the command code and the status it was sent with."""
    echoed = _ECHOED.get(cls)
    if echoed is None:
        names = {f.name for f in dataclasses.fields(cls)}
        echoed = _ECHOED[cls] = ("cmd" in names, "status" in names)
    return echoed


def format_response(response: m.Response, profile: Profile | str | None = None,
                    request: m.Request | None = None) -> bytes:
    prof = get_profile(profile)
    cmd = m.command_of(response)
    if isinstance(response, m.ErrorReply):
        out = [format_int(cmd), format_int(response.status), *response.extra]
    elif isinstance(response, m.OtherResponse):
        out = [format_int(cmd), *response.fields]
    else:
        spec = cat.COMMANDS[cmd]
        attrs = _shallow(response)
        out = [format_int(cmd)]
        status = None
        if spec.status_field:
            status = attrs.pop("status", None) or spec.success_code(prof)
            out.append(format_int(status))
        attrs.pop("cmd", None)
        layout = spec.response_layout
        assert layout is not None   # a typed response other than ErrorReply / OtherResponse: modelled
        _format_elements(layout, attrs, LayoutContext(prof, request, status), out)
    return (",".join(out) + "\r").encode("ascii")


def error_reply(cmd: int, code: int) -> m.ErrorReply:
    return m.ErrorReply(cmd, code)


# ------------------------------------------------------------------------ annotations
def frame_annotation(data: bytes | str, direction: str) -> tuple[int | None, int | None]:
    """``cmd`` / ``status`` of a frame as trace-format.md defines them (TRC-005): parsed
    from the text as §1 allows, None where the frame has none; status always None for
    requests and for 601 responses."""
    try:
        text = _text_of(data, tolerant=False)
    except FrameError:
        return None, None
    # Only the first two fields matter: a 20-point reply is not split into its 200 fields.
    return fields_annotation(CONTROL_CHARACTERS.sub("", text[:-1] if text.endswith("\r") else text).split(",", 2),
                             direction)


def fields_annotation(fields: list[str], direction: str) -> tuple[int | None, int | None]:
    """:func:`frame_annotation` of an ASCII frame already split, its control characters removed (the
    checker splits every frame once; a frame that is not ASCII has no annotations)."""
    cmd = parse_int(fields[0]) if is_int_text(fields[0]) else None
    return cmd, status_annotation(fields, direction, cmd)


def status_annotation(fields: list[str], direction: str, cmd: int | None) -> int | None:
    """The ``status`` of :func:`fields_annotation` when the command code (its ``cmd``) is known."""
    if direction == "response" and cmd is not None and cmd != 601 and len(fields) >= 2 and is_int_text(fields[1]):
        return parse_int(fields[1])
    return None


# ---------------------------------------------------------------------------- framing
@dataclass(frozen=True)
class Oversized:
    """More than MAX_LINE_BYTES arrived without a terminator; ``echo`` is what to answer with."""
    echo: int

    def reply(self) -> bytes:
        return f"{self.echo},3002\r".encode("ascii")


class Framer:
    """Splits one connection's byte stream into frames at ``\\r`` (protocol.md §1).

    A ``\\n`` right after a ``\\r`` and empty frames are dropped. Each frame is returned
    with its terminator, exactly as it arrived. After an :class:`Oversized` marker the
    connection must be closed; the framer returns nothing more.
    """

    def __init__(self, max_line: int = cat.MAX_LINE_BYTES) -> None:
        self._buffer = bytearray()
        self._max_line = max_line
        self._after_cr = False
        self._dead = False

    @property
    def pending(self) -> bytes:
        """Bytes received since the last terminator (a partial frame)."""
        return bytes(self._buffer)

    def feed(self, data: bytes) -> list[bytes | Oversized]:
        if (type(data) is bytes and not self._buffer and not self._dead and data[:1] != b"\n"
                and data.find(b"\r") == len(data) - 1 and 1 < len(data) <= self._max_line + 1):
            self._after_cr = True    # the usual read on a live connection: exactly one whole request
            return [data]
        out: list[bytes | Oversized] = []
        if self._dead or not data:
            return out           # (an empty read must not forget that a \r ended the last one)
        start = 0
        if self._after_cr and data[:1] == b"\n":
            start = 1
        self._after_cr = False
        while start < len(data):
            end = data.find(b"\r", start)
            if end < 0:
                self._buffer += data[start:]
                break
            self._buffer += data[start:end]
            frame = bytes(self._buffer)
            self._buffer.clear()
            if len(frame) > self._max_line:
                out.append(self._oversized(frame))
                return out
            if frame:
                out.append(frame + b"\r")
            start = end + 1
            if data[start:start + 1] == b"\n":
                start += 1
            elif start == len(data):
                self._after_cr = True
        if len(self._buffer) > self._max_line:
            out.append(self._oversized(bytes(self._buffer)))
        return out

    def _oversized(self, frame: bytes) -> Oversized:
        self._dead = True
        self._buffer.clear()
        return Oversized(_echo_of_bytes(frame))
