"""One way to report what is wrong in a document (a job spec, a scene): every problem, one line each.

A :class:`Problem` names the field as a path (``robot.capture_jps_deg[2]``, ``projects.1.output``)
and, when the document came from text, where it was written; :func:`schema_problems` turns a JSON
Schema's errors into problems, all of them, one per field, with "did you mean" for unknown keys and
enum values; :class:`DocumentError` carries them and prints them as ``FILE:LINE:COL: field: message``
(the form compilers use, which editors and CI annotate). A schema may word its own messages:
``errorMessage`` (and ``patternErrorMessage`` for a pattern), the keywords VS Code's and the YAML
language server's schema support read, so the editor and the command say the same thing.
Pure: no files, no I/O.
"""
from __future__ import annotations

import difflib
import json
import re
from dataclasses import dataclass, replace
from typing import Any, Iterable, Sequence

import jsonschema

from arcsmm.errors import BadInput

from .bounded_data import Position, Positions
from .framing import clipped

FieldPath = tuple[str | int, ...]   # keys and list indexes, from the document's root
_VALUE_LIMIT = 60        # a quoted value in a message; a scene's can be megabytes
_MESSAGE_LIMIT = 300   # characters of one problem's message
MAX_PROBLEM_LINES = 50  # problems the command line prints, then "and N more"


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a document: the field's path, what is wrong, and where it was written."""
    path: FieldPath
    message: str
    position: Position | None = None
    suggestion: str | None = None      # an unknown key's likely meaning ("project_id" for "projetc_id")

    def __post_init__(self) -> None:
        # One line of a report whatever the document held: a 100,000-digit value is not quoted whole.
        object.__setattr__(self, "message", clipped(self.message, _MESSAGE_LIMIT))

    @property
    def field(self) -> str:
        return path_text(self.path)

    def line(self, source: str | None = None, root: str = "spec") -> str:
        """``source:LINE:COL: field: message``, one line. Parts that are unknown are left out; a
        problem of the whole document names no field when the source names the document."""
        parts = [self.field or ("" if source else root), self.message]
        if source:
            parts.insert(0, source if self.position is None else f"{source}:{self.position.line}:{self.position.column}")
        # One line, whatever the path or message holds (a key or value could carry a newline).
        return " ".join(": ".join(p for p in parts if p).split())


class DocumentError(BadInput, ValueError):
    """A document that cannot be used: every :class:`Problem` found, in the order they were written.
    Bad input (exit 2): the command line prints :meth:`lines`, one line per problem."""

    root = "spec"    # what the field of a problem about the whole document is called

    def __init__(self, problems: Sequence[Problem], source: str | None = None) -> None:
        self.problems = tuple(problems)
        self.source = source
        # One line where one is shown (a finding, a log line); the command line prints lines().
        super().__init__("; ".join(self.lines(limit=5)))

    def lines(self, limit: int = MAX_PROBLEM_LINES) -> list[str]:
        """One line per problem, the first ``limit`` of them, then how many more there are."""
        shown = [p.line(self.source, self.root) for p in self.problems[:limit]]
        more = len(self.problems) - len(shown)
        if more > 0:
            where = f"{self.source}: " if self.source else ""
            shown.append(f"{where}and {more} more problem{'s' if more != 1 else ''} (fix these first; the "
                         "count is of the whole document)")
        return shown


def path_text(parts: Iterable[str | int]) -> str:
    out = ""
    for part in parts:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def closest(word: Any, choices: Iterable[Any]) -> str | None:
    """The one of ``choices`` (texts) a mistyped ``word`` most likely meant, if one is close."""
    if not isinstance(word, str):
        return None
    close = difflib.get_close_matches(word, [c for c in choices if isinstance(c, str)], n=1, cutoff=0.6)
    return close[0] if close else None


def did_you_mean(word: Any, choices: Iterable[Any]) -> str:
    """`` (did you mean 'vision_pick'?)`` when one of ``choices`` is close to ``word``, else ``""``."""
    close = closest(word, choices)
    return f" (did you mean {close!r}?)" if close else ""


