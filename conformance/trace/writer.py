"""Write one trace (spec/trace-format.md) as an MCAP file, durably: a killed writer loses < 1 s.

Thread-safe; callers pass log times (from their clock) and bytes exactly as seen on the wire.
It does not parse protocol semantics (the codec annotates cmd/status) and never reads files.
"""
from __future__ import annotations

import base64
import contextlib
import io
import json
from json.encoder import encode_basestring_ascii  # the C encoder json.dumps uses for a str
import os
import struct
import threading
import time
from typing import IO, Any, Callable, Mapping

from mcap.writer import CompressionType, Writer

from arcsmm import __version__
from arcsmm.errors import BadInput
from arcsmm.input_files import kind_of
from arcsmm.output_files import is_special

from ..protocol.codec import frame_annotation
from ..protocol.framing import Overlong
from .format import (
    ATTACHMENT_MEDIA_TYPES,
    CHANNEL_BY_TOPIC,
    CHANNELS,
    CONNECTION_EVENTS,
    DIRECTION_TOPIC,
    LIBRARY_PREFIX,
    MESSAGE_ENCODING,
    METADATA_NAME,
    PROFILE,
    PROGRAM_EVENT_ERRORS,
    PROGRAM_EVENT_KINDS,
    SCHEMA_ENCODING,
    TOPIC_CONNECTION,
    TOPIC_FINDING,
    TOPIC_PROGRAM_EVENT,
    VIEW_TOPICS,
    TraceMetadata,
    schema_bytes,
)
from .views import log_message

LIBRARY = f"{LIBRARY_PREFIX}{__version__}"

# Durability rests on mcap's public ``Writer.flush()`` (finish the open chunk, write it, flush the
# stream). Older mcap releases lack it; fail at import with a clear reason rather than silently
# keeping a whole chunk in memory. tests/trace/test_trace_writer.py pins the behaviour we rely on.
if not callable(getattr(Writer, "flush", None)):  # pragma: no cover - depends on the installed mcap
    raise ImportError("arcsmm traces need mcap with Writer.flush() (mcap >= 1.6)")

# Flush at least this often on writes. Half the spec's one second, so that "frames older than
# 1 s survive a SIGKILL" holds even when the next write comes late or the 1 s timer jitters.
DEFAULT_FLUSH_INTERVAL_S = 0.5
# Chunks also close when this big (uncompressed), which bounds the writer's memory on bursts.
DEFAULT_CHUNK_SIZE = 256 * 1024

# Frame messages remembered (all but their conn): of frames up to 2 KiB (a reply of 20 points is
# ~1.3 KiB), at most 1024 (past it the memo starts again): under ~5 MiB whatever the peers send.
FRAME_MEMO_BYTES = 2048
FRAME_MEMO_LIMIT = 1024

# A Message record's bytes besides its data (opcode, length, channel, sequence, two times).
MESSAGE_RECORD_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8
# Messages wait (in order, numbered) at most this many, or this many bytes, before they are put
# into the open chunk together; a flush (timer, attachment, close) puts them in first.
PENDING_MESSAGES = 64
PENDING_BYTES = 64 * 1024

Annotator = Callable[[bytes, str], "tuple[int | None, int | None]"]


class TraceUnwritable(BadInput):
    """A trace cannot be created or written where asked: bad input, one line (exit 2)."""


class TraceWriterClosed(RuntimeError):
    """A write after :meth:`TraceWriter.close`."""


class TraceWriteFailed(OSError):
    """A write after one that failed (a full disk): the writer writes nothing more to the file, so
    that the chunks before the failure stay readable (a later chunk after a cut one would make the
    rest unreadable) and no index of unwritten messages grows in memory."""


