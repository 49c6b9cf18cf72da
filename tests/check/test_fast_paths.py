"""The checker's fast paths change no finding: a clean frame read without the framing rules'
field-by-field work, a request frame not parsed twice. With all of them
switched off the checker gives, finding for finding, what it gives with them on. (The clean-frame
test is codec.split_frame's, which the checker's framing read and the codec's parse share.)"""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.conformance.check.rules import framing
from arcsmm.conformance.protocol import codec

from ..support.in_memory import check_conversation
from ..support.strategies import MUTATIONS

Z6 = "0,0,0,0,0,0"
P6 = "800.0,-240.0,120.0,180.0,0.0,45.0"
# A realistic run of pairs (the answers the reference vision system gives for the certification scene).
PAIRS = [
    (f"101,1,0,0,{Z6}", "101,1102"), ("601", "601,0"),
    ("102,1", f"102,1100,0,2,0,{P6},1,0,{P6},2,0"), ("102,1", f"102,1100,1,1,0,{P6},3,0"),
    (f"101,1,0,0,{Z6}", "101,1102"), ("105,1,1", f"105,1100,1,2,1,{P6},0,0,{P6},0,0"), ("106,1,1", "106,1106," + ",".join(["-1"] * 64)),
    ("110,1", f"110,1100,1,2,{P6},1,5,6"), ("111,1,1", f"111,1103,1,0,{P6},1,0,50"),
    (f"201,0,{Z6}", "201,2103"), ("204,1,1", "204,2106"), ("203,1,1", "203,2105"),
    ("205,1", f"205,2100,1,1,0,{P6},0,0"), ("206,1", "206,2102," + ",".join(["-1"] * 64)), ("202", "202,2104"),
    (f"201,0,{Z6}", "201,2103"), ("210,3", f"210,2100,0,0,{P6},1,0,80"),
    ("210,3", f"210,2100,1,1,{P6},2,0,30," + ",".join(["0"] * 21) + ",0"), ("202", "202,2104"),
    ("207,1", "207,2109,12.5"), ("208,1", "208,2108"), ("901", "901,9100,1,1,1"), (f"701,0,{P6},{Z6}", f"701,7101,0,{P6},{Z6}"),
]


@st.composite
def conversations(draw):
    """Pairs from the run above, some of them with fields replaced, dropped or added, some repeated."""
    out = []
    for _ in range(draw(st.integers(1, 14))):
        request, response = draw(st.sampled_from(PAIRS))
        texts = []
        for text in (request, response):
            fields = text.split(",")
            if draw(st.integers(0, 4)) == 0:
                where = draw(st.integers(0, len(fields) - 1))
                action = draw(st.sampled_from(["replace", "drop", "insert", "space", "control"]))
                if action == "replace":
                    fields[where] = draw(st.sampled_from(MUTATIONS))
                elif action == "drop" and len(fields) > 1:
                    del fields[where]
                elif action == "insert":
                    fields.insert(where, draw(st.sampled_from(MUTATIONS)))
                elif action == "space":
                    fields[where] = f" {fields[where]}"
                else:
                    fields[where] += "\x01"
            texts.append(",".join(fields))
        out.append((texts[0], texts[1] if draw(st.integers(0, 9)) else None))
    return out


def _findings(conversation, profile):
    return [(f.to_dict(), f.index) for f in check_conversation(conversation, profile=profile)]


def _without_fast_paths(conversation, profile):
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(codec, "is_plain_frame", lambda data: False)        # every frame read field by field
        patch.setattr(framing, "MAX_PARSED_REQUEST_BYTES", -1)            # every request parsed afresh
        return _findings(conversation, profile)


@settings(max_examples=120, deadline=None)
@given(conversations(), st.sampled_from(["2.2", "2.1", "1.8", "1.6"]))
def test_the_fast_paths_change_no_finding(conversation, profile):
    assert _findings(conversation, profile) == _without_fast_paths(conversation, profile)


def test_the_comparison_sees_findings_and_both_paths():
    # A guard that the property above compares something: a broken conversation gives findings
    # on both paths, and the clean frame test is what the fast path consults.
    conversation = [("102,1", "102,1100,1,0"), (f"101,1, 0,0,{Z6}", "101,1102"), ("210,3", "210,2100,1,x")]
    found = _findings(conversation, "2.2")
    assert found and found == _without_fast_paths(conversation, "2.2")
    calls = []
    with pytest.MonkeyPatch.context() as patch:
        real = codec.is_plain_frame
        patch.setattr(codec, "is_plain_frame", lambda data: calls.append(data) or real(data))
        _findings(conversation, "2.2")
    assert calls
