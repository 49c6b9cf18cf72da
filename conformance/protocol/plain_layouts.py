"""The catalogue's layouts compiled into readers for plain frames: the codec's fast path.

A plain frame is one whose fields are all decimal numbers without spaces (``numbers.are_plain_numbers``),
what a well-behaved peer sends. For such a frame most of the layout language's generality is dead
weight: every token converts with one ``int`` / ``float`` call, so a layout (``catalog.py``) is
compiled once, on first use, into a few steps: each run of fixed-width fields (and each batch of
items of a fixed layout) becomes one generated straight-line function reading its fields at fixed
offsets; optional fields, variable vectors, counted rests and conditions become small closures.
That replaces one interpreter step and one cursor call per field. The compiled reader gives the
attribute values the general reader (``codec._parse_elements``) gives, or raises :class:`NotPlain`,
and then the general reader reads the frame again and decides (it raises the error it always
raised). It never judges a frame on its own. Pure: no I/O.
"""
from __future__ import annotations

from typing import Any, Callable

from .catalog import Count, Field, Items, Rest, Vector, When

# A step reads from tokens[pos:], fills values / attrs, and returns the next position.
Step = Callable[[list, int, dict, dict, Any], int]


class NotPlain(Exception):
    """The compiled reader cannot vouch for this frame (too few or too many fields, an integer field
    holding a decimal point, a negative count): the general reader reads it instead."""


class LiveContext:
    """What a layout reads of its context while parsing (``catalog.LayoutContext``'s attributes),
    made without a frozen dataclass's cost: one is built per condition per frame."""

    __slots__ = ("profile", "request", "status", "remaining")

    def __init__(self, profile: Any, request: Any, status: int | None, remaining: int | None) -> None:
        self.profile, self.request, self.status, self.remaining = profile, request, status, remaining


def _int(token: str) -> int:
    if "." in token:
        raise NotPlain
    return int(token)


def _float(token: str) -> float:
    return float(token) + 0.0            # parse_float's value: -0.0 folded to 0.0


def _num(token: str) -> int | float:
    return int(token) if "." not in token else float(token) + 0.0


def _text(token: str) -> str:
    return token                          # a plain token has no space to strip and is never empty


CONVERT: dict[str, Callable[[str], Any]] = {"int": _int, "float": _float, "num": _num, "raw": _text, "text": _text}


def _values(kind: str, tokens: list) -> tuple:
    if kind == "float":
        return tuple([float(t) + 0.0 for t in tokens])
    convert = CONVERT[kind]
    return tuple([convert(t) for t in tokens])


_UNROLL = 24     # float vectors up to this length are read by one tuple display, not a loop


def _field_reads(run: list[tuple[str, str, int, bool]]) -> tuple[list[str], list[str]]:
    """Source for reading a run of fixed fields at ``tokens[pos + offset]``: the statements (at one
    level of indentation) and, per field, the expression of its value."""
    lines: list[str] = []
    exprs: list[str] = []
    offset = 0
    for i, (name, kind, length, _) in enumerate(run):
        if length and kind == "float" and length <= _UNROLL:
            exprs.append("(" + "".join(f"float(tokens[pos + {offset + k}]) + 0.0, " for k in range(length)) + ")")
        elif length:
            exprs.append(f"_values({kind!r}, tokens[pos + {offset}:pos + {offset + length}])")
        elif kind == "int":
            lines += [f"t = tokens[pos + {offset}]", "if '.' in t:", "    raise NotPlain", f"v{i} = int(t)"]
            exprs.append(f"v{i}")
        elif kind == "float":
            exprs.append(f"(float(tokens[pos + {offset}]) + 0.0)")
        else:
            exprs.append(f"CONVERT[{kind!r}](tokens[pos + {offset}])")
        offset += length or 1
    return lines, exprs


def _compiled(lines: list[str], name: str) -> Any:
    namespace: dict[str, Any] = {"NotPlain": NotPlain, "CONVERT": CONVERT, "_values": _values}
    exec("\n".join(lines), namespace)   # noqa: S102 - source written here from the catalogue's layout
    return namespace[name]


