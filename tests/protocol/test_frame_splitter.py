"""FrameSplitter at the edges of a chunk: an overlong frame's terminator as the first byte of the
next chunk, or as the last byte of the chunk that makes it overlong."""
from __future__ import annotations

from arcsmm.conformance.protocol.framing import FrameSplitter, Overlong


def test_the_terminator_of_an_overlong_frame_first_in_the_next_chunk():
    splitter = FrameSplitter(4)
    (head,) = splitter.feed(b"123456")
    assert isinstance(head, Overlong) and head == b"1234"
    assert splitter.feed(b"\r901\r") == [b"901\r"]        # the \r at index 0 ends the dropped frame
    assert splitter.dropped == 3 and splitter.pending == b""


def test_the_terminator_right_after_the_limit_in_the_same_chunk():
    splitter = FrameSplitter(4)
    (head, frame) = splitter.feed(b"12345\r901\r")
    assert isinstance(head, Overlong) and head == b"1234" and frame == b"901\r"
    assert splitter.dropped == 2


def test_two_frames_in_one_chunk_are_two_frames():
    assert FrameSplitter().feed(b"101,1\r102,1\r") == [b"101,1\r", b"102,1\r"]


def test_a_terminator_first_in_a_chunk_ends_the_frame_before_it():
    splitter = FrameSplitter()
    assert splitter.feed(b"101,1") == [] and splitter.pending == b"101,1"
    assert splitter.feed(b"\r102,1\r") == [b"101,1\r", b"102,1\r"]


def test_a_frame_made_overlong_by_its_terminator_keeps_what_follows():
    splitter = FrameSplitter(4)
    assert splitter.feed(b"1234") == []
    (head, frame) = splitter.feed(b"\r901\r")       # 5 bytes with its \r: over the limit of 4
    assert isinstance(head, Overlong) and head == b"1234" and frame == b"901\r"
    assert splitter.dropped == 1
