"""A TCP capture (pcap / pcapng) -> a trace (trace-format.md, source ``pcap``).

Reads packets (pcap_file), decodes TCP (packets), reassembles each stream (tcp_reassembly),
splits each direction at ``\\r`` losing no byte (protocol/framing.py) and writes frames with capture
timestamps, plus the original capture as ``capture.pcap``. It judges no protocol rule.
"""
from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from typing import Callable

from ..protocol.framing import MAX_RECORDED_FRAME, FrameSplitter
from .packets import SUPPORTED_LINK_TYPES, decode
from .pcap_file import CaptureError, capture_format, read_packets
from ..net.server import format_address
from .tcp_reassembly import Reassembler, StreamEvent
from ..trace.format import ATTACHMENT_CAPTURE, ATTACHMENT_MEDIA_TYPES, TraceMetadata
from ..trace.writer import TraceWriter, create_trace

log = logging.getLogger("arcsmm.import_pcap")

MEDIA_TYPES = {"pcap": ATTACHMENT_MEDIA_TYPES[ATTACHMENT_CAPTURE], "pcapng": "application/x-pcapng"}
DEFAULT_PORT = 50000


@dataclass
class ImportResult:
    connections: int = 0
    frames: int = 0
    packets: int = 0
    warnings: list[str] = field(default_factory=list)


class _TraceBuilder:
    """Turns reassembly events into trace records; opens the writer at the first connection,
    when the vision system's address (the metadata's endpoint) is known."""

    def __init__(self, output: str, profile: str, max_per_reply: int, warn: Callable[[str], None]) -> None:
        self.output = output
        self.profile = profile
        self.max_per_reply = max_per_reply
        self.warn = warn
        self.writer: TraceWriter | None = None
        self.splitters: dict[tuple[int, bool], FrameSplitter] = {}
        self.peers: dict[int, str] = {}
        self.result = ImportResult()

    def handle(self, event: StreamEvent) -> None:
        if event.kind == "open":
            self._open(event)
            return
        writer = self.writer
        assert writer is not None
        conn = event.conn
        if event.kind == "data":
            direction = "request" if event.to_server else "response"
            for frame in self.splitters[(conn, bool(event.to_server))].feed(event.data):
                writer.frame(conn, direction, frame, event.ts_ns)
                self.result.frames += 1
        elif event.kind == "half_close":
            self._partial(conn, bool(event.to_server), event.ts_ns)
        else:  # close, reset, end
            self._partial(conn, True, event.ts_ns)
            self._partial(conn, False, event.ts_ns)
            if event.lost:
                self.warn(f"connection {conn}: {event.lost} byte(s) after a gap the capture never filled "
                          "were left out")
            if event.kind == "end":
                self.warn(f"connection {conn}: still open when the capture ends")
            else:
                writer.connection(conn, event.kind, self.peers[conn], event.ts_ns)

    def _open(self, event: StreamEvent) -> None:
        key = event.key
        if self.writer is None:
            meta = TraceMetadata(source="pcap", vision_endpoint=format_address(key.server, key.server_port),
                                 interface_version=self.profile, max_per_reply=str(self.max_per_reply))
            self.writer = create_trace(self.output, meta)
        peer = format_address(key.client, key.client_port)
        self.peers[event.conn] = peer
        self.splitters[(event.conn, True)] = FrameSplitter(MAX_RECORDED_FRAME)     # as record keeps them
        self.splitters[(event.conn, False)] = FrameSplitter(MAX_RECORDED_FRAME)
        self.writer.connection(event.conn, "open", peer, event.ts_ns)
        self.result.connections += 1
        if event.mid_stream:
            self.warn(f"connection {event.conn} ({peer}): the capture starts inside it (no SYN); "
                      "its first frames may be cut")

    def _partial(self, conn: int, to_server: bool, ts_ns: int) -> None:
        pending = self.splitters[(conn, to_server)].take_pending()
        if pending:
            assert self.writer is not None
            self.writer.frame(conn, "request" if to_server else "response", pending, ts_ns, partial=True)
            self.result.frames += 1


def import_capture(capture: bytes, output: str, *, port: int = DEFAULT_PORT, profile: str = "2.2",
                   max_per_reply: int = 20, warn: Callable[[str], None] | None = None) -> ImportResult:
    """Convert one capture held in memory; raises :class:`CaptureError` for input that cannot be converted."""
    warnings: list[str] = []

    def note(text: str) -> None:
        warnings.append(text)
        if warn is not None:
            warn(text)

    kind = capture_format(capture)
    builder = _TraceBuilder(output, profile, max_per_reply, note)
    reassembler = Reassembler(port)
    first_ts: int | None = None
    snapped = fragments = 0
    unsupported: set[int] = set()
    try:
        for index, packet in enumerate(read_packets(capture), start=1):
            builder.result.packets = index
            if packet.cut and not packet.data:
                note(f"the capture ends inside the header of packet {index}: nothing to salvage")
            elif packet.cut:
                kept, claimed = len(packet.data), packet.original_length
                note(f"the capture ends inside packet {index}: salvaged {kept} of {claimed} byte(s)" if kept <= claimed
                     else f"the capture ends inside packet {index}: salvaged {kept} byte(s) (its header says the "
                          f"packet had {claimed}: the header is damaged)")
            elif len(packet.data) < packet.original_length:
                snapped += 1
            if not packet.data:
                continue
            if first_ts is None:
                first_ts = packet.ts_ns
            if packet.link_type not in SUPPORTED_LINK_TYPES:
                unsupported.add(packet.link_type)
                continue
            segment = decode(packet.link_type, packet.data)
            if segment is None:
                continue
            if segment.fragment:
                fragments += 1
                continue
            for event in reassembler.feed(segment, packet.ts_ns):
                builder.handle(event)
        for event in reassembler.finish():
            builder.handle(event)
    except BaseException:
        _discard(builder, output)
        raise
    if builder.writer is None:
        seen = ", ".join(str(p) for p in sorted(reassembler.other_ports)[:12]) or "none"
        extra = f"; unsupported link type(s) {sorted(unsupported)}" if unsupported else ""
        raise CaptureError(f"no TCP connection on port {port} in the capture (TCP ports seen: {seen}){extra}")
    if snapped:
        note(f"{snapped} packet(s) were cut by the capture's snap length; their missing bytes are gaps")
    if fragments:
        note(f"{fragments} IP fragment(s) skipped (fragment reassembly is not supported)")
    if reassembler.duplicate_segments:
        log.info("%d retransmitted or duplicate segment(s) dropped", reassembler.duplicate_segments)
    builder.writer.attach(ATTACHMENT_CAPTURE, MEDIA_TYPES[kind], capture, first_ts or 0)
    builder.writer.close()
    builder.result.warnings = warnings
    return builder.result


def _discard(builder: _TraceBuilder, output: str) -> None:
    if builder.writer is not None:
        builder.writer.close()
        try:
            os.remove(output)
        except OSError:
            pass
