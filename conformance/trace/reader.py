"""Read a trace (spec/trace-format.md): typed records in file order, streamed, damaged files salvaged.

Refuses what is not an arcsmm trace with :class:`TraceRefused` (TRC-001). It judges no rules
beyond the file's own structure (schema/channel problems are reported, not raised) and never writes.
"""
from __future__ import annotations

import base64
import binascii
import io
import json
import os
import stat
import struct
import zlib
from dataclasses import dataclass, field
from typing import IO, Any, Iterator, Literal, NamedTuple, Union, cast, overload

import lz4.frame
import orjson
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import (
    Attachment,
    Channel,
    Chunk,
    DataEnd,
    Footer,
    Header,
    Message,
    Metadata,
    Schema,
)
from mcap.stream_reader import StreamReader
from mcap.summary import Summary

from arcsmm.errors import BadInput

from .records import (
    AttachmentRecord,
    ConnectionRecord,
    FindingRecord,
    FrameRecord,
    ProgramEventRecord,
    TraceProblem,
    TraceRecord,
    ViewRecord,
)
from .format import (
    CHANNEL_BY_TOPIC,
    CONNECTION_EVENTS,
    LIBRARY_PREFIX,
    MESSAGE_ENCODING,
    METADATA_NAME,
    REQUIRED_TOPICS,
    SCHEMA_ENCODING,
    TOPIC_CONNECTION,
    TOPIC_DIRECTION,
    TOPIC_FINDING,
    TOPIC_PROGRAM_EVENT,
    VIEW_TOPICS,
    TraceMetadata,
    TraceMetadataError,
)

MAGIC = b"\x89MCAP0\r\n"
_FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4  # opcode, length, summary_start, summary_offset_start, crc
MAX_PROBLEMS = 100  # a corrupt 200,000-frame file must not grow an unbounded problem list

# What a damaged or foreign file can raise while mcap parses it. A short read (EndOfFile) is the
# normal end of a truncated file; the rest mean a record is broken where the cut or damage is.
_DAMAGE: tuple[type[Exception], ...] = (McapError, struct.error, ValueError, UnicodeDecodeError,
           zlib.error, MemoryError, OverflowError, IndexError, KeyError, EOFError)
# zstd and lz4 are dependencies of mcap itself; they raise their own errors on a damaged chunk
# (lz4 reports a corrupt frame as RuntimeError).
_DAMAGE = (*_DAMAGE, zstandard.ZstdError, RuntimeError)


class TraceRefused(BadInput):
    """The file cannot be read as a trace at all (TRC-001); ``str()`` is one line naming TRC-001."""

    def __init__(self, reason: str) -> None:
        super().__init__(f"TRC-001: {reason}")
        self.reason = reason


class _Garbage(ValueError):
    """Bytes in the data section that no MCAP writer writes."""


