"""arcsmm info: counts per connection, direction, command and status; text and JSON; exit codes."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from arcsmm.conformance.trace.format import TraceMetadata
from arcsmm.commands.info import info_main
from arcsmm.conformance.trace.info import render_text, summarize, to_json
from arcsmm.conformance.trace.reader import open_trace
from arcsmm.conformance.trace.writer import TraceWriter

METADATA = TraceMetadata(source="server", vision_endpoint="127.0.0.1:50000")
T0 = 1_700_000_000_000_000_000


def _write(path: Path, *, close: bool = True) -> None:
    writer = TraceWriter(path, METADATA)
    writer.connection(1, "open", "127.0.0.1:40001", T0)
    writer.frame(1, "request", b"101,1,0,0,0,0,0,0,0,0\r", T0 + 1_000_000)
    writer.frame(1, "response", b"101,1102\r", T0 + 2_000_000)
    for i in range(3):
        writer.frame(1, "request", b"102,1\r", T0 + 3_000_000 + i)
        writer.frame(1, "response", b"102,1100,1,0\r" if i < 2 else b"102,1002\r", T0 + 4_000_000 + i)
    writer.frame(1, "response", b"601,hello\r", T0 + 5_000_000)
    writer.connection(1, "reset", "127.0.0.1:40001", T0 + 6_000_000)
    writer.connection(2, "open", "127.0.0.1:40002", T0 + 7_000_000)
    writer.frame(2, "request", b"90", T0 + 8_000_000, partial=True)
    writer.program_event({"conn": 1, "kind": "call", "name": "mm_start_vision"}, T0 + 9_000_000)
    writer.program_event({"conn": None, "kind": "log", "name": "textmsg", "args": ["hi"]}, T0 + 9_000_001)
    writer.attach("program.lua", None, b"-- program\n", T0 + 9_500_000)
    writer.flush()
    if close:
        writer.close()


def test_summary_counts(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    _write(path)
    summary = summarize(open_trace(path))
    assert summary.truncated is False
    assert [(c.conn, c.peer, c.opened, c.closed, c.end) for c in summary.connections.values()] == [
        (1, "127.0.0.1:40001", T0, T0 + 6_000_000, "reset"),
        (2, "127.0.0.1:40002", T0 + 7_000_000, None, None),
    ]
    requests, responses = summary.frames["request"], summary.frames["response"]
    assert (requests.total, requests.partial) == (5, 1)
    assert dict(requests.by_command) == {101: 1, 102: 3, 90: 1}
    assert dict(responses.by_command) == {101: 1, 102: 3, 601: 1}
    assert dict(responses.by_status) == {1102: 1, 1100: 2, 1002: 1, None: 1}  # 601 has no status
    assert dict(summary.program_events) == {"call": 1, "log": 1}
    assert (summary.first_log_time, summary.last_log_time) == (T0, T0 + 9_000_001)
    assert summary.duration_s == pytest.approx(0.009000001)
    assert summary.attachments == ["program.lua"]


def test_json_form_uses_string_keys_and_none_for_missing_codes(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    _write(path)
    data = to_json(summarize(open_trace(path)))
    json.dumps(data)  # serialisable as is
    assert data["frames"]["response"]["by_status"] == {"1002": 1, "1100": 2, "1102": 1, "none": 1}
    assert data["frames"]["request"]["by_command"] == {"90": 1, "101": 1, "102": 3}
    assert "by_status" not in data["frames"]["request"]
    assert data["metadata"]["source"] == "server" and data["truncated"] is False
    assert data["time_span"]["first_log_time"] == T0


def test_text_report_names_commands_statuses_and_truncation(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    _write(path, close=False)  # never closed: no footer
    text = render_text(summarize(open_trace(path)))
    assert "TRUNCATED" in text
    assert "1102" in text and "601" in text and "127.0.0.1:40002" in text
    assert text.isascii()


def test_a_trace_with_a_broken_chunk_but_its_footer_is_damaged_not_truncated(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    path = tmp_path / "t.mcap"
    _write(path)
    with open(path, "rb") as raw:
        summary = make_reader(raw).get_summary()
    assert summary is not None    # written and closed: it has one
    chunk = summary.chunk_indexes[0]
    data = bytearray(path.read_bytes())
    data[chunk.chunk_start_offset + chunk.chunk_length - 8] ^= 0x01       # inside its records: CRC mismatch
    path.write_bytes(bytes(data))
    text = render_text(summarize(open_trace(path)))
    assert "file:        DAMAGED (a broken record in the data section; see problems)" in text
    assert "TRUNCATED" not in text


def test_info_main_prints_json_and_returns_0(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "t.mcap"
    _write(path)
    assert info_main(str(path), "json") == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["frames"]["request"]["total"] == 5
    assert out.err == ""


def test_info_main_prints_text(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "t.mcap"
    _write(path)
    assert info_main(str(path), "text") == 0
    assert "frames per command" in capsys.readouterr().out


@pytest.mark.parametrize("content", [b"", b"hello\n", b"\x89MCAP0\r\n"])
def test_info_main_refuses_bad_input_with_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes
) -> None:
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    assert info_main(str(path), "text") == 2
    out = capsys.readouterr()
    assert out.out == ""
    assert out.err.startswith("arcsmm: error: TRC-001") and out.err.count("\n") == 1
    assert "Traceback" not in out.err


def test_info_main_missing_file_and_bad_format(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert info_main(str(tmp_path / "missing.mcap"), "json") == 2
    assert capsys.readouterr().err.startswith("arcsmm: error: TRC-001: cannot read")
    path = tmp_path / "t.mcap"
    _write(path)
    assert info_main(str(path), "yaml") == 2
    assert "unknown format" in capsys.readouterr().err


def test_info_names_a_damaged_attachment_as_a_problem(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "t.mcap"
    _write(path)
    data = bytearray(path.read_bytes())
    data[data.index(b"-- program\n") + 4] ^= 0x01     # inside program.lua: its CRC no longer matches
    path.write_bytes(bytes(data))
    assert info_main(str(path), "json") == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["attachments"] == ["program.lua"]
    assert summary["problems"] == ["TRC-001: attachment program.lua: its data does not match its CRC (damaged); "
                                   "it is not used"]


@pytest.mark.parametrize("what", ["FIFO (named pipe)", "character device", "directory"])
def test_info_refuses_a_path_that_is_not_a_regular_file_without_blocking(tmp_path: Path, what: str) -> None:
    if what.startswith("FIFO"):
        path = tmp_path / "pipe.mcap"
        os.mkfifo(path)
    else:
        path = Path(os.devnull) if what == "character device" else tmp_path
    # A child with a timeout: opening a FIFO used to block until something wrote to it.
    proc = subprocess.run([sys.executable, "-m", "arcsmm", "info", str(path)], capture_output=True, text=True,
                          timeout=30)
    assert proc.returncode == 2 and proc.stdout == ""
    # Not a trace problem (no file of a trace's was read): no rule ID, and what to give instead.
    assert proc.stderr == f"arcsmm: error: {path} is a {what}, not a regular file: give an MCAP trace\n"


def test_info_shows_what_mcap_info_shows_beside_the_protocol(tmp_path: Path) -> None:
    """Start, end and duration as dates; per channel topic, schema, encoding, messages and rate;
    compression, chunks, attachments and metadata records (issue: info behind `mcap info`)."""
    path = tmp_path / "t.mcap"
    _write(path)
    summary = summarize(open_trace(path))
    data = to_json(summary)
    assert data["time_span"]["start"] == "2023-11-14T22:13:20.000Z"
    assert data["time_span"]["end"] == "2023-11-14T22:13:20.009Z"
    channels = {c["topic"]: c for c in data["channels"]}
    assert channels["/mm/robot_to_vision"] == {"topic": "/mm/robot_to_vision", "schema": "arcsmm.Frame",
                                               "schema_encoding": "jsonschema", "message_encoding": "json",
                                               "messages": 5, "rate_hz": pytest.approx(5 / 0.009000001)}
    assert channels["/mm/connection"]["messages"] == 3 and channels["/arcs/event"]["messages"] == 2
    assert sum(data["compression"].values()) == data["chunks"] >= 1
    assert data["metadata_records"] == ["arcsmm.trace"] and data["attachments"] == ["program.lua"]
    text = render_text(summary, width=90)
    for words in ("start:       2023-11-14T22:13:20.000Z", "duration:    0.009 s", "compression: ",
                  "| /mm/robot_to_vision | arcsmm.Frame", "json/jsonschema", "attachments: 1 (program.lua)"):
        assert words in text, words
    assert max(len(line) for line in text.splitlines()) <= 90


def test_the_text_connections_table_is_bounded_however_many_connections(tmp_path: Path) -> None:
    path = tmp_path / "many.mcap"
    writer = TraceWriter(path, METADATA)
    for conn in range(1, 301):
        writer.connection(conn, "open", f"127.0.0.1:{40000 + conn}", T0 + conn * 1000)
        writer.connection(conn, "close", f"127.0.0.1:{40000 + conn}", T0 + conn * 1000 + 500)
    writer.close()
    summary = summarize(open_trace(path))
    text = render_text(summary)
    assert "and 250 more (--format json lists every one)" in text
    assert len(to_json(summary)["connections"]) == 300


def test_a_simulated_run_starts_its_clock_at_the_wall_time_unless_told(tmp_path: Path, monkeypatch) -> None:
    import time

    from arcsmm.cli import main
    program = tmp_path / "p.lua"
    program.write_text("local _ENV = require('aubo').sched.select_robot(1)\ntextmsg('hi')\n", encoding="utf-8")
    monkeypatch.delenv("ARCSMM_EPOCH", raising=False)
    before = time.time_ns()
    assert main(["run", str(program), "-q", "--trace", str(tmp_path / "now.mcap")]) == 0
    start = summarize(open_trace(tmp_path / "now.mcap")).first_log_time
    assert start is not None   # the run wrote messages
    assert before - 1_000_000_000 <= start <= time.time_ns()
    assert main(["run", str(program), "-q", "--trace", str(tmp_path / "fixed.mcap"), "--epoch", "2026-01-02T03:04:05Z"]) == 0
    assert summarize(open_trace(tmp_path / "fixed.mcap")).first_log_time == 1767323045_000_000_000
    monkeypatch.setenv("ARCSMM_EPOCH", "1700000000000000000")
    assert main(["run", str(program), "-q", "--trace", str(tmp_path / "env.mcap")]) == 0
    assert summarize(open_trace(tmp_path / "env.mcap")).first_log_time == 1_700_000_000_000_000_000
