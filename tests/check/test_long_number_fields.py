"""A number field longer than the protocol can mean (issue: 4,300 digits made int() raise, check
exit 3) is a framing finding wherever it arrives: in a request, a response, a batch, a first field."""
from __future__ import annotations

import pytest

from arcsmm.conformance.protocol.codec import frame_annotation
from arcsmm.conformance.protocol.numbers import MAX_DIGITS, NumberFormatError, is_int_text, parse_float, parse_int

from ..support.in_memory import check_conversation

BIG = "9" * 5000
ZEROS = ",".join(["0"] * 6)


@pytest.mark.parametrize("conversation", [
    [(f"101,{BIG},0,0,{ZEROS}", "101,1102")],
    [(f"101,1,0,0,{ZEROS}", f"101,{BIG}")],
    [(f"101,1,0,0,{ZEROS}", "101,1102"), ("102,1", f"102,1100,1,{BIG},0")],
    [(BIG, None)],
    [(f"101,1,0,0,{ZEROS}", "101,1102"), ("102,1", "102,1100,1,1,0," + ",".join([BIG] * 6) + ",0,0")],
])
def test_a_field_of_5000_digits_is_a_framing_finding_never_an_error(conversation):
    findings = check_conversation(conversation)
    assert "ERROR" not in {f.verdict for f in findings}
    assert any(f.rule.startswith("FRM-") and f.verdict == "FAIL" for f in findings)
    assert all(len(f.observed or "") < 2000 for f in findings)


def test_the_number_readers_stop_at_the_protocols_length():
    assert is_int_text("9" * MAX_DIGITS) and not is_int_text("9" * (MAX_DIGITS + 1))
    assert parse_int("9" * MAX_DIGITS) == int("9" * MAX_DIGITS)
    with pytest.raises(NumberFormatError, match="longer than any number the protocol can mean"):
        parse_int(BIG)
    with pytest.raises(NumberFormatError, match="longer than any number"):
        parse_float("1." + BIG)
    assert frame_annotation((BIG + ",1\r").encode(), "request") == (None, None)
    assert frame_annotation(("101," + BIG + "\r").encode(), "response")[1] is None