class TraceWriter:
    """One MCAP trace: header, ``arcsmm.trace`` metadata, then chunks of messages, then summary.

    Every message lands in a chunk. A chunk is closed and handed to the OS (``write(2)``) by
    :meth:`flush`, by any write when ``flush_interval_s`` passed since the last flush, before an
    attachment, and when it outgrows ``chunk_size``. A connection close or reset does not flush by
    itself: flushes are coalesced (trace-format.md), so a thousand short connections in a second make
    a couple of chunks, not a thousand (the writer keeps every chunk's index in memory for the
    summary). The caller's timer (:meth:`flush` every 0.5 s, or ``auto_flush``) writes the close.
    """

    def __init__(
        self,
        output: str | os.PathLike[str] | IO[bytes],
        metadata: TraceMetadata,
        *,
        flush_interval_s: float = DEFAULT_FLUSH_INTERVAL_S,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compress: bool = True,
        fsync: bool = False,
        monotonic: Callable[[], float] = time.monotonic,
        annotate: Annotator | None = None,
        auto_flush: bool = False,
    ) -> None:
        """``fsync`` also survives power loss (a SIGKILL needs only the write); ``monotonic`` is the
        real-time source of the flush rule, injectable for tests; ``annotate`` replaces the codec;
        ``auto_flush`` starts a daemon thread that flushes every ``flush_interval_s``, for callers
        that have no timer of their own (the write rule alone cannot flush a trace gone quiet)."""
        self._wrapped = False
        if isinstance(output, (str, os.PathLike)):
            self._stream: IO[bytes] = open(output, "wb")
            self._owns_stream = True
        else:
            self._owns_stream = False
            if isinstance(output, io.RawIOBase):
                # Wrap it ourselves (mcap would, out of our reach) so close() can flush the buffer.
                self._stream = io.BufferedWriter(output)
                self._wrapped = True
            else:
                self._stream = output
        self._lock = threading.Lock()
        self._flush_interval_s = flush_interval_s
        self._fsync = fsync
        self._monotonic = monotonic
        self._annotate = annotate or frame_annotation
        self._frame_tails: dict[tuple[bytes, str, bool], bytes] = {}
        self._closed = False
        self.failure: OSError | None = None   # the first write that failed; nothing is written after it
        self._unflushed = 0   # bytes of messages in the open chunk (uncompressed)
        # Messages taken (numbered, in order) but not yet in the open chunk: added in batches of up
        # to PENDING_MESSAGES / PENDING_BYTES, and always before a flush, an attachment or the end.
        self._pending: list[tuple[int, int, bytes, int]] = []
        self._pending_bytes = 0
        self._sequences: dict[int, int] = {}
        self._channel_ids: dict[str, int] = {}
        self._schema_ids: dict[str, int] = {}
        self.metadata = metadata
        self._writer = Writer(
            self._stream,
            chunk_size=chunk_size,
            compression=CompressionType.ZSTD if compress else CompressionType.NONE,
        )
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._add_message = message_adder(self._writer, self._position)
        # Right after the header and before any message: a file cut short still carries it.
        self._writer.add_metadata(METADATA_NAME, metadata.to_dict())
        for spec in CHANNELS:
            if spec.required:
                self._channel_id(spec.topic)
        # Header and metadata reach the OS now; schemas/channels wait in the first chunk.
        self._flush_locked()
        self._stop = threading.Event()
        self._flusher: threading.Thread | None = None
        if auto_flush:
            self._flusher = threading.Thread(target=self._flush_loop, name="trace-flush", daemon=True)
            self._flusher.start()

    # --- context manager ---------------------------------------------------------------------

    def __enter__(self) -> "TraceWriter":
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    # --- messages ----------------------------------------------------------------------------

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False,
              annotation: tuple[int | None, int | None] | None = None) -> int:
        """Record one frame (``data`` exactly as on the wire, with its ``\\r`` unless partial).

        ``annotation`` stores this ``(cmd, status)`` instead of the annotator's: a copy keeps its
        source's annotations, right or wrong (TRC-005), and a test can write a wrong one.
        Returns the message's sequence number on its channel."""
        overlong = isinstance(data, Overlong)      # a recorder's cut: partial, and marked so
        if overlong:
            partial = True
        if annotation is None and type(data) is bytes and type(conn) is int and conn > 0:
            # The codec's annotation is a pure function of the frame, and a robot repeats its
            # requests, a server its answers: everything after "conn" is remembered per frame.
            tail = self._frame_tails.get((data, direction, partial))
            if tail is not None:
                return self._write_payload(DIRECTION_TOPIC[direction], b'{"conn":%d,' % conn + tail, log_time_ns)
        topic = DIRECTION_TOPIC.get(direction)
        if topic is None:
            raise ValueError(f"direction must be 'request' or 'response', got {direction!r}")
        _check_conn(conn)
        if type(data) is not bytes:
            data = bytes(data)
        if overlong:
            tail = frame_payload_tail(data, partial, *self._annotation(data, direction), overlong=True)
        elif annotation is None and self._annotate is frame_annotation and len(data) <= FRAME_MEMO_BYTES:
            tail = frame_payload_tail(data, partial, *self._annotation(data, direction))
            if len(self._frame_tails) >= FRAME_MEMO_LIMIT:
                self._frame_tails.clear()
            self._frame_tails[(data, direction, partial)] = tail
        else:
            cmd, status = annotation if annotation is not None else self._annotation(data, direction)
            tail = frame_payload_tail(data, partial, cmd, status)
        return self._write_payload(topic, b'{"conn":%d,' % conn + tail, log_time_ns)

    def _annotation(self, data: bytes, direction: str) -> "tuple[int | None, int | None]":
        try:
            return self._annotate(data, direction)
        except Exception:  # noqa: BLE001 - a recorder never drops a frame over its annotation;
            return None, None  # TRC-005 reports the disagreement when the trace is checked

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> int:
        """Record a connection opened, closed or reset. Like any write, it flushes only when
        ``flush_interval_s`` passed since the last flush (coalesced; the timer does the rest)."""
        _check_conn(conn)
        if event not in CONNECTION_EVENTS:
            raise ValueError(f"connection event must be one of {CONNECTION_EVENTS}, got {event!r}")
        return self._write(TOPIC_CONNECTION, {"conn": conn, "event": event, "peer": str(peer)}, log_time_ns)

    def program_event(self, event: Mapping[str, Any], log_time_ns: int) -> int:
        """Record a robot program event (``conn``, ``kind``, ``name`` required; see trace-format.md)."""
        for key in ("conn", "kind", "name"):
            if key not in event:
                raise ValueError(f"program event lacks {key!r}")
        if event["conn"] is not None:
            _check_conn(event["conn"])
        if event["kind"] not in PROGRAM_EVENT_KINDS:
            raise ValueError(f"program event kind must be one of {PROGRAM_EVENT_KINDS}, got {event['kind']!r}")
        if event.get("error") not in (None, *PROGRAM_EVENT_ERRORS):
            raise ValueError(f"program event error must be one of {PROGRAM_EVENT_ERRORS} or None")
        message = {
            "conn": event["conn"],
            "kind": event["kind"],
            "name": str(event["name"]),
            "args": list(event.get("args", [])),
            "result": event.get("result"),
            "g_mm_status": event.get("g_mm_status"),
            "error": event.get("error"),
        }
        return self._write(TOPIC_PROGRAM_EVENT, message, log_time_ns)

    def finding(
        self,
        message: str,
        log_time_ns: int,
        *,
        level: int | str = "WARNING",
        name: str = "arcsmm",
        file: str = "",
        line: int = 0,
    ) -> int:
        """Record a conformance finding as a ``foxglove.Log`` (for ``check --annotate``)."""
        log = log_message(message, log_time_ns, level=level, name=name, file=file, line=line)
        return self._write(TOPIC_FINDING, log, log_time_ns)

    def view(self, topic: str, message: Mapping[str, Any], log_time_ns: int) -> int:
        """Record a message on a viewing channel (``/arcs/log``, ``/arcs/tcp_pose``,
        ``/mm/targets``: Foxglove's schemas, built by conformance/trace/views.py)."""
        if topic not in VIEW_TOPICS:
            raise ValueError(f"view topic must be one of {VIEW_TOPICS}, got {topic!r}")
        return self._write(topic, message, log_time_ns)

    def attach(self, name: str, media_type: str | None, data: bytes, log_time_ns: int) -> None:
        """Add an attachment (``scene.json``, ``program.lua``, ``capture.pcap``, ...).

        ``media_type`` None takes the spec's type for a known name. The open chunk is written
        first so that file order stays causal order."""
        if media_type is None:
            media_type = ATTACHMENT_MEDIA_TYPES.get(name, "application/octet-stream")
        with self._lock:
            self._check_open()
            self._writing(self._attach_locked, name, media_type, bytes(data), int(log_time_ns))

    def _attach_locked(self, name: str, media_type: str, data: bytes, log_time_ns: int) -> None:
        self._add_pending()
        self._writer.flush()
        self._writer.add_attachment(create_time=log_time_ns, log_time=log_time_ns, name=name, media_type=media_type,
                                    data=data)
        self._flush_locked()

    # --- durability --------------------------------------------------------------------------

    def flush(self) -> None:
        """End the open chunk (if it holds a message) and hand everything to the OS.

        Cheap when nothing is pending, so a 1 s timer may call it unconditionally."""
        with self._lock:
            if not self._closed and self.failure is None:
                self._writing(self._flush_locked)

    def flush_if_due(self) -> bool:
        """Flush when ``flush_interval_s`` passed since the last flush; True when it flushed."""
        with self._lock:
            if self._closed or self.failure is not None or self._monotonic() - self._last_flush < self._flush_interval_s:
                return False
            self._writing(self._flush_locked)
            return True

    def close(self) -> None:
        """Write the last chunk, the summary and the footer; close the file if we opened it."""
        self._stop.set()
        if self._flusher is not None and self._flusher is not threading.current_thread():
            self._flusher.join()
        with self._lock:
            if self._closed:
                return
            self._closed = True
            if self.failure is not None:
                # Nothing more: the file ends after its last whole chunk (or within the cut one),
                # which a reader salvages as a truncated trace.
                with contextlib.suppress(OSError, ValueError):
                    if self._owns_stream:
                        self._stream.close()
                return
            try:
                self._writing(self._add_pending)
                self._writing(self._writer.finish)
                self._writing(self._stream.flush)
                if self._fsync:
                    _fsync(self._stream)
            finally:
                if self._owns_stream:
                    with contextlib.suppress(OSError, ValueError):   # the failure above is the one to report
                        self._stream.close()
                elif self._wrapped and self.failure is None:
                    self._stream.detach()  # type: ignore[attr-defined]  # leave the caller's raw file open

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def size(self) -> int:
        """About how big the file is: the bytes handed to the output, plus the open chunk's messages
        uncompressed (an overestimate by at most ``chunk_size``). The stream's part is 0 for an
        output that cannot tell its position."""
        with self._lock:
            return self._position() + self._unflushed + self._pending_bytes

    def _position(self) -> int:
        try:
            return self._stream.tell()
        except (OSError, ValueError, AttributeError):
            return 0

    # --- internals ---------------------------------------------------------------------------

    def _flush_loop(self) -> None:
        while not self._stop.wait(self._flush_interval_s):
            self.flush()

    def _write(self, topic: str, message: Mapping[str, Any], log_time_ns: int) -> int:
        return self._write_payload(topic, json.dumps(message, separators=(",", ":"), ensure_ascii=True).encode("ascii"),
                                   log_time_ns)

    def _write_payload(self, topic: str, payload: bytes, log_time_ns: int) -> int:
        if type(log_time_ns) is not int:
            log_time_ns = int(log_time_ns)
        with self._lock:
            self._check_open()
            channel_id = self._channel_ids.get(topic)
            if channel_id is None:
                channel_id = self._writing(self._channel_id, topic)
            sequence = self._sequences[channel_id] + 1
            self._sequences[channel_id] = sequence
            pending = self._pending
            pending.append((channel_id, log_time_ns, payload, sequence))
            self._pending_bytes += len(payload) + MESSAGE_RECORD_OVERHEAD
            if self._monotonic() - self._last_flush >= self._flush_interval_s:
                self._writing(self._flush_locked)
            elif len(pending) >= PENDING_MESSAGES or self._pending_bytes >= PENDING_BYTES:
                self._writing(self._add_pending)
            return sequence

    def _add_pending(self) -> None:
        """Put the pending messages into the open chunk, in order (caller holds the lock). In one
        go rather than each as it comes: between two messages of a live connection the socket work
        evicts the writer's code and data from the CPU caches, so one at a time cost twice as much."""
        add = self._add_message
        unflushed = self._unflushed
        for channel_id, log_time_ns, payload, sequence in self._pending:
            if add(channel_id, log_time_ns, payload, sequence):
                unflushed = 0          # the chunk outgrew chunk_size and was written
            unflushed += len(payload) + MESSAGE_RECORD_OVERHEAD
        self._unflushed = unflushed
        self._pending.clear()
        self._pending_bytes = 0

    def _channel_id(self, topic: str) -> int:
        """The channel for a topic, registered (with its schema) on first use. Caller holds the lock
        or is the constructor. Optional channels appear only in traces that use them."""
        channel_id = self._channel_ids.get(topic)
        if channel_id is None:
            self._add_pending()    # the channel's record goes into the chunk after the messages before it
            spec = CHANNEL_BY_TOPIC[topic]
            schema_id = self._schema_ids.get(spec.schema_name)
            if schema_id is None:
                schema_id = self._writer.register_schema(
                    name=spec.schema_name, encoding=SCHEMA_ENCODING, data=schema_bytes(spec.schema_name)
                )
                self._schema_ids[spec.schema_name] = schema_id
            channel_id = self._writer.register_channel(
                topic=topic, message_encoding=MESSAGE_ENCODING, schema_id=schema_id
            )
            self._channel_ids[topic] = channel_id
            self._sequences[channel_id] = 0
        return channel_id

    def _flush_locked(self) -> None:
        self._add_pending()
        self._writer.flush()  # ends the open chunk, writes it, flushes the stream to the OS
        if self._fsync:
            _fsync(self._stream)
        self._last_flush = self._monotonic()
        self._unflushed = 0

    def _check_open(self) -> None:
        if self._closed:
            raise TraceWriterClosed("trace writer is closed")
        failure = self.failure
        if failure is not None:
            why = failure.strerror or str(failure)
            raise TraceWriteFailed(failure.errno, f"the trace could not be written ({why}): nothing more is written to it")

    def _writing(self, step: Callable[..., Any], *args: Any) -> Any:
        """``step`` (which may write to the file; caller holds the lock), remembering a failure."""
        try:
            return step(*args)
        except OSError as exc:
            self.failure = exc
            self._pending.clear()
            self._pending_bytes = 0
            raise


