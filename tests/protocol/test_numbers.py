"""The interface's number syntax (protocol/numbers.py): its whole-frame test is its per-field test."""
from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.conformance.protocol.numbers import are_plain_numbers, is_plain_frame, parse_float


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet="0123456789.,+-\r x", max_size=30))
def test_the_whole_frame_test_is_the_plain_numbers_test_plus_one_terminator(text):
    # numbers.is_plain_frame writes the number syntax once more (a faster regular expression for
    # whole frames); it must accept exactly what are_plain_numbers accepts, followed by one \r.
    data = text.encode("ascii")
    expected = data.endswith(b"\r") and are_plain_numbers(text[:-1])
    assert is_plain_frame(data) == expected
    assert is_plain_frame(data + b"\r") == are_plain_numbers(text)


def test_the_longest_decimal_number_is_finite():
    # parse_float relies on its pattern (at most 20 digits each side of the point) for finiteness.
    assert parse_float("9" * 20 + "." + "9" * 20) == float("9" * 20 + "." + "9" * 20)
