"""The YAML loader's plain constructor builds what PyYAML's SafeLoader builds, value and type.

conformance/protocol/bounded_data.py builds plain data (text, numbers, booleans, nulls, lists,
mappings) itself and leaves everything else to PyYAML's constructor; both must give the same
document, or a job spec would mean something else than it says.
"""
from __future__ import annotations

import math
from importlib import resources

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.conformance.protocol import bounded_data
from arcsmm.conformance.protocol.bounded_data import DataLimitError, load_yaml, load_yaml_with_positions


def typed(value):
    """A value with every scalar's type spelled out (1, 1.0 and True are equal in Python)."""
    if isinstance(value, dict):
        return ("dict", [(typed(k), typed(v)) for k, v in value.items()])
    if isinstance(value, list):
        return ("list", [typed(v) for v in value])
    if isinstance(value, float) and math.isnan(value):
        return ("float", "nan")
    return (type(value).__name__, value)


def assert_same_as_pyyaml(text: str) -> None:
    assert typed(load_yaml(text)) == typed(yaml.load(text, Loader=yaml.SafeLoader))  # noqa: S506 - SafeLoader


SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-(10**20), 10**20),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
DATA = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=6) | st.integers(-5, 5), inner, max_size=4), max_leaves=20)


@settings(max_examples=120, deadline=None)
@given(DATA, st.booleans())
def test_any_dumped_data_loads_as_pyyaml_loads_it(data, flow):
    assert_same_as_pyyaml(yaml.safe_dump(data, default_flow_style=flow, allow_unicode=True))


@pytest.mark.parametrize("text", [
    "a: 017\nb: 0x1F\nc: 0b101\nf: -0o7\ng: 0\nh: -5\ni: +5\nj: 00\n"
    "k: 12345678901234567890\n",                                            # YAML 1.1 integers
    "a: 1.5\nb: .inf\nc: -.Inf\nd: .nan\nf: 6.8523015e+5\nh: +.5\n"
    "k: 00.5\nl: 1.\nm: -1.5E-3\nn: -0.0\no: 1e3\n",
    "a: yes\nb: No\nc: on\nd: OFF\ne: ~\nf: null\ng:\nh: ''\ni: 'yes'\n",
    "3: one\n2.5: two\ntrue: three\n~: four\n",                              # scalar keys of every kind
    "a: &x [1, 2]\nb: *x\nc: {k: *x}\n",                                    # aliases
    "base: &b {x: 1, y: 2}\nderived:\n  <<: *b\n  y: 3\n",                  # a merge key
    "a: 2001-12-14\nb: !!binary aGVsbG8=\nc: !!set {x, y}\nd: !!str 12\ne: !!float 1\n",   # explicit tags
    "? [1, 2]\n: x\n",
], ids=["integers", "floats", "booleans and nulls", "keys", "aliases", "merge", "tags", "list key"])
def test_yaml_of_every_kind_loads_as_pyyaml_loads_it(text):
    try:
        expected = typed(yaml.load(text, Loader=yaml.SafeLoader))  # noqa: S506 - SafeLoader
    except yaml.YAMLError as exc:
        with pytest.raises(yaml.YAMLError) as ours:
            load_yaml(text)
        assert type(ours.value) is type(exc)
        return
    assert typed(load_yaml(text)) == expected


@pytest.mark.parametrize("text", [
    "a: &x [1, {k: [2]}]\nb: *x\nc: {d: *x}\n",                               # built by the plain constructor
    "a: &x [1, {k: [2]}]\nb: *x\nc: {d: *x}\nm: &m {p: 1}\nn: {<<: *m}\n",    # by PyYAML's (a merge key)
], ids=["plain", "pyyaml"])
def test_an_alias_is_an_equal_copy_at_each_place_so_the_document_is_a_tree(text):
    doc = load_yaml(text)
    assert doc["a"] == doc["b"] == doc["c"]["d"] == [1, {"k": [2]}]
    containers = []

    def walk(value):
        if isinstance(value, (dict, list)):
            containers.append(value)
            for child in value.values() if isinstance(value, dict) else value:
                walk(child)

    walk(doc)
    assert len({id(c) for c in containers}) == len(containers)
    doc["b"][1]["k"].append(3)
    assert doc["a"] == [1, {"k": [2]}]