def frame_payload(conn: int, data: bytes, partial: bool, cmd: int | None, status: int | None) -> bytes:
    """A frame message's JSON, byte for byte what ``json.dumps`` writes for ``{"conn", "text" or
    "b64", ["partial",] "cmd", "status"}`` with compact separators, ASCII only (a test holds it
    to that), built directly: ``json.dumps`` of the dict was a third of a recorded frame's cost."""
    return b'{"conn":%d,' % conn + frame_payload_tail(data, partial, cmd, status)


def frame_payload_tail(data: bytes, partial: bool, cmd: int | None, status: int | None,
                       overlong: bool = False) -> bytes:
    """:func:`frame_payload` after ``{"conn":N,``: the part that depends on the frame alone."""
    if data.isascii():
        body = '"text":' + encode_basestring_ascii(data.decode("ascii"))
    else:
        body = '"b64":"' + base64.b64encode(data).decode("ascii") + '"'
    flag = ('"partial":true,' if partial else "") + ('"overlong":true,' if overlong else "")
    return f'{body},{flag}"cmd":{_json_int(cmd)},"status":{_json_int(status)}}}'.encode("ascii")


# A Message record: opcode, record length, then channel id, sequence, log time, publish time.
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_MESSAGE_FIELDS = 2 + 4 + 8 + 8
# A MessageIndex record: opcode, record length, channel id, then the entries' length in bytes.
_INDEX_HEAD = struct.Struct("<BQHI")


