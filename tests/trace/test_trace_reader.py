"""open_trace: round trip, file order, salvage of cut and damaged files, TRC-001 refusals, memory."""
from __future__ import annotations

import gc
import json
import os
import struct
import tracemalloc
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.writer import Writer

from arcsmm.conformance.trace.format import TraceMetadata
from arcsmm.conformance.trace.info import summarize
from arcsmm.conformance.trace.reader import TraceRefused, open_trace
from arcsmm.conformance.trace.records import ConnectionRecord, FindingRecord, FrameRecord, ProgramEventRecord
from arcsmm.conformance.trace.writer import TraceWriter

METADATA = TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000", clock="simulated")
T0 = 1_700_000_000_000_000_000


def _write_sample(path: Path, *, close: bool = True) -> TraceWriter:
    """Two connections, three flushes (so three data chunks), every record kind, attachments."""
    writer = TraceWriter(path, METADATA, monotonic=lambda: 0.0)
    writer.attach("scene.json", None, b'{"projects": {"1": {}}}', T0)
    writer.connection(1, "open", "127.0.0.1:43122", T0 + 1)
    writer.program_event({"conn": 1, "kind": "state", "name": "getTcpPose", "args": [],
                          "result": [0.4, -0.08, 0.095, 3.14159, 0.0, 1.5708]}, T0 + 2)
    writer.frame(1, "request", b"101,1,0,1,0,0,0,0,0,0\r", T0 + 3)
    writer.frame(1, "response", b"101,1102\r", T0 + 4)
    writer.flush()
    writer.frame(1, "request", b"102,1\r", T0 + 5)
    writer.frame(1, "response", b"102,1100,1,1,1,412.5,-80.0,95.0,180.0,0.0,90.0,0,2\r", T0 + 6)
    writer.program_event({"conn": 1, "kind": "call", "name": "mm_get_vis_data", "args": [1], "result": [1],
                          "g_mm_status": 1100, "error": None}, T0 + 6)
    writer.frame(1, "response", "601,caf\u00e9\r".encode(), T0 + 7)
    writer.connection(1, "close", "127.0.0.1:43122", T0 + 8)
    writer.flush()   # a close no longer flushes by itself (coalesced into the timed flush)
    writer.connection(2, "open", "127.0.0.1:43123", T0 + 9)
    writer.frame(2, "request", b"901\r", T0 + 10)
    writer.frame(2, "response", b"901,9100,2.2\r", T0 + 11)
    writer.finding("TRC-004: log time went backwards", T0 + 12, level="WARNING", name="TRC-004")
    writer.frame(2, "request", b"10", T0 + 13, partial=True)
    if close:
        writer.close()
    return writer


def _keys(records) -> list[tuple[str, int]]:
    return [(record.channel, record.sequence) for record in records]


# --- round trip ------------------------------------------------------------------------------