@pytest.mark.parametrize("text", [
    "a: &x [1, *x]\n",
    "m: &m {p: 1}\nn: {<<: *m, q: &y {r: *y}}\n",      # a mapping, where a merge key makes PyYAML build it
])
def test_a_recursive_alias_is_refused_by_the_depth_bound(text):
    with pytest.raises(DataLimitError, match="nested more than 64 levels deep"):
        load_yaml(text)


@pytest.mark.parametrize("extra", ["", "m: &m {p: 1}\nn: {<<: *m}\n"], ids=["plain", "pyyaml"])
def test_an_alias_bomb_is_refused_while_it_is_built(extra):
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n" for i in range(6))
    with pytest.raises(DataLimitError, match="more than 1000000 values"):
        load_yaml(bomb + extra)


@pytest.mark.parametrize("depth, refused", [(64, False), (65, True)])
@pytest.mark.parametrize("open_, close", [("[", "]"), ("{a: ", "}")])   # lists, and mappings
def test_the_depth_bound_is_the_same_as_check_depth(depth, refused, open_, close):
    text = open_ * depth + "1" + close * depth
    if refused:
        with pytest.raises(DataLimitError, match="nested more than 64"):
            load_yaml(text)
        with pytest.raises(DataLimitError):
            bounded_data.check_depth(yaml.safe_load(text))
    else:
        bounded_data.check_depth(load_yaml(text))


@pytest.mark.parametrize("text", ["[" * 100_000, "- " * 100_000 + "x", "{a: " * 50_000], ids=["flow", "block", "map"])
def test_nesting_deep_enough_to_crash_libyaml_is_refused_before_it_composes(text):
    # libyaml's composer recurses in C and overflows the C stack some 30,000 levels down: a crash
    # of the process, so the refusal must come from walking the parser's events first. In a
    # process of its own, so a regression fails this test and not the whole run.
    import subprocess
    import sys
    code = ("import sys\nfrom arcsmm.conformance.protocol.bounded_data import DataLimitError, load_yaml\n"
            "try:\n    load_yaml(sys.stdin.read())\nexcept DataLimitError as exc:\n    print(exc)\n")
    done = subprocess.run([sys.executable, "-c", code], input=text, capture_output=True, text=True, timeout=60)
    assert (done.returncode, done.stdout.strip()) == (0, "nested more than 64 levels deep"), done.stderr


def test_a_long_shallow_document_is_not_refused_by_the_deep_nesting_walk():
    text = "points:\n" + "".join(f"  - [{i}, {i + 1}, {{a: [{i}]}}]\n" for i in range(5_000))
    assert len(text) > bounded_data._SHALLOW_TEXT_CHARS and len(load_yaml(text)["points"]) == 5_000


def test_every_example_job_spec_loads_as_pyyaml_loads_it():
    examples = [e for e in (resources.files("arcsmm.generator") / "examples").iterdir() if e.name.endswith(".yaml")]
    assert len(examples) == 7
    for example in examples:
        assert_same_as_pyyaml(example.read_text("utf-8"))


def test_the_resolver_memo_stays_bounded_and_skips_long_texts():
    load_yaml_with_positions("k: " + "x" * 1000 + "\n")
    assert all(len(text) <= bounded_data._RESOLVED_TEXT for text, _ in bounded_data._RESOLVED)  # noqa: SLF001
    assert len(bounded_data._RESOLVED) <= bounded_data._RESOLVED_LIMIT  # noqa: SLF001


