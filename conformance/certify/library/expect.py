"""Robot-side certification: comparing what a library sent and returned with a case's expectations.

Requests are compared as parsed messages (integers exactly, floats within 0.001); returned values with
the small matching language of cert_cases_robot.yaml (numbers, nil, ``any``, ``tool``, tables,
``{len, head}``). Each comparison names the rule a difference violates; no I/O, no findings here.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from ...protocol import catalog as cat
from ...protocol import codec

FLOAT_TOLERANCE = 0.001
VALUE_TOLERANCE = 1e-6


def request_problem(want: str, have: str, profile: cat.Profile) -> tuple[str, str] | None:
    """(rule, why) when the request sent differs from the one expected; None when it agrees."""
    if want.endswith(",*"):
        head = want[:-2].split(",")
        fields = have.split(",")
        if len(fields) < len(head) or any(not _same_field(a, b) for a, b in zip(head, fields)):
            return "FRM-005", f"does not start with {want[:-2]}"
        return None
    try:
        expected = codec.parse_request(want, profile, tolerant=True)
    except codec.FrameError as exc:
        raise RuntimeError(f"case data: expected request {want!r} does not parse: {exc}") from exc
    try:
        actual = codec.parse_request(have, profile, tolerant=True)
    except codec.UnknownCommand:
        return "FRM-007", "not a command of the profile"
    except codec.FrameError as exc:
        return "FRM-005", str(exc)
    if type(actual) is not type(expected):
        return "FRM-007", "another command"
    for f in dataclasses.fields(expected):
        a, b = getattr(expected, f.name), getattr(actual, f.name)
        if not _close(a, b):
            if f.name == "pose" and getattr(expected, "CMD", 0) in (101, 201):
                zeros = getattr(expected, "pose_type", None) == 0
                return ("VAL-002" if zeros else "VAL-003"), f"pose {list(b)}, expected {list(a)}"
            return "FRM-005", f"{f.name} {b!r}, expected {a!r}"
    return None


def _same_field(a: str, b: str) -> bool:
    try:
        return math.isclose(float(a), float(b), abs_tol=FLOAT_TOLERANCE)
    except ValueError:
        return a.strip() == b.strip()


def _close(a: Any, b: Any) -> bool:
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        try:
            return abs(float(a) - float(b)) <= FLOAT_TOLERANCE
        except (TypeError, ValueError):
            return False
    return a == b


def returns_problem(expected: list[Any], got: list[Any], profile: cat.Profile) -> str | None:
    want, have = _trim(list(expected)), _trim(list(got))
    if len(want) != len(have):
        return f"{len(have)} values, expected {len(want)}"
    for i, (w, h) in enumerate(zip(want, have), 1):
        problem = _value(w, h, profile)
        if problem is not None:
            return f"value {i}: {problem}"
    return None


def _trim(values: list[Any]) -> list[Any]:
    while values and values[-1] is None:
        values.pop()
    return values


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _value(w: Any, h: Any, profile: cat.Profile) -> str | None:
    if w is None:
        return None if h is None else f"{show(h)} instead of nil"
    if w == "any":
        return None if h is not None else "nil"
    if w == "tool":
        if profile.eighth == "tool_id":
            return None if _number(h) and h == 0 else f"tool ID {show(h)}, expected 0"
        return None if _number(h) and float(h).is_integer() else f"tool ID {show(h)} is not an integer"
    if _number(w):
        return None if _number(h) and abs(float(h) - w) <= VALUE_TOLERANCE * max(1.0, abs(w)) else \
            f"{show(h)} instead of {w}"
    if isinstance(w, list):
        if not isinstance(h, list) or len(h) != len(w):
            return f"{show(h)} instead of a table of {len(w)}"
        for x, y in zip(w, h):
            problem = _value(x, y, profile)
            if problem is not None:
                return problem
        return None
    if isinstance(w, dict):
        if not isinstance(h, list) or ("len" in w and len(h) != int(w["len"])):
            return f"{show(h)[:60]} instead of a table of {w.get('len')}"
        return _value(list(w.get("head", [])), h[:len(w.get("head", []))], profile)
    raise RuntimeError(f"case data: unknown expected value {w!r}")


def show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 160 else text[:157] + "..."


__all__ = ["request_problem", "returns_problem", "show", "FLOAT_TOLERANCE"]
