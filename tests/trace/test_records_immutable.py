"""Records are immutable (trace/records.py): nothing the checker judges can be changed once read."""
from __future__ import annotations

import dataclasses

import pytest

from arcsmm.conformance.trace.format import TOPIC_CONNECTION
from arcsmm.conformance.trace.records import (ConnectionRecord, FindingRecord, FrameRecord, ProgramEventRecord,
                                              TraceProblem, ViewRecord)

RECORDS = [
    FrameRecord.of(1, "request", 1, 10, b"101,1\r"),
    ConnectionRecord(1, "open", "127.0.0.1:1", TOPIC_CONNECTION, 1, 10, {}),
    ProgramEventRecord(1, "call", "mm_start_vision", [1], [], 1102, None, "/arcs/event", 1, 10, {}),
    FindingRecord(2, "m", "FRM-001", "", 0, 10, "/arcsmm/finding", 1, 10, {}),
    ViewRecord("/arcs/log", {"message": "x"}, 1, 10),
    TraceProblem("TRC-001", "broken"),
]


@pytest.mark.parametrize("record", RECORDS, ids=lambda r: type(r).__name__)
def test_assigning_to_a_record_raises(record):
    name = dataclasses.fields(record)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(record, name, getattr(record, name))


def test_frames_and_connections_hash_and_compare_by_content():
    a, b = FrameRecord.of(1, "request", 1, 10, b"101,1\r"), FrameRecord.of(1, "request", 1, 10, b"101,1\r")
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert hash(RECORDS[1]) == hash(ConnectionRecord(1, "open", "127.0.0.1:1", TOPIC_CONNECTION, 1, 10, {"x": 1}))
