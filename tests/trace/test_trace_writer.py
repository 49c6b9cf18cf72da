"""TraceWriter: file layout of trace-format.md, sequence numbers, flush rule, thread safety."""
from __future__ import annotations

import contextlib
import io
import json
import threading
import time
from pathlib import Path

import jsonschema
import pytest
from mcap.reader import make_reader
from mcap.records import Attachment, Chunk, Header, Message, Metadata
from mcap.stream_reader import StreamReader

from arcsmm import __version__
from arcsmm.conformance.trace.format import SCHEMAS, TraceMetadata
from arcsmm.conformance.trace.writer import TraceWriter, TraceWriterClosed
from arcsmm.conformance.protocol.clock import WallClock

METADATA = TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000")


class FakeMonotonic:
    """Real time for the flush rule, moved by the test."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _top_level_records(path: Path) -> list[object]:
    with open(path, "rb") as f:
        return list(StreamReader(f, emit_chunks=True).records)


def _messages_on_disk(path: Path) -> list[Message]:
    """Messages a reader can get from the file as it is now (no footer needed)."""
    out: list[Message] = []
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Message):
                    out.append(record)
        except Exception:  # noqa: BLE001 - the open file simply ends here
            pass
    return out


def _write_sample(writer: TraceWriter) -> None:
    writer.connection(1, "open", "127.0.0.1:43122", 10)
    writer.frame(1, "request", b"101,1,0,0,0,0,0,0,0,0\r", 11)
    writer.frame(1, "response", b"101,1102\r", 12)
    writer.program_event({"conn": 1, "kind": "call", "name": "mm_start_vision", "args": [1, 0, 0],
                          "result": None, "g_mm_status": 1102, "error": None}, 13)
    writer.frame(1, "request", b"102,1\r", 14)
    writer.connection(1, "close", "127.0.0.1:43122", 15)


def test_header_names_arcsmm_and_metadata_comes_before_any_message(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA) as writer:
        _write_sample(writer)
    records = _top_level_records(path)
    assert isinstance(records[0], Header)
    assert records[0].library == f"arcsmm/{__version__}" and records[0].profile == ""
    assert isinstance(records[1], Metadata) and records[1].name == "arcsmm.trace"
    assert records[1].metadata == METADATA.to_dict()
    assert isinstance(records[2], Chunk)


def test_every_message_is_inside_a_chunk(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA) as writer:
        _write_sample(writer)
    top = _top_level_records(path)
    assert not any(isinstance(record, Message) for record in top)
    assert sum(isinstance(record, Chunk) for record in top) >= 1


def test_mcap_reader_reads_it_with_summary_and_sequences_per_channel(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA) as writer:
        _write_sample(writer)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None and summary.statistics.message_count == 6
        seen = [(channel.topic, message.sequence, message.log_time, message.publish_time)
                for _, channel, message in reader.iter_messages(log_time_order=False)]
    assert seen == [
        ("/mm/connection", 1, 10, 10),
        ("/mm/robot_to_vision", 1, 11, 11),
        ("/mm/vision_to_robot", 1, 12, 12),
        ("/arcs/event", 1, 13, 13),
        ("/mm/robot_to_vision", 2, 14, 14),
        ("/mm/connection", 2, 15, 15),
    ]


def test_messages_validate_against_their_registered_schemas(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA) as writer:
        _write_sample(writer)
        writer.frame(1, "response", "601,ü\r".encode(), 16)
        writer.frame(1, "request", b"10", 17, partial=True)
        writer.finding("SEQ-001: 102 before 101", 18, level="ERROR", name="SEQ-001", file="t.mcap", line=5)
    with open(path, "rb") as f:
        reader = make_reader(f)
        count = 0
        for schema, channel, message in reader.iter_messages():
            assert schema is not None and schema.encoding == "jsonschema" and channel.message_encoding == "json"
            jsonschema.validate(json.loads(message.data), json.loads(schema.data))
            assert json.loads(schema.data)["title"] == SCHEMAS[schema.name]["title"]
            count += 1
    assert count == 9


def test_frame_text_b64_partial_and_annotation(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA) as writer:
        writer.frame(1, "response", b"601,0,msg\r", 1)
        writer.frame(2, "response", b"\xff\xfe\r", 2)
        writer.frame(2, "request", b"101,1", 3, partial=True)
    with open(path, "rb") as f:
        bodies = [json.loads(m.data) for _, _, m in make_reader(f).iter_messages()]
    assert bodies == [
        {"conn": 1, "text": "601,0,msg\r", "cmd": 601, "status": None},
        {"conn": 2, "b64": "//4N", "cmd": None, "status": None},
        {"conn": 2, "text": "101,1", "partial": True, "cmd": 101, "status": None},
    ]


def test_optional_channels_are_registered_only_when_used(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA) as writer:
        writer.frame(1, "request", b"101,1,0,0\r", 1)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None   # the writer writes a summary section
    topics = {c.topic for c in summary.channels.values()}
    assert topics == {"/mm/robot_to_vision", "/mm/vision_to_robot", "/mm/connection"}


def test_flush_writes_the_open_chunk_to_the_file(tmp_path: Path) -> None:
    # Pins the behaviour of mcap's Writer.flush() that durability rests on.
    path = tmp_path / "t.mcap"
    clock = FakeMonotonic()
    writer = TraceWriter(path, METADATA, monotonic=clock)
    writer.frame(1, "request", b"101,1,0,0\r", 1)
    assert _messages_on_disk(path) == []  # still in the open chunk
    writer.flush()
    assert [m.log_time for m in _messages_on_disk(path)] == [1]
    writer.close()


def test_a_write_flushes_once_the_interval_has_passed(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    clock = FakeMonotonic()
    writer = TraceWriter(path, METADATA, monotonic=clock, flush_interval_s=1.0)
    writer.frame(1, "request", b"101,1,0,0\r", 1)
    clock.now += 0.9
    writer.frame(1, "response", b"101,1102\r", 2)
    assert _messages_on_disk(path) == []
    clock.now += 0.1
    writer.frame(1, "request", b"102,1\r", 3)  # 1.0 s since the last flush: this write flushes
    assert [m.log_time for m in _messages_on_disk(path)] == [1, 2, 3]
    writer.close()


def test_flush_if_due_respects_the_interval(tmp_path: Path) -> None:
    clock = FakeMonotonic()
    writer = TraceWriter(tmp_path / "t.mcap", METADATA, monotonic=clock, flush_interval_s=0.5)
    writer.frame(1, "request", b"101,1,0,0\r", 1)
    assert writer.flush_if_due() is False
    clock.now += 0.5
    assert writer.flush_if_due() is True
    assert len(_messages_on_disk(tmp_path / "t.mcap")) == 1
    writer.close()


def test_a_connection_close_waits_for_the_timed_flush(tmp_path: Path) -> None:
    # Flushes are coalesced (trace-format.md): a close is written by the next timed flush, which
    # the services run every 0.5 s, or by the next write once the interval has passed.
    path = tmp_path / "t.mcap"
    clock = FakeMonotonic()
    writer = TraceWriter(path, METADATA, monotonic=clock, flush_interval_s=0.5)
    writer.connection(1, "open", "127.0.0.1:1", 1)
    writer.frame(1, "request", b"101,1,0,0\r", 2)
    writer.connection(1, "reset", "127.0.0.1:1", 3)
    assert _messages_on_disk(path) == []
    clock.now += 0.5
    writer.connection(2, "open", "127.0.0.1:2", 4)
    assert len(_messages_on_disk(path)) == 4
    writer.close()


def test_many_short_connections_make_one_chunk_per_flush(tmp_path: Path) -> None:
    # A chunk per close kept ~0.7 KB of chunk index in memory per connection until the summary.
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA, monotonic=FakeMonotonic()) as writer:
        for conn in range(1, 501):
            writer.connection(conn, "open", f"127.0.0.1:{conn}", conn * 10)
            writer.frame(conn, "request", b"901\r", conn * 10 + 1)
            writer.frame(conn, "response", b"901,9100,1,1,1\r", conn * 10 + 2)
            writer.connection(conn, "close", f"127.0.0.1:{conn}", conn * 10 + 3)
        writer.flush()
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == 2000
    assert len(summary.chunk_indexes) == 1


def test_attachments_are_written_in_causal_order_with_spec_media_types(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA, monotonic=FakeMonotonic()) as writer:
        writer.frame(1, "request", b"101,1,0,0\r", 1)
        writer.attach("scene.json", None, b'{"projects": {}}', 2)
        writer.attach("program.lua", None, b"-- lua\n", 3)
        writer.attach("capture.pcap", None, b"\xd4\xc3\xb2\xa1", 4)
        writer.frame(1, "response", b"101,1102\r", 5)
    top = _top_level_records(path)
    kinds = [type(r).__name__ for r in top if isinstance(r, (Chunk, Attachment))]
    assert kinds == ["Chunk", "Attachment", "Attachment", "Attachment", "Chunk"]
    with open(path, "rb") as f:
        found = {a.name: a.media_type for a in make_reader(f).iter_attachments()}
    assert found == {"scene.json": "application/json", "program.lua": "text/x-lua",
                     "capture.pcap": "application/vnd.tcpdump.pcap"}


def test_writes_from_several_threads_keep_contiguous_sequences(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    per_thread = 500
    with TraceWriter(path, METADATA) as writer:
        def work(conn: int) -> None:
            for i in range(per_thread):
                writer.frame(conn, "request", b"102,1\r", i)
                if i % 50 == 0:
                    writer.flush()
        threads = [threading.Thread(target=work, args=(conn,)) for conn in range(1, 5)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    with open(path, "rb") as f:
        sequences = [m.sequence for _, _, m in make_reader(f).iter_messages(log_time_order=False)]
    assert sequences == list(range(1, 4 * per_thread + 1))


def test_writing_to_a_stream_leaves_it_open(tmp_path: Path) -> None:
    buffer = io.BytesIO()
    with TraceWriter(buffer, METADATA) as writer:
        writer.frame(1, "request", b"101,1,0,0\r", 1)
    assert not buffer.closed
    buffer.seek(0)
    assert [m.log_time for _, _, m in make_reader(buffer).iter_messages()] == [1]


def test_writing_to_an_unbuffered_file_flushes_everything_on_close(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    with open(path, "wb", buffering=0) as raw:
        with TraceWriter(raw, METADATA) as writer:
            writer.frame(1, "request", b"101,1,0,0\r", 1)
        assert not raw.closed
    with open(path, "rb") as f:
        assert [m.log_time for _, _, m in make_reader(f).iter_messages()] == [1]


class _FillingDisk(io.RawIOBase):
    """A file on a disk with ``room`` bytes left: a write past it fails with ENOSPC, partly written,
    as a full disk fails; ``room`` may be raised again (the disk cleared)."""

    def __init__(self, path: Path, room: int) -> None:
        self._file = open(path, "wb", buffering=0)
        self.room = room

    def writable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def tell(self) -> int:
        return self._file.tell()

    def write(self, data) -> int:
        import errno
        if len(data) > self.room:
            done = self._file.write(bytes(data[:self.room]))
            self.room -= done
            raise OSError(errno.ENOSPC, "No space left on device")
        self.room -= len(data)
        return self._file.write(bytes(data))

    def close(self) -> None:
        self._file.close()
        super().close()


def test_after_a_failed_write_nothing_more_is_written_and_what_was_stays_readable(tmp_path: Path) -> None:
    from arcsmm.conformance.trace.reader import open_trace
    from arcsmm.conformance.trace.records import FrameRecord
    from arcsmm.conformance.trace.writer import TraceWriteFailed
    path = tmp_path / "t.mcap"
    disk = _FillingDisk(path, room=10**9)
    stream = io.BufferedWriter(disk)
    writer = TraceWriter(stream, METADATA, compress=False)
    for i in range(1, 101):
        writer.frame(1, "request", b"101,1,0,0,0,0,0,0,0,0\r", i)
    writer.flush()                          # a whole chunk of 100 frames on disk
    disk.room = 50                          # the disk fills up within the next chunk
    for i in range(101, 201):
        writer.frame(1, "request", b"101,1,0,0,0,0,0,0,0,0\r", i)
    with pytest.raises(OSError):
        writer.flush()
    disk.room = 10**9                       # room again: still nothing more goes in the file
    size = path.stat().st_size
    with pytest.raises(TraceWriteFailed, match="could not be written .No space left on device.: nothing more"):
        writer.frame(1, "request", b"101,1,0,0,0,0,0,0,0,0\r", 201)
    writer.flush()
    writer.close()
    with contextlib.suppress(OSError):
        stream.close()                                    # the cut chunk's buffered rest, if any
    assert path.stat().st_size <= size + 64 * 1024
    trace = open_trace(path)
    frames = [r for r in trace.records() if isinstance(r, FrameRecord)]
    assert trace.truncated and [r.log_time for r in frames][:100] == list(range(1, 101))
    assert all(r.log_time <= 200 for r in frames)


def test_write_after_close_is_refused(tmp_path: Path) -> None:
    writer = TraceWriter(tmp_path / "t.mcap", METADATA)
    writer.close()
    writer.close()  # idempotent
    with pytest.raises(TraceWriterClosed):
        writer.frame(1, "request", b"101\r", 1)


@pytest.mark.parametrize(
    "call",
    [
        lambda w: w.frame(0, "request", b"1\r", 1),
        lambda w: w.frame(1, "sideways", b"1\r", 1),
        lambda w: w.connection(1, "opened", "x:1", 1),
        lambda w: w.program_event({"conn": 1, "kind": "dance", "name": "x"}, 1),
        lambda w: w.program_event({"conn": 1, "kind": "call", "name": "x", "error": "boom"}, 1),
        lambda w: w.program_event({"kind": "call", "name": "x"}, 1),
        lambda w: w.finding("x", 1, level="LOUD"),
    ],
)
def test_invalid_calls_raise_value_error(tmp_path: Path, call) -> None:
    with TraceWriter(tmp_path / "t.mcap", METADATA) as writer:
        with pytest.raises(ValueError):
            call(writer)


def test_a_failing_annotator_does_not_lose_the_frame(tmp_path: Path) -> None:
    def broken(data: bytes, direction: str):
        raise RuntimeError("codec bug")

    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA, annotate=broken) as writer:
        writer.frame(1, "request", b"101,1\r", 1)
    with open(path, "rb") as f:
        bodies = [json.loads(m.data) for _, _, m in make_reader(f).iter_messages()]
    assert bodies == [{"conn": 1, "text": "101,1\r", "cmd": None, "status": None}]


def test_channels_live_in_the_first_chunk(tmp_path: Path) -> None:
    # A salvaged file needs its channel records before the first message, in file order.
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA) as writer:
        writer.frame(1, "request", b"101,1\r", 1)
    with open(path, "rb") as f:
        first = [type(r).__name__ for r in StreamReader(f).records][:8]
    assert first == ["Header", "Metadata", "Schema", "Channel", "Channel", "Schema", "Channel", "Message"]


def test_auto_flush_writes_a_quiet_trace_without_further_writes(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    writer = TraceWriter(path, METADATA, flush_interval_s=0.05, auto_flush=True)
    try:
        writer.frame(1, "request", b"101,1,0,0\r", 1)
        deadline = time.monotonic() + 5
        while not _messages_on_disk(path) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert [m.log_time for m in _messages_on_disk(path)] == [1]
    finally:
        writer.close()
    assert writer.closed


# ----------------------------------------------------------------------- split recordings
SECOND = 1_000_000_000
START = f"101,1,0,0,{','.join(['0.0'] * 6)}\r".encode()


def _certification():
    from arcsmm.conformance.scene_files import load_scene
    from arcsmm.conformance.vision.system import VisionSystem
    scene = load_scene("certification")
    return scene, VisionSystem(scene, profile="2.2", clock=WallClock())


def _cycle(writer, system, conn: int, t: int) -> list[bytes]:
    """One 101 + 102 exchange pair on ``conn`` at log time ``t``; the frames written."""
    written = []
    for request in (START, b"102,1\r"):
        reply = system.handle_frame(request)
        writer.frame(conn, "request", request, t)
        writer.frame(conn, "response", reply, t)
        written += [request, reply]
    return written


def _parts(writer) -> list:
    from arcsmm.conformance.trace.reader import open_trace
    return [open_trace(path) for path in writer.paths]


def test_split_by_size_writes_complete_parts_named_out_0000(tmp_path: Path) -> None:
    from arcsmm.conformance.trace.records import ConnectionRecord
    from arcsmm.conformance.trace.split import SplitTraceWriter
    scene, system = _certification()
    written = []
    clock = FakeMonotonic()     # a flush per connection: the size counts what reached the file
    with SplitTraceWriter(tmp_path / "cell.mcap", METADATA, split_size=64 * 1024, compress=False,
                          monotonic=clock) as writer:
        writer.attach("scene.json", None, scene.to_json().encode(), 1)
        for conn in range(1, 121):                    # a robot that reconnects every cycle
            clock.now += 0.5
            writer.connection(conn, "open", f"127.0.0.1:{40000 + conn}", conn * SECOND)
            written += _cycle(writer, system, conn, conn * SECOND)
            writer.connection(conn, "close", f"127.0.0.1:{40000 + conn}", conn * SECOND)
    assert writer.paths == [str(tmp_path / f"cell_{i:04d}.mcap") for i in range(len(writer.paths))]
    assert len(writer.paths) >= 3 and not (tmp_path / "cell.mcap").exists()
    frames = []
    for trace in _parts(writer):
        assert not trace.truncated and trace.metadata == METADATA
        assert trace.attachment("scene.json") is not None
        records = list(trace.records())
        # Each part begins with a new connection and holds whole connections (open ... close).
        assert isinstance(records[0], ConnectionRecord) and records[0].event == "open"
        events = [(r.conn, r.event) for r in records if isinstance(r, ConnectionRecord)]
        assert events == [(c, e) for c in sorted({c for c, _ in events}) for e in ("open", "close")]
        assert {r.sequence for r in records if r.channel == "/mm/connection" and r.sequence == 1} == {1}
        frames += [f.data for f in trace.frames()]
        assert Path(trace.path).stat().st_size < 64 * 1024 + 16 * 1024   # at most about a connection over
    assert frames == written


def test_split_every_reopens_a_long_lived_connection_and_begins_parts_with_a_cycle(tmp_path: Path) -> None:
    from arcsmm.conformance.report.checking import check_trace
    from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord
    from arcsmm.conformance.trace.split import SplitTraceWriter
    scene, system = _certification()
    written = []
    with SplitTraceWriter(tmp_path / "cell.mcap", METADATA, split_every_s=5) as writer:
        writer.attach("scene.json", None, scene.to_json().encode(), 0)
        writer.connection(1, "open", "127.0.0.1:40001", 0)
        for second in range(16):                      # one cycle a second on one connection
            written += _cycle(writer, system, 1, second * SECOND)
        writer.connection(1, "close", "127.0.0.1:40001", 16 * SECOND)
    parts = _parts(writer)
    assert len(parts) == 4                            # 0-4 s, 5-9 s, 10-14 s, 15-16 s
    for index, trace in enumerate(parts):
        records = list(trace.records())
        frames = [r for r in records if isinstance(r, FrameRecord)]
        events = [r.event for r in records if isinstance(r, ConnectionRecord)]
        assert events == ["open", "close"] if index == len(parts) - 1 else ["open"] if index else ["open"]
        if index:   # reopened at the split, then the new cycle's first request
            assert isinstance(records[0], ConnectionRecord) and records[0].conn == 1
            assert frames[0].data == START and records[0].log_time == frames[0].log_time
        assert sum(f.direction == "request" for f in frames) == sum(f.direction == "response" for f in frames)
        run = check_trace(trace.path).run
        assert [f for f in run.findings if f.verdict == "FAIL"] == [], trace.path
    assert [f.data for trace in parts for f in trace.frames()] == written


def test_a_request_never_answered_does_not_stop_the_splitting(tmp_path: Path) -> None:
    from arcsmm.conformance.trace.split import SPLIT_ANYWAY_S, SplitTraceWriter
    with SplitTraceWriter(tmp_path / "hung.mcap", METADATA, split_every_s=5) as writer:
        writer.connection(1, "open", "127.0.0.1:40001", 0)
        for second in range(int(SPLIT_ANYWAY_S) + 10):
            writer.frame(1, "request", b"102,1\r", second * SECOND)    # a vision system that hangs
    assert len(writer.paths) == 2
    first, second = _parts(writer)
    assert max(f.log_time for f in first.frames()) == (5 + int(SPLIT_ANYWAY_S)) * SECOND


def test_split_sizes_and_periods_parse_and_bad_ones_are_refused() -> None:
    import argparse

    from arcsmm.conformance.trace.split import parse_duration, parse_size, part_path
    assert parse_size("100M") == parse_size("100MiB") == parse_size("100mb") == 100 << 20
    assert parse_size("1.5G") == 3 << 29 and parse_size("65536") == 64 << 10
    assert parse_duration("1h") == 3600 and parse_duration("1h30m") == 5400 and parse_duration("90") == 90
    assert parse_duration("1d") == 86400 and parse_duration("500ms") == 0.5
    for bad in ("", "12", "1X", "-1M"):
        with pytest.raises(argparse.ArgumentTypeError):
            parse_size(bad)
    for bad in ("", "0", "-5", "1h30", "soon", "nan", "inf"):
        with pytest.raises(argparse.ArgumentTypeError):
            parse_duration(bad)
    assert part_path("/data/cell.mcap", 0) == "/data/cell_0000.mcap"
    assert part_path("cell.rec", 3) == "cell.rec_0003.mcap" and part_path("c.mcap", 12345) == "c_12345.mcap"


@pytest.mark.parametrize("data,partial,cmd,status", [
    (b"101,1,0,0,0,0,0,0,0,0\r", False, 101, None),
    (b"102,1100,1,1,0,1.5,-2.0,3.0,180.0,0.0,0.0,1,100\r", False, 102, 1100),
    (b'9\x00"\\\t\x7f,' + bytes(range(32)), True, 9, None),
    (b"\xff\xfe101", True, None, None),
    (b"", False, None, None),
])
def test_frame_messages_are_exactly_what_json_dumps_writes(tmp_path: Path, data, partial, cmd, status) -> None:
    # The writer builds a frame message's JSON itself (the hot path); it must be byte for byte
    # json.dumps of the message object with compact separators and ASCII escapes.
    import base64
    expected: dict[str, object] = {"conn": 7}
    if data.isascii():
        expected["text"] = data.decode("ascii")
    else:
        expected["b64"] = base64.b64encode(data).decode("ascii")
    if partial:
        expected["partial"] = True
    expected.update(cmd=cmd, status=status)
    path = tmp_path / "t.mcap"
    with TraceWriter(path, METADATA) as writer:
        writer.frame(7, "request", data, 1, partial=partial, annotation=(cmd, status))
        writer.frame(7, "request", data, 2, partial=partial, annotation=(cmd, status))  # remembered path
    payloads = [m.data for m in _messages_on_disk(path) if m.channel_id != 0]
    frames = [p for p in payloads if b'"conn":7,"' in p and b'"event"' not in p]
    assert frames == [json.dumps(expected, separators=(",", ":"), ensure_ascii=True).encode("ascii")] * 2


def test_remembered_annotations_match_the_codecs(tmp_path: Path) -> None:
    from arcsmm.conformance.protocol.codec import frame_annotation
    path = tmp_path / "t.mcap"
    frames = [(b"101,1102\r", "response"), (b"101,1102\r", "request"), (b"601,5\r", "response"), (b"x,1\r", "response")]
    with TraceWriter(path, METADATA) as writer:
        for _ in range(3):
            for data, direction in frames:
                writer.frame(1, direction, data, 1)
    got = [json.loads(m.data) for m in _messages_on_disk(path)]
    got = [(g["cmd"], g["status"]) for g in got if "text" in g]
    assert got == [frame_annotation(d, direction) for d, direction in frames] * 3


def test_the_fast_message_path_writes_what_mcaps_add_message_writes() -> None:
    # TraceWriter writes Message records itself (mcap's add_message was half a frame's cost); the
    # file must be byte for byte the one mcap's own add_message makes, chunk ends and summary too.
    from arcsmm.conformance.trace import writer as writer_module

    def write(fast: bool) -> bytes:
        out = io.BytesIO()
        writer = TraceWriter(out, METADATA, monotonic=FakeMonotonic(), chunk_size=1024)
        assert getattr(writer._add_message, "fast", False)
        if not fast:
            mcap_writer = writer._writer
            writer._add_message = lambda channel, log_time, data, seq: mcap_writer.add_message(
                channel_id=channel, log_time=log_time, data=data, publish_time=log_time, sequence=seq)
        for i in range(300):
            t = 1_000 + (i * 7919) % 500                      # log times out of order, too
            writer.connection(i % 5 + 1, "open", "127.0.0.1:1", t)
            writer.frame(i % 5 + 1, "request", b"101,1,0,0,0,0,0,0,0,0\r", t + 1)
            writer.frame(i % 5 + 1, "response", b"101,1102\r", t + 2)
            if i % 97 == 0:
                writer.flush()
        writer.close()
        return out.getvalue()

    assert writer_module.message_adder is not None
    fast, slow = write(True), write(False)
    assert len(fast) > 10_000 and fast == slow
    reader = make_reader(io.BytesIO(fast))
    assert sum(1 for _ in reader.iter_messages()) == 900


def test_messages_put_into_the_chunk_in_batches_make_the_file_one_at_a_time_makes(monkeypatch) -> None:
    # TraceWriter gathers messages and puts them into the open chunk PENDING_MESSAGES at a time
    # (cheaper than one at a time); a flush, an attachment, a new channel or the end puts the ones
    # waiting in first. The file must be byte for byte the one written one message at a time,
    # across chunk ends, optional channels first used mid-way, attachments and flushes.
    from arcsmm.conformance.trace import writer as writer_module

    def write(batch: int) -> bytes:
        monkeypatch.setattr(writer_module, "PENDING_MESSAGES", batch)
        out = io.BytesIO()
        writer = TraceWriter(out, METADATA, monotonic=FakeMonotonic(), chunk_size=2048)
        for i in range(400):
            t = 1_000 + (i * 7919) % 500
            writer.connection(i % 3 + 1, "open", "127.0.0.1:1", t)
            writer.frame(i % 3 + 1, "request", b"102,1\r", t + 1)
            writer.frame(i % 3 + 1, "response", b"102,1100,0,1,0," + b"1" * (i % 50) + b"\r", t + 2)
            if i == 150:
                writer.program_event({"conn": 1, "kind": "call", "name": "mm_get_vision_data", "args": [1]}, t + 3)
            if i == 222:
                writer.attach("scene.json", None, b'{"projects": {}}', t + 4)
            if i % 101 == 0:
                writer.flush()
        writer.close()
        return out.getvalue()

    batched, one_by_one = write(64), write(1)
    assert len(batched) > 20_000 and batched == one_by_one
    reader = make_reader(io.BytesIO(batched))
    assert sum(1 for _ in reader.iter_messages()) == 1201
