"""`arcsmm import-pcap`: captures the tests write themselves (tests/captures.py) become traces.

Split, retransmitted, overlapping and reordered segments, IPv4 and IPv6, every supported link type,
pcap in both byte orders and resolutions, pcapng, a capture starting mid-stream, FIN and RST, bad input.
"""
from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.conformance.capture.pcap_import import import_capture
from arcsmm.conformance.trace.reader import open_trace
from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord
from arcsmm.errors import BadInput

from ..support.captures import ACK, PSH, Conversation, pcap_file, pcapng_file

T0 = 1_700_000_000_000_000_000
MS = 1_000_000
REQ1 = b"101,1,0,0,0,0,0,0,0,0\r"
RSP1 = b"101,1102\r"
REQ2 = b"102,1\r"
RSP2 = b"102,1100,1,1,0,412.5,-80.0,95.0,180.0,0.0,90.0,0,-1\r"


def _timed(segments: list, conv: Conversation, link_type: int = 1, start: int = T0, step: int = MS,
           vlan: bool = False) -> list[tuple[int, bytes]]:
    return [(start + i * step, conv.packet(s, link_type, vlan)) for i, s in enumerate(segments)]


def _clean_conversation(conv: Conversation) -> list:
    return (conv.handshake() + conv.send(True, REQ1, pieces=3) + conv.send(False, RSP1)
            + conv.send(True, REQ2) + conv.send(False, RSP2, pieces=2) + conv.fin(True) + conv.fin(False))


def _import(tmp_path: Path, capture: bytes, **kwargs):
    out = tmp_path / "out.mcap"
    result = import_capture(capture, str(out), **kwargs)
    trace = open_trace(out)
    return result, trace, list(trace.records())


def _frames(records) -> list[tuple[int, str, bytes, bool]]:
    return [(r.conn, r.direction, r.data, r.partial) for r in records if isinstance(r, FrameRecord)]


def _events(records) -> list[tuple[int, str, str]]:
    return [(r.conn, r.event, r.peer) for r in records if isinstance(r, ConnectionRecord)]


def test_clean_conversation_split_segments_become_frames_with_capture_times(tmp_path: Path) -> None:
    conv = Conversation()
    packets = _timed(_clean_conversation(conv), conv)
    capture = pcap_file(packets)
    result, trace, records = _import(tmp_path, capture)
    assert _frames(records) == [(1, "request", REQ1, False), (1, "response", RSP1, False),
                                (1, "request", REQ2, False), (1, "response", RSP2, False)]
    assert _events(records) == [(1, "open", "192.0.2.10:43122"), (1, "close", "192.0.2.10:43122")]
    frames = [r for r in records if isinstance(r, FrameRecord)]
    # A frame's time is the time of the segment that completed it: REQ1's third piece is packet 6.
    assert frames[0].log_time == T0 + 5 * MS
    assert frames[3].log_time == T0 + 9 * MS
    assert [r.log_time for r in records if isinstance(r, ConnectionRecord)] == [T0, T0 + 11 * MS]
    assert trace.metadata.source == "pcap"
    assert trace.metadata.vision_endpoint == "192.0.2.20:50000"
    attachment = trace.attachment("capture.pcap")
    assert attachment is not None and attachment.data == capture
    assert result.warnings == []


def test_a_frame_longer_than_a_recording_keeps_is_its_head_marked_partial_as_record_keeps_it(tmp_path: Path) -> None:
    # 200 KB with no \r from the vision side: imported whole it made one chunk past what a reader
    # accepts (the trace then failed TRC-001); record keeps the first 64 KiB, marked, and so does this.
    conv = Conversation()
    segments = (conv.handshake() + conv.send(True, REQ1) + conv.send(False, b"A" * 200_000 + b"\r", pieces=150)
                + conv.send(True, REQ2) + conv.send(False, RSP2) + conv.fin(True) + conv.fin(False))
    _, trace, records = _import(tmp_path, pcap_file(_timed(segments, conv)))
    frames = _frames(records)
    assert frames[0] == (1, "request", REQ1, False) and frames[-2:] == [(1, "request", REQ2, False),
                                                                      (1, "response", RSP2, False)]
    assert frames[1][1:] == ("response", b"A" * 64 * 1024, True) and len(frames) == 4
    assert not trace.truncated and trace.problems == []