def message_adder(writer: Writer, position: Callable[[], int] = lambda: 0) -> Callable[[int, int, bytes, int], bool]:
    """``add(channel_id, log_time, data, sequence)`` (publish time = log time) for ``writer``: True
    when the message made the open chunk outgrow the chunk size, so that it was written.

    mcap's ``Writer.add_message`` costs ~18 us a message (a record object, six small writes, the
    statistics), half of what recording a frame costs. For the mcap releases whose chunk builder we
    know (1.6 to 1.x), this does the same bookkeeping and writes the record in one piece, and keeps
    each chunk's message index as flat numbers packed in one call when the chunk ends
    (:func:`_packed_index_class`), byte for byte what ``add_message`` writes
    (tests/trace/test_trace_writer.py compares whole files); anything else falls back to
    ``add_message`` (then ``position``, the output's position, tells when a chunk was written).
    Only with chunking, which TraceWriter always uses."""
    try:
        # mcap's Writer keeps these private (name-mangled, undeclared): read as the docstring says.
        stats = writer._Writer__statistics                    # type: ignore[attr-defined]
        chunk = writer._Writer__chunk_builder                 # type: ignore[attr-defined]
        chunk_size = writer._Writer__chunk_size               # type: ignore[attr-defined]
        finalize = writer._Writer__finalize_chunk             # type: ignore[attr-defined]
        counts = stats.channel_message_counts
        chunk.record_writer._buffer.tell, chunk.message_indices, chunk.num_messages  # noqa: B018
        from mcap.opcode import Opcode
        from mcap.records import MessageIndex
    except (AttributeError, ImportError):
        chunk = None
    if chunk is None:
        def add_slowly(channel_id: int, log_time: int, data: bytes, sequence: int) -> bool:
            before = position()
            writer.add_message(channel_id=channel_id, log_time=log_time, data=data, publish_time=log_time,
                               sequence=sequence)
            return position() != before
        return add_slowly
    opcode = int(Opcode.MESSAGE)
    packed_index = _packed_index_class(MessageIndex, int(Opcode.MESSAGE_INDEX))
    head = _MESSAGE_HEAD.pack

    def add(channel_id: int, log_time: int, data: bytes, sequence: int) -> bool:
        if stats.message_count == 0 or log_time < stats.message_start_time:
            stats.message_start_time = log_time
        if log_time > stats.message_end_time:
            stats.message_end_time = log_time
        counts[channel_id] += 1
        stats.message_count += 1
        if chunk.num_messages == 0 or log_time < chunk.message_start_time:
            chunk.message_start_time = log_time
        if log_time > chunk.message_end_time:
            chunk.message_end_time = log_time
        indices = chunk.message_indices
        index = indices.get(channel_id)
        if index is None:
            index = indices[channel_id] = packed_index(channel_id=channel_id, records=[])
        buffer = chunk.record_writer._buffer      # replaced when a chunk ends: looked up every time
        offset = buffer.tell()
        index.flat.append(log_time)
        index.flat.append(offset)
        chunk.num_messages += 1
        buffer.write(head(opcode, _MESSAGE_FIELDS + len(data), channel_id, sequence, log_time, log_time) + data)
        if offset + MESSAGE_RECORD_OVERHEAD + len(data) > chunk_size:
            finalize()
            return True
        return False
    add.fast = True  # type: ignore[attr-defined]  # for the test that pins it
    return add


