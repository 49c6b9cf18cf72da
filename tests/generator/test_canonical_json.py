"""The canonical JSON a spec's hash covers is json.dumps's bytes, whichever encoder wrote them.

generator/jobspec.py writes it with orjson where orjson gives the same bytes and with json elsewhere;
every generated program carries the hash, so one byte of difference would change it.
"""
from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.generator.jobspec import as_mapping, canonical_json, parse_jobspec


def reference(doc):
    """What the hash has always covered: `10.0` as `10`, then json.dumps with sorted keys."""
    def numbers(value):
        if isinstance(value, dict):
            return {k: numbers(v) for k, v in value.items()}
        if isinstance(value, list):
            return [numbers(v) for v in value]
        if isinstance(value, float) and value.is_integer() and abs(value) < 2**53:
            return int(value)
        return value
    return json.dumps(numbers(doc), sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False)


EDGE_FLOATS = [1e-4, 9.999e-05, -9.999e-05, 1e-7, 0.5, -0.0, 2.0**53, 2.0**53 - 0.5, 2.0**53 + 2, 1e16, 1.5e300,
               4503599627370495.5, 0.1 + 0.2]
EDGE_INTS = [0, -1, 2**53, 2**63 - 1, 2**63, -2**63, -2**63 - 1, 2**64 - 1, 2**64, 10**29]
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70), st.sampled_from(EDGE_INTS),
                    st.floats(allow_nan=False, allow_infinity=False), st.sampled_from(EDGE_FLOATS),
                    st.text(max_size=8))
DOCS = st.dictionaries(st.text(max_size=6), st.recursive(
    SCALARS, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=16), max_size=6)


@settings(max_examples=300, deadline=None)
@given(DOCS)
def test_the_canonical_json_is_json_dumps_bytes_for_any_document(doc):
    assert canonical_json(doc) == reference(doc)


@pytest.mark.parametrize("value", EDGE_FLOATS + EDGE_INTS + ["\x00\x1f\x7f\u2028\ud7ff\ue000\U0010ffff\"\\/é"])
def test_every_edge_where_the_encoders_part_is_written_as_json_writes_it(value):
    assert canonical_json({"v": value, "w": [value, {"x": value}]}) == reference({"v": value, "w": [value, {"x": value}]})


def test_a_value_the_fast_encoder_refuses_is_written_by_json():
    class Label(str):
        pass
    doc = {Label("b"): 1, "a": 2}
    assert canonical_json(doc) == reference(doc) == '{"a":2,"b":1}'


def test_a_spec_hashes_the_same_whichever_way_its_numbers_are_written():
    text = "arcsmm: 1\nname: n\nkind: calibration\nvision_system: {host: h}\ncalibration: {move_type: joint, wait_s: %s}\n"
    one, two = parse_jobspec(text % "2", source="a.yaml"), parse_jobspec(text % "2.0", source="b.yaml")
    assert one.canonical_json == two.canonical_json == reference(as_mapping(one))
    assert one.sha256 == two.sha256
