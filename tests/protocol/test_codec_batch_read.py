"""The layout reader's batch paths read what its item-by-item path reads (issue 21: one reader).

A batch of fixed-shape items (codec._read_flat_items) is read column by column, and a frame whose
every field is a plain decimal number reads its floats without their per-token pattern
(codec._PLAIN_READERS). Both must give the same values, and for a bad token the same error, as the
element-by-element read, which this test forces by a copy of the layout whose conditions are not
marked context_only."""
from __future__ import annotations

import dataclasses
from typing import NamedTuple

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.protocol import codec
from arcsmm.conformance.protocol.catalog import Count, Field, Items, LayoutContext, Rest, Vector, When


def _item_by_item(layout: tuple) -> tuple:
    """The layout with every condition unmarked, so that items are read one by one."""
    def unmark(el):
        if isinstance(el, When):
            return dataclasses.replace(el, context_only=False, body=tuple(map(unmark, el.body)))
        if isinstance(el, Items):
            return dataclasses.replace(el, item=tuple(map(unmark, el.item)))
        return el
    return tuple(map(unmark, layout))


def _read(layout, tokens, profile, plain, cmd):
    try:
        return codec._parse_layout(layout, tokens, LayoutContext(cat.get_profile(profile), None, 1100), cmd,
                                   "response", plain)
    except codec.FrameError as exc:
        return ("error", str(exc), exc.position, exc.echo)


# Tokens of every sort a peer sends: plain numbers, the forms §1 allows, and mistakes.
TOKENS = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False, width=32).map(lambda v: f"{v:.4f}"),
    st.integers(-5, 25).map(str),
    st.sampled_from(["-0.0", "-0", "+1", "1.", ".5", "-.5", " 7", "8 ", "1.0", "1e5", "nan", "inf", "", "x",
                     "1_0", "--1", "1-2", "9" * 21, "9" * 20, "0." + "1" * 20, "+", "."]),
)


@settings(max_examples=300, deadline=None)
@given(cmd=st.sampled_from([102, 105, 205]), n=st.integers(0, 4), profile=st.sampled_from(["2.2", "1.8"]),
       data=st.data())
@example(cmd=102, n=2, profile="2.2", data=None)
def test_a_batch_of_points_reads_as_item_by_item(cmd, n, profile, data):
    layout = cat.COMMANDS[cmd].response_layout
    head = ["1", str(n), "0"]
    if data is None:
        body = ["1.5", "-0.0", "3", "180.0", "0", "-90.5", "2", "0"] * n
    else:
        body = data.draw(st.lists(TOKENS, min_size=max(0, 8 * n - 1), max_size=8 * n + 1))
    tokens = head + body
    plain = codec.split_frame(",".join(["%d" % cmd, "1100", *tokens]), True)[1]
    batch = _read(layout, tokens, profile, plain, cmd)
    one_by_one = _read(_item_by_item(layout), tokens, profile, False, cmd)
    assert batch == one_by_one


def test_the_point_items_are_read_as_a_batch():
    # A guard that the property above compares two paths: the real layout takes the batch path.
    layout = cat.COMMANDS[102].response_layout
    items = next(el for el in layout if isinstance(el, Items))
    assert codec._flat_item(items.item, LayoutContext(cat.get_profile("2.2"))) is not None
    assert codec._flat_item(_item_by_item(layout)[-1].item, LayoutContext(cat.get_profile("2.2"))) is None


@pytest.mark.parametrize("token", ["-0.0", "-0", "+5.25", "1.", ".5", "0.000001", "12345678901234567890"])
def test_plain_readers_read_as_the_checked_ones(token):
    for kind in ("float", "num"):
        assert repr(codec._PLAIN_READERS[kind](token)) == repr(codec._READERS[kind](token))
    if "." not in token:
        assert codec._PLAIN_READERS["int"](token) == codec._READERS["int"](token)


def test_a_condition_not_marked_context_only_keeps_items_read_one_by_one():
    # A When reads the item's values unless it says otherwise: such an item has no fixed shape.
    from arcsmm.conformance.protocol.catalog import Field
    item = (Field("label"), When(lambda v, ctx: v.get("label") == 1, (Field("extra"),)))
    assert When(lambda v, ctx: True, ()).context_only is False
    assert codec._flat_item(item, LayoutContext(cat.get_profile("2.2"))) is None


# Layouts the catalogue does not have (yet), for what its own never shows the batch reader: items
# followed by more fields, columns in another order than the item's fields, an item of no column.
class _Pair(NamedTuple):
    a: float
    b: int
    v: tuple


class _Constant(NamedTuple):
    a: int


def _never(v, ctx):
    return False


_NOTHING = When(_never, (Field("x"),), context_only=True)
SYNTHETIC = {
    "items then a tail": (Count("n", of="items"),
                          Items("items", "n", (Field("b"), Field("a", "float"), Vector("v", 2), _NOTHING), _Pair),
                          Rest("tail", "num")),
    "an item of no column": (Count("n", of="items"),
                             Items("items", "n", (When(_never, (Field("a"),), {"a": 7}, context_only=True),),
                                   _Constant),
                             Rest("tail", "num")),
}


@settings(max_examples=200, deadline=None)
@given(name=st.sampled_from(sorted(SYNTHETIC)), n=st.integers(0, 4), tail=st.integers(0, 12), data=st.data())
@example(name="items then a tail", n=2, tail=9, data=None)
@example(name="an item of no column", n=3, tail=2, data=None)
def test_a_batch_followed_by_more_fields_reads_as_item_by_item(name, n, tail, data):
    layout = SYNTHETIC[name]
    width = 4 if name == "items then a tail" else 0
    if data is None:
        body = [str(i % 5) + ".5" if i % 4 == 1 else str(i % 7) for i in range(width * n + tail)]
    else:
        body = data.draw(st.lists(TOKENS, min_size=width * n + tail, max_size=width * n + tail))
    tokens = [str(n), *body]
    plain = codec.split_frame(",".join(["102", "1100", *tokens]), True)[1]
    batch = _read(layout, tokens, "2.2", plain, 102)
    one_by_one = _read(_item_by_item(layout), tokens, "2.2", False, 102)
    assert batch == one_by_one
    if data is None:     # the examples: a frame that reads, the batch path taken
        assert codec._flat_item(layout[1].item, LayoutContext(cat.get_profile("2.2"))) is not None
        assert len(batch["items"]) == n and len(batch["tail"]) == tail
