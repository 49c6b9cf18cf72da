"""A robot program event (``/arcs/event``, trace-format.md's ``arcsmm.ProgramEvent``) as one short line.

What the HTML report's robot lane shows for each event: a move with its target, an IO write, a
``textmsg`` line, a halt, an ``mm_*`` call with its arguments and result. Values are rounded for
reading (4 decimals: 0.1 mm in metres, 0.006° in radians); ``full`` keeps every digit for a tooltip.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class EventText:
    summary: str        # the line the lane shows
    full: str           # every argument and result at full precision (for a tooltip)


def value_text(value: Any) -> str:
    """A Lua value for a person: numbers to 4 decimals without trailing zeros, nil, true/false."""
    if value is None:
        return "nil"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        text = f"{value:.4f}".rstrip("0").rstrip(".")
        return "0" if text in ("-0", "") else text
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(value_text(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}={value_text(v)}" for k, v in value.items()) + "}"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    return str(value)


def _call(name: str, args: list[Any]) -> str:
    return f"{name}({', '.join(value_text(a) for a in args)})"


def _returned(result: Any) -> str:
    """`` → results`` of an mm_* call (its Lua return values as a list; ``[]`` when it returned none)."""
    if result is None or result == []:
        return ""
    if isinstance(result, list) and len(result) == 1:
        return f" → {value_text(result[0])}"
    if isinstance(result, list):
        return " → " + ", ".join(value_text(v) for v in result)
    return f" → {value_text(result)}"


def describe(kind: str, name: str, args: list[Any] | None, result: Any) -> EventText:
    """The lane's line for one event; ``g_mm_status`` and ``error`` are shown beside it by the caller."""
    args = list(args or [])
    full = json.dumps({"name": name, "args": args, "result": result}, ensure_ascii=False, default=str)
    if kind == "log":
        text = str(args[0]) if args else ""
        return EventText(text, text)
    if kind == "motion":
        target = value_text(args[0]) if args else ""
        return EventText(f"{name} {target}".rstrip(), full)
    if kind == "state":
        reading = "" if result is None else f" → {value_text(result)}"  # the reading itself, not a list of returns
        return EventText(f"{name}(){reading}", full)
    if kind == "halt":
        return EventText("halt: the program stopped itself", full)
    if kind in ("call", "io"):
        return EventText(f"{_call(name, args)}{_returned(result)}", full)
    return EventText(f"{kind} {_call(name, args)}{_returned(result)}", full)  # a kind this reader does not know