def _run_step(run: list[tuple[str, str, int, bool]]) -> Step:
    """Consecutive fixed fields and vectors: one bounds check, then every field at its fixed offset.

    This is where most of a check's numbers are read, so the step is written out as the source of
    one straight-line function (each field's conversion inline, float vectors as one tuple display)
    and compiled once per run; its text comes from the catalogue's names and kinds only."""
    width = sum(length or 1 for _, _, length, _ in run)
    reads, exprs = _field_reads(run)
    lines = ["def step(tokens, pos, values, attrs, ctx):",
             f"    if pos + {width} > len(tokens):",
             "        raise NotPlain"]
    lines += [f"    {line}" for line in reads]
    for (name, _, _, in_attrs), expr in zip(run, exprs):
        target = f"values[{name!r}] = attrs[{name!r}]" if in_attrs else f"values[{name!r}]"
        lines.append(f"    {target} = {expr}")
    lines.append(f"    return pos + {width}")
    return _compiled(lines, "step")


ItemsRun = Callable[[list, int, int, Any, dict], tuple]


def _items_run(plan: tuple) -> ItemsRun:
    """``count`` items of one flat run each, built with keywords: (items, next position)."""
    run = [(name, kind, length, True) for name, kind, length in plan]
    width = sum(length or 1 for _, _, length, _ in run)
    reads, exprs = _field_reads(run)
    if not all(name.isidentifier() for name, _, _, _ in run):   # pragma: no cover - a catalogue bug
        raise TypeError(f"layout names must be identifiers: {plan!r}")
    keywords = ", ".join(f"{name}={expr}" for (name, _, _, _), expr in zip(run, exprs))
    lines = ["def items(tokens, pos, count, factory, constants):",
             f"    if pos + count * {width} > len(tokens):",
             "        raise NotPlain",
             "    out = []",
             "    for _ in range(count):"]
    lines += [f"        {line}" for line in reads]
    lines += [f"        out.append(factory({keywords}, **constants))",
              f"        pos += {width}",
              "    return tuple(out), pos"]
    return _compiled(lines, "items")


def _optional_step(name: str, kind: str, default: Any, in_attrs: bool) -> Step:
    convert = CONVERT[kind]

    def step(tokens: list, pos: int, values: dict, attrs: dict, ctx: Any) -> int:
        if pos >= len(tokens):
            value = default
        else:
            value = convert(tokens[pos])
            pos += 1
        values[name] = value
        if in_attrs:
            attrs[name] = value
        return pos
    return step


def _vector_step(el: Vector) -> Step:
    length_of, kind, name = el.length, el.kind, el.name

    def step(tokens: list, pos: int, values: dict, attrs: dict, ctx: Any) -> int:
        remaining = len(tokens) - pos
        length = length_of(values, LiveContext(ctx.profile, ctx.request, ctx.status, remaining))
        if length is None:
            length = remaining
        if not 0 <= length <= remaining:
            raise NotPlain
        attrs[name] = values[name] = _values(kind, tokens[pos:pos + length])
        return pos + length
    return step


def _items_step(el: Items) -> Step:
    item = compile_layout(el.item)
    name, count_name, factory, elements = el.name, el.count, el.factory, el.item
    flat_runs: dict[tuple, ItemsRun] = {}

    def step(tokens: list, pos: int, values: dict, attrs: dict, ctx: Any) -> int:
        count = values[count_name]
        if count < 0:
            raise NotPlain
        plan: list = []
        constants: dict = {}
        if count and _flat_plan(elements, _FixedContext(ctx), plan, constants):
            # The item's layout is the same for every item of this frame: one run of fixed fields.
            key = tuple(plan)
            run = flat_runs.get(key)
            if run is None:
                run = flat_runs[key] = _items_run(key)
            if constants:
                names = {n for n, _, _ in plan}
                constants = {k: v for k, v in constants.items() if k not in names}   # the fields read win
            found, pos = run(tokens, pos, count, factory, constants)
            attrs[name] = values[name] = found
            return pos
        items = []
        for _ in range(count):
            item_attrs: dict = {}
            pos = item(tokens, pos, {}, item_attrs, ctx)
            items.append(factory(**item_attrs))
        attrs[name] = values[name] = tuple(items)
        return pos
    return step


# An item's layout is fixed for a frame when its conditions read only the profile, request and
# status, never the item's own values or the fields left; then every item is the same flat run.
class _Dependent(Exception):
    """A condition read an item's own values or the fields left: the item cannot be flattened."""


class _NoValues(dict):
    def __getitem__(self, key: Any) -> Any:
        raise _Dependent

    def get(self, key: Any, default: Any = None) -> Any:
        raise _Dependent

    def __contains__(self, key: object) -> bool:
        raise _Dependent