def located(problems: Iterable[Problem], positions: Positions | None) -> list[Problem]:
    """The problems with their positions filled in, sorted as they appear in the text."""
    out = []
    for p in problems:
        if p.position is None and positions is not None:
            p = replace(p, position=positions.value(p.path))
        out.append(p)
    return sorted(out, key=_text_order)     # stable: without positions, the order they were found


def _text_order(p: Problem) -> tuple[int, int]:
    return (p.position.line, p.position.column) if p.position else (1 << 62, 0)


def schema_problems(validator: Any, doc: Any, positions: Positions | None = None,
                    skip: Iterable[FieldPath] = ()) -> list[Problem]:
    """Every error of ``validator`` on ``doc``: one problem per field (the first the schema finds;
    fields in ``skip`` already have one), in schema order."""
    seen: set[FieldPath] = set(skip)
    out: list[Problem] = []
    missing: set[FieldPath] = set()
    for err in validator.iter_errors(doc):
        for problem in describe(err, positions):
            if problem.path not in seen:
                seen.add(problem.path)
                out.append(problem)
                if err.validator == "required":
                    missing.add(problem.path)
    # `projetc_id: 1` is one mistake: its "did you mean 'project_id'" says what the missing
    # project_id's "is required" would say again.
    meant = {p.path[:-1] + (p.suggestion,) for p in out if p.suggestion}
    return [p for p in out if not (p.path in missing and p.path in meant)]


def describe(err: jsonschema.ValidationError, positions: Positions | None = None) -> list[Problem]:
    """The problems one schema error stands for (a ``required`` error: one per missing key)."""
    if err.context and not _custom(err):
        # anyOf / oneOf without a message of their own: the branch that came closest says most.
        err = jsonschema.exceptions.best_match(err.context)
    path: FieldPath = tuple(err.absolute_path)
    inst = err.instance
    v = err.validator
    at = positions.value if positions else None
    custom = _custom(err)
    if v == "required":
        names = err.validator_value if isinstance(err.validator_value, list) else []   # a list in a valid schema
        missing = [k for k in names if isinstance(inst, dict) and k not in inst]
        parent = positions.key(path) if positions and path else (positions.value(path) if positions else None)
        return [Problem(path + (k,), _strip_name(custom, k) if custom else "is required", parent)
                for k in missing]
    if v == "additionalProperties" and isinstance(inst, dict):
        allowed = list(_schema(err).get("properties", {}))
        extra = [k for k in inst if k not in allowed and not _matches_pattern(k, _schema(err))]
        out = []
        for n, key in enumerate(extra):
            # A "did you mean" for the keys a reader sees (the first lines): difflib for 200,000
            # unknown keys would take most of a minute, for lines nobody is shown.
            close = closest(key, allowed) if n < MAX_PROBLEM_LINES else None
            tip = f" (did you mean {close!r}?)" if close else (f" (known keys: {', '.join(allowed)})" if allowed else "")
            out.append(Problem(path + (key,), custom or f"unknown key{tip}",
                               positions.key(path + (key,)) if positions else None, close))
        return out
    if "propertyNames" in err.relative_schema_path:
        # Errors of propertyNames are about a key, reported at its object: name the key itself.
        expected = _schema(err).get("description", "another key")
        return [Problem(path + (str(inst),), custom or f"{inst!r} is not a valid key here: expected {expected}",
                        positions.key(path + (str(inst),)) if positions else None)]
    if custom and v == "not" and err.validator_value == {}:     # `not: {}`: the key must be absent
        return [Problem(path, custom, positions.key(path) if positions else None)]
    if custom:
        custom = f"{custom}, got {show(inst)}"
    return [Problem(path, custom or _message(err, path), at(path) if at else None)]


def _schema(err: jsonschema.ValidationError) -> dict:
    """The schema object the failed keyword is in (jsonschema's type allows a boolean schema, which
    has no keywords to fail, and its unset sentinel)."""
    return err.schema if isinstance(err.schema, dict) else {}


def _custom(err: jsonschema.ValidationError) -> str | None:
    schema = _schema(err)
    if err.validator == "pattern" and isinstance(schema.get("patternErrorMessage"), str):
        return schema["patternErrorMessage"]
    text = schema.get("errorMessage")
    return text if isinstance(text, str) else None


