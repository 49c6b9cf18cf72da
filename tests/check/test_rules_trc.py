"""TRC rules at their edges: the MCAP recording itself (docs/spec/rules.md TRC section,
docs/spec/trace-format.md).

Every case is a real MCAP file in pytest's tmp_path, checked through ``check_trace`` (what
``arcsmm check`` runs for one file); refusals go through ``arcsmm.cli.main(["check", ...])`` as the
CLI tests do. Most files are written here with the ``mcap`` library directly (:class:`Recording`),
so sequence numbers, log times and the ``cmd`` / ``status`` annotations are exactly the ones written
by hand below from trace-format.md; the truncation cases use the project's own writer
(``SyntheticTrace``), whose chunks are what a killed recorder leaves behind.

Expected findings are written here by hand from each rule's sentence, never produced by the
checker: the limit itself passes, one step past it fails, on both sides.
"""
from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Mapping

import pytest
from mcap.writer import Writer

from arcsmm import cli
from arcsmm.conformance.report.checking import check_trace
from arcsmm.conformance.trace.synthetic import SyntheticTrace

from ..support.rule_cases import ZEROS, START, poses

# --- the format, by hand from trace-format.md -----------------------------------------------------
T0 = 1_700_000_000_000_000_000
MS = 1_000_000
REQ, RESP, CONN, EVENT = "/mm/robot_to_vision", "/mm/vision_to_robot", "/mm/connection", "/arcs/event"
METADATA = {
    "format_version": "1", "interface_version": "2.2", "encoding": "ascii", "robot": "aubo-arcs",
    "euler": "sxyz", "max_per_reply": "20", "source": "synthetic", "clock": "simulated",
    "vision_endpoint": "127.0.0.1:50000",
}
# topic: (schema name, schema encoding, message encoding); None as the name: no schema (id 0).
CHANNELS = {
    REQ: ("arcsmm.Frame", "jsonschema", "json"),
    RESP: ("arcsmm.Frame", "jsonschema", "json"),
    CONN: ("arcsmm.Connection", "jsonschema", "json"),
}
WITH_EVENTS = {**CHANNELS, EVENT: ("arcsmm.ProgramEvent", "jsonschema", "json")}
SCHEMA_DATA = b'{"type": "object"}'
TRC_RULES = ("TRC-001", "TRC-002", "TRC-003", "TRC-004", "TRC-005")


class Recording:
    """Records of one trace, in file order, with explicit channel sequences and log times.

    By default each record is 1 ms after the previous one and takes its channel's next sequence
    number; ``t=`` / ``seq=`` override them (later defaults continue from the override)."""

    def __init__(self) -> None:
        self.records: list[tuple[str, bytes, int, int]] = []
        self.sequences: dict[str, int] = {}
        self.now = T0

    def add(self, topic: str, body: dict | bytes, *, t: int | None = None, seq: int | None = None) -> "Recording":
        self.now = self.now + MS if t is None else t
        self.sequences[topic] = self.sequences.get(topic, 0) + 1 if seq is None else seq
        data = body if isinstance(body, bytes) else json.dumps(body).encode("ascii")
        self.records.append((topic, data, self.now, self.sequences[topic]))
        return self

    def open(self, conn: int = 1, **kw) -> "Recording":
        return self.add(CONN, {"conn": conn, "event": "open", "peer": f"127.0.0.1:{40000 + conn}"}, **kw)

    def close(self, conn: int = 1, **kw) -> "Recording":
        return self.add(CONN, {"conn": conn, "event": "close", "peer": f"127.0.0.1:{40000 + conn}"}, **kw)

    def request(self, text: str, cmd: int | None, status: int | None = None, conn: int = 1, **kw) -> "Recording":
        return self.add(REQ, {"conn": conn, "text": text + "\r", "cmd": cmd, "status": status}, **kw)

    def response(self, text: str, cmd: int | None, status: int | None, conn: int = 1, **kw) -> "Recording":
        return self.add(RESP, {"conn": conn, "text": text + "\r", "cmd": cmd, "status": status}, **kw)

    def start(self, conn: int = 1, **kw) -> "Recording":
        """A Mech-Vision start of project 1 and its success, annotated by hand."""
        self.request(START[0], 101, None, conn, **kw)
        return self.response(START[1], 101, 1102, conn)

    def event(self, **kw) -> "Recording":
        body = {"conn": 1, "kind": "log", "name": "textmsg", "args": ["hello"], "result": None,
                "g_mm_status": None, "error": None}
        return self.add(EVENT, body, **kw)

    def write(self, path: Path, *, metadata: dict[str, str] | None = METADATA, metadata_name: str = "arcsmm.trace",
              channels: Mapping[str, tuple[str | None, str, str]] = CHANNELS) -> Path:
        with open(path, "wb") as f:
            writer = Writer(f)
            writer.start(library="tests/test_rules_trc")
            if metadata is not None:
                writer.add_metadata(metadata_name, metadata)
            schema_ids: dict[tuple[str, str], int] = {}
            channel_ids: dict[str, int] = {}
            for topic, (schema, schema_encoding, message_encoding) in channels.items():
                schema_id = 0
                if schema is not None:
                    key = (schema, schema_encoding)
                    if key not in schema_ids:
                        schema_ids[key] = writer.register_schema(schema, schema_encoding, SCHEMA_DATA)
                    schema_id = schema_ids[key]
                channel_ids[topic] = writer.register_channel(topic, message_encoding, schema_id)
            for topic, data, log_time, sequence in self.records:
                writer.add_message(channel_ids[topic], log_time=log_time, data=data, publish_time=log_time,
                                   sequence=sequence)
            writer.finish()
        return path