def test_retransmitted_overlapping_and_reordered_segments_are_reassembled(tmp_path: Path) -> None:
    conv = Conversation()
    head = conv.handshake()
    base = conv.client_seq
    pieces = conv.send(True, REQ1, pieces=3)  # three pieces of 8, 8, 6 bytes
    overlap = conv.raw(True, PSH | ACK, REQ1[4:12], base + 4)  # covers the end of 1 and start of 2
    response = conv.send(False, RSP1)
    tail = conv.fin(True) + conv.fin(False)
    # Capture order: piece 3 first, piece 1, piece 1 again (retransmission), the overlap, then 2.
    order = head + [pieces[2], pieces[0], pieces[0], overlap, pieces[1]] + response + tail
    packets = _timed(order, conv)
    result, _, records = _import(tmp_path, pcap_file(packets))
    assert _frames(records) == [(1, "request", REQ1, False), (1, "response", RSP1, False)]
    request = next(r for r in records if isinstance(r, FrameRecord))
    assert request.log_time == T0 + 7 * MS  # completed when piece 2 (the 8th packet) arrived
    assert result.warnings == []


@pytest.mark.parametrize("link_type,vlan", [(1, False), (1, True), (113, False), (276, False), (0, False),
                                            (101, False)])
@pytest.mark.parametrize("ipv6", [False, True])
def test_every_link_type_over_ipv4_and_ipv6(tmp_path: Path, link_type: int, vlan: bool, ipv6: bool) -> None:
    conv = Conversation(client="2001:db8::10", server="2001:db8::20") if ipv6 else Conversation()
    packets = _timed(_clean_conversation(conv), conv, link_type, vlan=vlan)
    _, trace, records = _import(tmp_path, pcap_file(packets, link_type))
    assert [f[2] for f in _frames(records)] == [REQ1, RSP1, REQ2, RSP2]
    if ipv6:
        assert trace.metadata.vision_endpoint == "[2001:db8::20]:50000"
        assert _events(records)[0][2] == "[2001:db8::10]:43122"