def _strip_name(message: str, key: str) -> str:
    # An editor shows a `required` message at the parent object, so the schema's message names the
    # key ("vision is required for kind vision_pick"); the field in front of ours names it already.
    return message[len(key) + 1:] if message.startswith(f"{key} ") else message


def _matches_pattern(key: str, schema: dict) -> bool:
    return any(re.search(p, key) for p in schema.get("patternProperties", {}))


def _message(err: jsonschema.ValidationError, path: FieldPath) -> str:
    v = err.validator
    inst = err.instance
    field = path_text(path)
    if v == "type":
        if err.validator_value == "integer" and isinstance(inst, float) and inst.is_integer():
            return f"must be an integer, got {show(inst)} (write it without the decimal point)"
        return f"must be {_article(err.validator_value)}, got {type_name(inst)}"
    if v == "enum":
        choices = err.validator_value if isinstance(err.validator_value, list) else []   # a list in a valid schema
        shown = ", ".join(show(x) for x in choices if not isinstance(x, float)) or ", ".join(map(show, choices))
        return f"must be one of {shown}, got {show(inst)}{did_you_mean(inst, choices)}"
    if v == "const":
        return f"must be {show(err.validator_value)}, got {show(inst)}"
    if v in ("minItems", "maxItems") and isinstance(inst, list):
        lo = _schema(err).get("minItems")
        hi = _schema(err).get("maxItems")
        want = f"exactly {lo}" if lo == hi else (f"at least {lo}" if v == "minItems" else f"at most {hi}")
        what = "joint values" if field.endswith("jps_deg") or field.endswith("joints") else "values"
        return f"needs {want} {what}, got {len(inst)}"
    if v == "minimum":
        return f"must be at least {show(err.validator_value)}, got {show(inst)}"
    if v == "maximum":
        return f"must be at most {show(err.validator_value)}, got {show(inst)}"
    if v == "exclusiveMinimum":
        return f"must be greater than {show(err.validator_value)}, got {show(inst)}"
    if v == "exclusiveMaximum":
        return f"must be less than {show(err.validator_value)}, got {show(inst)}"
    if v == "uniqueItems":
        return "must not repeat a value"
    if v in ("minLength", "maxLength"):
        return f"length must be {'at least' if v == 'minLength' else 'at most'} {err.validator_value}"
    if v == "pattern":
        return f"must match {err.validator_value}, got {show(inst)}"
    return err.message       # jsonschema's own words; Problem cuts a long one


def syntax_problem(exc: Exception) -> str:
    """A YAML / JSON syntax error in words, without the position (it goes in front)."""
    if isinstance(exc, json.JSONDecodeError):
        return exc.msg
    parts = [getattr(exc, "context", None), getattr(exc, "problem", None)]
    text = "; ".join(str(x) for x in parts if x)
    return text or (str(exc).strip().splitlines() or [type(exc).__name__])[0]


def syntax_position(exc: Exception) -> Position | None:
    if isinstance(exc, json.JSONDecodeError):
        return Position(exc.lineno, exc.colno)
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    return Position(mark.line + 1, mark.column + 1) if mark is not None else None


def type_name(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, int):
        return "an integer"
    if isinstance(v, float):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, list):
        return "a list"
    if isinstance(v, dict):
        return "a mapping"
    return type(v).__name__


def _article(t: Any) -> str:
    names = {"integer": "an integer", "number": "a number", "string": "a string", "boolean": "true or false",
             "array": "a list", "object": "a mapping", "null": "null"}
    if isinstance(t, list):
        return " or ".join(names.get(x, str(x)) for x in t)
    return names.get(t, str(t))


def show(v: Any) -> str:
    """A value as a message quotes it: short, one line."""
    try:
        text = repr(v) if isinstance(v, str) else json.dumps(v, ensure_ascii=False, default=str)
    except ValueError:         # a circular value (YAML aliases can build one)
        text = type_name(v)
    return text if len(text) <= _VALUE_LIMIT else text[:_VALUE_LIMIT - 3] + "..."