def clean() -> Recording:
    """One connection: a start and a one-point fetch that ends with all-sent 1, every annotation right."""
    rec = Recording().open().start()
    rec.request("102,1", 102, None)
    rec.response(f"102,1100,1,1,0,{poses(1)}", 102, 1100)
    return rec.close()


def checked(path: Path):
    return check_trace(path).run


def verdicts(path: Path, rule: str) -> list[str]:
    """The verdicts of ``rule``'s findings for the trace file, in order."""
    return [f.verdict for f in checked(path).findings if f.rule == rule]


def cli_check(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = cli.main(["check", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_refused(capsys: pytest.CaptureFixture[str], path: Path) -> str:
    """Refused input: exit 2, nothing on stdout, one line on stderr naming TRC-001."""
    code, out, err = cli_check(capsys, str(path))
    lines = err.strip().splitlines()
    assert (code, out) == (2, ""), (code, out, err)
    assert len(lines) == 1 and "TRC-001" in lines[0] and "Traceback" not in err, err
    return lines[0]


# ---------------------------------------------------------------------------------------- all TRC
def test_trc_001_to_005_a_good_trace_passes_every_trace_rule(tmp_path):
    run = checked(clean().write(tmp_path / "good.mcap"))
    assert run.findings == []
    assert {rule: run.rule_results.get(rule) for rule in TRC_RULES} == dict.fromkeys(TRC_RULES, "PASS")
    assert run.verdict == "PASS" and run.truncated is False and run.frames == 4


def test_trc_001_to_005_a_good_trace_of_the_projects_writer_passes(tmp_path):
    path = tmp_path / "synthetic.mcap"
    with SyntheticTrace(path, scene=None) as t:
        t.open()
        t.ask(*START)
        t.ask("102,1", f"102,1100,1,1,0,{poses(1)}")
        t.close()
    run = checked(path)
    assert run.findings == [] and run.verdict == "PASS"
    assert {rule: run.rule_results.get(rule) for rule in TRC_RULES} == dict.fromkeys(TRC_RULES, "PASS")


# ---------------------------------------------------------------------------------------- TRC-001
# "The file is a readable MCAP with the project's trace metadata, schemas and channels. A file that
# is not MCAP, or that lacks `arcsmm.trace`, is refused (exit 2, a one-line reason naming TRC-001); a
# missing schema or channel is a FAIL finding."
MAGIC = b"\x89MCAP0\r\n"


@pytest.mark.parametrize("content", [
    b"",                                        # empty
    b"hello, this is not MCAP\n" * 4,           # text
    MAGIC[:-1],                                 # the magic one byte short
    MAGIC,                                      # the magic alone
    MAGIC + b"\x01" * 64,                       # the magic, then garbage
    b"\x89MCAP1\r\n" + b"\x00" * 64,            # another magic
], ids=["empty", "text", "short-magic", "magic-only", "magic-then-garbage", "wrong-magic"])
def test_trc_001_a_file_that_is_not_mcap_is_refused(capsys, tmp_path, content):
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    assert_refused(capsys, path)


@pytest.mark.parametrize("metadata, name", [
    (None, "arcsmm.trace"),                     # no metadata record at all
    (METADATA, "arcsmm.Trace"),                 # the right values under another name
    (METADATA, "arcsmm"),
    ({"hello": "world"}, "other"),
], ids=["none", "other-case", "short-name", "foreign"])
def test_trc_001_an_mcap_without_arcsmm_trace_is_refused(capsys, tmp_path, metadata, name):
    path = clean().write(tmp_path / "foreign.mcap", metadata=metadata, metadata_name=name)
    assert "arcsmm.trace" in assert_refused(capsys, path)


def test_trc_001_an_mcap_cut_after_its_header_lacks_arcsmm_trace_and_is_refused(capsys, tmp_path):
    # Cut before the metadata record: no arcsmm.trace, so refused (not salvaged as TRUNCATED).
    whole = clean().write(tmp_path / "whole.mcap")
    data = whole.read_bytes()
    metadata_at = next(pos for opcode, pos, _ in top_level_records(data) if opcode == METADATA_OPCODE)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:metadata_at])
    assert_refused(capsys, cut)


# The project's trace metadata: trace-format.md gives max_per_reply as "the server's batch limit,
# 1–30" (rules.md IDX-001: "the trace metadata may declare 1–30"). The checker refuses a record that
# is not the project's metadata as it refuses a missing one; that is the reading followed here
# (a checker cannot be configured from a batch limit outside the range).
@pytest.mark.parametrize("value, accepted", [
    ("1", True), ("30", True), ("20", True),
    ("0", False), ("31", False), ("", False), ("twenty", False),
])
def test_trc_001_the_metadata_batch_limit(capsys, tmp_path, value, accepted):
    path = clean().write(tmp_path / "limit.mcap", metadata={**METADATA, "max_per_reply": value})
    if accepted:
        code, out, err = cli_check(capsys, str(path))
        assert (code, err) == (0, ""), err
        assert verdicts(path, "TRC-001") == []
    else:
        assert_refused(capsys, path)


@pytest.mark.parametrize("key", ["format_version", "source", "vision_endpoint"])
def test_trc_001_metadata_that_lacks_a_key_is_refused(capsys, tmp_path, key):
    metadata = {k: v for k, v in METADATA.items() if k != key}
    assert_refused(capsys, clean().write(tmp_path / "lacking.mcap", metadata=metadata))


def test_trc_001_metadata_with_a_key_a_later_revision_may_add_is_accepted(tmp_path):
    path = clean().write(tmp_path / "extra.mcap", metadata={**METADATA, "operator": "someone"})
    assert verdicts(path, "TRC-001") == []


@pytest.mark.parametrize("missing", [REQ, RESP, CONN])
def test_trc_001_a_missing_required_channel_is_a_fail_finding(tmp_path, missing):
    channels = {topic: spec for topic, spec in CHANNELS.items() if topic != missing}
    # A conversation that needs no message on the missing channel.
    rec = Recording().start() if missing == CONN else Recording().open().close()
    path = rec.write(tmp_path / "missing.mcap", channels=channels)
    run = checked(path)
    trc = [f for f in run.findings if f.rule == "TRC-001"]
    assert [(f.verdict, f.channel, f.side) for f in trc] == [("FAIL", missing, "trace")]
    assert run.verdict == "FAIL"


def test_trc_001_no_channel_at_all_is_one_finding_per_required_channel(tmp_path):
    path = Recording().write(tmp_path / "bare.mcap", channels={})
    run = checked(path)
    assert sorted((f.verdict, f.channel) for f in run.findings if f.rule == "TRC-001") == [
        ("FAIL", CONN), ("FAIL", REQ), ("FAIL", RESP)]


def test_trc_001_the_optional_program_event_channel_may_be_absent_or_present(tmp_path):
    assert verdicts(clean().write(tmp_path / "without.mcap"), "TRC-001") == []
    rec = clean()
    rec.event()
    assert verdicts(rec.write(tmp_path / "with.mcap", channels=WITH_EVENTS), "TRC-001") == []


# trace-format.md: "All use message encoding `json` and a `jsonschema` schema registered under the
# given name." Each way a channel's schema can be missing or not the project's.
@pytest.mark.parametrize("topic, spec, expected", [
    (REQ, ("arcsmm.Frame", "jsonschema", "json"), []),                  # as the format says
    (REQ, (None, "", "json"), ["FAIL"]),                                # no schema
    (RESP, (None, "", "json"), ["FAIL"]),
    (CONN, (None, "", "json"), ["FAIL"]),
    (CONN, ("arcsmm.Frame", "jsonschema", "json"), ["FAIL"]),           # another channel's schema
    (REQ, ("arcsmm.Connection", "jsonschema", "json"), ["FAIL"]),
    (REQ, ("arcsmm.frame", "jsonschema", "json"), ["FAIL"]),            # the name in another case
    (RESP, ("arcsmm.Frame", "protobuf", "json"), ["FAIL"]),             # not a jsonschema schema
    (RESP, ("arcsmm.Frame", "jsonschema", "cbor"), ["FAIL"]),           # not json messages
], ids=["right", "req-none", "resp-none", "conn-none", "conn-frame", "req-connection", "req-lowercase",
        "protobuf", "cbor"])
def test_trc_001_a_required_channels_schema(tmp_path, topic, spec, expected):
    path = clean().write(tmp_path / "schema.mcap", channels={**CHANNELS, topic: spec})
    found = [f for f in checked(path).findings if f.rule == "TRC-001"]
    assert [f.verdict for f in found] == expected
    assert all(f.channel == topic for f in found)


@pytest.mark.parametrize("spec, expected", [
    (("arcsmm.ProgramEvent", "jsonschema", "json"), []),
    ((None, "", "json"), ["FAIL"]),
    (("arcsmm.Frame", "jsonschema", "json"), ["FAIL"]),
])
def test_trc_001_the_program_event_channels_schema_when_present(tmp_path, spec, expected):
    rec = clean()
    rec.event()
    path = rec.write(tmp_path / "events.mcap", channels={**CHANNELS, EVENT: spec})
    assert verdicts(path, "TRC-001") == expected


def test_trc_001_a_foreign_topic_is_not_judged(tmp_path):
    # trace-format.md: the checker reads the /mm/* and /arcs/event channels and ignores the others.
    rec = clean()
    rec.add("/camera/info", b"\x00\x01 not json")
    path = rec.write(tmp_path / "foreign-topic.mcap", channels={**CHANNELS, "/camera/info": (None, "", "cdr")})
    run = checked(path)
    assert run.findings == [] and run.verdict == "PASS"


# A message on a project channel that is not its schema's object is not the project's trace either:
# reported under TRC-001 (the reading the checker follows; the message itself is skipped).
@pytest.mark.parametrize("body, expected", [
    ({"conn": 1, "text": "901\r", "cmd": 901, "status": None}, []),
    ({"conn": 1, "cmd": 901, "status": None}, ["FAIL"]),                    # neither text nor b64
    ({"conn": 0, "text": "901\r", "cmd": 901, "status": None}, ["FAIL"]),   # conn is 1-based
    ({"conn": 1, "text": "901\r", "cmd": "901", "status": None}, ["FAIL"]),  # cmd not an integer
    (b"[1, 2, 3]", ["FAIL"]),                                               # not an object
    (b"{not json", ["FAIL"]),
], ids=["right", "no-text", "conn-0", "cmd-string", "array", "not-json"])
def test_trc_001_a_malformed_frame_message(tmp_path, body, expected):
    rec = Recording().open()
    rec.add(REQ, body)
    path = rec.write(tmp_path / "malformed.mcap")
    assert verdicts(path, "TRC-001") == expected


# ---------------------------------------------------------------------------------------- TRC-002
# "Per-channel sequence numbers increase by 1 (a gap means lost frames)." trace-format.md:
# "`sequence`: per channel, starting at 1, increasing by 1".
@pytest.mark.parametrize("sequences, expected", [
    ([1, 2, 3], []),                            # n, n+1
    ([1, 3], ["FAIL"]),                         # n, n+2: one frame lost
    ([1, 2, 1000], ["FAIL"]),                   # many lost
    ([1, 1], ["FAIL"]),                         # repeated
    ([1, 2, 2, 3], ["FAIL"]),                   # repeated, then on from the repeat
    ([1, 3, 2], ["FAIL", "FAIL"]),              # a gap, then going back
    ([1, 3, 4, 5], ["FAIL"]),                   # after a gap it goes on by 1: one finding
    ([2, 3], ["FAIL"]),                         # not starting at 1: the first frame lost
    ([0, 1], ["FAIL"]),                         # starting at 0
], ids=["consecutive", "gap-of-2", "big-gap", "repeat", "repeat-then-on", "gap-then-back",
        "gap-then-on", "starts-at-2", "starts-at-0"])
def test_trc_002_request_sequences(tmp_path, sequences, expected):
    rec = Recording().open()
    for seq in sequences:
        rec.request("901", 901, None, seq=seq)
        rec.response("901,9100", 901, 9100)
    path = rec.close().write(tmp_path / "seq.mcap")
    assert verdicts(path, "TRC-002") == expected


@pytest.mark.parametrize("sequences, expected", [
    ([1, 2], []), ([1, 3], ["FAIL"]), ([1, 1], ["FAIL"]), ([2, 3], ["FAIL"]),
])
def test_trc_002_response_sequences(tmp_path, sequences, expected):
    rec = Recording().open()
    for seq in sequences:
        rec.request("901", 901, None)
        rec.response("901,9100", 901, 9100, seq=seq)
    path = rec.close().write(tmp_path / "seq.mcap")
    assert verdicts(path, "TRC-002") == expected


@pytest.mark.parametrize("close_seq, expected", [(2, []), (3, ["FAIL"]), (1, ["FAIL"])])
def test_trc_002_connection_channel_sequences(tmp_path, close_seq, expected):
    rec = Recording().open().start().close(seq=close_seq)
    assert verdicts(rec.write(tmp_path / "seq.mcap"), "TRC-002") == expected


@pytest.mark.parametrize("second, expected", [(2, []), (3, ["FAIL"]), (1, ["FAIL"])])
def test_trc_002_program_event_channel_sequences(tmp_path, second, expected):
    rec = clean()
    rec.event(seq=1)
    rec.event(seq=second)
    assert verdicts(rec.write(tmp_path / "seq.mcap", channels=WITH_EVENTS), "TRC-002") == expected


def test_trc_002_each_channel_counts_on_its_own(tmp_path):
    # Requests 1, 2, responses 1, 2, connection events 1, 2, interleaved in file order: no gap.
    rec = Recording().open().start()
    rec.request("901", 901, None)
    rec.response("901,9100", 901, 9100)
    rec.close()
    assert [seq for topic, _, _, seq in rec.records] == [1, 1, 1, 2, 2, 2]
    assert verdicts(rec.write(tmp_path / "seq.mcap"), "TRC-002") == []


def test_trc_002_one_counter_shared_by_all_channels_leaves_gaps(tmp_path):
    # One counter shared by all channels (1..6 in file order) leaves gaps on every channel.
    rec = Recording()
    rec.open(seq=1)
    rec.request(START[0], 101, None, seq=2)
    rec.response(START[1], 101, 1102, seq=3)
    path = rec.write(tmp_path / "global.mcap")
    assert verdicts(path, "TRC-002") == ["FAIL", "FAIL"]       # the request's 2 and the response's 3


@pytest.mark.parametrize("conn2_first, expected", [
    (3, []),                                    # the channel's numbering goes on across connections
    (1, ["FAIL"]),                              # numbered per connection: a repeated sequence
])
def test_trc_002_sequences_are_per_channel_not_per_connection(tmp_path, conn2_first, expected):
    rec = Recording().open(1).open(2)
    rec.request("901", 901, None, conn=1)
    rec.request("901", 901, None, conn=1)
    rec.request("901", 901, None, conn=2, seq=conn2_first)
    rec.response("901,9100", 901, 9100, conn=1)
    rec.response("901,9100", 901, 9100, conn=1)
    rec.response("901,9100", 901, 9100, conn=2)
    rec.close(1).close(2)
    assert verdicts(rec.write(tmp_path / "conns.mcap"), "TRC-002") == expected


# ---------------------------------------------------------------------------------------- TRC-003
# "The recording is complete (footer present). A truncated file is salvaged in file order; its
# findings up to the cut are reported, conditions judgeable only at the end of a recording (an
# unanswered last request, an unfinished fetch or 701 loop, open connections) are not, and the
# run's verdict is `TRUNCATED`."
CHUNK_OPCODE, MESSAGE_INDEX_OPCODE, DATA_END_OPCODE, FOOTER_OPCODE, METADATA_OPCODE = 0x06, 0x07, 0x0F, 0x02, 0x0C


def top_level_records(data: bytes) -> list[tuple[int, int, int]]:
    """(opcode, offset, length of the body) of every top-level MCAP record after the leading magic."""
    out, pos = [], len(MAGIC)
    while pos + 9 <= len(data) - len(MAGIC):
        opcode, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        out.append((opcode, pos, length))
        pos += 9 + length
    return out


def four_chunks(path: Path) -> Path:
    """The project's writer, one chunk per step:
    1. open, 101, 101's reply       2. 102, its reply (all-sent 1)
    3. a new 101                    4. its reply, close"""
    with SyntheticTrace(path, scene=None) as t:
        t.open()
        t.ask(*START)
        t.writer.flush()
        t.ask("102,1", f"102,1100,1,1,0,{poses(1)}")
        t.writer.flush()
        t.request(START[0])
        t.writer.flush()
        t.response(START[1])
        t.close()
    return path


def cut_points(data: bytes) -> dict[str, int]:
    records = top_level_records(data)
    chunks = [(pos, length) for opcode, pos, length in records if opcode == CHUNK_OPCODE]
    indexes = [(pos, length) for opcode, pos, length in records if opcode == MESSAGE_INDEX_OPCODE]
    data_end = next(pos for opcode, pos, _ in records if opcode == DATA_END_OPCODE)
    footer = len(data) - len(MAGIC) - (9 + 20)
    assert len(chunks) == 4 and data[footer] == FOOTER_OPCODE
    (c1, n1), (c2, n2), (c3, n3), (c4, n4) = chunks
    first_index = min(pos for pos, _ in indexes if pos > c1)
    return {
        "before-chunk-1": c1,
        "inside-chunk-1": c1 + 9 + n1 // 2,
        "after-chunk-1": c1 + 9 + n1,
        "inside-chunk-1-index": first_index + 9 + 3,
        "inside-chunk-2": c2 + 9 + n2 // 2,
        "chunk-2-header-only": c2 + 9,
        "after-chunk-3": c3 + 9 + n3,
        "inside-chunk-4": c4 + 9 + n4 // 2,
        "one-byte-into-chunk-4": c4 + 1,
        "at-data-end": data_end,
        "inside-summary": (data_end + footer) // 2,
        "before-footer": footer,
        "inside-footer": footer + 9 + 10,
        "without-closing-magic": len(data) - len(MAGIC),
        "one-byte-short": len(data) - 1,
    }


# Frames kept up to each cut, counted by hand from four_chunks' chunks (2, 2, 1, 1 frames): a chunk
# cut anywhere is lost whole; everything from the summary on repeats what the data section holds.
@pytest.mark.parametrize("where, frames", [
    ("before-chunk-1", 0), ("inside-chunk-1", 0),
    ("after-chunk-1", 2), ("inside-chunk-1-index", 2), ("chunk-2-header-only", 2), ("inside-chunk-2", 2),
    ("after-chunk-3", 5), ("one-byte-into-chunk-4", 5), ("inside-chunk-4", 5),
    ("at-data-end", 6), ("inside-summary", 6), ("before-footer", 6),
    # trace-format.md: "If the footer or summary is missing or broken" the file is salvaged as
    # truncated; an MCAP file ends with the footer and the closing magic, so a footer cut in half
    # or a file without its closing magic is not complete either.
    ("inside-footer", 6), ("without-closing-magic", 6), ("one-byte-short", 6),
])
def test_trc_003_a_file_cut_before_its_end_is_truncated(capsys, tmp_path, where, frames):
    whole = four_chunks(tmp_path / "whole.mcap")
    data = whole.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:cut_points(data)[where]])
    run = checked(cut)
    # The last request unanswered at the cut (after-chunk-3, inside-chunk-4), the connection left
    # open, the channels not declared yet (before/inside chunk 1): judgeable only at the end, not
    # reported. TRC-003's own finding is the one finding.
    assert [(f.rule, f.verdict, f.side) for f in run.findings] == [("TRC-003", "TRUNCATED", "trace")]
    assert run.verdict == "TRUNCATED" and run.truncated is True and run.frames == frames
    assert run.rule_results["TRC-003"] == "TRUNCATED"
    # Exit status: TRUNCATED alone is 0, a failure with --strict; refused it is not.
    assert cli_check(capsys, str(cut))[0] == 0
    assert cli_check(capsys, str(cut), "--strict")[0] == 1


