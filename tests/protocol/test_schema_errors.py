"""The messages schema_errors writes for a document's problems, each from its schema keyword, and
the one-line summary a DocumentError carries (docs/job-spec.md and docs/scenes.md show these lines)."""
from __future__ import annotations

import pytest

from arcsmm.conformance.protocol.document_schema import document_validator
from arcsmm.conformance.protocol import schema_errors
from arcsmm.conformance.protocol.bounded_data import Position
from arcsmm.conformance.protocol.schema_errors import DocumentError, Problem, schema_problems, show


def messages(schema: dict, doc: object) -> list[str]:
    return [p.message for p in schema_problems(document_validator(schema), doc)]


@pytest.mark.parametrize("bounds, got, message", [
    ({"minItems": 6, "maxItems": 6}, [1] * 5, "needs exactly 6 values, got 5"),
    ({"minItems": 6, "maxItems": 6}, [1] * 7, "needs exactly 6 values, got 7"),
    ({"minItems": 2}, [1], "needs at least 2 values, got 1"),
    ({"maxItems": 2}, [1, 2, 3], "needs at most 2 values, got 3"),
    ({"minItems": 2, "maxItems": 4}, [1], "needs at least 2 values, got 1"),
    ({"minItems": 2, "maxItems": 4}, [1] * 5, "needs at most 4 values, got 5"),
])
def test_a_list_of_the_wrong_length_names_its_bounds(bounds, got, message):
    schema = {"type": "object", "properties": {"pose": {"type": "array", **bounds}}}
    assert messages(schema, {"pose": got}) == [message]


def test_the_one_line_summary_shows_the_first_five_problems():
    problems = [Problem(("spec", f"key{i}"), f"problem {i}") for i in range(7)]
    text = str(DocumentError(problems))
    assert all(f"problem {i}" in text for i in range(5))
    assert "problem 5" not in text and "problem 6" not in text
    assert "2 more" in text


@pytest.mark.parametrize("count, lines, last", [
    (50, 50, "problem 49"), (51, 51, "and 1 more problem (fix"), (52, 51, "and 2 more problems (fix"),
])
def test_the_command_line_prints_the_first_50_problems_then_how_many_more(count, lines, last):
    # docs/job-spec.md: the first 50 problems, then "and N more problems".
    shown = DocumentError([Problem(("k", i), f"problem {i}") for i in range(count)], "job.yaml").lines()
    assert len(shown) == lines and last in shown[-1]


@pytest.mark.parametrize("length, kept, tail", [(300, 300, ""), (301, 300, "... (1 more characters)"),
                                               (302, 300, "... (2 more characters)")])
def test_a_message_is_cut_after_300_characters(length, kept, tail):
    assert Problem(("k",), "x" * length).message == "x" * kept + tail


@pytest.mark.parametrize("length, shown", [(58, "'" + "v" * 58 + "'"), (59, "'" + "v" * 56 + "...")])
def test_a_quoted_value_is_cut_after_60_characters(length, shown):
    # repr quotes a text: 58 characters are 60 quoted, kept whole; 59 are cut to 57 and "...".
    assert show("v" * length) == shown


# One message per schema keyword, as docs/job-spec.md shows them: what is wanted, then what was got.
@pytest.mark.parametrize("keyword, value, message", [
    ({"type": "integer"}, 1.0, "must be an integer, got 1.0 (write it without the decimal point)"),
    ({"type": "integer"}, 1.5, "must be an integer, got a number"),
    ({"type": ["integer", "null"]}, "x", "must be an integer or null, got a string"),
    ({"type": "object"}, None, "must be a mapping, got null"),
    ({"type": "string"}, True, "must be a string, got a boolean"),
    ({"type": "string"}, 7, "must be a string, got an integer"),
    ({"type": "string"}, [1], "must be a string, got a list"),
    ({"type": "boolean"}, {"a": 1}, "must be true or false, got a mapping"),
    ({"enum": ["pick", "place"]}, "pikc", "must be one of 'pick', 'place', got 'pikc' (did you mean 'pick'?)"),
    ({"const": 3}, 4, "must be 3, got 4"),
    ({"minimum": 1}, 0, "must be at least 1, got 0"),
    ({"maximum": 1}, 2, "must be at most 1, got 2"),
    ({"exclusiveMinimum": 1}, 1, "must be greater than 1, got 1"),
    ({"exclusiveMaximum": 1}, 1, "must be less than 1, got 1"),
    ({"uniqueItems": True}, [1, 1], "must not repeat a value"),
    ({"minLength": 2}, "a", "length must be at least 2"),
    ({"maxLength": 1}, "ab", "length must be at most 1"),
    ({"multipleOf": 2}, 3, "3 is not a multiple of 2"),          # no words of ours: jsonschema's
])
def test_each_schema_keyword_says_what_it_wants_and_what_it_got(keyword, value, message):
    schema = {"type": "object", "properties": {"v": keyword}}
    assert messages(schema, {"v": value}) == [message]


