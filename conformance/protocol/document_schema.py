"""The JSON Schema validator for documents a user writes (job specs, scenes): one verdict, two engines.

A document is judged by its schema under Draft 2020-12 with one change: "integer" means an integer,
not JSON Schema's "any number with a zero fraction", since ``project_id: 1.0`` is not an ID.

Two engines evaluate the same schema. jsonschema (pure Python) is the authority: its errors, paths
and contexts are what :mod:`.schema_errors` turns into ``FILE:LINE:COL`` lines. It is also slow,
about a millisecond per job spec, more than rendering the program. So a document first meets
jsonschema-rs, a compiled implementation of the same draft, about a hundred times faster, which
only ever answers "valid". A document it calls invalid, or cannot take (a value JSON does not have,
such as NaN or a YAML timestamp), is judged by jsonschema again, and jsonschema's answer stands.
The compiled engine can therefore never refuse a good document, and the error lines come from one
place. The other direction, the compiled engine accepting what jsonschema refuses, would let a bad
document through: tests/protocol/test_document_schema.py holds the two verdicts equal on every
document of the suite and on mutated ones.

The strict "integer" is a type checker in jsonschema and, for the compiled engine, a keyword of our
own (``arcsmmStrictInteger``) added beside every ``"type"`` that admits integers but not numbers.
Pure: no files, no I/O; the compiled engine is built offline (no ``$ref`` is ever fetched).
"""
from __future__ import annotations

from typing import Any, Iterator

import jsonschema
import jsonschema_rs

_STRICT_INTEGER = "arcsmmStrictInteger"


def _is_strict_integer(checker: Any, instance: Any) -> bool:
    return isinstance(instance, int) and not isinstance(instance, bool)


_StrictDraft202012 = jsonschema.validators.extend(
    jsonschema.Draft202012Validator,
    type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine("integer", _is_strict_integer))


class _StrictIntegerKeyword:
    """jsonschema-rs keyword: a float is not an integer (the draft's "integer" type admits 1.0)."""

    def __init__(self, parent_schema: dict, value: Any, schema_path: list) -> None:
        self._on = value is True

    def validate(self, instance: Any) -> None:
        if self._on and isinstance(instance, float):
            raise ValueError(f"{instance!r} is a float, not an integer")


def _with_strict_integers(schema: Any) -> Any:
    """A copy of ``schema`` (the original is left as it is) whose every subschema typed "integer"
    (without "number") also carries the strict-integer keyword."""
    if isinstance(schema, list):
        return [_with_strict_integers(s) for s in schema]
    if not isinstance(schema, dict):
        return schema
    out = {k: _with_strict_integers(v) for k, v in schema.items()}
    types = schema.get("type")
    kinds = set(types) if isinstance(types, list) else {types}
    if "integer" in kinds and "number" not in kinds:
        out[_STRICT_INTEGER] = True
    return out


class DocumentValidator:
    """``iter_errors(doc)``, as jsonschema's validators have it, with the compiled check first."""

    def __init__(self, schema: dict) -> None:
        self._authority = _StrictDraft202012(schema)
        self._compiled = jsonschema_rs.validator_for(
            _with_strict_integers(schema), keywords={_STRICT_INTEGER: _StrictIntegerKeyword},
            offline=True)

    def compiled_accepts(self, doc: Any) -> bool:
        """The compiled engine's verdict alone (False where it cannot take the document)."""
        try:
            return bool(self._compiled.is_valid(doc))
        except (ValueError, TypeError, OverflowError, RecursionError):
            return False        # NaN, a datetime, bytes, ...: not JSON; jsonschema says what is wrong

    def iter_errors(self, doc: Any) -> Iterator[jsonschema.ValidationError]:
        if self.compiled_accepts(doc):
            return iter(())
        return self._authority.iter_errors(doc)

    def authority_errors(self, doc: Any) -> Iterator[jsonschema.ValidationError]:
        """jsonschema's errors with no compiled check first (what the compiled verdict is held to)."""
        return self._authority.iter_errors(doc)


def document_validator(schema: dict) -> DocumentValidator:
    """The validator of a document's schema: strict integers, compiled check, jsonschema's errors."""
    return DocumentValidator(schema)
