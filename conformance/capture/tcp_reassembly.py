"""TCP stream reassembly for captures: segments in capture order -> ordered byte events per connection.

By sequence number relative to the SYN (or to the first segment seen, for a capture that starts
mid-stream): duplicates and retransmissions are dropped, overlaps trimmed, out-of-order segments
held until the gap fills; FIN and RST become close/reset events. Sans-IO, no protocol knowledge.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .packets import ACK, Segment

_MOD = 1 << 32


def _signed_diff(a: int, b: int) -> int:
    """a - b in sequence space (RFC 1982 style): negative when a is before b."""
    d = (a - b) % _MOD
    return d - _MOD if d >= 1 << 31 else d


@dataclass(frozen=True)
class StreamKey:
    client: str
    client_port: int
    server: str
    server_port: int


@dataclass(frozen=True, slots=True)
class StreamEvent:
    """``open`` / ``data`` / ``half_close`` / ``close`` / ``reset`` / ``end`` (capture ended first)."""
    kind: str
    conn: int
    key: StreamKey
    ts_ns: int
    to_server: bool | None = None   # for data / half_close: client -> server?
    data: bytes = b""
    mid_stream: bool = False        # open: no SYN seen, the capture started inside the connection
    lost: int = 0                   # close/reset/end: bytes held behind a gap that never filled


@dataclass
class _Half:
    """One direction of one connection."""
    next_seq: int | None = None     # absolute sequence number of the next byte to deliver
    delivered: int = 0
    held: dict[int, bytes] = field(default_factory=dict)  # relative offset -> bytes, out of order
    # The lowest offset held (None: nothing held). Behind a gap, nothing is delivered until a
    # segment at or before ``delivered`` arrives: this says so without sorting what is held, which
    # made a capture that lost one packet quadratic (100,000 segments behind it: 33 s).
    lowest: int | None = None
    fin_at: int | None = None       # relative offset of the FIN
    finished: bool = False

    def held_bytes(self) -> int:
        return sum(len(b) for offset, b in self.held.items() if offset + len(b) > self.delivered)


@dataclass
class _Connection:
    conn: int
    key: StreamKey
    halves: dict[bool, _Half] = field(default_factory=lambda: {True: _Half(), False: _Half()})
    done: bool = False
    last_ts: int = 0


class Reassembler:
    """Feed segments in capture order; the side on ``server_port`` is the server."""

    def __init__(self, server_port: int) -> None:
        self.server_port = server_port
        self._live: dict[StreamKey, _Connection] = {}
        self._next_conn = 1
        self.duplicate_segments = 0
        self.other_ports: set[int] = set()

    def orient(self, segment: Segment) -> tuple[StreamKey, bool] | None:
        """(stream key, whether the segment goes client -> server), or None when off ``server_port``."""
        if segment.dport == self.server_port:
            return StreamKey(segment.src, segment.sport, segment.dst, segment.dport), True
        if segment.sport == self.server_port:
            return StreamKey(segment.dst, segment.dport, segment.src, segment.sport), False
        self.other_ports.update((segment.sport, segment.dport))
        return None

    def feed(self, segment: Segment, ts_ns: int) -> list[StreamEvent]:
        oriented = self.orient(segment)
        if oriented is None:
            return []
        key, to_server = oriented
        events: list[StreamEvent] = []
        state = self._live.get(key)
        if state is None or state.done:
            if state is not None and not (segment.syn and not segment.flags & ACK):
                return []  # stragglers after a close or reset; only a fresh SYN reuses the ports
            state = _Connection(self._next_conn, key)
            self._next_conn += 1
            self._live[key] = state
            events.append(StreamEvent("open", state.conn, key, ts_ns, mid_stream=not segment.syn))
        state.last_ts = max(state.last_ts, ts_ns)
        if segment.rst:
            state.done = True
            events.append(StreamEvent("reset", state.conn, key, ts_ns, lost=self._lost(state)))
            return events
        half = state.halves[to_server]
        data_seq = segment.seq
        if segment.syn:
            data_seq = (segment.seq + 1) % _MOD  # the SYN takes one sequence number
            if half.delivered == 0 and not half.held:
                half.next_seq = data_seq
        if half.next_seq is None:
            half.next_seq = data_seq  # mid-stream: the first byte we see is where this direction starts
        offset = half.delivered + _signed_diff(data_seq, half.next_seq)
        payload = segment.payload
        if payload:
            if offset + len(payload) <= half.delivered:
                self.duplicate_segments += 1  # a retransmission of what was delivered already
            else:
                held = half.held.get(offset)
                if held is None or len(held) < len(payload):
                    half.held[offset] = payload
                    if half.lowest is None or offset < half.lowest:
                        half.lowest = offset
        if segment.fin and half.fin_at is None:
            half.fin_at = offset + len(payload)
        events.extend(self._deliver(state, to_server, ts_ns))
        return events

    def _deliver(self, state: _Connection, to_server: bool, ts_ns: int) -> list[StreamEvent]:
        half = state.halves[to_server]
        out = bytearray()
        if half.lowest is not None and half.lowest <= half.delivered:
            for offset in sorted(half.held):     # ascending: each piece can only extend what is delivered
                if offset > half.delivered:
                    break  # a gap: wait for the segment that fills it
                # Trim the overlap with delivered bytes (a wholly covered segment gives nothing).
                piece = half.held.pop(offset)[half.delivered - offset:]
                out += piece
                half.delivered += len(piece)
            half.lowest = min(half.held) if half.held else None
        events: list[StreamEvent] = []
        if out:
            assert half.next_seq is not None
            half.next_seq = (half.next_seq + len(out)) % _MOD
            events.append(StreamEvent("data", state.conn, state.key, ts_ns, to_server, bytes(out)))
        if half.fin_at is not None and not half.finished and half.delivered >= half.fin_at:
            half.finished = True
            events.append(StreamEvent("half_close", state.conn, state.key, ts_ns, to_server))
            if all(h.finished for h in state.halves.values()):
                state.done = True
                events.append(StreamEvent("close", state.conn, state.key, ts_ns, lost=self._lost(state)))
        return events

    @staticmethod
    def _lost(state: _Connection) -> int:
        return sum(h.held_bytes() for h in state.halves.values())

    def finish(self) -> list[StreamEvent]:
        """``end`` for every connection the capture left open (one FIN only, or none)."""
        events = []
        for state in sorted(self._live.values(), key=lambda s: s.conn):
            if not state.done:
                state.done = True
                events.append(StreamEvent("end", state.conn, state.key, state.last_ts, lost=self._lost(state)))
        return events