@pytest.mark.parametrize("load", [load_yaml, bounded_data.load_json], ids=["yaml", "json"])
@pytest.mark.parametrize("sign", ["", "-"])
def test_an_integer_of_max_int_digits_loads_and_one_more_is_refused(load, sign):
    assert load('{"n": %s}' % (sign + "9" * 30)) == {"n": int(sign + "9" * 30)}
    with pytest.raises(DataLimitError, match="an integer of 31 digits"):
        load('{"n": %s}' % (sign + "9" * 31))


def test_an_integer_too_long_is_refused_with_its_position():
    with pytest.raises(DataLimitError) as info:
        load_yaml("a: 1\nb: " + "9" * 31 + "\n")
    assert info.value.position == bounded_data.Position(2, 4)


@pytest.mark.parametrize("text, words", [
    ("cycles: 1:30\n", "base-60 number (it would read as 90)"),
    ("t: 190:20:30.15\n", "base-60 number (it would read as 685230.15)"),
    ("n: 1_000\n", "has underscores, which YAML 1.1 drops (it would read as 1000)"),
    ("x: 1_0.5\n", "has underscores"),
    ("a: b\na: c\n", "key 'a' appears twice in one mapping"),
    ("m:\n  k: 1\n  k: 2\n", "key 'k' appears twice"),
    ("base: &b {x: 1}\nd:\n  <<: *b\n  y: 1\n  y: 2\n", "key 'y' appears twice"),   # via PyYAML's path
])
def test_yaml_1_1_quirks_are_refused_naming_what_they_would_have_read_as(text, words):
    """YAML 1.1 reads 1:30 as 90 and 1_000 as 1000, and keeps the last of two equal keys: a job
    spec or scene that says so is refused with its position, never read silently."""
    import re
    with pytest.raises(DataLimitError, match=re.escape(words)) as info:
        load_yaml(text)
    assert info.value.position is not None


@pytest.mark.parametrize("text, values", [
    ("[" + ", ".join(["1"] * 9) + "]", 10),          # the root and its 9 items
    ("{a: [1, 2], b: x}", 5),                       # root, the list, its 2 items, x (keys aside)
    ("[[1, 2], [3]]", 6),
])
def test_the_value_bound_counts_every_value_once_at_its_edge(monkeypatch, text, values):
    # "more than MAX_NODES values": exactly MAX_NODES loads, one fewer allowed refuses; the loader's
    # running count and check_depth's walk agree.
    from arcsmm.conformance.protocol import bounded_data
    monkeypatch.setattr(bounded_data, "MAX_NODES", values)
    doc = bounded_data.load_yaml(text)
    bounded_data.check_depth(doc, max_nodes=values)
    monkeypatch.setattr(bounded_data, "MAX_NODES", values - 1)
    with pytest.raises(bounded_data.DataLimitError):
        bounded_data.load_yaml(text)
    with pytest.raises(bounded_data.DataLimitError):
        bounded_data.check_depth(doc, max_nodes=values - 1)


@pytest.mark.parametrize("index, column", [(0, 10), (1, 13)])
def test_the_position_of_a_list_item_is_where_it_is_written(index, column):
    # A job spec's problem in its first joint value is placed at that value, not at the list.
    _, positions = load_yaml_with_positions("joints: [1, 2]\n")
    found = positions.value(["joints", index])
    assert found is not None and (found.line, found.column) == (1, column), found


@pytest.mark.parametrize("load", [load_yaml_with_positions, bounded_data.load_json_with_positions],
                         ids=["yaml", "json"])
def test_a_key_is_placed_where_it_is_written_and_its_value_where_that_is(load):
    _, positions = load('{"job": {"speed": 50}}')
    assert positions.key(["job", "speed"]) == bounded_data.Position(1, 10)
    assert positions.value(["job", "speed"]) == bounded_data.Position(1, 19)


def test_a_list_index_past_the_end_is_placed_at_the_list():
    # A path that is not in the text answers its nearest written ancestor (Positions).
    _, positions = load_yaml_with_positions("joints: [1, 2]\n")
    assert positions.value(["joints", 2]) == positions.value(["joints"]) == bounded_data.Position(1, 9)