def test_round_trip_frame_for_frame(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    _write_sample(path)
    trace = open_trace(path)
    assert trace.metadata == METADATA and trace.library.startswith("arcsmm/")
    assert trace.truncated is False and trace.indexed is True and trace.problems == []
    records = list(trace.records())
    assert [type(r).__name__ for r in records] == [
        "ConnectionRecord", "ProgramEventRecord", "FrameRecord", "FrameRecord", "FrameRecord", "FrameRecord",
        "ProgramEventRecord", "FrameRecord", "ConnectionRecord", "ConnectionRecord", "FrameRecord",
        "FrameRecord", "FindingRecord", "FrameRecord",
    ]
    frames = [r for r in records if isinstance(r, FrameRecord)]
    assert [(f.conn, f.direction, f.data, f.partial) for f in frames] == [
        (1, "request", b"101,1,0,1,0,0,0,0,0,0\r", False),
        (1, "response", b"101,1102\r", False),
        (1, "request", b"102,1\r", False),
        (1, "response", b"102,1100,1,1,1,412.5,-80.0,95.0,180.0,0.0,90.0,0,2\r", False),
        (1, "response", "601,caf\u00e9\r".encode(), False),
        (2, "request", b"901\r", False),
        (2, "response", b"901,9100,2.2\r", False),
        (2, "request", b"10", True),
    ]
    assert frames[0].text == "101,1,0,1,0,0,0,0,0,0\r" and frames[4].text is None
    assert [(f.cmd, f.status) for f in frames[:2]] == [(101, None), (101, 1102)]
    assert [f.sequence for f in frames if f.direction == "response"] == [1, 2, 3, 4]
    assert all(f.log_time == f.publish_time for f in frames)
    assert frames[0].channel == "/mm/robot_to_vision" and frames[1].channel == "/mm/vision_to_robot"


def test_connection_program_event_and_finding_records(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    _write_sample(path)
    records = list(open_trace(path).records())
    connections = [r for r in records if isinstance(r, ConnectionRecord)]
    assert [(c.conn, c.event, c.peer, c.sequence) for c in connections] == [
        (1, "open", "127.0.0.1:43122", 1), (1, "close", "127.0.0.1:43122", 2), (2, "open", "127.0.0.1:43123", 3)]
    call = [r for r in records if isinstance(r, ProgramEventRecord)][1]
    assert (call.kind, call.name, call.args, call.result, call.g_mm_status, call.sequence) == (
        "call", "mm_get_vis_data", [1], [1], 1100, 2)
    (finding,) = [r for r in records if isinstance(r, FindingRecord)]
    assert (finding.level, finding.name, finding.timestamp_ns) == (3, "TRC-004", T0 + 12)


def test_attachments_are_read(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    _write_sample(path)
    trace = open_trace(path)
    scene = trace.attachment("scene.json")
    assert scene is not None and scene.media_type == "application/json"
    assert json.loads(scene.data) == {"projects": {"1": {}}}
    assert trace.attachment("program.lua") is None


def test_records_can_be_iterated_twice(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    _write_sample(path)
    trace = open_trace(path)
    assert _keys(trace.records()) == _keys(trace.records())
    assert len(list(trace.frames())) == 8


# --- damaged files ---------------------------------------------------------------------------

def _top_level_spans(data: bytes) -> list[tuple[int, int, int]]:
    """(opcode, start, end) of each top-level record, walked by hand from the raw bytes."""
    spans, offset = [], 8
    while offset + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, offset)
        spans.append((opcode, offset, offset + 9 + length))
        offset += 9 + length
        if opcode == 0x02:  # footer
            break
    return spans


def test_file_cut_at_any_offset_is_salvaged_in_file_order(tmp_path: Path) -> None:
    full_path = tmp_path / "full.mcap"
    _write_sample(full_path)
    data = full_path.read_bytes()
    complete = _keys(open_trace(full_path).records())
    spans = _top_level_spans(data)
    metadata_end = spans[1][2]
    chunk_ends = [end for opcode, _, end in spans if opcode == 0x06]
    assert len(chunk_ends) == 3
    # Messages per chunk, in order: how many survive a cut after the k-th chunk.
    per_chunk = [4, 5, 5]
    # Every offset near a record boundary (where off-by-one bugs live), every 5th elsewhere.
    boundaries = [end for _, _, end in spans]
    cuts = sorted({cut for cut in range(metadata_end, len(data))
                   if cut % 5 == 0 or min(abs(cut - b) for b in boundaries) <= 12})
    assert len(cuts) > 300
    cut_path = tmp_path / "cut.mcap"
    for cut in cuts:
        cut_path.write_bytes(data[:cut])
        trace = open_trace(cut_path)
        salvaged = _keys(trace.records())
        expected = sum(n for n, end in zip(per_chunk, chunk_ends) if end <= cut)
        assert trace.truncated is True, cut
        assert salvaged == complete[:expected], cut
        assert trace.metadata == METADATA


def test_file_cut_before_the_metadata_is_refused(tmp_path: Path) -> None:
    full_path = tmp_path / "full.mcap"
    _write_sample(full_path)
    data = full_path.read_bytes()
    metadata_end = _top_level_spans(data)[1][2]
    cut_path = tmp_path / "cut.mcap"
    for cut in (0, 4, 8, 20, metadata_end - 1):
        cut_path.write_bytes(data[:cut])
        with pytest.raises(TraceRefused, match="TRC-001"):
            open_trace(cut_path)


def test_file_without_footer_from_a_live_writer(tmp_path: Path) -> None:
    path = tmp_path / "live.mcap"
    writer = _write_sample(path, close=False)
    writer.flush()
    copy = tmp_path / "copy.mcap"
    copy.write_bytes(path.read_bytes())  # what a crash would leave: data, no summary, no footer
    trace = open_trace(copy)
    assert trace.truncated is True and trace.indexed is False
    assert len(list(trace.records())) == 14
    assert trace.attachment("scene.json") is not None
    assert trace.problems == []
    writer.close()


def test_damaged_chunk_inside_a_complete_file_stops_the_pass_and_marks_truncated(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    _write_sample(path)
    data = bytearray(path.read_bytes())
    chunks = [(start, end) for opcode, start, end in _top_level_spans(bytes(data)) if opcode == 0x06]
    start, end = chunks[1]
    data[end - 3] ^= 0xFF  # inside the second chunk's compressed payload
    path.write_bytes(bytes(data))
    trace = open_trace(path)
    assert trace.truncated is False  # the footer and summary are sound ...
    records = list(trace.records())
    assert len(records) == 4  # ... but the pass keeps only the first chunk
    assert trace.truncated is True
    assert any("damaged record" in p.message for p in trace.problems)


def test_broken_summary_is_treated_as_truncated(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    _write_sample(path)
    data = bytearray(path.read_bytes())
    data_end = next(end for opcode, _, end in _top_level_spans(bytes(data)) if opcode == 0x0F)
    data[data_end + 12] ^= 0xFF  # inside the summary section: its CRC no longer matches
    path.write_bytes(bytes(data))
    trace = open_trace(path)
    assert trace.truncated is True and trace.indexed is False
    assert len(list(trace.records())) == 14


def test_random_byte_damage_never_escapes_as_anything_but_a_refusal(tmp_path: Path) -> None:
    import random

    full_path = tmp_path / "full.mcap"
    _write_sample(full_path)
    data = full_path.read_bytes()
    complete = _keys(open_trace(full_path).records())
    rng = random.Random(1234)
    path = tmp_path / "damaged.mcap"
    for _ in range(300):
        damaged = bytearray(data)
        for _ in range(rng.randint(1, 4)):
            damaged[rng.randrange(len(damaged))] ^= rng.randint(1, 255)
        path.write_bytes(bytes(damaged))
        try:
            trace = open_trace(path)
        except TraceRefused as exc:
            assert str(exc).startswith("TRC-001: ")
            continue
        keys = _keys(trace.records())
        trace.attachments  # noqa: B018 - must not raise either
        # Whatever survives is real: every salvaged record is one of the written ones.
        assert set(keys) <= set(complete)


# --- attachment CRCs -------------------------------------------------------------------------

def _flip_inside(data: bytearray, needle: bytes, at: int = 3) -> None:
    """Flip one bit of the byte ``at`` inside ``needle``, which occurs once in the file."""
    assert data.count(needle) == 1
    data[data.index(needle) + at] ^= 0x01


@pytest.mark.parametrize("indexed", [True, False], ids=["summary-index", "no-footer"])
def test_an_attachment_whose_crc_does_not_match_is_a_trc001_problem_and_never_used(
        tmp_path: Path, indexed: bool) -> None:
    path = tmp_path / "t.mcap"
    writer = _write_sample(path, close=False)
    writer.attach("program.lua", None, b"-- lua source 42\n", T0 + 20)
    writer.flush()
    if indexed:
        writer.close()
    data = bytearray(path.read_bytes())          # without close: what a crash would leave (no summary)
    if not indexed:
        writer.close()
    _flip_inside(data, b'{"projects": {"1": {}}}')
    # program.lua damaged too, but written with CRC 0 ("not computed", MCAP): not judged
    (_, _, end), = [span for span in _top_level_spans(bytes(data)) if span[0] == 0x09][1:]
    data[end - 4:end] = bytes(4)
    _flip_inside(data, b"lua source 42")
    path.write_bytes(bytes(data))
    trace = open_trace(path)
    assert trace.indexed is indexed
    assert [(a.name, a.damaged) for a in trace.attachments] == [("scene.json", True), ("program.lua", False)]
    assert trace.attachment("scene.json") is None   # listed (info names it), never handed out for use
    program = trace.attachment("program.lua")
    assert program is not None and program.data == b"-- lua!source 42\n"
    assert [(p.rule, p.message) for p in trace.problems] == [
        ("TRC-001", "attachment scene.json: its data does not match its CRC (damaged); it is not used")]
    assert len(list(trace.records())) == 14      # the messages are not affected


# --- refusals (TRC-001) ----------------------------------------------------------------------

@pytest.mark.parametrize(
    "content",
    [b"", os.urandom(4096), b"101,1,0,0,0,0,0,0,0,0\r\nthis is a text file\n", b"\x89MCAP0\r\n" + b"\xff" * 64],
    ids=["empty", "random", "text", "magic-then-garbage"],
)
def test_not_mcap_is_refused_naming_trc_001(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    with pytest.raises(TraceRefused) as info:
        open_trace(path)
    message = str(info.value)
    assert message.startswith("TRC-001: ") and "\n" not in message


def test_missing_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(TraceRefused, match="TRC-001: cannot read"):
        open_trace(tmp_path / "nope.mcap")


@pytest.mark.parametrize("what", ["directory", "character device"])
def test_a_path_that_is_not_a_regular_file_is_refused_naming_what_it_is(tmp_path: Path, what: str) -> None:
    path = tmp_path if what == "directory" else Path(os.devnull)
    with pytest.raises(TraceRefused) as info:
        open_trace(path)
    assert str(info.value) == f"TRC-001: {path} is a {what}, not a regular file"


def test_a_fifo_is_refused_without_being_opened(tmp_path: Path) -> None:
    # Run in a child with a timeout: before the check, opening the FIFO blocked forever.
    import subprocess
    import sys

    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    code = ("import sys; from arcsmm.conformance.trace.reader import TraceRefused, open_trace\n"
            "try:\n    open_trace(sys.argv[1])\nexcept TraceRefused as exc:\n    print(exc)\n")
    proc = subprocess.run([sys.executable, "-c", code, str(fifo)], capture_output=True, text=True, timeout=30)
    assert proc.stdout == f"TRC-001: {fifo} is a FIFO (named pipe), not a regular file\n", proc.stderr


def _foreign_mcap(path: Path, metadata: dict[str, str] | None = None) -> None:
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="ros2", library="someone-else")
        if metadata is not None:
            writer.add_metadata("arcsmm.trace", metadata)
        schema = writer.register_schema("arcsmm.Frame", "jsonschema", b"{}")
        channel = writer.register_channel("/mm/robot_to_vision", "json", schema)
        writer.add_message(channel, 1, b'{"conn":1,"text":"101\\r","cmd":101,"status":null}', 1, 1)
        writer.finish()


def test_mcap_without_arcsmm_trace_metadata_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "foreign.mcap"
    _foreign_mcap(path)
    with pytest.raises(TraceRefused, match="TRC-001: .*without arcsmm.trace metadata"):
        open_trace(path)


def test_invalid_metadata_value_is_refused_naming_the_key(tmp_path: Path) -> None:
    path = tmp_path / "foreign.mcap"
    _foreign_mcap(path, {**METADATA.to_dict(), "max_per_reply": "99"})
    with pytest.raises(TraceRefused, match="TRC-001: .*max_per_reply"):
        open_trace(path)


def test_missing_channels_and_wrong_schema_are_problems_not_refusals(tmp_path: Path) -> None:
    path = tmp_path / "partial.mcap"
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start()
        writer.add_metadata("arcsmm.trace", METADATA.to_dict())
        wrong = writer.register_schema("my.Frame", "jsonschema", b"{}")
        channel = writer.register_channel("/mm/robot_to_vision", "json", wrong)
        writer.add_message(channel, 1, b'{"conn":1,"text":"101\\r","cmd":101,"status":null}', 1, 1)
        writer.add_message(channel, 2, b'{"conn":"one","text":"101\\r"}', 2, 2)
        writer.add_message(channel, 3, b"not json", 3, 3)
        writer.finish()
    trace = open_trace(path)
    texts = [p.message for p in trace.problems]
    assert any("/mm/vision_to_robot" in t and "missing" in t for t in texts)
    assert any("/mm/connection" in t and "missing" in t for t in texts)
    assert any("has schema 'my.Frame'" in t for t in texts)
    records = list(trace.records())
    assert len(records) == 1 and isinstance(records[0], FrameRecord)
    assert [(r.sequence, r.text) for r in records if isinstance(r, FrameRecord)] == [(1, "101\r")]  # malformed ones skipped ...
    malformed = [p for p in trace.problems if p.message.startswith("malformed")]
    assert [p.sequence for p in malformed] == [2, 3]  # ... and reported
    assert all(p.rule == "TRC-001" for p in trace.problems)


def test_annotations_that_disagree_with_text_are_kept_for_trc_005(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA, annotate=lambda data, direction: (999, 1)) as writer:
        writer.frame(1, "request", b"101,1\r", 1)
    (frame,) = open_trace(path).frames()
    assert (frame.cmd, frame.status, frame.text) == (999, 1, "101,1\r")


# --- memory ----------------------------------------------------------------------------------

def test_reading_4x_the_frames_costs_no_more_memory(tmp_path: Path) -> None:
    """Reading is streamed: 20,000 frames peak no higher than 5,000 (at most 512 KiB more, so
    anything kept per frame from about 35 bytes up fails; ~0.5 MiB at both sizes measured, and at
    200,000). The peaks are taken in one tracemalloc session after a warm-up, each from the memory
    in use before its read; sized to take seconds on a busy machine (tracemalloc slows reading)."""
    request, response = b"102,1\r", b"102,1100,1,20,1,412.5,-80.0,95.0,180.0,0.0,90.0,0,2\r"
    sizes = (2_500, 10_000)
    for n in (100, *sizes):
        with TraceWriter(tmp_path / f"{n}.mcap", METADATA,
                         annotate=lambda data, direction: (102, 1100 if direction == "response" else None)) as w:
            w.connection(1, "open", "127.0.0.1:1", T0)
            for i in range(n):
                w.frame(1, "request", request, T0 + 2 * i)
                w.frame(1, "response", response, T0 + 2 * i + 1)
    peaks = {}
    tracemalloc.start()
    try:
        summarize(open_trace(tmp_path / "100.mcap"))   # first-use allocations before measuring
        for n in sizes:
            gc.collect()
            tracemalloc.reset_peak()
            before, _ = tracemalloc.get_traced_memory()
            summary = summarize(open_trace(tmp_path / f"{n}.mcap"))
            peaks[n] = tracemalloc.get_traced_memory()[1] - before
            assert summary.frames["request"].total == n and summary.frames["response"].total == n
            assert summary.frames["response"].by_status == {1100: n}
    finally:
        tracemalloc.stop()
    small, large = (peaks[n] for n in sizes)
    assert large - small < 512 * 2**10 and large < 30 * 2**20, \
        f"peak {small / 2**20:.2f} MiB at {sizes[0] * 2} frames, {large / 2**20:.2f} MiB at {sizes[1] * 2}"


# --- message JSON: orjson where it agrees with json, json where they could differ ------------------

def _decoded(loads, data: bytes):
    try:
        value = loads(data)
    except ValueError as exc:          # JSONDecodeError, UnicodeDecodeError
        return type(exc).__name__, str(exc)
    return "value", repr(value)        # repr: 1 and 1.0, -0.0 and 0.0, big ints told apart


@pytest.mark.parametrize("data", [
    b'{"conn":1,"text":"210,3\\r","cmd":210,"status":null}', b'{"a":123456789012345678901234567890}',
    b'{"a":-9223372036854775809}', b'{"a":18446744073709551616}', b'{"a":NaN}', b'{"a":Infinity}',
    b'{"a":1e400}', b'{"a":"\\ud800"}', b'{"a":"\xed\xa0\x80"}', b'{"a":"\xff"}', b'\xef\xbb\xbf{}',
    b'{"a":-0.0}', b'{"a":-0}', b'{"a":1,"a":2}', b'[1,]', b'{"a":01}', b'', b' {"a":[1.5,true,null]} ',
])
def test_message_json_decodes_as_json_decodes_it(data: bytes) -> None:
    from arcsmm.conformance.trace.reader import _loads
    assert _decoded(_loads, data) == _decoded(lambda d: json.loads(d.decode("utf-8")), data)


_JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=4), children, max_size=4),
    max_leaves=12)


@settings(max_examples=150, deadline=None)
@given(_JSON_VALUES)
def test_any_message_json_decodes_as_json_decodes_it(value) -> None:
    from arcsmm.conformance.trace.reader import _loads
    data = json.dumps(value).encode("utf-8")        # NaN, infinities and any integer size included
    assert _decoded(_loads, data) == _decoded(lambda d: json.loads(d.decode("utf-8")), data)


def _top_level_outcome(reader_class, data: bytes):
    """The records a top-level reader yields (message indexes left out) and how it stops."""
    import io

    from mcap.records import MessageIndex

    from arcsmm.conformance.trace.reader import _ExactReads
    out = []
    try:
        for record in reader_class(_ExactReads(io.BytesIO(data)), emit_chunks=True,
                                   record_size_limit=len(data)).records:
            if not isinstance(record, MessageIndex):
                out.append(repr(record))
    except Exception as exc:  # noqa: BLE001 - the very exception is what is compared
        out.append(f"{type(exc).__name__}: {exc}")
    return out


def test_message_indexes_are_skipped_exactly_where_mcap_would_read_them(tmp_path: Path) -> None:
    # The reader consumes message-index records without parsing them; on a sound, cut or damaged
    # file it must yield what mcap's StreamReader yields and break where and as it breaks.
    import random

    from mcap.stream_reader import StreamReader

    from arcsmm.conformance.trace.reader import _TopLevelRecords
    path = tmp_path / "t.mcap"
    _write_sample(path)
    data = path.read_bytes()
    indexes = [(start, end) for opcode, start, end in _top_level_spans(data) if opcode == 0x07]
    assert indexes, "the sample has message indexes"
    rng = random.Random(7)
    cases = [data] + [data[:cut] for start, end in indexes for cut in range(start, end + 1)]
    for _ in range(100):
        damaged = bytearray(data)
        start, end = rng.choice(indexes)
        damaged[rng.randrange(start, end)] ^= rng.randint(1, 255)
        cases.append(bytes(damaged))
    for case in cases:
        assert _top_level_outcome(_TopLevelRecords, case) == _top_level_outcome(StreamReader, case)