def test_trc_003_the_whole_file_is_complete(tmp_path):
    run = checked(four_chunks(tmp_path / "whole.mcap"))
    assert run.findings == [] and run.verdict == "PASS" and run.truncated is False and run.frames == 6
    assert run.rule_results["TRC-003"] == "PASS"


def violations(path: Path) -> Path:
    """1. a fetch of project 1 before its 101 (SEQ-001)   2. a clean cycle of project 1
    3. a fetch of project 2 before its 101 (SEQ-001), close"""
    with SyntheticTrace(path, scene=None) as t:
        t.open()
        t.ask("102,1", "102,1020")
        t.writer.flush()
        t.ask(*START)
        t.ask("102,1", f"102,1100,1,1,0,{poses(1)}")
        t.writer.flush()
        t.ask("102,2", "102,1020")
        t.close()
    return path


@pytest.mark.parametrize("where, expected", [
    (None, [("SEQ-001", "FAIL"), ("SEQ-001", "FAIL")]),                          # complete
    ("inside-chunk-3", [("SEQ-001", "FAIL"), ("TRC-003", "TRUNCATED")]),        # the second lost
    ("inside-chunk-2", [("SEQ-001", "FAIL"), ("TRC-003", "TRUNCATED")]),
    ("inside-chunk-1", [("TRC-003", "TRUNCATED")]),                              # both lost
])
def test_trc_003_findings_up_to_the_cut_are_kept(tmp_path, where, expected):
    whole = violations(tmp_path / "whole.mcap")
    data = whole.read_bytes()
    chunks = [(pos, n) for opcode, pos, n in top_level_records(data) if opcode == CHUNK_OPCODE]
    assert len(chunks) == 3
    path = whole
    if where is not None:
        pos, n = chunks[int(where[-1]) - 1]
        path = tmp_path / "cut.mcap"
        path.write_bytes(data[:pos + 9 + n // 2])
    run = checked(path)
    assert [(f.rule, f.verdict) for f in run.findings] == expected
    # A run takes the first that applies: ERROR > FAIL > TRUNCATED > NON_STRICT > PASS.
    assert run.verdict == ("FAIL" if ("SEQ-001", "FAIL") in expected else "TRUNCATED")
    assert run.truncated is (where is not None)


def test_trc_003_a_truncated_run_outranks_a_non_strict_finding(capsys, tmp_path):
    whole = tmp_path / "whole.mcap"
    with SyntheticTrace(whole, scene=None) as t:
        t.open()
        t.request(START[0])
        t.rewind_next(1)                        # the reply 1 ns before its request: TRC-004
        t.response(START[1])
        t.writer.flush()
        t.ask("102,1", f"102,1100,1,1,0,{poses(1)}")
        t.close()
    data = whole.read_bytes()
    pos, n = [(p, n) for opcode, p, n in top_level_records(data) if opcode == CHUNK_OPCODE][-1]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:pos + 9 + n // 2])
    assert checked(whole).verdict == "NON_STRICT"
    run = checked(cut)
    assert [(f.rule, f.verdict) for f in run.findings] == [("TRC-004", "NON_STRICT"), ("TRC-003", "TRUNCATED")]
    assert run.verdict == "TRUNCATED"
    assert cli_check(capsys, str(cut))[0] == 0 and cli_check(capsys, str(cut), "--strict")[0] == 1


CALIBRATE = (f"701,0,{ZEROS},{ZEROS}", f"701,7101,0,{ZEROS},{ZEROS}")   # calibState 0: go on


# Each condition the sentence names as judgeable only at the end: reported when the complete trace
# ends with it, not when the file is cut after it.
@pytest.mark.parametrize("rule, script, at_end", [
    ("FRM-003", lambda t: (t.ask(*START), t.request("102,1")), ["FAIL"]),                 # last request unanswered
    ("SEQ-004", lambda t: (t.ask(*START), t.ask("102,1", f"102,1100,0,1,0,{poses(1)}")), ["NON_STRICT"]),  # fetch
    ("SEQ-011", lambda t: t.ask(*CALIBRATE), ["FAIL"]),                                   # 701 loop unfinished
], ids=["unanswered-request", "unfinished-fetch", "unfinished-701-loop"])
def test_trc_003_end_of_recording_conditions_only_in_a_complete_trace(tmp_path, rule, script, at_end):
    whole = tmp_path / "whole.mcap"
    with SyntheticTrace(whole, scene=None) as t:
        t.open()                               # connection 1 is left open
        script(t)
        t.writer.flush()
        t.open()                               # a last chunk to cut: connection 2 opens and closes
        t.close()
    data = whole.read_bytes()
    pos, n = [(p, n) for opcode, p, n in top_level_records(data) if opcode == CHUNK_OPCODE][-1]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:pos + 9 + n // 2])
    assert verdicts(whole, rule) == at_end
    assert verdicts(whole, "TRC-003") == []
    run = checked(cut)
    assert [(f.rule, f.verdict) for f in run.findings] == [("TRC-003", "TRUNCATED")]
    assert run.verdict == "TRUNCATED"


# ---------------------------------------------------------------------------------------- TRC-004
# "Log times do not go backwards within a connection." (SHOULD: NON_STRICT) trace-format.md: "log
# times may tie".
def two_exchanges(times: list[int], conns: list[int] | None = None) -> Recording:
    """open 1, open 2, then 101 / reply / 102 / reply at T0 + times[i], on conns[i] (default 1)."""
    conns = conns or [1, 1, 1, 1]
    rec = Recording().open(1, t=T0).open(2, t=T0)
    rec.request(START[0], 101, None, conn=conns[0], t=T0 + times[0])
    rec.response(START[1], 101, 1102, conn=conns[1], t=T0 + times[1])
    rec.request("102,1", 102, None, conn=conns[2], t=T0 + times[2])
    rec.response(f"102,1100,1,1,0,{poses(1)}", 102, 1100, conn=conns[3], t=T0 + times[3])
    return rec.close(1, t=T0 + max(times)).close(2, t=T0 + max(times))


@pytest.mark.parametrize("times, expected", [
    ([1, 2, 3, 4], []),                         # increasing
    ([5, 5, 5, 5], []),                         # all equal: ties are fine
    ([5, 5, 6, 6], []),
    ([5, 4, 6, 7], ["NON_STRICT"]),             # a reply 1 ns before its request
    ([5, 6, 5, 7], ["NON_STRICT"]),             # a request 1 ns before the previous reply
    ([5, 6, 7, 6], ["NON_STRICT"]),             # the last frame 1 ns back
    ([10 * MS, 1, 10 * MS, 10 * MS], ["NON_STRICT"]),   # far back: still one finding
], ids=["increasing", "all-equal", "pairs-equal", "reply-back-1ns", "request-back-1ns", "last-back-1ns", "far-back"])
def test_trc_004_within_one_connection(tmp_path, times, expected):
    path = two_exchanges(times).write(tmp_path / "times.mcap")
    assert verdicts(path, "TRC-004") == expected


@pytest.mark.parametrize("times, conns, expected", [
    ([5, 6, 4, 5], [1, 1, 2, 2], []),           # connection 2 starts 2 ns before connection 1's last frame
    ([5, 6, 5, 4], [1, 1, 2, 2], ["NON_STRICT"]),   # ... but goes back within itself
    ([6, 5, 6, 5], [1, 2, 1, 2], []),           # going back and forth between two connections
    ([6, 5, 7, 4], [1, 2, 1, 2], ["NON_STRICT"]),   # connection 2: 5 then 4
], ids=["across", "across-then-within", "interleaved", "interleaved-within"])
def test_trc_004_across_connections(tmp_path, times, conns, expected):
    # Each connection carries one request and one reply of its own (a fetch on connection 2 after
    # the start on connection 1 is fine: the state belongs to the vision system).
    if conns == [1, 2, 1, 2]:
        rec = Recording().open(1, t=T0).open(2, t=T0)
        rec.request(START[0], 101, None, conn=1, t=T0 + times[0])
        rec.request("901", 901, None, conn=2, t=T0 + times[1])
        rec.response(START[1], 101, 1102, conn=1, t=T0 + times[2])
        rec.response("901,9100", 901, 9100, conn=2, t=T0 + times[3])
        rec.close(1, t=T0 + 10).close(2, t=T0 + 10)
    else:
        rec = two_exchanges(times, conns)
    assert verdicts(rec.write(tmp_path / "times.mcap"), "TRC-004") == expected


@pytest.mark.parametrize("open_at, close_at, expected", [
    (0, 3, []), (1, 3, []),                     # the open before or tied with the first frame
    (2, 3, ["NON_STRICT"]),                     # the open 1 ns after the first frame
    (0, 2, []),                                 # the close tied with the last frame
    (0, 1, ["NON_STRICT"]),                     # the close 1 ns before the last frame
], ids=["open-before", "open-tied", "open-after", "close-tied", "close-before"])
def test_trc_004_connection_events_belong_to_their_connection(tmp_path, open_at, close_at, expected):
    rec = Recording().open(1, t=T0 + open_at)
    rec.request(START[0], 101, None, t=T0 + 1)
    rec.response(START[1], 101, 1102, t=T0 + 2)
    rec.close(1, t=T0 + close_at)
    assert verdicts(rec.write(tmp_path / "times.mcap"), "TRC-004") == expected


def test_trc_004_a_non_strict_trace_exits_0_and_1_with_strict(capsys, tmp_path):
    path = two_exchanges([5, 4, 6, 7]).write(tmp_path / "times.mcap")
    run = checked(path)
    assert [(f.rule, f.verdict, f.side) for f in run.findings] == [("TRC-004", "NON_STRICT", "trace")]
    assert run.verdict == "NON_STRICT"
    assert cli_check(capsys, str(path))[0] == 0
    assert cli_check(capsys, str(path), "--strict")[0] == 1


# ---------------------------------------------------------------------------------------- TRC-005
# "A frame's `cmd` / `status` annotations agree with its `text` parsed as §1 allows (`null` where
# the text has none, and `status` always `null` for 601 responses)." trace-format.md: "`cmd` /
# `status`: integers parsed from the frame ..., `null` where the frame has none"; its example is a
# request: {"text": "101,1,0,0,0,0,0,0,0,0\r", "cmd": 101, "status": null}. A request has no status
# field (protocol.md §4): its status is null.
REQUEST_CASES = [
    (START[0], 101, None, []),
    ("101,1,0,0,0,0,0,0,0,0", 101, None, []),           # trace-format.md's example
    (START[0], 102, None, ["FAIL"]),                    # the command code + 1
    (START[0], 100, None, ["FAIL"]),                    # - 1
    (START[0], None, None, ["FAIL"]),                   # null where the text has one
    (START[0], 101, 1, ["FAIL"]),                       # a request's second field is no status
    (START[0], 101, 0, ["FAIL"]),
    ("901", 901, None, []),                             # one field
    ("901", 901, 0, ["FAIL"]),
    ("601", 601, None, []),
    ("601,1", 601, None, []),                           # extra fields of a 601 request: still no status
    ("601,1", 601, 1, ["FAIL"]),
    (" 102 ,1", 102, None, []),                         # §1: optional spaces around fields
    (" 102 ,1", None, None, ["FAIL"]),
    ("+102,1", 102, None, []),                          # §1: a leading +
    ("abc,1", None, None, []),                          # no integer command code: null
    ("abc,1", 0, None, ["FAIL"]),                       # (0 is the server's echo, not the text's)
    ("102.0,1", None, None, []),                        # §1: integers carry no decimal point
    ("102.0,1", 102, None, ["FAIL"]),
    ("1e2,1", None, None, []),                          # ... nor an exponent
    ("1e2,1", 100, None, ["FAIL"]),
]


@pytest.mark.parametrize("text, cmd, status, expected", REQUEST_CASES)
def test_trc_005_request_annotations(tmp_path, text, cmd, status, expected):
    rec = Recording().open()
    rec.request(text, cmd, status)
    rec.response("0,3002", 0, 3002)
    path = rec.close().write(tmp_path / "annotations.mcap")
    assert verdicts(path, "TRC-005") == expected


RESPONSE_CASES = [
    # request (annotated right), response text, cmd, status, expected
    (("901", 901), "901,9100", 901, 9100, []),
    (("901", 901), "901,9100", 901, None, ["FAIL"]),            # null where the text has a status
    (("901", 901), "901,9100", None, 9100, ["FAIL"]),           # null where the text has a command
    (("901", 901), "901,9100", 901, 9101, ["FAIL"]),            # the status + 1
    (("901", 901), "901,9100", 901, 9099, ["FAIL"]),            # - 1
    (("901", 901), "901,9100", 902, 9100, ["FAIL"]),            # the command + 1
    ((START[0], 101), "101,1102", 101, 1102, []),
    ((START[0], 101), "101,1102", 101, 1100, ["FAIL"]),
    ((START[0], 101), "101,1011", 101, 1011, []),               # an error response
    ((START[0], 101), "101,1011", 101, 1102, ["FAIL"]),
    (("102,1", 102), f"102,1100,1,1,0,{poses(1)}", 102, 1100, []),   # a batch: only the first two fields
    (("102,1", 102), f"102,1100,1,1,0,{poses(1)}", 102, 1, ["FAIL"]),
    (("102,1", 102), "102", 102, None, []),                     # one field: no status
    (("102,1", 102), "102", 102, 0, ["FAIL"]),
    (("102,1", 102), "102,abc", 102, None, []),                 # the second field not an integer
    (("102,1", 102), "102,1100.0", 102, None, []),
    (("102,1", 102), "102,1100.0", 102, 1100, ["FAIL"]),
    (("102,1", 102), " 102 , 1100 ,1,1,0," + poses(1), 102, 1100, []),   # §1: spaces around fields
    (("abc", None), "0,3002", 0, 3002, []),                     # the echo 0 is a command field
    (("abc", None), "0,3002", None, 3002, ["FAIL"]),
    (("abc", None), "0,3002", None, None, ["FAIL"]),
    # 601: its second field is a message, not a status: status always null.
    (("601", 601), "601,0", 601, None, []),
    (("601", 601), "601,0", 601, 0, ["FAIL"]),
    (("601", 601), "601,5", 601, None, []),
    (("601", 601), "601,5", 601, 5, ["FAIL"]),
    (("601", 601), "601,5", None, None, ["FAIL"]),              # the command is there
    (("601", 601), "601,5", 602, None, ["FAIL"]),
]


@pytest.mark.parametrize("request_, text, cmd, status, expected", RESPONSE_CASES)
def test_trc_005_response_annotations(tmp_path, request_, text, cmd, status, expected):
    rec = Recording().open()
    rec.request(request_[0], request_[1], None)
    rec.response(text, cmd, status)
    path = rec.close().write(tmp_path / "annotations.mcap")
    assert verdicts(path, "TRC-005") == expected


# The server's answer to garbage without an integer command field would have no command code; a
# frame without one has no status either (status_annotation's reading: without a command code the
# frame cannot be told from a 601, whose second field is no status). Defensible: "`null` where the
# text has none" — the text has no command, and so no command's status.
@pytest.mark.parametrize("cmd, status, expected", [(None, None, []), (None, 3002, ["FAIL"])])
def test_trc_005_a_response_without_a_command_code(tmp_path, cmd, status, expected):
    rec = Recording().open()
    rec.request("abc", None, None)
    rec.response("abc,3002", cmd, status)
    path = rec.close().write(tmp_path / "annotations.mcap")
    assert verdicts(path, "TRC-005") == expected


# trace-format.md: "A frame whose bytes are not ASCII is stored as `"b64": "<base64>"` instead of
# `text`." It has no text, so (null where the text has none) no annotations.
@pytest.mark.parametrize("cmd, status, expected", [(None, None, []), (101, None, ["FAIL"])])
def test_trc_005_a_frame_that_is_not_ascii(tmp_path, cmd, status, expected):
    rec = Recording().open()
    # b"101,1\xe9\r" in base64, by hand: 0x31 0x30 0x31 0x2c 0x31 0xe9 0x0d
    rec.add(REQ, {"conn": 1, "b64": "MTAxLDHpDQ==", "cmd": cmd, "status": status})
    rec.response("101,3002", 101, 3002)
    path = rec.close().write(tmp_path / "annotations.mcap")
    assert verdicts(path, "TRC-005") == expected


def test_trc_005_one_finding_per_disagreeing_frame_and_the_text_is_what_is_judged(tmp_path):
    # "Readers re-parse `text`; a disagreement is TRC-005": the wrong annotations make two TRC-005
    # findings and nothing else — the conversation itself (a start answered with success) is clean.
    rec = Recording().open()
    rec.request(START[0], 102, None)
    rec.response(START[1], 101, 1011)
    rec.request("102,1", 102, None)
    rec.response(f"102,1100,1,1,0,{poses(1)}", 102, 1100)
    run = checked(rec.close().write(tmp_path / "annotations.mcap"))
    assert [(f.rule, f.verdict, f.side, f.channel, f.sequence) for f in run.findings] == [
        ("TRC-005", "FAIL", "trace", REQ, 1), ("TRC-005", "FAIL", "trace", RESP, 1)]
    assert run.verdict == "FAIL"