def test_a_quoted_value_keeps_its_characters():
    assert show({"name": "caf\u00e9"}) == '{"name": "caf\u00e9"}'      # not \\u00e9


@pytest.mark.parametrize("load, text, position, words", [
    ("yaml", "a: b: c\n", Position(1, 5), "mapping values are not allowed here"),
    ("yaml", "x: 1\ny: [1, 2\n", Position(3, 1), "expected ',' or ']'"),
    ("json", "{\n  x", Position(2, 3), "Expecting property name"),
])
def test_a_syntax_error_is_placed_1_based_and_said_in_words(load, text, position, words):
    import json

    import yaml
    with pytest.raises((yaml.YAMLError, json.JSONDecodeError)) as caught:
        yaml.safe_load(text) if load == "yaml" else json.loads(text)
    assert schema_errors.syntax_position(caught.value) == position
    assert words in schema_errors.syntax_problem(caught.value)


def test_a_syntax_error_of_another_kind_says_its_first_line():
    assert schema_errors.syntax_problem(ValueError("first line\nsecond")) == "first line"
    assert schema_errors.syntax_problem(ValueError("")) == "ValueError"


INNER = {"type": "object", "required": ["project_id"], "additionalProperties": False,
         "properties": {"project_id": {"type": "integer"}}}


@pytest.mark.parametrize("schema, doc", [
    (INNER, {"projetc_id": 1}),
    ({"type": "object", "properties": {"vision": INNER}}, {"vision": {"projetc_id": 1}}),   # nested
])
def test_a_misspelt_required_key_is_one_problem_not_two(schema, doc):
    # `projetc_id: 1` is one mistake: "did you mean 'project_id'" says what "project_id is
    # required" would say again, so only the unknown key is reported.
    problems = schema_problems(document_validator(schema), doc)
    assert len(problems) == 1 and problems[0].suggestion == "project_id", problems


def test_a_missing_key_without_a_near_miss_is_reported():
    schema = {"type": "object", "required": ["project_id"], "additionalProperties": False,
              "properties": {"project_id": {"type": "integer"}}}
    problems = schema_problems(document_validator(schema), {"speed": 1})
    assert len(problems) == 2 and any("required" in p.message for p in problems), problems


def test_a_pattern_says_its_own_message_and_only_a_pattern_does():
    schema = {"type": "object", "properties": {"ip": {
        "type": "string", "pattern": "^[0-9.]+$", "maxLength": 5,
        "patternErrorMessage": "must be an IPv4 address such as 192.168.1.10"}}}
    assert messages(schema, {"ip": "abc"}) == ["must be an IPv4 address such as 192.168.1.10, got 'abc'"]
    assert not any("IPv4" in text for text in messages(schema, {"ip": "1.2.3.4"}))    # too long: not the pattern


def test_a_key_that_must_be_absent_says_its_own_message_at_the_key():
    schema = {"type": "object", "properties": {"speed": {"not": {}, "errorMessage": "speed moved to motion.speed"}},
              "additionalProperties": True}
    problems = schema_problems(document_validator(schema), {"speed": 5})
    assert [p.message for p in problems] == ["speed moved to motion.speed"]
    schema["properties"]["speed"] = {"type": "string", "errorMessage": "must be a name"}
    assert messages(schema, {"speed": 5}) == ["must be a name, got 5"]