def _packed_index_class(message_index: type, opcode: int) -> type:
    """mcap's ``MessageIndex`` with its entries as flat numbers (time, offset, time, offset, ...),
    written with one ``struct.pack``: byte for byte ``MessageIndex.write`` (one pack per number)."""

    class PackedMessageIndex(message_index):
        def __init__(self, channel_id: int, records: list) -> None:
            super().__init__(channel_id=channel_id, records=records)
            self.flat: list[int] = []

        def write(self, stream: Any) -> None:
            if self.records:      # entries added the tuple way (mcap's own add_message): as mcap writes them
                super().write(stream)
                return
            stream.write(_INDEX_HEAD.pack(opcode, 2 + 4 + 8 * len(self.flat), self.channel_id,
                                          8 * len(self.flat)))
            stream.write(struct.pack(f"<{len(self.flat)}Q", *self.flat))

    return PackedMessageIndex


def _json_int(value: int | None) -> str:
    return "null" if value is None else str(int(value))


def _check_conn(conn: object) -> None:
    if isinstance(conn, bool) or not isinstance(conn, int) or conn < 1:
        raise ValueError(f"conn must be an integer >= 1, got {conn!r}")


def _fsync(stream: IO[bytes]) -> None:
    try:
        os.fsync(stream.fileno())
    except (AttributeError, OSError, ValueError):
        pass  # not a real file (BytesIO): nothing to sync


def create_trace(path: str | os.PathLike[str], metadata: TraceMetadata, **options: Any) -> TraceWriter:
    """A :class:`TraceWriter` on ``path`` for a command: a file that cannot be created is bad
    input, one line and exit 2 (:class:`TraceUnwritable`), not a traceback. So is a FIFO or a
    device: the writer must seek back into what it wrote (mcap's offsets; a run also reads it back
    to check it), and opening a FIFO with no reader would wait for ever, signals unanswered."""
    if is_special(path):
        raise TraceUnwritable(f"cannot write trace {os.fspath(path)}: it is {kind_of(path)}; a trace must be a file")
    try:
        return TraceWriter(path, metadata, **options)
    except OSError as exc:
        raise TraceUnwritable(f"cannot write trace {os.fspath(path)}: {exc.strerror or exc}") from None