@pytest.mark.parametrize("big_endian", [False, True])
@pytest.mark.parametrize("nanoseconds", [False, True])
def test_classic_pcap_in_both_byte_orders_and_resolutions(tmp_path: Path, big_endian: bool,
                                                          nanoseconds: bool) -> None:
    conv = Conversation()
    packets = _timed(_clean_conversation(conv), conv, start=T0 + 123_456_789, step=1)
    _, _, records = _import(tmp_path, pcap_file(packets, big_endian=big_endian, nanoseconds=nanoseconds))
    first = next(r for r in records if isinstance(r, FrameRecord))
    expected = T0 + 123_456_789 + 5
    assert first.log_time == (expected if nanoseconds else expected // 1000 * 1000)


@pytest.mark.parametrize("big_endian", [False, True])
def test_pcapng_with_per_interface_link_types_and_resolutions(tmp_path: Path, big_endian: bool) -> None:
    """Two interfaces: Ethernet in µs (tsresol 6) and SLL2 in ns (tsresol 9), IPv6 on the second."""
    a = Conversation()
    b = Conversation(client="2001:db8::10", server="2001:db8::20", client_port=50999)
    seg_a, seg_b = _clean_conversation(a), _clean_conversation(b)
    packets = []
    for i in range(max(len(seg_a), len(seg_b))):  # interleaved in time
        if i < len(seg_a):
            packets.append((0, T0 + i * 2 * MS + 7_000, a.packet(seg_a[i], 1)))
        if i < len(seg_b):
            packets.append((1, T0 + i * 2 * MS + MS + 7, b.packet(seg_b[i], 276)))
    capture = pcapng_file(packets, [(1, 6), (276, 9)], big_endian=big_endian)
    _, trace, records = _import(tmp_path, capture)
    frames = _frames(records)
    assert [f[2] for f in frames if f[0] == 1] == [REQ1, RSP1, REQ2, RSP2]
    assert [f[2] for f in frames if f[0] == 2] == [REQ1, RSP1, REQ2, RSP2]
    times = {r.conn: r.log_time for r in records if isinstance(r, ConnectionRecord) and r.event == "open"}
    assert times == {1: T0 + 7_000, 2: T0 + MS + 7}
    assert trace.attachment("capture.pcap").media_type == "application/x-pcapng"


def test_pcapng_simple_packet_blocks_take_the_previous_time(tmp_path: Path) -> None:
    conv = Conversation()
    packets = [(0, 0, conv.packet(s)) for s in _clean_conversation(conv)]
    _, _, records = _import(tmp_path, pcapng_file(packets, [(1, 6)], simple=True))
    assert [f[2] for f in _frames(records)] == [REQ1, RSP1, REQ2, RSP2]


def test_capture_starting_mid_stream_keeps_what_it_saw_and_warns(tmp_path: Path) -> None:
    conv = Conversation()
    conv.handshake()  # not in the capture
    conv.send(True, REQ1)
    conv.send(False, RSP1)
    segments = conv.send(True, REQ2) + conv.send(False, RSP2, pieces=2) + conv.fin(True) + conv.fin(False)
    result, _, records = _import(tmp_path, pcap_file(_timed(segments, conv)))
    assert _frames(records) == [(1, "request", REQ2, False), (1, "response", RSP2, False)]
    assert [e[1] for e in _events(records)] == ["open", "close"]
    assert any("starts inside it" in w for w in result.warnings)


def test_rst_records_the_partial_frame_and_a_reset(tmp_path: Path) -> None:
    conv = Conversation()
    segments = conv.handshake() + conv.send(True, REQ1) + conv.send(False, RSP1) + conv.send(True, b"102,") \
        + conv.rst(True)
    _, _, records = _import(tmp_path, pcap_file(_timed(segments, conv)))
    assert _frames(records)[-1] == (1, "request", b"102,", True)
    assert [e[1] for e in _events(records)] == ["open", "reset"]


def test_sequence_numbers_wrapping_around_2_32(tmp_path: Path) -> None:
    conv = Conversation(client_seq=2**32 - 10, server_seq=2**32 - 3)
    segments = _clean_conversation(conv)
    _, _, records = _import(tmp_path, pcap_file(_timed(segments, conv)))
    assert [f[2] for f in _frames(records)] == [REQ1, RSP1, REQ2, RSP2]


def test_many_connections_other_ports_and_port_reuse(tmp_path: Path) -> None:
    a, b = Conversation(), Conversation(client_port=43200)
    noise = Conversation(client_port=40000, port=22)  # ssh: not ours
    seg_a, seg_b, seg_n = _clean_conversation(a), _clean_conversation(b), noise.handshake()
    mixed = [(a, s) for s in seg_a[:5]] + [(n, s) for n, s in zip([noise] * 3, seg_n)] \
        + [(b, s) for s in seg_b] + [(a, s) for s in seg_a[5:]]
    again = Conversation()  # same ports as `a`, after it closed: a new connection
    again.client_seq, again.server_seq = 90_000, 900_000
    mixed += [(again, s) for s in again.handshake() + again.send(True, b"901\r") + again.send(False, b"901,9100,1,1,1\r")]
    packets = [(T0 + i * MS, conv.packet(s)) for i, (conv, s) in enumerate(mixed)]
    _, _, records = _import(tmp_path, pcap_file(packets))
    frames = _frames(records)
    assert [f[2] for f in frames if f[0] == 1] == [REQ1, RSP1, REQ2, RSP2]
    assert [f[2] for f in frames if f[0] == 2] == [REQ1, RSP1, REQ2, RSP2]
    assert [f[2] for f in frames if f[0] == 3] == [b"901\r", b"901,9100,1,1,1\r"]
    assert {e[0] for e in _events(records)} == {1, 2, 3}


def test_vision_side_selected_by_port_option(tmp_path: Path) -> None:
    conv = Conversation(port=6000)
    capture = pcap_file(_timed(_clean_conversation(conv), conv))
    with pytest.raises(BadInput, match="no TCP connection on port 50000.*6000"):
        import_capture(capture, str(tmp_path / "x.mcap"))
    assert not (tmp_path / "x.mcap").exists()
    _, _, records = _import(tmp_path, capture, port=6000)
    assert [f[1] for f in _frames(records)] == ["request", "response"] * 2


@pytest.mark.parametrize("fmt", ["pcap", "pcapng"])
def test_truncated_last_packet_is_salvaged_with_a_warning(tmp_path: Path, fmt: str) -> None:
    conv = Conversation()
    segments = conv.handshake() + conv.send(True, REQ1) + conv.send(False, RSP1) + conv.send(True, REQ2)
    if fmt == "pcap":
        capture = pcap_file(_timed(segments, conv))[:-3]  # the file ends inside REQ2's packet
    else:
        whole = pcapng_file([(0, t, frame) for t, frame in _timed(segments, conv)], [(1, 6)])
        capture = whole[:-16 - 4 - 3]  # drop the trailing NRB (16), the EPB trailer (4) and 3 data bytes
    result, trace, records = _import(tmp_path, capture)
    assert _frames(records) == [(1, "request", REQ1, False), (1, "response", RSP1, False),
                                (1, "request", REQ2[:-3], True)]
    assert any("ends inside packet 6" in w for w in result.warnings), result.warnings
    assert any("still open" in w for w in result.warnings)


def test_a_cut_packet_whose_header_claims_less_than_was_kept_is_named_damaged(tmp_path: Path) -> None:
    conv = Conversation()
    segments = conv.handshake() + conv.send(True, REQ1) + conv.send(False, RSP1)
    # One more record: 100 bytes captured, an original length of 10 (damaged), and 60 bytes before the end.
    capture = pcap_file(_timed(segments, conv)) + struct.pack("<IIII", 1, 0, 100, 10) + b"\0" * 60
    result, _, _ = _import(tmp_path, capture)
    assert any("salvaged 60 byte(s) (its header says the packet had 10: the header is damaged)" in w
               for w in result.warnings), result.warnings


def test_capture_cut_inside_a_record_header_warns(tmp_path: Path) -> None:
    conv = Conversation()
    segments = conv.handshake() + conv.send(True, REQ1) + conv.send(False, RSP1)
    capture = pcap_file(_timed(segments, conv)) + b"\0" * 9  # 9 bytes of a 16-byte record header
    result, _, records = _import(tmp_path, capture)
    assert [f[2] for f in _frames(records)] == [REQ1, RSP1]
    assert any("inside the header of packet 6" in w for w in result.warnings)


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "arcsmm", "import-pcap", *args],
                          capture_output=True, text=True, timeout=60)


