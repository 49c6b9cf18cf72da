"""The compiled readers of plain frames (protocol/plain_layouts.py) read what the general layout
reader reads, and are the ones that answer for a well-formed plain frame."""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.protocol import codec
from arcsmm.conformance.protocol import messages as m
from arcsmm.conformance.protocol import plain_layouts
from arcsmm.conformance.protocol.numbers import are_plain_numbers, is_plain_frame

from ..support.parse_outcome import parse_outcome
from ..support.strategies import mutated_frames, profiles, requests, responses



def _general(parse, frame, profile, *args):
    """The same parse with the compiled readers switched off (the layout interpreter reads)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(codec, "read_plain", lambda layout, tokens, ctx: None)
        return parse_outcome(parse, frame, profile, *args)


@settings(max_examples=200, deadline=None)
@given(case=mutated_frames())
def test_compiled_readers_give_what_the_general_reader_gives(case):
    frame, parse, profile, extra = case
    assert parse_outcome(parse, frame, profile, *extra) == _general(parse, frame, profile, *extra)


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_a_well_formed_plain_frame_is_read_by_its_compiled_reader(data):
    # A guard that the comparison above compares two readers: with the interpreter broken, every
    # well-formed frame of every modelled command still parses, to the message it was written from.
    profile = data.draw(profiles)
    if data.draw(st.booleans()):
        message = data.draw(requests(profile))
        wire, parse, extra = codec.format_request(message, profile), codec.parse_request, ()
    else:
        message, request = data.draw(responses(profile))
        wire, parse, extra = codec.format_response(message, profile, request), codec.parse_response, (request,)
    if isinstance(message, m.GetNotify):
        return               # 601's request fields are raw text, never plain numbers to read
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(codec, "_parse_elements", _broken)
        assert parse(wire, profile, *extra) == message


def _broken(*args, **kwargs):
    raise AssertionError("the general reader was used for a plain frame")


@pytest.mark.parametrize("tokens", [["1", "2"], ["1", "2.5"], ["1", "2", "3"], ["1"], []])
def test_the_compiled_reader_hands_back_what_it_cannot_vouch_for(tokens):
    # 103's request: project, recipe (two integers). Too many, too few, a decimal point in an
    # integer field: None, and the general reader decides (it raises the error it always raised).
    layout = cat.COMMANDS[103].request_layout
    ctx = cat.LayoutContext(cat.get_profile(None))
    got = plain_layouts.read_plain(layout, tokens, ctx)
    assert got == ({"project": 1, "recipe": 2} if tokens == ["1", "2"] else None)
    if got is None:
        with pytest.raises(codec.MalformedFrame):
            codec.parse_request_fields(["103", *tokens], None, plain=True)


def test_negative_and_mismatched_counts_are_left_to_the_general_reader():
    profile = cat.get_profile("2.2")
    ctx = cat.LayoutContext(profile, None, 1100)
    layout = cat.COMMANDS[110].response_layout          # all_sent, n_custom, pose, label, custom[n]
    pose = ["1.0"] * 6
    assert plain_layouts.read_plain(layout, ["1", "2", *pose, "7", "5", "6"], ctx) == {
        "all_sent": 1, "pose": (1.0,) * 6, "label": 7, "custom": (5, 6)}
    assert plain_layouts.read_plain(layout, ["1", "3", *pose, "7", "5", "6"], ctx) is None
    assert plain_layouts.read_plain(layout, ["1", "-1", *pose, "7"], ctx) is None


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet="0123456789.,+-\r x", max_size=30))
def test_the_whole_frame_test_is_the_plain_numbers_test_plus_one_terminator(text):
    # numbers.is_plain_frame writes the number syntax once more (a faster regular expression for
    # whole frames); it must accept exactly what are_plain_numbers accepts, followed by one \r.
    data = text.encode("latin-1")
    expected = data.endswith(b"\r") and are_plain_numbers(text[:-1])
    assert is_plain_frame(data) == expected
    assert is_plain_frame(data + b"\r") == are_plain_numbers(text)