class _FixedContext:
    """A layout context whose ``remaining`` may not be read (it changes from item to item)."""
    __slots__ = ("profile", "request", "status")

    def __init__(self, ctx: Any) -> None:
        self.profile, self.request, self.status = ctx.profile, ctx.request, ctx.status

    @property
    def remaining(self) -> int:
        raise _Dependent


def _flat_plan(elements: tuple, ctx: _FixedContext, plan: list, constants: dict) -> bool:
    for el in elements:
        kind = type(el)
        if kind is Field and not el.optional_at_end:
            plan.append((el.name, el.kind, 0))
        elif kind is Vector and type(el.length) is int:
            plan.append((el.name, el.kind, el.length))
        elif kind is When:
            try:
                chosen = el.test(_NoValues(), ctx)
            except _Dependent:
                return False
            if chosen:
                if not _flat_plan(el.body, ctx, plan, constants):
                    return False
            else:
                constants.update(el.otherwise)
        else:
            return False          # Count, Items, Rest, an optional or variable-length field
    return True


def _rest_step(el: Rest) -> Step:
    name, kind, count_name = el.name, el.kind, el.count

    def step(tokens: list, pos: int, values: dict, attrs: dict, ctx: Any) -> int:
        remaining = len(tokens) - pos
        if count_name is not None and values[count_name] != remaining:
            raise NotPlain            # a negative count, or one that does not match what follows
        attrs[name] = values[name] = _values(kind, tokens[pos:])
        return len(tokens)
    return step


def _when_step(el: When) -> Step:
    test, body, otherwise = el.test, compile_layout(el.body), el.otherwise

    def step(tokens: list, pos: int, values: dict, attrs: dict, ctx: Any) -> int:
        if test(values, LiveContext(ctx.profile, ctx.request, ctx.status, len(tokens) - pos)):
            return body(tokens, pos, values, attrs, ctx)
        attrs.update(otherwise)
        return pos
    return step


def compile_layout(elements: tuple) -> Step:
    """One reader for a layout (or a part of one); see the module docstring."""
    steps: list[Step] = []
    run: list[tuple[str, str, int, bool]] = []

    def close_run() -> None:
        if run:
            steps.append(_run_step(list(run)))
            run.clear()

    for el in elements:
        kind = type(el)
        if kind is Field and not el.optional_at_end:
            run.append((el.name, el.kind, 0, True))
        elif kind is Count and not el.optional_at_end:
            run.append((el.name, "int", 0, False))
        elif kind is Vector and type(el.length) is int:
            run.append((el.name, el.kind, el.length, True))
        else:
            close_run()
            if kind is Field:
                steps.append(_optional_step(el.name, el.kind, el.default, True))
            elif kind is Count:
                steps.append(_optional_step(el.name, "int", 0, False))
            elif kind is Vector:
                steps.append(_vector_step(el))
            elif kind is Items:
                steps.append(_items_step(el))
            elif kind is Rest:
                steps.append(_rest_step(el))
            elif kind is When:
                steps.append(_when_step(el))
            else:  # pragma: no cover - a catalogue bug
                raise TypeError(f"unknown layout element {el!r}")
    close_run()
    if len(steps) == 1:
        return steps[0]
    frozen = tuple(steps)

    def layout(tokens: list, pos: int, values: dict, attrs: dict, ctx: Any) -> int:
        for step in frozen:
            pos = step(tokens, pos, values, attrs, ctx)
        return pos
    return layout


def _empty(tokens: list, pos: int, values: dict, attrs: dict, ctx: Any) -> int:
    return pos


_COMPILED: dict[int, tuple[tuple, Step]] = {}


def reader_for(layout: tuple) -> Step:
    """The compiled reader of a catalogue layout, compiled on first use (keyed by identity: the
    catalogue's layouts live as long as the program)."""
    entry = _COMPILED.get(id(layout))
    if entry is None or entry[0] is not layout:
        entry = _COMPILED[id(layout)] = (layout, compile_layout(layout) if layout else _empty)
    return entry[1]


def read_plain(layout: tuple, tokens: list, ctx: Any) -> dict | None:
    """The attributes of a plain frame's ``tokens`` read by ``layout``, or None when the general
    reader must decide (see :class:`NotPlain`)."""
    attrs: dict = {}
    try:
        if reader_for(layout)(tokens, 0, {}, attrs, ctx) != len(tokens):
            return None               # fields left over: the general reader names how many
    except NotPlain:
        return None
    return attrs
