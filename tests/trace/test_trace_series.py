"""trace/series.py: a split recording's parts read back as the recording they were cut from."""
from __future__ import annotations

from arcsmm.conformance.trace.format import TOPIC_CONNECTION
from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord
from arcsmm.conformance.trace.series import series_records


def conn(c: int, event: str, seq: int, t: int) -> ConnectionRecord:
    return ConnectionRecord(c, event, "127.0.0.1:50000", TOPIC_CONNECTION, seq, t, {})


def frame(direction: str, seq: int, t: int, text: str) -> FrameRecord:
    return FrameRecord.of(1, direction, seq, t, (text + "\r").encode())


def test_the_reopening_at_a_split_is_left_out_and_sequences_go_on():
    part1 = [conn(1, "open", 1, 1), frame("request", 1, 2, "101,1,0,0"), frame("response", 1, 3, "101,1102")]
    part2 = [conn(1, "open", 1, 4), frame("request", 1, 5, "102,1"), frame("response", 1, 6, "102,1100,1,0,0"),
             conn(1, "close", 2, 7), conn(2, "open", 3, 8)]
    out = list(series_records([part1, part2]))
    assert [(type(r).__name__, getattr(r, "event", getattr(r, "direction", None)), r.sequence) for r in out] == [
        ("ConnectionRecord", "open", 1), ("FrameRecord", "request", 1), ("FrameRecord", "response", 1),
        ("FrameRecord", "request", 2), ("FrameRecord", "response", 2),
        ("ConnectionRecord", "close", 2), ("ConnectionRecord", "open", 3)]


def test_one_part_is_itself():
    part = [conn(1, "open", 1, 1), frame("request", 1, 2, "101,1,0,0"), conn(1, "close", 2, 3)]
    assert list(series_records([part])) == part