def test_cli_converts_and_refuses_bad_input_with_one_line_and_exit_2(tmp_path: Path) -> None:
    conv = Conversation()
    good = tmp_path / "good.pcapng"
    good.write_bytes(pcapng_file([(0, T0 + i, conv.packet(s)) for i, s in enumerate(_clean_conversation(conv))],
                                 [(1, 9)]))
    proc = _cli(str(good), "-o", str(tmp_path / "good.mcap"), "--profile", "2.1")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    assert open_trace(tmp_path / "good.mcap").metadata.interface_version == "2.1"

    cases = {
        "text.pcap": b"this is not a capture at all\n",
        "short.pcap": pcap_file([])[:20],
        "short.pcapng": good.read_bytes()[:10],
        "empty.pcap": b"",
    }
    for name, data in cases.items():
        path = tmp_path / name
        path.write_bytes(data)
        proc = _cli(str(path), "-o", str(tmp_path / "bad.mcap"))
        assert proc.returncode == 2, (name, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("arcsmm: error: "), (name, proc.stderr)
        assert "Traceback" not in proc.stderr
        assert not (tmp_path / "bad.mcap").exists()
    proc = _cli(str(tmp_path / "missing.pcap"), "-o", str(tmp_path / "bad.mcap"))
    assert proc.returncode == 2 and "not found" in proc.stderr


@settings(max_examples=200, deadline=None)
@given(data=st.binary(min_size=1, max_size=300), cuts=st.lists(st.integers(0, 300), max_size=12),
       isn=st.integers(0, 2**32 - 1), order=st.randoms(use_true_random=False), dups=st.integers(0, 4))
def test_any_segmentation_order_and_duplication_reassembles_the_stream(data, cuts, isn, order, dups) -> None:
    """Property: split a stream anywhere, shuffle, retransmit some pieces (also overlapping ones):
    the delivered bytes are the stream, exactly once, in order; the FIN closes it."""
    from arcsmm.conformance.capture.packets import ACK, FIN, SYN, Segment
    from arcsmm.conformance.capture.tcp_reassembly import Reassembler

    bounds = sorted({0, len(data), *[c for c in cuts if c < len(data)]})
    pieces = [(bounds[i], data[bounds[i]:bounds[i + 1]]) for i in range(len(bounds) - 1)]
    extra = [order.choice(pieces) for _ in range(dups)]
    if len(data) > 2:  # an overlapping retransmission across a piece boundary
        a = order.randrange(0, len(data) - 1)
        extra.append((a, data[a:order.randrange(a + 1, len(data) + 1)]))
    segments = pieces + extra
    order.shuffle(segments)

    def seg(seq: int, flags: int, payload: bytes = b"") -> Segment:
        return Segment("10.0.0.1", 40000, "10.0.0.2", 50000, seq % 2**32, 0, flags, payload)

    r = Reassembler(50000)
    events = r.feed(seg(isn, SYN), 0)
    for offset, payload in segments:
        events += r.feed(seg(isn + 1 + offset, ACK, payload), 1)
    events += r.feed(seg(isn + 1 + len(data), FIN | ACK), 2)
    delivered = b"".join(e.data for e in events if e.kind == "data")
    assert delivered == data
    assert [e.kind for e in events if e.kind != "data"] == ["open", "half_close"]


def _pcapng_block(order: str, block_type: int, body: bytes) -> bytes:
    body += b"\0" * (-len(body) % 4)
    return struct.pack(order + "II", block_type, len(body) + 12) + body + struct.pack(order + "I", len(body) + 12)


@pytest.mark.parametrize("name, mutate, words", [
    # Microsecond timestamps read as seconds: 1.7e15 s, which no trace can hold (it was struct.error).
    ("tsresol in seconds", lambda b: b.replace(b"\x09\x00\x01\x00\x06", b"\x09\x00\x01\x00\x00"),
     "past the year 2262"),
    ("negative tsoffset", "tsoffset", "negative if_tsoffset"),
    ("short packet block", "short_epb", "packet block of 16 bytes is too short"),
    ("short interface block", "short_idb", "interface description block of 16 bytes is too short"),
])
def test_a_malformed_pcapng_header_field_is_one_line_and_leaves_no_output(tmp_path: Path, name, mutate, words) -> None:
    conv = Conversation()
    capture = pcapng_file([(0, ts, frame) for ts, frame in _timed(_clean_conversation(conv), conv)], [(1, 6)])
    shb_end = struct.unpack("<I", capture[4:8])[0]
    if mutate == "tsoffset":
        idb = _pcapng_block("<", 1, struct.pack("<HHI", 1, 0, 0) + struct.pack("<HH", 14, 8)
                            + struct.pack("<q", -5) + struct.pack("<HH", 0, 0))
        capture = capture[:shb_end] + idb + capture[shb_end:]
    elif mutate == "short_epb":
        capture = capture[:shb_end] + _pcapng_block("<", 1, struct.pack("<HHI", 1, 0, 0)) \
            + _pcapng_block("<", 6, b"\0" * 4)
    elif mutate == "short_idb":
        capture = capture[:shb_end] + _pcapng_block("<", 1, b"\0" * 4)
    else:
        capture = mutate(capture)
    out = tmp_path / "out.mcap"
    with pytest.raises(BadInput, match=words):
        import_capture(capture, str(out))
    assert not out.exists()


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_any_damage_to_a_capture_header_is_a_refusal_or_a_trace_never_a_crash(tmp_path_factory, data) -> None:
    """Random bytes written over the headers (the section header, interface blocks, each packet
    block's fixed fields) of a pcapng or pcap: the import converts it or refuses it with a
    CaptureError, and a refusal leaves no output file."""
    conv = Conversation()
    timed = _timed(_clean_conversation(conv), conv)
    if data.draw(st.booleans(), label="pcapng"):
        capture = bytearray(pcapng_file([(0, ts, frame) for ts, frame in timed], [(1, data.draw(st.sampled_from([3, 6, 9, 0x80 | 10, 0x80 | 20]), label="tsresol"))]))
    else:
        capture = bytearray(pcap_file([(ts, frame) for ts, frame in timed]))
    for _ in range(data.draw(st.integers(1, 4), label="writes")):
        at = data.draw(st.integers(0, min(len(capture) - 1, 200)), label="offset")
        patch = data.draw(st.binary(min_size=1, max_size=8), label="bytes")
        capture[at:at + len(patch)] = patch
    out = tmp_path_factory.mktemp("fuzz") / "out.mcap"
    try:
        import_capture(bytes(capture), str(out))
    except BadInput:
        assert not out.exists()
    else:
        assert out.exists()