class _TopLevelRecords(StreamReader):
    """mcap's StreamReader, minus the parsing of message-index records.

    A message index (after each chunk) lists every message of the chunk again; parsed, it is two
    ``read8`` calls per message, a large share of reading a trace, for records this reader never
    uses. Here its bytes are consumed exactly as ``MessageIndex.read`` consumes them (channel id,
    entries length, whole 16-byte entries while the length lasts), so a cut or damaged file breaks
    at the same byte with the same error, and nothing is returned for it. (It overrides
    ``_read_record``; an mcap without that method would parse the indexes, which is only slower.)"""

    def _read_record(self, opcode: int, length: int) -> Any:
        if opcode == 0x00:
            # MCAP reserves opcode 0: no writer makes one. A data section of zeros (or other garbage
            # read as 9-byte empty records) is refused at its first such record, not walked to its end.
            raise _Garbage("the data section holds no records here: opcode 0x00 (garbage after the magic)")
        if opcode != Opcode.MESSAGE_INDEX:
            return super()._read_record(opcode, length)
        stream = self._stream
        stream.read(2)                                   # channel id
        entries_length = struct.unpack("<I", stream.read(4))[0]
        # MessageIndex.read reads (timestamp, offset) pairs while fewer than entries_length bytes were read.
        remaining = -(-entries_length // 16) * 16
        while remaining > 0:                             # in slices: a corrupt length allocates nothing big
            step = min(remaining, 1 << 20)
            stream.read(step)
            remaining -= step
        return None


class _ExactReads:
    """A file whose ``read(n)`` returns n bytes or raises EOFError.

    mcap's StreamReader accepts a short read as data, which would turn the last record of a cut
    file into a message with truncated payload; this makes the cut an error instead."""

    def __init__(self, stream: IO[bytes]) -> None:
        self._stream = stream

    def read(self, size: int = -1) -> bytes:
        data = self._stream.read(size)
        if size is not None and size > 0 and len(data) < size:
            raise EOFError("file ends inside a record")
        return data


def _exact_reads(stream: IO[bytes]) -> IO[bytes]:
    """``stream`` as an :class:`_ExactReads`, for mcap's StreamReader."""
    # StreamReader's input is annotated as a file (IO[bytes]), but all it (and the ReadDataStream
    # it wraps the input in) ever calls is ``read(n)``, which is all _ExactReads has.
    return cast(IO[bytes], _ExactReads(stream))


@dataclass
class _StructureState:
    """Channels and schemas met so far on one pass through the file."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)


class Trace:
    """An opened trace. Iterate :meth:`records` (each call is a fresh streamed pass).

    ``truncated`` is True when the footer or summary is missing or broken; it also becomes True
    if a pass meets a damaged record before the data section's end. ``problems`` holds TRC-001
    problems found at open and during passes (complete after one full pass)."""

    def __init__(self, path: str, header: Header, metadata: TraceMetadata, summary: Summary | None,
                 truncated: bool) -> None:
        self.path = path
        self.max_chunk_bytes = MAX_CHUNK_BYTES   # what one chunk may inflate to (open_trace's argument)
        self.library = header.library
        self.profile = header.profile
        self.metadata = metadata
        self.truncated = truncated
        self.damaged = False    # the footer is sound but a record of the data section is broken
        self.indexed = summary is not None
        self._summary = summary
        self._problems: dict[tuple[Any, ...], TraceProblem] = {}
        self.problems_dropped = 0
        self._attachments: tuple[AttachmentRecord, ...] | None = None
        # A summary need not repeat channels (mcap's repeat_channels=False); then the first full
        # pass judges them, as for a file without a summary.
        self._channels_known = summary is not None and bool(summary.channels)
        if summary is not None and self._channels_known:
            state = _StructureState(dict(summary.schemas), dict(summary.channels))
            for channel in summary.channels.values():
                self._check_channel(channel, state)
            self._check_required(state)

    # --- public --------------------------------------------------------------------------------

    @property
    def problems(self) -> list[TraceProblem]:
        return list(self._problems.values())

    @property
    def written_by_arcsmm(self) -> bool:
        return self.library.startswith(LIBRARY_PREFIX)

    def __iter__(self) -> Iterator[TraceRecord]:
        return self.records()

    @property
    def mcap_summary(self) -> Summary | None:
        """The MCAP summary section (channels, schemas, statistics, chunk and attachment indexes),
        or None for a file without a sound one (a truncated or salvaged trace)."""
        return self._summary

    @overload
    def records(self, views: Literal[False] = False) -> Iterator[TraceRecord]: ...
    @overload
    def records(self, views: bool) -> Iterator[TraceRecord | ViewRecord]: ...

    def records(self, views: bool = False) -> Iterator[TraceRecord | ViewRecord]:
        """Every message on the trace's topics, in file order (= causal order), as typed records.

        Streams chunk by chunk; memory does not grow with the file. Messages on foreign topics
        are skipped; malformed ones are skipped and reported in ``problems``. Messages on the
        viewing channels are skipped too, unless ``views``: then each is a :class:`ViewRecord`."""
        state = _StructureState()
        reached_end = False
        with open_regular(self.path) as raw:
            # Top-level records come from mcap's StreamReader; chunks are opened by _chunk_records.
            stream = _TopLevelRecords(_exact_reads(raw), emit_chunks=True, record_size_limit=_size_limit(raw))
            try:
                for top in stream.records:
                    if isinstance(top, Chunk):
                        inner: Any = _chunk_records(top, self.max_chunk_bytes)
                    elif isinstance(top, (DataEnd, Footer)):
                        reached_end = True
                        break  # the summary section repeats what we have; messages are done
                    else:
                        inner = (top,)
                    for record in inner:
                        if type(record) is _Message or isinstance(record, Message):
                            decoded = self._decode(record, state, views)
                            if decoded is not None:
                                yield decoded
                        elif isinstance(record, Channel):
                            if record.id not in state.channels:
                                state.channels[record.id] = record
                                self._check_channel(record, state)
                        elif isinstance(record, Schema):
                            state.schemas.setdefault(record.id, record)
            except _DAMAGE as exc:
                self._note_damage(exc)
        if reached_end:
            if not self._channels_known:
                self._check_required(state)
        elif not self.truncated:
            self.truncated = True  # the footer looked fine but the data section is broken
            self.damaged = True

    def frames(self) -> Iterator[FrameRecord]:
        return (record for record in self.records() if isinstance(record, FrameRecord))

    @property
    def attachments(self) -> tuple[AttachmentRecord, ...]:
        """Attachments (``scene.json``, ``program.lua``, ``capture.pcap``), read on first use."""
        if self._attachments is None:
            self._attachments = tuple(self._read_attachments())
        return self._attachments

    def attachment(self, name: str) -> AttachmentRecord | None:
        """The first sound attachment named ``name``: a damaged one (CRC mismatch, reported in
        ``problems``) is never used, as if the trace did not carry it."""
        return next((a for a in self.attachments if a.name == name and not a.damaged), None)

    # --- decoding ------------------------------------------------------------------------------

    def _decode(self, message: _AnyMessage, state: _StructureState,
                views: bool = False) -> TraceRecord | ViewRecord | None:
        channel = state.channels.get(message.channel_id)
        if channel is None:
            self._problem(f"message on channel id {message.channel_id}, which was never declared",
                          None, message)
            return None
        topic = channel.topic
        if topic not in CHANNEL_BY_TOPIC or topic in VIEW_TOPICS:
            if views and topic in VIEW_TOPICS:
                return _view(topic, message)
            return None  # a foreign topic another tool added, or one for viewing: not ours to judge
        try:
            body = _loads(message.data)
            if not isinstance(body, dict):
                raise _Malformed("not a JSON object")
            direction = TOPIC_DIRECTION.get(topic)
            if direction is not None:
                return _frame(body, direction, topic, message)
            if topic == TOPIC_CONNECTION:
                return _connection(body, topic, message)
            if topic == TOPIC_PROGRAM_EVENT:
                return _program_event(body, topic, message)
            if topic == TOPIC_FINDING:
                return _finding(body, topic, message)
        except ValueError as exc:  # _Malformed, json.JSONDecodeError and UnicodeDecodeError
            self._problem(f"malformed {CHANNEL_BY_TOPIC[topic].schema_name} message: {exc}", topic, message)
        return None

    # --- structure checks (TRC-001) ------------------------------------------------------------

    def _check_channel(self, channel: Channel, state: _StructureState) -> None:
        spec = CHANNEL_BY_TOPIC.get(channel.topic)
        if spec is None or channel.topic in VIEW_TOPICS:
            return
        if channel.message_encoding != MESSAGE_ENCODING:
            self._add(TraceProblem("TRC-001", f"channel {channel.topic} has message encoding "
                                   f"{channel.message_encoding!r}, expected {MESSAGE_ENCODING!r}", channel.topic))
        schema = state.schemas.get(channel.schema_id)
        if schema is None:
            self._add(TraceProblem("TRC-001", f"channel {channel.topic} has no schema "
                                   f"(expected {spec.schema_name})", channel.topic))
        elif schema.name != spec.schema_name or schema.encoding != SCHEMA_ENCODING:
            self._add(TraceProblem("TRC-001", f"channel {channel.topic} has schema {schema.name!r} "
                                   f"({schema.encoding!r}), expected {spec.schema_name!r} "
                                   f"({SCHEMA_ENCODING!r})", channel.topic))

    def _check_required(self, state: _StructureState) -> None:
        # Only once the whole data section was read: in a cut one the channels may be in the lost part.
        topics = {channel.topic for channel in state.channels.values()}
        for topic in REQUIRED_TOPICS:
            if topic not in topics:
                self._add(TraceProblem("TRC-001", f"channel {topic} ({CHANNEL_BY_TOPIC[topic].schema_name}) "
                                       "is missing", topic))

    def _note_damage(self, exc: BaseException) -> None:
        if not self.truncated:  # footer present but a record inside is broken
            self._add(TraceProblem("TRC-001", f"damaged record in the data section: {_describe(exc)}"))

    def _problem(self, text: str, topic: str | None, message: _AnyMessage) -> None:
        self._add(TraceProblem("TRC-001", text, topic, message.sequence, message.log_time))

    def _add(self, problem: TraceProblem) -> None:
        key = (problem.message, problem.channel, problem.sequence, problem.log_time)
        if key in self._problems:
            return
        if len(self._problems) >= MAX_PROBLEMS:
            self.problems_dropped += 1
            return
        self._problems[key] = problem

    # --- attachments ---------------------------------------------------------------------------

    def _read_attachments(self) -> Iterator[AttachmentRecord]:
        with open_regular(self.path) as raw:
            limit = _size_limit(raw)
            if self._summary is not None:
                try:
                    records = [_attachment_at(raw, index.offset, limit)
                               for index in self._summary.attachment_indexes]
                except _DAMAGE as exc:
                    self._add(TraceProblem("TRC-001", f"attachment index broken: {_describe(exc)}"))
                else:
                    yield from (self._crc_checked(record) for record in records)
                    return
            # No index: walk the top-level records, skipping chunks unread (attachments live outside them).
            raw.seek(len(MAGIC))
            while True:
                try:
                    opcode, length = _RECORD_HEAD.unpack(_exactly(raw, _RECORD_HEAD.size))
                    if opcode in (Opcode.DATA_END, Opcode.FOOTER) or opcode == 0x00:
                        return   # (opcode 0: garbage, which the records pass reports; not walked here)
                    if length > limit:
                        return   # a corrupt length: the rest is not readable
                    if opcode != Opcode.ATTACHMENT:
                        raw.seek(length, io.SEEK_CUR)
                        continue
                    record = _parse_attachment(_exactly(raw, length))
                except _DAMAGE:
                    return  # the cut: keep the attachments before it
                yield self._crc_checked(record)

    def _crc_checked(self, record: AttachmentRecord) -> AttachmentRecord:
        # MCAP: an attachment's CRC covers every field before it; 0 means "not computed".
        if record.damaged:
            self._add(TraceProblem("TRC-001", f"attachment {record.name}: its data does not match its CRC "
                                   "(damaged); it is not used"))
        return record


def _exactly(raw: IO[bytes], size: int) -> bytes:
    data = raw.read(size)
    if len(data) < size:
        raise EOFError("file ends inside a record")
    return data


def _attachment_at(raw: IO[bytes], offset: int, limit: int) -> AttachmentRecord:
    """The attachment record at ``offset`` (from the summary's attachment index)."""
    raw.seek(offset)
    opcode, length = _RECORD_HEAD.unpack(_exactly(raw, _RECORD_HEAD.size))
    if opcode != Opcode.ATTACHMENT or length > limit:
        raise McapError(f"expected an attachment record at offset {offset}, got opcode {opcode:#04x}")
    return _parse_attachment(_exactly(raw, length))


def _parse_attachment(body: bytes) -> AttachmentRecord:
    """An attachment record's body (MCAP spec: log_time, create_time, name, media_type, data, crc)."""
    stream = ReadDataStream(io.BytesIO(body))
    record = Attachment.read(stream)
    crc_at = stream.count - 4            # the CRC follows the data; it covers everything before it
    stored = struct.unpack_from("<I", body, crc_at)[0]
    damaged = stored != 0 and zlib.crc32(body[:crc_at]) != stored
    return AttachmentRecord(record.name, record.media_type, record.log_time, record.create_time,
                            bytes(record.data), damaged)


MAX_CHUNK_BYTES = 64 * 1024 * 1024   # what one chunk may inflate to (arcsmm's writer makes ~1 MiB ones)


class _ChunkDamaged(ValueError):
    """A chunk whose payload does not decompress, fails its CRC, or holds a cut record."""


class _Message(NamedTuple):
    """A message record read from a chunk: the fields of mcap's ``Message``, made more cheaply."""
    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: bytes


# What a message record reaches the decoders as: mcap's own (top-level) or ours (read from a chunk).
_AnyMessage = Union[Message, _Message]


def _inflated(chunk: Chunk, limit: int) -> bytes:
    """A chunk's records, inflated no further than it declares and than ``limit``: a decompression
    bomb (89 KB that inflate to 1 GiB) is refused before anything is allocated for it."""
    declared = chunk.uncompressed_size
    if declared > limit:
        raise _ChunkDamaged(f"a chunk that declares {declared} bytes uncompressed, more than the {limit} a "
                            "chunk may hold here (check --max-chunk-size raises the limit)")
    if chunk.compression == "zstd":
        # zstd trusts the content size in the frame's own header over max_output_size: look first.
        content = zstandard.frame_content_size(chunk.data)
        if content > declared:
            raise _ChunkDamaged(f"a zstd chunk whose frame says {content} bytes, more than the {declared} "
                                "its header declares")
        return zstandard.decompress(chunk.data, max_output_size=max(declared, 1))
    if chunk.compression == "lz4":
        inflater = lz4.frame.LZ4FrameDecompressor()
        data = inflater.decompress(chunk.data, max_length=declared + 1)
        if len(data) > declared or not inflater.eof:
            raise _ChunkDamaged(f"an lz4 chunk that inflates past the {declared} bytes its header declares")
        return data
    if chunk.compression == "":
        return chunk.data
    raise _ChunkDamaged(f"unsupported chunk compression {chunk.compression!r}")


def _chunk_records(chunk: Chunk, limit: int = MAX_CHUNK_BYTES) -> Iterator[_Message | Channel | Schema]:
    """The records inside one chunk, CRC-checked first.

    mcap's ``breakup_chunk`` reads every message field by field; at 200,000 frames that was
    the reader's main cost, so messages are unpacked here with one ``struct`` call each
    (layout: MCAP spec, Message record). Schemas and channels use mcap's own record parsers."""
    if chunk.compression in ("zstd", "lz4", ""):
        data = _inflated(chunk, limit)
    else:
        raise _ChunkDamaged(f"unsupported chunk compression {chunk.compression!r}")
    if len(data) != chunk.uncompressed_size:
        raise _ChunkDamaged("chunk size does not match its header")
    if chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc:
        raise _ChunkDamaged("chunk CRC mismatch")
    offset, end = 0, len(data)
    while offset < end:
        if offset + 9 > end:
            raise _ChunkDamaged("chunk ends inside a record header")
        opcode, length = _RECORD_HEAD.unpack_from(data, offset)
        body, offset = offset + 9, offset + 9 + length
        if offset > end:
            raise _ChunkDamaged("chunk ends inside a record")
        if opcode == Opcode.MESSAGE:
            if length < _MESSAGE_HEAD.size:
                raise _ChunkDamaged("message record too short")
            channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(data, body)
            yield _Message(channel_id, sequence, log_time, publish_time, data[body + _MESSAGE_HEAD.size:offset])
        elif opcode == Opcode.CHANNEL:
            yield Channel.read(ReadDataStream(io.BytesIO(data[body:offset])))
        elif opcode == Opcode.SCHEMA:
            yield Schema.read(ReadDataStream(io.BytesIO(data[body:offset])))
        # other opcodes inside a chunk: not defined by MCAP for us; skipped like mcap does


_RECORD_HEAD = struct.Struct("<BQ")
_MESSAGE_HEAD = struct.Struct("<HIQQ")


class _Malformed(ValueError):
    pass


# orjson reads a message several times faster than json; where the two could differ, json decides:
# a message orjson refuses (NaN, an infinity, a lone surrogate, bytes that are not UTF-8: json's
# verdict and error text are the ones reported), and any document that is not an object of strings,
# integers, booleans and nulls (orjson reads an integer beyond 64 bits as a float, json keeps it
# exact; a float could be such an integer). Frames, the bulk of a trace, are such flat objects.
_FLAT = frozenset({str, int, bool, type(None)})


def _loads(data: bytes) -> Any:
    try:
        body = orjson.loads(data)
    except orjson.JSONDecodeError:
        return json.loads(data.decode("utf-8"))
    if type(body) is dict and _FLAT.issuperset(map(type, body.values())):
        return body
    return json.loads(data.decode("utf-8"))


@overload
def _int(value: Any, what: str, *, nullable: Literal[False] = False, minimum: int | None = None) -> int: ...
@overload
def _int(value: Any, what: str, *, nullable: bool, minimum: int | None = None) -> int | None: ...


def _int(value: Any, what: str, *, nullable: bool = False, minimum: int | None = None) -> int | None:
    if value is None and nullable:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise _Malformed(f"{what} must be an integer{' or null' if nullable else ''}, got {value!r}")
    if minimum is not None and value < minimum:
        raise _Malformed(f"{what} must be >= {minimum}, got {value}")
    return value


def _str(value: Any, what: str) -> str:
    if not isinstance(value, str):
        raise _Malformed(f"{what} must be a string, got {value!r}")
    return value


def _frame(body: dict[str, Any], direction: str, topic: str, message: _AnyMessage) -> FrameRecord:
    conn = body.get("conn")
    if type(conn) is not int or conn < 1:      # the common case tested inline; _int says what is wrong
        conn = _int(conn, "conn", minimum=1)
    has_text, has_b64 = "text" in body, "b64" in body
    if has_text == has_b64:
        raise _Malformed("a frame needs exactly one of text and b64")
    if has_text:
        text = body["text"]
        if type(text) is not str:
            text = _str(text, "text")
        if not text.isascii():
            raise _Malformed("text is not ASCII")
        data = text.encode("ascii")
    else:
        text = None
        try:
            data = base64.b64decode(_str(body["b64"], "b64"), validate=True)
        except binascii.Error as exc:
            raise _Malformed(f"b64 is not base64: {exc}") from None
    partial = body.get("partial", False)
    if not isinstance(partial, bool):
        raise _Malformed(f"partial must be a boolean, got {partial!r}")
    # cmd/status stay as written, even when they disagree with the text: that is TRC-005's job.
    cmd, status = body.get("cmd"), body.get("status")
    if cmd is not None and type(cmd) is not int:
        cmd = _int(cmd, "cmd", nullable=True)
    if status is not None and type(status) is not int:
        status = _int(status, "status", nullable=True)
    return FrameRecord(conn, direction, topic, message.sequence, message.log_time, text, data, partial, cmd,
                       status, body, message.publish_time)


def _connection(body: dict[str, Any], topic: str, message: _AnyMessage) -> ConnectionRecord:
    event = _str(body.get("event"), "event")
    if event not in CONNECTION_EVENTS:
        raise _Malformed(f"event must be one of {CONNECTION_EVENTS}, got {event!r}")
    return ConnectionRecord(
        conn=_int(body.get("conn"), "conn", minimum=1), event=event, peer=_str(body.get("peer"), "peer"),
        channel=topic, sequence=message.sequence, log_time=message.log_time, raw=body,
    )


def _program_event(body: dict[str, Any], topic: str, message: _AnyMessage) -> ProgramEventRecord:
    args = body.get("args", [])
    if not isinstance(args, list):
        raise _Malformed(f"args must be an array, got {args!r}")
    error = body.get("error")
    if error is not None:
        _str(error, "error")
    return ProgramEventRecord(
        conn=_int(body.get("conn"), "conn", nullable=True, minimum=1),
        kind=_str(body.get("kind"), "kind"), name=_str(body.get("name"), "name"), args=args,
        result=body.get("result"), g_mm_status=_int(body.get("g_mm_status"), "g_mm_status", nullable=True),
        error=error, channel=topic, sequence=message.sequence, log_time=message.log_time, raw=body,
    )


def _finding(body: dict[str, Any], topic: str, message: _AnyMessage) -> FindingRecord:
    stamp = body.get("timestamp") or {}
    if not isinstance(stamp, dict):
        raise _Malformed("timestamp must be an object")
    sec = _int(stamp.get("sec", 0), "timestamp.sec", minimum=0)
    nsec = _int(stamp.get("nsec", 0), "timestamp.nsec", minimum=0)
    return FindingRecord(
        level=_int(body.get("level"), "level"), message=_str(body.get("message"), "message"),
        name=_str(body.get("name", ""), "name"), file=_str(body.get("file", ""), "file"),
        line=_int(body.get("line", 0), "line", minimum=0), timestamp_ns=sec * 1_000_000_000 + nsec,
        channel=topic, sequence=message.sequence, log_time=message.log_time, raw=body,
    )


def _view(topic: str, message: _AnyMessage) -> ViewRecord | None:
    # Never judged: a view message that is not a JSON object is left out, with no problem noted.
    try:
        body = json.loads(bytes(message.data).decode("utf-8"))
    except ValueError:
        return None
    if not isinstance(body, dict):
        return None
    return ViewRecord(topic, body, message.sequence, message.log_time)


# --- opening -----------------------------------------------------------------------------------

def open_trace(path: str | os.PathLike[str], max_chunk_bytes: int | None = None) -> Trace:
    """Open a trace for reading. Raises :class:`TraceRefused` (TRC-001) for a file that cannot
    be read, is not MCAP, or has no valid ``arcsmm.trace`` metadata. ``max_chunk_bytes``: what one
    chunk may inflate to (default MAX_CHUNK_BYTES, 64 MiB); a larger one is damage (TRC-001)."""
    path = os.fspath(path)
    with open_regular(path) as raw:
        try:
            if raw.read(len(MAGIC)) != MAGIC:
                raise TraceRefused(f"{path} is not an MCAP file")
            raw.seek(0)
            header, values = _header_and_metadata(raw, path)
            summary, truncated = _summary(raw)
            if values is None and summary is not None:
                values = _indexed_metadata(raw)  # a foreign writer may have put it later
        except OSError as exc:
            raise TraceRefused(f"cannot read {path}: {exc.strerror or exc}") from None
    if values is None:
        raise TraceRefused(f"{path} is an MCAP file without {METADATA_NAME} metadata before its first "
                           "message (not an arcsmm trace)")
    try:
        metadata = TraceMetadata.from_dict(values)
    except TraceMetadataError as exc:
        raise TraceRefused(f"{path}: {exc}") from None
    trace = Trace(path, header, metadata, summary, truncated)
    if max_chunk_bytes is not None:
        trace.max_chunk_bytes = max_chunk_bytes
    return trace


_NOT_REGULAR = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                (stat.S_ISSOCK, "a socket"))


def _kind(mode: int) -> str:
    return next((what for test, what in _NOT_REGULAR if test(mode)), "not a regular file")


def open_regular(path: str) -> IO[bytes]:
    """Open ``path`` for reading only if it is a regular file (a symlink to one is fine).

    A FIFO would block the open (and every read) for as long as nothing writes to it, a device
    may never end: ``os.stat`` first, so such a path is refused (TRC-001, naming what it is)
    without being opened. The open is non-blocking and re-checked with ``fstat``, so a path
    swapped for a FIFO between the two cannot block either."""
    try:
        mode = os.stat(path).st_mode
        if not stat.S_ISREG(mode):
            raise TraceRefused(f"{path} is {_kind(mode)}, not a regular file")
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except OSError as exc:
        raise TraceRefused(f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise TraceRefused(f"{path} is {_kind(mode)}, not a regular file")
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def _header_and_metadata(raw: IO[bytes], path: str) -> tuple[Header, dict[str, str] | None]:
    """Stream from the start to the header and the ``arcsmm.trace`` record, which the format puts
    before any message; stop at the first chunk so a foreign file is not read to its end."""
    stream = StreamReader(_exact_reads(raw), emit_chunks=True, record_size_limit=_size_limit(raw))
    header: Header | None = None
    try:
        for record in stream.records:
            if header is None:
                if not isinstance(record, Header):
                    raise TraceRefused(f"{path} is not a readable MCAP file (no header record)")
                header = record
            elif isinstance(record, Metadata) and record.name == METADATA_NAME:
                return header, dict(record.metadata)
            elif isinstance(record, (Chunk, Message, DataEnd, Footer)):
                break
    except _DAMAGE as exc:
        if header is None:
            raise TraceRefused(f"{path} is not a readable MCAP file ({_describe(exc)})") from None
    if header is None:
        raise TraceRefused(f"{path} is not a readable MCAP file (no header record)")
    return header, None


def _summary(raw: IO[bytes]) -> tuple[Summary | None, bool]:
    """The summary when the footer, trailing magic and summary CRC are sound; else (None, True)."""
    size = raw.seek(0, io.SEEK_END)
    if size < 2 * len(MAGIC) + _FOOTER_RECORD_SIZE:
        return None, True
    raw.seek(size - len(MAGIC))
    if raw.read(len(MAGIC)) != MAGIC:
        return None, True
    raw.seek(size - len(MAGIC) - _FOOTER_RECORD_SIZE)
    tail = raw.read(_FOOTER_RECORD_SIZE)
    opcode, length, summary_start, _offsets, crc = struct.unpack("<BQQQI", tail)
    if opcode != 0x02 or length != _FOOTER_RECORD_SIZE - 9:
        return None, True
    if summary_start == 0:
        return None, False  # a complete file written without a summary
    footer_at = size - len(MAGIC) - _FOOTER_RECORD_SIZE
    if not len(MAGIC) <= summary_start < footer_at:
        return None, True
    if crc != 0:
        raw.seek(summary_start)
        covered = raw.read(footer_at - summary_start) + tail[:-4]
        if zlib.crc32(covered) != crc:
            return None, True
    try:
        raw.seek(0)
        summary = make_reader(raw).get_summary()
    except _DAMAGE:
        return None, True
    return summary, False


def _indexed_metadata(raw: IO[bytes]) -> dict[str, str] | None:
    try:
        raw.seek(0)
        for record in make_reader(raw).iter_metadata():
            if record.name == METADATA_NAME:
                return dict(record.metadata)
    except _DAMAGE:
        return None
    return None


def _size_limit(raw: IO[bytes]) -> int:
    """No record can be longer than the file: a corrupt length must not allocate gigabytes."""
    try:
        return max(os.fstat(raw.fileno()).st_size, 1)
    except (OSError, AttributeError, io.UnsupportedOperation):
        return 4 * 2**30


def _describe(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
