"""Findings as values, and where they point: the report's contract (docs/check.md) at its edges."""
from __future__ import annotations

import dataclasses

import pytest

from arcsmm.conformance.check.context import Exchange
from arcsmm.conformance.check.engine import Checker
from arcsmm.conformance.check.findings import (
    ERROR, FAIL, INAPPLICABLE, MAX_FINDING_TEXT, NON_STRICT, PASS, TRUNCATED, Finding, worse,
)
from arcsmm.conformance.protocol.framing import clipped
from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.trace.records import FrameRecord

from ..support.in_memory import records
from ..support.rule_cases import START


def test_a_finding_is_a_value_nothing_changes():
    finding = Finding("FRM-001", FAIL, "MUST", "robot")
    with pytest.raises(dataclasses.FrozenInstanceError):
        finding.verdict = PASS


def test_a_findings_file_position_is_not_part_of_it():
    assert Finding("FRM-001", FAIL, "MUST", "robot", index=3) == Finding("FRM-001", FAIL, "MUST", "robot", index=9)


@pytest.mark.parametrize("length, shown", [
    (MAX_FINDING_TEXT, "x" * MAX_FINDING_TEXT),                                       # the limit: whole
    (MAX_FINDING_TEXT + 1, "x" * MAX_FINDING_TEXT + "... (1 more characters)"),      # one more: clipped
])
def test_a_findings_text_is_clipped_beyond_its_limit(length, shown):
    assert clipped("x" * length, MAX_FINDING_TEXT) == shown
    finding = Finding("FRM-001", FAIL, "MUST", "robot", expected="x" * length, observed="x" * length)
    assert (finding.expected, finding.observed) == (shown, shown)


SEVERITY = [ERROR, FAIL, TRUNCATED, NON_STRICT, PASS, INAPPLICABLE]   # most severe first (docs/check.md)


@pytest.mark.parametrize("a", SEVERITY)
@pytest.mark.parametrize("b", SEVERITY)
def test_the_worse_of_two_results(a, b):
    assert worse(a, b) == worse(b, a) == SEVERITY[min(SEVERITY.index(a), SEVERITY.index(b))]


def test_a_finding_points_at_its_records_position_in_file_order():
    # open (0), 101 (1), 1102 (2), 102 (3), its error reply with a decimal point (4): FRM-002 at 4.
    fed = records([START, ("102,1", "102,1002.0")])
    assert isinstance(fed[4], FrameRecord) and fed[4].data == b"102,1002.0\r"
    checker = Checker(cat.get_profile("2.2"), 20)
    found = [f for record in fed for f in checker.feed(record)] + checker.finish(complete=True)
    assert [(f.rule, f.index) for f in found if f.verdict != PASS] == [("FRM-002", 4)]


def test_a_second_finish_adds_nothing():
    # A recording cut off (no close, not complete): TRC-003 once, however often the end is told.
    checker = Checker(cat.get_profile("2.2"), 20)
    for record in records([START])[:-1]:
        checker.feed(record)
    assert [f.rule for f in checker.finish(complete=False)] == ["TRC-003"]
    assert checker.finish(complete=False) == []


def test_an_exchange_has_no_attribute_it_does_not_declare():
    ex = Exchange(1, records([START])[1], 1, ["101"], 101)
    with pytest.raises(AttributeError):
        ex.respnse = None
