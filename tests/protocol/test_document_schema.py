"""The compiled schema check never lets through what jsonschema, the authority, refuses.

conformance/protocol/document_schema.py asks jsonschema-rs first and jsonschema only when it says
"invalid". That is right only if the compiled verdict "valid" implies jsonschema's; these tests
hold the two verdicts on every job spec and scene of the suite, and on mutations of them aimed at
where two implementations of the draft could differ (1.0 for an integer, booleans, huge integers,
a trailing newline against a pattern, NaN).
"""
from __future__ import annotations

import copy
import functools
from importlib import resources

import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.conformance.protocol.document_schema import document_validator
from arcsmm.conformance.vision import scene
from arcsmm.generator.jobspec import job_schema, parse_jobspec

from ..generator.test_jobspec import _suite_specs

JOB = document_validator(job_schema())
SCENE = document_validator(scene.schema())
EXAMPLES = resources.files("arcsmm.generator") / "examples"


def authority_accepts(validator, doc) -> bool:
    return next(validator.authority_errors(doc), None) is None


@functools.cache
def builtin_scene_docs() -> list[dict]:
    data = resources.files("arcsmm.conformance.data")
    # As parse_scene hands them to the schema: integer keys (project IDs) written as text.
    return [scene._normalize_keys(yaml.safe_load(data.joinpath(name).read_text("utf-8")), name)  # noqa: SLF001
            for name in scene.BUILTIN_SCENES.values()]


def test_the_verdicts_agree_on_every_spec_of_the_suite():
    specs = _suite_specs()
    assert len(specs) > 40
    disagree = {case: authority_accepts(JOB, doc) for case, doc in specs.items()
                if JOB.compiled_accepts(doc) != authority_accepts(JOB, doc)}
    assert disagree == {}
    assert any(JOB.compiled_accepts(doc) for doc in specs.values())         # both kinds are in the suite
    assert not all(JOB.compiled_accepts(doc) for doc in specs.values())


def test_the_verdicts_agree_on_the_builtin_scenes():
    for doc in builtin_scene_docs():
        assert SCENE.compiled_accepts(doc) and authority_accepts(SCENE, doc)


def test_an_integer_field_refuses_1_0_in_both_engines_and_the_error_is_jsonschemas():
    doc = yaml.safe_load(EXAMPLES.joinpath("vision_pick.yaml").read_text("utf-8"))
    doc["vision"]["project_id"] = 1.0
    assert not JOB.compiled_accepts(doc) and not authority_accepts(JOB, doc)
    assert [e.validator for e in JOB.iter_errors(doc)] == ["type"]      # jsonschema's error, with its path
    doc["vision"]["project_id"] = 1
    assert JOB.compiled_accepts(doc) and list(JOB.iter_errors(doc)) == []


def test_a_document_the_compiled_engine_cannot_take_is_judged_by_jsonschema():
    # `name: 2024-05-01` unquoted is a YAML date: no JSON value, so jsonschema-rs cannot take it.
    doc = yaml.safe_load(EXAMPLES.joinpath("vision_pick.yaml").read_text("utf-8").replace(
        "name: pick_parts", "name: 2024-05-01"))
    assert JOB.compiled_accepts(doc) is False
    assert [e.validator for e in JOB.iter_errors(doc)] == ["type"]


# Values where implementations of the draft could part: integers written as floats, booleans for
# numbers, integers past 64 bits, a newline after text a pattern anchors with `$`, empty things.
TRICKY = st.sampled_from([1.0, 0.0, -0.0, 2.0, 1.5, True, False, None, 2**63, 2**64 + 1, -(2**63) - 1, 10**29,
                          1e308, "", "1", "12\n", "a\n", "job\n", "mm_x", "x" * 65, [], {}, [1], {"x": 1}])
VALUES = TRICKY | st.integers(-70000, 70000) | st.floats(-1e6, 1e6, allow_nan=False) | st.text(max_size=8)


def paths(doc, prefix=()):
    yield prefix
    if isinstance(doc, dict):
        for key, value in doc.items():
            yield from paths(value, prefix + (key,))
    elif isinstance(doc, list):
        for i, value in enumerate(doc):
            yield from paths(value, prefix + (i,))


def mutated(doc, path, value, delete: bool):
    out = copy.deepcopy(doc)
    if not path:
        return out
    parent = out
    for part in path[:-1]:
        parent = parent[part]
    if delete and isinstance(parent, dict):
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    return out


@functools.cache
def example_docs() -> list[dict]:
    return [yaml.safe_load(e.read_text("utf-8")) for e in sorted(EXAMPLES.iterdir(), key=lambda e: e.name)
            if e.name.endswith(".yaml")]


def mutations(data, docs: list[dict], at_most: int) -> dict:
    """One of ``docs`` with 1..at_most values replaced by tricky ones, or keys deleted."""
    doc = data.draw(st.sampled_from(docs))
    for _ in range(data.draw(st.integers(1, at_most))):
        path = data.draw(st.sampled_from(list(paths(doc))))
        doc = mutated(doc, path, data.draw(VALUES), delete=data.draw(st.booleans()))
    return doc


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_a_mutated_job_spec_gets_the_same_verdict_from_both_engines(data):
    doc = mutations(data, example_docs(), 3)
    assert JOB.compiled_accepts(doc) == authority_accepts(JOB, doc), doc


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_a_mutated_scene_gets_the_same_verdict_from_both_engines(data):
    doc = mutations(data, builtin_scene_docs(), 2)
    assert SCENE.compiled_accepts(doc) == authority_accepts(SCENE, doc), doc


def test_parse_jobspec_reports_every_problem_as_before_behind_the_compiled_check():
    text = EXAMPLES.joinpath("vision_pick.yaml").read_text("utf-8")
    bad = text.replace("project_id: 1", "project_id: 1.0").replace("name: pick_parts", "name: mm_pick")
    try:
        parse_jobspec(bad, "yaml", "job.yaml")
    except Exception as exc:        # noqa: BLE001 - the assertion says which
        lines = exc.lines()
    else:
        raise AssertionError("a spec with two mistakes was accepted")
    assert len(lines) == 2 and all(line.startswith("job.yaml:") for line in lines), lines
