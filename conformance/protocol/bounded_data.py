"""YAML and JSON documents that a user or a peer hands us (job specs, scenes), read within bounds.

A document is data, so what makes a parser or the code after it explode is refused before it can:
more than MAX_NODES values once YAML aliases are expanded (an alias bomb of a few hundred bytes
expands to billions of nodes for whoever walks the result; aliases themselves are fine, `yaml.dump`
writes them for shared values), nesting deeper than MAX_DEPTH (RecursionError in the parser or in the
validators), and integers longer than MAX_INT_DIGITS (Python refuses to convert 4,300 digits; no
field needs 30).
Each refusal is a DataLimitError with one line saying what and where. It parses only: no files, no
I/O. ``document_validator`` is the JSON Schema validator for such documents: "integer" there means an
integer, not JSON Schema's "any number with a zero fraction", since `project_id: 1.0` is not an ID.
"""
from __future__ import annotations

import json
from typing import Any

import jsonschema
import yaml

MAX_DEPTH = 64
MAX_INT_DIGITS = 30
MAX_NODES = 1_000_000   # values after alias expansion: far above any real spec or scene, walked in < 1 s


class DataLimitError(ValueError):
    """The document is outside the bounds a job spec or scene may have (one line)."""


def _bounded_int(text: str) -> int:
    digits = text.lstrip("+-").replace("_", "")
    if len(digits) > MAX_INT_DIGITS:
        raise DataLimitError(f"an integer of {len(digits)} digits (at most {MAX_INT_DIGITS})")
    return int(text)


class _BoundedLoader(yaml.SafeLoader):
    """safe_load with bounded integers (size and depth are checked on the result)."""

    def construct_yaml_int(self, node: Any) -> int:
        digits = str(node.value).lstrip("+-").replace("_", "")
        if len(digits) > MAX_INT_DIGITS:
            raise DataLimitError(f"line {node.start_mark.line + 1}: an integer of {len(digits)} digits "
                                 f"(at most {MAX_INT_DIGITS})")
        return super().construct_yaml_int(node)


_BoundedLoader.add_constructor("tag:yaml.org,2002:int", _BoundedLoader.construct_yaml_int)


def check_depth(doc: Any, limit: int = MAX_DEPTH, max_nodes: int = MAX_NODES) -> None:
    """Refuse containers nested deeper than ``limit``, or more than ``max_nodes`` values counting
    every alias as the copy a reader walks (iteratively: no recursion to exhaust, and it stops at
    the limit instead of walking a bomb to its end)."""
    stack: list[tuple[Any, int]] = [(doc, 1)]
    seen = 0
    while stack:
        value, depth = stack.pop()
        seen += 1
        if seen > max_nodes:
            raise DataLimitError(f"more than {max_nodes} values once YAML aliases are expanded")
        if isinstance(value, dict):
            children = value.values()
        elif isinstance(value, list):
            children = value
        else:
            continue
        if depth > limit:
            raise DataLimitError(f"nested more than {limit} levels deep")
        stack.extend((child, depth + 1) for child in children)


def load_yaml(text: str) -> Any:
    """yaml.safe_load within the bounds; YAML syntax errors stay yaml.YAMLError."""
    try:
        doc = yaml.load(text, Loader=_BoundedLoader)  # noqa: S506 - a SafeLoader subclass
    except RecursionError:
        raise DataLimitError(f"nested more than {MAX_DEPTH} levels deep") from None
    check_depth(doc)
    return doc


def load_json(text: str | bytes) -> Any:
    """json.loads within the bounds; JSON syntax errors stay json.JSONDecodeError."""
    try:
        doc = json.loads(text, parse_int=_bounded_int)
    except RecursionError:
        raise DataLimitError(f"nested more than {MAX_DEPTH} levels deep") from None
    check_depth(doc)
    return doc


def _is_strict_integer(checker: Any, instance: Any) -> bool:
    return isinstance(instance, int) and not isinstance(instance, bool)


_DocumentValidator = jsonschema.validators.extend(
    jsonschema.Draft202012Validator,
    type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine("integer", _is_strict_integer))


def document_validator(schema: dict) -> Any:
    """A Draft 2020-12 validator whose integers are integers (1.0 is refused where one is asked for)."""
    return _DocumentValidator(schema)
